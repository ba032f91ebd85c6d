//! Mixed-integer QPs with binary variables, our branch-and-bound over the dual active-set QP,
//! and the CPLEX LP file format.
//!
//! The problem form:
//! `min 1/2 x'Px + q'x + c  s.t.  lo_r <= a_r'x <= hi_r (rows),  lb <= x <= ub,  x_j in {0, 1}`
//! for the binary variables `j`. Rows are stored sparse (`(variable, coefficient)` lists) and
//! `P` as its upper triangle, so that builders can add blocks incrementally; the solver merges
//! the rows into compressed sparse rows and makes `P` dense once per solve.
#![allow(non_snake_case)]
#![allow(clippy::needless_range_loop)]

pub mod aggregate;
pub mod bnb;
pub mod cuts;
pub mod lp_format;
pub mod presolve;
mod propagation;

pub use bnb::{
    solve, Branching, MiqpResult, MiqpSettings, MiqpSettingsError, MiqpSolver, MiqpStatus,
    PropagationSettings,
};

use nalgebra::{DMatrix, DVector};
use std::collections::BTreeMap;
use std::fmt;

/// One variable: name, bounds, and whether it is binary.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name (used in LP files; any string, sanitized on output).
    pub name: String,
    /// Lower bound (`-inf` for none).
    pub lb: f64,
    /// Upper bound (`+inf` for none).
    pub ub: f64,
    /// Binary variable (its bounds are intersected with [0, 1]).
    pub binary: bool,
}

/// One constraint row `lo <= sum_j a_j x_j <= hi` (`lo == hi` for an equality).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Name.
    pub name: String,
    /// Coefficients `(variable index, a_j)`; repeated indices are summed.
    pub coeffs: Vec<(usize, f64)>,
    /// Lower bound (`-inf` for none).
    pub lo: f64,
    /// Upper bound (`+inf` for none).
    pub hi: f64,
}

/// A mixed-binary QP `min 1/2 x'Px + q'x + c s.t. lo <= Ax <= hi, lb <= x <= ub, x_B binary`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Miqp {
    /// Problem name (an LP file comment).
    pub name: String,
    /// Variables, in order (branch-and-bound branches on binaries in this order by default).
    pub vars: Vec<Variable>,
    /// Constraint rows.
    pub rows: Vec<Row>,
    /// Linear cost `q` (one entry per variable).
    pub q: Vec<f64>,
    /// Upper triangle of the symmetric `P`: key `(i, j)` with `i <= j` holds `P_ij (= P_ji)`.
    pub quad: BTreeMap<(usize, usize), f64>,
    /// Constant objective term `c`.
    pub c: f64,
}

/// Why a `Miqp` is not a valid problem.
#[derive(Debug, Clone, PartialEq)]
pub enum MiqpError {
    /// `q` does not have one entry per variable.
    CostLength {
        /// Entries of `q`.
        got: usize,
        /// Number of variables.
        expected: usize,
    },
    /// A row or quadratic entry names a variable index out of range.
    IndexOutOfRange {
        /// Where (row or objective).
        context: String,
        /// The bad index.
        index: usize,
    },
    /// A NaN or infinite number in the objective or a coefficient, or a NaN bound.
    NotFinite {
        /// Where.
        context: String,
    },
    /// A lower bound of `+inf`, an upper bound of `-inf` or a NaN bound (crossing finite bounds
    /// are a solver outcome, `Infeasible`).
    BadBound {
        /// Where.
        context: String,
    },
    /// `P` is not positive semidefinite (the problem is not a convex MIQP).
    NotConvex,
    /// Invalid settings.
    Settings(MiqpSettingsError),
}

impl fmt::Display for MiqpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MiqpError::CostLength { got, expected } => {
                write!(f, "linear cost has {got} entries, expected {expected}")
            }
            MiqpError::IndexOutOfRange { context, index } => {
                write!(f, "{context}: variable index {index} out of range")
            }
            MiqpError::NotFinite { context } => write!(f, "{context}: NaN or infinite number"),
            MiqpError::BadBound { context } => write!(f, "{context}: impossible bound"),
            MiqpError::NotConvex => write!(f, "the quadratic objective is not convex"),
            MiqpError::Settings(s) => write!(f, "invalid settings: {s}"),
        }
    }
}

impl std::error::Error for MiqpError {}

impl Miqp {
    /// An empty problem.
    pub fn new(name: impl Into<String>) -> Self {
        Miqp {
            name: name.into(),
            ..Default::default()
        }
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.vars.len()
    }

    /// Number of rows.
    pub fn m(&self) -> usize {
        self.rows.len()
    }

