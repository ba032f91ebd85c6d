//! Fuzz target: parse, compile and check models, generated or mutated (see
//! `fuzz/harness/compile.rs`).
#![no_main]

#[path = "../harness/compile.rs"]
mod compile;

libfuzzer_sys::fuzz_target!(|data: &[u8]| compile::run(data));
