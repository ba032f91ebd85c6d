//! The decentralized scheme: one hybrid MPC per vehicle, compiled from the per-vehicle model,
//! each vehicle planning alone from its own measured position, the real obstacles and its
//! neighbours' measured positions (as obstacles, `T0 / k_v` around each).
#![allow(clippy::needless_range_loop)] // per-axis and per-vehicle index loops read as the maths

use super::model::{self, compile_model, ModelSource};
use super::{outcome, MiqpSink, Plan, PlanInput, Planner, PlannerError, PlannerKind, SolveReport};
use crate::mpc::hybrid::{HybridConfig, HybridMpc, Reference, References, Weight, Weights};
use crate::scenario::{Scenario, Vec3};
use compiler::mld::Mld;

/// Where the planner's quantities sit in the per-vehicle MLD (found by name).
#[derive(Debug, Clone)]
struct Layout {
    p: [usize; 3],
    pd: [usize; 3],
    /// `C(i, j)` per body `i` (real obstacles, then neighbours) and face `j`.
    c: Vec<Vec<usize>>,
    /// `dprev(i, j)`, when the model keeps the previous binaries.
    dprev: Option<Vec<Vec<usize>>>,
    dp: [usize; 3],
    y: [usize; 3],
}

impl Layout {
    fn of(m: &Mld, bodies: usize, faces: usize) -> Result<Layout, PlannerError> {
        let x = |n: String| model::find(&m.names.x, &n, "state");
        let ax = |base: &str| -> Result<[usize; 3], PlannerError> {
            Ok([
                x(format!("{base}(1)"))?,
                x(format!("{base}(2)"))?,
                x(format!("{base}(3)"))?,
            ])
        };
        let grid = |base: &str| -> Result<Vec<Vec<usize>>, PlannerError> {
            (1..=bodies)
                .map(|i| (1..=faces).map(|j| x(format!("{base}({i},{j})"))).collect())
                .collect()
        };
        let dprev = if m.names.x.iter().any(|n| n.starts_with("dprev(")) {
            Some(grid("dprev")?)
        } else {
            None
        };
        let u = |n: &str| model::find(&m.names.u, n, "input");
        let y = |n: &str| model::find(&m.names.y, n, "output");
        Ok(Layout {
            p: ax("p")?,
            pd: ax("pd")?,
            c: grid("C")?,
            dprev,
            dp: [u("dp(1)")?, u("dp(2)")?, u("dp(3)")?],
            y: [y("y(1)")?, y("y(2)")?, y("y(3)")?],
        })
    }
}

/// The hybrid MPC settings of the scenario for a model whose real auxiliaries are the safety
/// indicators and whose outputs and inputs are the positions and increments (the planners'
/// own, public so that benchmarks can pose the same problems).
pub fn hybrid_config(sc: &Scenario, m: &Mld) -> HybridConfig {
    let h = &sc.hybrid;
    let mut cfg = HybridConfig {
        horizon: h.horizon,
        weights: Weights {
            qy: Some(Weight::Diag(vec![h.q_y; m.ny])),
            qu: Some(Weight::Diag(vec![h.r; m.nu])),
            qz: (m.nz > 0).then(|| Weight::Diag(vec![h.q_gamma; m.nz])),
            ..Default::default()
        },
        ..Default::default()
    };
    cfg.solver.time_limit_s = h.time_limit.unwrap_or(h.thyb);
    cfg.formulation = h.formulation;
    cfg
}

/// What a vehicle's hybrid solve is posed from ([`VehiclePlanner::solve_inputs`]).
#[derive(Debug, Clone)]
pub struct SolveInputs {
    /// The measured state `x(0)`.
    pub x0: Vec<f64>,
    /// The previous increments `u(-1)`.
    pub u_prev: Vec<f64>,
    /// The references (the vehicle's target as the output reference).
    pub refs: References,
}

/// One vehicle's upper layer: its hybrid MPC and the plan it is following.
#[derive(Debug, Clone)]
pub struct VehiclePlanner {
    me: usize,
    sc: Scenario,
    mpc: HybridMpc,
    lay: Layout,
    x0: Vec<f64>,
    u_prev: Vec<f64>,
    refs: References,
    setpoint: Vec3,
    /// Setpoints of the last usable plan for the following hybrid steps.
    plan: Vec<Vec3>,
    next: usize,
}

