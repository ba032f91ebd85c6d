//! The outputs of a mission: `summary.json` (keys of ../shared/spec/cli.md), `trajectories.csv`,
//! the figures' data, and the comparison table of `hysc compare` (paper Table 3).

use super::simulate::MissionResult;
use crate::planner::PlannerKind;
use crate::plant::quadcopter::NX;
use crate::report::mission::{
    positions_svg, top_view_svg, trajectories_3d_svg, voltages_svg, MissionPlot, VehicleSeries,
};
use crate::report::PlotError;
use crate::scenario::Scenario;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fmt::Write as _;

fn finite_or_null(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// Injected and detected events of a run, by kind (only the kinds that occurred): the
/// scenario's faults and the estimator's substitutions ([`MissionResult::faults`]), fallbacks
/// of the hybrid layer by status and of the linear MPC, and contacts.
pub fn faults(r: &MissionResult) -> BTreeMap<String, usize> {
    let mut f = r.faults.clone();
    for s in r.hybrid.iter().flat_map(|h| &h.solves) {
        if s.fallback {
            *f.entry(format!("hybrid_fallback_{}", s.status))
                .or_insert(0) += 1;
        }
    }
    if r.lmpc_fallbacks > 0 {
        f.insert("lmpc_fallback".into(), r.lmpc_fallbacks);
    }
    if r.contacts.collisions > 0 {
        f.insert("collision".into(), r.contacts.collisions);
    }
    for (k, n) in &r.links.counts {
        *f.entry(k.clone()).or_insert(0) += n;
    }
    f
}

/// The summary of a run as JSON (the keys of cli.md first, then details).
pub fn summary_json(r: &MissionResult) -> Value {
    let m = &r.metrics;
    let c = &r.contacts;
    let min_obs = c.nearest_obstacle();
    let events: Vec<Value> = c
        .events
        .iter()
        .map(|(t, v, what)| json!({"time_s": t, "vehicle": v + 1, "event": what}))
        .collect();
    let fallbacks: Vec<Value> = r
        .hybrid
        .iter()
        .flat_map(|h| h.solves.iter().map(move |s| (h.sample, s)))
        .filter(|(_, s)| s.fallback)
        .map(|(k, s)| {
            json!({
                "time_s": k as f64 * r.ts,
                "vehicle": s.vehicle.map(|v| v + 1),
                "status": s.status,
                "note": s.note,
            })
        })
        .collect();
    let mut out = json!({
        "planner": r.planner.as_str(),
        "duration_s": r.duration_s,
        "J_tt": m.j_tt,
        "J_fpt": m.j_fpt,
        "J_u": m.j_u,
        "collisions": c.collisions,
        "collided": c.collisions > 0,
        "min_obstacle_distance_m": finite_or_null(min_obs),
        "min_vehicle_distance_m": finite_or_null(c.min_vehicle_distance),
        "leader_final_error_m": m.leader_final_error,
        "time_to_target_s": m.time_to_target,
        "hybrid_solve_ms": m.hybrid_solve_ms,
        "lmpc_solve_us": m.lmpc_solve_us,
        "hybrid_fallbacks": m.hybrid_fallbacks,
        "wall_time_s": r.wall_time_s,
        "between_samples": r.between_samples,
        "max_penetration_m": c.max_penetration,
        "faults": faults(r),
        "metrics_samples": [m.samples.0, m.samples.1],
        "min_obstacle_distance_per_obstacle_m":
            c.min_obstacle_distance.iter().map(|d| finite_or_null(*d)).collect::<Vec<_>>(),
        "formation_final_error_m": m.formation_final_error,
        "formation_tail_max_error_m": m.formation_tail_max_error,
        "hybrid_steps": r.hybrid.len(),
        "hybrid_solves": m.hybrid_solves,
        "hybrid_nodes": m.hybrid_nodes,
        "lmpc_fallbacks": r.lmpc_fallbacks,
        "vehicles": r.states.len(),
        "contact_events": events,
        "hybrid_fallback_events": fallbacks,
    });
    if let (Some(stats), Value::Object(o)) = (&r.links.stats, &mut out) {
        // only runs over a bus have these
        o.insert("bus".into(), stats.clone());
        let events =
            r.links.events.iter().map(
                |(t, v, what)| json!({"time_s": t, "vehicle": v.map(|v| v + 1), "event": what}),
            );
        o.insert("bus_events".into(), Value::Array(events.collect()));
    }
    out
}

const STATE_NAMES: [&str; NX] = [
    "theta", "phi", "psi", "x", "y", "z", "dtheta", "dphi", "dpsi", "dx", "dy", "dz",
];

/// `trajectories.csv`: one row per sample `k = 0..=n` with the time, then per vehicle its 12
/// states at `k Ts`, the setpoint and the voltages over `[k Ts, (k+1) Ts)` (empty on the last
/// row), and the hybrid step that took effect at `k` (status, nodes, solve time in ms; empty
/// between hybrid steps; the centralized solve is repeated on every vehicle).
pub fn trajectories_csv(r: &MissionResult) -> String {
    let nv = r.states.len();
    let n = r.voltages.first().map_or(0, |v| v.len());
    let mut out = String::with_capacity((n + 2) * nv * 200);
    out.push('t');
    for v in 1..=nv {
        for s in STATE_NAMES {
            let _ = write!(out, ",v{v}_{s}");
        }
        for s in ["x_ref", "y_ref", "z_ref", "V1", "V2", "V3", "V4"] {
            let _ = write!(out, ",v{v}_{s}");
        }
        for s in ["hyb_status", "hyb_nodes", "hyb_ms"] {
            let _ = write!(out, ",v{v}_{s}");
        }
    }
    out.push('\n');
    let mut at: BTreeMap<usize, &super::simulate::HybridStepLog> = BTreeMap::new();
    for h in &r.hybrid {
        at.insert(h.sample, h);
    }
    for k in 0..=n {
        let _ = write!(out, "{:.6}", k as f64 * r.ts);
        for v in 0..nv {
            for x in r.states[v][k].iter() {
                let _ = write!(out, ",{x}");
            }
            if k < n {
                for x in r.references[v][k] {
                    let _ = write!(out, ",{x}");
                }
                for x in r.voltages[v][k].iter() {
                    let _ = write!(out, ",{x}");
                }
            } else {
                out.push_str(",,,,,,,");
            }
            let solve = at.get(&k).and_then(|h| {
                h.solves
                    .iter()
                    .find(|s| s.vehicle == Some(v))
                    .or_else(|| h.solves.iter().find(|s| s.vehicle.is_none()))
            });
            match solve {
                Some(s) => {
                    let status = if s.fallback {
                        format!("{}+fallback", s.status)
                    } else {
                        s.status.clone()
                    };
                    let _ = write!(out, ",{status},{},{:.4}", s.nodes, s.solve_time_s * 1e3);
                }
                None => out.push_str(",,,"),
            }
        }
        out.push('\n');
    }
    out
}

/// A mission figure that could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("figure {name}: {error}")]
pub struct FigureError {
    /// The figure's file name.
    pub name: &'static str,
    /// Why it could not be drawn.
    pub error: PlotError,
}

/// The files of a run, named as `hysc simulate` writes them: `summary.json`,
/// `trajectories.csv` and the four SVG figures, in that order.
pub fn run_files(
    sc: &Scenario,
    r: &MissionResult,
) -> Result<Vec<(&'static str, String)>, FigureError> {
    let summary = serde_json::to_string_pretty(&summary_json(r)).unwrap_or_default();
    let mut files = vec![
        ("summary.json", summary),
        ("trajectories.csv", trajectories_csv(r)),
    ];
    let plot = plot_data(r, sc.mission.target, (sc.lower.v_min, sc.lower.v_max));
    type Figure = fn(&MissionPlot) -> Result<String, PlotError>;
    let figures: [(&str, Figure); 4] = [
        ("trajectories_3d.svg", trajectories_3d_svg),
        ("top_view.svg", top_view_svg),
        ("positions.svg", positions_svg),
        ("voltages.svg", voltages_svg),
    ];
    for (name, draw) in figures {
        let svg = draw(&plot).map_err(|error| FigureError { name, error })?;
        files.push((name, svg));
    }
    Ok(files)
}

/// A run's figures of merit, one line each (the text `hysc simulate` and `hysc compare` print).
pub fn summary_text(r: &MissionResult) -> String {
    let m = &r.metrics;
    let c = &r.contacts;
    let mut s = String::new();
    let between = if r.planner.is_hybrid() {
        let on = if r.between_samples { "on" } else { "off" };
        format!(", between-samples condition {on}")
    } else {
        String::new()
    };
    let _ = writeln!(
        s,
        "{}: {:.0} s simulated in {:.1} s wall{between}",
        r.planner, r.duration_s, r.wall_time_s
    );
    let _ = writeln!(
        s,
        "  J_tt {:.1}  J_fpt {:.1}  J_u {:.2}  (samples {}..{})",
        m.j_tt, m.j_fpt, m.j_u, m.samples.0, m.samples.1
    );
    let _ = writeln!(
        s,
        "  collisions {}  max penetration {:.3} m  min distance to obstacles {:.3} m, between \
         vehicles {:.3} m",
        c.collisions,
        c.max_penetration,
        c.nearest_obstacle(),
        c.min_vehicle_distance
    );
    let ttt = m
        .time_to_target
        .map_or("never".into(), |t| format!("{t:.1} s"));
    let fe: Vec<String> = m
        .formation_final_error
        .iter()
        .map(|e| format!("{e:.3}"))
        .collect();
    let _ = writeln!(
        s,
        "  leader final error {:.3} m, within tolerance at {ttt}; formation error at the end [{}] m",
        m.leader_final_error,
        fe.join(", ")
    );
    if r.planner.is_hybrid() {
        let _ = writeln!(
            s,
            "  hybrid: {} solves, {} fallbacks; solve ms median {:.2}, p95 {:.2}, max {:.2}; \
             nodes median {:.0}, max {:.0}",
            m.hybrid_solves,
            m.hybrid_fallbacks,
            m.hybrid_solve_ms.median,
            m.hybrid_solve_ms.p95,
            m.hybrid_solve_ms.max,
            m.hybrid_nodes.median,
            m.hybrid_nodes.max
        );
    }
    let _ = writeln!(
        s,
        "  linear MPC: us median {:.1}, p95 {:.1}, max {:.1}; {} QP fallbacks",
        m.lmpc_solve_us.median, m.lmpc_solve_us.p95, m.lmpc_solve_us.max, r.lmpc_fallbacks
    );
    s
}

/// The data of the mission figures.
pub fn plot_data(r: &MissionResult, target: [f64; 3], v_limits: (f64, f64)) -> MissionPlot {
    let title = match r.planner {
        PlannerKind::Decentralized => "decentralized hybrid MPC",
        PlannerKind::Centralized => "centralized hybrid MPC",
        PlannerKind::Potential => "potential fields",
    };
    let vehicles = r
        .states
        .iter()
        .enumerate()
        .map(|(v, st)| VehicleSeries {
            name: if v == 0 {
                "leader".into()
            } else {
                format!("follower {v}")
            },
            positions: st.iter().map(|s| [s[3], s[4], s[5]]).collect(),
            references: r.references[v].clone(),
            voltages: r.voltages[v]
                .iter()
                .map(|u| [u[0], u[1], u[2], u[3]])
                .collect(),
        })
        .collect();
    MissionPlot {
        title: if r.planner.is_hybrid() && !r.between_samples {
            format!("{title} (constraints at samples only)")
        } else {
            title.to_string()
        },
        ts: r.ts,
        vehicles,
        obstacles: r.obstacles.clone(),
        target,
        v_limits,
    }
}

/// The paper's Table 3: per scheme, the relative change against centralized (%) of J_tt,
/// J_fpt, J_u, and the CPU time per hybrid step (s; CPLEX 11.1 on a Core 2 Duo).
pub const PAPER_TABLE3: [(&str, [f64; 3], Option<f64>); 3] = [
    ("decentralized", [-0.09, -0.51, -0.03], Some(0.073)),
    ("centralized", [0.0, 0.0, 0.0], Some(0.466)),
    ("potential", [210.0, 294.0, 213.0], None),
];

fn rel(a: f64, base: f64) -> f64 {
    if base.abs() > 0.0 {
        (a / base - 1.0) * 100.0
    } else {
        f64::NAN
    }
}

/// The comparison table: our figures normalised to centralized beside the paper's, and the
/// time per hybrid step, distances and collisions of each scheme. `runs` holds one result per
/// scheme (any order; a missing centralized run leaves the relative columns empty).
pub fn compare_table(runs: &[&MissionResult]) -> String {
    let base = runs
        .iter()
        .find(|r| r.planner == PlannerKind::Centralized)
        .map(|r| &r.metrics);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Table 3: figures of merit relative to centralized (ours | paper), samples {}..{}",
        runs.first().map_or(0, |r| r.metrics.samples.0),
        runs.first().map_or(0, |r| r.metrics.samples.1)
    );
    let _ = writeln!(
        s,
        "{:<14} {:>18} {:>18} {:>18} | {:>14} {:>14}",
        "scheme", "J_tt %", "J_fpt %", "J_u %", "step ms (ours)", "step s (paper)"
    );
    for r in runs {
        let m = &r.metrics;
        let paper = PAPER_TABLE3
            .iter()
            .find(|p| p.0 == r.planner.as_str())
            .copied();
        let cell = |ours: f64, paper: Option<f64>| {
            let o = if ours.is_finite() {
                format!("{ours:+.2}")
            } else {
                "-".into()
            };
            let p = paper.map_or("-".into(), |p| format!("{p:+.2}"));
            format!("{o:>8} | {p:>7}")
        };
        let (a, b, c) = match base {
            Some(bm) => (
                rel(m.j_tt, bm.j_tt),
                rel(m.j_fpt, bm.j_fpt),
                rel(m.j_u, bm.j_u),
            ),
            None => (f64::NAN, f64::NAN, f64::NAN),
        };
        // time per hybrid step: the sum of the step's solves (all vehicles for decentralized)
        let per_step: Vec<f64> = r
            .hybrid
            .iter()
            .filter(|h| !h.solves.is_empty())
            .map(|h| h.solves.iter().map(|s| s.solve_time_s).sum::<f64>() * 1e3)
            .collect();
        let st = super::metrics::Stats::of(&per_step);
        let _ = writeln!(
            s,
            "{:<14} {:>18} {:>18} {:>18} | {:>14} {:>14}",
            r.planner.as_str(),
            cell(a, paper.map(|p| p.1[0])),
            cell(b, paper.map(|p| p.1[1])),
            cell(c, paper.map(|p| p.1[2])),
            format!("{:.1}", st.median),
            paper
                .and_then(|p| p.2)
                .map_or("-".into(), |t| format!("{t:.3}")),
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{:<14} {:>10} {:>10} {:>10} {:>11} {:>11} {:>10} {:>9} {:>10} {:>9}",
        "scheme",
        "J_tt",
        "J_fpt",
        "J_u",
        "min obs m",
        "min veh m",
        "collisions",
        "fallbacks",
        "solve ms",
        "p95 ms"
    );
    for r in runs {
        let m = &r.metrics;
        let min_obs = r.contacts.nearest_obstacle();
        let _ = writeln!(
            s,
            "{:<14} {:>10.1} {:>10.1} {:>10.2} {:>11.3} {:>11.3} {:>10} {:>9} {:>10.2} {:>9.2}",
            r.planner.as_str(),
            m.j_tt,
            m.j_fpt,
            m.j_u,
            min_obs,
            r.contacts.min_vehicle_distance,
            r.contacts.collisions,
            m.hybrid_fallbacks,
            m.hybrid_solve_ms.median,
            m.hybrid_solve_ms.p95
        );
    }
    s
}
