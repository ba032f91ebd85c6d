//! The reference mission: the scenario file and its defaults.

pub mod geometry;
pub mod scenario;

pub use scenario::{Scenario, ScenarioError};
