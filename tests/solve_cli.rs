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
    assert!(
        err.starts_with(
            "error: expected a term (number or variable), found section 'Subject To'\n"
        ),
        "{err}"
    );
    assert!(err.contains("bad.lp:3:1"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A malformed LP file is rendered like a `.hys` diagnostic: the message, `FILE:LINE:COL`, the
/// line with the token underlined; exit 1. An infinite coefficient is such an error too.
#[test]
fn malformed_lp_is_rendered_at_the_token() {
    let dir = common::tmpdir("solve", "render");
    for (text, want) in [
        (
            "Minimize\n obj: x\nSubject To\n c: x + y 3\nEnd\n",
            [
                "error: expected '+', '-' or a relation, found number 3",
                "bad.lp:4:11",
                "4 │  c: x + y 3",
                "  │           ^",
            ],
        ),
        (
            "Minimize\n obj: 1e400 x\nSubject To\n c: x >= 1\nEnd\n",
            [
                "error: the coefficient of 'x' is not a finite number",
                "bad.lp:2:7",
                "2 │  obj: 1e400 x",
                "  │       ^^^^^",
            ],
        ),
    ] {
        let file = dir.join("bad.lp");
        std::fs::write(&file, text).unwrap();
        let out = hysc()
            .args(["solve", file.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1));
        assert!(out.stdout.is_empty());
        let err = String::from_utf8_lossy(&out.stderr);
        for w in want {
            assert!(err.contains(w), "wanted {w:?} in\n{err}");
        }
    }
}
