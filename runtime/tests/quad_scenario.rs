//! The reference scenario file against the spec's defaults.

use runtime::mission::{Scenario, ScenarioError};
use runtime::scenario::{key_path_at, write_identified, AxisFit, Identified};

fn reference_text() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/formation.toml");
    std::fs::read_to_string(path).expect("models/formation.toml")
}

#[test]
fn quad_scenario_file_equals_the_defaults() {
    let mut s = Scenario::from_toml(&reference_text()).unwrap();
    // the file names the hybrid models next to it; the defaults mean the built-in copies
    assert_eq!(s.hybrid.vehicle_model.as_deref(), Some("uav_vehicle.hys"));
    assert_eq!(
        s.hybrid.formation_model.as_deref(),
        Some("uav_formation.hys")
    );
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/");
    for m in ["uav_vehicle.hys", "uav_formation.hys"] {
        assert!(std::path::Path::new(models).join(m).is_file(), "models/{m}");
    }
    s.hybrid.vehicle_model = None;
    s.hybrid.formation_model = None;
    assert_eq!(s, Scenario::default());
    assert_eq!(s.hybrid.time_limit, None);
    assert_eq!(s.metrics.vehicle_collision_distance, 0.5);
    // a few spec numbers, independently of the Default impls
    assert!((s.lower.ts - 1.0 / 14.0).abs() < 1e-17);
    assert!((s.lower.angle_max - std::f64::consts::FRAC_PI_6).abs() < 1e-15);
    assert!((s.obstacles[3].scale - 11.0 / 27.0).abs() < 1e-16);
    assert!((s.tetrahedron.a[3][2] - 1.0 / 3.0).abs() < 1e-16);
    assert!((s.vehicle.gram_force - 9.81 / 1000.0).abs() < 1e-17);
    assert_eq!(s.samples_per_hybrid_step(), 21);
    assert_eq!(s.mission_samples(), 4200);
}

#[test]
fn quad_scenario_identified_block_round_trip_on_the_reference_file() {
    let text = reference_text();
    let f = AxisFit {
        alpha: 0.39,
        beta: 0.61,
        rmse: 0.2,
    };
    let fit = Identified { x: f, y: f, z: f };
    let out = write_identified(&text, &fit).unwrap();
    assert!(out.starts_with(&text), "the original text is kept verbatim");
    let s = Scenario::from_toml(&out).unwrap();
    assert_eq!(s.identified, Some(fit));
    let with_source = out.replace("abstraction = \"settings\"", "abstraction = \"identified\"");
    let s = Scenario::from_toml(&with_source).unwrap();
    assert_eq!(s.abstraction().unwrap(), ([0.39; 3], [0.61; 3]));
}

