//! The hysc compiler: `.hys` AST to Mixed Logical Dynamical form.
//!
//! Pipeline: resolve and expand the AST into the scalar [`ir::Model`], derive bounds by interval
//! arithmetic, lower every item to mixed-integer linear rows, assemble the [`mld::Mld`]; with
//! [`Options::tighten`], tighten the big-M constants by LP and lower again ([`tighten`]).
//! Entry points: [`compile_source`] (text to MLD, the whole pipeline) and [`compile`] (from an
//! AST).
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
pub mod print;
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
    /// Size limits of the expansion (`--max-elements`, `--max-items`).
    pub limits: expand::Limits,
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
    /// Warnings of the parser (with [`compile_source`]; empty with [`compile`]).
    pub parse_warnings: Vec<Diagnostic>,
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
            limits: opts.limits,
        },
    );
    if diags.iter().any(Diagnostic::is_error) {
        return Err(diags);
    }
    let lopts = lower::LowerOptions::default();
    let built = if opts.tighten {
        tighten::lower_tightened(&model, &lopts).map(|(out, report)| (out, Some(report)))
    } else {
        lower::build_mld(&model, &lopts).map(|out| (out, None))
    };
    match built {
        Ok((mut out, tighten)) => {
            diags.append(&mut out.warnings);
            Ok(Compiled {
                mld: out.mld,
                model,
                warnings: diags,
                parse_warnings: Vec::new(),
                big_m: out.big_m,
                tighten,
            })
        }
        Err(mut e) => {
            diags.append(&mut e);
            Err(diags)
        }
    }
}

/// The stage a [`compile_source`] failure arose in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The text did not parse.
    Parse,
    /// The AST did not compile (front-end checks, bounds, lowering).
    Compile,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stage::Parse => "parsing",
            Stage::Compile => "compiling",
        })
    }
}

/// Why [`compile_source`] failed: the stage and its diagnostics, to render with
/// [`dsl::diagnostic::render`].
#[derive(Debug, Clone, PartialEq)]
pub struct CompileError {
    /// Where it failed.
    pub stage: Stage,
    /// Every diagnostic of the failing stage, errors and warnings.
    pub diagnostics: Vec<Diagnostic>,
    /// With [`Stage::Compile`]: the warnings of the parser.
    pub parse_warnings: Vec<Diagnostic>,
}

impl Compiled {
    /// The warnings of every stage in the order found: parsing, expansion, lowering.
    pub fn all_warnings(&self) -> Vec<Diagnostic> {
        [self.parse_warnings.as_slice(), &self.warnings].concat()
    }
}

impl CompileError {
    /// Every diagnostic in the order found: the parser's warnings, then the failing stage's.
    pub fn all_diagnostics(&self) -> Vec<Diagnostic> {
        [self.parse_warnings.as_slice(), &self.diagnostics].concat()
    }

    /// The number of errors among [`CompileError::diagnostics`].
    pub fn errors(&self) -> usize {
        self.diagnostics.iter().filter(|d| d.is_error()).count()
    }

    /// Every diagnostic rendered as `hysc` prints it, then the closing line
    /// `error: FILE: N errors found while parsing|compiling`.
    pub fn render(&self, file: &str, source: &str, color: bool) -> String {
        format!(
            "{}error: {file}: {self}\n",
            dsl::diagnostic::render(&self.all_diagnostics(), file, source, color)
        )
    }
}

impl std::fmt::Display for CompileError {
    /// `3 errors found while compiling`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.errors();
        let s = if n == 1 { "" } else { "s" };
        write!(f, "{n} error{s} found while {}", self.stage)
    }
}

impl std::error::Error for CompileError {}

/// The whole pipeline from text: parse `src` (named `file` in messages), compile it, and with
/// [`Options::tighten`] tighten. [`Options::source`] is set to `src`. Warnings of every stage
/// come with the result, or with the error.
pub fn compile_source(src: &str, file: &str, opts: &Options) -> Result<Compiled, CompileError> {
    compile_bytes(src.as_bytes(), file, opts)
}

/// [`compile_source`] on bytes: text that is not UTF-8 is a located parse error
/// ([`dsl::parse_bytes`]).
pub fn compile_bytes(bytes: &[u8], file: &str, opts: &Options) -> Result<Compiled, CompileError> {
    let parsed = dsl::parse_bytes(bytes, file);
    let Some(ast) = parsed.ast else {
        return Err(CompileError {
            stage: Stage::Parse,
            diagnostics: parsed.diagnostics,
            parse_warnings: Vec::new(),
        });
    };
    let parse_warnings = parsed.diagnostics;
    let opts = Options {
        source: Some(String::from_utf8_lossy(bytes).into_owned()),
        ..opts.clone()
    };
    match compile(&ast, &opts) {
        Ok(c) => Ok(Compiled {
            parse_warnings,
            ..c
        }),
        Err(diagnostics) => Err(CompileError {
            stage: Stage::Compile,
            diagnostics,
            parse_warnings,
        }),
    }
}
