//! The problem as the branch-and-bound uses it: merged rows, columns of the propagation rows,
//! locks, rebuilt in place at every solve.

use super::Miqp;
use crate::sparse::Csr;

/// Ratio of the largest to the smallest coefficient magnitude of a row beyond which the node
/// QP's verdicts are checked (`Ctx::wide_rows`): at 1e6 our dual active-set QP was measured to
/// call `x - 1e6 b <= 0` with `b = 0` fixed infeasible.
pub(super) const WIDE_ROW: f64 = 1e5;

/// The problem's rows and variables as the branch-and-bound uses them, kept in the solver and
/// rebuilt in place at every solve (no per-solve allocation once the sizes are reached).
#[derive(Debug, Clone, Default)]
pub(super) struct Ctx {
    /// Binary variables, increasing.
    pub(super) bins: Vec<usize>,
    /// Per variable: its index in `bins`, or `usize::MAX`.
    pub(super) bin_of_var: Vec<usize>,
    /// Per variable: it is binary.
    pub(super) is_bin: Vec<bool>,
    /// Variable bounds (binaries intersected with [0, 1]).
    pub(super) lb: Vec<f64>,
    pub(super) ub: Vec<f64>,
    /// All rows, coefficients merged (sorted by variable, no zeros), in compressed sparse rows:
    /// `rows.row(r)`; bounds `rlo`, `rhi` (after the big-M
    /// tightening once `tighten_big_m` ran). The QP's `A` is exactly these rows.
    pub(super) rows: Csr,
    pub(super) rlo: Vec<f64>,
    pub(super) rhi: Vec<f64>,
    /// Per row: a propagation row (its given coefficient list was not empty).
    pub(super) rprop: Vec<bool>,
    /// Number of propagation rows.
    pub(super) nprop: usize,
    /// Columns of the propagation rows: `cols.row(j)` holds the rows of variable `j` (increasing)
    /// with their coefficients.
    pub(super) cols: Csr,
    /// For each variable, rows that an increase (`.0`) or a decrease (`.1`) can violate
    /// ("locks"): a tie in rounding goes the way with fewer.
    pub(super) locks: Vec<(u32, u32)>,
    /// `propagate_row` may skip a row side whose slack exceeds every term's range (off when
    /// some continuous variable's bounds cross: the skipped pass would report that).
    pub(super) slack_skip: bool,
    /// Some row's coefficients span more than [`WIDE_ROW`] (e.g. a big-M of 1e9 beside 1):
    /// the node QP's unit-norm rows then carry the small coefficients near its tolerances, so
    /// its infeasible verdicts and optimal points are checked.
    pub(super) wide_rows: bool,
    /// Relative feasibility tolerance (`MiqpSettings::feasibility_tol`).
    pub(super) tol: f64,
    /// How propagation applies continuous bounds (`MiqpSettings::propagation`).
    pub(super) prop: super::settings::PropagationSettings,
    /// Merge buffer.
    pub(super) tmp: Vec<(usize, f64)>,
    /// Fill positions of `refresh_columns`.
    pub(super) fill: Vec<usize>,
}

