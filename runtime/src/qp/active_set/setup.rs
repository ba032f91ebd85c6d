//! Set-up: loading a problem (dense or sparse rows), the workspaces, and the factorization of
//! `H = R'R` and of the scaled rows `M = [I; A] R^{-1}`, cached while `H` and `A` are unchanged.

use super::*;
use crate::sparse::Csr;

impl ActiveSetSolver {
    /// Load `H`, `f`, `A` (bounds are set separately by `set_row_bounds` or `load_bounds`).
    /// Refactors only when `H` or `A` changed or the size changed; then the working set is
    /// cleared. `H` is n x n column-major, `A` m x n column-major. Returns false on non-finite data.
    pub fn load(&mut self, n: usize, m: usize, H: &[f64], f: &[f64], A: &[f64]) -> bool {
        if A.len() != m * n {
            return false;
        }
        if self.prob.have_data
            && self.prob.n == n
            && self.prob.m == m
            && f.len() == n
            && self.prob.h == H
            && self.prob.a_dense == A
        {
            if !f.iter().all(|v| v.is_finite()) {
                return false;
            }
            self.prob.f.copy_from_slice(f);
            self.sc.bound_f.clear();
            self.all_rows_live();
            return true;
        }
        let mut a = Csr::default();
        a.clear();
        for r in 0..m {
            for j in 0..n {
                let v = A[j * m + r];
                if v != 0.0 {
                    a.push(j, v);
                }
            }
            a.end_row();
        }
        let ok = self.load_sparse(n, H, f, &a);
        if ok {
            self.prob.a_dense.clear();
            self.prob.a_dense.extend_from_slice(A);
        }
        ok
    }

    /// Load `H` (n x n column-major), `f` and the rows of `A` (`a.rows()` = m; explicit zeros
    /// allowed, repeated indices not).
    /// Refactors only when `H` or `A` changed; then the working set is cleared. Returns false on
    /// non-finite or inconsistent data. Cost of a refactor: a dense Cholesky of the coupled part
    /// of `H` only (variables with off-diagonal entries), then O(nnz) per row of `A` times the
    /// length of the `R^{-1}` rows it touches.
    pub fn load_sparse(&mut self, n: usize, H: &[f64], f: &[f64], a: &Csr) -> bool {
        self.load_parts(n, Some(H), f, a)
    }

    /// [`load_sparse`](Self::load_sparse) with the `H` of the last successful load (the caller
    /// knows it has not changed, e.g. from its sparse form): saves building and comparing a
    /// dense `n x n` matrix. False, loading nothing, when no data is loaded or `n` differs.
    pub fn load_sparse_same_h(&mut self, n: usize, f: &[f64], a: &Csr) -> bool {
        self.prob.have_data && self.prob.n == n && self.load_parts(n, None, f, a)
    }

    /// `load_sparse` (`H: None`: the loaded one).
    fn load_parts(&mut self, n: usize, H: Option<&[f64]>, f: &[f64], a: &Csr) -> bool {
        let (ap, ai, ax) = (&a.ptr[..], &a.idx[..], &a.val[..]);
        if H.is_some_and(|H| H.len() != n * n)
            || f.len() != n
            || ap.is_empty()
            || ai.len() != ax.len()
        {
            return false;
        }
        let m = ap.len() - 1;
        if ap[0] != 0 || ap[m] != ai.len() || ap.windows(2).any(|w| w[0] > w[1]) {
            return false;
        }
        if !f.iter().all(|v| v.is_finite()) {
            return false;
        }
        // data equal to the loaded (checked) data needs no check again: NaN never compares equal
        let same_h = H.is_none_or(|H| self.prob.have_data && self.prob.n == n && self.prob.h == H);
        let same = same_h && self.prob.have_data && self.prob.m == m && self.prob.a == *a;
        if !same
            && (ai.iter().any(|&j| j >= n)
                || !ax.iter().all(|v| v.is_finite())
                || !H.is_none_or(|H| H.iter().all(|v| v.is_finite())))
        {
            return false;
        }
        if !same {
            self.resize(n, m);
            if let Some(H) = H {
                self.prob.h.clear();
                self.prob.h.extend_from_slice(H);
            }
            self.prob.a.clone_from(a);
            self.prob.a_dense.clear();
            // the proximal `eps` is scaled by `f` (see `factor_h`)
            self.prob.f.copy_from_slice(f);
            self.factor();
            self.prob.have_data = true;
        }
        self.prob.f.copy_from_slice(f);
        self.sc.bound_f.clear();
        self.all_rows_live();
        true
    }

