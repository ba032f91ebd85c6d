//! The `L D L' = M_W M_W'` factorization of the working set: appends by a forward solve,
//! removals by a rank-one update (Gill, Golub, Murray, Saunders 1974, method C1), refactorization.

use super::*;

/// Incremental updates of the cached `M v` (`update_v_decoupled`) between two full
/// computations.
const MV_UPDATES: usize = 64;

impl ActiveSetSolver {
    /// Dimension of the LDP after substitution: a working set never holds more rows (a further
    /// row is dependent, whatever its rounded pivot says).
    #[inline]
    pub(super) fn dim(&self) -> usize {
        self.prob.n - self.mask.masked_list.len()
    }

    /// Sparse dot product of M row `r` with the dense vector `y`.
    #[inline]
    pub(super) fn mdot(&self, r: usize, y: &[f64]) -> f64 {
        if !self.fac.mdense.is_empty() {
            let n = self.prob.n;
            return dot(&self.fac.mdense[r * n..(r + 1) * n], y);
        }
        let (s0, s1) = (self.fac.mrows.ptr[r], self.fac.mrows.ptr[r + 1]);
        let mut s = 0.0;
        for t in s0..s1 {
            s += self.fac.mrows.val[t] * y[self.fac.mrows.idx[t]];
        }
        s
    }

    /// v = R^{-T} fk and the scaled bounds d.
    pub(super) fn refresh_d(&mut self) {
        let n = self.prob.n;
        if self.fac.prox == 0.0 {
            self.sc.fk.copy_from_slice(&self.prob.f);
        }
        if (!self.sc.mv_valid || self.sc.fk_cached != self.sc.fk) && !self.update_v_decoupled() {
            // v = R^{-T} fk, by the rows of R^{-1}
            self.sc.v.iter_mut().for_each(|v| *v = 0.0);
            for i in 0..n {
                let fi = self.sc.fk[i];
                if fi != 0.0 {
                    for t in self.fac.rinv.ptr[i]..self.fac.rinv.ptr[i + 1] {
                        self.sc.v[self.fac.rinv.idx[t]] += self.fac.rinv.val[t] * fi;
                    }
                }
            }
            for t in 0..self.prob.live.len() {
                let r = self.prob.live[t];
                self.sc.mv[r] = self.mdot(r, &self.sc.v);
            }
            self.sc.fk_cached.copy_from_slice(&self.sc.fk);
            self.sc.mv_valid = true;
            self.sc.mv_updates = 0;
        }
        // the scaled bounds of the rows whose bounds changed (all rows after a load)
        let rows = if self.prob.changed_all {
            &self.prob.live
        } else {
            &self.prob.changed
        };
        for &r in rows {
            if self.prob.norm[r] == 0.0 {
                continue;
            }
            let inv = self.fac.inv_norm[r];
            self.sc.slo[r] = self.prob.lo[r] * inv;
            self.sc.shi[r] = self.prob.hi[r] * inv;
        }
        for &r in &self.prob.live {
            if self.prob.norm[r] == 0.0 {
                self.sc.dlo[r] = f64::NEG_INFINITY;
                self.sc.dhi[r] = f64::INFINITY;
                continue;
            }
            let mv = self.sc.mv[r];
            self.sc.dlo[r] = self.sc.slo[r] + mv;
            self.sc.dhi[r] = self.sc.shi[r] + mv;
        }
    }

    /// `v` and `M v` after a change of `fk` on decoupled variables only (the re-centered
    /// binaries of a branch-and-bound node): `v_j = R^{-1}_jj fk_j`, and each row's `M v`
    /// moves by its column-`j` entry times the change. False, changing nothing, when `M v` is
    /// not valid, a coupled entry changed, after [`MV_UPDATES`] updates (their rounding
    /// stays that of a few sums), or in proximal iterations (every entry changes there).
    fn update_v_decoupled(&mut self) -> bool {
        if !self.sc.mv_valid || self.sc.mv_updates >= MV_UPDATES || self.fac.prox > 0.0 {
            return false;
        }
        let n = self.prob.n;
        if (0..n).any(|j| self.fac.coupled[j] && self.sc.fk[j] != self.sc.fk_cached[j]) {
            return false;
        }
        for j in 0..n {
            let fj = self.sc.fk[j];
            if fj.to_bits() == self.sc.fk_cached[j].to_bits() {
                continue;
            }
            // a decoupled variable's row of R^{-1} is its diagonal entry alone
            let vj = self.fac.rinv.val[self.fac.rinv.ptr[j]] * fj;
            let dv = vj - self.sc.v[j];
            self.sc.v[j] = vj;
            self.sc.fk_cached[j] = fj;
            for t in self.fac.mcols.ptr[j]..self.fac.mcols.ptr[j + 1] {
                self.sc.mv[self.fac.mcols.idx[t]] += self.fac.mcols.val[t] * dv;
            }
        }
        self.sc.mv_updates += 1;
        true
    }

