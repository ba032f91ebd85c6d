//! The reader: tokens to a `Miqp`, with every error located.

use super::lex::{err, sec_name, tokenize, Lexeme, Sec, Tok};
use super::write::num;
use super::{LpError, LpProblem, Miqp};
use dsl::ast::Span;
use std::collections::HashMap;

/// Numbers of at least this magnitude in bounds and right-hand sides are infinite.
const INF_THRESHOLD: f64 = 1e20;

struct Parser {
    toks: Vec<Lexeme>,
    pos: usize,
    last_line: usize,
    /// An empty span at the end of the last line (errors at the end of the file).
    eof: Span,
    vars: Vec<String>,
    index: HashMap<String, usize>,
}

#[derive(Default)]
struct Expr {
    lin: Vec<(usize, f64)>,
    quad: Vec<(usize, usize, f64)>,
    constant: f64,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.tok)
    }
    fn peek2(&self) -> Option<&Tok> {
        self.toks.get(self.pos + 1).map(|t| &t.tok)
    }
    /// The line and span of the token at `pos` (the end of the file past the last token).
    fn loc_at(&self, pos: usize) -> (usize, Span) {
        self.toks
            .get(pos)
            .map(|t| (t.line, t.span))
            .unwrap_or((self.last_line, self.eof))
    }
    /// The line and span of the next token.
    fn loc(&self) -> (usize, Span) {
        self.loc_at(self.pos)
    }
    /// The line of the next token and the span from the token at `start` to the last consumed.
    fn loc_since(&self, start: usize) -> (usize, Span) {
        let (line, first) = self.loc_at(start);
        let last = self.loc_at(self.pos.saturating_sub(1).max(start)).1;
        (line, first.join(last))
    }
    /// An error at `(line, span)`.
    fn err_at(loc: (usize, Span), message: impl Into<String>) -> LpError {
        err(loc.0, loc.1, message)
    }
    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.pos).map(|t| t.tok.clone());
        if t.is_some() {
            self.pos += 1;
        }
        t
    }
    fn at_section(&self) -> bool {
        matches!(self.peek(), None | Some(Tok::Section(_)))
    }
    fn var(&mut self, name: &str) -> usize {
        if let Some(&j) = self.index.get(name) {
            return j;
        }
        self.vars.push(name.to_string());
        self.index.insert(name.to_string(), self.vars.len() - 1);
        self.vars.len() - 1
    }
    fn describe(t: Option<&Tok>) -> String {
        match t {
            None => "end of file".into(),
            Some(Tok::Num(v)) => format!("number {v}"),
            Some(Tok::Name(s)) => format!("'{s}'"),
            Some(Tok::Op(o)) => format!("'{o}'"),
            Some(Tok::Section(s)) => format!("section '{}'", sec_name(*s)),
        }
    }
    fn expected(&self, what: &str) -> LpError {
        Self::err_at(
            self.loc(),
            format!("expected {what}, found {}", Self::describe(self.peek())),
        )
    }

    /// Optional `name :` label.
    fn label(&mut self) -> Option<String> {
        if let (Some(Tok::Name(n)), Some(Tok::Op(":"))) = (self.peek(), self.peek2()) {
            let n = n.clone();
            self.pos += 2;
            Some(n)
        } else {
            None
        }
    }

    /// A signed number (also `inf`, `infinity`) with its location (sign included).
    fn value_at(&mut self) -> Result<(f64, (usize, Span)), LpError> {
        let start = self.pos;
        let v = self.value()?;
        Ok((v, self.loc_since(start)))
    }

    /// A signed number (also `inf`, `infinity`).
    fn value(&mut self) -> Result<f64, LpError> {
        let mut sign = 1.0;
        while let Some(Tok::Op(o)) = self.peek() {
            match *o {
                "+" => {}
                "-" => sign = -sign,
                _ => break,
            }
            self.pos += 1;
        }
        match self.peek().cloned() {
            Some(Tok::Num(v)) => {
                self.pos += 1;
                // 1e20 and beyond mean infinity, as CPLEX, Gurobi, SCIP and HiGHS read it
                // (measured: each stores `y <= 1e20` as its infinity)
                Ok(if v >= INF_THRESHOLD {
                    sign * f64::INFINITY
                } else {
                    sign * v
                })
            }
            Some(Tok::Name(s)) if is_inf(&s) => {
                self.pos += 1;
                Ok(sign * f64::INFINITY)
            }
            _ => Err(self.expected("a number")),
        }
    }

    /// A run of `+` and `-` before a term: its sign, and whether there was any.
    fn signs(&mut self) -> (f64, bool) {
        let mut sign = 1.0;
        let mut had_sign = false;
        while let Some(Tok::Op(o)) = self.peek() {
            match *o {
                "+" => {}
                "-" => sign = -sign,
                _ => break,
            }
            had_sign = true;
            self.pos += 1;
        }
        (sign, had_sign)
    }

    /// A linear (+ bracketed quadratic in the objective) expression, stopping before a
    /// relation, a section or (for rows) the next row label.
    fn expr(&mut self, allow_quad: bool) -> Result<Expr, LpError> {
        let mut e = Expr::default();
        let mut first = true;
        loop {
            if self.at_section() {
                break;
            }
            if let Some(Tok::Op(o)) = self.peek() {
                if matches!(*o, "<=" | ">=" | "=") {
                    break;
                }
            }
            if !first
                && matches!(
                    (self.peek(), self.peek2()),
                    (Some(Tok::Name(_)), Some(Tok::Op(":")))
                )
            {
                break;
            }
            let (sign, had_sign) = self.signs();
            if !first && !had_sign {
                return Err(self.expected("'+', '-' or a relation"));
            }
            first = false;
            match self.peek().cloned() {
                Some(Tok::Num(v)) => {
                    let at = self.loc();
                    self.pos += 1;
                    match self.peek().cloned() {
                        Some(Tok::Name(s)) if !is_inf(&s) => {
                            if !v.is_finite() {
                                return Err(Self::err_at(
                                    at,
                                    format!("the coefficient of '{s}' is not a finite number"),
                                ));
                            }
                            self.pos += 1;
                            let j = self.var(&s);
                            e.lin.push((j, sign * v));
                        }
                        Some(Tok::Op("[")) if allow_quad => {
                            if !v.is_finite() {
                                return Err(Self::err_at(
                                    at,
                                    "the factor of the quadratic part is not a finite number",
                                ));
                            }
                            self.pos += 1;
                            self.quad(&mut e, sign * v)?;
                        }
                        _ => {
                            if !v.is_finite() {
                                return Err(Self::err_at(
                                    at,
                                    "the constant term is not a finite number",
                                ));
                            }
                            e.constant += sign * v
                        }
                    }
                }
                Some(Tok::Name(s)) if !is_inf(&s) => {
                    self.pos += 1;
                    let j = self.var(&s);
                    e.lin.push((j, sign));
                }
                Some(Tok::Op("[")) => {
                    if !allow_quad {
                        return Err(Self::err_at(
                            self.loc(),
                            "quadratic rows are not supported (only a quadratic objective)",
                        ));
                    }
                    self.pos += 1;
                    self.quad(&mut e, sign)?;
                }
                _ => return Err(self.expected("a term (number or variable)")),
            }
        }
        Ok(e)
    }

    /// Inside `[ ... ]` (the `[` consumed), then an optional `/ 2`.
    fn quad(&mut self, e: &mut Expr, outer: f64) -> Result<(), LpError> {
        let mut terms: Vec<(usize, usize, f64)> = Vec::new();
        let mut first = true;
        loop {
            if let Some(Tok::Op("]")) = self.peek() {
                self.pos += 1;
                break;
            }
            if self.peek().is_none() || self.at_section() {
                return Err(self.expected("']' closing the quadratic part"));
            }
            let (sign, had_sign) = self.signs();
            if !first && !had_sign {
                return Err(self.expected("'+', '-' or ']'"));
            }
            first = false;
            let mut coef = sign;
            if let Some(Tok::Num(v)) = self.peek() {
                if !v.is_finite() {
                    return Err(Self::err_at(
                        self.loc(),
                        "the coefficient of a quadratic term is not a finite number",
                    ));
                }
                coef *= *v;
                self.pos += 1;
            }
            let a = match self.next() {
                Some(Tok::Name(s)) if !is_inf(&s) => self.var(&s),
                _ => {
                    self.pos -= 1;
                    return Err(self.expected("a variable in the quadratic part"));
                }
            };
            match self.next() {
                Some(Tok::Op("^")) => match self.next() {
                    Some(Tok::Num(2.0)) => terms.push((a, a, coef)),
                    _ => {
                        self.pos -= 1;
                        return Err(self.expected("exponent 2 after '^'"));
                    }
                },
                Some(Tok::Op("*")) => match self.next() {
                    Some(Tok::Name(s)) if !is_inf(&s) => {
                        let b = self.var(&s);
                        terms.push((a, b, coef));
                    }
                    _ => {
                        self.pos -= 1;
                        return Err(self.expected("a variable after '*'"));
                    }
                },
                _ => {
                    self.pos -= 1;
                    return Err(self.expected("'^ 2' or '* variable' in the quadratic part"));
                }
            }
        }
        let mut scale = outer;
        if let Some(Tok::Op("/")) = self.peek() {
            self.pos += 1;
            match self.next() {
                Some(Tok::Num(v)) if v != 0.0 && v.is_finite() => scale /= v,
                _ => {
                    self.pos -= 1;
                    return Err(self.expected("a nonzero number after '/'"));
                }
            }
        }
        for (a, b, c) in terms {
            e.quad.push((a, b, c * scale));
        }
        Ok(())
    }
}

