//! `hysc simulate SCENARIO.toml [--planner decentralized|centralized|potential] [--duration S]
//! [--out DIR] [--dump-miqp DIR]`: the closed-loop mission; writes `summary.json`,
//! `trajectories.csv` and the SVG figures.

use super::identify::load_scenario;
use super::{write_atomic, Failure};
use runtime::miqp::lp_format::write_lp;
use runtime::miqp::Miqp;
use runtime::mission::report::{plot_data, summary_json, trajectories_csv};
use runtime::mission::simulate::{Progress, SimOptions};
use runtime::mission::{simulate, MissionError, MissionResult, Observer, Scenario};
use runtime::planner::PlannerKind;
use runtime::report::mission::{positions_svg, top_view_svg, trajectories_3d_svg, voltages_svg};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// The planning scheme on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum PlannerArg {
    /// One hybrid MPC per vehicle, neighbours as obstacles.
    Decentralized,
    /// One hybrid MPC for the whole formation.
    Centralized,
    /// Potential fields (paper section 3).
    Potential,
}

impl From<PlannerArg> for PlannerKind {
    fn from(p: PlannerArg) -> Self {
        match p {
            PlannerArg::Decentralized => PlannerKind::Decentralized,
            PlannerArg::Centralized => PlannerKind::Centralized,
            PlannerArg::Potential => PlannerKind::Potential,
        }
    }
}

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

/// Progress on stderr (a bar on a terminal, nothing otherwise) and the LP dump.
pub struct CliObserver {
    label: String,
    tty: bool,
    dump: Option<PathBuf>,
    /// The first dump failure, reported at the end.
    pub dump_error: Option<String>,
    dumped: usize,
}

impl CliObserver {
    /// An observer for a run called `label`.
    pub fn new(label: &str, dump: Option<PathBuf>) -> Self {
        CliObserver {
            label: label.to_string(),
            tty: std::io::stderr().is_terminal(),
            dump,
            dump_error: None,
            dumped: 0,
        }
    }
}

impl Observer for CliObserver {
    fn progress(&mut self, p: &Progress) {
        if !self.tty || p.samples == 0 {
            return;
        }
        let frac = p.sample as f64 / p.samples as f64;
        let width = 30;
        let filled = (frac * width as f64).round() as usize;
        let mut e = std::io::stderr();
        let _ = write!(
            e,
            "\r{:<14} [{}{}] {:>3.0}%  {}/{} samples, {} fallbacks",
            self.label,
            "#".repeat(filled),
            "-".repeat(width - filled),
            frac * 100.0,
            p.sample,
            p.samples,
            p.fallbacks
        );
        if p.sample == p.samples {
            let _ = writeln!(e);
        }
        let _ = e.flush();
    }

    fn miqp(&mut self, name: &str, p: &Miqp) {
        let Some(dir) = &self.dump else { return };
        if self.dump_error.is_some() {
            return;
        }
        let path = dir.join(format!("{name}.lp"));
        let tmp = dir.join(format!(".{name}.lp.tmp"));
        let r = std::fs::write(&tmp, write_lp(p)).and_then(|_| std::fs::rename(&tmp, &path));
        match r {
            Ok(()) => self.dumped += 1,
            Err(e) => self.dump_error = Some(format!("cannot write {}: {e}", path.display())),
        }
    }

    fn wants_miqp(&self) -> bool {
        self.dump.is_some()
    }
}

/// Validate `--duration`.
pub fn check_duration(d: Option<f64>) -> Result<(), Failure> {
    if let Some(d) = d {
        if !(d.is_finite() && d > 0.0) {
            eprintln!("error: --duration must be a positive number of seconds, got {d}");
            return Err(Failure { code: 2 });
        }
    }
    Ok(())
}

/// Create a directory, with a clear message.
pub fn make_dir(dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::user(format!("cannot create {}: {e}", dir.display())))
}

/// Run one mission, reporting errors (rendered model diagnostics included).
pub fn run_mission(
    sc: &Scenario,
    path: &Path,
    opts: &SimOptions,
    obs: &mut dyn Observer,
) -> Result<MissionResult, Failure> {
    simulate(sc, opts, obs).map_err(|e| mission_failure(path, e))
}

/// A mission error about the scenario at `path`, printed now (a model's diagnostics rendered
/// with their source).
pub fn mission_failure(path: &Path, e: MissionError) -> Failure {
    match e {
        MissionError::Planner(p) => {
            // a model's diagnostics with their source; any other planner error is the line below
            if matches!(p, runtime::planner::PlannerError::Model { .. }) {
                eprintln!("{}", p.render(std::io::stderr().is_terminal()));
            }
            Failure::user(format!("{}: {p}", path.display()))
        }
        other => Failure::user(format!("{}: {other}", path.display())),
    }
}

