//! The reference mission: the scenario file, the closed-loop simulation, its figures of merit
//! and its outputs (summary, trajectories, figures, the comparison table).

pub mod compare;
pub mod error;
pub mod faults;
pub mod geometry;
pub mod measure;
pub mod metrics;
pub mod onboard;
pub mod report;
pub mod scenario;
pub mod simulate;
pub mod sweep;

pub use error::MissionError;
pub use onboard::{LowerLayer, VehicleCommand, VehicleController, VehicleView};
pub use scenario::{Scenario, ScenarioError};
pub use simulate::{
    run_mission, simulate, Commands, Formation, InProcess, LinkLog, Measurement, MissionResult,
    Observer, SimOptions,
};
