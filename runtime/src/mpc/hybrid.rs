//! Hybrid MPC: the finite-horizon MIQP of the paper's eq. (13) posed from a compiled MLD, and a
//! receding-horizon loop that uses the MLD itself as the plant.
//!
//! # The problem
//! With the MLD `x(k+1) = A x + B1 u + B2 d + B3 z + B5`, `y = C x + D1 u + D2 d + D3 z + D5`,
//! `E2 d + E3 z <= E1 u + E4 x + E5`, horizon `N`, measured state `x(0)` and previous input
//! `u(-1)`, the controller solves
//! ```text
//! min  sum_j (y(j) - ry(j))' Qy (.) + (x(j) - rx(j))' Qx (.)          j = 1..N (see below)
//!    + sum_j (u(j) - ru(j))' Qu (.) + (u(j) - u(j-1))' Qdu (.)
//!    + sum_j (z(j) - rz(j))' Qz (.) + (d(j) - rd(j))' Qd (.)           j = 0..N-1
//! s.t. the MLD dynamics and the rows of E at every step j = 0..N-1,
//!      input / input-increment bounds, state and output bounds on the predicted steps,
//!      an optional terminal polyhedron H x(N) <= h, d(j) binary (and Boolean u, x binary).
//! ```
//! A weight multiplies a squared error as written (`e'Qe`, no factor 1/2), as in eq. (13).
//! Outputs: when `y` has no feed-through from `u`, `d`, `z` (D1 = D2 = D3 = 0) the output cost and
//! bounds apply to `y(1)..y(N)`, which depend on the decisions (eq. 13); otherwise to
//! `y(0)..y(N-1)` (`y(N)` would need `u(N)`). State costs and bounds apply to `x(1)..x(N)`
//! (`Qx_N` may replace `Qx` at `x(N)`). The measured `x(0)` is never constrained: rows of E at
//! step 0 constrain the decisions `u(0), d(0), z(0)` given `x(0)`. MLD bounds (`ul, uu`, `zl, zu`,
//! `xl, xu` on `x(1)..x(N)`) are imposed: the big-M rows are only valid inside them.
//!
//! # Formulation: condensed (states eliminated)
//! Variables are `u(j), d(j), z(j)` per step, ordered by time step (`u(0), d(0), z(0), u(1), ...`),
//! so the branch-and-bound's earliest-index-first branching fixes the earliest decisions first.
//! Every predicted state is an affine function of `x(0)`, `u(-1)` and the variables; the rows of
//! E, the bounds and the costs are posed on those functions. Why condensed rather than sparse
//! (states as variables with equality rows):
//! * **Bound propagation** (the branch-and-bound fixes binaries from activity bounds of the rows
//!   computed from the variable bounds) is exact for each row over the reachable set in
//!   condensed form: a big-M row on `x(j)` sees the bounds of `u(0..j)`, which bound `x(j)`
//!   around the measured `x(0)`. In sparse form a row sees only the declared box of `x(j)`
//!   (e.g. the whole mission area), so it fixes almost nothing.
//! * **A positive definite Hessian:** states without cost (obstacle data, previous
//!   references, ...) are variables without cost in sparse form; the dual active-set QP then
//!   needs proximal iterations and loses its early cutoff. Condensed, the Hessian is positive
//!   definite as soon as the inputs have a cost (R on `u` or on increments) and the binaries are
//!   regularized (below).
//! * **Size:** the QP is dense, and states that no decision influences (obstacle right-hand
//!   sides, `C(k+1) = C(k)`) disappear into the right-hand sides.
//!
//! Boolean states must stay 0/1: where a predicted Boolean state is not an integer combination
//! of binaries (and of Boolean entries of `x(0)`), a binary variable with an equality row is
//! added for it. Rows without any variable (conditions on `x(0)` alone) are checked per solve;
//! a violated one makes the step infeasible without a solve.
//!
//! # Semidefinite cost on binaries
//! A binary `d` without cost gets `c/2 d^2 - c/2 d` (zero at 0 and 1, so every integer point
//! keeps its objective; relaxation bounds weaken by at most `c/8` per binary) with
//! `c = binary_regularization` (default: 1e-4 times the largest cost curvature of a
//! continuous variable; measured on the UAV model: 1e-2 gave 8,000+ nodes per solve, 1e-4 about
//! 700 with the same optima, 1e-5 and below numerical failures in the node QPs). Real `z` whose changes no cost sees (e.g. `z = d x` with several modes
//! feeding the same states) still leave the Hessian singular; the dual active-set QP would then
//! run proximal iterations (measured: seconds per MIQP on a 21-variable problem, and a
//! `NumericalError`). So when the Hessian is not clearly definite, every `z` gets `eps z^2`
//! (`aux_regularization`, default 1e-5 times the largest cost curvature: measured, 1e-6 still
//! left the QP cycling into its iteration limit). The branch-and-bound
//! then optimises the regularized cost (optimal for eq. 13 within `eps sum z^2`); the reported
//! objective is eq. (13) itself at the plan.
//!
//! # Per step
//! The problem is allocated once ([`HybridMpc::new`]). Each solve only rewrites the row bounds
//! (which depend on `x(0)` and `u(-1)`), the linear cost and the constant (which depend on the
//! references too). The branch-and-bound presolves each posed MIQP at its `x(0)` (obstacles
//! out of reach fix their binaries), so the node QP is factored once per step for the reduced
//! problem (sparse rows: under 1 % of the solve time in a profile of the UAV benchmark); the
//! previous solution's binaries shifted one step (the last step's left free) are searched
//! first.
#![allow(non_snake_case)]
#![allow(
    clippy::needless_range_loop,
    clippy::type_complexity,
    clippy::too_many_arguments
)]

use crate::miqp::{Miqp, MiqpError, MiqpResult, MiqpSettings, MiqpSolver, MiqpStatus};
use compiler::mld::{Mat, Mld};
use nalgebra::DMatrix;
use std::collections::HashMap;
use std::fmt;

pub mod closed_loop;
pub mod spec;
pub use closed_loop::{run_closed_loop, Applied, ClosedLoopResult, StepRecord};
pub use spec::{HybridSpec, ReferenceSchedule, RunSpec, SolverSpec, StateSpec, VecOrRows};

/// Why a hybrid MPC could not be built or a solve could not be posed (bad input; an infeasible
/// step is a status, not an error).
#[derive(Debug, Clone, PartialEq)]
pub enum HybridError {
    /// The MLD is malformed (shapes, NaN entries).
    Mld(String),
    /// The configuration is invalid (weights, bounds, horizon, settings).
    Config(String),
    /// A per-step input is invalid (state, previous input, reference).
    Input(String),
    /// The posed MIQP was refused by the solver.
    Solver(MiqpError),
    /// The plant (the MLD) could not be advanced.
    Plant(String),
}

