//! The centralized scheme: one hybrid MPC for the whole formation, compiled from the formation
//! model (models/uav_formation.hys: the number of vehicles a parameter, FOR loops over them),
//! with vehicle-vehicle avoidance and the formation offsets inside the one MIQP.
#![allow(clippy::needless_range_loop)] // per-axis and per-vehicle index loops read as the maths

use super::decentralized::{hybrid_config, vehicle_target};
use super::model::{self, compile_model, ModelSource};
use super::{outcome, MiqpSink, Plan, PlanInput, Planner, PlannerError, PlannerKind};
use crate::mpc::hybrid::{HybridMpc, Reference, References};
use crate::scenario::{Scenario, Vec3};
use compiler::mld::Mld;

/// Where the planner's quantities sit in the formation MLD (found by name).
#[derive(Debug, Clone)]
struct Layout {
    /// Per vehicle, per axis.
    p: Vec<[usize; 3]>,
    pd: Vec<[usize; 3]>,
    du: Vec<[usize; 3]>,
    y: Vec<[usize; 3]>,
    /// `C(i, j)` per real obstacle.
    c: Vec<Vec<usize>>,
    /// `dprev((v-1) M + i, j)` and `eprev(pair, j)`, when the model keeps them.
    dprev: Option<Vec<Vec<usize>>>,
    eprev: Option<Vec<Vec<usize>>>,
}

const AX: [&str; 3] = ["x", "y", "z"];

impl Layout {
    fn of(m: &Mld, nv: usize, nobs: usize, faces: usize) -> Result<Layout, PlannerError> {
        let x = |n: String| model::find(&m.names.x, &n, "state");
        let per = |names: &[String],
                   base: &str,
                   what: &'static str|
         -> Result<Vec<[usize; 3]>, PlannerError> {
            (1..=nv)
                .map(|v| {
                    let f = |a: usize| model::find(names, &format!("{base}{}({v})", AX[a]), what);
                    Ok([f(0)?, f(1)?, f(2)?])
                })
                .collect()
        };
        let grid = |base: &str, rows: usize| -> Result<Vec<Vec<usize>>, PlannerError> {
            (1..=rows)
                .map(|i| (1..=faces).map(|j| x(format!("{base}({i},{j})"))).collect())
                .collect()
        };
        let has = |base: &str| m.names.x.iter().any(|n| n.starts_with(base));
        Ok(Layout {
            p: per(&m.names.x, "p", "state")?,
            pd: per(&m.names.x, "pd", "state")?,
            du: per(&m.names.u, "d", "input")?,
            y: per(&m.names.y, "y", "output")?,
            c: grid("C", nobs)?,
            dprev: if has("dprev(") {
                Some(grid("dprev", nv * nobs)?)
            } else {
                None
            },
            eprev: if has("eprev(") {
                Some(grid("eprev", nv * (nv - 1))?)
            } else {
                None
            },
        })
    }
}

/// The centralized planner.
#[derive(Debug, Clone)]
pub struct Centralized {
    sc: Scenario,
    mpc: HybridMpc,
    lay: Layout,
    x0: Vec<f64>,
    u_prev: Vec<f64>,
    refs: References,
    starts: Vec<Vec3>,
    setpoints: Vec<Vec3>,
    plan: Vec<Vec<Vec3>>,
    next: usize,
    /// What the compiled model depends on ([`model::model_key`]).
    key: Scenario,
    /// The time limit asked for each vehicle (s); the one solve takes the smallest.
    limits: Vec<f64>,
}

impl Centralized {
    /// Compile the formation model for the scenario's vehicles and obstacles.
    pub fn new(sc: &Scenario, src: &ModelSource) -> Result<Centralized, PlannerError> {
        let starts = sc.starts();
        let nv = starts.len();
        let mld = compile_model(src, model::formation_params(sc, nv)?)?;
        let lay = Layout::of(&mld, nv, sc.obstacles.len(), sc.tetrahedron.a.len())?;
        let cfg = hybrid_config(sc, &mld);
        let mpc = HybridMpc::new(&mld, cfg)?;
        let r = vec![0.0; mld.ny];
        Ok(Centralized {
            key: model::model_key(sc),
            limits: vec![mpc.time_limit(); nv],
            sc: sc.clone(),
            x0: vec![0.0; mld.nx],
            u_prev: vec![0.0; mld.nu],
            refs: References {
                y: Some(Reference::Constant(r)),
                ..Default::default()
            },
            mpc,
            lay,
            setpoints: starts.clone(),
            starts,
            plan: Vec::new(),
            next: 0,
        })
    }

    /// The hybrid MPC (its MLD and last posed MIQP).
    pub fn mpc(&self) -> &HybridMpc {
        &self.mpc
    }

