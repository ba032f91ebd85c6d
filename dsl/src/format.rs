//! The canonical layout of a `.hys` file (`hysc fmt`): two-space indentation, one declaration or
//! item per line, one space around `+ - <= & | ->` and the like, none around `* / ^ :`, `~` for
//! `!`, `&` for `&&`, `|` for `||`, numbers exactly as written, parentheses exactly as written.
//! Every comment is kept: comments between items stay on their own lines, a comment after an item
//! on the same line stays there, a comment inside an item moves to the line after it.

use crate::ast::display::{write_expr, write_legacy, write_list};
use crate::ast::*;
use crate::lexer::{lex, Tok};

fn decl_to_string(d: &Decl) -> String {
    let mut s = String::from(match d.ty {
        ScalarType::Real => "REAL ",
        ScalarType::Bool => "BOOL ",
    });
    for (i, v) in d.vars.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(&v.name.name);
        if !v.dims.is_empty() {
            s.push('(');
            write_list(&mut s, &v.dims);
            s.push(')');
        }
        if let Some(b) = &v.bounds {
            s.push_str(" [");
            for (k, (lo, hi)) in b.rows.iter().enumerate() {
                if k > 0 {
                    s.push_str("; ");
                }
                write_expr(&mut s, lo);
                s.push_str(", ");
                write_expr(&mut s, hi);
            }
            s.push(']');
        }
        if let Some(v) = &v.value {
            s.push_str(" = ");
            write_expr(&mut s, v);
        }
    }
    s.push(';');
    s
}

fn item_to_string(it: &Item) -> String {
    let mut s = String::new();
    match it {
        Item::Assign(a) => {
            s.push_str(&a.lhs.name.name);
            if !a.lhs.indices.is_empty() {
                s.push('(');
                write_list(&mut s, &a.lhs.indices);
                s.push(')');
            }
            s.push_str(" = ");
            write_expr(&mut s, &a.rhs);
            if let Some(lb) = &a.legacy_bounds {
                s.push(' ');
                write_legacy(&mut s, lb);
            }
        }
        Item::Must(m) => write_expr(&mut s, &m.expr),
    }
    s.push(';');
    s
}

struct Fmt<'a> {
    src: &'a str,
    comments: &'a [Comment],
    next: usize,
    toks: Vec<Tok>,
    out: String,
    depth: usize,
    /// Lines emitted so far: indentation, code, trailing comment.
    lines: Vec<(usize, String, Option<String>)>,
}

