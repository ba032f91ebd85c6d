//! Each lowering against rows derived by hand from language.md's formulas.

mod common;

use common::*;
use compiler::ir::{BoolExpr, BoundsOverride, ItemKind, Rel, VarKind as K};
use compiler::lower::{build_mld, LowerOptions};
use compiler::mld::{ColumnOrigin, VecKind};
use dsl::ast::SectionKind as S;

const EPS: f64 = 1e-6;

fn lower(b: &Builder) -> compiler::lower::LowerOutput {
    match build_mld(&b.m, &LowerOptions::default()) {
        Ok(o) => o,
        Err(d) => panic!("lowering failed: {d:#?}"),
    }
}

fn errors(b: &Builder) -> Vec<String> {
    match build_mld(&b.m, &LowerOptions::default()) {
        Ok(_) => panic!("lowering should fail"),
        Err(d) => d
            .into_iter()
            .filter(|d| d.is_error())
            .map(|d| d.message)
            .collect(),
    }
}

#[test]
fn ad_big_m_rows() {
    // x in [-10, 10]; d <-> [x - 1 <= 0]: M = 9, m = -11.
    let mut b = Builder::new("ad");
    let x = b.real("x", K::State, -10.0, 10.0);
    let d = b.boolean("d", K::Aux);
    b.item(
        S::Ad,
        "d = x - 1 <= 0",
        ItemKind::Ad {
            d,
            h: aff(&[(x, 1.0)], -1.0),
            given: None,
        },
    );
    let o = lower(&b);
    let m = &o.mld;
    assert_eq!((m.nx, m.nd, m.nz, m.ne), (1, 1, 0, 2));
    // x - 1 <= 9 (1 - d)          ->  x + 9 d <= 10
    // x - 1 >= eps + (-11 - eps) d ->  -x + (-11 - eps) d <= -1 - eps
    assert_rows(
        m,
        &[
            want(&[("x", 1.0), ("d", 9.0)], 10.0),
            want(&[("x", -1.0), ("d", -11.0 - EPS)], -1.0 - EPS),
        ],
    );
    assert!(m.rows.iter().all(|r| r.section == S::Ad && !r.equality));
    assert_eq!(o.big_m.len(), 1);
    assert_eq!((o.big_m[0].lo, o.big_m[0].hi), (-11.0, 9.0));
}

#[test]
fn ad_given_bounds_and_eps_override_computed() {
    // x unbounded, given [min, max, eps] = [-5, 3, 0.01]
    let mut b = Builder::new("adg");
    let x = b.free("x", K::State);
    let d = b.boolean("d", K::Aux);
    b.item(
        S::Ad,
        "d = x <= 0 [-5, 3, 0.01]",
        ItemKind::Ad {
            d,
            h: aff(&[(x, 1.0)], 0.0),
            given: Some(BoundsOverride {
                min: 3.0,
                max: -5.0,
                eps: Some(0.01),
            }),
        },
    );
    let o = lower(&b);
    assert_rows(
        &o.mld,
        &[
            want(&[("x", 1.0), ("d", 3.0)], 3.0),
            want(&[("x", -1.0), ("d", -5.0 - 0.01)], -0.01),
        ],
    );
    // the reversed list is swapped with a warning
    assert!(o.warnings.iter().any(|w| w.message.contains("reversed")));
}

