//! `hysc parse FILE.hys [--format json]`: parse only; the AST as JSON with spans, or a summary.

use super::{read_file, Failure};
use dsl::ast::Ast;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `hysc parse`.
#[derive(clap::Args)]
pub struct Args {
    /// The model to parse.
    file: PathBuf,
    /// `json`: print the AST (with byte spans) as JSON instead of a summary.
    #[arg(long, value_enum)]
    format: Option<Format>,
}

/// Output formats of `hysc parse`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum Format {
    /// The AST as JSON.
    Json,
}

/// Whether diagnostics on stderr get colour.
pub fn stderr_color() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none()
}

/// Reads and parses a model, printing its diagnostics to stderr; the AST and the source text.
pub fn load(file: &std::path::Path) -> Result<(Ast, String), Failure> {
    let bytes = read_file(file)?;
    let name = file.display().to_string();
    let out = dsl::parse_bytes(&bytes, &name);
    let text = String::from_utf8_lossy(&bytes).into_owned();
    if !out.diagnostics.is_empty() {
        eprint!(
            "{}",
            dsl::diagnostic::render(&out.diagnostics, &name, &text, stderr_color())
        );
    }
    match out.ast {
        Some(ast) => Ok((ast, text)),
        None => {
            let n = out.diagnostics.iter().filter(|d| d.is_error()).count();
            eprintln!(
                "error: {name}: {n} error{} found while parsing",
                if n == 1 { "" } else { "s" }
            );
            Err(Failure::reported())
        }
    }
}

/// Runs `hysc parse`.
pub fn run(args: Args) -> Result<(), Failure> {
    let (ast, _) = load(&args.file)?;
    match args.format {
        Some(Format::Json) => {
            let json = serde_json::to_string_pretty(&ast)
                .map_err(|e| Failure::user(format!("cannot write JSON: {e}")))?;
            outln!("{json}")?;
        }
        None => out!("{}", ast.summary())?,
    }
    Ok(())
}
