//! A dual active-set QP solver in the style of DAQP (Arnström, Bemporad, Axehill 2022), on
//! sparse rows (a dense copy of `M` where it is dense).
//!
//! The QP `min 1/2 x'Hx + f'x s.t. lo_r <= row_r(x) <= hi_r` (rows `0..n` are the variable bounds,
//! rows `n..n+m` the rows of `A`) is turned into a least-distance problem (LDP): with `H = R'R`
//! (Cholesky, once per `H`), `v = R^{-T} f`, `u = R x + v` the objective is
//! `1/2 ||u||^2 - 1/2 ||v||^2` and the rows read `dlo <= M u <= dhi` with `M = [I; A] R^{-1}`,
//! every row scaled to unit norm. The dual of the LDP is solved by a primal-feasibility-seeking
//! active-set iteration on a working set `W` (signed multipliers: upper side `>= 0`, lower side
//! `<= 0`), with a recursive `L D L' = M_W M_W'` factorization: appends by a forward solve,
//! removals by a rank-one update (Gill, Golub, Murray, Saunders 1974, method C1).
//!
//! * Equalities (`lo == hi`) are immutable once in `W`: never removed, multiplier free in sign.
//! * Infeasibility: a violated row dependent on `W` with no blocking multiplier along the null
//!   direction certifies an unbounded dual, i.e. an infeasible QP, unless its violation is
//!   within the rounding its dependence carries (the working set's residuals and bounds times
//!   the dependence coefficients): then the rows meet in a set of zero width and the row is
//!   waived for the rest of the solve.
//! * Warm start: the working set of the previous solve is kept (default) or given explicitly;
//!   the first iterations drop wrong members, so a warm start never needs dual feasibility.
//! * Early termination: at every dual-feasible constrained stationary point the LDP value is a
//!   lower bound on the QP optimum; a `cutoff` stops the solve as soon as it is exceeded (used by
//!   branch-and-bound to prune dominated nodes).
//! * Semidefinite `H`: Cholesky fails, `H + eps I` is used with proximal-point outer iterations
//!   (`f_k = f - eps x_k`), which converge to a solution of the original QP; no cutoff then.
//! * Variables whose row of `H` is zero off the diagonal are factored alone, so `M` keeps the
//!   sparsity of `A`; such variables with equal bounds (fixed binaries) are substituted out of
//!   the LDP (their column leaves every row, whose bounds absorb the fixed part).
//! * Rows whose coefficients on the coupled variables are parallel share one direction
//!   (`RowGrouping`): pricing, new-row products (by the directions' Gram matrix) and
//!   `u = -M_W' lam` cost one product per direction plus each row's decoupled entries; rows
//!   that the whole variable box satisfies are left out of pricing.
//! * Decoupled binaries with `h/2 (x^2 - x)` in the objective: `linearized_binary_bound` is a
//!   Lagrangian bound of the relaxation with `x^2 -> x`; `recenter_binaries` turns the next
//!   solves into proximal steps on that relaxation, whose bounds converge to its optimum.
//! * The factorization of `H` and `M` is cached and reused while `H` and `A` are unchanged
//!   (compared entry by entry); all workspaces are allocated once per problem size.
#![allow(non_snake_case)]
#![allow(clippy::needless_range_loop)]

mod binary_bound;
mod grouping;
mod iterate;
mod ldl;
mod mask;
mod prox;
mod settings;
mod setup;

pub use settings::{ActiveSetSettings, ActiveSetSettingsError, LdpStatus, RowGrouping};

use super::{DenseQp, QpSolution, QpSolver, QpStatus};
use crate::sparse::Csr;
use grouping::{Groups, NONE};
use nalgebra::DVector;

/// One member of a working set: constraint row `row` (`0..n` variable bounds, `n + i` row `i`
/// of `A`) active at its upper (`upper == true`) or lower side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ActiveConstraint {
    /// Row index: `0..n` for the bounds of `x_row`, `n + i` for row `i` of `A`.
    pub row: usize,
    /// Active at the upper side (else the lower side).
    pub upper: bool,
}

/// The dense dual active-set solver, with its persistent workspace.
#[derive(Debug, Clone)]
pub struct ActiveSetSolver {
    settings: ActiveSetSettings,
    prob: Problem,
    fac: Factors,
    work: WorkingSet,
    mask: Mask,
    sc: Scratch,
    /// Solves end with `IterationLimit` once this instant has passed ([`Self::set_deadline`]).
    deadline: Option<std::time::Instant>,
}

