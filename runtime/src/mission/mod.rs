//! The reference mission: the closed-loop simulation of a scenario ([`crate::scenario`], whose
//! `Scenario` is re-exported here), its figures of merit and its outputs (summary, trajectories,
//! figures, the comparison table).

pub mod compare;
pub mod error;
pub mod faults;
pub mod geometry;
pub mod measure;
pub mod metrics;
pub mod onboard;
pub mod report;
pub mod simulate;
pub mod sweep;

pub use crate::scenario::{Scenario, ScenarioError};
pub use error::MissionError;
pub use onboard::{LowerLayer, VehicleCommand, VehicleController, VehicleView};
pub use simulate::{
    run_mission, simulate, Commands, Formation, InProcess, LinkLog, Measurement, MissionResult,
    Observer, SimOptions,
};
