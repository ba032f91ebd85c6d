//! The reference mission: the scenario file, the closed-loop simulation, its figures of merit
//! and its outputs (summary, trajectories, figures, the comparison table).

pub mod faults;
pub mod geometry;
pub mod measure;
pub mod metrics;
pub mod report;
pub mod scenario;
pub mod simulate;
pub mod sweep;

pub use scenario::{Scenario, ScenarioError};
pub use simulate::{simulate, MissionError, MissionResult, Observer, SimOptions};
