//! The closed-loop mission: the nonlinear plants, the linear MPCs at `Ts` and a planner every
//! `Thyb`, with delayed take-offs and leader-follower targets.
//!
//! The loop is split so that it can also run across processes: a [`World`] owns the plants and
//! obstacles and measures every contact along the continuous path (each RK4 sub-step, and the
//! segments between them); the controllers only see measurements ([`PlanInput`], the plant
//! state) and return voltages. [`simulate`] wires them together in one process.

use super::error::MissionError;
use super::faults::{FaultCounts, FaultInjector, Measured, WorldChanges};
use super::geometry::PolytopeGeometry;
use super::measure::Estimator;
use super::metrics::{self, Metrics};
use super::onboard::LowerLayer;
use crate::miqp::Miqp;
use crate::planner::model::ModelSource;
use crate::planner::{
    Centralized, Decentralized, PlanInput, Planner, PlannerKind, PotentialFields, SolveReport,
};
use crate::plant::quadcopter::{idx, rk4, QuadInput, QuadState};
use crate::scenario::{Polytope, Scenario, Vec3};
use std::path::PathBuf;
use std::time::Instant;

impl Scenario {
    /// Take-off time of every vehicle (the leader at 0).
    pub fn takeoff_times(&self) -> Vec<f64> {
        let mut t = vec![0.0];
        t.extend(self.mission.takeoff_delays.iter().copied());
        t
    }

    /// Obstacle `i`'s reference point at time `t` (constant velocity).
    pub fn obstacle_position(&self, i: usize, t: f64) -> Vec3 {
        let o = &self.obstacles[i];
        [0, 1, 2].map(|a| o.position[a] + o.velocity[a] * t)
    }
}

/// How to run a mission.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// The upper-layer scheme.
    pub planner: PlannerKind,
    /// Simulated time (s); `None`: the scenario's `mission.duration`.
    pub duration_s: Option<f64>,
    /// Override of `hybrid.between_samples`.
    pub between_samples: Option<bool>,
    /// Folder the scenario's model paths are relative to.
    pub base_dir: Option<PathBuf>,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            planner: PlannerKind::Decentralized,
            duration_s: None,
            between_samples: None,
            base_dir: None,
        }
    }
}

/// Progress of a run, reported once per hybrid step.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Samples done.
    pub sample: usize,
    /// Samples in all.
    pub samples: usize,
    /// Hybrid steps that fell back so far.
    pub fallbacks: usize,
}

/// What a run tells its caller while it goes (the library itself never prints).
pub trait Observer {
    /// Called after every hybrid step.
    fn progress(&mut self, _p: &Progress) {}
    /// Every MIQP as posed; `name` is a file stem such as `step0003_vehicle2`.
    fn miqp(&mut self, _name: &str, _p: &Miqp) {}
    /// Whether [`Observer::miqp`] wants the problems (posing them costs nothing, but a
    /// planner skips the call when not).
    fn wants_miqp(&self) -> bool {
        false
    }
}

/// An observer that ignores everything.
pub struct Quiet;
impl Observer for Quiet {}

/// The hybrid steps' outcomes at one planning instant.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridStepLog {
    /// The sample at which the plan took effect.
    pub sample: usize,
    /// One report per solve.
    pub solves: Vec<SolveReport>,
}

/// Everything a run produced.
#[derive(Debug, Clone)]
pub struct MissionResult {
    /// The scheme flown.
    pub planner: PlannerKind,
    /// Whether the hybrid models used the between-samples condition.
    pub between_samples: bool,
    /// Sample time `Ts` (s).
    pub ts: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// `states[v][k]`: vehicle `v` at `k Ts`, `k = 0..=n`.
    pub states: Vec<Vec<QuadState>>,
    /// `references[v][k]`: the setpoint over `[k Ts, (k+1) Ts)`.
    pub references: Vec<Vec<Vec3>>,
    /// `voltages[v][k]`: the voltages over `[k Ts, (k+1) Ts)`.
    pub voltages: Vec<Vec<QuadInput>>,
    /// Every hybrid step (every `Thyb`).
    pub hybrid: Vec<HybridStepLog>,
    /// Every linear MPC sample's solve time (s), of the vehicles in flight.
    pub lmpc_times_s: Vec<f64>,
    /// Linear MPC samples whose QP failed (the shifted plan was applied).
    pub lmpc_fallbacks: usize,
    /// The true obstacle shapes at the end of the run.
    pub obstacles: Vec<Polytope>,
    /// Contacts and distances measured along the continuous path.
    pub contacts: Contacts,
    /// Injected faults and detected substitutions, by kind (see [`super::faults`]); the
    /// solver's fallbacks and the contacts are counted from the fields above.
    pub faults: FaultCounts,
    /// Events of the links to controllers in other processes (empty in one process).
    pub links: LinkLog,
    /// Figures of merit.
    pub metrics: Metrics,
    /// Wall time of the run (s), compilation included.
    pub wall_time_s: f64,
}

