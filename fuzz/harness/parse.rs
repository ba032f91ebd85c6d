//! The `.hys` parser's fuzz check: any bytes give a clean result (an AST without errors) or
//! clean errors, never a panic, a stack overflow or an internal error; a parsed AST formats,
//! and the formatted text parses to the same AST up to spans.
//!
//! Shared by `fuzz/fuzz_targets/parse.rs` and the corpus replay in `tests/fuzz_replay.rs`.

/// Check the parser on `data`; panics (the fuzzer's finding) when an invariant fails.
pub fn run(data: &[u8]) {
    let out = dsl::parse_bytes(data, "fuzz.hys");
    let errors = out.diagnostics.iter().filter(|d| d.is_error()).count();
    assert_eq!(out.ast.is_some(), errors == 0);
    for d in &out.diagnostics {
        assert!(!d.message.contains("internal error"), "{}", d.message);
        assert!(d.span.start <= d.span.end && d.span.end <= data.len());
    }
    let text = String::from_utf8_lossy(data);
    let _ = dsl::diagnostic::render(&out.diagnostics, "fuzz.hys", &text, false);
    if let Some(ast) = out.ast {
        let formatted = dsl::format::format(&ast, &text);
        let again = dsl::parse(&formatted, "fuzz.hys");
        let back = again.ast.expect("formatted text parses");
        assert!(
            dsl::format::strip_spans(&back) == dsl::format::strip_spans(&ast),
            "fmt changed the model"
        );
    }
}