/// The loaded problem: sizes, `H`, the rows of `A`, `f` and the row bounds in x units.
#[derive(Debug, Clone, Default)]
struct Problem {
    n: usize,
    m: usize,
    have_data: bool,
    /// Cached copy of H (n x n, column-major as nalgebra).
    h: Vec<f64>,
    /// A by rows (no zeros).
    a: Csr,
    /// The dense `A` of the last `load` (column-major; empty after `load_sparse`), to detect an
    /// unchanged problem by one comparison.
    a_dense: Vec<f64>,
    f: Vec<f64>,
    /// Row bounds in x units.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Norm of each unscaled row (0 for a zero row of A).
    norm: Vec<f64>,
    /// The rows whose bounds `set_row_bounds` changed since the last solve's set-up (a row may
    /// repeat), unless `changed_all`: then any row may have changed (a load, new factors, more
    /// live rows, or too many changes to list). Both empty: the bounds are those the last
    /// set-up checked (a node's second solve).
    changed: Vec<usize>,
    changed_all: bool,
    /// The rows the per-solve passes look at, increasing: all `n + m` unless
    /// [`ActiveSetSolver::restrict_rows`] left out rows that the variable box satisfies.
    live: Vec<usize>,
}

/// The factorization of `H = R'R` and the scaled rows `M = [I; A] R^{-1}`, with their
/// sparse layouts and the row grouping, reused while `H` and `A` are unchanged.
#[derive(Debug, Clone, Default)]
struct Factors {
    /// Proximal weight (0 when H is positive definite).
    prox: f64,
    /// H has a clearly negative eigenvalue (not a convex QP).
    nonconvex: bool,
    /// R^{-1} (upper triangular) in sparse rows: a variable whose H row and column are zero
    /// off the diagonal has the single entry `1/sqrt(H_ii)`.
    rinv: Csr,
    /// `R^{-1}` split for `recover_x`: per variable its diagonal entry where it is decoupled
    /// (0 where coupled), the coupled variables, and their block (dense upper triangular,
    /// row-major), all from `rinv`.
    rdiag: Vec<f64>,
    rcidx: Vec<usize>,
    rcc: Vec<f64>,
    /// Scaled rows M = [I; A] R^{-1} ((n+m) rows, unit norm).
    mrows: Csr,
    /// M by columns (`ptr` per column, `idx` the rows), for the substitution of fixed
    /// variables in O(nnz of their columns).
    mcols: Csr,
    /// Nonzero coefficients per row of M, and those left after the substitution.
    nnz_row: Vec<u32>,
    /// 1 / norm per row (0 for a zero row).
    inv_norm: Vec<f64>,
    /// M also as dense rows ((n+m) x n, row-major) when it is dense enough that contiguous dot
    /// products beat the sparse ones (empty otherwise).
    mdense: Vec<f64>,
    /// Per variable: its row and column of `H` have off-diagonal entries (factored densely).
    coupled: Vec<bool>,
    /// Rows sharing directions on the coupled variables.
    grp: Groups,
}

/// The working set `W` with its multipliers and its `L D L' = M_W M_W'` factors.
#[derive(Debug, Clone, Default)]
struct WorkingSet {
    ws: Vec<usize>,
    up: Vec<bool>,
    immut: Vec<bool>,
    lam: Vec<f64>,
    in_ws: Vec<bool>,
    /// L (unit lower, row-major n x n) and D of M_W M_W'.
    l: Vec<f64>,
    d: Vec<f64>,
    /// Forward-solve cache of the constrained stationary point (`L y = -d_W`): the first
    /// `y_valid` entries of `ycache` are current.
    ycache: Vec<f64>,
    y_valid: usize,
    /// Times each row was added during the current solve (cycling guard).
    adds: Vec<u32>,
    /// Rows whose violation, dependent on `W` with no blocking multiplier, was within the
    /// working set's own rounding during the current solve: left out of pricing.
    waived: Vec<bool>,
    /// Iteration count at the last refactorization of L D.
    last_refactor: usize,
    /// The rows whose `adds` or `waived` the current solve set (reset at the next solve).
    touched: Vec<usize>,
}

