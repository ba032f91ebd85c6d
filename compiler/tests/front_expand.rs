//! Expansion of HYSDEL 3 vectors, matrices, FOR loops and the normalisations ir.rs documents,
//! on small sources, compared with hand-derived scalar items.

mod common;

use common::parse_ok;
use compiler::expand::{expand, ExpandOptions};
use compiler::ir::{Affine, BoolExpr, ItemKind, Model, Rel};
use std::collections::BTreeMap;

fn model_of(body: &str) -> (Model, Vec<String>) {
    let src = format!("SYSTEM t {{\n{body}\n}}\n");
    let ast = parse_ok(&src, "t.hys");
    let params = BTreeMap::new();
    let (m, d) = expand(
        &ast,
        &ExpandOptions {
            params: &params,
            quiet_overrides: false,
            source: Some(&src),
            limits: Default::default(),
        },
    );
    let errs: Vec<String> = d
        .iter()
        .filter(|d| d.is_error())
        .map(|d| d.message.clone())
        .collect();
    assert!(
        errs.is_empty(),
        "{}",
        dsl::diagnostic::render(&d, "t.hys", &src, false)
    );
    (m, d.iter().map(|d| d.message.clone()).collect())
}

fn id(m: &Model, name: &str) -> usize {
    m.vars
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no {name}"))
}

fn aff(m: &Model, terms: &[(&str, f64)], c: f64) -> Affine {
    Affine {
        terms: terms.iter().map(|&(n, k)| (id(m, n), k)).collect(),
        constant: c,
    }
    .normalize()
}

fn texts(m: &Model) -> Vec<String> {
    m.items.iter().map(|i| i.source.text.clone()).collect()
}

#[test]
fn vector_dynamics_matrix_product_and_names() {
    let (m, _) = model_of(
        "INTERFACE {
           STATE { REAL x(2) [-1, 1; -2, 2]; }
           INPUT { REAL u [-1, 1]; }
           PARAMETER { REAL A = [1, 0.5; 0, 1]; REAL B = [0; 2]; }
         }
         IMPLEMENTATION { CONTINUOUS { x = A*x + B*u; } }",
    );
    let names: Vec<&str> = m.vars.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["x(1)", "x(2)", "u"]);
    assert_eq!((m.vars[1].lo, m.vars[1].hi), (-2.0, 2.0));
    assert_eq!(m.items.len(), 2);
    match &m.items[0].kind {
        ItemKind::Continuous { x, f } => {
            assert_eq!(*x, 0);
            assert_eq!(*f, aff(&m, &[("x(1)", 1.0), ("x(2)", 0.5)], 0.0));
        }
        k => panic!("{k:?}"),
    }
    match &m.items[1].kind {
        ItemKind::Continuous { x, f } => {
            assert_eq!(*x, 1);
            assert_eq!(*f, aff(&m, &[("x(2)", 1.0), ("u", 2.0)], 0.0));
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(
        texts(&m),
        ["x(1)(k+1) = x(1) + 0.5*x(2)", "x(2)(k+1) = x(2) + 2*u"]
    );
    assert_eq!(m.items[0].source.line, 7);
}

#[test]
fn nested_for_matrix_aux_and_ad_normalisation() {
    let (m, _) = model_of(
        "INTERFACE {
           STATE { REAL x(2) [-5, 5]; }
           PARAMETER { REAL N = 2; REAL c = [1, 2, 3]; }
         }
         IMPLEMENTATION {
           AUX { BOOL d(N, 3); }
           AD { FOR (i = 1:N) { FOR (j = 1:3) { d(i,j) = x(i) >= c(j); } } }
           CONTINUOUS { x = x; }
         }",
    );
    let ads: Vec<&ItemKind> = m
        .items
        .iter()
        .map(|i| &i.kind)
        .filter(|k| matches!(k, ItemKind::Ad { .. }))
        .collect();
    assert_eq!(ads.len(), 6);
    // d(2,3) = x(2) >= 3 is normalised to h = 3 - x(2) <= 0.
    match ads[5] {
        ItemKind::Ad { d, h, given } => {
            assert_eq!(m.vars[*d].name, "d(2,3)");
            assert_eq!(*h, aff(&m, &[("x(2)", -1.0)], 3.0));
            assert!(given.is_none());
        }
        k => panic!("{k:?}"),
    }
}

#[test]
fn strict_ad_uses_epsilon_and_legacy_bounds_swap() {
    let (m, warnings) = model_of(
        "INTERFACE { STATE { REAL x [-5, 5]; } PARAMETER { REAL MLD_epsilon = 1e-4; } }
         IMPLEMENTATION {
           AUX { BOOL a, b, c; }
           AD { a = x < 1; b = x > 1; c = x - 1 >= 0 [4, -6, 1e-3]; }
           CONTINUOUS { x = x; }
         }",
    );
    assert_eq!(m.mld_epsilon, 1e-4);
    let hs: Vec<(Affine, Option<compiler::ir::BoundsOverride>)> = m
        .items
        .iter()
        .filter_map(|i| match &i.kind {
            ItemKind::Ad { h, given, .. } => Some((h.clone(), *given)),
            _ => None,
        })
        .collect();
    assert_eq!(hs[0].0, aff(&m, &[("x", 1.0)], -1.0 + 1e-4));
    assert_eq!(hs[1].0, aff(&m, &[("x", -1.0)], 1.0 + 1e-4));
    // `f >= 0 [min, max]`: h = -f, whose range is [-max, -min] after the swap of [4, -6].
    assert_eq!(hs[2].0, aff(&m, &[("x", -1.0)], 1.0));
    let g = hs[2].1.expect("given bounds");
    assert_eq!((g.min, g.max, g.eps), (-4.0, 6.0, Some(1e-3)));
    assert!(
        warnings.iter().any(|w| w.contains("reversed")),
        "{warnings:?}"
    );
}