    /// Compute the new L row (into t1, length k) and pivot for appending `row`.
    pub(super) fn ldl_candidate(&mut self, row: usize) -> f64 {
        let k = self.work.ws.len();
        let ln = self.prob.n + 1;
        let mut dk = 0.0;
        if self.fac.grp.on {
            // coupled parts by the Gram matrix of the directions, decoupled entries by a
            // scatter of the new row
            let gr = &self.fac.grp;
            let (s0, s1) = (gr.dent.ptr[row], gr.dent.ptr[row + 1]);
            for t in s0..s1 {
                let j = gr.dent.idx[t];
                if !self.mask.masked[j] {
                    self.sc.w[j] = gr.dent.val[t];
                    dk += gr.dent.val[t] * gr.dent.val[t];
                }
            }
            let g = gr.grp[row];
            // the new row's Gram row (none without a coupled part)
            let grow = (g != NONE).then(|| &gr.gram[g as usize * gr.g..(g as usize + 1) * gr.g]);
            let sr = gr.sm[row];
            if let Some(grow) = grow {
                dk += sr * sr * grow[g as usize];
            }
            for i in 0..k {
                let wi = self.work.ws[i];
                let gi = gr.grp[wi];
                let mut s = match grow {
                    Some(grow) if gi != NONE => sr * gr.sm[wi] * grow[gi as usize],
                    _ => 0.0,
                };
                for t in gr.dent.ptr[wi]..gr.dent.ptr[wi + 1] {
                    s += gr.dent.val[t] * self.sc.w[gr.dent.idx[t]];
                }
                self.sc.t1[i] = s;
            }
            for t in s0..s1 {
                self.sc.w[gr.dent.idx[t]] = 0.0;
            }
        } else {
            let (s0, s1) = (self.fac.mrows.ptr[row], self.fac.mrows.ptr[row + 1]);
            for t in s0..s1 {
                let j = self.fac.mrows.idx[t];
                if !self.mask.masked[j] {
                    self.sc.w[j] = self.fac.mrows.val[t];
                    dk += self.fac.mrows.val[t] * self.fac.mrows.val[t];
                }
            }
            // the products with the working set by its rows, or by the new row's columns
            // where those are shorter (an LP's bound rows against a vertex's working set)
            let by_cols = self.fac.mdense.is_empty() && {
                let col_cost: usize = (s0..s1)
                    .map(|t| self.fac.mrows.idx[t])
                    .filter(|&j| !self.mask.masked[j])
                    .map(|j| self.fac.mcols.ptr[j + 1] - self.fac.mcols.ptr[j])
                    .sum();
                let row_cost: usize = self
                    .work
                    .ws
                    .iter()
                    .map(|&r| self.fac.nnz_row[r] as usize)
                    .sum();
                2 * col_cost < row_cost
            };
            if by_cols {
                for t in s0..s1 {
                    let j = self.fac.mrows.idx[t];
                    if self.mask.masked[j] {
                        continue;
                    }
                    let a = self.fac.mrows.val[t];
                    for q in self.fac.mcols.ptr[j]..self.fac.mcols.ptr[j + 1] {
                        self.sc.racc[self.fac.mcols.idx[q]] += a * self.fac.mcols.val[q];
                    }
                }
                for i in 0..k {
                    self.sc.t1[i] = self.sc.racc[self.work.ws[i]];
                }
                for t in s0..s1 {
                    let j = self.fac.mrows.idx[t];
                    for q in self.fac.mcols.ptr[j]..self.fac.mcols.ptr[j + 1] {
                        self.sc.racc[self.fac.mcols.idx[q]] = 0.0;
                    }
                }
            } else {
                for i in 0..k {
                    let wi = self.work.ws[i];
                    self.sc.t1[i] = self.mdot(wi, &self.sc.w);
                }
            }
            for t in s0..s1 {
                self.sc.w[self.fac.mrows.idx[t]] = 0.0;
            }
        }
        // forward solve L y = l (in place), then y ./ D; y is zero before l's first nonzero
        // (a sparse row against a large working set: the bounds of an LP's vertex)
        let p = self.sc.t1[..k].iter().position(|&v| v != 0.0).unwrap_or(k);
        for i in p..k {
            let s = self.sc.t1[i] - dot(&self.work.l[i * ln + p..i * ln + i], &self.sc.t1[p..i]);
            self.sc.t1[i] = s;
        }
        for i in 0..k {
            let y = self.sc.t1[i];
            let li = y / self.work.d[i];
            dk -= y * li;
            self.sc.t2[i] = li;
        }
        dk
    }

