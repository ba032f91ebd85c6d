//! The `L D L' = M_W M_W'` factorization of the working set: appends by a forward solve,
//! removals by a rank-one update (Gill, Golub, Murray, Saunders 1974, method C1), refactorization.

use super::*;

impl ActiveSetSolver {
    /// Dimension of the LDP after substitution: a working set never holds more rows (a further
    /// row is dependent, whatever its rounded pivot says).
    #[inline]
    pub(super) fn dim(&self) -> usize {
        self.n - self.masked_list.len()
    }

    /// Sparse dot product of M row `r` with the dense vector `y`.
    #[inline]
    pub(super) fn mdot(&self, r: usize, y: &[f64]) -> f64 {
        if !self.mdense.is_empty() {
            let n = self.n;
            return dot(&self.mdense[r * n..(r + 1) * n], y);
        }
        let (s0, s1) = (self.mp[r], self.mp[r + 1]);
        let mut s = 0.0;
        for t in s0..s1 {
            s += self.mx[t] * y[self.mi[t]];
        }
        s
    }

    /// v = R^{-T} fk and the scaled bounds d.
    pub(super) fn refresh_d(&mut self) {
        let n = self.n;
        if self.prox == 0.0 {
            self.fk.copy_from_slice(&self.f);
        }
        if !self.mv_valid || self.fk_cached != self.fk {
            // v = R^{-T} fk, by the rows of R^{-1}
            self.v.iter_mut().for_each(|v| *v = 0.0);
            for i in 0..n {
                let fi = self.fk[i];
                if fi != 0.0 {
                    for t in self.rp[i]..self.rp[i + 1] {
                        self.v[self.ri[t]] += self.rx[t] * fi;
                    }
                }
            }
            for r in 0..n + self.m {
                self.mv[r] = self.mdot(r, &self.v);
            }
            self.fk_cached.copy_from_slice(&self.fk);
            self.mv_valid = true;
        }
        for r in 0..n + self.m {
            let nr = self.norm[r];
            if nr == 0.0 {
                self.dlo[r] = f64::NEG_INFINITY;
                self.dhi[r] = f64::INFINITY;
                continue;
            }
            let mv = self.mv[r];
            let inv = 1.0 / nr;
            self.slo[r] = self.lo[r] * inv;
            self.shi[r] = self.hi[r] * inv;
            self.dlo[r] = self.slo[r] + mv;
            self.dhi[r] = self.shi[r] + mv;
        }
    }

