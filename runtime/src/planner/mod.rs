//! Planners of the upper layer: every `Thyb` a planner turns the measured positions of the
//! vehicles and obstacles into one position setpoint per vehicle, which the vehicles' linear
//! MPCs track until the next hybrid step.
//!
//! Three schemes sit behind the one [`Planner`] trait:
//! - [`decentralized::Decentralized`]: one hybrid MPC per vehicle, compiled from the per-vehicle
//!   `.hys` model (models/uav_vehicle.hys), the other vehicles seen as obstacles at their
//!   measured positions. Each vehicle's planner ([`decentralized::VehiclePlanner`]) reads only
//!   its own state, its neighbours' positions and (for a follower) the leader's position, so it
//!   can run in the vehicle's own process.
//! - [`centralized::Centralized`]: one hybrid MPC for the whole formation, compiled from
//!   models/uav_formation.hys, with vehicle-vehicle avoidance and the formation inside the model.
//! - [`fields::PotentialFields`]: the paper's potential-field comparison planner
//!   ([`potential`] holds the field itself).
//!
//! A hybrid step that fails (infeasible, numerical failure, no incumbent within the time limit,
//! a state outside the model's bounds) keeps the previous plan shifted one step; it is counted
//! and reported in [`SolveReport`], never an error of the mission.

pub mod centralized;
pub mod decentralized;
pub mod fields;
pub mod model;
pub mod potential;

use crate::miqp::Miqp;
use crate::mpc::hybrid::{HybridError, HybridSolution};
use crate::scenario::{Scenario, ScenarioError, Vec3};
use compiler::params::ParamError;
use std::fmt;
use std::sync::Arc;

pub use centralized::Centralized;
pub use decentralized::{Decentralized, VehiclePlanner};
pub use fields::PotentialFields;

/// The planning schemes of the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlannerKind {
    /// One hybrid MPC per vehicle, neighbours as obstacles.
    Decentralized,
    /// One hybrid MPC for all vehicles.
    Centralized,
    /// Potential fields (paper section 3).
    Potential,
}

impl PlannerKind {
    /// Every scheme, in the order `hysc compare` runs them.
    pub const ALL: [PlannerKind; 3] = [
        PlannerKind::Decentralized,
        PlannerKind::Centralized,
        PlannerKind::Potential,
    ];

    /// The name used on the command line and in `summary.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            PlannerKind::Decentralized => "decentralized",
            PlannerKind::Centralized => "centralized",
            PlannerKind::Potential => "potential",
        }
    }

    /// True for the schemes that solve MIQPs.
    pub fn is_hybrid(self) -> bool {
        self != PlannerKind::Potential
    }
}

impl fmt::Display for PlannerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A name that is no [`PlannerKind`] (the name given).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown planner `{0}` (decentralized, centralized or potential)")]
pub struct UnknownPlanner(pub String);

impl std::str::FromStr for PlannerKind {
    type Err = UnknownPlanner;
    fn from_str(s: &str) -> Result<Self, UnknownPlanner> {
        PlannerKind::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| UnknownPlanner(s.to_string()))
    }
}

/// What a planner sees at a hybrid step: measurements, nothing predicted.
#[derive(Debug, Clone, Copy)]
pub struct PlanInput<'a> {
    /// Hybrid step index (0, 1, ...).
    pub step: usize,
    /// Time of the step (s).
    pub time_s: f64,
    /// Measured position of every vehicle (leader first).
    pub positions: &'a [Vec3],
    /// Measured velocity of every vehicle.
    pub velocities: &'a [Vec3],
    /// Whether each vehicle has taken off (a vehicle on the ground keeps its start setpoint).
    pub active: &'a [bool],
    /// Measured reference point `p_i` of every real obstacle.
    pub obstacles: &'a [Vec3],
    /// Per vehicle, every vehicle's position as that vehicle knows it (its own measurement,
    /// its neighbours' as received or predicted); `None`: `positions` for every vehicle. The
    /// decentralized scheme plans each vehicle from its own row.
    pub seen_by: Option<&'a [Vec<Vec3>]>,
}

