//! One node of the search: propagation, relaxation, pseudocosts, reduced-cost fixing, rounding,
//! branching or a new incumbent; and the state the search carries from node to node.

use super::branching::{BranchScratch, Pseudocosts};
use super::ctx::Ctx;
use super::heuristics::RoundScratch;
use super::node::{Node, PState, Queue, Root};
use super::propagate::PropScratch;
use super::relax::Relaxed;
use super::settings::{MiqpResult, MiqpSettings};
use super::{Miqp, MiqpSolver};

/// Whether the search goes on after a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Flow {
    Continue,
    /// The relaxation is unbounded: so is the MIQP.
    Unbounded,
}

/// The state of one branch-and-bound solve.
pub(super) struct Search {
    /// Counters so far (status and bound are set at the end).
    pub(super) res: MiqpResult,
    pub(super) incumbent: Option<(f64, Vec<f64>)>,
    pub(super) queue: Queue,
    pub(super) pc: Pseudocosts,
    /// The least bound of a pruned node (the final bound when the tree is exhausted).
    pub(super) pruned_min: f64,
    /// Nodes dropped because no QP solver could solve them.
    pub(super) failures: usize,
    /// The last node's propagated bounds and fixings: a hot-started near child continues
    /// from them (valid when `have_last`).
    vlo: Vec<f64>,
    vhi: Vec<f64>,
    last_fix: Vec<i8>,
    have_last: bool,
    /// The node's relaxed point, and the rounding's candidate.
    x: Vec<f64>,
    xr: Vec<f64>,
    bs: BranchScratch,
}

impl Search {
    pub(super) fn new(
        n: usize,
        root: &Root,
        hint: Option<&[f64]>,
        s: &MiqpSettings,
        res: MiqpResult,
    ) -> Search {
        Search {
            res,
            incumbent: None,
            queue: Queue::new(&root.fix, hint, s.int_tol),
            pc: Pseudocosts::new(root.fix.len()),
            pruned_min: f64::INFINITY,
            failures: 0,
            vlo: vec![0.0; n],
            vhi: vec![0.0; n],
            last_fix: root.fix.clone(),
            have_last: false,
            x: Vec::with_capacity(n),
            xr: Vec::with_capacity(n),
            bs: BranchScratch::new(n),
        }
    }

    /// Nodes whose bound is not below this are pruned: the incumbent less the allowed gap.
    fn prune_level(&self, s: &MiqpSettings) -> f64 {
        match &self.incumbent {
            Some((obj, _)) => obj - s.abs_gap.max(s.rel_gap * obj.abs()),
            None => f64::INFINITY,
        }
    }

    /// Propagate the node's fixings: a hot near child from its parent's state, a far child
    /// from the state it carries, any other node from the root's. False: infeasible.
    fn propagate(
        &mut self,
        ctx: &Ctx,
        sc: &mut PropScratch,
        root: &Root,
        node: &mut Node,
        hot: bool,
    ) -> bool {
        let r = if hot && self.have_last {
            ctx.propagate_diff(
                &self.last_fix,
                &mut node.fix,
                &mut self.vlo,
                &mut self.vhi,
                sc,
            )
        } else if let Some(ps) = node.pstate.take() {
            self.vlo.copy_from_slice(&ps.lo);
            self.vhi.copy_from_slice(&ps.hi);
            ctx.propagate_diff(&ps.fix, &mut node.fix, &mut self.vlo, &mut self.vhi, sc)
        } else {
            ctx.propagate_from(
                &root.fix,
                &root.lo,
                &root.hi,
                &mut node.fix,
                &mut self.vlo,
                &mut self.vhi,
                sc,
            )
        };
        match r {
            Some(k) => {
                self.res.propagated_fixings += k;
                self.last_fix.copy_from_slice(&node.fix);
                self.have_last = true;
                true
            }
            None => {
                self.have_last = false;
                false
            }
        }
    }

    /// Take `obj, x` as the incumbent if it improves on it.
    fn offer(&mut self, obj: f64, x: Vec<f64>) {
        if self.incumbent.as_ref().is_none_or(|(o, _)| obj < *o) {
            self.incumbent = Some((obj, x));
        }
    }
}

