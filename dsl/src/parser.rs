//! The pest parser and the builder that turns pest's pairs into our [`ast`](crate::ast), with the
//! checks that only the syntax can make (bounds on a BOOL, `==` outside MUST, nested IF, ...) and
//! the `|`/`->` precedence warning.

use crate::ast::walk::walk_with_parent;
use crate::ast::*;
use crate::diagnostic::Diagnostic;
use pest::iterators::Pair;

/// The generated pest parser of `hys.pest`.
#[derive(pest_derive::Parser)]
#[grammar = "hys.pest"]
pub(crate) struct HysParser;

/// Deepest expression tree the parser builds (an n-term sum is n deep). Deeper input is a
/// clean error, so a recursive walk over the AST is safe on a thread with a large stack.
pub const MAX_EXPR_DEPTH: usize = 10_000;

/// Where a declaration or an item stands, for the checks that depend on it.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Ctx {
    /// An INTERFACE subsection.
    Iface(InterfaceKind),
    /// AUX.
    Aux,
}

/// The human name of every grammar rule: messages never show pest's rule names.
pub(crate) fn describe_rule(r: Rule) -> &'static str {
    match r {
        Rule::EOI => "the end of the file",
        Rule::WHITESPACE => "white space",
        Rule::COMMENT => "a comment",
        Rule::keyword => "a keyword",
        Rule::ident => "a name",
        Rule::ident_char => "a letter, digit or `_`",
        Rule::assign_stmt => "an item or a `FOR` loop",
        Rule::must_stmt => "a MUST item or a `FOR` loop",
        Rule::number => "a number",
        Rule::kw_SYSTEM => "`SYSTEM`",
        Rule::kw_INTERFACE => "`INTERFACE`",
        Rule::kw_IMPLEMENTATION => "`IMPLEMENTATION`",
        Rule::kw_STATE => "`STATE`",
        Rule::kw_INPUT => "`INPUT`",
        Rule::kw_OUTPUT => "`OUTPUT`",
        Rule::kw_PARAMETER => "`PARAMETER`",
        Rule::kw_AUX => "`AUX`",
        Rule::kw_AD => "`AD`",
        Rule::kw_DA => "`DA`",
        Rule::kw_LOGIC => "`LOGIC`",
        Rule::kw_LINEAR => "`LINEAR`",
        Rule::kw_CONTINUOUS => "`CONTINUOUS`",
        Rule::kw_AUTOMATA => "`AUTOMATA`",
        Rule::kw_MUST => "`MUST`",
        Rule::kw_REAL => "`REAL`",
        Rule::kw_BOOL => "`BOOL`",
        Rule::kw_IF => "`IF`",
        Rule::kw_THEN => "`THEN`",
        Rule::kw_ELSE => "`ELSE`",
        Rule::kw_TRUE => "`TRUE`",
        Rule::kw_FALSE => "`FALSE`",
        Rule::kw_FOR => "`FOR`",
        Rule::file => "a `.hys` file",
        Rule::system => "`SYSTEM name { ... }`",
        Rule::interface => "`INTERFACE { ... }`",
        Rule::iface_section => "an INTERFACE section (`STATE`, `INPUT`, `OUTPUT`, `PARAMETER`)",
        Rule::iface_kw => "`STATE`, `INPUT`, `OUTPUT` or `PARAMETER`",
        Rule::implementation => "`IMPLEMENTATION { ... }`",
        Rule::aux_section => "`AUX { ... }`",
        Rule::must_section => "`MUST { ... }`",
        Rule::assign_section => "an IMPLEMENTATION section",
        Rule::assign_kw => {
            "a section name (`AD`, `DA`, `LOGIC`, `LINEAR`, `CONTINUOUS`, `AUTOMATA`, `OUTPUT`)"
        }
        Rule::stray_semi => "`;`",
        Rule::decl => "a declaration (`REAL x;` or `BOOL d;`)",
        Rule::type_kw => "`REAL` or `BOOL`",
        Rule::decl_var => "a declared name",
        Rule::dims => "dimensions `(n)`",
        Rule::bounds => "bounds `[lo, hi]`",
        Rule::bound_row => "a bound pair `lo, hi`",
        Rule::assign_for => "a `FOR` loop",
        Rule::assign => "an item `name = ...;`",
        Rule::lvalue => "the assigned name",
        Rule::must_for => "a `FOR` loop",
        Rule::must_item => "a MUST item",
        Rule::for_head => "`(i = first:last)`",
        Rule::if_block => "`{ IF ... THEN ... ELSE ... }`",
        Rule::else_part => "`ELSE`",
        Rule::legacy_bounds => "`[min, max, eps]`",
        Rule::expr | Rule::primary | Rule::if_branch => "an expression",
        Rule::prefix => "`-`, `+`, `~` or `!`",
        Rule::infix => "an operator",
        Rule::bool_lit => "`TRUE` or `FALSE`",
        Rule::cast => "a cast `(REAL ...)`",
        Rule::paren => "`( ... )`",
        Rule::matrix => "a matrix `[ ... ]`",
        Rule::matrix_row => "a matrix row",
        Rule::call => "a name",
        Rule::arg => "an argument",
        Rule::decl_only => "a declaration",
        Rule::assign_only => "an item",
        Rule::must_only => "a MUST item",
        Rule::head_only => "a `FOR` header",
    }
}

