//! The dual iteration on the least-distance problem: working-set preparation, pricing of the most
//! violated row, additions and removals until primal feasibility, and the recovery of `x`.

use super::*;

/// A violated row dependent on the working set with no blocking multiplier is waived (not a
/// certificate of infeasibility) when its violation is at most this factor times the rounding
/// its dependence carries (`within_working_set_error`): the rows meet in a set of zero width,
/// which the factors resolve only to their rounding.
const WAIVE_FACTOR: f64 = 10.0;

/// The largest violation ever waived (scaled x units, as `primal_tol`).
const WAIVE_MAX: f64 = 1e-7;

impl ActiveSetSolver {
    /// Prepare the working set for a solve with the current bounds.
    pub(super) fn prepare_ws(&mut self) -> bool {
        // drop members whose active side is now infinite
        let mut p = 0;
        while p < self.work.ws.len() {
            let r = self.work.ws[p];
            let b = if self.work.up[p] {
                self.prob.hi[r]
            } else {
                self.prob.lo[r]
            };
            if !b.is_finite() {
                self.ldl_remove(p);
            } else {
                p += 1;
            }
        }
        for p in 0..self.work.ws.len() {
            let r = self.work.ws[p];
            self.work.immut[p] = self.prob.lo[r] == self.prob.hi[r];
            self.work.lam[p] = if self.work.immut[p] {
                0.0
            } else if self.work.up[p] {
                1.0
            } else {
                -1.0
            };
        }
        // cold start: install the equalities first (a warm start adds violated ones as needed;
        // retrying dependent ones at every solve would cost O(k n) each)
        if !self.work.ws.is_empty() {
            return true;
        }
        let live = std::mem::take(&mut self.prob.live);
        for &r in &live {
            if !self.work.in_ws[r]
                && !self.mask.effz[r]
                && self.prob.norm[r] > 0.0
                && self.prob.lo[r] == self.prob.hi[r]
            {
                self.try_install(r, true);
            }
        }
        self.prob.live = live;
        true
    }

