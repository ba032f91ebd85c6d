//! `hysc compare SCENARIO.toml [--duration S] [--out DIR]`: the three schemes on one scenario,
//! the paper's Table 3 beside ours, and the decentralized scheme with the between-samples
//! condition off and on.

use super::identify::load_scenario;
use super::simulate::{
    check_duration, make_dir, print_summary, run_mission, write_run, CliObserver,
};
use super::{write_atomic, Failure};
use runtime::mission::report::{compare_table, summary_json};
use runtime::mission::simulate::SimOptions;
use runtime::planner::PlannerKind;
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
    let base = a.scenario.parent().map(Path::to_path_buf);
    let mut runs = Vec::new();
    let mut plans: Vec<(PlannerKind, Option<bool>, String)> = PlannerKind::ALL
        .iter()
        .map(|k| (*k, None, k.as_str().to_string()))
        .collect();
    // the between-samples condition flipped, on the decentralized scheme
    let flipped = !sc.hybrid.between_samples;
    plans.push((
        PlannerKind::Decentralized,
        Some(flipped),
        format!(
            "decentralized_between_{}",
            if flipped { "on" } else { "off" }
        ),
    ));
    for (kind, between, label) in plans {
        let opts = SimOptions {
            planner: kind,
            duration_s: a.duration,
            between_samples: between,
            base_dir: base.clone(),
        };
        let mut obs = CliObserver::new(&label, None);
        let r = run_mission(&sc, &a.scenario, &opts, &mut obs)?;
        write_run(&a.out.join(&label), &sc, &r)?;
        print_summary(&r)?;
        runs.push(r);
    }
    let main: Vec<&_> = runs[..3].iter().collect();
    let table = compare_table(&main);
    let list: Vec<_> = main.iter().map(|r| summary_json(r)).collect();
    write_atomic(
        &a.out.join("compare.json"),
        serde_json::to_string_pretty(&list)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    // deepest penetration with the between-samples condition off and on
    let (on, off) = if sc.hybrid.between_samples {
        (&runs[0], &runs[3])
    } else {
        (&runs[3], &runs[0])
    };
    let between = serde_json::json!([summary_json(off), summary_json(on)]);
    write_atomic(
        &a.out.join("between_samples.json"),
        serde_json::to_string_pretty(&between)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    let mut text = table;
    text.push_str(&format!(
        "\nBetween samples (decentralized): deepest penetration of an obstacle along the flown \
         paths {:.3} m with the condition off ({} collisions), {:.3} m with it on ({} collisions)\n",
        off.contacts.max_penetration,
        off.contacts.collisions,
        on.contacts.max_penetration,
        on.contacts.collisions
    ));
    write_atomic(&a.out.join("table.txt"), text.as_bytes())?;
    outln!()?;
    out!("{text}")?;
    outln!(
        "wrote {}/{{compare.json, between_samples.json, table.txt}} and one folder per run",
        a.out.display()
    )?;
    Ok(())
}
