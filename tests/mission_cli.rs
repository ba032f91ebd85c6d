//! `hysc simulate` and `hysc compare` end to end on a shortened reference mission: the files
//! and keys of ../shared/spec/cli.md, the summary's outcome, exit codes on bad input.

mod common;
use common::hysc;

use std::path::{Path, PathBuf};

fn tmpdir(name: &str) -> PathBuf {
    common::tmpdir("mission-cli", name)
}

fn scenario() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/formation.toml"
    ))
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

const SUMMARY_KEYS: [&str; 17] = [
    "planner",
    "duration_s",
    "J_tt",
    "J_fpt",
    "J_u",
    "collisions",
    "min_obstacle_distance_m",
    "min_vehicle_distance_m",
    "leader_final_error_m",
    "time_to_target_s",
    "hybrid_solve_ms",
    "lmpc_solve_us",
    "hybrid_fallbacks",
    "wall_time_s",
    "between_samples",
    "max_penetration_m",
    "faults",
];

#[test]
fn mission_cli_simulate_writes_the_contract() {
    let dir = tmpdir("sim");
    let out = dir.join("run");
    let dump = dir.join("lp");
    let o = hysc()
        .args(["simulate"])
        .arg(scenario())
        .args(["--duration", "30", "--out"])
        .arg(&out)
        .arg("--dump-miqp")
        .arg(&dump)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = json(&out.join("summary.json"));
    for k in SUMMARY_KEYS {
        assert!(s.get(k).is_some(), "summary.json lacks {k}: {s}");
    }
    for k in ["median", "p95", "max"] {
        assert!(s["hybrid_solve_ms"][k].as_f64().unwrap() > 0.0);
        assert!(s["lmpc_solve_us"][k].as_f64().unwrap() > 0.0);
    }
    assert_eq!(s["planner"], "decentralized");
    assert_eq!(s["duration_s"].as_f64().unwrap().round(), 30.0);
    assert_eq!(s["collisions"], 0);
    assert_eq!(s["max_penetration_m"].as_f64().unwrap(), 0.0);
    assert_eq!(s["between_samples"], true);
    assert!(s["min_obstacle_distance_m"].as_f64().unwrap() > 0.0);
    assert!(
        s["faults"].as_object().unwrap().is_empty(),
        "{}",
        s["faults"]
    );
    // the leader is on its way: closer to the target than at the start (about 50.8 m)
    assert!(s["leader_final_error_m"].as_f64().unwrap() < 30.0, "{s}");
    // trajectories: a header and one row per sample 0..=420
    let csv = std::fs::read_to_string(out.join("trajectories.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(head[0], "t");
    for c in [
        "v1_x",
        "v3_z",
        "v2_x_ref",
        "v3_V4",
        "v1_hyb_status",
        "v2_hyb_nodes",
        "v3_hyb_ms",
    ] {
        assert!(head.contains(&c), "column {c} missing");
    }
    assert_eq!(head.len(), 1 + 3 * (12 + 3 + 4 + 3));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 421);
    assert!(rows[0].contains(",optimal,"), "{}", rows[0]);
    for f in [
        "trajectories_3d.svg",
        "top_view.svg",
        "positions.svg",
        "voltages.svg",
    ] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(svg.contains("<svg"), "{f}");
    }
    // one LP file per posed MIQP: 20 hybrid steps, followers from 3 s and 6 s
    let n = std::fs::read_dir(&dump).unwrap().count();
    assert_eq!(n, 20 + 18 + 16);
    // no temporary files left behind
    for d in [&out, &dump] {
        for e in std::fs::read_dir(d).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.starts_with('.'), "{name}");
        }
    }
}

#[test]
fn mission_cli_compare_lists_three_planners_and_the_table() {
    let dir = tmpdir("cmp");
    let o = hysc()
        .arg("compare")
        .arg(scenario())
        .args(["--duration", "3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let list = json(&dir.join("compare.json"));
    let planners: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["planner"].as_str().unwrap())
        .collect();
    assert_eq!(planners, ["decentralized", "centralized", "potential"]);
    let between = json(&dir.join("between_samples.json"));
    let flags: Vec<bool> = between
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["between_samples"].as_bool().unwrap())
        .collect();
    assert_eq!(flags, [false, true]);
    assert!(stdout.contains("Table 3"), "{stdout}");
    assert!(
        stdout.contains("+210.00"),
        "the paper's figures are printed: {stdout}"
    );
    assert!(stdout.contains("deepest penetration"), "{stdout}");
}

