//! Branch-and-bound against brute-force enumeration (one QP per binary assignment) on random
//! small MIQPs: same status, optimum within 1e-6 relative.
#![allow(non_snake_case, clippy::needless_range_loop)]

mod common;

use common::brute::{brute_force, Qp};
use common::random::{random_miqp, Options};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use runtime::miqp::{self, Branching, Miqp, MiqpResult, MiqpSettings, MiqpStatus};

fn tight_settings() -> MiqpSettings {
    MiqpSettings {
        abs_gap: 1e-9,
        rel_gap: 1e-9,
        ..Default::default()
    }
}

fn check(p: &Miqp, s: &MiqpSettings, reference: Option<f64>, label: &str) -> MiqpStatus {
    let r = miqp::solve(p, s).expect("valid problem");
    check_result(p, &r, reference, label)
}

/// `r` against the brute-force optimum `reference` (`None`: infeasible): status, objective,
/// feasibility, the objective at the point, the gap.
fn check_result(p: &Miqp, r: &MiqpResult, reference: Option<f64>, label: &str) -> MiqpStatus {
    match reference {
        None => assert_eq!(
            r.status,
            MiqpStatus::Infeasible,
            "{label}: expected infeasible, got {r:?}"
        ),
        Some(b) => {
            assert_eq!(r.status, MiqpStatus::Optimal, "{label}");
            assert!(
                (r.objective - b).abs() <= 1e-6 * b.abs().max(1.0),
                "{label}: bnb {} brute force {} (nodes {})",
                r.objective,
                b,
                r.nodes
            );
            let x = r.x.as_ref().expect("incumbent");
            assert!(
                p.max_violation(x) <= 1e-6,
                "{label}: violation {}",
                p.max_violation(x)
            );
            assert!((p.objective(x) - r.objective).abs() <= 1e-9 * r.objective.abs().max(1.0));
            assert!(r.gap <= 1e-8, "{label}: gap {}", r.gap);
        }
    }
    r.status
}

#[test]
fn miqp_random_vs_brute_force() {
    let mut rng = SmallRng::seed_from_u64(11);
    let s = tight_settings();
    // the instances (and hints) drawn in order, then checked in parallel
    let mut cases = Vec::new();
    for case in 0..320 {
        // most instances small; a few up to 15 binaries (32768 assignments)
        let nb = if case % 100 == 99 {
            rng.random_range(13..=15)
        } else {
            rng.random_range(1..=9)
        };
        let nc = rng.random_range(0..=6);
        let tight = case % 3 == 2;
        let o = Options {
            tight,
            ..Default::default()
        };
        let p = random_miqp(&mut rng, nc, nb, o);
        // a partial hint: NaN leaves a binary free
        let hint: Option<Vec<f64>> = (case % 4 == 0).then(|| {
            (0..nb)
                .map(|i| {
                    if i % 3 == 2 {
                        f64::NAN
                    } else {
                        rng.random_range(0..2) as f64
                    }
                })
                .collect()
        });
        cases.push((case, nb, nc, p, hint));
    }
    let optimal: Vec<bool> = cases
        .par_iter()
        .map(|(case, nb, nc, p, hint)| {
            let (case, nb, nc) = (*case, *nb, *nc);
            let reference = brute_force(p, Qp::Ours).map(|b| b.0);
            if nb <= 4 {
                let rc = brute_force(p, Qp::Clarabel).map(|b| b.0);
                match (reference, rc) {
                    (Some(a), Some(b)) => {
                        assert!((a - b).abs() <= 1e-7 * b.abs().max(1.0), "case {case}")
                    }
                    (a, b) => assert_eq!(a.is_some(), b.is_some(), "case {case}"),
                }
            }
            let st = check(p, &s, reference, &format!("case {case} nb {nb} nc {nc}"));
            // the node bound without and with more proximal re-centering rounds
            if case % 4 == 1 {
                for rounds in [0, 3] {
                    let sr = MiqpSettings {
                        bound_rounds: rounds,
                        ..tight_settings()
                    };
                    check(
                        p,
                        &sr,
                        reference,
                        &format!("case {case} (bound_rounds {rounds})"),
                    );
                }
            }
            // root cuts before the first node (by default they wait for a larger tree)
            if case % 4 == 2 {
                let mut sc = tight_settings();
                sc.cuts.after_nodes = 0;
                check(p, &sc, reference, &format!("case {case} (cuts at once)"));
            }
            // variants: other branching, no propagation, a (random) warm-start hint
            if case % 4 == 0 {
                let s2 = MiqpSettings {
                    branching: Branching::MostFractional,
                    propagate: false,
                    ..tight_settings()
                };
                check(
                    p,
                    &s2,
                    reference,
                    &format!("case {case} (most fractional, no propagation)"),
                );
                let s3 = MiqpSettings {
                    branching: Branching::Pseudocost,
                    presolve: false,
                    rounding: false,
                    linearized_bound: false,
                    ..tight_settings()
                };
                check(
                    p,
                    &s3,
                    reference,
                    &format!("case {case} (pseudocost, no presolve, rounding or linearized bound)"),
                );
                let hint = hint.as_deref().expect("drawn for every fourth case");
                let r = miqp::MiqpSolver::new(s.clone())
                    .solve(p, Some(hint))
                    .unwrap();
                assert_eq!(
                    r.status == MiqpStatus::Optimal,
                    reference.is_some(),
                    "case {case} hint"
                );
                if let Some(b) = reference {
                    assert!(
                        (r.objective - b).abs() <= 1e-6 * b.abs().max(1.0),
                        "case {case} hint"
                    );
                }
            }
            st == MiqpStatus::Optimal
        })
        .collect();
    let feasible = optimal.iter().filter(|&&o| o).count();
    let infeasible = optimal.len() - feasible;
    assert!(
        feasible >= 150 && infeasible >= 20,
        "feasible {feasible} infeasible {infeasible}"
    );
}

