//! MIQP presolve: unit cases for each reduction, random small MIQPs against brute force
//! (original vs reduced + postsolve: same status, same optimum, postsolved points feasible,
//! objective identity), and the UAV hybrid MPC problem (a real reduction).
#![allow(non_snake_case, clippy::needless_range_loop)]

mod common;

use common::brute::{brute_force_each, qp_disagreements, Qp};
use common::random::{random_miqp, Options};
use common::{randn, rel_violation, uav, INF};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use runtime::miqp::presolve::{presolve, PresolveOutcome, PresolveSettings, Presolved};
use runtime::miqp::Miqp;
use runtime::qp::{ClarabelQp, QpSolver, QpStatus};

fn reduced(p: &Miqp, s: &PresolveSettings) -> Presolved {
    match presolve(p, s).expect("valid problem") {
        PresolveOutcome::Reduced(r) => r,
        PresolveOutcome::Infeasible { reason } => panic!("unexpected infeasible: {reason}"),
    }
}

/// Objective identity and postsolve/reduce round trip at a point.
fn check_identity(p: &Miqp, pre: &Presolved, xr: &[f64], label: &str) {
    let x = pre.postsolve(xr);
    assert_eq!(x.len(), p.n());
    let a = p.objective(&x);
    let b = pre.problem.objective(xr);
    assert!(
        (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0),
        "{label}: objective {a} original vs {b} reduced"
    );
    assert_eq!(pre.reduce(&x), xr.to_vec(), "{label}: reduce(postsolve)");
}

/// Brute-force results of the original and the reduced problem agree: both infeasible (false)
/// or the same optimum within 1e-6 relative (true).
fn same_optimum<T>(
    original: Option<&(f64, T)>,
    reduced: Option<&(f64, T)>,
    pre: &Presolved,
    label: &str,
) -> bool {
    match (original, reduced) {
        (None, None) => false,
        (Some((a, _)), Some((b, _))) => {
            assert!(
                (a - b).abs() <= 1e-6 * a.abs().max(1.0),
                "{label}: original optimum {a}, reduced {b} ({:?})",
                pre.stats
            );
            true
        }
        (a, b) => panic!(
            "{label}: original {:?} reduced {:?} ({:?})",
            a.map(|r| r.0),
            b.map(|r| r.0),
            pre.stats
        ),
    }
}

// ---------------------------------------------------------------------------------------------
// unit cases

#[test]
fn propagation_fixes_a_binary() {
    // x in [0, 2], x + 10 d <= 5: d = 1 would need x <= -5. The cost pulls d toward 1.
    let mut p = Miqp::new("prop");
    let x = p.add_var("x", 0.0, 2.0);
    let d = p.add_binary("d");
    let e = p.add_binary("e");
    p.add_row("bigm", vec![(x, 1.0), (d, 10.0)], -INF, 5.0);
    // e is coupled to x by a row that stays: x - 3 e >= -2.5
    p.add_row("link", vec![(x, 1.0), (e, -3.0)], -2.5, INF);
    p.q[d] = -5.0;
    p.q[e] = -1.0;
    p.add_quadratic(x, x, 1.0);
    p.q[x] = -1.0;
    let s = PresolveSettings {
        dual_fixing: false,
        remove_isolated: false,
        ..Default::default()
    };
    let pre = reduced(&p, &s);
    assert_eq!(pre.value[d], Some(0.0), "{:?}", pre.stats);
    assert_eq!(pre.value[x], None);
    assert_eq!(pre.value[e], None);
    assert_eq!(pre.stats.fixed_binaries, 1);
    assert_eq!(pre.kept, vec![x, e]);
    assert_eq!(pre.problem.binaries(), vec![1]);
    // the big-M row is now x <= 5: redundant over x in [0, 2]
    assert_eq!(pre.row_kept, vec![1]);
    check_identity(&p, &pre, &[1.5, 1.0], "prop");
    check_identity(&p, &pre, &[0.3, 0.0], "prop");
    // hint mapping: [d, e] -> [e]; disagreeing with the fixing -> None
    assert_eq!(pre.reduce_hint(&[0.0, 1.0]), Some(vec![1.0]));
    assert_eq!(pre.reduce_hint(&[1.0, 1.0]), None);
    assert_eq!(pre.reduce_hint(&[0.0]), None);
}

