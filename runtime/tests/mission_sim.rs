//! The closed-loop mission in process: short runs of every planner on the reference scenario and
//! on changed scenarios, checked on their outcomes (no collision, fallbacks counted, the models
//! following the scenario file).

use rayon::prelude::*;
use runtime::miqp::lp_format::{read_lp, write_lp};
use runtime::miqp::Miqp;
use runtime::mission::simulate::{build_planner, Quiet};
use runtime::mission::{simulate, Observer, Scenario, SimOptions};
use runtime::planner::model::{compile_model, vehicle_params, ModelSource, BUILTIN_VEHICLE_MODEL};
use runtime::planner::PlannerKind;

fn reference() -> Scenario {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/formation.toml"
    ))
    .unwrap();
    let mut sc = Scenario::from_toml(&text).unwrap();
    // a debug build on a loaded machine can take longer than Thyb per solve: the outcome of
    // these tests must not depend on timing (the time limit's own test sets its own)
    sc.hybrid.time_limit = Some(600.0);
    sc
}

fn models_dir() -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models"))
}

fn opts(kind: PlannerKind, duration: f64) -> SimOptions {
    SimOptions {
        planner: kind,
        duration_s: Some(duration),
        between_samples: None,
        base_dir: Some(models_dir()),
    }
}

#[test]
fn mission_sim_decentralized_short_run_is_safe_and_complete() {
    let sc = reference();
    let r = simulate(&sc, &opts(PlannerKind::Decentralized, 15.0), &mut Quiet).unwrap();
    let n = 210; // 15 s at 14 Hz
    assert_eq!(r.states.len(), 3);
    assert_eq!(r.states[0].len(), n + 1);
    assert_eq!(r.voltages[2].len(), n);
    // a hybrid step every 21 samples; followers plan from their take-off (2.5 s, 5 s) on
    assert_eq!(r.hybrid.len(), 10);
    let solves: usize = r.hybrid.iter().map(|h| h.solves.len()).sum();
    assert_eq!(solves, 10 + 8 + 6, "{:?}", r.hybrid);
    assert_eq!(r.contacts.collisions, 0, "{:?}", r.contacts.events);
    assert_eq!(r.contacts.max_penetration, 0.0);
    assert!(r.contacts.min_obstacle_distance.iter().all(|d| *d > 0.0));
    assert_eq!(r.metrics.hybrid_fallbacks, 0);
    // the leader has left the start toward the target
    let p = r.states[0][n];
    assert!(p[3] > 5.0 && p[4] > 5.0, "{p:?}");
    // followers held their starts until their take-off
    let k_off = (2.5 / sc.lower.ts).round() as usize - 1;
    assert_eq!(r.references[1][k_off], sc.mission.follower_starts[0]);
    assert_ne!(r.references[1][k_off + 22], sc.mission.follower_starts[0]);
}

/// The other two planners fly; and a vehicle still on the ground starts from rest when it takes
/// off, under both hybrid schemes: what a solve planned for it while grounded is not carried
/// over (its first setpoint is at most Delta per axis from its start, and about equal under
/// both schemes).
#[test]
fn mission_sim_potential_and_centralized_run() {
    let sc = reference();
    let last = sc.mission.follower_starts.len();
    let mut first_moves = Vec::new();
    let kinds = [
        PlannerKind::Potential,
        PlannerKind::Centralized,
        PlannerKind::Decentralized,
    ];
    // the three runs in parallel, checked in order
    let runs: Vec<_> = kinds
        .par_iter()
        .map(|&kind| simulate(&sc, &opts(kind, 7.5), &mut Quiet).unwrap())
        .collect();
    for (kind, r) in kinds.into_iter().zip(runs) {
        assert_eq!(r.planner, kind);
        assert_eq!(r.hybrid.len(), 5);
        assert_eq!(r.contacts.collisions, 0);
        let p = r.states[0][r.states[0].len() - 1];
        assert!(p[3] > 0.5 && p[4] > 0.5, "{kind}: {p:?}");
        if kind == PlannerKind::Potential {
            continue;
        }
        // the last follower takes off at 5 s; its first setpoint after that
        let refs = &r.references[last];
        let start = refs[0];
        let moved = refs.iter().find(|s| **s != start).expect("it took off");
        for a in 0..3 {
            let d = (moved[a] - start[a]).abs();
            assert!(
                d <= sc.hybrid.delta_max + 1e-9,
                "{kind}: axis {a} moved {d}"
            );
        }
        first_moves.push(*moved);
    }
    for a in 0..3 {
        assert!(
            (first_moves[0][a] - first_moves[1][a]).abs() < 0.5,
            "{first_moves:?}"
        );
    }
}

