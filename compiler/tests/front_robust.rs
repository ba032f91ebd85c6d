//! Robustness: small random edits of every model (names swapped, numbers changed, operators
//! replaced) never make `compile` panic; whatever parses either compiles or reports errors.

mod common;

use common::model_files;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

const SWAPS: [&str; 22] = [
    "x", "u", "d", "z", "0", "1", "-1", "1e400", "0/0", "*", "/", "+", "&", "|", "->", "<=", ">=",
    "==", "(REAL d)", "[1, 2]", "1:0", "TRUE",
];

#[test]
fn random_edits_never_panic() {
    let mut rng = SmallRng::seed_from_u64(7);
    let mut parsed = 0;
    for path in model_files() {
        let src = std::fs::read_to_string(&path).unwrap();
        // Token boundaries: positions where a word or operator starts.
        let starts: Vec<usize> = src
            .char_indices()
            .filter(|&(i, c)| {
                !c.is_whitespace() && (i == 0 || !src[..i].ends_with(|p: char| p.is_alphanumeric()))
            })
            .map(|(i, _)| i)
            .collect();
        for _ in 0..25 {
            let i = starts[rng.random_range(0..starts.len())];
            let end = src[i..]
                .char_indices()
                .find(|&(_, c)| !(c.is_alphanumeric() || c == '_' || c == '.'))
                .map(|(k, _)| i + k.max(1))
                .unwrap_or(src.len());
            let mut s = src.clone();
            s.replace_range(i..end, SWAPS[rng.random_range(0..SWAPS.len())]);
            let opts = compiler::Options {
                params: [
                    ("Ts", 0.1),
                    ("L", 1e-3),
                    ("C", 1e-3),
                    ("R", 10.0),
                    ("rL", 0.1),
                ]
                .into_iter()
                .map(|(k, v)| (k.to_string(), v.into()))
                .collect(),
                ..Default::default()
            };
            match compiler::compile_source(&s, "m.hys", &opts) {
                Err(e) if e.stage == compiler::Stage::Parse => {}
                _ => parsed += 1,
            }
        }
    }
    assert!(parsed > 100, "too few edits parsed: {parsed}");
}
