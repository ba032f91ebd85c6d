//! Planners of the upper layer: every `Thyb` they turn the measured positions of the vehicles
//! and obstacles into a position setpoint per vehicle for the linear MPCs.

pub mod potential;