/// The outcome of one MIQP solve (or of one planner evaluation) at a hybrid step.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveReport {
    /// The vehicle planned (`None`: all vehicles, the centralized scheme).
    pub vehicle: Option<usize>,
    /// Solver status (`optimal`, `time_limit`, `infeasible`, ...; `potential` for fields).
    pub status: String,
    /// Branch-and-bound nodes.
    pub nodes: usize,
    /// Solve time (s), posing included.
    pub solve_time_s: f64,
    /// True when the step's plan was not used and the previous plan, shifted, was applied.
    pub fallback: bool,
    /// Why the step fell back, when it did.
    pub note: Option<String>,
}

impl SolveReport {
    /// True when the step fell back because the MIQP offered no feasible plan: infeasible
    /// (also when found so at the measured state), or a time or node limit reached without an
    /// incumbent. Numerical failures and errors fall back too, but are not counted here.
    pub fn no_safe_plan(&self) -> bool {
        self.fallback
            && matches!(
                self.status.as_str(),
                "infeasible" | "time_limit" | "node_limit"
            )
    }
}

/// One hybrid step's result: a setpoint per vehicle and what the solves did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Plan {
    /// The position setpoint of every vehicle until the next hybrid step.
    pub setpoints: Vec<Vec3>,
    /// One report per solve of this step (none for vehicles on the ground).
    pub solves: Vec<SolveReport>,
}

/// Receives every MIQP as posed (`--dump-miqp`): a file stem and the problem.
pub type MiqpSink<'a> = &'a mut (dyn FnMut(&str, &Miqp) + 'a);

/// An upper-layer planner.
pub trait Planner {
    /// Which scheme this is.
    fn kind(&self) -> PlannerKind;
    /// Plan one hybrid step from measurements; `sink` receives every MIQP posed.
    fn plan(&mut self, input: &PlanInput, sink: Option<MiqpSink>) -> Plan;
    /// The time limit of vehicle `vehicle`'s next hybrid solves (s); a scheme without solves
    /// ignores it, the centralized one takes the smallest of its vehicles'.
    fn set_time_limit(&mut self, _vehicle: usize, _seconds: f64) {}
    /// Forget every plan and start a new mission of `sc` with the model already compiled, as a
    /// planner newly built for `sc` would; a [`PlannerError::ModelChanged`] when `sc` needs another
    /// model (see [`model::model_key`]).
    fn reset(&mut self, _sc: &Scenario) -> Result<(), PlannerError> {
        Err(PlannerError::NotReusable)
    }
}

/// Why a planner could not be built (a bad model or scenario; never a solver outcome).
#[derive(Debug, Clone)]
pub enum PlannerError {
    /// The `.hys` model did not compile: its diagnostics, with the source to render them.
    Model {
        /// The model's file name (as given or `built-in ...`).
        file: String,
        /// Its text.
        source: String,
        /// Every diagnostic of the compilation.
        diagnostics: Vec<dsl::diagnostic::Diagnostic>,
    },
    /// The model could not be read.
    Read {
        /// The model's path.
        path: String,
        /// Why.
        error: Arc<std::io::Error>,
    },
    /// The scenario names no usable abstraction.
    Scenario(ScenarioError),
    /// A parameter of the model could not be built from the scenario.
    Param(ParamError),
    /// The reference shape has another number of faces than the models' 4 (the number).
    FaceCount(usize),
    /// The per-vehicle model without obstacles and neighbours.
    NoObstacleOrNeighbour,
    /// The centralized model without real obstacles.
    NoObstacle,
    /// The compiled model lacks a variable the planner needs.
    Missing {
        /// `state`, `input` or `output`.
        kind: &'static str,
        /// The variable's name.
        name: String,
    },
    /// The hybrid MPC refused the model or configuration.
    Hybrid(HybridError),
    /// The planner cannot fly another mission without a new compilation.
    NotReusable,
    /// The new mission needs another model than the one compiled.
    ModelChanged,
}

impl fmt::Display for PlannerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlannerError::Model {
                file, diagnostics, ..
            } => {
                let n = diagnostics.iter().filter(|d| d.is_error()).count();
                write!(f, "{file}: the model does not compile ({n} errors)")
            }
            PlannerError::Read { path, error } => write!(f, "cannot read model {path}: {error}"),
            PlannerError::Scenario(e) => write!(f, "{e}"),
            PlannerError::Param(e) => write!(f, "{e}"),
            PlannerError::FaceCount(n) => write!(
                f,
                "tetrahedron: the hybrid models are written for 4-face shapes, this one has {n} \
                 faces"
            ),
            PlannerError::NoObstacleOrNeighbour => {
                f.write_str("the per-vehicle model needs at least one obstacle or neighbour")
            }
            PlannerError::NoObstacle => f.write_str(
                "the centralized model needs at least one real obstacle ([[obstacles]])",
            ),
            PlannerError::Missing { kind, name } => write!(
                f,
                "the compiled model has no {kind} `{name}` (the planner needs it)"
            ),
            PlannerError::Hybrid(e) => write!(f, "{e}"),
            PlannerError::NotReusable => {
                f.write_str("this planner cannot be reused for another mission")
            }
            PlannerError::ModelChanged => f.write_str(
                "the scenario needs another model than the one compiled (only the mission's \
                 places and the obstacles' positions and velocities may change)",
            ),
        }
    }
}

