//! The presolve loop: set-up, bounds, the row work list, propagation and substitution.

use super::*;

impl<'a> Work<'a> {
    pub(super) fn new(p: &'a Miqp, s: &'a PresolveSettings) -> Self {
        let n = p.n();
        let m = p.m();
        let binary: Vec<bool> = p.vars.iter().map(|v| v.binary).collect();
        let (lb, ub) = p.var_bounds();
        // rows, merged
        let nnz: usize = p.rows.iter().map(|r| r.coeffs.len()).sum();
        let mut rows = Csr::default();
        rows.idx.reserve(nnz);
        rows.val.reserve(nnz);
        rows.clear();
        let mut tmp: Vec<(usize, f64)> = Vec::new();
        for row in &p.rows {
            let sorted = row.coeffs.windows(2).all(|w| w[0].0 < w[1].0);
            let c: &[(usize, f64)] = if sorted {
                &row.coeffs
            } else {
                crate::miqp::merge_coeffs(&row.coeffs, &mut tmp);
                &tmp
            };
            for &(j, v) in c {
                if v != 0.0 {
                    rows.push(j, v);
                }
            }
            rows.end_row();
        }
        // columns (the rows of each variable, increasing, with the coefficient)
        let mut cols = Csr {
            ptr: vec![0usize; n + 1],
            idx: vec![0usize; rows.nnz()],
            val: vec![0.0; rows.nnz()],
        };
        for &j in &rows.idx {
            cols.ptr[j + 1] += 1;
        }
        for j in 0..n {
            cols.ptr[j + 1] += cols.ptr[j];
        }
        let mut fill = cols.ptr.clone();
        for r in 0..m {
            let (idx, val) = rows.row(r);
            for (&j, &v) in idx.iter().zip(val) {
                cols.idx[fill[j]] = r;
                cols.val[fill[j]] = v;
                fill[j] += 1;
            }
        }
        // quadratic adjacency
        let mut diag = vec![0.0; n];
        let mut qcount = vec![0usize; n + 1];
        for (&(i, j), &v) in &p.quad {
            if v == 0.0 {
                continue;
            }
            if i == j {
                diag[i] += v;
            } else {
                qcount[i + 1] += 1;
                qcount[j + 1] += 1;
            }
        }
        for j in 0..n {
            qcount[j + 1] += qcount[j];
        }
        let qstart = qcount.clone();
        let mut qfill = qcount;
        let mut qnbr = vec![(0usize, 0.0); qstart[n]];
        for (&(i, j), &v) in &p.quad {
            if v != 0.0 && i != j {
                qnbr[qfill[i]] = (j, v);
                qfill[i] += 1;
                qnbr[qfill[j]] = (i, v);
                qfill[j] += 1;
            }
        }
        Work {
            p,
            s,
            n,
            binary,
            plb: lb.clone(),
            pub_: ub.clone(),
            lb,
            ub,
            fixed: vec![None; n],
            rows,
            rlo: p.rows.iter().map(|r| r.lo).collect(),
            rhi: p.rows.iter().map(|r| r.hi).collect(),
            alive: vec![true; m],
            cols,
            diag,
            qstart,
            qnbr,
            queue: (0..m).collect(),
            inq: vec![true; m],
            indicators: Vec::new(),
            ract: vec![Act::default(); m],
            rcst: vec![0.0; m],
            recheck: vec![true; n],
            stats: PresolveStats::default(),
            row_index: (0..m).collect(),
        }
    }

    pub(super) fn var_name(&self, j: usize) -> VarRef {
        VarRef {
            name: self.p.vars[j].name.clone(),
            index: j,
        }
    }

    pub(super) fn row_name(&self, r: usize) -> RowRef {
        RowRef {
            name: self.p.rows[r].name.clone(),
            index: self.row_index[r],
        }
    }

    pub(super) fn touch(&mut self, j: usize) {
        for k in self.cols.ptr[j]..self.cols.ptr[j + 1] {
            let r = self.cols.idx[k];
            if self.alive[r] && !self.inq[r] {
                self.inq[r] = true;
                self.queue.push(r);
            }
        }
    }

    pub(super) fn fix(&mut self, j: usize, v: f64) {
        if self.fixed[j].is_some() {
            return;
        }
        self.fixed[j] = Some(v);
        for k in self.qstart[j]..self.qstart[j + 1] {
            self.recheck[self.qnbr[k].0] = true;
        }
        self.lb[j] = v;
        self.ub[j] = v;
        self.plb[j] = v;
        self.pub_[j] = v;
        if self.binary[j] {
            self.stats.fixed_binaries += 1;
        } else {
            self.stats.fixed_continuous += 1;
        }
        self.touch(j);
    }

