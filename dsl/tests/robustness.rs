//! The parser never panics and never overflows the stack: deep nesting, long chains and
//! mutated models give a result or a clean, located error.

mod common;

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::time::{Duration, Instant};

/// A parse of a mutated model slower than this (twice in a row) fails the test.
const SLOW_PARSE: Duration = Duration::from_millis(300);

/// The time one parse of `bytes` takes.
fn timed(bytes: &[u8]) -> Duration {
    let t0 = Instant::now();
    let _ = dsl::parse_bytes(bytes, "m.hys");
    t0.elapsed()
}

/// The file name of a model path without folders and extension.
fn stem(path: &str) -> String {
    std::path::Path::new(path)
        .file_stem()
        .map_or_else(|| "model".into(), |s| s.to_string_lossy().into_owned())
}

/// Parses bytes and checks the result is clean: an AST without errors, or errors without an
/// AST; no internal error; every span inside the text; rendering works.
fn clean(bytes: &[u8], what: &str) -> dsl::ParseOutput {
    let out = dsl::parse_bytes(bytes, "m.hys");
    let errors = out.diagnostics.iter().filter(|d| d.is_error()).count();
    assert_eq!(out.ast.is_some(), errors == 0, "{what}: ast iff no error");
    for d in &out.diagnostics {
        assert!(
            !d.message.contains("internal error"),
            "{what}: {}",
            d.message
        );
        assert!(
            d.span.start <= d.span.end && d.span.end <= bytes.len(),
            "{what}: span {:?}",
            d.span
        );
        assert!(
            !d.message.contains('_') || !d.message.contains("_expr"),
            "{what}: rule name in {}",
            d.message
        );
    }
    let text = String::from_utf8_lossy(bytes);
    let _ = dsl::diagnostic::render(&out.diagnostics, "m.hys", &text, false);
    if let Some(ast) = &out.ast {
        let _ = serde_json::to_string(ast).expect("serialisable");
        let _ = dsl::format::format(ast, &text);
    }
    out
}

fn wrap(rhs: &str) -> String {
    format!("SYSTEM t {{ INTERFACE {{ STATE {{ REAL x [-1, 1]; }} }} IMPLEMENTATION {{ CONTINUOUS {{ x = {rhs}; }} }} }}")
}

#[test]
fn twenty_thousand_parentheses() {
    let src = wrap(&format!("{}x{}", "(".repeat(20_000), ")".repeat(20_000)));
    let out = clean(src.as_bytes(), "parens");
    assert!(out.ast.is_none());
    assert!(
        out.diagnostics[0].message.contains("nested"),
        "{}",
        out.diagnostics[0].message
    );
    // Unbalanced, and mixed brackets.
    clean(wrap(&"(".repeat(20_000)).as_bytes(), "open parens");
    clean(wrap(&"[(".repeat(10_000)).as_bytes(), "mixed");
    clean(wrap(&"{".repeat(20_000)).as_bytes(), "braces");
}

#[test]
fn moderate_nesting_parses() {
    let n = dsl::MAX_NESTING - 20;
    let src = wrap(&format!("{}x{}", "(-".repeat(n), ")".repeat(n)));
    assert!(clean(src.as_bytes(), "nesting").ast.is_some());
}

#[test]
fn long_prefix_and_infix_chains() {
    for rhs in [
        format!("{}x", "-".repeat(50_000)),
        format!("{}x", "~".repeat(50_000)),
        vec!["x"; 50_000].join(" + "),
        vec!["x"; 50_000].join(" <= "),
        format!("2{}", "^2".repeat(50_000)),
    ] {
        let out = clean(wrap(&rhs).as_bytes(), "chain");
        assert!(
            out.ast.is_none(),
            "deeper than MAX_EXPR_DEPTH must be refused"
        );
    }
    // Within the limit: accepted.
    // Long sums are common in generated models: thousands of terms must parse. Serialising
    // and formatting such a tree recurse once per term, so (like `hysc`) use a large stack.
    let ok = vec!["x"; 5_000].join(" + ");
    let parsed = std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(move || clean(wrap(&ok).as_bytes(), "sum").ast.is_some())
        .unwrap()
        .join()
        .unwrap();
    assert!(parsed);
}

/// Byte flips, truncations, insertions and deletions of every model: a bounded number each.
#[test]
fn mutated_models_never_panic() {
    let models = common::models();
    assert!(!models.is_empty());
    let snippets: [&[u8]; 14] = [
        b";",
        b"}",
        b"{",
        b"(",
        b")",
        b"[",
        b"/*",
        b"*/",
        b"//",
        b"==",
        b"IF",
        b"FOR (i = 1:N) {",
        b"\xff",
        b"\xe2\x82",
    ];
    let mut rng = SmallRng::seed_from_u64(0x5eed);
    let mut broken = 0usize;
    let mut total = 0usize;
    let mut slow = Vec::new();
    for (name, bytes) in &models {
        for k in 0..25 {
            let mut m = bytes.clone();
            let at = rng.random_range(0..m.len().max(1));
            match k % 5 {
                0 => m[at] = rng.random(),
                1 => m.truncate(at),
                2 => {
                    let s = snippets[rng.random_range(0..snippets.len())];
                    m.splice(at..at, s.iter().copied());
                }
                3 => {
                    let end = (at + rng.random_range(1..40)).min(m.len());
                    m.drain(at..end);
                }
                _ => {
                    // Swap two random lines' worth of bytes.
                    let b = rng.random_range(0..m.len().max(1));
                    m.swap(at, b);
                }
            }
            let t0 = Instant::now();
            let out = clean(&m, &format!("{name} mutation {k}"));
            // Slow twice in a row: the parse, not a busy machine.
            if t0.elapsed() > SLOW_PARSE && timed(&m) > SLOW_PARSE {
                let file = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
                    .join(format!("slow-{}-{k}.hys", stem(name)));
                std::fs::write(&file, &m).unwrap();
                slow.push(format!("{name} mutation {k} ({})", file.display()));
            }
            total += 1;
            if out.ast.is_none() {
                broken += 1;
            }
        }
    }
    assert!(
        slow.is_empty(),
        "parses slower than {SLOW_PARSE:?}: {}",
        slow.join(", ")
    );
    // Most mutations break a model; a test where none does would test nothing.
    assert!(
        broken * 2 > total,
        "{broken} of {total} mutations were rejected"
    );
}

/// Random printable noise and random token soup.
#[test]
fn noise_never_panics() {
    let mut rng = SmallRng::seed_from_u64(7);
    let toks = [
        "SYSTEM",
        "INTERFACE",
        "IMPLEMENTATION",
        "STATE",
        "AD",
        "DA",
        "MUST",
        "REAL",
        "BOOL",
        "IF",
        "THEN",
        "ELSE",
        "FOR",
        "x",
        "1",
        "=",
        "==",
        "<=",
        "->",
        "|",
        "&",
        "~",
        "(",
        ")",
        "[",
        "]",
        "{",
        "}",
        ";",
        ",",
        ":",
        "+",
        "-",
        "*",
        "/",
        "^",
        "/*",
        "*/",
        "//",
        "\n",
    ];
    for _ in 0..300 {
        let n = rng.random_range(0..200);
        let s: Vec<&str> = (0..n)
            .map(|_| toks[rng.random_range(0..toks.len())])
            .collect();
        clean(s.join(" ").as_bytes(), "token soup");
        let bytes: Vec<u8> = (0..n).map(|_| rng.random()).collect();
        clean(&bytes, "bytes");
    }
}
