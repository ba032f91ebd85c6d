//! Every model in models/ expands without errors (front half only).

use compiler::expand::{expand, ExpandOptions};
use std::collections::BTreeMap;
use std::path::PathBuf;

fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models")
}

/// Parameter values for a model from models/params/NAME.toml, if present.
fn params_for(stem: &str) -> BTreeMap<String, compiler::params::ParamValue> {
    let p = models_dir().join("params").join(format!("{stem}.toml"));
    match std::fs::read_to_string(p) {
        Ok(t) => compiler::params::parse_toml(&t).expect("valid params file"),
        Err(_) => BTreeMap::new(),
    }
}

#[test]
fn every_model_expands_without_errors() {
    let mut n = 0;
    for entry in std::fs::read_dir(models_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("hys") {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        let file = path.display().to_string();
        let out = dsl::parse(&src, &file);
        let ast = out.ast.unwrap_or_else(|| {
            panic!(
                "{}",
                dsl::diagnostic::render(&out.diagnostics, &file, &src, false)
            )
        });
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        let params = params_for(&stem);
        let (model, diags) = expand(
            &ast,
            &ExpandOptions {
                params: &params,
                quiet_overrides: false,
                source: Some(&src),
            },
        );
        let text = dsl::diagnostic::render(&diags, &file, &src, false);
        if std::env::var("FRONT_VERBOSE").is_ok() {
            eprintln!(
                "{file}: {} vars, {} items\n{text}",
                model.vars.len(),
                model.items.len()
            );
            for it in &model.items {
                eprintln!(
                    "  [{:?} {}] {}",
                    it.source.section, it.source.line, it.source.text
                );
            }
        }
        assert!(!diags.iter().any(|d| d.is_error()), "{text}");
        assert!(!model.items.is_empty(), "{file} has no items");
        n += 1;
    }
    assert!(n >= 1);
}
