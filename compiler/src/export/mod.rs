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
    print::listing_num(v)
}

pub use crate::print::exact;

/// The serialisations of an MLD.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// [`json::to_json`].
    Json,
    /// [`matlab::to_matlab_layout`] in the layout.
    Matlab(matlab::Layout),
    /// [`text::to_text`].
    Text,
}

/// `m` serialised in `format`.
pub fn export(m: &crate::mld::Mld, format: Format) -> String {
    match format {
        Format::Json => json::to_json(m),
        Format::Matlab(layout) => matlab::to_matlab_layout(m, layout),
        Format::Text => text::to_text(m),
    }
}

/// An affine form as text: `2 x - u + 1` (`0` if empty), names from `name` ([`crate::print`],
/// listing style).
pub fn affine_text(f: &Affine, name: &dyn Fn(usize) -> String) -> String {
    print::affine(f, name, Style::Listing)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mld::Mld;

    #[test]
    fn export_writes_each_format() {
        let m = Mld {
            name: "m".into(),
            ..Default::default()
        };
        assert_eq!(export(&m, Format::Json), json::to_json(&m));
        assert_eq!(export(&m, Format::Text), text::to_text(&m));
        for layout in [matlab::Layout::B5, matlab::Layout::Hysdel2] {
            assert_eq!(
                export(&m, Format::Matlab(layout)),
                matlab::to_matlab_layout(&m, layout)
            );
        }
        assert_ne!(
            export(&m, Format::Matlab(matlab::Layout::B5)),
            export(&m, Format::Matlab(matlab::Layout::Hysdel2))
        );
    }
}