impl fmt::Display for HybridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HybridError::Mld(s) => write!(f, "invalid MLD: {s}"),
            HybridError::Config(s) => write!(f, "invalid hybrid MPC configuration: {s}"),
            HybridError::Input(s) => write!(f, "invalid hybrid MPC input: {s}"),
            HybridError::Solver(e) => write!(f, "MIQP refused: {e}"),
            HybridError::Plant(s) => write!(f, "plant: {s}"),
        }
    }
}

impl std::error::Error for HybridError {}

/// A quadratic weight: diagonal (one entry per component) or a full symmetric PSD matrix
/// (read from a vector or an array of rows).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(untagged)]
pub enum Weight {
    /// `diag(w)`.
    Diag(Vec<f64>),
    /// A full matrix (rows).
    Full(Vec<Vec<f64>>),
}

impl Weight {
    /// The dense matrix after validation (dimension `dim`, finite, symmetric, PSD).
    fn matrix(&self, dim: usize, what: &str) -> Result<DMatrix<f64>, HybridError> {
        let err = |s: String| Err(HybridError::Config(format!("weight {what}: {s}")));
        let m = match self {
            Weight::Diag(w) => {
                if w.len() != dim {
                    return err(format!("has {} entries, expected {dim}", w.len()));
                }
                if let Some(v) = w.iter().find(|v| !v.is_finite()) {
                    return err(format!("entry {v} is not finite"));
                }
                if let Some(v) = w.iter().find(|v| **v < 0.0) {
                    return err(format!("entry {v} is negative"));
                }
                DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(w))
            }
            Weight::Full(rows) => {
                if rows.len() != dim || rows.iter().any(|r| r.len() != dim) {
                    return err(format!("must be {dim}x{dim}"));
                }
                let m = DMatrix::from_fn(dim, dim, |i, j| rows[i][j]);
                if m.iter().any(|v| !v.is_finite()) {
                    return err("has a NaN or infinite entry".into());
                }
                let scale = m.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                if (&m - m.transpose()).iter().any(|v| v.abs() > 1e-12 * scale) {
                    return err("is not symmetric".into());
                }
                if dim > 0 {
                    let ev = m.clone().symmetric_eigen().eigenvalues;
                    let min = ev.iter().fold(f64::INFINITY, |a, &v| a.min(v));
                    if min < -1e-10 * scale {
                        return err(format!(
                            "is not positive semidefinite (eigenvalue {min:.3e})"
                        ));
                    }
                }
                m
            }
        };
        Ok(m)
    }
}

/// A reference: constant over the horizon, or one vector per cost step (exactly `N` rows).
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// The same vector at every step.
    Constant(Vec<f64>),
    /// Row `t` is the reference of the `t`-th penalised step (`y(1)` or `u(0)` first).
    Trajectory(Vec<Vec<f64>>),
}

impl Reference {
    fn at(&self, t: usize) -> &[f64] {
        match self {
            Reference::Constant(v) => v,
            Reference::Trajectory(rows) => &rows[t],
        }
    }

    fn check(&self, dim: usize, n: usize, what: &str) -> Result<(), HybridError> {
        let bad = |s: String| Err(HybridError::Input(format!("reference {what}: {s}")));
        let rows: Vec<&Vec<f64>> = match self {
            Reference::Constant(v) => vec![v],
            Reference::Trajectory(r) => {
                if r.len() != n {
                    return bad(format!("has {} steps, expected the horizon {n}", r.len()));
                }
                r.iter().collect()
            }
        };
        for r in rows {
            if r.len() != dim {
                return bad(format!("has {} entries, expected {dim}", r.len()));
            }
            if r.iter().any(|v| !v.is_finite()) {
                return bad("has a NaN or infinite entry".into());
            }
        }
        Ok(())
    }
}

/// References of every penalised quantity (`None`: zero).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct References {
    /// Outputs.
    pub y: Option<Reference>,
    /// States.
    pub x: Option<Reference>,
    /// Inputs.
    pub u: Option<Reference>,
    /// Real auxiliaries.
    pub z: Option<Reference>,
    /// Binary auxiliaries.
    pub d: Option<Reference>,
}

/// Weights of eq. (13) (`None`: no such term).
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weights {
    /// On outputs against their reference.
    pub qy: Option<Weight>,
    /// On states against their reference, `x(1)..x(N)`.
    pub qx: Option<Weight>,
    /// On the terminal state `x(N)` instead of `qx`.
    pub qx_terminal: Option<Weight>,
    /// On inputs against their reference.
    pub qu: Option<Weight>,
    /// On input increments `u(j) - u(j-1)` (`u(-1)` the previous input).
    pub qdu: Option<Weight>,
    /// On real auxiliaries against their reference.
    pub qz: Option<Weight>,
    /// On binary auxiliaries against their reference.
    pub qd: Option<Weight>,
}

/// Bounds added to the MLD's own (`None`: none; entries may be infinite).
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Input lower bounds.
    pub u_min: Option<Vec<f64>>,
    /// Input upper bounds.
    pub u_max: Option<Vec<f64>>,
    /// Input-increment lower bounds.
    pub du_min: Option<Vec<f64>>,
    /// Input-increment upper bounds.
    pub du_max: Option<Vec<f64>>,
    /// State lower bounds on `x(1)..x(N)`.
    pub x_min: Option<Vec<f64>>,
    /// State upper bounds on `x(1)..x(N)`.
    pub x_max: Option<Vec<f64>>,
    /// Output lower bounds on the penalised output steps.
    pub y_min: Option<Vec<f64>>,
    /// Output upper bounds on the penalised output steps.
    pub y_max: Option<Vec<f64>>,
}

/// A terminal polyhedron `H x(N) <= h`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Terminal {
    /// Rows of `H` (each of length nx).
    pub H: Vec<Vec<f64>>,
    /// Right-hand side.
    pub h: Vec<f64>,
}

/// Configuration of a hybrid MPC.
#[derive(Debug, Clone)]
pub struct HybridConfig {
    /// Prediction horizon `N >= 1`.
    pub horizon: usize,
    /// Weights of the cost.
    pub weights: Weights,
    /// Extra bounds.
    pub bounds: Bounds,
    /// Optional terminal polyhedron.
    pub terminal: Option<Terminal>,
    /// `c` of `c/2 d^2 - c/2 d` on binaries without cost; `None`: 1e-4 times the largest
    /// diagonal entry of the cost Hessian (at least 1e-6).
    pub binary_regularization: Option<f64>,
    /// `eps` of `eps z^2` added on every real auxiliary when the Hessian is singular
    /// otherwise; `None`: 1e-5 times the largest diagonal entry of the cost Hessian if needed,
    /// else 0; `Some(0.0)`: never (the QP then runs proximal iterations).
    pub aux_regularization: Option<f64>,
    /// Branch-and-bound settings.
    pub solver: MiqpSettings,
}

