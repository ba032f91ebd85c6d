//! Settings of the active-set solver and its outcome statuses.

use super::*;

/// Settings of the active-set solver. All tolerances are in the scaled LDP space (unit rows).
#[derive(Debug, Clone)]
pub struct ActiveSetSettings {
    /// Maximum inner iterations per solve (summed over proximal outer iterations).
    pub max_iter: usize,
    /// A row counts as violated when its scaled slack is below `-primal_tol`.
    pub primal_tol: f64,
    /// A multiplier counts as of wrong sign beyond `dual_tol`.
    pub dual_tol: f64,
    /// A new row is linearly dependent on the working set when its pivot is below `sing_tol`.
    pub sing_tol: f64,
    /// Relative proximal regularization for a semidefinite `H`:
    /// `eps = max(prox_eps * max(1, max H_ii), prox_eps_f * ||f||_inf)` (`f` as loaded with
    /// `H` and `A`).
    pub prox_eps: f64,
    /// The part of the proximal `eps` scaled by the linear term (see `prox_eps`). The LDP's
    /// tolerances, in unit rows of `A R^{-1}`, allow `1 / sqrt(eps)` times more in `x`, and
    /// `x = R^{-1}(u - v)` rounds at `1e-16 ||f|| / eps`: with `eps = 1e-6` an LP whose costs
    /// are in the hundreds missed its rows by 5e-4 (measured on facility-location MILPs).
    pub prox_eps_f: f64,
    /// Maximum proximal outer iterations.
    pub prox_max_outer: usize,
    /// Proximal convergence: `||x_{k+1} - x_k||_inf <= prox_tol * (1 + ||x||_inf)`.
    pub prox_tol: f64,
    /// Start each solve from the previous solve's working set (when dimensions and `H`, `A` agree).
    pub warm_start: bool,
    /// Share the coupled part of rows that are parallel there (see `RowGrouping`).
    pub row_grouping: RowGrouping,
}

/// Rows whose coefficients on the coupled variables (those with off-diagonal entries in `H`)
/// are parallel share one direction: the row is `s_r g' x_C + (its decoupled entries)`. Then
/// the products the iteration needs (row activities in pricing, `M_W M_a` for a new row,
/// `u = -M_W' lam`) cost one dot product per distinct direction plus the decoupled entries,
/// instead of the coupled entries of every row. Big-M models give many such rows: both rows of
/// an `AD` item, and condition rows of several obstacles over the same predicted position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RowGrouping {
    /// Group when the rows with a coupled part are at least twice as many as their distinct
    /// directions, unless `M` is dense enough to be kept as dense rows.
    #[default]
    Auto,
    /// Never group (every row by its own entries).
    Never,
    /// Always group (up to 1,024 directions), e.g. to test the grouped path.
    Always,
}

/// Outcome of the low-level solve (`ActiveSetSolver::solve_rows`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LdpStatus {
    /// Optimal to tolerance.
    Optimal,
    /// Infeasible constraints.
    Infeasible,
    /// The lower bound exceeded the given cutoff before optimality (the node is dominated).
    Cutoff,
    /// Iteration limit reached.
    IterationLimit,
    /// Unbounded (semidefinite `H` only).
    Unbounded,
    /// Numerical failure or invalid data.
    NumericalError,
}

impl Default for ActiveSetSettings {
    fn default() -> Self {
        ActiveSetSettings {
            max_iter: 10_000,
            primal_tol: 1e-9,
            dual_tol: 1e-12,
            sing_tol: 1e-9,
            prox_eps: 1e-6,
            prox_eps_f: 1e-4,
            prox_max_outer: 2_000,
            prox_tol: 1e-9,
            warm_start: true,
            row_grouping: RowGrouping::Auto,
        }
    }
}

impl ActiveSetSettings {
    /// Check that every tolerance is finite and positive and the limits are nonzero.
    pub fn validate(&self) -> Result<(), ActiveSetSettingsError> {
        let pos = [
            ("primal_tol", self.primal_tol),
            ("dual_tol", self.dual_tol),
            ("sing_tol", self.sing_tol),
            ("prox_eps", self.prox_eps),
            ("prox_eps_f", self.prox_eps_f),
            ("prox_tol", self.prox_tol),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(ActiveSetSettingsError::NotPositive { name, value: v });
            }
        }
        if self.max_iter == 0 || self.prox_max_outer == 0 {
            return Err(ActiveSetSettingsError::ZeroLimit);
        }
        Ok(())
    }
}

/// Why [`ActiveSetSettings::validate`] refused the settings.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ActiveSetSettingsError {
    /// A tolerance that is not finite and positive.
    #[error("{name} must be finite and positive, got {value}")]
    NotPositive {
        /// The field (`primal_tol`, `dual_tol`, `sing_tol`, `prox_eps`, `prox_eps_f`, `prox_tol`).
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// `max_iter` or `prox_max_outer` is 0.
    #[error("max_iter and prox_max_outer must be positive")]
    ZeroLimit,
}

impl LdpStatus {
    /// The corresponding QP status (`Cutoff` maps to `Infeasible`: no point beats the cutoff).
    pub fn to_qp(self) -> QpStatus {
        match self {
            LdpStatus::Optimal => QpStatus::Optimal,
            LdpStatus::Infeasible | LdpStatus::Cutoff => QpStatus::Infeasible,
            LdpStatus::IterationLimit => QpStatus::IterationLimit,
            LdpStatus::Unbounded => QpStatus::Unbounded,
            LdpStatus::NumericalError => QpStatus::NumericalError,
        }
    }
}