impl VehiclePlanner {
    /// The planner of vehicle `me` (0 = leader) among `vehicles`, starting at rest at `start`
    /// (its first setpoint), compiled from `src` with the scenario's values.
    pub fn new(
        sc: &Scenario,
        src: &ModelSource,
        me: usize,
        vehicles: usize,
        start: Vec3,
    ) -> Result<VehiclePlanner, PlannerError> {
        let neighbours = vehicles.saturating_sub(1);
        let mld = compile_model(src, model::vehicle_params(sc, neighbours)?)?;
        let bodies = sc.obstacles.len() + neighbours;
        let lay = Layout::of(&mld, bodies, sc.tetrahedron.a.len())?;
        let cfg = hybrid_config(sc, &mld);
        let mpc = HybridMpc::new(&mld, cfg)?;
        Ok(VehiclePlanner {
            me,
            sc: sc.clone(),
            x0: vec![0.0; mld.nx],
            u_prev: vec![0.0; mld.nu],
            refs: References {
                y: Some(Reference::Constant(vec![0.0; mld.ny])),
                ..Default::default()
            },
            mpc,
            lay,
            setpoint: start,
            plan: Vec::new(),
            next: 0,
        })
    }

    /// The hybrid MPC (its MLD and last posed MIQP).
    pub fn mpc(&self) -> &HybridMpc {
        &self.mpc
    }

    /// The setpoint being tracked now.
    pub fn setpoint(&self) -> Vec3 {
        self.setpoint
    }

    /// Hold `p` as the setpoint without planning (a vehicle on the ground); forgets the plan.
    pub fn hold(&mut self, p: Vec3) {
        self.setpoint = p;
        self.plan.clear();
        self.next = 0;
        self.u_prev.iter_mut().for_each(|v| *v = 0.0);
        self.mpc.reset_hint();
    }

    /// The inputs of this vehicle's next hybrid solve toward `target`, as [`VehiclePlanner::step`]
    /// passes them to its hybrid MPC: the measured state `x0`, the previous increments
    /// `u_prev` and the references (for benchmarks that pose the same step otherwise).
    pub fn solve_inputs(&self, input: &PlanInput, target: Vec3) -> SolveInputs {
        let mut x0 = self.x0.clone();
        self.write_state(input, &mut x0);
        let mut refs = self.refs.clone();
        self.write_target(&mut refs, target);
        SolveInputs {
            x0,
            u_prev: self.u_prev.clone(),
            refs,
        }
    }

    fn write_target(&self, refs: &mut References, target: Vec3) {
        if let Some(Reference::Constant(r)) = &mut refs.y {
            for a in 0..3 {
                r[self.lay.y[a]] = target[a];
            }
        }
    }

    /// Write the measured state into `x0`: position, setpoint, obstacle and neighbour
    /// right-hand sides, previous face binaries from the measured position.
    fn write_state(&self, input: &PlanInput, x0: &mut [f64]) {
        let sc = &self.sc;
        let p = input.positions[self.me];
        for a in 0..3 {
            x0[self.lay.p[a]] = p[a];
            x0[self.lay.pd[a]] = self.setpoint[a];
        }
        let g0 = sc.reference_centroid();
        let kv = sc.hybrid.vehicle_scale;
        let mut bodies: Vec<(f64, Vec3)> = sc
            .obstacles
            .iter()
            .zip(input.obstacles)
            .map(|(o, q)| (o.scale, *q))
            .collect();
        let seen = input.seen_by.map_or(input.positions, |s| &s[self.me][..]);
        for (v, pos) in seen.iter().enumerate() {
            if v != self.me {
                bodies.push((kv, [0, 1, 2].map(|a| pos[a] - g0[a] / kv)));
            }
        }
        let real = sc.obstacles.len();
        for (i, (k, q)) in bodies.iter().enumerate() {
            // a neighbour's path deviates from its own predicted segment too: twice the margin
            let margin = if i < real { 1.0 } else { 2.0 } * sc.hybrid.margin;
            let c = model::rhs_with_margin(sc, *k, q, margin);
            for (j, cj) in c.iter().enumerate() {
                x0[self.lay.c[i][j]] = *cj;
            }
            if let Some(dp) = &self.lay.dprev {
                for (j, f) in model::faces_of(sc, *k, &c, &p).into_iter().enumerate() {
                    x0[dp[i][j]] = f;
                }
            }
        }
    }