#[test]
fn da_four_rows() {
    // x in [-1, 2]; z = IF d THEN 2 x ELSE -x + 1: (m1, M1) = (-2, 4), (m2, M2) = (-1, 2).
    let mut b = Builder::new("da");
    let x = b.real("x", K::State, -1.0, 2.0);
    let z = b.free("z", K::Aux);
    let d = b.boolean("d", K::Input);
    b.item(
        S::Da,
        "z = IF d THEN 2*x ELSE -x + 1",
        ItemKind::Da {
            z,
            cond: var(d),
            then: aff(&[(x, 2.0)], 0.0),
            then_given: None,
            otherwise: aff(&[(x, -1.0)], 1.0),
            else_given: None,
        },
    );
    let o = lower(&b);
    let m = &o.mld;
    assert_eq!((m.nu, m.nub, m.nd, m.nz, m.ne), (1, 1, 0, 1, 4));
    // d is an input here, so it sits in E1 (moved left by the helper).
    assert_rows(
        m,
        &[
            // (m2 - M1) d + z <= f2:  -5 d + z + x <= 1
            want(&[("d", -5.0), ("z", 1.0), ("x", 1.0)], 1.0),
            // (m1 - M2) d - z <= -f2: -4 d - z - x <= -1
            want(&[("d", -4.0), ("z", -1.0), ("x", -1.0)], -1.0),
            // (m1 - M2)(1 - d) + z <= f1: 4 d + z - 2 x <= 4
            want(&[("d", 4.0), ("z", 1.0), ("x", -2.0)], 4.0),
            // (m2 - M1)(1 - d) - z <= -f1: 5 d - z + 2 x <= 5
            want(&[("d", 5.0), ("z", -1.0), ("x", 2.0)], 5.0),
        ],
    );
    // derived bounds of z: hull of [-2, 4] and [-1, 2]
    assert_eq!((m.zl[0], m.zu[0]), (-2.0, 4.0));
}

#[test]
fn da_negated_literal_swaps_branches() {
    let mut b = Builder::new("dan");
    let x = b.real("x", K::State, 0.0, 1.0);
    let z = b.free("z", K::Aux);
    let d = b.boolean("d", K::Aux);
    b.item(
        S::Da,
        "z = IF ~d THEN x ELSE 0",
        ItemKind::Da {
            z,
            cond: not(var(d)),
            then: aff(&[(x, 1.0)], 0.0),
            then_given: None,
            otherwise: aff(&[], 0.0),
            else_given: None,
        },
    );
    let m = lower(&b).mld;
    // same as z = IF d THEN 0 ELSE x: (m1, M1) = (0, 0), (m2, M2) = (0, 1)
    assert_eq!(m.nd, 1, "no binary added for a negated literal");
    assert_rows(
        &m,
        &[
            want(&[("d", -0.0 + 0.0 - 0.0), ("z", 1.0), ("x", -1.0)], 0.0),
            want(&[("d", -1.0), ("z", -1.0), ("x", 1.0)], 0.0),
            want(&[("d", 1.0), ("z", 1.0)], 1.0),
            want(&[("z", -1.0)], 0.0),
        ]
        .into_iter()
        .map(|(mut t, r)| {
            t.retain(|_, v| *v != 0.0);
            (t, r)
        })
        .collect::<Vec<_>>(),
    );
}

#[test]
fn da_compound_condition_gets_a_binary() {
    let mut b = Builder::new("dac");
    let x = b.real("x", K::State, 0.0, 1.0);
    let z = b.free("z", K::Aux);
    let d1 = b.boolean("d1", K::Aux);
    let d2 = b.boolean("d2", K::Aux);
    b.item(
        S::Da,
        "z = IF d1 & d2 THEN x ELSE 0",
        ItemKind::Da {
            z,
            cond: and(vec![var(d1), var(d2)]),
            then: aff(&[(x, 1.0)], 0.0),
            then_given: None,
            otherwise: aff(&[], 0.0),
            else_given: None,
        },
    );
    let m = lower(&b).mld;
    assert_eq!(m.nd, 3);
    assert_eq!(m.names.d, vec!["d1", "d2", "_t1"]);
    assert!(matches!(&m.columns.d[2], ColumnOrigin::Added { meaning, .. } if meaning == "d1 & d2"));
    // t <-> d1 & d2: t - d1 <= 0, t - d2 <= 0, d1 + d2 - t <= 1; then the four DA rows on t
    let t = "_t1";
    let mut expected = vec![
        want(&[(t, 1.0), ("d1", -1.0)], 0.0),
        want(&[(t, 1.0), ("d2", -1.0)], 0.0),
        want(&[(t, -1.0), ("d1", 1.0), ("d2", 1.0)], 1.0),
    ];
    // z = IF t THEN x ELSE 0, (m1, M1) = (0, 1), (m2, M2) = (0, 0)
    expected.push(want(&[(t, -1.0), ("z", 1.0)], 0.0));
    expected.push(want(&[("z", -1.0)], 0.0));
    expected.push(want(&[("z", 1.0), ("x", -1.0)], 0.0));
    expected.push(want(&[(t, 1.0), ("z", -1.0), ("x", 1.0)], 1.0));
    assert_rows(&m, &expected);
}

