//! Serialisations of an [`crate::mld::Mld`]: JSON exactly as `cli.md` specifies
//! ([`json`]), a MATLAB/Octave script defining a struct `S` ([`matlab`]), and a readable
//! listing with named rows and columns ([`text`]). These return strings; writing files
//! (atomically) is the command's job.

pub mod json;
pub mod matlab;
pub mod text;

use crate::ir::Affine;
use crate::print::{self, Style};

/// A number for people: integers without a decimal point, others with up to 10 significant
/// digits (scientific notation for very small or large magnitudes), `Inf` / `-Inf` / `NaN`
/// ([`crate::print`], listing style).
pub fn num(v: f64) -> String {
    print::num(v, Style::Listing)
}

pub use crate::print::exact;

/// An affine form as text: `2 x - u + 1` (`0` if empty), names from `name` ([`crate::print`],
/// listing style).
pub fn affine_text(f: &Affine, name: &dyn Fn(usize) -> String) -> String {
    print::affine(f, name, Style::Listing)
}
