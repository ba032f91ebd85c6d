//! The search over the (d, z) an MLD admits at one sample: depth-first over the binaries with
//! the check's own bound propagation, an LP over z at the leaves.

use super::*;

/// One row `sum a_j v_j <= b` over the mixed vector `v = (d, z)`.
#[derive(Debug, Clone)]
pub(super) struct Row {
    pub(super) terms: Vec<(usize, f64)>,
    /// Constant part of the right-hand side (E5) and the x/u part, filled per sample.
    pub(super) b: f64,
    /// `|E5| + sum |E4 x| + sum |E1 u|`: the scale of `b`'s rounding (its terms may cancel, as
    /// a big-M's do on the side of a DA item that holds).
    pub(super) bscale: f64,
}

pub(super) struct Problem<'a> {
    pub(super) mld: &'a Mld,
    /// Rows over (d, z): columns 0..nd are d, nd..nd+nz are z.
    pub(super) rows: Vec<Row>,
    /// Per column: which rows it appears in.
    pub(super) col_rows: Vec<Vec<usize>>,
    pub(super) nd: usize,
    pub(super) nz: usize,
    pub(super) nodes: usize,
    pub(super) lps: usize,
    pub(super) max_nodes: usize,
}

/// Relative feasibility tolerance of the search (rows hold within `FEAS_TOL` times their
/// scale).
pub const FEAS_TOL: f64 = 1e-9;

/// Relative band of a MUST item's boundary: a violation within `MUST_TOL` times the item's
/// scale decides nothing.
pub const MUST_TOL: f64 = 1e-7;

pub(super) fn row_tol(r: &Row, v: &[f64]) -> f64 {
    let act: f64 = r.terms.iter().map(|&(j, a)| (a * v[j]).abs()).sum();
    FEAS_TOL * (1.0 + act + r.bscale)
}

/// Result of propagating a box.
pub(super) enum Prop {
    Ok,
    Infeasible(usize),
}

impl<'a> Problem<'a> {
    pub(super) fn new(mld: &'a Mld, max_nodes: usize) -> Self {
        let (nd, nz) = (mld.nd, mld.nz);
        let mut rows = Vec::with_capacity(mld.ne);
        let mut col_rows = vec![Vec::new(); nd + nz];
        for i in 0..mld.ne {
            let mut terms = Vec::new();
            for j in 0..nd {
                let a = mld.E2.get(i, j);
                if a != 0.0 {
                    terms.push((j, a));
                }
            }
            for j in 0..nz {
                let a = mld.E3.get(i, j);
                if a != 0.0 {
                    terms.push((nd + j, a));
                }
            }
            for &(j, _) in &terms {
                col_rows[j].push(i);
            }
            rows.push(Row {
                terms,
                b: 0.0,
                bscale: 0.0,
            });
        }
        Problem {
            mld,
            rows,
            col_rows,
            nd,
            nz,
            nodes: 0,
            lps: 0,
            max_nodes,
        }
    }

    /// Right-hand sides for states `x` and inputs `u` (MLD order).
    pub(super) fn set_rhs(&mut self, x: &[f64], u: &[f64]) {
        let m = self.mld;
        for (i, r) in self.rows.iter_mut().enumerate() {
            let mut b = m.E5[i];
            let mut scale = b.abs();
            for (j, &xj) in x.iter().enumerate() {
                let t = m.E4.get(i, j) * xj;
                b += t;
                scale += t.abs();
            }
            for (j, &uj) in u.iter().enumerate() {
                let t = m.E1.get(i, j) * uj;
                b += t;
                scale += t.abs();
            }
            r.b = b;
            r.bscale = scale;
        }
    }

