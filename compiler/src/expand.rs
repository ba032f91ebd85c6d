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
    Ast, BinaryOp, DeclVar, Expr, ExprKind, ExprStyle, Item, LValue, LegacyBounds, ScalarType,
    SectionBody, SectionKind, Span, Stmt, UnaryOp,
};
use dsl::diagnostic::Diagnostic;
use std::collections::{BTreeMap, HashSet};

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

// ---------------------------------------------------------------------------------------------
// Values

/// One scalar of an expression's value.
#[derive(Debug, Clone, PartialEq)]
enum S {
    R(Affine),
    B(BoolExpr),
}

/// A matrix value (row-major); scalars are 1x1.
#[derive(Debug, Clone, PartialEq)]
struct Val {
    r: usize,
    c: usize,
    d: Vec<S>,
}

impl Val {
    fn scalar(s: S) -> Val {
        Val {
            r: 1,
            c: 1,
            d: vec![s],
        }
    }
    fn real(x: f64) -> Val {
        Val::scalar(S::R(Affine::constant(x)))
    }
    fn len(&self) -> usize {
        self.d.len()
    }
    fn is_scalar(&self) -> bool {
        self.d.len() == 1
    }
    fn shape(&self) -> String {
        shape_text(self.r, self.c)
    }
    fn is_real(&self) -> bool {
        self.d.iter().all(|s| matches!(s, S::R(_)))
    }
    fn is_const(&self) -> bool {
        self.d.iter().all(|s| match s {
            S::R(a) => a.terms.is_empty(),
            S::B(b) => matches!(b, BoolExpr::Const(_)),
        })
    }
}

fn shape_text(r: usize, c: usize) -> String {
    if r == 1 && c == 1 {
        "a scalar".to_string()
    } else if c == 1 {
        format!("{r}x1 (a column of {r})")
    } else if r == 1 {
        format!("1x{c} (a row of {c})")
    } else {
        format!("{r}x{c}")
    }
}

fn fold_cmp(f: Affine, rel: Rel) -> BoolExpr {
    if f.terms.is_empty() {
        let c = f.constant;
        BoolExpr::Const(match rel {
            Rel::Le => c <= 0.0,
            Rel::Ge => c >= 0.0,
            Rel::Lt => c < 0.0,
            Rel::Gt => c > 0.0,
            Rel::Eq => c == 0.0,
        })
    } else {
        BoolExpr::Cmp(f, rel)
    }
}

fn not(b: BoolExpr) -> BoolExpr {
    match b {
        BoolExpr::Const(v) => BoolExpr::Const(!v),
        BoolExpr::Not(inner) => *inner,
        other => BoolExpr::Not(Box::new(other)),
    }
}

fn and(a: BoolExpr, b: BoolExpr) -> BoolExpr {
    match (a, b) {
        (BoolExpr::Const(x), o) | (o, BoolExpr::Const(x)) => {
            if x {
                o
            } else {
                BoolExpr::Const(false)
            }
        }
        (BoolExpr::And(mut v), BoolExpr::And(w)) => {
            v.extend(w);
            BoolExpr::And(v)
        }
        (BoolExpr::And(mut v), o) => {
            v.push(o);
            BoolExpr::And(v)
        }
        (a, b) => BoolExpr::And(vec![a, b]),
    }
}

fn or(a: BoolExpr, b: BoolExpr) -> BoolExpr {
    match (a, b) {
        (BoolExpr::Const(x), o) | (o, BoolExpr::Const(x)) => {
            if x {
                BoolExpr::Const(true)
            } else {
                o
            }
        }
        (BoolExpr::Or(mut v), BoolExpr::Or(w)) => {
            v.extend(w);
            BoolExpr::Or(v)
        }
        (BoolExpr::Or(mut v), o) => {
            v.push(o);
            BoolExpr::Or(v)
        }
        (a, b) => BoolExpr::Or(vec![a, b]),
    }
}

fn implies(a: BoolExpr, b: BoolExpr) -> BoolExpr {
    match (a, b) {
        (BoolExpr::Const(true), o) => o,
        (BoolExpr::Const(false), _) | (_, BoolExpr::Const(true)) => BoolExpr::Const(true),
        (o, BoolExpr::Const(false)) => not(o),
        (a, b) => BoolExpr::Implies(Box::new(a), Box::new(b)),
    }
}

fn iff(a: BoolExpr, b: BoolExpr) -> BoolExpr {
    match (a, b) {
        (BoolExpr::Const(x), o) | (o, BoolExpr::Const(x)) => {
            if x {
                o
            } else {
                not(o)
            }
        }
        (a, b) => BoolExpr::Iff(Box::new(a), Box::new(b)),
    }
}

// ---------------------------------------------------------------------------------------------
// Readable text

/// A value given at compile time, for messages: the number of a scalar, `[1, 2; 3, 4]` for a
/// small matrix, its shape for a larger one.
fn fmt_given(x: &ParamValue) -> String {
    if let Some(v) = x.as_scalar() {
        return fmt_num(v);
    }
    if x.data.len() > 16 || x.data.len() != x.rows * x.cols {
        return format!("[...] ({}x{})", x.rows, x.cols);
    }
    let rows: Vec<String> = x
        .data
        .chunks(x.cols.max(1))
        .map(|r| r.iter().map(|&v| fmt_num(v)).collect::<Vec<_>>().join(", "))
        .collect();
    format!("[{}]", rows.join("; "))
}

/// A number as short as it reads exactly.
pub fn fmt_num(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        format!("{x}")
    }
}

/// `2*x + z(2) - 1` using the model's variable names.
pub fn fmt_affine(a: &Affine, vars: &[ir::Var]) -> String {
    let mut s = String::new();
    for (k, &(v, c)) in a.terms.iter().enumerate() {
        let name = &vars[v].name;
        let (sign, mag) = if c < 0.0 { ("-", -c) } else { ("+", c) };
        if k == 0 {
            if sign == "-" {
                s.push('-');
            }
        } else {
            s.push_str(&format!(" {sign} "));
        }
        if mag == 1.0 {
            s.push_str(name);
        } else {
            s.push_str(&format!("{}*{name}", fmt_num(mag)));
        }
    }
    if s.is_empty() {
        return fmt_num(a.constant);
    }
    if a.constant != 0.0 {
        let (sign, mag) = if a.constant < 0.0 {
            ("-", -a.constant)
        } else {
            ("+", a.constant)
        };
        s.push_str(&format!(" {sign} {}", fmt_num(mag)));
    }
    s
}

fn rel_text(rel: Rel) -> &'static str {
    match rel {
        Rel::Le => "<=",
        Rel::Ge => ">=",
        Rel::Lt => "<",
        Rel::Gt => ">",
        Rel::Eq => "==",
    }
}

/// A Boolean expression with explicit parentheses around every compound operand.
pub fn fmt_bool(b: &BoolExpr, vars: &[ir::Var]) -> String {
    fn operand(b: &BoolExpr, vars: &[ir::Var]) -> String {
        match b {
            BoolExpr::Const(_) | BoolExpr::Var(_) | BoolExpr::Not(_) | BoolExpr::Cmp(..) => {
                fmt_bool(b, vars)
            }
            _ => format!("({})", fmt_bool(b, vars)),
        }
    }
    match b {
        BoolExpr::Const(true) => "TRUE".into(),
        BoolExpr::Const(false) => "FALSE".into(),
        BoolExpr::Var(v) => vars[*v].name.clone(),
        BoolExpr::Not(a) => format!("~{}", operand(a, vars)),
        BoolExpr::And(v) => v
            .iter()
            .map(|a| operand(a, vars))
            .collect::<Vec<_>>()
            .join(" & "),
        BoolExpr::Or(v) => v
            .iter()
            .map(|a| operand(a, vars))
            .collect::<Vec<_>>()
            .join(" | "),
        BoolExpr::Implies(a, c) => format!("{} -> {}", operand(a, vars), operand(c, vars)),
        BoolExpr::Iff(a, c) => format!("{} <-> {}", operand(a, vars), operand(c, vars)),
        BoolExpr::Cmp(f, rel) => format!("({} {} 0)", fmt_affine(f, vars), rel_text(*rel)),
    }
}

/// Source-like text of an AST expression (for messages): [`Expr::display`] in the item style.
pub fn expr_text(e: &Expr) -> String {
    e.display(ExprStyle::Item).to_string()
}

