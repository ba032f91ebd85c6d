//! Figures: SVG plots of closed-loop runs (plotters, SVG backend, no system fonts needed).

pub mod mission;
pub mod pwa;
pub mod step;

pub use mission::{
    positions_svg, top_view_svg, trajectories_3d_svg, voltages_svg, MissionPlot, VehicleSeries,
};
pub use pwa::{pwa_slice_svg, SlicePlot};
pub use step::{step_response_svg, StepPlotLimits};