/// The message of the error of `text`.
fn parse_err(text: &str) -> String {
    match Scenario::from_toml(text) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

/// The message of the default scenario changed by `f`.
fn invalid(f: impl FnOnce(&mut Scenario)) -> String {
    let mut s = Scenario::default();
    f(&mut s);
    match s.validate() {
        Ok(()) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

fn starts_with(msg: &str, key: &str) {
    assert!(
        msg.starts_with(&format!("{key}: ")),
        "{msg:?} should start with {key:?}"
    );
}

#[test]
fn quad_scenario_defaults_are_valid_and_new_fields_round_trip() {
    Scenario::default().validate().unwrap();
    assert_eq!(Scenario::from_toml("").unwrap(), Scenario::default());
    let text =
        "[hybrid]\nvehicle_model = \"v.hys\"\nformation_model = \"sub/f.hys\"\ntime_limit = \
                0.25\n[metrics]\nvehicle_collision_distance = 0.8\n";
    let s = Scenario::from_toml(text).unwrap();
    assert_eq!(s.hybrid.vehicle_model.as_deref(), Some("v.hys"));
    assert_eq!(s.hybrid.formation_model.as_deref(), Some("sub/f.hys"));
    assert_eq!(s.hybrid.time_limit, Some(0.25));
    assert_eq!(s.metrics.vehicle_collision_distance, 0.8);
    assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
    assert_eq!(
        Scenario::default().starts(),
        vec![[0.0, 0.0, 0.0], [-2.0, -2.0, 0.0], [-4.0, -4.0, 0.0]]
    );
}

#[test]
fn quad_scenario_parse_errors_name_the_key() {
    // unknown keys, in a table, in an array of tables, a whole table
    let m = parse_err("[vehicle]\nmas = 1.0\n");
    starts_with(&m, "vehicle.mas");
    assert!(m.contains("unknown field `mas`"), "{m}");
    let obstacle = "[[obstacles]]\nposition = [6.0, 4.6, 0.0]\nscale = 0.5\nradius = 2.5\n";
    let m = parse_err(&format!("{obstacle}{obstacle}colour = 1\n"));
    starts_with(&m, "obstacles[1].colour");
    starts_with(&parse_err("[weather]\nwind = 3\n"), "weather");
    // wrong type, also written with a dotted key
    starts_with(&parse_err("[hybrid]\nthyb = \"fast\"\n"), "hybrid.thyb");
    starts_with(&parse_err("mission.duration = true\n"), "mission.duration");
    starts_with(
        &parse_err("[hybrid]\nbetween_samples = 1\n"),
        "hybrid.between_samples",
    );
    // wrong lengths: the empty target, a short and a long position, an element of a list
    let m = parse_err("[mission]\ntarget = []\n");
    starts_with(&m, "mission.target");
    assert!(m.contains("invalid length 0"), "{m}");
    let m = parse_err("[mission]\ntarget = [35.0, 35.0, 6.0, 1.0]\n");
    starts_with(&m, "mission.target");
    assert!(
        m.contains("invalid length 4, expected an array of length 3"),
        "{m}"
    );
    let bad = "[[obstacles]]\nposition = [1, 2]\nscale = 0.5\nradius = 2.5\n";
    let m = parse_err(&format!("{obstacle}{obstacle}{bad}"));
    starts_with(&m, "obstacles[2].position");
    assert!(m.contains("invalid length 2"), "{m}");
    let m = parse_err("[mission]\nfollower_starts = [\n  [-2.0, -2.0, 0.0],\n  [-4.0, -4.0],\n]\n");
    starts_with(&m, "mission.follower_starts[1]");
    let m = parse_err("[mission]\nfollower_offsets = [[6, 1, 0], [1, 6, 0, 0]]\n");
    starts_with(&m, "mission.follower_offsets[1]");
    let m = parse_err("[tetrahedron]\na = [[0, 0, -1], [0, -3], [-3, 0, 1], [1, 1, 0.3]]\n");
    starts_with(&m, "tetrahedron.a[1]");
    let m = parse_err("[mission]\ntarget = [1, 2, \"x\"]\n");
    starts_with(&m, "mission.target[2]");
    // a missing field of an obstacle, as a table and inline
    let m = parse_err("[[obstacles]]\nposition = [6.0, 4.6, 0.0]\nscale = 0.5\n");
    starts_with(&m, "obstacles[0]");
    assert!(m.contains("missing field `radius`"), "{m}");
    let m = parse_err(
        "obstacles = [{ position = [6, 4.6, 0], scale = 0.5, radius = 2.5 }, { position = [1, 1, \
         1], scale = 0.5 }]\n",
    );
    starts_with(&m, "obstacles[1]");
    // the line:column location is kept
    let text = "[mission]\n\ntarget = []\n";
    let e = Scenario::from_toml(text).unwrap_err();
    assert!(matches!(e, ScenarioError::Parse { span: Some(_), .. }));
    assert!(
        e.located(text).starts_with("3:10: mission.target: "),
        "{}",
        e.located(text)
    );
}

#[test]
fn quad_scenario_key_path_of_a_span() {
    let text =
        "[mission]\ntarget = [1, 2, 3]\n[[obstacles]]\nposition = [1, 2, 3]\n[[obstacles]]\n\
                velocity = [0, 0, 1]\nid = { x = 1 }\n";
    // the span of the first character of `needle`'s first occurrence, or of all of it
    let at = |needle: &str| {
        let i = text.find(needle).unwrap();
        key_path_at(text, &(i..i + 1))
    };
    assert_eq!(at("target").as_deref(), Some("mission.target"));
    assert_eq!(at("[1, 2, 3]").as_deref(), Some("mission.target"));
    let i = text.find("[1, 2, 3]").unwrap();
    assert_eq!(
        key_path_at(text, &(i..i + 9)).as_deref(),
        Some("mission.target")
    );
    assert_eq!(at("3]\n[[").as_deref(), Some("mission.target[2]"));
    assert_eq!(at("position").as_deref(), Some("obstacles[0].position"));
    assert_eq!(at("velocity").as_deref(), Some("obstacles[1].velocity"));
    assert_eq!(at("1]\nid").as_deref(), Some("obstacles[1].velocity[2]"));
    assert_eq!(at("x = 1").as_deref(), Some("obstacles[1].id.x"));
    assert_eq!(key_path_at("", &(0..0)), None);
    // a duplicate key is a syntax error: the line fallback names it
    let dup = "[mission]\nduration = 1.0\nduration = 2.0\n";
    let e = Scenario::from_toml(dup).unwrap_err().to_string();
    assert!(e.starts_with("mission.duration: "), "{e}");
    // a quoted key
    let q = "[vehicle]\n\"my key\" = 1\n";
    assert!(
        parse_err(q).starts_with("vehicle.\"my key\": "),
        "{}",
        parse_err(q)
    );
}

#[test]
fn quad_scenario_non_positive_times_are_errors() {
    for (text, key) in [
        ("[lower]\nts = 0.0\n", "lower.ts"),
        ("[lower]\nts = -0.1\n", "lower.ts"),
        ("[hybrid]\nthyb = 0.0\n", "hybrid.thyb"),
        ("[hybrid]\nthyb = -1.5\n", "hybrid.thyb"),
        ("[mission]\nduration = 0.0\n", "mission.duration"),
        ("[mission]\nduration = -300.0\n", "mission.duration"),
        ("[hybrid]\ntime_limit = 0.0\n", "hybrid.time_limit"),
        ("[hybrid]\ntime_limit = -1.0\n", "hybrid.time_limit"),
        ("[hybrid]\ntime_limit = nan\n", "hybrid.time_limit"),
        (
            "[mission]\ntakeoff_delays = [-1.0, 5.0]\n",
            "mission.takeoff_delays[0]",
        ),
    ] {
        let m = parse_err(text);
        assert!(m.starts_with(key), "{text}: {m}");
    }
    // zero delays are fine, as is a positive time limit
    Scenario::from_toml("[mission]\ntakeoff_delays = [0.0, 0.0]\n").unwrap();
    Scenario::from_toml("[hybrid]\ntime_limit = 0.5\n").unwrap();
}

#[test]
fn quad_scenario_other_new_fields_are_checked() {
    let m = parse_err("[metrics]\nvehicle_collision_distance = 0.0\n");
    assert!(m.starts_with("metrics.vehicle_collision_distance"), "{m}");
    let m = parse_err("[hybrid]\nvehicle_model = \"\"\n");
    assert!(
        m.starts_with("hybrid.vehicle_model must not be empty"),
        "{m}"
    );
    let m = parse_err("[hybrid]\nformation_model = \"  \"\n");
    assert!(
        m.starts_with("hybrid.formation_model must not be empty"),
        "{m}"
    );
    let m = parse_err("[mission]\narea_min = [50.0, -10.0, -1.0]\n");
    assert!(
        m.contains("mission.area_min") && m.contains("below mission.area_max"),
        "{m}"
    );
}

#[test]
fn quad_scenario_starts_target_and_obstacles_inside_the_mission_area() {
    let m = invalid(|s| s.mission.target = [50.0, 35.0, 6.0]);
    assert!(
        m.starts_with("mission.target = [50, 35, 6] is outside the mission area"),
        "{m}"
    );
    assert!(m.contains("[-10, 45] x [-10, 45] x [-1, 10]"), "{m}");
    let m = invalid(|s| s.mission.leader_start = [0.0, 0.0, -2.0]);
    assert!(
        m.starts_with("mission.leader_start = [0, 0, -2] is outside"),
        "{m}"
    );
    let m = invalid(|s| s.mission.follower_starts[1] = [-11.0, -4.0, 0.0]);
    assert!(m.starts_with("mission.follower_starts[1] = "), "{m}");
    let m = invalid(|s| s.obstacles[1].position = [60.0, 12.9, 1.0]);
    assert!(
        m.starts_with("obstacles[1].position = [60, 12.9, 1] is outside"),
        "{m}"
    );
    // 6 + 0.2 * 300 = 66 > 45
    let m = invalid(|s| s.obstacles[0].velocity = [0.2, 0.0, 0.0]);
    assert!(
        m.starts_with("obstacles[0].velocity = [0.2, 0, 0] takes obstacles[0] outside"),
        "{m}"
    );
    // a shorter mission keeps it in: fine
    let mut s = Scenario::default();
    s.obstacles[0].velocity = [0.2, 0.0, 0.0];
    s.mission.duration = 100.0;
    s.validate().unwrap();
    // non-finite obstacle positions
    let m = parse_err("[[obstacles]]\nposition = [nan, 0.0, 0.0]\nscale = 0.5\nradius = 2.5\n");
    assert!(m.starts_with("obstacles[0].position must be finite"), "{m}");
    let m = parse_err("[[obstacles]]\nposition = [inf, 0.0, 0.0]\nscale = 0.5\nradius = 2.5\n");
    assert!(m.starts_with("obstacles[0].position must be finite"), "{m}");
    // a wider area admits the far target
    let mut s = Scenario::default();
    s.mission.target = [50.0, 35.0, 6.0];
    s.mission.area_max = [60.0, 45.0, 10.0];
    s.validate().unwrap();
}

#[test]
fn quad_scenario_starts_and_target_inside_obstacles() {
    let sc = Scenario::default();
    let centroid = |i: usize| {
        sc.obstacle_polytope(i, &sc.obstacles[i].position)
            .unwrap()
            .vertex_centroid()
            .unwrap()
    };
    let c0 = centroid(0);
    let m = invalid(|s| s.mission.follower_starts[1] = c0);
    assert!(
        m.starts_with("mission.follower_starts[1] = ") && m.contains("is inside obstacles[0]"),
        "{m}"
    );
    let c3 = centroid(3);
    let m = invalid(|s| s.mission.leader_start = c3);
    assert!(
        m.starts_with("mission.leader_start = ") && m.contains("inside obstacles[3]"),
        "{m}"
    );
    let c2 = centroid(2);
    let m = invalid(|s| s.mission.target = c2);
    assert!(
        m.starts_with("mission.target = ") && m.contains("inside obstacles[2]"),
        "{m}"
    );
    // on the boundary counts as inside: a vertex of obstacle 1
    let v = sc
        .obstacle_polytope(1, &sc.obstacles[1].position)
        .unwrap()
        .vertices()[0];
    let m = invalid(|s| s.mission.target = v);
    assert!(m.contains("inside obstacles[1]"), "{m}");
    // in the safety area but outside the obstacle: fine (beyond the apex of obstacle 0)
    let ob = sc.obstacle_polytope(0, &sc.obstacles[0].position).unwrap();
    let sa = sc.safety_polytope(0, &sc.obstacles[0].position).unwrap();
    let apex = *ob
        .vertices()
        .iter()
        .max_by(|a, b| a[2].total_cmp(&b[2]))
        .unwrap();
    let p = [0, 1, 2].map(|a| c0[a] + 1.2 * (apex[a] - c0[a]));
    assert!(!ob.contains(&p, 1e-9) && sa.contains(&p, -1e-9));
    let mut s = Scenario::default();
    s.mission.follower_starts[0] = p;
    s.validate().unwrap();
    // the same through the TOML text
    let text = format!(
        "[mission]\nfollower_starts = [[-2.0, -2.0, 0.0], [{}, {}, {}]]\n",
        c0[0], c0[1], c0[2]
    );
    let m = parse_err(&text);
    assert!(m.starts_with("mission.follower_starts[1] = ") && m.contains("inside obstacles[0]"));
}

#[test]
fn quad_scenario_overlapping_starts() {
    let m = invalid(|s| s.mission.follower_starts[0] = [0.3, 0.0, 0.0]);
    assert!(
        m.starts_with(
            "mission.leader_start = [0, 0, 0] and mission.follower_starts[0] = [0.3, 0, 0] overlap"
        ),
        "{m}"
    );
    assert!(
        m.contains("metrics.vehicle_collision_distance = 0.5"),
        "{m}"
    );
    let m = invalid(|s| s.mission.follower_starts[1] = [-2.0, -2.4, 0.0]);
    assert!(
        m.starts_with("mission.follower_starts[0] = [-2, -2, 0] and mission.follower_starts[1]"),
        "{m}"
    );
    // 1 m apart: not a collision, but inside each other's shape T0 / k_v
    let m = invalid(|s| s.mission.follower_starts[0] = [1.0, 0.0, 0.0]);
    assert!(
        m.contains("mission.leader_start") && m.contains("mission.follower_starts[0]"),
        "{m}"
    );
    assert!(m.contains("inside the shape of the vehicle at"), "{m}");
    assert!(m.contains("infeasible"), "{m}");
    // a smaller neighbour shape admits the same starts
    let mut s = Scenario::default();
    s.mission.follower_starts[0] = [1.0, 0.0, 0.0];
    s.hybrid.vehicle_scale = 5.0;
    s.validate().unwrap();
    // and a larger collision distance rejects the defaults' 2.83 m spacing
    let m = invalid(|s| s.metrics.vehicle_collision_distance = 3.0);
    assert!(m.contains("overlap"), "{m}");
}

#[test]
fn quad_scenario_mismatched_follower_lists() {
    let m = parse_err("[mission]\nfollower_offsets = [[6.0, 1.0, 0.0]]\n");
    assert!(m.contains("follower_offsets"), "{m}");
    let m = parse_err("[tetrahedron]\nb = [0.0, 0.0, 0.0]\n");
    assert!(
        m.starts_with("tetrahedron.a has 4 rows and tetrahedron.b 3 entries"),
        "{m}"
    );
}
