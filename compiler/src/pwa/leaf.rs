//! One full assignment of the binaries to its region: the rows become a polyhedron in
//! `y = [real entries of (x, u); z]`; its implicit equalities must pin z, which is then
//! eliminated; the rows left in (x, u) are cleaned and the affine maps assembled.

use super::poly::{self, Row, SLACK_TOL};
use super::{Binary, Maps, Options, PwaError, Region};
use crate::mld::{Mat, Mld, VecKind};
use std::collections::HashMap;

/// Where the real and the fixed Boolean entries of `w = [x; u]` are.
struct Space {
    /// `w` index of each real entry (the columns of y before z).
    real: Vec<usize>,
    /// Value of each entry of `w` that a binary fixes (NaN for real entries).
    fixed: Vec<f64>,
    /// Values of d.
    d: Vec<f64>,
    nw: usize,
    nz: usize,
}

impl Space {
    fn new(mld: &Mld, bins: &[Binary], mode: &[bool]) -> Self {
        let nw = mld.nx + mld.nu;
        let mut fixed = vec![f64::NAN; nw];
        let mut d = vec![0.0; mld.nd];
        for (b, &v) in bins.iter().zip(mode) {
            let v = f64::from(u8::from(v));
            match b.vec {
                VecKind::X => fixed[b.index] = v,
                VecKind::U => fixed[mld.nx + b.index] = v,
                _ => d[b.index] = v,
            }
        }
        let real = (0..nw).filter(|&j| fixed[j].is_nan()).collect();
        Space {
            real,
            fixed,
            d,
            nw,
            nz: mld.nz,
        }
    }
    fn nr(&self) -> usize {
        self.real.len()
    }
}

/// The MLD rows (and the finite bounds of the real x, u and of z) over `y`, each scaled to a
/// largest coefficient of 1. `None` when a row without variables is violated.
fn lifted_rows(mld: &Mld, sp: &Space) -> Option<Vec<Row>> {
    let (nx, nr, nz) = (mld.nx, sp.nr(), sp.nz);
    let mut rows = Vec::new();
    let mut push = |a: Vec<f64>, b: f64| -> bool {
        match poly::normalized(&a, b) {
            Some(r) => {
                rows.push(r);
                true
            }
            None => b >= -1e-9 * (1.0 + b.abs()),
        }
    };
    for r in 0..mld.ne {
        let mut a = vec![0.0; nr + nz];
        let mut b = mld.E5[r];
        for (j, &v) in mld.E2.row(r).iter().enumerate() {
            b -= v * sp.d[j];
        }
        // w-part: -E4 x - E1 u (moved to the left), fixed entries to the right-hand side
        let w_coef = |j: usize| {
            if j < nx {
                -mld.E4.get(r, j)
            } else {
                -mld.E1.get(r, j - nx)
            }
        };
        for (p, &j) in sp.real.iter().enumerate() {
            a[p] = w_coef(j);
        }
        for j in 0..sp.nw {
            if !sp.fixed[j].is_nan() {
                b -= w_coef(j) * sp.fixed[j];
            }
        }
        a[nr..].copy_from_slice(mld.E3.row(r));
        if !push(a, b) {
            return None;
        }
    }
    let bounds = |j: usize| {
        if j < nx {
            (mld.xl[j], mld.xu[j])
        } else {
            (mld.ul[j - nx], mld.uu[j - nx])
        }
    };
    let mut box_rows = |p: usize, lo: f64, hi: f64| {
        let mut e = vec![0.0; nr + nz];
        if hi.is_finite() {
            e[p] = 1.0;
            push(e.clone(), hi);
        }
        if lo.is_finite() {
            e[p] = -1.0;
            push(e, -lo);
        }
    };
    for (p, &j) in sp.real.iter().enumerate() {
        let (lo, hi) = bounds(j);
        box_rows(p, lo, hi);
    }
    for k in 0..nz {
        box_rows(nr + k, mld.zl[k], mld.zu[k]);
    }
    Some(rows)
}