impl MissionResult {
    /// Contact episodes explained by an explicit "no safe plan" event: a hybrid solve of one of
    /// the vehicles in contact (or the centralized solve) that fell back without a feasible
    /// plan, at one of the hybrid steps at most `window_s` before the contact (the vehicle was
    /// then flying an old plan, or had just left one).
    pub fn explained_collisions(&self, window_s: f64) -> usize {
        let c = &self.contacts;
        c.events
            .iter()
            .zip(&c.participants)
            .filter(|((t, _, _), (v, w))| {
                self.hybrid.iter().any(|h| {
                    let th = h.sample as f64 * self.ts;
                    th <= *t + 1e-9
                        && th + window_s >= *t
                        && h.solves.iter().any(|s| {
                            s.no_safe_plan() && s.vehicle.is_none_or(|x| x == *v || Some(x) == *w)
                        })
                })
            })
            .count()
    }
}

/// Minimum distances and penetrations along the flown paths.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Contacts {
    /// Per real obstacle: the smallest distance of any vehicle to its true shape (m).
    pub min_obstacle_distance: Vec<f64>,
    /// Smallest distance between two vehicles' centres (m).
    pub min_vehicle_distance: f64,
    /// Deepest penetration of any obstacle (m; 0 without contact).
    pub max_penetration: f64,
    /// Contact episodes: a vehicle entering an obstacle, or two vehicles closer than
    /// `metrics.vehicle_collision_distance`.
    pub collisions: usize,
    /// The episodes, for the log: (time s, vehicle, what).
    pub events: Vec<(f64, usize, String)>,
    /// Per episode, in the order of `events`: the vehicle and, for two vehicles too close,
    /// the other one.
    pub participants: Vec<(usize, Option<usize>)>,
}

impl Contacts {
    /// The smallest distance of any vehicle to any obstacle (infinite without obstacles).
    pub fn nearest_obstacle(&self) -> f64 {
        self.min_obstacle_distance
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }
}

/// The plants and obstacles, and the referee that measures contacts on the continuous path.
#[derive(Debug, Clone)]
pub struct World {
    params: crate::plant::QuadParams,
    substeps: usize,
    ts: f64,
    /// Plant states, leader first.
    pub states: Vec<QuadState>,
    time: f64,
    /// Reference point of every obstacle at the start (its shape below is built there).
    obstacle_starts: Vec<Vec3>,
    /// Velocity of every obstacle.
    obstacle_velocities: Vec<Vec3>,
    /// Displacement of every obstacle from its start at `obstacle_since` (an obstacle moves at
    /// its velocity from there; a fault's jump or change of velocity starts a new leg).
    obstacle_offsets: Vec<Vec3>,
    obstacle_since: Vec<f64>,
    /// Per obstacle: scale `k`, and `k / ks`, the safety area's size relative to it.
    obstacle_scales: Vec<(f64, f64)>,
    /// The reference shape `T0` and its centroid.
    tetrahedron: Polytope,
    centroid: Vec3,
    /// The mission area; an obstacle's reference point is kept inside it.
    area: (Vec3, Vec3),
    /// Per vehicle, per motor: the fraction of its normal thrust (1 without a fault).
    motor_fraction: Vec<[f64; 4]>,
    /// Positions at the last and the current sub-step (reused buffers).
    prev: Vec<Vec3>,
    now: Vec<Vec3>,
    shapes: Vec<PolytopeGeometry>,
    inside: Vec<Vec<bool>>,
    close: Vec<Vec<bool>>,
    collision_distance: f64,
    /// What has been measured so far.
    pub contacts: Contacts,
}

