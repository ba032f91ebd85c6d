//! Branch-and-bound for `Miqp` over the dual active-set QP.
//!
//! * **Presolve** (`miqp::presolve`, on by default): propagation, fixings, redundant, singleton
//!   and duplicate rows, isolated variables; the reduced problem is solved and mapped back.
//!   Then a root big-M coefficient tightening (`tighten_big_m`).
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
mod ctx;
mod heuristics;
mod node;
mod propagate;
mod relax;
mod settings;

pub use settings::{Branching, MiqpResult, MiqpSettings, MiqpStatus};

use super::presolve::{presolve_validated, PresolveOutcome, PresolveSettings, PresolveStats};
use super::{Miqp, MiqpError};
use crate::qp::{
    ActiveConstraint, ActiveSetSettings, ActiveSetSolver, ClarabelQp, DenseQp, LdpStatus, QpSolver,
    QpStatus,
};
use ctx::Ctx;
use heuristics::RoundScratch;
use nalgebra::DVector;
use node::{Node, PState, RootState};
use propagate::PropScratch;
use std::time::Instant;

/// Solve `p` by branch-and-bound (a fresh solver; see `MiqpSolver` to reuse workspaces).
pub fn solve(p: &Miqp, settings: &MiqpSettings) -> Result<MiqpResult, MiqpError> {
    MiqpSolver::new(settings.clone()).solve(p, None)
}

