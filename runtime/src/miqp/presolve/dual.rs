//! Reductions by the objective: dual fixing and the binary choice (indicators nothing uses).

use super::*;

impl<'a> Work<'a> {
    /// Objective gradient part of a free variable from the fixed ones: `q_j + sum P_jk v_k`;
    /// `None` when `j` has an off-diagonal `P` entry to a free variable.
    pub(super) fn separable_q(&self, j: usize) -> Option<f64> {
        let mut q = self.p.q[j];
        for &(k, v) in &self.qnbr[self.qstart[j]..self.qstart[j + 1]] {
            match self.fixed[k] {
                Some(x) => q += v * x,
                None => return None,
            }
        }
        Some(q)
    }

    /// Dual fixing over the live rows; returns the number of fixings.
    pub(super) fn dual_fix(&mut self, check: &[bool]) -> usize {
        let mut count = 0;
        for j in 0..self.n {
            if self.fixed[j].is_some() || !(check[j] || self.recheck[j]) {
                continue;
            }
            let Some(q) = self.separable_q(j) else {
                continue;
            };
            let (mut down, mut up) = (false, false);
            for k in self.cols.ptr[j]..self.cols.ptr[j + 1] {
                let r = self.cols.idx[k];
                if !self.alive[r] {
                    continue;
                }
                let a = self.coef(r, j);
                let (has_lo, has_hi) = (self.rlo[r] > -INF, self.rhi[r] < INF);
                if (a > 0.0 && has_hi) || (a < 0.0 && has_lo) {
                    up = true;
                }
                if (a > 0.0 && has_lo) || (a < 0.0 && has_hi) {
                    down = true;
                }
                if up && down {
                    break;
                }
            }
            if up && down {
                continue;
            }
            let d = self.diag[j];
            if d < 0.0 {
                continue;
            }
            let (l, u) = (self.lb[j], self.ub[j]);
            let v = if self.binary[j] {
                let f1 = 0.5 * d + q;
                if !down && f1 >= 0.0 {
                    Some(0.0)
                } else if !up && f1 <= 0.0 {
                    Some(1.0)
                } else {
                    None
                }
            } else if !down && l > -INF && d * l + q >= 0.0 {
                Some(l)
            } else if !up && u < INF && d * u + q <= 0.0 {
                Some(u)
            } else {
                None
            };
            if let Some(v) = v {
                self.fix(j, v);
                self.stats.dual_fixed += 1;
                count += 1;
            }
        }
        count
    }

    /// Binary choice (see `PresolveSettings::binary_choice`); returns the number of binaries
    /// fixed or removed.
    pub(super) fn binary_choice(&mut self, check: &[bool]) -> usize {
        let mut count = 0;
        let mut rows = Vec::new();
        for b in 0..self.n {
            if !self.binary[b] || self.fixed[b].is_some() || !(check[b] || self.recheck[b]) {
                continue;
            }
            let Some(q) = self.separable_q(b) else {
                continue;
            };
            let d = self.diag[b];
            if d < 0.0 {
                continue;
            }
            rows.clear();
            rows.extend(
                self.cols.idx[self.cols.ptr[b]..self.cols.ptr[b + 1]]
                    .iter()
                    .copied()
                    .filter(|&r| self.alive[r]),
            );
            if rows.is_empty() {
                continue;
            }
            let delta = 0.5 * d + q; // f(1) - f(0)
            let cands: &[f64] = if delta > 0.0 {
                &[0.0]
            } else if delta < 0.0 {
                &[1.0]
            } else {
                &[0.0, 1.0]
            };
            if let Some(&v) = cands
                .iter()
                .find(|&&v| rows.iter().all(|&r| self.redundant_with(r, b, v)))
            {
                self.fix(b, v);
                self.stats.dual_fixed += 1;
                count += 1;
                continue;
            }
            let neutral = delta.abs() <= 1e-12 * (1.0 + q.abs() + d.abs());
            if neutral && self.covers(b, &rows) {
                let stored = rows
                    .iter()
                    .map(|&r| {
                        let (st, en) = (self.rows.ptr[r], self.rows.ptr[r + 1]);
                        Row {
                            name: self.p.rows[r].name.clone(),
                            coeffs: (st..en)
                                .map(|k| (self.rows.idx[k], self.rows.val[k]))
                                .collect(),
                            lo: self.rlo[r],
                            hi: self.rhi[r],
                        }
                    })
                    .collect();
                self.indicators.push(Indicator {
                    var: b,
                    rows: stored,
                });
                for &r in &rows {
                    self.kill(r);
                }
                self.fixed[b] = Some(0.0);
                self.lb[b] = 0.0;
                self.ub[b] = 0.0;
                self.plb[b] = 0.0;
                self.pub_[b] = 0.0;
                self.stats.free_indicators += 1;
                count += 1;
            }
        }
        count
    }

