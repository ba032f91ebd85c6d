//! `hysc compile FILE.hys [-o OUT] [--format json|m|text] [--m-layout b5|hysdel2] [--param
//! NAME=VALUE]... [--params FILE] [--tighten]`: compile a model to its MLD and export it.

use super::parse::stderr_color;
use super::{read_file, write_atomic, Failure};
use compiler::params::ParamValue;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Values of symbolic parameters on the command line (shared by `compile` and `check`).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ParamArgs {
    /// A parameter's value, `NAME=VALUE` (repeatable): a number, TRUE/FALSE, or a matrix
    /// literal `[0.5; 0.45]` (column), `[1 2 3]` (row), `[1, 2; 3, 4]`.
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = compiler::params::parse_assignment)]
    pub param: Vec<(String, ParamValue)>,
    /// A TOML file of parameter values (`NAME = number`, `NAME = [1, 2]` for a column,
    /// `NAME = [[1, 2], [3, 4]]` for a matrix; top level or in `[params]`); `--param` wins over
    /// it.
    #[arg(long = "params", value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Most elements of one declared vector or matrix, or values of one range (default
    /// 1,000,000).
    #[arg(long, value_name = "N")]
    pub max_elements: Option<usize>,
    /// Most scalar variables plus scalar items of the expanded model (default 1,000,000).
    #[arg(long, value_name = "N")]
    pub max_items: Option<usize>,
}

impl ParamArgs {
    /// The expansion's size limits, defaults where not given.
    pub fn limits(&self) -> compiler::expand::Limits {
        let d = compiler::expand::Limits::default();
        compiler::expand::Limits {
            max_elements: self.max_elements.unwrap_or(d.max_elements),
            max_items: self.max_items.unwrap_or(d.max_items),
        }
    }

    /// The merged parameter values.
    pub fn values(&self) -> Result<BTreeMap<String, ParamValue>, Failure> {
        let mut out = BTreeMap::new();
        if let Some(p) = &self.params {
            let bytes = read_file(p)?;
            let text = String::from_utf8_lossy(&bytes);
            out = compiler::params::parse_toml(&text)
                .map_err(|e| Failure::in_file(p.display(), e))?;
        }
        for (k, v) in &self.param {
            out.insert(k.clone(), v.clone());
        }
        Ok(out)
    }
}

/// Arguments of `hysc compile`.
#[derive(clap::Args)]
pub struct Args {
    /// The model to compile.
    file: PathBuf,
    /// Output file (written whole or not at all); standard output without it.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    output: Option<PathBuf>,
    /// Output format: JSON (HYSDEL 2's field names), a MATLAB/Octave script, or a text listing.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    format: Format,
    /// Layout of `--format m`: `b5` writes S.B5, S.D5, S.E5 (HYSDEL 2 with -5); `hysdel2` is
    /// HYSDEL 2's default (no B5, D5; constants as the columns of the input `_const` = 1).
    #[arg(long, value_enum, default_value_t = MLayout::B5)]
    m_layout: MLayout,
    #[command(flatten)]
    params: ParamArgs,
    /// Tighten big-M constants by LP over the model's own constraints (report on stderr).
    #[arg(long)]
    tighten: bool,
}

/// Output formats of `hysc compile`.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Format {
    /// JSON as cli.md describes.
    Json,
    /// A MATLAB/Octave script defining the struct S.
    M,
    /// A readable listing with named rows and columns.
    Text,
}

/// Layouts of the `.m` script (`compiler::export::matlab::Layout`).
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum MLayout {
    /// B5, D5, E5 (HYSDEL 2 with -5).
    B5,
    /// HYSDEL 2 without -5: no B5, D5.
    Hysdel2,
}

/// Parse and compile `file`; every diagnostic (warnings too) is printed to stderr.
pub fn compile_file(
    file: &Path,
    params: &ParamArgs,
    tighten: bool,
) -> Result<compiler::Compiled, Failure> {
    let values = params.values()?;
    let bytes = read_file(file)?;
    let name = file.display().to_string();
    let opts = compiler::Options {
        params: values,
        quiet_overrides: false,
        tighten,
        source: None,
        limits: params.limits(),
    };
    let result = compiler::compile_bytes(&bytes, &name, &opts);
    let diags = match &result {
        Ok(c) => c.all_warnings(),
        Err(e) => e.all_diagnostics(),
    };
    if !diags.is_empty() {
        let text = String::from_utf8_lossy(&bytes);
        eprint!(
            "{}",
            dsl::diagnostic::render(&diags, &name, &text, stderr_color())
        );
    }
    result.map_err(|e| {
        eprintln!("error: {name}: {e}");
        Failure::reported()
    })
}

/// Runs `hysc compile`.
pub fn run(args: Args) -> Result<(), Failure> {
    let c = compile_file(&args.file, &args.params, args.tighten)?;
    if let Some(rep) = &c.tighten {
        eprint!("{}", rep.to_text());
    }
    use compiler::export::{export, matlab::Layout, Format as Export};
    let format = match (args.format, args.m_layout) {
        (Format::Json, _) => Export::Json,
        (Format::M, MLayout::B5) => Export::Matlab(Layout::B5),
        (Format::M, MLayout::Hysdel2) => Export::Matlab(Layout::Hysdel2),
        (Format::Text, _) => Export::Text,
    };
    let text = export(&c.mld, format);
    match &args.output {
        Some(path) => write_atomic(path, text.as_bytes()),
        None if text.ends_with('\n') => out!("{text}"),
        None => outln!("{text}"),
    }
}
