//! The closed-loop mission: the nonlinear plants, the linear MPCs at `Ts` and a planner every
//! `Thyb`, with delayed take-offs and leader-follower targets.
//!
//! The loop is split so that it can also run across processes: a [`World`] owns the plants and
//! obstacles and measures every contact along the continuous path (each RK4 sub-step, and the
//! segments between them); the controllers only see measurements ([`PlanInput`], the plant
//! state) and return voltages. [`simulate`] wires them together in one process.

use super::geometry::PolytopeGeometry;
use super::metrics::{self, Metrics};
use super::onboard::LowerLayer;
use super::scenario::{Polytope, Scenario, Vec3};
use crate::miqp::Miqp;
use crate::mpc::linear::LmpcSettings;
use crate::planner::model::{ModelSource, BUILTIN_FORMATION_MODEL, BUILTIN_VEHICLE_MODEL};
use crate::planner::{
    Centralized, Decentralized, PlanInput, Planner, PlannerError, PlannerKind, PotentialFields,
    SolveReport,
};
use crate::plant::quadcopter::{idx, rk4, QuadInput, QuadState};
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
    /// Figures of merit.
    pub metrics: Metrics,
    /// Events of the links to controllers in other processes (empty in one process).
    pub links: LinkLog,
    /// Wall time of the run (s), compilation included.
    pub wall_time_s: f64,
}

/// Why a mission could not run (a bad scenario or model; never a solver outcome).
#[derive(Debug, Clone)]
pub enum MissionError {
    /// The scenario is inconsistent.
    Scenario(String),
    /// A planner could not be built.
    Planner(PlannerError),
    /// The link to a controller in another process failed (a bus error, a lockstep time-out).
    Link(String),
}

