//! Why a hybrid MPC could not be built or a step could not be posed: one enum per stage, each
//! variant holding the data its message names.

use crate::miqp::{MiqpError, MiqpSettingsError};
use compiler::mld::ShapeError;

/// Why a hybrid MPC could not be built or a solve could not be posed (bad input; an infeasible
/// step is a status, not an error).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HybridError {
    /// The MLD is malformed (shapes, NaN entries).
    #[error("invalid MLD: {0}")]
    Mld(#[from] MldError),
    /// The configuration is invalid (weights, bounds, horizon, settings).
    #[error("invalid hybrid MPC configuration: {0}")]
    Config(#[from] ConfigError),
    /// A per-step input is invalid (state, previous input, reference).
    #[error("invalid hybrid MPC input: {0}")]
    Input(#[from] InputError),
    /// The posed MIQP was refused by the solver.
    #[error("MIQP refused: {0}")]
    Solver(#[source] MiqpError),
    /// The plant (the MLD) could not be advanced.
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
}

/// A malformed MLD.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MldError {
    /// Dimensions that disagree with the counts.
    #[error("{0}")]
    Shape(#[from] ShapeError),
    /// A matrix or constant vector (`A`, ..., `E4`, `B5`, `D5`, `E5`) with a NaN or infinite
    /// entry.
    #[error("{name} has a NaN or infinite entry")]
    NonFinite {
        /// The matrix or vector.
        name: &'static str,
    },
    /// A bound vector (`xl`, `xu`, `ul`, `uu`, `zl`, `zu`) with a NaN entry.
    #[error("{name} has a NaN entry")]
    NanBound {
        /// The bound vector.
        name: &'static str,
    },
}

/// An invalid [`HybridConfig`](super::HybridConfig).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A horizon of 0.
    #[error("horizon must be at least 1")]
    Horizon,
    /// The branch-and-bound settings.
    #[error("{0}")]
    Solver(#[from] MiqpSettingsError),
    /// A bound vector of the wrong length.
    #[error("{name} has {len} entries, expected {expected}")]
    BoundLength {
        /// The bound (`u_min`, `x_max`, ...).
        name: &'static str,
        /// Its length.
        len: usize,
        /// The MLD's dimension.
        expected: usize,
    },
    /// A bound vector with a NaN entry.
    #[error("{name} has a NaN entry")]
    BoundNan {
        /// The bound (`u_min`, `x_max`, ...).
        name: &'static str,
    },
    /// A terminal set whose `H` and `h` do not fit the state.
    #[error("terminal: H must have nx = {nx} columns and as many rows as h ({rows})")]
    TerminalShape {
        /// The number of states.
        nx: usize,
        /// The length of `h`.
        rows: usize,
    },
    /// A NaN entry in the terminal set.
    #[error("terminal: NaN entry")]
    TerminalNan,
    /// An infinite entry in the terminal set's `H`.
    #[error("terminal: infinite entry in H")]
    TerminalInfinite,
    /// A weight matrix that is not a valid cost.
    #[error("weight {name}: {problem}")]
    Weight {
        /// The weight (`qy`, `qx`, ...).
        name: String,
        /// What is wrong with it.
        problem: WeightError,
    },
    /// A regularization that is negative or not finite.
    #[error("{name} must be finite and >= 0, got {value}")]
    Regularization {
        /// `binary_regularization` or `aux_regularization`.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// What is wrong with one weight.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightError {
    /// A diagonal of the wrong length.
    #[error("has {len} entries, expected {expected}")]
    Length {
        /// Its length.
        len: usize,
        /// The dimension it weighs.
        expected: usize,
    },
    /// A diagonal entry that is not finite.
    #[error("entry {0} is not finite")]
    NotFinite(f64),
    /// A negative diagonal entry.
    #[error("entry {0} is negative")]
    Negative(f64),
    /// A full matrix of the wrong shape (the dimension it weighs).
    #[error("must be {0}x{0}")]
    Shape(usize),
    /// A full matrix with a NaN or infinite entry.
    #[error("has a NaN or infinite entry")]
    NonFinite,
    /// A full matrix that is not symmetric.
    #[error("is not symmetric")]
    NotSymmetric,
    /// A full matrix with a negative eigenvalue (its smallest).
    #[error("is not positive semidefinite (eigenvalue {0:.3e})")]
    NotPsd(f64),
}

/// An invalid per-step input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    /// `x0` of the wrong length.
    #[error("x0 has {len} entries, expected nx = {nx}")]
    StateLength {
        /// Its length.
        len: usize,
        /// The number of states.
        nx: usize,
    },
    /// The previous input of the wrong length.
    #[error("previous input has {len} entries, expected nu = {nu}")]
    InputLength {
        /// Its length.
        len: usize,
        /// The number of inputs.
        nu: usize,
    },
    /// A NaN or infinite entry of `x0` (the entry).
    #[error("x0 has the entry {0}")]
    StateEntry(f64),
    /// A NaN or infinite entry of the previous input (the entry).
    #[error("previous input has the entry {0}")]
    InputEntry(f64),
    /// A reference that does not fit.
    #[error("reference {name}: {problem}")]
    Reference {
        /// The referenced quantity (`y`, `x`, `u`, `z`, `d`).
        name: String,
        /// What is wrong with it.
        problem: ReferenceError,
    },
    /// A hold input of the wrong length or with a NaN or infinite entry.
    #[error("hold input must have nu = {nu} finite entries")]
    Hold {
        /// The number of inputs.
        nu: usize,
    },
}

/// What is wrong with one reference.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReferenceError {
    /// A trajectory whose length is not the horizon.
    #[error("has {len} steps, expected the horizon {horizon}")]
    Steps {
        /// Its number of rows.
        len: usize,
        /// The horizon.
        horizon: usize,
    },
    /// A row of the wrong length.
    #[error("has {len} entries, expected {expected}")]
    Length {
        /// Its length.
        len: usize,
        /// The dimension of the quantity.
        expected: usize,
    },
    /// A NaN or infinite entry.
    #[error("has a NaN or infinite entry")]
    NonFinite,
}

/// Why the plant (the MLD) could not be advanced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// Neither the applied nor the hold input admits auxiliary values at the state.
    #[error(
        "step {step}: no auxiliary values satisfy the MLD for the applied input {input:?} at \
         state {state:?}"
    )]
    NoAuxiliary {
        /// The closed-loop step.
        step: usize,
        /// The applied input.
        input: Vec<f64>,
        /// The state.
        state: Vec<f64>,
    },
}
