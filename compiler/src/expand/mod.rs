//! Expansion of the AST into the scalar [`ir::Model`]: parameters evaluated (in any order,
//! cycles refused), vectors, matrices and nested FOR loops unrolled into scalar items with
//! readable names (`x(2)`, `d(3,4)`), and every semantic check of language.md that needs
//! values: kinds and types, affinity, dimensions, ranges, indices, bounds, constants.
//!
//! Every problem is reported (errors and warnings together, in source order as found); the
//! model is only meaningful when no error was reported.

use crate::ir::{
    self, Affine, BoolExpr, BoundsOverride, ItemKind, Rel, Source, VarId, VarKind, VarType,
};
use crate::params::ParamValue;
use crate::resolve::{self, SymbolKind, Symbols};
use dsl::ast::{
    Ast, BinaryOp, DeclVar, Expr, ExprKind, Item, LValue, LegacyBounds, ScalarType, SectionBody,
    SectionKind, Span, Stmt, UnaryOp,
};
use dsl::diagnostic::Diagnostic;
use std::collections::{BTreeMap, HashSet};

mod builtins;
mod decls;
mod eval;
mod params;
mod stmts;
mod text;
mod values;

use text::*;
pub use text::{expr_text, fmt_affine, fmt_bool, fmt_num};
use values::*;

/// What expansion needs besides the AST.
#[derive(Debug, Clone)]
pub struct ExpandOptions<'a> {
    /// Values of parameters given at compile time (they replace the model's values, shape
    /// included).
    pub params: &'a BTreeMap<String, ParamValue>,
    /// No warning when a given value overrides a value written in the model.
    pub quiet_overrides: bool,
    /// The source text, for the line numbers of the source map (lines are 0 without it).
    pub source: Option<&'a str>,
    /// Size limits of the expansion.
    pub limits: Limits,
}

/// Size limits of the expansion, so that a huge or runaway model gets a located error in bounded
/// time and memory instead of exhausting them. The defaults are far above any model of the
/// HYSDEL literature (the largest in `models/` has a few thousand scalar items).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Most elements of one declared vector or matrix, and most values of one range.
    pub max_elements: usize,
    /// Most scalar variables plus scalar items of the expanded model.
    pub max_items: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_elements: 1_000_000,
            max_items: 1_000_000,
        }
    }
}

/// Expand `ast`. Returns the model (meaningful only without errors) and every diagnostic.
pub fn expand(ast: &Ast, opts: &ExpandOptions<'_>) -> (ir::Model, Vec<Diagnostic>) {
    let mut diags = Vec::new();
    let syms = resolve::resolve(ast, &mut diags);
    let mut ex = Expander::new(ast, syms, opts, diags);
    ex.run();
    let model = ir::Model {
        name: ast.system.name.name.clone(),
        vars: std::mem::take(&mut ex.vars),
        items: std::mem::take(&mut ex.items),
        mld_epsilon: ex.mld_epsilon,
    };
    let mut seen = HashSet::new();
    let mut diags: Vec<Diagnostic> = ex
        .diags
        .into_iter()
        .filter(|d| seen.insert((d.message.clone(), d.span, d.severity)))
        .collect();
    diags.sort_by_key(|d| d.span.start);
    (model, diags)
}

#[derive(Debug, Clone)]
enum PState {
    Todo,
    Busy,
    Done(Val),
    Failed,
}

/// Why an expression must be constant (for the message when it is not).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ctx {
    /// An item: variables allowed.
    Item,
    /// The value of parameter `sym`.
    Param(usize),
    /// A declared bound.
    Bound,
    /// Another constant: dimensions, indices, ranges, `[min, max, eps]`.
    Const(&'static str),
}

type R<T> = Result<T, ()>;

struct VarInfo {
    first: VarId,
    r: usize,
    c: usize,
}

struct Expander<'a> {
    ast: &'a Ast,
    syms: Symbols<'a>,
    opts: &'a ExpandOptions<'a>,
    diags: Vec<Diagnostic>,
    pstate: Vec<PState>,
    pstack: Vec<usize>,
    varinfo: Vec<Option<VarInfo>>,
    vars: Vec<ir::Var>,
    items: Vec<ir::Item>,
    loops: Vec<(String, f64)>,
    /// `Limits::max_items` was reported.
    item_limit_reported: bool,
    ctx: Ctx,
    /// Inside a DA branch (for the nested-IF message).
    in_da_branch: bool,
    /// First definition of every variable (item span).
    defined: Vec<Option<Span>>,
    /// Variables on the lhs of an item that failed (no never-defined warning for them).
    attempted: HashSet<VarId>,
    missing: Vec<(String, Span)>,
    line_starts: Vec<usize>,
    mld_epsilon: f64,
}