/// Builds the AST from pest pairs; `base` is added to every position (sub-parses of one item).
pub(crate) struct Builder<'s> {
    pub src: &'s str,
    /// End of every token, ascending: pest's spans may run over trailing blanks and comments,
    /// which [`Builder::span`] trims back to the last token.
    ends: &'s [usize],
    pub base: usize,
    pub diags: Vec<Diagnostic>,
    too_deep: bool,
}

type Ex = (Expr, usize);

impl<'s> Builder<'s> {
    pub fn new(src: &'s str, ends: &'s [usize]) -> Self {
        Builder {
            src,
            ends,
            base: 0,
            diags: Vec::new(),
            too_deep: false,
        }
    }

    fn span(&self, p: &Pair<Rule>) -> Span {
        let s = p.as_span();
        let (start, end) = (s.start() + self.base, s.end() + self.base);
        // Only a pair ending in a blank or a block comment needs trimming (a line comment is
        // always followed by its newline inside a pair).
        let last = self
            .src
            .as_bytes()
            .get(end.wrapping_sub(1))
            .copied()
            .unwrap_or(b'x');
        if !(last.is_ascii_whitespace() || last == b'/') {
            return Span::new(start, end);
        }
        // The end of the last token that ends within the pair.
        let k = self.ends.partition_point(|&e| e <= end);
        let end = if k > 0 && self.ends[k - 1] > start {
            self.ends[k - 1]
        } else {
            end
        };
        Span::new(start, end)
    }

    fn ident(&self, p: &Pair<Rule>) -> Ident {
        Ident {
            name: p.as_str().to_string(),
            span: self.span(p),
        }
    }

    /// `file` -> the whole AST (comments are added by the caller).
    pub fn file(&mut self, p: Pair<Rule>) -> Option<System> {
        let sys = p.into_inner().find(|q| q.as_rule() == Rule::system)?;
        Some(self.system(sys))
    }