#[test]
fn nearly_redundant_rows_are_kept() {
    // x, y in [0, 1]: x + y <= 2 is redundant, x + y <= 2 - 1e-6 is not (and x + y >= 1e-6)
    let mut p = Miqp::new("nearly");
    let x = p.add_var("x", 0.0, 1.0);
    let y = p.add_var("y", 0.0, 1.0);
    p.add_row("redundant", vec![(x, 1.0), (y, 1.0)], -INF, 2.0);
    p.add_row("nearly", vec![(x, 1.0), (y, 1.0)], 1e-6, 2.0 - 1e-6);
    p.add_row("nearly2", vec![(x, 2.0), (y, -1.0)], -1.0 + 1e-6, INF);
    p.add_quadratic(x, y, 1.0);
    let s = PresolveSettings {
        duplicate_rows: false,
        ..Default::default()
    };
    let pre = reduced(&p, &s);
    assert_eq!(pre.row_kept, vec![1, 2], "{:?}", pre.stats);
    assert_eq!(pre.problem.rows[0].lo, 1e-6);
    assert_eq!(pre.problem.rows[0].hi, 2.0 - 1e-6);
}

#[test]
fn redundant_big_m_row_is_removed() {
    // x in [-1, 1]: x - 10 d <= 3 holds for every d; x - 10 d <= 0.5 does not.
    let mut p = Miqp::new("redundant");
    let x = p.add_var("x", -1.0, 1.0);
    let d = p.add_binary("d");
    p.add_row("loose", vec![(x, 1.0), (d, -10.0)], -INF, 3.0);
    p.add_row("tight", vec![(x, 1.0), (d, -10.0)], -INF, 0.5);
    // a two-sided row whose lower side is redundant: -100 <= x + d <= 1.5
    p.add_row("two", vec![(x, 1.0), (d, 1.0)], -100.0, 1.5);
    p.add_quadratic(x, x, 1.0);
    p.add_quadratic(x, d, 0.5);
    p.q[x] = -2.0;
    p.q[d] = 0.3;
    let pre = reduced(&p, &PresolveSettings::default());
    assert_eq!(pre.row_kept, vec![1, 2], "{:?}", pre.stats);
    assert_eq!(pre.problem.rows[1].lo, -INF);
    assert_eq!(pre.problem.rows[1].hi, 1.5);
    assert_eq!(pre.stats.dropped_sides, 1);
    assert_eq!(pre.problem.n(), 2);
    check_identity(&p, &pre, &[0.5, 1.0], "redundant");
}

#[test]
fn isolated_variables_removed_at_their_optimum() {
    let mut p = Miqp::new("isolated");
    let a = p.add_binary("a"); // q = -1: best at 1
    let b = p.add_binary("b"); // 1/2 4 b^2 - 1 b: f(1) = 1 > 0: best at 0
    let y = p.add_var("y", -1.0, 3.0); // 1/2 2 y^2 - 8 y: argmin 4, clipped to 3
    let z = p.add_var("z", -INF, INF); // 1/2 z^2 + 2 z: argmin -2
    let w = p.add_var("w", 0.0, INF); // linear cost 1, bounded below: at 0
    let x = p.add_var("x", -5.0, 5.0); // coupled to c by P: kept
    let c = p.add_binary("c");
    p.q[a] = -1.0;
    p.add_quadratic(b, b, 4.0);
    p.q[b] = -1.0;
    p.add_quadratic(y, y, 2.0);
    p.q[y] = -8.0;
    p.add_quadratic(z, z, 1.0);
    p.q[z] = 2.0;
    p.q[w] = 1.0;
    p.add_quadratic(x, x, 1.0);
    p.add_quadratic(x, c, 1.0);
    p.q[c] = -0.5;
    p.c = 0.25;
    let s = PresolveSettings {
        dual_fixing: false,
        ..Default::default()
    };
    let pre = reduced(&p, &s);
    assert_eq!(pre.value[a], Some(1.0));
    assert_eq!(pre.value[b], Some(0.0));
    assert_eq!(pre.value[y], Some(3.0));
    assert_eq!(pre.value[z], Some(-2.0));
    assert_eq!(pre.value[w], Some(0.0));
    assert_eq!(pre.kept, vec![x, c]);
    assert_eq!(pre.stats.removed_isolated, 5);
    check_identity(&p, &pre, &[0.7, 1.0], "isolated");
    // the objective constant absorbed the removed terms: -1 + 0 + (9 - 24) + (2 - 4) + 0
    assert!((pre.problem.c - (0.25 - 1.0 - 15.0 - 2.0)).abs() < 1e-12);
}