#[test]
fn mission_cli_bad_scenarios_and_arguments() {
    let dir = tmpdir("bad");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[mission]\ntarget = []\n").unwrap();
    let o = hysc()
        .arg("simulate")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("mission.target"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.join("o").join("summary.json").exists());
    std::fs::write(&bad, "[mission]\nleader_start = [7.0, 5.0, 0.5]\n").unwrap();
    let o = hysc().arg("simulate").arg(&bad).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("leader_start") && err.contains("obstacles[0]"),
        "{err}"
    );
    let o = hysc()
        .arg("simulate")
        .arg(scenario())
        .args(["--planner", "magic"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let o = hysc()
        .arg("simulate")
        .arg(scenario())
        .args(["--duration", "-3"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[cfg(feature = "bus")]
/// The reference scenario with its model paths absolute and a solve time limit no solve meets,
/// so that a run does not depend on the machine's load (a time limit is wall clock).
fn deterministic_scenario(dir: &Path) -> PathBuf {
    let models = scenario().parent().unwrap().to_path_buf();
    let text = std::fs::read_to_string(scenario()).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("vehicle_model = \"") {
            let name = rest.split('"').next().unwrap();
            out += &format!("vehicle_model = {:?}\n", models.join(name));
        } else if let Some(rest) = line.strip_prefix("formation_model = \"") {
            let name = rest.split('"').next().unwrap();
            out += &format!("formation_model = {:?}\n", models.join(name));
        } else if line.starts_with("# time_limit") {
            out += "time_limit = 1000.0\n";
        } else {
            out += line;
            out.push('\n');
        }
    }
    let p = dir.join("formation.toml");
    std::fs::write(&p, out).unwrap();
    p
}

#[cfg(feature = "bus")]
/// Every cell of two `trajectories.csv` equal: numbers to 1e-9, the rest as text; the hybrid
/// solve times (wall clock) are skipped.
fn assert_same_trajectories(a: &Path, b: &Path) {
    let (a, b) = (
        std::fs::read_to_string(a).unwrap(),
        std::fs::read_to_string(b).unwrap(),
    );
    let (mut la, mut lb) = (a.lines(), b.lines());
    let head = la.next().unwrap();
    assert_eq!(Some(head), lb.next());
    let names: Vec<&str> = head.split(',').collect();
    let (mut rows, mut worst) = (0, 0.0f64);
    for (ra, rb) in la.zip(&mut lb) {
        for ((x, y), name) in ra.split(',').zip(rb.split(',')).zip(&names) {
            if name.ends_with("_hyb_ms") {
                continue;
            }
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) => {
                    worst = worst.max((x - y).abs());
                    assert!((x - y).abs() <= 1e-9, "row {rows} {name}: {x} vs {y}");
                }
                _ => assert_eq!(x, y, "row {rows} {name}"),
            }
        }
        rows += 1;
    }
    assert!(lb.next().is_none(), "the runs have different lengths");
    assert!(rows > 50, "only {rows} rows");
    eprintln!("{rows} rows, largest difference {worst:e}");
}

#[cfg(feature = "bus")]
#[test]
fn mission_cli_formation_in_lockstep_equals_simulate() {
    let dir = tmpdir("lockstep");
    let sc = deterministic_scenario(&dir);
    // 7 s: every vehicle has taken off and planned at least once (followers at 2.5 s and 5 s)
    let (one, many) = (dir.join("simulate"), dir.join("formation"));
    let o = hysc()
        .arg("simulate")
        .arg(&sc)
        .args(["--duration", "7", "--out"])
        .arg(&one)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = hysc()
        .arg("formation")
        .arg(&sc)
        .args([
            "--bus",
            "zenoh",
            "--clock",
            "lockstep",
            "--duration",
            "7",
            "--out",
        ])
        .arg(&many)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("bus (lockstep)"), "{stdout}");
    assert_same_trajectories(
        &one.join("trajectories.csv"),
        &many.join("trajectories.csv"),
    );
    let (s1, s2) = (
        json(&one.join("summary.json")),
        json(&many.join("summary.json")),
    );
    for k in [
        "J_tt",
        "J_fpt",
        "J_u",
        "leader_final_error_m",
        "min_vehicle_distance_m",
    ] {
        let (a, b) = (s1[k].as_f64().unwrap(), s2[k].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-9, "{k}: {a} vs {b}");
    }
    assert_eq!(s1["hybrid_solves"], s2["hybrid_solves"]);
    assert_eq!(s2["bus"]["deadline_misses"], 0);
    assert!(s2["bus"]["command_latency_ms"]["median"].as_f64().unwrap() > 0.0);
}

