//! Dense polyhedra `{y : a_i' y <= b_i}` and the small linear algebra the PWA form needs:
//! implicit equalities by LP, the largest slack of every row at once (interior test),
//! redundant rows, independent rows and square solves.

use super::{LpRole, PwaError};
use crate::lp::{Lp, LpOutcome};

/// A row `a'y <= b`, dense.
pub(super) type Row = (Vec<f64>, f64);

/// A row's slack below this (Euclidean distance, with `a` scaled to a largest entry of 1) is
/// taken as zero: the row is tight on the whole polyhedron.
pub(super) const SLACK_TOL: f64 = 1e-7;

/// Scale `a` to a largest absolute entry of 1 (and `b` with it). `None` for a zero row.
pub(super) fn normalized(a: &[f64], b: f64) -> Option<Row> {
    let s = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if s == 0.0 || !s.is_finite() {
        return None;
    }
    Some((a.iter().map(|v| v / s).collect(), b / s))
}

fn norm2(a: &[f64]) -> f64 {
    a.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn sparse(a: &[f64]) -> Vec<(usize, f64)> {
    a.iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(j, &v)| (j, v))
        .collect()
}

/// Maximise the sum of the slacks `t_i` (each in [0, 1]) of the rows in `cand`, the rows in
/// `eq` held as equalities and the others as inequalities. `None`: the polyhedron is empty.
fn slacks(
    n: usize,
    rows: &[Row],
    eq: &[bool],
    cand: &[usize],
    lps: &mut usize,
) -> Result<Option<Vec<f64>>, PwaError> {
    let mut lp = Lp::new(n + cand.len());
    let mut slot = vec![usize::MAX; rows.len()];
    for (k, &i) in cand.iter().enumerate() {
        slot[i] = k;
    }
    for (i, (a, b)) in rows.iter().enumerate() {
        let mut t = sparse(a);
        if eq[i] {
            lp.eq(t, *b);
        } else {
            if slot[i] != usize::MAX {
                t.push((n + slot[i], norm2(a)));
            }
            lp.le(t, *b);
        }
    }
    let mut c = vec![0.0; n + cand.len()];
    for k in 0..cand.len() {
        lp.bound(n + k, 0.0, 1.0);
        c[n + k] = -1.0;
    }
    *lps += 1;
    match lp.minimize(&c) {
        LpOutcome::Optimal { x, .. } => Ok(Some(x[n..].to_vec())),
        LpOutcome::Infeasible => Ok(None),
        outcome => Err(PwaError::Solver {
            lp: LpRole::Slack,
            outcome,
        }),
    }
}

/// The implicit equalities of `{a_i'y <= b_i}` (rows tight on the whole polyhedron), `known`
/// rows already among them. `None`: the polyhedron is empty. One LP per round; each round
/// either proves the remaining candidates tight or frees at least one of them.
pub(super) fn implicit_equalities(
    n: usize,
    rows: &[Row],
    known: &[bool],
    lps: &mut usize,
) -> Result<Option<Vec<bool>>, PwaError> {
    let mut eq = known.to_vec();
    let mut cand: Vec<usize> = (0..rows.len()).filter(|&i| !eq[i]).collect();
    loop {
        let Some(t) = slacks(n, rows, &eq, &cand, lps)? else {
            return Ok(None);
        };
        if cand.is_empty() {
            return Ok(Some(eq));
        }
        let freed: Vec<bool> = t.iter().map(|&v| v > SLACK_TOL).collect();
        if !freed.iter().any(|&f| f) {
            for &i in &cand {
                eq[i] = true;
            }
            return Ok(Some(eq));
        }
        cand = cand
            .iter()
            .zip(&freed)
            .filter(|(_, &f)| !f)
            .map(|(&i, _)| i)
            .collect();
        if cand.is_empty() {
            return Ok(Some(eq));
        }
    }
}

/// The largest `t <= 1` such that every row not in `eq` holds with slack `t` (a ball of
/// radius `t` in the affine hull, for `eq` the implicit equalities). `None`: empty.
pub(super) fn interior(
    n: usize,
    rows: &[Row],
    eq: &[bool],
    lps: &mut usize,
) -> Result<Option<f64>, PwaError> {
    let mut lp = Lp::new(n + 1);
    for (i, (a, b)) in rows.iter().enumerate() {
        let mut t = sparse(a);
        if eq[i] {
            lp.eq(t, *b);
        } else {
            t.push((n, norm2(a)));
            lp.le(t, *b);
        }
    }
    lp.le(vec![(n, 1.0)], 1.0);
    let mut c = vec![0.0; n + 1];
    c[n] = -1.0;
    *lps += 1;
    match lp.minimize(&c) {
        LpOutcome::Optimal { x, .. } => Ok(Some(x[n])),
        LpOutcome::Infeasible => Ok(None),
        outcome => Err(PwaError::Solver {
            lp: LpRole::Interior,
            outcome,
        }),
    }
}