#[test]
fn miqp_limits_and_bad_input() {
    let mut rng = SmallRng::seed_from_u64(12);
    let p = random_miqp(&mut rng, 6, 14, Options::default());
    let s = MiqpSettings {
        node_limit: 3,
        ..tight_settings()
    };
    let r = miqp::solve(&p, &s).unwrap();
    assert!(matches!(
        r.status,
        MiqpStatus::NodeLimit | MiqpStatus::Optimal
    ));
    assert!(r.nodes <= 3);
    if r.status == MiqpStatus::NodeLimit {
        if let Some(x) = &r.x {
            assert!(p.max_violation(x) <= 1e-6);
            assert!(r.best_bound <= r.objective + 1e-9);
        }
    }
    let s = MiqpSettings {
        time_limit_s: 0.0,
        ..tight_settings()
    };
    let r = miqp::solve(&p, &s).unwrap();
    assert_eq!(r.status, MiqpStatus::TimeLimit);
    // bad input
    let mut bad = p.clone();
    bad.q[0] = f64::NAN;
    assert!(miqp::solve(&bad, &tight_settings()).is_err());
    let mut bad = p.clone();
    bad.rows[0].coeffs.push((999, 1.0));
    assert!(miqp::solve(&bad, &tight_settings()).is_err());
    let mut bad = p.clone();
    bad.q.pop();
    assert!(miqp::solve(&bad, &tight_settings()).is_err());
    let mut bad = p.clone();
    bad.add_quadratic(0, 0, -1e3);
    assert!(miqp::solve(&bad, &tight_settings()).is_err());
    let bad_settings = MiqpSettings {
        rel_gap: f64::NAN,
        ..Default::default()
    };
    assert!(miqp::solve(&p, &bad_settings).is_err());
}

