//! Numerical hygiene (`compiler::lower::hygiene`): each threshold just below and at its
//! value, the errors for values that are not finite, and every model in models/ free of
//! hygiene warnings. The rendered warnings are snapshotted with the other classes
//! (`tests/errors/scaling_*.hys`, `front_errors.rs`).

mod common;

use common::*;
use compiler::lower::{build_mld, hygiene, Hygiene, LowerOptions};

/// A model with states `x`, `x2` (bounds `xb`), an input `u` in [-1, 1] and a Boolean input
/// `on`, the AUX `d` (BOOL) and `z` (REAL), and `items`.
fn model(xb: &str, items: &str) -> String {
    format!(
        "SYSTEM t {{
  INTERFACE {{
    STATE {{ REAL x {xb}; REAL x2 [-10, 10]; }}
    INPUT {{ REAL u [-1, 1]; BOOL on; }}
  }}
  IMPLEMENTATION {{
    AUX {{ BOOL d; REAL z; }}
    {items}
    CONTINUOUS {{ x2 = 0.5*x2 + u; }}
  }}
}}"
    )
}

/// The messages of the hygiene warnings of a model that compiles.
fn hygiene_warnings(xb: &str, items: &str) -> Vec<String> {
    let src = model(xb, items);
    let c = compile_ok(&src, "t.hys", &compiler::Options::default());
    let plain = build_mld(&c.model, &no_hygiene()).unwrap().warnings;
    let all = build_mld(&c.model, &LowerOptions::default())
        .unwrap()
        .warnings;
    // the hygiene warnings are the ones a lowering without hygiene does not give
    let plain: Vec<String> = plain.into_iter().map(|d| d.message).collect();
    all.into_iter()
        .map(|d| d.message)
        .filter(|m| !plain.contains(m))
        .collect()
}

/// Settings under which no hygiene warning can fire.
fn no_hygiene() -> LowerOptions {
    LowerOptions {
        hygiene: Hygiene {
            max_coefficient_ratio: f64::INFINITY,
            huge_coefficient: f64::INFINITY,
            tiny_coefficient: f64::MIN_POSITIVE / 2.0,
            big_m: f64::INFINITY,
            epsilon_resolution: f64::MIN_POSITIVE / 2.0,
            threshold_below_epsilon: 0.0,
        },
        ..Default::default()
    }
}

fn one(w: &[String], needle: &str) {
    assert_eq!(w.len(), 1, "{w:#?}");
    assert!(w[0].contains(needle), "{w:#?}");
}

#[test]
fn defaults_are_the_documented_constants() {
    let h = Hygiene::default();
    assert_eq!(h.max_coefficient_ratio, 1e9);
    assert_eq!(h.huge_coefficient, 1e12);
    assert_eq!(h.tiny_coefficient, 1e-12);
    assert_eq!(h.big_m, 1e9);
    assert_eq!(h.epsilon_resolution, 1e-12);
    assert_eq!(h.threshold_below_epsilon, 1.0);
    assert_eq!(hygiene::BIG_M, h.big_m);
    assert!(h.is_valid());
    let bad = LowerOptions {
        hygiene: Hygiene {
            max_coefficient_ratio: 0.5,
            ..h
        },
        ..Default::default()
    };
    assert!(bad.validate().is_err());
    let nan = LowerOptions {
        hygiene: Hygiene {
            big_m: f64::NAN,
            ..h
        },
        ..Default::default()
    };
    assert!(nan.validate().is_err());
}

#[test]
fn huge_coefficient_threshold() {
    // x2 in [-10, 10]: a coefficient of 1e11 gives a big-M of 1e12, so compare in MUST (no big-M)
    let w = hygiene_warnings("[-10, 10]", "MUST { 1e12*x2 + x <= 5; }");
    one(&w, "1e12 on `x2` is at least 1e12");
    assert!(hygiene_warnings("[-10, 10]", "MUST { 9.99e11*x2 + 1000*x <= 5; }").is_empty());
    // a huge constant too
    let w = hygiene_warnings("[-10, 10]", "MUST { x2 + x <= 1e12; }");
    one(&w, "the constant -1e12");
}