fn is_inf(s: &str) -> bool {
    matches!(s.to_ascii_lowercase().as_str(), "inf" | "infinity")
}

/// A row as read: name, linear terms and its range.
struct RowIn {
    name: String,
    lin: Vec<(usize, f64)>,
    lo: f64,
    hi: f64,
}

/// What the sections after the objective read: rows, bounds by variable, and the binaries and
/// general integers with where they were declared.
#[derive(Default)]
struct Body {
    rows: Vec<RowIn>,
    lbs: HashMap<usize, f64>,
    ubs: HashMap<usize, f64>,
    binaries: Vec<(usize, (usize, Span))>,
    generals: Vec<(usize, (usize, Span))>,
}

impl Body {
    /// The bound `x_j rel v` (`rel` as seen from the variable: `<=`, `>=` or `=`).
    fn set_bound(&mut self, j: usize, rel: &str, v: f64) {
        if rel != ">=" {
            self.ubs.insert(j, v);
        }
        if rel != "<=" {
            self.lbs.insert(j, v);
        }
    }
}

/// Read an LP file (see the module documentation for the accepted syntax).
pub fn read_lp(text: &str) -> Result<LpProblem, LpError> {
    let toks = tokenize(text)?;
    let last_line = text.lines().count().max(1);
    // the end of the last line, without its line break
    let body = text.strip_suffix('\n').unwrap_or(text);
    let end = body.strip_suffix('\r').unwrap_or(body).len();
    let mut ps = Parser {
        toks,
        pos: 0,
        last_line,
        eof: Span::new(end, end),
        vars: Vec::new(),
        index: HashMap::new(),
    };
    let maximize = match ps.next() {
        Some(Tok::Section(Sec::Min)) => false,
        Some(Tok::Section(Sec::Max)) => true,
        _ => {
            ps.pos = ps.pos.saturating_sub(1);
            return Err(ps.expected("'Minimize' or 'Maximize' at the start"));
        }
    };
    let objective_name = ps.label().unwrap_or_else(|| "obj".to_string());
    let mut obj = ps.expr(true)?;
    if !ps.at_section() {
        return Err(ps.expected("a section after the objective ('Subject To')"));
    }
    let mut body = Body::default();
    let mut seen_end = false;
    while let Some(t) = ps.next() {
        let sec = match t {
            Tok::Section(s) => s,
            _ => expect_section(&mut ps)?,
        };
        match sec {
            Sec::Min | Sec::Max => {
                return Err(Parser::err_at(
                    ps.loc_at(ps.pos - 1),
                    "a second objective section",
                ));
            }
            Sec::End => {
                // everything after End is ignored, as CPLEX does
                seen_end = true;
                break;
            }
            Sec::SubjectTo => {
                while !ps.at_section() {
                    let row = ps.row(body.rows.len())?;
                    body.rows.push(row);
                }
            }
            Sec::Bounds => {
                while !ps.at_section() {
                    ps.bound(&mut body)?;
                }
            }
            Sec::Binaries | Sec::Generals => {
                while !ps.at_section() {
                    let line = ps.loc();
                    match ps.next() {
                        Some(Tok::Name(s)) => {
                            let j = ps.var(&s);
                            if sec == Sec::Binaries {
                                body.binaries.push((j, line));
                            } else {
                                body.generals.push((j, line));
                            }
                        }
                        _ => {
                            ps.pos -= 1;
                            return Err(ps.expected("a variable name"));
                        }
                    }
                }
            }
        }
    }
    if !seen_end {
        // CPLEX requires End; accept a missing End at end of file only if nothing is left
        if ps.peek().is_some() {
            return Err(ps.expected("'End'"));
        }
    }
    fold_constant(&mut ps, &mut obj, &mut body);
    let miqp = assemble(&ps.vars, &obj, body, maximize)?;
    Ok(LpProblem {
        miqp,
        maximize,
        objective_name,
    })
}

