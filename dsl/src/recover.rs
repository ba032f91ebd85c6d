//! The recovering pass, run when the whole-file parse fails: it follows the block structure
//! over the tokens, cuts sections into items at `;` and `}`, parses every item alone with the
//! grammar's item rules and reports one message per broken item, in words, without cascades.

use crate::ast::{InterfaceKind, SectionKind, Span};
use crate::diagnostic::Diagnostic;
use crate::lexer::{Lexed, Tok, TokKind};
use crate::parser::{describe_rule, Builder, Ctx, HysParser, Rule};
use crate::suggest::{close_to_keyword as close_to, keyword as suggest};
use pest::Parser as _;

const IFACE: [&str; 4] = ["STATE", "INPUT", "OUTPUT", "PARAMETER"];
const IMPL: [&str; 9] = [
    "AUX",
    "AD",
    "DA",
    "LOGIC",
    "LINEAR",
    "CONTINUOUS",
    "AUTOMATA",
    "MUST",
    "OUTPUT",
];
/// Every reserved word.
pub(crate) const KEYWORDS: [&str; 23] = [
    "SYSTEM",
    "INTERFACE",
    "IMPLEMENTATION",
    "STATE",
    "INPUT",
    "OUTPUT",
    "PARAMETER",
    "AUX",
    "AD",
    "DA",
    "LOGIC",
    "LINEAR",
    "CONTINUOUS",
    "AUTOMATA",
    "MUST",
    "REAL",
    "BOOL",
    "IF",
    "THEN",
    "ELSE",
    "TRUE",
    "FALSE",
    "FOR",
];

/// Which item rule a section's items are parsed with.
#[derive(Clone, Copy, PartialEq, Eq)]
enum ItemKind {
    Decl(Ctx),
    Assign(SectionKind),
    Must,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Block {
    Interface,
    Implementation,
}

impl Block {
    fn name(self) -> &'static str {
        match self {
            Block::Interface => "INTERFACE",
            Block::Implementation => "IMPLEMENTATION",
        }
    }
    fn sections(self) -> &'static [&'static str] {
        match self {
            Block::Interface => &IFACE,
            Block::Implementation => &IMPL,
        }
    }
}

struct Rec<'a> {
    src: &'a str,
    toks: &'a [Tok],
    i: usize,
    diags: Vec<Diagnostic>,
    /// The `}` that closed the last INTERFACE/IMPLEMENTATION block, for "closed too early".
    last_close: Option<(Span, Block)>,
    /// The `}` that closed the system, if any.
    system_close: Option<Span>,
    /// Inside a run of unexpected tokens already reported.
    skipping: bool,
    /// Characters the lexer already reported: an item that breaks there gets no second message.
    bad: Vec<Span>,
    /// End of every token (for the builder's spans).
    ends: Vec<usize>,
}

/// Diagnostics for a file whose whole-file parse failed.
pub(crate) fn recover(src: &str, lexed: &Lexed) -> Vec<Diagnostic> {
    // Ask pest for the literal tokens it expected (process-wide; it only costs time on failures
    // and is left on so that concurrent recoveries give the same messages).
    pest::set_error_detail(true);
    let toks: Vec<Tok> = lexed
        .toks
        .iter()
        .copied()
        .filter(|t| t.kind != TokKind::Invalid)
        .collect();
    let mut r = Rec {
        src,
        toks: &toks,
        i: 0,
        diags: Vec::new(),
        last_close: None,
        system_close: None,
        skipping: false,
        bad: lexed
            .toks
            .iter()
            .filter(|t| t.kind == TokKind::Invalid)
            .map(|t| t.span)
            .collect(),
        ends: lexed.toks.iter().map(|t| t.span.end).collect(),
    };
    r.file();
    r.diags
}

