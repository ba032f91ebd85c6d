//! Figures of merit of a flown mission (paper Table 3, over samples `first..=last` of the
//! scenario's `[metrics]`), distances, and solve-time statistics.
#![allow(clippy::needless_range_loop)] // per-axis and per-vehicle index loops read as the maths

use crate::planner::SolveReport;
use crate::plant::quadcopter::{idx, QuadInput, QuadState};
use crate::scenario::{Scenario, Vec3};
use serde::Serialize;

/// Median, 95th percentile and maximum of a sample (0 for an empty one).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Stats {
    /// Median.
    pub median: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Maximum.
    pub max: f64,
}

impl Stats {
    /// The statistics of `v` (NaN entries skipped).
    pub fn of(v: &[f64]) -> Stats {
        let mut s: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
        if s.is_empty() {
            return Stats::default();
        }
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        let p95 = s[((n as f64 * 0.95).ceil() as usize).clamp(1, n) - 1];
        Stats {
            median,
            p95,
            max: s[n - 1],
        }
    }

    fn scaled(self, f: f64) -> Stats {
        Stats {
            median: self.median * f,
            p95: self.p95 * f,
            max: self.max * f,
        }
    }
}

/// The figures of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Metrics {
    /// `J_tt = sum |p_L(k) - p_t|^2` (target-tracking ISE).
    pub j_tt: f64,
    /// `J_fpt = sum_j |p_L - p_Fj - p_dj|^2` (formation ISE).
    pub j_fpt: f64,
    /// `J_u = sum |u(k) - u(k-1)|_1` over every motor voltage of every vehicle.
    pub j_u: f64,
    /// The samples the sums ran over (inclusive).
    pub samples: (usize, usize),
    /// Distance of the leader to the target at the end (m).
    pub leader_final_error: f64,
    /// First time the leader is within `metrics.target_tolerance` of the target (s).
    pub time_to_target: Option<f64>,
    /// `|p_L - p_Fj - p_dj|` per follower at the end (m).
    pub formation_final_error: Vec<f64>,
    /// The largest formation error over the last fifth of the run (m), once the formation
    /// has had time to settle past the obstacles.
    pub formation_tail_max_error: f64,
    /// Hybrid solve times (ms) of every MIQP solve.
    pub hybrid_solve_ms: Stats,
    /// Branch-and-bound nodes per solve.
    pub hybrid_nodes: Stats,
    /// Number of MIQP solves.
    pub hybrid_solves: usize,
    /// Hybrid steps that fell back to the previous plan.
    pub hybrid_fallbacks: usize,
    /// Linear MPC solve times (us).
    pub lmpc_solve_us: Stats,
}

fn pos(s: &crate::plant::QuadState) -> Vec3 {
    [s[idx::X], s[idx::Y], s[idx::Z]]
}

fn sq(a: &Vec3, b: &Vec3) -> f64 {
    (0..3).map(|c| (a[c] - b[c]).powi(2)).sum()
}

/// The formation error vector norm `|p_L - p_F - p_d|`.
fn formation_error(l: &Vec3, f: &Vec3, d: &Vec3) -> f64 {
    (0..3)
        .map(|c| (l[c] - f[c] - d[c]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// What the figures of merit are computed from: a run's sampled states and voltages (per
/// vehicle), its hybrid solves and the linear MPC's solve times.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// Controller sample time (s).
    pub ts: f64,
    /// Per vehicle: the states at the samples.
    pub states: &'a [Vec<QuadState>],
    /// Per vehicle: the voltages applied at the samples.
    pub voltages: &'a [Vec<QuadInput>],
    /// Every hybrid solve of the run.
    pub solves: &'a [&'a SolveReport],
    /// The linear MPC's solve times (s).
    pub lmpc_times_s: &'a [f64],
}

/// Compute the figures of merit of a run of `sc`.
pub fn compute(sc: &Scenario, r: &Run<'_>) -> Metrics {
    let n = r.voltages.first().map_or(0, |v| v.len());
    let first = sc.metrics.first_sample.min(n);
    let last = sc.metrics.last_sample.min(n);
    let tgt = sc.mission.target;
    let offs = &sc.mission.follower_offsets;
    let lead = &r.states[0];
    let (mut j_tt, mut j_fpt, mut j_u) = (0.0, 0.0, 0.0);
    for k in first..=last {
        let pl = pos(&lead[k]);
        j_tt += sq(&pl, &tgt);
        for (j, d) in offs.iter().enumerate() {
            let pf = pos(&r.states[j + 1][k]);
            j_fpt += formation_error(&pl, &pf, d).powi(2);
        }
        if k >= 1 && k < n {
            for v in r.voltages {
                j_u += (v[k] - v[k - 1]).abs().sum();
            }
        }
    }
    let pl_end = pos(&lead[n]);
    let time_to_target = lead
        .iter()
        .position(|s| sq(&pos(s), &tgt).sqrt() <= sc.metrics.target_tolerance)
        .map(|k| k as f64 * r.ts);
    let formation_final_error = offs
        .iter()
        .enumerate()
        .map(|(j, d)| formation_error(&pl_end, &pos(&r.states[j + 1][n]), d))
        .collect();
    let tail = n - n / 5;
    let mut formation_tail_max_error: f64 = 0.0;
    for k in tail..=n {
        let pl = pos(&lead[k]);
        for (j, d) in offs.iter().enumerate() {
            formation_tail_max_error =
                formation_tail_max_error.max(formation_error(&pl, &pos(&r.states[j + 1][k]), d));
        }
    }
    let solves = r.solves;
    let ms: Vec<f64> = solves.iter().map(|s| s.solve_time_s * 1e3).collect();
    let nodes: Vec<f64> = solves.iter().map(|s| s.nodes as f64).collect();
    Metrics {
        j_tt,
        j_fpt,
        j_u,
        samples: (first, last),
        leader_final_error: sq(&pl_end, &tgt).sqrt(),
        time_to_target,
        formation_final_error,
        formation_tail_max_error,
        hybrid_solve_ms: Stats::of(&ms),
        hybrid_nodes: Stats::of(&nodes),
        hybrid_solves: solves.len(),
        hybrid_fallbacks: solves.iter().filter(|s| s.fallback).count(),
        lmpc_solve_us: Stats::of(r.lmpc_times_s).scaled(1e6),
    }
}
