//! The CPLEX LP file format: write any `Miqp`, read LP files back.
//!
//! Written files use only what CPLEX, Gurobi, SCIP and HiGHS all read: `Minimize` with the
//! quadratic part as `[ ... ] / 2` and the constant as `c Constant` with the bound
//! `Constant = 1` (Gurobi's own form: Gurobi drops a bare constant; the reader folds such a
//! variable back into the constant), `Subject To` with one-sided rows (a
//! two-sided row becomes `NAME_lo` and `NAME_hi`), `Bounds`, `Binaries` (a binary with bounds
//! other than [0, 1] is written as a bounded `Generals` entry), `End`. Names are sanitized to
//! letters, digits, `_` and `.` (not starting with a digit, `.`, or an exponent-like `e`), and
//! made unique. Numbers are written in the shortest form that reads back to the same `f64`.
//!
//! The reader accepts the syntax CPLEX, Gurobi, SCIP and HiGHS write: `\` comments;
//! `Minimize`/`Maximize` (`min`, `max`, `minimise`, `minimum`, ...) with an optional objective
//! name; `Subject To` (`st`, `s.t.`, `such that`); `Bounds`; `Binaries`/`Binary`/`Bin`;
//! `Generals`/`General`/`Gen`/`Integers` (accepted only when the bounds make the variable binary);
//! `End`. Expressions may span lines; the objective may hold `[ ... ] / 2` (`x ^2`, `x ^ 2`,
//! `x * y`; without `/ 2` the bracket is the plain quadratic) and a constant; rows use `<=`,
//! `=<`, `<`, `>=`, `=>`, `>`, `=`; bounds like `-2 <= x <= 2`, `x >= 0`, `x free`, `x = 3`,
//! with `-inf`, `+inf`, `infinity`. Names may hold brackets as Gurobi writes them (`x[0]`,
//! `p[0,1]`): a `[` opens a quadratic part only where a name cannot continue, and a `]` belongs
//! to a name only when it closes a `[` of that name. Variables without bounds are in `[0, +inf)`.
//! Sections of other kinds (`semi`, `sos`, `pwl`, ...) are refused with their location when
//! they have entries; empty ones, as HiGHS writes, are skipped. A malformed
//! file gives an `LpError` with the line number, the byte span of the offending token and what
//! was expected; [`LpError::render`] shows it like a `.hys` diagnostic. Numbers that overflow to
//! infinity are accepted only where CPLEX reads infinity (right-hand sides and bounds, in the
//! direction that leaves the row or variable satisfiable); an infinite coefficient or constant is
//! a located error.
use super::Miqp;
use dsl::ast::Span;
use dsl::diagnostic::Diagnostic;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::{self, Write as _};

/// A located LP-file syntax error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LpError {
    /// 1-based line number.
    pub line: usize,
    /// Byte span in the file's text: the offending token, or the end of the last line when the
    /// file ended too early.
    pub span: Span,
    /// What was wrong or expected.
    pub message: String,
}

impl LpError {
    /// The error as a diagnostic at [`LpError::span`].
    pub fn diagnostic(&self) -> Diagnostic {
        Diagnostic::error(self.message.clone(), self.span)
    }

    /// The error rendered by [`dsl::diagnostic::render`] against the file's text `source`
    /// (named `file` in the location line), as `hysc` prints `.hys` diagnostics.
    pub fn render(&self, file: &str, source: &str, color: bool) -> String {
        dsl::diagnostic::render(&[self.diagnostic()], file, source, color)
    }
}

impl fmt::Display for LpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

impl std::error::Error for LpError {}

/// A problem read from an LP file.
#[derive(Debug, Clone)]
pub struct LpProblem {
    /// The problem as a minimization (a `Maximize` objective is negated).
    pub miqp: Miqp,
    /// The file's objective sense was `Maximize`.
    pub maximize: bool,
    /// The objective's name (`obj` when absent).
    pub objective_name: String,
}

