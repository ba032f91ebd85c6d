//! Hybrid MPC posed from the models in models/ (compiled by the compiler): the
//! branch-and-bound optimum equals brute-force enumeration (one clarabel QP per binary
//! assignment of the posed MIQP) within 1e-6 relative, infeasibility is reported as such, and
//! the reported objective is eq. (13) of the plan simulated on the MLD.
#![allow(non_snake_case)]

mod common;

use common::brute::{brute_force, Qp};
use compiler::mld::Mld;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use runtime::miqp::MiqpStatus;
use runtime::mpc::hybrid::{
    Formulation, HybridConfig, HybridMpc, Reference, References, Weight, Weights,
};
use std::collections::BTreeMap;

fn compile(name: &str, params: Option<&str>) -> Mld {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/");
    let path = format!("{root}{name}.hys");
    let src = std::fs::read_to_string(&path).expect("model file");
    let mut values = BTreeMap::new();
    if let Some(p) = params {
        let text = std::fs::read_to_string(format!("{root}params/{p}.toml")).expect("params");
        values = compiler::params::parse_toml(&text).expect("params parse");
    }
    let opts = compiler::Options {
        params: values,
        ..Default::default()
    };
    match compiler::compile_source(&src, &path, &opts) {
        Ok(c) => c.mld,
        Err(e) => panic!(
            "{name} does not compile: {:?}",
            e.diagnostics.first().map(|d| &d.message)
        ),
    }
}

fn config(m: &Mld, n: usize) -> HybridConfig {
    HybridConfig {
        horizon: n,
        weights: Weights {
            qy: Some(Weight::Diag(vec![1.0; m.ny])),
            qu: Some(Weight::Diag(vec![0.01; m.nu])),
            qdu: Some(Weight::Diag(vec![0.1; m.nu])),
            ..Default::default()
        },
        ..Default::default()
    }
}

fn pick(rng: &mut SmallRng, lo: f64, hi: f64) -> f64 {
    let (a, b) = (
        if lo.is_finite() { lo } else { -1.0 },
        if hi.is_finite() { hi } else { 1.0 },
    );
    if a >= b {
        a
    } else {
        rng.random_range(a..b)
    }
}

/// Check `trials` random initial states of `name` at the largest horizon <= 3 with at most
/// `max_bins` binaries. Returns (feasible, infeasible) counts.
fn check_model(name: &str, params: Option<&str>, trials: usize, max_bins: usize) -> (usize, usize) {
    check_model_as(name, params, trials, max_bins, Formulation::Condensed)
}

/// `check_model` with the MIQP posed in the given form.
fn check_model_as(
    name: &str,
    params: Option<&str>,
    trials: usize,
    max_bins: usize,
    form: Formulation,
) -> (usize, usize) {
    let m = compile(name, params);
    let config = |m: &Mld, n: usize| HybridConfig {
        formulation: form,
        ..config(m, n)
    };
    let mut n = 3;
    let mut mpc = loop {
        let mpc = HybridMpc::new(&m, config(&m, n)).expect("valid config");
        if mpc.miqp().binaries().len() <= max_bins || n == 1 {
            break mpc;
        }
        n -= 1;
    };
    assert!(
        mpc.miqp().binaries().len() <= max_bins,
        "{name}: too many binaries for brute force"
    );
    let cfg = config(&m, n);
    let mut rng = SmallRng::seed_from_u64(name.len() as u64 * 7919);
    let (mut feasible, mut infeasible) = (0, 0);
    for trial in 0..trials {
        let x0: Vec<f64> = (0..m.nx)
            .map(|i| {
                if i >= m.nxr {
                    f64::from(u8::from(rng.random_bool(0.5)))
                } else {
                    pick(&mut rng, m.xl[i], m.xu[i])
                }
            })
            .collect();
        let u_prev: Vec<f64> = (0..m.nu)
            .map(|i| {
                if i >= m.nur {
                    0.0
                } else {
                    pick(&mut rng, m.ul[i], m.uu[i])
                }
            })
            .collect();
        let ry: Vec<f64> = (0..m.ny)
            .map(|i| pick(&mut rng, m.yl[i], m.yu[i]))
            .collect();
        let refs = References {
            y: Some(Reference::Constant(ry)),
            ..Default::default()
        };
        let sol = mpc.solve(&x0, &u_prev, &refs).expect("posed");
        let bf = brute_force(mpc.miqp(), Qp::Clarabel).map(|b| b.0);
        match bf {
            None => {
                assert_eq!(sol.status, MiqpStatus::Infeasible, "{name} trial {trial}");
                infeasible += 1;
            }
            Some(best) => {
                assert_eq!(sol.status, MiqpStatus::Optimal, "{name} trial {trial}");
                let posed = sol.stats.as_ref().unwrap().objective;
                assert!(
                    (posed - best).abs() <= 1e-6 * (1.0 + best.abs()),
                    "{name} trial {trial}: bnb {posed} brute force {best}"
                );
                let j = mpc
                    .evaluate_plan(&cfg, &x0, &u_prev, &refs, &sol.u, &sol.d, &sol.z)
                    .unwrap();
                assert!(
                    (j - sol.objective).abs() <= 1e-6 * (1.0 + j.abs()),
                    "{name} trial {trial}: simulated {j} reported {}",
                    sol.objective
                );
                let mut x = x0.clone();
                for k in 0..n {
                    assert_eq!(
                        m.first_violated(&x, &sol.u[k], &sol.d[k], &sol.z[k], 1e-6),
                        None,
                        "{name} trial {trial} step {k}"
                    );
                    x = m.next_state(&x, &sol.u[k], &sol.d[k], &sol.z[k]);
                }
                feasible += 1;
            }
        }
    }
    (feasible, infeasible)
}