/// Rows implied by the others (checked one at a time, each removed before the next check),
/// by LP: `max a_i'y` over the other rows is at most `b_i`. Equality rows are kept.
pub(super) fn redundant(
    n: usize,
    rows: &[Row],
    eq: &[bool],
    lps: &mut usize,
) -> Result<Vec<bool>, PwaError> {
    let mut gone = vec![false; rows.len()];
    for i in 0..rows.len() {
        if eq[i] {
            continue;
        }
        let mut lp = Lp::new(n);
        for (j, (a, b)) in rows.iter().enumerate() {
            if j == i || gone[j] {
                continue;
            }
            if eq[j] {
                lp.eq(sparse(a), *b);
            } else {
                lp.le(sparse(a), *b);
            }
        }
        let c: Vec<f64> = rows[i].0.iter().map(|v| -v).collect();
        *lps += 1;
        match lp.minimize(&c) {
            LpOutcome::Optimal { value, .. } => {
                let b = rows[i].1;
                if -value <= b + 1e-8 * (1.0 + b.abs()) {
                    gone[i] = true;
                }
            }
            LpOutcome::Unbounded => {}
            // A failed or (numerically) infeasible check keeps the row: always sound.
            _ => {}
        }
    }
    Ok(gone)
}

/// Greedy choice of linearly independent rows (modified Gram-Schmidt, in the given order):
/// a row joins when its part outside the span of the chosen ones is larger than `1e-9` of
/// its norm. At most `limit` rows are chosen.
pub(super) fn independent(rows: &[&[f64]], limit: usize) -> Vec<usize> {
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let mut chosen = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        if chosen.len() >= limit {
            break;
        }
        let nr = norm2(r);
        if nr == 0.0 {
            continue;
        }
        let mut v = r.to_vec();
        for q in &basis {
            let p: f64 = v.iter().zip(q).map(|(a, b)| a * b).sum();
            for (x, y) in v.iter_mut().zip(q) {
                *x -= p * y;
            }
        }
        let nv = norm2(&v);
        if nv > 1e-9 * nr {
            basis.push(v.iter().map(|x| x / nv).collect());
            chosen.push(i);
        }
    }
    chosen
}

/// Solve `A X = R` for square `A` (n x n, rows) and `R` (n x m, rows) by Gaussian elimination
/// with partial pivoting. `None` when `A` is singular to working precision.
pub(super) fn solve(mut a: Vec<Vec<f64>>, mut r: Vec<Vec<f64>>) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let scale = a
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for col in 0..n {
        let p = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[p][col].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(col, p);
        r.swap(col, p);
        let (pa, pr) = (a[col].clone(), r[col].clone());
        for i in col + 1..n {
            let f = a[i][col] / pa[col];
            if f == 0.0 {
                continue;
            }
            for (x, y) in a[i][col..].iter_mut().zip(&pa[col..]) {
                *x -= f * y;
            }
            for (x, y) in r[i].iter_mut().zip(&pr) {
                *x -= f * y;
            }
        }
    }
    for col in (0..n).rev() {
        for j in 0..r[col].len() {
            let mut v = r[col][j];
            for k in col + 1..n {
                v -= a[col][k] * r[k][j];
            }
            r[col][j] = v / a[col][col];
        }
    }
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn implicit_equalities_of_a_segment() {
        // y0 + y1 <= 1, -y0 - y1 <= -1 (a line), 0 <= y0 <= 1: a segment
        let rows: Vec<Row> = vec![
            (vec![1.0, 1.0], 1.0),
            (vec![-1.0, -1.0], -1.0),
            (vec![1.0, 0.0], 1.0),
            (vec![-1.0, 0.0], 0.0),
        ];
        let mut lps = 0;
        let eq = implicit_equalities(2, &rows, &[false; 4], &mut lps)
            .unwrap()
            .unwrap();
        assert_eq!(eq, vec![true, true, false, false]);
        let t = interior(2, &rows, &eq, &mut lps).unwrap().unwrap();
        assert!((t - 0.5).abs() < 1e-7, "{t}");
        // y0 <= -1 makes it empty
        let mut bad = rows.clone();
        bad.push((vec![1.0, 0.0], -1.0));
        assert_eq!(
            implicit_equalities(2, &bad, &[false; 5], &mut lps).unwrap(),
            None
        );
    }

    #[test]
    fn redundant_rows_and_solves() {
        let rows: Vec<Row> = vec![
            (vec![1.0, 0.0], 1.0),
            (vec![0.0, 1.0], 1.0),
            (vec![1.0, 1.0], 3.0), // implied
            (vec![-1.0, 0.0], 0.0),
            (vec![0.0, -1.0], 0.0),
        ];
        let mut lps = 0;
        let gone = redundant(2, &rows, &[false; 5], &mut lps).unwrap();
        assert_eq!(gone, vec![false, false, true, false, false]);
        let r: Vec<&[f64]> = vec![&[1.0, 2.0], &[2.0, 4.0], &[0.0, 1.0]];
        assert_eq!(independent(&r, 5), vec![0, 2]);
        let x = solve(
            vec![vec![0.0, 2.0], vec![1.0, 1.0]],
            vec![vec![4.0], vec![3.0]],
        )
        .unwrap();
        assert_eq!(x, vec![vec![1.0], vec![2.0]]);
        assert!(solve(
            vec![vec![1.0, 2.0], vec![2.0, 4.0]],
            vec![vec![1.0], vec![1.0]]
        )
        .is_none());
    }
}
