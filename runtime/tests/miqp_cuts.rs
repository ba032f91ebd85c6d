//! Root cuts (`miqp::cuts`): every cut is checked valid by enumeration (for each 0/1
//! assignment, the cut's largest value over the continuous polytope, by clarabel, is at most
//! its right-hand side), on random big-M problems, small lot sizing, facility location and
//! mixed knapsacks; the search with cuts at once matches brute force; cuts close the lot
//! sizing gap that the search alone leaves open.
#![allow(non_snake_case, clippy::needless_range_loop)]

mod common;

use common::brute::{brute_force, fix_assignment, Qp};
use common::random::{random_miqp, Options};
use nalgebra::DMatrix;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use runtime::miqp::cuts::{with_root_cuts, CutSettings, Origin};
use runtime::miqp::lp_format::read_lp;
use runtime::miqp::presolve::{presolve, PresolveOutcome, PresolveSettings};
use runtime::miqp::{self, Miqp, MiqpSettings, MiqpStatus, Row};
use runtime::qp::{ClarabelQp, QpSolver, QpStatus};
use std::time::Instant;

const INF: f64 = f64::INFINITY;

/// Cuts at once, every round, with a low gain threshold: as many cuts as the rounds find.
fn eager() -> MiqpSettings {
    MiqpSettings {
        abs_gap: 1e-9,
        rel_gap: 1e-9,
        cuts: CutSettings {
            after_nodes: 0,
            min_gain: 0.0,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// The rows of `pc` beyond the first `m0`.
fn cuts_of(pc: &Miqp, m0: usize) -> Vec<Row> {
    pc.rows[m0..].to_vec()
}

/// Every cut's maximum over each binary assignment's continuous polytope of `p` is at most
/// its right-hand side (1e-6 relative). Returns the number of (cut, assignment) checks.
fn assert_valid(p: &Miqp, cuts: &[Row], label: &str) -> usize {
    let bins = p.binaries();
    assert!(bins.len() <= 10, "{label}: too many binaries to enumerate");
    let mut qp = p.dense_relaxation();
    let n = p.n();
    qp.H = DMatrix::zeros(n, n);
    let (lb0, ub0) = (qp.lb.clone(), qp.ub.clone());
    let mut checks = 0;
    for mask in 0u64..(1 << bins.len()) {
        if !fix_assignment(&mut qp, &bins, (&lb0, &ub0), mask) {
            continue;
        }
        for (c, cut) in cuts.iter().enumerate() {
            qp.f.fill(0.0);
            for &(j, v) in &cut.coeffs {
                qp.f[j] -= v;
            }
            let sol = ClarabelQp::default().solve(&qp);
            match sol.status {
                QpStatus::Infeasible => break,
                QpStatus::Optimal => {
                    let val = -sol.objective;
                    assert!(
                        val <= cut.hi + 1e-6 * (1.0 + cut.hi.abs() + val.abs()),
                        "{label}: cut {c} {:?} <= {} reaches {val} at assignment {mask:b}",
                        cut.coeffs,
                        cut.hi
                    );
                    checks += 1;
                }
                st => panic!("{label}: cut {c} at assignment {mask:b}: clarabel {st:?}"),
            }
        }
    }
    checks
}

/// Lot sizing over `t` periods: `s_{t-1} + x_t - s_t = d_t`, `x_t <= cap y_t`, stock and
/// production in `[0, inf)` (the stock bounded when `bounded`), set-up, production and holding
/// costs.
fn lot_sizing(rng: &mut SmallRng, t: usize, cap: Option<f64>, bounded: bool) -> Miqp {
    let mut p = Miqp::new("lot");
    let d: Vec<f64> = (0..t).map(|_| rng.random_range(1..10) as f64).collect();
    let total: f64 = d.iter().sum();
    let cap = cap.unwrap_or(total);
    let smax = if bounded { total } else { INF };
    let x: Vec<usize> = (0..t)
        .map(|k| p.add_var(format!("x{k}"), 0.0, INF))
        .collect();
    let s: Vec<usize> = (0..t)
        .map(|k| p.add_var(format!("s{k}"), 0.0, smax))
        .collect();
    let y: Vec<usize> = (0..t).map(|k| p.add_binary(format!("y{k}"))).collect();
    for k in 0..t {
        let mut c = vec![(x[k], 1.0), (s[k], -1.0)];
        if k > 0 {
            c.push((s[k - 1], 1.0));
        }
        p.add_row(format!("bal{k}"), c, d[k], d[k]);
        p.add_row(format!("su{k}"), vec![(x[k], 1.0), (y[k], -cap)], -INF, 0.0);
        p.q[y[k]] = rng.random_range(5..40) as f64;
        p.q[x[k]] = rng.random_range(1..4) as f64;
        p.q[s[k]] = rng.random_range(1..3) as f64;
    }
    p
}

/// Capacitated facility location: `nf` facilities, `nc` customers, `sum_i x_ij = d_j`,
/// `sum_j x_ij <= cap_i y_i`, `x_ij <= d_j y_i`.
fn facility(rng: &mut SmallRng, nf: usize, nc: usize) -> Miqp {
    let mut p = Miqp::new("facility");
    let d: Vec<f64> = (0..nc).map(|_| rng.random_range(1..8) as f64).collect();
    let y: Vec<usize> = (0..nf).map(|i| p.add_binary(format!("y{i}"))).collect();
    let mut x = vec![vec![0; nc]; nf];
    for i in 0..nf {
        for j in 0..nc {
            x[i][j] = p.add_var(format!("x{i}_{j}"), 0.0, INF);
            p.q[x[i][j]] = rng.random_range(1..10) as f64;
            p.add_row(
                format!("vub{i}_{j}"),
                vec![(x[i][j], 1.0), (y[i], -d[j])],
                -INF,
                0.0,
            );
        }
        let cap = rng.random_range(5..20) as f64;
        let mut c: Vec<(usize, f64)> = (0..nc).map(|j| (x[i][j], 1.0)).collect();
        c.push((y[i], -cap));
        p.add_row(format!("cap{i}"), c, -INF, 0.0);
        p.q[y[i]] = rng.random_range(10..40) as f64;
    }
    for j in 0..nc {
        let c: Vec<(usize, f64)> = (0..nf).map(|i| (x[i][j], 1.0)).collect();
        p.add_row(format!("dem{j}"), c, d[j], d[j]);
    }
    p
}

/// `sum w_i y_i + sum a_k x_k <= b` rows over binaries and bounded continuous variables,
/// maximizing value (a minimization of its negative).
fn mixed_knapsack(rng: &mut SmallRng, nb: usize, nc: usize) -> Miqp {
    let mut p = Miqp::new("knapsack");
    let y: Vec<usize> = (0..nb).map(|i| p.add_binary(format!("y{i}"))).collect();
    let x: Vec<usize> = (0..nc)
        .map(|k| p.add_var(format!("x{k}"), 0.0, rng.random_range(1..5) as f64))
        .collect();
    for r in 0..rng.random_range(1..=3) {
        let mut c: Vec<(usize, f64)> = y
            .iter()
            .map(|&j| (j, rng.random_range(3..30) as f64))
            .collect();
        for &k in &x {
            c.push((k, rng.random_range(-3..6) as f64 * 0.5));
        }
        let w: f64 = c.iter().map(|e| e.1.max(0.0)).sum();
        p.add_row(
            format!("k{r}"),
            c,
            -INF,
            (w * rng.random_range(0.3..0.7)).round(),
        );
    }
    for &j in &y {
        p.q[j] = -(rng.random_range(5..40) as f64);
    }
    for &k in &x {
        p.q[k] = -(rng.random_range(1..10) as f64) * 0.5;
    }
    p
}

/// The problems of the validity tests.
fn cases() -> Vec<(String, Miqp)> {
    let mut rng = SmallRng::seed_from_u64(23);
    let mut out = Vec::new();
    for i in 0..24 {
        let nb = rng.random_range(2..=7);
        let nc = rng.random_range(1..=4);
        let o = Options {
            tight: i % 3 == 2,
            ..Default::default()
        };
        out.push((format!("random {i}"), random_miqp(&mut rng, nc, nb, o)));
    }
    for i in 0..12 {
        let t = rng.random_range(3..=7);
        let cap = (i % 3 == 1).then(|| rng.random_range(6..15) as f64);
        out.push((
            format!("lot sizing {i}"),
            lot_sizing(&mut rng, t, cap, i % 2 == 0),
        ));
    }
    for i in 0..8 {
        let nf = rng.random_range(2..=3);
        let nc = rng.random_range(2..=4);
        out.push((format!("facility {i}"), facility(&mut rng, nf, nc)));
    }
    for i in 0..12 {
        let nb = rng.random_range(3..=8);
        let nc = rng.random_range(0..=3);
        out.push((format!("knapsack {i}"), mixed_knapsack(&mut rng, nb, nc)));
    }
    out
}

#[test]
fn cuts_are_valid_for_every_assignment() {
    let s = eager();
    let results: Vec<(usize, usize)> = cases()
        .par_iter()
        .map(|(label, p)| {
            let mut checks = 0;
            let mut found = 0;
            // separated on the problem itself
            if let Some((pc, st)) = with_root_cuts(p, None, None, &s, Instant::now()) {
                let cuts = cuts_of(&pc, p.m());
                assert_eq!(cuts.len(), st.kept, "{label}");
                assert!(
                    st.root_bound_after >= st.root_bound_before - 1e-9,
                    "{label}"
                );
                checks += assert_valid(p, &cuts, label);
                found += cuts.len();
            }
            // separated before presolve and mapped onto the presolved problem
            if let PresolveOutcome::Reduced(pre) =
                presolve(p, &PresolveSettings::default()).unwrap()
            {
                let q = &pre.problem;
                if q.n() > 0 {
                    let origin = Origin {
                        problem: p,
                        presolved: &pre,
                    };
                    if let Some((qc, _)) = with_root_cuts(q, Some(origin), None, &s, Instant::now())
                    {
                        let cuts = cuts_of(&qc, q.m());
                        checks += assert_valid(q, &cuts, &format!("{label} (presolved)"));
                        found += cuts.len();
                    }
                }
            }
            (checks, found)
        })
        .collect();
    let checks: usize = results.iter().map(|r| r.0).sum();
    let with_cuts = results.iter().filter(|r| r.1 > 0).count();
    // the test must see cuts on most problems, not pass by finding none
    assert!(
        with_cuts >= results.len() / 2 && checks >= 1000,
        "{with_cuts} of {} problems with cuts, {checks} checks",
        results.len()
    );
}

#[test]
fn search_with_cuts_at_once_matches_brute_force() {
    let s = eager();
    let mut cut_problems = 0;
    for (label, p) in cases() {
        let reference = brute_force(&p, Qp::OursThenClarabel).map(|b| b.0);
        let r = miqp::solve(&p, &s).unwrap();
        match reference {
            None => assert_eq!(r.status, MiqpStatus::Infeasible, "{label}"),
            Some(b) => {
                assert_eq!(r.status, MiqpStatus::Optimal, "{label}");
                assert!(
                    (r.objective - b).abs() <= 1e-6 * b.abs().max(1.0),
                    "{label}: {} against brute force {b}",
                    r.objective
                );
                assert!(p.max_violation(r.x.as_ref().unwrap()) <= 1e-6, "{label}");
            }
        }
        cut_problems += r.cuts.is_some() as usize;
    }
    assert!(cut_problems >= 20, "cuts kept on {cut_problems} problems");
}

#[test]
fn cuts_close_lot_sizing_at_the_root() {
    // 30 periods as SCIP writes it (big-M = total demand): the search alone leaves a 36 % gap
    // at the root and needs about 10^5 nodes; the (l, S)-type cuts from the balance rows and
    // the set-up rows close it
    let mut rng = SmallRng::seed_from_u64(5);
    for seed in 0..3 {
        let p = lot_sizing(&mut rng, 30, None, false);
        let mut s = MiqpSettings {
            node_limit: 20_000,
            ..Default::default()
        };
        let with = miqp::solve(&p, &s).unwrap();
        assert_eq!(with.status, MiqpStatus::Optimal, "seed {seed}");
        let cs = with.cuts.as_ref().expect("cuts were needed");
        let gap0 = with.objective - cs.root_bound_before;
        let gap1 = with.objective - cs.root_bound_after;
        assert!(gap1 < 0.2 * gap0, "seed {seed}: root gap {gap0} -> {gap1}");
        s.cuts.rounds = 0;
        let without = miqp::solve(&p, &s).unwrap();
        assert!(
            without.nodes > 5 * with.nodes,
            "seed {seed}: {} nodes without cuts, {} with",
            without.nodes,
            with.nodes
        );
        if without.status == MiqpStatus::Optimal {
            assert!((without.objective - with.objective).abs() <= 1e-6 * with.objective);
        }
    }
    // the committed two-period file: same optimum with and without cuts
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/lot_sizing_2.lp"
    ))
    .unwrap();
    let lp = read_lp(&text).unwrap();
    let a = miqp::solve(&lp.miqp, &eager()).unwrap();
    let b = miqp::solve(&lp.miqp, &MiqpSettings::default()).unwrap();
    assert_eq!(a.status, MiqpStatus::Optimal);
    assert!((a.objective - b.objective).abs() <= 1e-6 * b.objective.abs().max(1.0));
}