    /// After a load (new bounds follow): every row counts again, and the cached `M v` of rows
    /// that `restrict_rows` left out is stale.
    fn all_rows_live(&mut self) {
        let nr = self.prob.n + self.prob.m;
        // increasing and distinct: nr of them ending at nr - 1 are all of them
        if self.prob.live.len() != nr || self.prob.live.last() != nr.checked_sub(1).as_ref() {
            self.sc.mv_valid = false;
            self.fac.grp.pk.valid = false;
            self.any_bound_changed();
            self.prob.live.clear();
            self.prob.live.extend(0..nr);
        }
    }

    /// Any row's bounds (or their scaling, or the live rows) may have changed: the per-solve
    /// caches redo every row.
    fn any_bound_changed(&mut self) {
        self.prob.changed_all = true;
        self.prob.changed.clear();
    }

    /// Set all row bounds from variable bounds `lb, ub` (n) and row bounds `bl, bu` (m).
    pub fn load_bounds(&mut self, lb: &[f64], ub: &[f64], bl: &[f64], bu: &[f64]) {
        let n = self.prob.n;
        self.any_bound_changed();
        self.prob.lo[..n].copy_from_slice(lb);
        self.prob.hi[..n].copy_from_slice(ub);
        self.prob.lo[n..].copy_from_slice(bl);
        self.prob.hi[n..].copy_from_slice(bu);
    }

    pub(super) fn resize(&mut self, n: usize, m: usize) {
        self.prob.n = n;
        self.prob.m = m;
        let nr = n + m;
        self.sc.w = vec![0.0; n];
        self.sc.slo = vec![0.0; nr];
        self.sc.shi = vec![0.0; nr];
        self.mask.free_cnt = vec![0; nr];
        self.work.ycache = vec![0.0; n + 1];
        self.work.y_valid = 0;
        self.mask.masked = vec![false; n];
        self.mask.masked_list = Vec::with_capacity(n);
        self.mask.ufix = vec![0.0; n];
        self.mask.fix_energy = 0.0;
        self.mask.effz = vec![false; nr];
        self.prob.norm = vec![0.0; nr];
        self.prob.f = vec![0.0; n];
        self.sc.fk = vec![0.0; n];
        self.sc.v = vec![0.0; n];
        self.prob.lo = vec![f64::NEG_INFINITY; nr];
        self.prob.hi = vec![f64::INFINITY; nr];
        self.sc.dlo = vec![0.0; nr];
        self.sc.dhi = vec![0.0; nr];
        self.work.ws = Vec::with_capacity(n + 1);
        self.work.up = Vec::with_capacity(n + 1);
        self.work.immut = Vec::with_capacity(n + 1);
        self.work.lam = Vec::with_capacity(n + 1);
        self.work.in_ws = vec![false; nr];
        self.work.l = vec![0.0; (n + 1) * (n + 1)];
        self.work.d = vec![0.0; n + 1];
        self.sc.lam_star = vec![0.0; n + 1];
        self.sc.t1 = vec![0.0; n + 1];
        self.sc.t2 = vec![0.0; n + 1];
        self.sc.u = vec![0.0; n];
        self.sc.x = vec![0.0; n];
        self.sc.xprev = vec![0.0; n];
        self.work.adds = vec![0; nr];
        self.work.touched.clear();
        self.any_bound_changed();
        self.work.waived = vec![false; nr];
        self.sc.mv = vec![0.0; nr];
        self.sc.racc = vec![0.0; nr];
        self.sc.fk_cached = vec![0.0; n];
        self.sc.mv_valid = false;
    }

    /// Cholesky of H (or H + eps I), R^{-1}, and the scaled rows M. Variables whose row of `H`
    /// is zero off the diagonal are factored alone (`R_ii = sqrt(H_ii)`); the rest (the coupled
    /// block) by a dense Cholesky in index order. This is exact: such a variable's row and column
    /// of `R` are zero off the diagonal, so `R^{-1}` and `M` keep the sparsity of `A`.
    pub(super) fn factor(&mut self) {
        self.any_bound_changed();
        let (cidx, rinv_c, ok) = self.factor_h();
        self.rinv_rows(&cidx, &rinv_c, ok);
        self.scaled_rows();
        self.scaled_columns();
        self.dense_rows();
        self.build_groups(&cidx, &rinv_c);
        self.clear_working_set();
    }

