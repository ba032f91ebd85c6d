//! `hysc simulate SCENARIO.toml [--planner decentralized|centralized|potential] [--duration S]
//! [--out DIR] [--dump-miqp DIR]`: the closed-loop mission; writes `summary.json`,
//! `trajectories.csv` and the SVG figures.

use super::mission::{
    check_duration, load_scenario, make_dir, mission_failure, write_run, CliObserver, PlannerArg,
};
use super::Failure;
use runtime::mission::report::summary_text;
use runtime::mission::{simulate, SimOptions};
use runtime::planner::PlannerKind;
use std::path::{Path, PathBuf};

/// Arguments of `hysc simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML; see models/formation.toml).
    scenario: PathBuf,
    /// The upper-layer scheme.
    #[arg(long, value_enum, default_value = "decentralized")]
    planner: PlannerArg,
    /// Simulated time (s); overrides the scenario's `mission.duration`.
    #[arg(long)]
    duration: Option<f64>,
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Write every posed MIQP in CPLEX LP format into this directory.
    #[arg(long, value_name = "DIR")]
    dump_miqp: Option<PathBuf>,
}

/// Run `hysc simulate`.
pub fn run(a: Args) -> Result<(), Failure> {
    check_duration(a.duration)?;
    let (sc, _) = load_scenario(&a.scenario)?;
    if let Some(d) = &a.dump_miqp {
        make_dir(d)?;
    }
    let kind: PlannerKind = a.planner.into();
    let opts = SimOptions {
        planner: kind,
        duration_s: a.duration,
        between_samples: None,
        base_dir: a.scenario.parent().map(Path::to_path_buf),
    };
    let mut obs = CliObserver::new(kind.as_str(), a.dump_miqp.clone());
    let r = simulate(&sc, &opts, &mut obs).map_err(|e| mission_failure(&a.scenario, e))?;
    if let Some(e) = obs.dump_error {
        return Err(Failure::user(e));
    }
    write_run(&a.out, &sc, &r)?;
    out!("{}", summary_text(&r))?;
    for (t, v, what) in &r.contacts.events {
        outln!("  contact at {t:.2} s: vehicle {} {what}", v + 1)?;
    }
    if obs.dumped > 0 {
        let dir = a.dump_miqp.as_deref().unwrap_or(Path::new("."));
        outln!("  wrote {} MIQPs to {}", obs.dumped, dir.display())?;
    }
    outln!("  wrote {}/{{summary.json, trajectories.csv, trajectories_3d.svg, top_view.svg, positions.svg, voltages.svg}}", a.out.display())
}
