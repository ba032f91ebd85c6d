//! Branch-and-bound against brute-force enumeration (one QP per binary assignment) on random
//! small MIQPs: same status, optimum within 1e-6 relative.
#![allow(non_snake_case, clippy::needless_range_loop)]

use nalgebra::DMatrix;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use runtime::miqp::{self, Branching, Miqp, MiqpSettings, MiqpStatus};
use runtime::qp::{ActiveSetSolver, ClarabelQp, DenseQp, QpSolver, QpStatus};

const INF: f64 = f64::INFINITY;

fn randn(rng: &mut SmallRng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A random MIQP with `nc` continuous variables and `nb` binaries: big-M rows linking them,
/// cardinality rows, random dense rows; some binaries without cost.
fn random_miqp(rng: &mut SmallRng, nc: usize, nb: usize, tight: bool) -> Miqp {
    let mut p = Miqp::new("random");
    let mut cont = Vec::new();
    for i in 0..nc {
        let (l, u) = if rng.random_bool(0.2) {
            (-INF, INF)
        } else {
            (-5.0, 5.0)
        };
        cont.push(p.add_var(format!("x{i}"), l, u));
    }
    let mut bins = Vec::new();
    for k in 0..nb {
        bins.push(p.add_binary(format!("d{k}")));
    }
    let n = nc + nb;
    // objective: continuous part positive definite, binaries costed or not
    let costed: Vec<bool> = (0..nb).map(|_| rng.random_bool(0.5)).collect();
    let G = DMatrix::from_fn(n, n, |_, _| randn(rng));
    let mut Q = &G * G.transpose() * 0.5;
    for k in 0..nb {
        if !costed[k] {
            let j = nc + k;
            for i in 0..n {
                Q[(i, j)] = 0.0;
                Q[(j, i)] = 0.0;
            }
        }
    }
    for i in 0..nc {
        Q[(i, i)] += 0.1;
    }
    let all: Vec<usize> = (0..n).collect();
    p.add_quadratic_block(&all, &Q);
    for j in 0..n {
        p.q[j] = 2.0 * randn(rng);
    }
    p.c = randn(rng);
    // big-M rows: x_i <= 2 + M (1 - d_k), x_i >= -2 - M d_k ...
    let M = 20.0;
    if nc > 0 {
        for k in 0..nb {
            let i = cont[rng.random_range(0..nc)];
            let off = 3.0 * randn(rng);
            if rng.random_bool(0.5) {
                p.add_row(
                    format!("bigm_up{k}"),
                    vec![(i, 1.0), (bins[k], M)],
                    -INF,
                    off + M,
                );
            } else {
                p.add_row(
                    format!("bigm_lo{k}"),
                    vec![(i, 1.0), (bins[k], -M)],
                    off - M,
                    INF,
                );
            }
        }
    }
    // cardinality rows
    if nb > 1 && rng.random_bool(0.7) {
        let lo = rng.random_range(0..=nb / 2) as f64;
        let hi = lo + rng.random_range(0..=nb / 2) as f64;
        p.add_row("card", bins.iter().map(|&j| (j, 1.0)).collect(), lo, hi);
    }
    // pairwise logic rows d_a + d_b <= 1 or d_a >= d_b
    for r in 0..nb / 3 {
        let a = bins[rng.random_range(0..nb)];
        let b = bins[rng.random_range(0..nb)];
        if a != b {
            if rng.random_bool(0.5) {
                p.add_row(format!("excl{r}"), vec![(a, 1.0), (b, 1.0)], -INF, 1.0);
            } else {
                p.add_row(format!("impl{r}"), vec![(a, 1.0), (b, -1.0)], 0.0, INF);
            }
        }
    }
    // integer infeasibility with a feasible relaxation: d_a = d_b on a chain, sum = 1
    if tight && nb >= 2 && rng.random_bool(0.5) {
        let len = rng.random_range(2..=nb.min(4));
        let start = rng.random_range(0..=nb - len);
        for t in 0..len - 1 {
            let (a, b) = (bins[start + t], bins[start + t + 1]);
            p.add_row(format!("chain{t}"), vec![(a, 1.0), (b, -1.0)], 0.0, 0.0);
        }
        let sum: Vec<(usize, f64)> = (0..len).map(|t| (bins[start + t], 1.0)).collect();
        p.add_row("chain_sum", sum, 1.0, 1.0);
    }
    // random dense rows around a random point
    let nr = rng.random_range(0..=3);
    let x0: Vec<f64> = (0..n)
        .map(|j| {
            if j >= nc {
                rng.random_range(0..2) as f64
            } else {
                2.0 * randn(rng)
            }
        })
        .collect();
    for r in 0..nr {
        let a: Vec<(usize, f64)> = (0..n).map(|j| (j, randn(rng))).collect();
        let ax: f64 = a.iter().map(|&(j, v)| v * x0[j]).sum();
        let w = if tight {
            -0.5 - rng.random::<f64>() * 3.0
        } else {
            rng.random::<f64>() * 2.0
        };
        p.add_row(format!("dense{r}"), a, -INF, ax + w);
    }
    p
}

/// Enumerate every binary assignment; returns the best objective (None if all infeasible).
fn brute_force(p: &Miqp, use_clarabel: bool) -> Option<f64> {
    let mut qp: DenseQp = p.dense_relaxation();
    let bins = p.binaries();
    // exact at integers: c/2 d^2 - c/2 d for uncosted binaries (keeps H positive definite)
    for &j in &bins {
        if qp.H[(j, j)] == 0.0 {
            qp.H[(j, j)] = 1.0;
            qp.f[j] -= 0.5;
        }
    }
    let mut ours = ActiveSetSolver::default();
    let mut best: Option<f64> = None;
    for mask in 0u64..(1u64 << bins.len()) {
        for (k, &j) in bins.iter().enumerate() {
            let v = ((mask >> k) & 1) as f64;
            qp.lb[j] = v;
            qp.ub[j] = v;
        }
        let sol = if use_clarabel {
            ClarabelQp::new().solve(&qp)
        } else {
            ours.solve(&qp)
        };
        match sol.status {
            QpStatus::Optimal => {
                let obj = sol.objective + p.c;
                if best.is_none_or(|b| obj < b) {
                    best = Some(obj);
                }
            }
            QpStatus::Infeasible => {}
            s => {
                let c = ClarabelQp::new().solve(&qp);
                let w = ActiveSetSolver::default().solve(&qp);
                panic!("brute force QP failed: {s:?} (clarabel {:?} {}, cold {:?}) mask {mask} n {} m {}\n{qp:?}", c.status, c.objective, w.status, qp.n(), qp.m())
            }
        }
    }
    best
}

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
        let p = random_miqp(&mut rng, nc, nb, tight);
        let reference = brute_force(&p, false);
        if nb <= 4 {
            let rc = brute_force(&p, true);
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
    let p = random_miqp(&mut rng, 6, 14, false);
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
        let p = random_miqp(&mut rng, nc, nb, case % 2 == 0);
        let reference = brute_force(&p, false);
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