/// Write a run's summary, trajectories and figures into `dir` (each file whole or not at all).
pub fn write_run(dir: &Path, sc: &Scenario, r: &MissionResult) -> Result<(), Failure> {
    make_dir(dir)?;
    let summary = serde_json::to_string_pretty(&summary_json(r)).unwrap_or_default();
    write_atomic(&dir.join("summary.json"), summary.as_bytes())?;
    write_atomic(
        &dir.join("trajectories.csv"),
        trajectories_csv(r).as_bytes(),
    )?;
    let plot = plot_data(r, sc.mission.target, (sc.lower.v_min, sc.lower.v_max));
    type Figure =
        fn(&runtime::report::mission::MissionPlot) -> Result<String, runtime::report::PlotError>;
    let figures: [(&str, Figure); 4] = [
        ("trajectories_3d.svg", trajectories_3d_svg),
        ("top_view.svg", top_view_svg),
        ("positions.svg", positions_svg),
        ("voltages.svg", voltages_svg),
    ];
    for (name, f) in figures {
        let svg = f(&plot).map_err(|e| Failure::user(format!("figure {name}: {e}")))?;
        write_atomic(&dir.join(name), svg.as_bytes())?;
    }
    Ok(())
}

/// One line per figure of merit.
pub fn print_summary(r: &MissionResult) -> Result<(), Failure> {
    let m = &r.metrics;
    let c = &r.contacts;
    let min_obs = c.nearest_obstacle();
    outln!(
        "{}: {:.0} s simulated in {:.1} s wall{}",
        r.planner,
        r.duration_s,
        r.wall_time_s,
        if r.planner.is_hybrid() {
            format!(
                ", between-samples condition {}",
                if r.between_samples { "on" } else { "off" }
            )
        } else {
            String::new()
        }
    )?;
    outln!(
        "  J_tt {:.1}  J_fpt {:.1}  J_u {:.2}  (samples {}..{})",
        m.j_tt,
        m.j_fpt,
        m.j_u,
        m.samples.0,
        m.samples.1
    )?;
    outln!(
        "  collisions {}  max penetration {:.3} m  min distance to obstacles {:.3} m, between vehicles {:.3} m",
        c.collisions, c.max_penetration, min_obs, c.min_vehicle_distance
    )?;
    let ttt = m
        .time_to_target
        .map_or("never".into(), |t| format!("{t:.1} s"));
    let fe: Vec<String> = m
        .formation_final_error
        .iter()
        .map(|e| format!("{e:.3}"))
        .collect();
    outln!(
        "  leader final error {:.3} m, within tolerance at {ttt}; formation error at the end [{}] m",
        m.leader_final_error,
        fe.join(", ")
    )?;
    if r.planner.is_hybrid() {
        outln!(
            "  hybrid: {} solves, {} fallbacks; solve ms median {:.2}, p95 {:.2}, max {:.2}; nodes median {:.0}, max {:.0}",
            m.hybrid_solves,
            m.hybrid_fallbacks,
            m.hybrid_solve_ms.median,
            m.hybrid_solve_ms.p95,
            m.hybrid_solve_ms.max,
            m.hybrid_nodes.median,
            m.hybrid_nodes.max
        )?;
    }
    outln!(
        "  linear MPC: us median {:.1}, p95 {:.1}, max {:.1}; {} QP fallbacks",
        m.lmpc_solve_us.median,
        m.lmpc_solve_us.p95,
        m.lmpc_solve_us.max,
        r.lmpc_fallbacks
    )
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
    let r = run_mission(&sc, &a.scenario, &opts, &mut obs)?;
    if let Some(e) = obs.dump_error {
        return Err(Failure::user(e));
    }
    write_run(&a.out, &sc, &r)?;
    print_summary(&r)?;
    for (t, v, what) in &r.contacts.events {
        outln!("  contact at {t:.2} s: vehicle {} {what}", v + 1)?;
    }
    if obs.dumped > 0 {
        outln!(
            "  wrote {} MIQPs to {}",
            obs.dumped,
            a.dump_miqp.as_deref().unwrap_or(Path::new(".")).display()
        )?;
    }
    outln!("  wrote {}/{{summary.json, trajectories.csv, trajectories_3d.svg, top_view.svg, positions.svg, voltages.svg}}", a.out.display())?;
    Ok(())
}
