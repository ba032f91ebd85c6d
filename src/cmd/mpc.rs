//! `hysc mpc FILE.hys --config CFG.toml [--out DIR] [--param NAME=VALUE]...`: compile a model,
//! build the hybrid MPC of eq. (13) from the TOML file and run the receding-horizon loop with
//! the compiled MLD itself as the plant; print a summary, write `DIR/trajectory.csv`.
//!
//! The configuration file: the keys of `runtime::mpc::hybrid::spec` (`horizon`, `steps` and
//! `x0` required; `u0`, `hold`, `[weights]`, `[reference]`, `[bounds]`, `[terminal]`,
//! `[solver]`), the same spelling as the Python package's `HybridMpc` configuration.

use super::compile::{compile_file, ParamArgs};
use super::{write_atomic, Failure};
use runtime::mpc::hybrid::RunSpec;
use runtime::report::closed_loop::{closed_loop_summary, trajectory_csv};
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

/// Run `hysc mpc`.
pub fn run(a: Args) -> Result<(), Failure> {
    let cfg_path = a.config.display().to_string();
    let text = std::fs::read_to_string(&a.config)
        .map_err(|e| Failure::user(format!("cannot read {cfg_path}: {e}")))?;
    let cfg = RunSpec::from_toml(&text).map_err(|e| Failure::in_file(&cfg_path, e))?;
    let mld = compile_file(&a.file, &a.params, false)?.mld;
    let mut run = cfg
        .prepare(&mld)
        .map_err(|e| Failure::in_file(&cfg_path, e))?;
    outln!("{}", run.header())?;
    let res = run.run().map_err(|e| Failure::in_file(&cfg_path, e))?;
    let csv_path = a.out.as_ref().map(|dir| dir.join("trajectory.csv"));
    if let (Some(dir), Some(path)) = (&a.out, &csv_path) {
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::user(format!("cannot create {}: {e}", dir.display())))?;
        write_atomic(path, trajectory_csv(&mld.names, &res).as_bytes())?;
    }
    out!("{}", closed_loop_summary(&mld.names, &res))?;
    if let Some(path) = csv_path {
        outln!("wrote {}", path.display())?;
    }
    Ok(())
}
