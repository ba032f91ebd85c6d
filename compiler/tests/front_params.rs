//! Parameter values given at compile time (`Options::params`): scalars as before, vectors and
//! matrices that replace a parameter's value *and shape*, symbolic matrix parameters, the
//! errors of a wrong shape, and `Options::quiet_overrides`.

use compiler::ir::{ItemKind, VarKind, VarType};
use compiler::params::ParamValue;
use compiler::{Compiled, Options};
use dsl::diagnostic::Diagnostic;
use std::collections::BTreeMap;

fn params(list: &[(&str, ParamValue)]) -> BTreeMap<String, ParamValue> {
    list.iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect()
}

/// Compile `src` with `opts`.
fn compile_src(src: &str, opts: Options) -> Result<Compiled, Vec<Diagnostic>> {
    compiler::compile_source(src, "t.hys", &opts).map_err(|e| e.diagnostics)
}

fn ok(src: &str, opts: Options) -> Compiled {
    compile_src(src, opts).unwrap_or_else(|d| {
        panic!("{}", dsl::diagnostic::render(&d, "t.hys", src, false));
    })
}

fn errors(src: &str, opts: Options) -> Vec<Diagnostic> {
    match compile_src(src, opts) {
        Ok(_) => panic!("compiles, an error was expected"),
        Err(d) => d.into_iter().filter(Diagnostic::is_error).collect(),
    }
}

fn warnings(c: &Compiled) -> Vec<String> {
    c.warnings
        .iter()
        .filter(|d| !d.is_error())
        .map(|d| d.message.clone())
        .collect()
}

fn count(c: &Compiled, kind: VarKind, ty: VarType) -> usize {
    c.model
        .vars
        .iter()
        .filter(|v| v.kind == kind && v.ty == ty)
        .count()
}

fn wrap(body: &str) -> String {
    format!("SYSTEM t {{\n{body}\n}}\n")
}

/// A gain vector whose length follows `N`: `x(i+1) = k(i) x(i) + u`, one AD per entry.
fn gains() -> String {
    wrap(
        "INTERFACE {
  PARAMETER {
    REAL N = 3;
    REAL k = [1; 2; 3];
    REAL first = [1, 1] * k(1:2);   // uses a slice of k
  }
  STATE { REAL x(N) [-10, 10]; }
  INPUT { REAL u [-1, 1]; }
}
IMPLEMENTATION {
  AUX { BOOL d(N); }
  AD { FOR (i = 1:N) { d(i) = k(i)*x(i) <= first; } }
  CONTINUOUS { FOR (i = 1:N) { x(i) = k(i)*x(i) + u; } }
}",
    )
}

#[test]
fn vector_value_replaces_value_and_shape() {
    let src = gains();
    let base = ok(&src, Options::default());
    assert_eq!((base.mld.nx, base.mld.nd), (3, 3));
    let opts = Options {
        params: params(&[
            ("N", 5.0.into()),
            ("k", ParamValue::column(vec![0.5, 0.25, 2.0, 4.0, 8.0])),
        ]),
        ..Default::default()
    };
    let c = ok(&src, opts);
    assert_eq!((c.mld.nx, c.mld.nd), (5, 5));
    // x(5) = 8 x(5) + u: the given entries are used.
    assert_eq!(c.mld.A.get(4, 4), 8.0);
    assert_eq!(c.mld.A.get(0, 0), 0.5);
    // first = k(1) + k(2) = 0.75 appears in the AD rows of d(1): k(1) x(1) <= 0.75.
    let d1 = c.model.vars.iter().position(|v| v.name == "d(1)").unwrap();
    let h = c
        .model
        .items
        .iter()
        .find_map(|i| match &i.kind {
            ItemKind::Ad { d, h, .. } if *d == d1 => Some(h.clone()),
            _ => None,
        })
        .expect("the AD item of d(1)");
    assert_eq!(h.constant, -0.75, "{h:?}");
    let w = warnings(&c);
    assert!(
        w.iter()
            .any(|m| m == "--param k=[0.5; 0.25; 2; 4; 8] overrides the value given in the model"),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|m| m == "--param N=5 overrides the value given in the model"),
        "{w:?}"
    );
    // A longer N than k: the index is out of range, located at the use.
    let e = errors(
        &src,
        Options {
            params: params(&[("N", 4.0.into())]),
            ..Default::default()
        },
    );
    assert!(
        e.iter().any(|d| d
            .message
            .contains("index 4 is out of range for `k` (1 to 3)")),
        "{e:?}"
    );
}