/// Pairs of opposite rows with opposite right-hand sides are equalities. `None` when a pair
/// contradicts itself (`a'y <= b1`, `a'y >= -b2 > b1`). Rows are matched by their rounded
/// coefficients, then compared exactly (to 1e-12).
fn pair_equalities(rows: &[Row]) -> Option<Vec<bool>> {
    let key = |a: &[f64], sign: f64| -> Vec<i64> {
        a.iter().map(|v| (sign * v * 1e9).round() as i64).collect()
    };
    let mut by_dir: HashMap<Vec<i64>, Vec<usize>> = HashMap::new();
    for (i, (a, _)) in rows.iter().enumerate() {
        by_dir.entry(key(a, 1.0)).or_default().push(i);
    }
    let mut eq = vec![false; rows.len()];
    for (i, (ai, bi)) in rows.iter().enumerate() {
        let Some(partners) = by_dir.get(&key(ai, -1.0)) else {
            continue;
        };
        for &j in partners {
            let (aj, bj) = &rows[j];
            if ai.iter().zip(aj).any(|(x, y)| (x + y).abs() > 1e-12) {
                continue;
            }
            let gap = bi + bj;
            let tol = 1e-9 * (1.0 + bi.abs());
            if gap < -tol {
                return None;
            }
            if gap <= tol {
                eq[i] = true;
                eq[j] = true;
            }
        }
    }
    Some(eq)
}

/// What the LPs found for one polyhedron in (x, u): `None` empty, else the rows kept (with
/// their equality flags) and the dimension.
type Cleaned = Option<(Vec<(Row, bool)>, usize)>;

/// Polyhedra already cleaned, by the exact bits of their rows: regions that differ only in
/// binaries the rows do not see (a free Boolean input, say) cost no LPs again.
#[derive(Default)]
pub(super) struct Cache {
    done: HashMap<Vec<u64>, Cleaned>,
}

fn cache_key(rows: &[Row]) -> Vec<u64> {
    let mut k = Vec::new();
    for (h, g) in rows {
        k.extend(h.iter().map(|v| v.to_bits()));
        k.push(g.to_bits());
    }
    k
}

/// Emptiness, dimension (implicit equalities when there is no interior) and, with
/// `minimal`, the rows the others imply, of the rows over the real entries of (x, u).
fn clean(nr: usize, w_rows: Vec<Row>, minimal: bool, lps: &mut usize) -> Result<Cleaned, PwaError> {
    let no_eq = vec![false; w_rows.len()];
    let (w_eq, dim) = if nr == 0 {
        (no_eq, 0)
    } else {
        match poly::interior(nr, &w_rows, &no_eq, lps)? {
            None => return Ok(None),
            Some(t) if t <= -SLACK_TOL => return Ok(None),
            Some(t) if t >= SLACK_TOL => (no_eq, nr),
            Some(_) => match poly::implicit_equalities(nr, &w_rows, &no_eq, lps)? {
                None => return Ok(None),
                Some(e) => {
                    let eq_rows: Vec<&[f64]> = (0..w_rows.len())
                        .filter(|&i| e[i])
                        .map(|i| w_rows[i].0.as_slice())
                        .collect();
                    let rank = poly::independent(&eq_rows, nr).len();
                    (e, nr - rank)
                }
            },
        }
    };
    let gone = if minimal && nr > 0 {
        poly::redundant(nr, &w_rows, &w_eq, lps)?
    } else {
        vec![false; w_rows.len()]
    };
    let kept = w_rows
        .into_iter()
        .zip(w_eq)
        .zip(gone)
        .filter(|(_, g)| !g)
        .map(|(r, _)| r)
        .collect();
    Ok(Some((kept, dim)))
}

