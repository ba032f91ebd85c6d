//! Root big-M coefficient tightening from the propagated bounds.

use super::ctx::Ctx;

impl Ctx {
    /// Coefficient tightening of one-sided rows on binaries (big-M rows), with the variable
    /// bounds `vlo`, `vhi` tightened by propagation at the root: for `a'x <= b` and a binary `k`
    /// whose one value makes the row redundant by a margin `d`, the coefficient (and for
    /// `a_k > 0` the right-hand side) shrinks by `d`. The integer-feasible set is unchanged, the
    /// relaxation is tighter. Changes the rows in place (coefficients keep their signs, so the
    /// pattern and the locks stay); true when something changed.
    pub(super) fn tighten_big_m(&mut self, vlo: &[f64], vhi: &[f64]) -> bool {
        let mut changed = false;
        for r in 0..self.m() {
            let (lo, hi) = (self.rlo[r], self.rhi[r]);
            let (sign, b0) = match (lo > f64::NEG_INFINITY, hi < f64::INFINITY) {
                (false, true) => (1.0, hi),
                (true, false) => (-1.0, -lo),
                _ => continue,
            };
            let (e0, e1) = (self.rows.ptr[r], self.rows.ptr[r + 1]);
            let mut b = b0;
            let mut maxact = 0.0;
            let mut finite = true;
            for e in e0..e1 {
                let (j, a) = (self.rows.idx[e], sign * self.rows.val[e]);
                let v = if a > 0.0 { a * vhi[j] } else { a * vlo[j] };
                if v.is_finite() {
                    maxact += v;
                } else {
                    finite = false;
                }
            }
            if !finite || maxact <= b {
                continue;
            }
            let mut row_changed = false;
            for e in e0..e1 {
                let (j, a) = (self.rows.idx[e], sign * self.rows.val[e]);
                let k = self.bin_of_var[j];
                if k == usize::MAX || vlo[j] == vhi[j] {
                    continue;
                }
                let tol = 1e-7 * (1.0 + b.abs());
                if a > 0.0 {
                    // x_k = 0 makes the row redundant by d
                    let d = b - (maxact - a);
                    if d > tol && d < a {
                        self.rows.val[e] = sign * (a - d);
                        b -= d;
                        maxact -= d;
                        row_changed = true;
                    }
                } else {
                    // x_k = 1 makes the row redundant by d
                    let d = b - (maxact + a);
                    if d > tol && d < -a {
                        self.rows.val[e] = sign * (a + d);
                        row_changed = true;
                    }
                }
            }
            if row_changed {
                changed = true;
                if sign > 0.0 {
                    self.rhi[r] = b;
                } else {
                    self.rlo[r] = -b;
                }
            }
        }
        if changed {
            self.refresh_columns();
        }
        changed
    }
}
