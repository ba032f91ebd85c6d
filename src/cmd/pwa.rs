//! `hysc pwa FILE.hys [--format text|json] [-o OUT] [--plot OUT.svg --axes A,B] [--fix
//! NAME=VALUE]... [--param NAME=VALUE]... [--max-regions N] [--max-nodes N] [--keep-redundant]`:
//! the piecewise-affine form of the model's MLD (`compiler::pwa`), listed or as JSON, and
//! optionally its regions drawn over two entries of (x, u) with the others fixed.

use super::compile::{compile_file, ParamArgs};
use super::{write_atomic, Failure};
use compiler::mld::Mld;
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
            let spec = slice_spec(&c.mld, axes, &args.fix)?;
            let svg = pwa_slice_svg(&pwa, &spec)
                .map_err(|e| Failure::user(format!("cannot draw {}: {e}", path.display())))?;
            Some((path, svg, spec.note))
        }
        _ => None,
    };
    match &args.output {
        Some(path) => write_atomic(path, text.as_bytes())?,
        None => print!("{text}"),
    }
    if let Some((path, svg, note)) = plot {
        write_atomic(path, svg.as_bytes())?;
        eprintln!("wrote {} ({note})", path.display());
    }
    Ok(())
}

/// The entry of `[x; u]` called `name`.
fn entry(m: &Mld, name: &str, what: &str) -> Result<usize, Failure> {
    m.names
        .x
        .iter()
        .chain(&m.names.u)
        .position(|n| n == name)
        .ok_or_else(|| {
            let all: Vec<&str> = m
                .names
                .x
                .iter()
                .chain(&m.names.u)
                .map(|s| s.as_str())
                .collect();
            Failure::user(format!(
                "{what}: `{name}` is not a state or input of the model (they are: {})",
                all.join(", ")
            ))
        })
}

fn bounds(m: &Mld, j: usize) -> (f64, f64, bool) {
    if j < m.nx {
        (m.xl[j], m.xu[j], j >= m.nxr)
    } else {
        let i = j - m.nx;
        (m.ul[i], m.uu[i], i >= m.nur)
    }
}

/// Axes, fixed values and ranges of the plot from `--axes` and `--fix`.
fn slice_spec(m: &Mld, axes: &str, fix: &[String]) -> Result<SlicePlot, Failure> {
    let names: Vec<&str> = axes.split(',').map(str::trim).collect();
    let [n0, n1] = names[..] else {
        return Err(Failure::user(format!(
            "--axes: expected two names separated by a comma, got `{axes}`"
        )));
    };
    let a = [entry(m, n0, "--axes")?, entry(m, n1, "--axes")?];
    if a[0] == a[1] {
        return Err(Failure::user("--axes: the two axes must differ"));
    }
    let mut range = [(0.0, 0.0); 2];
    for (k, &j) in a.iter().enumerate() {
        let (lo, hi, boolean) = bounds(m, j);
        if boolean {
            return Err(Failure::user(format!(
                "--axes: `{}` is Boolean; the axes must be real entries",
                names[k]
            )));
        }
        if !lo.is_finite() || !hi.is_finite() || hi <= lo {
            return Err(Failure::user(format!(
                "--axes: `{}` has no finite range to draw (bounds [{lo}, {hi}])",
                names[k]
            )));
        }
        range[k] = (lo, hi);
    }
    let nw = m.nx + m.nu;
    let mut at = vec![f64::NAN; nw];
    let mut given = vec![false; nw];
    for f in fix {
        let (name, value) = f
            .split_once('=')
            .ok_or_else(|| Failure::user(format!("--fix: expected NAME=VALUE, got `{f}`")))?;
        let j = entry(m, name.trim(), "--fix")?;
        let v: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| {
                Failure::user(format!("--fix {name}: `{value}` is not a finite number"))
            })?;
        let (lo, hi, boolean) = bounds(m, j);
        if a.contains(&j) {
            return Err(Failure::user(format!("--fix: `{name}` is on an axis")));
        }
        if boolean && v != 0.0 && v != 1.0 {
            return Err(Failure::user(format!(
                "--fix: `{name}` is Boolean: give 0 or 1"
            )));
        }
        if v < lo || v > hi {
            return Err(Failure::user(format!(
                "--fix: {name} = {v} is outside its bounds [{lo}, {hi}]"
            )));
        }
        at[j] = v;
        given[j] = true;
    }
    let mut parts = Vec::new();
    let all: Vec<&String> = m.names.x.iter().chain(&m.names.u).collect();
    for j in 0..nw {
        if a.contains(&j) {
            continue;
        }
        if !given[j] {
            let (lo, hi, _) = bounds(m, j);
            at[j] = if lo <= 0.0 && 0.0 <= hi {
                0.0
            } else if lo.is_finite() && hi.is_finite() {
                0.5 * (lo + hi)
            } else if lo.is_finite() {
                lo
            } else {
                hi
            };
        }
        let how = if given[j] { "" } else { " (default)" };
        parts.push(format!(
            "{} = {}{how}",
            all[j],
            compiler::export::num(at[j])
        ));
    }
    let note = if parts.is_empty() {
        "no other entries of x and u".to_string()
    } else {
        format!("fixed: {}", parts.join(", "))
    };
    Ok(SlicePlot {
        axes: a,
        at: at
            .into_iter()
            .map(|v| if v.is_nan() { 0.0 } else { v })
            .collect(),
        range,
        note,
    })
}