    /// Bound propagation on the box `[lo, hi]` (binaries rounded).
    pub(super) fn propagate(&self, lo: &mut [f64], hi: &mut [f64]) -> Prop {
        let nd = self.nd;
        let mut queue: Vec<usize> = (0..self.rows.len()).collect();
        let mut in_queue = vec![true; self.rows.len()];
        let mut steps = 0usize;
        while let Some(i) = queue.pop() {
            in_queue[i] = false;
            steps += 1;
            if steps > 200 * (self.rows.len() + 10) {
                break;
            }
            let r = &self.rows[i];
            let mut fin = 0.0;
            let mut ninf = 0usize;
            let mut scale = r.bscale;
            for &(j, a) in &r.terms {
                let c = if a > 0.0 { a * lo[j] } else { a * hi[j] };
                if c.is_finite() {
                    fin += c;
                    scale += c.abs();
                } else {
                    ninf += 1;
                }
            }
            let tol = FEAS_TOL * (1.0 + scale);
            if ninf == 0 && fin > r.b + tol {
                return Prop::Infeasible(i);
            }
            if ninf > 1 {
                continue;
            }
            for &(j, a) in &r.terms {
                let c = if a > 0.0 { a * lo[j] } else { a * hi[j] };
                let rest = if c.is_finite() {
                    if ninf > 0 {
                        continue;
                    }
                    fin - c
                } else {
                    fin
                };
                // Slack for rounding only: the box keeps every exactly feasible point.
                let bound = (r.b - rest + 1e-12 * (1.0 + scale)) / a;
                let mut changed = false;
                if a > 0.0 {
                    let mut nb = bound;
                    if j < nd {
                        nb = if nb < 1.0 - 1e-6 { 0.0 } else { 1.0 };
                    }
                    if nb < hi[j] - 1e-12 * (1.0 + hi[j].abs().min(1e12)) {
                        hi[j] = nb;
                        changed = true;
                    }
                } else {
                    let mut nb = bound;
                    if j < nd {
                        nb = if nb > 1e-6 { 1.0 } else { 0.0 };
                    }
                    if nb > lo[j] + 1e-12 * (1.0 + lo[j].abs().min(1e12)) {
                        lo[j] = nb;
                        changed = true;
                    }
                }
                if lo[j] > hi[j] {
                    let gap = lo[j] - hi[j];
                    if j < nd || gap > 1e-9 * (1.0 + lo[j].abs()) {
                        return Prop::Infeasible(i);
                    }
                    let mid = 0.5 * (lo[j] + hi[j]);
                    lo[j] = mid;
                    hi[j] = mid;
                }
                if changed {
                    for &k in &self.col_rows[j] {
                        if !in_queue[k] {
                            in_queue[k] = true;
                            queue.push(k);
                        }
                    }
                }
            }
        }
        Prop::Ok
    }

    pub(super) fn feasible_point(&self, v: &[f64], rel: f64) -> Option<usize> {
        for (i, r) in self.rows.iter().enumerate() {
            let act: f64 = r.terms.iter().map(|&(j, a)| a * v[j]).sum();
            if act > r.b + row_tol(r, v) * (rel / FEAS_TOL) {
                return Some(i);
            }
        }
        None
    }

    /// The z range at a leaf (every binary fixed by the box): min and max of every z not yet
    /// pinned. `Err(())` infeasible; `Ok(None)` inconclusive; `Ok(Some((lo, hi)))` ranges.
    ///
    /// The z that the leaf's equalities determine (pairs of rows `a z <= b`, `-a z <= -b` as
    /// the lowering writes them) are solved exactly by substitution, and the rows over them
    /// alone are checked at the solution; an LP (clarabel) bounds only the rest. An LP over a
    /// chain of LINEAR definitions (`z3 = 30 z2`, `z4 = 30 z3`) would amplify its own
    /// inaccuracy along the chain into a false width, or a false infeasibility.
    #[allow(clippy::type_complexity)]
    pub(super) fn z_ranges(
        &mut self,
        lo: &[f64],
        hi: &[f64],
    ) -> Result<Option<(Vec<f64>, Vec<f64>)>, ()> {
        let (nd, nz) = (self.nd, self.nz);
        // Rows over z: a z <= b - a_d d.
        let mut zrows: Vec<ZRow> = Vec::with_capacity(self.rows.len());
        for r in &self.rows {
            let mut b = r.b;
            let mut base = 1.0 + r.bscale;
            let mut terms = Vec::new();
            for &(j, a) in &r.terms {
                if j < nd {
                    b -= a * lo[j];
                    base += (a * lo[j]).abs();
                } else {
                    terms.push((j - nd, a));
                }
            }
            if !terms.is_empty() {
                zrows.push(ZRow { terms, b, base });
            } else if b < -FEAS_TOL * base {
                return Err(());
            }
        }
        let mut known: Vec<Option<f64>> = (0..nz)
            .map(|k| (lo[nd + k] == hi[nd + k]).then_some(lo[nd + k]))
            .collect();
        solve_equalities(&zrows, &mut known);
        // Rows over determined z only hold at the solution, within the search's tolerance.
        for r in &zrows {
            let mut act = 0.0;
            let mut mag = 0.0;
            let mut all = true;
            for &(k, a) in &r.terms {
                match known[k] {
                    Some(z) => {
                        act += a * z;
                        mag += (a * z).abs();
                    }
                    None => {
                        all = false;
                        break;
                    }
                }
            }
            if all && act > r.b + FEAS_TOL * (r.base + mag) {
                return Err(());
            }
        }
        let mut zlo = lo[nd..].to_vec();
        let mut zhi = hi[nd..].to_vec();
        for k in 0..nz {
            if let Some(z) = known[k] {
                zlo[k] = z;
                zhi[k] = z;
            }
        }
        if known.iter().all(Option::is_some) {
            return Ok(Some((zlo, zhi)));
        }
        self.lp_ranges(&zrows, &known, zlo, zhi)
    }

