//! The tokens of an LP file, line by line, with section keywords recognised.

use super::LpError;
use dsl::ast::Span;

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Tok {
    Num(f64),
    Name(String),
    Op(&'static str),
    Section(Sec),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Sec {
    Min,
    Max,
    SubjectTo,
    Bounds,
    Binaries,
    Generals,
    End,
}

pub(super) fn sec_name(s: Sec) -> &'static str {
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

pub(super) fn err(line: usize, span: Span, message: impl Into<String>) -> LpError {
    LpError {
        line,
        span,
        message: message.into(),
    }
}

/// A token with its 1-based line and byte span.
pub(super) struct Lexeme {
    pub(super) tok: Tok,
    pub(super) line: usize,
    pub(super) span: Span,
}

pub(super) fn tokenize(text: &str) -> Result<Vec<Lexeme>, LpError> {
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
                // `2y` is 2 times y, as CPLEX, SCIP and HiGHS read it (Gurobi reads a name)
                Tok::Num(self.number()?)
            } else if is_name_start(c) || c == '.' {
                self.name()
            } else {
                Tok::Op(self.op(c)?)
            };
            out.push((tok, self.at(st, self.i)));
        }
        // a number right before `:` is a row's name (`2: x + y <= 1`, `001:`): SCIP writes the
        // row names of MPS files as they are; SCIP, HiGHS and Gurobi read them (CPLEX refuses)
        for k in 1..out.len() {
            if out[k].0 == Tok::Op(":") {
                if let Tok::Num(_) = out[k - 1].0 {
                    let sp = out[k - 1].1;
                    let a = self.offs.partition_point(|&o| o < sp.start);
                    let b = self.offs.partition_point(|&o| o < sp.end);
                    out[k - 1].0 = Tok::Name(self.chars[a..b].iter().collect());
                }
            }
        }
        Ok(out)
    }

    /// A name from the current position. Brackets inside a name, as Gurobi writes `x[0]` and
    /// `p[0,1]`: a `[` never starts one (it opens a quadratic part) and a `]` closes only a
    /// `[` of the name (`[ x * y]` keeps its `]`).
    fn name(&mut self) -> Tok {
        let st = self.i;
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
    }

    /// A number: digits and dots, then an optional exponent (which must have digits).
    fn number(&mut self) -> Result<f64, LpError> {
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
        Ok(v)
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
