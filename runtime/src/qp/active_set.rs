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

use super::{DenseQp, QpSolution, QpSolver, QpStatus};
use nalgebra::DVector;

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
    /// Relative proximal regularization for a semidefinite `H`: `eps = prox_eps * max(1, max H_ii)`.
    pub prox_eps: f64,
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

/// The grouped row representation (`RowGrouping`), built with the factorization.
#[derive(Debug, Clone, Default)]
struct Groups {
    /// In use for the current factorization.
    on: bool,
    /// Number of directions `G`, coupled variables `c` and their indices.
    g: usize,
    c: usize,
    cidx: Vec<usize>,
    /// Per row (`n + m`): its direction (`NONE`: no coupled part), its scale in x-space
    /// (`A_r,C = sx_r gA_g`) and in the scaled LDP (`M_r,C = sm_r gM_g`).
    grp: Vec<u32>,
    sx: Vec<f64>,
    sm: Vec<f64>,
    /// Directions in x-space (`G x c`, unit norm) and in LDP space `gM = gA R_CC^{-1}` (`G x c`).
    ga: Vec<f64>,
    /// The x-space directions by their nonzeros (variable indices).
    gap: Vec<usize>,
    gai: Vec<usize>,
    gax: Vec<f64>,
    gm: Vec<f64>,
    /// Gram matrix `gM gM'` (`G x G`).
    gram: Vec<f64>,
    /// Decoupled entries per row: of `A` (bound rows: the unit entry) and of `M` (scaled).
    xp: Vec<usize>,
    xi: Vec<usize>,
    xx: Vec<f64>,
    dp: Vec<usize>,
    di: Vec<usize>,
    dx: Vec<f64>,
    /// Scratch: per direction (`G`), per coupled variable (`c`).
    tg: Vec<f64>,
    tc: Vec<f64>,
    /// Decoupled x-space entries divided by the row norm (pricing works on scaled slacks).
    xxs: Vec<f64>,
    /// The pricing candidates of the current solve, packed: rows that are neither zero nor free
    /// nor redundant over the variable box (every point of the box satisfies them, so the final
    /// point, which satisfies the box, does too).
    cand: Vec<PRow>,
    /// Scratch: activity range of each direction over the box.
    glo: Vec<f64>,
    ghi: Vec<f64>,
}

/// One pricing candidate: scaled bounds, scaled direction factor, direction, decoupled entries.
#[derive(Debug, Clone, Copy)]
struct PRow {
    slo: f64,
    shi: f64,
    s: f64,
    g: u32,
    r: u32,
    x0: u32,
    x1: u32,
}

const NONE: u32 = u32::MAX;

impl Default for ActiveSetSettings {
    fn default() -> Self {
        ActiveSetSettings {
            max_iter: 10_000,
            primal_tol: 1e-9,
            dual_tol: 1e-12,
            sing_tol: 1e-9,
            prox_eps: 1e-6,
            prox_max_outer: 2_000,
            prox_tol: 1e-9,
            warm_start: true,
            row_grouping: RowGrouping::Auto,
        }
    }
}

impl ActiveSetSettings {
    /// Check that every tolerance is finite and positive and the limits are nonzero.
    pub fn validate(&self) -> Result<(), String> {
        let pos = [
            ("primal_tol", self.primal_tol),
            ("dual_tol", self.dual_tol),
            ("sing_tol", self.sing_tol),
            ("prox_eps", self.prox_eps),
            ("prox_tol", self.prox_tol),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be finite and positive, got {v}"));
            }
        }
        if self.max_iter == 0 || self.prox_max_outer == 0 {
            return Err("max_iter and prox_max_outer must be positive".into());
        }
        Ok(())
    }
}

