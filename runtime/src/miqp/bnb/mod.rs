//! Branch-and-bound for `Miqp` over the dual active-set QP.
//!
//! * **Presolve** (`miqp::presolve`, on by default): propagation, fixings, redundant, singleton
//!   and duplicate rows, isolated variables; the reduced problem is solved and mapped back.
//!   Then a root big-M coefficient tightening (`tighten_big_m`, unless
//!   `MiqpSettings::tighten_big_m` is off).
//! * **Relaxations** are solved by `ActiveSetSolver` (sparse rows; variables with a diagonal
//!   cost factored alone). Fixing a binary is a change of its bound row (`lo = hi`); the QP
//!   substitutes fixed decoupled variables out of its factorization.
//! * **Node bound:** the relaxation's optimum, raised by a Lagrangian bound of the relaxation
//!   with `x^2 = x` on decoupled binaries (`ActiveSetSolver::linearized_binary_bound`), which
//!   undoes the weakening by a `c/2 (d^2 - d)` regularization at binaries no active row holds.
//!   At every node not pruned, `bound_rounds` proximal re-centerings
//!   (`ActiveSetSolver::recenter_binaries`, a warm re-solve, the Lagrangian bound again) take
//!   the bound to about the relaxation of the MIQP's own objective; the costs stay re-centered
//!   for the following nodes, which then solve without cutoff and are bounded by the Lagrangian.
//! * **Node selection:** depth first (near child first, hot-started from the parent's final
//!   factors) until an incumbent exists, then best bound, each pick followed by a plunge down
//!   its near children. A (partial) warm-start assignment (e.g. the shifted previous MPC
//!   solution; `NaN` = free) is searched first, depth first within a node budget.
//! * **Incumbents:** integral relaxations (polished with every binary fixed) and, at every
//!   node, simple rounding of the relaxation with propagation over the binaries
//!   (`Ctx::simple_round`), polished by one QP when it improves the incumbent.
//! * **Branching** (`Branching`): by default the first binary the rounding cannot place, else
//!   the earliest fractional binary in an active row of the relaxation, else the earliest
//!   fractional one (time-step order in MPC problems); or the most fractional one; or
//!   pseudocosts. The near child fixes the binary at the side its relaxed value is closer to.
//! * **Far children** and best-bound picks start from the factors of the last node solved.
//! * **Pruning:** a node whose bound is not below `incumbent - max(abs_gap, rel_gap |incumbent|)`
//!   is dropped; relaxations run with that value as a cutoff, so the dual bound of the active-set
//!   iteration stops dominated nodes early.
//! * **Bound propagation** on rows with binaries at the root and at every node (activity bounds
//!   from the variable bounds, a worklist from the root's or the parent's propagated state):
//!   fixes binaries implied by big-M rows, detects infeasible nodes.
//! * **Semidefinite `P`:** binaries without cost get `c/2 d^2 - c/2 d` added to the objective
//!   (zero at d in {0, 1}, so integer optima are unchanged). If `P` is still singular, all
//!   binaries get it; any remaining singularity is handled by the QP's proximal iterations
//!   (without early cutoff).
#![allow(clippy::needless_range_loop)]

mod bigm;
mod branching;
mod ctx;
mod heuristics;
mod node;
mod propagate;
mod relax;
mod search;
mod settings;

pub use settings::{
    Branching, MiqpResult, MiqpSettings, MiqpSettingsError, MiqpStatus, PropagationSettings,
};

use super::cuts::{with_root_cuts, Origin};
use super::presolve::{presolve_validated, PresolveOutcome};
use super::{Miqp, MiqpError};
use crate::qp::ActiveSetSolver;
use ctx::Ctx;
use heuristics::RoundScratch;
use node::{root_fixings, Root, RootState};
use propagate::PropScratch;
use relax::{LoadedP, RegScale};
use search::{Flow, Search};
use std::time::Instant;

/// Solve `p` by branch-and-bound: shorthand for `MiqpSolver::new(settings).solve(p, None)`, the
/// one solve entry (which takes the warm-start hint and reuses workspaces across solves).
pub fn solve(p: &Miqp, settings: &MiqpSettings) -> Result<MiqpResult, MiqpError> {
    MiqpSolver::new(settings.clone()).solve(p, None)
}