#[test]
fn logic_definition_clauses() {
    // d3 = d1 & ~d2: (~d3 | d1), (~d3 | ~d2), (d3 | ~d1 | d2)
    let mut b = Builder::new("logic");
    let d1 = b.boolean("d1", K::Aux);
    let d2 = b.boolean("d2", K::Aux);
    let d3 = b.boolean("d3", K::Aux);
    b.item(
        S::Logic,
        "d3 = d1 & ~d2",
        ItemKind::Logic {
            d: d3,
            expr: and(vec![var(d1), not(var(d2))]),
        },
    );
    let m = lower(&b).mld;
    assert_eq!(m.nd, 3, "no auxiliary for a small expression");
    assert_rows(
        &m,
        &[
            want(&[("d3", 1.0), ("d1", -1.0)], 0.0),
            want(&[("d3", 1.0), ("d2", 1.0)], 1.0),
            want(&[("d1", 1.0), ("d2", -1.0), ("d3", -1.0)], 0.0),
        ],
    );
    assert!(m.rows.iter().all(|r| r.section == S::Logic));
}

#[test]
fn logic_uses_tseitin_instead_of_exponential_distribution() {
    // d = OR_{i<8} (a_i & b_i): distribution of ~d | e would give 2^8 clauses.
    let mut b = Builder::new("big");
    let mut terms = Vec::new();
    for i in 0..8 {
        let a = b.boolean(&format!("a{i}"), K::Input);
        let c = b.boolean(&format!("b{i}"), K::Input);
        terms.push(and(vec![var(a), var(c)]));
    }
    let d = b.boolean("d", K::Aux);
    b.item(S::Logic, "d = ...", ItemKind::Logic { d, expr: or(terms) });
    let m = lower(&b).mld;
    assert!(m.ne <= 60, "{} rows", m.ne);
    assert!(m.nd > 1);
    // The rows are exact: brute force over the 16 inputs, every assignment has exactly one
    // feasible d vector, and its first entry is the OR.
    let nd = m.nd;
    // every 61st assignment (61 is odd, so all bit patterns of each pair (a_i, b_i) occur)
    for mask in (0u32..(1 << 16)).step_by(61) {
        let u: Vec<f64> = (0..16).map(|i| (mask >> i & 1) as f64).collect();
        let want_d = (0..8).any(|i| mask >> (2 * i) & 1 == 1 && mask >> (2 * i + 1) & 1 == 1);
        // u order: a0 b0 a1 b1 ...
        let mut count = 0;
        for dm in 0u32..(1 << nd) {
            let dv: Vec<f64> = (0..nd).map(|i| (dm >> i & 1) as f64).collect();
            if m.first_violated(&[], &u, &dv, &[], 1e-9).is_none() {
                count += 1;
                assert_eq!(dv[0] == 1.0, want_d, "mask {mask:b}");
            }
        }
        assert_eq!(count, 1, "mask {mask:b}");
    }
}

#[test]
fn linear_is_a_marked_equality() {
    let mut b = Builder::new("lin");
    let x = b.real("x", K::State, 0.0, 1.0);
    let u = b.free("u", K::Input);
    let z = b.free("z", K::Aux);
    b.item(
        S::Linear,
        "z = 2*x + u - 1",
        ItemKind::Linear {
            z,
            f: aff(&[(x, 2.0), (u, 1.0)], -1.0),
        },
    );
    let m = lower(&b).mld;
    assert_rows(
        &m,
        &[
            want(&[("z", 1.0), ("x", -2.0), ("u", -1.0)], -1.0),
            want(&[("z", -1.0), ("x", 2.0), ("u", 1.0)], 1.0),
        ],
    );
    assert!(m.rows.iter().all(|r| r.equality));
    // z's bounds are unbounded (u is), exported as infinite
    assert!(m.zl[0].is_infinite() && m.zu[0].is_infinite());
}

