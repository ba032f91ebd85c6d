//! Faults in the closed loop: one short mission per fault kind of the `[faults]` table, all
//! flown with one compiled planner (cloned per test). Each checks that the loop ran to the end,
//! that the events were counted, and that no NaN reached the trajectories.

use runtime::mission::report::summary_json;
use runtime::mission::simulate::{effective_scenario, fly, Quiet};
use runtime::mission::{simulate, MissionResult, Scenario, SimOptions};
use runtime::planner::model::{ModelSource, BUILTIN_VEHICLE_MODEL};
use runtime::planner::{Decentralized, PlannerKind};
use std::sync::OnceLock;

/// The scenario file's text with a time limit that a debug build never reaches (the outcome
/// must not depend on timing; the time-limit fault sets its own).
fn reference_text() -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/formation.toml"
    ))
    .unwrap();
    assert!(text.contains("# time_limit = 1.5"));
    text.replace("# time_limit = 1.5", "time_limit = 600.0")
}

fn reference() -> Scenario {
    Scenario::from_toml(&reference_text()).unwrap()
}

/// The planner, compiled once for every test.
fn planner() -> Decentralized {
    static P: OnceLock<Decentralized> = OnceLock::new();
    P.get_or_init(|| {
        let src =
            ModelSource::resolve(None, None, "uav_vehicle.hys", BUILTIN_VEHICLE_MODEL).unwrap();
        Decentralized::new(&reference(), &src).unwrap()
    })
    .clone()
}

/// `faults` (a `[faults]` table) appended to the scenario file, flown for `duration` s.
fn fly_with(faults: &str, duration: f64) -> (Scenario, MissionResult) {
    let sc = Scenario::from_toml(&format!("{}\n{faults}\n", reference_text())).unwrap();
    let opts = SimOptions {
        duration_s: Some(duration),
        ..Default::default()
    };
    let sc = effective_scenario(&sc, &opts).unwrap();
    let r = fly(&sc, &mut planner(), &mut Quiet).unwrap();
    check_complete(&sc, &r);
    (sc, r)
}

/// The loop ran to the end, every recorded number is finite, and the summary agrees.
fn check_complete(sc: &Scenario, r: &MissionResult) {
    let n = sc.mission_samples();
    for v in 0..r.states.len() {
        assert_eq!(r.states[v].len(), n + 1);
        assert_eq!(r.voltages[v].len(), n);
        assert!(r.states[v].iter().all(|s| s.iter().all(|x| x.is_finite())));
        assert!(r.voltages[v]
            .iter()
            .all(|s| s.iter().all(|x| x.is_finite())));
        assert!(r.references[v].iter().flatten().all(|x| x.is_finite()));
    }
    assert_eq!(r.hybrid.len(), n.div_ceil(sc.samples_per_hybrid_step()));
    let s = summary_json(r);
    assert_eq!(s["collided"], r.contacts.collisions > 0);
    for (k, v) in &r.faults {
        assert_eq!(s["faults"][k].as_u64(), Some(*v as u64), "{k}");
    }
}

fn count(r: &MissionResult, kind: &str) -> usize {
    r.faults.get(kind).copied().unwrap_or(0)
}

#[test]
fn mission_faults_solver_time_limit_of_1ms() {
    // hybrid steps at 0, 1.5, 3, 4.5 s; the window [1.5, 4.5) holds two of them, with the
    // leader in flight at both and follower 1 (take-off 2.5 s) at the second
    let (_, r) = fly_with(
        "[faults]\nsolver_time_limit = [{ start = 1.5, duration = 3.0, limit = 0.001 }]",
        6.0,
    );
    assert_eq!(count(&r, "time_limit_solves"), 3);
    let in_window: Vec<_> = r.hybrid[1..3].iter().flat_map(|h| &h.solves).collect();
    let outside: Vec<_> = [&r.hybrid[0], &r.hybrid[3]]
        .into_iter()
        .flat_map(|h| &h.solves)
        .collect();
    assert!(outside.iter().all(|s| !s.fallback && s.status == "optimal"));
    // a solve in the window either used its incumbent or fell back without a safe plan
    for s in &in_window {
        assert!(s.status == "optimal" || s.status == "time_limit", "{s:?}");
        assert_eq!(s.fallback, s.no_safe_plan(), "{s:?}");
    }
    let none = in_window.iter().filter(|s| s.no_safe_plan()).count();
    assert_eq!(count(&r, "no_safe_plan"), none);
    assert_eq!(r.metrics.hybrid_fallbacks, none);
}

#[test]
fn mission_faults_nan_and_dropped_measurements_are_substituted() {
    for kind in ["nan", "dropped"] {
        let (_, r) = fly_with(
            &format!(
                "[faults]\nmeasurement = [{{ vehicle = 1, start = 1.0, samples = 10, kind = \
                 \"{kind}\" }}]"
            ),
            3.0,
        );
        let injected = if kind == "nan" {
            "nan_measurements"
        } else {
            "dropped_measurements"
        };
        assert_eq!(count(&r, injected), 10, "{kind}");
        assert_eq!(count(&r, "substituted_measurements"), 10, "{kind}");
        // the substitutes kept the controllers' QPs posed and solved
        assert_eq!(r.lmpc_fallbacks, 0, "{kind}");
        assert_eq!(r.metrics.hybrid_fallbacks, 0, "{kind}");
        assert_eq!(r.contacts.collisions, 0, "{kind}");
    }
}