    /// Ranges by LP of the z that `known` leaves free, the known ones substituted.
    #[allow(clippy::type_complexity)]
    fn lp_ranges(
        &mut self,
        zrows: &[ZRow],
        known: &[Option<f64>],
        mut zlo: Vec<f64>,
        mut zhi: Vec<f64>,
    ) -> Result<Option<(Vec<f64>, Vec<f64>)>, ()> {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{
            DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
        };
        // LP columns: the unknown z.
        let free: Vec<usize> = (0..known.len()).filter(|&k| known[k].is_none()).collect();
        let mut col = vec![usize::MAX; known.len()];
        for (c, &k) in free.iter().enumerate() {
            col[k] = c;
        }
        let n = free.len();
        let mut arows: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
        for r in zrows {
            let mut b = r.b;
            let mut terms = Vec::new();
            for &(k, a) in &r.terms {
                match known[k] {
                    Some(z) => b -= a * z,
                    None => terms.push((col[k], a)),
                }
            }
            if !terms.is_empty() {
                arows.push((terms, b));
            }
        }
        for (c, &k) in free.iter().enumerate() {
            if zhi[k].is_finite() {
                arows.push((vec![(c, 1.0)], zhi[k]));
            }
            if zlo[k].is_finite() {
                arows.push((vec![(c, -1.0)], -zlo[k]));
            }
        }
        let m = arows.len();
        let terms: Vec<Vec<(usize, f64)>> = arows.iter().map(|r| r.0.clone()).collect();
        let a_mat = crate::lp::csc_from_rows(m, n, &terms);
        let p = CscMatrix::zeros((n, n));
        let b: Vec<f64> = arows.iter().map(|r| r.1).collect();
        let cones = [SupportedConeT::NonnegativeConeT(m)];
        for (c, &k) in free.iter().enumerate() {
            let width = zhi[k] - zlo[k];
            if width.is_finite() && width <= 1e-9 * (1.0 + zlo[k].abs()) {
                continue;
            }
            for sign in [1.0, -1.0] {
                let mut q = vec![0.0; n];
                q[c] = sign;
                let settings = DefaultSettingsBuilder::default()
                    .verbose(false)
                    .build()
                    .map_err(|_| ())?;
                self.lps += 1;
                let Ok(mut solver) = DefaultSolver::new(&p, &q, &a_mat, &b, &cones, settings)
                else {
                    return Ok(None);
                };
                solver.solve();
                match solver.solution.status {
                    SolverStatus::Solved | SolverStatus::AlmostSolved => {
                        let v = solver.solution.x[c];
                        if sign > 0.0 {
                            zlo[k] = v;
                        } else {
                            zhi[k] = v;
                        }
                    }
                    SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                        return Err(())
                    }
                    SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                        if sign > 0.0 {
                            zlo[k] = f64::NEG_INFINITY;
                        } else {
                            zhi[k] = f64::INFINITY;
                        }
                    }
                    _ => return Ok(None),
                }
            }
        }
        Ok(Some((zlo, zhi)))
    }
}

/// A row over z at a leaf: `sum a_k z_k <= b`, d substituted.
pub(super) struct ZRow {
    terms: Vec<(usize, f64)>,
    b: f64,
    /// `1 + bscale + sum |a_j d_j|` of the full row: its tolerance is `FEAS_TOL` times this
    /// plus the z terms' magnitudes.
    base: f64,
}

/// Smallest pivot of a substitution, relative to the row's largest coefficient.
const PIVOT_REL: f64 = 1e-8;

