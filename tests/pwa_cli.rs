//! `hysc pwa` end to end: the two regions of pwa_bm99 in text (snapshot) and JSON (the keys
//! of cli.md), the plot, `--param`, and bad input (exit codes, messages, no file written).

mod common;
use common::{hysc, model, run};

use std::path::PathBuf;

fn tmpdir(name: &str) -> PathBuf {
    common::tmpdir("pwa-cli", name)
}

#[test]
fn bm99_text_lists_two_regions() {
    let (code, out, err) = run(hysc().arg("pwa").arg(model("pwa_bm99.hys")));
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with("PWA form of SYSTEM pwa_bm99: 2 regions (2 of 2 combinations"),
        "{out}"
    );
    insta::assert_snapshot!("pwa_bm99_text", out);
}

#[test]
fn bm99_json_has_the_cli_keys() {
    let dir = tmpdir("json");
    let out = dir.join("bm99.json");
    let (code, stdout, err) = run(hysc()
        .arg("pwa")
        .arg(model("pwa_bm99.hys"))
        .args(["--format", "json", "-o"])
        .arg(&out));
    assert_eq!(code, 0, "{err}");
    assert!(stdout.is_empty());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["examined"], 2);
    assert_eq!(v["combinations"], 2);
    assert_eq!(v["well_posed"], true);
    assert_eq!(v["binaries"], serde_json::json!(["d"]));
    let regions = v["regions"].as_array().unwrap();
    assert_eq!(regions.len(), 2);
    for (k, r) in regions.iter().enumerate() {
        for key in ["d", "H", "K", "A", "B", "f", "C", "D", "g"] {
            assert!(!r[key].is_null(), "region {k} lacks {key}");
        }
        assert_eq!(r["d"], serde_json::json!([k]));
        assert_eq!(r["H"][0].as_array().unwrap().len(), 3, "H over [x; u]");
        assert_eq!(r["A"].as_array().unwrap().len(), 2);
        assert_eq!(r["B"][1], serde_json::json!([1]));
        // region k is d = k: x1 <= -1e-6, or x1 >= 0
        let h = r["H"].as_array().unwrap();
        let kv = r["K"].as_array().unwrap();
        let threshold = h
            .iter()
            .zip(kv)
            .find(|(row, _)| row[0].as_f64() == Some(if k == 0 { 1.0 } else { -1.0 }))
            .map(|(_, b)| b.as_f64().unwrap())
            .unwrap();
        assert_eq!(threshold, if k == 0 { -1e-6 } else { 0.0 });
    }
}

#[test]
fn plot_writes_an_svg_and_says_what_is_fixed() {
    let dir = tmpdir("plot");
    let svg = dir.join("bm99.svg");
    let (code, _, err) = run(hysc()
        .arg("pwa")
        .arg(model("pwa_bm99.hys"))
        .arg("--plot")
        .arg(&svg)
        .args(["--axes", "x(1),x(2)"]));
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("fixed: u = 0 (default)"), "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    assert!(text.contains("d = 0") && text.contains("d = 1"));
    assert_eq!(
        text.matches("<polygon").count(),
        2,
        "one polygon per region"
    );
    // an axis and --fix by name, with the slice at u = 1
    let (code, _, err) = run(hysc()
        .arg("pwa")
        .arg(model("pwa_bm99.hys"))
        .arg("--plot")
        .arg(&svg)
        .args(["--axes", "x(2),u", "--fix", "x(1)=2"]));
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("fixed: x(1) = 2"), "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(
        text.matches("<polygon").count(),
        1,
        "x(1) = 2 lies in one region"
    );
}

#[test]
fn bad_input_exits_with_a_message_and_writes_nothing() {
    let dir = tmpdir("bad");
    let svg = dir.join("never.svg");
    let out = dir.join("never.json");
    let cases: [(&[&str], &str); 6] = [
        (&["--axes", "x(1),q"], "`q` is not a state or input"),
        (&["--axes", "x(1)"], "expected two names"),
        (&["--axes", "x(1),x(1)"], "must differ"),
        (
            &["--axes", "x(1),x(2)", "--fix", "u=7"],
            "outside its bounds",
        ),
        (
            &["--axes", "x(1),x(2)", "--fix", "u"],
            "expected NAME=VALUE",
        ),
        (&["--axes", "x(1),x(2)", "--fix", "x(1)=0"], "is on an axis"),
    ];
    for (args, want) in cases {
        let (code, stdout, err) = run(hysc()
            .arg("pwa")
            .arg(model("pwa_bm99.hys"))
            .arg("-o")
            .arg(&out)
            .arg("--plot")
            .arg(&svg)
            .args(args));
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(stdout.is_empty());
        assert!(!svg.exists() && !out.exists(), "{args:?} wrote a file");
    }
    // a model that does not compile: located diagnostics, exit 1
    let bad = dir.join("bad.hys");
    std::fs::write(&bad, "SYSTEM b { INTERFACE { STATE { REAL x [0, 1]; } } IMPLEMENTATION { CONTINUOUS { x = y; } } }").unwrap();
    let (code, _, err) = run(hysc().arg("pwa").arg(&bad));
    assert_eq!(code, 1);
    assert!(err.contains("bad.hys:1:"), "{err}");
    // the region limit
    let (code, _, err) = run(hysc()
        .arg("pwa")
        .arg(model("heater.hys"))
        .args(["--max-regions", "2"]));
    assert_eq!(code, 1);
    assert!(err.contains("more than 2 regions"), "{err}");
    // --plot needs --axes (clap: exit 2)
    let (code, _, _) = run(hysc()
        .arg("pwa")
        .arg(model("pwa_bm99.hys"))
        .arg("--plot")
        .arg(&svg));
    assert_eq!(code, 2);
    assert!(!svg.exists());
}

#[test]
fn symbolic_parameters_come_from_param() {
    let (code, _, err) = run(hysc().arg("pwa").arg(model("dc_motor_sat.hys")));
    assert_eq!(code, 1, "{err}");
    let (code, out, err) = run(hysc()
        .arg("pwa")
        .arg(model("dc_motor_sat.hys"))
        .args(["--params"])
        .arg(model("params/dc_motor_sat.toml")));
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("9 regions"), "{out}");
    let (code, out, err) = run(hysc()
        .arg("pwa")
        .arg(model("dc_motor_sat.hys"))
        .args(["--param", "Ts=0.1"]));
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("well posed"), "{out}");
}