/// One more obstacle and other scales change the compiled model with no code change.
#[test]
fn mission_sim_model_follows_the_scenario_file() {
    let mut sc = reference();
    let src = ModelSource::resolve(None, None, "uav_vehicle.hys", BUILTIN_VEHICLE_MODEL).unwrap();
    let m6 = compile_model(&src, vehicle_params(&sc, 2).unwrap()).unwrap();
    // M*4 obstacle binaries, S*4 safety binaries, S safety indicators
    assert_eq!(m6.nd, 6 * 4 + 4 * 4 + 4);
    let mut extra = sc.obstacles[0].clone();
    extra.position = [30.0, 10.0, 0.0];
    extra.scale = 0.4;
    sc.obstacles.push(extra);
    sc.hybrid.alpha = [0.39, 0.4, 0.05];
    sc.hybrid.beta = [0.61, 0.6, 0.95];
    sc.validate().unwrap();
    let m7 = compile_model(&src, vehicle_params(&sc, 2).unwrap()).unwrap();
    assert_eq!(m7.nd, 7 * 4 + 5 * 4 + 5);
    assert_eq!(m7.nz, 5);
    // the abstraction's alpha per axis is the state matrix's diagonal on p
    for (a, alpha) in sc.hybrid.alpha.iter().enumerate() {
        let i = m7
            .names
            .x
            .iter()
            .position(|n| *n == format!("p({})", a + 1))
            .unwrap();
        assert!((m7.A.get(i, i) - alpha).abs() < 1e-12);
    }
    // and the mission flies with it
    let r = simulate(&sc, &opts(PlannerKind::Decentralized, 6.0), &mut Quiet).unwrap();
    assert_eq!(r.contacts.min_obstacle_distance.len(), 5);
    assert_eq!(r.metrics.hybrid_fallbacks, 0);
}

/// A hybrid step that cannot finish keeps the previous plan; the run goes on to the end.
#[test]
fn mission_sim_failing_hybrid_steps_fall_back_and_the_run_completes() {
    let mut sc = reference();
    sc.hybrid.time_limit = Some(1e-9);
    let r = simulate(&sc, &opts(PlannerKind::Decentralized, 9.0), &mut Quiet).unwrap();
    assert_eq!(r.states[0].len(), 127);
    let solves: Vec<_> = r.hybrid.iter().flat_map(|h| &h.solves).collect();
    assert!(!solves.is_empty());
    assert!(
        solves.iter().all(|s| s.fallback && s.note.is_some()),
        "{solves:?}"
    );
    assert_eq!(r.metrics.hybrid_fallbacks, solves.len());
    // with no plan ever found every vehicle holds its start
    for v in 0..3 {
        assert!(r.references[v].iter().all(|p| *p == r.references[v][0]));
    }
    assert_eq!(r.contacts.collisions, 0);
}

struct Collect(Vec<(String, Miqp)>);
impl Observer for Collect {
    fn miqp(&mut self, name: &str, p: &Miqp) {
        self.0.push((name.to_string(), p.clone()));
    }
    fn wants_miqp(&self) -> bool {
        true
    }
}

#[test]
fn mission_sim_every_posed_miqp_is_dumped_and_reads_back() {
    let sc = reference();
    let mut c = Collect(Vec::new());
    simulate(&sc, &opts(PlannerKind::Decentralized, 4.0), &mut c).unwrap();
    let names: Vec<&str> = c.0.iter().map(|(n, _)| n.as_str()).collect();
    // follower 1 takes off at 2.5 s: its first hybrid step is the one at 3 s
    assert_eq!(
        names,
        [
            "step0000_vehicle1",
            "step0001_vehicle1",
            "step0002_vehicle1",
            "step0002_vehicle2"
        ]
    );
    let (_, p) = &c.0[3];
    let back = read_lp(&write_lp(p)).unwrap().miqp;
    assert_eq!(back.vars.len(), p.vars.len());
    let set = runtime::miqp::MiqpSettings::default();
    let a = runtime::miqp::solve(p, &set).unwrap();
    let b = runtime::miqp::solve(&back, &set).unwrap();
    assert_eq!(a.status, runtime::miqp::MiqpStatus::Optimal);
    assert_eq!(b.status, a.status);
    assert!((a.objective - b.objective).abs() <= 1e-6 * (1.0 + a.objective.abs()));
}

/// The vehicles plan in parallel unless the MIQPs go to an observer (then in vehicle order on
/// one thread): both give the same flight.
#[test]
fn mission_sim_parallel_planning_equals_sequential() {
    let sc = reference();
    let o = opts(PlannerKind::Decentralized, 12.0);
    let par = simulate(&sc, &o, &mut Quiet).unwrap();
    let mut c = Collect(Vec::new());
    let seq = simulate(&sc, &o, &mut c).unwrap();
    assert!(c.0.len() >= 15, "{} MIQPs", c.0.len());
    assert_eq!(par.states, seq.states);
    assert_eq!(par.references, seq.references);
    let nodes = |r: &runtime::mission::MissionResult| -> Vec<usize> {
        r.hybrid
            .iter()
            .flat_map(|h| h.solves.iter().map(|s| s.nodes))
            .collect()
    };
    assert_eq!(nodes(&par), nodes(&seq));
}

