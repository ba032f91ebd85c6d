//! Hybrid MPC on hand-built MLDs: branch-and-bound optimum against brute-force enumeration
//! (one clarabel QP per binary assignment), the objective against a simulation of the MLD,
//! validation errors, infeasibility and the closed loop's fallback.
#![allow(non_snake_case, clippy::needless_range_loop)]

mod common;

use common::brute::{brute_force, Qp};
use compiler::mld::{Mat, Mld, RowSource};
use dsl::ast::{SectionKind, Span};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use runtime::miqp::MiqpStatus;
use runtime::mpc::hybrid::{
    run_closed_loop, Applied, Bounds, Formulation, HybridConfig, HybridError, HybridMpc,
    InputError, Reference, ReferenceError, References, Terminal, Weight, Weights,
};

fn src(equality: bool) -> RowSource {
    RowSource {
        section: SectionKind::Ad,
        line: 1,
        text: String::new(),
        part: String::new(),
        equality,
        item: None,
        span: Span::default(),
    }
}

/// Append a row `E2 d + E3 z <= E1 u + E4 x + E5` to `m`.
fn push_row(m: &mut Mld, e1: &[f64], e2: &[f64], e3: &[f64], e4: &[f64], e5: f64, eq: bool) {
    let add = |mat: &mut Mat, v: &[f64]| {
        mat.nrows += 1;
        mat.data.extend_from_slice(v);
    };
    add(&mut m.E1, e1);
    add(&mut m.E2, e2);
    add(&mut m.E3, e3);
    add(&mut m.E4, e4);
    m.E5.push(e5);
    m.rows.push(src(eq));
    m.ne += 1;
}

/// A random piecewise-affine system with `ns` modes selected by `d_i = [h_i' x <= g_i]`
/// (big-M rows with the state box `|x_i| <= xb`), `x+ = A0 x + B u + sum_i (A_i - A0) z_i`
/// where `z_i = d_i x` (nx reals per mode), an optional Boolean state `b+ = d_1`, an output
/// `y = x` (real states) and input box `|u| <= ub`.
fn random_pwa(rng: &mut SmallRng, nxr: usize, nu: usize, ns: usize, boolean_state: bool) -> Mld {
    let nxb = usize::from(boolean_state);
    let nx = nxr + nxb;
    let nz = ns * nxr;
    let xb = 10.0;
    let mut m = Mld::empty("pwa", nx, nu, nxr, ns, nz);
    m.nxr = nxr;
    m.nxb = nxb;
    m.nur = nu;
    m.nyr = nxr;
    m.names.x = (0..nx).map(|i| format!("x{}", i + 1)).collect();
    m.names.u = (0..nu).map(|i| format!("u{}", i + 1)).collect();
    m.names.y = (0..nxr).map(|i| format!("y{}", i + 1)).collect();
    m.names.d = (0..ns).map(|i| format!("d{}", i + 1)).collect();
    m.names.z = (0..nz).map(|i| format!("z{}", i + 1)).collect();
    let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
    for i in 0..nxr {
        for k in 0..nxr {
            m.A.set(i, k, r(-0.6, 0.6));
        }
        for k in 0..nu {
            m.B1.set(i, k, r(-1.0, 1.0));
        }
        m.B5[i] = r(-0.2, 0.2);
        m.C.set(i, i, 1.0);
        m.xl[i] = -xb;
        m.xu[i] = xb;
    }
    if boolean_state {
        m.xl[nxr] = 0.0;
        m.xu[nxr] = 1.0;
    }
    for k in 0..nu {
        m.ul[k] = -1.0;
        m.uu[k] = 1.0;
    }
    let zeros_u = vec![0.0; nu];
    for s in 0..ns {
        // mode dynamics difference
        for i in 0..nxr {
            for k in 0..nxr {
                m.B3.set(i, s * nxr + k, r(-0.5, 0.5));
            }
        }
        // d_s = [h'x <= g]
        let h: Vec<f64> = (0..nxr).map(|_| r(-1.0, 1.0)).collect();
        let g = r(-0.5, 0.5);
        let hx_max: f64 = h.iter().map(|v| v.abs() * xb).sum();
        let Mup = hx_max - g; // h'x - g <= Mup
        let mlo = -hx_max - g; // h'x - g >= mlo
        let eps = 1e-6;
        let mut e4 = vec![0.0; nx];
        let mut d = vec![0.0; ns];
        let z = vec![0.0; nz];
        // d = 1 -> h'x - g <= 0 :  h'x - g <= Mup (1 - d)  ->  Mup d <= -h'x + g + Mup
        for i in 0..nxr {
            e4[i] = -h[i];
        }
        d[s] = Mup;
        push_row(&mut m, &zeros_u, &d, &z, &e4, g + Mup, false);
        // d = 0 -> h'x - g >= eps : h'x - g >= eps + (mlo - eps) d -> (mlo - eps) d <= h'x - g - eps
        e4[..nxr].copy_from_slice(&h[..nxr]);
        d[s] = mlo - eps;
        push_row(&mut m, &zeros_u, &d, &z, &e4, -g - eps, false);
        // z_si = d_s x_i with |x_i| <= xb
        for i in 0..nxr {
            let mut zz = vec![0.0; nz];
            let mut dd = vec![0.0; ns];
            let mut e4 = vec![0.0; nx];
            let zi = s * nxr + i;
            // z <= xb d
            zz[zi] = 1.0;
            dd[s] = -xb;
            push_row(&mut m, &zeros_u, &dd, &zz, &e4, 0.0, false);
            // -z <= xb d
            zz[zi] = -1.0;
            push_row(&mut m, &zeros_u, &dd, &zz, &e4, 0.0, false);
            // z <= x + xb (1 - d): z + xb d <= x + xb
            zz[zi] = 1.0;
            dd[s] = xb;
            e4[i] = 1.0;
            push_row(&mut m, &zeros_u, &dd, &zz, &e4, xb, false);
            // -z <= -x + xb (1 - d)
            zz[zi] = -1.0;
            e4[i] = -1.0;
            push_row(&mut m, &zeros_u, &dd, &zz, &e4, xb, false);
        }
        m.zl.splice(s * nxr..(s + 1) * nxr, vec![-xb; nxr]);
        m.zu.splice(s * nxr..(s + 1) * nxr, vec![xb; nxr]);
    }
    if boolean_state {
        // b+ = d_1
        m.B2.set(nxr, 0, 1.0);
    }
    // the constant rows of E have shape ne x .., fix the column counts
    m.E1.ncols = nu;
    m.E2.ncols = ns;
    m.E3.ncols = nz;
    m.E4.ncols = nx;
    m.check_shapes().expect("hand-built MLD is consistent");
    m
}