    /// Plan one hybrid step toward `target`: the new setpoint and the solve's report.
    pub fn step(
        &mut self,
        input: &PlanInput,
        target: Vec3,
        sink: Option<MiqpSink>,
    ) -> (Vec3, SolveReport) {
        let mut x0 = std::mem::take(&mut self.x0);
        self.write_state(input, &mut x0);
        self.x0 = x0;
        let mut refs = std::mem::take(&mut self.refs);
        self.write_target(&mut refs, target);
        self.refs = refs;
        let res = self.mpc.solve(&self.x0, &self.u_prev, &self.refs);
        if let Some(sink) = sink {
            sink(
                &format!("step{:04}_vehicle{}", input.step, self.me + 1),
                self.mpc.miqp(),
            );
        }
        let (rep, sol) = outcome(res, Some(self.me));
        match sol {
            Some(sol) => {
                let mut s = self.setpoint;
                self.plan.clear();
                for u in &sol.u {
                    for a in 0..3 {
                        s[a] += u[self.lay.dp[a]];
                    }
                    self.plan.push(s);
                }
                self.u_prev.copy_from_slice(&sol.u[0]);
                self.next = 1;
                self.setpoint = self.plan[0];
            }
            None => self.fall_back(),
        }
        (self.setpoint, rep)
    }

    /// One hybrid step of this vehicle: on the ground it holds `start` (no solve); in flight
    /// it plans toward `target`. The setpoint, and the solve's report when there was one.
    pub fn hybrid_step(
        &mut self,
        input: &PlanInput,
        start: Vec3,
        target: Vec3,
        sink: Option<MiqpSink>,
    ) -> (Vec3, Option<SolveReport>) {
        if !input.active[self.me] {
            self.hold(start);
            return (start, None);
        }
        let (s, rep) = self.step(input, target, sink);
        (s, Some(rep))
    }

    /// The setpoints of the plan being followed (empty without one).
    pub fn plan_ahead(&self) -> &[Vec3] {
        &self.plan
    }

    /// Forget everything of the last mission: hold `start`, no plan, no hint, the scenario's
    /// time limit (the planner of a new mission of `sc`, which flies with this model).
    fn restart(&mut self, sc: &Scenario, start: Vec3) {
        self.sc = sc.clone();
        self.x0.iter_mut().for_each(|v| *v = 0.0);
        if let Some(Reference::Constant(r)) = &mut self.refs.y {
            r.iter_mut().for_each(|v| *v = 0.0);
        }
        self.mpc
            .set_time_limit(sc.hybrid.time_limit.unwrap_or(sc.hybrid.thyb));
        self.hold(start);
    }

    /// Follow the previous plan one more step; hold the setpoint when it is used up.
    fn fall_back(&mut self) {
        let old = self.setpoint;
        if self.next < self.plan.len() {
            self.setpoint = self.plan[self.next];
            self.next += 1;
        }
        for a in 0..3 {
            self.u_prev[self.lay.dp[a]] = self.setpoint[a] - old[a];
        }
    }
}

/// The decentralized scheme: one [`VehiclePlanner`] per vehicle.
#[derive(Debug, Clone)]
pub struct Decentralized {
    /// What the compiled model depends on ([`model::model_key`]).
    key: Scenario,
    vehicles: Vec<VehiclePlanner>,
    starts: Vec<Vec3>,
    target: Vec3,
    offsets: Vec<Vec3>,
}