    fn measure(&mut self, input: &PlanInput) {
        let sc = &self.sc;
        let nv = self.starts.len();
        for v in 0..nv {
            if !input.active[v] {
                self.setpoints[v] = self.starts[v];
            }
            for a in 0..3 {
                self.x0[self.lay.p[v][a]] = input.positions[v][a];
                self.x0[self.lay.pd[v][a]] = self.setpoints[v][a];
            }
        }
        let m = sc.obstacles.len();
        for (i, (o, q)) in sc.obstacles.iter().zip(input.obstacles).enumerate() {
            let c = model::rhs(sc, o.scale, q);
            for (j, cj) in c.iter().enumerate() {
                self.x0[self.lay.c[i][j]] = *cj;
            }
            if let Some(dp) = &self.lay.dprev {
                for v in 0..nv {
                    let f = model::faces_of(sc, o.scale, &c, &input.positions[v]);
                    for (j, fj) in f.into_iter().enumerate() {
                        self.x0[dp[v * m + i][j]] = fj;
                    }
                }
            }
        }
        if let Some(ep) = &self.lay.eprev {
            // pair (v, w = v + o wrapped): v against w's shape, as the model numbers them
            let kv = sc.hybrid.vehicle_scale;
            let g0 = sc.reference_centroid();
            for v in 0..nv {
                for o in 1..nv {
                    let w = (v + o) % nv;
                    let q = [0, 1, 2].map(|a| input.positions[w][a] - g0[a] / kv);
                    // the model's pair rows have no margin (B_obs - A_obs g0 on their right)
                    let c = model::rhs_with_margin(sc, kv, &q, 0.0);
                    let f = model::faces_of(sc, kv, &c, &input.positions[v]);
                    for (j, fj) in f.into_iter().enumerate() {
                        self.x0[ep[v * (nv - 1) + o - 1][j]] = fj;
                    }
                }
            }
        }
    }

    fn fall_back(&mut self) {
        let old = self.setpoints.clone();
        if self.next < self.plan.len() {
            self.setpoints = self.plan[self.next].clone();
            self.next += 1;
        }
        for v in 0..self.starts.len() {
            for a in 0..3 {
                self.u_prev[self.lay.du[v][a]] = self.setpoints[v][a] - old[v][a];
            }
        }
    }
}

impl Planner for Centralized {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Centralized
    }

    fn plan(&mut self, input: &PlanInput, sink: Option<MiqpSink>) -> Plan {
        self.measure(input);
        // references as in the decentralized scheme: the target for the leader, the leader's
        // measured position minus the offset for a follower
        let nv = self.starts.len();
        if let Some(Reference::Constant(r)) = &mut self.refs.y {
            for v in 0..nv {
                let t = vehicle_target(
                    v,
                    self.sc.mission.target,
                    &self.sc.mission.follower_offsets,
                    input.positions[0],
                );
                for a in 0..3 {
                    r[self.lay.y[v][a]] = t[a];
                }
            }
        }
        let res = self.mpc.solve(&self.x0, &self.u_prev, &self.refs);
        if let Some(sink) = sink {
            sink(&format!("step{:04}_formation", input.step), self.mpc.miqp());
        }
        let (rep, sol) = outcome(res, None);
        match sol {
            Some(sol) => {
                let mut s = self.setpoints.clone();
                self.plan.clear();
                // a vehicle on the ground keeps its start and no input, as the decentralized
                // scheme holds it: what the solve planned for it is not carried into the next step
                for u in &sol.u {
                    for v in (0..nv).filter(|&v| input.active[v]) {
                        for a in 0..3 {
                            s[v][a] += u[self.lay.du[v][a]];
                        }
                    }
                    self.plan.push(s.clone());
                }
                self.u_prev.copy_from_slice(&sol.u[0]);
                for v in (0..nv).filter(|&v| !input.active[v]) {
                    for a in 0..3 {
                        self.u_prev[self.lay.du[v][a]] = 0.0;
                    }
                }
                self.next = 1;
                self.setpoints = self.plan[0].clone();
            }
            None => self.fall_back(),
        }
        Plan {
            setpoints: self.setpoints.clone(),
            solves: vec![rep],
        }
    }

    fn set_time_limit(&mut self, vehicle: usize, seconds: f64) {
        if let Some(l) = self.limits.get_mut(vehicle) {
            *l = seconds;
            let min = self.limits.iter().copied().fold(f64::INFINITY, f64::min);
            self.mpc.set_time_limit(min);
        }
    }

    fn reset(&mut self, sc: &Scenario) -> Result<(), PlannerError> {
        model::check_key(&self.key, sc)?;
        self.sc = sc.clone();
        self.starts = sc.starts();
        self.setpoints.clone_from(&self.starts);
        self.plan.clear();
        self.next = 0;
        self.x0.iter_mut().for_each(|v| *v = 0.0);
        self.u_prev.iter_mut().for_each(|v| *v = 0.0);
        if let Some(Reference::Constant(r)) = &mut self.refs.y {
            r.iter_mut().for_each(|v| *v = 0.0);
        }
        let base = sc.hybrid.time_limit.unwrap_or(sc.hybrid.thyb);
        self.limits.iter_mut().for_each(|l| *l = base);
        self.mpc.set_time_limit(base);
        self.mpc.reset_hint();
        Ok(())
    }
}