/// The z-parts of the equality rows, in order.
fn z_parts<'r>(rows: &'r [Row], eq: &[bool], nr: usize) -> (Vec<usize>, Vec<&'r [f64]>) {
    let idx: Vec<usize> = (0..rows.len()).filter(|&i| eq[i]).collect();
    let parts = idx.iter().map(|&i| &rows[i].0[nr..]).collect();
    (idx, parts)
}

/// Names of the z that the equality rows leave free.
fn free_z(mld: &Mld, rows: &[Row], eq: &[bool], nr: usize) -> Vec<String> {
    let (_, parts) = z_parts(rows, eq, nr);
    let chosen = poly::independent(&parts, mld.nz);
    let basis: Vec<&[f64]> = chosen.iter().map(|&i| parts[i]).collect();
    (0..mld.nz)
        .filter(|&k| {
            let mut e = vec![0.0; mld.nz];
            e[k] = 1.0;
            let mut v = basis.clone();
            v.push(&e);
            poly::independent(&v, mld.nz + 1).len() > basis.len()
        })
        .map(|k| format!("z({}) `{}`", k + 1, mld.names.z[k]))
        .collect()
}

/// `z = K w_real + k` from `nz` independent equality rows.
fn z_map(rows: &[Row], eq: &[bool], nr: usize, nz: usize) -> Option<(Vec<Vec<f64>>, Vec<f64>)> {
    if nz == 0 {
        return Some((Vec::new(), Vec::new()));
    }
    let (idx, parts) = z_parts(rows, eq, nr);
    let chosen = poly::independent(&parts, nz);
    if chosen.len() < nz {
        return None;
    }
    let a: Vec<Vec<f64>> = chosen.iter().map(|&c| parts[c].to_vec()).collect();
    let rhs: Vec<Vec<f64>> = chosen
        .iter()
        .map(|&c| {
            let (row, b) = &rows[idx[c]];
            let mut r: Vec<f64> = row[..nr].iter().map(|v| -v).collect();
            r.push(*b);
            r
        })
        .collect();
    let x = poly::solve(a, rhs)?;
    let k_mat = x.iter().map(|r| r[..nr].to_vec()).collect();
    let k = x.iter().map(|r| r[nr]).collect();
    Some((k_mat, k))
}

/// Eliminate z: rows over the real entries of w. `None` when a row left without variables is
/// violated (the region is empty).
fn substitute(rows: &[Row], k_mat: &[Vec<f64>], k: &[f64], nr: usize) -> Option<Vec<Row>> {
    let mut out: HashMap<Vec<i64>, Row> = HashMap::new();
    let mut order = Vec::new();
    for (a, b) in rows {
        let mut h = a[..nr].to_vec();
        let mut g = *b;
        for (zi, &c) in a[nr..].iter().enumerate() {
            if c == 0.0 {
                continue;
            }
            for (hj, kv) in h.iter_mut().zip(&k_mat[zi]) {
                *hj += c * kv;
            }
            g -= c * k[zi];
        }
        for v in h.iter_mut() {
            if v.abs() <= 1e-11 {
                *v = 0.0;
            }
        }
        let Some((h, g)) = poly::normalized(&h, g) else {
            if g < -1e-9 * (1.0 + g.abs()) {
                return None;
            }
            continue;
        };
        // one row per direction: the tightest
        let key: Vec<i64> = h.iter().map(|v| (v * 1e12).round() as i64).collect();
        match out.get_mut(&key) {
            Some(r) => r.1 = r.1.min(g),
            None => {
                order.push(key.clone());
                out.insert(key, (h, g));
            }
        }
    }
    Some(order.into_iter().filter_map(|k| out.remove(&k)).collect())
}

