//! `hysc sweep SCENARIO.toml --count N [--seed S] [--jobs J] [--out DIR]`: random missions
//! derived from the scenario, flown in parallel (`runtime::mission::sweep`); a table of their
//! outcomes, the worst seeds with the command that replays each, and `DIR/sweep.json`.

use super::mission::load_scenario;
use super::mission::{check_duration, make_dir, PlannerArg};
use super::{write_atomic, Failure};
use runtime::mission::sweep::{run_sweep, SweepReport, SweepSettings};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// On or off.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    /// On.
    On,
    /// Off.
    Off,
}

/// Arguments of `hysc sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario the random missions are derived from (TOML; see models/formation.toml).
    scenario: PathBuf,
    /// Number of random missions.
    #[arg(long)]
    count: usize,
    /// Seed of the first mission (mission i has seed S + i; `--seed S+i --count 1` replays it).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Missions flown at once (threads).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Output directory for `sweep.json` (created if missing).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Simulated time of each mission (s); overrides the scenario's `mission.duration`.
    #[arg(long)]
    duration: Option<f64>,
    /// The between-samples condition, overriding `hybrid.between_samples`.
    #[arg(long, value_enum)]
    between_samples: Option<Switch>,
    /// The upper-layer scheme.
    #[arg(long, value_enum, default_value = "decentralized")]
    planner: PlannerArg,
}

/// Run `hysc sweep`.
pub fn run(a: Args) -> Result<(), Failure> {
    check_duration(a.duration)?;
    let (sc, _) = load_scenario(&a.scenario)?;
    let set = SweepSettings {
        count: a.count,
        seed: a.seed,
        jobs: a.jobs,
        planner: a.planner.into(),
        duration_s: a.duration,
        between_samples: a.between_samples.map(|s| s == Switch::On),
        base_dir: a.scenario.parent().map(Path::to_path_buf),
    };
    if let Err(e) = set.validate() {
        eprintln!("error: --{e}");
        return Err(Failure { code: 2 });
    }
    let tty = std::io::stderr().is_terminal();
    let progress = |done: usize, total: usize| {
        if tty {
            let mut e = std::io::stderr();
            let _ = write!(e, "\rsweep: {done}/{total} missions");
            if done == total {
                let _ = writeln!(e);
            }
            let _ = e.flush();
        }
    };
    let r =
        run_sweep(&sc, &set, &progress).map_err(|e| Failure::in_file(a.scenario.display(), e))?;
    if let Some(dir) = &a.out {
        make_dir(dir)?;
        let text = serde_json::to_string_pretty(&r.json()).unwrap_or_default();
        write_atomic(&dir.join("sweep.json"), text.as_bytes())?;
    }
    print_report(&a, &r)
}

fn print_report(a: &Args, r: &SweepReport) -> Result<(), Failure> {
    outln!(
        "sweep: {} missions of {:.0} s ({}, seeds {}..={}), {} jobs, {:.1} s wall",
        r.cases.len(),
        r.duration_s,
        r.planner,
        a.seed,
        a.seed + r.cases.len() as u64 - 1,
        r.jobs,
        r.wall_time_s
    )?;
    out!("{}{}", SweepReport::table_header(), r.table_row())?;
    let worst = r.worst(5);
    if !worst.is_empty() {
        outln!("worst cases (replay one with the command beside it):")?;
    }
    let mut extra = String::new();
    if let Some(d) = a.duration {
        extra.push_str(&format!(" --duration {d}"));
    }
    if let Some(b) = a.between_samples {
        extra.push_str(if b == Switch::On {
            " --between-samples on"
        } else {
            " --between-samples off"
        });
    }
    for c in worst {
        let ttt = c
            .time_to_target_s
            .map_or("never".into(), |t| format!("{t:.1} s"));
        outln!(
            "  seed {}: {} collisions ({} explained), {} no safe plan, {} fallbacks, target at \
             {ttt}, max penetration {:.3} m   hysc sweep {} --count 1 --seed {}{extra}",
            c.seed,
            c.collisions,
            c.explained_collisions,
            c.no_safe_plan,
            c.hybrid_fallbacks,
            c.max_penetration_m,
            a.scenario.display(),
            c.seed
        )?;
    }
    if let Some(dir) = &a.out {
        outln!("  wrote {}", dir.join("sweep.json").display())?;
    }
    Ok(())
}
