//! Bench: branch-and-bound on obstacle-avoidance MIQPs (a 2-D double integrator, horizon
//! N = 10 by default, 6 box obstacles with 4 big-M binaries each per step: 240 binaries, cost-free),
//! posed in sparse form (states as variables, ordered by time step), at states along a
//! receding-horizon run; compares branching rules and the shifted previous solution as a
//! warm-start incumbent. Optionally dumps the MIQPs as LP files for `bench/peers/`.
//!
//! Run: `cargo run --release -p runtime --example miqp_bench -- [--dump DIR] [--steps K]
//! [--horizon N] [--breg C] [--verbose]` (`--breg`: the binaries' regularization c; `--verbose` names
//! the instances whose objective differs between variants)
#![allow(non_snake_case)]

use runtime::miqp::lp_format::write_lp;
use runtime::miqp::{Branching, Miqp, MiqpResult, MiqpSettings, MiqpSolver, MiqpStatus};

/// One solve of one variant: (time, nodes, QP solves, objective, status).
type Record = (f64, usize, usize, f64, MiqpStatus);

static HORIZON: std::sync::OnceLock<usize> = std::sync::OnceLock::new();

/// The horizon (`--horizon`, default 10).
fn horizon() -> usize {
    *HORIZON.get().unwrap_or(&10)
}
const DT: f64 = 0.4;
const M: f64 = 100.0;

/// Obstacles as (xmin, xmax, ymin, ymax).
const OBST: [(f64, f64, f64, f64); 6] = [
    (2.0, 4.0, -1.0, 1.5),
    (6.0, 7.0, 1.0, 4.0),
    (6.0, 8.0, -4.0, -0.5),
    (10.0, 11.5, -2.0, 2.0),
    (3.0, 5.0, 3.0, 5.0),
    (13.0, 14.0, 0.5, 3.0),
];

struct Layout {
    u: Vec<[usize; 2]>,
    x: Vec<[usize; 4]>,
    d: Vec<Vec<[usize; 4]>>,
}

fn pose(x0: [f64; 4], target: [f64; 2]) -> (Miqp, Layout) {
    let mut p = Miqp::new("obstacle avoidance");
    let mut lay = Layout {
        u: vec![],
        x: vec![],
        d: vec![],
    };
    for k in 0..horizon() {
        let u = [
            p.add_var(format!("u{k}_x"), -2.0, 2.0),
            p.add_var(format!("u{k}_y"), -2.0, 2.0),
        ];
        let x = [
            p.add_var(format!("px{}", k + 1), -20.0, 40.0),
            p.add_var(format!("py{}", k + 1), -20.0, 20.0),
            p.add_var(format!("vx{}", k + 1), -3.0, 3.0),
            p.add_var(format!("vy{}", k + 1), -3.0, 3.0),
        ];
        let mut dk = Vec::new();
        for o in 0..OBST.len() {
            let mut d = [0; 4];
            for (s, ds) in d.iter_mut().enumerate() {
                *ds = p.add_binary(format!("d{}_{o}_{s}", k + 1));
            }
            dk.push(d);
        }
        lay.u.push(u);
        lay.x.push(x);
        lay.d.push(dk);
    }
    for k in 0..horizon() {
        let (u, x) = (lay.u[k], lay.x[k]);
        // dynamics x_{k+1} = A x_k + B u_k, x_k = x0 for k = 0
        for a in 0..2 {
            // position: p' = p + dt v + dt^2/2 u
            let mut c = vec![(x[a], 1.0), (u[a], -0.5 * DT * DT)];
            let mut rhs = 0.0;
            if k == 0 {
                rhs = x0[a] + DT * x0[2 + a];
            } else {
                let xp = lay.x[k - 1];
                c.push((xp[a], -1.0));
                c.push((xp[2 + a], -DT));
            }
            p.add_row(format!("dyn_p{a}_{k}"), c, rhs, rhs);
            let mut c = vec![(x[2 + a], 1.0), (u[a], -DT)];
            let mut rhs = 0.0;
            if k == 0 {
                rhs = x0[2 + a];
            } else {
                c.push((lay.x[k - 1][2 + a], -1.0));
            }
            p.add_row(format!("dyn_v{a}_{k}"), c, rhs, rhs);
        }
        // obstacles
        for (o, &(xmin, xmax, ymin, ymax)) in OBST.iter().enumerate() {
            let d = lay.d[k][o];
            let m = 0.3; // margin
            p.add_row(
                format!("ob{k}_{o}_l"),
                vec![(x[0], 1.0), (d[0], M)],
                f64::NEG_INFINITY,
                xmin - m + M,
            );
            p.add_row(
                format!("ob{k}_{o}_r"),
                vec![(x[0], 1.0), (d[1], -M)],
                xmax + m - M,
                f64::INFINITY,
            );
            p.add_row(
                format!("ob{k}_{o}_b"),
                vec![(x[1], 1.0), (d[2], M)],
                f64::NEG_INFINITY,
                ymin - m + M,
            );
            p.add_row(
                format!("ob{k}_{o}_t"),
                vec![(x[1], 1.0), (d[3], -M)],
                ymax + m - M,
                f64::INFINITY,
            );
            p.add_row(
                format!("ob{k}_{o}_or"),
                d.iter().map(|&j| (j, 1.0)).collect(),
                1.0,
                f64::INFINITY,
            );
        }
        // cost: position tracking (terminal weight 5x), velocity and input effort
        let w = if k == horizon() - 1 { 5.0 } else { 1.0 };
        for a in 0..2 {
            p.add_quadratic(x[a], x[a], 2.0 * w);
            p.add_linear(x[a], -2.0 * w * target[a]);
            p.c += w * target[a] * target[a];
            p.add_quadratic(x[2 + a], x[2 + a], 0.2);
            p.add_quadratic(u[a], u[a], 0.2);
        }
    }
    (p, lay)
}