impl Parser {
    /// One row of `Subject To` (`rows_before` rows read so far, for the default name `R<n>`).
    fn row(&mut self, rows_before: usize) -> Result<RowIn, LpError> {
        let name = self
            .label()
            .unwrap_or_else(|| format!("R{}", rows_before + 1));
        let e = self.expr(false)?;
        let rel = match self.next() {
            Some(Tok::Op(o)) if matches!(o, "<=" | ">=" | "=") => o,
            _ => {
                self.pos -= 1;
                return Err(self.expected("a relation ('<=', '>=' or '=') in a row"));
            }
        };
        let (value, at) = self.value_at()?;
        // The 1e20 convention applies to the right-hand side the row ends up with, so that a
        // constant moved across (`1e92 - x = 1`) reads as the written row (`- x = -1e92`) does.
        let rhs = value - e.constant;
        let rhs = if rhs.is_finite() && rhs.abs() >= INF_THRESHOLD {
            rhs.signum() * f64::INFINITY
        } else {
            rhs
        };
        // a row without variables (`ZBESTROW: <= 0` in MIPLIB's p0033 as SCIP writes it) is
        // kept: CPLEX, Gurobi, SCIP and HiGHS read it, and presolve checks its bounds
        let impossible = match rel {
            "<=" => rhs == f64::NEG_INFINITY,
            ">=" => rhs == f64::INFINITY,
            _ => rhs.is_infinite(),
        };
        if impossible {
            return Err(Parser::err_at(
                at,
                format!(
                    "row '{name}' has the right-hand side {rhs} with '{rel}', which no value satisfies"
                ),
            ));
        }
        let (lo, hi) = match rel {
            "<=" => (f64::NEG_INFINITY, rhs),
            ">=" => (rhs, f64::INFINITY),
            _ => (rhs, rhs),
        };
        Ok(RowIn {
            name,
            lin: e.lin,
            lo,
            hi,
        })
    }