    /// Compute the new L row (into t1, length k) and pivot for appending `row`.
    pub(super) fn ldl_candidate(&mut self, row: usize) -> f64 {
        let k = self.ws.len();
        let ln = self.n + 1;
        let mut dk = 0.0;
        if self.grp.on {
            // coupled parts by the Gram matrix of the directions, decoupled entries by a
            // scatter of the new row
            let gr = &self.grp;
            let (s0, s1) = (gr.dp[row], gr.dp[row + 1]);
            for t in s0..s1 {
                let j = gr.di[t];
                if !self.masked[j] {
                    self.w[j] = gr.dx[t];
                    dk += gr.dx[t] * gr.dx[t];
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
                let wi = self.ws[i];
                let gi = gr.grp[wi];
                let mut s = match grow {
                    Some(grow) if gi != NONE => sr * gr.sm[wi] * grow[gi as usize],
                    _ => 0.0,
                };
                for t in gr.dp[wi]..gr.dp[wi + 1] {
                    s += gr.dx[t] * self.w[gr.di[t]];
                }
                self.t1[i] = s;
            }
            for t in s0..s1 {
                self.w[gr.di[t]] = 0.0;
            }
        } else {
            let (s0, s1) = (self.mp[row], self.mp[row + 1]);
            for t in s0..s1 {
                let j = self.mi[t];
                if !self.masked[j] {
                    self.w[j] = self.mx[t];
                    dk += self.mx[t] * self.mx[t];
                }
            }
            for i in 0..k {
                let wi = self.ws[i];
                self.t1[i] = self.mdot(wi, &self.w);
            }
            for t in s0..s1 {
                self.w[self.mi[t]] = 0.0;
            }
        }
        // forward solve L y = l (in place), then y ./ D
        for i in 0..k {
            let s = self.t1[i] - dot(&self.l[i * ln..i * ln + i], &self.t1[..i]);
            self.t1[i] = s;
        }
        for i in 0..k {
            let y = self.t1[i];
            let li = y / self.d[i];
            dk -= y * li;
            self.t2[i] = li;
        }
        dk
    }

    /// Append `row` with pivot `dk` using the L row in t2.
    pub(super) fn ldl_append(&mut self, row: usize, upper: bool, dk: f64, lam: f64) {
        let k = self.ws.len();
        let ln = self.n + 1;
        for i in 0..k {
            self.l[k * ln + i] = self.t2[i];
        }
        self.l[k * ln + k] = 1.0;
        self.d[k] = dk;
        self.ws.push(row);
        self.up.push(upper);
        self.immut.push(self.lo[row] == self.hi[row]);
        self.lam.push(lam);
        self.in_ws[row] = true;
    }

    /// Install a row at set-up time (skip when dependent). Returns whether installed.
    pub(super) fn try_install(&mut self, row: usize, upper: bool) -> bool {
        if self.ws.len() >= self.dim() {
            return false;
        }
        let dk = self.ldl_candidate(row);
        if dk > self.settings.sing_tol {
            let lam = if self.lo[row] == self.hi[row] {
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
        self.y_valid = self.y_valid.min(p);
        let k = self.ws.len();
        let ln = self.n + 1;
        let t = k - 1 - p;
        for ii in 0..t {
            self.t1[ii] = self.l[(p + 1 + ii) * ln + p];
        }
        let mut alpha = self.d[p];
        for i in p + 1..k {
            for j in 0..p {
                self.l[(i - 1) * ln + j] = self.l[i * ln + j];
            }
            for j in p + 1..i {
                self.l[(i - 1) * ln + j - 1] = self.l[i * ln + j];
            }
            self.l[(i - 1) * ln + i - 1] = 1.0;
            self.d[i - 1] = self.d[i];
        }
        for ii in 0..t {
            let i = p + ii;
            let pv = self.t1[ii];
            let dnew = self.d[i] + alpha * pv * pv;
            let beta = pv * alpha / dnew;
            alpha = self.d[i] * alpha / dnew;
            self.d[i] = dnew;
            for rr in ii + 1..t {
                let r = p + rr;
                self.t1[rr] -= pv * self.l[r * ln + i];
                self.l[r * ln + i] += beta * self.t1[rr];
            }
        }
        let row = self.ws.remove(p);
        self.in_ws[row] = false;
        self.up.remove(p);
        self.immut.remove(p);
        self.lam.remove(p);
    }

    /// Constrained stationary point: L D L' lam* = -d_W.
    pub(super) fn csp(&mut self) {
        let k = self.ws.len();
        let ln = self.n + 1;
        // forward solve L y = -d_W, cached: appends keep the leading entries, a removal at p
        // invalidates from p, a new solve (new bounds) all of them
        for i in self.y_valid.min(k)..k {
            let r = self.ws[i];
            let di = if self.up[i] { self.dhi[r] } else { self.dlo[r] };
            self.ycache[i] = -di - dot(&self.l[i * ln..i * ln + i], &self.ycache[..i]);
        }
        self.y_valid = k;
        for i in 0..k {
            self.lam_star[i] = self.ycache[i] / self.d[i];
        }
        // L' lam = y by rows of L (L is stored by rows: a column sweep would stride through
        // memory)
        for i in (1..k).rev() {
            let li = self.lam_star[i];
            if li != 0.0 {
                let row = &self.l[i * ln..i * ln + i];
                for (t, &lij) in self.lam_star[..i].iter_mut().zip(row) {
                    *t -= lij * li;
                }
            }
        }
    }

    /// Recompute L D of the working set from scratch (in its current order), dropping members
    /// that turn out dependent.
    pub(super) fn refactor(&mut self) {
        self.y_valid = 0;
        self.last_refactor = self.iterations;
        let ws = std::mem::take(&mut self.ws);
        let up = std::mem::take(&mut self.up);
        let immut = std::mem::take(&mut self.immut);
        let lam = std::mem::take(&mut self.lam);
        for &r in &ws {
            self.in_ws[r] = false;
        }
        for i in 0..ws.len() {
            if self.effz[ws[i]] || (ws[i] < self.n && self.masked[ws[i]]) {
                continue;
            }
            let dk = self.ldl_candidate(ws[i]);
            if dk > self.settings.sing_tol && self.ws.len() < self.dim() {
                self.ldl_append(ws[i], up[i], dk, lam[i]);
                let last = self.immut.len() - 1;
                self.immut[last] = immut[i];
            }
        }
    }
}
