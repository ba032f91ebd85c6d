//! `hysc mpc FILE.hys --config CFG.toml [--out DIR] [--param NAME=VALUE]...`: compile a model,
//! build the hybrid MPC of eq. (13) from the TOML file and run the receding-horizon loop with
//! the compiled MLD itself as the plant; print a summary, write `DIR/trajectory.csv`.
//!
//! The configuration file: the keys of `runtime::mpc::hybrid::spec` (`horizon`, `steps` and
//! `x0` required; `u0`, `hold`, `[weights]`, `[reference]`, `[bounds]`, `[terminal]`,
//! `[solver]`), the same spelling as the Python package's `HybridMpc` configuration.

use super::compile::{compile_file, ParamArgs};
use super::{write_atomic, Failure};
use runtime::mpc::hybrid::{run_closed_loop, HybridMpc, RunSpec};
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
    let cfg = RunSpec::from_toml(&text).map_err(|e| Failure::in_file(&cfg_path, e))?;
    let compiled = compile_file(&a.file, &a.params, false)?;
    let mld = compiled.mld;
    let x0 = cfg
        .x0
        .resolve(&mld)
        .map_err(|e| Failure::in_file(&cfg_path, e))?;
    let u0 = cfg.u0.clone().unwrap_or_else(|| vec![0.0; mld.nu]);
    let n = cfg.horizon;
    let mut mpc = HybridMpc::new(&mld, cfg.controller().to_config())
        .map_err(|e| Failure::in_file(&cfg_path, e))?;
    let out_from = mpc.first_output_step();
    let refs = |k: usize| cfg.reference.at(k, n, out_from);
    let p = mpc.miqp();
    println!(
        "{}: horizon {n}, MIQP {} variables ({} binary), {} rows",
        mld.name,
        p.n(),
        p.binaries().len(),
        p.m()
    );
    let res = run_closed_loop(&mut mpc, &x0, &u0, cfg.steps, &refs, cfg.hold.as_deref())
        .map_err(|e| Failure::in_file(&cfg_path, e))?;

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
