//! `hysc identify SCENARIO.toml [--json] [--write]`: fit the hybrid abstraction's alpha, beta per
//! axis on the closed loop of linear MPC and nonlinear plant.

use super::mission::load_scenario;
use super::{write_atomic, Failure};
use runtime::identify::identify;
use runtime::scenario::write_identified;
use std::path::PathBuf;

/// Arguments of `hysc identify`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML; see models/formation.toml).
    scenario: PathBuf,
    /// Print exactly `{"x": {"alpha", "beta", "rmse"}, "y": {...}, "z": {...}}`.
    #[arg(long)]
    json: bool,
    /// Store the fitted values in the scenario file's `[identified]` table (the rest of the file
    /// is kept as it is; the file is replaced whole or not at all).
    #[arg(long)]
    write: bool,
}

/// Run `hysc identify`.
pub fn run(a: Args) -> Result<(), Failure> {
    let (sc, text) = load_scenario(&a.scenario)?;
    let (r, _trace) = identify(&sc).map_err(|e| Failure::in_file(a.scenario.display(), e))?;
    if a.json {
        outln!("{}", r.to_json())?;
    } else {
        out!("{}", r.to_text(&sc))?;
    }
    if a.write {
        let out = write_identified(&text, &r.fit)
            .map_err(|e| Failure::in_file(a.scenario.display(), e))?;
        write_atomic(&a.scenario, out.as_bytes())?;
        eprintln!(
            "wrote the fit to [identified] in {} (use it with hybrid.abstraction = \"identified\")",
            a.scenario.display()
        );
    }
    Ok(())
}
