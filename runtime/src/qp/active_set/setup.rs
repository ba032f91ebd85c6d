//! Set-up: loading a problem (dense or sparse rows), the workspaces, and the factorization of
//! `H = R'R` and of the scaled rows `M = [I; A] R^{-1}`, cached while `H` and `A` are unchanged.

use super::*;

impl ActiveSetSolver {
    /// Load `H`, `f`, `A` (bounds are set separately by `set_row_bounds` or `load_bounds`).
    /// Refactors only when `H` or `A` changed or the size changed; then the working set is
    /// cleared. `H` is n x n column-major, `A` m x n column-major. Returns false on non-finite data.
    pub fn load(&mut self, n: usize, m: usize, H: &[f64], f: &[f64], A: &[f64]) -> bool {
        if A.len() != m * n {
            return false;
        }
        if self.have_data
            && self.n == n
            && self.m == m
            && f.len() == n
            && self.h == H
            && self.a_dense == A
        {
            if !f.iter().all(|v| v.is_finite()) {
                return false;
            }
            self.f.copy_from_slice(f);
            self.bound_f.clear();
            return true;
        }
        let mut ap = Vec::with_capacity(m + 1);
        let mut ai = Vec::new();
        let mut ax = Vec::new();
        ap.push(0);
        for r in 0..m {
            for j in 0..n {
                let v = A[j * m + r];
                if v != 0.0 {
                    ai.push(j);
                    ax.push(v);
                }
            }
            ap.push(ai.len());
        }
        let ok = self.load_sparse(n, H, f, &ap, &ai, &ax);
        if ok {
            self.a_dense.clear();
            self.a_dense.extend_from_slice(A);
        }
        ok
    }

    /// Load `H` (n x n column-major), `f` and `A` in compressed sparse rows (`ap` of length
    /// m + 1, column indices `ai`, values `ax`; explicit zeros allowed, repeated indices not).
    /// Refactors only when `H` or `A` changed; then the working set is cleared. Returns false on
    /// non-finite or inconsistent data. Cost of a refactor: a dense Cholesky of the coupled part
    /// of `H` only (variables with off-diagonal entries), then O(nnz) per row of `A` times the
    /// length of the `R^{-1}` rows it touches.
    pub fn load_sparse(
        &mut self,
        n: usize,
        H: &[f64],
        f: &[f64],
        ap: &[usize],
        ai: &[usize],
        ax: &[f64],
    ) -> bool {
        if H.len() != n * n || f.len() != n || ap.is_empty() || ai.len() != ax.len() {
            return false;
        }
        let m = ap.len() - 1;
        if ap[0] != 0 || ap[m] != ai.len() || ap.windows(2).any(|w| w[0] > w[1]) {
            return false;
        }
        if ai.iter().any(|&j| j >= n) {
            return false;
        }
        if !H.iter().chain(f).chain(ax).all(|v| v.is_finite()) {
            return false;
        }
        let same = self.have_data
            && self.n == n
            && self.m == m
            && self.h == H
            && self.ap == ap
            && self.ai == ai
            && self.ax == ax;
        if !same {
            self.resize(n, m);
            self.h.clear();
            self.h.extend_from_slice(H);
            self.ap.clear();
            self.ap.extend_from_slice(ap);
            self.ai.clear();
            self.ai.extend_from_slice(ai);
            self.ax.clear();
            self.ax.extend_from_slice(ax);
            self.a_dense.clear();
            self.factor();
            self.have_data = true;
        }
        self.f.copy_from_slice(f);
        self.bound_f.clear();
        true
    }

    /// Set all row bounds from variable bounds `lb, ub` (n) and row bounds `bl, bu` (m).
    pub fn load_bounds(&mut self, lb: &[f64], ub: &[f64], bl: &[f64], bu: &[f64]) {
        let n = self.n;
        self.lo[..n].copy_from_slice(lb);
        self.hi[..n].copy_from_slice(ub);
        self.lo[n..].copy_from_slice(bl);
        self.hi[n..].copy_from_slice(bu);
    }

