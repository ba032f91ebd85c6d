//! `hysc step SCENARIO.toml [--axis x|y|z] [--size M] [--duration S] [--start X,Y,Z] --out DIR`:
//! a setpoint step of one vehicle (linear MPC + nonlinear plant), as an SVG figure and a CSV.

use super::mission::load_scenario;
use super::{write_atomic, Failure};
use runtime::report::step_run::{check_step_args, step_run, StepRunError};
use std::path::PathBuf;

/// The stepped axis.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Axis {
    /// Position x.
    X,
    /// Position y.
    Y,
    /// Altitude z.
    Z,
}

/// Arguments of `hysc step`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (vehicle and lower-layer settings are used).
    scenario: PathBuf,
    /// Which setpoint coordinate steps.
    #[arg(long, value_enum, default_value = "x")]
    axis: Axis,
    /// Step size (m).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    size: f64,
    /// Simulated time (s).
    #[arg(long, default_value_t = 15.0)]
    duration: f64,
    /// Hover point before the step, `X,Y,Z` (m).
    #[arg(long, default_value = "0,0,1", allow_hyphen_values = true)]
    start: String,
    /// Output directory: `step_<axis>.svg` and `step_<axis>.csv` are written there.
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

/// Run `hysc step`.
pub fn run(a: Args) -> Result<(), Failure> {
    let start = check_step_args(a.duration, a.size, &a.start).map_err(|e| {
        eprintln!("error: {e}");
        Failure { code: 2 }
    })?;
    let (sc, _) = load_scenario(&a.scenario)?;
    let axis = match a.axis {
        Axis::X => 0,
        Axis::Y => 1,
        Axis::Z => 2,
    };
    let run = step_run(&sc, start, axis, a.size, a.duration).map_err(|e| match e {
        StepRunError::Experiment(e) => Failure::in_file(a.scenario.display(), e),
        StepRunError::Plot(e) => Failure::user(e),
    })?;
    std::fs::create_dir_all(&a.out)
        .map_err(|e| Failure::user(format!("cannot create {}: {e}", a.out.display())))?;
    let svg_path = a.out.join(format!("step_{}.svg", run.axis));
    let csv_path = a.out.join(format!("step_{}.csv", run.axis));
    write_atomic(&svg_path, run.svg.as_bytes())?;
    write_atomic(&csv_path, run.csv.as_bytes())?;
    outln!("{}", run.summary)?;
    outln!("wrote {} and {}", svg_path.display(), csv_path.display())?;
    Ok(())
}
