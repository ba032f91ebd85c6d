//! One solve on the loaded rows: the plain LDP for a positive definite `H`, or proximal-point
//! outer iterations (`f_k = f - eps x_k`) for a semidefinite one, with the unbounded-ray test.

use super::*;

impl ActiveSetSolver {
    /// Solve with the loaded `H`, `f`, `A` and the current row bounds, warm-started from the
    /// current working set. `cutoff` (QP objective units, `+inf` for none) stops the solve with
    /// `Cutoff` once the dual bound exceeds it (ignored for a semidefinite `H`).
    pub fn solve_rows(&mut self, cutoff: f64) -> LdpStatus {
        self.iterations = 0;
        if !self.have_data || self.nonconvex {
            return LdpStatus::NumericalError;
        }
        if let Err(s) = self.check_bounds() {
            return s;
        }
        let mut budget = self.settings.max_iter;
        self.adds.iter_mut().for_each(|a| *a = 0);
        self.last_refactor = 0;
        if self.update_mask_lazy() {
            // the factors were built for another set of substituted variables
            self.refactor();
        }
        if self.prox == 0.0 {
            self.refresh_d();
            if let Err(st) = self.apply_mask() {
                return st;
            }
            if self.grp.on {
                self.pack_candidates();
            }
            self.prepare_ws();
            let cut = if cutoff.is_finite() {
                cutoff + 0.5 * dot(&self.v, &self.v)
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
        let eps = self.prox;
        let n = self.n;
        let mut xk = std::mem::take(&mut self.xprev);
        xk.iter_mut().for_each(|v| *v = 0.0);
        let mut first = true;
        let mut status = LdpStatus::IterationLimit;
        for _ in 0..self.settings.prox_max_outer {
            for i in 0..n {
                self.fk[i] = self.f[i] - eps * xk[i];
            }
            self.refresh_d();
            if let Err(st) = self.apply_mask() {
                status = st;
                break;
            }
            if self.grp.on {
                self.pack_candidates();
            }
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
                dx = dx.max((self.x[i] - xk[i]).abs());
                xn = xn.max(self.x[i].abs());
            }
            if xn > 1e12 || (dx > 0.0 && self.is_unbounded_ray(&xk)) {
                status = LdpStatus::Unbounded;
                break;
            }
            xk.copy_from_slice(&self.x);
            if dx <= self.settings.prox_tol * (1.0 + xn) {
                status = LdpStatus::Optimal;
                break;
            }
        }
        self.xprev = xk;
        status
    }

    /// True when `d = x - xk` is a certified unbounded ray: `H d = 0`, `f'd < 0` and no row
    /// bound ever blocks along `d`.
    pub(super) fn is_unbounded_ray(&mut self, xk: &[f64]) -> bool {
        let n = self.n;
        let m = self.m;
        for i in 0..n {
            self.u[i] = self.x[i] - xk[i];
        }
        let d = &self.u;
        let dn = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let hmax = self.h.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = 1e-9 * dn;
        for i in 0..n {
            let hd: f64 = (0..n).map(|j| self.h[j * n + i] * d[j]).sum();
            if hd.abs() > 1e-9 * hmax * dn * n as f64 {
                return false;
            }
        }
        if dot(&self.f, d) >= 0.0 {
            return false;
        }
        for r in 0..n + m {
            let ad = if r < n {
                d[r]
            } else {
                (self.ap[r - n]..self.ap[r - n + 1])
                    .map(|t| self.ax[t] * d[self.ai[t]])
                    .sum()
            };
            if (self.hi[r] < f64::INFINITY && ad > tol)
                || (self.lo[r] > f64::NEG_INFINITY && ad < -tol)
            {
                return false;
            }
        }
        true
    }
}
