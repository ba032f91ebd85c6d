//! The `.hys` language front end: pest grammar, spanned AST, diagnostics and the canonical
//! formatter. Entry point: [`parse`].
#![warn(missing_docs)]

pub mod ast;
pub mod diagnostic;
pub mod format;
mod lexer;
mod parser;
mod recover;
pub mod suggest;

pub use lexer::MAX_NESTING;
pub use parser::MAX_EXPR_DEPTH;

use ast::{Ast, Span};
use diagnostic::Diagnostic;
use parser::{Builder, HysParser, Rule};
use pest::Parser as _;

/// What [`parse`] returns: the AST when there is no error, and every diagnostic (errors and
/// warnings) in source order.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseOutput {
    /// `Some` iff `diagnostics` holds no error.
    pub ast: Option<Ast>,
    /// Errors and warnings, sorted by position.
    pub diagnostics: Vec<Diagnostic>,
}

/// Stack given to the parsing thread: pest and the AST builder recurse once per nesting level.
const PARSE_STACK: usize = 64 << 20;

/// Parses a `.hys` source. Never panics; `file` is only used in messages of later stages.
pub fn parse(source: &str, file: &str) -> ParseOutput {
    let _ = file;
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .name("hys-parse".into())
            .stack_size(PARSE_STACK)
            .spawn_scoped(s, || parse_here(source))
            .ok()
            .and_then(|h| h.join().ok())
    })
    .unwrap_or_else(|| ParseOutput {
        ast: None,
        diagnostics: vec![Diagnostic::error(
            "internal error: the parser failed on this input",
            Span::new(0, 0),
        )],
    })
}

/// Parses bytes: input that is not UTF-8 is a located error.
pub fn parse_bytes(bytes: &[u8], file: &str) -> ParseOutput {
    match std::str::from_utf8(bytes) {
        Ok(s) => parse(s, file),
        Err(e) => {
            let at = e.valid_up_to();
            let len = e.error_len().unwrap_or(bytes.len() - at).max(1);
            let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
            let col = at
                - bytes[..at]
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |p| p + 1)
                + 1;
            let bad: Vec<String> = bytes[at..(at + len).min(bytes.len())]
                .iter()
                .map(|b| format!("0x{b:02x}"))
                .collect();
            ParseOutput {
                ast: None,
                diagnostics: vec![Diagnostic::error(
                    format!(
                        "the file is not valid UTF-8: byte {} at line {line}, column {col}",
                        bad.join(" ")
                    ),
                    Span::new(at, at + len),
                )
                .with_note("save the file as UTF-8 (plain ASCII is UTF-8)")],
            }
        }
    }
}

/// The parse on the current thread.
fn parse_here(src: &str) -> ParseOutput {
    let lexed = lexer::lex(src);
    let mut diags = lexed.diags.clone();
    if lexed.fatal {
        return finish(None, diags);
    }
    if lexed.toks.is_empty() {
        diags.push(
            Diagnostic::error("the file is empty", Span::new(0, 0))
                .with_label("expected `SYSTEM name { ... }`")
                .with_note("a .hys file holds one `SYSTEM name { INTERFACE { ... } IMPLEMENTATION { ... } }`"),
        );
        return finish(None, diags);
    }
    match HysParser::parse(Rule::file, src) {
        Ok(mut pairs) if diags.is_empty() => {
            let ends: Vec<usize> = lexed.toks.iter().map(|t| t.span.end).collect();
            let mut b = Builder::new(src, &ends);
            let system = pairs.next().and_then(|p| b.file(p));
            diags.extend(b.diags);
            let ast = system.map(|system| Ast {
                system,
                comments: lexed.comments,
            });
            finish(ast, diags)
        }
        other => {
            let mut rec = recover::recover(src, &lexed);
            if !diagnostic::has_errors(&rec) && !diagnostic::has_errors(&diags) {
                // The recovering pass found nothing: report pest's own error in words.
                if let Err(e) = other {
                    rec.push(recover::pest_error(src, &e));
                }
            }
            diags.extend(rec);
            finish(None, diags)
        }
    }
}

fn finish(ast: Option<Ast>, mut diags: Vec<Diagnostic>) -> ParseOutput {
    diags.sort_by_key(|d| (d.span.start, d.span.end));
    diags.dedup();
    let ast = if diagnostic::has_errors(&diags) {
        None
    } else {
        ast
    };
    ParseOutput {
        ast,
        diagnostics: diags,
    }
}
