//! What the mission commands (`simulate`, `compare`, `sweep`, `step`, `identify` and the bus
//! commands) share on the command line: reading the scenario, the planner argument, the
//! progress bar and LP dump, writing a run's files, and reporting mission errors.

use super::{read_file, write_atomic, Failure};
use runtime::miqp::lp_format::write_lp;
use runtime::miqp::Miqp;
use runtime::mission::report::run_files;
use runtime::mission::simulate::Progress;
use runtime::mission::{MissionError, MissionResult, Observer, Scenario};
use runtime::planner::PlannerKind;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// Read and validate a scenario file; errors name the file and, for syntax, the line.
pub fn load_scenario(path: &Path) -> Result<(Scenario, String), Failure> {
    let bytes = read_file(path)?;
    let text = String::from_utf8(bytes)
        .map_err(|_| Failure::user(format!("{}: not UTF-8 text", path.display())))?;
    let sc = Scenario::from_toml(&text).map_err(|e| match e.line_col(&text) {
        Some((line, col)) => Failure::in_file(format_args!("{}:{line}:{col}", path.display()), e),
        None => Failure::in_file(path.display(), e),
    })?;
    Ok((sc, text))
}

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

/// Progress on stderr (a bar on a terminal, nothing otherwise) and the LP dump.
pub struct CliObserver {
    label: String,
    tty: bool,
    dump: Option<PathBuf>,
    /// The first dump failure, reported at the end.
    pub dump_error: Option<String>,
    /// How many problems were dumped.
    pub dumped: usize,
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

/// Write files named relative to `dir` (created if missing), each whole or not at all.
pub fn write_files<'a>(
    dir: &Path,
    files: impl IntoIterator<Item = &'a (&'static str, String)>,
) -> Result<(), Failure> {
    make_dir(dir)?;
    for (name, text) in files {
        write_atomic(&dir.join(name), text.as_bytes())?;
    }
    Ok(())
}

/// Write a run's summary, trajectories and figures into `dir` ([`run_files`]).
pub fn write_run(dir: &Path, sc: &Scenario, r: &MissionResult) -> Result<(), Failure> {
    let files = run_files(sc, r).map_err(Failure::user)?;
    write_files(dir, &files)
}
