//! `hysc compare SCENARIO.toml [--duration S] [--out DIR]`: the three schemes on one scenario,
//! the paper's Table 3 beside ours, and the decentralized scheme with the between-samples
//! condition off and on (`runtime::mission::compare`).

use super::mission::{
    check_duration, load_scenario, make_dir, mission_failure, write_files, write_run, CliObserver,
};
use super::Failure;
use runtime::mission::compare::{compare, CompareOptions};
use runtime::mission::report::summary_text;
use std::path::{Path, PathBuf};

/// Arguments of `hysc compare`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML; see models/formation.toml).
    scenario: PathBuf,
    /// Simulated time (s); overrides the scenario's `mission.duration`.
    #[arg(long)]
    duration: Option<f64>,
    /// Output directory: `compare.json`, `table.txt`, `between_samples.json`, and one folder
    /// per run with its summary, trajectories and figures.
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

/// Run `hysc compare`.
pub fn run(a: Args) -> Result<(), Failure> {
    check_duration(a.duration)?;
    let (sc, _) = load_scenario(&a.scenario)?;
    make_dir(&a.out)?;
    let opts = CompareOptions {
        duration_s: a.duration,
        base_dir: a.scenario.parent().map(Path::to_path_buf),
    };
    let c = compare(&sc, &opts, &mut |label| {
        Box::new(CliObserver::new(label, None))
    })
    .map_err(|e| mission_failure(&a.scenario, e))?;
    for run in &c.runs {
        write_run(&a.out.join(&run.label), &sc, &run.result)?;
        out!("{}", summary_text(&run.result))?;
    }
    write_files(&a.out, &c.files())?;
    out!("\n{}", c.table())?;
    outln!(
        "wrote {}/{{compare.json, between_samples.json, table.txt}} and one folder per run",
        a.out.display()
    )
}