#[test]
fn unbounded_direction_is_kept() {
    let mut p = Miqp::new("unbounded");
    let x = p.add_var("x", -INF, INF);
    let y = p.add_var("y", -INF, 4.0);
    p.q[x] = 1.0; // no quadratic cost, no row: unbounded below
    p.q[y] = 2.0; // bounded above only, cost pulls down: unbounded
    let pre = reduced(&p, &PresolveSettings::default());
    assert_eq!(pre.kept, vec![x, y]);
    assert_eq!(pre.problem.var_bounds(), (vec![-INF, -INF], vec![INF, 4.0]));
}

#[test]
fn infeasibility_is_detected() {
    // continuous row out of reach
    let mut p = Miqp::new("inf1");
    let x = p.add_var("x", 0.0, 1.0);
    let y = p.add_var("y", 0.0, 1.0);
    p.add_row("r", vec![(x, 1.0), (y, 1.0)], 3.0, INF);
    assert!(matches!(
        presolve(&p, &PresolveSettings::default()).unwrap(),
        PresolveOutcome::Infeasible { .. }
    ));
    // binaries: d1 + d2 >= 1, d1 - d2 = 0 via propagation chain with d2 <= 0 forced
    let mut p = Miqp::new("inf2");
    let d1 = p.add_binary("d1");
    let d2 = p.add_binary("d2");
    let x = p.add_var("x", 0.0, 1.0);
    p.add_row("or", vec![(d1, 1.0), (d2, 1.0)], 1.0, INF);
    p.add_row("eq", vec![(d1, 1.0), (d2, -1.0)], 0.0, 0.0);
    p.add_row("off", vec![(x, 1.0), (d2, 5.0)], -INF, 2.0);
    match presolve(&p, &PresolveSettings::default()).unwrap() {
        PresolveOutcome::Infeasible { reason } => {
            // the message names the row or variable that proved it
            let m = reason.to_string();
            assert!(m.contains("row ") || m.contains("variable "), "{m}");
        }
        PresolveOutcome::Reduced(r) => panic!("not detected: {:?}", r.stats),
    }
    // a binary whose bounds exclude 0 and 1
    let mut p = Miqp::new("inf3");
    let d = p.add_binary("d");
    p.vars[d].lb = 0.2;
    p.vars[d].ub = 0.8;
    assert!(matches!(
        presolve(&p, &PresolveSettings::default()).unwrap(),
        PresolveOutcome::Infeasible { .. }
    ));
    // an empty row violated by constants after fixing
    let mut p = Miqp::new("inf4");
    let x = p.add_var("x", 2.0, 2.0);
    p.add_row("r", vec![(x, 1.0), (x, 1.0)], -INF, 3.0);
    assert!(matches!(
        presolve(&p, &PresolveSettings::default()).unwrap(),
        PresolveOutcome::Infeasible { .. }
    ));
    // the same row with bound 4 is fine (repeated indices are summed: 2 x = 4)
    p.rows[0].hi = 4.0;
    let pre = reduced(&p, &PresolveSettings::default());
    assert_eq!(pre.problem.n(), 0);
    assert_eq!(pre.problem.m(), 0);
    assert_eq!(pre.postsolve(&[]), vec![2.0]);
}

#[test]
fn singleton_and_duplicate_rows() {
    let mut p = Miqp::new("single");
    let x = p.add_var("x", -10.0, 10.0);
    let y = p.add_var("y", -10.0, 10.0);
    let d = p.add_binary("d");
    p.add_row("s1", vec![(x, 2.0)], -3.0, 4.0); // x in [-1.5, 2]
    p.add_row("s2", vec![(d, -4.0)], -INF, -1.0); // d >= 1/4: d = 1
    p.add_row("r", vec![(x, 1.0), (y, 1.0), (d, 1.0)], -INF, 5.0);
    p.add_row("r2", vec![(x, -2.0), (y, -2.0)], -6.0, INF); // -2 (x + y) >= -6: x + y <= 3
    p.add_row("r3", vec![(x, 3.0), (y, 3.0), (d, 3.0)], -9.0, INF); // x + y >= -4
    p.add_quadratic(x, y, 0.5);
    p.add_quadratic(x, x, 1.0);
    p.add_quadratic(y, y, 1.0);
    let pre = reduced(&p, &PresolveSettings::default());
    assert_eq!(pre.value[d], Some(1.0));
    assert_eq!(pre.problem.var_bounds().0[0], -1.5);
    assert_eq!(pre.problem.var_bounds().1[0], 2.0);
    // r, r2, r3 have the free part x + y (times 1, -2, 3): one row remains, -4 <= x + y <= 3
    assert_eq!(pre.problem.m(), 1, "{:?}", pre.problem.rows);
    let row = &pre.problem.rows[0];
    let f = row.coeffs[0].1;
    assert_eq!(row.coeffs.len(), 2);
    let (lo, hi) = if f > 0.0 {
        (row.lo / f, row.hi / f)
    } else {
        (row.hi / f, row.lo / f)
    };
    assert!(
        (lo + 4.0).abs() < 1e-12 && (hi - 3.0).abs() < 1e-12,
        "{row:?}"
    );
    assert_eq!(pre.stats.duplicate_rows, 2);
    assert_eq!(pre.stats.singleton_rows, 2);
    check_identity(&p, &pre, &[1.0, 1.0], "single");
}