#[cfg(feature = "bus")]
#[test]
fn mission_cli_formation_in_real_time_survives_a_killed_vehicle() {
    let dir = tmpdir("realtime");
    let out = dir.join("run");
    // vehicle 3 dies 3 s into the run and comes back 1 s later; vehicle 2 drops a tenth of its
    // commands and is silent to its neighbours for 1 s
    let o = hysc()
        .arg("formation")
        .arg(scenario())
        .args(["--bus", "zenoh", "--clock", "realtime", "--duration", "10"])
        .args(["--test-kill", "3:3:1"])
        .args(["--test-fly-arg", "2:--test-drop=0.1"])
        .args(["--test-fly-arg", "2:--test-silent=4:1"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(stderr.contains("killed vehicle 3"), "{stderr}");
    let s = json(&out.join("summary.json"));
    assert_eq!(s["duration_s"].as_f64().unwrap().round(), 10.0);
    assert_eq!(s["bus"]["clock"], "realtime");
    let f = &s["faults"];
    assert!(f["vehicle_restart"].as_u64().unwrap_or(0) >= 1, "{f}");
    assert!(f["deadline_miss"].as_u64().unwrap_or(0) >= 1, "{f}");
    assert!(f["neighbour_silent"].as_u64().unwrap_or(0) >= 1, "{f}");
    let events = s["bus_events"].as_array().unwrap();
    let of = |v: u64, what: &str| {
        events
            .iter()
            .any(|e| e["vehicle"] == v && e["event"].as_str().unwrap().contains(what))
    };
    assert!(of(3, "missed the deadline"), "{events:?}");
    assert!(of(3, "restarted"), "{events:?}");
    assert!(of(3, "answered again"), "{events:?}");
    assert!(of(1, "vehicle 2 silent"), "{events:?}");
    // every sample of every vehicle is in the trajectories, whatever the bus did
    let csv = std::fs::read_to_string(out.join("trajectories.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 141);
}

/// A short sweep: two random missions on two threads, `sweep.json` with one entry per seed, and
/// the second replayed alone gives the same outcome.
#[test]
fn mission_cli_sweep_writes_one_entry_per_seed_and_replays() {
    let dir = tmpdir("sweep");
    // a time limit a debug build never reaches, so that the outcome does not depend on timing
    let text = std::fs::read_to_string(scenario())
        .unwrap()
        .replace("# time_limit = 1.5", "time_limit = 600.0")
        .replace("vehicle_model = \"uav_vehicle.hys\"", "")
        .replace("formation_model = \"uav_formation.hys\"", "");
    let sc = dir.join("sweep.toml");
    std::fs::write(&sc, text).unwrap();
    let run = |args: &[&str], out: &Path| {
        let o = hysc()
            .arg("sweep")
            .arg(&sc)
            .args(args)
            .args(["--duration", "3", "--out"])
            .arg(out)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            o.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        (stdout, json(&out.join("sweep.json")))
    };
    let (stdout, all) = run(
        &["--count", "2", "--seed", "7", "--jobs", "2"],
        &dir.join("a"),
    );
    assert!(stdout.contains("| between samples |"), "{stdout}");
    let all = all.as_array().unwrap().clone();
    assert_eq!(all.len(), 2);
    for (e, seed) in all.iter().zip([7, 8]) {
        assert_eq!(e["seed"], seed);
        for k in [
            "collisions",
            "no_safe_plan",
            "hybrid_fallbacks",
            "time_to_target_s",
        ] {
            assert!(e.get(k).is_some(), "{k}: {e}");
        }
        for k in ["median", "p95", "max"] {
            assert!(e["hybrid_solve_ms"][k].as_f64().unwrap() > 0.0, "{e}");
        }
    }
    let (_, one) = run(&["--count", "1", "--seed", "8"], &dir.join("b"));
    let one = &one.as_array().unwrap()[0];
    for k in [
        "seed",
        "collisions",
        "no_safe_plan",
        "hybrid_fallbacks",
        "time_to_target_s",
        "max_penetration_m",
        "min_obstacle_distance_m",
    ] {
        assert_eq!(one[k], all[1][k], "{k}");
    }
    // bad arguments are exit 2
    let o = hysc()
        .arg("sweep")
        .arg(&sc)
        .args(["--count", "0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
