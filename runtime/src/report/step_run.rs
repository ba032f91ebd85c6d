//! The outputs of `hysc step`: the checks of its arguments, and for one step experiment the
//! figure, the CSV table (one row per sample) and the one-line summary (final error, overshoot,
//! 2 % settling time, limits used).

use super::step::{step_experiment, step_response_svg, StepError, StepPlotLimits};
use super::PlotError;
use crate::mpc::linear::Trace;
use crate::plant::quadcopter::idx;
use crate::scenario::Scenario;
use std::fmt::Write as _;

/// Arguments of `hysc step` out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepArgsError {
    /// `--duration` outside (0, 100000] s (the value).
    #[error("--duration must be in (0, 100000] s, got {0}")]
    Duration(f64),
    /// `--size` not finite, or `--start` not three finite numbers.
    #[error("--size must be a finite number and --start three, as X,Y,Z")]
    SizeOrStart,
}

/// Check `--duration` and `--size`; the hover point of `--start` (`X,Y,Z`).
pub fn check_step_args(duration: f64, size: f64, start: &str) -> Result<[f64; 3], StepArgsError> {
    if !(duration.is_finite() && duration > 0.0 && duration <= 1e5) {
        return Err(StepArgsError::Duration(duration));
    }
    let p: Vec<f64> = start
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .unwrap_or_default();
    match p[..] {
        [x, y, z] if size.is_finite() && p.iter().all(|v| v.is_finite()) => Ok([x, y, z]),
        _ => Err(StepArgsError::SizeOrStart),
    }
}

/// Why [`step_run`] gave no outputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepRunError {
    /// The experiment could not run (scenario, controller, ranges).
    #[error(transparent)]
    Experiment(#[from] StepError),
    /// The figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// The outputs of one step experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRun {
    /// The stepped axis, `x`, `y` or `z`.
    pub axis: &'static str,
    /// The figure (SVG).
    pub svg: String,
    /// The samples (CSV).
    pub csv: String,
    /// One line for people (no newline).
    pub summary: String,
}

/// The step of `size` m on `axis` (0 = x, 1 = y, 2 = z) from hover at `start`, flown for
/// `seconds`: figure, table and summary.
pub fn step_run(
    sc: &Scenario,
    start: [f64; 3],
    axis: usize,
    size: f64,
    seconds: f64,
) -> Result<StepRun, StepRunError> {
    let tr = step_experiment(sc, start, axis, size, seconds)?;
    let name = ["x", "y", "z"][axis];
    let lim = StepPlotLimits {
        angle_max: sc.lower.angle_max,
        v_min: sc.lower.v_min,
        v_max: sc.lower.v_max,
    };
    let title = format!(
        "{name} step of {size} m from ({}, {}, {}): linear MPC + nonlinear quadcopter",
        start[0], start[1], start[2]
    );
    let svg = step_response_svg(&tr, &title, &lim)?;
    Ok(StepRun {
        axis: name,
        svg,
        csv: step_csv(&tr),
        summary: step_summary(&tr, start, axis, size),
    })
}

/// Per sample: time, position and attitude, setpoint, voltages and the QP's outcome.
pub fn step_csv(tr: &Trace) -> String {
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
    csv
}

/// Final error, overshoot, 2 % settling time, largest tilt, voltage range and QP fallbacks of
/// the step of `size` on `axis` from `start`.
pub fn step_summary(tr: &Trace, start: [f64; 3], axis: usize, size: f64) -> String {
    let target = start[axis] + size;
    let traj: Vec<f64> = tr.states.iter().map(|s| s[idx::X + axis]).collect();
    let over = traj
        .iter()
        .map(|p| (p - target) * size.signum())
        .fold(0.0, f64::max);
    let band = 0.02 * size.abs().max(1e-9);
    let settle = match traj.iter().rposition(|p| (p - target).abs() > band) {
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
    format!(
        "{} step {size} m: final error {:.2e} m, overshoot {:.1} %, 2 % settling {settle:.2} s, \
         max |pitch|,|roll| {tilt:.4} rad, voltages [{vmin:.3}, {vmax:.3}] V, QP fallbacks {}",
        ["x", "y", "z"][axis],
        traj.last().copied().unwrap_or(f64::NAN) - target,
        100.0 * over / size.abs().max(1e-12),
        tr.fallbacks()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments_are_checked() {
        assert_eq!(check_step_args(15.0, 1.0, "0, 0,1"), Ok([0.0, 0.0, 1.0]));
        assert_eq!(
            check_step_args(0.0, 1.0, "0,0,1"),
            Err(StepArgsError::Duration(0.0))
        );
        for (size, start) in [
            (f64::NAN, "0,0,1"),
            (1.0, "0,0"),
            (1.0, "0,a,1"),
            (1.0, "0,0,inf"),
        ] {
            assert_eq!(
                check_step_args(5.0, size, start),
                Err(StepArgsError::SizeOrStart),
                "{start}"
            );
        }
    }

    #[test]
    fn step_outputs_agree_with_the_trace() {
        let sc = Scenario::default();
        let run = step_run(&sc, [0.0, 0.0, 1.0], 2, 0.5, 1.0).unwrap();
        assert_eq!(run.axis, "z");
        let tr = step_experiment(&sc, [0.0, 0.0, 1.0], 2, 0.5, 1.0).unwrap();
        assert_eq!(run.csv.lines().count(), tr.len() + 1);
        assert!(
            run.summary.starts_with("z step 0.5 m: final error "),
            "{}",
            run.summary
        );
        assert!(run
            .summary
            .ends_with(&format!("QP fallbacks {}", tr.fallbacks())));
        assert!(run.svg.contains("z step of 0.5 m from (0, 0, 1)"));
    }
}
