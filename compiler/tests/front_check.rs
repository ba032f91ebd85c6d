//! `check` on every model in models/: the MLD must mean the model.

use compiler::check::{check, CheckOptions};
mod common;

use common::*;

fn compile_model(path: &std::path::Path) -> compiler::Compiled {
    let src = std::fs::read_to_string(path).unwrap();
    let opts = compiler::Options {
        params: params_of(path),
        ..Default::default()
    };
    compile_ok(&src, &path.display().to_string(), &opts)
}

#[test]
fn every_model_passes_check() {
    let mut failures = Vec::new();
    let mut n = 0;
    for path in model_files() {
        let c = compile_model(&path);
        let opts = CheckOptions {
            samples: 60,
            ..Default::default()
        };
        let r = check(&c.model, &c.mld, &opts);
        eprintln!("{}: {}", path.display(), r.summary());
        if !r.passed() {
            failures.push(format!("{}:\n{}", path.display(), r.to_text()));
        }
        n += 1;
    }
    assert!(n > 0);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `check` as the fuzz harness runs it (fuzz/harness/compile.rs): 20 samples, 2,000 nodes.
fn fuzz_check(c: &compiler::Compiled) -> compiler::check::CheckReport {
    check(
        &c.model,
        &c.mld,
        &CheckOptions {
            samples: 20,
            max_nodes: 2_000,
            ..Default::default()
        },
    )
}

/// A model of `compiler/tests/check_cases/`.
fn check_case(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/check_cases")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn check_of(c: &compiler::Compiled, mld: &compiler::mld::Mld) -> compiler::check::CheckReport {
    check(
        &c.model,
        mld,
        &CheckOptions {
            samples: 60,
            ..Default::default()
        },
    )
}

/// The check is not vacuous: every kind of corruption of a correct MLD is caught.
#[test]
fn corrupted_mlds_fail_the_check() {
    let c = compile_model(&models_dir().join("mass_contact.hys"));
    assert!(check_of(&c, &c.mld).passed());

    // A wrong dynamics coefficient: x(k+1) differs.
    let mut m = c.mld.clone();
    let a = m.A.get(0, 0);
    m.A.set(0, 0, a + 1e-3);
    let r = check_of(&c, &m);
    assert!(!r.passed());
    let f = r.failure.expect("a counterexample");
    assert!(f.what.contains("x(k+1) differs"), "{}", f.what);
    assert!(f.item.unwrap().contains("CONTINUOUS"));

    // A wrong output constant: y(k) differs.
    let mut m = c.mld.clone();
    m.D5[0] += 0.5;
    let f = check_of(&c, &m).failure.expect("a counterexample");
    assert!(f.what.contains("y(k) differs"), "{}", f.what);

    // Each single E row dropped: either an ambiguity (another d or z) or a MUST point admitted.
    // Rows that touch a binary the compiler added may be redundant (a one-sided encoding of an
    // added binary suffices when nothing observable depends on it): only the others must matter.
    let added: Vec<usize> = (0..c.mld.nd)
        .filter(|&j| {
            matches!(
                c.mld.columns.d[j],
                compiler::mld::ColumnOrigin::Added { .. }
            )
        })
        .collect();
    let must_matter: Vec<usize> = (0..c.mld.ne)
        .filter(|&i| added.iter().all(|&j| c.mld.E2.get(i, j) == 0.0))
        .collect();
    assert!(must_matter.len() >= 7);
    let mut caught = 0;
    for &drop in &must_matter {
        let mut m = c.mld.clone();
        let keep: Vec<usize> = (0..m.ne).filter(|&i| i != drop).collect();
        for mat in [&mut m.E1, &mut m.E2, &mut m.E3, &mut m.E4] {
            let rows: Vec<Vec<f64>> = keep.iter().map(|&i| mat.row(i).to_vec()).collect();
            *mat = compiler::mld::Mat::from_rows(&rows, mat.ncols);
        }
        m.E5 = keep.iter().map(|&i| m.E5[i]).collect();
        m.rows = keep.iter().map(|&i| m.rows[i].clone()).collect();
        m.ne -= 1;
        let r = check_of(&c, &m);
        if !r.passed() {
            caught += 1;
        }
    }
    assert_eq!(
        caught,
        must_matter.len(),
        "a dropped row that matters must be caught"
    );

    // A shifted AD threshold: the model's own d violates a row (or another d appears).
    let mut m = c.mld.clone();
    for e in m.E5.iter_mut() {
        *e += 0.05;
    }
    assert!(!check_of(&c, &m).passed());
}

fn compile_src(src: &str) -> compiler::Compiled {
    compile_ok(src, "t.hys", &compiler::Options::default())
}

/// Rows that bound propagation cannot pin (each couples two unbounded z): the LP at the leaves
/// decides uniqueness, both ways.
#[test]
fn coupled_rows_are_decided_by_lp() {
    let c = compile_src(
        "SYSTEM t {
  INTERFACE { STATE { REAL x [-1, 1]; } INPUT { REAL u [-1, 1]; } }
  IMPLEMENTATION {
    AUX { REAL z1, z2; }
    LINEAR { z1 = x; z2 = u; }
    CONTINUOUS { x = 0.5*z1 + 0.25*z2; }
  }
}
",
    );
    assert!(check_of(&c, &c.mld).passed());
    assert_eq!((c.mld.nx, c.mld.nu, c.mld.nd, c.mld.nz), (1, 1, 0, 2));
    // The same equalities, combined: z1 + z2 = x + u and z1 - z2 = x - u.
    let mut m = c.mld.clone();
    let row = m.rows[0].clone();
    let mat = |rows: &[[f64; 2]], n: usize| {
        compiler::mld::Mat::from_rows(&rows.iter().map(|r| r[..n].to_vec()).collect::<Vec<_>>(), n)
    };
    m.E3 = mat(&[[1.0, 1.0], [-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0]], 2);
    m.E4 = mat(&[[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [-1.0, 0.0]], 1);
    m.E1 = mat(&[[1.0, 0.0], [-1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]], 1);
    m.E2 = compiler::mld::Mat::zeros(4, 0);
    m.E5 = vec![0.0; 4];
    m.rows = vec![row; 4];
    m.ne = 4;
    let r = check_of(&c, &m);
    assert!(r.passed(), "{}", r.to_text());
    assert!(r.lps > 0, "the LP path was not used: {}", r.summary());
    // Only the first equality: z1 - z2 is free, so z is not unique.
    let mut m2 = m.clone();
    for mat in [&mut m2.E1, &mut m2.E3, &mut m2.E4] {
        let rows: Vec<Vec<f64>> = (0..2).map(|i| mat.row(i).to_vec()).collect();
        *mat = compiler::mld::Mat::from_rows(&rows, mat.ncols);
    }
    m2.E2 = compiler::mld::Mat::zeros(2, 0);
    m2.E5.truncate(2);
    m2.rows.truncate(2);
    m2.ne = 2;
    let r = check_of(&c, &m2);
    let f = r.failure.expect("non-unique z must be found");
    assert!(f.what.contains("z is not unique"), "{}", f.what);
    assert!(f.item.unwrap().contains("LINEAR"));
}

/// A free auxiliary (never defined) is sampled like an input and fixed in the MLD: the rest of
/// the MLD is still checked, and a wrong coefficient on it is caught.
#[test]
fn free_aux_is_sampled_like_an_input() {
    let c = compile_src(
        "SYSTEM t {
  INTERFACE { STATE { REAL x [-1, 1]; } INPUT { REAL u [-1, 1]; } }
  IMPLEMENTATION {
    AUX { REAL w [-2, 2]; BOOL d; }
    AD { d = x + w <= 0; }
    CONTINUOUS { x = 0.5*x + 0.1*w + 0.2*(REAL d); }
  }
}
",
    );
    assert!(c
        .warnings
        .iter()
        .any(|w| w.message.contains("never defined")));
    let r = check_of(&c, &c.mld);
    assert!(r.passed(), "{}", r.to_text());
    assert!(r.threshold > 0);
    let mut m = c.mld.clone();
    let k = m.B3.get(0, 0);
    m.B3.set(0, 0, k * 1.01);
    assert!(!check_of(&c, &m).passed());
}