fn pos(s: &QuadState) -> Vec3 {
    [s[idx::X], s[idx::Y], s[idx::Z]]
}

fn vel(s: &QuadState) -> Vec3 {
    [s[idx::DX], s[idx::DY], s[idx::DZ]]
}

fn dist(a: &Vec3, b: &Vec3) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl World {
    /// Vehicles at rest at their starts, obstacles at their reference points.
    pub fn new(sc: &Scenario) -> Result<World, MissionError> {
        let mut shapes = Vec::new();
        for (i, o) in sc.obstacles.iter().enumerate() {
            let poly = sc
                .obstacle_polytope(i, &o.position)
                .ok_or(MissionError::NoShape(i))?;
            shapes.push(PolytopeGeometry::new(&poly).ok_or(MissionError::EmptyShape(i))?);
        }
        let starts = sc.starts();
        let states = starts
            .iter()
            .map(|p| {
                let mut s = QuadState::zeros();
                s[idx::X] = p[0];
                s[idx::Y] = p[1];
                s[idx::Z] = p[2];
                s
            })
            .collect();
        let nv = starts.len();
        let mut w = World {
            params: sc.vehicle,
            substeps: sc.lower.substeps.max(1),
            ts: sc.lower.ts,
            states,
            time: 0.0,
            obstacle_starts: sc.obstacles.iter().map(|o| o.position).collect(),
            obstacle_velocities: sc.obstacles.iter().map(|o| o.velocity).collect(),
            obstacle_offsets: vec![[0.0; 3]; sc.obstacles.len()],
            obstacle_since: vec![0.0; sc.obstacles.len()],
            obstacle_scales: sc
                .obstacles
                .iter()
                .map(|o| (o.scale, 1.0 + sc.hybrid.safety_factor * o.scale))
                .collect(),
            tetrahedron: sc.tetrahedron.polytope(),
            centroid: sc.reference_centroid(),
            area: (sc.mission.area_min, sc.mission.area_max),
            motor_fraction: vec![[1.0; 4]; nv],
            prev: Vec::with_capacity(nv),
            now: Vec::with_capacity(nv),
            inside: vec![vec![false; shapes.len()]; nv],
            close: vec![vec![false; nv]; nv],
            shapes,
            collision_distance: sc.metrics.vehicle_collision_distance,
            contacts: Contacts {
                min_obstacle_distance: vec![f64::INFINITY; sc.obstacles.len()],
                min_vehicle_distance: f64::INFINITY,
                ..Default::default()
            },
        };
        let p: Vec<Vec3> = w.states.iter().map(pos).collect();
        w.referee(&p, &p);
        Ok(w)
    }

    /// Measured positions.
    pub fn positions(&self) -> Vec<Vec3> {
        self.states.iter().map(pos).collect()
    }

    /// Measured velocities.
    pub fn velocities(&self) -> Vec<Vec3> {
        self.states.iter().map(vel).collect()
    }

    /// Time now (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Obstacle `i`'s displacement from its start at time `t` (on its current leg).
    fn obstacle_offset(&self, i: usize, t: f64) -> Vec3 {
        let (o, v, t0) = (
            self.obstacle_offsets[i],
            self.obstacle_velocities[i],
            self.obstacle_since[i],
        );
        [0, 1, 2].map(|c| o[c] + v[c] * (t - t0))
    }

    /// The true reference point `p_i` of every obstacle now.
    pub fn obstacle_positions(&self) -> Vec<Vec3> {
        (0..self.shapes.len())
            .map(|i| {
                let off = self.obstacle_offset(i, self.time);
                [0, 1, 2].map(|c| self.obstacle_starts[i][c] + off[c])
            })
            .collect()
    }

    /// The centroid of every obstacle now.
    pub fn obstacle_centroids(&self) -> Vec<Vec3> {
        self.obstacle_positions()
            .iter()
            .zip(&self.obstacle_scales)
            .map(|(q, (k, _))| [0, 1, 2].map(|c| q[c] + self.centroid[c] / k))
            .collect()
    }

    /// Move obstacle `i` to reference point `q` now (kept in the mission area); it goes on at
    /// its velocity from there.
    pub fn move_obstacle(&mut self, i: usize, q: &Vec3) {
        let (lo, hi) = self.area;
        let q = [0, 1, 2].map(|c| q[c].clamp(lo[c], hi[c]));
        self.obstacle_offsets[i] = [0, 1, 2].map(|c| q[c] - self.obstacle_starts[i][c]);
        self.obstacle_since[i] = self.time;
    }

    /// Give obstacle `i` the velocity `v` from now on.
    pub fn set_obstacle_velocity(&mut self, i: usize, v: Vec3) {
        self.obstacle_offsets[i] = self.obstacle_offset(i, self.time);
        self.obstacle_since[i] = self.time;
        self.obstacle_velocities[i] = v;
    }

    /// Motor `m` (0..4) of vehicle `v` gives `fraction` of its normal thrust from now on.
    pub fn set_motor_fraction(&mut self, v: usize, m: usize, fraction: f64) {
        if let Some(f) = self.motor_fraction.get_mut(v).and_then(|f| f.get_mut(m)) {
            *f = fraction;
        }
    }

    /// Apply a fault's changes to the world.
    pub fn apply(&mut self, ch: &WorldChanges) {
        for (i, q) in &ch.jumps {
            self.move_obstacle(*i, q);
        }
        for (i, v) in &ch.velocities {
            self.set_obstacle_velocity(*i, *v);
        }
        for (v, m, f) in &ch.motors {
            self.set_motor_fraction(*v, *m, *f);
        }
    }

    /// The reference point that puts obstacle `i`'s centroid at the altitude of a vehicle at
    /// `p` with velocity `vel`, ahead of it (along its horizontal velocity; from the centroid
    /// `from`'s side when it hardly moves), with `p` halfway between the obstacle's surface and
    /// its safety area's.
    pub fn jump_position(&self, i: usize, p: &Vec3, vel: &Vec3, from: &Vec3) -> Vec3 {
        let (k, ratio) = self.obstacle_scales[i];
        let unit = |d: [f64; 2]| {
            let n = d[0].hypot(d[1]);
            (n > 1e-9).then(|| [d[0] / n, d[1] / n, 0.0])
        };
        // u points from the new centroid to the vehicle
        let u = unit([-vel[0], -vel[1]])
            .filter(|_| vel[0].hypot(vel[1]) > 0.1)
            .or_else(|| unit([p[0] - from[0], p[1] - from[1]]))
            .unwrap_or([1.0, 0.0, 0.0]);
        let t = &self.tetrahedron;
        // exit of the ray c + s u from T0 / k around its centroid
        let exit = t
            .a
            .iter()
            .zip(&t.b)
            .filter_map(|(a, b)| {
                let au = a[0] * u[0] + a[1] * u[1] + a[2] * u[2];
                let slack = b
                    - (a[0] * self.centroid[0] + a[1] * self.centroid[1] + a[2] * self.centroid[2]);
                (au > 1e-12).then(|| slack / (k * au))
            })
            .fold(f64::INFINITY, f64::min);
        let exit = if exit.is_finite() { exit } else { 1.0 };
        let d = 0.5 * (exit + exit * ratio.max(1.0 + 1e-3));
        [0, 1, 2].map(|c| p[c] - d * u[c] - self.centroid[c] / k)
    }

    /// Fly one sample `Ts` under the voltages, measuring contacts at every RK4 sub-step and on
    /// the segments between.
    pub fn advance(&mut self, voltages: &[QuadInput]) {
        // a weakened motor flies on the same dynamics at the voltage of its reduced thrust
        let weakened: Option<Vec<QuadInput>> = self
            .motor_fraction
            .iter()
            .any(|f| f.iter().any(|x| *x != 1.0))
            .then(|| {
                voltages
                    .iter()
                    .zip(&self.motor_fraction)
                    .map(|(v, f)| {
                        QuadInput::from_fn(|m, _| self.params.weakened_voltage(v[m], f[m]))
                    })
                    .collect()
            });
        let voltages = weakened.as_deref().unwrap_or(voltages);
        let h = self.ts / self.substeps as f64;
        let (mut prev, mut now) = (
            std::mem::take(&mut self.prev),
            std::mem::take(&mut self.now),
        );
        prev.clear();
        prev.extend(self.states.iter().map(pos));
        let start = self.time;
        for s in 0..self.substeps {
            for (st, v) in self.states.iter_mut().zip(voltages) {
                *st = rk4(&self.params, st, v, h, 1);
            }
            self.time = start + (s + 1) as f64 * h;
            now.clear();
            now.extend(self.states.iter().map(pos));
            self.referee(&prev, &now);
            std::mem::swap(&mut prev, &mut now);
        }
        (self.prev, self.now) = (prev, now);
        // an obstacle moved by a fault stops at the mission area's edge
        let (lo, hi) = self.area;
        for i in 0..self.shapes.len() {
            let off = self.obstacle_offset(i, self.time);
            let q = [0, 1, 2].map(|c| self.obstacle_starts[i][c] + off[c]);
            if (0..3).any(|c| q[c] < lo[c] - 1e-9 || q[c] > hi[c] + 1e-9) {
                self.move_obstacle(i, &q);
                for c in 0..3 {
                    let v = self.obstacle_velocities[i][c];
                    if (q[c] < lo[c] && v < 0.0) || (q[c] > hi[c] && v > 0.0) {
                        self.obstacle_velocities[i][c] = 0.0;
                    }
                }
            }
        }
    }

    /// Contacts on the segment `from -> to` of every vehicle (obstacles at the current time;
    /// they move by at most |v| h over one sub-step).
    fn referee(&mut self, from: &[Vec3], to: &[Vec3]) {
        let t = self.time;
        for (v, (a, b)) in from.iter().zip(to).enumerate() {
            for (i, g) in self.shapes.iter().enumerate() {
                let off = self.obstacle_offset(i, t);
                let a0 = [0, 1, 2].map(|c| a[c] - off[c]);
                let b0 = [0, 1, 2].map(|c| b[c] - off[c]);
                let pen = g.segment_penetration(&a0, &b0);
                let c = &mut self.contacts;
                if pen > 0.0 {
                    c.max_penetration = c.max_penetration.max(pen);
                    c.min_obstacle_distance[i] = 0.0;
                    if !self.inside[v][i] {
                        c.collisions += 1;
                        c.events
                            .push((t, v, format!("entered obstacles[{i}] (depth {pen:.3} m)")));
                        c.participants.push((v, None));
                    }
                    self.inside[v][i] = true;
                } else {
                    self.inside[v][i] = false;
                    let d = g.distance(&b0);
                    if d < c.min_obstacle_distance[i] {
                        c.min_obstacle_distance[i] = d;
                    }
                }
            }
        }
        let nv = to.len();
        for v in 0..nv {
            for w in v + 1..nv {
                let d = dist(&to[v], &to[w]);
                let c = &mut self.contacts;
                c.min_vehicle_distance = c.min_vehicle_distance.min(d);
                let near = d < self.collision_distance;
                if near && !self.close[v][w] {
                    c.collisions += 1;
                    c.events
                        .push((t, v, format!("within {d:.3} m of vehicle {}", w + 1)));
                    c.participants.push((v, Some(w)));
                }
                self.close[v][w] = near;
            }
        }
    }
}