/// The HYSDEL 2.0.5 misreading of `1E-1` (as `1 - 1`): warnings where a number is written so.
fn exponent_warnings(ast: &Ast, diags: &mut Vec<Diagnostic>) {
    for e in ast.exprs() {
        if let ExprKind::Number { text, value } = &e.kind {
            if let Some(pos) = text.find(['E']) {
                let rest = &text[pos + 1..];
                if rest.starts_with('-') || rest.starts_with('+') {
                    let mant = &text[..pos];
                    let hys = format!("{mant} {} {}", &rest[..1], &rest[1..]);
                    diags.push(
                        Diagnostic::warning(
                            format!("`{text}` means {} here, but HYSDEL 2.0.5 reads it as `{hys}`", fmt_num(*value)),
                            e.span,
                        )
                        .with_label("upper-case exponent with a sign")
                        .with_note("the file's meaning differs from HYSDEL 2.0.5; write the exponent with a lower-case `e` (or the plain number) if it is meant for both compilers"),
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The expander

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

    fn never_defined(&mut self) {
        for i in 0..self.syms.list.len() {
            let (kind, span, name) = match (self.syms.list[i].kind, &self.varinfo[i]) {
                (SymbolKind::Var(k), Some(_)) => {
                    (k, self.syms.list[i].span, self.syms.list[i].name.clone())
                }
                _ => continue,
            };
            let info = self.varinfo[i].as_ref().unwrap();
            let ids: Vec<VarId> = (info.first..info.first + info.r * info.c).collect();
            let undefined: Vec<VarId> = ids
                .iter()
                .copied()
                .filter(|&v| self.defined[v].is_none() && !self.attempted.contains(&v))
                .collect();
            if undefined.is_empty() {
                continue;
            }
            let which = if undefined.len() == ids.len() {
                format!("`{name}`")
            } else {
                undefined
                    .iter()
                    .map(|&v| format!("`{}`", self.vars[v].name))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let d = match kind {
                VarKind::State => {
                    Diagnostic::warning(format!("state {which} is never updated"), span)
                        .with_label("no CONTINUOUS or AUTOMATA item updates it")
                        .with_note("its next value is 0 (as in HYSDEL 2)")
                }
                VarKind::Aux => {
                    Diagnostic::warning(format!("auxiliary {which} is never defined"), span)
                        .with_label("declared here, defined by no item")
                        .with_note("it is free: whatever optimises over the MLD chooses its value")
                }
                VarKind::Output => {
                    Diagnostic::warning(format!("output {which} is never defined"), span)
                        .with_label("no OUTPUT item defines it")
                        .with_note("its value is 0")
                }
                VarKind::Input => continue,
            };
            self.err(d);
        }
    }

    // ----- parameters -------------------------------------------------------------------

    fn param_value(&mut self, sym: usize) -> R<Val> {
        match &self.pstate[sym] {
            PState::Done(v) => return Ok(v.clone()),
            PState::Failed => return Err(()),
            PState::Busy => {
                let start = self.pstack.iter().position(|&s| s == sym).unwrap_or(0);
                let mut chain: Vec<String> = self.pstack[start..]
                    .iter()
                    .map(|&s| self.syms.list[s].name.clone())
                    .collect();
                chain.push(self.syms.list[sym].name.clone());
                let span = self.syms.list[sym].span;
                let mut d = Diagnostic::error(
                    format!("parameters defined in a cycle: {}", chain.join(" -> ")),
                    span,
                )
                .with_label("its value needs itself");
                for &s in &self.pstack[start + 1..] {
                    d = d.with_secondary(self.syms.list[s].span, "part of the cycle");
                }
                self.err(d);
                for &s in &self.pstack[start..] {
                    self.pstate[s] = PState::Failed;
                }
                return Err(());
            }
            PState::Todo => {}
        }
        let symbol = self.syms.list[sym].clone();
        let decl = match symbol.decl {
            None => {
                let v = resolve::PREDEFINED
                    .iter()
                    .find(|(n, _)| *n == symbol.name)
                    .map(|(_, v)| *v)
                    .unwrap_or(0.0);
                let val = Val::real(v);
                self.pstate[sym] = PState::Done(val.clone());
                return Ok(val);
            }
            Some(d) => d,
        };
        self.pstate[sym] = PState::Busy;
        self.pstack.push(sym);
        let saved_ctx = std::mem::replace(&mut self.ctx, Ctx::Param(sym));
        let saved_loops = std::mem::take(&mut self.loops);
        let saved_da = std::mem::replace(&mut self.in_da_branch, false);
        let result = self.param_compute(sym, decl);
        self.ctx = saved_ctx;
        self.loops = saved_loops;
        self.in_da_branch = saved_da;
        self.pstack.pop();
        if matches!(self.pstate[sym], PState::Failed) {
            return Err(());
        }
        match result {
            Ok(v) => {
                self.pstate[sym] = PState::Done(v.clone());
                Ok(v)
            }
            Err(()) => {
                self.pstate[sym] = PState::Failed;
                Err(())
            }
        }
    }

    fn param_compute(&mut self, sym: usize, decl: &'a DeclVar) -> R<Val> {
        let symbol = self.syms.list[sym].clone();
        if let Some(b) = &decl.bounds {
            self.err(
                Diagnostic::error(
                    format!("parameter `{}` cannot have bounds", symbol.name),
                    b.span,
                )
                .with_label("bounds belong to variables"),
            );
        }
        let given = self.opts.params.get(&symbol.name);
        let val = match &decl.value {
            None => match given {
                Some(x) => self.given_value(sym, x)?,
                None => {
                    self.missing.push((symbol.name.clone(), symbol.span));
                    return Err(());
                }
            },
            Some(e) => {
                if let Some(x) = given {
                    let v = self.given_value(sym, x)?;
                    if !self.opts.quiet_overrides {
                        self.err(
                            Diagnostic::warning(
                                format!(
                                    "--param {}={} overrides the value given in the model",
                                    symbol.name,
                                    fmt_given(x)
                                ),
                                e.span,
                            )
                            .with_label("this value is not used"),
                        );
                    }
                    v
                } else {
                    let v = self.eval(e)?;
                    match symbol.ty {
                        ScalarType::Real if !v.is_real() => {
                            self.err(
                                Diagnostic::error(
                                    format!("REAL parameter `{}` has a Boolean value", symbol.name),
                                    e.span,
                                )
                                .with_label("this is BOOL")
                                .with_note("declare it BOOL, or write `(REAL ...)` for 0/1"),
                            );
                            return Err(());
                        }
                        ScalarType::Bool if v.is_real() => {
                            self.err(
                                Diagnostic::error(
                                    format!("BOOL parameter `{}` has a REAL value", symbol.name),
                                    e.span,
                                )
                                .with_label("this is REAL")
                                .with_note(
                                    "a BOOL parameter is TRUE, FALSE or a Boolean expression",
                                ),
                            );
                            return Err(());
                        }
                        _ => {}
                    }
                    v
                }
            }
        };
        if !decl.dims.is_empty() {
            let (r, c) = self.dims(&decl.dims)?;
            if (r, c) != (val.r, val.c)
                && !(val.len() == r * c && (val.r == 1 || val.c == 1) && (r == 1 || c == 1))
            {
                let mut d = Diagnostic::error(
                    format!(
                        "parameter `{}` is declared {} but its value is {}",
                        symbol.name,
                        shape_text(r, c),
                        val.shape()
                    ),
                    decl.span,
                )
                .with_label("dimension mismatch");
                if given.is_some() {
                    d = d.with_note(
                        "its value is the one given at compile time (--param, --params)",
                    );
                }
                self.err(d);
                return Err(());
            }
        }
        Ok(val)
    }

    /// The value of parameter `sym` given at compile time, with its shape.
    fn given_value(&mut self, sym: usize, x: &ParamValue) -> R<Val> {
        let symbol = &self.syms.list[sym];
        let (name, span, ty) = (symbol.name.clone(), symbol.span, symbol.ty);
        if x.data.is_empty() || x.data.len() != x.rows * x.cols {
            self.err(
                Diagnostic::error(
                    format!(
                        "the value given for parameter `{name}` has {} entries for {}x{}",
                        x.data.len(),
                        x.rows,
                        x.cols
                    ),
                    span,
                )
                .with_label("given at compile time")
                .with_note("a value is a scalar, a vector or a matrix with at least one entry"),
            );
            return Err(());
        }
        if x.data.iter().any(|v| !v.is_finite()) {
            self.err(
                Diagnostic::error(
                    format!("the value given for parameter `{name}` is not finite"),
                    span,
                )
                .with_label("given at compile time"),
            );
            return Err(());
        }
        match ty {
            ScalarType::Real => Ok(Val {
                r: x.rows,
                c: x.cols,
                d: x.data.iter().map(|&v| S::R(Affine::constant(v))).collect(),
            }),
            ScalarType::Bool => match x.as_scalar() {
                Some(v) => Ok(Val::scalar(S::B(BoolExpr::Const(v != 0.0)))),
                None => {
                    self.err(
                        Diagnostic::error(
                            format!(
                                "BOOL parameter `{name}` is given a value of {}",
                                shape_text(x.rows, x.cols)
                            ),
                            span,
                        )
                        .with_label("a BOOL parameter is a scalar")
                        .with_note("give TRUE, FALSE (or 1, 0)"),
                    );
                    Err(())
                }
            },
        }
    }

    // ----- variables ----------------------------------------------------------------------

    fn dims(&mut self, dims: &[Expr]) -> R<(usize, usize)> {
        if dims.len() > 2 {
            self.err(
                Diagnostic::error(
                    "at most two dimensions (rows, columns) are supported",
                    dims[2].span,
                )
                .with_label("third dimension"),
            );
            return Err(());
        }
        let mut out = [1usize, 1usize];
        for (k, e) in dims.iter().enumerate() {
            out[k] = self.const_int(e, "a dimension", 1)?;
        }
        Ok((out[0], out[1]))
    }

    /// A constant integer >= `min`.
    fn const_int(&mut self, e: &Expr, what: &'static str, min: i64) -> R<usize> {
        let saved = self.ctx;
        if self.ctx == Ctx::Item {
            self.ctx = Ctx::Const(what);
        }
        let v = self.eval(e);
        self.ctx = saved;
        let v = v?;
        let x = self.const_real_scalar(&v, e, what)?;
        if (x - x.round()).abs() > 1e-9 || x.round() < min as f64 {
            self.err(
                Diagnostic::error(
                    format!("{what} must be an integer >= {min}, not {}", fmt_num(x)),
                    e.span,
                )
                .with_label(format!("this is {}", fmt_num(x))),
            );
            return Err(());
        }
        Ok(x.round() as usize)
    }

    fn const_real_scalar(&mut self, v: &Val, e: &Expr, what: &str) -> R<f64> {
        if !v.is_scalar() {
            self.err(
                Diagnostic::error(
                    format!(
                        "{what} must be a scalar, but `{}` is {}",
                        expr_text(e),
                        v.shape()
                    ),
                    e.span,
                )
                .with_label("not a scalar"),
            );
            return Err(());
        }
        match &v.d[0] {
            S::R(a) if a.terms.is_empty() => Ok(a.constant),
            S::R(_) => {
                self.err(
                    Diagnostic::error(format!("{what} must be constant"), e.span)
                        .with_label("depends on a variable"),
                );
                Err(())
            }
            S::B(_) => {
                self.err(
                    Diagnostic::error(format!("{what} must be a number, not a Boolean"), e.span)
                        .with_label("BOOL"),
                );
                Err(())
            }
        }
    }

    fn declare_var(&mut self, sym: usize, kind: VarKind) {
        let symbol = self.syms.list[sym].clone();
        let decl = symbol.decl.expect("variables have declarations");
        let (r, c) = if decl.dims.is_empty() {
            (1, 1)
        } else {
            self.dims(&decl.dims).unwrap_or((1, 1))
        };
        let n = r * c;
        let ty = match symbol.ty {
            ScalarType::Real => VarType::Real,
            ScalarType::Bool => VarType::Bool,
        };
        if let Some(v) = &decl.value {
            self.err(
                Diagnostic::error(
                    format!("variable `{}` cannot have a value", symbol.name),
                    v.span,
                )
                .with_label("only parameters take `= value`"),
            );
        }
        let mut lo = vec![
            if ty == VarType::Bool {
                0.0
            } else {
                f64::NEG_INFINITY
            };
            n
        ];
        let mut hi = vec![
            if ty == VarType::Bool {
                1.0
            } else {
                f64::INFINITY
            };
            n
        ];
        let mut declared = false;
        if let Some(b) = &decl.bounds {
            if ty == VarType::Bool {
                self.err(
                    Diagnostic::error(format!("BOOL `{}` cannot have bounds", symbol.name), b.span)
                        .with_label("a Boolean is 0 or 1"),
                );
            } else if let Ok((l, h)) = self.bounds(&symbol.name, &b.rows, n, b.span) {
                for k in 0..n {
                    if l[k] > h[k] {
                        let which = if n > 1 {
                            format!("`{}`", elem_name(&symbol.name, r, c, k))
                        } else {
                            format!("`{}`", symbol.name)
                        };
                        let span = if b.rows.len() == n {
                            b.rows[k].0.span.join(b.rows[k].1.span)
                        } else {
                            b.span
                        };
                        self.err(
                            Diagnostic::error(
                                format!(
                                    "lower bound {} of {which} is larger than its upper bound {}",
                                    fmt_num(l[k]),
                                    fmt_num(h[k])
                                ),
                                span,
                            )
                            .with_label("empty interval")
                            .with_note("write the bounds as [lower, upper]"),
                        );
                    }
                }
                lo = l;
                hi = h;
                declared = true;
            }
        }
        let first = self.vars.len();
        for k in 0..n {
            self.vars.push(ir::Var {
                name: if decl.dims.is_empty() {
                    symbol.name.clone()
                } else {
                    elem_name(&symbol.name, r, c, k)
                },
                kind,
                ty,
                lo: lo[k],
                hi: hi[k],
                declared_bounds: declared,
                span: decl.span,
            });
        }
        self.varinfo[sym] = Some(VarInfo { first, r, c });
    }

    fn bounds(
        &mut self,
        name: &str,
        rows: &[(Expr, Expr)],
        n: usize,
        span: Span,
    ) -> R<(Vec<f64>, Vec<f64>)> {
        let saved = std::mem::replace(&mut self.ctx, Ctx::Bound);
        let res = self.bounds_inner(name, rows, n, span);
        self.ctx = saved;
        res
    }

    fn bounds_inner(
        &mut self,
        name: &str,
        rows: &[(Expr, Expr)],
        n: usize,
        span: Span,
    ) -> R<(Vec<f64>, Vec<f64>)> {
        let mut lo = Vec::new();
        let mut hi = Vec::new();
        let mut failed = false;
        for (l, h) in rows {
            for (e, out) in [(l, &mut lo), (h, &mut hi)] {
                match self.eval(e) {
                    Ok(v) => {
                        if !v.is_real() {
                            self.err(
                                Diagnostic::error("a bound must be a number", e.span)
                                    .with_label("BOOL"),
                            );
                            failed = true;
                            continue;
                        }
                        if !v.is_const() {
                            failed = true;
                            continue;
                        }
                        for s in &v.d {
                            if let S::R(a) = s {
                                out.push(a.constant);
                            }
                        }
                    }
                    Err(()) => failed = true,
                }
            }
        }
        if failed {
            return Err(());
        }
        let expand = |v: Vec<f64>| if v.len() == 1 { vec![v[0]; n] } else { v };
        let (lo, hi) = (expand(lo), expand(hi));
        if lo.len() != n || hi.len() != n {
            self.err(
                Diagnostic::error(
                    format!(
                        "`{name}` has {n} element{} but its bounds give {} lower and {} upper values",
                        if n == 1 { "" } else { "s" },
                        lo.len(),
                        hi.len()
                    ),
                    span,
                )
                .with_label("dimension mismatch")
                .with_note("give one row `lo, hi` for all elements, or one row per element"),
            );
            return Err(());
        }
        Ok((lo, hi))
    }

    // ----- expressions --------------------------------------------------------------------

    fn var_val(&self, sym: usize) -> Option<Val> {
        let info = self.varinfo[sym].as_ref()?;
        let ty = self.syms.list[sym].ty;
        let d = (0..info.r * info.c)
            .map(|k| {
                let v = info.first + k;
                match ty {
                    ScalarType::Real => S::R(Affine::var(v)),
                    ScalarType::Bool => S::B(BoolExpr::Var(v)),
                }
            })
            .collect();
        Some(Val {
            r: info.r,
            c: info.c,
            d,
        })
    }

    /// The value of a declared name used in an expression.
    fn name_value(&mut self, sym: usize, span: Span) -> R<Val> {
        let symbol = self.syms.list[sym].clone();
        match symbol.kind {
            SymbolKind::Param => self.param_value(sym),
            SymbolKind::Var(kind) => {
                match self.ctx {
                    Ctx::Item => {}
                    Ctx::Param(p) => {
                        let pname = self.syms.list[p].name.clone();
                        self.err(
                            Diagnostic::error(
                                format!(
                                    "parameter `{pname}` is defined using the variable `{}`",
                                    symbol.name
                                ),
                                span,
                            )
                            .with_label("a variable")
                            .with_secondary(symbol.span, "declared here")
                            .with_note("a parameter's value must be constant"),
                        );
                        return Err(());
                    }
                    Ctx::Bound => {
                        self.err(
                            Diagnostic::error(
                                format!(
                                    "bounds must be constant, but `{}` is a variable",
                                    symbol.name
                                ),
                                span,
                            )
                            .with_label("a variable"),
                        );
                        return Err(());
                    }
                    Ctx::Const(what) => {
                        self.err(
                            Diagnostic::error(
                                format!(
                                    "{what} must be constant, but `{}` is a variable",
                                    symbol.name
                                ),
                                span,
                            )
                            .with_label("a variable"),
                        );
                        return Err(());
                    }
                }
                if kind == VarKind::Output {
                    self.err(
                        Diagnostic::error(format!("the output `{}` is read here", symbol.name), span)
                            .with_label("outputs may not be read")
                            .with_secondary(symbol.span, "declared as an output")
                            .with_note("use the expression that defines it, or an AUX variable defined in LINEAR/LOGIC"),
                    );
                    return Err(());
                }
                self.var_val(sym).ok_or(())
            }
        }
    }

    fn undefined(&mut self, name: &str, span: Span) {
        let mut d =
            Diagnostic::error(format!("`{name}` is not declared"), span).with_label("unknown name");
        if let Some(s) = resolve::suggest(&self.syms, name) {
            d = d.with_note(format!("did you mean `{s}`?"));
        }
        self.err(d);
    }

    fn eval(&mut self, e: &Expr) -> R<Val> {
        match &e.kind {
            ExprKind::Number { value, .. } => {
                if !value.is_finite() {
                    self.err(
                        Diagnostic::error("this number is too large (inf)", e.span)
                            .with_label("not finite"),
                    );
                    return Err(());
                }
                Ok(Val::real(*value))
            }
            ExprKind::Bool(b) => Ok(Val::scalar(S::B(BoolExpr::Const(*b)))),
            ExprKind::Name(id) => {
                if let Some((_, v)) = self.loops.iter().rev().find(|(n, _)| *n == id.name) {
                    return Ok(Val::real(*v));
                }
                match self.syms.get(&id.name) {
                    Some(s) => self.name_value(s, id.span),
                    None => {
                        self.undefined(&id.name, id.span);
                        Err(())
                    }
                }
            }
            ExprKind::Call { name, args } => self.call(e, name, args),
            ExprKind::Paren(x) => self.eval(x),
            ExprKind::Unary { op, expr } => {
                let v = self.eval(expr)?;
                match op {
                    UnaryOp::Plus => {
                        self.need_real(&v, expr)?;
                        Ok(v)
                    }
                    UnaryOp::Neg => {
                        self.need_real(&v, expr)?;
                        Ok(map_val(v, |s| match s {
                            S::R(a) => S::R(a.scale(-1.0)),
                            other => other,
                        }))
                    }
                    UnaryOp::Not => {
                        self.need_bool(&v, expr)?;
                        Ok(map_val(v, |s| match s {
                            S::B(b) => S::B(not(b)),
                            other => other,
                        }))
                    }
                }
            }
            ExprKind::Binary { op, lhs, rhs } => self.binary(e, *op, lhs, rhs),
            ExprKind::Cast { ty, expr } => {
                let v = self.eval(expr)?;
                let mut out = Vec::with_capacity(v.len());
                for s in v.d {
                    out.push(match (ty, s) {
                        (ScalarType::Real, S::R(a)) => S::R(a),
                        (ScalarType::Real, S::B(b)) => S::R(match b {
                            BoolExpr::Const(x) => Affine::constant(f64::from(u8::from(x))),
                            BoolExpr::Var(v) => Affine::var(v),
                            BoolExpr::Not(inner) if matches!(*inner, BoolExpr::Var(_)) => {
                                let BoolExpr::Var(v) = *inner else { unreachable!() };
                                Affine::constant(1.0).add_scaled(&Affine::var(v), -1.0)
                            }
                            compound => Affine::var(self.cast_aux(compound, e.span)),
                        }),
                        (ScalarType::Bool, S::B(b)) => S::B(b),
                        (ScalarType::Bool, S::R(a)) => {
                            if a.terms.is_empty() {
                                S::B(BoolExpr::Const(a.constant != 0.0))
                            } else {
                                self.err(
                                    Diagnostic::error(
                                        format!("`(BOOL {})` casts a real expression with variables", expr_text(expr)),
                                        e.span,
                                    )
                                    .with_label("only a constant can be cast to BOOL")
                                    .with_note("use a comparison in AD to turn a real expression into a Boolean"),
                                );
                                return Err(());
                            }
                        }
                    });
                }
                Ok(Val {
                    r: v.r,
                    c: v.c,
                    d: out,
                })
            }
            ExprKind::Matrix(rows) => self.matrix(e, rows),
            ExprKind::Range { start, step, end } => {
                let vals = self.range(start, step.as_deref(), end, e.span)?;
                let n = vals.len();
                Ok(Val {
                    r: 1,
                    c: n,
                    d: vals
                        .into_iter()
                        .map(|x| S::R(Affine::constant(x)))
                        .collect(),
                })
            }
            ExprKind::IfThenElse { .. } => {
                let d = if self.in_da_branch {
                    Diagnostic::error("nested IF in a DA item", e.span)
                        .with_label("an IF inside a THEN or ELSE value")
                        .with_note("declare a REAL AUX for the inner IF, define it with its own DA item and use it here")
                } else {
                    Diagnostic::error("`IF ... THEN ... ELSE` stands only as the whole right-hand side of a DA item", e.span)
                        .with_label("not allowed here")
                };
                self.err(d);
                Err(())
            }
        }
    }

    fn range(&mut self, start: &Expr, step: Option<&Expr>, end: &Expr, span: Span) -> R<Vec<f64>> {
        let saved = self.ctx;
        if self.ctx == Ctx::Item {
            self.ctx = Ctx::Const("a range");
        }
        let res = (|| {
            let a = self.eval(start);
            let s = step.map(|s| self.eval(s));
            let b = self.eval(end);
            let a = self.const_real_scalar(&a?, start, "the start of a range")?;
            let s = match (s, step) {
                (Some(v), Some(se)) => self.const_real_scalar(&v?, se, "the step of a range")?,
                _ => 1.0,
            };
            let b = self.const_real_scalar(&b?, end, "the end of a range")?;
            if s == 0.0 {
                self.err(
                    Diagnostic::error("the step of a range is 0", step.map_or(span, |s| s.span))
                        .with_label("step 0"),
                );
                return Err(());
            }
            let n = ((b - a) / s + 1e-9).floor();
            if n >= 1e6 {
                self.err(Diagnostic::error(
                    "this range has more than a million values",
                    span,
                ));
                return Err(());
            }
            if n < 0.0 {
                return Ok(Vec::new());
            }
            Ok((0..=n as usize).map(|k| a + k as f64 * s).collect())
        })();
        self.ctx = saved;
        res
    }

    fn need_real(&mut self, v: &Val, e: &Expr) -> R<()> {
        if v.is_real() {
            return Ok(());
        }
        let text = expr_text(e);
        self.err(
            Diagnostic::error(format!("`{text}` is BOOL but is used as a REAL"), e.span)
                .with_label("a Boolean in an arithmetic expression")
                .with_note(format!("write `(REAL {text})` to use it as 0/1")),
        );
        Err(())
    }

    fn need_bool(&mut self, v: &Val, e: &Expr) -> R<()> {
        if v.d.iter().all(|s| matches!(s, S::B(_))) {
            return Ok(());
        }
        let inner = strip_parens(e);
        if let ExprKind::Name(id) = &inner.kind {
            if let Some(s) = self.syms.get(&id.name) {
                if self.syms.list[s].kind == SymbolKind::Param
                    && !self.loops.iter().any(|(n, _)| *n == id.name)
                {
                    self.err(
                        Diagnostic::error(format!("REAL parameter `{}` in a logic expression", id.name), e.span)
                            .with_label("a REAL parameter")
                            .with_secondary(self.syms.list[s].span, "declared REAL here")
                            .with_note("only BOOL parameters, Boolean variables and TRUE/FALSE may stand in logic expressions"),
                    );
                    return Err(());
                }
            }
        }
        let text = expr_text(e);
        self.err(
            Diagnostic::error(format!("`{text}` is REAL but is used as a BOOL"), e.span)
                .with_label("a real expression in a logic expression")
                .with_note("compare it (`... <= 0`) in an AD item to get a Boolean"),
        );
        Err(())
    }

    fn broadcast(
        &mut self,
        op: &str,
        a: &Val,
        b: &Val,
        e: &Expr,
        le: &Expr,
        re: &Expr,
    ) -> R<(usize, usize)> {
        if a.r == b.r && a.c == b.c {
            Ok((a.r, a.c))
        } else if a.is_scalar() {
            Ok((b.r, b.c))
        } else if b.is_scalar() {
            Ok((a.r, a.c))
        } else {
            self.err(
                Diagnostic::error(
                    format!(
                        "dimension mismatch in `{op}`: {} vs {}",
                        a.shape(),
                        b.shape()
                    ),
                    e.span,
                )
                .with_secondary(le.span, format!("this is {}", a.shape()))
                .with_secondary(re.span, format!("this is {}", b.shape())),
            );
            Err(())
        }
    }

    fn binary(&mut self, e: &Expr, op: BinaryOp, le: &Expr, re: &Expr) -> R<Val> {
        let a = self.eval(le);
        let b = self.eval(re);
        let (a, b) = (a?, b?);
        use BinaryOp::*;
        match op {
            Add | Sub | ElemMul | ElemDiv | ElemPow => {
                self.need_real(&a, le)?;
                self.need_real(&b, re)?;
                let sym = match op {
                    Add => "+",
                    Sub => "-",
                    ElemMul => ".*",
                    ElemDiv => "./",
                    _ => ".^",
                };
                let (r, c) = self.broadcast(sym, &a, &b, e, le, re)?;
                let mut out = Vec::with_capacity(r * c);
                for k in 0..r * c {
                    let x = real_at(&a, k);
                    let y = real_at(&b, k);
                    out.push(S::R(match op {
                        Add => x.clone().add_scaled(y, 1.0),
                        Sub => x.clone().add_scaled(y, -1.0),
                        ElemMul => self.mul_affine(x, y, e)?,
                        ElemDiv => self.div_affine(x, y, e, re)?,
                        _ => self.pow_affine(x, y, e, le)?,
                    }));
                }
                Ok(Val { r, c, d: out })
            }
            Mul => {
                self.need_real(&a, le)?;
                self.need_real(&b, re)?;
                if a.is_scalar() || b.is_scalar() {
                    let (r, c) = if a.is_scalar() {
                        (b.r, b.c)
                    } else {
                        (a.r, a.c)
                    };
                    let mut out = Vec::with_capacity(r * c);
                    for k in 0..r * c {
                        out.push(S::R(self.mul_affine(real_at(&a, k), real_at(&b, k), e)?));
                    }
                    return Ok(Val { r, c, d: out });
                }
                if a.c != b.r {
                    self.err(
                        Diagnostic::error(
                            format!("dimension mismatch in `*`: {} times {}", a.shape(), b.shape()),
                            e.span,
                        )
                        .with_secondary(le.span, format!("this is {}", a.shape()))
                        .with_secondary(re.span, format!("this is {}", b.shape()))
                        .with_note("a matrix product needs the columns of the left to equal the rows of the right; use `.*` element by element"),
                    );
                    return Err(());
                }
                let mut out = Vec::with_capacity(a.r * b.c);
                for i in 0..a.r {
                    for j in 0..b.c {
                        let mut acc = Affine::default();
                        for k in 0..a.c {
                            let p = self.mul_affine(
                                real_at(&a, i * a.c + k),
                                real_at(&b, k * b.c + j),
                                e,
                            )?;
                            acc = acc.add_scaled(&p, 1.0);
                        }
                        out.push(S::R(acc));
                    }
                }
                Ok(Val {
                    r: a.r,
                    c: b.c,
                    d: out,
                })
            }
            Div | Pow => {
                self.need_real(&a, le)?;
                self.need_real(&b, re)?;
                if !b.is_scalar() {
                    let o = if op == Div { "/" } else { "^" };
                    let eo = if op == Div { "./" } else { ".^" };
                    self.err(
                        Diagnostic::error(
                            format!(
                                "the right operand of `{o}` must be a scalar, but it is {}",
                                b.shape()
                            ),
                            re.span,
                        )
                        .with_label("not a scalar")
                        .with_note(format!("use `{eo}` element by element")),
                    );
                    return Err(());
                }
                if op == Pow && !a.is_scalar() {
                    self.err(
                        Diagnostic::error(
                            format!("`^` of {} is not supported", a.shape()),
                            le.span,
                        )
                        .with_note("use `.^` element by element"),
                    );
                    return Err(());
                }
                let y = real_at(&b, 0).clone();
                let mut out = Vec::with_capacity(a.len());
                for k in 0..a.len() {
                    let x = real_at(&a, k);
                    out.push(S::R(if op == Div {
                        self.div_affine(x, &y, e, re)?
                    } else {
                        self.pow_affine(x, &y, e, le)?
                    }));
                }
                Ok(Val {
                    r: a.r,
                    c: a.c,
                    d: out,
                })
            }
            Le | Ge | Lt | Gt | Eq => {
                if op == Eq && !a.is_real() && !b.is_real() {
                    let (r, c) = self.broadcast("==", &a, &b, e, le, re)?;
                    let d = (0..r * c)
                        .map(|k| S::B(iff(bool_at(&a, k).clone(), bool_at(&b, k).clone())))
                        .collect();
                    return Ok(Val { r, c, d });
                }
                if matches!(
                    strip_parens_kind(le),
                    ExprKind::Binary {
                        op: Le | Ge | Lt | Gt | Eq,
                        ..
                    }
                ) && matches!(le.kind, ExprKind::Binary { .. })
                {
                    self.err(
                        Diagnostic::error("chained comparisons are allowed only in MUST", e.span)
                            .with_label("`a <= x <= b`")
                            .with_note("write two comparisons"),
                    );
                    return Err(());
                }
                self.need_real(&a, le)?;
                self.need_real(&b, re)?;
                let (r, c) = self.broadcast(op.symbol(), &a, &b, e, le, re)?;
                let rel = match op {
                    Le => Rel::Le,
                    Ge => Rel::Ge,
                    Lt => Rel::Lt,
                    Gt => Rel::Gt,
                    _ => Rel::Eq,
                };
                let d = (0..r * c)
                    .map(|k| {
                        S::B(fold_cmp(
                            real_at(&a, k).clone().add_scaled(real_at(&b, k), -1.0),
                            rel,
                        ))
                    })
                    .collect();
                Ok(Val { r, c, d })
            }
            And | Or | Implies | ImpliedBy | Iff => {
                let ra = self.need_bool(&a, le);
                let rb = self.need_bool(&b, re);
                ra?;
                rb?;
                let (r, c) = self.broadcast(op.symbol(), &a, &b, e, le, re)?;
                let d = (0..r * c)
                    .map(|k| {
                        let x = bool_at(&a, k).clone();
                        let y = bool_at(&b, k).clone();
                        S::B(match op {
                            And => and(x, y),
                            Or => or(x, y),
                            Implies => implies(x, y),
                            ImpliedBy => implies(y, x),
                            _ => iff(x, y),
                        })
                    })
                    .collect();
                Ok(Val { r, c, d })
            }
        }
    }

    fn mul_affine(&mut self, x: &Affine, y: &Affine, e: &Expr) -> R<Affine> {
        if x.terms.is_empty() {
            let v = x.constant * y.constant;
            if y.terms.is_empty() {
                return self.finite(v, e).map(Affine::constant);
            }
            return Ok(y.clone().scale(x.constant));
        }
        if y.terms.is_empty() {
            return Ok(x.clone().scale(y.constant));
        }
        self.err(
            Diagnostic::error(
                format!("`{}` is not affine: it multiplies two variables", expr_text(e)),
                e.span,
            )
            .with_label("product of variables")
            .with_note("an affine expression is a sum of constant coefficients times variables plus a constant"),
        );
        Err(())
    }

    fn div_affine(&mut self, x: &Affine, y: &Affine, e: &Expr, re: &Expr) -> R<Affine> {
        if !y.terms.is_empty() {
            self.err(
                Diagnostic::error(
                    format!("`{}` is not affine: it divides by a variable", expr_text(e)),
                    e.span,
                )
                .with_label("division by a variable")
                .with_secondary(re.span, "depends on a variable"),
            );
            return Err(());
        }
        if y.constant == 0.0 {
            self.err(
                Diagnostic::error(format!("division by zero in `{}`", expr_text(e)), e.span)
                    .with_secondary(re.span, "this is 0"),
            );
            return Err(());
        }
        if x.terms.is_empty() {
            return self
                .finite(x.constant / y.constant, e)
                .map(Affine::constant);
        }
        Ok(x.clone().scale(1.0 / y.constant))
    }

    fn pow_affine(&mut self, x: &Affine, y: &Affine, e: &Expr, le: &Expr) -> R<Affine> {
        if !y.terms.is_empty() || !x.terms.is_empty() {
            self.err(
                Diagnostic::error(
                    format!("`{}` is not affine: a power of a variable", expr_text(e)),
                    e.span,
                )
                .with_label("power of a variable")
                .with_secondary(le.span, "depends on a variable"),
            );
            return Err(());
        }
        let v = x.constant.powf(y.constant);
        self.finite(v, e).map(Affine::constant)
    }

    fn finite(&mut self, v: f64, e: &Expr) -> R<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            self.err(
                Diagnostic::error(
                    format!(
                        "`{}` evaluates to {}",
                        expr_text(e),
                        if v.is_nan() { "NaN" } else { "inf" }
                    ),
                    e.span,
                )
                .with_label("not a finite number"),
            );
            Err(())
        }
    }

    fn matrix(&mut self, e: &Expr, rows: &[Vec<Expr>]) -> R<Val> {
        let mut blocks: Vec<Val> = Vec::new();
        let mut failed = false;
        for row in rows {
            let mut parts = Vec::new();
            for x in row {
                match self.eval(x) {
                    Ok(v) => parts.push((v, x)),
                    Err(()) => failed = true,
                }
            }
            if failed {
                continue;
            }
            if parts.is_empty() {
                continue;
            }
            let r = parts[0].0.r;
            if let Some((v, x)) = parts.iter().find(|(v, _)| v.r != r) {
                let d = Diagnostic::error(
                    format!(
                        "entries of a matrix row have different heights: {} and {}",
                        shape_text(r, parts[0].0.c),
                        v.shape()
                    ),
                    x.span,
                )
                .with_secondary(parts[0].1.span, format!("this is {}", parts[0].0.shape()));
                self.err(d);
                failed = true;
                continue;
            }
            let c: usize = parts.iter().map(|(v, _)| v.c).sum();
            let mut d = Vec::with_capacity(r * c);
            for i in 0..r {
                for (v, _) in &parts {
                    d.extend(v.d[i * v.c..(i + 1) * v.c].iter().cloned());
                }
            }
            blocks.push(Val { r, c, d });
        }
        if failed {
            return Err(());
        }
        if blocks.is_empty() {
            return Ok(Val {
                r: 0,
                c: 0,
                d: Vec::new(),
            });
        }
        let c = blocks[0].c;
        if let Some(b) = blocks.iter().find(|b| b.c != c) {
            self.err(
                Diagnostic::error(
                    format!(
                        "rows of a matrix literal have different lengths: {} and {}",
                        c, b.c
                    ),
                    e.span,
                )
                .with_label("every row needs the same number of entries"),
            );
            return Err(());
        }
        let r = blocks.iter().map(|b| b.r).sum();
        Ok(Val {
            r,
            c,
            d: blocks.into_iter().flat_map(|b| b.d).collect(),
        })
    }

    /// Constant 1-based indices (a scalar or a range/vector), checked against `n`.
    fn indices(&mut self, e: &Expr, n: usize, name: &str) -> R<Vec<usize>> {
        let saved = self.ctx;
        if self.ctx == Ctx::Item {
            self.ctx = Ctx::Const("an index");
        }
        let v = self.eval(e);
        self.ctx = saved;
        let v = v?;
        if !v.is_real() {
            self.err(Diagnostic::error("an index must be a number", e.span).with_label("BOOL"));
            return Err(());
        }
        if !v.is_const() {
            self.err(
                Diagnostic::error("an index must be constant", e.span)
                    .with_label("depends on a variable")
                    .with_note("indices are numbers, loop variables or parameters"),
            );
            return Err(());
        }
        let mut out = Vec::with_capacity(v.len());
        for s in &v.d {
            let x = match s {
                S::R(a) => a.constant,
                S::B(_) => unreachable!(),
            };
            if (x - x.round()).abs() > 1e-9 {
                self.err(
                    Diagnostic::error(
                        format!("index {} of `{name}` is not an integer", fmt_num(x)),
                        e.span,
                    )
                    .with_label("not an integer"),
                );
                return Err(());
            }
            let k = x.round();
            if k < 1.0 || k > n as f64 {
                self.err(
                    Diagnostic::error(
                        format!(
                            "index {} is out of range for `{name}` (1 to {n})",
                            fmt_num(k)
                        ),
                        e.span,
                    )
                    .with_label(format!("this is {}", fmt_num(k))),
                );
                return Err(());
            }
            out.push(k as usize - 1);
        }
        if out.is_empty() {
            self.err(
                Diagnostic::error(format!("empty index of `{name}`"), e.span)
                    .with_label("selects nothing"),
            );
            return Err(());
        }
        Ok(out)
    }

    /// Select elements of `v` (the value of `name`) by 1 or 2 index expressions.
    fn select(&mut self, v: &Val, name: &str, args: &[Expr], span: Span) -> R<(Val, Vec<usize>)> {
        match args.len() {
            1 => {
                let idx = self.indices(&args[0], v.len(), name)?;
                // Linear indexing: vectors in their order, matrices column-major (MATLAB).
                let lin: Vec<usize> = idx
                    .iter()
                    .map(|&k| {
                        if v.r == 1 || v.c == 1 {
                            k
                        } else {
                            (k % v.r) * v.c + k / v.r
                        }
                    })
                    .collect();
                let d = lin.iter().map(|&k| v.d[k].clone()).collect();
                let (r, c) = if v.r == 1 {
                    (1, lin.len())
                } else {
                    (lin.len(), 1)
                };
                Ok((Val { r, c, d }, lin))
            }
            2 => {
                let ri = self.indices(&args[0], v.r, &format!("the rows of {name}"));
                let ci = self.indices(&args[1], v.c, &format!("the columns of {name}"));
                let (ri, ci) = (ri?, ci?);
                let mut d = Vec::new();
                let mut lin = Vec::new();
                for &i in &ri {
                    for &j in &ci {
                        d.push(v.d[i * v.c + j].clone());
                        lin.push(i * v.c + j);
                    }
                }
                Ok((
                    Val {
                        r: ri.len(),
                        c: ci.len(),
                        d,
                    },
                    lin,
                ))
            }
            _ => {
                self.err(
                    Diagnostic::error(
                        format!("`{name}` takes one or two indices, not {}", args.len()),
                        span,
                    )
                    .with_label("too many indices"),
                );
                Err(())
            }
        }
    }

    fn call(&mut self, e: &Expr, name: &dsl::ast::Ident, args: &[Expr]) -> R<Val> {
        if let Some(s) = self.syms.get(&name.name) {
            if !self.loops.iter().any(|(n, _)| *n == name.name) {
                let v = self.name_value(s, name.span)?;
                return Ok(self.select(&v, &name.name, args, e.span)?.0);
            }
        }
        let f = name.name.as_str();
        let math: Option<fn(f64) -> f64> = match f {
            "exp" => Some(f64::exp),
            "sqrt" => Some(f64::sqrt),
            "log" => Some(f64::ln),
            "log10" => Some(f64::log10),
            "log2" => Some(f64::log2),
            "cos" => Some(f64::cos),
            "sin" => Some(f64::sin),
            "tan" => Some(f64::tan),
            "abs" => Some(f64::abs),
            "round" => Some(f64::round),
            "ceil" => Some(f64::ceil),
            "floor" => Some(f64::floor),
            _ => None,
        };
        if math.is_none() && !matches!(f, "SUM" | "TRANSPOSE") {
            if self.loops.iter().any(|(n, _)| *n == name.name) {
                self.err(Diagnostic::error(
                    format!("the loop variable `{f}` cannot be indexed"),
                    e.span,
                ));
            } else {
                self.undefined(f, name.span);
            }
            return Err(());
        }
        if args.len() != 1 {
            self.err(
                Diagnostic::error(
                    format!("`{f}` takes one argument, not {}", args.len()),
                    e.span,
                )
                .with_label("wrong number of arguments"),
            );
            return Err(());
        }
        let v = self.eval(&args[0])?;
        match f {
            "SUM" => {
                self.need_real(&v, &args[0])?;
                let sum = |it: &mut dyn Iterator<Item = &S>| {
                    it.fold(Affine::default(), |acc, s| match s {
                        S::R(a) => acc.add_scaled(a, 1.0),
                        S::B(_) => acc,
                    })
                };
                if v.r == 1 || v.c == 1 {
                    Ok(Val::scalar(S::R(sum(&mut v.d.iter()))))
                } else {
                    let d = (0..v.c)
                        .map(|j| S::R(sum(&mut (0..v.r).map(|i| &v.d[i * v.c + j]))))
                        .collect();
                    Ok(Val { r: 1, c: v.c, d })
                }
            }
            "TRANSPOSE" => {
                let mut d = Vec::with_capacity(v.len());
                for j in 0..v.c {
                    for i in 0..v.r {
                        d.push(v.d[i * v.c + j].clone());
                    }
                }
                Ok(Val { r: v.c, c: v.r, d })
            }
            _ => {
                self.need_real(&v, &args[0])?;
                if !v.is_const() {
                    self.err(
                        Diagnostic::error(
                            format!("`{}` is not affine: a variable inside `{f}`", expr_text(e)),
                            e.span,
                        )
                        .with_label("function of a variable")
                        .with_secondary(args[0].span, "depends on a variable"),
                    );
                    return Err(());
                }
                let func = math.expect("checked above");
                let mut d = Vec::with_capacity(v.len());
                for s in &v.d {
                    let x = match s {
                        S::R(a) => a.constant,
                        S::B(_) => unreachable!(),
                    };
                    let domain = match f {
                        "sqrt" if x < 0.0 => {
                            Some(format!("sqrt of the negative number {}", fmt_num(x)))
                        }
                        "log" | "log10" | "log2" if x <= 0.0 => {
                            Some(format!("{f} of the non-positive number {}", fmt_num(x)))
                        }
                        _ => None,
                    };
                    if let Some(msg) = domain {
                        self.err(
                            Diagnostic::error(msg, e.span)
                                .with_secondary(args[0].span, format!("this is {}", fmt_num(x))),
                        );
                        return Err(());
                    }
                    d.push(S::R(Affine::constant(self.finite(func(x), e)?)));
                }
                Ok(Val { r: v.r, c: v.c, d })
            }
        }
    }

    // ----- items --------------------------------------------------------------------------

    fn stmt(&mut self, section: SectionKind, s: &Stmt) {
        match s {
            Stmt::For(l) => {
                let vals = match &l.range.kind {
                    ExprKind::Range { start, step, end } => {
                        self.range(start, step.as_deref(), end, l.range.span)
                    }
                    _ => {
                        let saved = self.ctx;
                        self.ctx = Ctx::Const("a FOR range");
                        let v = self.eval(&l.range);
                        self.ctx = saved;
                        v.and_then(|v| {
                            if v.is_real() && v.is_const() {
                                Ok(v.d
                                    .iter()
                                    .map(|s| if let S::R(a) = s { a.constant } else { 0.0 })
                                    .collect())
                            } else {
                                self.err(Diagnostic::error(
                                    "a FOR range must be constant numbers",
                                    l.range.span,
                                ));
                                Err(())
                            }
                        })
                    }
                };
                let Ok(vals) = vals else { return };
                if vals.is_empty() {
                    self.err(
                        Diagnostic::error(format!("the FOR range `{}` is empty", expr_text(&l.range)), l.range.span)
                            .with_label("no values")
                            .with_note("the loop body would never be used; check the range (a descending range needs a negative step)"),
                    );
                    return;
                }
                for v in vals {
                    self.loops.push((l.var.name.clone(), v));
                    for s in &l.body {
                        self.stmt(section, s);
                    }
                    self.loops.pop();
                }
            }
            Stmt::Item(Item::Assign(a)) => {
                if section == SectionKind::Must {
                    self.err(
                        Diagnostic::error("a MUST item is a constraint, not an assignment", a.span)
                            .with_label("`=` here")
                            .with_note("write `==` for an equality constraint"),
                    );
                    return;
                }
                let _ = self.assign(section, a);
            }
            Stmt::Item(Item::Must(m)) => {
                if section != SectionKind::Must {
                    self.err(
                        Diagnostic::error(
                            format!(
                                "a {} item must be an assignment `lhs = ...;`",
                                section.keyword()
                            ),
                            m.span,
                        )
                        .with_label("no `=`"),
                    );
                    return;
                }
                let _ = self.must(&m.expr, m.span);
            }
        }
    }

    fn source(&self, section: SectionKind, span: Span, text: String) -> Source {
        Source {
            section,
            line: self.line(span),
            span,
            text,
        }
    }

    fn push_item(&mut self, section: SectionKind, span: Span, kind: ItemKind) {
        let text = self.item_text(&kind);
        let source = self.source(section, span, text);
        self.items.push(ir::Item { kind, source });
    }

    fn item_text(&self, k: &ItemKind) -> String {
        let v = &self.vars;
        let n = |i: VarId| v[i].name.clone();
        match k {
            ItemKind::Ad { d, h, .. } => format!("{} = {} <= 0", n(*d), fmt_affine(h, v)),
            ItemKind::Da {
                z,
                cond,
                then,
                otherwise,
                ..
            } => format!(
                "{} = IF {} THEN {} ELSE {}",
                n(*z),
                fmt_bool(cond, v),
                fmt_affine(then, v),
                fmt_affine(otherwise, v)
            ),
            ItemKind::Logic { d, expr } => format!("{} = {}", n(*d), fmt_bool(expr, v)),
            ItemKind::Linear { z, f } => format!("{} = {}", n(*z), fmt_affine(f, v)),
            ItemKind::Continuous { x, f } => format!("{}(k+1) = {}", n(*x), fmt_affine(f, v)),
            ItemKind::Automata { x, expr } => format!("{}(k+1) = {}", n(*x), fmt_bool(expr, v)),
            ItemKind::MustAffine { f, rel } => format!("{} {} 0", fmt_affine(f, v), rel_text(*rel)),
            ItemKind::MustLogic { expr } => fmt_bool(expr, v),
            ItemKind::OutputReal { y, f } => format!("{} = {}", n(*y), fmt_affine(f, v)),
            ItemKind::OutputBool { y, expr } => format!("{} = {}", n(*y), fmt_bool(expr, v)),
        }
    }

    /// The scalar variables of a left-hand side, checked for kind and type.
    fn lhs(&mut self, section: SectionKind, lv: &LValue) -> R<(Vec<VarId>, usize, usize, VarType)> {
        let name = &lv.name.name;
        let Some(sym) = self.syms.get(name) else {
            self.undefined(name, lv.name.span);
            return Err(());
        };
        let symbol = self.syms.list[sym].clone();
        let SymbolKind::Var(kind) = symbol.kind else {
            self.err(
                Diagnostic::error(
                    format!("lhs `{name}` is a parameter, not a variable"),
                    lv.name.span,
                )
                .with_secondary(symbol.span, "declared as a parameter")
                .with_note(format!(
                    "{} defines {}",
                    section.keyword(),
                    expected_lhs(section)
                )),
            );
            return Err(());
        };
        let ty = if symbol.ty == ScalarType::Real {
            VarType::Real
        } else {
            VarType::Bool
        };
        let ok = match section {
            SectionKind::Ad | SectionKind::Logic => kind == VarKind::Aux && ty == VarType::Bool,
            SectionKind::Da | SectionKind::Linear => kind == VarKind::Aux && ty == VarType::Real,
            SectionKind::Continuous => kind == VarKind::State && ty == VarType::Real,
            SectionKind::Automata => kind == VarKind::State && ty == VarType::Bool,
            SectionKind::Output => kind == VarKind::Output,
            SectionKind::Must | SectionKind::Aux => false,
        };
        if !ok {
            let what = format!(
                "{} {}",
                if ty == VarType::Real { "REAL" } else { "BOOL" },
                kind_noun(kind)
            );
            let mut d = Diagnostic::error(
                format!(
                    "lhs `{name}` is not {}: it is a {what}",
                    expected_lhs(section)
                ),
                lv.name.span,
            )
            .with_label(format!(
                "{} defines {}",
                section.keyword(),
                expected_lhs(section)
            ))
            .with_secondary(symbol.span, format!("declared here as a {what}"));
            if let Some(better) = section_for(kind, ty) {
                d = d.with_note(format!("a {what} is defined in {better}"));
            }
            self.err(d);
            return Err(());
        }
        let val = self.var_val(sym).ok_or(())?;
        let (sel, lin) = if lv.indices.is_empty() {
            let n = val.len();
            (val, (0..n).collect::<Vec<_>>())
        } else {
            self.select(&val, name, &lv.indices, lv.span)?
        };
        let first = self.varinfo[sym].as_ref().map(|i| i.first).unwrap_or(0);
        let ids: Vec<VarId> = lin.iter().map(|k| first + k).collect();
        self.attempted.extend(ids.iter().copied());
        Ok((ids, sel.r, sel.c, ty))
    }

    /// `(REAL c)` of a compound Boolean expression `c`: a new BOOL aux `_cast<k>` defined by
    /// the LOGIC item `_cast<k> = c`, so the cast is the 0/1 value of that aux.
    fn cast_aux(&mut self, expr: BoolExpr, span: Span) -> VarId {
        let v = self.vars.len();
        let k = self
            .vars
            .iter()
            .filter(|x| x.name.starts_with("_cast"))
            .count()
            + 1;
        self.vars.push(ir::Var {
            name: format!("_cast{k}"),
            kind: VarKind::Aux,
            ty: VarType::Bool,
            lo: 0.0,
            hi: 1.0,
            declared_bounds: false,
            span,
        });
        self.defined.push(Some(span));
        self.attempted.insert(v);
        self.push_item(SectionKind::Logic, span, ItemKind::Logic { d: v, expr });
        v
    }

    fn mark_defined(&mut self, v: VarId, span: Span, section: SectionKind) -> R<()> {
        if let Some(first) = self.defined[v] {
            let name = self.vars[v].name.clone();
            self.err(
                Diagnostic::error(format!("`{name}` is defined twice"), span)
                    .with_label(format!("defined again here ({})", section.keyword()))
                    .with_secondary(first, "first defined here")
                    .with_note("a variable is defined by exactly one item"),
            );
            return Err(());
        }
        self.defined[v] = Some(span);
        Ok(())
    }

    /// Elements of `v` for an lhs of `n` elements shaped (r, c): equal shapes, or a scalar.
    fn fit(&mut self, v: &Val, n: usize, r: usize, c: usize, e: &Expr, lv: &LValue) -> R<()> {
        if v.is_scalar()
            || (v.r == r && v.c == c)
            || (v.len() == n && (v.r == 1 || v.c == 1) && (r == 1 || c == 1))
        {
            return Ok(());
        }
        self.err(
            Diagnostic::error(
                format!(
                    "dimension mismatch: `{}` is {} but the right-hand side is {}",
                    expr_text_lv(lv),
                    shape_text(r, c),
                    v.shape()
                ),
                e.span,
            )
            .with_label(format!("this is {}", v.shape()))
            .with_secondary(lv.span, format!("this is {}", shape_text(r, c))),
        );
        Err(())
    }

    fn assign(&mut self, section: SectionKind, a: &dsl::ast::Assign) -> R<()> {
        let lhs = self.lhs(section, &a.lhs);
        let rhs = strip_parens(&a.rhs);
        if let (Some(lb), false) = (&a.legacy_bounds, section == SectionKind::Ad) {
            self.err(
                Diagnostic::error(
                    "a `[min, max, eps]` list after an item is allowed only in AD",
                    lb.span,
                )
                .with_note("in DA it may follow the THEN and ELSE values"),
            );
        }
        match section {
            SectionKind::Ad => self.ad(a, rhs, lhs),
            SectionKind::Da => self.da(a, rhs, lhs),
            _ => {
                let v = self.eval(&a.rhs);
                let (ids, r, c, ty) = lhs?;
                let v = v?;
                let want_real = ty == VarType::Real;
                if v.is_real() != want_real
                    || !(v.is_real() || v.d.iter().all(|s| matches!(s, S::B(_))))
                {
                    let lname = expr_text_lv(&a.lhs);
                    let d = if want_real {
                        Diagnostic::error(
                            format!("`{lname}` is REAL but the right-hand side is BOOL"),
                            a.rhs.span,
                        )
                        .with_label("a Boolean expression")
                        .with_note(format!(
                            "write `(REAL {})` to use it as 0/1",
                            expr_text(&a.rhs)
                        ))
                    } else {
                        let mut d = Diagnostic::error(
                            format!("`{lname}` is BOOL but the right-hand side is REAL"),
                            a.rhs.span,
                        )
                        .with_label("a real expression");
                        if let ExprKind::Name(id) = &rhs.kind {
                            if let Some(s) = self.syms.get(&id.name) {
                                if self.syms.list[s].kind == SymbolKind::Param {
                                    d.message = format!(
                                        "REAL parameter `{}` in a logic expression",
                                        id.name
                                    );
                                }
                            }
                        }
                        d.with_note("a Boolean comes from TRUE/FALSE, Boolean variables, or a comparison in AD")
                    };
                    self.err(d);
                    return Err(());
                }
                self.fit(&v, ids.len(), r, c, &a.rhs, &a.lhs)?;
                for (k, &id) in ids.iter().enumerate() {
                    let s = if v.is_scalar() { &v.d[0] } else { &v.d[k] };
                    let kind = match (section, s) {
                        (SectionKind::Logic, S::B(b)) => ItemKind::Logic {
                            d: id,
                            expr: b.clone(),
                        },
                        (SectionKind::Automata, S::B(b)) => ItemKind::Automata {
                            x: id,
                            expr: b.clone(),
                        },
                        (SectionKind::Output, S::B(b)) => ItemKind::OutputBool {
                            y: id,
                            expr: b.clone(),
                        },
                        (SectionKind::Linear, S::R(f)) => ItemKind::Linear {
                            z: id,
                            f: f.clone(),
                        },
                        (SectionKind::Continuous, S::R(f)) => ItemKind::Continuous {
                            x: id,
                            f: f.clone(),
                        },
                        (SectionKind::Output, S::R(f)) => ItemKind::OutputReal {
                            y: id,
                            f: f.clone(),
                        },
                        _ => continue,
                    };
                    if self.mark_defined(id, a.span, section).is_ok() {
                        self.push_item(section, a.span, kind);
                    }
                }
                Ok(())
            }
        }
    }

    fn legacy(&mut self, lb: &LegacyBounds) -> R<BoundsOverride> {
        let saved = std::mem::replace(&mut self.ctx, Ctx::Const("an entry of `[min, max, eps]`"));
        let res = (|| {
            let mn = self.eval(&lb.min);
            let mx = self.eval(&lb.max);
            let ep = lb.eps.as_ref().map(|e| self.eval(e));
            let mut min = self.const_real_scalar(&mn?, &lb.min, "an entry of `[min, max, eps]`")?;
            let mut max = self.const_real_scalar(&mx?, &lb.max, "an entry of `[min, max, eps]`")?;
            let eps = match (ep, &lb.eps) {
                (Some(v), Some(e)) => {
                    Some(self.const_real_scalar(&v?, e, "an entry of `[min, max, eps]`")?)
                }
                _ => None,
            };
            if min > max {
                self.err(
                    Diagnostic::warning(
                        format!(
                            "`[min, max]` is reversed ({} > {}); used as [{}, {}]",
                            fmt_num(min),
                            fmt_num(max),
                            fmt_num(max),
                            fmt_num(min)
                        ),
                        lb.span,
                    )
                    .with_label("min above max: swapped"),
                );
                std::mem::swap(&mut min, &mut max);
            }
            if let Some(e) = eps {
                if e.is_nan() || e < 0.0 {
                    self.err(Diagnostic::error(
                        "the eps of `[min, max, eps]` must not be negative",
                        lb.span,
                    ));
                    return Err(());
                }
            }
            Ok(BoundsOverride { min, max, eps })
        })();
        self.ctx = saved;
        res
    }

    fn ad(
        &mut self,
        a: &dsl::ast::Assign,
        rhs: &Expr,
        lhs: R<(Vec<VarId>, usize, usize, VarType)>,
    ) -> R<()> {
        let ExprKind::Binary { op, lhs: f, rhs: g } = &rhs.kind else {
            let _ = self.eval(&a.rhs);
            self.err(
                Diagnostic::error(
                    "an AD item needs a comparison: `d = f <= g;` (or >=, <, >)",
                    a.rhs.span,
                )
                .with_label("not a comparison")
                .with_note("a Boolean combination of variables is defined in LOGIC"),
            );
            return Err(());
        };
        let rel = match op {
            BinaryOp::Le => Rel::Le,
            BinaryOp::Ge => Rel::Ge,
            BinaryOp::Lt => Rel::Lt,
            BinaryOp::Gt => Rel::Gt,
            BinaryOp::Eq => {
                self.err(
                    Diagnostic::error(
                        "an AD condition is `<=`, `>=`, `<` or `>`, not `==`",
                        rhs.span,
                    )
                    .with_label("equality condition")
                    .with_note("write two AD items (f <= g and f >= g) and combine them in LOGIC"),
                );
                return Err(());
            }
            _ => {
                let _ = self.eval(&a.rhs);
                self.err(
                    Diagnostic::error(
                        "an AD item needs a single comparison `f <= g` (or >=, <, >)",
                        a.rhs.span,
                    )
                    .with_label("not a single comparison")
                    .with_note("combine conditions in LOGIC, one AD item per comparison"),
                );
                return Err(());
            }
        };
        if matches!(
            strip_parens_kind(f),
            ExprKind::Binary {
                op: BinaryOp::Le | BinaryOp::Ge | BinaryOp::Lt | BinaryOp::Gt,
                ..
            }
        ) {
            self.err(
                Diagnostic::error(
                    "an AD item needs a single comparison, not a chain",
                    a.rhs.span,
                )
                .with_label("chained comparison")
                .with_note("use one AD item per comparison and combine them in LOGIC"),
            );
            return Err(());
        }
        let fv = self.eval(f);
        let gv = self.eval(g);
        let given = match &a.legacy_bounds {
            None => Ok(None),
            Some(lb) => {
                let zero_rhs =
                    matches!(strip_parens_kind(g), ExprKind::Number { value, .. } if *value == 0.0);
                if !zero_rhs || !matches!(rel, Rel::Le | Rel::Ge) {
                    self.err(
                        Diagnostic::error("the deprecated `[min, max, eps]` list needs the form `d = f <= 0 [min, max, eps];`", lb.span)
                            .with_secondary(rhs.span, "compare with a literal 0 using <= or >="),
                    );
                    Err(())
                } else {
                    self.legacy(lb).map(|b| {
                        Some(if rel == Rel::Ge {
                            BoundsOverride {
                                min: -b.max,
                                max: -b.min,
                                eps: b.eps,
                            }
                        } else {
                            b
                        })
                    })
                }
            }
        };
        let (ids, r, c, _) = lhs?;
        let (fv, gv, given) = (fv?, gv?, given?);
        self.need_real(&fv, f)?;
        self.need_real(&gv, g)?;
        let (hr, hc) = self.broadcast(op.symbol(), &fv, &gv, rhs, f, g)?;
        let hv = Val {
            r: hr,
            c: hc,
            d: vec![S::R(Affine::default()); hr * hc],
        };
        self.fit(&hv, ids.len(), r, c, &a.rhs, &a.lhs)?;
        let eps = self.mld_epsilon;
        for (k, &id) in ids.iter().enumerate() {
            let kk = if hv.is_scalar() { 0 } else { k };
            let diff = real_at(&fv, kk).clone().add_scaled(real_at(&gv, kk), -1.0);
            let h = match rel {
                Rel::Le => diff,
                Rel::Ge => diff.scale(-1.0),
                Rel::Lt => diff.add_scaled(&Affine::constant(eps), 1.0),
                _ => diff.scale(-1.0).add_scaled(&Affine::constant(eps), 1.0),
            };
            if h.terms.is_empty() {
                let name = self.vars[id].name.clone();
                self.err(
                    Diagnostic::warning(
                        format!(
                            "the condition of `{name}` is constant: `{name}` is always {}",
                            if h.constant <= 0.0 { "TRUE" } else { "FALSE" }
                        ),
                        rhs.span,
                    )
                    .with_label("no variable in this comparison"),
                );
            }
            if self.mark_defined(id, a.span, SectionKind::Ad).is_ok() {
                self.push_item(SectionKind::Ad, a.span, ItemKind::Ad { d: id, h, given });
            }
        }
        Ok(())
    }

    fn da(
        &mut self,
        a: &dsl::ast::Assign,
        rhs: &Expr,
        lhs: R<(Vec<VarId>, usize, usize, VarType)>,
    ) -> R<()> {
        let ExprKind::IfThenElse {
            cond,
            then,
            then_bounds,
            otherwise,
            else_bounds,
        } = &rhs.kind
        else {
            let _ = self.eval(&a.rhs);
            self.err(
                Diagnostic::error("a DA item needs `{ IF c THEN f ELSE g }`", a.rhs.span)
                    .with_label("not an IF")
                    .with_note("an affine definition without a condition belongs in LINEAR"),
            );
            return Err(());
        };
        let cv = self.eval(cond);
        self.in_da_branch = true;
        let tv = self.eval(then);
        let ov = otherwise.as_ref().map(|o| self.eval(o));
        self.in_da_branch = false;
        let tg = then_bounds.as_ref().map(|b| self.legacy(b));
        let og = else_bounds.as_ref().map(|b| self.legacy(b));
        let (ids, r, c, _) = lhs?;
        let cv = cv?;
        let tv = tv?;
        let ov = match ov {
            Some(v) => Some(v?),
            None => None,
        };
        let tg = tg.transpose()?;
        let og = og.transpose()?;
        let cr = self.need_bool(&cv, cond);
        let tr = self.need_real(&tv, then);
        let or_ = match (&ov, otherwise) {
            (Some(v), Some(o)) => self.need_real(v, o),
            _ => Ok(()),
        };
        cr?;
        tr?;
        or_?;
        let ov = ov.unwrap_or_else(|| Val::real(0.0));
        self.fit(&cv, ids.len(), r, c, cond, &a.lhs)?;
        self.fit(&tv, ids.len(), r, c, then, &a.lhs)?;
        if let Some(o) = otherwise {
            self.fit(&ov, ids.len(), r, c, o, &a.lhs)?;
        }
        for (k, &id) in ids.iter().enumerate() {
            let at = |v: &Val| {
                if v.is_scalar() {
                    v.d[0].clone()
                } else {
                    v.d[k].clone()
                }
            };
            let (S::B(cb), S::R(t), S::R(o)) = (at(&cv), at(&tv), at(&ov)) else {
                continue;
            };
            if self.mark_defined(id, a.span, SectionKind::Da).is_ok() {
                self.push_item(
                    SectionKind::Da,
                    a.span,
                    ItemKind::Da {
                        z: id,
                        cond: cb,
                        then: t,
                        then_given: tg,
                        otherwise: o,
                        else_given: og,
                    },
                );
            }
        }
        Ok(())
    }

    fn must(&mut self, e: &Expr, span: Span) -> R<()> {
        let top = strip_parens(e);
        if let ExprKind::Binary {
            op: BinaryOp::Le | BinaryOp::Ge | BinaryOp::Lt | BinaryOp::Gt | BinaryOp::Eq,
            ..
        } = &top.kind
        {
            // A relation, possibly chained: collect operands (parenthesised relations are not chained).
            let mut operands: Vec<&Expr> = Vec::new();
            let mut ops: Vec<BinaryOp> = Vec::new();
            let mut cur = top;
            while let ExprKind::Binary {
                op: op @ (BinaryOp::Le | BinaryOp::Ge | BinaryOp::Lt | BinaryOp::Gt | BinaryOp::Eq),
                lhs,
                rhs,
            } = &cur.kind
            {
                operands.push(rhs);
                ops.push(*op);
                cur = lhs;
            }
            operands.push(cur);
            operands.reverse();
            ops.reverse();
            let vals: Vec<R<Val>> = operands.iter().map(|o| self.eval(o)).collect();
            let vals: Vec<Val> = vals.into_iter().collect::<R<Vec<_>>>()?;
            if vals.iter().all(|v| v.is_real()) {
                if let Some(k) = ops
                    .iter()
                    .position(|o| matches!(o, BinaryOp::Lt | BinaryOp::Gt))
                {
                    self.err(
                        Diagnostic::error(
                            format!(
                                "a strict inequality `{}` cannot be a MUST constraint",
                                ops[k].symbol()
                            ),
                            top.span,
                        )
                        .with_label("strict comparison")
                        .with_note("use `<=` or `>=` (with a margin if needed)"),
                    );
                    return Err(());
                }
                for (k, op) in ops.iter().enumerate() {
                    let (a, b) = (&vals[k], &vals[k + 1]);
                    let (r, c) =
                        self.broadcast(op.symbol(), a, b, top, operands[k], operands[k + 1])?;
                    for i in 0..r * c {
                        let diff = real_at(a, i).clone().add_scaled(real_at(b, i), -1.0);
                        let (f, rel) = match op {
                            BinaryOp::Le => (diff, Rel::Le),
                            BinaryOp::Ge => (diff.scale(-1.0), Rel::Le),
                            _ => (diff, Rel::Eq),
                        };
                        if f.terms.is_empty() {
                            let holds = if rel == Rel::Le {
                                f.constant <= 0.0
                            } else {
                                f.constant == 0.0
                            };
                            self.err(
                                Diagnostic::warning(
                                    format!(
                                        "this MUST item is always {}",
                                        if holds { "true" } else { "false" }
                                    ),
                                    top.span,
                                )
                                .with_label("no variable in this constraint"),
                            );
                        }
                        self.push_item(SectionKind::Must, span, ItemKind::MustAffine { f, rel });
                    }
                }
                return Ok(());
            }
            if ops.len() > 1 {
                self.err(Diagnostic::error(
                    "a chained comparison needs real operands",
                    top.span,
                ));
                return Err(());
            }
        }
        let v = self.eval(e)?;
        self.need_bool(&v, e)?;
        for s in v.d {
            if let S::B(b) = s {
                if let BoolExpr::Const(x) = b {
                    self.err(
                        Diagnostic::warning(
                            format!(
                                "this MUST item is always {}",
                                if x { "true" } else { "false" }
                            ),
                            top.span,
                        )
                        .with_label("logic expression with a constant value"),
                    );
                }
                if contains_strict(&b) && matches!(b, BoolExpr::Cmp(..)) {
                    self.err(Diagnostic::error(
                        "a strict inequality cannot be a MUST constraint",
                        top.span,
                    ));
                    return Err(());
                }
                self.push_item(SectionKind::Must, span, ItemKind::MustLogic { expr: b });
            }
        }
        Ok(())
    }
}

fn contains_strict(b: &BoolExpr) -> bool {
    matches!(b, BoolExpr::Cmp(_, Rel::Lt | Rel::Gt))
}

fn real_at(v: &Val, k: usize) -> &Affine {
    let s = if v.is_scalar() { &v.d[0] } else { &v.d[k] };
    match s {
        S::R(a) => a,
        S::B(_) => unreachable!("checked real"),
    }
}

fn bool_at(v: &Val, k: usize) -> &BoolExpr {
    let s = if v.is_scalar() { &v.d[0] } else { &v.d[k] };
    match s {
        S::B(b) => b,
        S::R(_) => unreachable!("checked bool"),
    }
}

fn map_val(v: Val, f: impl Fn(S) -> S) -> Val {
    Val {
        r: v.r,
        c: v.c,
        d: v.d.into_iter().map(f).collect(),
    }
}

fn strip_parens(e: &Expr) -> &Expr {
    match &e.kind {
        ExprKind::Paren(x) => strip_parens(x),
        _ => e,
    }
}

fn strip_parens_kind(e: &Expr) -> &ExprKind {
    &strip_parens(e).kind
}

fn expr_text_lv(lv: &LValue) -> String {
    if lv.indices.is_empty() {
        lv.name.name.clone()
    } else {
        format!(
            "{}({})",
            lv.name.name,
            lv.indices
                .iter()
                .map(expr_text)
                .collect::<Vec<_>>()
                .join(",")
        )
    }
}

fn elem_name(name: &str, r: usize, c: usize, k: usize) -> String {
    if r == 1 || c == 1 {
        format!("{name}({})", k + 1)
    } else {
        format!("{name}({},{})", k / c + 1, k % c + 1)
    }
}

fn expected_lhs(s: SectionKind) -> &'static str {
    match s {
        SectionKind::Ad | SectionKind::Logic => "a BOOL auxiliary variable",
        SectionKind::Da | SectionKind::Linear => "a REAL auxiliary variable",
        SectionKind::Continuous => "a REAL state",
        SectionKind::Automata => "a BOOL state",
        SectionKind::Output => "an output",
        SectionKind::Must | SectionKind::Aux => "nothing",
    }
}

fn kind_noun(k: VarKind) -> &'static str {
    match k {
        VarKind::State => "state",
        VarKind::Input => "input",
        VarKind::Output => "output",
        VarKind::Aux => "auxiliary variable",
    }
}

fn section_for(k: VarKind, ty: VarType) -> Option<&'static str> {
    match (k, ty) {
        (VarKind::State, VarType::Real) => Some("CONTINUOUS"),
        (VarKind::State, VarType::Bool) => Some("AUTOMATA"),
        (VarKind::Output, _) => Some("OUTPUT"),
        (VarKind::Aux, VarType::Real) => Some("LINEAR or DA"),
        (VarKind::Aux, VarType::Bool) => Some("LOGIC or AD"),
        (VarKind::Input, _) => None,
    }
}