    /// Add a continuous variable; returns its index.
    pub fn add_var(&mut self, name: impl Into<String>, lb: f64, ub: f64) -> usize {
        self.vars.push(Variable {
            name: name.into(),
            lb,
            ub,
            binary: false,
        });
        self.q.push(0.0);
        self.vars.len() - 1
    }

    /// Add a binary variable; returns its index.
    pub fn add_binary(&mut self, name: impl Into<String>) -> usize {
        self.vars.push(Variable {
            name: name.into(),
            lb: 0.0,
            ub: 1.0,
            binary: true,
        });
        self.q.push(0.0);
        self.vars.len() - 1
    }

    /// Add `count` variables named `prefix[0]`, `prefix[1]`, ...; returns their first index.
    pub fn add_vars(
        &mut self,
        prefix: &str,
        count: usize,
        lb: f64,
        ub: f64,
        binary: bool,
    ) -> usize {
        let first = self.vars.len();
        for k in 0..count {
            let name = format!("{prefix}[{k}]");
            if binary {
                self.add_binary(name);
            } else {
                self.add_var(name, lb, ub);
            }
        }
        first
    }

    /// Add a row `lo <= sum a_j x_j <= hi`; returns its index.
    pub fn add_row(
        &mut self,
        name: impl Into<String>,
        coeffs: Vec<(usize, f64)>,
        lo: f64,
        hi: f64,
    ) -> usize {
        self.rows.push(Row {
            name: name.into(),
            coeffs,
            lo,
            hi,
        });
        self.rows.len() - 1
    }

    /// Add the rows `lo <= block * x[cols] <= hi` of a dense block whose column `k` multiplies
    /// variable `cols[k]`, named `prefix[0]`, ...; zero entries are skipped. Returns the first
    /// row index. `lo` and `hi` have one entry per block row.
    pub fn add_dense_rows(
        &mut self,
        prefix: &str,
        block: &DMatrix<f64>,
        cols: &[usize],
        lo: &[f64],
        hi: &[f64],
    ) -> usize {
        let first = self.rows.len();
        for r in 0..block.nrows() {
            let coeffs: Vec<(usize, f64)> = (0..block.ncols().min(cols.len()))
                .filter(|&k| block[(r, k)] != 0.0)
                .map(|k| (cols[k], block[(r, k)]))
                .collect();
            let l = lo.get(r).copied().unwrap_or(f64::NEG_INFINITY);
            let h = hi.get(r).copied().unwrap_or(f64::INFINITY);
            self.add_row(format!("{prefix}[{r}]"), coeffs, l, h);
        }
        first
    }

    /// Add `v` to `P_ij` and `P_ji` (so the objective gains `v x_i x_j` for `i != j`, and
    /// `1/2 v x_i^2` for `i == j`).
    pub fn add_quadratic(&mut self, i: usize, j: usize, v: f64) {
        if v == 0.0 {
            return;
        }
        let key = (i.min(j), i.max(j));
        *self.quad.entry(key).or_insert(0.0) += v;
    }

    /// Add the dense symmetric block `Q` on the variables `cols`: the objective gains
    /// `1/2 z'Qz` with `z = x[cols]` (Q is symmetrized).
    pub fn add_quadratic_block(&mut self, cols: &[usize], Q: &DMatrix<f64>) {
        for a in 0..cols.len().min(Q.nrows()) {
            for b in a..cols.len().min(Q.ncols()) {
                let v = if a == b {
                    Q[(a, a)]
                } else {
                    0.5 * (Q[(a, b)] + Q[(b, a)])
                };
                if cols[a] == cols[b] && a != b {
                    self.add_quadratic(cols[a], cols[a], 2.0 * v);
                } else {
                    self.add_quadratic(cols[a], cols[b], v);
                }
            }
        }
    }

    /// Add `v` to the linear cost of variable `j`.
    pub fn add_linear(&mut self, j: usize, v: f64) {
        self.q[j] += v;
    }

    /// Indices of the binary variables, increasing.
    pub fn binaries(&self) -> Vec<usize> {
        (0..self.n()).filter(|&j| self.vars[j].binary).collect()
    }

    /// The dense symmetric `P`.
    pub fn dense_P(&self) -> DMatrix<f64> {
        let n = self.n();
        let mut P = DMatrix::zeros(n, n);
        for (&(i, j), &v) in &self.quad {
            if i < n && j < n {
                P[(i, j)] += v;
                if i != j {
                    P[(j, i)] += v;
                }
            }
        }
        P
    }

    /// The dense `A` (m x n).
    pub fn dense_A(&self) -> DMatrix<f64> {
        let mut A = DMatrix::zeros(self.m(), self.n());
        for (r, row) in self.rows.iter().enumerate() {
            for &(j, v) in &row.coeffs {
                if j < self.n() {
                    A[(r, j)] += v;
                }
            }
        }
        A
    }

