//! Compressed sparse rows: the one sparse matrix layout of the runtime's solvers (the QP's rows
//! and factors, the branch-and-bound's rows and columns), read by rows or, transposed, by
//! columns.

/// A sparse matrix by rows: row `r` holds the entries `idx[ptr[r]..ptr[r + 1]]` (column
/// indices) with the values `val[..]`. Built in place (`clear`, `push`, `end_row`) so that a
/// solver reuses its buffers across problems.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Csr {
    /// Row pointers: `rows() + 1` entries, the first 0 (empty before the first `clear`).
    pub ptr: Vec<usize>,
    /// Column index of each entry.
    pub idx: Vec<usize>,
    /// Value of each entry.
    pub val: Vec<f64>,
}

impl Csr {
    /// No rows (keeps the buffers).
    pub fn clear(&mut self) {
        self.ptr.clear();
        self.idx.clear();
        self.val.clear();
        self.ptr.push(0);
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.ptr.len().saturating_sub(1)
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.idx.len()
    }

    /// The entries of row `r`: (column indices, values).
    pub fn row(&self, r: usize) -> (&[usize], &[f64]) {
        let (a, b) = (self.ptr[r], self.ptr[r + 1]);
        (&self.idx[a..b], &self.val[a..b])
    }

    /// Append an entry to the row being built.
    pub fn push(&mut self, j: usize, v: f64) {
        self.idx.push(j);
        self.val.push(v);
    }

    /// Close the row being built.
    pub fn end_row(&mut self) {
        self.ptr.push(self.idx.len());
    }
}

#[cfg(test)]
mod tests {
    use super::Csr;

    #[test]
    fn rows_are_built_in_place() {
        let mut m = Csr::default();
        assert_eq!(m.rows(), 0);
        m.clear();
        m.push(2, 1.5);
        m.push(0, -1.0);
        m.end_row();
        m.end_row();
        m.push(1, 4.0);
        m.end_row();
        assert_eq!((m.rows(), m.nnz()), (3, 3));
        assert_eq!(m.row(0), (&[2, 0][..], &[1.5, -1.0][..]));
        assert_eq!(m.row(1), (&[][..], &[][..]));
        assert_eq!(m.row(2), (&[1][..], &[4.0][..]));
        m.clear();
        assert_eq!((m.rows(), m.nnz()), (0, 0));
    }
}