/// A reusable branch-and-bound solver (keeps the QP workspace and factorization across solves
/// of problems with the same `P` and `A`, as in receding-horizon MPC, and the buffers of the
/// problem data, propagation and rounding).
#[derive(Debug, Clone)]
pub struct MiqpSolver {
    settings: MiqpSettings,
    qp: ActiveSetSolver,
    /// Rows, columns and variables of the problem being solved.
    ctx: Ctx,
    prop: PropScratch,
    round: RoundScratch,
    /// Dense `P` (n x n column-major) with the binary regularization, and `q` with it.
    h: Vec<f64>,
    f: Vec<f64>,
    /// The binary regularization `c` of the solve in progress (`binary_regularization`,
    /// scaled down at the root by `regularization_budget`).
    c_reg: f64,
    /// The binaries without quadratic cost (those `c` applies to), and the least `c` the
    /// scaling may reach; rescalings left.
    reg: RegScale,
    /// What the QP's `H` was built from.
    loaded_p: LoadedP,
    /// The presolving solver of the searches that pass `presolve_after_nodes`.
    escalated: Option<Box<MiqpSolver>>,
    /// With `presolve_after_nodes`: the next solve presolves from the start (the last one passed
    /// the budget, or there was none: a first solve would factor twice when it escalates).
    presolve_first: bool,
}