    fn system(&mut self, p: Pair<Rule>) -> System {
        let span = self.span(&p);
        let mut name = None;
        let mut interface = Vec::new();
        let mut implementation = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::ident => name = Some(self.ident(&q)),
                Rule::interface => {
                    for s in q.into_inner() {
                        if s.as_rule() == Rule::iface_section {
                            interface.push(self.iface_section(s));
                        }
                    }
                }
                Rule::implementation => {
                    for s in q.into_inner() {
                        match s.as_rule() {
                            Rule::aux_section | Rule::must_section | Rule::assign_section => {
                                implementation.push(self.impl_section(s))
                            }
                            _ => {}
                        }
                    }
                }
                _ => {}
            }
        }
        System {
            name: name.unwrap_or(Ident {
                name: String::new(),
                span,
            }),
            interface,
            implementation,
            span,
        }
    }

    /// The span of a section without its stray `;`, and that `;` (warned about).
    fn section_span(&mut self, p: &Pair<Rule>, what: &str) -> (Span, Option<Span>) {
        let full = self.span(p);
        let stray = p
            .clone()
            .into_inner()
            .find(|q| q.as_rule() == Rule::stray_semi)
            .map(|q| self.span(&q));
        match stray {
            Some(st) => {
                let close = self.src[full.start..st.start]
                    .rfind('}')
                    .map_or(st.start, |k| full.start + k + 1);
                self.diags.push(
                    Diagnostic::warning(format!("stray `;` after the `{what}` section"), st)
                        .with_label("this `;` is not needed")
                        .with_note("HYSDEL 2 rejects it; hysc accepts it. `hysc fmt` removes it"),
                );
                (Span::new(full.start, close), Some(st))
            }
            None => (full, None),
        }
    }

    fn iface_section(&mut self, p: Pair<Rule>) -> InterfaceSection {
        let mut inner = p.clone().into_inner();
        let kw = inner
            .next()
            .map(|k| k.as_str().to_string())
            .unwrap_or_default();
        let kind = match kw.as_str() {
            "STATE" => InterfaceKind::State,
            "INPUT" => InterfaceKind::Input,
            "OUTPUT" => InterfaceKind::Output,
            _ => InterfaceKind::Parameter,
        };
        let (span, _) = self.section_span(&p, &kw);
        let decls = inner
            .filter(|q| q.as_rule() == Rule::decl)
            .map(|q| self.decl(q, Ctx::Iface(kind)))
            .collect();
        InterfaceSection { kind, decls, span }
    }

    fn impl_section(&mut self, p: Pair<Rule>) -> ImplSection {
        let rule = p.as_rule();
        let mut inner = p.clone().into_inner();
        let kw = inner
            .next()
            .map(|k| k.as_str().to_string())
            .unwrap_or_default();
        let kind = SectionKind::from_keyword(&kw).unwrap_or(SectionKind::Must);
        let (span, stray_semicolon) = self.section_span(&p, &kw);
        let body = if rule == Rule::aux_section {
            SectionBody::Decls(
                inner
                    .filter(|q| q.as_rule() == Rule::decl)
                    .map(|q| self.decl(q, Ctx::Aux))
                    .collect(),
            )
        } else {
            SectionBody::Stmts(
                inner
                    .filter(|q| q.as_rule() != Rule::stray_semi)
                    .map(|q| self.stmt(q, kind))
                    .collect(),
            )
        };
        ImplSection {
            kind,
            body,
            span,
            stray_semicolon,
        }
    }

    /// A `decl` pair in context.
    pub fn decl(&mut self, p: Pair<Rule>, ctx: Ctx) -> Decl {
        let span = self.span(&p);
        let mut ty = ScalarType::Real;
        let mut vars = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::type_kw if q.as_str() == "BOOL" => ty = ScalarType::Bool,
                Rule::decl_var => vars.push(self.decl_var(q, ty, ctx)),
                _ => {}
            }
        }
        Decl { ty, vars, span }
    }

    fn decl_var(&mut self, p: Pair<Rule>, ty: ScalarType, ctx: Ctx) -> DeclVar {
        let span = self.span(&p);
        let mut inner = p.into_inner();
        let name = inner.next().map(|q| self.ident(&q)).unwrap_or(Ident {
            name: String::new(),
            span,
        });
        let mut dims = Vec::new();
        let mut bounds = None;
        let mut value = None;
        for q in inner {
            match q.as_rule() {
                Rule::dims => {
                    for d in q.into_inner() {
                        let e = self.expr(d).0;
                        self.no_relations(&e, "a dimension");
                        dims.push(e);
                    }
                }
                Rule::bounds => {
                    let bspan = self.span(&q);
                    let mut rows = Vec::new();
                    for row in q.into_inner() {
                        let mut it = row.into_inner();
                        if let (Some(a), Some(b)) = (it.next(), it.next()) {
                            let lo = self.expr(a).0;
                            let hi = self.expr(b).0;
                            self.no_relations(&lo, "a bound");
                            self.no_relations(&hi, "a bound");
                            rows.push((lo, hi));
                        }
                    }
                    bounds = Some(Bounds { rows, span: bspan });
                }
                _ => {
                    let e = self.expr(q).0;
                    self.check_eq(&e, "a parameter's value");
                    value = Some(e);
                }
            }
        }
        let what = match ctx {
            Ctx::Iface(InterfaceKind::State) => "a state",
            Ctx::Iface(InterfaceKind::Input) => "an input",
            Ctx::Iface(InterfaceKind::Output) => "an output",
            Ctx::Iface(InterfaceKind::Parameter) => "a parameter",
            Ctx::Aux => "an auxiliary variable",
        };
        if let Some(b) = &bounds {
            if ty == ScalarType::Bool {
                self.diags.push(
                    Diagnostic::error(format!("BOOL `{}` cannot have bounds", name.name), b.span)
                        .with_label("bounds on a Boolean")
                        .with_secondary(name.span, format!("`{}` is declared BOOL", name.name))
                        .with_note(
                            "a BOOL is always 0 or 1: remove the bounds, or declare it REAL",
                        ),
                );
            } else if ctx == Ctx::Iface(InterfaceKind::Parameter) {
                self.diags.push(
                    Diagnostic::error(format!("parameter `{}` cannot have bounds", name.name), b.span)
                        .with_label("bounds on a parameter")
                        .with_note("a parameter takes a value: `REAL p = 2;`, or none for a symbolic parameter"),
                );
            }
        }
        if let Some(v) = &value {
            if ctx != Ctx::Iface(InterfaceKind::Parameter) {
                self.diags.push(
                    Diagnostic::error(
                        format!("`{}` is {what} and cannot be given a value", name.name),
                        v.span,
                    )
                    .with_label("only parameters take a value")
                    .with_note("declare constants in `PARAMETER { ... }` of the INTERFACE"),
                );
            }
        }
        DeclVar {
            name,
            dims,
            bounds,
            value,
            span,
        }
    }

    /// An `assign`, `assign_for`, `must_item` or `must_for` pair in section `kind`.
    pub fn stmt(&mut self, p: Pair<Rule>, kind: SectionKind) -> Stmt {
        let span = self.span(&p);
        match p.as_rule() {
            Rule::assign_for | Rule::must_for => {
                let mut var = None;
                let mut range = None;
                let mut body = Vec::new();
                for q in p.into_inner() {
                    match q.as_rule() {
                        Rule::for_head => {
                            let mut it = q.into_inner();
                            var = it.next().map(|v| self.ident(&v));
                            range = it.next().map(|r| self.arg(r).0);
                        }
                        Rule::kw_FOR => {}
                        _ => body.push(self.stmt(q, kind)),
                    }
                }
                let var = var.unwrap_or(Ident {
                    name: String::new(),
                    span,
                });
                let range = range.unwrap_or_else(|| placeholder(span));
                self.check_eq(&range, "a FOR range");
                Stmt::For(ForLoop {
                    var,
                    range,
                    body,
                    span,
                })
            }
            Rule::must_item => {
                let e = p
                    .into_inner()
                    .next()
                    .map(|q| self.expr(q).0)
                    .unwrap_or_else(|| placeholder(span));
                self.check_strict(&e);
                self.warn_precedence(&e);
                Stmt::Item(Item::Must(MustItem { expr: e, span }))
            }
            _ => {
                let mut lhs = None;
                let mut rhs = None;
                let mut legacy = None;
                for q in p.into_inner() {
                    match q.as_rule() {
                        Rule::lvalue => {
                            let lspan = self.span(&q);
                            let mut it = q.into_inner();
                            let name = it.next().map(|n| self.ident(&n)).unwrap_or(Ident {
                                name: String::new(),
                                span: lspan,
                            });
                            let indices = it.map(|a| self.arg(a).0).collect();
                            lhs = Some(LValue {
                                name,
                                indices,
                                span: lspan,
                            });
                        }
                        Rule::if_block => {
                            let e = self.if_block(q, true);
                            if kind != SectionKind::Da {
                                self.diags.push(
                                    Diagnostic::error(
                                        format!(
                                            "`{{ IF ... }}` is not allowed in {}",
                                            kind.keyword()
                                        ),
                                        e.span,
                                    )
                                    .with_label("IF-THEN-ELSE outside DA")
                                    .with_note("a conditional real value belongs in a DA section"),
                                );
                            }
                            rhs = Some(e);
                        }
                        Rule::legacy_bounds => {
                            let lb = self.legacy(q);
                            if kind != SectionKind::Ad {
                                self.diags.push(
                                    Diagnostic::error(
                                        format!(
                                            "a `[min, max, eps]` list is not allowed after a {} item",
                                            kind.keyword()
                                        ),
                                        lb.span,
                                    )
                                    .with_label("only AD items and DA's THEN/ELSE take this list"),
                                );
                            }
                            legacy = Some(lb);
                        }
                        _ => rhs = Some(self.expr(q).0),
                    }
                }
                let lhs = lhs.unwrap_or(LValue {
                    name: Ident {
                        name: String::new(),
                        span,
                    },
                    indices: Vec::new(),
                    span,
                });
                let rhs = rhs.unwrap_or_else(|| placeholder(span));
                if kind == SectionKind::Ad {
                    self.check_eq_ad(&rhs);
                } else {
                    self.check_eq(&rhs, &format!("a {} item", kind.keyword()));
                }
                self.warn_precedence(&rhs);
                Stmt::Item(Item::Assign(Assign {
                    lhs,
                    rhs,
                    legacy_bounds: legacy,
                    span,
                }))
            }
        }
    }

    fn legacy(&mut self, p: Pair<Rule>) -> LegacyBounds {
        let span = self.span(&p);
        let mut es: Vec<Expr> = p.into_inner().map(|q| self.expr(q).0).collect();
        for e in &es {
            self.no_relations(e, "a `[min, max, eps]` entry");
        }
        let eps = if es.len() > 2 { es.pop() } else { None };
        let max = es.pop().unwrap_or_else(|| placeholder(span));
        let min = es.pop().unwrap_or_else(|| placeholder(span));
        LegacyBounds {
            min,
            max,
            eps,
            span,
        }
    }

    fn if_block(&mut self, p: Pair<Rule>, top: bool) -> Expr {
        let span = self.span(&p);
        if !top {
            self.diags.push(
                Diagnostic::error("nested IF is not supported", span)
                    .with_label("an IF inside an IF")
                    .with_note("define the inner IF as its own AUX variable in DA and use that variable here"),
            );
            return placeholder(span);
        }
        let mut cond = None;
        let mut then = None;
        let mut then_bounds = None;
        let mut otherwise = None;
        let mut else_bounds = None;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::kw_IF | Rule::kw_THEN => {}
                Rule::legacy_bounds => then_bounds = Some(Box::new(self.legacy(q))),
                Rule::else_part => {
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::kw_ELSE => {}
                            Rule::legacy_bounds => else_bounds = Some(Box::new(self.legacy(r))),
                            Rule::if_block => otherwise = Some(Box::new(self.if_block(r, false))),
                            _ => otherwise = Some(Box::new(self.expr(r).0)),
                        }
                    }
                }
                Rule::if_block => then = Some(Box::new(self.if_block(q, false))),
                _ => {
                    let e = self.expr(q).0;
                    if cond.is_none() {
                        cond = Some(Box::new(e));
                    } else {
                        then = Some(Box::new(e));
                    }
                }
            }
        }
        Expr {
            kind: ExprKind::IfThenElse {
                cond: cond.unwrap_or_else(|| Box::new(placeholder(span))),
                then: then.unwrap_or_else(|| Box::new(placeholder(span))),
                then_bounds,
                otherwise,
                else_bounds,
            },
            span,
        }
    }

    /// An `arg` pair: an expression or a range.
    fn arg(&mut self, p: Pair<Rule>) -> Ex {
        let span = self.span(&p);
        let mut parts: Vec<Ex> = p.into_inner().map(|q| self.expr(q)).collect();
        match parts.len() {
            0 => (placeholder(span), 1),
            1 => parts.pop().unwrap_or((placeholder(span), 1)),
            _ => {
                let depth = parts.iter().map(|x| x.1).max().unwrap_or(0) + 1;
                let end = parts.pop().map(|x| Box::new(x.0));
                let step = if parts.len() > 1 {
                    parts.pop().map(|x| Box::new(x.0))
                } else {
                    None
                };
                let start = parts.pop().map(|x| Box::new(x.0));
                match (start, end) {
                    (Some(start), Some(end)) => {
                        self.node(ExprKind::Range { start, step, end }, span, depth)
                    }
                    _ => (placeholder(span), 1),
                }
            }
        }
    }

    fn node(&mut self, kind: ExprKind, span: Span, depth: usize) -> Ex {
        if depth > MAX_EXPR_DEPTH {
            if !self.too_deep {
                self.too_deep = true;
                self.diags.push(
                    Diagnostic::error(
                        format!("expression nested more than {MAX_EXPR_DEPTH} levels deep"),
                        span,
                    )
                    .with_label("too long or too deeply nested")
                    .with_note("split it with intermediate parameters or AUX variables"),
                );
            }
            return (placeholder(span), 1);
        }
        (Expr { kind, span }, depth)
    }

    /// Any expression-level pair.
    pub fn expr(&mut self, p: Pair<Rule>) -> Ex {
        let span = self.span(&p);
        match p.as_rule() {
            Rule::expr => self.operator_stack(p),
            Rule::number => {
                let text = p.as_str().to_string();
                let value: f64 = text.parse().unwrap_or(f64::NAN);
                if !value.is_finite() {
                    self.diags.push(
                        Diagnostic::error(format!("number `{text}` is out of range"), span)
                            .with_label("larger than the largest double"),
                    );
                }
                if text.contains("E-") {
                    let mant = text.split('E').next().unwrap_or("");
                    let exp = text.split("E-").nth(1).unwrap_or("");
                    self.diags.push(
                        Diagnostic::warning(
                            format!("HYSDEL 2.0.5 reads `{text}` as `{mant} - {exp}`; hysc reads the number {value}"),
                            span,
                        )
                        .with_label("the meaning differs between HYSDEL 2.0.5 and hysc")
                        .with_note(format!("write `{}` to read the same everywhere", text.replace('E', "e"))),
                    );
                }
                (
                    Expr {
                        kind: ExprKind::Number { value, text },
                        span,
                    },
                    1,
                )
            }
            Rule::bool_lit => (
                Expr {
                    kind: ExprKind::Bool(p.as_str().starts_with('T')),
                    span,
                },
                1,
            ),
            Rule::ident => (
                Expr {
                    kind: ExprKind::Name(self.ident(&p)),
                    span,
                },
                1,
            ),
            Rule::call if p.clone().into_inner().nth(1).is_none() => {
                let id = p.into_inner().next().map(|q| self.ident(&q));
                match id {
                    Some(id) => (
                        Expr {
                            kind: ExprKind::Name(id),
                            span,
                        },
                        1,
                    ),
                    None => (placeholder(span), 1),
                }
            }
            Rule::paren => {
                let inner = p.into_inner().next();
                let e = match inner {
                    Some(q) => self.expr(q),
                    None => (placeholder(span), 1),
                };
                self.node(ExprKind::Paren(Box::new(e.0)), span, e.1 + 1)
            }
            Rule::cast => {
                let mut ty = ScalarType::Real;
                let mut e = (placeholder(span), 1);
                for q in p.into_inner() {
                    if q.as_rule() == Rule::type_kw {
                        if q.as_str() == "BOOL" {
                            ty = ScalarType::Bool;
                        }
                    } else {
                        e = self.expr(q);
                    }
                }
                self.node(
                    ExprKind::Cast {
                        ty,
                        expr: Box::new(e.0),
                    },
                    span,
                    e.1 + 1,
                )
            }
            Rule::matrix => {
                let mut rows = Vec::new();
                let mut depth = 0;
                for row in p.into_inner() {
                    let mut r = Vec::new();
                    for q in row.into_inner() {
                        let e = self.expr(q);
                        depth = depth.max(e.1);
                        r.push(e.0);
                    }
                    rows.push(r);
                }
                self.node(ExprKind::Matrix(rows), span, depth + 1)
            }
            Rule::call => {
                let mut it = p.into_inner();
                let name = it.next().map(|n| self.ident(&n)).unwrap_or(Ident {
                    name: String::new(),
                    span,
                });
                let mut depth = 0;
                let mut args = Vec::new();
                for a in it {
                    let e = self.arg(a);
                    depth = depth.max(e.1);
                    args.push(e.0);
                }
                self.node(ExprKind::Call { name, args }, span, depth + 1)
            }
            Rule::arg => self.arg(p),
            _ => (placeholder(span), 1),
        }
    }

    /// An `expr` pair: `prefix* primary (infix prefix* primary)*` folded with an operator stack
    /// (shunting-yard) by the precedence table of language.md; no recursion along a chain.
    fn operator_stack(&mut self, p: Pair<Rule>) -> Ex {
        let span = self.span(&p);
        let mut operands: Vec<Ex> = Vec::new();
        // (operator, precedence, start of a prefix operator)
        let mut ops: Vec<(StackOp, u8, usize)> = Vec::new();
        let mut after_pow = false;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::prefix => {
                    let op = match q.as_str() {
                        "-" => UnaryOp::Neg,
                        "+" => UnaryOp::Plus,
                        _ => UnaryOp::Not,
                    };
                    let prec = match op {
                        _ if after_pow => PREC_AFTER_POW,
                        UnaryOp::Not => PREC_NOT,
                        _ => PREC_SIGN,
                    };
                    ops.push((StackOp::Prefix(op), prec, self.span(&q).start));
                }
                Rule::infix => {
                    let op = binary_op(q.as_str());
                    let prec = infix_prec(op);
                    while let Some(&(_, top, _)) = ops.last() {
                        if top < prec {
                            break;
                        }
                        self.reduce(&mut operands, &mut ops);
                    }
                    ops.push((StackOp::Infix(op), prec, 0));
                    after_pow = matches!(op, BinaryOp::Pow | BinaryOp::ElemPow);
                }
                _ => {
                    let e = self.expr(q);
                    operands.push(e);
                    after_pow = false;
                }
            }
        }
        while !ops.is_empty() {
            self.reduce(&mut operands, &mut ops);
        }
        match (operands.pop(), operands.is_empty()) {
            (Some(e), true) => e,
            _ => (placeholder(span), 1),
        }
    }

    fn reduce(&mut self, operands: &mut Vec<Ex>, ops: &mut Vec<(StackOp, u8, usize)>) {
        let Some((op, _, start)) = ops.pop() else {
            return;
        };
        match op {
            StackOp::Prefix(u) => {
                let Some(a) = operands.pop() else { return };
                let s = Span::new(start, a.0.span.end);
                let d = a.1 + 1;
                let e = self.node(
                    ExprKind::Unary {
                        op: u,
                        expr: Box::new(a.0),
                    },
                    s,
                    d,
                );
                operands.push(e);
            }
            StackOp::Infix(b) => {
                let (Some(rhs), Some(lhs)) = (operands.pop(), operands.pop()) else {
                    return;
                };
                let s = lhs.0.span.join(rhs.0.span);
                let d = lhs.1.max(rhs.1) + 1;
                let e = self.node(
                    ExprKind::Binary {
                        op: b,
                        lhs: Box::new(lhs.0),
                        rhs: Box::new(rhs.0),
                    },
                    s,
                    d,
                );
                operands.push(e);
            }
        }
    }

    /// Relations (and logic) are not allowed in dimensions, bounds, legacy lists.
    fn no_relations(&mut self, e: &Expr, what: &str) {
        let mut found = None;
        e.walk(&mut |x| {
            if found.is_none() {
                if let ExprKind::Binary { op, .. } = &x.kind {
                    if is_relational(*op) {
                        found = Some(x.span);
                    }
                }
            }
        });
        if let Some(s) = found {
            self.diags.push(
                Diagnostic::error(format!("a comparison cannot stand in {what}"), s)
                    .with_label("expected a number or a constant expression"),
            );
        }
    }

    /// Spans of every `op` operator of kind `which` in `e`.
    fn op_spans(&self, e: &Expr, which: &[BinaryOp]) -> Vec<(BinaryOp, Span)> {
        let src = self.src;
        let mut out = Vec::new();
        e.walk(&mut |x| {
            if let ExprKind::Binary { op, lhs, rhs } = &x.kind {
                if which.contains(op) {
                    out.push((*op, op_span(src, lhs, rhs, op.symbol())));
                }
            }
        });
        out
    }

    fn check_eq(&mut self, e: &Expr, where_: &str) {
        for (_, s) in self.op_spans(e, &[BinaryOp::Eq]) {
            self.diags.push(
                Diagnostic::error(format!("`==` is not allowed in {where_}"), s)
                    .with_label("`==` stands only in MUST items")
                    .with_note(
                        "a MUST item `f == g;` states an equality; for Booleans write `<->`",
                    ),
            );
        }
    }

    fn check_eq_ad(&mut self, e: &Expr) {
        for (_, s) in self.op_spans(e, &[BinaryOp::Eq]) {
            self.diags.push(
                Diagnostic::error("`==` is not allowed in AD", s)
                    .with_label("an AD condition is `f <= g`, `f >= g`, `f < g` or `f > g`")
                    .with_note("an equality belongs in MUST (`f == g;`)"),
            );
        }
    }

    fn check_strict(&mut self, e: &Expr) {
        for (op, s) in self.op_spans(e, &[BinaryOp::Lt, BinaryOp::Gt]) {
            let (t, better) = if op == BinaryOp::Lt {
                ("<", "<=")
            } else {
                (">", ">=")
            };
            self.diags.push(
                Diagnostic::error(
                    format!("a strict inequality `{t}` cannot be a MUST constraint"),
                    s,
                )
                .with_label(format!("write `{better}`"))
                .with_note(
                    "the set `f < g` is not closed, so an optimiser cannot respect it exactly",
                ),
            );
        }
    }

    /// Warns where `|` and `->`/`<-`/`<->` are mixed without parentheses.
    fn warn_precedence(&mut self, e: &Expr) {
        let mut hits: Vec<Span> = Vec::new();
        let mut readings: Vec<String> = Vec::new();
        walk_with_parent(e, None, &mut |x, parent_is_or| {
            if parent_is_or {
                return;
            }
            if let ExprKind::Binary {
                op: BinaryOp::Or, ..
            } = &x.kind
            {
                if or_chain_has_implication(x) {
                    hits.push(x.span);
                    readings.push(parenthesise_implications(x).to_string());
                }
            }
        });
        for (s, r) in hits.into_iter().zip(readings) {
            self.diags.push(
                Diagnostic::warning(
                    format!("`|` binds weaker than `->` here: this reads as `{r}`"),
                    s,
                )
                .with_label("`|` and an implication mixed without parentheses")
                .with_note(
                    "HYSDEL 2 gives `|` the lowest precedence, unlike textbook logic; \
                         add parentheses to say which reading you mean",
                ),
            );
        }
    }
}