#[test]
fn scalar_values_unchanged_and_quiet_overrides() {
    let src = gains();
    let given = Options {
        params: params(&[("k", ParamValue::column(vec![1.0, 2.0, 3.0]))]),
        ..Default::default()
    };
    let base = ok(&src, Options::default());
    let c = ok(&src, given.clone());
    assert_eq!(c.mld, base.mld, "the model's own values, given: same MLD");
    assert_eq!(warnings(&c).len(), 1);
    // The given shape is the parameter's: a row `k` makes `[1, 1] * k(1:2)` a 1x2 by 1x2
    // product.
    let e = errors(
        &src,
        Options {
            params: params(&[("k", ParamValue::row(vec![1.0, 2.0, 3.0]))]),
            ..Default::default()
        },
    );
    assert!(
        e.iter()
            .any(|d| d.message.starts_with("dimension mismatch in `*`")),
        "{e:?}"
    );
    // quiet_overrides: no override warning, the unknown-name warning stays.
    let mut quiet = given;
    quiet.quiet_overrides = true;
    quiet.params.insert("N".into(), 3.0.into());
    quiet.params.insert("nosuch".into(), 1.0.into());
    let c = ok(&src, quiet);
    assert_eq!(c.mld, base.mld);
    let w = warnings(&c);
    assert_eq!(
        w,
        vec![
            "`nosuch` is given a value (--param) but the model declares no such parameter"
                .to_string()
        ],
        "{w:?}"
    );
}

#[test]
fn symbolic_matrix_parameter() {
    let src = wrap(
        "INTERFACE {
  PARAMETER { REAL A; REAL B; REAL n = 2; }
  STATE { REAL x(n) [-10, 10]; }
  INPUT { REAL u [-1, 1]; }
}
IMPLEMENTATION { CONTINUOUS { x = A*x + B*u; } }",
    );
    let a = ParamValue::matrix(vec![vec![1.0, 0.5], vec![0.0, 1.0]]).unwrap();
    let b = ParamValue::column(vec![0.125, 0.5]);
    let c = ok(
        &src,
        Options {
            params: params(&[("A", a), ("B", b.clone())]),
            ..Default::default()
        },
    );
    assert_eq!(c.mld.A.to_rows(), vec![vec![1.0, 0.5], vec![0.0, 1.0]]);
    assert_eq!(c.mld.B1.to_rows(), vec![vec![0.125], vec![0.5]]);
    assert!(warnings(&c).is_empty(), "{:?}", warnings(&c));
    // A of the wrong shape: the product's dimension error.
    let e = errors(
        &src,
        Options {
            params: params(&[
                ("A", ParamValue::matrix(vec![vec![1.0; 3]; 3]).unwrap()),
                ("B", b),
            ]),
            ..Default::default()
        },
    );
    assert!(
        e.iter().any(|d| d.message.contains("dimension mismatch")),
        "{e:?}"
    );
}