impl Ctx {
    /// Rebuild from `p` (rows merged; columns and locks over the propagation rows). When `p`'s
    /// variables and row coefficients are those built last (a receding-horizon problem re-posed
    /// with new bounds), only the bounds are taken over.
    pub(super) fn build(&mut self, p: &Miqp) {
        if self.same_structure(p) {
            self.take_bounds(p);
            return;
        }
        let n = p.n();
        let m = p.m();
        self.bins.clear();
        self.bins.extend((0..n).filter(|&j| p.vars[j].binary));
        self.bin_of_var.clear();
        self.bin_of_var.resize(n, usize::MAX);
        self.is_bin.clear();
        self.is_bin.resize(n, false);
        for (k, &j) in self.bins.iter().enumerate() {
            self.bin_of_var[j] = k;
            self.is_bin[j] = true;
        }
        self.lb.clear();
        self.ub.clear();
        for v in &p.vars {
            if v.binary {
                self.lb.push(v.lb.max(0.0));
                self.ub.push(v.ub.min(1.0));
            } else {
                self.lb.push(v.lb);
                self.ub.push(v.ub);
            }
        }
        self.slack_skip = self.lb.iter().zip(&self.ub).all(|(l, u)| l <= u);
        self.rows.ptr.clear();
        self.rows.idx.clear();
        self.rows.val.clear();
        self.rlo.clear();
        self.rhi.clear();
        self.rprop.clear();
        self.rows.ptr.push(0);
        self.nprop = 0;
        self.wide_rows = false;
        for row in &p.rows {
            let plain = row.coeffs.windows(2).all(|w| w[0].0 < w[1].0);
            if plain {
                for &(j, a) in &row.coeffs {
                    if a != 0.0 {
                        self.rows.idx.push(j);
                        self.rows.val.push(a);
                    }
                }
            } else {
                merge_into(&row.coeffs, &mut self.tmp);
                for &(j, a) in &self.tmp {
                    self.rows.idx.push(j);
                    self.rows.val.push(a);
                }
            }
            self.rows.ptr.push(self.rows.idx.len());
            let vals = &self.rows.val[self.rows.ptr[self.rows.ptr.len() - 2]..];
            let (amin, amax) = vals.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), a| {
                (lo.min(a.abs()), hi.max(a.abs()))
            });
            self.wide_rows |= amax > WIDE_ROW * amin;
            self.rlo.push(row.lo);
            self.rhi.push(row.hi);
            let prop = !row.coeffs.is_empty();
            self.rprop.push(prop);
            self.nprop += usize::from(prop);
        }
        // columns (rows increasing) and locks
        self.cols.ptr.clear();
        self.cols.ptr.resize(n + 1, 0);
        for r in 0..m {
            if self.rprop[r] {
                for &j in &self.rows.idx[self.rows.ptr[r]..self.rows.ptr[r + 1]] {
                    self.cols.ptr[j + 1] += 1;
                }
            }
        }
        for j in 0..n {
            self.cols.ptr[j + 1] += self.cols.ptr[j];
        }
        let nnz = self.cols.ptr[n];
        self.cols.idx.clear();
        self.cols.idx.resize(nnz, 0);
        self.cols.val.clear();
        self.cols.val.resize(nnz, 0.0);
        // fill positions: `cols.ptr[j]` is advanced while filling, then shifted back
        for r in 0..m {
            if !self.rprop[r] {
                continue;
            }
            for e in self.rows.ptr[r]..self.rows.ptr[r + 1] {
                let (j, a) = (self.rows.idx[e], self.rows.val[e]);
                let pos = self.cols.ptr[j];
                self.cols.idx[pos] = r;
                self.cols.val[pos] = a;
                self.cols.ptr[j] += 1;
            }
        }
        for j in (1..=n).rev() {
            self.cols.ptr[j] = self.cols.ptr[j - 1];
        }
        self.cols.ptr[0] = 0;
        self.count_locks();
    }

    /// `p` has the built variables (binary or not) and exactly the built row coefficients
    /// (merged, zeros dropped; compared bit for bit, so a big-M tightening of the last solve
    /// counts as a change).
    fn same_structure(&mut self, p: &Miqp) -> bool {
        let n = p.n();
        if self.rows.ptr.len() != p.m() + 1
            || self.lb.len() != n
            || p.vars.iter().zip(&self.is_bin).any(|(v, &b)| v.binary != b)
        {
            return false;
        }
        let same = |built: (&[usize], &[f64]), c: &mut dyn Iterator<Item = (usize, f64)>| {
            let mut k = 0;
            for (j, a) in c {
                if k >= built.0.len() || built.0[k] != j || built.1[k].to_bits() != a.to_bits() {
                    return false;
                }
                k += 1;
            }
            k == built.0.len()
        };
        for (r, row) in p.rows.iter().enumerate() {
            if self.rprop[r] == row.coeffs.is_empty() {
                return false;
            }
            let built = self.rows.row(r);
            let plain = row.coeffs.windows(2).all(|w| w[0].0 < w[1].0);
            let ok = if plain {
                same(
                    built,
                    &mut row.coeffs.iter().copied().filter(|e| e.1 != 0.0),
                )
            } else {
                merge_into(&row.coeffs, &mut self.tmp);
                let tmp = std::mem::take(&mut self.tmp);
                let ok = same(built, &mut tmp.iter().copied());
                self.tmp = tmp;
                ok
            };
            if !ok {
                return false;
            }
        }
        true
    }

    /// The variable and row bounds of `p` (same structure as built); the locks again where a
    /// row side turned finite or infinite.
    fn take_bounds(&mut self, p: &Miqp) {
        for (j, v) in p.vars.iter().enumerate() {
            if v.binary {
                self.lb[j] = v.lb.max(0.0);
                self.ub[j] = v.ub.min(1.0);
            } else {
                self.lb[j] = v.lb;
                self.ub[j] = v.ub;
            }
        }
        self.slack_skip = self.lb.iter().zip(&self.ub).all(|(l, u)| l <= u);
        let mut sides_changed = false;
        for (r, row) in p.rows.iter().enumerate() {
            sides_changed |= (self.rlo[r] > f64::NEG_INFINITY) != (row.lo > f64::NEG_INFINITY)
                || (self.rhi[r] < f64::INFINITY) != (row.hi < f64::INFINITY);
            self.rlo[r] = row.lo;
            self.rhi[r] = row.hi;
        }
        if sides_changed {
            self.count_locks();
        }
    }

    /// The locks from the rows and their finite sides.
    fn count_locks(&mut self) {
        self.locks.clear();
        self.locks.resize(self.lb.len(), (0, 0));
        for r in 0..self.m() {
            if !self.rprop[r] {
                continue;
            }
            let (lo, hi) = (self.rlo[r], self.rhi[r]);
            for e in self.rows.ptr[r]..self.rows.ptr[r + 1] {
                let (j, a) = (self.rows.idx[e], self.rows.val[e]);
                // merged rows hold no zeros: a > 0 or a < 0
                if hi < f64::INFINITY {
                    if a > 0.0 {
                        self.locks[j].0 += 1;
                    } else {
                        self.locks[j].1 += 1;
                    }
                }
                if lo > f64::NEG_INFINITY {
                    if a < 0.0 {
                        self.locks[j].0 += 1;
                    } else {
                        self.locks[j].1 += 1;
                    }
                }
            }
        }
    }

    /// Refresh the column coefficients `cx` from the rows (after `rx` changed; the pattern and
    /// the signs, hence the locks, are unchanged).
    pub(super) fn refresh_columns(&mut self) {
        let n = self.lb.len();
        self.fill.clear();
        self.fill.extend_from_slice(&self.cols.ptr[..n]);
        for r in 0..self.rlo.len() {
            if !self.rprop[r] {
                continue;
            }
            for e in self.rows.ptr[r]..self.rows.ptr[r + 1] {
                let j = self.rows.idx[e];
                self.cols.val[self.fill[j]] = self.rows.val[e];
                self.fill[j] += 1;
            }
        }
    }

    /// The variables of row `r`.
    /// A row without coefficients whose bounds exclude 0 (beyond the feasibility tolerance).
    pub(super) fn empty_row_violated(&self) -> bool {
        (0..self.m()).any(|r| {
            self.rows.ptr[r] == self.rows.ptr[r + 1]
                && (self.rlo[r] > self.tol * (1.0 + self.rlo[r].abs())
                    || self.rhi[r] < -self.tol * (1.0 + self.rhi[r].abs()))
        })
    }

    pub(super) fn row_vars(&self, r: usize) -> &[usize] {
        &self.rows.idx[self.rows.ptr[r]..self.rows.ptr[r + 1]]
    }

    /// Number of rows.
    pub(super) fn m(&self) -> usize {
        self.rlo.len()
    }

    /// The rows as a dense m x n column-major matrix (for the interior-point fallback).
    pub(super) fn dense_a(&self) -> nalgebra::DMatrix<f64> {
        let (m, n) = (self.m(), self.lb.len());
        let mut a = nalgebra::DMatrix::zeros(m, n);
        for r in 0..m {
            for e in self.rows.ptr[r]..self.rows.ptr[r + 1] {
                a[(r, self.rows.idx[e])] = self.rows.val[e];
            }
        }
        a
    }

    /// `x` meets every row and variable bound within `tol (1 + |bound|)` (plus `1e-9` of the
    /// row's absolute term sum), and its binaries are exactly 0 or 1.
    pub(super) fn feasible(&self, x: &[f64], tol: f64) -> bool {
        let slack = |b: f64| tol * (1.0 + b.abs());
        for j in 0..x.len() {
            if !(x[j] >= self.lb[j] - slack(self.lb[j]) && x[j] <= self.ub[j] + slack(self.ub[j])) {
                return false;
            }
            if self.is_bin[j] && x[j] != 0.0 && x[j] != 1.0 {
                return false;
            }
        }
        self.rows_hold(x, tol)
    }

    /// `x` meets every row within `tol (1 + |bound|)` plus `1e-9` of the row's absolute term
    /// sum (variable bounds and integrality not looked at).
    pub(super) fn rows_hold(&self, x: &[f64], tol: f64) -> bool {
        let slack = |b: f64| tol * (1.0 + b.abs());
        for r in 0..self.m() {
            let (mut act, mut mag) = (0.0, 0.0);
            for e in self.rows.ptr[r]..self.rows.ptr[r + 1] {
                let t = self.rows.val[e] * x[self.rows.idx[e]];
                act += t;
                mag += t.abs();
            }
            let (lo, hi) = (self.rlo[r], self.rhi[r]);
            if !(act >= lo - slack(lo) - 1e-9 * mag && act <= hi + slack(hi) + 1e-9 * mag) {
                return false;
            }
        }
        true
    }
}