    /// Cholesky of the coupled block of `H` (with the proximal `eps` where it is semidefinite)
    /// and its inverse: the coupled variables, `R_CC^{-1}` (row-major) and whether it factored.
    fn factor_h(&mut self) -> (Vec<usize>, Vec<f64>, bool) {
        let n = self.prob.n;
        let h = &self.prob.h;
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
        self.fac.coupled.clone_from(&coupled);
        self.mask.masked.iter_mut().for_each(|v| *v = false);
        self.mask.masked_list.clear();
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
        // scaled by `f` too: the LDP's tolerances mean `1 / sqrt(eps)` times more in `x`, and
        // `x = R^{-1}(u - v)` rounds at `1e-16 |f| / eps`
        let fmax = self.prob.f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let eps0 = (self.settings.prox_eps * maxdiag.max(1.0)).max(self.settings.prox_eps_f * fmax);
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
        self.fac.nonconvex = !ok || eps > 1e3 * eps0;
        self.fac.prox = eps;
        self.sc.mv_valid = false;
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
        (cidx, rinv_c, ok)
    }

    /// `R^{-1}` in sparse rows: the coupled block's rows, `1/sqrt(H_ii + eps)` elsewhere.
    fn rinv_rows(&mut self, cidx: &[usize], rinv_c: &[f64], ok: bool) {
        let n = self.prob.n;
        let c = cidx.len();
        let (h, eps, coupled) = (&self.prob.h, self.fac.prox, &self.fac.coupled);
        let mut pos = vec![usize::MAX; n];
        for (p, &i) in cidx.iter().enumerate() {
            pos[i] = p;
        }
        self.fac.rinv.ptr.clear();
        self.fac.rinv.idx.clear();
        self.fac.rinv.val.clear();
        self.fac.rinv.ptr.push(0);
        for i in 0..n {
            if coupled[i] {
                let p = pos[i];
                for q in p..c {
                    let v = rinv_c[p * c + q];
                    if v != 0.0 {
                        self.fac.rinv.idx.push(cidx[q]);
                        self.fac.rinv.val.push(v);
                    }
                }
            } else {
                let d = h[i * n + i] + eps;
                self.fac.rinv.idx.push(i);
                self.fac
                    .rinv
                    .val
                    .push(if ok && d > 0.0 { 1.0 / d.sqrt() } else { 1.0 });
            }
            self.fac.rinv.ptr.push(self.fac.rinv.idx.len());
        }
        self.fac.rdiag.clear();
        self.fac.rdiag.resize(n, 0.0);
        self.fac.rcidx.clear();
        self.fac.rcidx.extend_from_slice(cidx);
        self.fac.rcc.clear();
        self.fac.rcc.resize(c * c, 0.0);
        self.sc.wc.clear();
        self.sc.wc.resize(c, 0.0);
        for i in 0..n {
            let (s0, s1) = (self.fac.rinv.ptr[i], self.fac.rinv.ptr[i + 1]);
            if coupled[i] {
                let p = pos[i];
                for t in s0..s1 {
                    self.fac.rcc[p * c + pos[self.fac.rinv.idx[t]]] = self.fac.rinv.val[t];
                }
            } else {
                self.fac.rdiag[i] = self.fac.rinv.val[s0];
            }
        }
    }

