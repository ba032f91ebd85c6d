//! Node relaxations: the QP's data with the binaries' regularization, the node's bounds, and
//! the result of the node's QP.

use super::*;

impl MiqpSolver {
    pub(super) fn apply_bounds(&mut self, ctx: &Ctx, fix: &[i8], base_lo: &[f64], base_hi: &[f64]) {
        for (k, &j) in ctx.bins.iter().enumerate() {
            if fix[k] >= 0 {
                let v = fix[k] as f64;
                self.qp.set_row_bounds(j, v, v);
            } else {
                self.qp.set_row_bounds(j, base_lo[j], base_hi[j]);
            }
        }
        // continuous bounds and rows are constant: set them once per solve (cheap to redo)
        for r in 0..base_lo.len() {
            if r >= ctx.lb.len() || ctx.bin_of_var[r] == usize::MAX {
                self.qp.set_row_bounds(r, base_lo[r], base_hi[r]);
            }
        }
    }
}