/// Definitions in a cycle: `check` tells whether the MLD is well posed on the samples.
#[test]
fn cycles_are_checked_for_well_posedness() {
    let src = |defs: &str| {
        format!(
            "SYSTEM t {{
  INTERFACE {{ STATE {{ REAL x [-1, 1]; }} INPUT {{ BOOL u; }} }}
  IMPLEMENTATION {{
    AUX {{ BOOL a, b; }}
    LOGIC {{ {defs} }}
    CONTINUOUS {{ x = 0.5*x + 0.1*(REAL a); }}
  }}
}}
"
        )
    };
    let good = compile_src(&src("a = b | u; b = a & u;"));
    let r = check_of(&good, &good.mld);
    assert!(r.passed(), "{}", r.to_text());
    assert!(r.cyclic.is_some());
    assert!(r.summary().contains("cycle"));
    let bad = compile_src(&src("a = b | u; b = a;"));
    let r = check_of(&bad, &bad.mld);
    let f = r.failure.expect("two solutions at u = 0");
    assert!(f.what.contains("not well posed"), "{}", f.what);
}

/// A threshold on a LINEAR auxiliary is sampled through its definition.
#[test]
fn thresholds_through_linear_definitions() {
    let c = compile_src(
        "SYSTEM t {
  INTERFACE { STATE { REAL x [-1, 1]; } INPUT { REAL u [-1, 1]; } }
  IMPLEMENTATION {
    AUX { REAL w; BOOL d; }
    LINEAR { w = 2*x + u; }
    AD { d = w <= 0.5; }
    CONTINUOUS { x = 0.5*x + 0.1*(REAL d); }
  }
}
",
    );
    let r = check_of(&c, &c.mld);
    assert!(r.passed(), "{}", r.to_text());
    assert_eq!(r.threshold, 4, "{}", r.summary());
}

