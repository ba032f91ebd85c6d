//! Nodes of the search tree, the propagated states they carry, and the node queue.

use super::ctx::Ctx;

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

/// What every node starts from: the root's propagated fixings and bounds, and the QP's row
/// bounds before any fixing (variables, then rows).
pub(super) struct Root {
    pub(super) fix: Vec<i8>,
    pub(super) lo: Vec<f64>,
    pub(super) hi: Vec<f64>,
    pub(super) base_lo: Vec<f64>,
    pub(super) base_hi: Vec<f64>,
}

/// Root fixings from the binaries' bounds (`None`: a binary admits neither 0 nor 1).
pub(super) fn root_fixings(ctx: &Ctx) -> Option<Vec<i8>> {
    let tol_b = ctx.tol;
    let mut fix = vec![-1i8; ctx.bins.len()];
    for (k, &j) in ctx.bins.iter().enumerate() {
        let (lb, ub) = (ctx.lb[j], ctx.ub[j]);
        let can0 = lb <= tol_b && ub >= -tol_b;
        let can1 = lb <= 1.0 + tol_b && ub >= 1.0 - tol_b;
        match (can0, can1) {
            (true, true) => {}
            (true, false) => fix[k] = 0,
            (false, true) => fix[k] = 1,
            (false, false) => return None,
        }
    }
    Some(fix)
}

/// The open nodes and the policy that picks the next: the near child of the last node first
/// (a plunge, hot-started from its parent's factors); else depth first until an incumbent
/// exists, best bound (deeper on ties) after.
pub(super) struct Queue {
    pub(super) open: Vec<Node>,
    pub(super) next: Option<Node>,
    /// Node budget of the warm-start hint's subtree (0: no hint phase, or it is over).
    pub(super) hint_budget: usize,
}

impl Queue {
    /// The root alone, or, with a consistent `hint`, the hint's node first.
    pub(super) fn new(root_fix: &[i8], hint: Option<&[f64]>, int_tol: f64) -> Queue {
        let mut q = Queue {
            open: Vec::new(),
            next: None,
            hint_budget: 0,
        };
        if let Some((node, budget)) = hint.and_then(|h| hint_node(h, root_fix, int_tol)) {
            q.next = Some(node);
            q.hint_budget = budget;
        }
        q.open.push(Node {
            fix: root_fix.to_vec(),
            bound: f64::NEG_INFINITY,
            depth: 0,
            hint: false,
            branched: None,
            pstate: None,
        });
        q
    }

    pub(super) fn is_empty(&self) -> bool {
        self.next.is_none() && self.open.is_empty()
    }

    /// The next node to solve and whether it is the plunge's near child (hot).
    pub(super) fn pick(&mut self, by_bound: bool) -> (Node, bool) {
        if let Some(nd) = self.next.take() {
            return (nd, true);
        }
        let idx = if !by_bound {
            self.open.len() - 1
        } else {
            let mut best = 0;
            for (i, nd) in self.open.iter().enumerate() {
                let b = &self.open[best];
                if nd.bound < b.bound || (nd.bound == b.bound && nd.depth > b.depth) {
                    best = i;
                }
            }
            best
        };
        (self.open.swap_remove(idx), false)
    }

    /// Drop the hint's nodes: the tree from the root covers them.
    pub(super) fn end_hint_phase(&mut self) {
        self.hint_budget = 0;
        self.open.retain(|nd| !nd.hint);
        if self.next.as_ref().is_some_and(|nd| nd.hint) {
            self.next = None;
        }
    }

    /// The least bound of the nodes not yet solved.
    pub(super) fn open_bound(&self) -> f64 {
        self.open
            .iter()
            .chain(self.next.iter())
            .fold(f64::INFINITY, |b, nd| b.min(nd.bound))
    }

    /// Branch `node` on binary `k` (relaxed value `xj`): the far child goes to the open nodes
    /// (with the parent's propagated state, if any), the near child is solved next.
    pub(super) fn branch(
        &mut self,
        node: Node,
        k: usize,
        xj: f64,
        relax: f64,
        pstate: Option<Box<PState>>,
    ) {
        let near: i8 = if xj < 0.5 { 0 } else { 1 };
        let moved = |up: bool| if up { 1.0 - xj } else { xj };
        let mut far_fix = node.fix.clone();
        far_fix[k] = 1 - near;
        self.open.push(Node {
            fix: far_fix,
            bound: relax,
            depth: node.depth + 1,
            hint: node.hint,
            branched: Some((k, near == 0, relax, moved(near == 0))),
            pstate,
        });
        let mut near_fix = node.fix;
        near_fix[k] = near;
        self.next = Some(Node {
            fix: near_fix,
            bound: relax,
            depth: node.depth + 1,
            hint: node.hint,
            branched: Some((k, near == 1, relax, moved(near == 1))),
            pstate: None,
        });
    }
}

/// Warm-start hint: a (partial) binary assignment, NaN = free. Its subtree is searched first,
/// depth first, within a node budget; the first incumbent found there (or the exhausted budget)
/// ends this phase. `None` when the hint is malformed or contradicts the root's fixings.
fn hint_node(h: &[f64], root_fix: &[i8], int_tol: f64) -> Option<(Node, usize)> {
    let valid = h.len() == root_fix.len()
        && h.iter()
            .all(|v| v.is_nan() || ((v - v.round()).abs() <= int_tol && (-0.5..1.5).contains(v)));
    if !valid {
        return None;
    }
    let mut fix = root_fix.to_vec();
    for (k, v) in h.iter().enumerate() {
        if v.is_nan() {
            continue;
        }
        let b = v.round() as i8;
        if fix[k] >= 0 && fix[k] != b {
            return None;
        }
        fix[k] = b;
    }
    let free = fix.iter().filter(|&&v| v < 0).count();
    let node = Node {
        fix,
        bound: f64::NEG_INFINITY,
        depth: 0,
        hint: true,
        branched: None,
        pstate: None,
    };
    Some((node, 20 + 2 * free))
}
