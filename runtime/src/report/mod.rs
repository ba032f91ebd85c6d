//! Figures: SVG plots of closed-loop runs (plotters, SVG backend, no system fonts needed).

pub mod mission;
pub mod step;

pub use step::{step_response_svg, StepPlotLimits};