/// A singleton row whose bound overflows (`1e-300 x >= 1e10`, so `x >= 1e310`) is kept as a
/// row, never a variable fixed at infinity; the solve ends in a status, never in an incumbent
/// with a NaN objective (fuzz finding 15). A huge but finite fixing takes the midpoint
/// without overflow.
#[test]
fn overflowing_singleton_bound_is_not_a_fixing() {
    let mut p = Miqp::new("overflow");
    let x = p.add_var("x", 0.0, INF);
    let y = p.add_var("y", -1e308, 1e308);
    p.add_row("tiny", vec![(x, 1e-300)], 1e10, INF);
    p.add_row("huge", vec![(y, 1.0)], 1e308 * (1.0 - 1e-16), INF);
    let pre = reduced(&p, &PresolveSettings::default());
    assert!(
        pre.value.iter().flatten().all(|v| v.is_finite()),
        "{:?}",
        pre.value
    );
    assert_eq!(pre.value[x], None);
    let r = runtime::miqp::solve(&p, &Default::default()).unwrap();
    if r.x.is_some() {
        assert!(r.objective.is_finite(), "{r:?}");
    }
}

#[test]
fn dual_fixing() {
    // d appears only in x - 5 d <= 1 (raising d only relaxes it) and costs -1: d = 1.
    // e appears only in x + 5 e <= 4 (lowering e only relaxes it) and costs +1: e = 0.
    // f (cost -1) is held down by the row x + f <= 3: not fixed.
    let mut p = Miqp::new("dual");
    let x = p.add_var("x", -10.0, 10.0);
    let d = p.add_binary("d");
    let e = p.add_binary("e");
    let f = p.add_binary("f");
    p.add_row("r", vec![(x, 1.0), (d, -5.0)], -INF, 1.0);
    p.add_row("r2", vec![(x, 1.0), (e, 5.0)], -INF, 4.0);
    p.add_row("r3", vec![(x, 1.0), (f, 1.0)], -INF, 3.0);
    p.add_quadratic(x, x, 1.0);
    p.q[x] = -3.0;
    p.q[d] = -1.0;
    p.q[e] = 1.0;
    p.q[f] = -1.0;
    let s = PresolveSettings {
        remove_isolated: false,
        ..Default::default()
    };
    let pre = reduced(&p, &s);
    assert_eq!(pre.value[d], Some(1.0));
    assert_eq!(pre.value[e], Some(0.0));
    assert_eq!(pre.value[f], None);
    assert_eq!(pre.stats.dual_fixed, 2);
    let no = PresolveSettings {
        dual_fixing: false,
        binary_choice: false,
        remove_isolated: false,
        ..Default::default()
    };
    assert_eq!(reduced(&p, &no).problem.binaries().len(), 3);
    // g is cheaper at 0, but only g = 1 lets x reach its optimum 5 (x - 10 g <= 1): kept
    let mut p = Miqp::new("dual2");
    let x = p.add_var("x", 0.0, 10.0);
    let g = p.add_binary("g");
    p.add_row("r", vec![(x, 1.0), (g, -10.0)], -INF, 1.0);
    p.add_quadratic(x, x, 2.0);
    p.q[x] = -10.0;
    p.q[g] = 0.1;
    let pre = reduced(&p, &PresolveSettings::default());
    assert_eq!(pre.value[g], None, "{:?}", pre.stats);
    // with a cost making 1 no worse, g = 1 is optimal and fixed
    p.q[g] = -0.1;
    let pre = reduced(&p, &PresolveSettings::default());
    assert_eq!(pre.value[g], Some(1.0), "{:?}", pre.stats);
}