impl Default for HybridConfig {
    fn default() -> Self {
        HybridConfig {
            horizon: 10,
            weights: Weights::default(),
            bounds: Bounds::default(),
            terminal: None,
            binary_regularization: None,
            aux_regularization: None,
            solver: MiqpSettings::default(),
        }
    }
}

/// An affine function `c + w . vars + th . theta` (sparse, merged, no zeros).
#[derive(Debug, Clone, Default, PartialEq)]
struct Aff {
    c: f64,
    w: Vec<(usize, f64)>,
    th: Vec<(usize, f64)>,
}

/// Dense accumulator for building `Aff` values.
struct Acc {
    c: f64,
    w: Vec<f64>,
    th: Vec<f64>,
}

impl Acc {
    fn new(nv: usize, nth: usize) -> Self {
        Acc {
            c: 0.0,
            w: vec![0.0; nv],
            th: vec![0.0; nth],
        }
    }
    fn clear(&mut self) {
        self.c = 0.0;
        self.w.iter_mut().for_each(|v| *v = 0.0);
        self.th.iter_mut().for_each(|v| *v = 0.0);
    }
    fn add(&mut self, a: &Aff, s: f64) {
        if s == 0.0 {
            return;
        }
        self.c += s * a.c;
        for &(j, v) in &a.w {
            self.w[j] += s * v;
        }
        for &(j, v) in &a.th {
            self.th[j] += s * v;
        }
    }
    fn take(&self) -> Aff {
        let sparse = |v: &[f64]| {
            v.iter()
                .enumerate()
                .filter(|(_, x)| **x != 0.0)
                .map(|(j, x)| (j, *x))
                .collect()
        };
        Aff {
            c: self.c,
            w: sparse(&self.w),
            th: sparse(&self.th),
        }
    }
}

/// A row `lo0 <= w . vars + th . theta <= hi0` of the MIQP: per step its bounds become
/// `lo0 - th . theta`, `hi0 - th . theta`.
#[derive(Debug, Clone)]
struct ParamRow {
    row: usize,
    lo0: f64,
    hi0: f64,
    th: Vec<(usize, f64)>,
}

/// A row without variables, checked per solve: `lo0 <= th . theta <= hi0`.
#[derive(Debug, Clone)]
struct CheckRow {
    lo0: f64,
    hi0: f64,
    th: Vec<(usize, f64)>,
    what: String,
}

/// Which reference a cost term tracks.
#[derive(Debug, Clone, Copy, PartialEq)]
enum RefOf {
    Y(usize),
    X(usize),
    U(usize),
    Z(usize),
    D(usize),
    Zero,
}

/// A cost term `e' Q e` with `e = exprs - ref`.
#[derive(Debug, Clone)]
struct CostTerm {
    exprs: Vec<Aff>,
    Q: DMatrix<f64>,
    of: RefOf,
}

/// Where the decisions of step `j` are.
#[derive(Debug, Clone)]
struct StepVars {
    u: usize,
    d: usize,
    z: usize,
}

/// The solution of one hybrid MPC step.
#[derive(Debug, Clone)]
pub struct HybridSolution {
    /// Branch-and-bound status.
    pub status: MiqpStatus,
    /// Objective of eq. (13) at the incumbent (`NaN` without one).
    pub objective: f64,
    /// Planned inputs `u(0)..u(N-1)` (empty without incumbent).
    pub u: Vec<Vec<f64>>,
    /// Planned binaries `d(0)..d(N-1)`.
    pub d: Vec<Vec<f64>>,
    /// Planned real auxiliaries `z(0)..z(N-1)`.
    pub z: Vec<Vec<f64>>,
    /// Predicted states `x(0)..x(N)`.
    pub x: Vec<Vec<f64>>,
    /// Whether the step was found infeasible before solving (a row on `x(0)` alone fails).
    pub presolve_infeasible: Option<String>,
    /// The branch-and-bound result (nodes, QP iterations, times; default when not solved).
    pub stats: Option<MiqpResult>,
    /// Wall time of posing and solving, seconds.
    pub solve_time_s: f64,
}

impl HybridSolution {
    /// Whether a plan (incumbent) exists.
    pub fn has_plan(&self) -> bool {
        !self.u.is_empty()
    }
    /// Branch-and-bound nodes (0 when not solved).
    pub fn nodes(&self) -> usize {
        self.stats.as_ref().map_or(0, |s| s.nodes)
    }
    /// QP iterations summed over the branch-and-bound (0 when not solved).
    pub fn qp_iterations(&self) -> usize {
        self.stats.as_ref().map_or(0, |s| s.qp_iterations)
    }
}

/// A hybrid MPC: the MIQP of eq. (13) allocated once, re-posed per step.
#[derive(Debug, Clone)]
pub struct HybridMpc {
    mld: Mld,
    n: usize,
    miqp: Miqp,
    solver: MiqpSolver,
    steps: Vec<StepVars>,
    /// Predicted states `x(0)..x(N)` as affine functions.
    xs: Vec<Vec<Aff>>,
    param_rows: Vec<ParamRow>,
    check_rows: Vec<CheckRow>,
    costs: Vec<CostTerm>,
    q_const: Vec<f64>,
    /// Per binary variable (in variable order): (step, key) with key u: i, d: nu + i,
    /// x: nu + nd + i.
    bin_keys: Vec<(usize, usize)>,
    /// For each (step, key): the variable index of that binary, if any.
    bin_table: Vec<Vec<Option<usize>>>,
    theta: Vec<f64>,
    last_hint: Option<Vec<f64>>,
    out_from: usize,
    binary_reg: f64,
    aux_reg: f64,
    z_vars: Vec<usize>,
    /// The binary variables, increasing (the structure never changes).
    bins: Vec<usize>,
}

fn check_vec(v: &Option<Vec<f64>>, dim: usize, what: &str) -> Result<(), HybridError> {
    if let Some(v) = v {
        if v.len() != dim {
            return Err(HybridError::Config(format!(
                "{what} has {} entries, expected {dim}",
                v.len()
            )));
        }
        if v.iter().any(|x| x.is_nan()) {
            return Err(HybridError::Config(format!("{what} has a NaN entry")));
        }
    }
    Ok(())
}

fn mat_nonfinite(m: &Mat) -> bool {
    m.data.iter().any(|v| !v.is_finite())
}

fn pick(v: &Option<Vec<f64>>, i: usize, default: f64) -> f64 {
    v.as_ref().map_or(default, |v| v[i])
}