// `Model` keeps its source text in a field called `source`, so the trait is written by hand.
impl std::error::Error for PlannerError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PlannerError::Read { error, .. } => Some(error.as_ref()),
            PlannerError::Scenario(e) => Some(e),
            PlannerError::Param(e) => Some(e),
            PlannerError::Hybrid(e) => Some(e),
            _ => None,
        }
    }
}

impl From<HybridError> for PlannerError {
    fn from(e: HybridError) -> Self {
        PlannerError::Hybrid(e)
    }
}

impl PlannerError {
    /// The message with the model's diagnostics rendered against its source.
    pub fn render(&self, color: bool) -> String {
        match self {
            PlannerError::Model {
                file,
                source,
                diagnostics,
            } => dsl::diagnostic::render(diagnostics, file, source, color),
            other => other.to_string(),
        }
    }
}

/// Sort a hybrid solve's outcome: the report, and the solution when its plan may be used
/// (optimal, or a time or node limit with an incumbent: a feasible plan for the posed problem).
/// Without a usable plan the report is a fallback with its reason.
pub(crate) fn outcome(
    res: Result<HybridSolution, HybridError>,
    vehicle: Option<usize>,
) -> (SolveReport, Option<HybridSolution>) {
    use crate::miqp::MiqpStatus as S;
    let mut rep = SolveReport {
        vehicle,
        status: String::new(),
        nodes: 0,
        solve_time_s: 0.0,
        fallback: true,
        note: None,
    };
    match res {
        Ok(sol) => {
            rep.status = sol.status.as_str().into();
            rep.nodes = sol.nodes();
            rep.solve_time_s = sol.solve_time_s;
            let usable = matches!(sol.status, S::Optimal | S::TimeLimit | S::NodeLimit);
            if usable && sol.has_plan() {
                rep.fallback = false;
                return (rep, Some(sol));
            }
            rep.note = Some(match &sol.presolve_infeasible {
                Some(w) => format!("infeasible at the measured state: {w}"),
                None => format!("no usable plan ({})", sol.status.as_str()),
            });
        }
        Err(e) => {
            rep.status = "error".into();
            rep.note = Some(e.to_string());
        }
    }
    (rep, None)
}
