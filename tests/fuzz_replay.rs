//! Replays the committed fuzz corpora (`fuzz/corpus/TARGET/*`) through the same checks the
//! cargo-fuzz targets run (`fuzz/harness/*.rs`), so that every input the campaigns kept,
//! regressions included, is rerun by `cargo test`. Bounded: at most [`MAX_INPUTS`] inputs of at
//! most [`MAX_LEN`] bytes per target (the corpora are minimized sets well under both).

#[path = "../fuzz/harness/compile.rs"]
mod compile;
#[path = "../fuzz/harness/lp.rs"]
mod lp;
#[path = "../fuzz/harness/parse.rs"]
mod parse;
#[path = "../fuzz/harness/scenario.rs"]
mod scenario;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

/// Most inputs replayed per target.
const MAX_INPUTS: usize = 400;
/// Longest input replayed (the campaigns' `-max_len`).
const MAX_LEN: usize = 16_384;

fn corpus(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Run `check` on every input of `target`'s corpus; fail with the names of those that panic.
fn replay(target: &str, check: fn(&[u8])) {
    let files = corpus(target);
    assert!(!files.is_empty(), "the {target} corpus is empty");
    assert!(
        files.len() <= MAX_INPUTS,
        "the {target} corpus has {} inputs (at most {MAX_INPUTS}: minimize it with cargo fuzz cmin)",
        files.len()
    );
    let mut failed = Vec::new();
    for f in &files {
        let data = std::fs::read(f).unwrap();
        assert!(
            data.len() <= MAX_LEN,
            "{}: {} bytes",
            f.display(),
            data.len()
        );
        if catch_unwind(AssertUnwindSafe(|| check(&data))).is_err() {
            failed.push(f.display().to_string());
        }
    }
    assert!(failed.is_empty(), "{target}: inputs that fail: {failed:#?}");
}

#[test]
fn parse_corpus() {
    replay("parse", parse::run);
}

#[test]
fn compile_corpus() {
    replay("compile", compile::run);
}

#[test]
fn lp_corpus() {
    replay("lp", lp::run);
}

#[test]
fn scenario_corpus() {
    replay("scenario", scenario::run);
}

/// The generator's models compile and pass `check` (the target asserts the latter; this
/// asserts that most generated models get that far, so the generator stays useful).
#[test]
fn generated_models_compile() {
    let mut compiled = 0;
    let total = 40;
    for seed in 0..total {
        // xorshift64: deterministic bytes, a different stream per seed
        let mut state = 0x9e37_79b9_7f4a_7c15_u64 ^ (seed + 1);
        let bytes: Vec<u8> = (0..512)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 24) as u8
            })
            .collect();
        let mut u = arbitrary::Unstructured::new(&bytes);
        let model = compile::gen::Model::generate(&mut u).unwrap();
        let text = model.to_string();
        let opts = compiler::Options {
            limits: compile::LIMITS,
            ..Default::default()
        };
        match compiler::compile_source(&text, "gen.hys", &opts) {
            Ok(_) => compiled += 1,
            Err(e) => eprintln!("{text}\n{}", e.render("gen.hys", &text, false)),
        }
        let mut input = vec![compile::GENERATE];
        input.extend_from_slice(&bytes);
        compile::run(&input);
    }
    assert!(
        compiled * 10 >= total * 8,
        "{compiled} of {total} generated models compile"
    );
}
