//! A small tokenizer used beside the pest grammar: it collects comments (for `fmt`), finds lexical
//! errors (unterminated comments, stray characters, nesting too deep) before pest runs, and gives
//! the recovering pass its tokens. It mirrors the grammar's lexical rules.

use crate::ast::{Comment, CommentKind, Span};
use crate::diagnostic::Diagnostic;

/// Deepest bracket nesting accepted (`(`, `[`, `{` together). Real models stay below 20.
pub const MAX_NESTING: usize = 100;

/// What a token is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum TokKind {
    /// Identifier or keyword.
    Word,
    /// A number literal.
    Number,
    /// Operator or bracket.
    Punct,
    /// A character the language does not use.
    Invalid,
}

/// One token.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tok {
    pub kind: TokKind,
    pub span: Span,
}

/// The tokenizer's result.
pub(crate) struct Lexed {
    pub toks: Vec<Tok>,
    pub comments: Vec<Comment>,
    pub diags: Vec<Diagnostic>,
    /// An unterminated comment or too deep nesting: nothing after it is worth parsing.
    pub fatal: bool,
}

const PUNCT3: [&str; 1] = ["<->"];
const PUNCT2: [&str; 10] = ["<=", ">=", "==", "->", "<-", "&&", "||", ".*", "./", ".^"];
const PUNCT1: &[u8] = b"+-*/^<>=~!&|()[]{},;:";

pub(crate) fn lex(src: &str) -> Lexed {
    let mut lx = Lexer {
        src,
        b: src.as_bytes(),
        i: 0,
        depth: Vec::new(),
        out: Lexed {
            toks: Vec::new(),
            comments: Vec::new(),
            diags: Vec::new(),
            fatal: false,
        },
    };
    // a fatal error stops the scan where it is found
    while lx.i < lx.b.len() && !lx.out.fatal {
        lx.step();
    }
    lx.out
}

/// The scan's state: the position, the open brackets' starts, and what was found so far.
struct Lexer<'a> {
    src: &'a str,
    b: &'a [u8],
    i: usize,
    depth: Vec<usize>,
    out: Lexed,
}