#[test]
fn miqp_integral_root_and_fixed_binaries() {
    // min (d0 - 1)^2 + (d1)^2 : root relaxation is integral, one node
    let mut p = Miqp::new("tiny");
    let d0 = p.add_binary("d0");
    let d1 = p.add_binary("d1");
    p.add_quadratic(d0, d0, 2.0);
    p.add_quadratic(d1, d1, 2.0);
    p.q[d0] = -2.0;
    p.c = 1.0;
    let no_presolve = MiqpSettings {
        presolve: false,
        ..tight_settings()
    };
    let r = miqp::solve(&p, &no_presolve).unwrap();
    assert_eq!(r.status, MiqpStatus::Optimal);
    assert_eq!(r.nodes, 1);
    assert!(r.objective.abs() < 1e-12);
    assert_eq!(r.x.unwrap(), vec![1.0, 0.0]);
    // presolve removes both binaries (isolated, at their separable optimum): no node at all
    let r = miqp::solve(&p, &tight_settings()).unwrap();
    assert_eq!(r.status, MiqpStatus::Optimal);
    assert_eq!(r.nodes, 0);
    assert!(r.objective.abs() < 1e-12);
    assert_eq!(r.x.unwrap(), vec![1.0, 0.0]);
    // a binary whose bounds exclude both 0 and 1
    p.vars[d1].lb = 0.2;
    p.vars[d1].ub = 0.8;
    assert_eq!(
        miqp::solve(&p, &tight_settings()).unwrap().status,
        MiqpStatus::Infeasible
    );
}

/// A node QP that the active-set method cannot finish (here: an iteration limit of 1) is solved
/// by clarabel instead: the optimum still equals brute force, and the fallback is counted.
#[test]
fn miqp_node_qp_failures_fall_back_to_clarabel() {
    let mut rng = SmallRng::seed_from_u64(13);
    let mut s = tight_settings();
    s.qp.max_iter = 1;
    let mut fallbacks = 0;
    for case in 0..30 {
        let nb = rng.random_range(2..=6);
        let nc = rng.random_range(1..=4);
        let o = Options {
            tight: case % 2 == 0,
            ..Default::default()
        };
        let p = random_miqp(&mut rng, nc, nb, o);
        let reference = brute_force(&p, Qp::Ours).map(|b| b.0);
        let r = miqp::solve(&p, &s).expect("valid problem");
        fallbacks += r.fallback_solves;
        match reference {
            None => assert_eq!(r.status, MiqpStatus::Infeasible, "case {case}"),
            Some(b) => {
                assert_eq!(r.status, MiqpStatus::Optimal, "case {case}");
                assert!(
                    (r.objective - b).abs() <= 1e-6 * b.abs().max(1.0),
                    "case {case}: bnb {} brute force {b}",
                    r.objective
                );
            }
        }
    }
    assert!(fallbacks > 10, "only {fallbacks} fallback solves");
}

