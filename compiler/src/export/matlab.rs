//! The MLD as a MATLAB/Octave script that defines the struct `S` with HYSDEL 2's field names
//! (`S.A`, `S.B1`, ..., `S.E5`, `S.nx`, ..., `S.xl`, ...), names as cell arrays, and the row
//! source map as `S.rows.section`, `S.rows.line`, `S.rows.text`, `S.rows.equality`.
//! Empty matrices keep their shape (`zeros(3, 0)`). Numbers are written exactly.
//!
//! Two layouts ([`Layout`]). [`Layout::B5`] (the default) writes the constant terms as
//! `S.B5`, `S.D5`, `S.E5`, as HYSDEL 2 does with its `-5` switch (and as MPT3 runs it).
//! [`Layout::Hysdel2`] is HYSDEL 2's layout without `-5`, the one the Hybrid Toolbox's
//! `mld()` reads: no `B5` and no `D5` fields (MPT3 fills in zeros when they are missing; a
//! HYSDEL 2.0.5 script of a model without constant terms has `E5` but neither of them). The
//! constant terms of the state update and outputs, where there are any, go through one more
//! real auxiliary `_aff` (last in z) that two rows of E pin to 1 (`_aff <= 1`, `-_aff <= -1`),
//! with `B5`, `D5` as its columns of `B3`, `D3`: nx, nu and ny stay those of the model (an
//! extra input would change nu), and any tool that honours the rows gets the same x(k+1),
//! y(k). How HYSDEL 2 itself encodes such constants without `-5` we could not confirm.

use crate::mld::{ColumnOrigin, Mat, Mld, RowSource};

/// Which layout [`to_matlab_layout`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    /// `S.B5`, `S.D5`, `S.E5` (HYSDEL 2 with `-5`).
    #[default]
    B5,
    /// No `S.B5`, `S.D5` (HYSDEL 2's default); constants through the auxiliary `_aff = 1`.
    Hysdel2,
}

/// Name of the auxiliary that carries the constant terms in [`Layout::Hysdel2`].
pub const AFFINE_AUX: &str = "_aff";

/// The MLD without `B5`, `D5`: when either has a nonzero entry, one more real auxiliary
/// [`AFFINE_AUX`] pinned to 1 by two rows of E, with `B5`, `D5` as its columns of `B3`, `D3`
/// (both then zero). Unchanged when they are zero already.
pub fn without_affine_terms(m: &Mld) -> Mld {
    let mut out = m.clone();
    if m.B5.iter().chain(&m.D5).all(|&v| v == 0.0) {
        return out;
    }
    let nz = m.nz + 1;
    let widen = |mat: &Mat, col: &[f64]| {
        let mut w = Mat::zeros(mat.nrows, nz);
        for (i, &c) in col.iter().enumerate().take(mat.nrows) {
            for j in 0..m.nz {
                w.set(i, j, mat.get(i, j));
            }
            w.set(i, m.nz, c);
        }
        w
    };
    out.B3 = widen(&m.B3, &m.B5);
    out.D3 = widen(&m.D3, &m.D5);
    out.B5 = vec![0.0; m.nx];
    out.D5 = vec![0.0; m.ny];
    let mut e3 = widen(&m.E3, &vec![0.0; m.ne]);
    let grow = |mat: &Mat| {
        let mut rows = mat.to_rows();
        rows.push(vec![0.0; mat.ncols]);
        rows.push(vec![0.0; mat.ncols]);
        Mat::from_rows(&rows, mat.ncols)
    };
    out.E1 = grow(&m.E1);
    out.E2 = grow(&m.E2);
    out.E4 = grow(&m.E4);
    e3 = grow(&e3);
    e3.set(m.ne, m.nz, 1.0);
    e3.set(m.ne + 1, m.nz, -1.0);
    out.E3 = e3;
    out.E5.extend([1.0, -1.0]);
    out.zl.push(1.0);
    out.zu.push(1.0);
    out.names.z.push(AFFINE_AUX.into());
    out.columns.z.push(ColumnOrigin::Added {
        item: usize::MAX,
        meaning: "1, carries the constant terms of the state update and outputs".into(),
    });
    let text = format!("{AFFINE_AUX} = 1 (constant terms of the state update and outputs)");
    for _ in 0..2 {
        out.rows.push(RowSource {
            section: dsl::ast::SectionKind::Aux,
            line: 0,
            text: text.clone(),
            part: String::new(),
            equality: true,
            item: None,
            span: dsl::ast::Span { start: 0, end: 0 },
        });
    }
    out.nz = nz;
    out.ne = m.ne + 2;
    out
}

fn num(v: f64) -> String {
    super::exact(v)
}

fn quote(s: &str) -> String {
    // MATLAB char literal: single quotes doubled; no newlines inside.
    format!("'{}'", s.replace('\'', "''").replace(['\n', '\r'], " "))
}