impl<'a> Expander<'a> {
    fn new(
        ast: &'a Ast,
        syms: Symbols<'a>,
        opts: &'a ExpandOptions<'a>,
        diags: Vec<Diagnostic>,
    ) -> Self {
        let n = syms.list.len();
        let line_starts = match opts.source {
            Some(src) => std::iter::once(0)
                .chain(src.match_indices('\n').map(|(i, _)| i + 1))
                .collect(),
            None => Vec::new(),
        };
        Expander {
            ast,
            syms,
            opts,
            diags,
            pstate: vec![PState::Todo; n],
            pstack: Vec::new(),
            varinfo: (0..n).map(|_| None).collect(),
            vars: Vec::new(),
            items: Vec::new(),
            loops: Vec::new(),
            item_limit_reported: false,
            ctx: Ctx::Item,
            in_da_branch: false,
            defined: Vec::new(),
            attempted: HashSet::new(),
            missing: Vec::new(),
            line_starts,
            mld_epsilon: 1e-6,
        }
    }

    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn line(&self, span: Span) -> usize {
        if self.line_starts.is_empty() {
            return 0;
        }
        self.line_starts.partition_point(|&s| s <= span.start)
    }

    fn run(&mut self) {
        exponent_warnings(self.ast, &mut self.diags);
        // Parameters (all of them, so errors in unused ones are reported too).
        for i in 0..self.syms.list.len() {
            if self.syms.list[i].kind == SymbolKind::Param {
                let _ = self.param_value(i);
            }
        }
        // Unknown --param names.
        for name in self.opts.params.keys() {
            match self.syms.get(name) {
                Some(i) if self.syms.list[i].kind == SymbolKind::Param => {}
                Some(i) => {
                    let d = Diagnostic::warning(
                        format!("`{name}` is given a value (--param) but is not a parameter"),
                        self.syms.list[i].span,
                    )
                    .with_label("declared here as a variable");
                    self.err(d);
                }
                None => {
                    let d = Diagnostic::warning(
                        format!("`{name}` is given a value (--param) but the model declares no such parameter"),
                        self.ast.system.name.span,
                    );
                    self.err(d);
                }
            }
        }
        if !self.missing.is_empty() {
            let names: Vec<String> = self.missing.iter().map(|(n, _)| format!("`{n}`")).collect();
            let mut d = Diagnostic::error(
                format!(
                    "symbolic parameter{} without a value: {}",
                    if names.len() > 1 { "s" } else { "" },
                    names.join(", ")
                ),
                self.missing[0].1,
            )
            .with_label("declared without a value");
            for (n, sp) in self.missing.clone().into_iter().skip(1) {
                d = d.with_secondary(sp, format!("`{n}` declared without a value"));
            }
            let example: Vec<String> = self
                .missing
                .iter()
                .map(|(n, _)| format!("--param {n}=VALUE"))
                .collect();
            d = d.with_note(format!(
                "give the values with {} (or --params FILE.toml)",
                example.join(" ")
            ));
            self.err(d);
        }
        if let Some(i) = self.syms.get("MLD_epsilon") {
            if let PState::Done(v) = &self.pstate[i] {
                match v.d.first() {
                    Some(S::R(a)) if v.is_scalar() => self.mld_epsilon = a.constant,
                    Some(S::R(_)) => {
                        let span = self.syms.list[i].span;
                        self.err(Diagnostic::error("MLD_epsilon must be a scalar", span));
                    }
                    _ => {}
                }
            }
            if self.mld_epsilon.is_nan() || self.mld_epsilon <= 0.0 {
                let span = self.syms.list[i].span;
                self.err(Diagnostic::error("MLD_epsilon must be positive", span));
                self.mld_epsilon = 1e-6;
            }
        }
        // Variables in declaration order.
        for i in 0..self.syms.list.len() {
            if let SymbolKind::Var(kind) = self.syms.list[i].kind {
                self.declare_var(i, kind);
            }
        }
        self.defined = vec![None; self.vars.len()];
        // Items.
        let ast = self.ast;
        for sec in &ast.system.implementation {
            if let SectionBody::Stmts(ss) = &sec.body {
                for s in ss {
                    self.stmt(sec.kind, s);
                }
            }
        }
        self.never_defined();
    }
}
