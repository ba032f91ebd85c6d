//! The hybrid MPC's configuration: weights, references, bounds, the terminal set, and their
//! checks against the MLD's sizes.

use super::*;

/// A quadratic weight: diagonal (one entry per component) or a full symmetric PSD matrix
/// (read from a vector or an array of rows).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(untagged)]
pub enum Weight {
    /// `diag(w)`.
    Diag(Vec<f64>),
    /// A full matrix (rows).
    Full(Vec<Vec<f64>>),
}

impl Weight {
    /// The dense matrix after validation (dimension `dim`, finite, symmetric, PSD).
    pub(super) fn matrix(&self, dim: usize, what: &str) -> Result<DMatrix<f64>, HybridError> {
        let err = |problem| {
            Err(ConfigError::Weight {
                name: what.to_string(),
                problem,
            }
            .into())
        };
        let m = match self {
            Weight::Diag(w) => {
                if w.len() != dim {
                    return err(WeightError::Length {
                        len: w.len(),
                        expected: dim,
                    });
                }
                if let Some(v) = w.iter().find(|v| !v.is_finite()) {
                    return err(WeightError::NotFinite(*v));
                }
                if let Some(v) = w.iter().find(|v| **v < 0.0) {
                    return err(WeightError::Negative(*v));
                }
                DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(w))
            }
            Weight::Full(rows) => {
                if rows.len() != dim || rows.iter().any(|r| r.len() != dim) {
                    return err(WeightError::Shape(dim));
                }
                let m = DMatrix::from_fn(dim, dim, |i, j| rows[i][j]);
                if m.iter().any(|v| !v.is_finite()) {
                    return err(WeightError::NonFinite);
                }
                let scale = m.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                if (&m - m.transpose()).iter().any(|v| v.abs() > 1e-12 * scale) {
                    return err(WeightError::NotSymmetric);
                }
                if dim > 0 {
                    let ev = m.clone().symmetric_eigen().eigenvalues;
                    let min = ev.iter().fold(f64::INFINITY, |a, &v| a.min(v));
                    if min < -1e-10 * scale {
                        return err(WeightError::NotPsd(min));
                    }
                }
                m
            }
        };
        Ok(m)
    }
}

/// A reference: constant over the horizon, or one vector per cost step (exactly `N` rows).
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// The same vector at every step.
    Constant(Vec<f64>),
    /// Row `t` is the reference of the `t`-th penalised step (`y(1)` or `u(0)` first).
    Trajectory(Vec<Vec<f64>>),
}

impl Reference {
    pub(super) fn at(&self, t: usize) -> &[f64] {
        match self {
            Reference::Constant(v) => v,
            Reference::Trajectory(rows) => &rows[t],
        }
    }

    pub(super) fn check(&self, dim: usize, n: usize, what: &str) -> Result<(), HybridError> {
        let bad = |problem| {
            Err(InputError::Reference {
                name: what.to_string(),
                problem,
            }
            .into())
        };
        let rows: Vec<&Vec<f64>> = match self {
            Reference::Constant(v) => vec![v],
            Reference::Trajectory(r) => {
                if r.len() != n {
                    return bad(ReferenceError::Steps {
                        len: r.len(),
                        horizon: n,
                    });
                }
                r.iter().collect()
            }
        };
        for r in rows {
            if r.len() != dim {
                return bad(ReferenceError::Length {
                    len: r.len(),
                    expected: dim,
                });
            }
            if r.iter().any(|v| !v.is_finite()) {
                return bad(ReferenceError::NonFinite);
            }
        }
        Ok(())
    }
}

/// References of every penalised quantity (`None`: zero).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct References {
    /// Outputs.
    pub y: Option<Reference>,
    /// States.
    pub x: Option<Reference>,
    /// Inputs.
    pub u: Option<Reference>,
    /// Real auxiliaries.
    pub z: Option<Reference>,
    /// Binary auxiliaries.
    pub d: Option<Reference>,
}

/// Weights of eq. (13) (`None`: no such term).
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weights {
    /// On outputs against their reference.
    pub qy: Option<Weight>,
    /// On states against their reference, `x(1)..x(N)`.
    pub qx: Option<Weight>,
    /// On the terminal state `x(N)` instead of `qx`.
    pub qx_terminal: Option<Weight>,
    /// On inputs against their reference.
    pub qu: Option<Weight>,
    /// On input increments `u(j) - u(j-1)` (`u(-1)` the previous input).
    pub qdu: Option<Weight>,
    /// On real auxiliaries against their reference.
    pub qz: Option<Weight>,
    /// On binary auxiliaries against their reference.
    pub qd: Option<Weight>,
}