/// Found by fuzzing (fuzz/corpus/compile/regression_check_tolerance_must): with a coefficient
/// of 100 the AD's big-M is about 700, so the search's tolerance (relative to the row) spans
/// more than `eps` in `h`, and the threshold sample at `h = eps` looked as if the MLD admitted
/// d = 1. Such a sample cannot decide: it is reported as such (not a counterexample, not a
/// pass), and a wrong MLD is still caught.
#[test]
fn threshold_samples_below_the_tolerance_cannot_decide() {
    let c = compile_src(
        "SYSTEM t {
  INTERFACE { STATE { REAL x [4, 10]; } INPUT { REAL u [-4, 7]; REAL v [-19, 2]; } }
  IMPLEMENTATION {
    AUX { BOOL d; }
    AD { d = -x - v + 100*u - 3 <= 0.1; }
    CONTINUOUS { x = 0.5*x + 3*(REAL d); }
  }
}
",
    );
    let r = check_of(&c, &c.mld);
    assert!(r.failure.is_none(), "{}", r.to_text());
    assert!(!r.passed(), "{}", r.to_text());
    assert_eq!(r.cannot_decide, 1, "{}", r.summary());
    let t = r.tolerance_case.as_ref().expect("the sample");
    assert_eq!(t.tolerance, 1e-9);
    assert!(t.margin > 0.0 && t.margin <= t.band, "{t:?}");
    assert!(
        t.item.contains("[AD, line 5], row 1: d = 1 ->"),
        "{}",
        t.item
    );
    assert!(
        r.summary()
            .starts_with("check: FAIL cannot decide at tolerance 1e-9 (relative; "),
        "{}",
        r.summary()
    );
    assert!(r.summary().contains(", 1 cannot decide at tolerance;"));
    // A d = 1 row shifted by 1e-3 (far more than rounding) is still a counterexample.
    let mut m = c.mld.clone();
    let i = (0..m.ne)
        .find(|&i| m.E2.get(i, 0) > 0.0)
        .expect("the d = 1 row");
    m.E5[i] += 1e-3;
    let r = check_of(&c, &m);
    assert!(r.failure.is_some(), "{}", r.to_text());
}

/// The same through a LINEAR definition (fuzz/corpus/compile/regression_check_tolerance_through_z):
/// the AD row holds z, and the other d is judged with the model's z.
#[test]
fn threshold_samples_through_z_below_the_tolerance_cannot_decide() {
    let c = compile_src(
        "SYSTEM t {
  INTERFACE { STATE { REAL x [3, 17]; REAL w [-11, -3]; } INPUT { REAL u [-8, 15]; } }
  IMPLEMENTATION {
    AUX { REAL z; BOOL d; }
    LINEAR { z = 10*u + 7*w; }
    AD { d = 100*z + 100.1*x >= 1; }
    CONTINUOUS { x = 0.5*x + (REAL d); w = 0.5*w - 2; }
  }
}
",
    );
    let r = check_of(&c, &c.mld);
    assert!(r.failure.is_none(), "{}", r.to_text());
    assert!(r.threshold >= 1, "{}", r.summary());
    assert_eq!(r.cannot_decide, 1, "{}", r.summary());
    assert!(!r.passed());
}

