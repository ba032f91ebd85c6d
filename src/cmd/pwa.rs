//! `hysc pwa FILE.hys [--format text|json] [-o OUT] [--plot OUT.svg --axes A,B] [--fix
//! NAME=VALUE]... [--param NAME=VALUE]... [--max-regions N] [--max-nodes N] [--keep-redundant]`:
//! the piecewise-affine form of the model's MLD (`compiler::pwa`), listed or as JSON, and
//! optionally its regions drawn over two entries of (x, u) with the others fixed.

use super::compile::{compile_file, ParamArgs};
use super::{write_atomic, Failure};
use runtime::report::{pwa_slice_svg, SlicePlot};
use std::path::PathBuf;

/// Arguments of `hysc pwa`.
#[derive(clap::Args)]
pub struct Args {
    /// The model.
    file: PathBuf,
    /// Output format: a readable listing or JSON (keys in cli.md).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
    /// Write the listing or JSON to this file (whole or not at all) instead of standard output.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    output: Option<PathBuf>,
    /// Draw the regions over the two entries of `--axes` into this SVG file.
    #[arg(long, value_name = "OUT.svg", requires = "axes")]
    plot: Option<PathBuf>,
    /// The two real entries of x or u on the axes of the plot, by name: `x(1),x(2)`.
    #[arg(long, value_name = "A,B", requires = "plot")]
    axes: Option<String>,
    /// Value of another entry of x or u in the plot (repeatable); the others are 0 when their
    /// bounds allow, else the middle of their bounds.
    #[arg(long = "fix", value_name = "NAME=VALUE", requires = "plot")]
    fix: Vec<String>,
    #[command(flatten)]
    params: ParamArgs,
    /// Give up beyond this many regions.
    #[arg(long, default_value_t = 10_000)]
    max_regions: usize,
    /// Give up beyond this many search nodes.
    #[arg(long, default_value_t = 1_000_000)]
    max_nodes: usize,
    /// Keep the inequalities that the others imply (saves one LP per row and region).
    #[arg(long)]
    keep_redundant: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Format {
    /// Per region: mode, inequalities, dynamics and outputs.
    Text,
    /// The JSON layout of cli.md.
    Json,
}

/// Runs `hysc pwa`.
pub fn run(args: Args) -> Result<(), Failure> {
    let c = compile_file(&args.file, &args.params, false)?;
    let opts = compiler::pwa::Options {
        max_regions: args.max_regions,
        max_nodes: args.max_nodes,
        minimal: !args.keep_redundant,
        overlaps: true,
    };
    let pwa = compiler::pwa::convert(&c.mld, &opts)
        .map_err(|e| Failure::in_file(args.file.display(), e))?;
    let text = match args.format {
        Format::Text => compiler::pwa::export::to_text(&pwa),
        Format::Json => compiler::pwa::export::to_json(&pwa),
    };
    // everything is computed before anything is written
    let plot = match (&args.plot, &args.axes) {
        (Some(path), Some(axes)) => {
            let spec = SlicePlot::from_args(&c.mld, axes, &args.fix).map_err(Failure::user)?;
            let svg = pwa_slice_svg(&pwa, &spec)
                .map_err(|e| Failure::user(format!("cannot draw {}: {e}", path.display())))?;
            Some((path, svg, spec.note))
        }
        _ => None,
    };
    match &args.output {
        Some(path) => write_atomic(path, text.as_bytes())?,
        None => out!("{text}")?,
    }
    if let Some((path, svg, note)) = plot {
        write_atomic(path, svg.as_bytes())?;
        eprintln!("wrote {} ({note})", path.display());
    }
    Ok(())
}
