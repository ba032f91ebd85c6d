//! `hysc mpc FILE.hys --config CFG.toml [--out DIR] [--param NAME=VALUE]...`: compile a model,
//! build the hybrid MPC of eq. (13) from the TOML file and run the receding-horizon loop with
//! the compiled MLD itself as the plant; print a summary, write `DIR/trajectory.csv`.
//!
//! The configuration (every key but `horizon`, `steps` and `x0` optional):
//! ```toml
//! horizon = 5            # N
//! steps = 30             # closed-loop steps
//! x0 = [20.0, 0.0]       # initial state: an array (nx entries) or a table by state name
//! u0 = [0.0]             # previous input at step 0 (default 0)
//! hold = [0.0]           # fallback input when no plan exists (default: the previous input)
//! [weights]              # e'Qe weights: a vector (diagonal) or an array of rows (full)
//! qy = [1.0, 0.0]        # outputs; also qx, qx_terminal, qu, qdu (increments), qz, qd
//! [reference]            # a vector (constant) or an array of rows over closed-loop time
//! y = [21.0, 0.0]        # (row t is time t, the last row is held); also x, u, z, d
//! [bounds]               # u_min, u_max, du_min, du_max, x_min, x_max, y_min, y_max (inf ok)
//! [terminal]             # H x(N) <= h
//! [solver]               # time_limit_s, node_limit, abs_gap, rel_gap, branching
//!                        # ("earliest" | "most_fractional" | "pseudocost"), binary_regularization,
//!                        # aux_regularization, bound_rounds (proximal rounds of the node bound)
//! ```

use super::compile::{compile_file, ParamArgs};
use super::{write_atomic, Failure};
use runtime::miqp::Branching;
use runtime::mpc::hybrid::{
    run_closed_loop, Bounds, HybridConfig, HybridMpc, Reference, References, Terminal, Weight,
    Weights,
};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `hysc mpc`.
#[derive(clap::Args)]
pub struct Args {
    /// The model.
    file: PathBuf,
    /// The hybrid MPC configuration (TOML).
    #[arg(long, value_name = "CFG.toml")]
    config: PathBuf,
    /// Directory for `trajectory.csv` (created if missing).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    #[command(flatten)]
    params: ParamArgs,
}

/// A vector or a matrix (array of rows) in TOML.
#[derive(Deserialize, Debug, Clone)]
#[serde(untagged)]
enum VecOrRows {
    Vec(Vec<f64>),
    Rows(Vec<Vec<f64>>),
}

