//! The models of `models/` with their parameter files, and compilation from text with the
//! diagnostics rendered on failure.

use compiler::{CompileError, Compiled, Options};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The repository's `models/` folder.
pub fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models")
}

/// Parameter values for a model from models/params/NAME.toml, if present.
pub fn params_for(stem: &str) -> BTreeMap<String, compiler::params::ParamValue> {
    let p = models_dir().join("params").join(format!("{stem}.toml"));
    match std::fs::read_to_string(p) {
        Ok(t) => compiler::params::parse_toml(&t).expect("valid params file"),
        Err(_) => BTreeMap::new(),
    }
}

/// Every `models/*.hys`, sorted.
pub fn model_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(models_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("hys"))
        .collect();
    v.sort();
    v
}

/// The parameter file's values of the model at `path` (by its stem).
pub fn params_of(path: &Path) -> BTreeMap<String, compiler::params::ParamValue> {
    params_for(path.file_stem().unwrap().to_str().unwrap())
}

/// [`compiler::compile_source`], panicking with the rendered diagnostics.
pub fn compile_ok(src: &str, file: &str, opts: &Options) -> Compiled {
    compiler::compile_source(src, file, opts)
        .unwrap_or_else(|e| panic!("{}", render(&e, file, src)))
}

/// The rendered diagnostics of a failed compilation.
pub fn render(e: &CompileError, file: &str, src: &str) -> String {
    dsl::diagnostic::render(&e.diagnostics, file, src, false)
}

/// Parse `src`, panicking with the rendered diagnostics.
pub fn parse_ok(src: &str, file: &str) -> dsl::ast::Ast {
    let out = dsl::parse(src, file);
    out.ast.unwrap_or_else(|| {
        panic!(
            "{}",
            dsl::diagnostic::render(&out.diagnostics, file, src, false)
        )
    })
}
