//! The hysc runtime: MIQPs posed from a compiled MLD, our branch-and-bound over a dense
//! dual active-set QP, the linear MPC of a quadcopter, planners and closed-loop simulation.
#![warn(missing_docs)]

pub mod identify;
pub mod miqp;
pub mod mission;
pub mod mpc;
pub mod planner;
pub mod plant;
pub mod qp;
pub mod report;
pub mod scenario;
pub mod sparse;