impl MiqpSolver {
    /// A solver with the given settings.
    pub fn new(settings: MiqpSettings) -> Self {
        let qp = ActiveSetSolver::new(settings.qp.clone());
        MiqpSolver {
            settings,
            qp,
            ctx: Ctx::default(),
            prop: PropScratch::default(),
            round: RoundScratch::default(),
            h: Vec::new(),
            f: Vec::new(),
            c_reg: 0.0,
            reg: RegScale::default(),
            loaded_p: LoadedP::default(),
            escalated: None,
            presolve_first: true,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &MiqpSettings {
        &self.settings
    }

    /// Forget what the last solves decide for the next (`presolve_after_nodes`' choice to
    /// presolve from the start): the next solve takes the path a new solver would. The
    /// factorizations stay (they only save time).
    pub fn forget_history(&mut self) {
        self.presolve_first = true;
        if let Some(e) = self.escalated.as_mut() {
            e.forget_history();
        }
    }

    /// Change the time limit of the next solves (s; NaN or negative is ignored, as
    /// [`MiqpSettings::validate`] would refuse it).
    pub fn set_time_limit(&mut self, seconds: f64) {
        if seconds >= 0.0 {
            self.settings.time_limit_s = seconds;
        }
    }

    /// Solve `p`, optionally starting from the binary assignment `hint` (one value per binary in
    /// variable order; `NaN` leaves a binary free; ignored if it has the wrong length or another
    /// value is not 0/1).
    pub fn solve(&mut self, p: &Miqp, hint: Option<&[f64]>) -> Result<MiqpResult, MiqpError> {
        let t0 = Instant::now();
        self.settings.validate().map_err(MiqpError::Settings)?;
        p.validate()?;
        if !self.settings.presolve {
            return self.solve_with_cuts(p, None, hint, t0);
        }
        let limit = self.settings.node_limit;
        if let Some(k) = self
            .settings
            .presolve_after_nodes
            .filter(|&k| k > 0 && k < limit)
        {
            let res = if self.presolve_first {
                // on the presolving solver: this one keeps the posed problem's factorization
                let rest = self.settings.time_limit_s - t0.elapsed().as_secs_f64();
                let mut r = self.presolving(limit, rest).solve(p, hint)?;
                r.solve_time_s = t0.elapsed().as_secs_f64();
                r
            } else {
                self.solve_escalating(p, hint, k, t0)?
            };
            // receding horizon: the next problem is much like this one
            self.presolve_first = res.nodes > k;
            return Ok(res);
        }
        self.solve_presolved(p, hint, t0)
    }

    /// Presolve, branch-and-bound on the reduced problem, postsolve.
    fn solve_presolved(
        &mut self,
        p: &Miqp,
        hint: Option<&[f64]>,
        t0: Instant,
    ) -> Result<MiqpResult, MiqpError> {
        let pre = match presolve_validated(p, &self.settings.presolve_settings, false)? {
            PresolveOutcome::Infeasible { .. } => {
                let res = MiqpResult::empty();
                return Ok(self.finish(res, t0));
            }
            PresolveOutcome::Reduced(pre) => pre,
        };
        // the hint on the kept binaries (a conflicting entry is dropped: NaN)
        let rhint: Option<Vec<f64>> = hint.and_then(|h| {
            let bins = p.binaries();
            (h.len() == bins.len()).then(|| {
                bins.iter()
                    .zip(h)
                    .filter(|(&j, _)| pre.value[j].is_none())
                    .map(|(_, &v)| v)
                    .collect()
            })
        });
        let q = &pre.problem;
        let mut res = if q.n() == 0 {
            let x: Vec<f64> = Vec::new();
            let obj = q.objective(&x);
            MiqpResult {
                status: MiqpStatus::Optimal,
                objective: obj,
                x: Some(x),
                best_bound: obj,
                gap: 0.0,
                ..MiqpResult::empty()
            }
        } else {
            let origin = Origin {
                problem: p,
                presolved: &pre,
            };
            self.solve_with_cuts(q, Some(origin), rhint.as_deref(), t0)?
        };
        if let Some(xr) = res.x.take() {
            let x = pre.postsolve(&xr);
            res.objective = p.objective(&x);
            if x.iter().all(|v| v.is_finite()) && res.objective.is_finite() {
                res.x = Some(x);
            } else {
                // a value presolve removed overflowed (coefficients near the float range):
                // no verdict rather than an incumbent that is not one
                res.status = MiqpStatus::NumericalError;
                res.objective = f64::NAN;
                res.gap = f64::INFINITY;
            }
        }
        res.presolve = Some(pre.stats.clone());
        res.solve_time_s = t0.elapsed().as_secs_f64();
        Ok(res)
    }

    /// The second solver of `presolve_after_nodes`, which presolves from the start (its own
    /// factorization, of the presolved problems), with this one's settings but `node_limit`
    /// nodes and `seconds` left.
    fn presolving(&mut self, node_limit: usize, seconds: f64) -> &mut MiqpSolver {
        let mut s = self.settings.clone();
        s.presolve_after_nodes = None;
        s.node_limit = node_limit;
        s.time_limit_s = seconds.max(0.0);
        let esc = self
            .escalated
            .get_or_insert_with(|| Box::new(MiqpSolver::new(s.clone())));
        esc.settings = s;
        esc
    }

    /// `MiqpSettings::presolve_after_nodes`: the search on `p` as given, within `k` nodes; past
    /// them, the presolved search by the second solver, warm-started from the incumbent.
    fn solve_escalating(
        &mut self,
        p: &Miqp,
        hint: Option<&[f64]>,
        k: usize,
        t0: Instant,
    ) -> Result<MiqpResult, MiqpError> {
        let limit = self.settings.node_limit;
        self.settings.node_limit = k;
        let first = self.solve_tightened(p, hint, t0, None);
        self.settings.node_limit = limit;
        let first = first?;
        if first.status != MiqpStatus::NodeLimit {
            return Ok(first);
        }
        let rest = self.settings.time_limit_s - t0.elapsed().as_secs_f64();
        let esc = self.presolving(limit.saturating_sub(first.nodes).max(1), rest);
        let bins = p.binaries();
        let from_incumbent: Option<Vec<f64>> = first
            .x
            .as_ref()
            .map(|x| bins.iter().map(|&j| x[j]).collect());
        let res = esc.solve(p, from_incumbent.as_deref().or(hint))?;
        Ok(self.finish(after_first(first, res), t0))
    }

    /// `q` with root cuts (`MiqpSettings::cuts`). `q` is the presolved problem of `origin`,
    /// whose problem as posed is separated too, or (`None`) the problem as given. With
    /// `cuts.after_nodes = k > 0` the search starts without cuts; at `k` nodes (or
    /// `cuts.after_root_times` times its root's time) the rounds run beside it, for at most as
    /// long as the search has taken, and if they close at least `cuts.min_closed` of the gap to
    /// its incumbent the search restarts on the problem with the cuts from that incumbent;
    /// otherwise it goes on as it was.
    fn solve_with_cuts(
        &mut self,
        q: &Miqp,
        origin: Option<Origin<'_>>,
        hint: Option<&[f64]>,
        t0: Instant,
    ) -> Result<MiqpResult, MiqpError> {
        let cs = self.settings.cuts;
        let limit = self.settings.node_limit;
        if cs.rounds == 0 || cs.after_nodes >= limit || !q.vars.iter().any(|v| v.binary) {
            return self.solve_tightened(q, hint, t0, None);
        }
        if cs.after_nodes == 0 {
            let cut = with_root_cuts(q, origin, None, &self.settings, t0);
            let qc = cut.as_ref().map_or(q, |c| &c.0);
            let mut res = self.solve_tightened(qc, hint, t0, None)?;
            res.cuts = cut.map(|c| c.1);
            return Ok(res);
        }
        // the closure runs once, while the search borrows `self`
        let mut settings = self.settings.clone();
        let mut cut = None;
        let mut at_k = |incumbent: Option<f64>| {
            // the rounds take at most as long as the search so far (their relaxations are
            // the root's size; on MIPLIB's l152lav they took all of a 20 s limit)
            settings.time_limit_s = settings.time_limit_s.min(2.0 * t0.elapsed().as_secs_f64());
            cut = with_root_cuts(q, origin, incumbent, &settings, t0).filter(|(_, st)| {
                let closed = st.root_bound_after - st.root_bound_before;
                incumbent.is_none_or(|z| closed >= cs.min_closed * (z - st.root_bound_before))
            });
            cut.is_some()
        };
        let probe = Some((cs.after_nodes, cs.after_root_times, &mut at_k as _));
        let first = self.solve_tightened(q, hint, t0, probe)?;
        let Some((qc, stats)) = cut else {
            return Ok(first);
        };
        let from_incumbent: Option<Vec<f64>> = first
            .x
            .as_ref()
            .map(|x| q.binaries().iter().map(|&j| x[j]).collect());
        self.settings.node_limit = limit.saturating_sub(first.nodes).max(1);
        let res = self.solve_tightened(&qc, from_incumbent.as_deref().or(hint), t0, None);
        self.settings.node_limit = limit;
        let mut res = after_first(first, res?);
        res.cuts = Some(stats);
        Ok(self.finish(res, t0))
    }

    /// Branch-and-bound on `p` after the root big-M coefficient tightening.
    fn solve_tightened(
        &mut self,
        p: &Miqp,
        hint: Option<&[f64]>,
        t0: Instant,
        probe: Probe<'_>,
    ) -> Result<MiqpResult, MiqpError> {
        let mut ctx = std::mem::take(&mut self.ctx);
        let mut sc = std::mem::take(&mut self.prop);
        ctx.build(p);
        ctx.tol = self.settings.feasibility_tol;
        if ctx.empty_row_violated() {
            // no QP certifies this (its rows are normalized); presolve removes such rows
            self.ctx = ctx;
            self.prop = sc;
            return Ok(self.finish(MiqpResult::empty(), t0));
        }
        ctx.prop = self.settings.propagation;
        sc.reset(ctx.m());
        let mut root_state = None;
        if self.settings.propagate && !ctx.bins.is_empty() {
            // the root propagation of the tightening; when nothing changes, the main solve
            // starts from it (the same propagation) instead of repeating it
            let n = p.n();
            let mut fix = vec![-1i8; ctx.bins.len()];
            for (k, &j) in ctx.bins.iter().enumerate() {
                if ctx.lb[j] > ctx.tol {
                    fix[k] = 1;
                } else if ctx.ub[j] < 1.0 - ctx.tol {
                    fix[k] = 0;
                }
            }
            let fix0 = fix.clone();
            let mut vlo = vec![0.0; n];
            let mut vhi = vec![0.0; n];
            let r = ctx.propagate(&mut fix, &mut vlo, &mut vhi, &mut sc);
            let changed = r.is_some()
                && self.settings.tighten_big_m != Some(false)
                && ctx.tighten_big_m(&vlo, &vhi);
            if !changed {
                root_state = Some(RootState {
                    fix0,
                    result: r,
                    fix,
                    lo: vlo,
                    hi: vhi,
                });
            }
        }
        let res = self.solve_impl(p, &ctx, &mut sc, root_state, hint, t0, probe);
        self.ctx = ctx;
        self.prop = sc;
        res
    }

    #[allow(clippy::too_many_arguments)] // the search's inputs, passed through from one caller
    fn solve_impl(
        &mut self,
        p: &Miqp,
        ctx: &Ctx,
        sc: &mut PropScratch,
        root_state: Option<RootState>,
        hint: Option<&[f64]>,
        t0: Instant,
        mut probe: Probe<'_>,
    ) -> Result<MiqpResult, MiqpError> {
        self.c_reg = self.settings.binary_regularization;
        self.qp
            .set_deadline(deadline(t0, self.settings.time_limit_s));
        self.reg
            .prepare(p, ctx, self.settings.regularization_budget > 0.0);
        self.load_relaxation(p, ctx)?;
        let mut res = MiqpResult::empty();
        let Some(root_fix) = root_fixings(ctx) else {
            return Ok(self.finish(res, t0));
        };
        let Some(root) = self.root(ctx, sc, root_fix, root_state, &mut res) else {
            return Ok(self.finish_with(res, None, f64::INFINITY, t0));
        };
        self.restrict_to_root(ctx, &root);
        let mut srch = Search::new(p.n(), &root, hint, &self.settings, res);
        self.qp.clear_working_set();
        let mut rs = std::mem::take(&mut self.round);
        let mut limit: Option<MiqpStatus> = None;
        let t_search = Instant::now();
        let mut root_time = f64::INFINITY;
        loop {
            if srch.queue.is_empty() {
                break;
            }
            if srch.res.nodes >= self.settings.node_limit {
                limit = Some(MiqpStatus::NodeLimit);
                break;
            }
            if root_time.is_infinite() && srch.res.nodes > 0 {
                root_time = t_search.elapsed().as_secs_f64();
            }
            if let Some((at, times, f)) = probe.as_mut() {
                let slow = t_search.elapsed().as_secs_f64() >= *times * root_time;
                if srch.res.nodes >= *at || (srch.res.nodes > 1 && slow) {
                    let stop = f(srch.incumbent.as_ref().map(|i| i.0));
                    probe = None;
                    if stop {
                        limit = Some(MiqpStatus::NodeLimit);
                        break;
                    }
                }
            }
            if t0.elapsed().as_secs_f64() > self.settings.time_limit_s {
                limit = Some(MiqpStatus::TimeLimit);
                break;
            }
            let q = &srch.queue;
            if q.hint_budget > 0 && (srch.incumbent.is_some() || srch.res.nodes >= q.hint_budget) {
                // end of the hint phase: its nodes are covered by the root's tree
                srch.queue.end_hint_phase();
                self.qp.clear_working_set();
                continue;
            }
            let (node, hot) = srch.queue.pick(srch.incumbent.is_some());
            if self.process_node(p, ctx, sc, &root, &mut srch, &mut rs, node, hot)
                == Flow::Unbounded
            {
                let mut res = srch.res;
                res.status = MiqpStatus::Unbounded;
                res.best_bound = f64::NEG_INFINITY;
                self.round = rs;
                return Ok(self.finish(res, t0));
            }
        }
        self.round = rs;
        let mut bound = srch.pruned_min;
        let mut res = srch.res;
        if let Some(st) = limit {
            res.status = st;
            bound = bound.min(srch.queue.open_bound());
        } else if srch.failures > 0 {
            res.status = MiqpStatus::NumericalError;
        }
        Ok(self.finish_with(res, srch.incumbent, bound, t0))
    }

    /// The root: its fixings propagated (or taken from the tightening's propagation when it
    /// started from the same fixings), and the QP's row bounds before any fixing. `None`: the
    /// propagation proved the problem infeasible.
    fn root(
        &self,
        ctx: &Ctx,
        sc: &mut PropScratch,
        mut fix: Vec<i8>,
        root_state: Option<RootState>,
        res: &mut MiqpResult,
    ) -> Option<Root> {
        let (lb, ub) = (&ctx.lb[..], &ctx.ub[..]);
        let mut base_lo: Vec<f64> = Vec::with_capacity(lb.len() + ctx.m());
        let mut base_hi: Vec<f64> = Vec::with_capacity(lb.len() + ctx.m());
        base_lo.extend_from_slice(lb);
        base_hi.extend_from_slice(ub);
        base_lo.extend_from_slice(&ctx.rlo);
        base_hi.extend_from_slice(&ctx.rhi);
        let mut lo = lb.to_vec();
        let mut hi = ub.to_vec();
        if self.settings.propagate {
            let r = match root_state {
                Some(st) if st.fix0 == fix => {
                    fix = st.fix;
                    lo = st.lo;
                    hi = st.hi;
                    st.result
                }
                _ => ctx.propagate(&mut fix, &mut lo, &mut hi, sc),
            };
            res.propagated_fixings += r?;
        }
        Some(Root {
            fix,
            lo,
            hi,
            base_lo,
            base_hi,
        })
    }

    fn finish(&self, mut res: MiqpResult, t0: Instant) -> MiqpResult {
        res.solve_time_s = t0.elapsed().as_secs_f64();
        res
    }

    fn finish_with(
        &self,
        mut res: MiqpResult,
        incumbent: Option<(f64, Vec<f64>)>,
        bound: f64,
        t0: Instant,
    ) -> MiqpResult {
        match incumbent {
            Some((obj, x)) => {
                if res.status == MiqpStatus::Infeasible {
                    res.status = MiqpStatus::Optimal;
                }
                res.best_bound = bound.min(obj);
                res.gap = (obj - res.best_bound) / obj.abs().max(1.0);
                res.objective = obj;
                res.x = Some(x);
            }
            None => {
                res.best_bound = bound;
                res.gap = f64::INFINITY;
            }
        }
        self.finish(res, t0)
    }
}

/// `seconds` after `t0` (`None` for an infinite or overflowing limit).
pub(super) fn deadline(t0: Instant, seconds: f64) -> Option<Instant> {
    std::time::Duration::try_from_secs_f64(seconds)
        .ok()
        .and_then(|d| t0.checked_add(d))
}

/// A hook of the search: at `.0` nodes, or once the search has taken `.1` times its root's
/// time, it calls `.2` with the incumbent's objective; `true` stops the search there (status
/// `NodeLimit`).
type Probe<'a> = Option<(usize, f64, &'a mut dyn FnMut(Option<f64>) -> bool)>;

/// A second search's result `res` after a first search that stopped at its node limit: the
/// counts summed, the better incumbent, the better of the two (valid) bounds.
fn after_first(first: MiqpResult, mut res: MiqpResult) -> MiqpResult {
    res.nodes += first.nodes;
    res.qp_solves += first.qp_solves;
    res.qp_iterations += first.qp_iterations;
    res.propagated_fixings += first.propagated_fixings;
    res.reduced_cost_fixings += first.reduced_cost_fixings;
    res.fallback_solves += first.fallback_solves;
    if first.x.is_some() && (res.x.is_none() || first.objective < res.objective) {
        // the second search stopped (a limit) before it had the first one's incumbent
        if res.status == MiqpStatus::Infeasible {
            // contradicts the first search's point: not a verdict
            res.status = MiqpStatus::NumericalError;
        }
        res.objective = first.objective;
        res.x = first.x;
    }
    if res.x.is_some() {
        // both bounds are valid
        res.best_bound = res.best_bound.max(first.best_bound).min(res.objective);
        res.gap = (res.objective - res.best_bound) / res.objective.abs().max(1.0);
    }
    res
}