impl LpProblem {
    /// The objective in the file's own sense, from the value of the minimization.
    pub fn file_objective(&self, min_value: f64) -> f64 {
        if self.maximize {
            -min_value
        } else {
            min_value
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Writer

const KEYWORDS: &[&str] = &[
    "st",
    "s.t.",
    "st.",
    "subject",
    "such",
    "to",
    "that",
    "bounds",
    "bound",
    "min",
    "max",
    "minimize",
    "maximize",
    "minimise",
    "maximise",
    "minimum",
    "maximum",
    "binary",
    "binaries",
    "bin",
    "general",
    "generals",
    "gen",
    "integers",
    "integer",
    "end",
    "free",
    "inf",
    "infinity",
    "semi",
    "semis",
    "semi-continuous",
    "sos",
    // sections the reader refuses by name (see `section_keyword`)
    "sos1",
    "sos2",
    "pwl",
    "lazy",
    "user",
];

/// A name every LP reader accepts, unique among `used`.
fn sanitize(raw: &str, fallback: &str, used: &mut HashSet<String>) -> String {
    let mut s: String = raw
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    while s.ends_with('_') && s.len() > 1 && raw.ends_with(']') {
        s.pop();
    }
    if s.is_empty() {
        s = fallback.to_string();
    }
    let first = s.chars().next().unwrap_or('_');
    let exp_like = {
        let mut it = s.chars();
        matches!(it.next(), Some('e') | Some('E'))
            && matches!(it.next(), None | Some('0'..='9') | Some('e') | Some('E'))
    };
    if first.is_ascii_digit()
        || first == '.'
        || exp_like
        || KEYWORDS.contains(&s.to_ascii_lowercase().as_str())
    {
        s.insert(0, '_');
    }
    if s.len() > 200 {
        s.truncate(200);
    }
    let mut cand = s.clone();
    let mut k = 2;
    while used.contains(&cand.to_ascii_lowercase()) {
        cand = format!("{s}_{k}");
        k += 1;
    }
    used.insert(cand.to_ascii_lowercase());
    cand
}

fn num(v: f64) -> String {
    if v == f64::INFINITY {
        "+inf".into()
    } else if v == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        let s = format!("{v:?}");
        s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
    }
}

/// Appends `sign coef name`-style terms, breaking lines before 200 characters.
struct Line<'a> {
    out: &'a mut String,
    len: usize,
    first: bool,
}

impl Line<'_> {
    fn term(&mut self, coef: f64, body: &str) {
        let mut t = String::new();
        if coef < 0.0 {
            t.push_str("- ");
        } else if !self.first {
            t.push_str("+ ");
        }
        let a = coef.abs();
        if a != 1.0 || body.is_empty() {
            t.push_str(&num(a));
            if !body.is_empty() {
                t.push(' ');
            }
        }
        t.push_str(body);
        self.raw(&t);
        self.first = false;
    }
    fn raw(&mut self, t: &str) {
        if self.len + t.len() > 200 {
            self.out.push_str("\n   ");
            self.len = 3;
        }
        self.out.push(' ');
        self.out.push_str(t);
        self.len += t.len() + 1;
    }
}

