//! Pairs of regions whose relative interiors intersect (d not unique there). Cheap tests
//! first: different Boolean x or u, or a pair of opposite rows that separates them; an LP
//! (the largest common slack) only for the pairs left.

use super::poly::{self, Row, SLACK_TOL};
use super::{Pwa, PwaError, Region};
use crate::mld::{Mld, VecKind};
use std::collections::HashMap;

/// Direction of a row (entries rounded) to the smallest right-hand side with it.
fn directions(r: &Region) -> HashMap<Vec<i64>, f64> {
    let mut m: HashMap<Vec<i64>, f64> = HashMap::new();
    for i in 0..r.h.nrows {
        let key: Vec<i64> =
            r.h.row(i)
                .iter()
                .map(|v| (v * 1e9).round() as i64)
                .collect();
        let e = m.entry(key).or_insert(f64::INFINITY);
        *e = e.min(r.k[i]);
    }
    m
}

fn separated(a: &HashMap<Vec<i64>, f64>, b: &HashMap<Vec<i64>, f64>) -> bool {
    a.iter().any(|(dir, &ka)| {
        let neg: Vec<i64> = dir.iter().map(|v| -v).collect();
        b.get(&neg)
            .is_some_and(|&kb| ka + kb <= 1e-9 * (1.0 + ka.abs()))
    })
}

/// The pairs `(i, j)`, `i < j`, of well-posed regions of `pwa` whose relative interiors
/// intersect by more than the slack tolerance, and the number of LPs solved.
pub(super) fn overlapping_pairs(
    pwa: &Pwa,
    mld: &Mld,
) -> Result<(Vec<(usize, usize)>, usize), PwaError> {
    let regions = &pwa.regions;
    let dirs: Vec<HashMap<Vec<i64>, f64>> = regions.iter().map(directions).collect();
    // Boolean entries of x and u: regions differing in one are disjoint
    let booleans: Vec<Vec<bool>> = regions
        .iter()
        .map(|r| {
            pwa.binaries
                .iter()
                .zip(&r.mode)
                .filter(|(b, _)| b.vec != VecKind::D)
                .map(|(_, &v)| v)
                .collect()
        })
        .collect();
    let nw = mld.nx + mld.nu;
    let mut lps = 0;
    let mut pairs = Vec::new();
    for i in 0..regions.len() {
        if regions[i].maps.is_none() {
            continue;
        }
        for j in i + 1..regions.len() {
            if regions[j].maps.is_none()
                || booleans[i] != booleans[j]
                || separated(&dirs[i], &dirs[j])
            {
                continue;
            }
            let (a, b) = (&regions[i], &regions[j]);
            let mut rows: Vec<Row> = Vec::new();
            let mut eq = Vec::new();
            for r in [a, b] {
                for p in 0..r.h.nrows {
                    rows.push((r.h.row(p).to_vec(), r.k[p]));
                    eq.push(r.equality[p]);
                }
            }
            match poly::interior(nw, &rows, &eq, &mut lps)? {
                Some(t) if t > SLACK_TOL => pairs.push((i, j)),
                _ => {}
            }
        }
    }
    Ok((pairs, lps))
}
