//! The hybrid MPC as data: the keys of `hysc mpc`'s configuration file and of the Python
//! package's `HybridMpc(mld, config)`, spelled once here, and their mapping onto
//! [`HybridConfig`].
//!
//! A controller ([`HybridSpec`]):
//! ```toml
//! horizon = 5            # N (required)
//! formulation = "sparse" # states as variables with equality rows (default "condensed")
//! [weights]              # e'Qe weights: a vector (diagonal) or an array of rows (full)
//! qy = [1.0, 0.0]        # outputs; also qx, qx_terminal, qu, qdu (increments), qz, qd
//! [bounds]               # u_min, u_max, du_min, du_max, x_min, x_max, y_min, y_max (inf ok)
//! [terminal]             # H x(N) <= h: H = [[...], ...], h = [...]
//! [solver]               # time_limit_s, node_limit, abs_gap, rel_gap, branching
//!                        # ("earliest" | "most_fractional" | "pseudocost"), binary_regularization,
//!                        # aux_regularization, bound_rounds (proximal rounds of the node bound)
//! ```
//! A closed-loop run ([`RunSpec`], the whole file of `hysc mpc`) adds
//! ```toml
//! steps = 30             # closed-loop steps (required)
//! x0 = [20.0, 0.0]       # initial state: an array (nx entries) or a table by state name
//! u0 = [0.0]             # previous input at step 0 (default 0)
//! hold = [0.0]           # fallback input when no plan exists (default: the previous input)
//! [reference]            # a vector (constant) or an array of rows over closed-loop time
//! y = [21.0, 0.0]        # (row t is time t, the last row is held); also x, u, z, d
//! ```

use super::{Bounds, Formulation, HybridConfig, Reference, References, Terminal, Weights};
use crate::miqp::{Branching, MiqpSettings};
use compiler::mld::Mld;
use serde::Deserialize;
use std::collections::BTreeMap;

/// A vector or a matrix given as an array of rows.
#[derive(Deserialize, Debug, Clone, PartialEq)]
#[serde(untagged)]
pub enum VecOrRows {
    /// One vector.
    Vec(Vec<f64>),
    /// Rows.
    Rows(Vec<Vec<f64>>),
}

impl VecOrRows {
    /// As rows (a vector is one row).
    pub fn rows(&self) -> Vec<Vec<f64>> {
        match self {
            VecOrRows::Vec(v) => vec![v.clone()],
            VecOrRows::Rows(r) => r.clone(),
        }
    }
}

/// Settings of the branch-and-bound (`[solver]`); `None` keeps the default.
#[derive(Deserialize, Debug, Clone, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// Wall-clock limit per solve, seconds.
    pub time_limit_s: Option<f64>,
    /// Most nodes per solve.
    pub node_limit: Option<usize>,
    /// Absolute optimality gap.
    pub abs_gap: Option<f64>,
    /// Relative optimality gap.
    pub rel_gap: Option<f64>,
    /// Branching rule.
    pub branching: Option<Branching>,
    /// `c` of `c/2 d^2 - c/2 d` on binaries without cost.
    pub binary_regularization: Option<f64>,
    /// `eps` of `eps z^2` on real auxiliaries (hybrid MPC only).
    pub aux_regularization: Option<f64>,
    /// Proximal re-centering rounds of the node bound.
    pub bound_rounds: Option<usize>,
    /// Root big-M coefficient tightening (`MiqpSettings::tighten_big_m`; off in a hybrid MPC
    /// by default, on for a plain MIQP).
    pub tighten_big_m: Option<bool>,
    /// Presolve only past this many nodes (`MiqpSettings::presolve_after_nodes`; 0: from the
    /// start; unset: 4 in the condensed hybrid MPC, from the start otherwise).
    pub presolve_after_nodes: Option<usize>,
    /// Root cut rounds (`MiqpSettings::cuts.rounds`; 0: no cuts).
    pub cut_rounds: Option<usize>,
    /// Cuts only for searches past this many nodes (`MiqpSettings::cuts.after_nodes`; 0: at
    /// the root of every presolved solve).
    pub cuts_after_nodes: Option<usize>,
}

impl SolverSpec {
    /// Write the limits, gaps, branching rule and bound rounds into `s`. The two
    /// regularizations are left to the caller: a hybrid MPC poses them in its problem
    /// ([`HybridSpec::to_config`]), a plain MIQP takes `binary_regularization` as the solver's
    /// own weight.
    pub fn apply(&self, s: &mut MiqpSettings) {
        if let Some(v) = self.time_limit_s {
            s.time_limit_s = v;
        }
        if let Some(v) = self.node_limit {
            s.node_limit = v;
        }
        if let Some(v) = self.abs_gap {
            s.abs_gap = v;
        }
        if let Some(v) = self.rel_gap {
            s.rel_gap = v;
        }
        if let Some(v) = self.branching {
            s.branching = v;
        }
        if let Some(v) = self.tighten_big_m {
            s.tighten_big_m = Some(v);
        }
        if let Some(v) = self.presolve_after_nodes {
            s.presolve_after_nodes = Some(v);
        }
        if let Some(v) = self.bound_rounds {
            s.bound_rounds = v;
        }
        if let Some(v) = self.cut_rounds {
            s.cuts.rounds = v;
        }
        if let Some(v) = self.cuts_after_nodes {
            s.cuts.after_nodes = v;
        }
    }
}