impl<'a> Rec<'a> {
    fn text(&self, k: usize) -> &'a str {
        self.toks
            .get(k)
            .map_or("", |t| &self.src[t.span.start..t.span.end])
    }
    fn cur(&self) -> &'a str {
        self.text(self.i)
    }
    fn at_end(&self) -> bool {
        self.i >= self.toks.len()
    }
    fn span(&self, k: usize) -> Span {
        self.toks
            .get(k)
            .map_or(Span::new(self.src.len(), self.src.len()), |t| t.span)
    }
    /// Zero-width span just after the token before `k`.
    fn after_prev(&self, k: usize) -> Span {
        if k == 0 {
            return Span::new(0, 0);
        }
        let e = self.span(k - 1).end;
        Span::new(e, e)
    }
    fn is_word(&self, k: usize) -> bool {
        self.toks.get(k).is_some_and(|t| t.kind == TokKind::Word)
    }
    /// `KW {` for a block or section keyword at `k`.
    fn block_start(&self, k: usize) -> bool {
        let t = self.text(k);
        (t == "INTERFACE"
            || t == "IMPLEMENTATION"
            || t == "SYSTEM"
            || IFACE.contains(&t)
            || IMPL.contains(&t))
            && self.text(k + 1) == "{"
    }
    fn found(&self, k: usize) -> String {
        if k >= self.toks.len() {
            "the end of the file".into()
        } else {
            format!("`{}`", self.text(k))
        }
    }
    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }
    /// Skips a balanced `{ ... }` starting at the current `{`.
    fn skip_braces(&mut self) {
        let mut depth = 0usize;
        while !self.at_end() {
            match self.cur() {
                "{" => depth += 1,
                "}" => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        self.i += 1;
                        return;
                    }
                }
                _ => {}
            }
            self.i += 1;
        }
    }

    fn file(&mut self) {
        let sys_kw = self.span(0);
        if self.cur() == "SYSTEM" {
            self.i += 1;
        } else if self.is_word(0) && self.text(1) != "{" && close_to(self.cur(), "SYSTEM") {
            let t = self.cur().to_string();
            self.err(
                Diagnostic::error(format!("expected `SYSTEM`, found `{t}`"), sys_kw)
                    .with_label("unknown keyword")
                    .with_note("help: did you mean `SYSTEM`?"),
            );
            self.i += 1;
        } else if self.block_start(0) {
            self.err(
                Diagnostic::error("expected `SYSTEM name {` at the start of the file", Span::new(sys_kw.start, sys_kw.start))
                    .with_label(format!("the file starts with `{}`", self.cur()))
                    .with_note("a .hys file holds one `SYSTEM name { INTERFACE { ... } IMPLEMENTATION { ... } }`"),
            );
            self.system_body(sys_kw, true);
            return;
        } else {
            let f = self.found(0);
            self.err(
                Diagnostic::error(
                    format!("expected `SYSTEM` at the start of the file, found {f}"),
                    sys_kw,
                )
                .with_label("expected `SYSTEM name { ... }`"),
            );
            return;
        }
        if self.is_word(self.i) && !KEYWORDS.contains(&self.cur()) {
            self.i += 1;
        } else {
            let f = self.found(self.i);
            self.err(
                Diagnostic::error(
                    format!("expected the system's name after `SYSTEM`, found {f}"),
                    self.span(self.i),
                )
                .with_label("expected a name such as `heater`"),
            );
            if self.is_word(self.i) && self.text(self.i + 1) == "{" {
                self.i += 1;
            }
        }
        if self.cur() == "{" {
            self.i += 1;
        } else {
            let f = self.found(self.i);
            let s = self.after_prev(self.i);
            self.err(
                Diagnostic::error(
                    format!("expected `{{` after `SYSTEM {}`, found {f}", self.text(1)),
                    s,
                )
                .with_label("expected `{` here"),
            );
        }
        self.system_body(sys_kw, false);
    }

    fn system_body(&mut self, sys_kw: Span, headless: bool) {
        loop {
            if self.at_end() {
                if !headless {
                    let e = self.src.len();
                    self.err(
                        Diagnostic::error(
                            "expected `}` to close `SYSTEM` before the end of the file",
                            Span::new(e, e),
                        )
                        .with_label("the file ends here")
                        .with_secondary(sys_kw, "the system opened here"),
                    );
                }
                return;
            }
            let t = self.cur();
            if t == "}" {
                let close = self.span(self.i);
                self.i += 1;
                if self.block_start(self.i) && self.text(self.i) != "SYSTEM" {
                    let next = self.cur().to_string();
                    self.err(
                        Diagnostic::error("unmatched `}`: it closes `SYSTEM` too early", close)
                            .with_label(format!("`{next}` still follows"))
                            .with_note("remove this `}` or add the missing `{` before it"),
                    );
                    continue;
                }
                self.system_close = Some(close);
                self.trailing();
                return;
            }
            if (t == "INTERFACE" || t == "IMPLEMENTATION") && self.text(self.i + 1) == "{" {
                let b = if t == "INTERFACE" {
                    Block::Interface
                } else {
                    Block::Implementation
                };
                let kw = self.span(self.i);
                self.i += 2;
                self.skipping = false;
                self.block_body(b, kw);
                continue;
            }
            if self.text(self.i + 1) == "{" && (IFACE.contains(&t) || IMPL.contains(&t)) {
                let b = if IFACE.contains(&t) {
                    Block::Interface
                } else {
                    Block::Implementation
                };
                let b = match self.last_close {
                    Some((_, lb)) if t == "OUTPUT" => lb,
                    _ => b,
                };
                let here = self.span(self.i);
                match self.last_close.take() {
                    Some((close, lb)) if lb == b => {
                        self.err(
                            Diagnostic::error(
                                format!("unmatched `}}`: it closes `{}` too early", lb.name()),
                                close,
                            )
                            .with_secondary(here, format!("`{t}` belongs inside `{}`", lb.name()))
                            .with_note("remove this `}` or add the missing `{` before it"),
                        );
                        // Go on as if the block were still open.
                        self.block_body(b, close);
                        continue;
                    }
                    _ => self.err(
                        Diagnostic::error(
                            format!("`{t} {{ ... }}` must stand inside `{} {{ ... }}`", b.name()),
                            here,
                        )
                        .with_label(format!("a section outside {}", b.name())),
                    ),
                }
                self.section(b);
                continue;
            }
            if self.is_word(self.i) && self.text(self.i + 1) == "{" {
                let here = self.span(self.i);
                let sugg = suggest(t, &["INTERFACE", "IMPLEMENTATION"]);
                let mut d = Diagnostic::error(format!("unknown block `{t}`"), here)
                    .with_label("expected `INTERFACE` or `IMPLEMENTATION`");
                if let Some(s) = sugg {
                    d = d.with_note(format!("help: did you mean `{s}`?"));
                }
                self.err(d);
                match sugg {
                    Some(s) => {
                        self.i += 2;
                        let b = if s == "INTERFACE" {
                            Block::Interface
                        } else {
                            Block::Implementation
                        };
                        self.block_body(b, here);
                    }
                    None => self.skip_braces(),
                }
                continue;
            }
            self.unexpected(
                "`INTERFACE { ... }`, `IMPLEMENTATION { ... }` or `}`",
                "in the system",
            );
        }
    }

    /// Reports the current token as unexpected (once per run of such tokens) and skips it.
    fn unexpected(&mut self, expected: &str, where_: &str) {
        if !self.skipping {
            let f = self.found(self.i);
            let here = self.span(self.i);
            let mut d = Diagnostic::error(format!("expected {expected} {where_}, found {f}"), here)
                .with_label("unexpected here");
            if self.is_word(self.i) {
                if let Some(s) = suggest(self.cur(), &KEYWORDS) {
                    d = d.with_note(format!("help: did you mean `{s}`?"));
                }
            }
            self.err(d);
            self.skipping = true;
        }
        if self.cur() == "{" {
            self.skip_braces();
        } else {
            self.i += 1;
        }
    }

    fn trailing(&mut self) {
        if self.at_end() {
            return;
        }
        let first = self.span(self.i);
        let last = self.span(self.toks.len() - 1);
        let mut d = Diagnostic::error(
            "unexpected text after the end of the system",
            Span::new(first.start, last.end),
        )
        .with_label("nothing may follow the system's closing `}`");
        if let Some(c) = self.system_close {
            d = d.with_secondary(c, "the system ends here");
        }
        self.err(d);
        self.i = self.toks.len();
    }

    fn block_body(&mut self, b: Block, kw: Span) {
        loop {
            if self.at_end() {
                let e = self.src.len();
                self.err(
                    Diagnostic::error(
                        format!(
                            "expected `}}` to close `{}` before the end of the file",
                            b.name()
                        ),
                        Span::new(e, e),
                    )
                    .with_label("the file ends here")
                    .with_secondary(kw, "opened here"),
                );
                return;
            }
            let t = self.cur();
            if t == "}" {
                self.last_close = Some((self.span(self.i), b));
                self.i += 1;
                self.skipping = false;
                return;
            }
            if self.text(self.i + 1) == "{" {
                if b.sections().contains(&t) {
                    self.skipping = false;
                    self.section(b);
                    continue;
                }
                if t == "INTERFACE" || t == "IMPLEMENTATION" || t == "SYSTEM" {
                    let s = self.after_prev(self.i);
                    self.err(
                        Diagnostic::error(
                            format!("expected `}}` to close `{}` before `{t}`", b.name()),
                            s,
                        )
                        .with_label("expected `}` here")
                        .with_secondary(kw, "opened here"),
                    );
                    return;
                }
                let other = if b == Block::Interface {
                    Block::Implementation
                } else {
                    Block::Interface
                };
                if other.sections().contains(&t) {
                    let here = self.span(self.i);
                    self.err(
                        Diagnostic::error(
                            format!(
                                "`{t}` is an {} section, not an {} one",
                                other.name(),
                                b.name()
                            ),
                            here,
                        )
                        .with_label(format!("move it into `{} {{ ... }}`", other.name())),
                    );
                    self.section(other);
                    continue;
                }
                if self.is_word(self.i) {
                    let here = self.span(self.i);
                    let sugg = suggest(t, b.sections());
                    let mut d =
                        Diagnostic::error(format!("unknown {} section `{t}`", b.name()), here)
                            .with_label(format!("expected {}", or_list(b.sections())));
                    if let Some(s) = sugg {
                        d = d.with_note(format!("help: did you mean `{s}`?"));
                    }
                    self.err(d);
                    match sugg {
                        Some(s) => self.section_as(b, s),
                        None => self.skip_braces(),
                    }
                    continue;
                }
            }
            let what = format!("a section ({}) or `}}`", or_list(b.sections()));
            let where_ = format!("in {}", b.name());
            self.unexpected(&what, &where_);
        }
    }

    fn section(&mut self, b: Block) {
        let kw = self.cur();
        let name = b
            .sections()
            .iter()
            .copied()
            .find(|s| *s == kw)
            .or_else(|| IMPL.iter().chain(IFACE.iter()).copied().find(|s| *s == kw))
            .unwrap_or("MUST");
        self.section_as(b, name);
    }

    /// Parses `KW { ... }` at the current token as section `name` of block `b`.
    fn section_as(&mut self, b: Block, name: &'static str) {
        let kw = self.span(self.i);
        self.i += 2; // keyword and `{`
        let kind = match b {
            Block::Interface => ItemKind::Decl(Ctx::Iface(match name {
                "STATE" => InterfaceKind::State,
                "INPUT" => InterfaceKind::Input,
                "OUTPUT" => InterfaceKind::Output,
                _ => InterfaceKind::Parameter,
            })),
            Block::Implementation => match SectionKind::from_keyword(name) {
                Some(SectionKind::Aux) => ItemKind::Decl(Ctx::Aux),
                Some(SectionKind::Must) => ItemKind::Must,
                Some(k) => ItemKind::Assign(k),
                None => ItemKind::Must,
            },
        };
        self.items(kind, name, kw);
        if self.cur() == ";" && self.i > 0 && self.text(self.i - 1) == "}" {
            self.err(
                Diagnostic::warning(
                    format!("stray `;` after the `{name}` section"),
                    self.span(self.i),
                )
                .with_label("this `;` is not needed")
                .with_note("HYSDEL 2 rejects it; hysc accepts it. `hysc fmt` removes it"),
            );
            self.i += 1;
        }
    }

    /// Items up to the closing `}` (consumed), or up to a block start (missing `}`).
    fn items(&mut self, kind: ItemKind, name: &str, kw: Span) {
        loop {
            if self.at_end() {
                let e = self.src.len();
                self.err(
                    Diagnostic::error(
                        format!("expected `}}` to close `{name}` before the end of the file"),
                        Span::new(e, e),
                    )
                    .with_label("the file ends here")
                    .with_secondary(kw, "opened here"),
                );
                return;
            }
            if self.cur() == "}" {
                self.i += 1;
                return;
            }
            if self.block_start(self.i) {
                let t = self.cur();
                let s = self.after_prev(self.i);
                self.err(
                    Diagnostic::error(format!("expected `}}` to close `{name}` before `{t}`"), s)
                        .with_label("expected `}` here")
                        .with_secondary(kw, "opened here"),
                );
                return;
            }
            if self.cur() == "FOR"
                && kind != ItemKind::Decl(Ctx::Aux)
                && !matches!(kind, ItemKind::Decl(_))
            {
                self.for_loop(kind, name);
                continue;
            }
            self.item(kind);
        }
    }

    fn for_loop(&mut self, kind: ItemKind, name: &str) {
        let kw = self.span(self.i);
        let start = self.i;
        // The header: up to the `)` matching the first `(`, or up to a `{`.
        let mut k = self.i + 1;
        let mut depth = 0usize;
        while k < self.toks.len() {
            match self.text(k) {
                "(" | "[" => depth += 1,
                ")" | "]" => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        k += 1;
                        break;
                    }
                }
                "{" | "}" | ";" => break,
                _ => {}
            }
            k += 1;
        }
        let (a, e) = (self.span(start).start, self.span(k - 1).end);
        if let Err(err) = HysParser::parse(Rule::head_only, &self.src[a..e]) {
            let d = item_error(self, &err, a, start, k, kind);
            self.err(d);
        }
        self.i = k;
        if self.cur() == "{" {
            self.i += 1;
            self.items(kind, "FOR", kw);
        } else {
            let f = self.found(self.i);
            let s = self.after_prev(self.i);
            self.err(
                Diagnostic::error(
                    format!("expected `{{` after the `FOR (...)` header in {name}, found {f}"),
                    s,
                )
                .with_label("expected `{` here"),
            );
        }
    }

    /// One item: its tokens up to `;` (included), a `}` or a block start at depth 0.
    fn item(&mut self, kind: ItemKind) {
        let start = self.i;
        let mut k = self.i;
        let mut open: Vec<&str> = Vec::new();
        while k < self.toks.len() {
            if self.block_start(k) && k > start {
                break;
            }
            let t = self.text(k);
            match t {
                "(" | "[" | "{" => open.push(t),
                ")" | "]" | "}" => {
                    let want = match t {
                        ")" => "(",
                        "]" => "[",
                        _ => "{",
                    };
                    match open.last() {
                        Some(o) if *o == want => {
                            open.pop();
                        }
                        // A closer that does not match: the item ends before it.
                        _ => break,
                    }
                }
                // `;` ends the item unless it separates matrix or bound rows.
                ";" if open.last() != Some(&"[") => {
                    k += 1;
                    break;
                }
                "FOR" if open.is_empty() && k > start && !matches!(kind, ItemKind::Decl(_)) => {
                    break
                }
                _ => {}
            }
            k += 1;
        }
        if k == start {
            // A lone closer that does not close this section (`)` or `]`).
            self.unexpected("an item or `}`", "here");
            return;
        }
        self.skipping = false;
        let (a, e) = (self.span(start).start, self.span(k - 1).end);
        let text = &self.src[a..e];
        let rule = match kind {
            ItemKind::Decl(_) => Rule::decl_only,
            ItemKind::Assign(_) => Rule::assign_only,
            ItemKind::Must => Rule::must_only,
        };
        match HysParser::parse(rule, text) {
            Ok(mut pairs) => {
                let mut b = Builder::new(self.src, &self.ends);
                b.base = a;
                if let Some(inner) = pairs.next().and_then(|p| p.into_inner().next()) {
                    match kind {
                        ItemKind::Decl(ctx) => {
                            b.decl(inner, ctx);
                        }
                        ItemKind::Assign(sk) => {
                            b.stmt(inner, sk);
                        }
                        ItemKind::Must => {
                            b.stmt(inner, SectionKind::Must);
                        }
                    }
                }
                self.diags.extend(b.diags);
                self.i = k;
            }
            Err(err) => {
                let pos = a + err_pos(&err);
                let restart = restart_at(self, &err, a, start, k, kind);
                if !self.bad.iter().any(|b| b.start <= pos && pos <= b.end) {
                    let d = item_error(self, &err, a, start, k, kind);
                    self.err(d);
                }
                self.i = restart.unwrap_or(k);
            }
        }
    }
}

