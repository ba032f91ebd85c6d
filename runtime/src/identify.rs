//! Identification of the hybrid layer's abstraction of the lower closed loop (paper eq. 4).
//!
//! The closed loop (linear MPC + nonlinear plant) is driven by a random sequence of setpoints,
//! each held for `Thyb`; sampled every `Thyb`, each axis is fitted by least squares to
//! `a(k+1) = alpha a(k) + beta a_d(k)` (`a_d(k)` the setpoint held over `[k, k+1)`).

use crate::mpc::linear::{run_closed_loop, ClosedLoop, LmpcError, Trace};
use crate::plant::quadcopter::idx;
use crate::scenario::{AxisFit, Identified, Scenario, ScenarioError};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::fmt::Write as _;

/// The outcome of one identification run.
#[derive(Debug, Clone, Serialize)]
pub struct IdentifyReport {
    /// The least-squares fit per axis.
    pub fit: Identified,
    /// RMS one-step residual of the scenario's own `hybrid.alpha`, `hybrid.beta` (the paper's
    /// 0.6 / 0.4 by default), per axis x, y, z (m).
    pub settings_rmse: [f64; 3],
    /// The alpha, beta compared against (from `hybrid.alpha`, `hybrid.beta`).
    pub settings_alpha_beta: [[f64; 2]; 3],
    /// RMS of the setpoint increments per axis (m): the scale the residuals compare to.
    pub step_rms: [f64; 3],
    /// Number of hybrid steps fitted.
    pub steps: usize,
    /// Lower-layer samples simulated.
    pub samples: usize,
    /// Samples whose QP failed (fallback plan applied).
    pub fallbacks: usize,
    /// Largest |pitch| or |roll| over the run (rad).
    pub max_tilt: f64,
    /// Lowest and highest motor voltage over the run (V).
    pub voltage_range: [f64; 2],
    /// Largest distance (m) of the flown path within a hybrid step from the abstraction's
    /// predicted segment `p(k) -> alpha p(k) + beta a_d(k)`: with the fit, then with the
    /// scenario's alpha, beta. The hybrid models keep that segment outside every body
    /// enlarged by `hybrid.margin`; a margin of at least this keeps the flown path of this
    /// experiment outside the bodies themselves.
    pub path_deviation: [f64; 2],
}

impl IdentifyReport {
    /// `{"x": {"alpha", "beta", "rmse"}, "y": {...}, "z": {...}}` on one line.
    pub fn to_json(&self) -> String {
        let f = &self.fit;
        serde_json::json!({
            "x": {"alpha": f.x.alpha, "beta": f.x.beta, "rmse": f.x.rmse},
            "y": {"alpha": f.y.alpha, "beta": f.y.beta, "rmse": f.y.rmse},
            "z": {"alpha": f.z.alpha, "beta": f.z.beta, "rmse": f.z.rmse},
        })
        .to_string()
    }

    /// The run, the fit per axis beside the scenario's own alpha, beta, and the closed loop's
    /// limits, as a table for people (`sc` is the identified scenario).
    pub fn to_text(&self, sc: &Scenario) -> String {
        let f = &self.fit;
        let mut out = format!(
            "identify: {} setpoint steps held {} s each ({} samples of {:.4} s), seed {}, \
             amplitude {} m\n",
            self.steps,
            sc.hybrid.thyb,
            self.samples,
            sc.lower.ts,
            sc.identify.seed,
            sc.identify.amplitude
        );
        out.push_str("model a(k+1) = alpha a(k) + beta a_d(k), least squares per axis\n");
        out.push_str(
            "axis   alpha    beta   alpha+beta  rmse [m]   | scenario alpha/beta  rmse [m]   | \
             step rms [m]\n",
        );
        for (i, (n, fit)) in [("x", f.x), ("y", f.y), ("z", f.z)].iter().enumerate() {
            let [pa, pb] = self.settings_alpha_beta[i];
            let _ = writeln!(
                out,
                "{n:<4} {:>7.4} {:>7.4} {:>11.4} {:>9.4}   | {pa:>8.3} / {pb:<8.3} {:>9.4}   | \
                 {:>8.3}",
                fit.alpha,
                fit.beta,
                fit.alpha + fit.beta,
                fit.rmse,
                self.settings_rmse[i],
                self.step_rms[i]
            );
        }
        let _ = writeln!(
            out,
            "closed loop: {} QP fallbacks, max |pitch|,|roll| {:.4} rad, voltages in [{:.3}, \
             {:.3}] V",
            self.fallbacks, self.max_tilt, self.voltage_range[0], self.voltage_range[1]
        );
        let _ = writeln!(
            out,
            "flown path off the predicted segment: at most {:.3} m with the fit, {:.3} m with \
             the scenario's alpha/beta (hybrid.margin covers it)",
            self.path_deviation[0], self.path_deviation[1]
        );
        out
    }
}