/// Pathological MIQPs (issue 12): huge big-Ms, duplicate and near-parallel rows, degenerate
/// vertices, badly scaled rows, singular costs, free variables. Each, as an LP file, against
/// clarabel brute force over exact 0/1 assignments: same status and optimum, and the reported
/// point with its binaries exactly 0 or 1 meets every row and has the reported objective.
#[test]
fn miqp_pathological_vs_brute_force() {
    let cases: [(&str, &str); 10] = [
        (
            // a relaxation may take b = 6.5e-9 (integral within int_tol) and x = 6.5: wrong
            // optimum 0 once b is rounded; the exact one is 6.45 at b = 1
            "big-M 1e9, x free",
            "min\n obj: 6.45 b - 6.5 x + [ x ^2 ] / 2 + 21.125\nst\n c1: x - 1e9 b <= 0\n\
             bounds\n x free\nbinaries\n b\nend\n",
        ),
        (
            "big-M 1e9, x >= 0",
            "min\n obj: 6.45 b - 6.5 x + [ x ^2 ] / 2 + 21.125\nst\n c1: x - 1e9 b <= 0\n\
             bounds\n x >= 0\nbinaries\n b\nend\n",
        ),
        (
            "two indicators with 1e8 and 1e9, one of them on",
            "min\n obj: 0.01 b1 + 0.02 b2 + [ x ^2 + y ^2 ] / 2 - 3 x - 4 y\nst\n\
             c1: x - 1e9 b1 <= 0\n c2: y - 1e8 b2 <= 0\n c3: b1 + b2 = 1\n\
             bounds\n x free\n y free\nbinaries\n b1\n b2\nend\n",
        ),
        (
            "duplicate and near-parallel rows",
            "min\n obj: [ x ^2 + y ^2 ] / 2 + 2 b\nst\n r1: x + y >= 1\n r2: x + y >= 1\n\
             r3: 2 x + 2 y >= 2\n r4: x + 1.000000000001 y >= 1\n r5: x - 5 b <= 0\n\
             bounds\n -10 <= x <= 10\n -10 <= y <= 10\nbinaries\n b\nend\n",
        ),
        (
            "degenerate vertex: many rows active at the optimum",
            "min\n obj: - x - y + [ x ^2 + y ^2 ] / 2 + 0.1 b1 + 0.1 b2\nst\n r1: x + y <= 1\n\
             r2: x - y <= 0\n r3: - x + y <= 0\n r4: 2 x + 2 y <= 2\n r5: x - b1 <= 0\n\
             r6: y - b2 <= 0\nbounds\n x >= 0\n y >= 0\nbinaries\n b1\n b2\nend\n",
        ),
        (
            "badly scaled row (1e-6 and 1e6 in one row)",
            "min\n obj: [ x ^2 + y ^2 ] / 2 - x + b\nst\n r1: 1e-6 x + 1e6 y - 1e6 b <= 1e-6\n\
             r2: x + y >= 0.5\nbounds\n -1 <= x <= 1\n -1 <= y <= 1\nbinaries\n b\nend\n",
        ),
        (
            "singular cost: a free variable only in an equality row, cost-free binaries",
            "min\n obj: [ x ^2 ] / 2 - x\nst\n r1: y - b1 - b2 = 0\n r2: x - 0.5 y <= 0\n\
             r3: b1 + b2 <= 1\nbounds\n x free\n y free\nbinaries\n b1\n b2\nend\n",
        ),
        (
            "equality with binaries and a fixed continuous",
            "min\n obj: [ x ^2 ] / 2 + b1 + 2 b2 + 3 b3\nst\n r1: b1 + b2 + b3 - x = 0\n\
             bounds\n x = 2\nbinaries\n b1\n b2\n b3\nend\n",
        ),
        (
            "infeasible: binaries cannot reach the row",
            "min\n obj: b1 + b2 + [ x ^2 ] / 2\nst\n r1: b1 + b2 + x >= 3.5\nbounds\n\
             0 <= x <= 1\nbinaries\n b1\n b2\nend\n",
        ),
        (
            // clarabel itself fails on b = 1 (rows 1e9 apart): the reference is by hand,
            // b = 0 needs 1 <= x <= 0.5 and b = 1 needs x >= 1e9 + 1 and x <= 0.5 - 1e9
            "infeasible only for exact binaries (1e9 big-M both ways)",
            "min\n obj: [ x ^2 ] / 2\nst\n r1: x - 1e9 b >= 1\n r2: x + 1e9 b <= 0.5\n\
             bounds\n x free\nbinaries\n b\nend\n",
        ),
    ];
    for (label, text) in cases {
        let p = miqp::lp_format::read_lp(text)
            .unwrap_or_else(|e| panic!("{label}: {e:?}"))
            .miqp;
        let reference = if label.starts_with("infeasible only") {
            None
        } else {
            brute_force(&p, Qp::Clarabel).map(|(obj, _)| obj)
        };
        for s in [MiqpSettings::default(), tight_settings()] {
            let r = miqp::solve(&p, &s).expect("valid problem");
            match reference {
                None => assert_eq!(r.status, MiqpStatus::Infeasible, "{label}: {r:?}"),
                Some(b) => {
                    assert_eq!(r.status, MiqpStatus::Optimal, "{label}: {r:?}");
                    let tol = 1e-6 * b.abs().max(1.0);
                    assert!(
                        (r.objective - b).abs() <= tol,
                        "{label}: ours {} brute force {b}",
                        r.objective
                    );
                    let x = r.x.as_ref().expect("incumbent");
                    for j in p.binaries() {
                        assert!(x[j] == 0.0 || x[j] == 1.0, "{label}: binary {j} = {}", x[j]);
                    }
                    let v = p.max_violation(x);
                    assert!(v <= 1e-6, "{label}: violation {v} at {x:?}");
                    assert!((p.objective(x) - r.objective).abs() <= 1e-9 * b.abs().max(1.0));
                }
            }
        }
    }
    // an unbounded relaxation with a feasible assignment is reported as such
    let p = miqp::lp_format::read_lp(
        "min\n obj: - x + b\nst\n c1: x - b >= 0\nbounds\n x free\nbinaries\n b\nend\n",
    )
    .expect("valid")
    .miqp;
    let r = miqp::solve(&p, &MiqpSettings::default()).expect("valid problem");
    assert_eq!(r.status, MiqpStatus::Unbounded, "{r:?}");
}