/// Where pest's error stands: the furthest position any attempt reached.
fn err_pos(e: &pest::error::Error<Rule>) -> usize {
    let loc = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((a, _)) => a,
    };
    e.parse_attempts().map_or(loc, |a| a.max_position.max(loc))
}

/// What pest expected, in words, split into punctuation/keyword tokens and rule names.
struct Expected {
    tokens: Vec<String>,
    rules: Vec<Rule>,
}

fn expected(e: &pest::error::Error<Rule>) -> Expected {
    let mut tokens: Vec<String> = Vec::new();
    let mut rules: Vec<Rule> = Vec::new();
    let loc = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((a, _)) => a,
    };
    if let pest::error::ErrorVariant::ParsingError { positives, .. } = &e.variant {
        if loc == err_pos(e) {
            rules.extend(positives.iter().copied());
        }
    }
    if let Some(a) = e.parse_attempts() {
        for t in a.expected_tokens() {
            // pest does not export the token type: keep the case-sensitive literals.
            if format!("{t:?}").starts_with("Sensitive") {
                let token = t.to_string();
                // White space and comments are never what is missing; `trim` alone keeps the
                // byte-order mark of the WHITESPACE rule (U+FEFF is not Unicode white space).
                let blank = token.chars().all(|c| c.is_whitespace() || c == '\u{feff}');
                let noise = blank || matches!(token.as_str(), "/*" | "//");
                if !noise && !tokens.contains(&token) {
                    tokens.push(token);
                }
            }
        }
        for cs in a.call_stacks() {
            if let Some(r) = cs.deepest.get_rule() {
                if !rules.contains(r) {
                    rules.push(*r);
                }
            }
        }
    }
    Expected { tokens, rules }
}