    /// Append `row` with pivot `dk` using the L row in t2.
    pub(super) fn ldl_append(&mut self, row: usize, upper: bool, dk: f64, lam: f64) {
        let k = self.work.ws.len();
        let ln = self.prob.n + 1;
        for i in 0..k {
            self.work.l[k * ln + i] = self.sc.t2[i];
        }
        self.work.l[k * ln + k] = 1.0;
        self.work.d[k] = dk;
        self.work.ws.push(row);
        self.work.up.push(upper);
        self.work.immut.push(self.prob.lo[row] == self.prob.hi[row]);
        self.work.lam.push(lam);
        self.work.in_ws[row] = true;
    }

    /// Install a row at set-up time (skip when dependent). Returns whether installed.
    pub(super) fn try_install(&mut self, row: usize, upper: bool) -> bool {
        if self.work.ws.len() >= self.dim() {
            return false;
        }
        let dk = self.ldl_candidate(row);
        if dk > self.settings.sing_tol {
            let lam = if self.prob.lo[row] == self.prob.hi[row] {
                0.0
            } else if upper {
                1.0
            } else {
                -1.0
            };
            self.ldl_append(row, upper, dk, lam);
            true
        } else {
            false
        }
    }

    /// Remove the working-set member at position `p` (rank-one update of the trailing block).
    pub(super) fn ldl_remove(&mut self, p: usize) {
        self.work.y_valid = self.work.y_valid.min(p);
        let k = self.work.ws.len();
        let ln = self.prob.n + 1;
        let t = k - 1 - p;
        for ii in 0..t {
            self.sc.t1[ii] = self.work.l[(p + 1 + ii) * ln + p];
        }
        let mut alpha = self.work.d[p];
        for i in p + 1..k {
            for j in 0..p {
                self.work.l[(i - 1) * ln + j] = self.work.l[i * ln + j];
            }
            for j in p + 1..i {
                self.work.l[(i - 1) * ln + j - 1] = self.work.l[i * ln + j];
            }
            self.work.l[(i - 1) * ln + i - 1] = 1.0;
            self.work.d[i - 1] = self.work.d[i];
        }
        for ii in 0..t {
            let i = p + ii;
            let pv = self.sc.t1[ii];
            let dnew = self.work.d[i] + alpha * pv * pv;
            let beta = pv * alpha / dnew;
            alpha = self.work.d[i] * alpha / dnew;
            self.work.d[i] = dnew;
            for rr in ii + 1..t {
                let r = p + rr;
                self.sc.t1[rr] -= pv * self.work.l[r * ln + i];
                self.work.l[r * ln + i] += beta * self.sc.t1[rr];
            }
        }
        let row = self.work.ws.remove(p);
        self.work.in_ws[row] = false;
        self.work.up.remove(p);
        self.work.immut.remove(p);
        self.work.lam.remove(p);
    }

    /// Constrained stationary point: L D L' lam* = -d_W.
    pub(super) fn csp(&mut self) {
        let k = self.work.ws.len();
        let ln = self.prob.n + 1;
        // forward solve L y = -d_W, cached: appends keep the leading entries, a removal at p
        // invalidates from p, a new solve (new bounds) all of them
        for i in self.work.y_valid.min(k)..k {
            let r = self.work.ws[i];
            let di = if self.work.up[i] {
                self.sc.dhi[r]
            } else {
                self.sc.dlo[r]
            };
            self.work.ycache[i] =
                -di - dot(&self.work.l[i * ln..i * ln + i], &self.work.ycache[..i]);
        }
        self.work.y_valid = k;
        for i in 0..k {
            self.sc.lam_star[i] = self.work.ycache[i] / self.work.d[i];
        }
        // L' lam = y by rows of L (L is stored by rows: a column sweep would stride through
        // memory)
        for i in (1..k).rev() {
            let li = self.sc.lam_star[i];
            if li != 0.0 {
                let row = &self.work.l[i * ln..i * ln + i];
                for (t, &lij) in self.sc.lam_star[..i].iter_mut().zip(row) {
                    *t -= lij * li;
                }
            }
        }
    }

    /// Recompute L D of the working set from scratch (in its current order), dropping members
    /// that turn out dependent.
    pub(super) fn refactor(&mut self) {
        self.work.y_valid = 0;
        self.work.last_refactor = self.sc.iterations;
        let ws = std::mem::take(&mut self.work.ws);
        let up = std::mem::take(&mut self.work.up);
        let immut = std::mem::take(&mut self.work.immut);
        let lam = std::mem::take(&mut self.work.lam);
        for &r in &ws {
            self.work.in_ws[r] = false;
        }
        for i in 0..ws.len() {
            if self.mask.effz[ws[i]] || (ws[i] < self.prob.n && self.mask.masked[ws[i]]) {
                continue;
            }
            let dk = self.ldl_candidate(ws[i]);
            if dk > self.settings.sing_tol && self.work.ws.len() < self.dim() {
                self.ldl_append(ws[i], up[i], dk, lam[i]);
                let last = self.work.immut.len() - 1;
                self.work.immut[last] = immut[i];
            }
        }
    }
}
