//! Primal heuristics: simple rounding of a relaxation with propagation over the binaries.

use super::ctx::Ctx;
use super::node::Root;
use super::settings::MiqpResult;
use super::MiqpSolver;
use crate::qp::LdpStatus;

/// Scratch of the rounding heuristic (kept across solves).
#[derive(Debug, Clone, Default)]
pub(super) struct RoundScratch {
    pub(super) open: Vec<bool>,
    /// Per row (valid for the rows of open binaries only): activity of the placed variables,
    /// the least and largest contribution of the open binaries, and the row's bounds widened by
    /// the rounding tolerance (lower, upper).
    pub(super) st: Vec<[f64; 5]>,
    /// The rows of the open binaries, and their marks (all false between calls).
    pub(super) rows: Vec<usize>,
    pub(super) need: Vec<bool>,
}

impl Ctx {
    /// Simple rounding of a relaxation `x` (SCIP's "simple rounding", with actual slacks and a
    /// propagation over the binaries): the continuous part stays at `x`; a binary is rounded to
    /// a value for which every row it appears in can still be met by the binaries not yet
    /// rounded (their activity ranges). First those that only one value fits, a few sweeps,
    /// then the rest in index order to the nearer value (near a tie, the direction fewer rows
    /// lock). `Ok` leaves an integer-feasible point in `xr`; `Err(k)` names the first binary
    /// that neither value fits (a good branching candidate: the relaxation cannot be rounded
    /// past it).
    pub(super) fn simple_round(
        &self,
        x: &[f64],
        fix: &[i8],
        int_tol: f64,
        rs: &mut RoundScratch,
        xr: &mut Vec<f64>,
    ) -> Result<(), usize> {
        xr.clear();
        xr.extend_from_slice(x);
        let nrow = self.m();
        rs.open.clear();
        rs.open.resize(x.len(), false);
        for (k, &j) in self.bins.iter().enumerate() {
            let near = x[j].round().clamp(0.0, 1.0);
            if fix[k] >= 0 && (x[j] - fix[k] as f64).abs() > int_tol {
                // fixed after the relaxation was solved (reduced costs): must fit like any
                // other rounding
                rs.open[j] = true;
            } else if fix[k] >= 0 {
                xr[j] = fix[k] as f64;
            } else if (x[j] - near).abs() <= int_tol {
                xr[j] = near;
            } else {
                rs.open[j] = true;
            }
        }
        // activities of the rows of the open binaries (no other row is looked at)
        rs.st.resize(nrow, [0.0; 5]);
        rs.need.resize(nrow, false);
        rs.rows.clear();
        for &j in self.bins.iter() {
            if rs.open[j] {
                for &r in &self.cols.idx[self.cols.ptr[j]..self.cols.ptr[j + 1]] {
                    if !rs.need[r] {
                        rs.need[r] = true;
                        rs.rows.push(r);
                    }
                }
            }
        }
        for &r in &rs.rows {
            rs.need[r] = false;
            let (mut act, mut omin, mut omax) = (0.0, 0.0, 0.0);
            for e in self.rows.ptr[r]..self.rows.ptr[r + 1] {
                let (j, a) = (self.rows.idx[e], self.rows.val[e]);
                if rs.open[j] {
                    omin += a.min(0.0);
                    omax += a.max(0.0);
                } else {
                    act += a * xr[j];
                }
            }
            let (lo, hi) = (self.rlo[r], self.rhi[r]);
            rs.st[r] = [
                act,
                omin,
                omax,
                lo - 1e-7 * (1.0 + lo.abs()),
                hi + 1e-7 * (1.0 + hi.abs()),
            ];
        }
        let fits = |rs: &RoundScratch, j: usize, t: f64| {
            let (c0, c1) = (self.cols.ptr[j], self.cols.ptr[j + 1]);
            self.cols.idx[c0..c1]
                .iter()
                .zip(&self.cols.val[c0..c1])
                .all(|(&r, &a)| {
                    let [act, omin, omax, lo_t, hi_t] = rs.st[r];
                    let f = act + a * t;
                    let mn = omin - a.min(0.0);
                    let mx = omax - a.max(0.0);
                    f + mn <= hi_t && f + mx >= lo_t
                })
        };
        let commit = |rs: &mut RoundScratch, xr: &mut [f64], j: usize, t: f64| {
            let (c0, c1) = (self.cols.ptr[j], self.cols.ptr[j + 1]);
            for (&r, &a) in self.cols.idx[c0..c1].iter().zip(&self.cols.val[c0..c1]) {
                let st = &mut rs.st[r];
                st[0] += a * t;
                st[1] -= a.min(0.0);
                st[2] -= a.max(0.0);
            }
            rs.open[j] = false;
            xr[j] = t;
        };
        let mut open_bins = self.bins.iter().filter(|&&j| rs.open[j]).count();
        for (k, &j) in self.bins.iter().enumerate() {
            if rs.open[j] && fix[k] >= 0 {
                let t = fix[k] as f64;
                if !fits(rs, j, t) {
                    return Err(k);
                }
                commit(rs, xr, j, t);
                open_bins -= 1;
            }
        }
        for _ in 0..4 {
            if open_bins == 0 {
                break;
            }
            let mut changed = false;
            for (k, &j) in self.bins.iter().enumerate() {
                if !rs.open[j] {
                    continue;
                }
                match (fits(rs, j, 0.0), fits(rs, j, 1.0)) {
                    (false, false) => return Err(k),
                    (true, false) => commit(rs, xr, j, 0.0),
                    (false, true) => commit(rs, xr, j, 1.0),
                    (true, true) => continue,
                }
                open_bins -= 1;
                changed = true;
            }
            if !changed {
                break;
            }
        }
        for (k, &j) in self.bins.iter().enumerate() {
            if open_bins == 0 {
                break;
            }
            if !rs.open[j] {
                continue;
            }
            let v0 = x[j];
            let near = if (v0 - 0.5).abs() < 0.1 {
                let (up, down) = self.locks[j];
                if up < down {
                    1.0
                } else {
                    0.0
                }
            } else {
                v0.round().clamp(0.0, 1.0)
            };
            let t = if fits(rs, j, near) {
                near
            } else if fits(rs, j, 1.0 - near) {
                1.0 - near
            } else {
                return Err(k);
            };
            commit(rs, xr, j, t);
            open_bins -= 1;
        }
        Ok(())
    }
}

impl MiqpSolver {
    /// Polish a point whose binaries are (about) integral: the QP with every binary fixed at
    /// its rounded value; the polished point with exact binaries, or `None` when that QP is not
    /// solved to optimality.
    pub(super) fn polish(
        &mut self,
        ctx: &Ctx,
        root: &Root,
        x: &[f64],
        res: &mut MiqpResult,
    ) -> Option<Vec<f64>> {
        let fix: Vec<i8> = ctx
            .bins
            .iter()
            .map(|&j| x[j].round().clamp(0.0, 1.0) as i8)
            .collect();
        self.apply_bounds(ctx, &fix, &root.base_lo, &root.base_hi);
        let st = self.qp.solve_rows(f64::INFINITY);
        res.qp_solves += 1;
        res.qp_iterations += self.qp.iterations();
        if st != LdpStatus::Optimal {
            return None;
        }
        let mut xs = self.qp.x().to_vec();
        for &j in &ctx.bins {
            xs[j] = xs[j].round();
        }
        Some(xs)
    }
}
