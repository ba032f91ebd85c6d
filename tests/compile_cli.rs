//! `hysc compile` and `hysc check` end to end: exit codes, output contract, atomic output,
//! parameters from the command line and from TOML.

mod common;
use common::{hysc, model, run};

use std::path::PathBuf;

fn tmpdir(name: &str) -> PathBuf {
    common::tmpdir("compile-cli", name)
}

const BAD: &str = "SYSTEM bad {
  INTERFACE { STATE { REAL x [-1, 1]; } INPUT { REAL u [-1, 1]; } }
  IMPLEMENTATION { CONTINUOUS { x = x*u + q; } }
}
";

const SYMBOLIC: &str = "SYSTEM sym {
  INTERFACE {
    STATE { REAL x [-10, 10]; }
    INPUT { REAL u [-1, 1]; }
    PARAMETER { REAL a, b; }
  }
  IMPLEMENTATION {
    AUX { BOOL d; REAL z; }
    AD { d = x <= b; }
    DA { z = { IF d THEN a*x ELSE u }; }
    CONTINUOUS { x = z; }
  }
}
";

#[test]
fn compile_json_to_file_and_stdout() {
    let dir = tmpdir("json");
    let out = dir.join("heater.json");
    let (code, stdout, stderr) = run(hysc()
        .arg("compile")
        .arg(model("heater.hys"))
        .arg("-o")
        .arg(&out));
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.is_empty());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    for key in [
        "name", "nx", "nu", "ny", "nd", "nz", "ne", "A", "B1", "E5", "names", "rows",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["nx"], 2);
    // No temporary file left beside the output.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    // Standard output without -o gives the same document.
    let (code, stdout, _) = run(hysc().arg("compile").arg(model("heater.hys")));
    assert_eq!(code, 0);
    let w: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v, w);
}

#[test]
fn compile_text_and_matlab_formats() {
    let (code, stdout, _) = run(hysc()
        .args(["compile", "--format", "text"])
        .arg(model("heater.hys")));
    assert_eq!(code, 0);
    assert!(stdout.contains("MLD of SYSTEM heater"), "{stdout}");
    let (code, stdout, _) = run(hysc()
        .args(["compile", "--format", "m"])
        .arg(model("heater.hys")));
    assert_eq!(code, 0);
    assert!(stdout.contains("S."), "{stdout}");
}