/// Write `p` in CPLEX LP format.
pub fn write_lp(p: &Miqp) -> String {
    let mut used = HashSet::new();
    // the objective constant is written as Gurobi does: `c Constant` with `Constant = 1`
    used.insert("constant".to_string());
    let vnames: Vec<String> = p
        .vars
        .iter()
        .enumerate()
        .map(|(j, v)| sanitize(&v.name, &format!("x{j}"), &mut used))
        .collect();
    let mut out = String::new();
    let _ = writeln!(out, "\\ Problem: {}", p.name.replace('\n', " "));
    let _ = writeln!(
        out,
        "\\ Written by hysc: {} variables ({} binary), {} rows",
        p.n(),
        p.binaries().len(),
        p.m()
    );
    out.push_str("Minimize\n obj:");
    {
        let mut line = Line {
            out: &mut out,
            len: 5,
            first: true,
        };
        for (j, &qj) in p.q.iter().enumerate() {
            if qj != 0.0 {
                line.term(qj, &vnames[j]);
            }
        }
        if p.c != 0.0 {
            line.term(p.c, "Constant");
        }
        let quad: Vec<_> = p.quad.iter().filter(|(_, &v)| v != 0.0).collect();
        if !quad.is_empty() {
            line.raw(if line.first { "[" } else { "+ [" });
            line.first = true;
            for (&(i, j), &v) in quad {
                if i == j {
                    line.term(v, &format!("{} ^2", vnames[i]));
                } else {
                    line.term(2.0 * v, &format!("{} * {}", vnames[i], vnames[j]));
                }
            }
            line.raw("] / 2");
            line.first = false;
        }
        if line.first {
            line.term(0.0, "");
        }
    }
    out.push_str("\nSubject To\n");
    let mut rused = HashSet::new();
    for (r, row) in p.rows.iter().enumerate() {
        let base = sanitize(&row.name, &format!("c{r}"), &mut rused);
        let mut parts: Vec<(String, &str, f64)> = Vec::new();
        if row.lo == row.hi {
            parts.push((base, "=", row.hi));
        } else {
            match (row.lo > f64::NEG_INFINITY, row.hi < f64::INFINITY) {
                (true, true) => {
                    let lo = sanitize(&format!("{base}_lo"), "", &mut rused);
                    let hi = sanitize(&format!("{base}_hi"), "", &mut rused);
                    parts.push((lo, ">=", row.lo));
                    parts.push((hi, "<=", row.hi));
                }
                (true, false) => parts.push((base, ">=", row.lo)),
                (false, true) => parts.push((base, "<=", row.hi)),
                (false, false) => continue,
            }
        }
        let mut merged: BTreeMap<usize, f64> = BTreeMap::new();
        for &(j, v) in &row.coeffs {
            *merged.entry(j).or_insert(0.0) += v;
        }
        merged.retain(|_, v| *v != 0.0);
        for (name, rel, rhs) in parts {
            let _ = write!(out, " {name}:");
            let mut line = Line {
                out: &mut out,
                len: name.len() + 2,
                first: true,
            };
            if merged.is_empty() && vnames.is_empty() {
                // a row of constants only in a problem without variables: the reader takes a
                // nonzero constant on the left (`c: 6833 = 0`, exactly `0 = -6833`); skipping
                // the row dropped an infeasible one and left its name glued to `Bounds`
                let (lhs, right) = if rhs == 0.0 { (1.0, 1.0) } else { (-rhs, 0.0) };
                line.raw(&format!("{} {rel} {}", num(lhs), num(right)));
                out.push('\n');
                continue;
            }
            if merged.is_empty() {
                line.raw(&format!("0 {}", vnames[0]));
            }
            for (&j, &v) in &merged {
                line.term(v, &vnames[j]);
            }
            line.raw(&format!("{rel} {}", num(rhs)));
            out.push('\n');
        }
    }
    out.push_str("Bounds\n");
    if p.c != 0.0 {
        out.push_str(" Constant = 1\n");
    }
    let mut generals = Vec::new();
    let mut binaries = Vec::new();
    for (j, v) in p.vars.iter().enumerate() {
        let name = &vnames[j];
        let (lb, ub) = if v.binary {
            let (lb, ub) = (v.lb.max(0.0), v.ub.min(1.0));
            if lb == 0.0 && ub == 1.0 {
                binaries.push(name.clone());
                continue;
            }
            generals.push(name.clone());
            (lb, ub)
        } else {
            (v.lb, v.ub)
        };
        let line = if lb == ub {
            format!(" {name} = {}", num(lb))
        } else if lb == f64::NEG_INFINITY && ub == f64::INFINITY {
            format!(" {name} free")
        } else if ub == f64::INFINITY {
            format!(" {name} >= {}", num(lb))
        } else {
            format!(" {} <= {name} <= {}", num(lb), num(ub))
        };
        out.push_str(&line);
        out.push('\n');
    }
    for (title, list) in [("Binaries", &binaries), ("Generals", &generals)] {
        if list.is_empty() {
            continue;
        }
        out.push_str(title);
        out.push('\n');
        for chunk in list.chunks(8) {
            out.push(' ');
            out.push_str(&chunk.join(" "));
            out.push('\n');
        }
    }
    out.push_str("End\n");
    out
}

// ---------------------------------------------------------------------------------------------
// Reader

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Op(&'static str),
    Section(Sec),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sec {
    Min,
    Max,
    SubjectTo,
    Bounds,
    Binaries,
    Generals,
    End,
}

fn sec_name(s: Sec) -> &'static str {
    match s {
        Sec::Min => "Minimize",
        Sec::Max => "Maximize",
        Sec::SubjectTo => "Subject To",
        Sec::Bounds => "Bounds",
        Sec::Binaries => "Binaries",
        Sec::Generals => "Generals",
        Sec::End => "End",
    }
}