#[test]
fn unused_indicator_removed() {
    // d <=> [x + y <= 1] (d = 1: x + y <= 1, d = 0: x + y >= 1 + eps), used by nothing else;
    // e <=> [x <= 0]
    let build = |eps: f64| {
        let mut p = Miqp::new("indicator");
        let x = p.add_var("x", -2.0, 2.0);
        let y = p.add_var("y", -2.0, 2.0);
        let d = p.add_binary("d");
        let e = p.add_binary("e");
        p.add_row("up", vec![(x, 1.0), (y, 1.0), (d, 5.0)], -INF, 6.0);
        p.add_row(
            "lo",
            vec![(x, 1.0), (y, 1.0), (d, 5.0 + eps)],
            1.0 + eps,
            INF,
        );
        // e <=> [x <= 0] is an indicator too, but a logic row uses it with d
        p.add_row("e_up", vec![(x, 1.0), (e, 4.0)], -INF, 4.0);
        p.add_row("e_lo", vec![(x, 1.0), (e, 2.0)], 0.0, INF);
        p.add_row("use", vec![(e, 1.0), (d, -1.0)], -INF, 0.0);
        p.add_quadratic(x, x, 1.0);
        p.add_quadratic(y, y, 1.0);
        p.add_quadratic(x, y, 0.3);
        p.q[x] = -1.0;
        p.add_quadratic(d, d, 0.2);
        p.q[d] = -0.1;
        (p, d, e)
    };
    // without "use", d is removable; with it, d is not
    let (mut p, d, e) = build(0.0);
    p.rows.pop();
    let pre = reduced(&p, &PresolveSettings::default());
    assert_eq!(pre.stats.free_indicators, 2, "{:?}", pre.stats);
    assert_eq!(pre.problem.binaries().len(), 0);
    assert_eq!(pre.indicators.len(), 2);
    for (xv, yv, want) in [(0.2, 0.3, 1.0), (1.5, 0.5, 0.0), (-2.0, 2.0, 1.0)] {
        let x = pre.postsolve(&[xv, yv]);
        assert_eq!(x[d], want, "x + y = {}", xv + yv);
        assert_eq!(x[e], if xv <= 0.0 { 1.0 } else { 0.0 }, "x = {xv}");
        assert!(rel_violation(&p, &x) <= 1e-12);
        check_identity(&p, &pre, &[xv, yv], "indicator");
    }
    assert_eq!(pre.reduce_hint(&[1.0, 0.0]), Some(vec![]));
    let (p, _, _) = build(0.0);
    let pre = reduced(&p, &PresolveSettings::default());
    assert_eq!(pre.stats.free_indicators, 0, "{:?}", pre.stats);
    assert_eq!(pre.problem.binaries().len(), 2);
    // with a gap eps = 1e-6 the indicator stays unless the gap is allowed
    let (mut p, d, _) = build(1e-6);
    p.rows.pop();
    let pre = reduced(&p, &PresolveSettings::default());
    assert!(pre.value[d].is_none() && pre.stats.free_indicators == 1);
    let s = PresolveSettings {
        indicator_gap: 1e-6,
        ..Default::default()
    };
    let pre = reduced(&p, &s);
    assert_eq!(pre.stats.free_indicators, 2);
    let x = pre.postsolve(&[0.5, 0.5 + 4e-7]);
    assert!(rel_violation(&p, &x) <= 5e-7);
    let s = PresolveSettings {
        binary_choice: false,
        ..Default::default()
    };
    assert_eq!(reduced(&p, &s).problem.binaries().len(), 2);
}

#[test]
fn bad_input_and_settings() {
    let mut p = Miqp::new("bad");
    let x = p.add_var("x", 0.0, 1.0);
    p.add_row("r", vec![(x, 1.0), (7, 1.0)], 0.0, 1.0);
    assert!(presolve(&p, &PresolveSettings::default()).is_err());
    p.rows.clear();
    p.q[0] = f64::NAN;
    assert!(presolve(&p, &PresolveSettings::default()).is_err());
    p.q[0] = 0.0;
    let s = PresolveSettings {
        tol: f64::NAN,
        ..Default::default()
    };
    assert!(presolve(&p, &s).is_err());
    // postsolve and reduce never panic on a wrong length
    let pre = reduced(&p, &PresolveSettings::default());
    let _ = pre.postsolve(&[]);
    let _ = pre.reduce(&[]);
}

