//! The reference QP solver: clarabel (interior point) behind the `QpSolver` trait.
//!
//! `DenseQp` is mapped to clarabel's `min 1/2 x'Px + q'x s.t. Ax + s = b, s in K` with
//! equalities (`bl == bu`) in a zero cone and every finite one-sided bound as a row of a
//! nonnegative cone. No warm start (an interior-point method); one solver is built per solve.
#![allow(non_snake_case)]
#![allow(clippy::needless_range_loop)]

use super::{DenseQp, QpSolution, QpSolver, QpStatus};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{NonnegativeConeT, ZeroConeT},
};
use nalgebra::DVector;

/// Settings of the clarabel reference solver.
#[derive(Debug, Clone)]
pub struct ClarabelSettings {
    /// Absolute duality-gap tolerance.
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Feasibility tolerance.
    pub tol_feas: f64,
    /// Iteration limit.
    pub max_iter: u32,
}

impl Default for ClarabelSettings {
    fn default() -> Self {
        ClarabelSettings {
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            max_iter: 200,
        }
    }
}

/// clarabel behind the `QpSolver` trait.
#[derive(Debug, Clone, Default)]
pub struct ClarabelQp {
    /// Settings used for every solve.
    pub settings: ClarabelSettings,
}

impl ClarabelQp {
    /// A solver with default (tight) settings.
    pub fn new() -> Self {
        Self::default()
    }

    fn build_settings(&self) -> DefaultSettings<f64> {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(self.settings.tol_gap_abs)
            .tol_gap_rel(self.settings.tol_gap_rel)
            .tol_feas(self.settings.tol_feas)
            .max_iter(self.settings.max_iter)
            .build()
            .unwrap_or_default()
    }
}

