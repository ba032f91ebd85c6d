//! Settings, statuses and results of the branch-and-bound.

use crate::miqp::cuts::{CutSettings, CutStats};
use crate::miqp::presolve::{PresolveSettings, PresolveSettingsError, PresolveStats};
use crate::qp::{ActiveSetSettings, ActiveSetSettingsError};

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

/// Tolerances of the bound propagation at the nodes and in rounding (`miqp::propagation`'s
/// engine; presolve applies it with its own, [`PresolveSettings`]). Implied continuous bounds
/// only narrow the local bounds the propagation works on; they never enter a node QP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PropagationSettings {
    /// Continuous bounds, relative to `1 + |bound|`: a tightening smaller than this is not
    /// applied, and bounds crossing by more than this prove a node infeasible (1e-7).
    pub bound_tol: f64,
    /// A tightened continuous bound revisits the variable's other rows only when it moved by
    /// at least this fraction of the variable's range (5e-2): along cycles of rows, bounds
    /// would otherwise creep by small steps.
    pub requeue_fraction: f64,
    /// Row visits of one propagation, at most `visits_per_row` times the propagation rows,
    /// plus 100 (3).
    pub visits_per_row: usize,
}

impl Default for PropagationSettings {
    fn default() -> Self {
        PropagationSettings {
            bound_tol: 1e-7,
            requeue_fraction: 5e-2,
            visits_per_row: 3,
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
    /// How much the regularization may weaken the root relaxation, as a fraction of
    /// `1 + |its value|`: a larger `c` is scaled down at the root until it does not (0: `c`
    /// as given). Default 1e-3: on the plain sparse UAV problems, which `c = 1` leaves at the
    /// time limit, c falls to about 4e-3 and most are proven; see docs/solvers.md.
    pub regularization_budget: f64,
    /// Branching rule.
    pub branching: Branching,
    /// Bound propagation on rows with binaries at every node.
    pub propagate: bool,
    /// Relative feasibility tolerance of the propagation, the root fixings and the big-M
    /// tightening: a row violated by more than `feasibility_tol (1 + |bound|)` over the
    /// propagated bounds is infeasible; a binary's bound within it of 0 or 1 fixes it.
    pub feasibility_tol: f64,
    /// How the node propagation applies what it infers on continuous bounds.
    pub propagation: PropagationSettings,
    /// An incumbent (binaries set to exactly 0 or 1) must meet every row and bound within
    /// `incumbent_tol (1 + |bound|)`, plus `1e-9` times the sum of the row's `|a_j x_j|` for
    /// the rounding of that sum: a relaxation whose binaries are integral only within
    /// `int_tol` can lean on huge big-M coefficients, and rounding it must not hide that.
    pub incumbent_tol: f64,
    /// Presolve (`miqp::presolve`) before branch-and-bound; solutions are mapped back.
    pub presolve: bool,
    /// Settings of that presolve.
    pub presolve_settings: PresolveSettings,
    /// Root cuts (`miqp::cuts`: c-MIR from rows and aggregations of rows) on the presolved
    /// problem, before the branch-and-bound (`cuts.rounds = 0`: none).
    pub cuts: CutSettings,
    /// Presolve only once the trees need it: `Some(k)` solves the problem as given first and,
    /// when that search passes `k` nodes, restarts it presolved (a second solver, which keeps
    /// its own factorization; the first search's incumbent is its warm start); a solver's first
    /// solve, and a solve after one that took more than `k` nodes, presolve from the start (on
    /// that second solver, so that each keeps the factorization of its own kind of problem). `None`
    /// (default) or `Some(0)`: always presolve from the start. The receding-horizon case: a
    /// presolved problem's rows change with every step whose fixings change (a refactorization
    /// each time), the problem as posed keeps its rows; the presolved one is smaller per node.
    /// On in the condensed hybrid MPC (`HybridMpc`, 4 nodes); measured in docs/solvers.md.
    pub presolve_after_nodes: Option<usize>,
    /// Root big-M coefficient tightening from the propagated bounds. `None` (default): on,
    /// except in a condensed hybrid MPC (`HybridMpc` turns it off there). It tightens the
    /// relaxation, but the rows then depend on each instance's bounds, so a solver reused over
    /// receding-horizon steps refactors its node QP at every step; untightened, a step whose
    /// presolved problem has the rows of the previous one reuses the factorization. Measured
    /// in docs/solvers.md: off pays on the condensed MPCs, on is needed on the sparse form.
    pub tighten_big_m: Option<bool>,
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
    /// What the root cuts did (`None` when none was kept).
    pub cuts: Option<CutStats>,
    /// Wall-clock time of the solve in seconds.
    pub solve_time_s: f64,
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
            regularization_budget: 1e-3,
            branching: Branching::EarliestIndex,
            propagate: true,
            feasibility_tol: 1e-9,
            propagation: PropagationSettings::default(),
            incumbent_tol: 1e-6,
            presolve: true,
            presolve_settings: PresolveSettings::default(),
            cuts: CutSettings::default(),
            presolve_after_nodes: None,
            tighten_big_m: None,
            linearized_bound: true,
            bound_rounds: 1,
            rounding: true,
            qp: ActiveSetSettings::default(),
        }
    }
}