    /// One bound of `Bounds`: `x free`, `x rel v` or `v rel x [rel w]`.
    fn bound(&mut self, body: &mut Body) -> Result<(), LpError> {
        match self.peek().cloned() {
            Some(Tok::Name(s)) if !is_inf(&s) => {
                self.pos += 1;
                self.bound_of_name(&s, body)
            }
            Some(Tok::Num(_)) | Some(Tok::Op("-")) | Some(Tok::Op("+")) | Some(Tok::Name(_)) => {
                self.bound_from_value(body)
            }
            _ => Err(self.expected("a bound ('x >= 0', '-1 <= x <= 1', 'x free')")),
        }
    }

    /// `x free` or `x rel v`, the name `s` read.
    fn bound_of_name(&mut self, s: &str, body: &mut Body) -> Result<(), LpError> {
        let j = self.var(s);
        if let Some(Tok::Name(f)) = self.peek() {
            if f.eq_ignore_ascii_case("free") {
                self.pos += 1;
                body.lbs.insert(j, f64::NEG_INFINITY);
                body.ubs.insert(j, f64::INFINITY);
                return Ok(());
            }
        }
        let rel = match self.next() {
            Some(Tok::Op(o)) if matches!(o, "<=" | ">=" | "=") => o,
            _ => {
                self.pos -= 1;
                return Err(self.expected(&format!(
                    "'free', '<=', '>=' or '=' after bound variable '{s}'"
                )));
            }
        };
        let (v, at) = self.value_at()?;
        check_bound(s, rel, v, at)?;
        body.set_bound(j, rel, v);
        Ok(())
    }