#[test]
fn mission_faults_obstacle_jumps_into_the_safety_area() {
    let (sc, r) = fly_with(
        "[faults]\nobstacle_jump = [{ obstacle = 0, vehicle = 1, time = 3.0 }]",
        6.0,
    );
    assert_eq!(count(&r, "obstacle_jumps"), 1);
    // where it jumped to (it stands still after): the leader was then in its safety area,
    // outside the obstacle itself
    let k = 42; // 3 s
    let p = r.states[0][k];
    let p = [p[3], p[4], p[5]];
    let ob = &r.obstacles[0];
    assert!(!ob.contains(&p, 0.0), "{p:?}");
    let q0 = sc.obstacles[0].position;
    let moved = sc.obstacle_polytope(0, &q0).unwrap();
    assert_ne!(&moved, ob, "the obstacle moved");
    // the safety area of the obstacle where it is now: find its reference point from b
    let safety = safety_of(&sc, ob);
    assert!(safety.contains(&p, 0.0), "{p:?}");
}

/// The safety area of obstacle 0 given its polytope (its reference point recovered from the
/// first three faces of `k A p <= b + k A q`).
fn safety_of(sc: &Scenario, ob: &runtime::scenario::Polytope) -> runtime::scenario::Polytope {
    let k = sc.obstacles[0].scale;
    let t = &sc.tetrahedron;
    let m = nalgebra::Matrix3::from_fn(|i, j| k * t.a[i][j]);
    let rhs = nalgebra::Vector3::from_fn(|i, _| ob.b[i] - t.b[i]);
    let q = m.lu().solve(&rhs).unwrap();
    sc.safety_polytope(0, &[q[0], q[1], q[2]]).unwrap()
}

#[test]
fn mission_faults_obstacle_moves_towards_a_vehicle() {
    let (sc, r) = fly_with(
        "[faults]\nobstacle_approach = [{ obstacle = 0, vehicle = 1, start = 1.5, duration = \
         3.0, speed = 0.5 }]",
        6.0,
    );
    assert_eq!(count(&r, "obstacle_approaches"), 1);
    // 0.5 m/s for 3 s, re-aimed at the leader every sample: at most 1.5 m, most of it
    let c0 = sc
        .obstacle_polytope(0, &sc.obstacles[0].position)
        .unwrap()
        .vertex_centroid()
        .unwrap();
    let c1 = r.obstacles[0].vertex_centroid().unwrap();
    let d = (0..3).map(|a| (c1[a] - c0[a]).powi(2)).sum::<f64>().sqrt();
    assert!(d > 1.2 && d <= 1.5 + 1e-9, "moved {d} m");
    let p = r.states[0][0];
    let before = (0..3).map(|a| (c0[a] - p[3 + a]).powi(2)).sum::<f64>();
    let after = (0..3).map(|a| (c1[a] - p[3 + a]).powi(2)).sum::<f64>();
    assert!(after < before, "towards the leader");
}

#[test]
fn mission_faults_lost_neighbour_is_predicted() {
    // follower 1 (vehicle 2, in flight from 2.5 s) plans at 3 s and 4.5 s without the leader's
    // position
    let (_, r) = fly_with(
        "[faults]\nneighbour_lost = [{ vehicle = 2, neighbour = 1, start = 3.0, duration = 3.0 \
         }]",
        6.0,
    );
    assert_eq!(count(&r, "predicted_neighbours"), 2);
    assert_eq!(r.metrics.hybrid_fallbacks, 0);
    assert_eq!(r.contacts.collisions, 0);
}

#[test]
fn mission_faults_motor_at_half_thrust() {
    let (_, r) = fly_with(
        "[faults]\nmotor = [{ vehicle = 1, motor = 2, start = 1.0, thrust = 0.5 }]",
        6.0,
    );
    assert_eq!(count(&r, "motor_faults"), 1);
    // the linear MPC pushes the weak motor harder: its voltage ends well above the others'
    let v = r.voltages[0].last().unwrap();
    assert!(v[1] > v[0] + 1.0 && v[1] > v[2] + 1.0, "{v:?}");
}

/// A planner reused for a second mission flies it exactly as a newly compiled one does.
#[test]
fn mission_faults_reused_planner_equals_a_new_one() {
    let opts = SimOptions {
        planner: PlannerKind::Decentralized,
        duration_s: Some(4.5),
        between_samples: None,
        base_dir: Some(concat!(env!("CARGO_MANIFEST_DIR"), "/../models").into()),
    };
    let mut sc = effective_scenario(&reference(), &opts).unwrap();
    let mut p = planner();
    fly(&sc, &mut p, &mut Quiet).unwrap();
    sc.mission.target = [30.0, 20.0, 5.0];
    sc.obstacles[1].position = [8.0, 2.0, 0.5];
    let again = fly(&sc, &mut p, &mut Quiet).unwrap();
    let fresh = simulate(&sc, &opts, &mut Quiet).unwrap();
    assert_eq!(again.states, fresh.states);
    assert_eq!(again.references, fresh.references);
    // another model is refused
    sc.obstacles[0].scale = 0.3;
    assert!(fly(&sc, &mut p, &mut Quiet).is_err());
}