    /// Intersect the explicit (and propagation) bounds of `j` with `[nl, nu]` (exact: from the
    /// variable's own bounds or a singleton row); `slack` is the tolerance in `x_j` units.
    pub(super) fn set_bounds(
        &mut self,
        j: usize,
        nl: f64,
        nu: f64,
        slack: f64,
    ) -> Result<(), Infeasibility> {
        if self.fixed[j].is_some() {
            let v = self.lb[j];
            if v < nl - slack || v > nu + slack {
                return Err(Infeasibility::FixedOutside {
                    var: self.var_name(j),
                    value: v,
                    lo: nl,
                    hi: nu,
                });
            }
            return Ok(());
        }
        if self.binary[j] {
            let can0 = nl <= slack && nu >= -slack && self.lb[j] <= 0.0;
            let can1 = nl <= 1.0 + slack && nu >= 1.0 - slack && self.ub[j] >= 1.0;
            match (can0, can1) {
                (true, true) => {}
                (true, false) => self.fix(j, 0.0),
                (false, true) => self.fix(j, 1.0),
                (false, false) => {
                    return Err(Infeasibility::BinaryExcluded {
                        var: self.var_name(j),
                        lo: nl,
                        hi: nu,
                    })
                }
            }
            return Ok(());
        }
        let (ol, ou) = (self.lb[j], self.ub[j]);
        let l = ol.max(nl);
        let u = ou.min(nu);
        let scale = 1.0 + finite_max(l, u);
        if l > u {
            if l - u > slack.max(self.s.tol * scale) {
                return Err(Infeasibility::CrossingBounds {
                    var: self.var_name(j),
                    lo: l,
                    hi: u,
                });
            }
            self.fix(j, 0.5 * l + 0.5 * u);
            return Ok(());
        }
        if u - l <= self.s.tol * scale {
            self.fix(j, if l == u { l } else { 0.5 * l + 0.5 * u });
            return Ok(());
        }
        if l != ol || u != ou {
            self.lb[j] = l;
            self.ub[j] = u;
            self.stats.tightened_bounds += 1;
            self.plb[j] = self.plb[j].max(l);
            self.pub_[j] = self.pub_[j].min(u);
            if self.plb[j] > self.pub_[j] {
                // the propagation bounds carry margins: crossing by more than them is real
                let (a, b) = (self.plb[j], self.pub_[j]);
                if a - b > slack.max(self.s.tol * scale) {
                    return Err(Infeasibility::ImpliedBounds {
                        var: self.var_name(j),
                        lo: a,
                        hi: b,
                    });
                }
                self.plb[j] = l;
                self.pub_[j] = u;
            }
            self.touch(j);
        }
        Ok(())
    }

    /// Initial fixings from the variable bounds.
    pub(super) fn init_bounds(&mut self) -> Result<(), Infeasibility> {
        for j in 0..self.n {
            let (l, u) = (self.lb[j], self.ub[j]);
            if self.binary[j] {
                let tol = self.s.tol;
                let l = if l > tol { 1.0 } else { 0.0 };
                let u = if u < 1.0 - tol { 0.0 } else { 1.0 };
                if l > u {
                    return Err(Infeasibility::BinaryBounds {
                        var: self.var_name(j),
                        lo: self.p.vars[j].lb,
                        hi: self.p.vars[j].ub,
                    });
                }
                self.lb[j] = l;
                self.ub[j] = u;
                self.plb[j] = l;
                self.pub_[j] = u;
                if l == u {
                    self.fix(j, l);
                }
            } else {
                let scale = 1.0 + finite_max(l, u);
                if l > u + self.s.tol * scale {
                    return Err(Infeasibility::Bounds {
                        var: self.var_name(j),
                        lo: l,
                        hi: u,
                    });
                }
                if u - l <= self.s.tol * scale {
                    self.fix(j, if l == u { l } else { 0.5 * l + 0.5 * u });
                }
            }
        }
        Ok(())
    }