#[test]
fn tiny_coefficient_threshold() {
    let w = hygiene_warnings("[-10, 10]", "CONTINUOUS { x = 1e-12*u + 0.001*x; }");
    // 1e-12 against 1 on x: tiny, and the ratio above 1e9 in a note (one warning)
    one(&w, "1e-12 on `u` is nonzero but at most 1e-12");
    let w = hygiene_warnings("[-10, 10]", "MUST { 1.01e-12*u + 1e-9*x <= 0; }");
    assert!(w.is_empty(), "{w:#?}");
}

#[test]
fn coefficient_ratio_threshold() {
    assert!(hygiene_warnings("[-10, 10]", "MUST { 1e9*u + x <= 5; }").is_empty());
    let w = hygiene_warnings("[-10, 10]", "MUST { 1.0001e9*u + x <= 5; }");
    one(&w, "span a ratio of 1e9");
    // the variable a definition defines counts with coefficient 1
    let w = hygiene_warnings("[-10, 10]", "LINEAR { z = 1e-10*u; }");
    one(&w, "to 1 on the defined `z`");
}

#[test]
fn big_m_threshold() {
    // AD: M = 1e9 - 1 (below), then 1e9 (at)
    let w = hygiene_warnings(
        "[-999999999, 999999999]",
        "AD { d = x <= 0; } CONTINUOUS { x = 0.5*x; }",
    );
    assert!(w.iter().all(|m| !m.contains("big-M")), "{w:#?}");
    let w = hygiene_warnings(
        "[-1e9, 1e9]",
        "AD { d = x <= 0; } CONTINUOUS { x = 0.5*x; }",
    );
    assert!(
        w.iter()
            .any(|m| m.contains("big-M of 1e9 for `d` in the AD item")),
        "{w:#?}"
    );
    // DA: max(|m2 - M1|, |m1 - M2|)
    let w = hygiene_warnings(
        "[-5e8, 5e8]",
        "DA { z = { IF on THEN x ELSE -x + 1 }; } CONTINUOUS { x = 0.5*x + z; }",
    );
    one(&w, "big-M of 1e9 for `z` in the DA item");
    let w = hygiene_warnings(
        "[-5e8, 5e8]",
        "DA { z = { IF on THEN x ELSE -x }; } CONTINUOUS { x = 0.5*x + z; }",
    );
    // |m2 - M1| = 1e9 exactly: at the threshold
    one(&w, "big-M of 1e9");
    let w = hygiene_warnings(
        "[-4.99e8, 4.99e8]",
        "DA { z = { IF on THEN x ELSE -x }; } CONTINUOUS { x = 0.5*x + z; }",
    );
    assert!(w.is_empty(), "{w:#?}");
}

#[test]
fn epsilon_resolution_threshold() {
    // eps = 1e-6 against a range of 1e6: eps / R = 1e-12, not below
    let w = hygiene_warnings(
        "[-1e6, 1e6]",
        "AD { d = x <= 0; } CONTINUOUS { x = 0.5*x; }",
    );
    assert!(w.is_empty(), "{w:#?}");
    let w = hygiene_warnings(
        "[-1.01e6, 1e6]",
        "AD { d = x <= 0; } CONTINUOUS { x = 0.5*x; }",
    );
    one(
        &w,
        "MLD_epsilon = 1e-6 is below the resolution of the condition of `d`",
    );
}

#[test]
fn threshold_finer_than_epsilon() {
    let w = hygiene_warnings(
        "[-10, 10]",
        "AD { d = x >= 1e-15; } CONTINUOUS { x = 0.5*x; }",
    );
    one(&w, "the threshold of `d` in the AD item");
    let w = hygiene_warnings(
        "[-10, 10]",
        "AD { d = x <= 9.9e-7; } CONTINUOUS { x = 0.5*x; }",
    );
    one(&w, "the constant -9.9e-7");
    // at eps, at 0 and strict comparisons with 0 (constant exactly eps): nothing
    for c in [
        "x >= 0.000001",
        "x >= 0",
        "x > 0",
        "x < 0",
        "x <= 1",
        "x - x2 >= 0",
    ] {
        let w = hygiene_warnings(
            "[-10, 10]",
            &format!("AD {{ d = {c}; }} CONTINUOUS {{ x = 0.5*x; }}"),
        );
        assert!(w.is_empty(), "{c}: {w:#?}");
    }
    // inside logic: the binary the compiler adds for the comparison
    let w = hygiene_warnings(
        "[-10, 10]",
        "MUST { on -> (x >= 1e-14); } CONTINUOUS { x = 0.5*x; }",
    );
    one(&w, "`_ad1` (a comparison inside the MUST item");
}