    /// The rows of `M`, scaled to unit norm: bound rows are rows of `R^{-1}`; general rows
    /// `a_r' R^{-1}`, accumulated densely over the touched columns only.
    fn scaled_rows(&mut self) {
        let (n, m) = (self.prob.n, self.prob.m);
        self.fac.mrows.ptr.clear();
        self.fac.mrows.idx.clear();
        self.fac.mrows.val.clear();
        self.fac.mrows.ptr.push(0);
        for i in 0..n {
            let (s0, s1) = (self.fac.rinv.ptr[i], self.fac.rinv.ptr[i + 1]);
            self.fac
                .mrows
                .idx
                .extend_from_slice(&self.fac.rinv.idx[s0..s1]);
            self.fac
                .mrows
                .val
                .extend_from_slice(&self.fac.rinv.val[s0..s1]);
            self.fac.mrows.ptr.push(self.fac.mrows.idx.len());
        }
        let mut touched: Vec<usize> = Vec::new();
        let mut mark = vec![false; n];
        for row in 0..m {
            touched.clear();
            for e in self.prob.a.ptr[row]..self.prob.a.ptr[row + 1] {
                let (i, a) = (self.prob.a.idx[e], self.prob.a.val[e]);
                if a == 0.0 {
                    continue;
                }
                for t in self.fac.rinv.ptr[i]..self.fac.rinv.ptr[i + 1] {
                    let j = self.fac.rinv.idx[t];
                    if !mark[j] {
                        mark[j] = true;
                        touched.push(j);
                    }
                    self.sc.w[j] += a * self.fac.rinv.val[t];
                }
            }
            touched.sort_unstable();
            for &j in &touched {
                let v = self.sc.w[j];
                self.sc.w[j] = 0.0;
                mark[j] = false;
                if v != 0.0 {
                    self.fac.mrows.idx.push(j);
                    self.fac.mrows.val.push(v);
                }
            }
            self.fac.mrows.ptr.push(self.fac.mrows.idx.len());
        }
        for r in 0..n + m {
            let (s0, s1) = (self.fac.mrows.ptr[r], self.fac.mrows.ptr[r + 1]);
            let vals = &mut self.fac.mrows.val[s0..s1];
            let nr = dot(vals, vals).sqrt();
            if nr == 0.0 || !nr.is_finite() {
                self.prob.norm[r] = 0.0;
                vals.iter_mut().for_each(|v| *v = 0.0);
            } else {
                self.prob.norm[r] = nr;
                vals.iter_mut().for_each(|v| *v /= nr);
            }
        }
        self.fac.inv_norm.clear();
        self.fac.inv_norm.extend(
            self.prob
                .norm
                .iter()
                .map(|&v| if v > 0.0 { 1.0 / v } else { 0.0 }),
        );
    }

    /// The rows of `M` by columns, and the nonzeros per row.
    fn scaled_columns(&mut self) {
        let (n, m) = (self.prob.n, self.prob.m);
        let nrow = n + m;
        self.fac.nnz_row.clear();
        self.fac.nnz_row.resize(nrow, 0);
        self.fac.mcols.ptr.clear();
        self.fac.mcols.ptr.resize(n + 1, 0);
        for r in 0..nrow {
            for t in self.fac.mrows.ptr[r]..self.fac.mrows.ptr[r + 1] {
                if self.fac.mrows.val[t] != 0.0 {
                    self.fac.nnz_row[r] += 1;
                    self.fac.mcols.ptr[self.fac.mrows.idx[t] + 1] += 1;
                }
            }
        }
        for j in 0..n {
            self.fac.mcols.ptr[j + 1] += self.fac.mcols.ptr[j];
        }
        let total = self.fac.mcols.ptr[n];
        self.fac.mcols.idx.clear();
        self.fac.mcols.idx.resize(total, 0);
        self.fac.mcols.val.clear();
        self.fac.mcols.val.resize(total, 0.0);
        let mut next: Vec<usize> = self.fac.mcols.ptr[..n].to_vec();
        for r in 0..nrow {
            for t in self.fac.mrows.ptr[r]..self.fac.mrows.ptr[r + 1] {
                let v = self.fac.mrows.val[t];
                if v != 0.0 {
                    let j = self.fac.mrows.idx[t];
                    self.fac.mcols.idx[next[j]] = r;
                    self.fac.mcols.val[next[j]] = v;
                    next[j] += 1;
                }
            }
        }
    }

    /// At a density of 1/4 or more, `M` as dense rows too (small dense QPs such as the linear
    /// MPC), where contiguous products beat the sparse ones.
    fn dense_rows(&mut self) {
        let (n, m) = (self.prob.n, self.prob.m);
        self.fac.mdense.clear();
        if 4 * self.fac.mrows.val.len() >= (n + m) * n {
            self.fac.mdense.resize((n + m) * n, 0.0);
            for r in 0..n + m {
                for t in self.fac.mrows.ptr[r]..self.fac.mrows.ptr[r + 1] {
                    self.fac.mdense[r * n + self.fac.mrows.idx[t]] = self.fac.mrows.val[t];
                }
            }
        }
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