/// Whether a token is made of operator characters only.
fn op_like(t: &str) -> bool {
    !t.is_empty() && t.chars().all(|c| "&|*+-./^<>=~!".contains(c))
}

fn is_operator_rule(r: Rule) -> bool {
    r == Rule::infix
}

fn is_operand_rule(r: Rule) -> bool {
    matches!(
        r,
        Rule::expr
            | Rule::number
            | Rule::ident
            | Rule::bool_lit
            | Rule::cast
            | Rule::paren
            | Rule::matrix
            | Rule::call
            | Rule::arg
            | Rule::prefix
            | Rule::primary
            | Rule::if_block
    )
}

/// The token index at or after byte `pos`.
fn tok_at(r: &Rec, pos: usize) -> usize {
    r.toks.partition_point(|t| t.span.start < pos)
}

/// The name an item is about: the last declared name before `k` (declarations) or the lhs.
fn subject(r: &Rec, start: usize, k: usize, kind: ItemKind) -> Option<String> {
    match kind {
        ItemKind::Decl(_) => {
            let mut name = None;
            let mut depth = 0usize;
            for j in start..k.min(r.toks.len()) {
                let t = r.text(j);
                match t {
                    "(" | "[" | "{" => depth += 1,
                    ")" | "]" | "}" => depth = depth.saturating_sub(1),
                    _ => {}
                }
                if depth == 0 && r.is_word(j) && !KEYWORDS.contains(&t) && j > start {
                    let prev = r.text(j - 1);
                    if prev == "," || prev == "REAL" || prev == "BOOL" {
                        name = Some(t.to_string());
                    }
                }
            }
            name
        }
        ItemKind::Assign(_) => {
            if r.is_word(start) && !KEYWORDS.contains(&r.text(start)) {
                Some(r.text(start).to_string())
            } else {
                None
            }
        }
        ItemKind::Must => None,
    }
}