/// An operator waiting on the builder's stack.
#[derive(Clone, Copy)]
enum StackOp {
    Prefix(UnaryOp),
    Infix(BinaryOp),
}

const PREC_NOT: u8 = 4;
const PREC_SIGN: u8 = 8;
const PREC_AFTER_POW: u8 = 10;

/// Binding strength of an infix operator (higher binds tighter), as language.md orders them.
fn infix_prec(op: BinaryOp) -> u8 {
    match op {
        BinaryOp::Or => 1,
        BinaryOp::Implies | BinaryOp::ImpliedBy | BinaryOp::Iff => 2,
        BinaryOp::And => 3,
        BinaryOp::Le | BinaryOp::Ge | BinaryOp::Lt | BinaryOp::Gt | BinaryOp::Eq => 5,
        BinaryOp::Add | BinaryOp::Sub => 6,
        BinaryOp::Mul | BinaryOp::Div | BinaryOp::ElemMul | BinaryOp::ElemDiv => 7,
        BinaryOp::Pow | BinaryOp::ElemPow => 9,
    }
}

fn or_chain_has_implication(e: &Expr) -> bool {
    let mut cur = e;
    loop {
        match &cur.kind {
            ExprKind::Binary {
                op: BinaryOp::Or,
                lhs,
                rhs,
            } => {
                if is_implication(&rhs.kind) {
                    return true;
                }
                cur = lhs;
            }
            k => return is_implication(k),
        }
    }
}

