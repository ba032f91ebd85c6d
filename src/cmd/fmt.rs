//! `hysc fmt FILE.hys [--check] [--write]`: the canonical layout, keeping every comment.

use super::{write_atomic, Failure};
use std::path::PathBuf;

/// Arguments of `hysc fmt`.
#[derive(clap::Args)]
pub struct Args {
    /// The model to format.
    file: PathBuf,
    /// Exit 1 (and print nothing on stdout) if the file is not in canonical layout.
    #[arg(long, conflicts_with = "write")]
    check: bool,
    /// Rewrite the file in place (atomically) instead of printing the result.
    #[arg(long)]
    write: bool,
}

/// Runs `hysc fmt`.
pub fn run(args: Args) -> Result<(), Failure> {
    let (ast, text) = super::parse::load(&args.file)?;
    let formatted = dsl::format::format(&ast, &text);
    // Never hand out a layout that changes the model.
    let name = args.file.display().to_string();
    let again = dsl::parse(&formatted, &name);
    let same = again
        .ast
        .as_ref()
        .is_some_and(|b| dsl::format::strip_spans(b) == dsl::format::strip_spans(&ast));
    if !same {
        return Err(Failure::user(format!(
            "{name}: internal error: the formatted text would not parse to the same model; \
             the file is left unchanged (please report this)"
        )));
    }
    if args.check {
        if formatted != text {
            return Err(Failure::user(format!(
                "{name} is not in canonical layout (run `hysc fmt --write {name}`)"
            )));
        }
    } else if args.write {
        if formatted != text {
            write_atomic(&args.file, formatted.as_bytes())?;
        }
    } else {
        out!("{formatted}")?;
    }
    Ok(())
}
