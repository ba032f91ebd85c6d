//! Fuzz target: the LP reader and small solves (see `fuzz/harness/lp.rs`).
#![no_main]

#[path = "../harness/lp.rs"]
mod lp;

libfuzzer_sys::fuzz_target!(|data: &[u8]| lp::run(data));
