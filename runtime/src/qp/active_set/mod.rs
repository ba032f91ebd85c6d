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
//!   direction certifies an unbounded dual, i.e. an infeasible QP.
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

pub use settings::{ActiveSetSettings, LdpStatus, RowGrouping};

use super::{DenseQp, QpSolution, QpSolver, QpStatus};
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
    n: usize,
    m: usize,
    have_data: bool,
    /// Cached copy of H (n x n, column-major as nalgebra).
    h: Vec<f64>,
    /// A in compressed sparse rows (row pointers, column indices, values; no zeros).
    ap: Vec<usize>,
    ai: Vec<usize>,
    ax: Vec<f64>,
    /// Proximal weight (0 when H is positive definite).
    prox: f64,
    /// H has a clearly negative eigenvalue (not a convex QP).
    nonconvex: bool,
    /// R^{-1} (upper triangular) in sparse rows: a variable whose H row and column are zero
    /// off the diagonal has the single entry `1/sqrt(H_ii)`.
    rp: Vec<usize>,
    ri: Vec<usize>,
    rx: Vec<f64>,
    /// Scaled rows M = [I; A] R^{-1} ((n+m) rows, unit norm) in sparse rows.
    mp: Vec<usize>,
    mi: Vec<usize>,
    mx: Vec<f64>,
    /// Dense scratch of length n (kept all-zero between uses).
    w: Vec<f64>,
    /// M by columns (column pointers, row indices, values), for the substitution of fixed
    /// variables in O(nnz of their columns).
    cp: Vec<usize>,
    crow: Vec<usize>,
    cval: Vec<f64>,
    /// Nonzero coefficients per row of M, and those left after the substitution.
    nnz_row: Vec<u32>,
    free_cnt: Vec<u32>,
    /// 1 / norm per row (0 for a zero row).
    inv_norm: Vec<f64>,
    /// Row bounds divided by the row norm (x-space pricing), refreshed per solve.
    slo: Vec<f64>,
    shi: Vec<f64>,
    /// M also as dense rows ((n+m) x n, row-major) when it is dense enough that contiguous dot
    /// products beat the sparse ones (empty otherwise).
    mdense: Vec<f64>,
    /// Per variable: reduced cost of a free decoupled binary from `linearized_binary_bound`.
    lin_cost: Vec<f64>,
    /// Forward-solve cache of the constrained stationary point (`L y = -d_W`): the first
    /// `y_valid` entries of `ycache` are current.
    ycache: Vec<f64>,
    y_valid: usize,
    /// Per variable: its row and column of `H` have off-diagonal entries (factored densely).
    coupled: Vec<bool>,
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
    /// The dense `A` of the last `load` (column-major; empty after `load_sparse`), to detect an
    /// unchanged problem by one comparison.
    a_dense: Vec<f64>,
    /// Norm of each unscaled row (0 for a zero row of A).
    norm: Vec<f64>,
    f: Vec<f64>,
    fk: Vec<f64>,
    v: Vec<f64>,
    /// Row bounds in x units.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Row bounds in scaled LDP units.
    dlo: Vec<f64>,
    dhi: Vec<f64>,
    // Working set.
    ws: Vec<usize>,
    up: Vec<bool>,
    immut: Vec<bool>,
    lam: Vec<f64>,
    in_ws: Vec<bool>,
    /// L (unit lower, row-major n x n) and D of M_W M_W'.
    l: Vec<f64>,
    d: Vec<f64>,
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
    /// Times each row was added during the current solve (cycling guard).
    adds: Vec<u32>,
    /// Iteration count at the last refactorization of L D.
    last_refactor: usize,
    /// Rows sharing directions on the coupled variables.
    grp: Groups,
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
            n: 0,
            m: 0,
            have_data: false,
            h: Vec::new(),
            ap: Vec::new(),
            ai: Vec::new(),
            ax: Vec::new(),
            prox: 0.0,
            nonconvex: false,
            rp: Vec::new(),
            ri: Vec::new(),
            rx: Vec::new(),
            mp: Vec::new(),
            mi: Vec::new(),
            mx: Vec::new(),
            w: Vec::new(),
            cp: Vec::new(),
            crow: Vec::new(),
            cval: Vec::new(),
            nnz_row: Vec::new(),
            free_cnt: Vec::new(),
            slo: Vec::new(),
            shi: Vec::new(),
            inv_norm: Vec::new(),
            mdense: Vec::new(),
            a_dense: Vec::new(),
            lin_cost: Vec::new(),
            ycache: Vec::new(),
            y_valid: 0,
            coupled: Vec::new(),
            masked: Vec::new(),
            masked_list: Vec::new(),
            ufix: Vec::new(),
            fix_energy: 0.0,
            effz: Vec::new(),
            norm: Vec::new(),
            f: Vec::new(),
            fk: Vec::new(),
            v: Vec::new(),
            lo: Vec::new(),
            hi: Vec::new(),
            dlo: Vec::new(),
            dhi: Vec::new(),
            ws: Vec::new(),
            up: Vec::new(),
            immut: Vec::new(),
            lam: Vec::new(),
            in_ws: Vec::new(),
            l: Vec::new(),
            d: Vec::new(),
            lam_star: Vec::new(),
            t1: Vec::new(),
            t2: Vec::new(),
            u: Vec::new(),
            x: Vec::new(),
            xprev: Vec::new(),
            iterations: 0,
            adds: Vec::new(),
            last_refactor: 0,
            mv: Vec::new(),
            fk_cached: Vec::new(),
            mv_valid: false,
            grp: Groups::default(),
            bound_f: Vec::new(),
        }
    }

    /// Number of shared row directions in use (`RowGrouping`), `None` when rows are not grouped
    /// for the loaded problem.
    pub fn row_directions(&self) -> Option<usize> {
        self.grp.on.then_some(self.grp.g)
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
        self.n
    }

    /// Number of general rows of the loaded problem.
    pub fn m(&self) -> usize {
        self.m
    }

    /// True when `H` was only positive semidefinite and proximal iterations are in use.
    pub fn is_regularized(&self) -> bool {
        self.prox > 0.0
    }

    /// True when `H` is not positive semidefinite (solves return `NumericalError`).
    pub fn is_nonconvex(&self) -> bool {
        self.nonconvex
    }

    /// Inner iterations of the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// The primal solution of the last solve.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The current row bounds `lo` (length n + m; rows `0..n` are variable bounds).
    pub fn row_lower(&self) -> &[f64] {
        &self.lo
    }

    /// The current row bounds `hi` (length n + m).
    pub fn row_upper(&self) -> &[f64] {
        &self.hi
    }

    /// Set both bounds of constraint row `row` (in x units). Takes effect at the next solve.
    pub fn set_row_bounds(&mut self, row: usize, lo: f64, hi: f64) {
        self.lo[row] = lo;
        self.hi[row] = hi;
    }

    /// The current working set, in factorization order.
    pub fn working_set(&self) -> Vec<ActiveConstraint> {
        let mut out = Vec::with_capacity(self.ws.len());
        self.working_set_into(&mut out);
        out
    }

    /// Write the current working set into `out` (cleared first).
    pub fn working_set_into(&self, out: &mut Vec<ActiveConstraint>) {
        out.clear();
        out.extend(
            self.ws
                .iter()
                .zip(&self.up)
                .map(|(&row, &upper)| ActiveConstraint { row, upper }),
        );
    }

    /// Empty the working set (the next solve starts cold, with the equalities).
    pub fn clear_working_set(&mut self) {
        self.y_valid = 0;
        for &r in &self.ws {
            self.in_ws[r] = false;
        }
        self.ws.clear();
        self.up.clear();
        self.immut.clear();
        self.lam.clear();
    }

    /// Replace the working set by `set` (rows out of range, duplicates, rows whose side is
    /// infinite and rows dependent on earlier ones are skipped).
    pub fn set_working_set(&mut self, set: &[ActiveConstraint]) {
        self.y_valid = 0;
        if !self.have_data {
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
        while p < self.ws.len() && p < set.len() && self.ws[p] == set[p].row {
            self.up[p] = set[p].upper;
            let b = if set[p].upper {
                self.hi[set[p].row]
            } else {
                self.lo[set[p].row]
            };
            if !b.is_finite() {
                break;
            }
            p += 1;
        }
        for &r in &self.ws[p..] {
            self.in_ws[r] = false;
        }
        self.ws.truncate(p);
        self.up.truncate(p);
        self.immut.truncate(p);
        self.lam.truncate(p);
        for c in &set[p..] {
            if c.row >= self.n + self.m
                || self.in_ws[c.row]
                || self.norm[c.row] == 0.0
                || (c.row < self.n && self.masked[c.row])
            {
                continue;
            }
            let bound = if c.upper {
                self.hi[c.row]
            } else {
                self.lo[c.row]
            };
            if !bound.is_finite() {
                continue;
            }
            self.try_install(c.row, c.upper);
        }
    }

    /// Objective `1/2 x'Hx + f'x` at the current `x` (with the loaded H and f).
    pub fn objective(&self) -> f64 {
        objective_of(&self.h, &self.f, &self.x, self.n)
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
            x: DVector::from_column_slice(&self.x),
            objective: if st == LdpStatus::Optimal {
                self.objective()
            } else {
                f64::NAN
            },
            iterations: self.iterations,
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