    /// Validate the current bounds; false when they are inconsistent (infeasible).
    pub(super) fn check_bounds(&self) -> Result<(), LdpStatus> {
        for &r in &self.prob.live {
            let (lo, hi) = (self.prob.lo[r], self.prob.hi[r]);
            if lo.is_nan() || hi.is_nan() || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
                return Err(LdpStatus::NumericalError);
            }
            let tol = self.settings.primal_tol * (1.0 + lo.abs().max(hi.abs()).min(1e300));
            if lo > hi + tol {
                return Err(LdpStatus::Infeasible);
            }
            if self.prob.norm[r] == 0.0 && (lo > tol || hi < -tol) {
                return Err(LdpStatus::Infeasible);
            }
        }
        Ok(())
    }

    /// The dual active-set iteration on the LDP. `cutoff` is in LDP units (1/2 ||u||^2).
    pub(super) fn ldp(&mut self, cutoff: f64, budget: &mut usize) -> LdpStatus {
        self.work.y_valid = 0;
        loop {
            if *budget == 0 {
                return LdpStatus::IterationLimit;
            }
            *budget -= 1;
            self.sc.iterations += 1;
            if self.sc.iterations.is_multiple_of(64) && self.past_deadline() {
                return LdpStatus::IterationLimit;
            }
            let k = self.work.ws.len();
            self.csp();
            if let Some((jmin, amin)) = self.blocking_multiplier(k) {
                let a = amin.clamp(0.0, 1.0);
                for i in 0..k {
                    self.work.lam[i] += a * (self.sc.lam_star[i] - self.work.lam[i]);
                }
                self.ldl_remove(jmin);
                continue;
            }
            self.work.lam[..k].copy_from_slice(&self.sc.lam_star[..k]);
            self.primal_u(k);
            if !self.sc.u.iter().all(|v| v.is_finite()) {
                return LdpStatus::NumericalError;
            }
            if cutoff.is_finite()
                && 0.5 * (dot(&self.sc.u, &self.sc.u) + self.mask.fix_energy) > cutoff
            {
                return LdpStatus::Cutoff;
            }
            let Some((br, bup)) = self.most_violated() else {
                return LdpStatus::Optimal;
            };
            if let Err(st) = self.add_row(br, bup) {
                return st;
            }
        }
    }

    /// The first multiplier that turns wrong-signed on the way to the constrained stationary
    /// point (`lam_star`): its position in `W` and the step length, or `None` when none does.
    fn blocking_multiplier(&self, k: usize) -> Option<(usize, f64)> {
        let dual_tol = self.settings.dual_tol;
        let mut jmin = usize::MAX;
        let mut amin = f64::INFINITY;
        for i in 0..k {
            if self.work.immut[i] {
                continue;
            }
            let ls = self.sc.lam_star[i];
            let wrong = if self.work.up[i] {
                ls < -dual_tol
            } else {
                ls > dual_tol
            };
            if wrong {
                let den = self.work.lam[i] - ls;
                let a = if den != 0.0 {
                    self.work.lam[i] / den
                } else {
                    0.0
                };
                if a < amin {
                    amin = a;
                    jmin = i;
                }
            }
        }
        (jmin != usize::MAX).then_some((jmin, amin))
    }

    /// The LDP point of the working set's multipliers: `u = -M_W' lam` (by directions where
    /// rows are grouped), zero on substituted variables.
    fn primal_u(&mut self, k: usize) {
        self.sc.u.iter_mut().for_each(|v| *v = 0.0);
        if self.fac.grp.on {
            let gr = &mut self.fac.grp;
            gr.tg.iter_mut().for_each(|v| *v = 0.0);
            for i in 0..k {
                let li = self.work.lam[i];
                let r = self.work.ws[i];
                let g = gr.grp[r];
                if g != NONE {
                    gr.tg[g as usize] += li * gr.sm[r];
                }
                for t in gr.dent.ptr[r]..gr.dent.ptr[r + 1] {
                    self.sc.u[gr.dent.idx[t]] -= li * gr.dent.val[t];
                }
            }
            let c = gr.c;
            gr.tc.iter_mut().for_each(|v| *v = 0.0);
            for g in 0..gr.g {
                let wg = gr.tg[g];
                if wg != 0.0 {
                    for (t, &v) in gr.tc.iter_mut().zip(&gr.gm[g * c..(g + 1) * c]) {
                        *t -= wg * v;
                    }
                }
            }
            for (q, &j) in gr.cidx.iter().enumerate() {
                self.sc.u[j] += gr.tc[q];
            }
        } else {
            for i in 0..k {
                let li = self.work.lam[i];
                let r = self.work.ws[i];
                for t in self.fac.mrows.ptr[r]..self.fac.mrows.ptr[r + 1] {
                    self.sc.u[self.fac.mrows.idx[t]] -= li * self.fac.mrows.val[t];
                }
            }
        }
        for &j in &self.mask.masked_list {
            self.sc.u[j] = 0.0;
        }
    }

    /// The most violated row outside the working set: `(row, upper side)`, or `None` when the
    /// point is primal feasible.
    fn most_violated(&mut self) -> Option<(usize, bool)> {
        let primal_tol = self.settings.primal_tol;
        let mut best = primal_tol;
        let mut br = usize::MAX;
        let mut bup = true;
        let x_pricing = self.fac.mdense.is_empty() || self.fac.grp.on;
        if x_pricing {
            // sparse rows: the slacks in x-space, a_r'x against the bounds divided by the
            // row's norm (= the LDP slack), cost nnz(A) instead of nnz(M)
            let (b, r, up) = self.most_violated_x(primal_tol);
            best = b;
            br = r;
            bup = up;
        }
        for &r in &self.prob.live {
            if x_pricing {
                break;
            }
            if self.work.in_ws[r]
                || self.prob.norm[r] == 0.0
                || self.mask.effz[r]
                || self.work.waived[r]
            {
                continue;
            }
            let (dl, dh) = (self.sc.dlo[r], self.sc.dhi[r]);
            if dl == f64::NEG_INFINITY && dh == f64::INFINITY {
                continue;
            }
            let mu = self.mdot(r, &self.sc.u);
            if mu - dh > best {
                best = mu - dh;
                br = r;
                bup = true;
            }
            if dl - mu > best {
                best = dl - mu;
                br = r;
                bup = false;
            }
        }
        (br != usize::MAX).then_some((br, bup))
    }

    /// Add row `br` (violated on its `bup` side) to the working set; when it depends on `W`,
    /// step the multipliers along the null direction and drop the blocking row first (no
    /// blocking row: the QP is infeasible).
    fn add_row(&mut self, br: usize, bup: bool) -> Result<(), LdpStatus> {
        let n = self.prob.n;
        let mut dk = self.ldl_candidate(br);
        if dk < 1e-6 && self.work.adds[br] >= 2 && self.sc.iterations >= self.work.last_refactor + 5
        {
            // a row coming back with a small pivot: rounding accumulated by the updates may
            // make it look independent; refactor, then retest
            self.refactor();
            dk = self.ldl_candidate(br);
        }
        let k = self.work.ws.len();
        if self.work.adds[br] == 0 {
            self.work.touched.push(br);
        }
        self.work.adds[br] += 1;
        if self.work.adds[br] > 50 {
            // the same row keeps coming back: numerical cycling
            return Err(LdpStatus::NumericalError);
        }
        if dk > self.settings.sing_tol && k < self.dim() {
            // a correctly signed start (DAQP): with 0, a wrong-signed stationary multiplier
            // would block at step 0 and drop the row at once, without progress (cycling)
            self.ldl_append(br, bup, dk, if bup { 1.0 } else { -1.0 });
            return Ok(());
        }
        // Singular: direction p with M_W' p = -M_br (p_k = 1): solve L' p = -Lrow (t2).
        let ln = n + 1;
        for i in 0..k {
            self.sc.t1[i] = -self.sc.t2[i];
        }
        for i in (1..k).rev() {
            let pi = self.sc.t1[i];
            if pi != 0.0 {
                let row = &self.work.l[i * ln..i * ln + i];
                for (t, &lij) in self.sc.t1[..i].iter_mut().zip(row) {
                    *t -= lij * pi;
                }
            }
        }
        let sgn = if bup { 1.0 } else { -1.0 };
        let mut tmin = f64::INFINITY;
        let mut jb = usize::MAX;
        // entries of p below ptol are rounding noise (their rows do not carry the dependence)
        let pmax = self.sc.t1[..k].iter().fold(1.0f64, |a, v| a.max(v.abs()));
        let ptol = 1e-9 * pmax;
        for i in 0..k {
            if self.work.immut[i] {
                continue;
            }
            let di = sgn * self.sc.t1[i];
            let t = if self.work.up[i] && di < -ptol {
                self.work.lam[i] / -di
            } else if !self.work.up[i] && di > ptol {
                -self.work.lam[i] / di
            } else {
                continue;
            };
            if t < tmin {
                tmin = t;
                jb = i;
            }
        }
        if jb == usize::MAX {
            if self.within_working_set_error(br, bup) {
                // violated only within the rounding of the rows it depends on: a feasible set
                // of zero width (rows meeting in one point), not an infeasible one
                self.work.waived[br] = true;
                return Ok(());
            }
            return Err(LdpStatus::Infeasible);
        }
        let t = tmin.max(0.0);
        for i in 0..k {
            self.work.lam[i] += t * sgn * self.sc.t1[i];
        }
        self.ldl_remove(jb);
        let dk = self.ldl_candidate(br);
        if dk > self.settings.sing_tol && self.work.ws.len() < self.dim() {
            self.ldl_append(br, bup, dk, t * sgn);
        }
        // else: still dependent on the reduced set; the next iterations repeat the test
        Ok(())
    }

    /// The most violated row outside the working set (violation above `tol` in LDP units),
    /// from `x = R^{-1}(u - v)` and the rows of `A`: `(violation, row, upper side)`.
    pub(super) fn most_violated_x(&mut self, tol: f64) -> (f64, usize, bool) {
        self.recover_x_fixed();
        let mut best = tol;
        let mut br = usize::MAX;
        let mut bup = true;
        if self.fac.grp.on {
            return self.most_violated_grouped(tol);
        }
        for &r in &self.prob.live {
            if self.work.in_ws[r] || self.mask.effz[r] || self.work.waived[r] {
                continue;
            }
            let nr = self.prob.norm[r];
            if nr == 0.0 {
                continue;
            }
            let (lo, hi) = (self.prob.lo[r], self.prob.hi[r]);
            if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
                continue;
            }
            let axs = self.scaled_row(r);
            let vh = axs - self.sc.shi[r];
            if vh > best {
                best = vh;
                br = r;
                bup = true;
            }
            let vl = self.sc.slo[r] - axs;
            if vl > best {
                best = vl;
                br = r;
                bup = false;
            }
        }
        (best, br, bup)
    }

    /// Whether row `br`'s violation on its `bup` side is within the rounding that its
    /// dependence on the working set carries (`sc.t1`: `M_br = -sum_i t1_i M_{W_i}`): at most
    /// [`WAIVE_FACTOR`] times `sum_i |t1_i| (|residual_i| + eps |bound_i|)` plus `eps |bound_br|`,
    /// and at most [`WAIVE_MAX`], in scaled x units at the current point.
    fn within_working_set_error(&mut self, br: usize, bup: bool) -> bool {
        self.recover_x_fixed();
        let side_of = |s: &Self, r: usize, up: bool| if up { s.sc.shi[r] } else { s.sc.slo[r] };
        let sbr = side_of(self, br, bup);
        let viol = if bup {
            self.scaled_row(br) - sbr
        } else {
            sbr - self.scaled_row(br)
        };
        let eps = 4.0 * f64::EPSILON;
        let mut margin = eps * (1.0 + sbr.abs());
        for i in 0..self.work.ws.len() {
            let r = self.work.ws[i];
            let side = side_of(self, r, self.work.up[i]);
            let res = (self.scaled_row(r) - side).abs();
            margin += self.sc.t1[i].abs() * (res + eps * (1.0 + side.abs()));
        }
        viol <= WAIVE_MAX && viol <= WAIVE_FACTOR * margin
    }

    /// Row `r` at the current `x`, divided by its norm (the LDP row in x units).
    fn scaled_row(&self, r: usize) -> f64 {
        let n = self.prob.n;
        let ax = if r < n {
            self.sc.x[r]
        } else {
            let (s0, s1) = (self.prob.a.ptr[r - n], self.prob.a.ptr[r - n + 1]);
            let mut s = 0.0;
            for (v, &i) in self.prob.a.val[s0..s1].iter().zip(&self.prob.a.idx[s0..s1]) {
                s += v * self.sc.x[i];
            }
            s
        };
        ax * self.fac.inv_norm[r]
    }

    /// [`recover_x`](Self::recover_x) with the substituted variables at their fixed values.
    fn recover_x_fixed(&mut self) {
        for &j in &self.mask.masked_list {
            self.sc.u[j] = self.mask.ufix[j];
        }
        self.recover_x();
        for &j in &self.mask.masked_list {
            self.sc.u[j] = 0.0;
        }
    }

    /// x = R^{-1} (u - v): the decoupled variables by their diagonal, the coupled block by a
    /// dense triangular product (the rows of `rinv` in the same order).
    pub(super) fn recover_x(&mut self) {
        let f = &self.fac;
        let (u, v, x) = (&self.sc.u, &self.sc.v, &mut self.sc.x);
        for (((xi, &d), &ui), &vi) in x.iter_mut().zip(&f.rdiag).zip(u).zip(v) {
            *xi = d * (ui - vi);
        }
        let c = f.rcidx.len();
        let w = &mut self.sc.wc;
        for (wq, &j) in w.iter_mut().zip(&f.rcidx) {
            *wq = u[j] - v[j];
        }
        for (p, &i) in f.rcidx.iter().enumerate() {
            let mut s = 0.0;
            for (&r, &wq) in f.rcc[p * c + p..(p + 1) * c].iter().zip(&w[p..]) {
                s += r * wq;
            }
            x[i] = s;
        }
    }
}
