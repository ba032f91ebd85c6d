//! Small linear programs for the compiler's analyses (`--tighten`, `check`, the PWA form),
//! solved by clarabel's interior-point method: `min c'x` subject to rows `a'x <= b` and
//! `a'x = b`. Statuses, never panics: bad data comes back as [`LpOutcome::Failed`].

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Sparse rows `(column, value)` to a `nrows x ncols` CSC matrix (entries of a row may come in
/// any order; columns out of range are dropped).
pub fn csc_from_rows(nrows: usize, ncols: usize, rows: &[Vec<(usize, f64)>]) -> CscMatrix<f64> {
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); ncols];
    for (i, row) in rows.iter().enumerate().take(nrows) {
        for &(j, v) in row {
            if j < ncols && v != 0.0 {
                cols[j].push((i, v));
            }
        }
    }
    let mut colptr = Vec::with_capacity(ncols + 1);
    colptr.push(0);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for c in &mut cols {
        c.sort_by_key(|e| e.0);
        for &(i, v) in c.iter() {
            rowval.push(i);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(nrows, ncols, colptr, rowval, nzval)
}

/// What a solve found.
#[derive(Debug, Clone, PartialEq)]
pub enum LpOutcome {
    /// An optimal point and its objective value `c'x`.
    Optimal {
        /// The point.
        x: Vec<f64>,
        /// `c'x` at the point.
        value: f64,
    },
    /// No point satisfies the rows.
    Infeasible,
    /// The objective is unbounded below.
    Unbounded,
    /// The solver stopped without an answer (iteration limit, numerical trouble, bad data).
    Failed,
}

/// A linear program `min c'x` over rows `a'x <= b` and `a'x = b` in `n` variables (free unless
/// rows bound them).
#[derive(Debug, Clone, Default)]
pub struct Lp {
    /// Number of variables.
    pub n: usize,
    le: Vec<(Vec<(usize, f64)>, f64)>,
    eq: Vec<(Vec<(usize, f64)>, f64)>,
}

impl Lp {
    /// An LP in `n` variables without rows.
    pub fn new(n: usize) -> Self {
        Lp {
            n,
            ..Default::default()
        }
    }

    /// Add the row `terms'x <= b`.
    pub fn le(&mut self, terms: Vec<(usize, f64)>, b: f64) {
        self.le.push((terms, b));
    }

    /// Add the row `terms'x = b`.
    pub fn eq(&mut self, terms: Vec<(usize, f64)>, b: f64) {
        self.eq.push((terms, b));
    }

    /// Add `lo <= x_j <= hi` (infinite sides are left out).
    pub fn bound(&mut self, j: usize, lo: f64, hi: f64) {
        if lo == hi {
            self.eq(vec![(j, 1.0)], lo);
            return;
        }
        if hi.is_finite() {
            self.le(vec![(j, 1.0)], hi);
        }
        if lo.is_finite() {
            self.le(vec![(j, -1.0)], -lo);
        }
    }

    /// Number of rows (both kinds).
    pub fn rows(&self) -> usize {
        self.le.len() + self.eq.len()
    }

    /// Solve `min c'x` (`c.len() == n`). Tolerances 1e-9 (clarabel's feasibility and gap).
    pub fn minimize(&self, c: &[f64]) -> LpOutcome {
        if c.len() != self.n
            || c.iter().any(|v| !v.is_finite())
            || self
                .eq
                .iter()
                .chain(&self.le)
                .any(|(t, b)| !b.is_finite() || t.iter().any(|e| !e.1.is_finite()))
        {
            return LpOutcome::Failed;
        }
        let rows: Vec<Vec<(usize, f64)>> = self
            .eq
            .iter()
            .chain(&self.le)
            .map(|(t, _)| t.clone())
            .collect();
        let b: Vec<f64> = self.eq.iter().chain(&self.le).map(|r| r.1).collect();
        let m = rows.len();
        let a = csc_from_rows(m, self.n, &rows);
        let p = CscMatrix::zeros((self.n, self.n));
        let mut cones = Vec::new();
        if !self.eq.is_empty() {
            cones.push(SupportedConeT::ZeroConeT(self.eq.len()));
        }
        if !self.le.is_empty() {
            cones.push(SupportedConeT::NonnegativeConeT(self.le.len()));
        }
        let Ok(settings) = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .tol_feas(1e-9)
            .tol_gap_abs(1e-9)
            .tol_gap_rel(1e-9)
            .build()
        else {
            return LpOutcome::Failed;
        };
        let Ok(mut solver) = DefaultSolver::new(&p, c, &a, &b, &cones, settings) else {
            return LpOutcome::Failed;
        };
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let value = c.iter().zip(&sol.x).map(|(a, b)| a * b).sum();
                LpOutcome::Optimal {
                    x: sol.x.clone(),
                    value,
                }
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                LpOutcome::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                LpOutcome::Unbounded
            }
            _ => LpOutcome::Failed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_lps() {
        // min -x - y  s.t. x + y <= 1, x >= 0, y = 0.25
        let mut lp = Lp::new(2);
        lp.le(vec![(0, 1.0), (1, 1.0)], 1.0);
        lp.bound(0, 0.0, f64::INFINITY);
        lp.eq(vec![(1, 1.0)], 0.25);
        match lp.minimize(&[-1.0, -1.0]) {
            LpOutcome::Optimal { x, value } => {
                assert!((value + 1.0).abs() < 1e-8, "{value}");
                assert!((x[1] - 0.25).abs() < 1e-8);
            }
            o => panic!("{o:?}"),
        }
        lp.le(vec![(0, -1.0)], -2.0);
        assert_eq!(lp.minimize(&[0.0, 0.0]), LpOutcome::Infeasible);
        let mut free = Lp::new(1);
        free.le(vec![(0, 1.0)], 1.0);
        assert_eq!(free.minimize(&[1.0]), LpOutcome::Unbounded);
        assert_eq!(free.minimize(&[f64::NAN]), LpOutcome::Failed);
        assert_eq!(free.minimize(&[1.0, 2.0]), LpOutcome::Failed);
    }

    #[test]
    fn csc_layout() {
        let a = csc_from_rows(2, 3, &[vec![(2, 1.0), (0, 2.0)], vec![(0, 3.0), (5, 9.0)]]);
        assert_eq!(a.colptr, vec![0, 2, 2, 3]);
        assert_eq!(a.rowval, vec![0, 1, 0]);
        assert_eq!(a.nzval, vec![2.0, 3.0, 1.0]);
    }
}
