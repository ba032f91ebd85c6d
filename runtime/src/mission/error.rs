//! Why a mission could not run.

use crate::mpc::linear::LmpcError;
use crate::planner::PlannerError;
use crate::scenario::ScenarioError;

/// Why a mission could not run (a bad scenario or model; never a solver outcome).
#[derive(Debug, Clone, thiserror::Error)]
pub enum MissionError {
    /// The scenario is inconsistent.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// An obstacle without a shape (its index).
    #[error("obstacles[{0}]: no shape")]
    NoShape(usize),
    /// An obstacle whose shape is empty or unbounded (its index).
    #[error("obstacles[{0}]: the shape is empty or unbounded")]
    EmptyShape(usize),
    /// The lower layer's linear MPC refused the vehicle or its settings.
    #[error(transparent)]
    Lower(#[from] LmpcError),
    /// A planner could not be built.
    #[error(transparent)]
    Planner(#[from] PlannerError),
    /// A vehicle past the scenario's vehicles.
    #[error("vehicle {} does not exist: the scenario has {vehicles}", .vehicle + 1)]
    NoVehicle {
        /// The vehicle asked for (0 = leader).
        vehicle: usize,
        /// How many the scenario has.
        vehicles: usize,
    },
    /// The link to a controller in another process failed (a bus error, a lockstep time-out).
    #[error("{0}")]
    Link(String),
}