impl Lexer<'_> {
    /// The byte `k` places ahead of the position.
    fn peek(&self, k: usize) -> Option<u8> {
        self.b.get(self.i + k).copied()
    }

    /// A token of `kind` from `start` to the position.
    fn push(&mut self, kind: TokKind, start: usize) {
        self.out.toks.push(Tok {
            kind,
            span: Span::new(start, self.i),
        });
    }

    /// Read what starts at the position: white space, a comment or one token.
    fn step(&mut self) {
        let c = self.b[self.i];
        if c.is_ascii_whitespace() || c == 0x0b {
            self.i += 1;
            return;
        }
        // A byte-order mark (files saved by some Windows editors) counts as white space.
        if self.src[self.i..].starts_with('\u{feff}') {
            self.i += 3;
            return;
        }
        match (c, self.peek(1)) {
            (b'/', Some(b'*')) => return self.block_comment(),
            (b'/', Some(b'/')) => return self.line_comment(),
            _ => {}
        }
        let start = self.i;
        if c.is_ascii_alphabetic() {
            while self
                .peek(0)
                .is_some_and(|d| d.is_ascii_alphanumeric() || d == b'_')
            {
                self.i += 1;
            }
            return self.push(TokKind::Word, start);
        }
        if c.is_ascii_digit() || (c == b'.' && self.peek(1).is_some_and(|d| d.is_ascii_digit())) {
            self.i = number_end(self.b, self.i);
            return self.push(TokKind::Number, start);
        }
        let rest = &self.src[self.i..];
        if let Some(p) = PUNCT3
            .iter()
            .chain(PUNCT2.iter())
            .find(|p| rest.starts_with(**p))
        {
            self.i += p.len();
            return self.push(TokKind::Punct, start);
        }
        if PUNCT1.contains(&c) {
            return self.punct(c);
        }
        self.invalid_run();
    }

    /// A `/* ... */` comment; unterminated, it is fatal.
    fn block_comment(&mut self) {
        let i = self.i;
        match self.src[i + 2..].find("*/") {
            Some(k) => {
                let end = i + 2 + k + 2;
                self.out.comments.push(Comment {
                    text: self.src[i..end].to_string(),
                    kind: CommentKind::Block,
                    span: Span::new(i, end),
                });
                self.i = end;
            }
            None => {
                self.out.diags.push(
                    Diagnostic::error("unterminated comment", Span::new(i, i + 2))
                        .with_label("this `/*` is never closed by `*/`")
                        .with_note("comments do not nest; close it with `*/`"),
                );
                self.out.fatal = true;
            }
        }
    }

    /// A `//` comment to the end of the line.
    fn line_comment(&mut self) {
        let (src, i) = (self.src, self.i);
        let end = src[i..].find('\n').map_or(src.len(), |k| i + k);
        // Trailing blanks (and a CR) are not part of the comment.
        let end = i + src[i..end].trim_end().len();
        self.out.comments.push(Comment {
            text: src[i..end].to_string(),
            kind: CommentKind::Line,
            span: Span::new(i, end),
        });
        self.i = end;
    }

    /// A one-character operator or bracket `c`; brackets nested too deep are fatal.
    fn punct(&mut self, c: u8) {
        let start = self.i;
        self.i += 1;
        match c {
            b'(' | b'[' | b'{' => {
                self.depth.push(start);
                if self.depth.len() > MAX_NESTING {
                    self.out.diags.push(
                        Diagnostic::error(
                            format!("brackets nested more than {MAX_NESTING} deep"),
                            Span::new(start, self.i),
                        )
                        .with_label("nesting limit exceeded here")
                        .with_note(
                            "split the expression with intermediate parameters or AUX variables",
                        ),
                    );
                    self.out.fatal = true;
                }
            }
            b')' | b']' | b'}' => {
                self.depth.pop();
            }
            _ => {}
        }
        self.push(TokKind::Punct, start);
    }

    /// A run of characters the language does not use: one error and one invalid token.
    fn invalid_run(&mut self) {
        let (src, b, n) = (self.src, self.b, self.b.len());
        let start = self.i;
        let mut i = start;
        while i < n {
            let ch = src[i..].chars().next().map_or(1, char::len_utf8);
            i += ch;
            if i >= n {
                break;
            }
            let d = b[i];
            if d.is_ascii_whitespace()
                || d.is_ascii_alphanumeric()
                || PUNCT1.contains(&d)
                || d == b'.'
            {
                break;
            }
        }
        self.i = i;
        let text = &src[start..i];
        self.out.diags.push(
            Diagnostic::error(
                format!(
                    "unexpected character{} `{text}`",
                    if text.chars().count() > 1 { "s" } else { "" }
                ),
                Span::new(start, i),
            )
            .with_label("not part of the language"),
        );
        self.push(TokKind::Invalid, start);
    }
}

/// End of a number starting at `i`, exactly as the grammar's `number` rule reads it.
fn number_end(b: &[u8], mut i: usize) -> usize {
    let n = b.len();
    if b[i] == b'.' {
        i += 1;
        while i < n && b[i].is_ascii_digit() {
            i += 1;
        }
    } else {
        while i < n && b[i].is_ascii_digit() {
            i += 1;
        }
        if i < n && b[i] == b'.' && !(i + 1 < n && matches!(b[i + 1], b'*' | b'/' | b'^')) {
            i += 1;
            while i < n && b[i].is_ascii_digit() {
                i += 1;
            }
        }
    }
    if i < n && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < n && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        if j < n && b[j].is_ascii_digit() {
            while j < n && b[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
        }
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(src: &str) -> Vec<&str> {
        lex(src)
            .toks
            .iter()
            .map(|t| &src[t.span.start..t.span.end])
            .collect()
    }

    #[test]
    fn numbers_and_operators() {
        assert_eq!(
            texts("5. .5 1e-3 1E3 2.*x a<->b c<-d x<=1"),
            vec![
                "5.", ".5", "1e-3", "1E3", "2", ".*", "x", "a", "<->", "b", "c", "<-", "d", "x",
                "<=", "1"
            ]
        );
    }

    #[test]
    fn comments_are_collected() {
        let l = lex("a /* b */ c // d\ne");
        assert_eq!(l.comments.len(), 2);
        assert_eq!(l.comments[1].text, "// d");
        assert_eq!(l.toks.len(), 3);
    }

    #[test]
    fn unterminated_comment_is_fatal() {
        let l = lex("a /* b");
        assert!(l.fatal);
        assert_eq!(l.diags.len(), 1);
    }
}
