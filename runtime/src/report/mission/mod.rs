//! The figures of a closed-loop mission as SVG text: the flown paths in a perspective 3-D view
//! with the obstacles, the same seen from above, the positions with their references against
//! time, and the motor voltages against time with their limits.
//!
//! Every line is decimated to at most [`MAX_POINTS`] points (the 3-D and top views keep every
//! k-th sample and the last, the time series keep the lowest and highest value of each bucket),
//! so a 300 s mission of 4,200 samples per vehicle gives files of a few hundred kB. Non-finite
//! samples are skipped. Sample `k` of every series is at time `k ts`.

mod decimate;
mod geometry;
mod legend;
mod series;
pub(crate) mod style;
pub(crate) mod ticks;
mod top;
mod view3d;

use crate::report::PlotError;
use crate::scenario::{Polytope, Vec3};
use geometry::finite3;

pub use series::{positions_svg, voltages_svg};
pub use top::top_view_svg;
pub use view3d::trajectories_3d_svg;

/// The most points drawn per line.
pub const MAX_POINTS: usize = 1500;

/// The recorded series of one vehicle, indexed by sample `k` (time `k ts`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VehicleSeries {
    /// Name shown in the legends, e.g. `"leader"`.
    pub name: String,
    /// Flown positions `(x, y, z)` (m).
    pub positions: Vec<Vec3>,
    /// Position references given to the lower layer (m); may be one shorter than `positions`.
    pub references: Vec<Vec3>,
    /// Motor voltages `V1..V4` (V); may be one shorter than `positions`.
    pub voltages: Vec<[f64; 4]>,
}

/// Everything the mission figures show.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionPlot {
    /// Title of every figure, e.g. `"decentralized hybrid MPC"`.
    pub title: String,
    /// Sample time (s): sample `k` is at time `k ts`.
    pub ts: f64,
    /// The vehicles, each drawn in its own colour in every figure.
    pub vehicles: Vec<VehicleSeries>,
    /// The true obstacle shapes (any bounded 3-D polytope).
    pub obstacles: Vec<Polytope>,
    /// The leader's target (m).
    pub target: Vec3,
    /// Lowest and highest motor voltage (V), drawn dashed.
    pub v_limits: (f64, f64),
}

/// The sample time every figure needs: finite and positive.
fn check_ts(p: &MissionPlot) -> Result<(), PlotError> {
    if p.ts.is_finite() && p.ts > 0.0 {
        Ok(())
    } else {
        Err(PlotError::SampleTime(p.ts))
    }
}

