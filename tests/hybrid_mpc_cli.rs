//! `hysc mpc` end to end on models/pwa_bm99.hys with models/pwa_bm99.mpc.toml: the trajectory
//! CSV follows the model's own piecewise-affine dynamics (written out here independently of
//! the compiler), respects the input and increment bounds, and bad configurations are clean
//! errors.

mod common;
use common::{hysc, root};

use std::path::PathBuf;

fn tmpdir(name: &str) -> PathBuf {
    common::tmpdir("mpc", name)
}

#[test]
fn pwa_bm99_closed_loop_follows_the_model() {
    let out = tmpdir("pwa");
    let r = hysc()
        .arg("mpc")
        .arg(root().join("models/pwa_bm99.hys"))
        .arg("--config")
        .arg(root().join("models/pwa_bm99.mpc.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        r.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(stdout.contains("20 steps: fallbacks 0"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "k,x(1),x(2),u,y,status,objective,nodes,solve_time_s,qp_iterations,applied"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 20);
    let f = |s: &str| s.parse::<f64>().unwrap();
    let a = std::f64::consts::PI / 3.0;
    let (c, s) = (a.cos(), a.sin());
    let mut prev_u = 0.0;
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(f(&row[0]) as usize, k);
        assert_eq!(row[5], "optimal");
        assert_eq!(row[10], "plan");
        let (x1, x2, u, y) = (f(&row[1]), f(&row[2]), f(&row[3]), f(&row[4]));
        assert!(u.abs() <= 1.0 + 1e-7, "input bound");
        assert!((u - prev_u).abs() <= 0.8 + 1e-7, "increment bound");
        assert!((y - x2).abs() < 1e-9, "y = x2");
        prev_u = u;
        if let Some(next) = rows.get(k + 1) {
            // x+ = 0.8 R(+-pi/3) x + [0; 1] u, the sign by x1 >= 0
            let sg = if x1 >= 0.0 { 1.0 } else { -1.0 };
            let e1 = 0.8 * (c * x1 - sg * s * x2);
            let e2 = 0.8 * (sg * s * x1 + c * x2) + u;
            assert!((f(&next[1]) - e1).abs() < 1e-6, "step {k}: x1");
            assert!((f(&next[2]) - e2).abs() < 1e-6, "step {k}: x2");
        }
    }
    // after the reference step to -0.5 the output settles near it
    let last = f(&rows[19][4]);
    assert!((last + 0.5).abs() < 0.1, "final output {last}");
}

#[test]
fn bad_configurations_are_clean_errors() {
    let dir = tmpdir("bad");
    let model = root().join("models/pwa_bm99.hys");
    for (name, text, needle) in [
        (
            "nan",
            "horizon = 3\nsteps = 2\nx0 = [1.0, 1.0]\n[weights]\nqy = [nan]\n",
            "qy",
        ),
        (
            "dims",
            "horizon = 3\nsteps = 2\nx0 = [1.0, 1.0]\n[weights]\nqy = [1.0, 2.0]\n",
            "qy",
        ),
        ("x0", "horizon = 3\nsteps = 2\nx0 = [1.0]\n", "x0"),
        (
            "key",
            "horizon = 3\nsteps = 2\nx0 = [1.0, 1.0]\nhorizn = 2\n",
            "horizn",
        ),
        (
            "ref",
            "horizon = 3\nsteps = 2\nx0 = [1.0, 1.0]\n[reference]\ny = [1.0, 2.0]\n",
            "reference",
        ),
    ] {
        let cfg = dir.join(format!("{name}.toml"));
        std::fs::write(&cfg, text).unwrap();
        let r = hysc()
            .arg("mpc")
            .arg(&model)
            .arg("--config")
            .arg(&cfg)
            .arg("--out")
            .arg(dir.join(name))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{name}: {err}");
        assert!(err.contains(needle), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(!dir.join(name).join("trajectory.csv").exists());
    }
    let r = hysc().arg("mpc").arg(&model).output().unwrap();
    assert_eq!(
        r.status.code(),
        Some(2),
        "missing --config is a usage error"
    );
}