/// `VehiclePlanner::solve_inputs` gives what the planner poses: a hybrid MPC of the same model
/// and configuration posed from them has the planner's own MIQP.
#[test]
fn mission_sim_solve_inputs_reproduce_the_posed_miqp() {
    use runtime::mpc::hybrid::HybridMpc;
    use runtime::planner::decentralized::{hybrid_config, vehicle_target};
    use runtime::planner::{Decentralized, PlanInput, Planner};
    let sc = reference();
    let src = ModelSource::vehicle(&sc, Some(&models_dir())).unwrap();
    let mut planner = Decentralized::new(&sc, &src).unwrap();
    let starts = sc.starts();
    let obstacles: Vec<_> = sc.obstacles.iter().map(|o| o.position).collect();
    let zero = vec![[0.0; 3]; starts.len()];
    let active = vec![true; starts.len()];
    let input = PlanInput {
        step: 0,
        time_s: 0.0,
        positions: &starts,
        velocities: &zero,
        active: &active,
        obstacles: &obstacles,
        seen_by: None,
    };
    let mld = compile_model(&src, vehicle_params(&sc, starts.len() - 1).unwrap()).unwrap();
    let mut mpc = HybridMpc::new(&mld, hybrid_config(&sc, &mld)).unwrap();
    for round in 0..2 {
        let t = |me| {
            vehicle_target(
                me,
                sc.mission.target,
                &sc.mission.follower_offsets,
                starts[0],
            )
        };
        let inputs: Vec<_> = (0..starts.len())
            .map(|me| planner.vehicles()[me].solve_inputs(&input, t(me)))
            .collect();
        let mut posed: Vec<Miqp> = Vec::new();
        let mut sink = |_: &str, p: &Miqp| posed.push(p.clone());
        planner.plan(&input, Some(&mut sink));
        assert_eq!(posed.len(), starts.len());
        for (i, p) in inputs.iter().zip(&posed) {
            assert_eq!(mpc.pose(&i.x0, &i.u_prev, &i.refs).unwrap(), None);
            assert_eq!(mpc.miqp(), p, "round {round}");
        }
    }
}

#[test]
fn mission_sim_bad_models_are_errors_not_panics() {
    let mut sc = reference();
    sc.hybrid.vehicle_model = Some("no_such_model.hys".into());
    let e = build_planner(&sc, PlannerKind::Decentralized, Some(&models_dir()))
        .err()
        .unwrap();
    assert!(e.to_string().contains("no_such_model.hys"), "{e}");
    let dir = std::env::temp_dir().join(format!("hysc-mission-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("broken.hys"),
        "SYSTEM broken { INTERFACE { STATE { REAL x } } }",
    )
    .unwrap();
    sc.hybrid.vehicle_model = Some("broken.hys".into());
    let e = build_planner(&sc, PlannerKind::Decentralized, Some(&dir))
        .err()
        .unwrap();
    let text = e.to_string();
    assert!(text.contains("broken.hys"), "{text}");
    // a model without the variables the planner needs
    std::fs::write(
        dir.join("other.hys"),
        "SYSTEM other { INTERFACE { STATE { REAL x [0, 1]; } INPUT { REAL u [0, 1]; } } IMPLEMENTATION { CONTINUOUS { x = u; } } }",
    )
    .unwrap();
    sc.hybrid.vehicle_model = Some("other.hys".into());
    let e = build_planner(&sc, PlannerKind::Decentralized, Some(&dir))
        .err()
        .unwrap();
    assert!(e.to_string().contains("no state `p(1)`"), "{e}");
}

/// `hybrid.margin`: on two random missions of `hysc sweep` where the identified abstraction alone
/// lets the flown path cut an obstacle's edge (the hybrid layer keeps only the predicted segment
/// outside), the margin of models/formation_robust.toml keeps the vehicles outside.
#[test]
fn mission_sim_margin_keeps_the_flown_path_outside_the_obstacles() {
    let text = std::fs::read_to_string(models_dir().join("formation_robust.toml")).unwrap();
    let mut robust = Scenario::from_toml(&text).unwrap();
    robust.hybrid.time_limit = Some(600.0);
    assert!(robust.hybrid.margin > 0.0);
    let mut bare = robust.clone();
    bare.hybrid.margin = 0.0;
    let runs: Vec<_> = [(2u64, &bare), (2, &robust), (197, &bare), (197, &robust)]
        .par_iter()
        .map(|(seed, base)| {
            let sc = runtime::mission::sweep::random_scenario(base, *seed).unwrap();
            let r = simulate(&sc, &opts(PlannerKind::Decentralized, 5.0), &mut Quiet).unwrap();
            (*seed, base.hybrid.margin, r.contacts)
        })
        .collect();
    for (seed, margin, c) in runs {
        if margin == 0.0 {
            assert!(c.max_penetration > 0.0, "seed {seed}: {:?}", c.events);
        } else {
            assert_eq!(c.collisions, 0, "seed {seed}: {:?}", c.events);
            assert!(c.nearest_obstacle() > 0.0, "seed {seed}");
        }
    }
}