/// Drop rows on two or more variables that every point of the box of the one-variable rows
/// satisfies.
fn drop_box_implied(rows: Vec<Row>, nr: usize) -> Vec<Row> {
    let mut lo = vec![f64::NEG_INFINITY; nr];
    let mut hi = vec![f64::INFINITY; nr];
    for (h, g) in &rows {
        let nz: Vec<usize> = (0..nr).filter(|&j| h[j] != 0.0).collect();
        if let [j] = nz[..] {
            if h[j] > 0.0 {
                hi[j] = hi[j].min(g / h[j]);
            } else {
                lo[j] = lo[j].max(g / h[j]);
            }
        }
    }
    rows.into_iter()
        .filter(|(h, g)| {
            if h.iter().filter(|v| **v != 0.0).count() < 2 {
                return true;
            }
            let most: f64 = h
                .iter()
                .enumerate()
                .map(|(j, &a)| (a * lo[j]).max(a * hi[j]))
                .sum();
            let implied = most <= g + 1e-9 * (1.0 + g.abs());
            !implied
        })
        .collect()
}

/// The region of one full assignment, or `None` when it is empty.
pub(super) fn build(
    mld: &Mld,
    bins: &[Binary],
    mode: &[bool],
    opts: &Options,
    cache: &mut Cache,
    lps: &mut usize,
) -> Result<Option<Region>, PwaError> {
    let sp = Space::new(mld, bins, mode);
    let (nr, nz) = (sp.nr(), sp.nz);
    let Some(rows) = lifted_rows(mld, &sp) else {
        return Ok(None);
    };
    let Some(mut eq) = pair_equalities(&rows) else {
        return Ok(None);
    };
    let (_, parts) = z_parts(&rows, &eq, nr);
    if poly::independent(&parts, nz).len() < nz {
        // not pinned by pairs of rows: look for every implicit equality
        match poly::implicit_equalities(nr + nz, &rows, &eq, lps)? {
            Some(e) => eq = e,
            None => return Ok(None),
        }
    }
    let Some((k_mat, k)) = z_map(&rows, &eq, nr, nz) else {
        return Ok(Some(ill_posed(mld, &sp, mode, &rows, &eq)));
    };
    let Some(w_rows) = substitute(&rows, &k_mat, &k, nr) else {
        return Ok(None);
    };
    let w_rows = drop_box_implied(w_rows, nr);
    let key = cache_key(&w_rows);
    let cleaned = match cache.done.get(&key) {
        Some(c) => c.clone(),
        None => {
            let c = clean(nr, w_rows, opts.minimal, lps)?;
            cache.done.insert(key, c.clone());
            c
        }
    };
    let Some((kept, dim)) = cleaned else {
        return Ok(None);
    };
    let (h, kvec, equality) = full_rows(&sp, kept);
    let maps = maps(mld, &sp, &k_mat, &k);
    Ok(Some(Region {
        mode: mode.to_vec(),
        h,
        k: kvec,
        equality,
        dim,
        maps: Some(maps),
        problem: None,
    }))
}

/// Rows over the real entries of w to rows over all of `[x; u]`, then the two rows fixing each
/// Boolean entry.
fn full_rows(sp: &Space, kept: Vec<(Row, bool)>) -> (Mat, Vec<f64>, Vec<bool>) {
    let mut rows = Vec::new();
    let mut k = Vec::new();
    let mut eq = Vec::new();
    for ((h, g), e) in kept {
        let mut full = vec![0.0; sp.nw];
        for (p, &j) in sp.real.iter().enumerate() {
            full[j] = h[p];
        }
        rows.push(full);
        k.push(g);
        eq.push(e);
    }
    for j in 0..sp.nw {
        let v = sp.fixed[j];
        if v.is_nan() {
            continue;
        }
        for s in [1.0, -1.0] {
            let mut e = vec![0.0; sp.nw];
            e[j] = s;
            rows.push(e);
            k.push(s * v);
            eq.push(true);
        }
    }
    (Mat::from_rows(&rows, sp.nw), k, eq)
}

