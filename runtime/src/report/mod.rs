//! Figures: SVG plots of closed-loop runs (plotters, SVG backend, no system fonts needed).

pub mod closed_loop;
pub mod mission;
pub mod pwa;
pub mod slice_spec;
pub mod step;
pub mod step_run;

pub use mission::{
    positions_svg, top_view_svg, trajectories_3d_svg, voltages_svg, MissionPlot, VehicleSeries,
};
pub use pwa::{pwa_slice_svg, SlicePlot};
pub use slice_spec::SliceSpecError;
pub use step::{step_response_svg, StepError, StepPlotLimits};

/// Why a figure could not be drawn (the data give nothing to show, or the SVG backend failed).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed (plotters' message).
    #[error("{0}")]
    Draw(String),
    /// No data at all to scale the axes by.
    #[error("nothing to plot")]
    NothingToPlot,
    /// The run has no samples.
    #[error("nothing to plot: the run has no samples")]
    NoSamples,
    /// No vehicle has a finite position.
    #[error("nothing to plot: no vehicle has a finite position")]
    NoFinitePosition,
    /// No vehicle has a finite voltage.
    #[error("nothing to plot: no vehicle has a finite voltage")]
    NoFiniteVoltage,
    /// Scene coordinates beyond what the backend can place.
    #[error("coordinates too large to plot")]
    CoordinatesTooLarge,
    /// Series values beyond what the backend can place.
    #[error("values too large to plot")]
    ValuesTooLarge,
    /// The sample time (the value) is not a positive number.
    #[error("sample time {0} is not a positive number")]
    SampleTime(f64),
    /// The two axes of a PWA slice are the same entry of (x, u).
    #[error("two different entries of (x, u) are needed for the axes")]
    SameAxes,
    /// A range of a PWA slice's axes is infinite or empty.
    #[error("the ranges of the axes must be finite and non-empty")]
    AxisRange,
    /// No region of the PWA form meets the slice.
    #[error("no region meets this slice (check the values of --fix)")]
    EmptySlice,
}

impl PlotError {
    /// A backend error, by its message.
    pub(crate) fn draw<E: std::fmt::Display>(e: E) -> Self {
        PlotError::Draw(e.to_string())
    }
}