fn item_noun(kind: ItemKind) -> &'static str {
    match kind {
        ItemKind::Decl(_) => "declaration",
        ItemKind::Assign(_) => "item",
        ItemKind::Must => "MUST item",
    }
}

/// An item's parse error in words.
fn item_error(
    r: &Rec,
    e: &pest::error::Error<Rule>,
    base: usize,
    start: usize,
    end: usize,
    kind: ItemKind,
) -> Diagnostic {
    let pos = base + err_pos(e);
    let k = tok_at(r, pos);
    let ex = expected(e);
    let found = r.found(k);
    let here = if k < r.toks.len() {
        r.span(k)
    } else {
        Span::new(pos, pos)
    };
    let subj = subject(r, start, k, kind);
    let of_subj = match (&subj, kind) {
        (Some(s), ItemKind::Decl(_)) => format!(" after the declaration of `{s}`"),
        (Some(s), ItemKind::Assign(_)) => format!(" after the definition of `{s}`"),
        _ => " at the end of the MUST item".to_string(),
    };
    let has = |t: &str| ex.tokens.iter().any(|x| x == t);
    let operand = ex.rules.iter().any(|r| is_operand_rule(*r));
    let prev = if k > 0 { r.text(k - 1) } else { "" };
    let in_bounds = in_brackets(r, start, k);
    let mut d;
    let after_lhs = lvalue_end(r, start, end);
    if matches!(kind, ItemKind::Assign(_)) && after_lhs.is_some_and(|j| r.text(j) == "==") {
        let j = after_lhs.unwrap_or(k);
        d = Diagnostic::error(
            format!(
                "expected `=` after `{}`, found `==`",
                subj.clone().unwrap_or_default()
            ),
            r.span(j),
        )
        .with_label("write `=` here")
        .with_note("`==` compares and is only allowed in MUST items; an item is `name = ...;`");
    } else if matches!(kind, ItemKind::Decl(_)) && k == start && r.is_word(k) {
        d = Diagnostic::error(
            format!("expected `REAL` or `BOOL` at the start of a declaration, found {found}"),
            here,
        )
        .with_label("expected a type");
        if r.text(k).eq_ignore_ascii_case("REAL") || r.text(k).eq_ignore_ascii_case("BOOL") {
            d = d.with_note("keywords are upper case; lower-case words are ordinary names");
        }
    } else if has("THEN") && !has(";") {
        d = Diagnostic::error(
            format!("expected `THEN` after the IF condition, found {found}"),
            here,
        )
        .with_label("expected `THEN` before this")
        .with_note("DA items read `z = { IF c THEN f ELSE g };`");
    } else if r.text(k) == "==" && has("=") {
        d = Diagnostic::error(
            format!(
                "expected `=` after `{}`, found `==`",
                subj.clone().unwrap_or_default()
            ),
            here,
        )
        .with_label("`==` compares; an assignment is `name = ...;`")
        .with_note("`==` is only allowed in MUST items");
    } else if let Some(o) = unclosed(r, start, k)
        .filter(|o| (r.text(*o) == "(" && has(")")) || (r.text(*o) == "[" && has("]")))
    {
        let c = if r.text(o) == "(" { ")" } else { "]" };
        d = Diagnostic::error(
            format!(
                "expected `{c}` to close this `{}`, found {found}",
                r.text(o)
            ),
            here,
        )
        .with_label(format!("expected `{c}` before this"))
        .with_secondary(r.span(o), "opened here");
    } else if has(",") && in_bounds == Some(BracketKind::Bounds) {
        let s = subj
            .clone()
            .map(|s| format!(" of `{s}`"))
            .unwrap_or_default();
        d = Diagnostic::error(
            format!("expected `,` between the lower and the upper bound{s}"),
            here,
        )
        .with_label(format!("found {found}"))
        .with_note("bounds are written `[lo, hi]`, or one row per element: `[lo1, hi1; lo2, hi2]`");
    } else if has(";")
        && k > start
        && (k >= end || !op_like(r.text(k)) || matches!(r.text(k), "~" | "!"))
    {
        let s = r.after_prev(k);
        d = Diagnostic::error(format!("expected `;`{of_subj}"), s).with_label("expected `;` here");
        if k < r.toks.len() {
            d = d.with_secondary(here, format!("found {found}"));
        }
    } else if operand && !ex.rules.iter().any(|x| is_operator_rule(*x)) && !has(")") && !has("]") {
        let after = if prev.is_empty() {
            String::new()
        } else {
            format!(" after `{prev}`")
        };
        d = Diagnostic::error(
            format!("expected an expression{after}, found {found}"),
            here,
        )
        .with_label("expected a number, a name or `(`");
    } else {
        d = expected_in_item(&ex, subj.as_deref(), kind, &found, here);
    }
    d = keyword_hint(r, k, &ex, d);
    let _ = item_noun(kind);
    d
}

