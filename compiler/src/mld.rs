//! The Mixed Logical Dynamical (MLD) form that compilation produces, with HYSDEL 2's field
//! names and a source map for every row and column.
//!
//! The equations (all at time k, `d` binary, `z` real):
//! ```text
//! x(k+1) = A x + B1 u + B2 d + B3 z + B5
//! y(k)   = C x + D1 u + D2 d + D3 z + D5
//! E2 d + E3 z <= E1 u + E4 x + E5
//! ```
//! Ordering (HYSDEL 2): in x, u and y the reals come first, then the Booleans, each in
//! declaration order; d holds the declared BOOL aux in declaration order, then the binaries the
//! compiler adds; z the REAL aux in declaration order.
//!
//! Equalities (LINEAR, MUST `==`, ...) are two consecutive rows of E, `a <= b` then `-a <= -b`,
//! both with [`RowSource::equality`] set, so a solver can keep them as one equality.
#![allow(non_snake_case)]

use crate::ir::{VarId, VarKind};
use dsl::ast::{SectionKind, Span};
use serde::{Deserialize, Serialize};

/// A small dense row-major matrix that keeps its shape even when it has no rows or columns.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Mat {
    /// Number of rows.
    pub nrows: usize,
    /// Number of columns.
    pub ncols: usize,
    /// Entries, row-major: entry (i, j) is `data[i * ncols + j]`.
    pub data: Vec<f64>,
}

impl Mat {
    /// The `nrows x ncols` zero matrix.
    pub fn zeros(nrows: usize, ncols: usize) -> Self {
        Mat {
            nrows,
            ncols,
            data: vec![0.0; nrows * ncols],
        }
    }
    /// Build from rows (all of length `ncols`; shorter rows are padded with zeros, longer
    /// ones truncated).
    pub fn from_rows(rows: &[Vec<f64>], ncols: usize) -> Self {
        let mut m = Mat::zeros(rows.len(), ncols);
        for (i, r) in rows.iter().enumerate() {
            for (j, &v) in r.iter().take(ncols).enumerate() {
                m.data[i * ncols + j] = v;
            }
        }
        m
    }
    /// Entry (i, j).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.ncols + j]
    }
    /// Set entry (i, j).
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.data[i * self.ncols + j] = v;
    }
    /// Add `v` to entry (i, j).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        self.data[i * self.ncols + j] += v;
    }
    /// Row i as a slice.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.ncols..(i + 1) * self.ncols]
    }
    /// The rows as vectors (the JSON layout: `nrows` arrays of `ncols` numbers).
    pub fn to_rows(&self) -> Vec<Vec<f64>> {
        (0..self.nrows).map(|i| self.row(i).to_vec()).collect()
    }
    /// `out += self * v` (`v.len() == ncols`, `out.len() == nrows`).
    pub fn mul_add(&self, v: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.nrows) {
            *o += self.row(i).iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        }
    }
}

/// Which MLD vector a column belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum VecKind {
    /// States x.
    X,
    /// Inputs u.
    U,
    /// Outputs y.
    Y,
    /// Binary auxiliaries d.
    D,
    /// Real auxiliaries z.
    Z,
}

/// A position in one of the MLD vectors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Slot {
    /// Which vector.
    pub vec: VecKind,
    /// 0-based index in it.
    pub index: usize,
}

/// Where a column (entry of x, u, y, d or z) came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ColumnOrigin {
    /// A declared variable of the [`crate::ir::Model`].
    Declared(VarId),
    /// A binary the compiler added (Tseitin auxiliary, a condition that is not a literal, a
    /// mixed MUST comparison, an AUTOMATA right-hand side...).
    Added {
        /// Index of the item in [`crate::ir::Model::items`] that needed it.
        item: usize,
        /// What it stands for, readable (`[x - 1 <= 0]`, `d1 & u1`).
        meaning: String,
    },
}