/// Build the planner of `kind` for the scenario.
pub fn build_planner(
    sc: &Scenario,
    kind: PlannerKind,
    base: Option<&std::path::Path>,
) -> Result<Box<dyn Planner>, MissionError> {
    Ok(match kind {
        PlannerKind::Decentralized => {
            Box::new(Decentralized::new(sc, &ModelSource::vehicle(sc, base)?)?)
        }
        PlannerKind::Centralized => {
            Box::new(Centralized::new(sc, &ModelSource::formation(sc, base)?)?)
        }
        PlannerKind::Potential => Box::new(PotentialFields::new(sc)),
    })
}

/// The scenario as flown by `opts` (duration and between-samples overrides, the altitude limit
/// of the potential-field scheme).
pub fn effective_scenario(sc: &Scenario, opts: &SimOptions) -> Result<Scenario, MissionError> {
    let mut sc = sc.clone();
    if let Some(d) = opts.duration_s {
        sc.mission.duration = d;
    }
    if let Some(b) = opts.between_samples {
        sc.hybrid.between_samples = b;
    }
    sc.validate()?;
    Ok(sc)
}

/// Fly the mission: `duration / Ts` samples of the nonlinear plants under their linear MPCs,
/// the planner every `Thyb`; the result holds the trajectories, every hybrid step and the
/// figures of merit. A failing hybrid step never stops the run (see [`crate::planner`]).
pub fn simulate(
    scenario: &Scenario,
    opts: &SimOptions,
    observer: &mut dyn Observer,
) -> Result<MissionResult, MissionError> {
    let wall = Instant::now();
    let sc = effective_scenario(scenario, opts)?;
    let mut planner = build_planner(&sc, opts.planner, opts.base_dir.as_deref())?;
    let mut formation = InProcess::new(&sc, planner.as_mut())?;
    run_mission(&sc, &mut formation, observer, wall)
}

