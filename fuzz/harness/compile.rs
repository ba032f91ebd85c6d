//! The compiler's fuzz check: parse and compile models, and `check` the small ones (at most
//! [`MAX_CHECKED_COLUMNS`] columns), from two kinds of
//! input. Bytes that start with [`GENERATE`] drive the grammar-based generator
//! ([`gen::Model`]): a well-formed model without cycles, which must compile to an MLD that
//! `check` finds no counterexample in. Any other bytes are `.hys` text (byte mutations of the
//! seed models): they must compile or fail with located errors, never panic or report an
//! internal error.
//!
//! Shared by `fuzz/fuzz_targets/compile.rs` and the corpus replay in `tests/fuzz_replay.rs`.

#[path = "gen.rs"]
pub mod gen;

use compiler::check::{check, CheckOptions};
use compiler::expand::Limits;
use compiler::{compile_bytes, Options};
use dsl::diagnostic::Diagnostic;

/// First byte of an input for the generator (never the first byte of UTF-8 text).
pub const GENERATE: u8 = 0xff;

/// Expansion limits of the fuzz runs: small models only, so that one input takes milliseconds.
pub const LIMITS: Limits = Limits {
    max_elements: 2_000,
    max_items: 2_000,
};

/// Most MLD columns (x, u, d, z) of a model that is checked.
pub const MAX_CHECKED_COLUMNS: usize = 40;

/// `check` settings of the fuzz runs: few samples, a small search.
fn check_options() -> CheckOptions {
    CheckOptions {
        samples: 20,
        max_nodes: 2_000,
        ..CheckOptions::default()
    }
}

/// The `.hys` text `data` stands for: the generated model's text, or `data` itself.
pub fn source(data: &[u8]) -> Option<(Vec<u8>, bool)> {
    match data.split_first() {
        Some((&GENERATE, rest)) => {
            let mut u = arbitrary::Unstructured::new(rest);
            let model = gen::Model::generate(&mut u).ok()?;
            let tighten = u.arbitrary().unwrap_or(false);
            Some((model.to_string().into_bytes(), tighten))
        }
        _ => Some((data.to_vec(), false)),
    }
}

fn well_formed(diags: &[Diagnostic], len: usize) {
    for d in diags {
        assert!(!d.message.contains("internal error"), "{}", d.message);
        assert!(
            d.span.start <= d.span.end && d.span.end <= len,
            "span {:?} outside the text: {}",
            d.span,
            d.message
        );
    }
}

/// Check the compiler on `data`; panics (the fuzzer's finding) when an invariant fails.
pub fn run(data: &[u8]) {
    let Some((text, tighten)) = source(data) else {
        return;
    };
    let generated = data.first() == Some(&GENERATE);
    let opts = Options {
        tighten,
        limits: LIMITS,
        ..Options::default()
    };
    let shown = String::from_utf8_lossy(&text).into_owned();
    match compile_bytes(&text, "fuzz.hys", &opts) {
        Err(e) => {
            well_formed(&e.all_diagnostics(), text.len());
            assert!(e.errors() > 0, "a failure without an error");
            let _ = e.render("fuzz.hys", &shown, false);
        }
        Ok(c) => {
            well_formed(&c.all_warnings(), text.len());
            // `check` only on small models: on the largest seeds (models/uav_formation.hys) it
            // takes a third of a second, which a loaded machine stretches past the timeout.
            let m = &c.mld;
            if m.nx + m.nu + m.nd + m.nz > MAX_CHECKED_COLUMNS {
                return;
            }
            let report = check(&c.model, &c.mld, &check_options());
            let _ = report.to_text();
            if generated {
                assert!(
                    report.failure.is_none(),
                    "check failed on a generated model:\n{shown}\n{}",
                    report.to_text()
                );
            }
        }
    }
}