/// Dense column-major matrix rows (given as coefficient closures) to CSC.
fn csc_from_rows(nrows: usize, ncols: usize, entry: impl Fn(usize, usize) -> f64) -> CscMatrix {
    let mut colptr = Vec::with_capacity(ncols + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..ncols {
        for i in 0..nrows {
            let v = entry(i, j);
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(nrows, ncols, colptr, rowval, nzval)
}

impl QpSolver for ClarabelQp {
    fn solve(&mut self, qp: &DenseQp) -> QpSolution {
        let n = qp.f.len();
        let m = qp.A.nrows();
        let fail = |status| QpSolution {
            status,
            x: DVector::zeros(n),
            objective: f64::NAN,
            iterations: 0,
        };
        if qp.H.shape() != (n, n)
            || (m > 0 && qp.A.ncols() != n)
            || qp.bl.len() != m
            || qp.bu.len() != m
            || qp.lb.len() != n
            || qp.ub.len() != n
        {
            return fail(QpStatus::NumericalError);
        }
        let finite =
            qp.H.iter()
                .chain(qp.f.iter())
                .chain(qp.A.iter())
                .all(|v| v.is_finite());
        let no_nan = qp
            .bl
            .iter()
            .chain(qp.bu.iter())
            .chain(qp.lb.iter())
            .chain(qp.ub.iter())
            .all(|v| !v.is_nan());
        if !finite || !no_nan {
            return fail(QpStatus::NumericalError);
        }
        // Rows: (coefficients of x as (row kind, index, sign), rhs).
        // kind 0: variable bound on x_i, kind 1: row i of A.
        let mut eq: Vec<(u8, usize, f64, f64)> = Vec::new();
        let mut ineq: Vec<(u8, usize, f64, f64)> = Vec::new();
        let mut push = |kind: u8, i: usize, lo: f64, hi: f64| -> bool {
            if lo > hi {
                return false;
            }
            if lo == hi && lo.is_finite() {
                eq.push((kind, i, 1.0, hi));
            } else {
                if hi < f64::INFINITY {
                    ineq.push((kind, i, 1.0, hi));
                }
                if lo > f64::NEG_INFINITY {
                    ineq.push((kind, i, -1.0, -lo));
                }
            }
            true
        };
        for i in 0..n {
            if !push(0, i, qp.lb[i], qp.ub[i]) {
                return fail(QpStatus::Infeasible);
            }
        }
        for i in 0..m {
            if !push(1, i, qp.bl[i], qp.bu[i]) {
                return fail(QpStatus::Infeasible);
            }
        }
        if n == 0 {
            // clarabel 0.11's factorization indexes out of bounds without variables (found by
            // fuzzing): every row is the constant 0
            let tol = |b: f64| 1e-9 * (1.0 + b.abs());
            let holds = (0..m).all(|i| qp.bl[i] <= tol(qp.bl[i]) && qp.bu[i] >= -tol(qp.bu[i]));
            return QpSolution {
                status: if holds {
                    QpStatus::Optimal
                } else {
                    QpStatus::Infeasible
                },
                x: DVector::zeros(0),
                objective: if holds { 0.0 } else { f64::NAN },
                iterations: 0,
            };
        }
        let rows: Vec<&(u8, usize, f64, f64)> = eq.iter().chain(ineq.iter()).collect();
        let nrow = rows.len();
        let A = csc_from_rows(nrow, n, |r, j| {
            let (kind, i, s, _) = *rows[r];
            if kind == 0 {
                if i == j {
                    s
                } else {
                    0.0
                }
            } else {
                s * qp.A[(i, j)]
            }
        });
        let b: Vec<f64> = rows.iter().map(|r| r.3).collect();
        let P = csc_from_rows(n, n, |i, j| {
            if i <= j {
                0.5 * (qp.H[(i, j)] + qp.H[(j, i)])
            } else {
                0.0
            }
        });
        let q: Vec<f64> = qp.f.iter().copied().collect();
        let mut cones = Vec::new();
        if !eq.is_empty() {
            cones.push(ZeroConeT(eq.len()));
        }
        if !ineq.is_empty() {
            cones.push(NonnegativeConeT(ineq.len()));
        }
        let mut solver = match DefaultSolver::new(&P, &q, &A, &b, &cones, self.build_settings()) {
            Ok(s) => s,
            Err(_) => return fail(QpStatus::NumericalError),
        };
        solver.solve();
        let sol = &solver.solution;
        let status = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => QpStatus::Optimal,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                QpStatus::Unbounded
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::IterationLimit,
            _ => QpStatus::NumericalError,
        };
        let x = DVector::from_column_slice(&sol.x);
        let objective = if status == QpStatus::Optimal {
            0.5 * x.dot(&(&qp.H * &x)) + qp.f.dot(&x)
        } else {
            f64::NAN
        };
        QpSolution {
            status,
            x,
            objective,
            iterations: sol.iterations as usize,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// No row and no finite bound, and no variable at all (clarabel itself panics on that).
    #[test]
    fn unconstrained_and_empty_problems() {
        let inf = f64::INFINITY;
        let qp = DenseQp {
            H: DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 4.0]),
            f: DVector::from_row_slice(&[-2.0, 4.0]),
            A: DMatrix::zeros(0, 2),
            bl: DVector::zeros(0),
            bu: DVector::zeros(0),
            lb: DVector::from_element(2, -inf),
            ub: DVector::from_element(2, inf),
        };
        let s = ClarabelQp::new().solve(&qp);
        assert_eq!(s.status, QpStatus::Optimal);
        assert!(
            (s.x[0] - 1.0).abs() < 1e-6 && (s.x[1] + 1.0).abs() < 1e-6,
            "{}",
            s.x
        );
        assert!((s.objective + 3.0).abs() < 1e-6);
        let empty = DenseQp {
            H: DMatrix::zeros(0, 0),
            f: DVector::zeros(0),
            A: DMatrix::zeros(0, 0),
            bl: DVector::zeros(0),
            bu: DVector::zeros(0),
            lb: DVector::zeros(0),
            ub: DVector::zeros(0),
        };
        assert_eq!(ClarabelQp::new().solve(&empty).status, QpStatus::Optimal);
        // rows over no variable: 0 within [bl, bu] or not
        let rows = |bl: f64, bu: f64| DenseQp {
            A: DMatrix::zeros(1, 0),
            bl: DVector::from_element(1, bl),
            bu: DVector::from_element(1, bu),
            ..empty.clone()
        };
        assert_eq!(
            ClarabelQp::new().solve(&rows(-1.0, 2.0)).status,
            QpStatus::Optimal
        );
        assert_eq!(
            ClarabelQp::new().solve(&rows(0.5, 2.0)).status,
            QpStatus::Infeasible
        );
    }
}