#[test]
fn dynamics_outputs_and_order() {
    // Declared interleaved: BOOL state first, REAL states after; HYSDEL 2 order puts reals first.
    let mut b = Builder::new("dyn");
    let xb = b.boolean("xb", K::State);
    let x1 = b.real("x1", K::State, -1.0, 1.0);
    let x2 = b.real("x2", K::State, -1.0, 1.0);
    let ub = b.boolean("ub", K::Input);
    let u = b.real("u", K::Input, -2.0, 2.0);
    let z = b.free("z", K::Aux);
    let d = b.boolean("d", K::Aux);
    let y = b.free("y", K::Output);
    let yb = b.boolean("yb", K::Output);
    b.item(
        S::Continuous,
        "x1 = 0.9*x1 + z + 0.5",
        ItemKind::Continuous {
            x: x1,
            f: aff(&[(x1, 0.9), (z, 1.0)], 0.5),
        },
    );
    // x2 never updated: next value 0
    b.item(
        S::Automata,
        "xb = ~xb",
        ItemKind::Automata {
            x: xb,
            expr: not(var(xb)),
        },
    );
    b.item(
        S::Linear,
        "z = u",
        ItemKind::Linear {
            z,
            f: aff(&[(u, 1.0)], 0.0),
        },
    );
    b.item(
        S::Output,
        "y = x2 - 2*u + (REAL d) + 3",
        ItemKind::OutputReal {
            y,
            f: aff(&[(x2, 1.0), (u, -2.0), (d, 1.0)], 3.0),
        },
    );
    b.item(
        S::Output,
        "yb = ub & xb",
        ItemKind::OutputBool {
            y: yb,
            expr: and(vec![var(ub), var(xb)]),
        },
    );
    let m = lower(&b).mld;
    assert_eq!(m.names.x, vec!["x1", "x2", "xb"]);
    assert_eq!(m.names.u, vec!["u", "ub"]);
    assert_eq!(m.names.y, vec!["y", "yb"]);
    assert_eq!(
        (m.nxr, m.nxb, m.nur, m.nub, m.nyr, m.nyb),
        (2, 1, 1, 1, 1, 1)
    );
    assert_eq!(m.names.d, vec!["d", "_t1"]);
    assert_eq!(
        m.A.to_rows(),
        vec![vec![0.9, 0.0, 0.0], vec![0.0; 3], vec![0.0, 0.0, -1.0]]
    );
    assert_eq!(m.B3.to_rows(), vec![vec![1.0], vec![0.0], vec![0.0]]);
    assert_eq!(m.B5, vec![0.5, 0.0, 1.0]);
    assert!(m.x_rows[1].is_none() && m.x_rows[0].is_some());
    assert_eq!(m.C.to_rows(), vec![vec![0.0, 1.0, 0.0], vec![0.0; 3]]);
    assert_eq!(m.D1.to_rows(), vec![vec![-2.0, 0.0], vec![0.0, 0.0]]);
    // yb is the added binary t <-> ub & xb
    assert_eq!(m.D2.to_rows(), vec![vec![1.0, 0.0], vec![0.0, 1.0]]);
    assert_eq!(m.D5, vec![3.0, 0.0]);
    assert_eq!(
        (m.xl.clone(), m.xu.clone()),
        (vec![-1.0, -1.0, 0.0], vec![1.0, 1.0, 1.0])
    );
    // derived output bound: y = x2 - 2u + d + 3 in [-1 - 4 + 0 + 3, 1 + 4 + 1 + 3]
    assert_eq!((m.yl[0], m.yu[0]), (-2.0, 9.0));
    // slots map IR ids to MLD places
    assert_eq!(m.slot(xb).map(|s| (s.vec, s.index)), Some((VecKind::X, 2)));
    assert_eq!(m.slot(d).map(|s| (s.vec, s.index)), Some((VecKind::D, 0)));
    m.check_shapes().unwrap();
}

#[test]
fn automata_compound_needs_a_b2_column() {
    let mut b = Builder::new("aut");
    let xb = b.boolean("xb", K::State);
    let e = b.boolean("e", K::Aux);
    b.item(
        S::Automata,
        "xb = xb | e",
        ItemKind::Automata {
            x: xb,
            expr: or(vec![var(xb), var(e)]),
        },
    );
    let m = lower(&b).mld;
    assert_eq!(m.nd, 2);
    assert_eq!(m.B2.to_rows(), vec![vec![0.0, 1.0]]);
    assert_eq!(m.A.to_rows(), vec![vec![0.0]]);
    // t <-> xb | e: (~t | xb | e), (t | ~xb), (t | ~e)
    assert_rows(
        &m,
        &[
            want(&[("_t1", 1.0), ("xb", -1.0), ("e", -1.0)], 0.0),
            want(&[("_t1", -1.0), ("xb", 1.0)], 0.0),
            want(&[("_t1", -1.0), ("e", 1.0)], 0.0),
        ],
    );
}