fn matrix(m: &Mat) -> String {
    if m.nrows == 0 || m.ncols == 0 {
        return format!("zeros({}, {})", m.nrows, m.ncols);
    }
    let mut s = String::from("[\n");
    for i in 0..m.nrows {
        s.push_str("  ");
        s.push_str(
            &m.row(i)
                .iter()
                .map(|&v| num(v))
                .collect::<Vec<_>>()
                .join(", "),
        );
        s.push('\n');
    }
    s.push(']');
    s
}

fn column(v: &[f64]) -> String {
    if v.is_empty() {
        return "zeros(0, 1)".into();
    }
    format!(
        "[{}]",
        v.iter().map(|&x| num(x)).collect::<Vec<_>>().join("; ")
    )
}

fn cells(v: &[String]) -> String {
    if v.is_empty() {
        return "cell(0, 1)".into();
    }
    format!(
        "{{{}}}",
        v.iter().map(|s| quote(s)).collect::<Vec<_>>().join("; ")
    )
}

/// The script text in [`Layout::B5`]. Run it (or `source` it in Octave) to get `S`.
pub fn to_matlab(m: &Mld) -> String {
    to_matlab_layout(m, Layout::B5)
}

/// The script text in the given layout.
pub fn to_matlab_layout(m: &Mld, layout: Layout) -> String {
    let folded;
    let m = match layout {
        Layout::B5 => m,
        Layout::Hysdel2 => {
            folded = without_affine_terms(m);
            &folded
        }
    };
    let b5 = layout == Layout::B5;
    let mut s = String::new();
    s.push_str(&format!("% MLD of SYSTEM {}, generated by hysc.\n", m.name));
    if b5 {
        s.push_str("%   x(k+1) = A x + B1 u + B2 d + B3 z + B5\n");
        s.push_str("%   y(k)   = C x + D1 u + D2 d + D3 z + D5\n");
    } else {
        s.push_str("% HYSDEL 2's layout without -5: no B5, D5");
        if m.names.z.last().map(String::as_str) == Some(AFFINE_AUX) {
            s.push_str(&format!(
                "; the constant terms go through z({}) = {AFFINE_AUX} = 1",
                m.nz
            ));
        }
        s.push_str(".\n%   x(k+1) = A x + B1 u + B2 d + B3 z\n");
        s.push_str("%   y(k)   = C x + D1 u + D2 d + D3 z\n");
    }
    s.push_str("%   E2 d + E3 z <= E1 u + E4 x + E5\n");
    s.push_str("S = struct();\n");
    s.push_str(&format!("S.name = {};\n", quote(&m.name)));
    for (k, mat) in [("A", &m.A), ("B1", &m.B1), ("B2", &m.B2), ("B3", &m.B3)] {
        s.push_str(&format!("S.{k} = {};\n", matrix(mat)));
    }
    if b5 {
        s.push_str(&format!("S.B5 = {};\n", column(&m.B5)));
    }
    for (k, mat) in [("C", &m.C), ("D1", &m.D1), ("D2", &m.D2), ("D3", &m.D3)] {
        s.push_str(&format!("S.{k} = {};\n", matrix(mat)));
    }
    if b5 {
        s.push_str(&format!("S.D5 = {};\n", column(&m.D5)));
    }
    for (k, mat) in [("E1", &m.E1), ("E2", &m.E2), ("E3", &m.E3), ("E4", &m.E4)] {
        s.push_str(&format!("S.{k} = {};\n", matrix(mat)));
    }
    s.push_str(&format!("S.E5 = {};\n", column(&m.E5)));
    for (k, v) in m.named_counts() {
        s.push_str(&format!("S.{k} = {v};\n"));
    }
    for (k, v) in m.named_bounds() {
        s.push_str(&format!("S.{k} = {};\n", column(v)));
    }
    s.push_str(&format!("S.names.x = {};\n", cells(&m.names.x)));
    s.push_str(&format!("S.names.u = {};\n", cells(&m.names.u)));
    s.push_str(&format!("S.names.y = {};\n", cells(&m.names.y)));
    s.push_str(&format!("S.names.d = {};\n", cells(&m.names.d)));
    s.push_str(&format!("S.names.z = {};\n", cells(&m.names.z)));
    let sections: Vec<String> = m
        .rows
        .iter()
        .map(|r| crate::lower::section_name(r.section).to_string())
        .collect();
    let texts: Vec<String> = m.rows.iter().map(|r| r.text.clone()).collect();
    s.push_str(&format!("S.rows.section = {};\n", cells(&sections)));
    let lines: Vec<f64> = m.rows.iter().map(|r| r.line as f64).collect();
    s.push_str(&format!("S.rows.line = {};\n", column(&lines)));
    s.push_str(&format!("S.rows.text = {};\n", cells(&texts)));
    let eq: Vec<f64> = m
        .rows
        .iter()
        .map(|r| if r.equality { 1.0 } else { 0.0 })
        .collect();
    s.push_str(&format!("S.rows.equality = logical({});\n", column(&eq)));
    s
}
