//! Fuzz target: the scenario reader and validation (see `fuzz/harness/scenario.rs`).
#![no_main]

#[path = "../harness/scenario.rs"]
mod scenario;

libfuzzer_sys::fuzz_target!(|data: &[u8]| scenario::run(data));