// ---------------------------------------------------------------------------------------------
// random MIQPs against brute force

fn settings_variant(case: usize) -> PresolveSettings {
    match case % 5 {
        0 => PresolveSettings::default(),
        1 => PresolveSettings {
            write_implied_bounds: false,
            ..Default::default()
        },
        2 => PresolveSettings {
            dual_fixing: false,
            duplicate_rows: false,
            binary_choice: false,
            ..Default::default()
        },
        3 => PresolveSettings {
            max_rounds: 1,
            min_tightening: 0.0,
            ..Default::default()
        },
        _ => PresolveSettings {
            max_rounds: 0,
            ..Default::default()
        },
    }
}

#[test]
fn random_miqps_vs_brute_force() {
    let mut rng = SmallRng::seed_from_u64(2026);
    let mut rng_points = SmallRng::seed_from_u64(7);
    let (mut feasible, mut infeasible, mut detected, mut indicators) = (0, 0, 0, 0);
    let (mut bins_before, mut bins_after, mut rows_before, mut rows_after) = (0, 0, 0, 0);
    let cases = 240;
    for case in 0..cases {
        let nb = rng.random_range(1..=7);
        let nc = rng.random_range(0..=5);
        let tight = case % 3 == 2;
        let o = Options {
            tight,
            presolve_targets: true,
            ..Default::default()
        };
        let p = random_miqp(&mut rng, nc, nb, o);
        let label = format!("case {case} nb {nb} nc {nc}");
        let s = settings_variant(case);
        let reference = brute_force_each(&p, Qp::OursThenClarabel, |_| {});
        let out = presolve(&p, &s).expect("valid");
        bins_before += p.binaries().len();
        rows_before += p.m();
        let pre = match out {
            PresolveOutcome::Infeasible { reason } => {
                assert!(
                    reference.is_none(),
                    "{label}: presolve says infeasible ({reason}), brute force {:?}",
                    reference.as_ref().map(|r| r.0)
                );
                infeasible += 1;
                detected += 1;
                continue;
            }
            PresolveOutcome::Reduced(r) => r,
        };
        bins_after += pre.problem.binaries().len();
        indicators += pre.stats.free_indicators;
        rows_after += pre.problem.m();
        assert!(pre.kept.windows(2).all(|w| w[0] < w[1]), "{label}");
        assert!(pre.row_kept.windows(2).all(|w| w[0] < w[1]), "{label}");
        assert_eq!(pre.kept.len(), pre.problem.n());
        assert_eq!(pre.row_kept.len(), pre.problem.m());
        pre.problem.validate().expect("reduced problem valid");
        // every feasible assignment of the reduced problem maps to a feasible original point
        // with the same objective
        let red = brute_force_each(&pre.problem, Qp::OursThenClarabel, |xr| {
            let x = pre.postsolve(xr);
            let v = rel_violation(&p, &x);
            assert!(v <= 1e-7, "{label}: postsolved point violates by {v}");
            for (j, var) in p.vars.iter().enumerate() {
                if var.binary {
                    assert!(x[j] == 0.0 || x[j] == 1.0, "{label}: binary {j} = {}", x[j]);
                }
            }
            check_identity(&p, &pre, xr, &label);
        });
        if same_optimum(reference.as_ref(), red.as_ref(), &pre, &label) {
            feasible += 1;
        } else {
            infeasible += 1;
        }
        // objective identity at random points
        for _ in 0..5 {
            let xr: Vec<f64> = pre
                .problem
                .vars
                .iter()
                .map(|v| {
                    if v.binary {
                        rng_points.random_range(0..2) as f64
                    } else {
                        3.0 * randn(&mut rng_points)
                    }
                })
                .collect();
            check_identity(&p, &pre, &xr, &label);
        }
    }
    println!(
        "active-set QP optimal at an infeasible point (clarabel: infeasible): {} assignments",
        qp_disagreements()
    );
    println!(
        "{cases} cases: {feasible} feasible, {infeasible} infeasible ({detected} by presolve); \
         binaries {bins_before} -> {bins_after} ({indicators} unused indicators), \
         rows {rows_before} -> {rows_after}"
    );
    assert!(indicators >= 10, "{indicators} unused indicators removed");
    assert!(
        feasible >= 100 && infeasible >= 20,
        "{feasible} {infeasible}"
    );
    assert!(
        detected >= 5,
        "presolve detected {detected} infeasible problems"
    );
    assert!(bins_after < bins_before && rows_after < rows_before);
}