    pub(super) fn resize(&mut self, n: usize, m: usize) {
        self.n = n;
        self.m = m;
        let nr = n + m;
        self.w = vec![0.0; n];
        self.slo = vec![0.0; nr];
        self.shi = vec![0.0; nr];
        self.free_cnt = vec![0; nr];
        self.ycache = vec![0.0; n + 1];
        self.y_valid = 0;
        self.masked = vec![false; n];
        self.masked_list = Vec::with_capacity(n);
        self.ufix = vec![0.0; n];
        self.fix_energy = 0.0;
        self.effz = vec![false; nr];
        self.norm = vec![0.0; nr];
        self.f = vec![0.0; n];
        self.fk = vec![0.0; n];
        self.v = vec![0.0; n];
        self.lo = vec![f64::NEG_INFINITY; nr];
        self.hi = vec![f64::INFINITY; nr];
        self.dlo = vec![0.0; nr];
        self.dhi = vec![0.0; nr];
        self.ws = Vec::with_capacity(n + 1);
        self.up = Vec::with_capacity(n + 1);
        self.immut = Vec::with_capacity(n + 1);
        self.lam = Vec::with_capacity(n + 1);
        self.in_ws = vec![false; nr];
        self.l = vec![0.0; (n + 1) * (n + 1)];
        self.d = vec![0.0; n + 1];
        self.lam_star = vec![0.0; n + 1];
        self.t1 = vec![0.0; n + 1];
        self.t2 = vec![0.0; n + 1];
        self.u = vec![0.0; n];
        self.x = vec![0.0; n];
        self.xprev = vec![0.0; n];
        self.adds = vec![0; nr];
        self.mv = vec![0.0; nr];
        self.fk_cached = vec![0.0; n];
        self.mv_valid = false;
    }