#[test]
fn must_affine_logic_and_mixed() {
    let mut b = Builder::new("must");
    let x = b.real("x", K::State, -4.0, 6.0);
    let u = b.real("u", K::Input, -1.0, 1.0);
    let d = b.boolean("d", K::Aux);
    b.item(
        S::Must,
        "x + u <= 5",
        ItemKind::MustAffine {
            f: aff(&[(x, 1.0), (u, 1.0)], -5.0),
            rel: Rel::Le,
        },
    );
    b.item(
        S::Must,
        "x == 2*u",
        ItemKind::MustAffine {
            f: aff(&[(x, 1.0), (u, -2.0)], 0.0),
            rel: Rel::Eq,
        },
    );
    b.item(
        S::Must,
        "d -> (x <= 0)",
        ItemKind::MustLogic {
            expr: BoolExpr::Implies(
                Box::new(var(d)),
                Box::new(BoolExpr::Cmp(aff(&[(x, 1.0)], 0.0), Rel::Le)),
            ),
        },
    );
    let o = lower(&b);
    let m = &o.mld;
    assert_eq!(m.names.d, vec!["d", "_ad1"]);
    assert_rows(
        m,
        &[
            want(&[("x", 1.0), ("u", 1.0)], 5.0),
            want(&[("x", 1.0), ("u", -2.0)], 0.0),
            want(&[("x", -1.0), ("u", 2.0)], 0.0),
            // _ad1 <-> [x <= 0], M = 6, m = -4
            want(&[("x", 1.0), ("_ad1", 6.0)], 6.0),
            want(&[("x", -1.0), ("_ad1", -4.0 - EPS)], -EPS),
            // ~d | _ad1
            want(&[("d", 1.0), ("_ad1", -1.0)], 0.0),
        ],
    );
    let eq: Vec<bool> = m.rows.iter().map(|r| r.equality).collect();
    assert_eq!(eq.iter().filter(|e| **e).count(), 2);
}

#[test]
fn comparisons_are_shared_and_plain_must_comparisons_need_no_binary() {
    let mut b = Builder::new("share");
    let x = b.free("x", K::State); // unbounded: a big-M would fail
    let d = b.boolean("d", K::Aux);
    let c = BoolExpr::Cmp(aff(&[(x, 1.0)], -1.0), Rel::Ge);
    b.item(S::Must, "x >= 1", ItemKind::MustLogic { expr: c.clone() });
    let o = lower(&b);
    assert_rows(&o.mld, &[want(&[("x", -1.0)], -1.0)]);
    // with a bounded x, two items using the same comparison share one binary
    let mut b = Builder::new("share2");
    let x = b.real("x", K::State, 0.0, 3.0);
    let e = b.boolean("e", K::Aux);
    let c = BoolExpr::Cmp(aff(&[(x, 1.0)], -1.0), Rel::Ge);
    b.item(
        S::Must,
        "d | x >= 1",
        ItemKind::MustLogic {
            expr: or(vec![var(d), c.clone()]),
        },
    );
    b.item(
        S::Must,
        "e | x >= 1",
        ItemKind::MustLogic {
            expr: or(vec![var(e), c]),
        },
    );
    let _ = d;
    let o = lower(&b);
    assert_eq!(o.mld.nd, 2, "{:?}", o.mld.names.d);
}