/// The general case of [`item_error`]: every token and rule the grammar expected, in words,
/// with the item it happened in.
fn expected_in_item(
    ex: &Expected,
    subj: Option<&str>,
    kind: ItemKind,
    found: &str,
    here: Span,
) -> Diagnostic {
    let has = |t: &str| ex.tokens.iter().any(|x| x == t);
    let mut words: Vec<String> = Vec::new();
    let mut ops = ex.rules.iter().any(|x| is_operator_rule(*x));
    for t in ["=", ",", ";", ")", "]", "}", ":"]
        .iter()
        .chain(KEYWORDS.iter())
    {
        if has(t) {
            words.push(format!("`{t}`"));
        }
    }
    for t in &ex.tokens {
        if t == "_" || ((t == "(" || t == "[") && ex.tokens.len() > 1) {
            continue;
        }
        if op_like(t) && t != "=" {
            ops = true;
        } else if !words.contains(&format!("`{t}`")) {
            words.push(format!("`{t}`"));
        }
    }
    for rr in &ex.rules {
        if is_operator_rule(*rr) || matches!(rr, Rule::EOI | Rule::WHITESPACE | Rule::COMMENT) {
            continue;
        }
        let w = describe_rule(*rr).to_string();
        // Skip a rule whose keywords are all listed already (`REAL` or `BOOL`).
        let listed = w.starts_with('`')
            && w.split('`')
                .skip(1)
                .step_by(2)
                .all(|kw| words.contains(&format!("`{kw}`")));
        if !words.contains(&w) && !listed {
            words.push(w);
        }
    }
    if ops {
        words.push("an operator".into());
    }
    if words.is_empty() {
        words.push("the end of the item".into());
    }
    let ctx = match (&subj, kind) {
        (Some(s), ItemKind::Decl(_)) => format!(" in the declaration of `{s}`"),
        (Some(s), ItemKind::Assign(_)) => format!(" in the definition of `{s}`"),
        (None, ItemKind::Decl(_)) => " in a declaration".into(),
        (None, ItemKind::Assign(_)) => " in an item".into(),
        (None, ItemKind::Must) | (Some(_), ItemKind::Must) => " in a MUST item".into(),
    };
    Diagnostic::error(
        format!("expected {}{ctx}, found {found}", or_list_owned(&words)),
        here,
    )
    .with_label("unexpected here")
}