#[test]
fn closed_stdout_ends_quietly() {
    // the reader goes away before the command writes (`hysc compile F | head -0`)
    let mut child = hysc()
        .args(["compile", "--format", "text"])
        .arg(model("uav_vehicle.hys"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{err}");
    assert!(err.is_empty(), "{err}");
}

#[test]
fn compile_errors_exit_1_and_leave_no_file() {
    let dir = tmpdir("bad");
    let src = dir.join("bad.hys");
    std::fs::write(&src, BAD).unwrap();
    let out = dir.join("bad.json");
    let (code, stdout, stderr) = run(hysc().arg("compile").arg(&src).arg("-o").arg(&out));
    assert_eq!(code, 1, "{stderr}");
    assert!(stdout.is_empty());
    assert!(!out.exists());
    // Every problem at once, located.
    assert!(stderr.contains("`x*u` is not affine"), "{stderr}");
    assert!(stderr.contains("`q` is not declared"), "{stderr}");
    assert!(stderr.contains("bad.hys:3:"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    // An existing output is not replaced by a failed compile.
    std::fs::write(&out, "old").unwrap();
    let (code, _, _) = run(hysc().arg("compile").arg(&src).arg("-o").arg(&out));
    assert_eq!(code, 1);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old");
}

#[test]
fn symbolic_parameters_from_args_and_toml() {
    let dir = tmpdir("sym");
    let src = dir.join("sym.hys");
    std::fs::write(&src, SYMBOLIC).unwrap();
    let (code, _, stderr) = run(hysc().arg("compile").arg(&src));
    assert_eq!(code, 1);
    assert!(
        stderr.contains("symbolic parameters without a value: `a`, `b`"),
        "{stderr}"
    );
    let (code, stdout, stderr) = run(hysc()
        .arg("compile")
        .arg(&src)
        .args(["--param", "a=0.5", "--param", "b=1"]));
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let toml = dir.join("p.toml");
    std::fs::write(&toml, "name = \"run\"\n[params]\na = 0.5\nb = 1\n").unwrap();
    let (code, stdout2, stderr) = run(hysc().arg("compile").arg(&src).arg("--params").arg(&toml));
    assert_eq!(code, 0, "{stderr}");
    let w: serde_json::Value = serde_json::from_str(&stdout2).unwrap();
    assert_eq!(v, w);
    // --param wins over the file.
    let (code, stdout3, _) = run(hysc()
        .arg("compile")
        .arg(&src)
        .arg("--params")
        .arg(&toml)
        .args(["--param", "a=0.25"]));
    assert_eq!(code, 0);
    assert_ne!(stdout3, stdout2);
    // A malformed --param is a bad argument.
    let (code, _, stderr) = run(hysc().arg("compile").arg(&src).args(["--param", "a"]));
    assert_eq!(code, 2, "{stderr}");
    // The check passes with the values.
    let (code, stdout, stderr) = run(hysc().arg("check").arg(&src).args([
        "--param",
        "a=0.5",
        "--param",
        "b=1",
        "--samples",
        "50",
    ]));
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        stdout
            .trim_end()
            .lines()
            .last()
            .unwrap()
            .starts_with("check: PASS"),
        "{stdout}"
    );
}

#[test]
fn check_pass_and_fail_exit_codes() {
    let (code, stdout, stderr) =
        run(hysc()
            .arg("check")
            .arg(model("heater.hys"))
            .args(["--samples", "40", "--seed", "7"]));
    assert_eq!(code, 0, "{stdout}{stderr}");
    let last = stdout.trim_end().lines().last().unwrap().to_string();
    assert!(last.starts_with("check: PASS"), "{stdout}");
    assert!(last.contains("40 uniform"), "{last}");
    // Definitions in a cycle with two solutions at u = 0: not well posed, the check fails.
    let dir = tmpdir("cycle");
    let src = dir.join("cycle.hys");
    std::fs::write(
        &src,
        "SYSTEM cyc {
  INTERFACE { STATE { REAL x [-1, 1]; } INPUT { BOOL u; } }
  IMPLEMENTATION {
    AUX { BOOL a, b; }
    LOGIC { a = b | u; b = a; }
    CONTINUOUS { x = 0.5*x; }
  }
}
",
    )
    .unwrap();
    let (code, stdout, stderr) = run(hysc().arg("check").arg(&src));
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(
        stdout
            .trim_end()
            .lines()
            .last()
            .unwrap()
            .starts_with("check: FAIL"),
        "{stdout}"
    );
    // Bad arguments exit 2.
    let (code, _, _) = run(hysc()
        .arg("check")
        .arg(model("heater.hys"))
        .args(["--samples", "many"]));
    assert_eq!(code, 2);
    let (code, _, _) = run(hysc()
        .arg("compile")
        .arg(model("heater.hys"))
        .args(["--format", "xml"]));
    assert_eq!(code, 2);
    // A missing file is a user error.
    let (code, _, stderr) = run(hysc().arg("check").arg(dir.join("nope.hys")));
    assert_eq!(code, 1, "{stderr}");
}

/// Generated models hold long sums: a 5,000-term sum is a 5,000-deep tree that must compile.
#[test]
fn long_sum_compiles() {
    let terms = vec!["x"; 5_000].join(" + ");
    let src = format!(
        "SYSTEM longsum {{ INTERFACE {{ STATE {{ REAL x [-1, 1]; }} OUTPUT {{ REAL y; }} }}\n\
         IMPLEMENTATION {{ CONTINUOUS {{ x = 0.0001 * ({terms}); }} OUTPUT {{ y = x; }} }} }}\n"
    );
    let dir = std::env::temp_dir().join(format!("hysc-longsum-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("longsum.hys");
    std::fs::write(&file, src).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hysc"))
        .args(["compile", file.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mld: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let a = mld["A"][0][0].as_f64().unwrap();
    assert!((a - 0.5).abs() < 1e-9, "A = {a}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `(REAL c)` of a compound Boolean expression compiles (through an added LOGIC-defined
/// binary) and the MLD passes `check` against the model's meaning.
#[test]
fn compound_cast_passes_check() {
    let src = "SYSTEM castdemo {
  INTERFACE {
    STATE { REAL x [-5, 5]; }
    INPUT { REAL u [-1, 1]; BOOL a, b; }
    OUTPUT { REAL y; }
  }
  IMPLEMENTATION {
    AUX { BOOL d; }
    AD { d = x >= 0; }
    CONTINUOUS { x = 0.5*x + u + 2*(REAL (d & a | ~b)); }
    OUTPUT { y = x - (REAL (a <-> b)); }
  }
}
";
    let dir = std::env::temp_dir().join(format!("hysc-cast-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("castdemo.hys");
    std::fs::write(&file, src).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hysc"))
        .args(["check", file.to_str().unwrap(), "--samples", "100"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("check: PASS"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `nd`, `nxr`, `nxb` and `nx` of a JSON export.
fn dims(json: &str) -> [u64; 4] {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    ["nd", "nxr", "nxb", "nx"].map(|k| v[k].as_u64().unwrap())
}

#[test]
fn vector_parameters_from_args_and_toml() {
    let uav = model("uav_vehicle.hys");
    let k6 = "[0.5; 0.4545; 0.3125; 0.4074; 0.5; 0.5]";
    let k7 = "[0.5; 0.4545; 0.3125; 0.4074; 0.5; 0.5; 0.5]";
    let (code, out6, stderr) = run(hysc()
        .arg("compile")
        .arg(&uav)
        .args(["--param", "M=6", "--param", &format!("k={k6}")])
        .args(["--format", "json"]));
    assert_eq!(code, 0, "{stderr}");
    let (code, out7, stderr) = run(hysc()
        .arg("compile")
        .arg(&uav)
        .args(["--param", "M=7", "--param", &format!("k={k7}")])
        .args(["--format", "json"]));
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("--param k=[0.5; 0.4545; 0.3125; 0.4074; 0.5; 0.5; 0.5] overrides"),
        "{stderr}"
    );
    // One more obstacle: NF = 4 more of d(M, NF), of the states C(M, NF) and dprev(M, NF).
    let [nd6, nxr6, nxb6, nx6] = dims(&out6);
    assert_eq!(dims(&out7), [nd6 + 4, nxr6 + 4, nxb6 + 4, nx6 + 8]);
    // The same from a scenario file: a TOML array is a column.
    let dir = tmpdir("vec");
    let toml = dir.join("scenario.toml");
    std::fs::write(
        &toml,
        "name = \"seven\"\nobstacles = [1, 2]\n[params]\nM = 7\nk = [0.5, 0.4545, 0.3125, 0.4074, 0.5, 0.5, 0.5]\n",
    )
    .unwrap();
    let (code, out, stderr) = run(hysc().arg("compile").arg(&uav).arg("--params").arg(&toml));
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(out, out7);
    // A matrix literal; a ragged one is a bad argument.
    let (code, _, stderr) = run(hysc()
        .arg("compile")
        .arg(&uav)
        .args(["--param", "A_obs=[0,0,-1; 0,-3,1; -3,0,1; 1 1 0.5]"]));
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("--param A_obs=[0, 0, -1; 0, -3, 1; -3, 0, 1; 1, 1, 0.5] overrides"),
        "{stderr}"
    );
    let (code, _, stderr) = run(hysc()
        .arg("compile")
        .arg(&uav)
        .args(["--param", "A_obs=[0,0,-1; 0,-3,1; -3,0]"]));
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("the value of `A_obs`: row 3 has 2 entries but row 1 has 3"),
        "{stderr}"
    );
    let (code, _, stderr) = run(hysc()
        .arg("compile")
        .arg(&uav)
        .args(["--param", "k=[0.5; x]"]));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("`x` is not a number"), "{stderr}");
    // A BOOL parameter is a scalar.
    let (code, _, stderr) = run(hysc()
        .arg("compile")
        .arg(&uav)
        .args(["--param", "between=[1 0]"]));
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("BOOL parameter `between` is given a value of 1x2"),
        "{stderr}"
    );
    // The check runs on the larger model too.
    let (code, stdout, stderr) = run(hysc()
        .arg("check")
        .arg(&uav)
        .arg("--params")
        .arg(&toml)
        .args(["--samples", "20"]));
    assert_eq!(code, 0, "{stdout}{stderr}");
}

#[test]
fn m_layouts() {
    let m = model("car_gears.hys");
    let (code, b5, err) = run(hysc().arg("compile").arg(&m).args(["--format", "m"]));
    assert_eq!(code, 0, "{err}");
    assert!(b5.contains("S.B5 = ") && !b5.contains("_const"));
    let (code, h2, err) =
        run(hysc()
            .arg("compile")
            .arg(&m)
            .args(["--format", "m", "--m-layout", "hysdel2"]));
    assert_eq!(code, 0, "{err}");
    assert!(!h2.contains("S.B5") && !h2.contains("S.D5") && h2.contains("S.E5 = "));
    assert!(h2.contains("'_const'"), "the constants' input is named");
    assert!(
        h2.contains("S.nu = 9;") && h2.contains("S.nur = 3;"),
        "{h2}"
    );
    let (code, _, _) = run(hysc().arg("compile").arg(&m).args(["--m-layout", "b6"]));
    assert_eq!(code, 2);
}

/// `hysc check --format json`, and a sample the tolerance cannot decide: reported distinctly
/// (text and JSON), exit 1 like any check that does not pass.
#[test]
fn check_json_and_cannot_decide_at_tolerance() {
    let (code, stdout, stderr) = run(hysc().arg("check").arg(model("heater.hys")).args([
        "--samples",
        "30",
        "--format",
        "json",
    ]));
    assert_eq!(code, 0, "{stdout}{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["passed"], true);
    assert_eq!(v["cannot_decide"], 0);
    assert!(v["cannot_decide_at_tolerance"].is_null());
    assert!(v["summary"].as_str().unwrap().starts_with("check: PASS"));
    // A big-M of 1e4: at the threshold sample h = eps the tolerance of the d = 1 row (1e-9 of
    // its activity, 2e-5 here) spans eps.
    let dir = tmpdir("tolerance");
    let src = dir.join("wide.hys");
    std::fs::write(
        &src,
        "SYSTEM wide {
  INTERFACE { STATE { REAL x [-10000, 10000]; } INPUT { REAL u [-1, 1]; } }
  IMPLEMENTATION {
    AUX { BOOL d; }
    AD { d = x <= 0; }
    CONTINUOUS { x = 0.5*x + 1000*(REAL d) + u; }
  }
}
",
    )
    .unwrap();
    let (code, stdout, stderr) = run(hysc().arg("check").arg(&src));
    assert_eq!(code, 1, "{stdout}{stderr}");
    let last = stdout.trim_end().lines().last().unwrap();
    assert!(
        last.starts_with("check: FAIL cannot decide at tolerance 1e-9 (relative; "),
        "{stdout}"
    );
    assert!(
        last.contains("item d = x <= 0  [AD, line 5], row 1"),
        "{last}"
    );
    assert!(stdout.contains("  margin: "), "{stdout}");
    let (code, stdout, _) = run(hysc().arg("check").arg(&src).args(["--format", "json"]));
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["passed"], false);
    assert!(v["failure"].is_null());
    assert!(v["cannot_decide"].as_u64().unwrap() >= 1);
    let t = &v["cannot_decide_at_tolerance"];
    assert_eq!(t["tolerance"], 1e-9);
    assert!(t["margin"].as_f64().unwrap() <= t["band"].as_f64().unwrap());
    let (code, _, _) = run(hysc().arg("check").arg(&src).args(["--format", "yaml"]));
    assert_eq!(code, 2);
}
