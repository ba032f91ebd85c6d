//! The hysc compiler: `.hys` AST to Mixed Logical Dynamical form.
//!
//! Pipeline: resolve and expand the AST into the scalar [`ir::Model`], derive bounds by interval
//! arithmetic, lower every item to mixed-integer linear rows, assemble the [`mld::Mld`].
#![warn(missing_docs)]

pub mod bounds;
pub mod check;
pub mod eval;
pub mod expand;
pub mod export;
pub mod ir;
pub mod logic;
pub mod lower;
pub mod lp;
pub mod mld;
pub mod params;
pub mod pwa;
pub mod resolve;
pub mod tighten;

use dsl::diagnostic::Diagnostic;
use std::collections::BTreeMap;

/// Settings of [`compile`].
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Values of parameters (`--param NAME=VALUE`, `--params FILE.toml`): scalars, vectors or
    /// matrices. A value replaces the model's one, shape included, and gives a symbolic
    /// parameter (declared without a value) its value.
    pub params: BTreeMap<String, params::ParamValue>,
    /// No warning when a value of [`Options::params`] overrides a value written in the model
    /// (a scenario file supplies them on purpose). Names that are not parameters of the model
    /// are still warned about. Default `false`: every override is a warning.
    pub quiet_overrides: bool,
    /// Tighten big-M constants by LP over the model's own constraints (`--tighten`).
    pub tighten: bool,
    /// The source text the AST was parsed from, for line numbers in the source map (line 0
    /// without it).
    pub source: Option<String>,
}

/// A compiled model: the scalar IR, its MLD, and the warnings of every stage.
#[derive(Debug, Clone)]
pub struct Compiled {
    /// The expanded scalar model (what `eval` and `check` read).
    pub model: ir::Model,
    /// The MLD.
    pub mld: mld::Mld,
    /// Warnings of expansion and lowering.
    pub warnings: Vec<Diagnostic>,
    /// Every big-M site of the lowering with the range used.
    pub big_m: Vec<lower::BigM>,
    /// With [`Options::tighten`]: the big-M ranges before and after tightening.
    pub tighten: Option<tighten::Report>,
}

/// Compile an AST to its MLD: resolve and expand (every front-end check), then bounds and
/// lowering. On failure, the `Err` holds every diagnostic found, warnings included.
pub fn compile(ast: &dsl::ast::Ast, opts: &Options) -> Result<Compiled, Vec<Diagnostic>> {
    let (model, mut diags) = expand::expand(
        ast,
        &expand::ExpandOptions {
            params: &opts.params,
            quiet_overrides: opts.quiet_overrides,
            source: opts.source.as_deref(),
        },
    );
    if diags.iter().any(Diagnostic::is_error) {
        return Err(diags);
    }
    let lopts = lower::LowerOptions {
        tighten: opts.tighten,
        ..Default::default()
    };
    match lower::build_mld(&model, &lopts) {
        Ok(mut out) => {
            diags.append(&mut out.warnings);
            Ok(Compiled {
                mld: out.mld,
                model,
                warnings: diags,
                big_m: out.big_m,
                tighten: out.tighten,
            })
        }
        Err(mut e) => {
            diags.append(&mut e);
            Err(diags)
        }
    }
}