/// Where a row of E (or of the dynamics / output equations) came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RowSource {
    /// The section of the item.
    pub section: SectionKind,
    /// 1-based source line.
    pub line: usize,
    /// Readable form of the item (after expansion), possibly with a note on which part of the
    /// lowering this row is (`d1 = x - 1 <= 0  (d1 = 0 side)`).
    pub text: String,
    /// Which part of the lowering of the item this row is (`d1 -> h <= 0, M = 9`; may be
    /// empty). Not part of the JSON layout; shown in the `text` listing.
    pub part: String,
    /// Whether this row is one half of an equality (the pair is consecutive: `a <= b`, then
    /// `-a <= -b`).
    pub equality: bool,
    /// Index of the item in [`crate::ir::Model::items`], if the row comes from one.
    pub item: Option<usize>,
    /// Span of the item in the source.
    pub span: Span,
}

/// Names of the entries of x, u, y, d, z.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Names {
    /// States, reals first then Booleans.
    pub x: Vec<String>,
    /// Inputs, reals first then Booleans.
    pub u: Vec<String>,
    /// Outputs, reals first then Booleans.
    pub y: Vec<String>,
    /// Binary auxiliaries: declared BOOL aux, then the ones added by the compiler.
    pub d: Vec<String>,
    /// Real auxiliaries.
    pub z: Vec<String>,
}

/// Origin of every column, vector by vector (same lengths as [`Names`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Columns {
    /// Of x.
    pub x: Vec<ColumnOrigin>,
    /// Of u.
    pub u: Vec<ColumnOrigin>,
    /// Of y.
    pub y: Vec<ColumnOrigin>,
    /// Of d.
    pub d: Vec<ColumnOrigin>,
    /// Of z.
    pub z: Vec<ColumnOrigin>,
}

/// The MLD system
/// `x(k+1) = A x + B1 u + B2 d + B3 z + B5`,
/// `y(k) = C x + D1 u + D2 d + D3 z + D5`,
/// `E2 d + E3 z <= E1 u + E4 x + E5`,
/// with bounds, names and a source map. Field names are HYSDEL 2's.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Mld {
    /// The SYSTEM's name.
    pub name: String,
    /// nx x nx.
    pub A: Mat,
    /// nx x nu.
    pub B1: Mat,
    /// nx x nd.
    pub B2: Mat,
    /// nx x nz.
    pub B3: Mat,
    /// nx: constant term of the state update.
    pub B5: Vec<f64>,
    /// ny x nx.
    pub C: Mat,
    /// ny x nu.
    pub D1: Mat,
    /// ny x nd.
    pub D2: Mat,
    /// ny x nz.
    pub D3: Mat,
    /// ny: constant term of the output.
    pub D5: Vec<f64>,
    /// ne x nu (right-hand side).
    pub E1: Mat,
    /// ne x nd (left-hand side).
    pub E2: Mat,
    /// ne x nz (left-hand side).
    pub E3: Mat,
    /// ne x nx (right-hand side).
    pub E4: Mat,
    /// ne: constant right-hand side.
    pub E5: Vec<f64>,
    /// Lower bounds of x (declared; `-inf` if none).
    pub xl: Vec<f64>,
    /// Upper bounds of x.
    pub xu: Vec<f64>,
    /// Lower bounds of u.
    pub ul: Vec<f64>,
    /// Upper bounds of u.
    pub uu: Vec<f64>,
    /// Lower bounds of y (declared or derived; not constraints).
    pub yl: Vec<f64>,
    /// Upper bounds of y.
    pub yu: Vec<f64>,
    /// Lower bounds of d (0).
    pub dl: Vec<f64>,
    /// Upper bounds of d (1).
    pub du: Vec<f64>,
    /// Lower bounds of z (declared where given, else derived).
    pub zl: Vec<f64>,
    /// Upper bounds of z.
    pub zu: Vec<f64>,
    /// Number of states.
    pub nx: usize,
    /// Number of real states.
    pub nxr: usize,
    /// Number of Boolean states.
    pub nxb: usize,
    /// Number of inputs.
    pub nu: usize,
    /// Number of real inputs.
    pub nur: usize,
    /// Number of Boolean inputs.
    pub nub: usize,
    /// Number of outputs.
    pub ny: usize,
    /// Number of real outputs.
    pub nyr: usize,
    /// Number of Boolean outputs.
    pub nyb: usize,
    /// Number of binary auxiliaries.
    pub nd: usize,
    /// Number of real auxiliaries.
    pub nz: usize,
    /// Number of inequality rows.
    pub ne: usize,
    /// Names of the entries of x, u, y, d, z.
    pub names: Names,
    /// Where each column came from.
    pub columns: Columns,
    /// Where each of the `ne` rows of E came from.
    pub rows: Vec<RowSource>,
    /// Where each of the `nx` state-update rows came from (`None`: never updated, next value 0).
    pub x_rows: Vec<Option<RowSource>>,
    /// Where each of the `ny` output rows came from (`None`: never defined).
    pub y_rows: Vec<Option<RowSource>>,
    /// For each variable of the IR model, its place in the MLD.
    pub var_slots: Vec<Slot>,
}