    /// Row `r` is redundant over the explicit bounds of its other free variables with the
    /// binary `b` at `v`.
    ///
    /// Uses the activity cached at the row's last processing: variables fixed and bounds
    /// tightened since then only narrow the true range, so the test stays on the safe side.
    pub(super) fn redundant_with(&self, r: usize, b: usize, v: f64) -> bool {
        let a = self.coef(r, b);
        let mut ea = self.ract[r];
        let (lo_c, hi_c) = term(a, 0.0, 1.0);
        ea.min -= lo_c;
        ea.max -= hi_c;
        let cst = self.rcst[r] + a * v;
        let (lo, hi) = (self.rlo[r] - cst, self.rhi[r] - cst);
        let tol = self.s.tol * (1.0 + finite_max(self.rlo[r], self.rhi[r]).max(cst.abs()) + ea.mag);
        let lo_ok = lo == -INF || (ea.min_inf == 0 && ea.min >= lo - tol);
        let hi_ok = hi == INF || (ea.max_inf == 0 && ea.max <= hi + tol);
        lo_ok && hi_ok
    }

    /// The rows of binary `b` are all on one expression `y` of other free variables (up to
    /// scale), and the `y` intervals they allow with `b = 0` and `b = 1` cover the range of `y`
    /// over the explicit bounds (up to `tol` and `indicator_gap`).
    pub(super) fn covers(&self, b: usize, rows: &[usize]) -> bool {
        let free = |r: usize| {
            (self.rows.ptr[r]..self.rows.ptr[r + 1])
                .filter(move |&k| self.rows.idx[k] != b && self.fixed[self.rows.idx[k]].is_none())
        };
        let r0 = rows[0];
        let Some(k0) = free(r0).next() else {
            return false;
        };
        let f0 = self.rows.val[k0];
        // the factors f: free part of r = f * free part of r0
        let mut factors = Vec::with_capacity(rows.len());
        factors.push(1.0);
        for &r in &rows[1..] {
            let mut a = free(r0);
            let mut c = free(r);
            let mut f = 0.0;
            loop {
                match (a.next(), c.next()) {
                    (None, None) => break,
                    (Some(x), Some(y)) => {
                        if self.rows.idx[x] != self.rows.idx[y] {
                            return false;
                        }
                        let t = self.rows.val[y] / self.rows.val[x];
                        if f == 0.0 {
                            f = t;
                        } else if (t - f).abs() > 1e-12 * f.abs() {
                            return false;
                        }
                    }
                    _ => return false,
                }
            }
            factors.push(f);
        }
        // range of y = (free part of r0) / f0
        let mut ea = Act::default();
        for k in free(r0) {
            ea.add(
                self.rows.val[k] / f0,
                self.lb[self.rows.idx[k]],
                self.ub[self.rows.idx[k]],
            );
        }
        let ymin = if ea.min_inf == 0 { ea.min } else { -INF };
        let ymax = if ea.max_inf == 0 { ea.max } else { INF };
        let mut iv = [(-INF, INF); 2];
        let mut gap = INF;
        for (&r, &f) in rows.iter().zip(&factors) {
            // row r: lo <= (f f0) y + beta b + cst <= hi
            let g = f * f0;
            let beta = self.coef(r, b);
            let cst = self.row_constant(r);
            let scale = 1.0 + finite_max(self.rlo[r], self.rhi[r]).max(cst.abs());
            gap = gap.min((self.s.tol * scale + self.s.indicator_gap) / g.abs());
            for v in 0..2 {
                let lo = self.rlo[r] - cst - beta * v as f64;
                let hi = self.rhi[r] - cst - beta * v as f64;
                let (l, u) = if g > 0.0 {
                    (lo / g, hi / g)
                } else {
                    (hi / g, lo / g)
                };
                let l = if l.is_nan() { -INF } else { l };
                let u = if u.is_nan() { INF } else { u };
                iv[v].0 = iv[v].0.max(l);
                iv[v].1 = iv[v].1.min(u);
            }
        }
        // walk the nonempty pieces in order of their lower ends
        let mut pieces: Vec<(f64, f64)> = iv.iter().copied().filter(|p| p.0 <= p.1 + gap).collect();
        pieces.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut cur = ymin;
        for (l, u) in pieces {
            if l > cur + gap {
                return false;
            }
            cur = cur.max(u);
        }
        cur >= ymax - gap
    }
}
