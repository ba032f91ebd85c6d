//! Dense convex quadratic programs and the solvers behind one trait.
//!
//! The problem form, shared by every solver:
//! `min 1/2 x' H x + f' x  s.t.  lb <= x <= ub,  bl <= A x <= bu`
//! (an equality row has `bl == bu`; infinite entries mean "no bound").
#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

/// A dense QP `min 1/2 x'Hx + f'x s.t. lb <= x <= ub, bl <= A x <= bu`.
#[derive(Debug, Clone)]
pub struct DenseQp {
    /// Hessian `H` (n x n, symmetric positive semidefinite).
    pub H: DMatrix<f64>,
    /// Linear cost `f` (n).
    pub f: DVector<f64>,
    /// Constraint matrix `A` (m x n).
    pub A: DMatrix<f64>,
    /// Row lower bounds `bl` (m; `-inf` for none).
    pub bl: DVector<f64>,
    /// Row upper bounds `bu` (m; `+inf` for none).
    pub bu: DVector<f64>,
    /// Variable lower bounds `lb` (n; `-inf` for none).
    pub lb: DVector<f64>,
    /// Variable upper bounds `ub` (n; `+inf` for none).
    pub ub: DVector<f64>,
}

/// How a QP solve ended. Outcomes, not errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum QpStatus {
    /// Solved to tolerance.
    Optimal,
    /// The constraints admit no point.
    Infeasible,
    /// The objective is unbounded below on the feasible set.
    Unbounded,
    /// The iteration limit was reached first.
    IterationLimit,
    /// The solver failed numerically (cycling, singular factorization, ...).
    NumericalError,
}

/// The result of one QP solve.
#[derive(Debug, Clone)]
pub struct QpSolution {
    /// Final status.
    pub status: QpStatus,
    /// Primal solution (meaningful when `status == Optimal`).
    pub x: DVector<f64>,
    /// Objective `1/2 x'Hx + f'x` at `x`.
    pub objective: f64,
    /// Iterations used.
    pub iterations: usize,
}

/// A QP solver. Implementations may keep internal workspaces between calls (warm start).
pub trait QpSolver {
    /// Solve `qp`. Bad input (NaN, mismatched dimensions) must give a status or an error value
    /// at a higher level, never a panic.
    fn solve(&mut self, qp: &DenseQp) -> QpSolution;
}

pub mod active_set;
pub mod clarabel;

pub use active_set::{
    ActiveConstraint, ActiveSetSettings, ActiveSetSettingsError, ActiveSetSolver, LdpStatus,
    RowGrouping,
};
pub use clarabel::{ClarabelQp, ClarabelSettings};

impl DenseQp {
    /// Number of variables.
    pub fn n(&self) -> usize {
        self.f.len()
    }

    /// Number of general rows.
    pub fn m(&self) -> usize {
        self.A.nrows()
    }

    /// Objective `1/2 x'Hx + f'x`.
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        0.5 * x.dot(&(&self.H * x)) + self.f.dot(x)
    }

    /// Largest constraint violation of `x` (bounds and rows), 0 when feasible.
    pub fn max_violation(&self, x: &DVector<f64>) -> f64 {
        let mut v: f64 = 0.0;
        for i in 0..self.n() {
            v = v.max(self.lb[i] - x[i]).max(x[i] - self.ub[i]);
        }
        if self.m() > 0 {
            let ax = &self.A * x;
            for i in 0..self.m() {
                v = v.max(self.bl[i] - ax[i]).max(ax[i] - self.bu[i]);
            }
        }
        v
    }
}