/// Solve `p` with a warm-start binary assignment `hint` (one value per binary, in variable order).
pub fn solve_with_hint(
    p: &Miqp,
    settings: &MiqpSettings,
    hint: Option<&[f64]>,
) -> Result<MiqpResult, MiqpError> {
    MiqpSolver::new(settings.clone()).solve(p, hint)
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
        }
    }

    /// The settings.
    pub fn settings(&self) -> &MiqpSettings {
        &self.settings
    }

    /// Solve `p`, optionally starting from the binary assignment `hint` (one value per binary in
    /// variable order; `NaN` leaves a binary free; ignored if it has the wrong length or another
    /// value is not 0/1).
    pub fn solve(&mut self, p: &Miqp, hint: Option<&[f64]>) -> Result<MiqpResult, MiqpError> {
        let t0 = Instant::now();
        self.settings.validate().map_err(MiqpError::Settings)?;
        p.validate()?;
        if !self.settings.presolve {
            return self.solve_tightened(p, hint, t0);
        }
        let pre = match presolve_validated(p, &PresolveSettings::default(), false)? {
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
            self.solve_tightened(q, rhint.as_deref(), t0)?
        };
        if let Some(xr) = res.x.take() {
            let x = pre.postsolve(&xr);
            res.objective = p.objective(&x);
            res.x = Some(x);
        }
        res.presolve = Some(pre.stats.clone());
        res.solve_time_s = t0.elapsed().as_secs_f64();
        Ok(res)
    }

    /// Branch-and-bound on `p` after the root big-M coefficient tightening.
    fn solve_tightened(
        &mut self,
        p: &Miqp,
        hint: Option<&[f64]>,
        t0: Instant,
    ) -> Result<MiqpResult, MiqpError> {
        let mut ctx = std::mem::take(&mut self.ctx);
        let mut sc = std::mem::take(&mut self.prop);
        ctx.build(p);
        sc.reset(ctx.m());
        let mut root_state = None;
        if self.settings.propagate && !ctx.bins.is_empty() {
            // the root propagation of the tightening; when nothing changes, the main solve
            // starts from it (the same propagation) instead of repeating it
            let n = p.n();
            let mut fix = vec![-1i8; ctx.bins.len()];
            for (k, &j) in ctx.bins.iter().enumerate() {
                if ctx.lb[j] > 1e-9 {
                    fix[k] = 1;
                } else if ctx.ub[j] < 1.0 - 1e-9 {
                    fix[k] = 0;
                }
            }
            let fix0 = fix.clone();
            let mut vlo = vec![0.0; n];
            let mut vhi = vec![0.0; n];
            let r = ctx.propagate(&mut fix, &mut vlo, &mut vhi, &mut sc);
            let changed = r.is_some() && ctx.tighten_big_m(&vlo, &vhi);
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
        let res = self.solve_impl(p, &ctx, &mut sc, root_state, hint, t0);
        self.ctx = ctx;
        self.prop = sc;
        res
    }

    fn solve_impl(
        &mut self,
        p: &Miqp,
        ctx: &Ctx,
        sc: &mut PropScratch,
        root_state: Option<RootState>,
        hint: Option<&[f64]>,
        t0: Instant,
    ) -> Result<MiqpResult, MiqpError> {
        let s = self.settings.clone();
        let n = p.n();
        let bins = &ctx.bins[..];
        let nb = bins.len();
        let mut res = MiqpResult::empty();

        // Dense P, with the binary regularization where a binary has no quadratic cost; A is
        // the merged rows.
        let P = &mut self.h;
        P.clear();
        P.resize(n * n, 0.0);
        for (&(i, j), &v) in &p.quad {
            if i < n && j < n {
                P[j * n + i] += v;
                if i != j {
                    P[i * n + j] += v;
                }
            }
        }
        let f = &mut self.f;
        f.clear();
        f.extend_from_slice(&p.q);
        let c_reg = s.binary_regularization;
        let mut regularized = vec![false; n];
        for &j in bins {
            if P[j * n + j] == 0.0 && c_reg > 0.0 {
                P[j * n + j] += c_reg;
                f[j] -= 0.5 * c_reg;
                regularized[j] = true;
            }
        }
        if !self.qp.load_sparse(n, P, f, &ctx.rp, &ctx.ri, &ctx.rx) {
            return Err(MiqpError::NotFinite {
                context: "problem data".into(),
            });
        }
        if self.qp.is_regularized() && c_reg > 0.0 {
            for &j in bins {
                if !regularized[j] {
                    P[j * n + j] += c_reg;
                    f[j] -= 0.5 * c_reg;
                }
            }
            self.qp.load_sparse(n, P, f, &ctx.rp, &ctx.ri, &ctx.rx);
        }
        if self.qp.is_nonconvex() {
            return Err(MiqpError::NotConvex);
        }
        let (lb, ub) = (&ctx.lb[..], &ctx.ub[..]);
        let mut base_lo: Vec<f64> = Vec::with_capacity(n + ctx.m());
        let mut base_hi: Vec<f64> = Vec::with_capacity(n + ctx.m());
        base_lo.extend_from_slice(lb);
        base_hi.extend_from_slice(ub);
        base_lo.extend_from_slice(&ctx.rlo);
        base_hi.extend_from_slice(&ctx.rhi);

        // Root fixings from the binaries' bounds.
        let tol_b = 1e-9;
        let mut root_fix = vec![-1i8; nb];
        for (k, &j) in bins.iter().enumerate() {
            let can0 = lb[j] <= tol_b && ub[j] >= -tol_b;
            let can1 = lb[j] <= 1.0 + tol_b && ub[j] >= 1.0 - tol_b;
            match (can0, can1) {
                (true, true) => {}
                (true, false) => root_fix[k] = 0,
                (false, true) => root_fix[k] = 1,
                (false, false) => return Ok(self.finish(res, t0)),
            }
        }

        let mut incumbent: Option<(f64, Vec<f64>)> = None;
        let mut vlo = vec![0.0; n];
        let mut vhi = vec![0.0; n];
        let prune_level = |inc: &Option<(f64, Vec<f64>)>| match inc {
            Some((obj, _)) => obj - s.abs_gap.max(s.rel_gap * obj.abs()),
            None => f64::INFINITY,
        };
        let mut failures = 0usize;

        let mut open: Vec<Node> = Vec::new();
        let mut next: Option<Node> = None;
        let mut root = Node {
            fix: root_fix,
            bound: f64::NEG_INFINITY,
            depth: 0,
            hint: false,
            branched: None,
            pstate: None,
        };
        // The root's propagated state: every node starts from it.
        let mut root_lo = lb.to_vec();
        let mut root_hi = ub.to_vec();
        if s.propagate {
            let r = match root_state {
                Some(st) if st.fix0 == root.fix => {
                    root.fix = st.fix;
                    root_lo = st.lo;
                    root_hi = st.hi;
                    st.result
                }
                _ => ctx.propagate(&mut root.fix, &mut root_lo, &mut root_hi, sc),
            };
            match r {
                Some(k) => res.propagated_fixings += k,
                None => return Ok(self.finish_with(res, incumbent, f64::INFINITY, t0)),
            }
        }
        let root_fix = root.fix.clone();

        // Warm-start hint: a (partial) binary assignment, NaN = free. Its subtree is searched
        // first, depth first, within a node budget; the first incumbent found there (or the
        // exhausted budget) ends this phase and the remaining hint nodes are dropped, since the
        // full tree from the root covers them.
        let mut hint_budget = 0usize;
        if let Some(h) = hint {
            let valid = h.len() == nb
                && h.iter().all(|v| {
                    v.is_nan() || ((v - v.round()).abs() <= s.int_tol && (-0.5..1.5).contains(v))
                });
            if valid {
                let mut fix = root_fix.clone();
                let mut consistent = true;
                for (k, v) in h.iter().enumerate() {
                    if v.is_nan() {
                        continue;
                    }
                    let b = v.round() as i8;
                    if fix[k] >= 0 && fix[k] != b {
                        consistent = false;
                        break;
                    }
                    fix[k] = b;
                }
                if consistent {
                    let free = fix.iter().filter(|&&v| v < 0).count();
                    hint_budget = 20 + 2 * free;
                    next = Some(Node {
                        fix,
                        bound: f64::NEG_INFINITY,
                        depth: 0,
                        hint: true,
                        branched: None,
                        pstate: None,
                    });
                }
            }
        }
        open.push(root);
        self.qp.clear_working_set();
        let mut rs = std::mem::take(&mut self.round);
        let mut wsbuf: Vec<ActiveConstraint> = Vec::new();
        // pseudocosts per binary: (down sum, down count, up sum, up count)
        let mut pc = vec![(0.0f64, 0u32, 0.0f64, 0u32); nb];
        let mut pc_tot = [(0.0f64, 0u32); 2];
        let mut pc_avg = (1.0f64, 1.0f64);
        let mut active_var = vec![false; n];
        let mut xr: Vec<f64> = Vec::with_capacity(n);
        let mut last_fix = root_fix.clone();
        let mut have_last = false;
        let mut pruned_min = f64::INFINITY;
        let mut limit: Option<MiqpStatus> = None;
        let mut xbuf: Vec<f64> = Vec::with_capacity(n);

        loop {
            if next.is_none() && open.is_empty() {
                break;
            }
            if res.nodes >= s.node_limit {
                limit = Some(MiqpStatus::NodeLimit);
                break;
            }
            if t0.elapsed().as_secs_f64() > s.time_limit_s {
                limit = Some(MiqpStatus::TimeLimit);
                break;
            }
            if hint_budget > 0 && (incumbent.is_some() || res.nodes >= hint_budget) {
                // end of the hint phase: its nodes are covered by the root's tree
                hint_budget = 0;
                open.retain(|nd| !nd.hint);
                if next.as_ref().is_some_and(|nd| nd.hint) {
                    next = None;
                }
                self.qp.clear_working_set();
                continue;
            }
            let (mut node, hot) = match next.take() {
                Some(nd) => (nd, true),
                None => {
                    let idx = if incumbent.is_none() {
                        open.len() - 1
                    } else {
                        let mut best = 0;
                        for (i, nd) in open.iter().enumerate() {
                            let b = &open[best];
                            if nd.bound < b.bound || (nd.bound == b.bound && nd.depth > b.depth) {
                                best = i;
                            }
                        }
                        best
                    };
                    (open.swap_remove(idx), false)
                }
            };
            let level = prune_level(&incumbent);
            if node.bound >= level {
                pruned_min = pruned_min.min(node.bound);
                continue;
            }
            if s.propagate {
                // a hot-started near child continues from its parent's propagated state
                let r = if hot && have_last {
                    ctx.propagate_diff(&last_fix, &mut node.fix, &mut vlo, &mut vhi, sc)
                } else if let Some(ps) = node.pstate.take() {
                    // a far child continues from its parent's propagated state
                    vlo.copy_from_slice(&ps.lo);
                    vhi.copy_from_slice(&ps.hi);
                    ctx.propagate_diff(&ps.fix, &mut node.fix, &mut vlo, &mut vhi, sc)
                } else {
                    ctx.propagate_from(
                        &root_fix,
                        &root_lo,
                        &root_hi,
                        &mut node.fix,
                        &mut vlo,
                        &mut vhi,
                        sc,
                    )
                };
                match r {
                    Some(k) => {
                        res.propagated_fixings += k;
                        last_fix.copy_from_slice(&node.fix);
                        have_last = true;
                    }
                    None => {
                        have_last = false;
                        continue;
                    }
                }
            }
            self.apply_bounds(ctx, &node.fix, &base_lo, &base_hi);
            // re-centered costs (below) give no bound by the QP's own value: no cutoff then
            let centered = self.qp.is_centered();
            let cutoff = if level.is_finite() && !centered {
                level - p.c
            } else {
                f64::INFINITY
            };
            let mut st = self.qp.solve_rows(cutoff);
            res.nodes += 1;
            res.qp_solves += 1;
            res.qp_iterations += self.qp.iterations();
            if matches!(st, LdpStatus::IterationLimit | LdpStatus::NumericalError) {
                self.qp.clear_working_set();
                st = self.qp.solve_rows(cutoff);
                res.qp_solves += 1;
                res.qp_iterations += self.qp.iterations();
            }
            match st {
                LdpStatus::Optimal => {}
                LdpStatus::Infeasible => continue,
                LdpStatus::Cutoff => {
                    pruned_min = pruned_min.min(level);
                    continue;
                }
                LdpStatus::Unbounded => {
                    res.status = MiqpStatus::Unbounded;
                    res.best_bound = f64::NEG_INFINITY;
                    self.round = rs;
                    return Ok(self.finish(res, t0));
                }
                LdpStatus::IterationLimit | LdpStatus::NumericalError => {}
            }
            // the node's relaxation value and point: from the active-set QP, or (where it
            // failed twice, e.g. cycling on a degenerate infeasible node) from the
            // interior-point reference solver
            let mut relax;
            let mut lin_bound = None;
            xbuf.clear();
            if st == LdpStatus::Optimal {
                relax = if centered {
                    f64::NEG_INFINITY
                } else {
                    self.qp.ldp_objective() + p.c
                };
                xbuf.extend_from_slice(self.qp.x());
                if s.linearized_bound {
                    if let Some(lb) = self.qp.linearized_binary_bound(&ctx.is_bin) {
                        relax = relax.max(lb + p.c);
                        lin_bound = Some(lb + p.c);
                    }
                    // The node not pruned: proximal re-centering of the binaries'
                    // c/2 (d^2 - d) term at this node's point, a warm re-solve, the Lagrangian
                    // bound at its multipliers: the bound approaches the relaxation of the
                    // MIQP's own objective (on the UAV MPC one round takes median nodes from
                    // 267 to 10). The costs stay re-centered for the next nodes, whose solves
                    // are then proximal steps from their parent's point (also before an
                    // incumbent exists: measured, median QP iterations 465 -> 160 against
                    // re-centering only once there is one).
                    if lin_bound.is_some() {
                        for _ in 0..s.bound_rounds {
                            if relax >= level {
                                break;
                            }
                            self.qp.recenter_binaries(&ctx.is_bin);
                            let st2 = self.qp.solve_rows(f64::INFINITY);
                            res.qp_solves += 1;
                            res.qp_iterations += self.qp.iterations();
                            if st2 != LdpStatus::Optimal {
                                // keep this node's bound and point; plain costs from here
                                self.qp.uncenter();
                                self.qp.clear_working_set();
                                break;
                            }
                            // `lin_bound` goes with the latest reduced costs (for the fixing)
                            lin_bound = self
                                .qp
                                .linearized_binary_bound(&ctx.is_bin)
                                .map(|lb| lb + p.c);
                            if let Some(v) = lin_bound {
                                relax = relax.max(v);
                            }
                            xbuf.clear();
                            xbuf.extend_from_slice(self.qp.x());
                        }
                    }
                }
            } else {
                self.qp.clear_working_set();
                let (lo, hi) = (self.qp.row_lower(), self.qp.row_upper());
                let node_qp = DenseQp {
                    H: nalgebra::DMatrix::from_column_slice(n, n, &self.h),
                    f: DVector::from_column_slice(&self.f),
                    A: ctx.dense_a(),
                    bl: DVector::from_column_slice(&lo[n..]),
                    bu: DVector::from_column_slice(&hi[n..]),
                    lb: DVector::from_column_slice(&lo[..n]),
                    ub: DVector::from_column_slice(&hi[..n]),
                };
                let c = ClarabelQp::new().solve(&node_qp);
                res.qp_solves += 1;
                res.fallback_solves += 1;
                match c.status {
                    QpStatus::Optimal => {
                        relax = c.objective + p.c;
                        xbuf.extend_from_slice(c.x.as_slice());
                    }
                    QpStatus::Infeasible => continue,
                    _ => {
                        failures += 1;
                        continue;
                    }
                }
            }
            if relax >= level {
                pruned_min = pruned_min.min(relax.max(node.bound));
                continue;
            }
            if let Some((k, up, pb, fr)) = node.branched {
                if pb.is_finite() {
                    let gain = (relax - pb).max(0.0) / fr.max(1e-6);
                    if up {
                        pc[k].2 += gain;
                        pc[k].3 += 1;
                    } else {
                        pc[k].0 += gain;
                        pc[k].1 += 1;
                    }
                    pc_tot[usize::from(up)].0 += gain;
                    pc_tot[usize::from(up)].1 += 1;
                    for d in 0..2 {
                        let (sm, c) = pc_tot[d];
                        let a = if c > 0 { sm / c as f64 } else { 1.0 };
                        if d == 0 {
                            pc_avg.0 = a;
                        } else {
                            pc_avg.1 = a;
                        }
                    }
                }
            }
            let relax = relax.max(node.bound);
            // reduced-cost fixing: a free binary whose flip alone lifts the Lagrangian bound to
            // the pruning level keeps its preferred end in this subtree
            let mut rc_moved = false;
            if let (Some(lb), true) = (lin_bound, level.is_finite()) {
                let cs = self.qp.linearized_costs();
                for (k, &j) in bins.iter().enumerate() {
                    let c = cs[j];
                    if node.fix[k] < 0 && c != 0.0 && lb + c.abs() >= level {
                        let v: i8 = if c > 0.0 { 0 } else { 1 };
                        node.fix[k] = v;
                        res.reduced_cost_fixings += 1;
                        // the relaxation point no longer satisfies the node's fixings
                        rc_moved |= (xbuf[j] - f64::from(v)).abs() > s.int_tol;
                    }
                }
            }
            let x = &xbuf;
            // simple rounding: a candidate incumbent, or the first binary it cannot round
            let mut hard: Option<usize> = None;
            let mut rounded: Option<f64> = None;
            if s.rounding {
                match ctx.simple_round(x, &node.fix, s.int_tol, &mut rs, &mut xr) {
                    Ok(()) => {
                        let obj = p.objective(&xr);
                        if incumbent.as_ref().is_none_or(|(o, _)| obj < *o) {
                            rounded = Some(obj);
                        }
                    }
                    Err(k) => hard = Some(k),
                }
            }
            // binaries in an active row of the relaxation: where the rounding succeeds (or is
            // off), branching on one of them moves the bound; a binary that no active row holds
            // gives two children with the same bound
            let use_active = match s.branching {
                Branching::EarliestIndex => hard.is_none_or(|h| node.fix[h] >= 0),
                Branching::Pseudocost => true,
                Branching::MostFractional => false,
            };
            if use_active {
                self.qp.working_set_into(&mut wsbuf);
                for c in &wsbuf {
                    if c.row >= n {
                        for &j in ctx.row_vars(c.row - n) {
                            active_var[j] = true;
                        }
                    }
                }
            }
            // branching candidate among free binaries
            let mut branch: Option<usize> = None;
            let mut first_active: Option<usize> = None;
            let mut best_frac = -1.0;
            let mut max_dev = 0.0f64;
            for (k, &j) in bins.iter().enumerate() {
                if node.fix[k] >= 0 {
                    continue;
                }
                let dev = (x[j] - x[j].round()).abs();
                max_dev = max_dev.max(dev);
                if dev > s.int_tol {
                    match s.branching {
                        Branching::EarliestIndex => {
                            if !use_active {
                                branch = Some(hard.filter(|&h| node.fix[h] < 0).unwrap_or(k));
                                break;
                            }
                            if branch.is_none() {
                                branch = Some(k);
                            }
                            if active_var[j] {
                                first_active = Some(k);
                                break;
                            }
                        }
                        Branching::MostFractional => {
                            if dev > best_frac {
                                best_frac = dev;
                                branch = Some(k);
                            }
                        }
                        Branching::Pseudocost => {
                            if branch.is_none() {
                                branch = Some(k);
                            }
                            if active_var[j] || hard == Some(k) {
                                let f = x[j].clamp(0.0, 1.0);
                                let est = |sum: f64, cnt: u32, avg: f64| {
                                    if cnt > 0 {
                                        sum / cnt as f64
                                    } else {
                                        avg
                                    }
                                };
                                let dn = est(pc[k].0, pc[k].1, pc_avg.0) * f;
                                let up = est(pc[k].2, pc[k].3, pc_avg.1) * (1.0 - f);
                                let score = dn.max(1e-9) * up.max(1e-9);
                                if score > best_frac {
                                    best_frac = score;
                                    first_active = Some(k);
                                }
                            }
                        }
                    }
                }
            }
            if use_active {
                for c in &wsbuf {
                    if c.row >= n {
                        for &j in ctx.row_vars(c.row - n) {
                            active_var[j] = false;
                        }
                    }
                }
                if first_active.is_some() {
                    branch = first_active;
                }
            }
            if branch.is_none() && rc_moved {
                // integral apart from binaries just fixed by reduced costs at other values:
                // solve the node again with those fixings
                next = Some(Node {
                    fix: node.fix,
                    bound: relax,
                    depth: node.depth,
                    hint: node.hint,
                    branched: None,
                    pstate: None,
                });
                continue;
            }
            if branch.is_none() {
                // integral relaxation: polish with every binary fixed unless exactly integral
                let mut xs = x.to_vec();
                let mut ok = true;
                if max_dev > 1e-12 {
                    let mut fix = node.fix.clone();
                    for (k, &j) in bins.iter().enumerate() {
                        fix[k] = xs[j].round().clamp(0.0, 1.0) as i8;
                    }
                    self.apply_bounds(ctx, &fix, &base_lo, &base_hi);
                    let st = self.qp.solve_rows(f64::INFINITY);
                    res.qp_solves += 1;
                    res.qp_iterations += self.qp.iterations();
                    if st == LdpStatus::Optimal {
                        xs = self.qp.x().to_vec();
                    } else {
                        ok = false;
                    }
                }
                if ok {
                    for &j in bins {
                        xs[j] = xs[j].round();
                    }
                    let obj = p.objective(&xs);
                    if incumbent.as_ref().is_none_or(|(o, _)| obj < *o) {
                        incumbent = Some((obj, xs));
                    }
                    continue;
                }
                // polishing failed: branch on the least integral free binary
                let mut worst = -1.0;
                for (k, &j) in bins.iter().enumerate() {
                    if node.fix[k] < 0 && (x[j] - x[j].round()).abs() > worst {
                        worst = (x[j] - x[j].round()).abs();
                        branch = Some(k);
                    }
                }
                self.qp.clear_working_set();
                if branch.is_none() {
                    failures += 1;
                    continue;
                }
            }
            let k = branch.unwrap_or(0);
            let j = bins[k];
            let xj = xbuf[j];
            let near: i8 = if xj < 0.5 { 0 } else { 1 };
            // Far children keep no working set: a best-bound pick starts from the factors of the
            // last node solved (measured on the UAV MPC: median 1,902 QP iterations per solve
            // against 4,556 when re-installing the parent's working set, same trees).
            let mut far_fix = node.fix.clone();
            far_fix[k] = 1 - near;
            open.push(Node {
                fix: far_fix,
                bound: relax,
                depth: node.depth + 1,
                hint: node.hint,
                branched: Some((k, near == 0, relax, if near == 0 { 1.0 - xj } else { xj })),
                pstate: s.propagate.then(|| {
                    Box::new(PState {
                        fix: last_fix.clone(),
                        lo: vlo.clone(),
                        hi: vhi.clone(),
                    })
                }),
            });
            let mut near_fix = node.fix;
            near_fix[k] = near;
            next = Some(Node {
                fix: near_fix,
                bound: relax,
                depth: node.depth + 1,
                hint: node.hint,
                branched: Some((k, near == 1, relax, if near == 1 { 1.0 - xj } else { xj })),
                pstate: None,
            });
            if let Some(obj) = rounded {
                // a new incumbent from rounding; polish its continuous part with every binary
                // fixed (the near child then starts from the polished working set)
                let mut best = (obj, xr.clone());
                let mut fix = vec![0i8; nb];
                for (k, &j) in bins.iter().enumerate() {
                    fix[k] = xr[j].round().clamp(0.0, 1.0) as i8;
                }
                self.apply_bounds(ctx, &fix, &base_lo, &base_hi);
                let st = self.qp.solve_rows(f64::INFINITY);
                res.qp_solves += 1;
                res.qp_iterations += self.qp.iterations();
                if st == LdpStatus::Optimal {
                    let mut xs = self.qp.x().to_vec();
                    for &j in bins {
                        xs[j] = xs[j].round();
                    }
                    let o = p.objective(&xs);
                    if o < best.0 {
                        best = (o, xs);
                    }
                }
                incumbent = Some(best);
            }
        }

        let mut bound = pruned_min;
        if let Some(st) = limit {
            res.status = st;
            for nd in open.iter().chain(next.iter()) {
                bound = bound.min(nd.bound);
            }
        } else if failures > 0 {
            res.status = MiqpStatus::NumericalError;
        }
        self.round = rs;
        Ok(self.finish_with(res, incumbent, bound, t0))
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