    /// Variable bounds, binaries intersected with [0, 1].
    pub fn var_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.vars
            .iter()
            .map(|v| {
                if v.binary {
                    (v.lb.max(0.0), v.ub.min(1.0))
                } else {
                    (v.lb, v.ub)
                }
            })
            .unzip()
    }

    /// Objective `1/2 x'Px + q'x + c`.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let mut s = self.c;
        for (j, &qj) in self.q.iter().enumerate() {
            s += qj * x[j];
        }
        for (&(i, j), &v) in &self.quad {
            s += if i == j {
                0.5 * v * x[i] * x[i]
            } else {
                v * x[i] * x[j]
            };
        }
        s
    }

    /// Largest violation of rows, bounds and integrality by `x` (0 when feasible).
    pub fn max_violation(&self, x: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        let (lb, ub) = self.var_bounds();
        for j in 0..self.n() {
            worst = worst.max(lb[j] - x[j]).max(x[j] - ub[j]);
            if self.vars[j].binary {
                worst = worst.max((x[j] - x[j].round()).abs());
            }
        }
        for row in &self.rows {
            let ax: f64 = row.coeffs.iter().map(|&(j, v)| v * x[j]).sum();
            worst = worst.max(row.lo - ax).max(ax - row.hi);
        }
        worst
    }

    /// Check dimensions, indices and numbers (NaN, infinite coefficients, impossible bounds).
    pub fn validate(&self) -> Result<(), MiqpError> {
        let n = self.n();
        if self.q.len() != n {
            return Err(MiqpError::CostLength {
                got: self.q.len(),
                expected: n,
            });
        }
        if !self.c.is_finite() {
            return Err(MiqpError::NotFinite {
                context: "objective constant".into(),
            });
        }
        for (j, v) in self.vars.iter().enumerate() {
            if v.lb.is_nan() || v.ub.is_nan() || v.lb == f64::INFINITY || v.ub == f64::NEG_INFINITY
            {
                return Err(MiqpError::BadBound {
                    context: format!("variable {} ({j})", v.name),
                });
            }
            if !self.q[j].is_finite() {
                return Err(MiqpError::NotFinite {
                    context: format!("linear cost of variable {} ({j})", v.name),
                });
            }
        }
        for (&(i, j), &v) in &self.quad {
            if i >= n || j >= n {
                return Err(MiqpError::IndexOutOfRange {
                    context: "quadratic objective".into(),
                    index: i.max(j),
                });
            }
            if !v.is_finite() {
                return Err(MiqpError::NotFinite {
                    context: format!("quadratic cost ({i}, {j})"),
                });
            }
        }
        for (r, row) in self.rows.iter().enumerate() {
            for &(j, v) in &row.coeffs {
                if j >= n {
                    return Err(MiqpError::IndexOutOfRange {
                        context: format!("row {} ({r})", row.name),
                        index: j,
                    });
                }
                if !v.is_finite() {
                    return Err(MiqpError::NotFinite {
                        context: format!("row {} ({r})", row.name),
                    });
                }
            }
            if row.lo.is_nan()
                || row.hi.is_nan()
                || row.lo == f64::INFINITY
                || row.hi == f64::NEG_INFINITY
            {
                return Err(MiqpError::BadBound {
                    context: format!("row {} ({r})", row.name),
                });
            }
        }
        Ok(())
    }

    /// The dense QP relaxation data `(P, q, A, lo, hi, lb, ub)` as nalgebra values.
    pub fn dense_relaxation(&self) -> crate::qp::DenseQp {
        let (lb, ub) = self.var_bounds();
        crate::qp::DenseQp {
            H: self.dense_P(),
            f: DVector::from_column_slice(&self.q),
            A: self.dense_A(),
            bl: DVector::from_iterator(self.m(), self.rows.iter().map(|r| r.lo)),
            bu: DVector::from_iterator(self.m(), self.rows.iter().map(|r| r.hi)),
            lb: DVector::from_vec(lb),
            ub: DVector::from_vec(ub),
        }
    }
}

/// `coeffs` into `out` sorted by variable (stable), repeated indices summed in their order
/// (zeros kept).
pub(crate) fn merge_coeffs(coeffs: &[(usize, f64)], out: &mut Vec<(usize, f64)>) {
    out.clear();
    out.extend_from_slice(coeffs);
    out.sort_by_key(|e| e.0);
    let mut w = 0;
    for i in 0..out.len() {
        if w > 0 && out[w - 1].0 == out[i].0 {
            out[w - 1].1 += out[i].1;
        } else {
            out[w] = out[i];
            w += 1;
        }
    }
    out.truncate(w);
}
