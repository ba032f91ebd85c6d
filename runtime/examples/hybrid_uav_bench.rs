//! Bench: the one-vehicle UAV hybrid MPC (models/uav_vehicle.hys: 4 obstacles + 2 neighbours,
//! 4 safety areas, N = 10; weights of scenario.md: Qy = 0.01 I3 on the position, R = 0.1 I3 on
//! the increments, Qg = 10 I4 on the safety-area indicators) at the states of a receding-horizon
//! run from (0, 0, 0) toward (35, 35, 6) with the compiled MLD as the plant. The obstacles'
//! C_i states are set from their positions (scenario.md), the neighbours are placed at the
//! followers' formation offsets from the vehicle, `dprev` is set from the measured position at
//! every step. Prints time, nodes and QP iterations per solve: median / p95 / max.
//!
//! Run: `cargo run --release -p runtime --example hybrid_uav_bench -- [--steps K] [--dump DIR]
//! [--dump-plain DIR] [--time-limit S] [--csv FILE] [--verbose] [--branching B] [--breg C] [--rel-gap G]
//! [--bound-rounds K] [--no-presolve] [--formulation condensed|sparse] [--repeat-step K --repeat R]`; `--repeat-step K`
//! solves step K R more times on copies of the controller and prints their median time (to
//! profile one solve).
#![allow(non_snake_case)]

use runtime::miqp::lp_format::write_lp;
use runtime::miqp::MiqpStatus;
use runtime::mpc::hybrid::{
    Formulation, HybridConfig, HybridMpc, Reference, References, Weight, Weights,
};

#[path = "../tests/common/uav.rs"]
#[allow(dead_code)]
mod uav;

use uav::{idx, load_mld, state, TARGET};

