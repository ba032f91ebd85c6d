//! Snapshot tests of the rendered message of every front-end error and warning class: one small
//! model per class under `tests/errors/`. Warning classes must still compile; every other file
//! must fail with at least one error.

use std::path::PathBuf;

/// The files whose diagnostics are only warnings (the model still compiles).
const WARNING_CLASSES: &[&str] = &[
    "state_never_updated",
    "aux_never_defined",
    "exponent_misreading",
    "legacy_reversed",
    // numerical hygiene (docs/compiler.md, "Numerical hygiene")
    "scaling_huge_coefficient",
    "scaling_tiny_coefficient",
    "scaling_coefficient_ratio",
    "scaling_big_m_ad",
    "scaling_big_m_da",
    "scaling_fine_threshold",
    "scaling_epsilon_resolution",
    "scaling_logic_comparison",
    "scaling_for_loop",
];

fn rendered(stem: &str) -> (bool, String) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/errors");
    let src = std::fs::read_to_string(dir.join(format!("{stem}.hys"))).unwrap();
    let file = format!("errors/{stem}.hys");
    match compiler::compile_source(&src, &file, &compiler::Options::default()) {
        Ok(c) => (
            true,
            dsl::diagnostic::render(&c.warnings, &file, &src, false),
        ),
        // Some classes (a strict inequality in MUST) are already refused by the parser.
        Err(e) => (
            false,
            dsl::diagnostic::render(&e.diagnostics, &file, &src, false),
        ),
    }
}

#[test]
fn every_error_class_has_its_message() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/errors");
    let mut stems: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("hys"))
        .map(|p| p.file_stem().unwrap().to_str().unwrap().to_string())
        .collect();
    stems.sort();
    assert!(
        stems.len() >= 30,
        "expected one file per class, found {}",
        stems.len()
    );
    for stem in stems {
        let (ok, text) = rendered(&stem);
        if WARNING_CLASSES.contains(&stem.as_str()) {
            assert!(ok, "{stem} should compile with warnings:\n{text}");
            assert!(text.contains("warning"), "{stem}: no warning:\n{text}");
        } else {
            assert!(!ok, "{stem} should not compile:\n{text}");
            assert!(text.contains("error"), "{stem}: no error:\n{text}");
        }
        insta::assert_snapshot!(stem.clone(), text);
    }
}