/// A node whose feasible set has zero width (`miqp_bench`'s step 3, 240 binaries: inputs at
/// their bounds exactly meet a big-M row): with `c = 1e-2` and no propagation, the dual
/// active-set QP found the bound `u3_y <= 2` violated by 2.6e-9, dependent on its working set
/// with no blocking multiplier, and called the node infeasible, so the search ended "optimal"
/// at 901.04 where 858.81 is feasible. Such a violation within the rounding its dependence
/// carries is now waived. Reference: the default settings' optimum (with propagation).
#[test]
fn miqp_zero_width_node_is_not_pruned() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/zero_width_obstacles.lp"
    ))
    .unwrap();
    let p = miqp::lp_format::read_lp(&text).expect("valid").miqp;
    let base = MiqpSettings {
        rel_gap: 1e-6,
        abs_gap: 1e-6,
        time_limit_s: 60.0,
        ..Default::default()
    };
    let reference = miqp::solve(&p, &base).expect("valid problem");
    assert_eq!(reference.status, MiqpStatus::Optimal);
    assert!(
        (reference.objective - 858.805).abs() < 1e-2,
        "{}",
        reference.objective
    );
    let s = MiqpSettings {
        binary_regularization: 1e-2,
        propagate: false,
        ..base
    };
    let r = miqp::solve(&p, &s).expect("valid problem");
    assert_eq!(r.status, MiqpStatus::Optimal);
    assert!(
        (r.objective - reference.objective).abs() <= 2e-6 * reference.objective,
        "c = 1e-2 without propagation: {} against {}",
        r.objective,
        reference.objective
    );
    let x = r.x.as_ref().expect("incumbent");
    assert!(p.max_violation(x) <= 1e-6);
}

/// Stock variables bounded only from below, defined by equality rows: aggregation took
/// `s0 >= 0` as implied by `s0 = x0 - 59 >= -59`, because the implied test's tolerance was
/// relative to the bounds' magnitude with the infinite one counted as 1e12 (1e3 of slack), and
/// dropped the row: `hysc solve` answered "optimal" at -421 where 675 is the optimum.
#[test]
fn miqp_one_sided_stocks_keep_their_bounds() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/lot_sizing_2.lp"
    ))
    .unwrap();
    let p = miqp::lp_format::read_lp(&text).expect("valid").miqp;
    let r = miqp::solve(&p, &MiqpSettings::default()).expect("valid problem");
    assert_eq!(r.status, MiqpStatus::Optimal);
    assert!((r.objective - 675.0).abs() < 1e-6, "{}", r.objective);
    let x = r.x.as_ref().expect("incumbent");
    assert!(p.max_violation(x) <= 1e-6);
    let (reference, _) = brute_force(&p, Qp::Clarabel).expect("feasible");
    assert!((reference - 675.0).abs() < 1e-6, "{reference}");
}

