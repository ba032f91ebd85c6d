//! `hysc parse FILE.hys [--format json]`: parse only; the AST as JSON with spans, or a summary.

use super::{read_file, Failure};
use dsl::ast::{Ast, InterfaceKind, ScalarType, SectionBody, Stmt};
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
            println!("{json}");
        }
        None => print!("{}", summary(&ast)),
    }
    Ok(())
}

fn summary(ast: &Ast) -> String {
    let sys = &ast.system;
    let mut out = format!("SYSTEM {}\n", sys.name.name);
    for (kind, label) in [
        (InterfaceKind::State, "states"),
        (InterfaceKind::Input, "inputs"),
        (InterfaceKind::Output, "outputs"),
        (InterfaceKind::Parameter, "parameters"),
    ] {
        let (mut real, mut boolean) = (Vec::new(), Vec::new());
        for sec in sys.interface.iter().filter(|s| s.kind == kind) {
            for d in &sec.decls {
                let names = d.vars.iter().map(|v| v.name.name.clone());
                match d.ty {
                    ScalarType::Real => real.extend(names),
                    ScalarType::Bool => boolean.extend(names),
                }
            }
        }
        out.push_str(&format!(
            "  {label:<11} {} REAL [{}], {} BOOL [{}]\n",
            real.len(),
            real.join(", "),
            boolean.len(),
            boolean.join(", ")
        ));
    }
    let mut sections = Vec::new();
    for sec in &sys.implementation {
        let n = match &sec.body {
            SectionBody::Decls(d) => d.iter().map(|d| d.vars.len()).sum(),
            SectionBody::Stmts(s) => count_items(s),
        };
        sections.push(format!("{} {n}", sec.kind.keyword()));
    }
    out.push_str(&format!("  sections    {}\n", sections.join(", ")));
    out.push_str(&format!("  comments    {}\n", ast.comments.len()));
    out
}

fn count_items(stmts: &[Stmt]) -> usize {
    stmts
        .iter()
        .map(|s| match s {
            Stmt::Item(_) => 1,
            Stmt::For(f) => count_items(&f.body),
        })
        .sum()
}