/// A MUST item violated only within its band (1e-7 relative): whether the point is admissible
/// rests on the tolerance, reported as such in the text and the JSON.
#[test]
fn must_boundary_samples_cannot_decide() {
    let c = compile_src(
        "SYSTEM t {
  INTERFACE { STATE { REAL x [0, 100]; } INPUT { REAL u [-1, 1]; } }
  IMPLEMENTATION {
    AUX { BOOL d; }
    AD { d = x <= 50; }
    CONTINUOUS { x = 0.5*x + u; }
    MUST { x <= 50; }
  }
}
",
    );
    let r = check_of(&c, &c.mld);
    assert!(r.failure.is_none(), "{}", r.to_text());
    assert!(!r.passed());
    // the threshold samples at h = eps and 2 eps violate MUST by 1e-6 and 2e-6, within the
    // band of 1e-7 times 101
    assert_eq!(r.cannot_decide, 2, "{}", r.summary());
    let t = r.tolerance_case.clone().unwrap();
    assert_eq!(t.tolerance, 1e-7);
    assert!(t.item.contains("[MUST, line 7]"), "{}", t.item);
    assert!((t.margin - 1e-6).abs() < 1e-9, "{t:?}");
    let text = r.to_text();
    assert!(
        text.contains("cannot decide at tolerance 1e-7 (sample"),
        "{text}"
    );
    assert!(
        text.contains("  margin: 1e-6 against a tolerance of 1.01e-5 here"),
        "{text}"
    );
    assert!(text
        .lines()
        .last()
        .unwrap()
        .starts_with("check: FAIL cannot decide at tolerance 1e-7"));
    let json: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    assert_eq!(json["passed"], false);
    assert_eq!(json["cannot_decide"], 2);
    assert_eq!(json["cannot_decide_at_tolerance"]["tolerance"], 1e-7);
    assert!(
        json["cannot_decide_at_tolerance"]["point"]["x"]
            .as_f64()
            .unwrap()
            > 50.0
    );
    assert!(json["failure"].is_null());
}

/// The model's own (d, z) satisfying a row of the MLD only within the search's tolerance
/// (here a LINEAR row moved by 3e-10, beyond rounding and within 1e-9): not a pass, not a
/// counterexample; moved by 1e-3 it is a counterexample.
#[test]
fn rows_satisfied_only_within_the_tolerance_cannot_decide() {
    let c = compile_src(
        "SYSTEM t {
  INTERFACE { STATE { REAL x [-1, 1]; } INPUT { REAL u [-1, 1]; } }
  IMPLEMENTATION {
    AUX { REAL z; }
    LINEAR { z = x + u; }
    CONTINUOUS { x = 0.5*z; }
  }
}
",
    );
    let r = check_of(&c, &c.mld);
    assert!(r.passed(), "{}", r.to_text());
    assert_eq!(r.cannot_decide, 0);
    assert!(r.to_json().contains("\"cannot_decide_at_tolerance\": null"));
    let mut m = c.mld.clone();
    m.E5[0] -= 3e-10;
    let r = check_of(&c, &m);
    assert!(r.failure.is_none(), "{}", r.to_text());
    assert!(!r.passed());
    assert!(r.cannot_decide > 0);
    let t = r.tolerance_case.as_ref().unwrap();
    assert!(t.what.contains("only within the tolerance"), "{}", t.what);
    assert!(t.item.contains("[LINEAR, line 5], row 1"), "{}", t.item);
    assert!((t.margin - 3e-10).abs() < 1e-12, "{t:?}");
    m.E5[0] -= 1e-3;
    assert!(check_of(&c, &m).failure.is_some());
}

