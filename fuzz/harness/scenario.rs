//! The scenario reader's fuzz check: any text gives a validated scenario or an error (with a
//! location that can be shown), never a panic; a scenario's own TOML reads back to the same
//! scenario; the quantities the mission derives from it (sample counts, the abstraction, the
//! obstacles' polytopes and their vertices) compute without panicking.
//!
//! Shared by `fuzz/fuzz_targets/scenario.rs` and the corpus replay in `tests/fuzz_replay.rs`.

use runtime::mission::Scenario;

/// Check the scenario reader on `data`; panics (the fuzzer's finding) when an invariant fails.
pub fn run(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let sc = match Scenario::from_toml(text) {
        Err(e) => {
            let _ = e.located(text);
            return;
        }
        Ok(sc) => sc,
    };
    let written = sc.to_toml();
    match Scenario::from_toml(&written) {
        Ok(back) => assert!(
            back == sc,
            "the written scenario reads back differently:\n{written}"
        ),
        Err(e) => panic!("the written scenario does not read back: {e}\n{written}"),
    }
    let _ = (sc.samples_per_hybrid_step(), sc.mission_samples());
    let _ = sc.abstraction();
    let starts = sc.starts();
    for i in 0..sc.obstacles.len() {
        let p = sc.obstacles[i].position;
        if let Some(o) = sc.obstacle_polytope(i, &p) {
            let _ = o.vertex_centroid();
            let _ = o.contains(&p, 1e-9);
        }
        if let Some(s) = sc.safety_polytope(i, &p) {
            let _ = s.vertices();
            for q in &starts {
                let _ = s.max_face_value(q);
            }
        }
    }
    for q in &starts {
        let _ = sc.vehicle_polytope(q).vertices();
    }
}
