//! Fuzz target: the `.hys` parser on any bytes (see `fuzz/harness/parse.rs`).
#![no_main]

#[path = "../harness/parse.rs"]
mod parse;

libfuzzer_sys::fuzz_target!(|data: &[u8]| parse::run(data));