/// Least squares `next ~ alpha cur + beta sp` over paired samples. `None` when the two
/// regressors are (nearly) collinear.
pub fn fit_axis(cur: &[f64], sp: &[f64], next: &[f64]) -> Option<AxisFit> {
    let n = cur.len();
    if n < 2 || sp.len() != n || next.len() != n {
        return None;
    }
    let (mut s11, mut s12, mut s22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        s11 += cur[i] * cur[i];
        s12 += cur[i] * sp[i];
        s22 += sp[i] * sp[i];
        b1 += cur[i] * next[i];
        b2 += sp[i] * next[i];
    }
    let det = s11 * s22 - s12 * s12;
    let scale = (s11 * s22).max(1e-300);
    if det.is_nan() || det.abs() <= 1e-12 * scale {
        return None;
    }
    let alpha = (s22 * b1 - s12 * b2) / det;
    let beta = (s11 * b2 - s12 * b1) / det;
    let rmse = residual_rms(cur, sp, next, alpha, beta);
    Some(AxisFit { alpha, beta, rmse })
}

/// RMS of `next - alpha cur - beta sp`.
pub fn residual_rms(cur: &[f64], sp: &[f64], next: &[f64], alpha: f64, beta: f64) -> f64 {
    let n = cur.len().max(1) as f64;
    let ss: f64 = (0..cur.len())
        .map(|i| (next[i] - alpha * cur[i] - beta * sp[i]).powi(2))
        .sum();
    (ss / n).sqrt()
}

/// The setpoint sequence of the experiment: a random walk with uniform increments in
/// `[-amplitude, amplitude]` per axis from the origin, the altitude reflected at zero.
pub fn setpoint_sequence(steps: usize, amplitude: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut cur = [0.0f64; 3];
    (0..steps)
        .map(|_| {
            for c in cur.iter_mut() {
                *c += rng.random_range(-amplitude..=amplitude);
            }
            cur[2] = cur[2].abs();
            cur
        })
        .collect()
}

/// Why [`identify`] could not run its experiment.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentifyError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The linear MPC could not be built.
    #[error(transparent)]
    Controller(#[from] LmpcError),
    /// The setpoints do not separate alpha from beta on an axis (`x`, `y` or `z`).
    #[error("axis {axis}: the experiment does not excite alpha and beta apart")]
    NotExcited {
        /// The axis.
        axis: char,
    },
}

/// Run the experiment of `sc.identify` and fit every axis; also returns the trace.
pub fn identify(sc: &Scenario) -> Result<(IdentifyReport, Trace), IdentifyError> {
    sc.validate()?;
    let id = &sc.identify;
    let spk = sc.samples_per_hybrid_step();
    let setpoints = setpoint_sequence(id.steps, id.amplitude, id.seed);
    let mut cl = ClosedLoop::new(&sc.vehicle, &sc.lower, [0.0, 0.0, 0.0])?;
    let n = id.steps * spk;
    let tr = run_closed_loop(&mut cl, n, |k| setpoints[k / spk]);
    let mut fits = Vec::with_capacity(3);
    let mut settings_rmse = [0.0; 3];
    let mut step_rms = [0.0; 3];
    for a in 0..3 {
        let pos: Vec<f64> = (0..=id.steps)
            .map(|k| tr.states[k * spk][idx::X + a])
            .collect();
        let sp: Vec<f64> = setpoints.iter().map(|s| s[a]).collect();
        let cur = &pos[..id.steps];
        let next = &pos[1..];
        let fit = fit_axis(cur, &sp, next).ok_or(IdentifyError::NotExcited {
            axis: "xyz".as_bytes()[a] as char,
        })?;
        fits.push(fit);
        settings_rmse[a] = residual_rms(cur, &sp, next, sc.hybrid.alpha[a], sc.hybrid.beta[a]);
        let mut prev = 0.0;
        let mut ss = 0.0;
        for s in &sp {
            ss += (s - prev).powi(2);
            prev = *s;
        }
        step_rms[a] = (ss / id.steps as f64).sqrt();
    }
    let mut vr = [f64::INFINITY, f64::NEG_INFINITY];
    for v in &tr.voltages {
        vr[0] = vr[0].min(v.min());
        vr[1] = vr[1].max(v.max());
    }
    let max_tilt = tr
        .states
        .iter()
        .map(|s| s[idx::THETA].abs().max(s[idx::PHI].abs()))
        .fold(0.0, f64::max);
    let positions: Vec<[f64; 3]> = tr
        .states
        .iter()
        .map(|s| [s[idx::X], s[idx::Y], s[idx::Z]])
        .collect();
    let fitted = [0, 1, 2].map(|a| [fits[a].alpha, fits[a].beta]);
    let own = [0, 1, 2].map(|a| [sc.hybrid.alpha[a], sc.hybrid.beta[a]]);
    let path_deviation = [fitted, own].map(|ab| path_deviation(&positions, &setpoints, spk, &ab));
    let report = IdentifyReport {
        fit: Identified {
            x: fits[0],
            y: fits[1],
            z: fits[2],
        },
        settings_rmse,
        settings_alpha_beta: [0, 1, 2].map(|a| [sc.hybrid.alpha[a], sc.hybrid.beta[a]]),
        step_rms,
        steps: id.steps,
        samples: n,
        fallbacks: tr.fallbacks(),
        max_tilt,
        voltage_range: vr,
        path_deviation,
    };
    Ok((report, tr))
}