fn is_implication(k: &ExprKind) -> bool {
    matches!(
        k,
        ExprKind::Binary {
            op: BinaryOp::Implies | BinaryOp::ImpliedBy | BinaryOp::Iff,
            ..
        }
    )
}

fn parenthesise_implications(e: &Expr) -> Expr {
    match &e.kind {
        ExprKind::Binary {
            op: BinaryOp::Or,
            lhs,
            rhs,
        } => {
            let wrap = |x: &Expr| -> Expr {
                if is_implication(&x.kind) {
                    Expr {
                        kind: ExprKind::Paren(Box::new(x.clone())),
                        span: x.span,
                    }
                } else {
                    parenthesise_implications(x)
                }
            };
            Expr {
                kind: ExprKind::Binary {
                    op: BinaryOp::Or,
                    lhs: Box::new(wrap(lhs)),
                    rhs: Box::new(wrap(rhs)),
                },
                span: e.span,
            }
        }
        _ => e.clone(),
    }
}

/// A stand-in expression where the input was broken (only ever inside a result with errors).
fn placeholder(span: Span) -> Expr {
    Expr {
        kind: ExprKind::Number {
            value: 0.0,
            text: "0".into(),
        },
        span,
    }
}

fn is_relational(op: BinaryOp) -> bool {
    matches!(
        op,
        BinaryOp::Le | BinaryOp::Ge | BinaryOp::Lt | BinaryOp::Gt | BinaryOp::Eq
    )
}