    /// `v rel x [rel w]`.
    fn bound_from_value(&mut self, body: &mut Body) -> Result<(), LpError> {
        let (v, at) = self.value_at()?;
        let rel = match self.next() {
            Some(Tok::Op(o)) if matches!(o, "<=" | ">=" | "=") => o,
            _ => {
                self.pos -= 1;
                return Err(self.expected("'<=', '>=' or '=' in a bound"));
            }
        };
        // `v <= x` is `x >= v`
        let flipped = match rel {
            "<=" => ">=",
            ">=" => "<=",
            _ => "=",
        };
        let j = match self.next() {
            Some(Tok::Name(s)) if !is_inf(&s) => {
                check_bound(&s, flipped, v, at)?;
                self.var(&s)
            }
            _ => {
                self.pos -= 1;
                return Err(self.expected("a variable in a bound"));
            }
        };
        body.set_bound(j, flipped, v);
        if let Some(Tok::Op(o)) = self.peek().cloned() {
            if matches!(o, "<=" | ">=") {
                self.pos += 1;
                let (w, at) = self.value_at()?;
                check_bound(&self.vars[j], o, w, at)?;
                if o == "<=" {
                    body.ubs.insert(j, w);
                } else {
                    body.lbs.insert(j, w);
                }
            }
        }
        Ok(())
    }
}

/// Gurobi writes the objective constant as `c Constant` with a bound `Constant = 1`: fold such
/// a variable (fixed at 1, linear in the objective only) into the constant.
fn fold_constant(ps: &mut Parser, obj: &mut Expr, body: &mut Body) {
    let Some(&c) = ps.index.get("Constant") else {
        return;
    };
    let fixed1 = body.lbs.get(&c) == Some(&1.0) && body.ubs.get(&c) == Some(&1.0);
    let in_rows = body.rows.iter().any(|r| r.lin.iter().any(|e| e.0 == c));
    let in_quad = obj.quad.iter().any(|e| e.0 == c || e.1 == c);
    let integer = body.binaries.iter().chain(&body.generals).any(|e| e.0 == c);
    if !fixed1 || in_rows || in_quad || integer {
        return;
    }
    let remap = |j: usize| if j > c { j - 1 } else { j };
    let folded: f64 = obj.lin.iter().filter(|e| e.0 == c).map(|e| e.1).sum();
    obj.constant += folded;
    obj.lin.retain(|e| e.0 != c);
    ps.vars.remove(c);
    let shift = |m: &mut HashMap<usize, f64>| {
        *m = std::mem::take(m)
            .into_iter()
            .filter(|e| e.0 != c)
            .map(|(j, v)| (remap(j), v))
            .collect();
    };
    shift(&mut body.lbs);
    shift(&mut body.ubs);
    for e in obj.lin.iter_mut() {
        e.0 = remap(e.0);
    }
    for e in obj.quad.iter_mut() {
        e.0 = remap(e.0);
        e.1 = remap(e.1);
    }
    for r in body.rows.iter_mut() {
        for e in r.lin.iter_mut() {
            e.0 = remap(e.0);
        }
    }
    for e in body.binaries.iter_mut().chain(body.generals.iter_mut()) {
        e.0 = remap(e.0);
    }
}