impl MiqpSettings {
    /// Check that gaps and tolerances are finite and nonnegative, the limits positive.
    pub fn validate(&self) -> Result<(), MiqpSettingsError> {
        for (name, v) in [
            ("abs_gap", self.abs_gap),
            ("rel_gap", self.rel_gap),
            ("int_tol", self.int_tol),
            ("feasibility_tol", self.feasibility_tol),
            ("binary_regularization", self.binary_regularization),
            ("regularization_budget", self.regularization_budget),
            ("incumbent_tol", self.incumbent_tol),
            ("propagation.bound_tol", self.propagation.bound_tol),
            (
                "propagation.requeue_fraction",
                self.propagation.requeue_fraction,
            ),
            ("cuts.min_efficacy", self.cuts.min_efficacy),
            ("cuts.min_gain", self.cuts.min_gain),
            ("cuts.min_closed", self.cuts.min_closed),
            ("cuts.after_root_times", self.cuts.after_root_times),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(MiqpSettingsError::Negative { name, value: v });
            }
        }
        if self.feasibility_tol >= 1e-2 {
            return Err(MiqpSettingsError::FeasibilityTol(self.feasibility_tol));
        }
        if self.int_tol >= 0.5 {
            return Err(MiqpSettingsError::IntTol(self.int_tol));
        }
        if self.time_limit_s.is_nan() || self.time_limit_s < 0.0 {
            return Err(MiqpSettingsError::TimeLimit(self.time_limit_s));
        }
        if self.node_limit == 0 {
            return Err(MiqpSettingsError::NodeLimit);
        }
        self.presolve_settings.validate()?;
        Ok(self.qp.validate()?)
    }
}

/// Why [`MiqpSettings::validate`] refused the settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MiqpSettingsError {
    /// A gap or tolerance that is not finite and nonnegative.
    #[error("{name} must be finite and >= 0, got {value}")]
    Negative {
        /// The field (`abs_gap`, `rel_gap`, `int_tol`, `feasibility_tol`,
        /// `binary_regularization`, `incumbent_tol`, `propagation.bound_tol`,
        /// `propagation.requeue_fraction`, `cuts.min_efficacy`, `cuts.min_gain`, `cuts.min_closed`, `cuts.after_root_times`).
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// `int_tol` of 0.5 or more (the value).
    #[error("int_tol must be below 0.5, got {0}")]
    IntTol(f64),
    /// `feasibility_tol` of 1e-2 or more (the value).
    #[error("feasibility_tol must be below 1e-2, got {0}")]
    FeasibilityTol(f64),
    /// A NaN or negative `time_limit_s` (the value).
    #[error("time_limit_s must be >= 0, got {0}")]
    TimeLimit(f64),
    /// `node_limit` is 0.
    #[error("node_limit must be positive")]
    NodeLimit,
    /// The presolve settings are invalid.
    #[error(transparent)]
    Presolve(#[from] PresolveSettingsError),
    /// The node QP settings are invalid.
    #[error(transparent)]
    Qp(#[from] ActiveSetSettingsError),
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

impl MiqpResult {
    /// No incumbent, nothing counted yet: status `Infeasible`, bound `+inf` (the start of a
    /// solve, and the result when presolve proves infeasibility).
    pub(super) fn empty() -> Self {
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
            cuts: None,
            solve_time_s: 0.0,
        }
    }
}