/// The formerly open fuzz finding (fuzz/corpus/compile/regression_check_own_point, a generated
/// model): at the threshold sample `h` = 2.5e-14 through a chain of LINEAR definitions the
/// model says d5 = 0, whose row wants `h >= eps`. The row holds within its tolerance (1e-9 of
/// an activity near 1,500, more than eps) but the search's bound on z2 is stricter (1e-9 of
/// z2), so step 1 claimed "the model's own (d, z) violate the MLD inequalities". Now the
/// sample cannot decide, at tolerance 1e-9 with a margin of 1e-6, instead.
#[test]
fn threshold_sample_through_a_linear_chain_cannot_decide() {
    let c = compile_src(
        "SYSTEM fuzz {
  INTERFACE {
    STATE { REAL x0 [3, 17]; REAL x1 [-7, -1]; BOOL s0; }
    INPUT { REAL u0 [-8, -7]; BOOL e0, e1; }
  }
  IMPLEMENTATION {
    AUX { REAL z0, z1, z2; BOOL d5; }
    LINEAR { z0 = 100*(REAL e0); }
    LINEAR { z1 = 1*x1 + (-3)*x1 + 1e-3*(REAL s0) + 2; }
    LINEAR { z2 = 7*z1 + 2*x0 + 7; }
    AD { d5 = 10*z2 + 1*(REAL e1) + 100*u0 < 0.1; }
    CONTINUOUS { x1 = (-1)*x0; x0 = x0; }
    AUTOMATA { s0 = FALSE; }
  }
}
",
    );
    let r = fuzz_check(&c);
    assert!(r.failure.is_none(), "{}", r.to_text());
    assert!(r.cannot_decide >= 1, "{}", r.summary());
    let t = r.tolerance_case.as_ref().unwrap();
    assert!(t.item.contains("d5 = 0 ->"), "{}", t.item);
    assert!(t.margin <= t.band && t.margin > 0.5e-6, "{t:?}");
}

/// Formerly open fuzz findings (fuzz/corpus/compile/regression_check_z_width_through_linear,
/// and regression_check_no_leaf_through_linear): through chains of LINEAR definitions
/// (`z3 = 30 z2 + 0.5`, `z4 = 30 z3 + 0.5`) the z-range LP's own inaccuracy, amplified along
/// the chain, gave a unique z a width ("z is not unique"), or called a feasible leaf
/// infeasible ("MUST holds here but the MLD admits no (d, z)"). The leaf's equalities are now
/// solved by substitution, without an LP; a z they leave free is still found.
#[test]
fn linear_chains_are_solved_exactly() {
    let width = check_case("z_width_through_linear.hys");
    let no_leaf = check_case("no_leaf_through_linear.hys");
    for src in [&width, &no_leaf] {
        let c = compile_src(src);
        let r = check(&c.model, &c.mld, &CheckOptions::default());
        assert!(r.passed(), "{}", r.to_text());
        assert_eq!(r.lps, 0, "{}", r.summary());
    }
    let c = compile_src(&width);
    // z4's rows: `z4 - 30 z3 <= 0.5` and its negation.
    let z4 = c.mld.names.z.iter().position(|n| n == "z4").unwrap();
    let upper = (0..c.mld.ne).find(|&i| c.mld.E3.get(i, z4) > 0.0).unwrap();
    // Widened by 1e3, z4 ranges over an interval.
    let mut m = c.mld.clone();
    m.E5[upper] += 1e3;
    let r = check_of(&c, &m);
    assert!(r.lps > 0, "{}", r.summary());
    let f = r.failure.expect("a z4 of width 1e3 must be found");
    assert!(f.what.contains("z is not unique: z4"), "{}", f.what);
    // Shifted by 1e3 both ways, z4 is unique but not the model's: the model's own point
    // violates the shifted rows.
    let lower = (0..c.mld.ne).find(|&i| c.mld.E3.get(i, z4) < 0.0).unwrap();
    let mut m = c.mld.clone();
    m.E5[upper] += 1e3;
    m.E5[lower] -= 1e3;
    let r = check_of(&c, &m);
    let f = r.failure.expect("z4 + 1e3 must be found");
    assert!(
        f.what.contains("the model's own (d, z) violate"),
        "{}",
        f.what
    );
}

/// Fuzz finding (fuzz/corpus/compile/regression_check_big_m_rounding_in_pair, compiled with
/// `--tighten`): a DA branch of big-M 1.9e10 at `e0 = 1` gives the pair of rows
/// `z3 - 300 z2 <= 19223368802 - 19223368802 e0 + 300 u0` and its negation (with 1.38e10). The
/// right-hand sides, sums of terms of 1e10 that cancel, are equal only up to their rounding
/// (4e-6), which the pair's tolerance must allow: it was relative to the sums (420), not to
/// their terms, so the leaf was "infeasible" and "MUST holds here but the MLD admits no (d, z)".
#[test]
fn big_m_rounding_in_an_equality_pair() {
    let opts = compiler::Options {
        tighten: true,
        ..Default::default()
    };
    let c = compile_ok(
        &check_case("big_m_rounding_in_pair.hys"),
        "big_m_rounding_in_pair.hys",
        &opts,
    );
    let r = fuzz_check(&c);
    assert!(r.passed(), "{}", r.to_text());
}
