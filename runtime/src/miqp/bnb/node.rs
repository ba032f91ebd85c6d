//! Nodes of the search tree and the propagated states they carry.

pub(super) struct Node {
    /// Per binary: -1 free, 0 or 1 fixed.
    pub(super) fix: Vec<i8>,
    /// Lower bound inherited from the parent relaxation.
    pub(super) bound: f64,
    pub(super) depth: usize,
    /// In the subtree of the warm-start hint (searched first, then dropped).
    pub(super) hint: bool,
    /// How this node was made: (binary, up branch, parent bound, distance moved).
    pub(super) branched: Option<(usize, bool, f64, f64)>,
    /// The parent's propagated state (far children), to propagate only the difference.
    pub(super) pstate: Option<Box<PState>>,
}

/// The root propagation done for the big-M tightening: the fixings it started from, its
/// outcome and its state.
pub(super) struct RootState {
    pub(super) fix0: Vec<i8>,
    pub(super) result: Option<usize>,
    pub(super) fix: Vec<i8>,
    pub(super) lo: Vec<f64>,
    pub(super) hi: Vec<f64>,
}

/// Bounds and fixings after a node's propagation.
pub(super) struct PState {
    pub(super) fix: Vec<i8>,
    pub(super) lo: Vec<f64>,
    pub(super) hi: Vec<f64>,
}
