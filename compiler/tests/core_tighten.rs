//! `--tighten`: LP over the model's own constraints shrinks big-Ms, reports before/after, and
//! leaves given bounds alone.

mod common;

use common::*;
use compiler::ir::{BoundsOverride, ItemKind, Rel, VarKind as K};
use compiler::lower::{build_mld, LowerOptions};
use compiler::tighten::lower_tightened;
use dsl::ast::SectionKind as S;

fn model(given: bool) -> Builder {
    // x in [-10, 10], u in [-1, 1]; MUST x + u <= 2; d <-> [x - 1 <= 0] (M = 9, m = -11 by
    // intervals; over x <= 3 the LP gives M = 2)
    let mut b = Builder::new("t");
    let x = b.real("x", K::State, -10.0, 10.0);
    let u = b.real("u", K::Input, -1.0, 1.0);
    let d = b.boolean("d", K::Aux);
    let e = b.boolean("e", K::Aux);
    b.item(
        S::Must,
        "x + u <= 2",
        ItemKind::MustAffine {
            f: aff(&[(x, 1.0), (u, 1.0)], -2.0),
            rel: Rel::Le,
        },
    );
    b.item(
        S::Ad,
        "d = x - 1 <= 0",
        ItemKind::Ad {
            d,
            h: aff(&[(x, 1.0)], -1.0),
            given: None,
        },
    );
    b.item(
        S::Ad,
        "e = x <= 0 [-20, 20]",
        ItemKind::Ad {
            d: e,
            h: aff(&[(x, 1.0)], 0.0),
            given: given.then_some(BoundsOverride {
                min: -20.0,
                max: 20.0,
                eps: None,
            }),
        },
    );
    b
}

#[test]
fn lp_tightens_big_m_and_reports_it() {
    let b = model(true);
    let plain = build_mld(&b.m, &LowerOptions::default()).unwrap();
    let (t, rep) = lower_tightened(&b.m, &LowerOptions::default()).unwrap();
    assert_eq!(rep.entries.len(), 2);
    let e = &rep.entries[0];
    assert_eq!(e.text, "d = x - 1 <= 0");
    assert_eq!((e.before.lo, e.before.hi), (-11.0, 9.0));
    assert!(
        (e.after.hi - 2.0).abs() < 1e-4 && e.after.hi >= 2.0,
        "{:?}",
        e.after
    );
    assert!(
        (e.after.lo + 11.0).abs() < 1e-4 && e.after.lo <= -11.0 + 1e-12,
        "{:?}",
        e.after
    );
    // the given [-20, 20] is kept
    assert_eq!(
        (rep.entries[1].after.lo, rep.entries[1].after.hi),
        (-20.0, 20.0)
    );
    // the row x + M d <= 1 + M uses the tightened M
    assert_eq!(plain.mld.E2.get(1, 0), 9.0);
    assert!((t.mld.E2.get(1, 0) - 2.0).abs() < 1e-4);
    assert_eq!(t.mld.ne, plain.mld.ne);
    let text = rep.to_text();
    assert!(text.contains("2 big-M sites, 1 tightened"), "{text}");
    assert!(text.contains("AD line 11: d = x - 1 <= 0"), "{text}");
}

#[test]
fn tightened_model_keeps_the_behaviour_on_a_grid() {
    let b = model(false);
    let plain = build_mld(&b.m, &LowerOptions::default()).unwrap().mld;
    let t = lower_tightened(&b.m, &LowerOptions::default())
        .unwrap()
        .0
        .mld;
    // For every (x, u) on a grid: the set of feasible d vectors is the same.
    for i in 0..=80 {
        let x = -10.0 + 0.25 * i as f64 + 0.01;
        for u in [-1.0, -0.3, 0.4, 1.0] {
            let feas = |m: &compiler::mld::Mld| -> Vec<u32> {
                (0..4u32)
                    .filter(|mask| {
                        let d = [(mask & 1) as f64, (mask >> 1 & 1) as f64];
                        m.first_violated(&[x], &[u], &d, &[], 1e-9).is_none()
                    })
                    .collect()
            };
            assert_eq!(feas(&plain), feas(&t), "x = {x}, u = {u}");
        }
    }
}