/// Fly the mission `sc` (validated, the overrides of [`SimOptions`] applied: see
/// [`effective_scenario`]) with a planner built before, for this scenario or for one with the
/// same model ([`Planner::reset`] prepares it; an error when the model differs). Many
/// missions then share one compiled planner; the wall time excludes its compilation.
pub fn fly(
    sc: &Scenario,
    planner: &mut dyn Planner,
    observer: &mut dyn Observer,
) -> Result<MissionResult, MissionError> {
    let wall = Instant::now();
    planner.reset(sc)?;
    let mut formation = InProcess::new(sc, planner)?;
    run_mission(sc, &mut formation, observer, wall)
}

/// What the controllers get at one sample: every vehicle's estimated state (the estimator's
/// finite values, never the world's), whether it has taken off, and at a hybrid step the
/// obstacles, the vehicles' views of each other and the solve time limits.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    /// Sample index `k`.
    pub sample: usize,
    /// Time `k Ts` (s).
    pub time_s: f64,
    /// The hybrid step index when `k` is one (every `Thyb`).
    pub hybrid_step: Option<usize>,
    /// Every vehicle's estimated state (leader first).
    pub states: &'a [QuadState],
    /// Whether each vehicle has taken off.
    pub active: &'a [bool],
    /// Estimated reference point of every real obstacle (as of the last hybrid step).
    pub obstacles: &'a [Vec3],
    /// Per vehicle, every vehicle's position as that vehicle knows it (hybrid steps only).
    pub views: Option<&'a [Vec<Vec3>]>,
    /// Per vehicle, the hybrid solve's time limit (s) and whether a fault injected it (hybrid
    /// steps only; empty otherwise).
    pub time_limits: &'a [(f64, bool)],
}

