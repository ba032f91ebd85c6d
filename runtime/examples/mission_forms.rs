//! Dump the decentralized mission's per-vehicle MIQPs in both forms at the same measured
//! states: the condensed mission is flown as `hysc simulate` flies it, and at every `K`-th
//! per-vehicle solve the same step is posed a second time by a hybrid MPC built with
//! `Formulation::Sparse` for the same MLD and configuration, from the same `x0`, `u_prev` and
//! references. The two files of one step are then the same control problem in two forms, so
//! their optima can be compared instance by instance (for the peer-solver table,
//! `bench/peers/table.sh`).
//!
//! The step's inputs are the planner's own (`VehiclePlanner::solve_inputs`: measured state,
//! previous increments, references); a third, condensed hybrid MPC poses the step from them and
//! its MIQP is compared with the planner's own: the largest difference of any coefficient or
//! bound is printed (`posed-state check`) and the run fails when it is above 1e-9.
//!
//! Run: `cargo run --release -p runtime --example mission_forms -- --out DIR [--every K]
//! [--until-step S] [--scenario models/formation.toml]`: of the solves at hybrid steps before
//! `S` (all without it), every `K`-th in solve order (the first included); writes `DIR/condensed/stepSSSS_vehicleV.lp` (the file
//! `hysc simulate --dump-miqp` writes for that solve) and `DIR/sparse/stepSSSS_vehicleV.lp`.
use runtime::miqp::lp_format::write_lp;
use runtime::miqp::Miqp;
use runtime::mission::simulate::{effective_scenario, fly, Quiet, SimOptions};
use runtime::mpc::hybrid::{Formulation, HybridConfig, HybridMpc};
use runtime::planner::decentralized::{vehicle_target, SolveInputs};
use runtime::planner::model::{compile_model, vehicle_params, ModelSource};
use runtime::planner::{Decentralized, MiqpSink, Plan, PlanInput, Planner, PlannerKind};
use runtime::scenario::Scenario;
use std::path::{Path, PathBuf};

/// The planner's hybrid configuration for the per-vehicle model, in the given form.
fn config(sc: &Scenario, m: &compiler::mld::Mld, form: Formulation) -> HybridConfig {
    let mut cfg = runtime::planner::decentralized::hybrid_config(sc, m);
    cfg.formulation = form;
    cfg
}

/// Largest difference between two posings of the same structure (bounds, costs, constant).
fn posed_difference(a: &Miqp, b: &Miqp) -> f64 {
    assert_eq!((a.n(), a.m()), (b.n(), b.m()), "same structure");
    let d = |x: f64, y: f64| {
        if x == y {
            0.0
        } else {
            (x - y).abs()
        }
    };
    let mut m = d(a.c, b.c);
    for (x, y) in a.q.iter().zip(&b.q) {
        m = m.max(d(*x, *y));
    }
    for (x, y) in a.vars.iter().zip(&b.vars) {
        m = m.max(d(x.lb, y.lb)).max(d(x.ub, y.ub));
    }
    for (x, y) in a.rows.iter().zip(&b.rows) {
        m = m.max(d(x.lo, y.lo)).max(d(x.hi, y.hi));
        for ((i, u), (j, v)) in x.coeffs.iter().zip(&y.coeffs) {
            assert_eq!(i, j, "same row structure");
            m = m.max(d(*u, *v));
        }
    }
    for ((k1, u), (k2, v)) in a.quad.iter().zip(&b.quad) {
        assert_eq!(k1, k2, "same Hessian structure");
        m = m.max(d(*u, *v));
    }
    m
}

/// The decentralized planner, with a second look at every `every`-th solve.
struct Replay {
    inner: Decentralized,
    sc: Scenario,
    condensed: HybridMpc,
    sparse: HybridMpc,
    every: usize,
    until: usize,
    solves: usize,
    written: usize,
    worst_difference: f64,
    out: PathBuf,
}