/// A hybrid MPC controller: horizon, cost, bounds, terminal set, solver settings.
#[derive(Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HybridSpec {
    /// Prediction horizon `N`.
    pub horizon: usize,
    /// Weights of eq. (13).
    #[serde(default)]
    pub weights: Weights,
    /// Bounds added to the MLD's own.
    #[serde(default)]
    pub bounds: Bounds,
    /// Terminal polyhedron.
    pub terminal: Option<Terminal>,
    /// `"condensed"` (default) or `"sparse"`.
    #[serde(default)]
    pub formulation: Formulation,
    /// Branch-and-bound settings.
    #[serde(default)]
    pub solver: SolverSpec,
}

impl HybridSpec {
    /// The [`HybridConfig`] this describes (validated later by `HybridMpc::new`).
    pub fn to_config(&self) -> HybridConfig {
        let mut solver = super::config::default_solver();
        self.solver.apply(&mut solver);
        HybridConfig {
            horizon: self.horizon,
            weights: self.weights.clone(),
            bounds: self.bounds.clone(),
            terminal: self.terminal.clone(),
            binary_regularization: self.solver.binary_regularization,
            aux_regularization: self.solver.aux_regularization,
            formulation: self.formulation,
            solver,
        }
    }
}

/// Why a configuration could not be read or applied to a model.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SpecError {
    /// Not TOML, or a key or value the configuration does not have (the TOML reader's message,
    /// which names the line).
    #[error("{message}")]
    Toml {
        /// The message.
        message: String,
        /// Byte span in the text, when known.
        span: Option<std::ops::Range<usize>>,
    },
    /// `x0` names something that is no state of the model.
    #[error("x0: `{name}` is not a state of {model} (states: {})", states.join(", "))]
    UnknownState {
        /// The name in `x0`.
        name: String,
        /// The model.
        model: String,
        /// Its states.
        states: Vec<String>,
    },
    /// `x0` lacks states of the model (their names).
    #[error("x0: no value for {}", .0.join(", "))]
    MissingStates(Vec<String>),
}

/// The initial state: an array, or a table by state name.
#[derive(Deserialize, Debug, Clone, PartialEq)]
#[serde(untagged)]
pub enum StateSpec {
    /// `nx` values in the MLD's order.
    Vec(Vec<f64>),
    /// One value per state name.
    Table(BTreeMap<String, f64>),
}

impl StateSpec {
    /// The state vector of `mld` (every name known, none missing).
    pub fn resolve(&self, mld: &Mld) -> Result<Vec<f64>, SpecError> {
        match self {
            StateSpec::Vec(v) => Ok(v.clone()),
            StateSpec::Table(t) => {
                if let Some(k) = t.keys().find(|k| !mld.names.x.contains(k)) {
                    return Err(SpecError::UnknownState {
                        name: k.clone(),
                        model: mld.name.clone(),
                        states: mld.names.x.clone(),
                    });
                }
                let missing: Vec<&str> = mld
                    .names
                    .x
                    .iter()
                    .filter(|n| !t.contains_key(*n))
                    .map(String::as_str)
                    .collect();
                if !missing.is_empty() {
                    return Err(SpecError::MissingStates(
                        missing.into_iter().map(str::to_string).collect(),
                    ));
                }
                Ok(mld.names.x.iter().map(|n| t[n]).collect())
            }
        }
    }
}

/// References over closed-loop time (`[reference]`): per quantity a vector (constant) or rows
/// (row `t` is time `t`, the last row is held).
#[derive(Deserialize, Debug, Clone, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSchedule {
    /// Outputs.
    pub y: Option<VecOrRows>,
    /// States.
    pub x: Option<VecOrRows>,
    /// Inputs.
    pub u: Option<VecOrRows>,
    /// Real auxiliaries.
    pub z: Option<VecOrRows>,
    /// Binary auxiliaries.
    pub d: Option<VecOrRows>,
}

/// The horizon window of `rows` starting at absolute time `t0`.
fn window(rows: &Option<VecOrRows>, t0: usize, n: usize) -> Option<Reference> {
    let rows = rows.as_ref()?.rows();
    let last = rows.len().checked_sub(1)?;
    if last == 0 {
        return rows.into_iter().next().map(Reference::Constant);
    }
    Some(Reference::Trajectory(
        (0..n).map(|i| rows[(t0 + i).min(last)].clone()).collect(),
    ))
}

impl ReferenceSchedule {
    /// The same keys read as one solve's references (not over closed-loop time): a vector is
    /// constant over the horizon, rows are one per penalised step (exactly `N` of them).
    pub fn horizon(&self) -> References {
        let one = |v: &Option<VecOrRows>| {
            v.as_ref().map(|v| match v {
                VecOrRows::Vec(c) => Reference::Constant(c.clone()),
                VecOrRows::Rows(r) => Reference::Trajectory(r.clone()),
            })
        };
        References {
            y: one(&self.y),
            x: one(&self.x),
            u: one(&self.u),
            z: one(&self.z),
            d: one(&self.d),
        }
    }