impl HybridMpc {
    /// Build the MIQP structure for `mld` and `cfg` (validated; allocated once).
    pub fn new(mld: &Mld, cfg: HybridConfig) -> Result<Self, HybridError> {
        mld.check_shapes().map_err(HybridError::Mld)?;
        for (name, m) in [
            ("A", &mld.A),
            ("B1", &mld.B1),
            ("B2", &mld.B2),
            ("B3", &mld.B3),
            ("C", &mld.C),
            ("D1", &mld.D1),
            ("D2", &mld.D2),
            ("D3", &mld.D3),
            ("E1", &mld.E1),
            ("E2", &mld.E2),
            ("E3", &mld.E3),
            ("E4", &mld.E4),
        ] {
            if mat_nonfinite(m) {
                return Err(HybridError::Mld(format!(
                    "{name} has a NaN or infinite entry"
                )));
            }
        }
        for (name, v) in [("B5", &mld.B5), ("D5", &mld.D5), ("E5", &mld.E5)] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(HybridError::Mld(format!(
                    "{name} has a NaN or infinite entry"
                )));
            }
        }
        for (name, v) in [
            ("xl", &mld.xl),
            ("xu", &mld.xu),
            ("ul", &mld.ul),
            ("uu", &mld.uu),
            ("zl", &mld.zl),
            ("zu", &mld.zu),
        ] {
            if v.iter().any(|x| x.is_nan()) {
                return Err(HybridError::Mld(format!("{name} has a NaN entry")));
            }
        }
        let N = cfg.horizon;
        if N == 0 {
            return Err(HybridError::Config("horizon must be at least 1".into()));
        }
        cfg.solver.validate().map_err(HybridError::Config)?;
        let (nx, nu, ny, nd, nz) = (mld.nx, mld.nu, mld.ny, mld.nd, mld.nz);
        let b = &cfg.bounds;
        check_vec(&b.u_min, nu, "u_min")?;
        check_vec(&b.u_max, nu, "u_max")?;
        check_vec(&b.du_min, nu, "du_min")?;
        check_vec(&b.du_max, nu, "du_max")?;
        check_vec(&b.x_min, nx, "x_min")?;
        check_vec(&b.x_max, nx, "x_max")?;
        check_vec(&b.y_min, ny, "y_min")?;
        check_vec(&b.y_max, ny, "y_max")?;
        if let Some(t) = &cfg.terminal {
            if t.H.len() != t.h.len() || t.H.iter().any(|r| r.len() != nx) {
                return Err(HybridError::Config(format!(
                    "terminal: H must have nx = {nx} columns and as many rows as h ({})",
                    t.h.len()
                )));
            }
            if t.H.iter().flatten().chain(&t.h).any(|v| v.is_nan()) {
                return Err(HybridError::Config("terminal: NaN entry".into()));
            }
            if t.H.iter().flatten().any(|v| !v.is_finite()) {
                return Err(HybridError::Config("terminal: infinite entry in H".into()));
            }
        }
        let w = &cfg.weights;
        let mats = |wt: &Option<Weight>, dim: usize, what: &str| {
            wt.as_ref().map(|w| w.matrix(dim, what)).transpose()
        };
        let Qy = mats(&w.qy, ny, "qy")?;
        let Qx = mats(&w.qx, nx, "qx")?;
        let QxN = mats(&w.qx_terminal, nx, "qx_terminal")?;
        let Qu = mats(&w.qu, nu, "qu")?;
        let Qdu = mats(&w.qdu, nu, "qdu")?;
        let Qz = mats(&w.qz, nz, "qz")?;
        let Qd = mats(&w.qd, nd, "qd")?;
        for (what, v) in [
            ("binary_regularization", cfg.binary_regularization),
            ("aux_regularization", cfg.aux_regularization),
        ] {
            if let Some(c) = v {
                if !(c.is_finite() && c >= 0.0) {
                    return Err(HybridError::Config(format!(
                        "{what} must be finite and >= 0, got {c}"
                    )));
                }
            }
        }

        let nth = nx + nu;
        let mut miqp = Miqp::new(format!("hybrid_mpc_{}", mld.name));
        let nmax = N * (nu + nd + nz + nx);
        let mut acc = Acc::new(nmax, nth);
        let mut steps = Vec::with_capacity(N);
        let mut bin_keys = Vec::new();
        let mut bin_table = vec![vec![None; nu + nd + nx]; N];
        let mut param_rows = Vec::new();
        let mut check_rows = Vec::new();
        let name_of = |v: &[String], i: usize, p: &str| {
            v.get(i).cloned().unwrap_or_else(|| format!("{p}{}", i + 1))
        };

        // x(0) = theta[0..nx]
        let x0: Vec<Aff> = (0..nx)
            .map(|i| Aff {
                c: 0.0,
                w: vec![],
                th: vec![(i, 1.0)],
            })
            .collect();
        let mut xs = vec![x0];
        let var_aff = |j: usize| Aff {
            c: 0.0,
            w: vec![(j, 1.0)],
            th: vec![],
        };
        let mut seen: HashMap<Vec<(usize, u64)>, usize> = HashMap::new();
        let mut add_row = |miqp: &mut Miqp,
                           check_rows: &mut Vec<CheckRow>,
                           param_rows: &mut Vec<ParamRow>,
                           name: String,
                           e: &Aff,
                           lo: f64,
                           hi: f64| {
            if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
                return;
            }
            let (lo0, hi0) = (lo - e.c, hi - e.c);
            if e.w.is_empty() {
                check_rows.push(CheckRow {
                    lo0,
                    hi0,
                    th: e.th.clone(),
                    what: name,
                });
                return;
            }
            // a row with the same (or negated) coefficients and parameter dependence is merged
            // into one range row: exactly dependent rows make the dual active set degenerate
            let (key, sign) = row_key(e);
            let (lo_s, hi_s) = if sign > 0.0 { (lo0, hi0) } else { (-hi0, -lo0) };
            if let Some(&k) = seen.get(&key) {
                let pr: &mut ParamRow = &mut param_rows[k];
                // pr is stored in the key's orientation
                pr.lo0 = pr.lo0.max(lo_s);
                pr.hi0 = pr.hi0.min(hi_s);
                let row = &mut miqp.rows[pr.row];
                row.lo = pr.lo0;
                row.hi = pr.hi0;
                return;
            }
            let (w, th): (Vec<(usize, f64)>, Vec<(usize, f64)>) = if sign > 0.0 {
                (e.w.clone(), e.th.clone())
            } else {
                (
                    e.w.iter().map(|&(j, v)| (j, -v)).collect(),
                    e.th.iter().map(|&(j, v)| (j, -v)).collect(),
                )
            };
            seen.insert(key, param_rows.len());
            let e = Aff { c: 0.0, w, th };
            let (lo0, hi0) = (lo_s, hi_s);
            let row = miqp.add_row(name, e.w.clone(), lo0, hi0);
            param_rows.push(ParamRow {
                row,
                lo0,
                hi0,
                th: e.th.clone(),
            });
        };

        for j in 0..N {
            // decisions of step j
            let u0 = miqp.n();
            for i in 0..nu {
                let nm = format!("{}[{j}]", name_of(&mld.names.u, i, "u"));
                if i >= mld.nur {
                    let v = miqp.add_binary(nm);
                    bin_keys.push((j, i));
                    bin_table[j][i] = Some(v);
                } else {
                    let lo = mld.ul[i].max(pick(&b.u_min, i, f64::NEG_INFINITY));
                    let hi = mld.uu[i].min(pick(&b.u_max, i, f64::INFINITY));
                    miqp.add_var(nm, lo, hi);
                }
            }
            let d0 = miqp.n();
            for i in 0..nd {
                let v = miqp.add_binary(format!("{}[{j}]", name_of(&mld.names.d, i, "d")));
                bin_keys.push((j, nu + i));
                bin_table[j][nu + i] = Some(v);
            }
            let z0 = miqp.n();
            for i in 0..nz {
                miqp.add_var(
                    format!("{}[{j}]", name_of(&mld.names.z, i, "z")),
                    mld.zl[i],
                    mld.zu[i],
                );
            }
            // Boolean inputs: apply the extra bounds as fixings of the binary's bounds
            for i in mld.nur..nu {
                let v = u0 + i;
                let lo = pick(&b.u_min, i, 0.0).max(mld.ul[i]).max(0.0);
                let hi = pick(&b.u_max, i, 1.0).min(mld.uu[i]).min(1.0);
                miqp.vars[v].lb = lo;
                miqp.vars[v].ub = hi;
            }
            steps.push(StepVars {
                u: u0,
                d: d0,
                z: z0,
            });
            let uj = |i: usize| var_aff(u0 + i);
            // rows of E at step j: E2 d + E3 z - E1 u - E4 x(j) <= E5
            let ne = mld.ne;
            let mut r = 0;
            while r < ne {
                let pair = r + 1 < ne
                    && mld.rows.get(r).is_some_and(|s| s.equality)
                    && mld.rows.get(r + 1).is_some_and(|s| s.equality)
                    && negated_rows(mld, r, r + 1);
                acc.clear();
                for i in 0..nd {
                    acc.add(&var_aff(d0 + i), mld.E2.get(r, i));
                }
                for i in 0..nz {
                    acc.add(&var_aff(z0 + i), mld.E3.get(r, i));
                }
                for i in 0..nu {
                    acc.add(&uj(i), -mld.E1.get(r, i));
                }
                for i in 0..nx {
                    acc.add(&xs[j][i], -mld.E4.get(r, i));
                }
                let e = acc.take();
                let lo = if pair {
                    -mld.E5[r + 1]
                } else {
                    f64::NEG_INFINITY
                };
                let label = mld
                    .rows
                    .get(r)
                    .map(|s| format!("E{}_l{}[{j}]", r + 1, s.line))
                    .unwrap_or_else(|| format!("E{}[{j}]", r + 1));
                add_row(
                    &mut miqp,
                    &mut check_rows,
                    &mut param_rows,
                    label,
                    &e,
                    lo,
                    mld.E5[r],
                );
                r += if pair { 2 } else { 1 };
            }
            // x(j+1)
            let mut next = Vec::with_capacity(nx);
            for i in 0..nx {
                acc.clear();
                acc.c = mld.B5[i];
                for k in 0..nx {
                    acc.add(&xs[j][k], mld.A.get(i, k));
                }
                for k in 0..nu {
                    acc.add(&uj(k), mld.B1.get(i, k));
                }
                for k in 0..nd {
                    acc.add(&var_aff(d0 + k), mld.B2.get(i, k));
                }
                for k in 0..nz {
                    acc.add(&var_aff(z0 + k), mld.B3.get(i, k));
                }
                next.push(acc.take());
            }
            // Boolean states that are not integral by construction get a binary
            for i in mld.nxr..nx {
                if integral(&next[i], &miqp, mld) {
                    continue;
                }
                let v = miqp.add_binary(format!("{}[{}]", name_of(&mld.names.x, i, "x"), j + 1));
                bin_keys.push((j, nu + nd + i));
                bin_table[j][nu + nd + i] = Some(v);
                let mut e = next[i].clone();
                e.w.push((v, -1.0));
                add_row(
                    &mut miqp,
                    &mut check_rows,
                    &mut param_rows,
                    format!("xbool{}[{}]", i + 1, j + 1),
                    &e,
                    0.0,
                    0.0,
                );
                next[i] = var_aff(v);
            }
            // state bounds on x(j+1)
            for (i, e) in next.iter().enumerate() {
                let boolean = i >= mld.nxr;
                let single_binary = boolean
                    && e.c == 0.0
                    && e.th.is_empty()
                    && e.w.len() == 1
                    && e.w[0].1 == 1.0
                    && miqp.vars[e.w[0].0].binary;
                if single_binary {
                    continue;
                }
                let (dl, dh) = if boolean {
                    (0.0, 1.0)
                } else {
                    (f64::NEG_INFINITY, f64::INFINITY)
                };
                let lo = mld.xl[i].max(pick(&b.x_min, i, dl)).max(dl);
                let hi = mld.xu[i].min(pick(&b.x_max, i, dh)).min(dh);
                add_row(
                    &mut miqp,
                    &mut check_rows,
                    &mut param_rows,
                    format!("xb{}[{}]", i + 1, j + 1),
                    e,
                    lo,
                    hi,
                );
            }
            xs.push(next);
            // input increments
            for i in 0..nu {
                let lo = pick(&b.du_min, i, f64::NEG_INFINITY);
                let hi = pick(&b.du_max, i, f64::INFINITY);
                let e = du_aff(&steps, j, i, nx);
                add_row(
                    &mut miqp,
                    &mut check_rows,
                    &mut param_rows,
                    format!("du{}[{j}]", i + 1),
                    &e,
                    lo,
                    hi,
                );
            }
        }

        let feedthrough = [&mld.D1, &mld.D2, &mld.D3]
            .iter()
            .any(|m| m.data.iter().any(|v| *v != 0.0));
        let out_from = if feedthrough { 0 } else { 1 };
        // outputs on the penalised steps
        let mut ys: Vec<Vec<Aff>> = Vec::with_capacity(N);
        for t in out_from..out_from + N {
            let mut yt = Vec::with_capacity(ny);
            for i in 0..ny {
                acc.clear();
                acc.c = mld.D5[i];
                for k in 0..nx {
                    acc.add(&xs[t][k], mld.C.get(i, k));
                }
                if t < N {
                    let s = &steps[t];
                    for k in 0..nu {
                        acc.add(&var_aff(s.u + k), mld.D1.get(i, k));
                    }
                    for k in 0..nd {
                        acc.add(&var_aff(s.d + k), mld.D2.get(i, k));
                    }
                    for k in 0..nz {
                        acc.add(&var_aff(s.z + k), mld.D3.get(i, k));
                    }
                }
                yt.push(acc.take());
            }
            if b.y_min.is_some() || b.y_max.is_some() {
                for (i, e) in yt.iter().enumerate() {
                    add_row(
                        &mut miqp,
                        &mut check_rows,
                        &mut param_rows,
                        format!("yb{}[{t}]", i + 1),
                        e,
                        pick(&b.y_min, i, f64::NEG_INFINITY),
                        pick(&b.y_max, i, f64::INFINITY),
                    );
                }
            }
            ys.push(yt);
        }
        if let Some(t) = &cfg.terminal {
            for (r, (hrow, &hr)) in t.H.iter().zip(&t.h).enumerate() {
                acc.clear();
                for (k, &v) in hrow.iter().enumerate() {
                    acc.add(&xs[N][k], v);
                }
                let e = acc.take();
                add_row(
                    &mut miqp,
                    &mut check_rows,
                    &mut param_rows,
                    format!("terminal{}", r + 1),
                    &e,
                    f64::NEG_INFINITY,
                    hr,
                );
            }
        }

        // cost terms
        let mut costs = Vec::new();
        if let Some(Q) = &Qy {
            for (t, yt) in ys.iter().enumerate() {
                costs.push(CostTerm {
                    exprs: yt.clone(),
                    Q: Q.clone(),
                    of: RefOf::Y(t),
                });
            }
        }
        for j in 1..=N {
            let Q = if j == N {
                QxN.as_ref().or(Qx.as_ref())
            } else {
                Qx.as_ref()
            };
            if let Some(Q) = Q {
                costs.push(CostTerm {
                    exprs: xs[j].clone(),
                    Q: Q.clone(),
                    of: RefOf::X(j - 1),
                });
            }
        }
        for (j, s) in steps.iter().enumerate() {
            if let Some(Q) = &Qu {
                costs.push(CostTerm {
                    exprs: (0..nu).map(|i| var_aff(s.u + i)).collect(),
                    Q: Q.clone(),
                    of: RefOf::U(j),
                });
            }
            if let Some(Q) = &Qdu {
                costs.push(CostTerm {
                    exprs: (0..nu).map(|i| du_aff(&steps, j, i, nx)).collect(),
                    Q: Q.clone(),
                    of: RefOf::Zero,
                });
            }
            if let Some(Q) = &Qz {
                costs.push(CostTerm {
                    exprs: (0..nz).map(|i| var_aff(s.z + i)).collect(),
                    Q: Q.clone(),
                    of: RefOf::Z(j),
                });
            }
            if let Some(Q) = &Qd {
                costs.push(CostTerm {
                    exprs: (0..nd).map(|i| var_aff(s.d + i)).collect(),
                    Q: Q.clone(),
                    of: RefOf::D(j),
                });
            }
        }
        // quadratic part: P += 2 L'QL
        for t in &costs {
            let m = t.exprs.len();
            for a in 0..m {
                for bb in 0..m {
                    let q = t.Q[(a, bb)];
                    if q == 0.0 {
                        continue;
                    }
                    for &(i, vi) in &t.exprs[a].w {
                        for &(k, vk) in &t.exprs[bb].w {
                            // P_ik gains 2 q vi vk; the key (min, max) collects P_ik and
                            // P_ki, so off-diagonal contributions count half
                            let v = 2.0 * q * vi * vk;
                            miqp.add_quadratic(i, k, if i == k { v } else { 0.5 * v });
                        }
                    }
                }
            }
        }
        miqp.quad.retain(|_, v| *v != 0.0);
        let nvar = miqp.n();
        let max_diag = (0..nvar)
            .filter(|&j| !miqp.vars[j].binary)
            .map(|j| miqp.quad.get(&(j, j)).copied().unwrap_or(0.0))
            .fold(0.0f64, f64::max);
        let binary_reg = cfg
            .binary_regularization
            .unwrap_or((1e-4 * max_diag).max(1e-8));
        let mut q_const = vec![0.0; nvar];
        if binary_reg > 0.0 {
            for j in 0..nvar {
                if miqp.vars[j].binary && miqp.quad.get(&(j, j)).copied().unwrap_or(0.0) == 0.0 {
                    miqp.add_quadratic(j, j, binary_reg);
                    q_const[j] = -0.5 * binary_reg;
                }
            }
        }
        // a Hessian still singular (real auxiliaries whose changes no cost sees) gets
        // eps z^2 on every real auxiliary (see the module docs)
        let aux_reg = match cfg.aux_regularization {
            Some(v) => v,
            None if nz > 0 && !definite(&miqp) => 1e-5 * max_diag.max(1e-6),
            None => 0.0,
        };
        let mut z_vars = Vec::new();
        for s in &steps {
            for i in 0..nz {
                z_vars.push(s.z + i);
                if aux_reg > 0.0 {
                    miqp.add_quadratic(s.z + i, s.z + i, 2.0 * aux_reg);
                }
            }
        }
        let mut settings = cfg.solver.clone();
        // our own regularization is in the problem; the solver's stays as its fallback for
        // the case that the Hessian is still singular
        if settings.binary_regularization > 0.0 {
            settings.binary_regularization = binary_reg.max(1e-8);
        }
        miqp.q = q_const.clone();
        let bins = miqp.binaries();
        Ok(HybridMpc {
            mld: mld.clone(),
            n: N,
            miqp,
            solver: MiqpSolver::new(settings),
            steps,
            xs,
            param_rows,
            check_rows,
            costs,
            q_const,
            bin_keys,
            bin_table,
            theta: vec![0.0; nth],
            last_hint: None,
            out_from,
            binary_reg,
            aux_reg,
            z_vars,
            bins,
        })
    }

    /// The MLD.
    pub fn mld(&self) -> &Mld {
        &self.mld
    }

    /// The horizon `N`.
    pub fn horizon(&self) -> usize {
        self.n
    }

    /// The MIQP as posed by the last [`HybridMpc::pose`] or [`HybridMpc::solve`].
    pub fn miqp(&self) -> &Miqp {
        &self.miqp
    }

    /// The binary regularization weight in use.
    pub fn binary_regularization(&self) -> f64 {
        self.binary_reg
    }

    /// The regularization `eps` on real auxiliaries in use (0: none).
    pub fn aux_regularization(&self) -> f64 {
        self.aux_reg
    }

    /// The first penalised output step (1 without feed-through, else 0).
    pub fn first_output_step(&self) -> usize {
        self.out_from
    }

    /// Forget the warm-start hint.
    pub fn reset_hint(&mut self) {
        self.last_hint = None;
    }

    /// Validate the per-step inputs and write them into the MIQP (row bounds, linear cost,
    /// constant). Returns the first violated row on `x(0)` alone, if any.
    pub fn pose(
        &mut self,
        x0: &[f64],
        u_prev: &[f64],
        refs: &References,
    ) -> Result<Option<String>, HybridError> {
        let (nx, nu) = (self.mld.nx, self.mld.nu);
        if x0.len() != nx {
            return Err(HybridError::Input(format!(
                "x0 has {} entries, expected nx = {nx}",
                x0.len()
            )));
        }
        if u_prev.len() != nu {
            return Err(HybridError::Input(format!(
                "previous input has {} entries, expected nu = {nu}",
                u_prev.len()
            )));
        }
        if let Some(v) = x0.iter().find(|v| !v.is_finite()) {
            return Err(HybridError::Input(format!("x0 has the entry {v}")));
        }
        if let Some(v) = u_prev.iter().find(|v| !v.is_finite()) {
            return Err(HybridError::Input(format!(
                "previous input has the entry {v}"
            )));
        }
        let N = self.n;
        let m = &self.mld;
        for (r, dim, what) in [
            (&refs.y, m.ny, "y"),
            (&refs.x, m.nx, "x"),
            (&refs.u, m.nu, "u"),
            (&refs.z, m.nz, "z"),
            (&refs.d, m.nd, "d"),
        ] {
            if let Some(r) = r {
                r.check(dim, N, what)?;
            }
        }
        self.theta[..nx].copy_from_slice(x0);
        self.theta[nx..].copy_from_slice(u_prev);
        let th = &self.theta;
        let dot = |v: &[(usize, f64)]| v.iter().map(|&(i, a)| a * th[i]).sum::<f64>();
        for pr in &self.param_rows {
            let s = dot(&pr.th);
            let row = &mut self.miqp.rows[pr.row];
            row.lo = pr.lo0 - s;
            row.hi = pr.hi0 - s;
        }
        let mut failed = None;
        for cr in &self.check_rows {
            let s = dot(&cr.th);
            let tol = 1e-9 * (1.0 + s.abs());
            if s < cr.lo0 - tol || s > cr.hi0 + tol {
                failed = Some(cr.what.clone());
                break;
            }
        }
        // linear cost and constant
        self.miqp.q.copy_from_slice(&self.q_const);
        let mut c = 0.0;
        let mut s = Vec::new();
        let mut qs = Vec::new();
        for t in &self.costs {
            let r: Option<&[f64]> = match t.of {
                RefOf::Y(k) => refs.y.as_ref().map(|r| r.at(k)),
                RefOf::X(k) => refs.x.as_ref().map(|r| r.at(k)),
                RefOf::U(k) => refs.u.as_ref().map(|r| r.at(k)),
                RefOf::Z(k) => refs.z.as_ref().map(|r| r.at(k)),
                RefOf::D(k) => refs.d.as_ref().map(|r| r.at(k)),
                RefOf::Zero => None,
            };
            s.clear();
            for (a, e) in t.exprs.iter().enumerate() {
                s.push(e.c + dot(&e.th) - r.map_or(0.0, |r| r[a]));
            }
            qs.clear();
            for a in 0..s.len() {
                qs.push((0..s.len()).map(|bb| t.Q[(a, bb)] * s[bb]).sum::<f64>());
            }
            for (a, e) in t.exprs.iter().enumerate() {
                c += s[a] * qs[a];
                for &(j, v) in &e.w {
                    self.miqp.q[j] += 2.0 * qs[a] * v;
                }
            }
        }
        self.miqp.c = c;
        Ok(failed)
    }

    /// The previous solution's binaries shifted one step; the last step's (and any binary
    /// without a counterpart) are left free (NaN), so the branch-and-bound completes the
    /// shifted plan by a small search instead of guessing them.
    fn shifted_hint(&self) -> Option<Vec<f64>> {
        let prev = self.last_hint.as_ref()?;
        let mut out = Vec::with_capacity(self.bin_keys.len());
        for &(j, key) in &self.bin_keys {
            let from = (j + 1 < self.n)
                .then(|| self.bin_table[j + 1][key])
                .flatten();
            let v = from
                .and_then(|v| self.bin_index(v))
                .map_or(f64::NAN, |k| prev[k]);
            out.push(v);
        }
        Some(out)
    }

    fn bin_index(&self, var: usize) -> Option<usize> {
        // binaries are numbered in variable order
        self.bins.binary_search(&var).ok()
    }

    /// Pose and solve one step from the measured `x0` and the previous input `u_prev`. An
    /// infeasible step is a status; bad input is an error.
    pub fn solve(
        &mut self,
        x0: &[f64],
        u_prev: &[f64],
        refs: &References,
    ) -> Result<HybridSolution, HybridError> {
        let t0 = std::time::Instant::now();
        let failed = self.pose(x0, u_prev, refs)?;
        if let Some(what) = failed {
            self.last_hint = None;
            return Ok(HybridSolution {
                status: MiqpStatus::Infeasible,
                objective: f64::NAN,
                u: vec![],
                d: vec![],
                z: vec![],
                x: vec![],
                presolve_infeasible: Some(what),
                stats: None,
                solve_time_s: t0.elapsed().as_secs_f64(),
            });
        }
        let hint = self.shifted_hint();
        let res = self
            .solver
            .solve(&self.miqp, hint.as_deref())
            .map_err(HybridError::Solver)?;
        let mut sol = HybridSolution {
            status: res.status,
            objective: res.objective,
            u: vec![],
            d: vec![],
            z: vec![],
            x: vec![],
            presolve_infeasible: None,
            stats: None,
            solve_time_s: 0.0,
        };
        if let Some(v) = &res.x {
            if self.aux_reg > 0.0 {
                // report eq. (13) itself: remove eps z^2 (the binary term is 0 at 0/1)
                let reg: f64 = self.z_vars.iter().map(|&j| v[j] * v[j]).sum();
                sol.objective -= self.aux_reg * reg;
            }
            let (nu, nd, nz) = (self.mld.nu, self.mld.nd, self.mld.nz);
            for s in &self.steps {
                sol.u.push(v[s.u..s.u + nu].to_vec());
                sol.d.push(v[s.d..s.d + nd].to_vec());
                sol.z.push(v[s.z..s.z + nz].to_vec());
            }
            let th = &self.theta;
            for xj in &self.xs {
                sol.x.push(
                    xj.iter()
                        .map(|e| {
                            e.c + e.w.iter().map(|&(j, a)| a * v[j]).sum::<f64>()
                                + e.th.iter().map(|&(j, a)| a * th[j]).sum::<f64>()
                        })
                        .collect(),
                );
            }
            self.last_hint = Some(self.bins.iter().map(|&j| v[j]).collect());
        } else {
            self.last_hint = None;
        }
        sol.stats = Some(res);
        sol.solve_time_s = t0.elapsed().as_secs_f64();
        Ok(sol)
    }

    /// Evaluate eq. (13) for a plan (inputs, binaries, reals per step) from `x0`, `u_prev`,
    /// by simulating the MLD: independent of the MIQP's assembly (used by tests).
    pub fn evaluate_plan(
        &self,
        cfg: &HybridConfig,
        x0: &[f64],
        u_prev: &[f64],
        refs: &References,
        u: &[Vec<f64>],
        d: &[Vec<f64>],
        z: &[Vec<f64>],
    ) -> Result<f64, HybridError> {
        let m = &self.mld;
        let N = self.n;
        let w = &cfg.weights;
        let quad = |wt: &Option<Weight>, dim: usize, e: &[f64]| -> Result<f64, HybridError> {
            Ok(match wt {
                None => 0.0,
                Some(wt) => {
                    let Q = wt.matrix(dim, "weight")?;
                    let v = nalgebra::DVector::from_column_slice(e);
                    v.dot(&(&Q * &v))
                }
            })
        };
        let sub = |a: &[f64], r: Option<&[f64]>| -> Vec<f64> {
            a.iter()
                .enumerate()
                .map(|(i, v)| v - r.map_or(0.0, |r| r[i]))
                .collect()
        };
        let mut x = x0.to_vec();
        let mut xs = vec![x.clone()];
        let mut J = 0.0;
        let mut ys = Vec::new();
        for j in 0..N {
            if self.out_from == 0 {
                ys.push(m.output(&x, &u[j], &d[j], &z[j]));
            }
            x = m.next_state(&x, &u[j], &d[j], &z[j]);
            xs.push(x.clone());
            if self.out_from == 1 {
                let zero_u = vec![0.0; m.nu];
                let zero_d = vec![0.0; m.nd];
                let zero_z = vec![0.0; m.nz];
                let (uu, dd, zz) = if j + 1 < N {
                    (&u[j + 1], &d[j + 1], &z[j + 1])
                } else {
                    (&zero_u, &zero_d, &zero_z)
                };
                ys.push(m.output(&x, uu, dd, zz));
            }
        }
        for j in 0..N {
            J += quad(&w.qy, m.ny, &sub(&ys[j], refs.y.as_ref().map(|r| r.at(j))))?;
            let qx = if j + 1 == N && w.qx_terminal.is_some() {
                &w.qx_terminal
            } else {
                &w.qx
            };
            J += quad(qx, m.nx, &sub(&xs[j + 1], refs.x.as_ref().map(|r| r.at(j))))?;
            J += quad(&w.qu, m.nu, &sub(&u[j], refs.u.as_ref().map(|r| r.at(j))))?;
            let prev = if j == 0 { u_prev } else { &u[j - 1] };
            let du: Vec<f64> = u[j].iter().zip(prev).map(|(a, b)| a - b).collect();
            J += quad(&w.qdu, m.nu, &du)?;
            J += quad(&w.qz, m.nz, &sub(&z[j], refs.z.as_ref().map(|r| r.at(j))))?;
            J += quad(&w.qd, m.nd, &sub(&d[j], refs.d.as_ref().map(|r| r.at(j))))?;
        }
        Ok(J)
    }
}