impl Planner for Replay {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Decentralized
    }

    fn plan(&mut self, input: &PlanInput, _sink: Option<MiqpSink>) -> Plan {
        let n = input.positions.len();
        let leader = input.positions[0];
        let (target, offsets) = (self.sc.mission.target, &self.sc.mission.follower_offsets);
        // the inputs of each flying vehicle's solve, taken before the planner moves on
        let inputs: Vec<Option<SolveInputs>> = (0..n)
            .map(|me| {
                input.active[me].then(|| {
                    let t = vehicle_target(me, target, offsets, leader);
                    self.inner.vehicles()[me].solve_inputs(input, t)
                })
            })
            .collect();
        let mut posed: Vec<(String, Miqp)> = Vec::new();
        let mut sink = |name: &str, p: &Miqp| posed.push((name.to_string(), p.clone()));
        let plan = self.inner.plan(input, Some(&mut sink));
        let mut posed = posed.into_iter();
        for SolveInputs { x0, u_prev, refs } in inputs.into_iter().flatten() {
            let (name, cond) = posed.next().expect("one MIQP per vehicle in flight");
            let select = input.step < self.until && self.solves.is_multiple_of(self.every);
            if input.step < self.until {
                self.solves += 1;
            }
            if !select {
                continue;
            }
            let f1 = self
                .condensed
                .pose(&x0, &u_prev, &refs)
                .expect("valid input");
            let f2 = self.sparse.pose(&x0, &u_prev, &refs).expect("valid input");
            let diff = posed_difference(&cond, self.condensed.miqp());
            self.worst_difference = self.worst_difference.max(diff);
            if f1.is_some() || f2.is_some() {
                eprintln!("{name}: infeasible at x(0) ({f1:?} / {f2:?}); not written");
            } else {
                let w = |form: &str, p: &Miqp| {
                    let path = self.out.join(form).join(format!("{name}.lp"));
                    std::fs::write(&path, write_lp(p))
                        .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
                };
                w("condensed", &cond);
                w("sparse", self.sparse.miqp());
                self.written += 1;
            }
        }
        plan
    }

    fn reset(&mut self, sc: &Scenario) -> Result<(), runtime::planner::PlannerError> {
        self.inner.reset(sc)
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |k: &str| {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let out = PathBuf::from(get("--out").expect("--out DIR"));
    let every: usize = get("--every").map_or(1, |s| s.parse().expect("--every K"));
    let until: usize =
        get("--until-step").map_or(usize::MAX, |s| s.parse().expect("--until-step S"));
    let path = PathBuf::from(get("--scenario").unwrap_or("models/formation.toml".into()));
    let text = std::fs::read_to_string(&path).expect("read the scenario");
    let sc = Scenario::from_toml(&text).expect("a valid scenario");
    assert_eq!(
        sc.hybrid.formulation,
        Formulation::Condensed,
        "the mission is flown condensed"
    );
    let opts = SimOptions {
        base_dir: path.parent().map(Path::to_path_buf),
        ..Default::default()
    };
    let sc = effective_scenario(&sc, &opts).expect("a valid scenario");
    let src = ModelSource::vehicle(&sc, opts.base_dir.as_deref()).expect("the vehicle model");
    let inner = Decentralized::new(&sc, &src).expect("the planner");
    let vehicles = sc.starts().len();
    let mld = compile_model(&src, vehicle_params(&sc, vehicles - 1).expect("parameters"))
        .expect("the vehicle model compiles");
    for form in ["condensed", "sparse"] {
        std::fs::create_dir_all(out.join(form)).expect("create the output folders");
    }
    let condensed = HybridMpc::new(&mld, config(&sc, &mld, Formulation::Condensed)).expect("mpc");
    let sparse = HybridMpc::new(&mld, config(&sc, &mld, Formulation::Sparse)).expect("mpc");
    let mut r = Replay {
        inner,
        sc: sc.clone(),
        condensed,
        sparse,
        every: every.max(1),
        until,
        solves: 0,
        written: 0,
        worst_difference: 0.0,
        out: out.clone(),
    };
    let res = fly(&sc, &mut r, &mut Quiet).expect("the mission runs");
    let fallbacks: usize = res
        .hybrid
        .iter()
        .flat_map(|h| &h.solves)
        .filter(|s| s.fallback)
        .count();
    println!(
        "{} per-vehicle solves before step {} ({fallbacks} fallbacks in the mission), every {} -> {} pairs written to {}",
        r.solves,
        if until == usize::MAX { "end".to_string() } else { until.to_string() },
        r.every,
        r.written,
        out.display()
    );
    let (c, s) = (r.condensed.miqp(), r.sparse.miqp());
    println!(
        "condensed: {} variables ({} binary), {} rows; sparse: {} variables ({} binary), {} rows",
        c.n(),
        c.binaries().len(),
        c.m(),
        s.n(),
        s.binaries().len(),
        s.m()
    );
    println!(
        "regularization (binary c, aux eps): condensed {:e} {:e}, sparse {:e} {:e}",
        r.condensed.binary_regularization(),
        r.condensed.aux_regularization(),
        r.sparse.binary_regularization(),
        r.sparse.aux_regularization()
    );
    println!(
        "posed-state check: largest difference to the planner's own MIQP {:e}",
        r.worst_difference
    );
    assert!(
        r.worst_difference <= 1e-9,
        "the planner's inputs do not reproduce its MIQP"
    );
}