/// Solve the equalities among `rows` for the z they determine, by substitution: an equality
/// with one z not yet `known` gives it. Rows `a z <= b` and `-a z <= b'` (the same `a` up to
/// sign, after division by the first coefficient) with `b + b'` within the tolerance are the
/// equality `a z = (b - b') / 2`.
fn solve_equalities(rows: &[ZRow], known: &mut [Option<f64>]) {
    use std::collections::BTreeMap;
    // Normalized coefficients -> (least upper bound, greatest lower bound, tolerance base).
    let mut groups: BTreeMap<Vec<(usize, u64)>, (f64, f64, f64)> = BTreeMap::new();
    for r in rows {
        let a0 = r.terms[0].1;
        let key: Vec<(usize, u64)> = r
            .terms
            .iter()
            .map(|&(k, a)| (k, (a / a0).to_bits()))
            .collect();
        let bound = r.b / a0;
        let base = r.base / a0.abs();
        let g = groups
            .entry(key)
            .or_insert((f64::INFINITY, f64::NEG_INFINITY, 0.0));
        if a0 > 0.0 {
            g.0 = g.0.min(bound);
        } else {
            g.1 = g.1.max(bound);
        }
        g.2 = g.2.max(base);
    }
    let mut eqs: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    for (key, (up, low, base)) in groups {
        if !(up.is_finite() && low.is_finite()) {
            continue;
        }
        if (up - low).abs() <= FEAS_TOL * (base + up.abs() + low.abs()) {
            let terms = key
                .iter()
                .map(|&(k, bits)| (k, f64::from_bits(bits)))
                .collect();
            eqs.push((terms, 0.5 * (up + low)));
        }
    }
    // Substitution to a fixed point: each pass solves every equality left with one unknown.
    let mut done = vec![false; eqs.len()];
    loop {
        let mut progress = false;
        for (e, (terms, rhs)) in eqs.iter().enumerate() {
            if done[e] {
                continue;
            }
            let mut unknown = None;
            let mut count = 0;
            let mut rest = 0.0;
            let mut amax = 0.0f64;
            for &(k, a) in terms {
                amax = amax.max(a.abs());
                match known[k] {
                    Some(z) => rest += a * z,
                    None => {
                        count += 1;
                        unknown = Some((k, a));
                    }
                }
            }
            match (count, unknown) {
                (0, _) => done[e] = true,
                (1, Some((k, a))) if a.abs() >= PIVOT_REL * amax => {
                    let z = (rhs - rest) / a;
                    if z.is_finite() {
                        known[k] = Some(z);
                        progress = true;
                    }
                    done[e] = true;
                }
                _ => {}
            }
        }
        if !progress {
            break;
        }
    }
}

/// A feasible leaf of the search.
pub(super) struct Leaf {
    pub(super) d: Vec<f64>,
    pub(super) z: Vec<f64>,
    /// Width of the z range (0 when pinned).
    pub(super) zwidth: Vec<f64>,
}

pub(super) enum Search {
    Done,
    Limit,
    Inconclusive,
}

/// Depth-first search over the unfixed binaries; `visit` gets every feasible leaf and returns
/// false to stop. Binaries are tried `prefer` first.
pub(super) fn search(
    p: &mut Problem<'_>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    prefer: &[f64],
    visit: &mut dyn FnMut(&Leaf) -> bool,
    first_conflict: &mut Option<usize>,
) -> Search {
    let mut stack = vec![(lo, hi)];
    let mut inconclusive = false;
    while let Some((mut lo, mut hi)) = stack.pop() {
        p.nodes += 1;
        if p.nodes > p.max_nodes {
            return Search::Limit;
        }
        if let Prop::Infeasible(r) = p.propagate(&mut lo, &mut hi) {
            if first_conflict.is_none() {
                *first_conflict = Some(r);
            }
            continue;
        }
        if let Some(j) = (0..p.nd).find(|&j| lo[j] < hi[j]) {
            let first = if prefer.get(j).copied().unwrap_or(0.0) > 0.5 {
                1.0
            } else {
                0.0
            };
            for val in [1.0 - first, first] {
                let (mut l2, mut h2) = (lo.clone(), hi.clone());
                l2[j] = val;
                h2[j] = val;
                stack.push((l2, h2));
            }
            continue;
        }
        // Leaf: every binary fixed.
        let nd = p.nd;
        let pinned = (nd..nd + p.nz).all(|j| hi[j] - lo[j] <= 1e-7 * (1.0 + lo[j].abs().min(1e12)));
        let mut z: Vec<f64> = (nd..nd + p.nz).map(|j| 0.5 * (lo[j] + hi[j])).collect();
        let mut zwidth = vec![0.0; p.nz];
        let mut ok = false;
        if pinned {
            let mut v = lo[..nd].to_vec();
            v.extend_from_slice(&z);
            match p.feasible_point(&v, 1e-7) {
                None => ok = true,
                Some(r) => {
                    if first_conflict.is_none() {
                        *first_conflict = Some(r);
                    }
                }
            }
        } else {
            match p.z_ranges(&lo, &hi) {
                Err(()) => {}
                Ok(None) => inconclusive = true,
                Ok(Some((zl, zh))) => {
                    for k in 0..p.nz {
                        zwidth[k] = zh[k] - zl[k];
                        z[k] = if zwidth[k].is_finite() {
                            0.5 * (zl[k] + zh[k])
                        } else if zl[k].is_finite() {
                            zl[k]
                        } else if zh[k].is_finite() {
                            zh[k]
                        } else {
                            0.0
                        };
                    }
                    ok = true;
                }
            }
        }
        if ok {
            let leaf = Leaf {
                d: lo[..nd].to_vec(),
                z,
                zwidth,
            };
            if !visit(&leaf) {
                return Search::Done;
            }
        }
    }
    if inconclusive {
        Search::Inconclusive
    } else {
        Search::Done
    }
}