#[test]
fn constant_rows_drop_and_false_must_is_an_error() {
    let mut b = Builder::new("const");
    let x = b.real("x", K::State, 0.0, 1.0);
    b.item(
        S::Must,
        "1 <= 2",
        ItemKind::MustAffine {
            f: aff(&[], -1.0),
            rel: Rel::Le,
        },
    );
    b.item(
        S::Must,
        "x <= 1",
        ItemKind::MustAffine {
            f: aff(&[(x, 1.0)], -1.0),
            rel: Rel::Le,
        },
    );
    let o = lower(&b);
    assert_eq!(o.mld.ne, 1);
    assert!(o.warnings.iter().any(|w| w.message.contains("always true")));
    b.item(
        S::Must,
        "3 <= 2",
        ItemKind::MustAffine {
            f: aff(&[], 1.0),
            rel: Rel::Le,
        },
    );
    let d = b.boolean("d", K::Aux);
    b.item(
        S::Must,
        "d & ~d",
        ItemKind::MustLogic {
            expr: and(vec![var(d), not(var(d))]),
        },
    );
    let e = errors(&b);
    assert_eq!(e.len(), 2, "{e:?}");
    assert!(e[0].contains("always false"));
    assert!(e[1].contains("always false"));
}

#[test]
fn logic_always_true_is_reported() {
    let mut b = Builder::new("taut");
    let a = b.boolean("a", K::Input);
    let c = b.boolean("c", K::Input);
    let d = b.boolean("d", K::Aux);
    // (a & c) | ~a | ~c is a tautology the simplifier alone does not see
    b.item(
        S::Logic,
        "d = (a & c) | ~a | ~c",
        ItemKind::Logic {
            d,
            expr: or(vec![and(vec![var(a), var(c)]), not(var(a)), not(var(c))]),
        },
    );
    let o = lower(&b);
    assert!(
        o.warnings
            .iter()
            .any(|w| w.message.contains("logic expression always true")
                && w.message.contains("`d` is always 1")),
        "{:?}",
        o.warnings
    );
    assert_rows(&o.mld, &[want(&[("d", -1.0)], -1.0)]);
}

#[test]
fn unbounded_big_m_is_an_error_naming_variable_and_item() {
    let mut b = Builder::new("unb");
    let x = b.var(
        "x",
        K::State,
        compiler::ir::VarType::Real,
        Some((0.0, f64::INFINITY)),
    );
    let z = b.free("z", K::Aux);
    let d = b.boolean("d", K::Aux);
    b.item(
        S::Linear,
        "z = 2*x",
        ItemKind::Linear {
            z,
            f: aff(&[(x, 2.0)], 0.0),
        },
    );
    b.item(
        S::Ad,
        "d = z <= 3",
        ItemKind::Ad {
            d,
            h: aff(&[(z, 1.0)], -3.0),
            given: None,
        },
    );
    let e = match build_mld(&b.m, &LowerOptions::default()) {
        Err(e) => e,
        Ok(_) => panic!("must fail"),
    };
    let err = e.iter().find(|d| d.is_error()).unwrap();
    assert!(
        err.message.contains("`z` has no upper bound"),
        "{}",
        err.message
    );
    assert!(err.message.contains("d = z <= 3"), "{}", err.message);
    assert!(
        err.notes.iter().any(|n| n.contains("z -> x")),
        "{:?}",
        err.notes
    );
    assert!(
        err.notes.iter().any(|n| n.contains("REAL x [lo, hi]")),
        "{:?}",
        err.notes
    );
}