impl Decentralized {
    /// Compile the per-vehicle model once per vehicle (each has the same number of
    /// neighbours, so the MLDs are equal; each vehicle owns its controller).
    pub fn new(sc: &Scenario, src: &ModelSource) -> Result<Decentralized, PlannerError> {
        let starts = sc.starts();
        let first = VehiclePlanner::new(sc, src, 0, starts.len(), starts[0])?;
        let mut vehicles = vec![first.clone()];
        for (i, s) in starts.iter().enumerate().skip(1) {
            let mut v = first.clone();
            v.me = i;
            v.hold(*s);
            vehicles.push(v);
        }
        Ok(Decentralized {
            key: model::model_key(sc),
            vehicles,
            starts,
            target: sc.mission.target,
            offsets: sc.mission.follower_offsets.clone(),
        })
    }

    /// The per-vehicle planners.
    pub fn vehicles(&self) -> &[VehiclePlanner] {
        &self.vehicles
    }
}

/// The target of vehicle `i`: the mission target for the leader, the leader's measured
/// position minus the formation offset for a follower (held over the horizon).
pub fn vehicle_target(i: usize, target: Vec3, offsets: &[Vec3], leader: Vec3) -> Vec3 {
    if i == 0 {
        target
    } else {
        let o = offsets[i - 1];
        [leader[0] - o[0], leader[1] - o[1], leader[2] - o[2]]
    }
}

impl Planner for Decentralized {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Decentralized
    }

    /// The vehicles plan in parallel, on as many threads as the machine runs at once (each
    /// thread plans its vehicles one after the other, so no solve waits for a core in the
    /// middle: its measured time stays its own); in vehicle order on this thread when every
    /// posed MIQP goes to a sink.
    fn plan(&mut self, input: &PlanInput, mut sink: Option<MiqpSink>) -> Plan {
        let leader = input.positions[0];
        let (target, offsets, starts) = (self.target, &self.offsets, &self.starts);
        let step = |i: usize, v: &mut VehiclePlanner, sink: Option<MiqpSink>| {
            let t = vehicle_target(i, target, offsets, leader);
            v.hybrid_step(input, starts[i], t, sink)
        };
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(self.vehicles.len());
        let steps: Vec<(Vec3, Option<SolveReport>)> = match sink.as_mut() {
            Some(f) => self
                .vehicles
                .iter_mut()
                .enumerate()
                .map(|(i, v)| step(i, v, Some(&mut **f as MiqpSink)))
                .collect(),
            None if threads <= 1 => self
                .vehicles
                .iter_mut()
                .enumerate()
                .map(|(i, v)| step(i, v, None))
                .collect(),
            None => {
                let mut groups: Vec<Vec<(usize, &mut VehiclePlanner)>> =
                    (0..threads).map(|_| Vec::new()).collect();
                for (i, v) in self.vehicles.iter_mut().enumerate() {
                    groups[i % threads].push((i, v));
                }
                let run = |g: Vec<(usize, &mut VehiclePlanner)>| {
                    g.into_iter()
                        .map(|(i, v)| (i, step(i, v, None)))
                        .collect::<Vec<_>>()
                };
                let mut done: Vec<(usize, (Vec3, Option<SolveReport>))> = std::thread::scope(|s| {
                    let mut rest = groups.into_iter();
                    let first = rest.next().unwrap_or_default();
                    let handles: Vec<_> = rest.map(|g| s.spawn(move || run(g))).collect();
                    let mut all = run(first);
                    for h in handles {
                        all.extend(h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)));
                    }
                    all
                });
                done.sort_by_key(|(i, _)| *i);
                done.into_iter().map(|(_, r)| r).collect()
            }
        };
        let mut out = Plan::default();
        for (s, rep) in steps {
            out.setpoints.push(s);
            out.solves.extend(rep);
        }
        out
    }

    fn set_time_limit(&mut self, vehicle: usize, seconds: f64) {
        if let Some(v) = self.vehicles.get_mut(vehicle) {
            v.mpc.set_time_limit(seconds);
        }
    }

    fn reset(&mut self, sc: &Scenario) -> Result<(), PlannerError> {
        model::check_key(&self.key, sc)?;
        self.starts = sc.starts();
        self.target = sc.mission.target;
        self.offsets = sc.mission.follower_offsets.clone();
        for (v, s) in self.vehicles.iter_mut().zip(&self.starts) {
            v.restart(sc, *s);
        }
        Ok(())
    }
}