#[test]
fn models_bnb_equals_brute_force() {
    let cases = [
        ("pwa_bm99", None, 4),
        ("heater", None, 4),
        ("mass_contact", None, 4),
        ("bouncing_ball", None, 3),
        ("boost_converter", None, 3),
        ("thermal_room", None, 3),
        ("cascade_tanks", None, 3),
        ("dc_motor_sat", Some("dc_motor_sat"), 3),
    ];
    // the models in parallel: each brute force is a thousand clarabel solves per trial
    let counts: Vec<(usize, usize)> = cases
        .par_iter()
        .map(|&(name, params, trials)| {
            let (f, i) = check_model(name, params, trials, 10);
            assert!(f + i == trials);
            (f, i)
        })
        .collect();
    let total_feasible: usize = counts.iter().map(|c| c.0).sum();
    let total_infeasible: usize = counts.iter().map(|c| c.1).sum();
    assert!(total_feasible >= 15, "only {total_feasible} feasible cases");
    eprintln!("feasible {total_feasible}, infeasible {total_infeasible}");
}

/// The sparse form (states as variables, which presolve aggregates out again) against brute
/// force over its binaries, on models whose sparse MIQP has few enough of them.
#[test]
fn models_sparse_bnb_equals_brute_force() {
    let cases = [
        ("pwa_bm99", None, 3),
        ("heater", None, 3),
        ("thermal_room", None, 2),
        ("cascade_tanks", None, 2),
    ];
    let counts: Vec<(usize, usize)> = cases
        .par_iter()
        .map(|&(name, params, trials)| {
            let (f, i) = check_model_as(name, params, trials, 10, Formulation::Sparse);
            assert!(f + i == trials);
            (f, i)
        })
        .collect();
    let feasible: usize = counts.iter().map(|c| c.0).sum();
    assert!(feasible >= 5, "only {feasible} feasible cases");
}

#[test]
fn models_infeasible_problems_are_reported() {
    // outputs beyond what the model's state box allows: every assignment is infeasible
    for (name, bound) in [("pwa_bm99", 11.0), ("heater", 60.0)] {
        let m = compile(name, None);
        let mut cfg = config(&m, 2);
        let mut ymin = vec![f64::NEG_INFINITY; m.ny];
        ymin[0] = bound;
        cfg.bounds.y_min = Some(ymin);
        let mut mpc = HybridMpc::new(&m, cfg).expect("valid config");
        let x0: Vec<f64> = (0..m.nx)
            .map(|i| {
                if m.xl[i].is_finite() && m.xu[i].is_finite() {
                    0.5 * (m.xl[i] + m.xu[i])
                } else {
                    0.0
                }
            })
            .collect();
        let u_prev: Vec<f64> = (0..m.nu).map(|i| m.ul[i].max(0.0).min(m.uu[i])).collect();
        let sol = mpc.solve(&x0, &u_prev, &References::default()).unwrap();
        assert_eq!(
            brute_force(mpc.miqp(), Qp::Clarabel).map(|b| b.0),
            None,
            "{name}: brute force finds a point"
        );
        assert_eq!(sol.status, MiqpStatus::Infeasible, "{name}");
        assert!(!sol.has_plan());
    }
}