/// Where the operator between `lhs` and `rhs` stands (the whole expression if not found).
fn op_span(src: &str, lhs: &Expr, rhs: &Expr, op: &str) -> Span {
    let (a, b) = (lhs.span.end, rhs.span.start.max(lhs.span.end));
    match src.get(a..b).and_then(|t| t.find(op)) {
        Some(k) => Span::new(a + k, a + k + op.len()),
        None => lhs.span.join(rhs.span),
    }
}

pub(crate) fn binary_op(s: &str) -> BinaryOp {
    match s {
        "+" => BinaryOp::Add,
        "-" => BinaryOp::Sub,
        "*" => BinaryOp::Mul,
        "/" => BinaryOp::Div,
        "^" => BinaryOp::Pow,
        ".*" => BinaryOp::ElemMul,
        "./" => BinaryOp::ElemDiv,
        ".^" => BinaryOp::ElemPow,
        "<=" => BinaryOp::Le,
        ">=" => BinaryOp::Ge,
        "<" => BinaryOp::Lt,
        ">" => BinaryOp::Gt,
        "==" => BinaryOp::Eq,
        "&" | "&&" => BinaryOp::And,
        "|" | "||" => BinaryOp::Or,
        "->" => BinaryOp::Implies,
        "<-" => BinaryOp::ImpliedBy,
        _ => BinaryOp::Iff,
    }
}
