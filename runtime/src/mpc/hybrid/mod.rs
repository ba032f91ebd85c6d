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
//! `Formulation::Sparse` poses the same problem with `x(1)..x(N)` as variables (within their
//! bounds; Boolean states as binaries) and equality rows for the dynamics, as a YALMIP or
//! CPLEX-API user writes it: the same optima (tested against the condensed form), for comparing
//! and benchmarking the solver on both forms.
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
//! continuous variable: a larger `c` weakens the relaxation bounds and grows the tree, a much
//! smaller one makes the node QPs fail numerically; measured, see docs/solvers.md). Real `z`
//! whose changes no cost sees (e.g. `z = d x` with several modes feeding the same states) still
//! leave the Hessian singular; the dual active-set QP would then run proximal iterations (slow,
//! and they can end in a `NumericalError`). So when the Hessian is not clearly definite, every
//! `z` gets `eps z^2` (`aux_regularization`, default 1e-5 times the largest cost curvature: a
//! smaller eps still left the QP cycling into its iteration limit; measured, see
//! docs/solvers.md). The branch-and-bound
//! then optimises the regularized cost (optimal for eq. 13 within `eps sum z^2`); the reported
//! objective is eq. (13) itself at the plan.
//!
//! # Per step
//! The problem is allocated once ([`HybridMpc::new`]). Each solve only rewrites the row bounds
//! (which depend on `x(0)` and `u(-1)`), the linear cost and the constant (which depend on the
//! references too). The branch-and-bound presolves each posed MIQP at its `x(0)` (obstacles
//! out of reach fix their binaries), so the node QP is factored once per step for the reduced
//! problem (sparse rows, a small part of the solve time: measured, see docs/solvers.md); the
//! previous solution's binaries shifted one step (the last step's left free) are searched
//! first. In the condensed form the root big-M tightening is off by default
//! (`MiqpSettings::tighten_big_m`): the rows are then the same at every step whose presolve
//! fixes the same variables, and the solver keeps the factorization of the step before.
#![allow(non_snake_case)]
#![allow(
    clippy::needless_range_loop,
    clippy::type_complexity,
    clippy::too_many_arguments
)]

use crate::miqp::{Miqp, MiqpResult, MiqpSettings, MiqpSolver, MiqpStatus};
use compiler::mld::{Mat, Mld};
use nalgebra::DMatrix;
use std::collections::HashMap;

pub mod closed_loop;
mod condense;
mod config;
mod error;
mod pose;
pub mod run;
pub mod spec;
pub use closed_loop::{run_closed_loop, Applied, ClosedLoopResult, StepRecord};
pub use config::{
    Bounds, Formulation, HybridConfig, Reference, References, Terminal, Weight, Weights,
};
pub use error::{
    ConfigError, HybridError, InputError, MldError, PlantError, ReferenceError, WeightError,
};
pub use spec::{
    HybridSpec, ReferenceSchedule, RunSpec, SolverSpec, SpecError, StateSpec, VecOrRows,
};

use condense::{du_aff, mat_nonfinite, Aff, CheckRow, Condenser, ParamRow, StepVars};
use config::{check_vec, pick};
use pose::{add_quadratic_costs, cost_terms, regularize, CostTerm};

/// `MiqpSettings::presolve_after_nodes` of the condensed form. On the UAV MPC, 95 % of the
/// trees close within 2 to 4 nodes and the rest need 13 to 170; a presolve and a
/// refactorization (about 1.1 ms) cost about as much as 6 nodes of the problem as posed, and
/// save a third of each later node. Per vehicle 4, 6 and 8 measured alike, 2 and 24 worse; the
/// centralized MPC's p95 was lowest with 4 (docs/solvers.md).
const PRESOLVE_AFTER_NODES: usize = 4;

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

