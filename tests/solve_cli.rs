//! `hysc solve` end to end: the JSON contract of cli.md, the optimum of a small MIQP whose
//! answer is derived by hand in the file's comment, and a located error for a malformed file.

mod common;
use common::hysc;

#[test]
fn solve_json_contract_and_optimum() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/models/lp/small.lp");
    let out = hysc().args(["solve", file, "--json"]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    for k in [
        "status",
        "objective",
        "gap",
        "nodes",
        "qp_solves",
        "solve_time_s",
    ] {
        assert!(keys.contains(&k), "missing {k} in {v}");
    }
    assert_eq!(v["status"], "optimal");
    // b1 = 0, b2 = 1, x = -1/2: -2 - 1/2 + 1/4.
    let obj = v["objective"].as_f64().unwrap();
    assert!((obj + 2.25).abs() < 1e-6, "objective {obj}");
}

#[test]
fn malformed_lp_names_the_line() {
    let dir = std::env::temp_dir().join(format!("hysc-solve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.lp");
    std::fs::write(&file, "Minimize\n obj: x +\nSubject To\n c: x >= 1\nEnd\n").unwrap();
    let out = hysc()
        .args(["solve", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.lp:3"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