fn diag(v: &[f64]) -> Option<Weight> {
    Some(Weight::Diag(v.to_vec()))
}

fn config(m: &Mld, n: usize) -> HybridConfig {
    HybridConfig {
        horizon: n,
        weights: Weights {
            qy: diag(&vec![1.0; m.ny]),
            qdu: diag(&vec![0.1; m.nu]),
            qz: None,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// The configuration of random case `case`: increment bounds on every fourth, a tight terminal
/// box on the first state (infeasible for some starts) on every fifth.
fn case_config(m: &Mld, n: usize, case: usize) -> HybridConfig {
    let mut cfg = config(m, n);
    if case % 4 == 1 {
        cfg.bounds.du_min = Some(vec![-0.5]);
        cfg.bounds.du_max = Some(vec![0.5]);
    }
    if case % 5 == 2 {
        cfg.terminal = Some(Terminal {
            H: vec![
                (0..m.nx).map(|i| f64::from(u8::from(i == 0))).collect(),
                (0..m.nx).map(|i| -f64::from(u8::from(i == 0))).collect(),
            ],
            h: vec![0.05, 0.05],
        });
    }
    cfg
}

/// A random start (the Boolean state 1 on odd trials) and a random constant output reference.
fn random_start(
    rng: &mut SmallRng,
    m: &Mld,
    boolean: bool,
    trial: usize,
) -> (Vec<f64>, References) {
    let mut x0: Vec<f64> = (0..m.nxr).map(|_| rng.random_range(-4.0..4.0)).collect();
    if boolean {
        x0.push(f64::from(u8::from(trial == 1)));
    }
    let refs = References {
        y: Some(Reference::Constant(
            (0..m.ny).map(|_| rng.random_range(-2.0..2.0)).collect(),
        )),
        ..Default::default()
    };
    (x0, refs)
}

fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn bnb_matches_brute_force_on_random_pwa_systems() {
    let mut rng = SmallRng::seed_from_u64(7);
    let mut checked = 0;
    let mut infeasible = 0;
    for case in 0..18 {
        let nxr = 1 + case % 2;
        let ns = 1 + (case / 2) % 2;
        let boolean = case % 3 == 0;
        let m = random_pwa(&mut rng, nxr, 1, ns, boolean);
        let n = if ns == 2 { 3 } else { 4 };
        let mut cfg = case_config(&m, n, case);
        if case % 6 == 5 {
            // x1(N) >= 50 is outside the state box: infeasible for every assignment
            cfg.terminal = Some(Terminal {
                H: vec![(0..m.nx).map(|i| -f64::from(u8::from(i == 0))).collect()],
                h: vec![-50.0],
            });
        }
        let mut mpc = HybridMpc::new(&m, cfg.clone()).expect("valid config");
        for trial in 0..2 {
            let (x0, refs) = random_start(&mut rng, &m, boolean, trial);
            let u_prev = vec![0.0; m.nu];
            let sol = mpc.solve(&x0, &u_prev, &refs).expect("posed");
            let bf = brute_force(mpc.miqp(), Qp::Clarabel).map(|b| b.0);
            match bf {
                None => {
                    assert_eq!(sol.status, MiqpStatus::Infeasible, "case {case}/{trial}");
                    infeasible += 1;
                }
                Some(best) => {
                    if sol.status != MiqpStatus::Optimal {
                        std::fs::write(
                            format!("/tmp/hyb_case{case}_{trial}.lp"),
                            runtime::miqp::lp_format::write_lp(mpc.miqp()),
                        )
                        .unwrap();
                    }
                    assert_eq!(sol.status, MiqpStatus::Optimal, "case {case}/{trial}");
                    // the posed MIQP's optimum (with its regularization terms) ...
                    let posed = sol.stats.as_ref().unwrap().objective;
                    assert!(
                        rel_close(posed, best, 1e-6),
                        "case {case}/{trial}: bnb {posed} brute force {best}"
                    );
                    // ... and the reported objective is eq. (13) of the plan simulated on the MLD
                    let j = mpc
                        .evaluate_plan(&cfg, &x0, &u_prev, &refs, &sol.u, &sol.d, &sol.z)
                        .unwrap();
                    assert!(
                        rel_close(j, sol.objective, 1e-6),
                        "case {case}: simulated {j} vs {}",
                        sol.objective
                    );
                    // the plan satisfies the MLD rows at every step
                    let mut x = x0.clone();
                    for k in 0..n {
                        assert_eq!(
                            m.first_violated(&x, &sol.u[k], &sol.d[k], &sol.z[k], 1e-6),
                            None,
                            "case {case} step {k}"
                        );
                        x = m.next_state(&x, &sol.u[k], &sol.d[k], &sol.z[k]);
                        for (a, b) in x.iter().zip(&sol.x[k + 1]) {
                            assert!((a - b).abs() < 1e-6, "predicted state {k}");
                        }
                    }
                    checked += 1;
                }
            }
        }
    }
    eprintln!("feasible {checked}, infeasible {infeasible}");
    assert!(checked >= 20, "only {checked} feasible cases");
    assert!(infeasible >= 1, "no infeasible case exercised");
}

#[test]
fn increment_and_terminal_constraints_hold() {
    let mut rng = SmallRng::seed_from_u64(3);
    let m = random_pwa(&mut rng, 2, 1, 1, false);
    let mut cfg = config(&m, 5);
    cfg.bounds.du_min = Some(vec![-0.3]);
    cfg.bounds.du_max = Some(vec![0.3]);
    cfg.bounds.u_max = Some(vec![0.8]);
    cfg.bounds.y_min = Some(vec![-3.0, f64::NEG_INFINITY]);
    let mut mpc = HybridMpc::new(&m, cfg).unwrap();
    let refs = References {
        y: Some(Reference::Trajectory(
            (0..5).map(|t| vec![t as f64, -1.0]).collect(),
        )),
        ..Default::default()
    };
    let sol = mpc.solve(&[1.0, -1.0], &[0.5], &refs).unwrap();
    assert_eq!(sol.status, MiqpStatus::Optimal);
    let mut prev = 0.5;
    for u in &sol.u {
        assert!(
            (u[0] - prev).abs() <= 0.3 + 1e-7,
            "increment {u:?} after {prev}"
        );
        assert!(u[0] <= 0.8 + 1e-7);
        prev = u[0];
    }
    for x in &sol.x[1..] {
        assert!(x[0] >= -3.0 - 1e-7);
    }
}

#[test]
fn warm_start_hint_does_not_change_the_optimum() {
    let mut rng = SmallRng::seed_from_u64(11);
    let m = random_pwa(&mut rng, 2, 1, 2, true);
    let cfg = config(&m, 3);
    let mut a = HybridMpc::new(&m, cfg.clone()).unwrap();
    let mut b = HybridMpc::new(&m, cfg).unwrap();
    let refs = References {
        y: Some(Reference::Constant(vec![1.0, 0.5])),
        ..Default::default()
    };
    let mut x = vec![3.0, -2.0, 0.0];
    let mut u = vec![0.0];
    for _ in 0..4 {
        let sa = a.solve(&x, &u, &refs).unwrap();
        b.reset_hint();
        let sb = b.solve(&x, &u, &refs).unwrap();
        assert_eq!(sa.status, sb.status);
        assert!(rel_close(sa.objective, sb.objective, 1e-6));
        x = m.next_state(&x, &sa.u[0], &sa.d[0], &sa.z[0]);
        u = sa.u[0].clone();
    }
}

#[test]
fn bad_configurations_are_errors() {
    let mut rng = SmallRng::seed_from_u64(5);
    let m = random_pwa(&mut rng, 2, 1, 1, false);
    let base = config(&m, 3);
    let expect_config = |cfg: HybridConfig, what: &str| match HybridMpc::new(&m, cfg) {
        Err(HybridError::Config(e)) => assert!(e.to_string().contains(what), "{e}"),
        other => panic!("expected a config error about {what}, got {other:?}"),
    };
    let mut c = base.clone();
    c.weights.qy = diag(&[1.0, f64::NAN]);
    expect_config(c, "qy");
    let mut c = base.clone();
    c.weights.qdu = diag(&[f64::INFINITY]);
    expect_config(c, "qdu");
    let mut c = base.clone();
    c.weights.qy = diag(&[1.0]);
    expect_config(c, "qy");
    let mut c = base.clone();
    c.weights.qx = Some(Weight::Full(vec![vec![1.0, 2.0], vec![2.0, 1.0]]));
    expect_config(c, "semidefinite");
    let mut c = base.clone();
    c.horizon = 0;
    expect_config(c, "horizon");
    let mut c = base.clone();
    c.bounds = Bounds {
        du_max: Some(vec![1.0, 2.0]),
        ..Default::default()
    };
    expect_config(c, "du_max");
    let mut c = base.clone();
    c.terminal = Some(Terminal {
        H: vec![vec![1.0]],
        h: vec![1.0],
    });
    expect_config(c, "terminal");
    // a malformed MLD
    let mut bad = m.clone();
    bad.A = Mat::zeros(1, 1);
    assert!(matches!(
        HybridMpc::new(&bad, base.clone()),
        Err(HybridError::Mld(_))
    ));
    let mut bad = m.clone();
    bad.E5[0] = f64::NAN;
    assert!(matches!(
        HybridMpc::new(&bad, base.clone()),
        Err(HybridError::Mld(_))
    ));
    // per-step inputs
    let mut mpc = HybridMpc::new(&m, base).unwrap();
    let refs = References {
        y: Some(Reference::Trajectory(vec![vec![0.0, 0.0]; 2])),
        ..Default::default()
    };
    match mpc.solve(&[0.0, 0.0], &[0.0], &refs) {
        Err(HybridError::Input(e)) => {
            assert!(e.to_string().contains("horizon"), "{e}");
            assert!(
                matches!(
                    &e,
                    InputError::Reference {
                        problem: ReferenceError::Steps { len: 2, horizon: 3 },
                        ..
                    }
                ),
                "{e:?}"
            );
        }
        other => panic!("expected an input error, got {other:?}"),
    }
    assert!(matches!(
        mpc.solve(&[0.0], &[0.0], &References::default()),
        Err(HybridError::Input(_))
    ));
    assert!(matches!(
        mpc.solve(&[0.0, f64::NAN], &[0.0], &References::default()),
        Err(HybridError::Input(_))
    ));
}

#[test]
fn closed_loop_falls_back_on_infeasible_steps() {
    // x+ = x + u, |u| <= 1, one binary d = [x <= 0] (unused by the dynamics); an output bound
    // y >= lim(k) that is reachable in some steps and not in others
    let mut rng = SmallRng::seed_from_u64(1);
    let m = random_pwa(&mut rng, 1, 1, 1, false);
    let mut cfg = config(&m, 3);
    // an impossible terminal condition: x(N) >= 100 (x is bounded by 10)
    cfg.terminal = Some(Terminal {
        H: vec![vec![-1.0]],
        h: vec![-100.0],
    });
    let mut mpc = HybridMpc::new(&m, cfg).unwrap();
    let refs = |_k: usize| References::default();
    let res = run_closed_loop(&mut mpc, &[1.0], &[0.0], 4, &refs, Some(&[0.0])).unwrap();
    assert_eq!(res.infeasible, 4);
    assert_eq!(res.fallbacks, 4);
    assert!(res.records.iter().all(|r| r.applied == Applied::Hold));
    assert!(res.records.iter().all(|r| r.u == vec![0.0]));
    // the plant still advances with the held input (d is the mode for which z = d x
    // satisfies the rows)
    let mut x = vec![1.0];
    for r in &res.records {
        assert!((r.x[0] - x[0]).abs() < 1e-9);
        let (d, z) = [0.0, 1.0]
            .iter()
            .map(|&d| (vec![d], vec![d * x[0]]))
            .find(|(d, z)| m.first_violated(&x, &r.u, d, z, 1e-9).is_none())
            .expect("a mode");
        x = m.next_state(&x, &r.u, &d, &z);
    }
    assert!((res.final_x[0] - x[0]).abs() < 1e-6);
}

#[test]
fn closed_loop_tracks_and_reports() {
    let mut rng = SmallRng::seed_from_u64(21);
    let m = random_pwa(&mut rng, 2, 1, 2, true);
    let mut mpc = HybridMpc::new(&m, config(&m, 3)).unwrap();
    let refs = |k: usize| References {
        y: Some(Reference::Constant(vec![
            if k < 5 { 1.0 } else { -1.0 },
            0.0,
        ])),
        ..Default::default()
    };
    let res = run_closed_loop(&mut mpc, &[2.0, 2.0, 0.0], &[0.0], 10, &refs, None).unwrap();
    assert_eq!(res.records.len(), 10);
    assert_eq!(res.fallbacks, 0);
    for r in &res.records {
        assert_eq!(r.status, MiqpStatus::Optimal);
        assert_eq!(r.applied, Applied::Plan);
        assert!(r.nodes >= 1);
        assert!(r.objective.is_finite());
        assert!(r.u[0].abs() <= 1.0 + 1e-7);
    }
}

/// The sparse formulation (states as variables with equality rows) poses the same problem as
/// the condensed one: the same status and the same objective of eq. (13) on random PWA systems,
/// with Boolean states, increment bounds and terminal sets.
#[test]
fn sparse_formulation_matches_condensed_on_random_pwa_systems() {
    let mut rng = SmallRng::seed_from_u64(11);
    let mut optimal = 0;
    for case in 0..12 {
        let nxr = 1 + case % 2;
        let ns = 1 + (case / 2) % 2;
        let boolean = case % 3 == 0;
        let m = random_pwa(&mut rng, nxr, 1, ns, boolean);
        let mut cfg = case_config(&m, 3, case);
        let mut condensed = HybridMpc::new(&m, cfg.clone()).expect("valid config");
        cfg.formulation = Formulation::Sparse;
        let mut sparse = HybridMpc::new(&m, cfg).expect("valid config");
        // states are variables: at least one per real state and step
        assert!(
            sparse.miqp().n() >= condensed.miqp().n() + 3 * m.nxr,
            "case {case}"
        );
        for trial in 0..2 {
            let (x0, refs) = random_start(&mut rng, &m, boolean, trial);
            let u_prev = vec![0.0; m.nu];
            let a = condensed.solve(&x0, &u_prev, &refs).expect("posed");
            let b = sparse.solve(&x0, &u_prev, &refs).expect("posed");
            assert_eq!(a.status, b.status, "case {case}/{trial}");
            if a.status == MiqpStatus::Optimal {
                assert!(
                    rel_close(a.objective, b.objective, 1e-5),
                    "case {case}/{trial}: condensed {} sparse {}",
                    a.objective,
                    b.objective
                );
                // the sparse plan's predicted states satisfy the MLD's dynamics
                for k in 0..3 {
                    let x = m.next_state(&b.x[k], &b.u[k], &b.d[k], &b.z[k]);
                    for (p, q) in x.iter().zip(&b.x[k + 1]) {
                        assert!(
                            (p - q).abs() <= 1e-6 * (1.0 + p.abs()),
                            "case {case}/{trial}"
                        );
                    }
                }
                optimal += 1;
            }
        }
    }
    assert!(optimal >= 12, "only {optimal} optimal cases");
}