impl HybridMpc {
    /// Build the MIQP structure for `mld` and `cfg` (validated; allocated once).
    pub fn new(mld: &Mld, cfg: HybridConfig) -> Result<Self, HybridError> {
        validate_mld(mld)?;
        let Q = validate_config(mld, &cfg)?;
        let N = cfg.horizon;
        let (nx, nu, nz) = (mld.nx, mld.nu, mld.nz);
        let nth = nx + nu;
        let sparse = cfg.formulation == Formulation::Sparse;
        let mut c = Condenser::new(mld, &cfg.bounds, N, sparse);
        for j in 0..N {
            c.step(j);
        }
        let (ys, out_from) = c.outputs(N);
        if let Some(t) = &cfg.terminal {
            c.terminal(t, N);
        }
        let costs = cost_terms(&Q, &ys, &c.xs, &c.steps, mld);
        let Condenser {
            mut miqp,
            steps,
            xs,
            param_rows,
            check_rows,
            bin_keys,
            bin_table,
            ..
        } = c;
        add_quadratic_costs(&mut miqp, &costs);
        let (binary_reg, aux_reg, q_const) = regularize(&mut miqp, &cfg, &steps, nz);
        let z_vars = steps
            .iter()
            .flat_map(|s| (0..nz).map(move |i| s.z + i))
            .collect();
        let mut settings = cfg.solver.clone();
        // our own regularization is in the problem; the solver's stays as its fallback for
        // the case that the Hessian is still singular
        if settings.binary_regularization > 0.0 {
            settings.binary_regularization = binary_reg.max(1e-8);
        }
        settings.tighten_big_m.get_or_insert(sparse);
        if !sparse {
            // no state is left to aggregate, only z definitions; with it on the mission's
            // median solve doubled (docs/solvers.md)
            settings.presolve_settings.aggregate = None;
            // the posed rows stay the same from step to step (the factorization too); a tree
            // past a few nodes is finished presolved (docs/solvers.md)
            settings
                .presolve_after_nodes
                .get_or_insert(PRESOLVE_AFTER_NODES);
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

    /// The branch-and-bound settings in use (the configuration's, with the regularization and
    /// the formulation's defaults filled in).
    pub fn solver_settings(&self) -> &MiqpSettings {
        self.solver.settings()
    }

    /// The time limit of the next solves (s).
    pub fn time_limit(&self) -> f64 {
        self.solver.settings().time_limit_s
    }

    /// Change the time limit of the next solves (s; NaN or negative is ignored).
    pub fn set_time_limit(&mut self, seconds: f64) {
        self.solver.set_time_limit(seconds);
    }

    /// Forget the warm-start hint and the solver's choices from the last solves
    /// ([`MiqpSolver::forget_history`]): the next solves run as those of a new controller.
    pub fn reset_hint(&mut self) {
        self.last_hint = None;
        self.solver.forget_history();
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

/// The MLD's shapes, and no NaN or infinite entry in its matrices (NaN-free bounds).
fn validate_mld(mld: &Mld) -> Result<(), HybridError> {
    mld.check_shapes().map_err(MldError::from)?;
    for (name, m) in mld.named_matrices() {
        if mat_nonfinite(m) {
            return Err(MldError::NonFinite { name }.into());
        }
    }
    for (name, v) in [("B5", &mld.B5), ("D5", &mld.D5), ("E5", &mld.E5)] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(MldError::NonFinite { name }.into());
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
            return Err(MldError::NanBound { name }.into());
        }
    }
    Ok(())
}

/// The weight matrices of eq. (13), in the order Qy, Qx, Qx_N, Qu, Qdu, Qz, Qd.
type CostWeights = [Option<DMatrix<f64>>; 7];

/// Check the configuration against the MLD's sizes; the weight matrices.
fn validate_config(mld: &Mld, cfg: &HybridConfig) -> Result<CostWeights, HybridError> {
    let N = cfg.horizon;
    if N == 0 {
        return Err(ConfigError::Horizon.into());
    }
    cfg.solver.validate().map_err(ConfigError::from)?;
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
            return Err(ConfigError::TerminalShape {
                nx,
                rows: t.h.len(),
            }
            .into());
        }
        if t.H.iter().flatten().chain(&t.h).any(|v| v.is_nan()) {
            return Err(ConfigError::TerminalNan.into());
        }
        if t.H.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ConfigError::TerminalInfinite.into());
        }
    }
    let w = &cfg.weights;
    let mats = |wt: &Option<Weight>, dim: usize, what: &str| {
        wt.as_ref().map(|w| w.matrix(dim, what)).transpose()
    };
    let Q = [
        mats(&w.qy, ny, "qy")?,
        mats(&w.qx, nx, "qx")?,
        mats(&w.qx_terminal, nx, "qx_terminal")?,
        mats(&w.qu, nu, "qu")?,
        mats(&w.qdu, nu, "qdu")?,
        mats(&w.qz, nz, "qz")?,
        mats(&w.qd, nd, "qd")?,
    ];
    for (what, v) in [
        ("binary_regularization", cfg.binary_regularization),
        ("aux_regularization", cfg.aux_regularization),
    ] {
        if let Some(c) = v {
            if !(c.is_finite() && c >= 0.0) {
                return Err(ConfigError::Regularization {
                    name: what,
                    value: c,
                }
                .into());
            }
        }
    }

    Ok(Q)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tightening off and no aggregation in the condensed form, tightening on in the sparse one,
    /// unless the configuration says otherwise.
    #[test]
    fn formulation_defaults_of_the_solver() {
        let src = "SYSTEM s { INTERFACE { STATE { REAL x [-1, 1]; } INPUT { REAL u [-1, 1]; } } \
                   IMPLEMENTATION { CONTINUOUS { x = 0.5*x + u; } } }";
        let mld = compiler::compile_source(src, "s.hys", &Default::default())
            .unwrap()
            .mld;
        let mpc = |formulation, tighten| {
            let mut cfg = HybridConfig {
                horizon: 2,
                formulation,
                ..Default::default()
            };
            cfg.solver.tighten_big_m = tighten;
            HybridMpc::new(&mld, cfg).unwrap()
        };
        let c = mpc(Formulation::Condensed, None);
        assert_eq!(c.solver_settings().tighten_big_m, Some(false));
        assert!(c.solver_settings().presolve_settings.aggregate.is_none());
        assert_eq!(
            c.solver_settings().presolve_after_nodes,
            Some(PRESOLVE_AFTER_NODES)
        );
        let s = mpc(Formulation::Sparse, None);
        assert_eq!(s.solver_settings().tighten_big_m, Some(true));
        assert!(s.solver_settings().presolve_settings.aggregate.is_some());
        assert_eq!(s.solver_settings().presolve_after_nodes, None);
        let c = mpc(Formulation::Condensed, Some(true));
        assert_eq!(c.solver_settings().tighten_big_m, Some(true));
    }

    #[test]
    fn validate_mld_names_the_first_nonfinite_matrix() {
        let src = "SYSTEM s { INTERFACE { STATE { REAL x [-1, 1]; } INPUT { REAL u [-1, 1]; } } \
                   IMPLEMENTATION { CONTINUOUS { x = 0.5*x + u; } } }";
        let mut mld = compiler::compile_source(src, "s.hys", &Default::default())
            .unwrap()
            .mld;
        assert!(validate_mld(&mld).is_ok());
        let named = |e: HybridError| e.to_string();
        mld.B1.data[0] = f64::INFINITY;
        assert_eq!(
            named(validate_mld(&mld).unwrap_err()),
            "invalid MLD: B1 has a NaN or infinite entry"
        );
        mld.A.data[0] = f64::NAN;
        assert_eq!(
            named(validate_mld(&mld).unwrap_err()),
            "invalid MLD: A has a NaN or infinite entry"
        );
    }
}