fn run(p: &Miqp, s: &MiqpSettings, hint: Option<&[f64]>) -> MiqpResult {
    MiqpSolver::new(s.clone()).solve(p, hint).expect("valid")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dump = args
        .iter()
        .position(|a| a == "--dump")
        .and_then(|i| args.get(i + 1))
        .cloned();
    let verbose = args.iter().any(|a| a == "--verbose");
    let steps: usize = args
        .iter()
        .position(|a| a == "--steps")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    if let Some(h) = args
        .iter()
        .position(|a| a == "--horizon")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse::<usize>().ok())
        .filter(|&h| h >= 1)
    {
        let _ = HORIZON.set(h);
    }
    if let Some(d) = &dump {
        std::fs::create_dir_all(d).expect("dump dir");
    }
    let target = [16.0, 1.0];
    let mut x = [0.0, 0.0, 0.0, 0.0];
    // `--breg C`: the binaries' regularization c instead of the default
    let breg: Option<f64> = args
        .iter()
        .position(|a| a == "--breg")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok());
    let mut base = MiqpSettings {
        rel_gap: 1e-4,
        abs_gap: 1e-6,
        time_limit_s: 2.0,
        ..Default::default()
    };
    if let Some(c) = breg {
        base.binary_regularization = c;
    }
    let variants: Vec<(&str, MiqpSettings, bool)> = vec![
        ("earliest+hint", base.clone(), true),
        ("earliest", base.clone(), false),
        (
            "most-fractional",
            MiqpSettings {
                branching: Branching::MostFractional,
                ..base.clone()
            },
            false,
        ),
        (
            "earliest, no propagation",
            MiqpSettings {
                propagate: false,
                ..base.clone()
            },
            false,
        ),
    ];
    let mut rec: Vec<Vec<Record>> = vec![Vec::new(); variants.len()];
    let mut prev: Option<Vec<f64>> = None;
    let mut nb = 0;
    for step in 0..steps {
        let (p, lay) = pose(x, target);
        nb = p.binaries().len();
        if let Some(d) = &dump {
            std::fs::write(format!("{d}/obstacles_{step:03}.lp"), write_lp(&p)).expect("write");
        }
        // shifted previous binaries: steps 2..N of the last plan, last step repeated
        let hint: Option<Vec<f64>> = prev.as_ref().map(|xp| {
            let mut h = Vec::with_capacity(nb);
            for k in 0..horizon() {
                let ks = (k + 1).min(horizon() - 1);
                for o in 0..OBST.len() {
                    for s in 0..4 {
                        h.push(xp[lay.d[ks][o][s]]);
                    }
                }
            }
            h
        });
        let mut first: Option<MiqpResult> = None;
        for (vi, (_, s, use_hint)) in variants.iter().enumerate() {
            let r = run(&p, s, if *use_hint { hint.as_deref() } else { None });
            rec[vi].push((
                r.solve_time_s * 1e3,
                r.nodes,
                r.qp_iterations,
                r.objective,
                r.status,
            ));
            if vi == 0 {
                first = Some(r);
            }
        }
        let r = first.unwrap();
        let Some(xs) = r.x.clone() else {
            println!(
                "step {step}: no incumbent: {:?} nodes {} time {:.3}s",
                r.status, r.nodes, r.solve_time_s
            );
            return;
        };
        let u = lay.u[0];
        let (ax, ay) = (xs[u[0]], xs[u[1]]);
        x = [
            x[0] + DT * x[2] + 0.5 * DT * DT * ax,
            x[1] + DT * x[3] + 0.5 * DT * DT * ay,
            x[2] + DT * ax,
            x[3] + DT * ay,
        ];
        prev = Some(xs);
    }
    println!("obstacle-avoidance MIQP: N = {}, {nb} binaries, {steps} receding-horizon states; final position ({:.2}, {:.2})", horizon(), x[0], x[1]);
    for (vi, (name, _, _)) in variants.iter().enumerate() {
        let mut t: Vec<f64> = rec[vi].iter().map(|r| r.0).collect();
        let mut nodes: Vec<usize> = rec[vi].iter().map(|r| r.1).collect();
        let mut it: Vec<usize> = rec[vi].iter().map(|r| r.2).collect();
        t.sort_by(|a, b| a.partial_cmp(b).unwrap());
        nodes.sort();
        it.sort();
        let non_opt = rec[vi]
            .iter()
            .filter(|r| r.4 != MiqpStatus::Optimal)
            .count();
        let worse = rec[vi]
            .iter()
            .zip(&rec[1])
            .enumerate()
            .filter(|(k, (a, b))| {
                let differs =
                    a.3 > b.3 + 1e-3 * b.3.abs().max(1.0) || b.3 > a.3 + 1e-3 * a.3.abs().max(1.0);
                if differs && verbose {
                    eprintln!(
                        "{name}: step {k}: objective {} ({:?}), earliest {} ({:?})",
                        a.3, a.4, b.3, b.4
                    );
                }
                differs
            })
            .count();
        let mid = t.len() / 2;
        println!(
            "{name:>26}: time median {:.2} ms, max {:.2} ms; nodes median {}, max {}; qp iterations median {}; not optimal {non_opt}; objective differs from 'earliest' {worse}",
            t[mid], t[t.len() - 1], nodes[mid], nodes[nodes.len() - 1], it[mid]
        );
    }
}