/// Substituted variables (decoupled, with equal bounds) and the rows they empty.
#[derive(Debug, Clone, Default)]
struct Mask {
    /// Per variable: substituted out of the LDP (a decoupled variable with equal bounds, e.g. a
    /// fixed binary): its bound row never enters the working set and its column is dropped from
    /// every other row, whose bounds absorb its fixed contribution. The L D factors were built
    /// for this mask.
    masked: Vec<bool>,
    masked_list: Vec<usize>,
    /// The fixed LDP coordinate `u_j` of a masked variable.
    ufix: Vec<f64>,
    /// `||u_fix||^2`.
    fix_energy: f64,
    /// Per row: no free coefficient left (masked bound rows included); skipped by the iteration.
    effz: Vec<bool>,
    free_cnt: Vec<u32>,
}

/// Iterates, per-solve bounds in LDP units, cached products and buffers.
#[derive(Debug, Clone, Default)]
struct Scratch {
    /// Dense scratch of length n (kept all-zero between uses).
    w: Vec<f64>,
    /// Per row: its product with a new working-set row, by the new row's columns (kept
    /// all-zero between uses).
    racc: Vec<f64>,
    /// Scratch: `u - v` on the coupled variables.
    wc: Vec<f64>,
    /// Row bounds divided by the row norm (x-space pricing), refreshed per solve.
    slo: Vec<f64>,
    shi: Vec<f64>,
    fk: Vec<f64>,
    v: Vec<f64>,
    /// Row bounds in scaled LDP units.
    dlo: Vec<f64>,
    dhi: Vec<f64>,
    lam_star: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
    u: Vec<f64>,
    x: Vec<f64>,
    xprev: Vec<f64>,
    iterations: usize,
    /// Cached M_r . v per row, valid for `fk_cached`.
    mv: Vec<f64>,
    fk_cached: Vec<f64>,
    mv_valid: bool,
    /// Incremental updates of `mv` since its last full computation.
    mv_updates: usize,
    /// Per variable: reduced cost of a free decoupled binary from `linearized_binary_bound`.
    lin_cost: Vec<f64>,
    /// The loaded `f` while the binaries are re-centered (`recenter_binaries`; else empty).
    bound_f: Vec<f64>,
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    // four accumulators: lets the compiler vectorize (a plain fold keeps the strict order)
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

impl Default for ActiveSetSolver {
    fn default() -> Self {
        Self::new(ActiveSetSettings::default())
    }
}

impl ActiveSetSolver {
    /// A solver with the given settings (invalid settings are replaced by defaults at solve time;
    /// call `ActiveSetSettings::validate` first to report them).
    pub fn new(settings: ActiveSetSettings) -> Self {
        let settings = if settings.validate().is_ok() {
            settings
        } else {
            ActiveSetSettings::default()
        };
        ActiveSetSolver {
            settings,
            prob: Problem::default(),
            fac: Factors::default(),
            work: WorkingSet::default(),
            mask: Mask::default(),
            sc: Scratch::default(),
            deadline: None,
        }
    }

    /// Solves after `deadline` end with `IterationLimit` (checked every 64 iterations and at
    /// every proximal outer iteration), so that a caller's time limit holds inside one long
    /// solve; `None`: no deadline.
    pub fn set_deadline(&mut self, deadline: Option<std::time::Instant>) {
        self.deadline = deadline;
    }

    /// The deadline of [`Self::set_deadline`] has passed.
    pub fn past_deadline(&self) -> bool {
        self.deadline
            .is_some_and(|d| std::time::Instant::now() >= d)
    }

    /// Number of shared row directions in use (`RowGrouping`), `None` when rows are not grouped
    /// for the loaded problem.
    pub fn row_directions(&self) -> Option<usize> {
        self.fac.grp.on.then_some(self.fac.grp.g)
    }

    /// The settings in use.
    pub fn settings(&self) -> &ActiveSetSettings {
        &self.settings
    }

    /// Mutable access to the settings (keep them valid).
    pub fn settings_mut(&mut self) -> &mut ActiveSetSettings {
        &mut self.settings
    }

    /// Number of variables of the loaded problem.
    pub fn n(&self) -> usize {
        self.prob.n
    }

    /// Number of general rows of the loaded problem.
    pub fn m(&self) -> usize {
        self.prob.m
    }

    /// True when `H` was only positive semidefinite and proximal iterations are in use.
    pub fn is_regularized(&self) -> bool {
        self.fac.prox > 0.0
    }

    /// True when `H` is not positive semidefinite (solves return `NumericalError`).
    pub fn is_nonconvex(&self) -> bool {
        self.fac.nonconvex
    }

    /// Inner iterations of the last solve.
    pub fn iterations(&self) -> usize {
        self.sc.iterations
    }

