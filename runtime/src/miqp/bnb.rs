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
use super::presolve::{presolve_validated, PresolveOutcome, PresolveSettings, PresolveStats};
use super::{Miqp, MiqpError};
use crate::qp::{
    ActiveConstraint, ActiveSetSettings, ActiveSetSolver, ClarabelQp, DenseQp, LdpStatus, QpSolver,
    QpStatus,
};
use nalgebra::DVector;
use std::time::Instant;

/// Branching rule; in configuration files and the Python package `"earliest"`,
/// `"most_fractional"`, `"pseudocost"` ([`Branching::as_str`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Branching {
    /// The first fractional binary in variable order (earliest time step in MPC problems).
    #[serde(rename = "earliest")]
    EarliestIndex,
    /// The binary whose relaxed value is closest to 1/2 (ties: earliest).
    MostFractional,
    /// Pseudocosts (the average bound gain per unit change observed for each binary and
    /// direction during this solve; unknown ones take the average): the product score of both
    /// directions, among the fractional binaries in active rows and the first binary the
    /// rounding cannot place (ties: earliest).
    Pseudocost,
}

impl Branching {
    /// The name in configuration files (`earliest`, `most_fractional`, `pseudocost`).
    pub fn as_str(self) -> &'static str {
        match self {
            Branching::EarliestIndex => "earliest",
            Branching::MostFractional => "most_fractional",
            Branching::Pseudocost => "pseudocost",
        }
    }
}

/// Branch-and-bound settings.
#[derive(Debug, Clone)]
pub struct MiqpSettings {
    /// Absolute optimality gap: nodes with bound `>= incumbent - abs_gap` are pruned.
    pub abs_gap: f64,
    /// Relative optimality gap: nodes with bound `>= incumbent - rel_gap |incumbent|` are pruned.
    pub rel_gap: f64,
    /// A binary is integral when within `int_tol` of 0 or 1.
    pub int_tol: f64,
    /// Maximum number of relaxations (nodes).
    pub node_limit: usize,
    /// Wall-clock limit in seconds (`f64::INFINITY` for none).
    pub time_limit_s: f64,
    /// The weight `c` of `c/2 d^2 - c/2 d` added for binaries without quadratic cost.
    pub binary_regularization: f64,
    /// Branching rule.
    pub branching: Branching,
    /// Bound propagation on rows with binaries at every node.
    pub propagate: bool,
    /// Presolve (`miqp::presolve`) before branch-and-bound; solutions are mapped back.
    pub presolve: bool,
    /// Node bound also from the Lagrangian of the relaxation with `x^2 = x` on decoupled
    /// binaries (`ActiveSetSolver::linearized_binary_bound`): removes the weakening by a
    /// `c/2 (d^2 - d)` regularization at fractional binaries that no active row holds.
    pub linearized_bound: bool,
    /// Per node (not pruned by its bound), rounds of proximal re-centering of the binaries'
    /// `c/2 (d^2 - d)` term for the node bound (`ActiveSetSolver::recenter_binaries`; each
    /// round one warm QP re-solve): the bound then approaches the relaxation of the MIQP's own
    /// objective instead of the regularized one. 0: the plain Lagrangian bound only.
    pub bound_rounds: usize,
    /// Simple rounding of every node's relaxation (an incumbent whenever the fractional
    /// binaries can be rounded without violating a row); it also steers `EarliestIndex`
    /// branching to the first binary that cannot be rounded.
    pub rounding: bool,
    /// Settings of the node QP solver.
    pub qp: ActiveSetSettings,
}

impl Default for MiqpSettings {
    fn default() -> Self {
        MiqpSettings {
            abs_gap: 1e-6,
            rel_gap: 1e-6,
            int_tol: 1e-6,
            node_limit: 1_000_000,
            time_limit_s: f64::INFINITY,
            binary_regularization: 1.0,
            branching: Branching::EarliestIndex,
            propagate: true,
            presolve: true,
            linearized_bound: true,
            bound_rounds: 1,
            rounding: true,
            qp: ActiveSetSettings::default(),
        }
    }
}