    /// The references of the solve at closed-loop step `k` for horizon `n`; `out_from` is
    /// `HybridMpc::first_output_step` (outputs are penalised from `y(out_from)`, states from
    /// `x(1)`, the rest from step 0).
    pub fn at(&self, k: usize, n: usize, out_from: usize) -> References {
        References {
            y: window(&self.y, k + out_from, n),
            x: window(&self.x, k + 1, n),
            u: window(&self.u, k, n),
            z: window(&self.z, k, n),
            d: window(&self.d, k, n),
        }
    }
}

/// A closed-loop run on the MLD (the configuration file of `hysc mpc`): the controller's keys
/// of [`HybridSpec`] and the run's own.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Prediction horizon `N`.
    pub horizon: usize,
    /// Closed-loop steps.
    pub steps: usize,
    /// Initial state.
    pub x0: StateSpec,
    /// Previous input at step 0 (default 0).
    pub u0: Option<Vec<f64>>,
    /// Fallback input when no plan exists (default: the previous input).
    pub hold: Option<Vec<f64>>,
    /// Weights of eq. (13).
    #[serde(default)]
    pub weights: Weights,
    /// References over closed-loop time.
    #[serde(default)]
    pub reference: ReferenceSchedule,
    /// Bounds added to the MLD's own.
    #[serde(default)]
    pub bounds: Bounds,
    /// Terminal polyhedron.
    pub terminal: Option<Terminal>,
    /// `"condensed"` (default) or `"sparse"`.
    #[serde(default)]
    pub formulation: Formulation,
    /// Branch-and-bound settings.
    #[serde(default)]
    pub solver: SolverSpec,
}

impl RunSpec {
    /// Read the TOML text of a configuration file (messages name the key and the line).
    pub fn from_toml(text: &str) -> Result<RunSpec, SpecError> {
        toml::from_str(text).map_err(|e: toml::de::Error| SpecError::Toml {
            span: e.span(),
            message: e.to_string(),
        })
    }

    /// The controller part.
    pub fn controller(&self) -> HybridSpec {
        HybridSpec {
            horizon: self.horizon,
            weights: self.weights.clone(),
            bounds: self.bounds.clone(),
            terminal: self.terminal.clone(),
            formulation: self.formulation,
            solver: self.solver.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn branching_names_and_unknown_keys() {
        let s: HybridSpec =
            toml::from_str("horizon = 3\n[solver]\nbranching = \"most_fractional\"\n").unwrap();
        assert_eq!(s.to_config().solver.branching, Branching::MostFractional);
        let e = toml::from_str::<HybridSpec>("horizon = 3\n[solver]\nbranching = \"best\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("earliest") && e.contains("pseudocost"), "{e}");
        let e = toml::from_str::<HybridSpec>("horizon = 3\nsteps = 2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("steps"), "{e}");
    }

    /// `tighten_big_m` unset stays `None` (the hybrid MPC decides by formulation); set, it is
    /// passed on.
    #[test]
    fn tighten_big_m_key() {
        let s: HybridSpec = toml::from_str("horizon = 3\n").unwrap();
        assert_eq!(s.to_config().solver.tighten_big_m, None);
        let s: HybridSpec =
            toml::from_str("horizon = 3\n[solver]\ntighten_big_m = true\n").unwrap();
        assert_eq!(s.to_config().solver.tighten_big_m, Some(true));
        assert_eq!(s.to_config().solver.presolve_after_nodes, None);
        let s: HybridSpec =
            toml::from_str("horizon = 3\n[solver]\npresolve_after_nodes = 0\n").unwrap();
        assert_eq!(s.to_config().solver.presolve_after_nodes, Some(0));
        // no root cuts in a hybrid MPC unless asked for
        assert_eq!(s.to_config().solver.cuts.rounds, 0);
        let s: HybridSpec =
            toml::from_str("horizon = 3\n[solver]\ncut_rounds = 4\ncuts_after_nodes = 0\n")
                .unwrap();
        let c = s.to_config().solver.cuts;
        assert_eq!((c.rounds, c.after_nodes), (4, 0));
    }

    #[test]
    fn reference_windows() {
        let r = ReferenceSchedule {
            y: Some(VecOrRows::Rows(vec![vec![1.0], vec![2.0], vec![3.0]])),
            u: Some(VecOrRows::Vec(vec![0.5])),
            ..Default::default()
        };
        let w = r.at(1, 3, 1);
        assert_eq!(
            w.y,
            Some(Reference::Trajectory(vec![vec![3.0], vec![3.0], vec![3.0]]))
        );
        assert_eq!(w.u, Some(Reference::Constant(vec![0.5])));
        assert_eq!(w.x, None);
        assert_eq!(
            r.at(0, 2, 0).y,
            Some(Reference::Trajectory(vec![vec![1.0], vec![2.0]]))
        );
    }
}