/// The formation's answer to one sample, one entry per vehicle.
#[derive(Debug, Clone, Default)]
pub struct Commands {
    /// Voltages over the next sample.
    pub voltages: Vec<QuadInput>,
    /// The setpoints tracked.
    pub setpoints: Vec<Vec3>,
    /// Linear MPC solve times (s) and fallback flags of the vehicles in flight.
    pub lmpc: Vec<Option<(f64, bool)>>,
    /// The hybrid solves of a hybrid step, in vehicle order (empty between them).
    pub solves: Vec<SolveReport>,
}

/// Events of the links between the world and controllers in other processes (empty in one
/// process): deadline misses, late commands, restarts, silences.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinkLog {
    /// How often each kind of event happened (only the kinds that occurred).
    pub counts: std::collections::BTreeMap<String, usize>,
    /// The events, for the log: (time s, vehicle, what).
    pub events: Vec<(f64, Option<usize>, String)>,
    /// Transport figures for `summary.json` (latencies, clock mode), when a bus was used.
    pub stats: Option<serde_json::Value>,
}

/// The controllers of every vehicle, wherever they run: one process ([`InProcess`]) or one
/// process per vehicle over a bus (`hysc world`).
pub trait Formation {
    /// The scheme flown.
    fn kind(&self) -> PlannerKind;
    /// Answer one sample's measurement: `out` gets one entry per vehicle.
    fn command(
        &mut self,
        m: &Measurement,
        observer: &mut dyn Observer,
        out: &mut Commands,
    ) -> Result<(), MissionError>;
    /// The links' events at the end of the run.
    fn links(&mut self) -> LinkLog {
        LinkLog::default()
    }
}