/// The MIQP of the variables `vars`, objective `obj` and `body` (minimised: a maximised
/// objective is negated); general integers must have binary bounds.
fn assemble(vars: &[String], obj: &Expr, body: Body, maximize: bool) -> Result<Miqp, LpError> {
    let Body {
        rows,
        lbs,
        ubs,
        binaries,
        generals,
    } = body;
    let mut p = Miqp::new("lp");
    for (j, name) in vars.iter().enumerate() {
        let lb = lbs.get(&j).copied().unwrap_or(0.0);
        let ub = ubs.get(&j).copied().unwrap_or(f64::INFINITY);
        p.add_var(name.clone(), lb, ub);
    }
    for &(j, _) in &binaries {
        let v = &mut p.vars[j];
        v.binary = true;
        v.lb = lbs.get(&j).copied().unwrap_or(0.0).max(0.0);
        v.ub = ubs.get(&j).copied().unwrap_or(1.0).min(1.0);
    }
    for &(j, line) in &generals {
        let v = &mut p.vars[j];
        if v.binary {
            continue;
        }
        let (lb, ub) = (v.lb, v.ub);
        let lo_int = lb.ceil();
        let hi_int = ub.floor();
        if lo_int >= 0.0 && hi_int <= 1.0 {
            v.binary = true;
            v.lb = lb.max(0.0);
            v.ub = ub.min(1.0);
        } else {
            return Err(Parser::err_at(
                line,
                format!(
                    "general integer variable '{}' with bounds [{}, {}] is not supported (only binaries: give it bounds within [0, 1])",
                    vars[j],
                    num(lb),
                    num(ub)
                ),
            ));
        }
    }
    let sign = if maximize { -1.0 } else { 1.0 };
    for &(j, v) in &obj.lin {
        p.q[j] += sign * v;
    }
    for &(a, b, v) in &obj.quad {
        // the term v x_a x_b (v x_a^2) is 1/2 x'Px with P_aa = 2v, P_ab = P_ba = v
        if a == b {
            p.add_quadratic(a, a, sign * 2.0 * v);
        } else {
            p.add_quadratic(a, b, sign * v);
        }
    }
    p.quad.retain(|_, v| *v != 0.0);
    p.c = sign * obj.constant;
    for r in rows {
        p.add_row(r.name, r.lin, r.lo, r.hi);
    }
    Ok(p)
}

/// A bound `name rel v` (`rel` as seen from the variable) that no value satisfies: a lower bound
/// of +inf or an upper bound of -inf.
fn check_bound(name: &str, rel: &str, v: f64, at: (usize, Span)) -> Result<(), LpError> {
    let what = match rel {
        "<=" if v == f64::NEG_INFINITY => format!("the upper bound of '{name}' is {v}"),
        ">=" if v == f64::INFINITY => format!("the lower bound of '{name}' is {v}"),
        "=" if v.is_infinite() => format!("'{name}' is fixed at {v}"),
        _ => return Ok(()),
    };
    Err(Parser::err_at(
        at,
        format!("{what}, which no value satisfies"),
    ))
}

fn expect_section(ps: &mut Parser) -> Result<Sec, LpError> {
    ps.pos -= 1;
    Err(ps.expected("a section keyword"))
}