/// Bounds added to the MLD's own (`None`: none; entries may be infinite).
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Input lower bounds.
    pub u_min: Option<Vec<f64>>,
    /// Input upper bounds.
    pub u_max: Option<Vec<f64>>,
    /// Input-increment lower bounds.
    pub du_min: Option<Vec<f64>>,
    /// Input-increment upper bounds.
    pub du_max: Option<Vec<f64>>,
    /// State lower bounds on `x(1)..x(N)`.
    pub x_min: Option<Vec<f64>>,
    /// State upper bounds on `x(1)..x(N)`.
    pub x_max: Option<Vec<f64>>,
    /// Output lower bounds on the penalised output steps.
    pub y_min: Option<Vec<f64>>,
    /// Output upper bounds on the penalised output steps.
    pub y_max: Option<Vec<f64>>,
}

/// A terminal polyhedron `H x(N) <= h`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Terminal {
    /// Rows of `H` (each of length nx).
    pub H: Vec<Vec<f64>>,
    /// Right-hand side.
    pub h: Vec<f64>,
}

/// Configuration of a hybrid MPC.
#[derive(Debug, Clone)]
pub struct HybridConfig {
    /// Prediction horizon `N >= 1`.
    pub horizon: usize,
    /// Weights of the cost.
    pub weights: Weights,
    /// Extra bounds.
    pub bounds: Bounds,
    /// Optional terminal polyhedron.
    pub terminal: Option<Terminal>,
    /// `c` of `c/2 d^2 - c/2 d` on binaries without cost; `None`: 1e-4 times the largest
    /// diagonal entry of the cost Hessian on a continuous variable (at least 1e-8).
    pub binary_regularization: Option<f64>,
    /// `eps` of `eps z^2` added on every real auxiliary when the Hessian is singular
    /// otherwise; `None`: 1e-5 times the largest diagonal entry of the cost Hessian if needed,
    /// else 0; `Some(0.0)`: never (the QP then runs proximal iterations).
    pub aux_regularization: Option<f64>,
    /// How the MIQP is posed (condensed: states eliminated; sparse: states as variables).
    pub formulation: Formulation,
    /// Branch-and-bound settings. Its `tighten_big_m: None` means off for the condensed form
    /// (each step's rows are then the posed rows after presolve, so a step whose presolve fixes
    /// what the previous one fixed reuses the node QP's factorization), on for the sparse form
    /// (whose big-M rows see only the declared state boxes); measured in docs/solvers.md.
    /// [`HybridConfig::default`] has no root cuts ([`default_solver`]).
    pub solver: MiqpSettings,
}

/// The branch-and-bound settings of a hybrid MPC by default: `MiqpSettings::default()` without
/// root cuts. On the formation mission the cut probe (at 100 nodes) ran on the largest trees
/// and paid nowhere: per vehicle the same trees, 0.85 % more instructions; centralized, the
/// 217-node step grew to 238 nodes and 140 -> 236 ms (docs/solvers.md). `[solver] cut_rounds`
/// turns them on.
pub fn default_solver() -> MiqpSettings {
    let mut s = MiqpSettings::default();
    s.cuts.rounds = 0;
    s
}

/// How the hybrid MPC poses its MIQP.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Formulation {
    /// States eliminated: every predicted state is an affine function of `x(0)`, `u(-1)` and
    /// the decisions (see the module docs for why this is the default).
    #[default]
    Condensed,
    /// States `x(1)..x(N)` as variables (Boolean states as binaries) within their bounds, tied
    /// by equality rows `x(j+1) = A x(j) + B1 u(j) + B2 d(j) + B3 z(j) + B5`: the form a YALMIP
    /// or CPLEX-API user writes, for comparison and benchmarks.
    Sparse,
}

pub(super) fn check_vec(
    v: &Option<Vec<f64>>,
    dim: usize,
    what: &'static str,
) -> Result<(), HybridError> {
    if let Some(v) = v {
        if v.len() != dim {
            return Err(ConfigError::BoundLength {
                name: what,
                len: v.len(),
                expected: dim,
            }
            .into());
        }
        if v.iter().any(|x| x.is_nan()) {
            return Err(ConfigError::BoundNan { name: what }.into());
        }
    }
    Ok(())
}

pub(super) fn pick(v: &Option<Vec<f64>>, i: usize, default: f64) -> f64 {
    v.as_ref().map_or(default, |v| v[i])
}

impl Default for HybridConfig {
    fn default() -> Self {
        HybridConfig {
            horizon: 10,
            weights: Weights::default(),
            bounds: Bounds::default(),
            terminal: None,
            binary_regularization: None,
            aux_regularization: None,
            formulation: Formulation::Condensed,
            solver: default_solver(),
        }
    }
}
