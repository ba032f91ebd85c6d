//! Every model in models/ expands without errors (front half only).

use compiler::expand::{expand, ExpandOptions};
mod common;

use common::*;

#[test]
fn every_model_expands_without_errors() {
    let mut n = 0;
    for path in model_files() {
        let src = std::fs::read_to_string(&path).unwrap();
        let file = path.display().to_string();
        let ast = parse_ok(&src, &file);
        let params = params_of(&path);
        let (model, diags) = expand(
            &ast,
            &ExpandOptions {
                params: &params,
                quiet_overrides: false,
                source: Some(&src),
                limits: Default::default(),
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