fn is_name_start(c: char) -> bool {
    c.is_ascii_alphabetic()
        || "_!\"#$%&(),;?@{}~'`|".contains(c)
        || (!c.is_ascii() && c.is_alphanumeric())
}

fn is_name_char(c: char) -> bool {
    is_name_start(c) || c.is_ascii_digit() || c == '.'
}

fn err(line: usize, span: Span, message: impl Into<String>) -> LpError {
    LpError {
        line,
        span,
        message: message.into(),
    }
}

/// A token with its 1-based line and byte span.
struct Lexeme {
    tok: Tok,
    line: usize,
    span: Span,
}

fn tokenize(text: &str) -> Result<Vec<Lexeme>, LpError> {
    let mut toks = Vec::new();
    // an unsupported section is refused only when it has entries (HiGHS writes an empty
    // `semi` section into every file)
    let mut unsupported: Option<LpError> = None;
    for (ln0, raw) in text.lines().enumerate() {
        let ln = ln0 + 1;
        let line = raw.split('\\').next().unwrap_or("");
        // `raw` is a slice of `text`: its offset is where the line starts
        let base = raw.as_ptr() as usize - text.as_ptr() as usize;
        let mut line_toks = LineScanner::new(ln, line, base).tokens()?;
        let section = match section_keyword(ln, &line_toks) {
            Ok(s) => s,
            Err(e) => {
                unsupported = Some(e);
                continue;
            }
        };
        if section.is_some() {
            unsupported = None;
        } else if let Some(e) = unsupported.take().filter(|_| !line_toks.is_empty()) {
            return Err(e);
        }
        if let Some((sec, consumed)) = section {
            let span = line_toks[0].1.join(line_toks[consumed - 1].1);
            toks.push(Lexeme {
                tok: Tok::Section(sec),
                line: ln,
                span,
            });
            line_toks.drain(..consumed);
        }
        toks.extend(line_toks.into_iter().map(|(tok, span)| Lexeme {
            tok,
            line: ln,
            span,
        }));
    }
    Ok(toks)
}

/// The tokens of one line (its comment cut off), with their byte spans in the whole text.
struct LineScanner {
    ln: usize,
    chars: Vec<char>,
    /// Byte offset in the text of every char, and of the end of the line.
    offs: Vec<usize>,
    i: usize,
}

impl LineScanner {
    fn new(ln: usize, line: &str, base: usize) -> LineScanner {
        let offs = line
            .char_indices()
            .map(|(b, _)| base + b)
            .chain(std::iter::once(base + line.len()))
            .collect();
        LineScanner {
            ln,
            chars: line.chars().collect(),
            offs,
            i: 0,
        }
    }

    fn at(&self, a: usize, b: usize) -> Span {
        Span::new(self.offs[a], self.offs[b])
    }

    fn tokens(mut self) -> Result<Vec<(Tok, Span)>, LpError> {
        let mut out = Vec::new();
        while let Some(&c) = self.chars.get(self.i) {
            if c.is_whitespace() {
                self.i += 1;
                continue;
            }
            let st = self.i;
            let tok = if c.is_ascii_digit()
                || (c == '.' && self.chars.get(st + 1).is_some_and(|d| d.is_ascii_digit()))
            {
                self.number()?
            } else if is_name_start(c) || c == '.' {
                // brackets inside a name, as Gurobi writes `x[0]` and `p[0,1]`: a `[` never
                // starts one (it opens a quadratic part) and a `]` closes only a `[` of the
                // name (`[ x * y]` keeps its `]`)
                let mut depth = 0usize;
                while let Some(&d) = self.chars.get(self.i) {
                    if d == '[' {
                        depth += 1;
                    } else if d == ']' && depth > 0 {
                        depth -= 1;
                    } else if !is_name_char(d) {
                        break;
                    }
                    self.i += 1;
                }
                Tok::Name(self.chars[st..self.i].iter().collect())
            } else {
                Tok::Op(self.op(c)?)
            };
            out.push((tok, self.at(st, self.i)));
        }
        Ok(out)
    }