impl MiqpSolver {
    /// Process one node taken from the queue (`hot`: the plunge's near child).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn process_node(
        &mut self,
        p: &Miqp,
        ctx: &Ctx,
        sc: &mut PropScratch,
        root: &Root,
        srch: &mut Search,
        rs: &mut RoundScratch,
        mut node: Node,
        hot: bool,
    ) -> Flow {
        let level = srch.prune_level(&self.settings);
        if node.bound >= level {
            srch.pruned_min = srch.pruned_min.min(node.bound);
            return Flow::Continue;
        }
        if self.settings.propagate && !srch.propagate(ctx, sc, root, &mut node, hot) {
            return Flow::Continue;
        }
        let (relax, lin_bound) =
            match self.relax_node(p, ctx, root, &node.fix, level, &mut srch.res, &mut srch.x) {
                Relaxed::Solved { relax, lin_bound } => (relax, lin_bound),
                Relaxed::Infeasible => return Flow::Continue,
                Relaxed::Cutoff => {
                    srch.pruned_min = srch.pruned_min.min(level);
                    return Flow::Continue;
                }
                Relaxed::Unbounded => return Flow::Unbounded,
                Relaxed::Failed => {
                    srch.failures += 1;
                    return Flow::Continue;
                }
                Relaxed::TimedOut => {
                    // open again: the search stops at its time check with this node's bound
                    srch.queue.next = Some(node);
                    return Flow::Continue;
                }
            };
        if node.depth == 0 && !node.hint && self.rescale_regularization(p, ctx, root, &srch.x) {
            // the root again, with the smaller regularization
            srch.queue.next = Some(node);
            return Flow::Continue;
        }
        if relax >= level {
            srch.pruned_min = srch.pruned_min.min(relax.max(node.bound));
            return Flow::Continue;
        }
        if let Some((k, up, pb, moved)) = node.branched {
            if pb.is_finite() {
                srch.pc
                    .record(k, up, (relax - pb).max(0.0) / moved.max(1e-6));
            }
        }
        let relax = relax.max(node.bound);
        let rc_moved =
            self.reduced_cost_fixing(ctx, &mut node.fix, lin_bound, level, &srch.x, &mut srch.res);
        // simple rounding: a candidate incumbent, or the first binary it cannot round
        let mut hard: Option<usize> = None;
        let mut rounded: Option<f64> = None;
        if self.settings.rounding {
            match ctx.simple_round(&srch.x, &node.fix, self.settings.int_tol, rs, &mut srch.xr) {
                Ok(()) => {
                    let obj = p.objective(&srch.xr);
                    if srch.incumbent.as_ref().is_none_or(|(o, _)| obj < *o)
                        && ctx.feasible(&srch.xr, self.settings.incumbent_tol)
                    {
                        rounded = Some(obj);
                    }
                }
                Err(k) => hard = Some(k),
            }
        }
        let (mut branch, max_dev) =
            self.branch_candidate(ctx, &node.fix, &srch.x, hard, &srch.pc, &mut srch.bs);
        if branch.is_none() && rc_moved {
            // integral apart from binaries just fixed by reduced costs at other values:
            // solve the node again with those fixings
            srch.queue.next = Some(Node {
                fix: node.fix,
                bound: relax,
                depth: node.depth,
                hint: node.hint,
                branched: None,
                pstate: None,
            });
            return Flow::Continue;
        }
        if branch.is_none() {
            // integral relaxation: polish with every binary fixed unless exactly integral
            let polished = if max_dev > 1e-12 {
                self.polish(ctx, root, &srch.x, &mut srch.res)
            } else {
                let mut xs = srch.x.clone();
                for &j in &ctx.bins {
                    xs[j] = xs[j].round();
                }
                Some(xs)
            };
            let tol = self.settings.incumbent_tol;
            if let Some(xs) = polished.filter(|xs| ctx.feasible(xs, tol)) {
                let obj = p.objective(&xs);
                // the relaxation's own objective at its (nearly integral) point: a polished
                // point much worse than it means the relaxation leaned on binaries integral
                // only within `int_tol` (a huge big-M): then the node is not solved yet
                let at_x = p.objective(&srch.x);
                let slack = self.settings.abs_gap.max(self.settings.rel_gap * obj.abs());
                srch.offer(obj, xs);
                if obj <= at_x + slack || at_x.is_nan() {
                    return Flow::Continue;
                }
            }
            // polishing failed or lost the relaxation's value: branch on the free binary that
            // moves its rows most
            branch = Self::most_influential(ctx, &node.fix, &srch.x);
            self.qp.clear_working_set();
            if branch.is_none() {
                srch.failures += 1;
                return Flow::Continue;
            }
        }
        let k = branch.unwrap_or(0);
        // Far children keep no working set: a best-bound pick starts from the factors of the
        // last node solved: on the UAV MPC that takes fewer than half the QP iterations of
        // re-installing the parent's working set, same trees (measured, see docs/solvers.md).
        let pstate = self.settings.propagate.then(|| {
            Box::new(PState {
                fix: srch.last_fix.clone(),
                lo: srch.vlo.clone(),
                hi: srch.vhi.clone(),
            })
        });
        srch.queue
            .branch(node, k, srch.x[ctx.bins[k]], relax, pstate);
        if let Some(obj) = rounded {
            // a new incumbent from rounding; polish its continuous part with every binary
            // fixed (the near child then starts from the polished working set)
            let mut best = (obj, srch.xr.clone());
            let tol = self.settings.incumbent_tol;
            if let Some(xs) = self
                .polish(ctx, root, &srch.xr, &mut srch.res)
                .filter(|xs| ctx.feasible(xs, tol))
            {
                let o = p.objective(&xs);
                if o < best.0 {
                    best = (o, xs);
                }
            }
            srch.incumbent = Some(best);
        }
        Flow::Continue
    }
}