impl std::fmt::Display for MissionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MissionError::Scenario(s) | MissionError::Link(s) => f.write_str(s),
            MissionError::Planner(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for MissionError {}

impl From<PlannerError> for MissionError {
    fn from(e: PlannerError) -> Self {
        MissionError::Planner(e)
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
    /// Velocity of every obstacle.
    obstacle_velocities: Vec<Vec3>,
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
                .ok_or_else(|| MissionError::Scenario(format!("obstacles[{i}]: no shape")))?;
            shapes.push(PolytopeGeometry::new(&poly).ok_or_else(|| {
                MissionError::Scenario(format!("obstacles[{i}]: the shape is empty or unbounded"))
            })?);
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
            obstacle_velocities: sc.obstacles.iter().map(|o| o.velocity).collect(),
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

    /// Fly one sample `Ts` under the voltages, measuring contacts at every RK4 sub-step and on
    /// the segments between.
    pub fn advance(&mut self, voltages: &[QuadInput]) {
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
    }

    /// Contacts on the segment `from -> to` of every vehicle (obstacles at the current time;
    /// they move by at most |v| h over one sub-step).
    fn referee(&mut self, from: &[Vec3], to: &[Vec3]) {
        let t = self.time;
        for (v, (a, b)) in from.iter().zip(to).enumerate() {
            for (i, g) in self.shapes.iter().enumerate() {
                let off = [0, 1, 2].map(|c| self.obstacle_velocities[i][c] * t);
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
            let src = ModelSource::resolve(
                sc.hybrid.vehicle_model.as_deref(),
                base,
                "uav_vehicle.hys",
                BUILTIN_VEHICLE_MODEL,
            )?;
            Box::new(Decentralized::new(sc, &src)?)
        }
        PlannerKind::Centralized => {
            let src = ModelSource::resolve(
                sc.hybrid.formation_model.as_deref(),
                base,
                "uav_formation.hys",
                BUILTIN_FORMATION_MODEL,
            )?;
            Box::new(Centralized::new(sc, &src)?)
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
    sc.validate()
        .map_err(|e| MissionError::Scenario(e.to_string()))?;
    Ok(sc)
}

pub(crate) fn lower_settings(sc: &Scenario, kind: PlannerKind) -> LmpcSettings {
    let mut l = sc.lower.clone();
    if kind == PlannerKind::Potential {
        l.z_max = Some(sc.potential.z_max);
    }
    l
}

/// What the world publishes at one sample: every vehicle's measured state, whether it has
/// taken off, and the obstacles' measured reference points.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    /// Sample index `k`.
    pub sample: usize,
    /// Time `k Ts` (s).
    pub time_s: f64,
    /// The hybrid step index when `k` is one (every `Thyb`).
    pub hybrid_step: Option<usize>,
    /// Every vehicle's measured state (leader first).
    pub states: &'a [QuadState],
    /// Whether each vehicle has taken off.
    pub active: &'a [bool],
    /// Measured reference point of every real obstacle.
    pub obstacles: &'a [Vec3],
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
/// process): deadline misses, dropped or late messages, restarts, silences.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinkLog {
    /// How often each kind of event happened (only the kinds that occurred).
    pub counts: std::collections::BTreeMap<String, usize>,
    /// The events, for the log: (time s, vehicle, what).
    pub events: Vec<(f64, Option<usize>, String)>,
    /// Transport figures for `summary.json` (latencies, clock mode), when a bus was used.
    pub stats: Option<serde_json::Value>,
}

/// The controllers of every vehicle, wherever they run: one process ([`simulate`]) or one
/// process per vehicle over a bus (`hysc world`).
pub trait Formation {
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
pub struct InProcess {
    planner: Box<dyn Planner>,
    lower: Vec<LowerLayer>,
    setpoints: Vec<Vec3>,
}

impl InProcess {
    /// The controllers of `sc` under the scheme `kind` (models relative to `base`).
    pub fn new(
        sc: &Scenario,
        kind: PlannerKind,
        base: Option<&std::path::Path>,
    ) -> Result<InProcess, MissionError> {
        let planner = build_planner(sc, kind, base)?;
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

impl Formation for InProcess {
    fn command(
        &mut self,
        m: &Measurement,
        observer: &mut dyn Observer,
        out: &mut Commands,
    ) -> Result<(), MissionError> {
        out.solves.clear();
        if let Some(step) = m.hybrid_step {
            let positions: Vec<Vec3> = m.states.iter().map(pos).collect();
            let velocities: Vec<Vec3> = m.states.iter().map(vel).collect();
            let input = PlanInput {
                step,
                time_s: m.time_s,
                positions: &positions,
                velocities: &velocities,
                active: m.active,
                obstacles: m.obstacles,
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
    let mut formation = InProcess::new(&sc, opts.planner, opts.base_dir.as_deref())?;
    let mut res = run_mission(&sc, opts.planner, &mut formation, observer)?;
    res.wall_time_s = wall.elapsed().as_secs_f64();
    Ok(res)
}

/// The world's side of a mission (its loop, shared by [`simulate`] and `hysc world`): every
/// sample it measures, asks the formation for voltages, flies the plants one `Ts` and records.
/// `sc` is the scenario as flown ([`effective_scenario`]); `kind` names the scheme.
pub fn run_mission(
    sc: &Scenario,
    kind: PlannerKind,
    formation: &mut dyn Formation,
    observer: &mut dyn Observer,
) -> Result<MissionResult, MissionError> {
    let wall = Instant::now();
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
    let mut obstacles: Vec<Vec3> = (0..sc.obstacles.len())
        .map(|i| sc.obstacle_position(i, 0.0))
        .collect();
    for (v, st) in world.states.iter().enumerate() {
        states[v].push(*st);
    }
    for k in 0..n {
        let t = k as f64 * ts;
        for v in 0..nv {
            // a vehicle takes off at the first sample at or after its delay
            active[v] = t + 1e-9 >= takeoff[v];
        }
        let hybrid_step = (k % spr == 0).then_some(k / spr);
        if hybrid_step.is_some() {
            for (i, o) in obstacles.iter_mut().enumerate() {
                *o = sc.obstacle_position(i, t);
            }
        }
        let m = Measurement {
            sample: k,
            time_s: t,
            hybrid_step,
            states: &world.states,
            active: &active,
            obstacles: &obstacles,
        };
        formation.command(&m, observer, &mut cmd)?;
        if hybrid_step.is_some() {
            fallbacks += cmd.solves.iter().filter(|s| s.fallback).count();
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
    let final_obstacles = (0..sc.obstacles.len())
        .filter_map(|i| sc.obstacle_polytope(i, &sc.obstacle_position(i, n as f64 * ts)))
        .collect();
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
        metrics: Metrics::default(),
        links: formation.links(),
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