fn stats(v: &[f64]) -> (f64, f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    let med = if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    };
    let p95 = s[((n as f64 * 0.95).ceil() as usize).clamp(1, n) - 1];
    (med, p95, s[n - 1])
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let steps: usize = arg("--steps").map_or(60, |s| s.parse().expect("--steps K"));
    let dump = arg("--dump");
    let dump_plain = arg("--dump-plain");
    let verbose = args.iter().any(|a| a == "--verbose");
    let time_limit: f64 = arg("--time-limit").map_or(f64::INFINITY, |s| s.parse().expect("S"));
    let repeat_step: Option<usize> =
        arg("--repeat-step").map(|s| s.parse().expect("--repeat-step K"));
    let repeats: usize = arg("--repeat").map_or(100, |s| s.parse().expect("--repeat R"));
    let m = load_mld();
    println!(
        "uav_vehicle MLD: nx {} (Boolean {}), nu {}, nd {}, nz {}, ne {}",
        m.nx, m.nxb, m.nu, m.nd, m.nz, m.ne
    );
    let mut cfg = HybridConfig {
        horizon: 10,
        weights: Weights {
            qy: Some(Weight::Diag(vec![0.01; 3])),
            qu: Some(Weight::Diag(vec![0.1; 3])),
            qz: Some(Weight::Diag(vec![10.0; 4])),
            ..Default::default()
        },
        ..Default::default()
    };
    cfg.solver.time_limit_s = time_limit;
    if let Some(c) = arg("--breg") {
        cfg.binary_regularization = Some(c.parse().expect("--breg C"));
    }
    match arg("--branching").as_deref() {
        Some("most-fractional") => cfg.solver.branching = runtime::miqp::Branching::MostFractional,
        Some("pseudocost") => cfg.solver.branching = runtime::miqp::Branching::Pseudocost,
        Some("earliest") => cfg.solver.branching = runtime::miqp::Branching::EarliestIndex,
        Some(other) => panic!("--branching: earliest, most-fractional or pseudocost, not {other}"),
        None => {}
    }
    if let Some(g) = arg("--rel-gap") {
        cfg.solver.rel_gap = g.parse().expect("--rel-gap G");
    }
    if let Some(k) = arg("--bound-rounds") {
        cfg.solver.bound_rounds = k.parse().expect("--bound-rounds K");
    }
    match arg("--formulation").as_deref() {
        Some("sparse") => cfg.formulation = Formulation::Sparse,
        Some("condensed") | None => {}
        Some(other) => panic!("--formulation: condensed or sparse, not {other}"),
    }
    if args.iter().any(|a| a == "--no-presolve") {
        cfg.solver.presolve = false;
    }
    let t_build = std::time::Instant::now();
    let mut mpc = HybridMpc::new(&m, cfg).expect("hybrid MPC");
    let p = mpc.miqp();
    println!(
        "MIQP: {} variables ({} binary), {} rows; built in {:.1} ms; binary regularization {:.3e}",
        p.n(),
        p.binaries().len(),
        p.m(),
        t_build.elapsed().as_secs_f64() * 1e3,
        mpc.binary_regularization()
    );
    let refs = References {
        y: Some(Reference::Constant(TARGET.to_vec())),
        ..Default::default()
    };
    let mut pos = [0.0; 3];
    let mut pd = [0.0; 3];
    let mut u_prev = vec![0.0; 3];
    let (mut times, mut nodes, mut iters) = (vec![], vec![], vec![]);
    let mut not_optimal = 0;
    let mut csv = String::from("k,x,y,z,status,objective,nodes,qp_iterations,solve_time_ms\n");
    for k in 0..steps {
        let x0 = state(&m, pos, pd);
        if repeat_step == Some(k) {
            let mut t: Vec<f64> = (0..repeats)
                .map(|_| {
                    let mut c = mpc.clone();
                    c.solve(&x0, &u_prev, &refs).expect("posed").solve_time_s * 1e3
                })
                .collect();
            let (med, _, mx) = stats(&t);
            t.sort_by(|a, b| a.total_cmp(b));
            println!(
                "step {k} solved {repeats} more times: median {med:.3} ms, min {:.3}, max {mx:.3}",
                t[0]
            );
        }
        let sol = mpc.solve(&x0, &u_prev, &refs).expect("posed");
        if let Some(dir) = &dump {
            std::fs::create_dir_all(dir).expect("dump dir");
            std::fs::write(format!("{dir}/uav_{k:03}.lp"), write_lp(mpc.miqp())).expect("dump");
        }
        if let Some(dir) = &dump_plain {
            // the problem as another tool would pose it: without our c/2 (d^2 - d) terms
            let mut p = mpc.miqp().clone();
            let c = mpc.binary_regularization();
            for j in p.binaries() {
                if p.quad.get(&(j, j)) == Some(&c) {
                    p.quad.remove(&(j, j));
                    p.q[j] += 0.5 * c;
                }
            }
            std::fs::create_dir_all(dir).expect("dump dir");
            std::fs::write(format!("{dir}/uav_{k:03}.lp"), write_lp(&p)).expect("dump");
        }
        times.push(sol.solve_time_s * 1e3);
        nodes.push(sol.nodes() as f64);
        iters.push(sol.qp_iterations() as f64);
        if sol.status != MiqpStatus::Optimal {
            not_optimal += 1;
        }
        csv.push_str(&format!(
            "{k},{},{},{},{},{},{},{},{:.3}\n",
            pos[0],
            pos[1],
            pos[2],
            sol.status.as_str(),
            sol.objective,
            sol.nodes(),
            sol.qp_iterations(),
            sol.solve_time_s * 1e3
        ));
        if verbose {
            let st = sol.stats.as_ref();
            println!(
                "step {k:3} at ({:6.2},{:6.2},{:5.2}): {:10} obj {:10.4} bound {:10.4} nodes {:6} iters {:7} fixed {:5} fallbacks {} {:8.2} ms",
                pos[0],
                pos[1],
                pos[2],
                sol.status.as_str(),
                sol.objective,
                st.map_or(f64::NAN, |s| s.best_bound),
                sol.nodes(),
                sol.qp_iterations(),
                st.map_or(0, |s| s.propagated_fixings),
                st.map_or(0, |s| s.fallback_solves),
                sol.solve_time_s * 1e3
            );
        }
        if !sol.has_plan() {
            println!("step {k}: no plan ({:?}); stopping", sol.status);
            break;
        }
        // the plant: the MLD itself (p and pd; obstacles are reset from positions)
        let u = sol.u[0].clone();
        let next = m.next_state(&x0, &u, &sol.d[0], &sol.z[0]);
        for a in 0..3 {
            pos[a] = next[idx(&m, &format!("p({})", a + 1))];
            pd[a] = next[idx(&m, &format!("pd({})", a + 1))];
        }
        u_prev = u;
        let dist = (0..3)
            .map(|a| (pos[a] - TARGET[a]).powi(2))
            .sum::<f64>()
            .sqrt();
        if dist < 0.5 {
            println!("step {k}: within 0.5 m of the target");
            break;
        }
    }
    if let Some(f) = arg("--csv") {
        std::fs::write(f, csv).expect("csv");
    }
    let (tm, tp, tx) = stats(&times);
    let (nm, np, nx) = stats(&nodes);
    let (im, ip, ix) = stats(&iters);
    println!(
        "{} solves (not optimal: {not_optimal}); final position ({:.2}, {:.2}, {:.2})",
        times.len(),
        pos[0],
        pos[1],
        pos[2]
    );
    println!("time per solve [ms]: median {tm:.2}, p95 {tp:.2}, max {tx:.2}");
    println!("nodes per solve: median {nm}, p95 {np}, max {nx}");
    println!("QP iterations per solve: median {im}, p95 {ip}, max {ix}");
}
