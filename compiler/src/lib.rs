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
pub mod mld;
pub mod params;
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

/// The stage at which [`compile_source`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The text did not parse.
    Parse,
    /// The model parsed but did not compile.
    Compile,
}

/// A failed [`compile_source`]: the stage and every diagnostic found (warnings included).
#[derive(Debug, Clone)]
pub struct SourceError {
    /// Where it stopped.
    pub stage: Stage,
    /// Every diagnostic, in the order found.
    pub diagnostics: Vec<Diagnostic>,
}

impl SourceError {
    /// The diagnostics rendered as `hysc` prints them, then the closing line
    /// `error: FILE: N errors found while parsing|compiling`.
    pub fn render(&self, file: &str, source: &str, color: bool) -> String {
        let n = self.diagnostics.iter().filter(|d| d.is_error()).count();
        format!(
            "{}error: {file}: {n} error{} found while {}\n",
            dsl::diagnostic::render(&self.diagnostics, file, source, color),
            if n == 1 { "" } else { "s" },
            match self.stage {
                Stage::Parse => "parsing",
                Stage::Compile => "compiling",
            }
        )
    }
}

/// Parse `source` (named `file` in diagnostics) and [`compile`] it: the whole pipeline for
/// library users. The parser's warnings come first in [`Compiled::warnings`]; `opts.source` is
/// set from `source` when it is `None` (line numbers in the source map).
pub fn compile_source(source: &str, file: &str, opts: &Options) -> Result<Compiled, SourceError> {
    let parsed = dsl::parse(source, file);
    let mut diags = parsed.diagnostics;
    let Some(ast) = parsed.ast else {
        return Err(SourceError {
            stage: Stage::Parse,
            diagnostics: diags,
        });
    };
    let with_source;
    let opts = if opts.source.is_none() {
        with_source = Options {
            source: Some(source.to_string()),
            ..opts.clone()
        };
        &with_source
    } else {
        opts
    };
    match compile(&ast, opts) {
        Ok(mut c) => {
            diags.append(&mut c.warnings);
            c.warnings = diags;
            Ok(c)
        }
        Err(mut e) => {
            diags.append(&mut e);
            Err(SourceError {
                stage: Stage::Compile,
                diagnostics: diags,
            })
        }
    }
}