#[test]
fn shape_errors_are_located() {
    let src = wrap(
        "INTERFACE {
  PARAMETER { BOOL on = TRUE; BOOL sym; REAL v(3) = [1; 2; 3]; }
  STATE { REAL x [-10, 10]; }
}
IMPLEMENTATION {
  AUX { REAL z; }
  DA { z = { IF on & sym THEN x ELSE v(1)*x }; }
  CONTINUOUS { x = z; }
}",
    );
    let two = ParamValue::row(vec![1.0, 0.0]);
    let e = errors(
        &src,
        Options {
            params: params(&[
                ("on", two.clone()),
                ("sym", two),
                ("v", ParamValue::column(vec![1.0; 4])),
            ]),
            ..Default::default()
        },
    );
    let msgs: Vec<&str> = e.iter().map(|d| d.message.as_str()).collect();
    let on = e
        .iter()
        .find(|d| d.message == "BOOL parameter `on` is given a value of 1x2 (a row of 2)")
        .unwrap_or_else(|| panic!("{msgs:?}"));
    assert_eq!(&src[on.span.start..on.span.end], "on");
    let sym = e
        .iter()
        .find(|d| d.message == "BOOL parameter `sym` is given a value of 1x2 (a row of 2)")
        .unwrap_or_else(|| panic!("{msgs:?}"));
    assert_eq!(&src[sym.span.start..sym.span.end], "sym");
    assert!(
        msgs.contains(
            &"parameter `v` is declared 3x1 (a column of 3) but its value is 4x1 (a column of 4)"
        ),
        "{msgs:?}"
    );
    assert!(
        !msgs.iter().any(|m| m.contains("without a value")),
        "a symbolic parameter given a bad value is not missing: {msgs:?}"
    );
    // Scalars for BOOL parameters still work.
    ok(
        &src,
        Options {
            params: params(&[("sym", 0.0.into()), ("on", 1.0.into())]),
            ..Default::default()
        },
    );
    // A value with no entries, or a non-finite one, from the API.
    for bad in [
        ParamValue::column(vec![]),
        ParamValue::column(vec![1.0, f64::NAN, 3.0]),
    ] {
        let e = errors(
            &src,
            Options {
                params: params(&[("sym", 1.0.into()), ("v", bad)]),
                ..Default::default()
            },
        );
        assert!(
            e.iter()
                .any(|d| d.message.starts_with("the value given for parameter `v`")),
            "{e:?}"
        );
    }
}

/// models/uav_vehicle.hys with M obstacles: d(M, NF) aux binaries, C(M, NF) real states and
/// dprev(M, NF) binary states grow by NF = 4 each per obstacle.
#[test]
fn uav_vehicle_with_more_obstacles() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/uav_vehicle.hys");
    let src = std::fs::read_to_string(path).expect("models/uav_vehicle.hys");
    let with = |m: usize| {
        let mut k: Vec<f64> = vec![0.5, 5.0 / 11.0, 5.0 / 16.0, 11.0 / 27.0];
        k.resize(m, 0.5);
        let opts = Options {
            params: params(&[("M", (m as f64).into()), ("k", ParamValue::column(k))]),
            quiet_overrides: true,
            ..Default::default()
        };
        compiler::compile_source(&src, path, &opts).unwrap_or_else(|e| {
            panic!(
                "{}",
                dsl::diagnostic::render(&e.diagnostics, path, &src, false)
            );
        })
    };
    let (c6, c7, c9) = (with(6), with(7), with(9));
    let nf = 4;
    for (c, m) in [(&c6, 6), (&c7, 7), (&c9, 9)] {
        assert!(warnings(c).is_empty(), "{:?}", warnings(c));
        let named = |prefix: &str| {
            c.model
                .vars
                .iter()
                .filter(|v| v.name.starts_with(prefix))
                .count()
        };
        assert_eq!(named("d("), m * nf);
        assert_eq!(named("C("), m * nf);
        assert_eq!(named("dprev("), m * nf);
    }
    for (c, extra) in [(&c7, 1), (&c9, 3)] {
        assert_eq!(c.mld.nd, c6.mld.nd + extra * nf, "d(M, NF)");
        assert_eq!(c.mld.nxr, c6.mld.nxr + extra * nf, "C(M, NF)");
        assert_eq!(c.mld.nxb, c6.mld.nxb + extra * nf, "dprev(M, NF)");
        assert_eq!(c.mld.nx, c6.mld.nx + 2 * extra * nf);
        assert_eq!(c.mld.nu, c6.mld.nu);
        assert!(c.mld.ne > c6.mld.ne);
        assert_eq!(
            count(c, VarKind::Aux, VarType::Bool),
            count(&c6, VarKind::Aux, VarType::Bool) + extra * nf
        );
    }
    // With the model's own values the MLD is the default one.
    let default = compiler::compile_source(&src, path, &Options::default()).expect("compiles");
    assert_eq!(default.mld.nd, c6.mld.nd);
    assert_eq!(default.mld.nx, c6.mld.nx);
    // M = 7 with the model's 6 entries of k: out of range at k(7).
    let opts = Options {
        params: params(&[("M", 7.0.into())]),
        ..Default::default()
    };
    let e = compiler::compile_source(&src, path, &opts).expect_err("k has 6 entries");
    assert!(
        e.diagnostics
            .iter()
            .any(|d| d.is_error() && d.message.contains("out of range for `k`")),
        "{e:?}"
    );
}
