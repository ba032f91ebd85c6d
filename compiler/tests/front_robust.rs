//! Robustness: small random edits of every model (names swapped, numbers changed, operators
//! replaced) never make `compile` panic; whatever parses either compiles or reports errors.

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::path::PathBuf;

const SWAPS: [&str; 22] = [
    "x", "u", "d", "z", "0", "1", "-1", "1e400", "0/0", "*", "/", "+", "&", "|", "->", "<=", ">=",
    "==", "(REAL d)", "[1, 2]", "1:0", "TRUE",
];

#[test]
fn random_edits_never_panic() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut rng = SmallRng::seed_from_u64(7);
    let mut parsed = 0;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("hys"))
        .collect();
    files.sort();
    for path in files {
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
            let out = dsl::parse(&s, "m.hys");
            if let Some(ast) = out.ast {
                parsed += 1;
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
                    source: Some(s.clone()),
                    ..Default::default()
                };
                let _ = compiler::compile(&ast, &opts);
            }
        }
    }
    assert!(parsed > 100, "too few edits parsed: {parsed}");
}