#[test]
fn uav_hybrid_mpc_reduction() {
    let mut uav = uav::new();
    let p = uav
        .posed([0.0; 3], [0.0; 3])
        .expect("the start is feasible");
    let nb = p.binaries().len();
    let mut dt = f64::INFINITY;
    for _ in 0..10 {
        let t = std::time::Instant::now();
        let _ = presolve(&p, &PresolveSettings::default());
        dt = dt.min(t.elapsed().as_secs_f64() * 1e3);
    }
    let pre = reduced(&p, &PresolveSettings::default());
    let q = &pre.problem;
    println!(
        "UAV at (0,0,0): {} vars ({nb} binary), {} rows -> {} vars ({} binary), {} rows in {dt:.2} ms \
         (best of 10, this build); {:?}",
        p.n(),
        p.m(),
        q.n(),
        q.binaries().len(),
        q.m(),
        pre.stats
    );
    assert_eq!(
        (p.n(), nb, p.m()),
        (510, 440, 2000),
        "the posed problem changed"
    );
    assert!(q.binaries().len() < nb, "no binary removed");
    assert!(q.m() < p.m(), "no row removed");
    q.validate().expect("reduced problem valid");
    // the reduced relaxation's optimum maps to an original point at most as infeasible
    let sol = ClarabelQp::new().solve(&q.dense_relaxation());
    assert_eq!(sol.status, QpStatus::Optimal);
    let xr: Vec<f64> = sol.x.iter().copied().collect();
    let x = pre.postsolve(&xr);
    let (vr, vo) = (rel_violation(q, &xr), rel_violation(&p, &x));
    assert!(
        vo <= vr + 1e-7,
        "postsolved relaxation violates by {vo} (reduced {vr})"
    );
    check_identity(&p, &pre, &xr, "uav relaxation");
    // the relaxation bound can only rise (the reduced problem is a restriction of the
    // original relaxation to the integer-implied fixings)
    let full = ClarabelQp::new().solve(&p.dense_relaxation());
    assert_eq!(full.status, QpStatus::Optimal);
    assert!(
        sol.objective + q.c >= full.objective + p.c - 1e-6 * full.objective.abs().max(1.0),
        "reduced relaxation {} below the original {}",
        sol.objective + q.c,
        full.objective + p.c
    );
    // with the compiler's strict-inequality margin allowed as a gap, unused indicators go too
    let s = PresolveSettings {
        indicator_gap: 1e-6,
        ..Default::default()
    };
    let pre_gap = reduced(&p, &s);
    let qg = &pre_gap.problem;
    println!(
        "with indicator_gap 1e-6: {} vars ({} binary), {} rows; {:?}",
        qg.n(),
        qg.binaries().len(),
        qg.m(),
        pre_gap.stats
    );
    assert!(qg.binaries().len() < q.binaries().len());
    let sol = ClarabelQp::new().solve(&qg.dense_relaxation());
    assert_eq!(sol.status, QpStatus::Optimal);
    let xr: Vec<f64> = sol.x.iter().copied().collect();
    let x = pre_gap.postsolve(&xr);
    let (vr, vo) = (rel_violation(qg, &xr), rel_violation(&p, &x));
    assert!(
        vo <= vr + 1e-6,
        "postsolved relaxation violates by {vo} (reduced {vr})"
    );
    check_identity(&p, &pre_gap, &xr, "uav relaxation, gap");
    // other states along the way to the target: a reduction every time, feasibility kept
    let mut checked = 0;
    for pos in [
        [8.0, 8.0, 1.0],
        [15.0, 15.0, 2.0],
        [20.0, 21.0, 3.0],
        [24.0, 24.0, 4.0],
        [30.0, 31.0, 5.0],
    ] {
        let Some(p) = uav.posed(pos, pos) else {
            continue;
        };
        checked += 1;
        let pre = reduced(&p, &PresolveSettings::default());
        let q = &pre.problem;
        println!(
            "UAV at {pos:?}: {} vars ({} binary), {} rows",
            q.n(),
            q.binaries().len(),
            q.m()
        );
        assert!(
            q.binaries().len() < nb && q.m() < p.m(),
            "{pos:?}: {:?}",
            pre.stats
        );
        // the reduced relaxation (one state: this is slow in debug builds)
        let sol = (checked == 1).then(|| ClarabelQp::new().solve(&q.dense_relaxation()));
        if let Some(sol) = sol.filter(|s| s.status == QpStatus::Optimal) {
            let xr: Vec<f64> = sol.x.iter().copied().collect();
            let (vr, vo) = (
                rel_violation(q, &xr),
                rel_violation(&p, &pre.postsolve(&xr)),
            );
            assert!(
                vo <= vr + 1e-7,
                "{pos:?}: postsolved violation {vo} (reduced {vr})"
            );
        }
    }
    assert!(checked >= 2, "only {checked} of the states are feasible");
    // objective identity at random points
    let mut rng = SmallRng::seed_from_u64(5);
    for _ in 0..10 {
        let xr: Vec<f64> = q
            .vars
            .iter()
            .map(|v| {
                if v.binary {
                    rng.random_range(0..2) as f64
                } else {
                    randn(&mut rng)
                }
            })
            .collect();
        check_identity(&p, &pre, &xr, "uav random point");
    }
}