/// Every controller in this process: the planner of any scheme and one linear MPC per vehicle.
pub struct InProcess<'p> {
    planner: &'p mut dyn Planner,
    lower: Vec<LowerLayer>,
    setpoints: Vec<Vec3>,
}

impl<'p> InProcess<'p> {
    /// The controllers of `sc` around `planner` (built for `sc`).
    pub fn new(sc: &Scenario, planner: &'p mut dyn Planner) -> Result<InProcess<'p>, MissionError> {
        let kind = planner.kind();
        let setpoints = sc.starts();
        let lower = (0..setpoints.len())
            .map(|_| LowerLayer::new(sc, kind))
            .collect::<Result<_, _>>()?;
        Ok(InProcess {
            planner,
            lower,
            setpoints,
        })
    }
}

impl Formation for InProcess<'_> {
    fn kind(&self) -> PlannerKind {
        self.planner.kind()
    }

    fn command(
        &mut self,
        m: &Measurement,
        observer: &mut dyn Observer,
        out: &mut Commands,
    ) -> Result<(), MissionError> {
        out.solves.clear();
        if let Some(step) = m.hybrid_step {
            for (v, (limit, _)) in m.time_limits.iter().enumerate() {
                self.planner.set_time_limit(v, *limit);
            }
            let positions: Vec<Vec3> = m.states.iter().map(pos).collect();
            let velocities: Vec<Vec3> = m.states.iter().map(vel).collect();
            let input = PlanInput {
                step,
                time_s: m.time_s,
                positions: &positions,
                velocities: &velocities,
                active: m.active,
                obstacles: m.obstacles,
                seen_by: m.views,
            };
            let plan = if observer.wants_miqp() {
                let mut sink = |name: &str, p: &Miqp| observer.miqp(name, p);
                self.planner.plan(&input, Some(&mut sink))
            } else {
                self.planner.plan(&input, None)
            };
            self.setpoints.clone_from(&plan.setpoints);
            out.solves = plan.solves;
        }
        out.voltages.clear();
        out.lmpc.clear();
        for (v, low) in self.lower.iter_mut().enumerate() {
            let s = low.step(m.active[v], &m.states[v], self.setpoints[v]);
            out.voltages.push(s.voltages);
            out.lmpc.push(s.solve);
        }
        out.setpoints.clone_from(&self.setpoints);
        Ok(())
    }
}

/// What a hybrid step's solves add to the counts: solves under an injected time limit, and
/// solves without a safe plan.
fn count_solves(faults: &mut FaultInjector, solves: &[SolveReport], limits: &[(f64, bool)]) {
    let injected = solves
        .iter()
        .filter(|s| match s.vehicle {
            Some(v) => limits.get(v).is_some_and(|l| l.1),
            None => limits.iter().any(|l| l.1),
        })
        .count();
    faults.count("time_limit_solves", injected);
    let none = solves.iter().filter(|s| s.no_safe_plan()).count();
    faults.count("no_safe_plan", none);
}

