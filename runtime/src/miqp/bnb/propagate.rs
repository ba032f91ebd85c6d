//! Bound propagation over the rows with binaries: activities from the variable bounds, a
//! worklist from the root's or the parent's propagated state; fixes binaries implied by big-M
//! rows and detects infeasible nodes.

use super::ctx::Ctx;
use crate::miqp::propagation::{binary_implication, term, Activity, BinaryImplication};

/// The bounds of one row.
#[derive(Clone, Copy)]
pub(super) struct RowBounds {
    pub(super) lo: f64,
    pub(super) hi: f64,
}

/// Scratch of the worklist propagation (kept across solves; the queue is empty and `queued`
/// all false between propagations).
#[derive(Debug, Clone, Default)]
pub(super) struct PropScratch {
    pub(super) queue: std::collections::VecDeque<usize>,
    pub(super) queued: Vec<bool>,
}

impl Ctx {
    /// Bound propagation over the rows from the variable bounds: tightens the (local copies of
    /// the) continuous bounds `vlo`, `vhi` from activity bounds and fixes binaries whose other
    /// value would violate a row. `None` when a row cannot be satisfied, else the number of new
    /// binary fixings.
    pub(super) fn propagate(
        &self,
        fix: &mut [i8],
        vlo: &mut [f64],
        vhi: &mut [f64],
        sc: &mut PropScratch,
    ) -> Option<usize> {
        vlo.copy_from_slice(&self.lb);
        vhi.copy_from_slice(&self.ub);
        for (k, &j) in self.bins.iter().enumerate() {
            if fix[k] >= 0 {
                vlo[j] = fix[k] as f64;
                vhi[j] = fix[k] as f64;
            } else {
                vlo[j] = 0.0;
                vhi[j] = 1.0;
            }
        }
        for r in 0..self.m() {
            if self.rprop[r] && !sc.queued[r] {
                sc.queued[r] = true;
                sc.queue.push_back(r);
            }
        }
        self.run_queue(fix, vlo, vhi, sc)
    }