/// Random MIQPs with "states" on top: continuous variables defined by equality chains
/// `s_{k+1} = a s_k + sum b x`, some boxed tightly (their bounds bind: kept as rows), some
/// loosely (implied: the row goes), some only from below, in the cost and in big-M rows with the binaries. Presolve
/// aggregates them; the reduced problem has the original's optimum and postsolved points
/// satisfy the original rows.
#[test]
fn random_state_chains_are_aggregated_exactly() {
    let mut rng = SmallRng::seed_from_u64(2027);
    let (mut aggregated, mut kept_rows, mut feasible) = (0, 0, 0);
    for case in 0..80 {
        let nb = rng.random_range(1..=5);
        let nc = rng.random_range(1..=3);
        let mut p = random_miqp(&mut rng, nc, nb, Options::default());
        let label = format!("case {case} nb {nb} nc {nc}");
        let drivers: Vec<usize> = (0..p.n()).collect();
        let bins = p.binaries();
        let mut prev: Option<usize> = None;
        for k in 0..rng.random_range(1..=4) {
            // tight, loose, or one-sided as inventories are (an infinite bound once made the
            // implied test's tolerance 1e3, and `s >= 0` was dropped)
            let (lo, hi) = match rng.random_range(0..3) {
                0 => (-1.5, 1.5),
                1 => (-1e3, 1e3),
                _ => (0.0, INF),
            };
            let s = p.add_var(format!("s{k}"), lo, hi);
            let mut coeffs = vec![(s, 1.0)];
            if let Some(sp) = prev {
                coeffs.push((sp, -rng.random_range(0.3..0.9)));
            }
            for _ in 0..2 {
                let j = drivers[rng.random_range(0..drivers.len())];
                coeffs.push((j, -rng.random_range(-1.0..1.0)));
            }
            let b = rng.random_range(-0.5..0.5);
            p.add_row(format!("dyn{k}"), coeffs, b, b);
            p.add_quadratic(s, s, rng.random_range(0.1..2.0));
            p.q[s] = randn(&mut rng);
            if let Some(&d) = bins.get(k % bins.len().max(1)) {
                // s <= 1 + 4 (1 - d): a big-M row on the state
                p.add_row(format!("bigm{k}"), vec![(s, 1.0), (d, 4.0)], -INF, 5.0);
            }
            prev = Some(s);
        }
        let s = PresolveSettings::default();
        let reference = brute_force_each(&p, Qp::OursThenClarabel, |_| {});
        let pre = match presolve(&p, &s).expect("valid") {
            PresolveOutcome::Infeasible { reason } => {
                assert!(
                    reference.is_none(),
                    "{label}: presolve says infeasible ({reason})"
                );
                continue;
            }
            PresolveOutcome::Reduced(r) => r,
        };
        aggregated += pre.stats.aggregated;
        kept_rows += pre.stats.aggregated - pre.stats.aggregated_rows;
        pre.problem.validate().expect("reduced problem valid");
        let red = brute_force_each(&pre.problem, Qp::OursThenClarabel, |xr| {
            let x = pre.postsolve(xr);
            let v = rel_violation(&p, &x);
            assert!(v <= 1e-7, "{label}: postsolved point violates by {v}");
            check_identity(&p, &pre, xr, &label);
        });
        if same_optimum(reference.as_ref(), red.as_ref(), &pre, &label) {
            feasible += 1;
        }
    }
    println!(
        "{aggregated} aggregated ({kept_rows} with their bounds as rows), {feasible} feasible"
    );
    assert!(aggregated >= 80 && kept_rows >= 10 && feasible >= 40);
}