#[test]
fn cycles_self_reference_bound_through_cycle_and_warning() {
    // self reference: error
    let mut b = Builder::new("self");
    let z = b.free("z", K::Aux);
    b.item(
        S::Linear,
        "z = z + 1",
        ItemKind::Linear {
            z,
            f: aff(&[(z, 1.0)], 1.0),
        },
    );
    let e = errors(&b);
    assert!(
        e.iter()
            .any(|m| m.contains("recursive definition") && m.contains("`z`")),
        "{e:?}"
    );

    // a bound needed through the cycle z1 -> z2 -> z1: error naming the chain
    let mut b = Builder::new("cyc");
    let x = b.real("x", K::State, 0.0, 1.0);
    let z1 = b.free("z1", K::Aux);
    let z2 = b.free("z2", K::Aux);
    let d = b.boolean("d", K::Aux);
    b.item(
        S::Linear,
        "z1 = z2 + x",
        ItemKind::Linear {
            z: z1,
            f: aff(&[(z2, 1.0), (x, 1.0)], 0.0),
        },
    );
    b.item(
        S::Linear,
        "z2 = z1 - x",
        ItemKind::Linear {
            z: z2,
            f: aff(&[(z1, 1.0), (x, -1.0)], 0.0),
        },
    );
    b.item(
        S::Ad,
        "d = z1 <= 0",
        ItemKind::Ad {
            d,
            h: aff(&[(z1, 1.0)], 0.0),
            given: None,
        },
    );
    let e = errors(&b);
    assert!(
        e.iter().any(|m| m.contains("cycle z1 -> z2 -> z1")),
        "{e:?}"
    );

    // the same cycle without a big-M needing it: a warning
    b.m.items.pop();
    let o = lower(&b);
    assert!(o
        .warnings
        .iter()
        .any(|w| w.message.contains("cyclic definitions z1 -> z2 -> z1")
            && w.message.contains("may not be well posed")));
    // a cycle through a LOGIC and an AD definition is also a warning
    let mut b = Builder::new("cyc2");
    let z = b.real("z", K::Aux, -1.0, 1.0);
    let d = b.boolean("d", K::Aux);
    let u = b.real("u", K::Input, -1.0, 1.0);
    b.item(
        S::Ad,
        "d = z <= 0",
        ItemKind::Ad {
            d,
            h: aff(&[(z, 1.0)], 0.0),
            given: None,
        },
    );
    b.item(
        S::Da,
        "z = IF d THEN u ELSE -u",
        ItemKind::Da {
            z,
            cond: var(d),
            then: aff(&[(u, 1.0)], 0.0),
            then_given: None,
            otherwise: aff(&[(u, -1.0)], 0.0),
            else_given: None,
        },
    );
    let o = lower(&b);
    assert!(
        o.warnings
            .iter()
            .any(|w| w.message.contains("cyclic definitions z -> d -> z")),
        "{:?}",
        o.warnings
    );
}

#[test]
fn declared_aux_bounds_win_and_warn_when_not_tight() {
    let mut b = Builder::new("tight");
    let x = b.real("x", K::State, -10.0, 10.0);
    let z = b.real("z", K::Aux, -1.0, 100.0);
    let d = b.boolean("d", K::Aux);
    b.item(
        S::Linear,
        "z = x",
        ItemKind::Linear {
            z,
            f: aff(&[(x, 1.0)], 0.0),
        },
    );
    b.item(
        S::Ad,
        "d = z <= 0",
        ItemKind::Ad {
            d,
            h: aff(&[(z, 1.0)], 0.0),
            given: None,
        },
    );
    let o = lower(&b);
    assert!(o
        .warnings
        .iter()
        .any(|w| w.message.starts_with("bound not tight") && w.message.contains("`z`")));
    assert_eq!((o.mld.zl[0], o.mld.zu[0]), (-1.0, 100.0));
    // the AD uses the declared range: M = 100, m = -1
    assert_eq!((o.big_m[0].lo, o.big_m[0].hi), (-1.0, 100.0));
}

#[test]
fn every_row_and_column_has_a_source() {
    let mut b = Builder::new("src");
    let x = b.real("x", K::State, -1.0, 1.0);
    let d = b.boolean("d", K::Aux);
    let e = b.boolean("e", K::Aux);
    b.item(
        S::Ad,
        "d = x <= 0",
        ItemKind::Ad {
            d,
            h: aff(&[(x, 1.0)], 0.0),
            given: None,
        },
    );
    b.item(
        S::Must,
        "d | e | [x >= 0.5]",
        ItemKind::MustLogic {
            expr: or(vec![
                var(d),
                var(e),
                BoolExpr::Cmp(aff(&[(x, 1.0)], -0.5), Rel::Ge),
            ]),
        },
    );
    let m = lower(&b).mld;
    assert_eq!(m.rows.len(), m.ne);
    for r in &m.rows {
        assert!(r.item.is_some() && r.line >= 10 && !r.text.is_empty());
    }
    assert_eq!(m.rows.iter().filter(|r| r.section == S::Must).count(), 3);
    match &m.columns.d[2] {
        ColumnOrigin::Added { item, meaning } => {
            assert_eq!(*item, 1);
            assert_eq!(meaning, "[-x + 0.5 <= 0]");
        }
        o => panic!("{o:?}"),
    }
}