    /// Propagation of a node from an already propagated ancestor state (`base_*`, e.g. the
    /// root's): the node's bounds are the base bounds with its extra fixings, and only the rows
    /// of the variables that differ are revisited (the base state is a fixpoint).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn propagate_from(
        &self,
        base_fix: &[i8],
        base_lo: &[f64],
        base_hi: &[f64],
        fix: &mut [i8],
        vlo: &mut [f64],
        vhi: &mut [f64],
        sc: &mut PropScratch,
    ) -> Option<usize> {
        vlo.copy_from_slice(base_lo);
        vhi.copy_from_slice(base_hi);
        self.propagate_diff(base_fix, fix, vlo, vhi, sc)
    }

    /// As `propagate_from`, with the base state already in `vlo`, `vhi`.
    pub(super) fn propagate_diff(
        &self,
        base_fix: &[i8],
        fix: &mut [i8],
        vlo: &mut [f64],
        vhi: &mut [f64],
        sc: &mut PropScratch,
    ) -> Option<usize> {
        for (k, &j) in self.bins.iter().enumerate() {
            if fix[k] >= 0 && fix[k] != base_fix[k] {
                if base_fix[k] >= 0 {
                    // contradicts a fixing implied at the base
                    self.clear_queue(sc);
                    return None;
                }
                vlo[j] = fix[k] as f64;
                vhi[j] = fix[k] as f64;
                for &r in &self.cols.idx[self.cols.ptr[j]..self.cols.ptr[j + 1]] {
                    if !sc.queued[r] {
                        sc.queued[r] = true;
                        sc.queue.push_back(r);
                    }
                }
            }
        }
        self.run_queue(fix, vlo, vhi, sc)
    }

    pub(super) fn clear_queue(&self, sc: &mut PropScratch) {
        while let Some(r) = sc.queue.pop_front() {
            sc.queued[r] = false;
        }
    }

    pub(super) fn run_queue(
        &self,
        fix: &mut [i8],
        vlo: &mut [f64],
        vhi: &mut [f64],
        sc: &mut PropScratch,
    ) -> Option<usize> {
        let before = fix.iter().filter(|&&v| v >= 0).count();
        // bounded work: continuous bounds can creep by small steps along cycles of rows
        let mut visits = 0usize;
        let max_visits = self.prop.visits_per_row * self.nprop + 100;
        while let Some(r) = sc.queue.pop_front() {
            sc.queued[r] = false;
            visits += 1;
            if visits > max_visits {
                self.clear_queue(sc);
                break;
            }
            if !self.propagate_row(r, fix, vlo, vhi, sc) {
                self.clear_queue(sc);
                return None;
            }
        }
        Some(fix.iter().filter(|&&v| v >= 0).count() - before)
    }

    /// One row: infeasibility test, implied bounds on each of its variables; queues the rows of
    /// the variables whose bounds changed. False when the row cannot be satisfied.
    pub(super) fn propagate_row(
        &self,
        r: usize,
        fix: &mut [i8],
        vlo: &mut [f64],
        vhi: &mut [f64],
        sc: &mut PropScratch,
    ) -> bool {
        let (e0, e1) = (self.rows.ptr[r], self.rows.ptr[r + 1]);
        let (idx, val) = (&self.rows.idx[e0..e1], &self.rows.val[e0..e1]);
        let row = RowBounds {
            lo: self.rlo[r],
            hi: self.rhi[r],
        };
        let act = Activity::of_row(idx.iter().copied().zip(val.iter().copied()), vlo, vhi);
        let tol_hi = self.tol * (1.0 + row.hi.abs());
        let tol_lo = self.tol * (1.0 + row.lo.abs());
        if act.min_exceeds(row.hi, tol_hi.max(self.tol * act.min.abs()))
            || act.max_below(row.lo, tol_lo.max(self.tol * act.max.abs()))
        {
            return false;
        }
        let sides = self.useful_sides(&act, row);
        if sides == (false, false) {
            return true;
        }
        for (&j, &a) in idx.iter().zip(val) {
            let (nlo, nhi) =
                act.implied_bounds(a, term(a, vlo[j], vhi[j]), (row.lo, row.hi), sides);
            let k = self.bin_of_var[j];
            let requeue = if k != usize::MAX {
                if fix[k] >= 0 {
                    continue;
                }
                let tol =
                    self.tol * (1.0 + a.abs().recip() * (row.hi.abs().min(row.lo.abs()).min(1e12)));
                let v = match binary_implication(nlo, nhi, tol.max(self.tol)) {
                    BinaryImplication::Neither => return false,
                    BinaryImplication::Free => continue,
                    BinaryImplication::Zero => 0,
                    BinaryImplication::One => 1,
                };
                fix[k] = v;
                vlo[j] = v as f64;
                vhi[j] = v as f64;
                true
            } else {
                match self.tighten_continuous(j, nlo, nhi, vlo, vhi) {
                    Some(requeue) => requeue,
                    None => return false,
                }
            };
            if requeue {
                for &r2 in &self.cols.idx[self.cols.ptr[j]..self.cols.ptr[j + 1]] {
                    if r2 != r && !sc.queued[r2] {
                        sc.queued[r2] = true;
                        sc.queue.push_back(r2);
                    }
                }
            }
        }
        true
    }

    /// The sides of the row that can imply a bound (`(lo side, hi side)`): usable ones, less
    /// those whose slack exceeds every term's range when `slack_skip` is on (the tightening
    /// needs `hi - (minf - lo_c) < hi_c`, resp. `lo - (maxf - hi_c) > lo_c`, far beyond the
    /// rounding of these sums).
    fn useful_sides(&self, act: &Activity, row: RowBounds) -> (bool, bool) {
        let (mut use_lo, mut use_hi) = act.usable_sides(row.lo, row.hi);
        if self.slack_skip && act.range.is_finite() {
            if use_hi && act.min_inf == 0 {
                let safety = self.tol * (row.hi.abs() + act.mag + act.range) + 1e-300;
                use_hi = row.hi - act.min < act.range + safety;
            }
            if use_lo && act.max_inf == 0 {
                let safety = self.tol * (row.lo.abs() + act.mag + act.range) + 1e-300;
                use_lo = act.max - row.lo < act.range + safety;
            }
        }
        (use_lo, use_hi)
    }

    /// Narrow the local bounds of continuous `j` to the implied `[nlo, nhi]` where that gains
    /// more than `propagation.bound_tol`; `None` when they cross, else whether the change is
    /// large enough (`propagation.requeue_fraction` of the range) to revisit `j`'s rows.
    fn tighten_continuous(
        &self,
        j: usize,
        nlo: f64,
        nhi: f64,
        vlo: &mut [f64],
        vhi: &mut [f64],
    ) -> Option<bool> {
        let (ol, oh) = (vlo[j], vhi[j]);
        let btol = self.prop.bound_tol;
        let margin = |b: f64| btol * (1.0 + b.abs());
        if nlo > ol + margin(ol) && nlo.is_finite() {
            vlo[j] = nlo;
        }
        if nhi < oh - margin(oh) && nhi.is_finite() {
            vhi[j] = nhi;
        }
        if vlo[j] > vhi[j] + margin(vhi[j]) {
            return None;
        }
        let width = if (oh - ol).is_finite() {
            oh - ol
        } else {
            1.0 + vlo[j].abs().max(vhi[j].abs()).min(1e6)
        };
        let f = self.prop.requeue_fraction;
        Some((vlo[j] - ol) > f * width || (oh - vhi[j]) > f * width)
    }
}

impl PropScratch {
    pub(super) fn reset(&mut self, rows: usize) {
        self.queue.clear();
        self.queued.clear();
        self.queued.resize(rows, false);
    }
}
