//! `hysc check FILE.hys [--samples N] [--seed S] [--param ...] [--format text|json]`: compile
//! the model and check, on sampled states and inputs, that its MLD means the model (see
//! `compiler::check`). The last line of the text is `check: PASS ...` or `check: FAIL ...`
//! (undecided samples, by the search limit or by the tolerance, are a FAIL); exit 1 on FAIL.

use super::compile::{compile_file, ParamArgs};
use super::Failure;
use std::path::PathBuf;

/// Arguments of `hysc check`.
#[derive(clap::Args)]
pub struct Args {
    /// The model to check.
    file: PathBuf,
    /// Number of uniform samples of (x, u) (threshold points come on top).
    #[arg(long, default_value_t = 200)]
    samples: usize,
    /// Seed of the sampling.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Most search nodes per sample (a sample beyond it is undecided, and the check fails).
    #[arg(long, default_value_t = 20_000)]
    max_nodes: usize,
    #[command(flatten)]
    params: ParamArgs,
    /// Check the MLD compiled with `--tighten`.
    #[arg(long)]
    tighten: bool,
    /// Report format: the text (counterexample, samples the tolerance cannot decide, summary
    /// line last) or JSON (every count, `passed`, `summary`, `failure`,
    /// `cannot_decide_at_tolerance`).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
}

/// Report formats of `hysc check`.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Format {
    /// Readable lines, the summary last.
    Text,
    /// One JSON object (`compiler::check::CheckReport::to_json`).
    Json,
}

/// Runs `hysc check`.
pub fn run(args: Args) -> Result<(), Failure> {
    let c = compile_file(&args.file, &args.params, args.tighten)?;
    let opts = compiler::check::CheckOptions {
        samples: args.samples,
        seed: args.seed,
        max_nodes: args.max_nodes,
        ..Default::default()
    };
    let report = compiler::check::check(&c.model, &c.mld, &opts);
    if let Format::Json = args.format {
        out!("{}", report.to_json())?;
        return if report.passed() {
            Ok(())
        } else {
            Err(Failure::reported())
        };
    }
    out!(
        "{}: nx={} nu={} ny={} nd={} nz={} ne={}\n{}",
        args.file.display(),
        c.mld.nx,
        c.mld.nu,
        c.mld.ny,
        c.mld.nd,
        c.mld.nz,
        c.mld.ne,
        report.to_text()
    )?;
    if report.passed() {
        Ok(())
    } else {
        Err(Failure::reported())
    }
}