#[test]
fn da_vector_else_literal_cast_and_sum() {
    let (m, _) = model_of(
        "INTERFACE {
           STATE { REAL x(3) [-1, 1]; }
           INPUT { BOOL on; }
         }
         IMPLEMENTATION {
           AUX { REAL z(3); REAL s; }
           DA { z = { IF on THEN 2*x ELSE [0; 0; 0] }; }
           LINEAR { s = SUM(z) + (REAL on) + (REAL ~on); }
           CONTINUOUS { x = z; }
         }",
    );
    let da: Vec<&ItemKind> = m
        .items
        .iter()
        .map(|i| &i.kind)
        .filter(|k| matches!(k, ItemKind::Da { .. }))
        .collect();
    assert_eq!(da.len(), 3);
    match da[2] {
        ItemKind::Da {
            z,
            cond,
            then,
            otherwise,
            ..
        } => {
            assert_eq!(m.vars[*z].name, "z(3)");
            assert_eq!(*cond, BoolExpr::Var(id(&m, "on")));
            assert_eq!(*then, aff(&m, &[("x(3)", 2.0)], 0.0));
            assert_eq!(*otherwise, Affine::constant(0.0));
        }
        k => panic!("{k:?}"),
    }
    let lin = m.items.iter().find_map(|i| match &i.kind {
        ItemKind::Linear { f, .. } => Some(f.clone()),
        _ => None,
    });
    // (REAL on) + (REAL ~on) = on + 1 - on = 1.
    assert_eq!(
        lin.unwrap(),
        aff(&m, &[("z(1)", 1.0), ("z(2)", 1.0), ("z(3)", 1.0)], 1.0)
    );
}

#[test]
fn must_chains_vectors_and_mixed_items() {
    let (m, _) = model_of(
        "INTERFACE {
           STATE { REAL x [-5, 5]; }
           INPUT { REAL u(2) [-1, 1]; BOOL b; }
         }
         IMPLEMENTATION {
           MUST { -1 <= x <= 2; u >= 0; x == u(1); b -> (x <= 0); TRANSPOSE(u) * [1; 1] <= 1; }
           CONTINUOUS { x = x; }
         }",
    );
    let kinds: Vec<&ItemKind> = m.items.iter().map(|i| &i.kind).collect();
    let le = |f: Affine| ItemKind::MustAffine { f, rel: Rel::Le };
    assert_eq!(*kinds[0], le(aff(&m, &[("x", -1.0)], -1.0)));
    assert_eq!(*kinds[1], le(aff(&m, &[("x", 1.0)], -2.0)));
    assert_eq!(*kinds[2], le(aff(&m, &[("u(1)", -1.0)], 0.0)));
    assert_eq!(*kinds[3], le(aff(&m, &[("u(2)", -1.0)], 0.0)));
    assert_eq!(
        *kinds[4],
        ItemKind::MustAffine {
            f: aff(&m, &[("x", 1.0), ("u(1)", -1.0)], 0.0),
            rel: Rel::Eq
        }
    );
    assert_eq!(
        *kinds[5],
        ItemKind::MustLogic {
            expr: BoolExpr::Implies(
                Box::new(BoolExpr::Var(id(&m, "b"))),
                Box::new(BoolExpr::Cmp(aff(&m, &[("x", 1.0)], 0.0), Rel::Le))
            )
        }
    );
    assert_eq!(
        *kinds[6],
        le(aff(&m, &[("u(1)", 1.0), ("u(2)", 1.0)], -1.0))
    );
}

#[test]
fn parameters_in_any_order_and_in_bounds() {
    let (m, _) = model_of(
        "INTERFACE {
           STATE { REAL x [-2*pi, hi]; }
           PARAMETER { REAL hi = 2*e + 1; REAL e = 0.5; REAL Je = 0.2, Jv = 0.8; BOOL f = TRUE; }
         }
         IMPLEMENTATION { CONTINUOUS { x = (Je + Jv)*x + 2^3^2; } }",
    );
    assert_eq!(
        (m.vars[0].lo, m.vars[0].hi),
        (-2.0 * std::f64::consts::PI, 2.0)
    );
    match &m.items[0].kind {
        ItemKind::Continuous { f, .. } => assert_eq!(*f, aff(&m, &[("x", 1.0)], 64.0)),
        k => panic!("{k:?}"),
    }
}

#[test]
fn compound_cast_becomes_a_logic_defined_aux() {
    let (m, _) = model_of(
        "INTERFACE { STATE { REAL x [-5, 5]; } INPUT { BOOL a, b; } }
         IMPLEMENTATION { CONTINUOUS { x = 0.5*x + 2*(REAL (a & ~b)); } }",
    );
    let c = id(&m, "_cast1");
    assert_eq!(m.vars[c].ty, compiler::ir::VarType::Bool);
    let logic: Vec<_> = m
        .items
        .iter()
        .filter_map(|i| match &i.kind {
            ItemKind::Logic { d, expr } => Some((*d, expr.clone())),
            _ => None,
        })
        .collect();
    let (a, b) = (id(&m, "a"), id(&m, "b"));
    assert_eq!(
        logic,
        vec![(
            c,
            BoolExpr::And(vec![
                BoolExpr::Var(a),
                BoolExpr::Not(Box::new(BoolExpr::Var(b)))
            ])
        )]
    );
    let upd = m
        .items
        .iter()
        .find_map(|i| match &i.kind {
            ItemKind::Continuous { f, .. } => Some(f.clone()),
            _ => None,
        })
        .unwrap();
    assert_eq!(upd, aff(&m, &[("x", 0.5), ("_cast1", 2.0)], 0.0));
}
