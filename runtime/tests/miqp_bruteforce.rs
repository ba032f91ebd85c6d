//! Branch-and-bound against brute-force enumeration (one QP per binary assignment) on random
//! small MIQPs: same status, optimum within 1e-6 relative.
#![allow(non_snake_case, clippy::needless_range_loop)]

mod common;

use common::brute::{brute_force, Qp};
use common::random::{random_miqp, Options};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use runtime::miqp::{self, Branching, Miqp, MiqpSettings, MiqpStatus};

fn tight_settings() -> MiqpSettings {
    MiqpSettings {
        abs_gap: 1e-9,
        rel_gap: 1e-9,
        ..Default::default()
    }
}

fn check(p: &Miqp, s: &MiqpSettings, reference: Option<f64>, label: &str) -> MiqpStatus {
    let r = miqp::solve(p, s).expect("valid problem");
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
    let (mut feasible, mut infeasible) = (0, 0);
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
        let reference = brute_force(&p, Qp::Ours).map(|b| b.0);
        if nb <= 4 {
            let rc = brute_force(&p, Qp::Clarabel).map(|b| b.0);
            match (reference, rc) {
                (Some(a), Some(b)) => {
                    assert!((a - b).abs() <= 1e-7 * b.abs().max(1.0), "case {case}")
                }
                (a, b) => assert_eq!(a.is_some(), b.is_some(), "case {case}"),
            }
        }
        let st = check(&p, &s, reference, &format!("case {case} nb {nb} nc {nc}"));
        if st == MiqpStatus::Optimal {
            feasible += 1;
        } else {
            infeasible += 1;
        }
        // the node bound without and with more proximal re-centering rounds
        if case % 4 == 1 {
            for rounds in [0, 3] {
                let sr = MiqpSettings {
                    bound_rounds: rounds,
                    ..tight_settings()
                };
                check(
                    &p,
                    &sr,
                    reference,
                    &format!("case {case} (bound_rounds {rounds})"),
                );
            }
        }
        // variants: other branching, no propagation, a (random) warm-start hint
        if case % 4 == 0 {
            let s2 = MiqpSettings {
                branching: Branching::MostFractional,
                propagate: false,
                ..tight_settings()
            };
            check(
                &p,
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
                &p,
                &s3,
                reference,
                &format!("case {case} (pseudocost, no presolve, rounding or linearized bound)"),
            );
            // a partial hint: NaN leaves a binary free
            let hint: Vec<f64> = (0..nb)
                .map(|i| {
                    if i % 3 == 2 {
                        f64::NAN
                    } else {
                        rng.random_range(0..2) as f64
                    }
                })
                .collect();
            let r = miqp::MiqpSolver::new(s.clone())
                .solve(&p, Some(&hint))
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
    }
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