/// The largest distance of `positions[s]` (one per lower-layer sample, `spk` per hybrid step)
/// from the segment from the step's first position `p` to the abstraction's prediction
/// `alpha p + beta a_d` (`ab[axis] = [alpha, beta]`, `a_d = setpoints[step]`).
pub fn path_deviation(
    positions: &[[f64; 3]],
    setpoints: &[[f64; 3]],
    spk: usize,
    ab: &[[f64; 2]; 3],
) -> f64 {
    let mut worst: f64 = 0.0;
    for (k, sp) in setpoints.iter().enumerate() {
        let Some(steps) = positions.get(k * spk..=(k + 1) * spk) else {
            break;
        };
        let p = steps[0];
        let pred = [0, 1, 2].map(|a| ab[a][0] * p[a] + ab[a][1] * sp[a]);
        for q in steps {
            worst = worst.max(segment_distance(q, &p, &pred));
        }
    }
    worst
}

/// Distance from `q` to the segment `a -> b`.
fn segment_distance(q: &[f64; 3], a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let ab = [0, 1, 2].map(|c| b[c] - a[c]);
    let aq = [0, 1, 2].map(|c| q[c] - a[c]);
    let l2: f64 = ab.iter().map(|v| v * v).sum();
    let t = if l2 > 0.0 {
        ((0..3).map(|c| aq[c] * ab[c]).sum::<f64>() / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (0..3)
        .map(|c| (aq[c] - t * ab[c]).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_as_json_and_as_a_table() {
        let fit = |alpha: f64| AxisFit {
            alpha,
            beta: 1.0 - alpha,
            rmse: 0.01,
        };
        let r = IdentifyReport {
            fit: Identified {
                x: fit(0.5),
                y: fit(0.25),
                z: fit(0.75),
            },
            settings_rmse: [0.02; 3],
            settings_alpha_beta: [[0.6, 0.4]; 3],
            step_rms: [1.0; 3],
            steps: 40,
            samples: 400,
            fallbacks: 0,
            max_tilt: 0.1,
            voltage_range: [5.0, 6.0],
            path_deviation: [0.25, 1.5],
        };
        assert_eq!(
            r.to_json(),
            r#"{"x":{"alpha":0.5,"beta":0.5,"rmse":0.01},"y":{"alpha":0.25,"beta":0.75,"rmse":0.01},"z":{"alpha":0.75,"beta":0.25,"rmse":0.01}}"#
        );
        let text = r.to_text(&Scenario::default());
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 8);
        assert!(lines[0].starts_with("identify: 40 setpoint steps held "));
        assert_eq!(
            lines[3],
            "x     0.5000  0.5000      1.0000    0.0100   |    0.600 / 0.400       0.0200   |    1.000"
        );
        assert_eq!(
            lines[6],
            "closed loop: 0 QP fallbacks, max |pitch|,|roll| 0.1000 rad, voltages in [5.000, 6.000] V"
        );
        assert_eq!(
            lines[7],
            "flown path off the predicted segment: at most 0.250 m with the fit, 1.500 m with the \
             scenario's alpha/beta (hybrid.margin covers it)"
        );
    }

    #[test]
    fn path_deviation_of_a_path_off_its_segment() {
        // one step of 2 samples: predicted segment (0,0,0) -> (0.5,0,0) for a_d = (1,0,0);
        // the path bulges 0.3 m off it in y, then ends 0.2 m beyond its end in x
        let ab = [[0.5, 0.5]; 3];
        let path = [[0.0, 0.0, 0.0], [0.25, 0.3, 0.0], [0.7, 0.0, 0.0]];
        let d = path_deviation(&path, &[[1.0, 0.0, 0.0]], 2, &ab);
        assert!((d - 0.3).abs() < 1e-12, "{d}");
        let d = path_deviation(&path[..2], &[[1.0, 0.0, 0.0]], 2, &ab);
        assert_eq!(d, 0.0, "an incomplete step is left out");
    }
}