impl MiqpSettings {
    /// Check that gaps and tolerances are finite and nonnegative, the limits positive.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("abs_gap", self.abs_gap),
            ("rel_gap", self.rel_gap),
            ("int_tol", self.int_tol),
            ("binary_regularization", self.binary_regularization),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} must be finite and >= 0, got {v}"));
            }
        }
        if self.int_tol >= 0.5 {
            return Err(format!("int_tol must be below 0.5, got {}", self.int_tol));
        }
        if self.time_limit_s.is_nan() || self.time_limit_s < 0.0 {
            return Err(format!(
                "time_limit_s must be >= 0, got {}",
                self.time_limit_s
            ));
        }
        if self.node_limit == 0 {
            return Err("node_limit must be positive".into());
        }
        self.qp.validate()
    }
}

/// How a branch-and-bound solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MiqpStatus {
    /// Optimal within the gap tolerances.
    Optimal,
    /// No binary assignment is feasible.
    Infeasible,
    /// Time limit hit (an incumbent and a bound may exist).
    TimeLimit,
    /// Node limit hit (an incumbent and a bound may exist).
    NodeLimit,
    /// The relaxation is unbounded below.
    Unbounded,
    /// Some relaxation failed numerically; the result is not proven.
    NumericalError,
}

impl MiqpStatus {
    /// Lower-case name (`optimal`, `infeasible`, `time_limit`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            MiqpStatus::Optimal => "optimal",
            MiqpStatus::Infeasible => "infeasible",
            MiqpStatus::TimeLimit => "time_limit",
            MiqpStatus::NodeLimit => "node_limit",
            MiqpStatus::Unbounded => "unbounded",
            MiqpStatus::NumericalError => "numerical_error",
        }
    }
}

/// The outcome of a branch-and-bound solve.
#[derive(Debug, Clone)]
pub struct MiqpResult {
    /// Final status.
    pub status: MiqpStatus,
    /// Objective of the incumbent (`NaN` when there is none).
    pub objective: f64,
    /// The incumbent (binaries exactly 0 or 1), if any.
    pub x: Option<Vec<f64>>,
    /// Proven lower bound (`+inf` when infeasible, `-inf` when unknown).
    pub best_bound: f64,
    /// `(objective - best_bound) / max(1, |objective|)` (`inf` without incumbent).
    pub gap: f64,
    /// Relaxations solved (branch-and-bound nodes, root included).
    pub nodes: usize,
    /// QP solves (nodes, warm-start incumbent, incumbent polishing, retries).
    pub qp_solves: usize,
    /// Inner QP iterations summed over all QP solves.
    pub qp_iterations: usize,
    /// Binaries fixed by bound propagation (summed over nodes).
    pub propagated_fixings: usize,
    /// Binaries fixed by reduced costs of the linearized Lagrangian bound (summed over nodes).
    pub reduced_cost_fixings: usize,
    /// Node relaxations that the active-set QP failed twice (cycling, iteration limit) and
    /// the interior-point reference (clarabel) solved instead.
    pub fallback_solves: usize,
    /// What presolve did (`None` when it was off or proved infeasibility).
    pub presolve: Option<PresolveStats>,
    /// Wall-clock time of the solve in seconds.
    pub solve_time_s: f64,
}

impl MiqpResult {
    /// No incumbent, nothing counted yet: status `Infeasible`, bound `+inf` (the start of a
    /// solve, and the result when presolve proves infeasibility).
    fn empty() -> Self {
        MiqpResult {
            status: MiqpStatus::Infeasible,
            objective: f64::NAN,
            x: None,
            best_bound: f64::INFINITY,
            gap: f64::INFINITY,
            nodes: 0,
            qp_solves: 0,
            qp_iterations: 0,
            propagated_fixings: 0,
            fallback_solves: 0,
            reduced_cost_fixings: 0,
            presolve: None,
            solve_time_s: 0.0,
        }
    }
}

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