/// A region whose z the rows do not pin: its rows over `[x; u; z]`, and which z are free.
fn ill_posed(mld: &Mld, sp: &Space, mode: &[bool], rows: &[Row], eq: &[bool]) -> Region {
    let nr = sp.nr();
    let n = sp.nw + sp.nz;
    let mut h = Vec::new();
    let mut k = Vec::new();
    let mut equality = Vec::new();
    for (i, (a, b)) in rows.iter().enumerate() {
        let mut full = vec![0.0; n];
        for (p, &j) in sp.real.iter().enumerate() {
            full[j] = a[p];
        }
        full[sp.nw..].copy_from_slice(&a[nr..]);
        h.push(full);
        k.push(*b);
        equality.push(eq[i]);
    }
    for j in 0..sp.nw {
        if sp.fixed[j].is_nan() {
            continue;
        }
        for s in [1.0, -1.0] {
            let mut e = vec![0.0; n];
            e[j] = s;
            h.push(e);
            k.push(s * sp.fixed[j]);
            equality.push(true);
        }
    }
    let eq_rows: Vec<&[f64]> = (0..rows.len())
        .filter(|&i| eq[i])
        .map(|i| rows[i].0.as_slice())
        .collect();
    let dim = nr + sp.nz - poly::independent(&eq_rows, nr + sp.nz).len();
    let free = free_z(mld, rows, eq, nr);
    Region {
        mode: mode.to_vec(),
        h: Mat::from_rows(&h, n),
        k,
        equality,
        dim,
        maps: None,
        problem: Some(format!(
            "not well posed: {} not unique on this region",
            free.join(", ")
        )),
    }
}

/// `x+ = A x + B u + f`, `y = C x + D u + g`, `z = Z [x; u] + z0` on the region.
fn maps(mld: &Mld, sp: &Space, k_mat: &[Vec<f64>], k: &[f64]) -> Maps {
    let (nx, nu, nw) = (mld.nx, mld.nu, sp.nw);
    let mut z = Mat::zeros(mld.nz, nw);
    for (zi, row) in k_mat.iter().enumerate() {
        for (p, &j) in sp.real.iter().enumerate() {
            z.set(zi, j, snap(row[p]));
        }
    }
    let z0: Vec<f64> = k.iter().map(|&v| snap(v)).collect();
    // one affine map [state or output] = P [x; u] + Q2 d + Q3 z + q5, z substituted
    let assemble = |p1: &Mat, p2: &Mat, q2: &Mat, q3: &Mat, q5: &[f64]| {
        let n = q5.len();
        let mut lin = Mat::zeros(n, nw);
        let mut c = q5.to_vec();
        q2.mul_add(&sp.d, &mut c);
        q3.mul_add(&z0, &mut c);
        for (i, ci) in c.iter_mut().enumerate() {
            for j in 0..nw {
                let direct = if j < nx {
                    p1.get(i, j)
                } else {
                    p2.get(i, j - nx)
                };
                if sp.fixed[j].is_nan() {
                    let via_z: f64 = (0..mld.nz).map(|zi| q3.get(i, zi) * z.get(zi, j)).sum();
                    lin.set(i, j, snap(direct + via_z));
                } else {
                    *ci += direct * sp.fixed[j];
                }
            }
        }
        let c: Vec<f64> = c.into_iter().map(snap).collect();
        let mut left = Mat::zeros(n, nx);
        let mut right = Mat::zeros(n, nu);
        for i in 0..n {
            for j in 0..nw {
                if j < nx {
                    left.set(i, j, lin.get(i, j));
                } else {
                    right.set(i, j - nx, lin.get(i, j));
                }
            }
        }
        (left, right, c)
    };
    let (a, b, f) = assemble(&mld.A, &mld.B1, &mld.B2, &mld.B3, &mld.B5);
    let (c, d, g) = assemble(&mld.C, &mld.D1, &mld.D2, &mld.D3, &mld.D5);
    Maps {
        a,
        b,
        f,
        c,
        d,
        g,
        z,
        z0,
    }
}

/// Round-off left by the elimination of z (`0.4 - 0.4 = 5e-17`) to zero.
fn snap(v: f64) -> f64 {
    if v.abs() < 1e-13 {
        0.0
    } else {
        v
    }
}