/// True when some vehicle has a finite position (the 3-D view, the top view and the positions
/// need one).
fn has_positions(p: &MissionPlot) -> bool {
    p.vehicles.iter().any(|v| v.positions.iter().any(finite3))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// Catmull-Rom through `wp` at parameter `s` in [0, 1].
    fn spline(wp: &[Vec3], s: f64) -> Vec3 {
        let n = wp.len() - 1;
        let u = (s.clamp(0.0, 1.0) * n as f64).min(n as f64 - 1e-12);
        let i = u.floor() as usize;
        let t = u - i as f64;
        let p0 = wp[i.saturating_sub(1)];
        let p1 = wp[i];
        let p2 = wp[(i + 1).min(n)];
        let p3 = wp[(i + 2).min(n)];
        [0, 1, 2].map(|c| {
            0.5 * (2.0 * p1[c]
                + (-p0[c] + p2[c]) * t
                + (2.0 * p0[c] - 5.0 * p1[c] + 4.0 * p2[c] - p3[c]) * t * t
                + (-p0[c] + 3.0 * p1[c] - 3.0 * p2[c] + p3[c]) * t * t * t)
        })
    }

    /// Three vehicles weaving past the reference mission's four tetrahedra, 4,200 samples each.
    fn synthetic() -> MissionPlot {
        let sc = Scenario::default();
        let obstacles: Vec<Polytope> = (0..sc.obstacles.len())
            .filter_map(|i| sc.obstacle_polytope(i, &sc.obstacles[i].position))
            .collect();
        let target = sc.mission.target;
        let ts = sc.lower.ts;
        let n = 4200;
        let leader_wp = vec![
            [0.0, 0.0, 0.0],
            [0.5, 0.0, 1.5],
            [5.0, -1.5, 2.0],
            [13.0, 2.0, 2.5],
            [18.0, 9.5, 3.0],
            [25.0, 13.5, 3.5],
            [31.5, 20.5, 4.5],
            [34.0, 31.0, 5.5],
            target,
        ];
        let mut vehicles = Vec::new();
        for (j, name) in ["leader", "follower 1", "follower 2"].iter().enumerate() {
            let (start, off, delay) = if j == 0 {
                ([0.0; 3], [0.0; 3], 0.0)
            } else {
                (
                    sc.mission.follower_starts[j - 1],
                    sc.mission.follower_offsets[j - 1],
                    sc.mission.takeoff_delays[j - 1],
                )
            };
            let side = [2.2 * j as f64, -2.2 * j as f64, -0.4 * j as f64];
            let mut wp = vec![start, [start[0], start[1], 1.5]];
            for q in &leader_wp[2..leader_wp.len() - 1] {
                wp.push([q[0] + side[0], q[1] + side[1], (q[2] + side[2]).max(0.5)]);
            }
            wp.push([target[0] - off[0], target[1] - off[1], target[2] - off[2]]);
            let mut pos = Vec::with_capacity(n);
            let mut refs = Vec::with_capacity(n);
            let mut volt = Vec::with_capacity(n);
            let mut x = start;
            let mut held = start;
            for k in 0..n {
                let t = k as f64 * ts;
                let s = ((t - delay) / 240.0).clamp(0.0, 1.0);
                let s = s * s * (3.0 - 2.0 * s);
                if k % 21 == 0 {
                    held = spline(&wp, s);
                }
                pos.push(x);
                refs.push(held);
                let mut u = [0.0; 4];
                for (m, um) in u.iter_mut().enumerate() {
                    *um = 5.6
                        + 0.8 * (held[2] - x[2])
                        + 0.4 * (0.3 * t + m as f64).sin()
                        + 0.15 * ((k % 21) as f64 / 21.0 - 0.5) * (m as f64 - 1.5);
                }
                volt.push(u);
                for c in 0..3 {
                    x[c] += 0.06 * (held[c] - x[c]);
                }
            }
            vehicles.push(VehicleSeries {
                name: name.to_string(),
                positions: pos,
                references: refs,
                voltages: volt,
            });
        }
        MissionPlot {
            title: "decentralized hybrid MPC".into(),
            ts,
            vehicles,
            obstacles,
            target,
            v_limits: (sc.lower.v_min, sc.lower.v_max),
        }
    }

    fn all(p: &MissionPlot) -> [Result<String, PlotError>; 4] {
        [
            trajectories_3d_svg(p),
            top_view_svg(p),
            positions_svg(p),
            voltages_svg(p),
        ]
    }

    fn is_svg(s: &str) -> bool {
        s.starts_with("<svg") || s.starts_with("<?xml")
    }

    /// Checks that all four figures are SVG; with `HYSC_FIGURE_DIR` set, writes them there.
    fn all_svg(p: &MissionPlot, prefix: &str) {
        let names = ["3d", "top", "positions", "voltages"];
        for (r, name) in all(p).into_iter().zip(names) {
            let svg = r.unwrap();
            assert!(is_svg(&svg), "{prefix}_{name} is not SVG");
            assert!(
                svg.len() < 1_000_000,
                "{prefix}_{name} is {} bytes",
                svg.len()
            );
            if let Some(d) = std::env::var_os("HYSC_FIGURE_DIR") {
                let path = std::path::Path::new(&d).join(format!("{prefix}_{name}.svg"));
                std::fs::write(path, &svg).unwrap();
            }
        }
    }

    #[test]
    fn mission_figures_are_svg_with_their_content_and_small() {
        let p = synthetic();
        all_svg(&p, "mission");
        for svg in all(&p) {
            let svg = svg.unwrap();
            assert!(svg.contains("decentralized hybrid MPC"));
            assert!(svg.contains("<polyline"));
        }
        let svg3 = trajectories_3d_svg(&p).unwrap();
        // 4 tetrahedra x 4 faces, plus the three back panes
        assert!(svg3.matches("<polygon").count() >= 16 + 3);
        for l in [
            "x [m]",
            "y [m]",
            "z [m]",
            "leader",
            "follower 2",
            "target",
            "obstacle",
        ] {
            assert!(svg3.contains(l), "3-D view lacks {l}");
        }
        let top = top_view_svg(&p).unwrap();
        assert!(top.matches("<polygon").count() >= 4);
        for l in ["x [m]", "y [m]", "O4", "follower 1"] {
            assert!(top.contains(l), "top view lacks {l}");
        }
        let pos = positions_svg(&p).unwrap();
        for l in ["time t [s]", "x [m]", "z [m]", "reference", "leader"] {
            assert!(pos.contains(l), "positions lack {l}");
        }
        let volt = voltages_svg(&p).unwrap();
        for l in [
            "time t [s]",
            "motor voltage [V]",
            "V4",
            "voltage limits",
            "follower 2",
        ] {
            assert!(volt.contains(l), "voltages lack {l}");
        }
    }

    #[test]
    fn edge_cases_do_not_panic() {
        let full = synthetic();
        // no obstacles, one vehicle
        let mut p = full.clone();
        p.obstacles.clear();
        p.vehicles.truncate(1);
        all_svg(&p, "edge_one_vehicle");
        // NaN entries, a degenerate and an unbounded obstacle, a NaN target
        let mut p = full.clone();
        p.target = [f64::NAN; 3];
        p.obstacles.push(Polytope {
            a: vec![[0.0, 0.0, 1.0]],
            b: vec![1.0],
        });
        p.obstacles.push(Polytope {
            a: vec![[f64::NAN; 3]; 4],
            b: vec![0.0; 4],
        });
        for v in &mut p.vehicles {
            for k in (0..v.positions.len()).step_by(7) {
                v.positions[k][k % 3] = f64::NAN;
            }
            v.references.pop();
            v.voltages.pop();
            v.voltages[10] = [f64::NAN; 4];
        }
        p.v_limits = (f64::NAN, 11.1);
        all_svg(&p, "edge_nan");
        // a single sample, standing still
        let mut p = full.clone();
        for v in &mut p.vehicles {
            v.positions.truncate(1);
            v.references.clear();
            v.voltages.truncate(1);
        }
        all_svg(&p, "edge_one_sample");
        // huge coordinates: drawn or refused, not a panic
        let mut p = full.clone();
        p.vehicles[0].positions[5] = [1e300, -1e300, 1e300];
        p.vehicles[0].references[5] = [-1e308, 1e308, 0.0];
        p.vehicles[0].voltages[5] = [1e308, -1e308, 0.0, 0.0];
        let _ = all(&p);
        p.vehicles[1].positions[5] = [1e30, 1e30, 1e30];
        let _ = all(&p);
        // empty series, no vehicles, bad sample time: errors, not panics
        let mut p = full.clone();
        for v in &mut p.vehicles {
            *v = VehicleSeries::default();
        }
        assert!(all(&p).iter().all(|r| r.is_err()));
        p.vehicles.clear();
        assert!(all(&p).iter().all(|r| r.is_err()));
        let mut p = full;
        p.ts = 0.0;
        assert!(all(&p).iter().all(|r| r.is_err()));
        // one vehicle with positions and NaN-only voltages: voltages is an error, the rest draw
        p.ts = 0.1;
        p.vehicles.truncate(1);
        p.vehicles[0].voltages = vec![[f64::NAN; 4]; 3];
        let r = all(&p);
        assert!(r[3].is_err());
        assert!(r[..3].iter().all(|r| r.is_ok()));
    }
}