/// One solver reused over receding-horizon-like sequences: the same `P` and rows with new
/// costs and row bounds (the solver then reloads only `q` and the rows, keeping its dense `P`),
/// then a changed `P`, then that one again; every solve gives the brute-force optimum, with
/// presolve on, off, and past 2 nodes (`presolve_after_nodes`: the solver switches between
/// the posed and the presolved problem along the sequence).
#[test]
fn miqp_reused_solver_over_changing_costs_and_p() {
    let mut rng = SmallRng::seed_from_u64(23);
    let mut solves = 0;
    for case in 0..24 {
        let base = random_miqp(&mut rng, 3, 5, Options::default());
        for (presolve, after) in [(true, None), (false, None), (true, Some(2))] {
            let s = MiqpSettings {
                presolve,
                presolve_after_nodes: after,
                ..tight_settings()
            };
            let mut solver = miqp::MiqpSolver::new(s.clone());
            let mut p = base.clone();
            for step in 0..6 {
                if step > 0 {
                    for q in p.q.iter_mut() {
                        *q += 0.3 * (rng.random::<f64>() - 0.5);
                    }
                    for row in p.rows.iter_mut() {
                        let d = 0.2 * (rng.random::<f64>() - 0.5);
                        if row.lo.is_finite() {
                            row.lo += d;
                        }
                        if row.hi.is_finite() {
                            row.hi += d;
                        }
                    }
                }
                if step == 3 {
                    // a new P: scale the diagonal of the first continuous variable
                    let j = (0..p.n()).find(|&j| !p.vars[j].binary).unwrap();
                    *p.quad.entry((j, j)).or_insert(0.0) += 0.7;
                }
                let label = format!("case {case} presolve {presolve} {after:?} step {step}");
                let reference = brute_force(&p, Qp::OursThenClarabel).map(|(v, _)| v);
                let r = solver.solve(&p, None).expect("valid problem");
                let fresh = miqp::solve(&p, &s).expect("valid problem");
                assert_eq!(r.status, fresh.status, "{label}");
                check_result(&p, &r, reference, &label);
                solves += 1;
            }
        }
    }
    assert_eq!(solves, 24 * 3 * 6);
}

/// `presolve_after_nodes`: a search on the problem as given that passes its node budget is
/// restarted presolved from its incumbent; the result is the brute-force optimum either way,
/// with the nodes of both searches counted (random MIQPs with what presolve looks for, hints
/// half the time).
#[test]
fn miqp_presolve_after_nodes_vs_brute_force() {
    let mut rng = SmallRng::seed_from_u64(31);
    let mut cases = Vec::new();
    for case in 0..120 {
        let nb = rng.random_range(4..=9);
        let nc = rng.random_range(1..=5);
        let o = Options {
            tight: case % 3 == 2,
            presolve_targets: case % 2 == 0,
            ..Default::default()
        };
        let p = random_miqp(&mut rng, nc, nb, o);
        let hint: Option<Vec<f64>> = (case % 2 == 1).then(|| {
            (0..p.binaries().len())
                .map(|_| rng.random_range(0..2) as f64)
                .collect()
        });
        cases.push((case, p, hint));
    }
    let escalated: usize = cases
        .par_iter()
        .map(|(case, p, hint)| {
            let reference = brute_force(p, Qp::Ours).map(|b| b.0);
            let k = 1 + case % 3;
            let s = MiqpSettings {
                presolve_after_nodes: Some(k),
                ..tight_settings()
            };
            let label = format!("case {case} presolve after {k} nodes");
            let mut solver = miqp::MiqpSolver::new(s);
            // a first solve presolves from the start; one of at most k nodes before it makes
            // this one start on the problem as given
            let mut trivial = Miqp::new("one binary");
            let d = trivial.add_binary("d");
            trivial.q[d] = 1.0;
            assert!(solver.solve(&trivial, None).unwrap().nodes <= k);
            let r = solver.solve(p, hint.as_deref()).expect("valid problem");
            check_result(p, &r, reference, &label);
            // presolve statistics only from a presolved (restarted) search
            if r.presolve.is_some() {
                assert!(r.nodes >= k, "{label}: nodes {}", r.nodes);
            }
            usize::from(r.presolve.is_some())
        })
        .sum();
    assert!(
        (20..110).contains(&escalated),
        "{escalated} of 120 searches restarted presolved"
    );
}