#[test]
fn one_warning_per_source_item() {
    let src = "SYSTEM t {
  INTERFACE {
    STATE { REAL x(4) [-10, 10]; }
    INPUT { REAL u [-1, 1]; }
  }
  IMPLEMENTATION {
    CONTINUOUS { FOR (i = 1:4) { x(i) = 0.5*x(i) + 1e-13*u; } }
  }
}";
    let c = compile_ok(src, "t.hys", &compiler::Options::default());
    assert_eq!(c.warnings.len(), 1, "{:#?}", c.warnings);
    assert!(c.warnings[0]
        .notes
        .iter()
        .any(|n| n.contains("3 more scalar items")));
}

#[test]
fn values_that_are_not_finite_are_located_errors() {
    let fails = |xb: &str, params: &str, items: &str| -> String {
        let src = model(xb, items).replace(
            "INPUT {",
            &format!("PARAMETER {{ {params} }}\n    INPUT {{"),
        );
        let e = compiler::compile_source(&src, "t.hys", &compiler::Options::default())
            .err()
            .unwrap_or_else(|| panic!("compiles: {src}"));
        assert!(
            e.diagnostics
                .iter()
                .all(|d| !d.is_error() || d.span != Default::default()),
            "an error without a location"
        );
        e.render("t.hys", &src, false)
    };
    let r = fails(
        "[-10, 10]",
        "REAL a = 1e200;",
        "CONTINUOUS { x = a*(a*x) + u; }",
    );
    assert!(
        r.contains("the coefficient of `x` in `a*(a*x)` evaluates to inf"),
        "{r}"
    );
    let r = fails(
        "[-10, 10]",
        "REAL a = 1e308;",
        "CONTINUOUS { x = a*x + a*x; }",
    );
    assert!(r.contains("evaluates to inf"), "{r}");
    let r = fails(
        "[-10, 10]",
        "REAL a = 1e308 + 1e308;",
        "CONTINUOUS { x = a*x; }",
    );
    assert!(r.contains("`1e308 + 1e308` evaluates to inf"), "{r}");
    // finite bounds and coefficients whose big-M overflows
    let r = fails(
        "[-1e300, 1e300]",
        "REAL a = 1e10;",
        "AD { d = a*x <= 0; } CONTINUOUS { x = 0.5*x; }",
    );
    assert!(r.contains("the big-M of the AD item"), "{r}");
    assert!(r.contains("is not finite"), "{r}");
    assert!(!r.contains("has no upper bound"), "{r}");
    let r = fails(
        "[-1e308, 1e308]",
        "REAL a = 1;",
        "DA { z = { IF on THEN x ELSE -x }; } CONTINUOUS { x = 0.5*x + z; }",
    );
    assert!(r.contains("is not finite"), "{r}");
}

/// The real models are well scaled: no hygiene warning on any of them (the listings'
/// snapshots, with their warnings, are unchanged as well).
#[test]
fn every_model_has_no_hygiene_warning() {
    let files = model_files();
    assert!(files.len() >= 10);
    for path in files {
        let src = std::fs::read_to_string(&path).unwrap();
        let opts = compiler::Options {
            params: params_of(&path),
            ..Default::default()
        };
        let c = compile_ok(&src, &path.display().to_string(), &opts);
        let with = build_mld(&c.model, &LowerOptions::default()).unwrap();
        let without = build_mld(&c.model, &no_hygiene()).unwrap();
        let msgs = |o: &compiler::lower::LowerOutput| -> Vec<String> {
            o.warnings.iter().map(|d| d.message.clone()).collect()
        };
        assert_eq!(msgs(&with), msgs(&without), "{}", path.display());
        // and the check is not idle: with a threshold of 1e-9, every big-M site warns
        let strict = LowerOptions {
            hygiene: Hygiene {
                big_m: 1e-9,
                ..Hygiene::default()
            },
            ..Default::default()
        };
        let o = build_mld(&c.model, &strict).unwrap();
        assert_eq!(
            !o.big_m.is_empty(),
            o.warnings.iter().any(|d| d.message.starts_with("big-M of")),
            "{}",
            path.display()
        );
    }
}