/// The world's side of a mission, its one loop (shared by [`simulate`], [`fly`] and `hysc
/// world`): every sample it measures (world -> faults -> estimator), asks the formation for
/// voltages, flies the plants one `Ts` and records. The controllers see only the estimator's
/// finite values, never the world's states. `sc` is the scenario as flown
/// ([`effective_scenario`]); the wall time counts from `wall`.
pub fn run_mission(
    sc: &Scenario,
    formation: &mut dyn Formation,
    observer: &mut dyn Observer,
    wall: Instant,
) -> Result<MissionResult, MissionError> {
    let kind = formation.kind();
    let mut world = World::new(sc)?;
    let nv = world.states.len();
    let takeoff = sc.takeoff_times();
    let n = sc.mission_samples();
    let spr = sc.samples_per_hybrid_step();
    let ts = sc.lower.ts;
    let mut states: Vec<Vec<QuadState>> = vec![Vec::with_capacity(n + 1); nv];
    let mut references: Vec<Vec<Vec3>> = vec![Vec::with_capacity(n); nv];
    let mut voltages: Vec<Vec<QuadInput>> = vec![Vec::with_capacity(n); nv];
    let mut hybrid = Vec::with_capacity(n / spr + 1);
    let mut lmpc_times = Vec::with_capacity(n * nv);
    let mut lmpc_fallbacks = 0;
    let mut active = vec![false; nv];
    let mut fallbacks = 0;
    let mut cmd = Commands::default();
    let mut faults = FaultInjector::new(sc);
    let mut estimator = Estimator::new(&world.states, &world.obstacle_positions(), ts);
    let mut measured = Measured::default();
    let mut obstacles = world.obstacle_positions();
    for (v, st) in world.states.iter().enumerate() {
        states[v].push(*st);
    }
    for k in 0..n {
        let t = k as f64 * ts;
        for v in 0..nv {
            // a vehicle takes off at the first sample at or after its delay
            active[v] = t + 1e-9 >= takeoff[v];
        }
        if !faults.is_empty() {
            let (p, v, c) = (
                world.positions(),
                world.velocities(),
                world.obstacle_centroids(),
            );
            let changes =
                faults.before_sample(t, &p, &v, &c, |i, p, v, c| world.jump_position(i, p, v, c));
            world.apply(&changes);
        }
        faults.corrupt(t, &world.states, &mut measured);
        estimator.update(&measured, t);
        let hybrid_step = (k % spr == 0).then_some(k / spr);
        let (views, limits) = if hybrid_step.is_some() {
            obstacles = estimator.obstacles(&world.obstacle_positions()).to_vec();
            (Some(estimator.views(t)), faults.time_limits(t))
        } else {
            (None, Vec::new())
        };
        let m = Measurement {
            sample: k,
            time_s: t,
            hybrid_step,
            states: estimator.states(),
            active: &active,
            obstacles: &obstacles,
            views: views.as_deref(),
            time_limits: &limits,
        };
        formation.command(&m, observer, &mut cmd)?;
        if hybrid_step.is_some() {
            fallbacks += cmd.solves.iter().filter(|s| s.fallback).count();
            count_solves(&mut faults, &cmd.solves, &limits);
            hybrid.push(HybridStepLog {
                sample: k,
                solves: std::mem::take(&mut cmd.solves),
            });
            observer.progress(&Progress {
                sample: k,
                samples: n,
                fallbacks,
            });
        }
        for (dt, fb) in cmd.lmpc.iter().flatten() {
            lmpc_times.push(*dt);
            lmpc_fallbacks += usize::from(*fb);
        }
        for v in 0..nv {
            references[v].push(cmd.setpoints[v]);
            voltages[v].push(cmd.voltages[v]);
        }
        world.advance(&cmd.voltages);
        for (v, st) in world.states.iter().enumerate() {
            states[v].push(*st);
        }
    }
    observer.progress(&Progress {
        sample: n,
        samples: n,
        fallbacks,
    });
    let final_obstacles = world
        .obstacle_positions()
        .iter()
        .enumerate()
        .filter_map(|(i, q)| sc.obstacle_polytope(i, q))
        .collect();
    let mut events = faults.counts().clone();
    for (kind, c) in estimator.counts() {
        super::faults::count(&mut events, kind, *c);
    }
    let mut res = MissionResult {
        planner: kind,
        between_samples: sc.hybrid.between_samples,
        ts,
        duration_s: n as f64 * ts,
        states,
        references,
        voltages,
        hybrid,
        lmpc_times_s: lmpc_times,
        lmpc_fallbacks,
        obstacles: final_obstacles,
        contacts: world.contacts.clone(),
        faults: events,
        links: formation.links(),
        metrics: Metrics::default(),
        wall_time_s: 0.0,
    };
    let solves: Vec<_> = res.hybrid.iter().flat_map(|h| h.solves.iter()).collect();
    let run = metrics::Run {
        ts: res.ts,
        states: &res.states,
        voltages: &res.voltages,
        solves: &solves,
        lmpc_times_s: &res.lmpc_times_s,
    };
    res.metrics = metrics::compute(sc, &run);
    res.wall_time_s = wall.elapsed().as_secs_f64();
    Ok(res)
}