impl Mld {
    /// The dimensions under HYSDEL 2's names, in its order (`nx, nxr, ..., ne`).
    pub fn named_counts(&self) -> [(&'static str, usize); 12] {
        [
            ("nx", self.nx),
            ("nxr", self.nxr),
            ("nxb", self.nxb),
            ("nu", self.nu),
            ("nur", self.nur),
            ("nub", self.nub),
            ("ny", self.ny),
            ("nyr", self.nyr),
            ("nyb", self.nyb),
            ("nd", self.nd),
            ("nz", self.nz),
            ("ne", self.ne),
        ]
    }

    /// The matrices under HYSDEL 2's names, in the JSON export's order (`A, B1, B2, B3, C, D1,
    /// D2, D3, E1, E2, E3, E4`).
    pub fn named_matrices(&self) -> [(&'static str, &Mat); 12] {
        [
            ("A", &self.A),
            ("B1", &self.B1),
            ("B2", &self.B2),
            ("B3", &self.B3),
            ("C", &self.C),
            ("D1", &self.D1),
            ("D2", &self.D2),
            ("D3", &self.D3),
            ("E1", &self.E1),
            ("E2", &self.E2),
            ("E3", &self.E3),
            ("E4", &self.E4),
        ]
    }

    /// The constant vectors under HYSDEL 2's names (`B5, D5, E5`).
    pub fn named_vectors(&self) -> [(&'static str, &[f64]); 3] {
        [("B5", &self.B5), ("D5", &self.D5), ("E5", &self.E5)]
    }

    /// The bounds under HYSDEL 2's names (`xl, xu, ul, uu, yl, yu, dl, du, zl, zu`).
    pub fn named_bounds(&self) -> [(&'static str, &[f64]); 10] {
        [
            ("xl", &self.xl),
            ("xu", &self.xu),
            ("ul", &self.ul),
            ("uu", &self.uu),
            ("yl", &self.yl),
            ("yu", &self.yu),
            ("dl", &self.dl),
            ("du", &self.du),
            ("zl", &self.zl),
            ("zu", &self.zu),
        ]
    }

    /// An MLD with the given dimensions, all matrices zero, no rows, no names.
    pub fn empty(name: &str, nx: usize, nu: usize, ny: usize, nd: usize, nz: usize) -> Self {
        Mld {
            name: name.to_string(),
            A: Mat::zeros(nx, nx),
            B1: Mat::zeros(nx, nu),
            B2: Mat::zeros(nx, nd),
            B3: Mat::zeros(nx, nz),
            B5: vec![0.0; nx],
            C: Mat::zeros(ny, nx),
            D1: Mat::zeros(ny, nu),
            D2: Mat::zeros(ny, nd),
            D3: Mat::zeros(ny, nz),
            D5: vec![0.0; ny],
            E1: Mat::zeros(0, nu),
            E2: Mat::zeros(0, nd),
            E3: Mat::zeros(0, nz),
            E4: Mat::zeros(0, nx),
            E5: Vec::new(),
            xl: vec![f64::NEG_INFINITY; nx],
            xu: vec![f64::INFINITY; nx],
            ul: vec![f64::NEG_INFINITY; nu],
            uu: vec![f64::INFINITY; nu],
            yl: vec![f64::NEG_INFINITY; ny],
            yu: vec![f64::INFINITY; ny],
            dl: vec![0.0; nd],
            du: vec![1.0; nd],
            zl: vec![f64::NEG_INFINITY; nz],
            zu: vec![f64::INFINITY; nz],
            nx,
            nu,
            ny,
            nd,
            nz,
            ..Default::default()
        }
    }

    /// `x(k+1) = A x + B1 u + B2 d + B3 z + B5`.
    pub fn next_state(&self, x: &[f64], u: &[f64], d: &[f64], z: &[f64]) -> Vec<f64> {
        let mut out = self.B5.clone();
        self.A.mul_add(x, &mut out);
        self.B1.mul_add(u, &mut out);
        self.B2.mul_add(d, &mut out);
        self.B3.mul_add(z, &mut out);
        out
    }

    /// `y(k) = C x + D1 u + D2 d + D3 z + D5`.
    pub fn output(&self, x: &[f64], u: &[f64], d: &[f64], z: &[f64]) -> Vec<f64> {
        let mut out = self.D5.clone();
        self.C.mul_add(x, &mut out);
        self.D1.mul_add(u, &mut out);
        self.D2.mul_add(d, &mut out);
        self.D3.mul_add(z, &mut out);
        out
    }

    /// Slack of every row, `E1 u + E4 x + E5 - E2 d - E3 z`: row i holds iff slack i >= 0.
    pub fn slacks(&self, x: &[f64], u: &[f64], d: &[f64], z: &[f64]) -> Vec<f64> {
        let mut out = self.E5.clone();
        self.E1.mul_add(u, &mut out);
        self.E4.mul_add(x, &mut out);
        let mut lhs = vec![0.0; self.ne];
        self.E2.mul_add(d, &mut lhs);
        self.E3.mul_add(z, &mut lhs);
        for (o, l) in out.iter_mut().zip(lhs) {
            *o -= l;
        }
        out
    }

    /// The first row violated by more than `tol`, if any.
    pub fn first_violated(
        &self,
        x: &[f64],
        u: &[f64],
        d: &[f64],
        z: &[f64],
        tol: f64,
    ) -> Option<usize> {
        self.slacks(x, u, d, z).iter().position(|&s| s < -tol)
    }

    /// The place in the MLD of IR variable `v`.
    pub fn slot(&self, v: VarId) -> Option<Slot> {
        self.var_slots.get(v).copied()
    }

    /// Which MLD vector an IR variable of this kind and type goes to.
    pub fn vec_kind_of(kind: VarKind, boolean: bool) -> VecKind {
        match kind {
            VarKind::State => VecKind::X,
            VarKind::Input => VecKind::U,
            VarKind::Output => VecKind::Y,
            VarKind::Aux if boolean => VecKind::D,
            VarKind::Aux => VecKind::Z,
        }
    }

    /// Check that every matrix and vector has the shape the counts say (a consistency check
    /// for tests and readers of hand-made MLDs). Returns the first mismatch.
    pub fn check_shapes(&self) -> Result<(), ShapeError> {
        let (nx, nu, ny, nd, nz, ne) = (self.nx, self.nu, self.ny, self.nd, self.nz, self.ne);
        let mats: [(&str, &Mat, usize, usize); 12] = [
            ("A", &self.A, nx, nx),
            ("B1", &self.B1, nx, nu),
            ("B2", &self.B2, nx, nd),
            ("B3", &self.B3, nx, nz),
            ("C", &self.C, ny, nx),
            ("D1", &self.D1, ny, nu),
            ("D2", &self.D2, ny, nd),
            ("D3", &self.D3, ny, nz),
            ("E1", &self.E1, ne, nu),
            ("E2", &self.E2, ne, nd),
            ("E3", &self.E3, ne, nz),
            ("E4", &self.E4, ne, nx),
        ];
        for (name, m, r, c) in mats {
            if m.nrows != r || m.ncols != c || m.data.len() != r * c {
                return Err(ShapeError::Matrix {
                    name,
                    rows: m.nrows,
                    cols: m.ncols,
                    data: m.data.len(),
                    want_rows: r,
                    want_cols: c,
                });
            }
        }
        let vecs: [(&str, usize, usize); 17] = [
            ("B5", self.B5.len(), nx),
            ("D5", self.D5.len(), ny),
            ("E5", self.E5.len(), ne),
            ("xl", self.xl.len(), nx),
            ("xu", self.xu.len(), nx),
            ("ul", self.ul.len(), nu),
            ("uu", self.uu.len(), nu),
            ("yl", self.yl.len(), ny),
            ("yu", self.yu.len(), ny),
            ("dl", self.dl.len(), nd),
            ("du", self.du.len(), nd),
            ("zl", self.zl.len(), nz),
            ("zu", self.zu.len(), nz),
            ("rows", self.rows.len(), ne),
            ("names.x", self.names.x.len(), nx),
            ("names.d", self.names.d.len(), nd),
            ("names.z", self.names.z.len(), nz),
        ];
        for (name, len, want) in vecs {
            if len != want {
                return Err(ShapeError::Length { name, len, want });
            }
        }
        if self.nxr + self.nxb != nx || self.nur + self.nub != nu || self.nyr + self.nyb != ny {
            return Err(ShapeError::Counts);
        }
        Ok(())
    }
}

/// The first inconsistency [`Mld::check_shapes`] finds.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShapeError {
    /// A matrix whose dimensions (or data length) differ from the counts.
    #[error("{name} is {rows}x{cols} (data {data}), expected {want_rows}x{want_cols}")]
    Matrix {
        /// The matrix (`A`, `B1`, ..., `E4`).
        name: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// The length of its data.
        data: usize,
        /// The rows the counts ask for.
        want_rows: usize,
        /// The columns the counts ask for.
        want_cols: usize,
    },
    /// A vector (bounds, constants, row sources, names) of the wrong length.
    #[error("{name} has length {len}, expected {want}")]
    Length {
        /// The vector (`B5`, `xl`, `rows`, `names.x`, ...).
        name: &'static str,
        /// Its length.
        len: usize,
        /// The length the counts ask for.
        want: usize,
    },
    /// `nxr + nxb != nx` (or the same for u, y).
    #[error("real + Boolean counts do not add up")]
    Counts,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_mld_has_consistent_shapes() {
        let mut m = Mld::empty("s", 2, 1, 0, 3, 1);
        m.nxr = 2;
        m.nur = 1;
        m.names.x = vec!["a".into(), "b".into()];
        m.names.d = vec!["d1".into(), "d2".into(), "d3".into()];
        m.names.z = vec!["z".into()];
        assert_eq!(m.check_shapes(), Ok(()));
        assert_eq!(m.E1.nrows, 0);
        assert_eq!(m.E1.ncols, 1);
        m.nx = 3;
        assert!(m.check_shapes().is_err());
    }

    #[test]
    fn equations_evaluate() {
        let mut m = Mld::empty("s", 1, 1, 1, 1, 1);
        m.A.set(0, 0, 0.5);
        m.B1.set(0, 0, 2.0);
        m.B2.set(0, 0, 3.0);
        m.B3.set(0, 0, -1.0);
        m.B5[0] = 0.25;
        assert_eq!(m.next_state(&[2.0], &[1.0], &[1.0], &[4.0]), vec![2.25]);
        m.C.set(0, 0, 1.0);
        m.D5[0] = 1.0;
        assert_eq!(m.output(&[2.0], &[0.0], &[0.0], &[0.0]), vec![3.0]);
        // one row: d <= x  i.e. E2 = 1, E4 = 1
        m.ne = 1;
        m.E1 = Mat::zeros(1, 1);
        m.E2 = Mat::from_rows(&[vec![1.0]], 1);
        m.E3 = Mat::zeros(1, 1);
        m.E4 = Mat::from_rows(&[vec![1.0]], 1);
        m.E5 = vec![0.0];
        assert_eq!(
            m.first_violated(&[0.0], &[0.0], &[1.0], &[0.0], 1e-9),
            Some(0)
        );
        assert_eq!(m.first_violated(&[1.0], &[0.0], &[1.0], &[0.0], 1e-9), None);
    }
}
