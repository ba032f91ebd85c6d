//! `hysc step SCENARIO.toml [--axis x|y|z] [--size M] [--duration S] [--start X,Y,Z] --out DIR`:
//! a setpoint step of one vehicle (linear MPC + nonlinear plant), as an SVG figure and a CSV.

use super::identify::load_scenario;
use super::{write_atomic, Failure};
use runtime::plant::quadcopter::idx;
use runtime::report::step::step_experiment;
use runtime::report::{step_response_svg, StepPlotLimits};
use std::fmt::Write as _;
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
    if !(a.duration.is_finite() && a.duration > 0.0 && a.duration <= 1e5) {
        eprintln!(
            "error: --duration must be in (0, 100000] s, got {}",
            a.duration
        );
        return Err(Failure { code: 2 });
    }
    let start: Vec<f64> = a
        .start
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .unwrap_or_default();
    if !a.size.is_finite() || start.len() != 3 || start.iter().any(|v| !v.is_finite()) {
        eprintln!("error: --size must be a finite number and --start three, as X,Y,Z");
        return Err(Failure { code: 2 });
    }
    let (sc, _) = load_scenario(&a.scenario)?;
    let (ai, name) = match a.axis {
        Axis::X => (0, "x"),
        Axis::Y => (1, "y"),
        Axis::Z => (2, "z"),
    };
    let start = [start[0], start[1], start[2]];
    let tr = step_experiment(&sc, start, ai, a.size, a.duration)
        .map_err(|e| Failure::in_file(a.scenario.display(), e))?;
    let lim = StepPlotLimits {
        angle_max: sc.lower.angle_max,
        v_min: sc.lower.v_min,
        v_max: sc.lower.v_max,
    };
    let title = format!(
        "{name} step of {} m from ({}, {}, {}): linear MPC + nonlinear quadcopter",
        a.size, start[0], start[1], start[2]
    );
    let svg = step_response_svg(&tr, &title, &lim).map_err(Failure::user)?;
    let mut csv =
        String::from("t,x,y,z,theta,phi,psi,xd,yd,zd,V1,V2,V3,V4,qp_status,fallback,slack\n");
    for k in 0..tr.len() {
        let s = &tr.states[k];
        let r = &tr.references[k];
        let v = &tr.voltages[k];
        let i = &tr.info[k];
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:?},{},{}",
            k as f64 * tr.ts,
            s[idx::X],
            s[idx::Y],
            s[idx::Z],
            s[idx::THETA],
            s[idx::PHI],
            s[idx::PSI],
            r[0],
            r[1],
            r[2],
            v[0],
            v[1],
            v[2],
            v[3],
            i.status,
            i.fallback,
            i.slack
        );
    }
    std::fs::create_dir_all(&a.out)
        .map_err(|e| Failure::user(format!("cannot create {}: {e}", a.out.display())))?;
    let svg_path = a.out.join(format!("step_{name}.svg"));
    let csv_path = a.out.join(format!("step_{name}.csv"));
    write_atomic(&svg_path, svg.as_bytes())?;
    write_atomic(&csv_path, csv.as_bytes())?;
    // a short summary: final error, overshoot, 2 % settling time, limits used
    let target = start[ai] + a.size;
    let traj: Vec<f64> = tr.states.iter().map(|s| s[idx::X + ai]).collect();
    let over = traj
        .iter()
        .map(|p| (p - target) * a.size.signum())
        .fold(0.0, f64::max);
    let band = 0.02 * a.size.abs().max(1e-9);
    let last_out = traj.iter().rposition(|p| (p - target).abs() > band);
    let settle = match last_out {
        None => 0.0,
        Some(k) => (k + 1) as f64 * tr.ts,
    };
    let tilt = tr
        .states
        .iter()
        .map(|s| s[idx::THETA].abs().max(s[idx::PHI].abs()))
        .fold(0.0, f64::max);
    let (vmin, vmax) = tr
        .voltages
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v.min()), h.max(v.max()))
        });
    println!(
        "{name} step {} m: final error {:.2e} m, overshoot {:.1} %, 2 % settling {:.2} s, \
         max |pitch|,|roll| {:.4} rad, voltages [{vmin:.3}, {vmax:.3}] V, QP fallbacks {}",
        a.size,
        traj.last().copied().unwrap_or(f64::NAN) - target,
        100.0 * over / a.size.abs().max(1e-12),
        settle,
        tilt,
        tr.fallbacks()
    );
    println!("wrote {} and {}", svg_path.display(), csv_path.display());
    Ok(())
}
