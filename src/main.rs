//! `hysc`: the command line of the hysc toolchain (see `../shared/spec/cli.md` for the contract).
//!
//! Each subcommand lives in `src/cmd/<name>.rs`: it parses its arguments, calls one library entry
//! point and prints. Exit codes: 0 success, 1 user error (bad model, bad scenario, ...), 2 bad
//! arguments (clap's own exit code), 141 standard output closed by its reader (`| head`; quietly,
//! as a process stopped by `SIGPIPE`).

#[cfg(feature = "bus")]
mod bus;
mod cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hysc",
    version,
    about = "Hybrid systems: .hys models to MLD form, and hybrid MPC"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    // Each helper adds its variant here: `Name(cmd::name::Args)`.
    /// Fit the hybrid abstraction's alpha, beta per axis on the lower closed loop.
    Identify(cmd::identify::Args),
    /// Fly a setpoint step of one vehicle; write an SVG figure and a CSV.
    Step(cmd::step::Args),
    /// Parse a model; print a summary, or the AST as JSON.
    Parse(cmd::parse::Args),
    /// Print a model in canonical layout (or check / rewrite it), keeping comments.
    Fmt(cmd::fmt::Args),
    /// Compile a model to its MLD (JSON, MATLAB/Octave script or text listing).
    Compile(cmd::compile::Args),
    /// Check on sampled states and inputs that the MLD means the model.
    Check(cmd::check::Args),
    /// The piecewise-affine form of a model: regions, their dynamics and outputs (and a plot).
    Pwa(cmd::pwa::Args),
    /// Solve a CPLEX-LP MIQP with our branch-and-bound; print status, objective, statistics.
    Solve(cmd::solve::Args),
    /// Receding-horizon hybrid MPC on a compiled model (the MLD as the plant); trajectory CSV.
    Mpc(cmd::mpc::Args),
    /// Fly the reference mission closed loop; write summary.json, trajectories.csv, figures.
    Simulate(cmd::simulate::Args),
    /// Fly the mission under every planner; print the paper's Table 3 beside ours.
    Compare(cmd::compare::Args),
    /// The mission's plants and obstacles as a process; vehicles are `hysc fly` on a bus.
    #[cfg(feature = "bus")]
    World(cmd::world::Args),
    /// One vehicle's controller as a process on the bus.
    #[cfg(feature = "bus")]
    Fly(cmd::fly::Args),
    /// Start the world and one process per vehicle on loopback; print the summary.
    #[cfg(feature = "bus")]
    Formation(cmd::formation::Args),
    /// Fly many random missions derived from a scenario in parallel; a table of outcomes.
    Sweep(cmd::sweep::Args),
}

/// Stack for the command thread: the AST and IR walkers recurse once per expression level, and
/// a model may hold sums of thousands of terms (`dsl::MAX_EXPR_DEPTH`).
const MAIN_STACK: usize = 512 << 20;

fn main() -> ExitCode {
    let cli = Cli::parse();
    std::thread::Builder::new()
        .name("hysc".into())
        .stack_size(MAIN_STACK)
        .spawn(move || run(cli))
        .ok()
        .and_then(|h| h.join().ok())
        .unwrap_or_else(|| {
            eprintln!("error: internal error: the command thread failed");
            ExitCode::from(1)
        })
}

fn run(cli: Cli) -> ExitCode {
    let result: Result<(), cmd::Failure> = match cli.command {
        Command::Identify(a) => cmd::identify::run(a),
        Command::Step(a) => cmd::step::run(a),
        Command::Parse(a) => cmd::parse::run(a),
        Command::Fmt(a) => cmd::fmt::run(a),
        Command::Solve(a) => cmd::solve::run(a),
        Command::Mpc(a) => cmd::mpc::run(a),
        Command::Compile(a) => cmd::compile::run(a),
        Command::Check(a) => cmd::check::run(a),
        Command::Pwa(a) => cmd::pwa::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Compare(a) => cmd::compare::run(a),
        #[cfg(feature = "bus")]
        Command::World(a) => cmd::world::run(a),
        #[cfg(feature = "bus")]
        Command::Fly(a) => cmd::fly::run(a),
        #[cfg(feature = "bus")]
        Command::Formation(a) => cmd::formation::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => f.exit_code(),
    }
}