    pub(super) fn run(&mut self) -> Result<(), Infeasibility> {
        self.init_bounds()?;
        let mut dual_passes = 0;
        let mut duplicates_done = !self.s.duplicate_rows;
        loop {
            if self.queue.is_empty() {
                // at a fixpoint of propagation: merge duplicates (once), then dual fixing
                if !duplicates_done {
                    duplicates_done = true;
                    self.merge_duplicates()?;
                }
                if self.queue.is_empty() && dual_passes < self.s.max_rounds {
                    dual_passes += 1;
                    let check = std::mem::replace(&mut self.recheck, vec![false; self.n]);
                    if self.s.dual_fixing {
                        self.dual_fix(&check);
                    }
                    if self.queue.is_empty() && self.s.binary_choice {
                        self.binary_choice(&check);
                    } else {
                        // binary choice still has to look at these
                        for (r, c) in self.recheck.iter_mut().zip(&check) {
                            *r |= *c;
                        }
                    }
                }
                if self.queue.is_empty() {
                    break;
                }
            }
            if self.stats.rounds >= self.s.max_rounds {
                break;
            }
            self.stats.rounds += 1;
            let mut batch = std::mem::take(&mut self.queue);
            if !batch.is_sorted() {
                batch.sort_unstable();
            }
            // a row stays marked until processed: changes before then are seen this sweep
            for &r in &batch {
                self.inq[r] = false;
                if self.alive[r] {
                    self.process_row(r, true)?;
                }
            }
            batch.clear();
            if self.queue.is_empty() {
                // reuse the allocation
                std::mem::swap(&mut self.queue, &mut batch);
            }
        }
        // rows changed after their last sweep (rounds exhausted): check them with the final
        // fixings (no new bounds); every other live row is up to date
        let pending = std::mem::take(&mut self.queue);
        for &r in &pending {
            self.inq[r] = false;
            if self.alive[r] {
                self.process_row(r, false)?;
            }
        }
        if self.s.remove_isolated {
            self.remove_isolated();
        }
        Ok(())
    }

    /// Check a row against the current bounds; drop redundant sides; with `reduce`, also turn
    /// a singleton into a bound and propagate bounds.
    pub(super) fn process_row(&mut self, r: usize, reduce: bool) -> Result<(), Infeasibility> {
        let (st, en) = (self.rows.ptr[r], self.rows.ptr[r + 1]);
        let mut cst = 0.0;
        let mut nfree = 0usize;
        let mut last = (0usize, 0.0);
        let mut pa = Act::default();
        let mut ea = Act::default();
        // with implied bounds written, the explicit and propagation bounds are the same
        let same_bounds = self.s.write_implied_bounds;
        for k in st..en {
            let (j, a) = (self.rows.idx[k], self.rows.val[k]);
            if let Some(v) = self.fixed[j] {
                cst += a * v;
                continue;
            }
            nfree += 1;
            last = (j, a);
            pa.add(a, self.plb[j], self.pub_[j]);
            if !same_bounds {
                ea.add(a, self.lb[j], self.ub[j]);
            }
        }
        if same_bounds {
            ea = pa;
        }
        self.ract[r] = ea;
        self.rcst[r] = cst;
        let lo = self.rlo[r] - cst;
        let hi = self.rhi[r] - cst;
        let bscale = |b: f64| if b.is_finite() { b.abs() } else { 0.0 };
        let scale = 1.0 + bscale(self.rlo[r]).max(bscale(self.rhi[r])).max(cst.abs());
        let tol = self.s.tol * scale;
        if self.rlo[r] > self.rhi[r] + tol {
            return Err(Infeasibility::RowBounds {
                row: self.row_name(r),
                lo: self.rlo[r],
                hi: self.rhi[r],
            });
        }
        if nfree == 0 {
            if lo > tol || hi < -tol {
                return Err(Infeasibility::ConstantActivity {
                    row: self.row_name(r),
                    activity: cst,
                    lo: self.rlo[r],
                    hi: self.rhi[r],
                });
            }
            self.kill(r);
            return Ok(());
        }
        // infeasibility over the propagation bounds
        let ptol = tol + self.s.tol * pa.mag;
        if pa.min_exceeds(hi, ptol) {
            return Err(Infeasibility::MinActivity {
                row: self.row_name(r),
                activity: pa.min + cst,
                hi: self.rhi[r],
            });
        }
        if pa.max_below(lo, ptol) {
            return Err(Infeasibility::MaxActivity {
                row: self.row_name(r),
                activity: pa.max + cst,
                lo: self.rlo[r],
            });
        }
        // redundant sides over the explicit bounds
        let drop_lo = lo > -INF && ea.min_inf == 0 && ea.min >= lo - tol;
        let drop_hi = hi < INF && ea.max_inf == 0 && ea.max <= hi + tol;
        let lo_open = lo == -INF || drop_lo;
        let hi_open = hi == INF || drop_hi;
        if lo_open && hi_open {
            self.kill(r);
            return Ok(());
        }
        if drop_lo || drop_hi {
            self.stats.dropped_sides += 1;
            if drop_lo {
                self.rlo[r] = -INF;
            }
            if drop_hi {
                self.rhi[r] = INF;
            }
        }
        if !reduce {
            return Ok(());
        }
        self.mark_row(r);
        let lo = self.rlo[r] - cst;
        let hi = self.rhi[r] - cst;
        if nfree == 1 {
            let (j, a) = last;
            let (nl, nu) = if a > 0.0 {
                (lo / a, hi / a)
            } else {
                (hi / a, lo / a)
            };
            let nl = if nl.is_nan() { -INF } else { nl };
            let nu = if nu.is_nan() { INF } else { nu };
            if nl == INF || nu == -INF {
                // the bound overflows (a tiny coefficient): no finite value can carry it, so
                // the row stays for the branch-and-bound to judge
                return Ok(());
            }
            self.kill(r);
            self.stats.singleton_rows += 1;
            return self.set_bounds(j, nl, nu, tol / a.abs());
        }
        self.propagate_row(r, st, en, lo, hi, &pa, tol)
    }

