//! Diagnostics of every stage (parser, compiler, runtime inputs) and the one place they are
//! rendered: `file:line:col`, the source line with the span underlined, notes and help.

use crate::ast::Span;

mod window;
use serde::{Deserialize, Serialize};

/// Error or warning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Severity {
    /// Stops the stage from producing a result.
    Error,
    /// Reported; the result is still produced.
    Warning,
}

/// A secondary location with its own message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Label {
    /// Where.
    pub span: Span,
    /// What about it.
    pub message: String,
}

/// One problem found in a source file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// The headline in plain words ("expected `;` after the declaration of `x`").
    pub message: String,
    /// The primary location.
    pub span: Span,
    /// Text under the primary underline (may be empty).
    pub label: String,
    /// Other relevant locations.
    pub secondary: Vec<Label>,
    /// Notes and suggestions (`help: did you mean `CONTINUOUS`?`).
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// An error at `span`.
    pub fn error(message: impl Into<String>, span: Span) -> Self {
        Diagnostic {
            severity: Severity::Error,
            message: message.into(),
            span,
            label: String::new(),
            secondary: Vec::new(),
            notes: Vec::new(),
        }
    }
    /// A warning at `span`.
    pub fn warning(message: impl Into<String>, span: Span) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(message, span)
        }
    }
    /// Sets the text under the primary underline.
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }
    /// Adds a secondary location.
    pub fn with_secondary(mut self, span: Span, message: impl Into<String>) -> Self {
        self.secondary.push(Label {
            span,
            message: message.into(),
        });
        self
    }
    /// Adds a note or suggestion line.
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }
    /// Whether this is an error.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// Render diagnostics as text: `file:line:col`, the source line with the span underlined, the
/// label, secondary labels and notes (codespan-reporting). ANSI colour only when `color` is true.
/// A source line longer than 160 characters is shown as a window of about 100 characters around
/// the spans on it, its cut ends marked `…`.
pub fn render(diags: &[Diagnostic], file: &str, source: &str, color: bool) -> String {
    use codespan_reporting::diagnostic as cs;
    use codespan_reporting::files::SimpleFile;
    use codespan_reporting::term;
    use codespan_reporting::term::termcolor::{Ansi, NoColor};

    let files = SimpleFile::new(file, source);
    let config = term::Config::default();
    let clamp = |s: Span| -> std::ops::Range<usize> {
        let mut start = s.start.min(source.len());
        let mut end = s.end.clamp(start, source.len());
        while !source.is_char_boundary(start) {
            start -= 1;
        }
        while !source.is_char_boundary(end) {
            end += 1;
        }
        start..end
    };
    let mut buf: Vec<u8> = Vec::new();
    for d in diags {
        let ranges: Vec<std::ops::Range<usize>> = std::iter::once(d.span)
            .chain(d.secondary.iter().map(|l| l.span))
            .map(clamp)
            .collect();
        // A long line is shown as a window around the spans (line and column unchanged).
        let windowed = window::Windowed::new(file, source, &ranges);
        let at = |r: std::ops::Range<usize>| match &windowed {
            Some(w) => w.map(r),
            None => r,
        };
        let mut labels = vec![cs::Label::primary((), at(ranges[0].clone())).with_message(&d.label)];
        for (l, r) in d.secondary.iter().zip(&ranges[1..]) {
            labels.push(cs::Label::secondary((), at(r.clone())).with_message(&l.message));
        }
        let diag = match d.severity {
            Severity::Error => cs::Diagnostic::error(),
            Severity::Warning => cs::Diagnostic::warning(),
        }
        .with_message(&d.message)
        .with_labels(labels)
        .with_notes(d.notes.clone());
        let res = match (&windowed, color) {
            (Some(f), true) => term::emit(&mut Ansi::new(&mut buf), &config, f, &diag),
            (Some(f), false) => term::emit(&mut NoColor::new(&mut buf), &config, f, &diag),
            (None, true) => term::emit(&mut Ansi::new(&mut buf), &config, &files, &diag),
            (None, false) => term::emit(&mut NoColor::new(&mut buf), &config, &files, &diag),
        };
        if res.is_err() {
            // Cannot happen with a single in-memory file and clamped spans; keep the message.
            buf.extend_from_slice(format!("{file}: {}\n", d.message).as_bytes());
        }
    }
    String::from_utf8_lossy(&buf).into_owned()
}

/// Whether any diagnostic is an error.
pub fn has_errors(diags: &[Diagnostic]) -> bool {
    diags.iter().any(Diagnostic::is_error)
}
