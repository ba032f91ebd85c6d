//! `hysc identify` and `hysc step` end to end: output contract, exit codes, --write.

mod common;
use common::hysc;

use std::path::PathBuf;

fn tmpdir(name: &str) -> PathBuf {
    common::tmpdir("quad-cli", name)
}

/// The reference scenario with a short identification experiment.
fn short_scenario(dir: &std::path::Path) -> PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/formation.toml"
    ))
    .unwrap();
    let text = text.replace("steps = 100", "steps = 25");
    assert!(text.contains("steps = 25"));
    let p = dir.join("short.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn quad_cli_identify_json_contract_and_write() {
    let dir = tmpdir("identify");
    let sc = short_scenario(&dir);
    let out = hysc()
        .arg("identify")
        .arg(&sc)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let obj = v.as_object().unwrap();
    assert_eq!(obj.len(), 3);
    for axis in ["x", "y", "z"] {
        let a = obj[axis].as_object().unwrap();
        assert_eq!(a.len(), 3);
        for k in ["alpha", "beta", "rmse"] {
            assert!(a[k].as_f64().unwrap().is_finite());
        }
        let sum = a["alpha"].as_f64().unwrap() + a["beta"].as_f64().unwrap();
        assert!((sum - 1.0).abs() < 0.05, "{axis}: alpha + beta = {sum}");
    }
    // --write keeps the file and adds the table with the same numbers
    let before = std::fs::read_to_string(&sc).unwrap();
    let out = hysc()
        .arg("identify")
        .arg(&sc)
        .args(["--json", "--write"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let after = std::fs::read_to_string(&sc).unwrap();
    assert!(after.starts_with(&before));
    let parsed: toml::Value = toml::from_str(&after).unwrap();
    let x = &parsed["identified"]["x"];
    assert_eq!(
        x["alpha"].as_float().unwrap(),
        v["x"]["alpha"].as_f64().unwrap()
    );
    // human output names the paper's values beside the fit
    let out = hysc().arg("identify").arg(&sc).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("0.600 / 0.400"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn quad_cli_errors_have_exit_codes() {
    let dir = tmpdir("errors");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[lower]\nhorizon = \"twenty\"\n").unwrap();
    let out = hysc().arg("identify").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("bad.toml:2:"), "{err}");
    assert!(!err.contains("panicked"));
    // an error without a line (a check of the values) is `FILE: message`
    let far = dir.join("far.toml");
    std::fs::write(&far, "[mission]\ntarget = [500.0, 1.0, 2.0]\n").unwrap();
    let out = hysc().arg("identify").arg(&far).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("far.toml: mission.target = [500, 1, 2]"),
        "{err}"
    );
    let out = hysc()
        .arg("identify")
        .arg(dir.join("missing.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let out = hysc().args(["identify"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = hysc()
        .arg("step")
        .arg(&bad)
        .args(["--start", "1,2"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn quad_cli_step_writes_figure_and_csv() {
    let dir = tmpdir("step");
    let sc = concat!(env!("CARGO_MANIFEST_DIR"), "/models/formation.toml");
    let out = hysc()
        .args([
            "step",
            sc,
            "--axis",
            "y",
            "--size",
            "-1",
            "--duration",
            "10",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(dir.join("step_y.svg")).unwrap();
    assert!(svg.contains("time t [s]") && svg.contains("motor voltage [V]"));
    let csv = std::fs::read_to_string(dir.join("step_y.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 140);
    assert!(lines[0].starts_with("t,x,y,z,theta,phi,psi,xd,yd,zd,V1,V2,V3,V4"));
    let last: Vec<&str> = lines[140].split(',').collect();
    let y: f64 = last[2].parse().unwrap();
    assert!((y + 1.0).abs() < 0.02, "y after 10 s: {y}");
    let _ = std::fs::remove_dir_all(&dir);
}