/// One member of a working set: constraint row `row` (`0..n` variable bounds, `n + i` row `i`
/// of `A`) active at its upper (`upper == true`) or lower side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ActiveConstraint {
    /// Row index: `0..n` for the bounds of `x_row`, `n + i` for row `i` of `A`.
    pub row: usize,
    /// Active at the upper side (else the lower side).
    pub upper: bool,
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

    /// Load `H`, `f`, `A` (bounds are set separately by `set_row_bounds` or `load_bounds`).
    /// Refactors only when `H` or `A` changed or the size changed; then the working set is
    /// cleared. `H` is n x n column-major, `A` m x n column-major. Returns false on non-finite data.
    pub fn load(&mut self, n: usize, m: usize, H: &[f64], f: &[f64], A: &[f64]) -> bool {
        if A.len() != m * n {
            return false;
        }
        if self.have_data
            && self.n == n
            && self.m == m
            && f.len() == n
            && self.h == H
            && self.a_dense == A
        {
            if !f.iter().all(|v| v.is_finite()) {
                return false;
            }
            self.f.copy_from_slice(f);
            self.bound_f.clear();
            return true;
        }
        let mut ap = Vec::with_capacity(m + 1);
        let mut ai = Vec::new();
        let mut ax = Vec::new();
        ap.push(0);
        for r in 0..m {
            for j in 0..n {
                let v = A[j * m + r];
                if v != 0.0 {
                    ai.push(j);
                    ax.push(v);
                }
            }
            ap.push(ai.len());
        }
        let ok = self.load_sparse(n, H, f, &ap, &ai, &ax);
        if ok {
            self.a_dense.clear();
            self.a_dense.extend_from_slice(A);
        }
        ok
    }

    /// Load `H` (n x n column-major), `f` and `A` in compressed sparse rows (`ap` of length
    /// m + 1, column indices `ai`, values `ax`; explicit zeros allowed, repeated indices not).
    /// Refactors only when `H` or `A` changed; then the working set is cleared. Returns false on
    /// non-finite or inconsistent data. Cost of a refactor: a dense Cholesky of the coupled part
    /// of `H` only (variables with off-diagonal entries), then O(nnz) per row of `A` times the
    /// length of the `R^{-1}` rows it touches.
    pub fn load_sparse(
        &mut self,
        n: usize,
        H: &[f64],
        f: &[f64],
        ap: &[usize],
        ai: &[usize],
        ax: &[f64],
    ) -> bool {
        if H.len() != n * n || f.len() != n || ap.is_empty() || ai.len() != ax.len() {
            return false;
        }
        let m = ap.len() - 1;
        if ap[0] != 0 || ap[m] != ai.len() || ap.windows(2).any(|w| w[0] > w[1]) {
            return false;
        }
        if ai.iter().any(|&j| j >= n) {
            return false;
        }
        if !H.iter().chain(f).chain(ax).all(|v| v.is_finite()) {
            return false;
        }
        let same = self.have_data
            && self.n == n
            && self.m == m
            && self.h == H
            && self.ap == ap
            && self.ai == ai
            && self.ax == ax;
        if !same {
            self.resize(n, m);
            self.h.clear();
            self.h.extend_from_slice(H);
            self.ap.clear();
            self.ap.extend_from_slice(ap);
            self.ai.clear();
            self.ai.extend_from_slice(ai);
            self.ax.clear();
            self.ax.extend_from_slice(ax);
            self.a_dense.clear();
            self.factor();
            self.have_data = true;
        }
        self.f.copy_from_slice(f);
        self.bound_f.clear();
        true
    }

    /// Set all row bounds from variable bounds `lb, ub` (n) and row bounds `bl, bu` (m).
    pub fn load_bounds(&mut self, lb: &[f64], ub: &[f64], bl: &[f64], bu: &[f64]) {
        let n = self.n;
        self.lo[..n].copy_from_slice(lb);
        self.hi[..n].copy_from_slice(ub);
        self.lo[n..].copy_from_slice(bl);
        self.hi[n..].copy_from_slice(bu);
    }

    fn resize(&mut self, n: usize, m: usize) {
        self.n = n;
        self.m = m;
        let nr = n + m;
        self.w = vec![0.0; n];
        self.slo = vec![0.0; nr];
        self.shi = vec![0.0; nr];
        self.free_cnt = vec![0; nr];
        self.ycache = vec![0.0; n + 1];
        self.y_valid = 0;
        self.masked = vec![false; n];
        self.masked_list = Vec::with_capacity(n);
        self.ufix = vec![0.0; n];
        self.fix_energy = 0.0;
        self.effz = vec![false; nr];
        self.norm = vec![0.0; nr];
        self.f = vec![0.0; n];
        self.fk = vec![0.0; n];
        self.v = vec![0.0; n];
        self.lo = vec![f64::NEG_INFINITY; nr];
        self.hi = vec![f64::INFINITY; nr];
        self.dlo = vec![0.0; nr];
        self.dhi = vec![0.0; nr];
        self.ws = Vec::with_capacity(n + 1);
        self.up = Vec::with_capacity(n + 1);
        self.immut = Vec::with_capacity(n + 1);
        self.lam = Vec::with_capacity(n + 1);
        self.in_ws = vec![false; nr];
        self.l = vec![0.0; (n + 1) * (n + 1)];
        self.d = vec![0.0; n + 1];
        self.lam_star = vec![0.0; n + 1];
        self.t1 = vec![0.0; n + 1];
        self.t2 = vec![0.0; n + 1];
        self.u = vec![0.0; n];
        self.x = vec![0.0; n];
        self.xprev = vec![0.0; n];
        self.adds = vec![0; nr];
        self.mv = vec![0.0; nr];
        self.fk_cached = vec![0.0; n];
        self.mv_valid = false;
    }

    /// Cholesky of H (or H + eps I), R^{-1}, and the scaled rows M. Variables whose row of `H`
    /// is zero off the diagonal are factored alone (`R_ii = sqrt(H_ii)`); the rest (the coupled
    /// block) by a dense Cholesky in index order. This is exact: such a variable's row and column
    /// of `R` are zero off the diagonal, so `R^{-1}` and `M` keep the sparsity of `A`.
    fn factor(&mut self) {
        let n = self.n;
        let m = self.m;
        let h = &self.h;
        let maxdiag = (0..n).map(|i| h[i * n + i].abs()).fold(0.0, f64::max);
        let mut coupled = vec![false; n];
        for j in 0..n {
            for i in 0..n {
                if i != j && h[j * n + i] != 0.0 {
                    coupled[i] = true;
                    coupled[j] = true;
                }
            }
        }
        let cidx: Vec<usize> = (0..n).filter(|&i| coupled[i]).collect();
        self.coupled.clone_from(&coupled);
        self.masked.iter_mut().for_each(|v| *v = false);
        self.masked_list.clear();
        let c = cidx.len();
        let mut hc = vec![0.0; c * c];
        for (q, &j) in cidx.iter().enumerate() {
            for (p, &i) in cidx.iter().enumerate() {
                hc[q * c + p] = h[j * n + i];
            }
        }
        let tiny = 1e-12 * maxdiag.max(1e-300);
        let diag_ok = |eps: f64| {
            (0..n)
                .filter(|&i| !coupled[i])
                .all(|i| h[i * n + i] + eps > tiny.max(eps * 1e-3))
        };
        let mut eps = 0.0;
        let eps0 = self.settings.prox_eps * maxdiag.max(1.0);
        let mut r = vec![0.0; c * c];
        let mut ok = false;
        for attempt in 0..12 {
            if diag_ok(eps) && chol_upper(&hc, c, eps, maxdiag, &mut r) {
                ok = true;
                break;
            }
            eps = if attempt == 0 { eps0 } else { eps * 4.0 };
        }
        // needing much more than eps0 means a clearly negative eigenvalue
        self.nonconvex = !ok || eps > 1e3 * eps0;
        self.prox = eps;
        self.mv_valid = false;
        // R^{-1} of the coupled block (upper triangular, row-major c x c).
        let mut rinv_c = vec![0.0; c * c];
        if ok {
            for j in 0..c {
                let rjj = r[j * c + j];
                rinv_c[j * c + j] = 1.0 / rjj;
                for i in (0..j).rev() {
                    let mut s = 0.0;
                    for k in i..j {
                        s += rinv_c[i * c + k] * r[k * c + j];
                    }
                    rinv_c[i * c + j] = -s / rjj;
                }
            }
        } else {
            for j in 0..c {
                rinv_c[j * c + j] = 1.0;
            }
        }
        // R^{-1} in sparse rows.
        let mut pos = vec![usize::MAX; n];
        for (p, &i) in cidx.iter().enumerate() {
            pos[i] = p;
        }
        self.rp.clear();
        self.ri.clear();
        self.rx.clear();
        self.rp.push(0);
        for i in 0..n {
            if coupled[i] {
                let p = pos[i];
                for q in p..c {
                    let v = rinv_c[p * c + q];
                    if v != 0.0 {
                        self.ri.push(cidx[q]);
                        self.rx.push(v);
                    }
                }
            } else {
                let d = h[i * n + i] + eps;
                self.ri.push(i);
                self.rx
                    .push(if ok && d > 0.0 { 1.0 / d.sqrt() } else { 1.0 });
            }
            self.rp.push(self.ri.len());
        }
        // M rows: bound rows are rows of R^{-1}; general rows a_r' R^{-1}, accumulated densely
        // over the touched columns only.
        self.mp.clear();
        self.mi.clear();
        self.mx.clear();
        self.mp.push(0);
        for i in 0..n {
            let (s0, s1) = (self.rp[i], self.rp[i + 1]);
            self.mi.extend_from_slice(&self.ri[s0..s1]);
            self.mx.extend_from_slice(&self.rx[s0..s1]);
            self.mp.push(self.mi.len());
        }
        let mut touched: Vec<usize> = Vec::new();
        let mut mark = vec![false; n];
        for row in 0..m {
            touched.clear();
            for e in self.ap[row]..self.ap[row + 1] {
                let (i, a) = (self.ai[e], self.ax[e]);
                if a == 0.0 {
                    continue;
                }
                for t in self.rp[i]..self.rp[i + 1] {
                    let j = self.ri[t];
                    if !mark[j] {
                        mark[j] = true;
                        touched.push(j);
                    }
                    self.w[j] += a * self.rx[t];
                }
            }
            touched.sort_unstable();
            for &j in &touched {
                let v = self.w[j];
                self.w[j] = 0.0;
                mark[j] = false;
                if v != 0.0 {
                    self.mi.push(j);
                    self.mx.push(v);
                }
            }
            self.mp.push(self.mi.len());
        }
        for r in 0..n + m {
            let (s0, s1) = (self.mp[r], self.mp[r + 1]);
            let vals = &mut self.mx[s0..s1];
            let nr = dot(vals, vals).sqrt();
            if nr == 0.0 || !nr.is_finite() {
                self.norm[r] = 0.0;
                vals.iter_mut().for_each(|v| *v = 0.0);
            } else {
                self.norm[r] = nr;
                vals.iter_mut().for_each(|v| *v /= nr);
            }
        }
        self.inv_norm.clear();
        self.inv_norm.extend(
            self.norm
                .iter()
                .map(|&v| if v > 0.0 { 1.0 / v } else { 0.0 }),
        );
        // the same rows by columns
        let nrow = n + m;
        self.nnz_row.clear();
        self.nnz_row.resize(nrow, 0);
        self.cp.clear();
        self.cp.resize(n + 1, 0);
        for r in 0..nrow {
            for t in self.mp[r]..self.mp[r + 1] {
                if self.mx[t] != 0.0 {
                    self.nnz_row[r] += 1;
                    self.cp[self.mi[t] + 1] += 1;
                }
            }
        }
        for j in 0..n {
            self.cp[j + 1] += self.cp[j];
        }
        let total = self.cp[n];
        self.crow.clear();
        self.crow.resize(total, 0);
        self.cval.clear();
        self.cval.resize(total, 0.0);
        let mut next: Vec<usize> = self.cp[..n].to_vec();
        for r in 0..nrow {
            for t in self.mp[r]..self.mp[r + 1] {
                let v = self.mx[t];
                if v != 0.0 {
                    let j = self.mi[t];
                    self.crow[next[j]] = r;
                    self.cval[next[j]] = v;
                    next[j] += 1;
                }
            }
        }
        // density >= 1/4: keep dense rows too (small dense QPs such as the linear MPC)
        self.mdense.clear();
        if 4 * self.mx.len() >= (n + m) * n {
            self.mdense.resize((n + m) * n, 0.0);
            for r in 0..n + m {
                for t in self.mp[r]..self.mp[r + 1] {
                    self.mdense[r * n + self.mi[t]] = self.mx[t];
                }
            }
        }
        self.build_groups(&cidx, &rinv_c);
        self.clear_working_set();
    }

    /// The grouped representation of the rows (`RowGrouping`), from the rows of `A`, the
    /// scaled rows `M` and `R^{-1}` of the coupled block (`rinv_c`, row-major `c x c`).
    fn build_groups(&mut self, cidx: &[usize], rinv_c: &[f64]) {
        let (n, m) = (self.n, self.m);
        let nrow = n + m;
        let c = cidx.len();
        let mut gr = std::mem::take(&mut self.grp);
        gr.on = false;
        gr.g = 0;
        gr.c = c;
        gr.cidx.clear();
        gr.cidx.extend_from_slice(cidx);
        let mode = self.settings.row_grouping;
        let dense = !self.mdense.is_empty() && mode == RowGrouping::Auto;
        if mode == RowGrouping::Never || dense || c == 0 {
            self.grp = gr;
            return;
        }
        let mut pos = vec![usize::MAX; n];
        for (p, &i) in cidx.iter().enumerate() {
            pos[i] = p;
        }
        gr.grp.clear();
        gr.grp.resize(nrow, NONE);
        for v in [&mut gr.sx, &mut gr.sm] {
            v.clear();
            v.resize(nrow, 0.0);
        }
        gr.ga.clear();
        for v in [&mut gr.xp, &mut gr.xi, &mut gr.dp, &mut gr.di] {
            v.clear();
        }
        gr.xx.clear();
        gr.dx.clear();
        gr.xp.push(0);
        gr.dp.push(0);
        // the Gram matrix is G x G: at most 8 MB
        let max_groups = 1024;
        let mut map: std::collections::HashMap<u64, Vec<u32>> = Default::default();
        let mut ent: Vec<(usize, f64)> = Vec::new();
        let mut coupled_rows = 0usize;
        for r in 0..nrow {
            ent.clear();
            if r < n {
                if self.coupled[r] {
                    ent.push((pos[r], 1.0));
                } else {
                    gr.xi.push(r);
                    gr.xx.push(1.0);
                }
            } else {
                for e in self.ap[r - n]..self.ap[r - n + 1] {
                    let (j, a) = (self.ai[e], self.ax[e]);
                    if a == 0.0 {
                        continue;
                    }
                    if self.coupled[j] {
                        ent.push((pos[j], a));
                    } else {
                        gr.xi.push(j);
                        gr.xx.push(a);
                    }
                }
            }
            gr.xp.push(gr.xi.len());
            for t in self.mp[r]..self.mp[r + 1] {
                let j = self.mi[t];
                if !self.coupled[j] {
                    gr.di.push(j);
                    gr.dx.push(self.mx[t]);
                }
            }
            gr.dp.push(gr.di.len());
            if ent.is_empty() || self.norm[r] == 0.0 {
                continue;
            }
            coupled_rows += 1;
            ent.sort_unstable_by_key(|e| e.0);
            let nrm = ent.iter().map(|e| e.1 * e.1).sum::<f64>().sqrt();
            let sc = if ent[0].1 < 0.0 { -nrm } else { nrm };
            // key: positions and entries rounded to 2^-30; candidates are compared exactly
            // (to 1e-14), so rounding only decides which candidates are looked at
            let mut key = 0x9e37_79b9_7f4a_7c15u64;
            for &(p, a) in &ent {
                let q = ((a / sc) * (1u64 << 30) as f64).round() as i64 as u64;
                for v in [p as u64, q] {
                    key = (key ^ v).wrapping_mul(0x100_0000_01b3).rotate_left(29);
                }
            }
            let cands = map.entry(key).or_default();
            let mut found = NONE;
            for &g in cands.iter() {
                let row = &gr.ga[g as usize * c..(g as usize + 1) * c];
                let nz = row.iter().filter(|v| **v != 0.0).count();
                if nz == ent.len() && ent.iter().all(|&(p, a)| (row[p] - a / sc).abs() <= 1e-14) {
                    found = g;
                    break;
                }
            }
            if found == NONE {
                if gr.g >= max_groups {
                    self.grp = gr;
                    return;
                }
                found = gr.g as u32;
                cands.push(found);
                let base = gr.ga.len();
                gr.ga.resize(base + c, 0.0);
                for &(p, a) in &ent {
                    gr.ga[base + p] = a / sc;
                }
                gr.g += 1;
            }
            gr.grp[r] = found;
            gr.sx[r] = sc;
            gr.sm[r] = sc / self.norm[r];
        }
        let g = gr.g;
        // sharing pays when rows outnumber directions (products per direction are by their
        // nonzeros, so never more than the rows' own entries)
        if g == 0 || (mode == RowGrouping::Auto && 2 * g > coupled_rows) {
            self.grp = gr;
            return;
        }
        gr.gap.clear();
        gr.gai.clear();
        gr.gax.clear();
        gr.gap.push(0);
        for k in 0..g {
            for (p, &v) in gr.ga[k * c..(k + 1) * c].iter().enumerate() {
                if v != 0.0 {
                    gr.gai.push(gr.cidx[p]);
                    gr.gax.push(v);
                }
            }
            gr.gap.push(gr.gai.len());
        }
        // gM = gA R^{-1} (R^{-1} upper triangular), then the Gram matrix
        gr.gm.clear();
        gr.gm.resize(g * c, 0.0);
        for k in 0..g {
            let a = &gr.ga[k * c..(k + 1) * c];
            let out = &mut gr.gm[k * c..(k + 1) * c];
            for (p, &ap) in a.iter().enumerate() {
                if ap != 0.0 {
                    let rrow = &rinv_c[p * c..(p + 1) * c];
                    for q in p..c {
                        out[q] += ap * rrow[q];
                    }
                }
            }
        }
        gr.gram.clear();
        gr.gram.resize(g * g, 0.0);
        for a in 0..g {
            for b in a..g {
                let v = dot(&gr.gm[a * c..(a + 1) * c], &gr.gm[b * c..(b + 1) * c]);
                gr.gram[a * g + b] = v;
                gr.gram[b * g + a] = v;
            }
        }
        gr.tg.clear();
        gr.tg.resize(g, 0.0);
        gr.tc.clear();
        gr.tc.resize(c, 0.0);
        gr.xxs.clear();
        for r in 0..nrow {
            let inv = self.inv_norm[r];
            for t in gr.xp[r]..gr.xp[r + 1] {
                gr.xxs.push(gr.xx[t] * inv);
            }
        }
        gr.glo.clear();
        gr.glo.resize(g, 0.0);
        gr.ghi.clear();
        gr.ghi.resize(g, 0.0);
        gr.on = true;
        self.grp = gr;
    }

    /// Dimension of the LDP after substitution: a working set never holds more rows (a further
    /// row is dependent, whatever its rounded pivot says).
    #[inline]
    fn dim(&self) -> usize {
        self.n - self.masked_list.len()
    }

    /// Sparse dot product of M row `r` with the dense vector `y`.
    #[inline]
    fn mdot(&self, r: usize, y: &[f64]) -> f64 {
        if !self.mdense.is_empty() {
            let n = self.n;
            return dot(&self.mdense[r * n..(r + 1) * n], y);
        }
        let (s0, s1) = (self.mp[r], self.mp[r + 1]);
        let mut s = 0.0;
        for t in s0..s1 {
            s += self.mx[t] * y[self.mi[t]];
        }
        s
    }

    /// v = R^{-T} fk and the scaled bounds d.
    fn refresh_d(&mut self) {
        let n = self.n;
        if self.prox == 0.0 {
            self.fk.copy_from_slice(&self.f);
        }
        if !self.mv_valid || self.fk_cached != self.fk {
            // v = R^{-T} fk, by the rows of R^{-1}
            self.v.iter_mut().for_each(|v| *v = 0.0);
            for i in 0..n {
                let fi = self.fk[i];
                if fi != 0.0 {
                    for t in self.rp[i]..self.rp[i + 1] {
                        self.v[self.ri[t]] += self.rx[t] * fi;
                    }
                }
            }
            for r in 0..n + self.m {
                self.mv[r] = self.mdot(r, &self.v);
            }
            self.fk_cached.copy_from_slice(&self.fk);
            self.mv_valid = true;
        }
        for r in 0..n + self.m {
            let nr = self.norm[r];
            if nr == 0.0 {
                self.dlo[r] = f64::NEG_INFINITY;
                self.dhi[r] = f64::INFINITY;
                continue;
            }
            let mv = self.mv[r];
            let inv = 1.0 / nr;
            self.slo[r] = self.lo[r] * inv;
            self.shi[r] = self.hi[r] * inv;
            self.dlo[r] = self.slo[r] + mv;
            self.dhi[r] = self.shi[r] + mv;
        }
    }

    /// Compute the new L row (into t1, length k) and pivot for appending `row`.
    fn ldl_candidate(&mut self, row: usize) -> f64 {
        let k = self.ws.len();
        let ln = self.n + 1;
        let mut dk = 0.0;
        if self.grp.on {
            // coupled parts by the Gram matrix of the directions, decoupled entries by a
            // scatter of the new row
            let gr = &self.grp;
            let (s0, s1) = (gr.dp[row], gr.dp[row + 1]);
            for t in s0..s1 {
                let j = gr.di[t];
                if !self.masked[j] {
                    self.w[j] = gr.dx[t];
                    dk += gr.dx[t] * gr.dx[t];
                }
            }
            let g = gr.grp[row];
            // the new row's Gram row (none without a coupled part)
            let grow = (g != NONE).then(|| &gr.gram[g as usize * gr.g..(g as usize + 1) * gr.g]);
            let sr = gr.sm[row];
            if let Some(grow) = grow {
                dk += sr * sr * grow[g as usize];
            }
            for i in 0..k {
                let wi = self.ws[i];
                let gi = gr.grp[wi];
                let mut s = match grow {
                    Some(grow) if gi != NONE => sr * gr.sm[wi] * grow[gi as usize],
                    _ => 0.0,
                };
                for t in gr.dp[wi]..gr.dp[wi + 1] {
                    s += gr.dx[t] * self.w[gr.di[t]];
                }
                self.t1[i] = s;
            }
            for t in s0..s1 {
                self.w[gr.di[t]] = 0.0;
            }
        } else {
            let (s0, s1) = (self.mp[row], self.mp[row + 1]);
            for t in s0..s1 {
                let j = self.mi[t];
                if !self.masked[j] {
                    self.w[j] = self.mx[t];
                    dk += self.mx[t] * self.mx[t];
                }
            }
            for i in 0..k {
                let wi = self.ws[i];
                self.t1[i] = self.mdot(wi, &self.w);
            }
            for t in s0..s1 {
                self.w[self.mi[t]] = 0.0;
            }
        }
        // forward solve L y = l (in place), then y ./ D
        for i in 0..k {
            let s = self.t1[i] - dot(&self.l[i * ln..i * ln + i], &self.t1[..i]);
            self.t1[i] = s;
        }
        for i in 0..k {
            let y = self.t1[i];
            let li = y / self.d[i];
            dk -= y * li;
            self.t2[i] = li;
        }
        dk
    }

    /// Append `row` with pivot `dk` using the L row in t2.
    fn ldl_append(&mut self, row: usize, upper: bool, dk: f64, lam: f64) {
        let k = self.ws.len();
        let ln = self.n + 1;
        for i in 0..k {
            self.l[k * ln + i] = self.t2[i];
        }
        self.l[k * ln + k] = 1.0;
        self.d[k] = dk;
        self.ws.push(row);
        self.up.push(upper);
        self.immut.push(self.lo[row] == self.hi[row]);
        self.lam.push(lam);
        self.in_ws[row] = true;
    }

    /// Install a row at set-up time (skip when dependent). Returns whether installed.
    fn try_install(&mut self, row: usize, upper: bool) -> bool {
        if self.ws.len() >= self.dim() {
            return false;
        }
        let dk = self.ldl_candidate(row);
        if dk > self.settings.sing_tol {
            let lam = if self.lo[row] == self.hi[row] {
                0.0
            } else if upper {
                1.0
            } else {
                -1.0
            };
            self.ldl_append(row, upper, dk, lam);
            true
        } else {
            false
        }
    }

    /// Remove the working-set member at position `p` (rank-one update of the trailing block).
    fn ldl_remove(&mut self, p: usize) {
        self.y_valid = self.y_valid.min(p);
        let k = self.ws.len();
        let ln = self.n + 1;
        let t = k - 1 - p;
        for ii in 0..t {
            self.t1[ii] = self.l[(p + 1 + ii) * ln + p];
        }
        let mut alpha = self.d[p];
        for i in p + 1..k {
            for j in 0..p {
                self.l[(i - 1) * ln + j] = self.l[i * ln + j];
            }
            for j in p + 1..i {
                self.l[(i - 1) * ln + j - 1] = self.l[i * ln + j];
            }
            self.l[(i - 1) * ln + i - 1] = 1.0;
            self.d[i - 1] = self.d[i];
        }
        for ii in 0..t {
            let i = p + ii;
            let pv = self.t1[ii];
            let dnew = self.d[i] + alpha * pv * pv;
            let beta = pv * alpha / dnew;
            alpha = self.d[i] * alpha / dnew;
            self.d[i] = dnew;
            for rr in ii + 1..t {
                let r = p + rr;
                self.t1[rr] -= pv * self.l[r * ln + i];
                self.l[r * ln + i] += beta * self.t1[rr];
            }
        }
        let row = self.ws.remove(p);
        self.in_ws[row] = false;
        self.up.remove(p);
        self.immut.remove(p);
        self.lam.remove(p);
    }

    /// Constrained stationary point: L D L' lam* = -d_W.
    fn csp(&mut self) {
        let k = self.ws.len();
        let ln = self.n + 1;
        // forward solve L y = -d_W, cached: appends keep the leading entries, a removal at p
        // invalidates from p, a new solve (new bounds) all of them
        for i in self.y_valid.min(k)..k {
            let r = self.ws[i];
            let di = if self.up[i] { self.dhi[r] } else { self.dlo[r] };
            self.ycache[i] = -di - dot(&self.l[i * ln..i * ln + i], &self.ycache[..i]);
        }
        self.y_valid = k;
        for i in 0..k {
            self.lam_star[i] = self.ycache[i] / self.d[i];
        }
        // L' lam = y by rows of L (L is stored by rows: a column sweep would stride through
        // memory)
        for i in (1..k).rev() {
            let li = self.lam_star[i];
            if li != 0.0 {
                let row = &self.l[i * ln..i * ln + i];
                for (t, &lij) in self.lam_star[..i].iter_mut().zip(row) {
                    *t -= lij * li;
                }
            }
        }
    }

    /// Prepare the working set for a solve with the current bounds.
    fn prepare_ws(&mut self) -> bool {
        // drop members whose active side is now infinite
        let mut p = 0;
        while p < self.ws.len() {
            let r = self.ws[p];
            let b = if self.up[p] { self.hi[r] } else { self.lo[r] };
            if !b.is_finite() {
                self.ldl_remove(p);
            } else {
                p += 1;
            }
        }
        for p in 0..self.ws.len() {
            let r = self.ws[p];
            self.immut[p] = self.lo[r] == self.hi[r];
            self.lam[p] = if self.immut[p] {
                0.0
            } else if self.up[p] {
                1.0
            } else {
                -1.0
            };
        }
        // cold start: install the equalities first (a warm start adds violated ones as needed;
        // retrying dependent ones at every solve would cost O(k n) each)
        if !self.ws.is_empty() {
            return true;
        }
        for r in 0..self.n + self.m {
            if !self.in_ws[r] && !self.effz[r] && self.norm[r] > 0.0 && self.lo[r] == self.hi[r] {
                self.try_install(r, true);
            }
        }
        true
    }

    /// Validate the current bounds; false when they are inconsistent (infeasible).
    fn check_bounds(&self) -> Result<(), LdpStatus> {
        for r in 0..self.n + self.m {
            let (lo, hi) = (self.lo[r], self.hi[r]);
            if lo.is_nan() || hi.is_nan() || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
                return Err(LdpStatus::NumericalError);
            }
            let tol = self.settings.primal_tol * (1.0 + lo.abs().max(hi.abs()).min(1e300));
            if lo > hi + tol {
                return Err(LdpStatus::Infeasible);
            }
            if self.norm[r] == 0.0 && (lo > tol || hi < -tol) {
                return Err(LdpStatus::Infeasible);
            }
        }
        Ok(())
    }

    /// The dual active-set iteration on the LDP. `cutoff` is in LDP units (1/2 ||u||^2).
    fn ldp(&mut self, cutoff: f64, budget: &mut usize) -> LdpStatus {
        self.y_valid = 0;
        let n = self.n;
        let nr = n + self.m;
        let dual_tol = self.settings.dual_tol;
        let primal_tol = self.settings.primal_tol;
        loop {
            if *budget == 0 {
                return LdpStatus::IterationLimit;
            }
            *budget -= 1;
            self.iterations += 1;
            let k = self.ws.len();
            self.csp();
            // blocking multipliers
            let mut jmin = usize::MAX;
            let mut amin = f64::INFINITY;
            for i in 0..k {
                if self.immut[i] {
                    continue;
                }
                let ls = self.lam_star[i];
                let wrong = if self.up[i] {
                    ls < -dual_tol
                } else {
                    ls > dual_tol
                };
                if wrong {
                    let den = self.lam[i] - ls;
                    let a = if den != 0.0 { self.lam[i] / den } else { 0.0 };
                    if a < amin {
                        amin = a;
                        jmin = i;
                    }
                }
            }
            if jmin != usize::MAX {
                let a = amin.clamp(0.0, 1.0);
                for i in 0..k {
                    self.lam[i] += a * (self.lam_star[i] - self.lam[i]);
                }
                self.ldl_remove(jmin);
                continue;
            }
            self.lam[..k].copy_from_slice(&self.lam_star[..k]);
            // u = -M_W' lam
            self.u.iter_mut().for_each(|v| *v = 0.0);
            if self.grp.on {
                let gr = &mut self.grp;
                gr.tg.iter_mut().for_each(|v| *v = 0.0);
                for i in 0..k {
                    let li = self.lam[i];
                    let r = self.ws[i];
                    let g = gr.grp[r];
                    if g != NONE {
                        gr.tg[g as usize] += li * gr.sm[r];
                    }
                    for t in gr.dp[r]..gr.dp[r + 1] {
                        self.u[gr.di[t]] -= li * gr.dx[t];
                    }
                }
                let c = gr.c;
                gr.tc.iter_mut().for_each(|v| *v = 0.0);
                for g in 0..gr.g {
                    let wg = gr.tg[g];
                    if wg != 0.0 {
                        for (t, &v) in gr.tc.iter_mut().zip(&gr.gm[g * c..(g + 1) * c]) {
                            *t -= wg * v;
                        }
                    }
                }
                for (q, &j) in gr.cidx.iter().enumerate() {
                    self.u[j] += gr.tc[q];
                }
            } else {
                for i in 0..k {
                    let li = self.lam[i];
                    let r = self.ws[i];
                    for t in self.mp[r]..self.mp[r + 1] {
                        self.u[self.mi[t]] -= li * self.mx[t];
                    }
                }
            }
            for &j in &self.masked_list {
                self.u[j] = 0.0;
            }
            if !self.u.iter().all(|v| v.is_finite()) {
                return LdpStatus::NumericalError;
            }
            if cutoff.is_finite() && 0.5 * (dot(&self.u, &self.u) + self.fix_energy) > cutoff {
                return LdpStatus::Cutoff;
            }
            // most violated inactive row
            let mut best = primal_tol;
            let mut br = usize::MAX;
            let mut bup = true;
            let x_pricing = self.mdense.is_empty() || self.grp.on;
            if x_pricing {
                // sparse rows: the slacks in x-space, a_r'x against the bounds divided by the
                // row's norm (= the LDP slack), cost nnz(A) instead of nnz(M)
                let (b, r, up) = self.most_violated_x(primal_tol);
                best = b;
                br = r;
                bup = up;
            }
            for r in 0..nr {
                if x_pricing {
                    break;
                }
                if self.in_ws[r] || self.norm[r] == 0.0 || self.effz[r] {
                    continue;
                }
                let (dl, dh) = (self.dlo[r], self.dhi[r]);
                if dl == f64::NEG_INFINITY && dh == f64::INFINITY {
                    continue;
                }
                let mu = self.mdot(r, &self.u);
                if mu - dh > best {
                    best = mu - dh;
                    br = r;
                    bup = true;
                }
                if dl - mu > best {
                    best = dl - mu;
                    br = r;
                    bup = false;
                }
            }
            if br == usize::MAX {
                return LdpStatus::Optimal;
            }
            let mut dk = self.ldl_candidate(br);
            if dk < 1e-6 && self.adds[br] >= 2 && self.iterations >= self.last_refactor + 5 {
                // a row coming back with a small pivot: rounding accumulated by the updates may
                // make it look independent; refactor, then retest
                self.refactor();
                dk = self.ldl_candidate(br);
            }
            let k = self.ws.len();
            self.adds[br] += 1;
            if self.adds[br] > 50 {
                // the same row keeps coming back: numerical cycling
                return LdpStatus::NumericalError;
            }
            if dk > self.settings.sing_tol && k < self.dim() {
                // a correctly signed start (DAQP): with 0, a wrong-signed stationary multiplier
                // would block at step 0 and drop the row at once, without progress (cycling)
                self.ldl_append(br, bup, dk, if bup { 1.0 } else { -1.0 });
                continue;
            }
            // Singular: direction p with M_W' p = -M_br (p_k = 1): solve L' p = -Lrow (t2).
            let ln = n + 1;
            for i in 0..k {
                self.t1[i] = -self.t2[i];
            }
            for i in (1..k).rev() {
                let pi = self.t1[i];
                if pi != 0.0 {
                    let row = &self.l[i * ln..i * ln + i];
                    for (t, &lij) in self.t1[..i].iter_mut().zip(row) {
                        *t -= lij * pi;
                    }
                }
            }
            let sgn = if bup { 1.0 } else { -1.0 };
            let mut tmin = f64::INFINITY;
            let mut jb = usize::MAX;
            // entries of p below ptol are rounding noise (their rows do not carry the dependence)
            let pmax = self.t1[..k].iter().fold(1.0f64, |a, v| a.max(v.abs()));
            let ptol = 1e-9 * pmax;
            for i in 0..k {
                if self.immut[i] {
                    continue;
                }
                let di = sgn * self.t1[i];
                let t = if self.up[i] && di < -ptol {
                    self.lam[i] / -di
                } else if !self.up[i] && di > ptol {
                    -self.lam[i] / di
                } else {
                    continue;
                };
                if t < tmin {
                    tmin = t;
                    jb = i;
                }
            }
            if jb == usize::MAX {
                return LdpStatus::Infeasible;
            }
            let t = tmin.max(0.0);
            for i in 0..k {
                self.lam[i] += t * sgn * self.t1[i];
            }
            self.ldl_remove(jb);
            let dk = self.ldl_candidate(br);
            if dk > self.settings.sing_tol && self.ws.len() < self.dim() {
                self.ldl_append(br, bup, dk, t * sgn);
            }
            // else: still dependent on the reduced set; the next iterations repeat the test
        }
    }

    /// The most violated row outside the working set (violation above `tol` in LDP units),
    /// from `x = R^{-1}(u - v)` and the rows of `A`: `(violation, row, upper side)`.
    fn most_violated_x(&mut self, tol: f64) -> (f64, usize, bool) {
        let n = self.n;
        for &j in &self.masked_list {
            self.u[j] = self.ufix[j];
        }
        self.recover_x();
        for &j in &self.masked_list {
            self.u[j] = 0.0;
        }
        let mut best = tol;
        let mut br = usize::MAX;
        let mut bup = true;
        if self.grp.on {
            return self.most_violated_grouped(tol);
        }
        for r in 0..n + self.m {
            if self.in_ws[r] || self.effz[r] {
                continue;
            }
            let nr = self.norm[r];
            if nr == 0.0 {
                continue;
            }
            let (lo, hi) = (self.lo[r], self.hi[r]);
            if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
                continue;
            }
            let ax = if r < n {
                self.x[r]
            } else {
                let (s0, s1) = (self.ap[r - n], self.ap[r - n + 1]);
                let x = &self.x;
                let mut s = 0.0;
                for (v, &i) in self.ax[s0..s1].iter().zip(&self.ai[s0..s1]) {
                    s += v * x[i];
                }
                s
            };
            let axs = ax * self.inv_norm[r];
            let vh = axs - self.shi[r];
            if vh > best {
                best = vh;
                br = r;
                bup = true;
            }
            let vl = self.slo[r] - axs;
            if vl > best {
                best = vl;
                br = r;
                bup = false;
            }
        }
        (best, br, bup)
    }

    /// The packed pricing candidates for the current bounds (grouped rows only).
    fn pack_candidates(&mut self) {
        let n = self.n;
        let gr = &mut self.grp;
        for g in 0..gr.g {
            let (mut lo, mut hi) = (0.0, 0.0);
            for t in gr.gap[g]..gr.gap[g + 1] {
                let (j, a) = (gr.gai[t], gr.gax[t]);
                let (l, h) = (self.lo[j], self.hi[j]);
                if a > 0.0 {
                    lo += a * l;
                    hi += a * h;
                } else {
                    lo += a * h;
                    hi += a * l;
                }
            }
            gr.glo[g] = lo;
            gr.ghi[g] = hi;
        }
        gr.cand.clear();
        for r in 0..n + self.m {
            if self.effz[r] || self.norm[r] == 0.0 {
                continue;
            }
            let (lo, hi) = (self.lo[r], self.hi[r]);
            if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
                continue;
            }
            let g = gr.grp[r];
            if r >= n && lo != hi {
                // activity range over the box (NaN from inf - inf never passes the tests)
                let (mut amin, mut amax) = (0.0, 0.0);
                if g != NONE {
                    let sx = gr.sx[r];
                    let (a, b) = (sx * gr.glo[g as usize], sx * gr.ghi[g as usize]);
                    amin += a.min(b);
                    amax += a.max(b);
                }
                for t in gr.xp[r]..gr.xp[r + 1] {
                    let (j, a) = (gr.xi[t], gr.xx[t]);
                    let (l, h) = (a * self.lo[j], a * self.hi[j]);
                    amin += l.min(h);
                    amax += l.max(h);
                }
                let scale = 1.0 + amin.abs().max(amax.abs());
                let ok_hi = hi == f64::INFINITY || amax <= hi - 1e-9 * scale;
                let ok_lo = lo == f64::NEG_INFINITY || amin >= lo + 1e-9 * scale;
                if ok_hi && ok_lo {
                    continue;
                }
            }
            let inv = self.inv_norm[r];
            gr.cand.push(PRow {
                slo: self.slo[r],
                shi: self.shi[r],
                s: if g != NONE { gr.sx[r] * inv } else { 0.0 },
                g: if g != NONE { g } else { 0 },
                r: r as u32,
                x0: gr.xp[r] as u32,
                x1: gr.xp[r + 1] as u32,
            });
        }
    }

    /// `most_violated_x` on grouped rows: one product per direction, then per row its scale
    /// times that product plus its decoupled entries.
    fn most_violated_grouped(&mut self, tol: f64) -> (f64, usize, bool) {
        let gr = &mut self.grp;
        for g in 0..gr.g {
            let mut s = 0.0;
            for t in gr.gap[g]..gr.gap[g + 1] {
                s += gr.gax[t] * self.x[gr.gai[t]];
            }
            gr.tg[g] = s;
        }
        let gr = &self.grp;
        let x = &self.x;
        let mut best = tol;
        let mut br = usize::MAX;
        let mut bup = true;
        for c in &gr.cand {
            let r = c.r as usize;
            if self.in_ws[r] {
                continue;
            }
            let mut axs = c.s * gr.tg[c.g as usize];
            for t in c.x0 as usize..c.x1 as usize {
                axs += gr.xxs[t] * x[gr.xi[t]];
            }
            let vh = axs - c.shi;
            if vh > best {
                best = vh;
                br = r;
                bup = true;
            }
            let vl = c.slo - axs;
            if vl > best {
                best = vl;
                br = r;
                bup = false;
            }
        }
        (best, br, bup)
    }

    /// Lazy mask update before a solve: a masked variable whose bounds differ now forces a new
    /// mask; newly fixed variables join the mask only once there are more than a few of them
    /// (until then they enter the working set as equality rows, which keeps the factors of a
    /// hot start). True when the mask changed (the factors must be rebuilt).
    fn update_mask_lazy(&mut self) -> bool {
        let mut pending = 0usize;
        for j in 0..self.n {
            let fixed = !self.coupled[j] && self.norm[j] > 0.0 && self.lo[j] == self.hi[j];
            if self.masked[j] && !fixed {
                return self.update_mask();
            }
            if fixed && !self.masked[j] {
                pending += 1;
            }
        }
        if pending > 16 {
            return self.update_mask();
        }
        false
    }

    /// Recompute the substitution mask from the current bounds; true when it changed.
    fn update_mask(&mut self) -> bool {
        let mut changed = false;
        self.masked_list.clear();
        for j in 0..self.n {
            let mk = !self.coupled[j] && self.norm[j] > 0.0 && self.lo[j] == self.hi[j];
            if mk != self.masked[j] {
                changed = true;
                self.masked[j] = mk;
            }
            if mk {
                self.masked_list.push(j);
            }
        }
        changed
    }

    /// With `dlo`, `dhi` fresh: the fixed coordinates of the masked variables, the shifted
    /// bounds of the rows that contain them, and the rows left without a free coefficient
    /// (a violated one makes the problem infeasible).
    fn apply_mask(&mut self) -> Result<(), LdpStatus> {
        let n = self.n;
        self.fix_energy = 0.0;
        for &j in &self.masked_list {
            self.ufix[j] = self.dlo[j];
            self.fix_energy += self.ufix[j] * self.ufix[j];
        }
        let nrow = n + self.m;
        if self.masked_list.is_empty() {
            self.effz.iter_mut().for_each(|v| *v = false);
            return Ok(());
        }
        self.free_cnt.copy_from_slice(&self.nnz_row);
        for &j in &self.masked_list {
            let uj = self.ufix[j];
            for t in self.cp[j]..self.cp[j + 1] {
                let r = self.crow[t];
                let sh = self.cval[t] * uj;
                self.dlo[r] -= sh;
                self.dhi[r] -= sh;
                self.free_cnt[r] -= 1;
            }
        }
        let tol = self.settings.primal_tol;
        for r in 0..nrow {
            let z = self.free_cnt[r] == 0;
            self.effz[r] = z;
            if z && !(r < n && self.masked[r]) && self.norm[r] > 0.0 {
                // every coefficient substituted: a constant row, satisfied or infeasible
                if self.dlo[r] > tol * (1.0 + self.dlo[r].abs())
                    || self.dhi[r] < -tol * (1.0 + self.dhi[r].abs())
                {
                    return Err(LdpStatus::Infeasible);
                }
            }
        }
        Ok(())
    }

    /// Put the fixed coordinates of the masked variables into `u` (after an optimal LDP).
    fn unmask_u(&mut self) {
        for &j in &self.masked_list {
            self.u[j] = self.ufix[j];
        }
    }

    /// Recompute L D of the working set from scratch (in its current order), dropping members
    /// that turn out dependent.
    fn refactor(&mut self) {
        self.y_valid = 0;
        self.last_refactor = self.iterations;
        let ws = std::mem::take(&mut self.ws);
        let up = std::mem::take(&mut self.up);
        let immut = std::mem::take(&mut self.immut);
        let lam = std::mem::take(&mut self.lam);
        for &r in &ws {
            self.in_ws[r] = false;
        }
        for i in 0..ws.len() {
            if self.effz[ws[i]] || (ws[i] < self.n && self.masked[ws[i]]) {
                continue;
            }
            let dk = self.ldl_candidate(ws[i]);
            if dk > self.settings.sing_tol && self.ws.len() < self.dim() {
                self.ldl_append(ws[i], up[i], dk, lam[i]);
                let last = self.immut.len() - 1;
                self.immut[last] = immut[i];
            }
        }
    }

    /// x = R^{-1} (u - v).
    fn recover_x(&mut self) {
        let n = self.n;
        for i in 0..n {
            let mut s = 0.0;
            for t in self.rp[i]..self.rp[i + 1] {
                let j = self.ri[t];
                s += self.rx[t] * (self.u[j] - self.v[j]);
            }
            self.x[i] = s;
        }
    }

    /// Solve with the loaded `H`, `f`, `A` and the current row bounds, warm-started from the
    /// current working set. `cutoff` (QP objective units, `+inf` for none) stops the solve with
    /// `Cutoff` once the dual bound exceeds it (ignored for a semidefinite `H`).
    pub fn solve_rows(&mut self, cutoff: f64) -> LdpStatus {
        self.iterations = 0;
        if !self.have_data || self.nonconvex {
            return LdpStatus::NumericalError;
        }
        if let Err(s) = self.check_bounds() {
            return s;
        }
        let mut budget = self.settings.max_iter;
        self.adds.iter_mut().for_each(|a| *a = 0);
        self.last_refactor = 0;
        if self.update_mask_lazy() {
            // the factors were built for another set of substituted variables
            self.refactor();
        }
        if self.prox == 0.0 {
            self.refresh_d();
            if let Err(st) = self.apply_mask() {
                return st;
            }
            if self.grp.on {
                self.pack_candidates();
            }
            self.prepare_ws();
            let cut = if cutoff.is_finite() {
                cutoff + 0.5 * dot(&self.v, &self.v)
            } else {
                f64::INFINITY
            };
            let st = self.ldp(cut, &mut budget);
            if st == LdpStatus::Optimal {
                self.unmask_u();
                self.recover_x();
            }
            return st;
        }
        // proximal outer iterations
        let eps = self.prox;
        let n = self.n;
        let mut xk = std::mem::take(&mut self.xprev);
        xk.iter_mut().for_each(|v| *v = 0.0);
        let mut first = true;
        let mut status = LdpStatus::IterationLimit;
        for _ in 0..self.settings.prox_max_outer {
            for i in 0..n {
                self.fk[i] = self.f[i] - eps * xk[i];
            }
            self.refresh_d();
            if let Err(st) = self.apply_mask() {
                status = st;
                break;
            }
            if self.grp.on {
                self.pack_candidates();
            }
            if first {
                self.prepare_ws();
                first = false;
            }
            let st = self.ldp(f64::INFINITY, &mut budget);
            if st != LdpStatus::Optimal {
                status = st;
                break;
            }
            self.unmask_u();
            self.recover_x();
            let mut dx: f64 = 0.0;
            let mut xn: f64 = 0.0;
            for i in 0..n {
                dx = dx.max((self.x[i] - xk[i]).abs());
                xn = xn.max(self.x[i].abs());
            }
            if xn > 1e12 || (dx > 0.0 && self.is_unbounded_ray(&xk)) {
                status = LdpStatus::Unbounded;
                break;
            }
            xk.copy_from_slice(&self.x);
            if dx <= self.settings.prox_tol * (1.0 + xn) {
                status = LdpStatus::Optimal;
                break;
            }
        }
        self.xprev = xk;
        status
    }

    /// True when `d = x - xk` is a certified unbounded ray: `H d = 0`, `f'd < 0` and no row
    /// bound ever blocks along `d`.
    fn is_unbounded_ray(&mut self, xk: &[f64]) -> bool {
        let n = self.n;
        let m = self.m;
        for i in 0..n {
            self.u[i] = self.x[i] - xk[i];
        }
        let d = &self.u;
        let dn = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let hmax = self.h.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = 1e-9 * dn;
        for i in 0..n {
            let hd: f64 = (0..n).map(|j| self.h[j * n + i] * d[j]).sum();
            if hd.abs() > 1e-9 * hmax * dn * n as f64 {
                return false;
            }
        }
        if dot(&self.f, d) >= 0.0 {
            return false;
        }
        for r in 0..n + m {
            let ad = if r < n {
                d[r]
            } else {
                (self.ap[r - n]..self.ap[r - n + 1])
                    .map(|t| self.ax[t] * d[self.ai[t]])
                    .sum()
            };
            if (self.hi[r] < f64::INFINITY && ad > tol)
                || (self.lo[r] > f64::NEG_INFINITY && ad < -tol)
            {
                return false;
            }
        }
        true
    }

    /// A Lagrangian lower bound, from the multipliers of the last optimal solve, on the minimum
    /// over the current bounds of the problem in which every decoupled binary's square is
    /// replaced by itself (`x_j^2 = x_j` on {0, 1}: the same objective at every integer point,
    /// and on [0, 1] never below the loaded one). `binary[j]` marks the binaries. The
    /// decoupled binaries keep their box (a linear term is minimized at one end); every other
    /// variable is minimized freely with all working-set rows dualized. Used by
    /// branch-and-bound: where the loaded objective carries `c/2 (x^2 - x)` on binaries (zero
    /// at 0 and 1, `-c/8` at 1/2), this bound recovers what that term takes away at fractional
    /// binaries that no active row holds. `None` for a regularized (semidefinite) `H`.
    pub fn linearized_binary_bound(&mut self, binary: &[bool]) -> Option<f64> {
        let n = self.n;
        if self.prox != 0.0 || binary.len() != n {
            return None;
        }
        self.lin_cost.clear();
        self.lin_cost.resize(n, 0.0);
        let lin = |j: usize| binary[j] && !self.coupled[j];
        // g = f + sum mu_r a_r, constant -sum mu_r b_r
        let mut g = std::mem::take(&mut self.t2);
        g.clear();
        g.extend_from_slice(&self.f);
        if self.bound_f.len() == n {
            // re-centered (`recenter_binaries`): the loaded costs
            for j in 0..n {
                if lin(j) {
                    g[j] = self.bound_f[j];
                }
            }
        }
        let mut cst = 0.0;
        for (i, &r) in self.ws.iter().enumerate() {
            let mut lam = self.lam[i];
            if !self.immut[i] {
                // rounding noise of the wrong sign is no multiplier
                lam = if self.up[i] {
                    lam.max(0.0)
                } else {
                    lam.min(0.0)
                };
            }
            let nr = self.norm[r];
            if lam == 0.0 || nr == 0.0 {
                continue;
            }
            let mu = lam / nr;
            let b = if self.up[i] { self.hi[r] } else { self.lo[r] };
            if r < n {
                if lin(r) {
                    continue; // the box of a linearized binary stays a box
                }
                g[r] += mu;
            } else {
                for t in self.ap[r - n]..self.ap[r - n + 1] {
                    g[self.ai[t]] += mu * self.ax[t];
                }
            }
            cst -= mu * b;
        }
        let mut lb = cst;
        let mut wq = std::mem::take(&mut self.w);
        for j in 0..n {
            if lin(j) {
                let hjj = self.h[j * n + j];
                let (lo, hi) = (self.lo[j], self.hi[j]);
                if lo == hi {
                    lb += 0.5 * hjj * lo * lo + g[j] * lo;
                } else {
                    let c = 0.5 * hjj + g[j];
                    lb += if c > 0.0 { c * lo } else { c * hi };
                    // flipping this binary to its other end adds |c| (hi - lo) to the bound
                    self.lin_cost[j] = c * (hi - lo);
                }
            } else {
                // -1/2 g_Q' H_QQ^{-1} g_Q = -1/2 ||R^{-T} g_Q||^2
                let gj = g[j];
                if gj != 0.0 {
                    for t in self.rp[j]..self.rp[j + 1] {
                        wq[self.ri[t]] += self.rx[t] * gj;
                    }
                }
            }
        }
        let mut q2 = 0.0;
        for v in wq.iter_mut() {
            q2 += *v * *v;
            *v = 0.0;
        }
        self.w = wq;
        g.resize(n + 1, 0.0);
        self.t2 = g;
        lb -= 0.5 * q2;
        lb.is_finite().then(|| lb - 1e-9 * (1.0 + lb.abs()))
    }

    /// Re-center the decoupled binaries' curvature at the current point (after an optimal
    /// solve): a decoupled binary with `h = H_jj` carries `h/2 (x^2 - x)` in the loaded
    /// objective (zero at 0 and 1, e.g. the regularization that makes `H` definite); its linear
    /// cost becomes that of `h/2 (x - x_k)^2` plus the cost of the linearized objective
    /// (`x^2 -> x`), so the next solve is one proximal-point step on the relaxation of the
    /// linearized objective. Until `uncenter` (or a new `load`), solves use the re-centered
    /// costs: their `ldp_objective` and cutoff are not bounds of the loaded problem, while
    /// `linearized_binary_bound` keeps using the loaded costs and stays a valid bound.
    pub fn recenter_binaries(&mut self, binary: &[bool]) {
        let n = self.n;
        if binary.len() != n {
            return;
        }
        if self.bound_f.len() != n {
            self.bound_f.clear();
            self.bound_f.extend_from_slice(&self.f);
        }
        for j in 0..n {
            if binary[j] && !self.coupled[j] {
                let h = self.h[j * n + j];
                self.f[j] = self.bound_f[j] + 0.5 * h - h * self.x[j];
            }
        }
    }

    /// Back to the loaded linear costs after `recenter_binaries` (no-op otherwise).
    pub fn uncenter(&mut self) {
        if self.bound_f.len() == self.n {
            self.f.copy_from_slice(&self.bound_f);
        }
        self.bound_f.clear();
    }

    /// True between `recenter_binaries` and `uncenter`.
    pub fn is_centered(&self) -> bool {
        self.have_data && self.bound_f.len() == self.n
    }

    /// After `linearized_binary_bound`: per variable, the linear coefficient (times the box
    /// width) of a free decoupled binary in that bound's Lagrangian (0 for the others). The
    /// bound rises by `|c_j|` where binary `j` is forced to the end its sign does not prefer
    /// (reduced-cost fixing).
    pub fn linearized_costs(&self) -> &[f64] {
        &self.lin_cost
    }

    /// The objective of the last optimal solve from the LDP, `1/2 ||u||^2 - 1/2 ||v||^2`
    /// (O(n); exact for positive definite `H`, else falls back to `objective`).
    pub fn ldp_objective(&self) -> f64 {
        if self.prox == 0.0 {
            0.5 * (dot(&self.u, &self.u) - dot(&self.v, &self.v))
        } else {
            self.objective()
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

/// Upper Cholesky factor R (row-major) of H + eps I (H column-major, symmetric: uses its upper
/// triangle). False if a pivot is not clearly positive.
fn chol_upper(h: &[f64], n: usize, eps: f64, maxdiag: f64, r: &mut [f64]) -> bool {
    r.iter_mut().for_each(|v| *v = 0.0);
    let tiny = 1e-12 * maxdiag.max(1e-300);
    for j in 0..n {
        // H[i][j] for i <= j: column-major index j*n + i
        let mut s = h[j * n + j] + eps;
        for k in 0..j {
            s -= r[k * n + j] * r[k * n + j];
        }
        if s.is_nan() || s <= tiny.max(eps * 1e-3) {
            return false;
        }
        let rjj = s.sqrt();
        r[j * n + j] = rjj;
        for i in j + 1..n {
            let mut s = 0.5 * (h[i * n + j] + h[j * n + i]);
            for k in 0..j {
                s -= r[k * n + j] * r[k * n + i];
            }
            r[j * n + i] = s / rjj;
        }
    }
    true
}

impl QpSolver for ActiveSetSolver {
    fn solve(&mut self, qp: &DenseQp) -> QpSolution {
        self.solve_impl(qp, None)
    }
}