    /// The primal solution of the last solve.
    pub fn x(&self) -> &[f64] {
        &self.sc.x
    }

    /// The current row bounds `lo` (length n + m; rows `0..n` are variable bounds).
    pub fn row_lower(&self) -> &[f64] {
        &self.prob.lo
    }

    /// The current row bounds `hi` (length n + m).
    pub fn row_upper(&self) -> &[f64] {
        &self.prob.hi
    }

    /// Set both bounds of constraint row `row` (in x units). Takes effect at the next solve.
    #[inline]
    pub fn set_row_bounds(&mut self, row: usize, lo: f64, hi: f64) {
        if lo.to_bits() != self.prob.lo[row].to_bits()
            || hi.to_bits() != self.prob.hi[row].to_bits()
        {
            self.prob.lo[row] = lo;
            self.prob.hi[row] = hi;
            if !self.prob.changed_all {
                if self.prob.changed.len() >= (self.prob.n + self.prob.m) / 4 {
                    self.prob.changed_all = true;
                } else {
                    self.prob.changed.push(row);
                }
            }
        }
    }

    /// Leave out of every later solve, until the next load, the rows of `A` that every point
    /// of the current variable box satisfies with a margin (`1e-9` of their activity range's
    /// magnitude; rows of the working set stay). Valid while the later solves' bounds stay
    /// inside the current ones, as in a branch-and-bound below its root: those rows can then
    /// never be violated, and the per-solve passes (bounds, substitution, pricing candidates)
    /// skip them. Returns the number of rows left out.
    pub fn restrict_rows(&mut self) -> usize {
        let n = self.prob.n;
        let nr = n + self.prob.m;
        let mut live = std::mem::take(&mut self.prob.live);
        live.clear();
        for r in 0..nr {
            if r < n || self.work.in_ws[r] || !self.box_satisfies(r - n) {
                live.push(r);
            }
        }
        self.prob.live = live;
        self.fac.grp.pk.valid = false;
        nr - self.prob.live.len()
    }

    /// Every point of the variable box meets row `i` of `A` with a margin (a zero row never
    /// counts: `check_bounds` must keep seeing its bounds).
    fn box_satisfies(&self, i: usize) -> bool {
        let r = self.prob.n + i;
        if self.prob.norm[r] == 0.0 {
            return false;
        }
        let (lo, hi) = (self.prob.lo[r], self.prob.hi[r]);
        let (mut amin, mut amax) = (0.0, 0.0);
        for t in self.prob.a.ptr[i]..self.prob.a.ptr[i + 1] {
            let (j, a) = (self.prob.a.idx[t], self.prob.a.val[t]);
            let (l, h) = (a * self.prob.lo[j], a * self.prob.hi[j]);
            amin += l.min(h);
            amax += l.max(h);
        }
        // NaN (inf - inf) fails both tests
        let scale = 1.0 + f64::abs(amin).max(f64::abs(amax));
        let ok_hi = hi == f64::INFINITY || amax <= hi - 1e-9 * scale;
        let ok_lo = lo == f64::NEG_INFINITY || amin >= lo + 1e-9 * scale;
        ok_hi && ok_lo
    }

    /// Rows the solves look at (all of them unless [`restrict_rows`](Self::restrict_rows)).
    pub fn live_rows(&self) -> usize {
        self.prob.live.len()
    }

    /// The current working set, in factorization order.
    pub fn working_set(&self) -> Vec<ActiveConstraint> {
        let mut out = Vec::with_capacity(self.work.ws.len());
        self.working_set_into(&mut out);
        out
    }

    /// Write the current working set into `out` (cleared first).
    pub fn working_set_into(&self, out: &mut Vec<ActiveConstraint>) {
        out.clear();
        out.extend(
            self.work
                .ws
                .iter()
                .zip(&self.work.up)
                .map(|(&row, &upper)| ActiveConstraint { row, upper }),
        );
    }

    /// Empty the working set (the next solve starts cold, with the equalities).
    pub fn clear_working_set(&mut self) {
        self.work.y_valid = 0;
        for &r in &self.work.ws {
            self.work.in_ws[r] = false;
        }
        self.work.ws.clear();
        self.work.up.clear();
        self.work.immut.clear();
        self.work.lam.clear();
    }