/// `coeffs` merged into `out` (`merge_coeffs`), zeros dropped.
pub(super) fn merge_into(coeffs: &[(usize, f64)], out: &mut Vec<(usize, f64)>) {
    crate::miqp::merge_coeffs(coeffs, out);
    out.retain(|e| e.1 != 0.0);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_same(a: &Ctx, b: &Ctx, label: &str) {
        assert_eq!(a.bins, b.bins, "{label}");
        assert_eq!(a.bin_of_var, b.bin_of_var, "{label}");
        assert_eq!(a.is_bin, b.is_bin, "{label}");
        assert_eq!(a.lb, b.lb, "{label}");
        assert_eq!(a.ub, b.ub, "{label}");
        assert_eq!(a.rows, b.rows, "{label}");
        assert_eq!(a.rlo, b.rlo, "{label}");
        assert_eq!(a.rhi, b.rhi, "{label}");
        assert_eq!(a.rprop, b.rprop, "{label}");
        assert_eq!(a.nprop, b.nprop, "{label}");
        assert_eq!(a.cols, b.cols, "{label}");
        assert_eq!(a.locks, b.locks, "{label}");
        assert_eq!(a.slack_skip, b.slack_skip, "{label}");
        assert_eq!(a.wide_rows, b.wide_rows, "{label}");
    }

    fn problem() -> Miqp {
        let mut p = Miqp::new("t");
        let x = p.add_var("x", -3.0, 3.0);
        let d = p.add_binary("d");
        let e = p.add_binary("e");
        p.add_row("r0", vec![(x, 1.0), (d, -5.0)], f64::NEG_INFINITY, 1.0);
        // unsorted, repeated and zero entries: merged
        p.add_row(
            "r1",
            vec![(e, 1.0), (x, 2.0), (e, 1.0), (d, 0.0)],
            -1.0,
            4.0,
        );
        p.add_row("empty", vec![], 0.0, 0.0);
        p
    }

    /// A re-posed problem with new bounds takes the built rows; with a new coefficient, a new
    /// variable kind or row sides turned infinite it is rebuilt; every time the result equals
    /// a context built from scratch.
    #[test]
    fn rebuilt_or_reused_equals_a_fresh_build() {
        let mut reused = Ctx::default();
        let p = problem();
        reused.build(&p);
        let mut p2 = p.clone();
        p2.vars[0].lb = -1.0;
        p2.vars[1].ub = 0.0;
        p2.rows[0].hi = 2.5;
        p2.rows[1].lo = f64::NEG_INFINITY; // locks change
        let mut p3 = p2.clone();
        p3.rows[1].coeffs[1].1 = 2.5;
        let mut p4 = p3.clone();
        p4.vars[0].binary = true;
        for (q, label) in [
            (&p2, "bounds"),
            (&p3, "coefficient"),
            (&p4, "binary"),
            (&p, "back"),
        ] {
            reused.build(q);
            let mut fresh = Ctx::default();
            fresh.build(q);
            assert_same(&reused, &fresh, label);
        }
        // after a big-M tightening of the built rows the same problem is rebuilt
        reused.build(&p);
        reused.rows.val[1] = -4.0;
        reused.build(&p);
        let mut fresh = Ctx::default();
        fresh.build(&p);
        assert_same(&reused, &fresh, "tightened");
    }
}