/// `d` with a "did you mean" note when the token at `k` is a misspelled keyword the grammar
/// expected there.
fn keyword_hint(r: &Rec, k: usize, ex: &Expected, mut d: Diagnostic) -> Diagnostic {
    let has = |t: &str| ex.tokens.iter().any(|x| x == t);
    if r.is_word(k) {
        let t = r.text(k);
        let kws: Vec<&str> = KEYWORDS
            .iter()
            .copied()
            .filter(|kw| {
                has(kw)
                    || ex
                        .rules
                        .iter()
                        .any(|x| describe_rule(*x).contains(&format!("`{kw}`")))
            })
            .collect();
        if let Some(s) = suggest(t, &kws) {
            d = d.with_note(format!("help: did you mean `{s}`?"));
        }
    }
    d
}

/// The token after an item's assigned name and its indices, if they are well formed.
fn lvalue_end(r: &Rec, start: usize, end: usize) -> Option<usize> {
    if !r.is_word(start) || KEYWORDS.contains(&r.text(start)) {
        return None;
    }
    let mut j = start + 1;
    if r.text(j) == "(" {
        let mut depth = 0usize;
        while j < end {
            match r.text(j) {
                "(" => depth += 1,
                ")" => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                _ => {}
            }
            j += 1;
        }
        j += 1;
    }
    (j < end).then_some(j)
}