    /// Replace the working set by `set` (rows out of range, duplicates, rows whose side is
    /// infinite and rows dependent on earlier ones are skipped).
    pub fn set_working_set(&mut self, set: &[ActiveConstraint]) {
        self.work.y_valid = 0;
        if !self.prob.have_data {
            self.clear_working_set();
            return;
        }
        if self.update_mask() {
            // the factors were built for another set of substituted variables
            self.clear_working_set();
        }
        // L D depends only on the rows, in order: keep the common leading rows (cheap), then
        // append the rest.
        let mut p = 0;
        while p < self.work.ws.len() && p < set.len() && self.work.ws[p] == set[p].row {
            self.work.up[p] = set[p].upper;
            let b = if set[p].upper {
                self.prob.hi[set[p].row]
            } else {
                self.prob.lo[set[p].row]
            };
            if !b.is_finite() {
                break;
            }
            p += 1;
        }
        for &r in &self.work.ws[p..] {
            self.work.in_ws[r] = false;
        }
        self.work.ws.truncate(p);
        self.work.up.truncate(p);
        self.work.immut.truncate(p);
        self.work.lam.truncate(p);
        for c in &set[p..] {
            if c.row >= self.prob.n + self.prob.m
                || self.work.in_ws[c.row]
                || self.prob.norm[c.row] == 0.0
                || (c.row < self.prob.n && self.mask.masked[c.row])
            {
                continue;
            }
            let bound = if c.upper {
                self.prob.hi[c.row]
            } else {
                self.prob.lo[c.row]
            };
            if !bound.is_finite() {
                continue;
            }
            self.try_install(c.row, c.upper);
        }
    }

    /// Objective `1/2 x'Hx + f'x` at the current `x` (with the loaded H and f).
    pub fn objective(&self) -> f64 {
        objective_of(&self.prob.h, &self.prob.f, &self.sc.x, self.prob.n)
    }

    /// Solve `qp` starting from the working set `ws` (instead of the previous one).
    pub fn solve_from(&mut self, qp: &DenseQp, ws: &[ActiveConstraint]) -> QpSolution {
        self.solve_impl(qp, Some(ws))
    }

    fn solve_impl(&mut self, qp: &DenseQp, ws: Option<&[ActiveConstraint]>) -> QpSolution {
        let n = qp.f.len();
        let m = qp.A.nrows();
        let bad = |n: usize| QpSolution {
            status: QpStatus::NumericalError,
            x: DVector::zeros(n),
            objective: f64::NAN,
            iterations: 0,
        };
        if qp.H.nrows() != n
            || qp.H.ncols() != n
            || (qp.A.ncols() != n && m > 0)
            || qp.bl.len() != m
            || qp.bu.len() != m
            || qp.lb.len() != n
            || qp.ub.len() != n
        {
            return bad(n);
        }
        let bnds_ok = qp
            .bl
            .iter()
            .chain(qp.bu.iter())
            .chain(qp.lb.iter())
            .chain(qp.ub.iter())
            .all(|v| !v.is_nan());
        let a_slice: &[f64] = if m > 0 { qp.A.as_slice() } else { &[] };
        if !bnds_ok || !self.load(n, m, qp.H.as_slice(), qp.f.as_slice(), a_slice) {
            return bad(n);
        }
        self.load_bounds(
            qp.lb.as_slice(),
            qp.ub.as_slice(),
            qp.bl.as_slice(),
            qp.bu.as_slice(),
        );
        match ws {
            Some(ws) => self.set_working_set(ws),
            None => {
                if !self.settings.warm_start {
                    self.clear_working_set();
                }
            }
        }
        let st = self.solve_rows(f64::INFINITY);
        if st != LdpStatus::Optimal {
            // a failed solve leaves a possibly useless working set: start the next one cold
            self.clear_working_set();
        }
        QpSolution {
            status: st.to_qp(),
            x: DVector::from_column_slice(&self.sc.x),
            objective: if st == LdpStatus::Optimal {
                self.objective()
            } else {
                f64::NAN
            },
            iterations: self.sc.iterations,
        }
    }
}

/// `1/2 x'Hx + f'x` with H column-major n x n.
pub(crate) fn objective_of(h: &[f64], f: &[f64], x: &[f64], n: usize) -> f64 {
    let mut s = 0.0;
    for j in 0..n {
        let mut hx = 0.0;
        for i in 0..n {
            hx += h[j * n + i] * x[i];
        }
        s += x[j] * (0.5 * hx + f[j]);
    }
    s
}

impl QpSolver for ActiveSetSolver {
    fn solve(&mut self, qp: &DenseQp) -> QpSolution {
        self.solve_impl(qp, None)
    }
}