impl Fmt<'_> {
    fn line(&mut self, text: &str) {
        self.line_with(text, None);
    }

    fn line_with(&mut self, text: &str, comment: Option<String>) {
        for _ in 0..self.depth {
            self.out.push_str("  ");
        }
        self.out.push_str(text);
        self.out.push('\n');
        self.lines.push((self.depth, text.to_string(), comment));
    }

    /// The output with trailing comments of consecutive lines aligned in one column.
    fn render(&self) -> String {
        let mut out = String::new();
        let n = self.lines.len();
        let mut i = 0;
        while i < n {
            if self.lines[i].2.is_none() {
                let (d, code, _) = &self.lines[i];
                push_line(&mut out, *d, code, None, 0);
                i += 1;
                continue;
            }
            let mut j = i;
            let mut width = 0;
            while j < n && self.lines[j].2.is_some() && !self.lines[j].1.is_empty() {
                width = width.max(2 * self.lines[j].0 + self.lines[j].1.len());
                j += 1;
            }
            if j == i {
                j = i + 1;
            }
            for (d, code, c) in &self.lines[i..j] {
                push_line(&mut out, *d, code, c.as_deref(), width);
            }
            i = j;
        }
        out
    }

    /// A blank line if the source had one just before `pos` (after the previous text).
    fn blank_before(&mut self, pos: usize) {
        let before = &self.src[..pos.min(self.src.len())];
        let trimmed = before.trim_end_matches([' ', '\t', '\r']);
        if let Some(rest) = trimmed.strip_suffix('\n') {
            if rest.trim_end_matches([' ', '\t', '\r']).ends_with('\n')
                && !self.out.is_empty()
                && !self.out.ends_with("{\n")
                && !self.out.ends_with("\n\n")
            {
                self.out.push('\n');
                self.lines.push((0, String::new(), None));
            }
        }
    }

    /// Emits, on their own lines, the comments that start before `pos`.
    fn flush_before(&mut self, pos: usize) {
        while self.next < self.comments.len() && self.comments[self.next].span.start < pos {
            let c = &self.comments[self.next];
            self.blank_before(c.span.start);
            let text = c.text.trim_end().to_string();
            self.line(&text);
            self.next += 1;
        }
    }

    /// Emits a unit standing at `span` in the source, with its trailing same-line comment.
    fn unit(&mut self, span: Span, text: &str) {
        self.flush_before(span.start);
        self.blank_before(span.start);
        let c = self.trailing(span.end);
        self.line_with(text, c);
    }

    /// The comments after `end` on the same source line, joined.
    fn trailing(&mut self, end: usize) -> Option<String> {
        let mut t = String::new();
        self.trailing_into(end, &mut t);
        (!t.is_empty()).then_some(t)
    }

    fn trailing_into(&mut self, end: usize, t: &mut String) {
        while self.next < self.comments.len() {
            let c = &self.comments[self.next];
            if c.span.start < end {
                return;
            }
            let between = &self.src[end.min(c.span.start)..c.span.start];
            if !between.chars().all(|ch| ch == ' ' || ch == '\t') || c.text.contains('\n') {
                return;
            }
            if !t.is_empty() {
                t.push(' ');
            }
            t.push_str(c.text.trim_end());
            self.next += 1;
            if c.kind == CommentKind::Line {
                return;
            }
        }
    }

    /// The first token with this text at or after `pos`.
    fn tok_at_or_after(&self, pos: usize, text: &str) -> Option<Span> {
        let k = self.toks.partition_point(|t| t.span.start < pos);
        self.toks[k..]
            .iter()
            .find(|t| &self.src[t.span.start..t.span.end] == text)
            .map(|t| t.span)
    }

    /// The end of the `{` that opens a block whose keyword starts at `pos`.
    fn header_end(&self, pos: usize) -> usize {
        self.tok_at_or_after(pos, "{").map_or(pos, |s| s.end)
    }

    fn open(&mut self, start: usize, text: &str) {
        let end = self.header_end(start);
        self.unit(Span::new(start, end), &format!("{text} {{"));
        self.depth += 1;
    }

    fn close(&mut self, close_start: usize) {
        self.flush_before(close_start);
        self.depth = self.depth.saturating_sub(1);
        let c = self.trailing(close_start + 1);
        self.line_with("}", c);
    }

    /// Whether a comment starts inside `span`.
    fn has_comment_in(&self, span: Span) -> bool {
        self.comments[self.next..]
            .iter()
            .any(|c| c.span.start >= span.start && c.span.start < span.end)
    }

    fn decls(&mut self, head: &str, span: Span, decls: &[Decl]) {
        if decls.is_empty() && !self.has_comment_in(span) {
            let end = span.end;
            self.unit(Span::new(span.start, end), &format!("{head} {{ }}"));
            return;
        }
        self.open(span.start, head);
        for d in decls {
            self.unit(d.span, &decl_to_string(d));
        }
        self.close(span.end.saturating_sub(1));
    }

    fn stmts(&mut self, stmts: &[Stmt]) {
        for s in stmts {
            match s {
                Stmt::Item(it) => {
                    let sp = match it {
                        Item::Assign(a) => a.span,
                        Item::Must(m) => m.span,
                    };
                    self.unit(sp, &item_to_string(it));
                }
                Stmt::For(f) => {
                    let head = format!("FOR ({} = {})", f.var.name, f.range);
                    self.open(f.span.start, &head);
                    self.stmts(&f.body);
                    self.close(f.span.end.saturating_sub(1));
                }
            }
        }
    }
}

/// The canonical layout of `ast`, whose comments and positions refer to `source`. Formatting the
/// result again gives the same text, and parsing it gives the same AST up to spans.
pub fn format(ast: &Ast, source: &str) -> String {
    let mut comments = ast.comments.clone();
    comments.sort_by_key(|c| c.span.start);
    let mut f = Fmt {
        src: source,
        comments: &comments,
        next: 0,
        toks: lex(source).toks,
        out: String::new(),
        depth: 0,
        lines: Vec::new(),
    };
    let sys = &ast.system;
    f.open(sys.span.start, &format!("SYSTEM {}", sys.name.name));
    let iface_kw = f.tok_at_or_after(sys.span.start, "INTERFACE");
    let impl_kw = f.tok_at_or_after(sys.span.start, "IMPLEMENTATION");
    let sys_close = sys.span.end.saturating_sub(1);
    if !sys.interface.is_empty() || iface_kw.is_some() {
        let start = iface_kw.map_or_else(
            || {
                sys.interface
                    .first()
                    .map_or(sys.span.start, |s| s.span.start)
            },
            |s| s.start,
        );
        f.open(start, "INTERFACE");
        for s in &sys.interface {
            let head = match s.kind {
                InterfaceKind::State => "STATE",
                InterfaceKind::Input => "INPUT",
                InterfaceKind::Output => "OUTPUT",
                InterfaceKind::Parameter => "PARAMETER",
            };
            f.decls(head, s.span, &s.decls);
        }
        // The INTERFACE block's `}`: the last `}` before IMPLEMENTATION (or the system's end).
        let limit = match impl_kw {
            Some(k) if k.start > start => k.start,
            _ => sys_close,
        };
        let k = f.toks.partition_point(|t| t.span.start < limit);
        let close = f.toks[..k]
            .iter()
            .rev()
            .find(|t| &source[t.span.start..t.span.end] == "}")
            .map_or(limit, |t| t.span.start);
        f.close(close.max(start));
    }
    if !sys.implementation.is_empty() || impl_kw.is_some() {
        let start = impl_kw.map_or_else(
            || {
                sys.implementation
                    .first()
                    .map_or(sys.span.start, |s| s.span.start)
            },
            |s| s.start,
        );
        f.open(start, "IMPLEMENTATION");
        for s in &sys.implementation {
            let head = s.kind.keyword();
            match &s.body {
                SectionBody::Decls(d) => f.decls(head, s.span, d),
                SectionBody::Stmts(st) => {
                    if st.is_empty() && !f.has_comment_in(s.span) {
                        f.unit(s.span, &format!("{head} {{ }}"));
                    } else {
                        f.open(s.span.start, head);
                        f.stmts(st);
                        f.close(s.span.end.saturating_sub(1));
                    }
                }
            }
        }
        let k = f.toks.partition_point(|t| t.span.start < sys_close);
        let close = f.toks[..k]
            .iter()
            .rev()
            .find(|t| &source[t.span.start..t.span.end] == "}")
            .map_or(sys_close, |t| t.span.start);
        f.close(close.max(start));
    }
    f.close(sys_close);
    f.flush_before(usize::MAX);
    f.render()
}