/// The innermost `(` or `[` still open before token `k` in the item.
fn unclosed(r: &Rec, start: usize, k: usize) -> Option<usize> {
    let mut stack = Vec::new();
    for j in start..k.min(r.toks.len()) {
        match r.text(j) {
            "(" | "[" | "{" => stack.push(j),
            ")" | "]" | "}" => {
                stack.pop();
            }
            _ => {}
        }
    }
    stack.last().copied().filter(|&j| r.text(j) != "{")
}

#[derive(PartialEq, Eq, Clone, Copy)]
enum BracketKind {
    Bounds,
    Other,
}

/// The innermost open bracket of the item before token `k`: a declaration's bounds or another.
fn in_brackets(r: &Rec, start: usize, k: usize) -> Option<BracketKind> {
    let mut stack: Vec<BracketKind> = Vec::new();
    for j in start..k.min(r.toks.len()) {
        match r.text(j) {
            "[" => {
                let prev = if j > 0 { r.text(j - 1) } else { "" };
                // Bounds follow a declared name or its dimensions; matrices follow `=`, `,`, ...
                let bounds = stack.is_empty()
                    && (r.is_word(j - 1) || prev == ")")
                    && !KEYWORDS.contains(&prev);
                stack.push(if bounds {
                    BracketKind::Bounds
                } else {
                    BracketKind::Other
                });
            }
            "(" | "{" => stack.push(BracketKind::Other),
            ")" | "]" | "}" => {
                stack.pop();
            }
            _ => {}
        }
    }
    stack.last().copied()
}

/// Whether token `k` can start an item of this kind (so a missing `;` is the likely mistake).
fn starts_item(r: &Rec, k: usize, kind: ItemKind) -> bool {
    let t = r.text(k);
    match kind {
        ItemKind::Decl(_) => t == "REAL" || t == "BOOL",
        ItemKind::Assign(_) => {
            (r.is_word(k) && !KEYWORDS.contains(&t) && matches!(r.text(k + 1), "=" | "("))
                || t == "FOR"
        }
        ItemKind::Must => t == "FOR",
    }
}

/// Where to resume after a broken item: at the token that starts the next item when only
/// its `;` is missing.
fn restart_at(
    r: &Rec,
    e: &pest::error::Error<Rule>,
    base: usize,
    start: usize,
    end: usize,
    kind: ItemKind,
) -> Option<usize> {
    let pos = base + err_pos(e);
    let k = tok_at(r, pos);
    let ex = expected(e);
    let new_line =
        k > 0 && k < r.toks.len() && r.src[r.span(k - 1).end..r.span(k).start].contains('\n');
    (k > start
        && k < end
        && ex.tokens.iter().any(|t| t == ";")
        && (starts_item(r, k, kind) || (new_line && !op_like(r.text(k)))))
    .then_some(k)
}

/// A whole-file pest error in words (used only when the recovering pass finds nothing).
pub(crate) fn pest_error(src: &str, e: &pest::error::Error<Rule>) -> Diagnostic {
    let pos = err_pos(e).min(src.len());
    let ex = expected(e);
    let mut words: Vec<String> = ex.tokens.iter().map(|t| format!("`{t}`")).collect();
    for r in &ex.rules {
        let w = describe_rule(*r).to_string();
        if !words.contains(&w) {
            words.push(w);
        }
    }
    if words.is_empty() {
        words.push("something else".into());
    }
    let end = src[pos..]
        .chars()
        .next()
        .map_or(pos, |c| pos + c.len_utf8());
    Diagnostic::error(
        format!("expected {}", or_list_owned(&words)),
        Span::new(pos, end),
    )
    .with_label("the parse stops here")
}

fn or_list(xs: &[&str]) -> String {
    let v: Vec<String> = xs.iter().map(|x| format!("`{x}`")).collect();
    or_list_owned(&v)
}

fn or_list_owned(v: &[String]) -> String {
    match v.len() {
        0 => String::new(),
        1 => v[0].clone(),
        n => format!("{} or {}", v[..n - 1].join(", "), v[n - 1]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions() {
        assert_eq!(suggest("CONTINOUS", &IMPL), Some("CONTINUOUS"));
        assert_eq!(suggest("Real", &["REAL", "BOOL"]), Some("REAL"));
        assert_eq!(suggest("xyz", &IMPL), None);
        assert_eq!(suggest("INPTU", &IFACE), Some("INPUT"));
    }
}