    /// A number: digits and dots, then an optional exponent (which must have digits).
    fn number(&mut self) -> Result<Tok, LpError> {
        let (chars, st) = (&self.chars, self.i);
        let mut i = st;
        while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
            i += 1;
        }
        if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
            let mut k = i + 1;
            if k < chars.len() && (chars[k] == '+' || chars[k] == '-') {
                k += 1;
            }
            if k < chars.len() && chars[k].is_ascii_digit() {
                while k < chars.len() && chars[k].is_ascii_digit() {
                    k += 1;
                }
                i = k;
            } else {
                let k = k.min(chars.len());
                let s: String = chars[st..k].iter().collect();
                return Err(err(
                    self.ln,
                    self.at(st, k),
                    format!("malformed number '{s}' (exponent without digits)"),
                ));
            }
        }
        self.i = i;
        let s: String = chars[st..i].iter().collect();
        let v: f64 = s
            .parse()
            .map_err(|_| err(self.ln, self.at(st, i), format!("malformed number '{s}'")))?;
        Ok(Tok::Num(v))
    }

    /// An operator starting with `c` (`=<` and `=>` are `<=` and `>=`, a lone `<` is `<=`).
    fn op(&mut self, c: char) -> Result<&'static str, LpError> {
        let st = self.i;
        let two: String = self.chars[st..(st + 2).min(self.chars.len())]
            .iter()
            .collect();
        match two.as_str() {
            "<=" | "=<" => {
                self.i += 2;
                return Ok("<=");
            }
            ">=" | "=>" => {
                self.i += 2;
                return Ok(">=");
            }
            _ => {}
        }
        self.i += 1;
        Ok(match c {
            '<' => "<=",
            '>' => ">=",
            '=' => "=",
            '+' => "+",
            '-' => "-",
            '*' => "*",
            '^' => "^",
            '/' => "/",
            '[' => "[",
            ']' => "]",
            ':' => ":",
            _ => {
                let span = self.at(st, self.i);
                return Err(err(self.ln, span, format!("unexpected character '{c}'")));
            }
        })
    }
}

/// The section a line starts with, and how many of its tokens name it (`Subject To` is two);
/// `None` when the line starts no section (a keyword followed by `:` is a row's name, e.g. a
/// row called `bounds:`).
fn section_keyword(ln: usize, line_toks: &[(Tok, Span)]) -> Result<Option<(Sec, usize)>, LpError> {
    let Some((Tok::Name(first), first_span)) = line_toks.first() else {
        return Ok(None);
    };
    let low = first.to_ascii_lowercase();
    let second = match line_toks.get(1) {
        Some((Tok::Name(s), _)) => s.to_ascii_lowercase(),
        _ => String::new(),
    };
    let colon_next = matches!(line_toks.get(1), Some((Tok::Op(":"), _)));
    let (sec, consumed) = match low.as_str() {
        "minimize" | "minimise" | "minimum" | "min" => (Sec::Min, 1),
        "maximize" | "maximise" | "maximum" | "max" => (Sec::Max, 1),
        "st" | "s.t." | "st." => (Sec::SubjectTo, 1),
        "subject" if second == "to" => (Sec::SubjectTo, 2),
        "such" if second == "that" => (Sec::SubjectTo, 2),
        "bounds" | "bound" => (Sec::Bounds, 1),
        "binaries" | "binary" | "bin" => (Sec::Binaries, 1),
        "generals" | "general" | "gen" | "integers" => (Sec::Generals, 1),
        "end" => (Sec::End, 1),
        "semi-continuous" | "semis" | "semi" | "sos" | "sos1" | "sos2" | "pwl" | "lazy"
        | "user" => {
            return Err(err(
                ln,
                *first_span,
                format!(
                    "section '{first}' is not supported (only continuous and binary variables, \
                     linear rows)"
                ),
            ))
        }
        _ => return Ok(None),
    };
    Ok((!(colon_next && consumed == 1)).then_some((sec, consumed)))
}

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
                // CPLEX convention: 1e30 and beyond mean infinity
                Ok(if v >= 1e30 {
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
        let start = self.pos;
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
        // The 1e30 convention applies to the right-hand side the row ends up with, so that a
        // constant moved across (`1e92 - x = 1`) reads as the written row (`- x = -1e92`) does.
        let rhs = value - e.constant;
        let rhs = if rhs.is_finite() && rhs.abs() >= 1e30 {
            rhs.signum() * f64::INFINITY
        } else {
            rhs
        };
        if e.lin.is_empty() && e.constant == 0.0 {
            return Err(Parser::err_at(
                self.loc_since(start),
                format!("row '{name}' has no variables"),
            ));
        }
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