fn push_line(out: &mut String, depth: usize, code: &str, comment: Option<&str>, width: usize) {
    let start = out.len();
    for _ in 0..depth {
        out.push_str("  ");
    }
    out.push_str(code);
    if let Some(c) = comment {
        let used = out.len() - start;
        let pad = if code.is_empty() {
            0
        } else {
            width.saturating_sub(used) + 1
        };
        out.extend(std::iter::repeat_n(' ', pad));
        out.push_str(c);
    }
    out.push('\n');
}

/// A copy of `ast` with every span set to `0..0` and no stray `;` (layout, which `fmt` removes):
/// two parses of the same model in different layouts compare equal after this.
pub fn strip_spans(ast: &Ast) -> Ast {
    let mut a = ast.clone();
    let z = Span::default();
    for c in &mut a.comments {
        c.span = z;
    }
    let s = &mut a.system;
    s.span = z;
    s.name.span = z;
    for sec in &mut s.interface {
        sec.span = z;
        sec.decls.iter_mut().for_each(strip_decl);
    }
    for sec in &mut s.implementation {
        sec.span = z;
        sec.stray_semicolon = None;
        match &mut sec.body {
            SectionBody::Decls(d) => d.iter_mut().for_each(strip_decl),
            SectionBody::Stmts(st) => st.iter_mut().for_each(strip_stmt),
        }
    }
    a
}

fn strip_decl(d: &mut Decl) {
    d.span = Span::default();
    for v in &mut d.vars {
        v.span = Span::default();
        v.name.span = Span::default();
        v.dims.iter_mut().for_each(strip_expr);
        if let Some(b) = &mut v.bounds {
            b.span = Span::default();
            for (lo, hi) in &mut b.rows {
                strip_expr(lo);
                strip_expr(hi);
            }
        }
        if let Some(e) = &mut v.value {
            strip_expr(e);
        }
    }
}

fn strip_legacy(lb: &mut LegacyBounds) {
    lb.span = Span::default();
    strip_expr(&mut lb.min);
    strip_expr(&mut lb.max);
    if let Some(e) = &mut lb.eps {
        strip_expr(e);
    }
}

fn strip_stmt(s: &mut Stmt) {
    match s {
        Stmt::Item(Item::Assign(a)) => {
            a.span = Span::default();
            a.lhs.span = Span::default();
            a.lhs.name.span = Span::default();
            a.lhs.indices.iter_mut().for_each(strip_expr);
            strip_expr(&mut a.rhs);
            if let Some(lb) = &mut a.legacy_bounds {
                strip_legacy(lb);
            }
        }
        Stmt::Item(Item::Must(m)) => {
            m.span = Span::default();
            strip_expr(&mut m.expr);
        }
        Stmt::For(f) => {
            f.span = Span::default();
            f.var.span = Span::default();
            strip_expr(&mut f.range);
            f.body.iter_mut().for_each(strip_stmt);
        }
    }
}

fn strip_expr(e: &mut Expr) {
    e.span = Span::default();
    match &mut e.kind {
        ExprKind::Number { .. } | ExprKind::Bool(_) => {}
        ExprKind::Name(id) => id.span = Span::default(),
        ExprKind::Call { name, args } => {
            name.span = Span::default();
            args.iter_mut().for_each(strip_expr);
        }
        ExprKind::Unary { expr, .. } | ExprKind::Cast { expr, .. } | ExprKind::Paren(expr) => {
            strip_expr(expr)
        }
        ExprKind::Binary { lhs, rhs, .. } => {
            strip_expr(lhs);
            strip_expr(rhs);
        }
        ExprKind::Matrix(rows) => rows.iter_mut().flatten().for_each(strip_expr),
        ExprKind::Range { start, step, end } => {
            strip_expr(start);
            if let Some(s) = step {
                strip_expr(s);
            }
            strip_expr(end);
        }
        ExprKind::IfThenElse {
            cond,
            then,
            then_bounds,
            otherwise,
            else_bounds,
        } => {
            strip_expr(cond);
            strip_expr(then);
            if let Some(o) = otherwise {
                strip_expr(o);
            }
            for lb in [then_bounds, else_bounds].into_iter().flatten() {
                strip_legacy(lb);
            }
        }
    }
}