    pub(super) fn kill(&mut self, r: usize) {
        if self.alive[r] {
            self.alive[r] = false;
            self.stats.removed_rows += 1;
            self.mark_row(r);
        }
    }

    pub(super) fn mark_row(&mut self, r: usize) {
        for k in self.rows.ptr[r]..self.rows.ptr[r + 1] {
            self.recheck[self.rows.idx[k]] = true;
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn propagate_row(
        &mut self,
        r: usize,
        st: usize,
        en: usize,
        lo: f64,
        hi: f64,
        pa: &Act,
        tol: f64,
    ) -> Result<(), Infeasibility> {
        let (use_lo, use_hi) = pa.usable_sides(lo, hi);
        if !use_hi && !use_lo {
            return Ok(());
        }
        // quick exit: no term's range exceeds the slack of either side
        let slack_hi = if use_hi && pa.min_inf == 0 {
            hi - pa.min
        } else if use_hi {
            -INF
        } else {
            INF
        };
        let slack_lo = if use_lo && pa.max_inf == 0 {
            pa.max - lo
        } else if use_lo {
            -INF
        } else {
            INF
        };
        let slack = slack_hi.min(slack_lo);
        let rtol = tol + self.s.tol * pa.mag;
        for k in st..en {
            let (j, a) = (self.rows.idx[k], self.rows.val[k]);
            if self.fixed[j].is_some() {
                continue;
            }
            let (l, u) = (self.plb[j], self.pub_[j]);
            let (lo_c, hi_c) = term(a, l, u);
            if hi_c - lo_c <= slack {
                continue;
            }
            let (nl, nu) = pa.implied_bounds(a, (lo_c, hi_c), (lo, hi), (use_lo, use_hi));
            let xtol = rtol / a.abs();
            if self.binary[j] {
                match binary_implication(nl, nu, xtol.max(self.s.tol)) {
                    BinaryImplication::Neither => {
                        return Err(Infeasibility::RowExcludesBinary {
                            row: self.row_name(r),
                            var: self.var_name(j),
                        })
                    }
                    BinaryImplication::Zero => self.fix(j, 0.0),
                    BinaryImplication::One => self.fix(j, 1.0),
                    BinaryImplication::Free => {}
                }
                continue;
            }
            let margin = |b: f64| xtol + self.s.bound_margin * (1.0 + b.abs());
            let range = u - l;
            let thr = |b: f64| {
                if range.is_finite() {
                    self.s.min_tightening * range
                } else {
                    self.s.min_tightening * (1.0 + b.abs())
                }
            };
            let mut changed = false;
            let mut newl = l;
            let mut newu = u;
            if nl.is_finite() {
                let c = nl - margin(nl);
                if c > l + thr(l) || (l == -INF && c > -INF) {
                    newl = c;
                    changed = true;
                }
            }
            if nu.is_finite() {
                let c = nu + margin(nu);
                if c < u - thr(u) || (u == INF && c < INF) {
                    newu = c;
                    changed = true;
                }
            }
            if !changed {
                continue;
            }
            if newl > newu {
                return Err(Infeasibility::RowImpliedBounds {
                    row: self.row_name(r),
                    var: self.var_name(j),
                    lo: nl,
                    hi: nu,
                });
            }
            self.plb[j] = newl;
            self.pub_[j] = newu;
            self.stats.tightened_bounds += 1;
            if self.s.write_implied_bounds {
                self.lb[j] = self.lb[j].max(newl);
                self.ub[j] = self.ub[j].min(newu);
            }
            self.touch(j);
        }
        Ok(())
    }
}
