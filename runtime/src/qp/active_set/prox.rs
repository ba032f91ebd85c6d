//! One solve on the loaded rows: the plain LDP for a positive definite `H`, or proximal-point
//! outer iterations (`f_k = f - eps x_k`) for a semidefinite one, with the unbounded-ray test.

use super::*;

impl ActiveSetSolver {
    /// Solve with the loaded `H`, `f`, `A` and the current row bounds, warm-started from the
    /// current working set. `cutoff` (QP objective units, `+inf` for none) stops the solve with
    /// `Cutoff` once the dual bound exceeds it (ignored for a semidefinite `H`).
    pub fn solve_rows(&mut self, cutoff: f64) -> LdpStatus {
        self.sc.iterations = 0;
        if !self.prob.have_data || self.fac.nonconvex {
            return LdpStatus::NumericalError;
        }
        // no bound changed since the last set-up, which checked them (a node's second solve):
        // checked, and the mask is up to date; a set-up that failed keeps its list
        let fresh = self.prob.changed_all || !self.prob.changed.is_empty();
        if fresh {
            if let Err(s) = self.check_bounds() {
                return s;
            }
        }
        let mut budget = self.settings.max_iter;
        let touched = std::mem::take(&mut self.work.touched);
        for &r in &touched {
            self.work.adds[r] = 0;
            self.work.waived[r] = false;
        }
        self.work.touched = touched;
        self.work.touched.clear();
        self.work.last_refactor = 0;
        if fresh && self.update_mask_lazy() {
            // the factors were built for another set of substituted variables
            self.refactor();
        }
        if self.fac.prox == 0.0 {
            self.refresh_d();
            if let Err(st) = self.apply_mask() {
                return st;
            }
            if self.fac.grp.on {
                self.pack_candidates();
            }
            self.bounds_seen();
            self.prepare_ws();
            let cut = if cutoff.is_finite() {
                cutoff + 0.5 * dot(&self.sc.v, &self.sc.v)
            } else {
                f64::INFINITY
            };
            let st = self.ldp(cut, &mut budget);
            if st == LdpStatus::Optimal {
                self.unmask_u();
                self.recover_x();
            }
            return st;
        }
        // proximal outer iterations
        let eps = self.fac.prox;
        let n = self.prob.n;
        let mut xk = std::mem::take(&mut self.sc.xprev);
        // centred at the last solve's point: a branch-and-bound child lies near it (on a
        // lot-sizing MILP 2.5 times the nodes per second of centring at 0)
        if self.sc.x.len() == n && self.sc.x.iter().all(|v| v.is_finite()) {
            xk.copy_from_slice(&self.sc.x);
        } else {
            xk.iter_mut().for_each(|v| *v = 0.0);
        }
        let mut first = true;
        let mut status = LdpStatus::IterationLimit;
        for _ in 0..self.settings.prox_max_outer {
            if self.past_deadline() {
                break;
            }
            for i in 0..n {
                self.sc.fk[i] = self.prob.f[i] - eps * xk[i];
            }
            self.refresh_d();
            if let Err(st) = self.apply_mask() {
                status = st;
                break;
            }
            if self.fac.grp.on {
                self.pack_candidates();
            }
            self.bounds_seen();
            if first {
                self.prepare_ws();
                first = false;
            }
            let st = self.ldp(f64::INFINITY, &mut budget);
            if st != LdpStatus::Optimal {
                status = st;
                break;
            }
            self.unmask_u();
            self.recover_x();
            let mut dx: f64 = 0.0;
            let mut xn: f64 = 0.0;
            for i in 0..n {
                dx = dx.max((self.sc.x[i] - xk[i]).abs());
                xn = xn.max(self.sc.x[i].abs());
            }
            if xn > 1e12 || (dx > 0.0 && self.is_unbounded_ray(&xk)) {
                status = LdpStatus::Unbounded;
                break;
            }
            xk.copy_from_slice(&self.sc.x);
            if dx <= self.settings.prox_tol * (1.0 + xn) {
                status = LdpStatus::Optimal;
                break;
            }
        }
        self.sc.xprev = xk;
        status
    }

    /// The per-solve caches (scaled bounds, pricing candidates) have seen every bound change:
    /// the next solve lists its changes afresh.
    fn bounds_seen(&mut self) {
        self.prob.changed.clear();
        self.prob.changed_all = false;
    }

    /// True when `d = x - xk` is a certified unbounded ray: `H d = 0`, `f'd < 0` and no row
    /// bound ever blocks along `d`.
    pub(super) fn is_unbounded_ray(&mut self, xk: &[f64]) -> bool {
        let n = self.prob.n;
        let m = self.prob.m;
        for i in 0..n {
            self.sc.u[i] = self.sc.x[i] - xk[i];
        }
        let d = &self.sc.u;
        let dn = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = 1e-9 * dn;
        // the O(n + nnz) tests first: a proximal step toward a bounded optimum is blocked by
        // some row, and the O(n^2) product with the dense H ran at every outer iteration
        // (89 % of a 1,886-variable LP's 70 s)
        if dot(&self.prob.f, d) >= 0.0 {
            return false;
        }
        for r in 0..n + m {
            let ad = if r < n {
                d[r]
            } else {
                (self.prob.a.ptr[r - n]..self.prob.a.ptr[r - n + 1])
                    .map(|t| self.prob.a.val[t] * d[self.prob.a.idx[t]])
                    .sum()
            };
            if (self.prob.hi[r] < f64::INFINITY && ad > tol)
                || (self.prob.lo[r] > f64::NEG_INFINITY && ad < -tol)
            {
                return false;
            }
        }
        let hmax = self.prob.h.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..n {
            let hd: f64 = (0..n).map(|j| self.prob.h[j * n + i] * d[j]).sum();
            if hd.abs() > 1e-9 * hmax * dn * n as f64 {
                return false;
            }
        }
        true
    }
}