    /// Cholesky of H (or H + eps I), R^{-1}, and the scaled rows M. Variables whose row of `H`
    /// is zero off the diagonal are factored alone (`R_ii = sqrt(H_ii)`); the rest (the coupled
    /// block) by a dense Cholesky in index order. This is exact: such a variable's row and column
    /// of `R` are zero off the diagonal, so `R^{-1}` and `M` keep the sparsity of `A`.
    pub(super) fn factor(&mut self) {
        let n = self.n;
        let m = self.m;
        let h = &self.h;
        let maxdiag = (0..n).map(|i| h[i * n + i].abs()).fold(0.0, f64::max);
        let mut coupled = vec![false; n];
        for j in 0..n {
            for i in 0..n {
                if i != j && h[j * n + i] != 0.0 {
                    coupled[i] = true;
                    coupled[j] = true;
                }
            }
        }
        let cidx: Vec<usize> = (0..n).filter(|&i| coupled[i]).collect();
        self.coupled.clone_from(&coupled);
        self.masked.iter_mut().for_each(|v| *v = false);
        self.masked_list.clear();
        let c = cidx.len();
        let mut hc = vec![0.0; c * c];
        for (q, &j) in cidx.iter().enumerate() {
            for (p, &i) in cidx.iter().enumerate() {
                hc[q * c + p] = h[j * n + i];
            }
        }
        let tiny = 1e-12 * maxdiag.max(1e-300);
        let diag_ok = |eps: f64| {
            (0..n)
                .filter(|&i| !coupled[i])
                .all(|i| h[i * n + i] + eps > tiny.max(eps * 1e-3))
        };
        let mut eps = 0.0;
        let eps0 = self.settings.prox_eps * maxdiag.max(1.0);
        let mut r = vec![0.0; c * c];
        let mut ok = false;
        for attempt in 0..12 {
            if diag_ok(eps) && chol_upper(&hc, c, eps, maxdiag, &mut r) {
                ok = true;
                break;
            }
            eps = if attempt == 0 { eps0 } else { eps * 4.0 };
        }
        // needing much more than eps0 means a clearly negative eigenvalue
        self.nonconvex = !ok || eps > 1e3 * eps0;
        self.prox = eps;
        self.mv_valid = false;
        // R^{-1} of the coupled block (upper triangular, row-major c x c).
        let mut rinv_c = vec![0.0; c * c];
        if ok {
            for j in 0..c {
                let rjj = r[j * c + j];
                rinv_c[j * c + j] = 1.0 / rjj;
                for i in (0..j).rev() {
                    let mut s = 0.0;
                    for k in i..j {
                        s += rinv_c[i * c + k] * r[k * c + j];
                    }
                    rinv_c[i * c + j] = -s / rjj;
                }
            }
        } else {
            for j in 0..c {
                rinv_c[j * c + j] = 1.0;
            }
        }
        // R^{-1} in sparse rows.
        let mut pos = vec![usize::MAX; n];
        for (p, &i) in cidx.iter().enumerate() {
            pos[i] = p;
        }
        self.rp.clear();
        self.ri.clear();
        self.rx.clear();
        self.rp.push(0);
        for i in 0..n {
            if coupled[i] {
                let p = pos[i];
                for q in p..c {
                    let v = rinv_c[p * c + q];
                    if v != 0.0 {
                        self.ri.push(cidx[q]);
                        self.rx.push(v);
                    }
                }
            } else {
                let d = h[i * n + i] + eps;
                self.ri.push(i);
                self.rx
                    .push(if ok && d > 0.0 { 1.0 / d.sqrt() } else { 1.0 });
            }
            self.rp.push(self.ri.len());
        }
        // M rows: bound rows are rows of R^{-1}; general rows a_r' R^{-1}, accumulated densely
        // over the touched columns only.
        self.mp.clear();
        self.mi.clear();
        self.mx.clear();
        self.mp.push(0);
        for i in 0..n {
            let (s0, s1) = (self.rp[i], self.rp[i + 1]);
            self.mi.extend_from_slice(&self.ri[s0..s1]);
            self.mx.extend_from_slice(&self.rx[s0..s1]);
            self.mp.push(self.mi.len());
        }
        let mut touched: Vec<usize> = Vec::new();
        let mut mark = vec![false; n];
        for row in 0..m {
            touched.clear();
            for e in self.ap[row]..self.ap[row + 1] {
                let (i, a) = (self.ai[e], self.ax[e]);
                if a == 0.0 {
                    continue;
                }
                for t in self.rp[i]..self.rp[i + 1] {
                    let j = self.ri[t];
                    if !mark[j] {
                        mark[j] = true;
                        touched.push(j);
                    }
                    self.w[j] += a * self.rx[t];
                }
            }
            touched.sort_unstable();
            for &j in &touched {
                let v = self.w[j];
                self.w[j] = 0.0;
                mark[j] = false;
                if v != 0.0 {
                    self.mi.push(j);
                    self.mx.push(v);
                }
            }
            self.mp.push(self.mi.len());
        }
        for r in 0..n + m {
            let (s0, s1) = (self.mp[r], self.mp[r + 1]);
            let vals = &mut self.mx[s0..s1];
            let nr = dot(vals, vals).sqrt();
            if nr == 0.0 || !nr.is_finite() {
                self.norm[r] = 0.0;
                vals.iter_mut().for_each(|v| *v = 0.0);
            } else {
                self.norm[r] = nr;
                vals.iter_mut().for_each(|v| *v /= nr);
            }
        }
        self.inv_norm.clear();
        self.inv_norm.extend(
            self.norm
                .iter()
                .map(|&v| if v > 0.0 { 1.0 / v } else { 0.0 }),
        );
        // the same rows by columns
        let nrow = n + m;
        self.nnz_row.clear();
        self.nnz_row.resize(nrow, 0);
        self.cp.clear();
        self.cp.resize(n + 1, 0);
        for r in 0..nrow {
            for t in self.mp[r]..self.mp[r + 1] {
                if self.mx[t] != 0.0 {
                    self.nnz_row[r] += 1;
                    self.cp[self.mi[t] + 1] += 1;
                }
            }
        }
        for j in 0..n {
            self.cp[j + 1] += self.cp[j];
        }
        let total = self.cp[n];
        self.crow.clear();
        self.crow.resize(total, 0);
        self.cval.clear();
        self.cval.resize(total, 0.0);
        let mut next: Vec<usize> = self.cp[..n].to_vec();
        for r in 0..nrow {
            for t in self.mp[r]..self.mp[r + 1] {
                let v = self.mx[t];
                if v != 0.0 {
                    let j = self.mi[t];
                    self.crow[next[j]] = r;
                    self.cval[next[j]] = v;
                    next[j] += 1;
                }
            }
        }
        // density >= 1/4: keep dense rows too (small dense QPs such as the linear MPC)
        self.mdense.clear();
        if 4 * self.mx.len() >= (n + m) * n {
            self.mdense.resize((n + m) * n, 0.0);
            for r in 0..n + m {
                for t in self.mp[r]..self.mp[r + 1] {
                    self.mdense[r * n + self.mi[t]] = self.mx[t];
                }
            }
        }
        self.build_groups(&cidx, &rinv_c);
        self.clear_working_set();
    }

}

/// Upper Cholesky factor R (row-major) of H + eps I (H column-major, symmetric: uses its upper
/// triangle). False if a pivot is not clearly positive.
pub(super) fn chol_upper(h: &[f64], n: usize, eps: f64, maxdiag: f64, r: &mut [f64]) -> bool {
    r.iter_mut().for_each(|v| *v = 0.0);
    let tiny = 1e-12 * maxdiag.max(1e-300);
    for j in 0..n {
        // H[i][j] for i <= j: column-major index j*n + i
        let mut s = h[j * n + j] + eps;
        for k in 0..j {
            s -= r[k * n + j] * r[k * n + j];
        }
        if s.is_nan() || s <= tiny.max(eps * 1e-3) {
            return false;
        }
        let rjj = s.sqrt();
        r[j * n + j] = rjj;
        for i in j + 1..n {
            let mut s = 0.5 * (h[i * n + j] + h[j * n + i]);
            for k in 0..j {
                s -= r[k * n + j] * r[k * n + i];
            }
            r[j * n + i] = s / rjj;
        }
    }
    true
}