/// `x0`: an array or a table by name.
#[derive(Deserialize, Debug, Clone)]
#[serde(untagged)]
enum Named {
    Vec(Vec<f64>),
    Table(BTreeMap<String, f64>),
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct WeightsCfg {
    qy: Option<VecOrRows>,
    qx: Option<VecOrRows>,
    qx_terminal: Option<VecOrRows>,
    qu: Option<VecOrRows>,
    qdu: Option<VecOrRows>,
    qz: Option<VecOrRows>,
    qd: Option<VecOrRows>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RefCfg {
    y: Option<VecOrRows>,
    x: Option<VecOrRows>,
    u: Option<VecOrRows>,
    z: Option<VecOrRows>,
    d: Option<VecOrRows>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct BoundsCfg {
    u_min: Option<Vec<f64>>,
    u_max: Option<Vec<f64>>,
    du_min: Option<Vec<f64>>,
    du_max: Option<Vec<f64>>,
    x_min: Option<Vec<f64>>,
    x_max: Option<Vec<f64>>,
    y_min: Option<Vec<f64>>,
    y_max: Option<Vec<f64>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct TerminalCfg {
    H: Vec<Vec<f64>>,
    h: Vec<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct SolverCfg {
    time_limit_s: Option<f64>,
    node_limit: Option<usize>,
    abs_gap: Option<f64>,
    rel_gap: Option<f64>,
    branching: Option<String>,
    binary_regularization: Option<f64>,
    aux_regularization: Option<f64>,
    bound_rounds: Option<usize>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct Cfg {
    horizon: usize,
    steps: usize,
    x0: Named,
    u0: Option<Vec<f64>>,
    hold: Option<Vec<f64>>,
    #[serde(default)]
    weights: WeightsCfg,
    #[serde(default)]
    reference: RefCfg,
    #[serde(default)]
    bounds: BoundsCfg,
    terminal: Option<TerminalCfg>,
    #[serde(default)]
    solver: SolverCfg,
}

fn weight(v: &Option<VecOrRows>) -> Option<Weight> {
    v.as_ref().map(|v| match v {
        VecOrRows::Vec(d) => Weight::Diag(d.clone()),
        VecOrRows::Rows(r) => Weight::Full(r.clone()),
    })
}

/// A reference over closed-loop time: rows (the last held) or a constant.
fn rows_of(v: &Option<VecOrRows>) -> Option<Vec<Vec<f64>>> {
    v.as_ref().map(|v| match v {
        VecOrRows::Vec(d) => vec![d.clone()],
        VecOrRows::Rows(r) => r.clone(),
    })
}

/// The horizon window starting at absolute time `t0`.
fn window(rows: &Option<Vec<Vec<f64>>>, t0: usize, n: usize) -> Option<Reference> {
    let rows = rows.as_ref()?;
    if rows.len() == 1 {
        return Some(Reference::Constant(rows[0].clone()));
    }
    Some(Reference::Trajectory(
        (0..n)
            .map(|i| rows[(t0 + i).min(rows.len() - 1)].clone())
            .collect(),
    ))
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "nan".to_string()
    }
}

/// Run `hysc mpc`.
pub fn run(a: Args) -> Result<(), Failure> {
    let cfg_path = a.config.display().to_string();
    let text = std::fs::read_to_string(&a.config)
        .map_err(|e| Failure::user(format!("cannot read {cfg_path}: {e}")))?;
    let cfg: Cfg = toml::from_str(&text).map_err(|e| Failure::user(format!("{cfg_path}: {e}")))?;
    let compiled = compile_file(&a.file, &a.params, false)?;
    let mld = compiled.mld;
    let x0: Vec<f64> = match &cfg.x0 {
        Named::Vec(v) => v.clone(),
        Named::Table(t) => {
            if let Some(k) = t.keys().find(|k| !mld.names.x.contains(k)) {
                return Err(Failure::user(format!(
                    "{cfg_path}: x0: `{k}` is not a state of {} (states: {})",
                    mld.name,
                    mld.names.x.join(", ")
                )));
            }
            let missing: Vec<&String> =
                mld.names.x.iter().filter(|n| !t.contains_key(*n)).collect();
            if !missing.is_empty() {
                return Err(Failure::user(format!(
                    "{cfg_path}: x0: no value for {}",
                    missing
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
            mld.names.x.iter().map(|n| t[n]).collect()
        }
    };
    let u0 = cfg.u0.clone().unwrap_or_else(|| vec![0.0; mld.nu]);
    let mut hc = HybridConfig {
        horizon: cfg.horizon,
        weights: Weights {
            qy: weight(&cfg.weights.qy),
            qx: weight(&cfg.weights.qx),
            qx_terminal: weight(&cfg.weights.qx_terminal),
            qu: weight(&cfg.weights.qu),
            qdu: weight(&cfg.weights.qdu),
            qz: weight(&cfg.weights.qz),
            qd: weight(&cfg.weights.qd),
        },
        bounds: Bounds {
            u_min: cfg.bounds.u_min.clone(),
            u_max: cfg.bounds.u_max.clone(),
            du_min: cfg.bounds.du_min.clone(),
            du_max: cfg.bounds.du_max.clone(),
            x_min: cfg.bounds.x_min.clone(),
            x_max: cfg.bounds.x_max.clone(),
            y_min: cfg.bounds.y_min.clone(),
            y_max: cfg.bounds.y_max.clone(),
        },
        terminal: cfg.terminal.as_ref().map(|t| Terminal {
            H: t.H.clone(),
            h: t.h.clone(),
        }),
        binary_regularization: cfg.solver.binary_regularization,
        aux_regularization: cfg.solver.aux_regularization,
        ..Default::default()
    };
    let s = &cfg.solver;
    if let Some(t) = s.time_limit_s {
        hc.solver.time_limit_s = t;
    }
    if let Some(v) = s.node_limit {
        hc.solver.node_limit = v;
    }
    if let Some(v) = s.abs_gap {
        hc.solver.abs_gap = v;
    }
    if let Some(v) = s.rel_gap {
        hc.solver.rel_gap = v;
    }
    if let Some(v) = s.bound_rounds {
        hc.solver.bound_rounds = v;
    }
    if let Some(b) = &s.branching {
        hc.solver.branching = match b.as_str() {
            "earliest" => Branching::EarliestIndex,
            "most_fractional" => Branching::MostFractional,
            "pseudocost" => Branching::Pseudocost,
            other => {
                return Err(Failure::user(format!(
                    "{cfg_path}: solver.branching must be \"earliest\", \"most_fractional\" \
                     or \"pseudocost\", got \"{other}\""
                )))
            }
        };
    }
    let n = cfg.horizon;
    let mut mpc =
        HybridMpc::new(&mld, hc).map_err(|e| Failure::user(format!("{cfg_path}: {e}")))?;
    let out_from = mpc.first_output_step();
    let (ry, rx, ru, rz, rd) = (
        rows_of(&cfg.reference.y),
        rows_of(&cfg.reference.x),
        rows_of(&cfg.reference.u),
        rows_of(&cfg.reference.z),
        rows_of(&cfg.reference.d),
    );
    let refs = |k: usize| References {
        y: window(&ry, k + out_from, n),
        x: window(&rx, k + 1, n),
        u: window(&ru, k, n),
        z: window(&rz, k, n),
        d: window(&rd, k, n),
    };
    let p = mpc.miqp();
    println!(
        "{}: horizon {n}, MIQP {} variables ({} binary), {} rows",
        mld.name,
        p.n(),
        p.binaries().len(),
        p.m()
    );
    let res = run_closed_loop(&mut mpc, &x0, &u0, cfg.steps, &refs, cfg.hold.as_deref())
        .map_err(|e| Failure::user(format!("{cfg_path}: {e}")))?;

    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::user(format!("cannot create {}: {e}", dir.display())))?;
        let mut csv = String::from("k");
        for name in mld.names.x.iter().chain(&mld.names.u).chain(&mld.names.y) {
            csv.push(',');
            csv.push_str(name);
        }
        csv.push_str(",status,objective,nodes,solve_time_s,qp_iterations,applied\n");
        for r in &res.records {
            let _ = write!(csv, "{}", r.k);
            for v in r.x.iter().chain(&r.u).chain(&r.y) {
                let _ = write!(csv, ",{}", num(*v));
            }
            let _ = writeln!(
                csv,
                ",{},{},{},{},{},{}",
                r.status.as_str(),
                num(r.objective),
                r.nodes,
                r.solve_time_s,
                r.qp_iterations,
                r.applied.as_str()
            );
        }
        write_atomic(&dir.join("trajectory.csv"), csv.as_bytes())?;
    }
    let mut times: Vec<f64> = res.records.iter().map(|r| r.solve_time_s * 1e3).collect();
    times.sort_by(|a, b| a.total_cmp(b));
    let med = times.get(times.len() / 2).copied().unwrap_or(0.0);
    let max = times.last().copied().unwrap_or(0.0);
    let nodes: usize = res.records.iter().map(|r| r.nodes).sum();
    println!(
        "{} steps: fallbacks {}, infeasible {}, limit hit {}; solve time median {med:.3} ms, \
         max {max:.3} ms; nodes {nodes} in total",
        res.records.len(),
        res.fallbacks,
        res.infeasible,
        res.limited
    );
    let fin: Vec<String> = mld
        .names
        .x
        .iter()
        .zip(&res.final_x)
        .map(|(n, v)| format!("{n} = {v:.4}"))
        .collect();
    println!("final state: {}", fin.join(", "));
    if let Some(dir) = &a.out {
        println!("wrote {}", dir.join("trajectory.csv").display());
    }
    Ok(())
}