struct Node {
    /// Per binary: -1 free, 0 or 1 fixed.
    fix: Vec<i8>,
    /// Lower bound inherited from the parent relaxation.
    bound: f64,
    depth: usize,
    /// In the subtree of the warm-start hint (searched first, then dropped).
    hint: bool,
    /// How this node was made: (binary, up branch, parent bound, distance moved).
    branched: Option<(usize, bool, f64, f64)>,
    /// The parent's propagated state (far children), to propagate only the difference.
    pstate: Option<Box<PState>>,
}

/// The root propagation done for the big-M tightening: the fixings it started from, its
/// outcome and its state.
struct RootState {
    fix0: Vec<i8>,
    result: Option<usize>,
    fix: Vec<i8>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

/// Bounds and fixings after a node's propagation.
struct PState {
    fix: Vec<i8>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

/// The bounds of one row.
#[derive(Clone, Copy)]
struct RowBounds {
    lo: f64,
    hi: f64,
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

    fn apply_bounds(&mut self, ctx: &Ctx, fix: &[i8], base_lo: &[f64], base_hi: &[f64]) {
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

/// The problem's rows and variables as the branch-and-bound uses them, kept in the solver and
/// rebuilt in place at every solve (no per-solve allocation once the sizes are reached).
#[derive(Debug, Clone, Default)]
struct Ctx {
    /// Binary variables, increasing.
    bins: Vec<usize>,
    /// Per variable: its index in `bins`, or `usize::MAX`.
    bin_of_var: Vec<usize>,
    /// Per variable: it is binary.
    is_bin: Vec<bool>,
    /// Variable bounds (binaries intersected with [0, 1]).
    lb: Vec<f64>,
    ub: Vec<f64>,
    /// All rows, coefficients merged (sorted by variable, no zeros), in compressed sparse rows:
    /// row `r` is `ri[rp[r]..rp[r + 1]]`, `rx[..]`; bounds `rlo`, `rhi` (after the big-M
    /// tightening once `tighten_big_m` ran). The QP's `A` is exactly these rows.
    rp: Vec<usize>,
    ri: Vec<usize>,
    rx: Vec<f64>,
    rlo: Vec<f64>,
    rhi: Vec<f64>,
    /// Per row: a propagation row (its given coefficient list was not empty).
    rprop: Vec<bool>,
    /// Number of propagation rows.
    nprop: usize,
    /// Columns of the propagation rows: variable `j` is in rows `cr[cp[j]..cp[j + 1]]` with
    /// coefficients `cx[..]` (rows increasing).
    cp: Vec<usize>,
    cr: Vec<usize>,
    cx: Vec<f64>,
    /// For each variable, rows that an increase (`.0`) or a decrease (`.1`) can violate
    /// ("locks"): a tie in rounding goes the way with fewer.
    locks: Vec<(u32, u32)>,
    /// `propagate_row` may skip a row side whose slack exceeds every term's range (off when
    /// some continuous variable's bounds cross: the skipped pass would report that).
    slack_skip: bool,
    /// Merge buffer.
    tmp: Vec<(usize, f64)>,
    /// Fill positions of `refresh_columns`.
    fill: Vec<usize>,
}

/// Scratch of the rounding heuristic (kept across solves).
#[derive(Debug, Clone, Default)]
struct RoundScratch {
    open: Vec<bool>,
    /// Per row (valid for the rows of open binaries only): activity of the placed variables,
    /// the least and largest contribution of the open binaries, and the row's bounds widened by
    /// the rounding tolerance (lower, upper).
    st: Vec<[f64; 5]>,
    /// The rows of the open binaries, and their marks (all false between calls).
    rows: Vec<usize>,
    need: Vec<bool>,
}

/// Scratch of the worklist propagation (kept across solves; the queue is empty and `queued`
/// all false between propagations).
#[derive(Debug, Clone, Default)]
struct PropScratch {
    queue: std::collections::VecDeque<usize>,
    queued: Vec<bool>,
}

impl PropScratch {
    fn reset(&mut self, rows: usize) {
        self.queue.clear();
        self.queued.clear();
        self.queued.resize(rows, false);
    }
}

impl Ctx {
    /// Rebuild from `p` (rows merged; columns and locks over the propagation rows).
    fn build(&mut self, p: &Miqp) {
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
        self.rp.clear();
        self.ri.clear();
        self.rx.clear();
        self.rlo.clear();
        self.rhi.clear();
        self.rprop.clear();
        self.rp.push(0);
        self.nprop = 0;
        for row in &p.rows {
            let plain = row.coeffs.windows(2).all(|w| w[0].0 < w[1].0);
            if plain {
                for &(j, a) in &row.coeffs {
                    if a != 0.0 {
                        self.ri.push(j);
                        self.rx.push(a);
                    }
                }
            } else {
                merge_into(&row.coeffs, &mut self.tmp);
                for &(j, a) in &self.tmp {
                    self.ri.push(j);
                    self.rx.push(a);
                }
            }
            self.rp.push(self.ri.len());
            self.rlo.push(row.lo);
            self.rhi.push(row.hi);
            let prop = !row.coeffs.is_empty();
            self.rprop.push(prop);
            self.nprop += usize::from(prop);
        }
        // columns (rows increasing) and locks
        self.cp.clear();
        self.cp.resize(n + 1, 0);
        for r in 0..m {
            if self.rprop[r] {
                for &j in &self.ri[self.rp[r]..self.rp[r + 1]] {
                    self.cp[j + 1] += 1;
                }
            }
        }
        for j in 0..n {
            self.cp[j + 1] += self.cp[j];
        }
        let nnz = self.cp[n];
        self.cr.clear();
        self.cr.resize(nnz, 0);
        self.cx.clear();
        self.cx.resize(nnz, 0.0);
        self.locks.clear();
        self.locks.resize(n, (0, 0));
        // fill positions: `cp[j]` is advanced while filling, then shifted back
        for r in 0..m {
            if !self.rprop[r] {
                continue;
            }
            let (lo, hi) = (self.rlo[r], self.rhi[r]);
            for e in self.rp[r]..self.rp[r + 1] {
                let (j, a) = (self.ri[e], self.rx[e]);
                let pos = self.cp[j];
                self.cr[pos] = r;
                self.cx[pos] = a;
                self.cp[j] += 1;
                let (up_hi, up_lo) = (a > 0.0, a < 0.0);
                if hi < f64::INFINITY {
                    if up_hi {
                        self.locks[j].0 += 1;
                    } else {
                        self.locks[j].1 += 1;
                    }
                }
                if lo > f64::NEG_INFINITY {
                    if up_lo {
                        self.locks[j].0 += 1;
                    } else {
                        self.locks[j].1 += 1;
                    }
                }
            }
        }
        for j in (1..=n).rev() {
            self.cp[j] = self.cp[j - 1];
        }
        self.cp[0] = 0;
    }

    /// Refresh the column coefficients `cx` from the rows (after `rx` changed; the pattern and
    /// the signs, hence the locks, are unchanged).
    fn refresh_columns(&mut self) {
        let n = self.lb.len();
        self.fill.clear();
        self.fill.extend_from_slice(&self.cp[..n]);
        for r in 0..self.rlo.len() {
            if !self.rprop[r] {
                continue;
            }
            for e in self.rp[r]..self.rp[r + 1] {
                let j = self.ri[e];
                self.cx[self.fill[j]] = self.rx[e];
                self.fill[j] += 1;
            }
        }
    }

    /// The variables of row `r`.
    fn row_vars(&self, r: usize) -> &[usize] {
        &self.ri[self.rp[r]..self.rp[r + 1]]
    }

    /// Number of rows.
    fn m(&self) -> usize {
        self.rlo.len()
    }

    /// The rows as a dense m x n column-major matrix (for the interior-point fallback).
    fn dense_a(&self) -> nalgebra::DMatrix<f64> {
        let (m, n) = (self.m(), self.lb.len());
        let mut a = nalgebra::DMatrix::zeros(m, n);
        for r in 0..m {
            for e in self.rp[r]..self.rp[r + 1] {
                a[(r, self.ri[e])] = self.rx[e];
            }
        }
        a
    }

    /// Bound propagation over the rows from the variable bounds: tightens the (local copies of
    /// the) continuous bounds `vlo`, `vhi` from activity bounds and fixes binaries whose other
    /// value would violate a row. `None` when a row cannot be satisfied, else the number of new
    /// binary fixings.
    fn propagate(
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
    fn propagate_from(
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
    fn propagate_diff(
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
                for &r in &self.cr[self.cp[j]..self.cp[j + 1]] {
                    if !sc.queued[r] {
                        sc.queued[r] = true;
                        sc.queue.push_back(r);
                    }
                }
            }
        }
        self.run_queue(fix, vlo, vhi, sc)
    }

    /// Simple rounding of a relaxation `x` (SCIP's "simple rounding", with actual slacks and a
    /// propagation over the binaries): the continuous part stays at `x`; a binary is rounded to
    /// a value for which every row it appears in can still be met by the binaries not yet
    /// rounded (their activity ranges). First those that only one value fits, a few sweeps,
    /// then the rest in index order to the nearer value (near a tie, the direction fewer rows
    /// lock). `Ok` leaves an integer-feasible point in `xr`; `Err(k)` names the first binary
    /// that neither value fits (a good branching candidate: the relaxation cannot be rounded
    /// past it).
    fn simple_round(
        &self,
        x: &[f64],
        fix: &[i8],
        int_tol: f64,
        rs: &mut RoundScratch,
        xr: &mut Vec<f64>,
    ) -> Result<(), usize> {
        xr.clear();
        xr.extend_from_slice(x);
        let nrow = self.m();
        rs.open.clear();
        rs.open.resize(x.len(), false);
        for (k, &j) in self.bins.iter().enumerate() {
            let near = x[j].round().clamp(0.0, 1.0);
            if fix[k] >= 0 && (x[j] - fix[k] as f64).abs() > int_tol {
                // fixed after the relaxation was solved (reduced costs): must fit like any
                // other rounding
                rs.open[j] = true;
            } else if fix[k] >= 0 {
                xr[j] = fix[k] as f64;
            } else if (x[j] - near).abs() <= int_tol {
                xr[j] = near;
            } else {
                rs.open[j] = true;
            }
        }
        // activities of the rows of the open binaries (no other row is looked at)
        rs.st.resize(nrow, [0.0; 5]);
        rs.need.resize(nrow, false);
        rs.rows.clear();
        for &j in self.bins.iter() {
            if rs.open[j] {
                for &r in &self.cr[self.cp[j]..self.cp[j + 1]] {
                    if !rs.need[r] {
                        rs.need[r] = true;
                        rs.rows.push(r);
                    }
                }
            }
        }
        for &r in &rs.rows {
            rs.need[r] = false;
            let (mut act, mut omin, mut omax) = (0.0, 0.0, 0.0);
            for e in self.rp[r]..self.rp[r + 1] {
                let (j, a) = (self.ri[e], self.rx[e]);
                if rs.open[j] {
                    omin += a.min(0.0);
                    omax += a.max(0.0);
                } else {
                    act += a * xr[j];
                }
            }
            let (lo, hi) = (self.rlo[r], self.rhi[r]);
            rs.st[r] = [
                act,
                omin,
                omax,
                lo - 1e-7 * (1.0 + lo.abs()),
                hi + 1e-7 * (1.0 + hi.abs()),
            ];
        }
        let fits = |rs: &RoundScratch, j: usize, t: f64| {
            let (c0, c1) = (self.cp[j], self.cp[j + 1]);
            self.cr[c0..c1]
                .iter()
                .zip(&self.cx[c0..c1])
                .all(|(&r, &a)| {
                    let [act, omin, omax, lo_t, hi_t] = rs.st[r];
                    let f = act + a * t;
                    let mn = omin - a.min(0.0);
                    let mx = omax - a.max(0.0);
                    f + mn <= hi_t && f + mx >= lo_t
                })
        };
        let commit = |rs: &mut RoundScratch, xr: &mut [f64], j: usize, t: f64| {
            let (c0, c1) = (self.cp[j], self.cp[j + 1]);
            for (&r, &a) in self.cr[c0..c1].iter().zip(&self.cx[c0..c1]) {
                let st = &mut rs.st[r];
                st[0] += a * t;
                st[1] -= a.min(0.0);
                st[2] -= a.max(0.0);
            }
            rs.open[j] = false;
            xr[j] = t;
        };
        let mut open_bins = self.bins.iter().filter(|&&j| rs.open[j]).count();
        for (k, &j) in self.bins.iter().enumerate() {
            if rs.open[j] && fix[k] >= 0 {
                let t = fix[k] as f64;
                if !fits(rs, j, t) {
                    return Err(k);
                }
                commit(rs, xr, j, t);
                open_bins -= 1;
            }
        }
        for _ in 0..4 {
            if open_bins == 0 {
                break;
            }
            let mut changed = false;
            for (k, &j) in self.bins.iter().enumerate() {
                if !rs.open[j] {
                    continue;
                }
                match (fits(rs, j, 0.0), fits(rs, j, 1.0)) {
                    (false, false) => return Err(k),
                    (true, false) => commit(rs, xr, j, 0.0),
                    (false, true) => commit(rs, xr, j, 1.0),
                    (true, true) => continue,
                }
                open_bins -= 1;
                changed = true;
            }
            if !changed {
                break;
            }
        }
        for (k, &j) in self.bins.iter().enumerate() {
            if open_bins == 0 {
                break;
            }
            if !rs.open[j] {
                continue;
            }
            let v0 = x[j];
            let near = if (v0 - 0.5).abs() < 0.1 {
                let (up, down) = self.locks[j];
                if up < down {
                    1.0
                } else {
                    0.0
                }
            } else {
                v0.round().clamp(0.0, 1.0)
            };
            let t = if fits(rs, j, near) {
                near
            } else if fits(rs, j, 1.0 - near) {
                1.0 - near
            } else {
                return Err(k);
            };
            commit(rs, xr, j, t);
            open_bins -= 1;
        }
        Ok(())
    }

    fn clear_queue(&self, sc: &mut PropScratch) {
        while let Some(r) = sc.queue.pop_front() {
            sc.queued[r] = false;
        }
    }

    fn run_queue(
        &self,
        fix: &mut [i8],
        vlo: &mut [f64],
        vhi: &mut [f64],
        sc: &mut PropScratch,
    ) -> Option<usize> {
        let before = fix.iter().filter(|&&v| v >= 0).count();
        // bounded work: continuous bounds can creep by small steps along cycles of rows
        let mut visits = 0usize;
        let max_visits = 3 * self.nprop + 100;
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
    fn propagate_row(
        &self,
        r: usize,
        fix: &mut [i8],
        vlo: &mut [f64],
        vhi: &mut [f64],
        sc: &mut PropScratch,
    ) -> bool {
        let (e0, e1) = (self.rp[r], self.rp[r + 1]);
        let (idx, val) = (&self.ri[e0..e1], &self.rx[e0..e1]);
        let row = RowBounds {
            lo: self.rlo[r],
            hi: self.rhi[r],
        };
        let (mut minf, mut mininf, mut maxf, mut maxinf) = (0.0, 0usize, 0.0, 0usize);
        // the largest range of a term and the size of the terms (finite parts)
        let (mut range, mut mag) = (0.0f64, 0.0f64);
        for (&j, &a) in idx.iter().zip(val) {
            let (lo_c, hi_c) = if a > 0.0 {
                (a * vlo[j], a * vhi[j])
            } else {
                (a * vhi[j], a * vlo[j])
            };
            if lo_c == f64::NEG_INFINITY {
                mininf += 1;
            } else {
                minf += lo_c;
                mag += lo_c.abs();
            }
            if hi_c == f64::INFINITY {
                maxinf += 1;
            } else {
                maxf += hi_c;
                mag += hi_c.abs();
            }
            let w = hi_c - lo_c;
            range = if w.is_nan() {
                f64::INFINITY
            } else {
                range.max(w)
            };
        }
        let tol_hi = 1e-9 * (1.0 + row.hi.abs());
        let tol_lo = 1e-9 * (1.0 + row.lo.abs());
        if mininf == 0 && minf > row.hi + tol_hi.max(1e-9 * minf.abs()) {
            return false;
        }
        if maxinf == 0 && maxf < row.lo - tol_lo.max(1e-9 * maxf.abs()) {
            return false;
        }
        let mut use_hi = row.hi < f64::INFINITY && mininf <= 1;
        let mut use_lo = row.lo > f64::NEG_INFINITY && maxinf <= 1;
        if self.slack_skip && range.is_finite() {
            // a side whose slack exceeds every term's range implies no bound (the tightening
            // below needs `hi - (minf - lo_c) < hi_c`, resp. `lo - (maxf - hi_c) > lo_c`, far
            // beyond the rounding of these sums): skip it
            if use_hi && mininf == 0 {
                let safety = 1e-9 * (row.hi.abs() + mag + range) + 1e-300;
                use_hi = row.hi - minf < range + safety;
            }
            if use_lo && maxinf == 0 {
                let safety = 1e-9 * (row.lo.abs() + mag + range) + 1e-300;
                use_lo = maxf - row.lo < range + safety;
            }
        }
        if !use_hi && !use_lo {
            return true;
        }
        for (&j, &a) in idx.iter().zip(val) {
            let (lo_c, hi_c) = if a > 0.0 {
                (a * vlo[j], a * vhi[j])
            } else {
                (a * vhi[j], a * vlo[j])
            };
            // implied bounds on a * x_j from the other terms
            let mut amax = f64::INFINITY; // a x_j <= amax
            let mut amin = f64::NEG_INFINITY; // a x_j >= amin
            if use_hi {
                let others = if lo_c == f64::NEG_INFINITY {
                    (mininf == 1).then_some(minf)
                } else {
                    (mininf == 0).then_some(minf - lo_c)
                };
                if let Some(o) = others {
                    amax = row.hi - o;
                }
            }
            if use_lo {
                let others = if hi_c == f64::INFINITY {
                    (maxinf == 1).then_some(maxf)
                } else {
                    (maxinf == 0).then_some(maxf - hi_c)
                };
                if let Some(o) = others {
                    amin = row.lo - o;
                }
            }
            let (mut nlo, mut nhi) = if a > 0.0 {
                (amin / a, amax / a)
            } else {
                (amax / a, amin / a)
            };
            if nlo.is_nan() {
                nlo = f64::NEG_INFINITY;
            }
            if nhi.is_nan() {
                nhi = f64::INFINITY;
            }
            let k = self.bin_of_var[j];
            let mut requeue = false;
            if k != usize::MAX {
                if fix[k] >= 0 {
                    continue;
                }
                let tol =
                    1e-9 * (1.0 + a.abs().recip() * (row.hi.abs().min(row.lo.abs()).min(1e12)));
                let must0 = nhi < 1.0 - tol.max(1e-9);
                let must1 = nlo > tol.max(1e-9);
                if must0 && must1 {
                    return false;
                }
                if must0 || must1 {
                    let v = if must0 { 0 } else { 1 };
                    fix[k] = v;
                    vlo[j] = v as f64;
                    vhi[j] = v as f64;
                    requeue = true;
                }
            } else {
                let (ol, oh) = (vlo[j], vhi[j]);
                let margin = |b: f64| 1e-7 * (1.0 + b.abs());
                if nlo > ol + margin(ol) && nlo.is_finite() {
                    vlo[j] = nlo;
                }
                if nhi < oh - margin(oh) && nhi.is_finite() {
                    vhi[j] = nhi;
                }
                if vlo[j] > vhi[j] + 1e-7 * (1.0 + vhi[j].abs()) {
                    return false;
                }
                // revisit the other rows only for a real change (1e-3 of the range)
                let width = if (oh - ol).is_finite() {
                    oh - ol
                } else {
                    1.0 + vlo[j].abs().max(vhi[j].abs()).min(1e6)
                };
                requeue = (vlo[j] - ol) > 5e-2 * width || (oh - vhi[j]) > 5e-2 * width;
            }
            if requeue {
                for &r2 in &self.cr[self.cp[j]..self.cp[j + 1]] {
                    if r2 != r && !sc.queued[r2] {
                        sc.queued[r2] = true;
                        sc.queue.push_back(r2);
                    }
                }
            }
        }
        true
    }
}

impl Ctx {
    /// Coefficient tightening of one-sided rows on binaries (big-M rows), with the variable
    /// bounds `vlo`, `vhi` tightened by propagation at the root: for `a'x <= b` and a binary `k`
    /// whose one value makes the row redundant by a margin `d`, the coefficient (and for
    /// `a_k > 0` the right-hand side) shrinks by `d`. The integer-feasible set is unchanged, the
    /// relaxation is tighter. Changes the rows in place (coefficients keep their signs, so the
    /// pattern and the locks stay); true when something changed.
    fn tighten_big_m(&mut self, vlo: &[f64], vhi: &[f64]) -> bool {
        let mut changed = false;
        for r in 0..self.m() {
            let (lo, hi) = (self.rlo[r], self.rhi[r]);
            let (sign, b0) = match (lo > f64::NEG_INFINITY, hi < f64::INFINITY) {
                (false, true) => (1.0, hi),
                (true, false) => (-1.0, -lo),
                _ => continue,
            };
            let (e0, e1) = (self.rp[r], self.rp[r + 1]);
            let mut b = b0;
            let mut maxact = 0.0;
            let mut finite = true;
            for e in e0..e1 {
                let (j, a) = (self.ri[e], sign * self.rx[e]);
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
                let (j, a) = (self.ri[e], sign * self.rx[e]);
                let k = self.bin_of_var[j];
                if k == usize::MAX || vlo[j] == vhi[j] {
                    continue;
                }
                let tol = 1e-7 * (1.0 + b.abs());
                if a > 0.0 {
                    // x_k = 0 makes the row redundant by d
                    let d = b - (maxact - a);
                    if d > tol && d < a {
                        self.rx[e] = sign * (a - d);
                        b -= d;
                        maxact -= d;
                        row_changed = true;
                    }
                } else {
                    // x_k = 1 makes the row redundant by d
                    let d = b - (maxact + a);
                    if d > tol && d < -a {
                        self.rx[e] = sign * (a + d);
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

/// `coeffs` merged into `out` (`merge_coeffs`), zeros dropped.
fn merge_into(coeffs: &[(usize, f64)], out: &mut Vec<(usize, f64)>) {
    super::merge_coeffs(coeffs, out);
    out.retain(|e| e.1 != 0.0);
}