/// Whether the dense `P` is clearly positive definite (Cholesky pivots above 1e-10 of the
/// largest diagonal entry).
fn definite(p: &Miqp) -> bool {
    let P = p.dense_P();
    let n = P.nrows();
    let maxd = (0..n).map(|i| P[(i, i)]).fold(0.0f64, f64::max);
    match P.cholesky() {
        Some(ch) => {
            let l = ch.l_dirty();
            (0..n).all(|i| l[(i, i)] * l[(i, i)] > 1e-10 * maxd.max(1e-300))
        }
        None => false,
    }
}

/// A key identifying a row's coefficients up to sign (variables then parameters, offset by
/// `usize::MAX / 2`), and the sign that makes the first coefficient positive.
fn row_key(e: &Aff) -> (Vec<(usize, u64)>, f64) {
    let sign = if e.w.first().is_some_and(|&(_, v)| v < 0.0) {
        -1.0
    } else {
        1.0
    };
    let key =
        e.w.iter()
            .map(|&(j, v)| (j, (sign * v + 0.0).to_bits()))
            .chain(
                e.th.iter()
                    .map(|&(j, v)| (usize::MAX / 2 + j, (sign * v + 0.0).to_bits())),
            )
            .collect();
    (key, sign)
}

/// `u_i(j) - u_i(j-1)` (with `u(-1) = theta[nx..]`).
fn du_aff(steps: &[StepVars], j: usize, i: usize, nx: usize) -> Aff {
    if j == 0 {
        Aff {
            c: 0.0,
            w: vec![(steps[0].u + i, 1.0)],
            th: vec![(nx + i, -1.0)],
        }
    } else {
        Aff {
            c: 0.0,
            w: vec![(steps[j - 1].u + i, -1.0), (steps[j].u + i, 1.0)],
            th: vec![],
        }
    }
}

/// Whether rows `a` and `b` of the MLD inequalities are exact negations (an equality pair).
fn negated_rows(m: &Mld, a: usize, b: usize) -> bool {
    let neg = |mat: &Mat| {
        (0..mat.ncols).all(|k| {
            let (x, y) = (mat.get(a, k), mat.get(b, k));
            (x + y).abs() <= 1e-12 * (1.0 + x.abs())
        })
    };
    neg(&m.E1) && neg(&m.E2) && neg(&m.E3) && neg(&m.E4)
}

/// Whether an affine expression takes only integer values at every binary point: integer
/// coefficients on binaries only, on Boolean entries of x(0) and u(-1) only, integer constant.
fn integral(e: &Aff, miqp: &Miqp, m: &Mld) -> bool {
    let int = |v: f64| (v - v.round()).abs() <= 1e-12;
    let nx = m.nx;
    int(e.c)
        && e.w.iter().all(|&(j, a)| miqp.vars[j].binary && int(a))
        && e.th.iter().all(|&(i, a)| {
            let boolean = if i < nx { i >= m.nxr } else { i - nx >= m.nur };
            boolean && int(a)
        })
}
