//! Presolve for `Miqp`: shrink a problem before branch-and-bound, and map solutions back.
//!
//! Reductions, iterated over a work list of changed rows for at most `max_rounds` sweeps:
//!
//! 1. **Fixed variables:** binaries' bounds are intersected with [0, 1] and rounded to the
//!    integers they allow; a variable with `lb == ub` (within `tol`) is fixed.
//! 2. **Bound propagation** (activity bounds over the rows): binaries whose other value would
//!    violate a row are fixed; continuous bounds are tightened (by more than `min_tightening` of
//!    their range, loosened by a safety margin so that rounding never cuts off a feasible point);
//!    a row whose activity range misses `[lo, hi]` by more than `tol` proves infeasibility.
//! 3. **Substitution** of fixed variables: row bounds shift, `q` absorbs the `P` cross terms,
//!    `c` the constants; repeated indices are merged and zero coefficients dropped.
//! 4. **Redundant rows:** a row side that the activity range over the reduced problem's
//!    *explicit* variable bounds always satisfies (within `tol`) is dropped; a row with no side
//!    left is removed. A row with no variable left is checked (violated: `Infeasible`).
//! 5. **Singleton rows** become variable bounds (a binary is then fixed, or infeasible).
//! 6. **Dual fixing** (`dual_fixing`): a variable with no off-diagonal `P` entry to a free
//!    variable that no row keeps from moving down (up), whose separable cost does not increase
//!    in that direction, is fixed at its lower (upper) bound. Some optimum survives.
//! 7. **Isolated variables** (in no remaining row, no off-diagonal `P` entry to a free
//!    variable) are removed at their separable optimum: a continuous variable at the minimizer
//!    of `1/2 P_jj x^2 + q_j x` over `[lb, ub]` (kept if that is unbounded, so that the solver
//!    reports it), a binary at the better of 0 and 1.
//! 8. **Duplicate rows** (`duplicate_rows`): rows with the same support and proportional
//!    coefficients (over the free variables) are merged into one row with the intersected
//!    bounds.
//! 9. **Binary choice** (`binary_choice`), for a binary with a separable cost: if its cheaper
//!    value (either, on a tie) makes every row it is in redundant, it is fixed there; if its
//!    cost is the same at 0 and 1 and all its rows are on one expression `y` of other variables
//!    (besides the binary), and the `y` intervals allowed with 0 and with 1 together cover the
//!    range of `y` over the explicit bounds, it is an indicator nothing uses: it is removed with
//!    its rows, and `postsolve` picks its value from those rows (`Presolved::indicators`).
//!    `indicator_gap` lets the two intervals leave a gap (strict inequalities compiled with a
//!    margin `eps`): the reduced problem then also admits the points in the gap.
//!
//! Rows and columns are kept in compressed form (column incidence lists); a sweep processes
//! the rows changed since the previous one, so the cost is linear in the nonzeros per sweep.
//!
//! Invariants (tested in `tests/miqp_presolve.rs`): for every point `xr` of the reduced
//! problem, `p.objective(&pre.postsolve(&xr)) == pre.problem.objective(&xr)` up to rounding;
//! when `xr` satisfies the reduced rows and bounds, `postsolve(xr)` satisfies the original ones
//! up to `tol` relative to the row's scale (plus half of `indicator_gap` for the rows of
//! removed indicators); and the reduced problem has the same optimal value as the original
//! (dual fixing, binary choice and isolated-variable removal may drop some of several optimal
//! points, never all). The feasibility map also holds for relaxed points (kept binaries
//! fractional): removed binaries are always exactly 0 or 1. Kept variables stay in their
//! original relative order.
#![allow(clippy::needless_range_loop)]
use super::aggregate::{aggregate, AggregateSettings, Definition};
use super::propagation::{binary_implication, term, Activity as Act, BinaryImplication};
use super::{Miqp, MiqpError, MiqpSettingsError, Row, Variable};
use crate::sparse::Csr;
use std::collections::BTreeMap;
use std::fmt;

const INF: f64 = f64::INFINITY;

/// Presolve settings.
#[derive(Debug, Clone)]
pub struct PresolveSettings {
    /// Maximum number of sweeps over the changed rows (each sweep may trigger another).
    pub max_rounds: usize,
    /// Feasibility tolerance, relative to `1 + |row bound|` (and the size of the row's terms):
    /// a row violated by more is infeasible, one satisfied within it over the bounds is
    /// redundant.
    pub tol: f64,
    /// Relative safety margin added to tightened continuous bounds (on top of a rounding
    /// allowance from the row's terms).
    pub bound_margin: f64,
    /// A continuous bound is tightened only when it moves by more than this fraction of the
    /// variable's range (of `1 + |bound|` for a half-infinite range).
    pub min_tightening: f64,
    /// Write the tightened continuous bounds into the reduced problem (they are implied by the
    /// rows, so this is sound, and it lets more rows be recognized as redundant). When false,
    /// tightened bounds are used only to fix binaries and to detect infeasibility.
    pub write_implied_bounds: bool,
    /// Fix variables whose cost and rows make one bound optimal (dual fixing).
    pub dual_fixing: bool,
    /// Remove variables in no row and without off-diagonal cost terms at their optimum.
    pub remove_isolated: bool,
    /// Merge rows with proportional coefficients.
    pub duplicate_rows: bool,
    /// Binary choice: fix a binary at its cheaper value when that value makes all its rows
    /// redundant, and remove a cost-neutral binary whose rows (all on the same expression
    /// `y = a'x` besides the binary) allow one of its values at every `y` in the range of the
    /// explicit bounds (an indicator nothing else uses; postsolve picks the value from the rows).
    pub binary_choice: bool,
    /// Gap allowed between the `y` ranges of an indicator's two values, in row units, on top of
    /// `tol`. `0` keeps the problem exact; `1e-6` also removes the indicators of strict
    /// inequalities compiled with a margin `eps = 1e-6` (the reduced problem then admits the
    /// points in the gap; postsolve violates the original rows there by at most half the gap).
    pub indicator_gap: f64,
    /// Aggregation first (`miqp::aggregate`): continuous variables defined by equality rows
    /// substituted out (the states of a sparse-form MPC), `None`: off.
    pub aggregate: Option<AggregateSettings>,
}

impl Default for PresolveSettings {
    fn default() -> Self {
        PresolveSettings {
            max_rounds: 10,
            tol: 1e-9,
            bound_margin: 1e-9,
            min_tightening: 1e-3,
            write_implied_bounds: true,
            dual_fixing: true,
            remove_isolated: true,
            duplicate_rows: true,
            binary_choice: true,
            indicator_gap: 0.0,
            aggregate: Some(AggregateSettings::default()),
        }
    }
}

impl PresolveSettings {
    /// Check that the tolerances are finite and nonnegative (`tol` below 0.1).
    pub fn validate(&self) -> Result<(), PresolveSettingsError> {
        for (name, v) in [
            ("tol", self.tol),
            ("bound_margin", self.bound_margin),
            ("min_tightening", self.min_tightening),
            ("indicator_gap", self.indicator_gap),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PresolveSettingsError::Negative { name, value: v });
            }
        }
        if self.tol >= 0.1 {
            return Err(PresolveSettingsError::Tol(self.tol));
        }
        Ok(())
    }
}

/// What presolve found and did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PresolveStats {
    /// Binaries fixed (by bounds, propagation, singleton rows, dual fixing or isolation).
    pub fixed_binaries: usize,
    /// Continuous variables fixed (by bounds, singleton rows, dual fixing or isolation).
    pub fixed_continuous: usize,
    /// Of the fixings, those by dual fixing.
    pub dual_fixed: usize,
    /// Of the fixings, those of isolated variables.
    pub removed_isolated: usize,
    /// Binaries removed as unused indicators (value chosen by postsolve; not in the fixings).
    pub free_indicators: usize,
    /// Rows removed (empty, redundant, singleton, duplicate).
    pub removed_rows: usize,
    /// Of the removed rows, those turned into variable bounds.
    pub singleton_rows: usize,
    /// Of the removed rows, duplicates merged into another row.
    pub duplicate_rows: usize,
    /// Redundant sides of two-sided rows dropped (the row stays, one-sided).
    pub dropped_sides: usize,
    /// Continuous bound tightenings (by propagation or singleton rows).
    pub tightened_bounds: usize,
    /// Sweeps over the changed rows.
    pub rounds: usize,
    /// Continuous variables substituted out by aggregation (not counted as fixed).
    pub aggregated: usize,
    /// Of the removed rows, equality rows that defined an aggregated variable whose bounds
    /// they implied.
    pub aggregated_rows: usize,
}

/// A variable of the original problem, as presolve's messages name it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VarRef {
    /// Its name (empty when the problem has none).
    pub name: String,
    /// Its index.
    pub index: usize,
}

impl fmt::Display for VarRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "variable {} ({})", self.name, self.index)
    }
}

/// A row of the original problem, as presolve's messages name it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RowRef {
    /// Its name (empty when the problem has none).
    pub name: String,
    /// Its index.
    pub index: usize,
}

impl fmt::Display for RowRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "row {} ({})", self.name, self.index)
    }
}

/// Why presolve proved a problem infeasible: the first contradiction it met.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Infeasibility {
    /// A variable's given bounds cross.
    #[error("{var} has bounds [{lo}, {hi}]")]
    Bounds {
        /// The variable.
        var: VarRef,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
    /// A binary's given bounds leave neither 0 nor 1.
    #[error("binary {var} has bounds [{lo}, {hi}]")]
    BinaryBounds {
        /// The binary.
        var: VarRef,
        /// Its given lower bound.
        lo: f64,
        /// Its given upper bound.
        hi: f64,
    },
    /// A fixed variable lies outside bounds implied later.
    #[error("{var} fixed at {value} outside [{lo}, {hi}]")]
    FixedOutside {
        /// The variable.
        var: VarRef,
        /// Its fixed value.
        value: f64,
        /// The implied lower bound.
        lo: f64,
        /// The implied upper bound.
        hi: f64,
    },
    /// Implied bounds leave a binary neither 0 nor 1.
    #[error("binary {var} cannot be 0 or 1 (bounds [{lo}, {hi}])")]
    BinaryExcluded {
        /// The binary.
        var: VarRef,
        /// The implied lower bound.
        lo: f64,
        /// The implied upper bound.
        hi: f64,
    },
    /// A variable's bounds cross after an exact tightening (singleton row or given bounds).
    #[error("{var} has crossing bounds [{lo}, {hi}]")]
    CrossingBounds {
        /// The variable.
        var: VarRef,
        /// The tightened lower bound.
        lo: f64,
        /// The tightened upper bound.
        hi: f64,
    },
    /// A variable's propagation bounds cross by more than their margins.
    #[error("{var} has implied bounds [{lo}, {hi}]")]
    ImpliedBounds {
        /// The variable.
        var: VarRef,
        /// The implied lower bound.
        lo: f64,
        /// The implied upper bound.
        hi: f64,
    },
    /// A row's own bounds cross.
    #[error("{row}: bounds [{lo}, {hi}] cross")]
    RowBounds {
        /// The row.
        row: RowRef,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
    /// Every variable of a row is fixed and its constant activity violates it.
    #[error("{row}: constant activity {activity} outside [{lo}, {hi}]")]
    ConstantActivity {
        /// The row.
        row: RowRef,
        /// Its activity.
        activity: f64,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
    /// The least activity of a row over the bounds exceeds its upper bound.
    #[error("{row}: minimum activity {activity} above {hi}")]
    MinActivity {
        /// The row.
        row: RowRef,
        /// The least activity.
        activity: f64,
        /// The row's upper bound.
        hi: f64,
    },
    /// The largest activity of a row over the bounds is below its lower bound.
    #[error("{row}: maximum activity {activity} below {lo}")]
    MaxActivity {
        /// The row.
        row: RowRef,
        /// The largest activity.
        activity: f64,
        /// The row's lower bound.
        lo: f64,
    },
    /// A row leaves one of its binaries neither 0 nor 1.
    #[error("{row}: binary {var} can be neither 0 nor 1")]
    RowExcludesBinary {
        /// The row.
        row: RowRef,
        /// The binary.
        var: VarRef,
    },
    /// A row implies crossing bounds on one of its variables.
    #[error("{row}: {var} has implied bounds [{lo}, {hi}]")]
    RowImpliedBounds {
        /// The row.
        row: RowRef,
        /// The variable.
        var: VarRef,
        /// The implied lower bound.
        lo: f64,
        /// The implied upper bound.
        hi: f64,
    },
    /// Two rows on proportional expressions whose bounds contradict.
    #[error("{row} and {other} are contradicting multiples")]
    ContradictingMultiples {
        /// The first row.
        row: RowRef,
        /// The row merged into it.
        other: RowRef,
    },
}

/// Why [`PresolveSettings::validate`] refused the settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PresolveSettingsError {
    /// A tolerance that is not finite and nonnegative.
    #[error("{name} must be finite and >= 0, got {value}")]
    Negative {
        /// The field (`tol`, `bound_margin`, `min_tightening`, `indicator_gap`).
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// `tol` of 0.1 or more (the value).
    #[error("tol must be below 0.1, got {0}")]
    Tol(f64),
}

/// The outcome of presolve.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // made once per presolve; matched by value
pub enum PresolveOutcome {
    /// The problem has no feasible point.
    Infeasible {
        /// Which row or variable proved it.
        reason: Infeasibility,
    },
    /// The reduced problem and the maps back.
    Reduced(Presolved),
}

/// A reduced problem and what is needed to map its points back to the original problem.
#[derive(Debug, Clone)]
pub struct Presolved {
    /// The reduced problem; kept variables are in their original relative order.
    pub problem: Miqp,
    /// Reduced variable `k` is original variable `kept[k]` (increasing).
    pub kept: Vec<usize>,
    /// Per original variable: `Some(v)` if it was removed with the value `v`.
    pub value: Vec<Option<f64>>,
    /// Reduced row `k` comes from original row `row_kept[k]` (increasing).
    pub row_kept: Vec<usize>,
    /// What was done.
    pub stats: PresolveStats,
    /// Indicator binaries whose value postsolve chooses (in removal order).
    pub indicators: Vec<Indicator>,
    /// Variables substituted out by aggregation, in elimination order (their `value` entry is
    /// a placeholder 0; postsolve evaluates these definitions, last first).
    pub aggregated: Vec<Definition>,
    /// Per original variable: binary.
    orig_binary: Vec<bool>,
}

/// A binary removed by presolve whose value postsolve chooses from the original rows it was in
/// (the value with the smaller violation, 0 on ties). Its `value` entry is 0 (the objective
/// does not depend on it).
#[derive(Debug, Clone)]
pub struct Indicator {
    /// The original variable.
    pub var: usize,
    /// The rows it was in (merged coefficients over the original variables; bounds as
    /// presolve left them: redundant sides dropped, duplicates' bounds intersected).
    pub rows: Vec<Row>,
}

impl Indicator {
    /// Largest violation of the rows, relative to `1 + |bound|`, with the binary at `v`.
    fn violation(&self, x: &[f64], v: f64) -> f64 {
        let mut worst: f64 = 0.0;
        for row in &self.rows {
            let (lo, hi) = (row.lo, row.hi);
            let ax: f64 = row
                .coeffs
                .iter()
                .map(|&(j, a)| a * if j == self.var { v } else { x[j] })
                .sum();
            worst = worst
                .max((lo - ax) / (1.0 + lo.abs()))
                .max((ax - hi) / (1.0 + hi.abs()));
        }
        worst
    }
}

impl Presolved {
    /// The original point for the reduced point `x_reduced` (removed variables at their
    /// values). Entries missing from a too short `x_reduced` are `NaN`.
    pub fn postsolve(&self, x_reduced: &[f64]) -> Vec<f64> {
        let mut k = 0;
        let mut x: Vec<f64> = self
            .value
            .iter()
            .map(|v| match v {
                Some(v) => *v,
                None => {
                    let x = x_reduced.get(k).copied().unwrap_or(f64::NAN);
                    k += 1;
                    x
                }
            })
            .collect();
        for ind in self.indicators.iter().rev() {
            let (v0, v1) = (ind.violation(&x, 0.0), ind.violation(&x, 1.0));
            x[ind.var] = if v1 < v0 { 1.0 } else { 0.0 };
        }
        for d in self.aggregated.iter().rev() {
            x[d.var] = d.c0 + d.terms.iter().map(|&(k, g)| g * x[k]).sum::<f64>();
        }
        x
    }

    /// The reduced point of the original point `x_orig` (the kept entries). Entries missing from
    /// a too short `x_orig` are `NaN`.
    pub fn reduce(&self, x_orig: &[f64]) -> Vec<f64> {
        self.kept
            .iter()
            .map(|&j| x_orig.get(j).copied().unwrap_or(f64::NAN))
            .collect()
    }

    /// Map a binary assignment of the original problem (one value per original binary, in
    /// variable order, as `MiqpSolver::solve` takes it) to one of the reduced problem. `None`
    /// when `hint` has the wrong length or disagrees with a binary fixed by presolve.
    pub fn reduce_hint(&self, hint: &[f64]) -> Option<Vec<f64>> {
        let mut out = Vec::new();
        let mut h = hint.iter();
        let mut is_indicator = vec![false; self.value.len()];
        for ind in &self.indicators {
            is_indicator[ind.var] = true;
        }
        for (j, v) in self.value.iter().enumerate() {
            if !self.orig_binary[j] {
                continue;
            }
            let x = *h.next()?;
            if is_indicator[j] {
                continue;
            }
            match v {
                Some(fv) if (x - fv).abs() > 0.5 => return None,
                Some(_) => {}
                None => out.push(x),
            }
        }
        if h.next().is_some() {
            return None;
        }
        Some(out)
    }
}

/// Presolve `p`. Invalid problems (see `Miqp::validate`) and settings are errors; a problem
/// proved infeasible is an outcome.
pub fn presolve(p: &Miqp, s: &PresolveSettings) -> Result<PresolveOutcome, MiqpError> {
    s.validate()
        .map_err(|e| MiqpError::Settings(MiqpSettingsError::Presolve(e)))?;
    p.validate()?;
    presolve_validated(p, s, true)
}

/// `presolve` of a problem already validated; without `names` the reduced problem's variables
/// and rows have empty names (the branch-and-bound does not read them).
pub(crate) fn presolve_validated(
    p: &Miqp,
    s: &PresolveSettings,
    names: bool,
) -> Result<PresolveOutcome, MiqpError> {
    s.validate()
        .map_err(|e| MiqpError::Settings(MiqpSettingsError::Presolve(e)))?;
    let ag = s.aggregate.as_ref().and_then(|a| aggregate(p, a));
    let Some(ag) = ag else {
        let mut w = Work::new(p, s);
        return match w.run() {
            Err(reason) => Ok(PresolveOutcome::Infeasible { reason }),
            Ok(()) => Ok(PresolveOutcome::Reduced(w.build(names))),
        };
    };
    let mut w = Work::new(&ag.problem, s);
    w.row_index = ag.row_map.clone();
    match w.run() {
        Err(reason) => Ok(PresolveOutcome::Infeasible { reason }),
        Ok(()) => {
            let mut pre = w.build(names);
            for r in pre.row_kept.iter_mut() {
                *r = ag.row_map[*r];
            }
            let k = ag.defs.len();
            pre.stats.fixed_continuous = pre.stats.fixed_continuous.saturating_sub(k);
            pre.stats.aggregated = k;
            pre.stats.aggregated_rows = ag.dropped_rows;
            pre.stats.removed_rows += ag.dropped_rows;
            pre.aggregated = ag.defs;
            Ok(PresolveOutcome::Reduced(pre))
        }
    }
}

/// Presolve state: rows and columns in compressed form, two sets of bounds.
struct Work<'a> {
    p: &'a Miqp,
    s: &'a PresolveSettings,
    n: usize,
    binary: Vec<bool>,
    /// Explicit bounds (written into the reduced problem).
    lb: Vec<f64>,
    ub: Vec<f64>,
    /// Propagation bounds (inside the explicit ones).
    plb: Vec<f64>,
    pub_: Vec<f64>,
    fixed: Vec<Option<f64>>,
    /// Rows, coefficients merged.
    rows: Csr,
    rlo: Vec<f64>,
    rhi: Vec<f64>,
    alive: Vec<bool>,
    /// Columns: `cols.row(j)` holds the rows of variable `j` and its coefficients.
    cols: Csr,
    /// Diagonal of `P` and the off-diagonal neighbours `(k, P_jk)` of each variable.
    diag: Vec<f64>,
    qstart: Vec<usize>,
    qnbr: Vec<(usize, f64)>,
    queue: Vec<usize>,
    inq: Vec<bool>,
    indicators: Vec<Indicator>,
    /// Activity over the explicit bounds of the free variables and the constant of the fixed
    /// ones, per row, at its last processing.
    ract: Vec<Act>,
    rcst: Vec<f64>,
    /// Variables whose rows or separable cost changed since dual fixing and binary choice
    /// last looked at them.
    recheck: Vec<bool>,
    stats: PresolveStats,
    /// Original index of each row of `p` (`p` may be the aggregated problem).
    row_index: Vec<usize>,
}

impl<'a> Work<'a> {
    fn new(p: &'a Miqp, s: &'a PresolveSettings) -> Self {
        let n = p.n();
        let m = p.m();
        let binary: Vec<bool> = p.vars.iter().map(|v| v.binary).collect();
        let (lb, ub) = p.var_bounds();
        // rows, merged
        let nnz: usize = p.rows.iter().map(|r| r.coeffs.len()).sum();
        let mut rows = Csr::default();
        rows.idx.reserve(nnz);
        rows.val.reserve(nnz);
        rows.clear();
        let mut tmp: Vec<(usize, f64)> = Vec::new();
        for row in &p.rows {
            let sorted = row.coeffs.windows(2).all(|w| w[0].0 < w[1].0);
            let c: &[(usize, f64)] = if sorted {
                &row.coeffs
            } else {
                super::merge_coeffs(&row.coeffs, &mut tmp);
                &tmp
            };
            for &(j, v) in c {
                if v != 0.0 {
                    rows.push(j, v);
                }
            }
            rows.end_row();
        }
        // columns (the rows of each variable, increasing, with the coefficient)
        let mut cols = Csr {
            ptr: vec![0usize; n + 1],
            idx: vec![0usize; rows.nnz()],
            val: vec![0.0; rows.nnz()],
        };
        for &j in &rows.idx {
            cols.ptr[j + 1] += 1;
        }
        for j in 0..n {
            cols.ptr[j + 1] += cols.ptr[j];
        }
        let mut fill = cols.ptr.clone();
        for r in 0..m {
            let (idx, val) = rows.row(r);
            for (&j, &v) in idx.iter().zip(val) {
                cols.idx[fill[j]] = r;
                cols.val[fill[j]] = v;
                fill[j] += 1;
            }
        }
        // quadratic adjacency
        let mut diag = vec![0.0; n];
        let mut qcount = vec![0usize; n + 1];
        for (&(i, j), &v) in &p.quad {
            if v == 0.0 {
                continue;
            }
            if i == j {
                diag[i] += v;
            } else {
                qcount[i + 1] += 1;
                qcount[j + 1] += 1;
            }
        }
        for j in 0..n {
            qcount[j + 1] += qcount[j];
        }
        let qstart = qcount.clone();
        let mut qfill = qcount;
        let mut qnbr = vec![(0usize, 0.0); qstart[n]];
        for (&(i, j), &v) in &p.quad {
            if v != 0.0 && i != j {
                qnbr[qfill[i]] = (j, v);
                qfill[i] += 1;
                qnbr[qfill[j]] = (i, v);
                qfill[j] += 1;
            }
        }
        Work {
            p,
            s,
            n,
            binary,
            plb: lb.clone(),
            pub_: ub.clone(),
            lb,
            ub,
            fixed: vec![None; n],
            rows,
            rlo: p.rows.iter().map(|r| r.lo).collect(),
            rhi: p.rows.iter().map(|r| r.hi).collect(),
            alive: vec![true; m],
            cols,
            diag,
            qstart,
            qnbr,
            queue: (0..m).collect(),
            inq: vec![true; m],
            indicators: Vec::new(),
            ract: vec![Act::default(); m],
            rcst: vec![0.0; m],
            recheck: vec![true; n],
            stats: PresolveStats::default(),
            row_index: (0..m).collect(),
        }
    }

    fn var_name(&self, j: usize) -> VarRef {
        VarRef {
            name: self.p.vars[j].name.clone(),
            index: j,
        }
    }

    fn row_name(&self, r: usize) -> RowRef {
        RowRef {
            name: self.p.rows[r].name.clone(),
            index: self.row_index[r],
        }
    }

    fn touch(&mut self, j: usize) {
        for k in self.cols.ptr[j]..self.cols.ptr[j + 1] {
            let r = self.cols.idx[k];
            if self.alive[r] && !self.inq[r] {
                self.inq[r] = true;
                self.queue.push(r);
            }
        }
    }

    fn fix(&mut self, j: usize, v: f64) {
        if self.fixed[j].is_some() {
            return;
        }
        self.fixed[j] = Some(v);
        for k in self.qstart[j]..self.qstart[j + 1] {
            self.recheck[self.qnbr[k].0] = true;
        }
        self.lb[j] = v;
        self.ub[j] = v;
        self.plb[j] = v;
        self.pub_[j] = v;
        if self.binary[j] {
            self.stats.fixed_binaries += 1;
        } else {
            self.stats.fixed_continuous += 1;
        }
        self.touch(j);
    }

    /// Intersect the explicit (and propagation) bounds of `j` with `[nl, nu]` (exact: from the
    /// variable's own bounds or a singleton row); `slack` is the tolerance in `x_j` units.
    fn set_bounds(&mut self, j: usize, nl: f64, nu: f64, slack: f64) -> Result<(), Infeasibility> {
        if self.fixed[j].is_some() {
            let v = self.lb[j];
            if v < nl - slack || v > nu + slack {
                return Err(Infeasibility::FixedOutside {
                    var: self.var_name(j),
                    value: v,
                    lo: nl,
                    hi: nu,
                });
            }
            return Ok(());
        }
        if self.binary[j] {
            let can0 = nl <= slack && nu >= -slack && self.lb[j] <= 0.0;
            let can1 = nl <= 1.0 + slack && nu >= 1.0 - slack && self.ub[j] >= 1.0;
            match (can0, can1) {
                (true, true) => {}
                (true, false) => self.fix(j, 0.0),
                (false, true) => self.fix(j, 1.0),
                (false, false) => {
                    return Err(Infeasibility::BinaryExcluded {
                        var: self.var_name(j),
                        lo: nl,
                        hi: nu,
                    })
                }
            }
            return Ok(());
        }
        let (ol, ou) = (self.lb[j], self.ub[j]);
        let l = ol.max(nl);
        let u = ou.min(nu);
        let scale = 1.0 + finite_max(l, u);
        if l > u {
            if l - u > slack.max(self.s.tol * scale) {
                return Err(Infeasibility::CrossingBounds {
                    var: self.var_name(j),
                    lo: l,
                    hi: u,
                });
            }
            self.fix(j, 0.5 * l + 0.5 * u);
            return Ok(());
        }
        if u - l <= self.s.tol * scale {
            self.fix(j, if l == u { l } else { 0.5 * l + 0.5 * u });
            return Ok(());
        }
        if l != ol || u != ou {
            self.lb[j] = l;
            self.ub[j] = u;
            self.stats.tightened_bounds += 1;
            self.plb[j] = self.plb[j].max(l);
            self.pub_[j] = self.pub_[j].min(u);
            if self.plb[j] > self.pub_[j] {
                // the propagation bounds carry margins: crossing by more than them is real
                let (a, b) = (self.plb[j], self.pub_[j]);
                if a - b > slack.max(self.s.tol * scale) {
                    return Err(Infeasibility::ImpliedBounds {
                        var: self.var_name(j),
                        lo: a,
                        hi: b,
                    });
                }
                self.plb[j] = l;
                self.pub_[j] = u;
            }
            self.touch(j);
        }
        Ok(())
    }

    /// Initial fixings from the variable bounds.
    fn init_bounds(&mut self) -> Result<(), Infeasibility> {
        for j in 0..self.n {
            let (l, u) = (self.lb[j], self.ub[j]);
            if self.binary[j] {
                let tol = self.s.tol;
                let l = if l > tol { 1.0 } else { 0.0 };
                let u = if u < 1.0 - tol { 0.0 } else { 1.0 };
                if l > u {
                    return Err(Infeasibility::BinaryBounds {
                        var: self.var_name(j),
                        lo: self.p.vars[j].lb,
                        hi: self.p.vars[j].ub,
                    });
                }
                self.lb[j] = l;
                self.ub[j] = u;
                self.plb[j] = l;
                self.pub_[j] = u;
                if l == u {
                    self.fix(j, l);
                }
            } else {
                let scale = 1.0 + finite_max(l, u);
                if l > u + self.s.tol * scale {
                    return Err(Infeasibility::Bounds {
                        var: self.var_name(j),
                        lo: l,
                        hi: u,
                    });
                }
                if u - l <= self.s.tol * scale {
                    self.fix(j, if l == u { l } else { 0.5 * l + 0.5 * u });
                }
            }
        }
        Ok(())
    }

    fn run(&mut self) -> Result<(), Infeasibility> {
        self.init_bounds()?;
        let mut dual_passes = 0;
        let mut duplicates_done = !self.s.duplicate_rows;
        loop {
            if self.queue.is_empty() {
                // at a fixpoint of propagation: merge duplicates (once), then dual fixing
                if !duplicates_done {
                    duplicates_done = true;
                    self.merge_duplicates()?;
                }
                if self.queue.is_empty() && dual_passes < self.s.max_rounds {
                    dual_passes += 1;
                    let check = std::mem::replace(&mut self.recheck, vec![false; self.n]);
                    if self.s.dual_fixing {
                        self.dual_fix(&check);
                    }
                    if self.queue.is_empty() && self.s.binary_choice {
                        self.binary_choice(&check);
                    } else {
                        // binary choice still has to look at these
                        for (r, c) in self.recheck.iter_mut().zip(&check) {
                            *r |= *c;
                        }
                    }
                }
                if self.queue.is_empty() {
                    break;
                }
            }
            if self.stats.rounds >= self.s.max_rounds {
                break;
            }
            self.stats.rounds += 1;
            let mut batch = std::mem::take(&mut self.queue);
            if !batch.is_sorted() {
                batch.sort_unstable();
            }
            // a row stays marked until processed: changes before then are seen this sweep
            for &r in &batch {
                self.inq[r] = false;
                if self.alive[r] {
                    self.process_row(r, true)?;
                }
            }
            batch.clear();
            if self.queue.is_empty() {
                // reuse the allocation
                std::mem::swap(&mut self.queue, &mut batch);
            }
        }
        // rows changed after their last sweep (rounds exhausted): check them with the final
        // fixings (no new bounds); every other live row is up to date
        let pending = std::mem::take(&mut self.queue);
        for &r in &pending {
            self.inq[r] = false;
            if self.alive[r] {
                self.process_row(r, false)?;
            }
        }
        if self.s.remove_isolated {
            self.remove_isolated();
        }
        Ok(())
    }

    /// Check a row against the current bounds; drop redundant sides; with `reduce`, also turn
    /// a singleton into a bound and propagate bounds.
    fn process_row(&mut self, r: usize, reduce: bool) -> Result<(), Infeasibility> {
        let (st, en) = (self.rows.ptr[r], self.rows.ptr[r + 1]);
        let mut cst = 0.0;
        let mut nfree = 0usize;
        let mut last = (0usize, 0.0);
        let mut pa = Act::default();
        let mut ea = Act::default();
        // with implied bounds written, the explicit and propagation bounds are the same
        let same_bounds = self.s.write_implied_bounds;
        for k in st..en {
            let (j, a) = (self.rows.idx[k], self.rows.val[k]);
            if let Some(v) = self.fixed[j] {
                cst += a * v;
                continue;
            }
            nfree += 1;
            last = (j, a);
            pa.add(a, self.plb[j], self.pub_[j]);
            if !same_bounds {
                ea.add(a, self.lb[j], self.ub[j]);
            }
        }
        if same_bounds {
            ea = pa;
        }
        self.ract[r] = ea;
        self.rcst[r] = cst;
        let lo = self.rlo[r] - cst;
        let hi = self.rhi[r] - cst;
        let bscale = |b: f64| if b.is_finite() { b.abs() } else { 0.0 };
        let scale = 1.0 + bscale(self.rlo[r]).max(bscale(self.rhi[r])).max(cst.abs());
        let tol = self.s.tol * scale;
        if self.rlo[r] > self.rhi[r] + tol {
            return Err(Infeasibility::RowBounds {
                row: self.row_name(r),
                lo: self.rlo[r],
                hi: self.rhi[r],
            });
        }
        if nfree == 0 {
            if lo > tol || hi < -tol {
                return Err(Infeasibility::ConstantActivity {
                    row: self.row_name(r),
                    activity: cst,
                    lo: self.rlo[r],
                    hi: self.rhi[r],
                });
            }
            self.kill(r);
            return Ok(());
        }
        // infeasibility over the propagation bounds
        let ptol = tol + self.s.tol * pa.mag;
        if pa.min_exceeds(hi, ptol) {
            return Err(Infeasibility::MinActivity {
                row: self.row_name(r),
                activity: pa.min + cst,
                hi: self.rhi[r],
            });
        }
        if pa.max_below(lo, ptol) {
            return Err(Infeasibility::MaxActivity {
                row: self.row_name(r),
                activity: pa.max + cst,
                lo: self.rlo[r],
            });
        }
        // redundant sides over the explicit bounds
        let drop_lo = lo > -INF && ea.min_inf == 0 && ea.min >= lo - tol;
        let drop_hi = hi < INF && ea.max_inf == 0 && ea.max <= hi + tol;
        let lo_open = lo == -INF || drop_lo;
        let hi_open = hi == INF || drop_hi;
        if lo_open && hi_open {
            self.kill(r);
            return Ok(());
        }
        if drop_lo || drop_hi {
            self.stats.dropped_sides += 1;
            if drop_lo {
                self.rlo[r] = -INF;
            }
            if drop_hi {
                self.rhi[r] = INF;
            }
        }
        if !reduce {
            return Ok(());
        }
        self.mark_row(r);
        let lo = self.rlo[r] - cst;
        let hi = self.rhi[r] - cst;
        if nfree == 1 {
            let (j, a) = last;
            let (nl, nu) = if a > 0.0 {
                (lo / a, hi / a)
            } else {
                (hi / a, lo / a)
            };
            let nl = if nl.is_nan() { -INF } else { nl };
            let nu = if nu.is_nan() { INF } else { nu };
            if nl == INF || nu == -INF {
                // the bound overflows (a tiny coefficient): no finite value can carry it, so
                // the row stays for the branch-and-bound to judge
                return Ok(());
            }
            self.kill(r);
            self.stats.singleton_rows += 1;
            return self.set_bounds(j, nl, nu, tol / a.abs());
        }
        self.propagate_row(r, st, en, lo, hi, &pa, tol)
    }

    fn kill(&mut self, r: usize) {
        if self.alive[r] {
            self.alive[r] = false;
            self.stats.removed_rows += 1;
            self.mark_row(r);
        }
    }

    fn mark_row(&mut self, r: usize) {
        for k in self.rows.ptr[r]..self.rows.ptr[r + 1] {
            self.recheck[self.rows.idx[k]] = true;
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn propagate_row(
        &mut self,
        r: usize,
        st: usize,
        en: usize,
        lo: f64,
        hi: f64,
        pa: &Act,
        tol: f64,
    ) -> Result<(), Infeasibility> {
        let (use_lo, use_hi) = pa.usable_sides(lo, hi);
        if !use_hi && !use_lo {
            return Ok(());
        }
        // quick exit: no term's range exceeds the slack of either side
        let slack_hi = if use_hi && pa.min_inf == 0 {
            hi - pa.min
        } else if use_hi {
            -INF
        } else {
            INF
        };
        let slack_lo = if use_lo && pa.max_inf == 0 {
            pa.max - lo
        } else if use_lo {
            -INF
        } else {
            INF
        };
        let slack = slack_hi.min(slack_lo);
        let rtol = tol + self.s.tol * pa.mag;
        for k in st..en {
            let (j, a) = (self.rows.idx[k], self.rows.val[k]);
            if self.fixed[j].is_some() {
                continue;
            }
            let (l, u) = (self.plb[j], self.pub_[j]);
            let (lo_c, hi_c) = term(a, l, u);
            if hi_c - lo_c <= slack {
                continue;
            }
            let (nl, nu) = pa.implied_bounds(a, (lo_c, hi_c), (lo, hi), (use_lo, use_hi));
            let xtol = rtol / a.abs();
            if self.binary[j] {
                match binary_implication(nl, nu, xtol.max(self.s.tol)) {
                    BinaryImplication::Neither => {
                        return Err(Infeasibility::RowExcludesBinary {
                            row: self.row_name(r),
                            var: self.var_name(j),
                        })
                    }
                    BinaryImplication::Zero => self.fix(j, 0.0),
                    BinaryImplication::One => self.fix(j, 1.0),
                    BinaryImplication::Free => {}
                }
                continue;
            }
            let margin = |b: f64| xtol + self.s.bound_margin * (1.0 + b.abs());
            let range = u - l;
            let thr = |b: f64| {
                if range.is_finite() {
                    self.s.min_tightening * range
                } else {
                    self.s.min_tightening * (1.0 + b.abs())
                }
            };
            let mut changed = false;
            let mut newl = l;
            let mut newu = u;
            if nl.is_finite() {
                let c = nl - margin(nl);
                if c > l + thr(l) || (l == -INF && c > -INF) {
                    newl = c;
                    changed = true;
                }
            }
            if nu.is_finite() {
                let c = nu + margin(nu);
                if c < u - thr(u) || (u == INF && c < INF) {
                    newu = c;
                    changed = true;
                }
            }
            if !changed {
                continue;
            }
            if newl > newu {
                return Err(Infeasibility::RowImpliedBounds {
                    row: self.row_name(r),
                    var: self.var_name(j),
                    lo: nl,
                    hi: nu,
                });
            }
            self.plb[j] = newl;
            self.pub_[j] = newu;
            self.stats.tightened_bounds += 1;
            if self.s.write_implied_bounds {
                self.lb[j] = self.lb[j].max(newl);
                self.ub[j] = self.ub[j].min(newu);
            }
            self.touch(j);
        }
        Ok(())
    }

    /// Objective gradient part of a free variable from the fixed ones: `q_j + sum P_jk v_k`;
    /// `None` when `j` has an off-diagonal `P` entry to a free variable.
    fn separable_q(&self, j: usize) -> Option<f64> {
        let mut q = self.p.q[j];
        for &(k, v) in &self.qnbr[self.qstart[j]..self.qstart[j + 1]] {
            match self.fixed[k] {
                Some(x) => q += v * x,
                None => return None,
            }
        }
        Some(q)
    }

    /// Dual fixing over the live rows; returns the number of fixings.
    fn dual_fix(&mut self, check: &[bool]) -> usize {
        let mut count = 0;
        for j in 0..self.n {
            if self.fixed[j].is_some() || !(check[j] || self.recheck[j]) {
                continue;
            }
            let Some(q) = self.separable_q(j) else {
                continue;
            };
            let (mut down, mut up) = (false, false);
            for k in self.cols.ptr[j]..self.cols.ptr[j + 1] {
                let r = self.cols.idx[k];
                if !self.alive[r] {
                    continue;
                }
                let a = self.coef(r, j);
                let (has_lo, has_hi) = (self.rlo[r] > -INF, self.rhi[r] < INF);
                if (a > 0.0 && has_hi) || (a < 0.0 && has_lo) {
                    up = true;
                }
                if (a > 0.0 && has_lo) || (a < 0.0 && has_hi) {
                    down = true;
                }
                if up && down {
                    break;
                }
            }
            if up && down {
                continue;
            }
            let d = self.diag[j];
            if d < 0.0 {
                continue;
            }
            let (l, u) = (self.lb[j], self.ub[j]);
            let v = if self.binary[j] {
                let f1 = 0.5 * d + q;
                if !down && f1 >= 0.0 {
                    Some(0.0)
                } else if !up && f1 <= 0.0 {
                    Some(1.0)
                } else {
                    None
                }
            } else if !down && l > -INF && d * l + q >= 0.0 {
                Some(l)
            } else if !up && u < INF && d * u + q <= 0.0 {
                Some(u)
            } else {
                None
            };
            if let Some(v) = v {
                self.fix(j, v);
                self.stats.dual_fixed += 1;
                count += 1;
            }
        }
        count
    }

    /// Binary choice (see `PresolveSettings::binary_choice`); returns the number of binaries
    /// fixed or removed.
    fn binary_choice(&mut self, check: &[bool]) -> usize {
        let mut count = 0;
        let mut rows = Vec::new();
        for b in 0..self.n {
            if !self.binary[b] || self.fixed[b].is_some() || !(check[b] || self.recheck[b]) {
                continue;
            }
            let Some(q) = self.separable_q(b) else {
                continue;
            };
            let d = self.diag[b];
            if d < 0.0 {
                continue;
            }
            rows.clear();
            rows.extend(
                self.cols.idx[self.cols.ptr[b]..self.cols.ptr[b + 1]]
                    .iter()
                    .copied()
                    .filter(|&r| self.alive[r]),
            );
            if rows.is_empty() {
                continue;
            }
            let delta = 0.5 * d + q; // f(1) - f(0)
            let cands: &[f64] = if delta > 0.0 {
                &[0.0]
            } else if delta < 0.0 {
                &[1.0]
            } else {
                &[0.0, 1.0]
            };
            if let Some(&v) = cands
                .iter()
                .find(|&&v| rows.iter().all(|&r| self.redundant_with(r, b, v)))
            {
                self.fix(b, v);
                self.stats.dual_fixed += 1;
                count += 1;
                continue;
            }
            let neutral = delta.abs() <= 1e-12 * (1.0 + q.abs() + d.abs());
            if neutral && self.covers(b, &rows) {
                let stored = rows
                    .iter()
                    .map(|&r| {
                        let (st, en) = (self.rows.ptr[r], self.rows.ptr[r + 1]);
                        Row {
                            name: self.p.rows[r].name.clone(),
                            coeffs: (st..en)
                                .map(|k| (self.rows.idx[k], self.rows.val[k]))
                                .collect(),
                            lo: self.rlo[r],
                            hi: self.rhi[r],
                        }
                    })
                    .collect();
                self.indicators.push(Indicator {
                    var: b,
                    rows: stored,
                });
                for &r in &rows {
                    self.kill(r);
                }
                self.fixed[b] = Some(0.0);
                self.lb[b] = 0.0;
                self.ub[b] = 0.0;
                self.plb[b] = 0.0;
                self.pub_[b] = 0.0;
                self.stats.free_indicators += 1;
                count += 1;
            }
        }
        count
    }

    /// Row `r` is redundant over the explicit bounds of its other free variables with the
    /// binary `b` at `v`.
    ///
    /// Uses the activity cached at the row's last processing: variables fixed and bounds
    /// tightened since then only narrow the true range, so the test stays on the safe side.
    fn redundant_with(&self, r: usize, b: usize, v: f64) -> bool {
        let a = self.coef(r, b);
        let mut ea = self.ract[r];
        let (lo_c, hi_c) = term(a, 0.0, 1.0);
        ea.min -= lo_c;
        ea.max -= hi_c;
        let cst = self.rcst[r] + a * v;
        let (lo, hi) = (self.rlo[r] - cst, self.rhi[r] - cst);
        let tol = self.s.tol * (1.0 + finite_max(self.rlo[r], self.rhi[r]).max(cst.abs()) + ea.mag);
        let lo_ok = lo == -INF || (ea.min_inf == 0 && ea.min >= lo - tol);
        let hi_ok = hi == INF || (ea.max_inf == 0 && ea.max <= hi + tol);
        lo_ok && hi_ok
    }

    /// The rows of binary `b` are all on one expression `y` of other free variables (up to
    /// scale), and the `y` intervals they allow with `b = 0` and `b = 1` cover the range of `y`
    /// over the explicit bounds (up to `tol` and `indicator_gap`).
    fn covers(&self, b: usize, rows: &[usize]) -> bool {
        let free = |r: usize| {
            (self.rows.ptr[r]..self.rows.ptr[r + 1])
                .filter(move |&k| self.rows.idx[k] != b && self.fixed[self.rows.idx[k]].is_none())
        };
        let r0 = rows[0];
        let Some(k0) = free(r0).next() else {
            return false;
        };
        let f0 = self.rows.val[k0];
        // the factors f: free part of r = f * free part of r0
        let mut factors = Vec::with_capacity(rows.len());
        factors.push(1.0);
        for &r in &rows[1..] {
            let mut a = free(r0);
            let mut c = free(r);
            let mut f = 0.0;
            loop {
                match (a.next(), c.next()) {
                    (None, None) => break,
                    (Some(x), Some(y)) => {
                        if self.rows.idx[x] != self.rows.idx[y] {
                            return false;
                        }
                        let t = self.rows.val[y] / self.rows.val[x];
                        if f == 0.0 {
                            f = t;
                        } else if (t - f).abs() > 1e-12 * f.abs() {
                            return false;
                        }
                    }
                    _ => return false,
                }
            }
            factors.push(f);
        }
        // range of y = (free part of r0) / f0
        let mut ea = Act::default();
        for k in free(r0) {
            ea.add(
                self.rows.val[k] / f0,
                self.lb[self.rows.idx[k]],
                self.ub[self.rows.idx[k]],
            );
        }
        let ymin = if ea.min_inf == 0 { ea.min } else { -INF };
        let ymax = if ea.max_inf == 0 { ea.max } else { INF };
        let mut iv = [(-INF, INF); 2];
        let mut gap = INF;
        for (&r, &f) in rows.iter().zip(&factors) {
            // row r: lo <= (f f0) y + beta b + cst <= hi
            let g = f * f0;
            let beta = self.coef(r, b);
            let cst = self.row_constant(r);
            let scale = 1.0 + finite_max(self.rlo[r], self.rhi[r]).max(cst.abs());
            gap = gap.min((self.s.tol * scale + self.s.indicator_gap) / g.abs());
            for v in 0..2 {
                let lo = self.rlo[r] - cst - beta * v as f64;
                let hi = self.rhi[r] - cst - beta * v as f64;
                let (l, u) = if g > 0.0 {
                    (lo / g, hi / g)
                } else {
                    (hi / g, lo / g)
                };
                let l = if l.is_nan() { -INF } else { l };
                let u = if u.is_nan() { INF } else { u };
                iv[v].0 = iv[v].0.max(l);
                iv[v].1 = iv[v].1.min(u);
            }
        }
        // walk the nonempty pieces in order of their lower ends
        let mut pieces: Vec<(f64, f64)> = iv.iter().copied().filter(|p| p.0 <= p.1 + gap).collect();
        pieces.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut cur = ymin;
        for (l, u) in pieces {
            if l > cur + gap {
                return false;
            }
            cur = cur.max(u);
        }
        cur >= ymax - gap
    }

    /// The merged coefficient of `j` in row `r` (rows are sorted by index).
    fn coef(&self, r: usize, j: usize) -> f64 {
        let (st, en) = (self.rows.ptr[r], self.rows.ptr[r + 1]);
        match self.rows.idx[st..en].binary_search(&j) {
            Ok(k) => self.rows.val[st + k],
            Err(_) => 0.0,
        }
    }

    /// Remove free variables in no live row and without off-diagonal `P` entries to free
    /// variables, at their separable optimum.
    fn remove_isolated(&mut self) {
        for j in 0..self.n {
            if self.fixed[j].is_some() {
                continue;
            }
            let in_row = self.cols.idx[self.cols.ptr[j]..self.cols.ptr[j + 1]]
                .iter()
                .any(|&r| self.alive[r]);
            if in_row {
                continue;
            }
            let Some(q) = self.separable_q(j) else {
                continue;
            };
            let d = self.diag[j];
            let (l, u) = (self.lb[j], self.ub[j]);
            let v = if self.binary[j] {
                Some(if 0.5 * d + q < 0.0 { 1.0 } else { 0.0 })
            } else if d > 0.0 {
                Some((-q / d).clamp(l, u))
            } else if d == 0.0 {
                if q > 0.0 {
                    l.is_finite().then_some(l)
                } else if q < 0.0 {
                    u.is_finite().then_some(u)
                } else {
                    Some(0.0f64.clamp(l, u))
                }
            } else {
                None
            };
            if let Some(v) = v {
                self.fix(j, v);
                self.stats.removed_isolated += 1;
            }
        }
        // fixing isolated variables touches no live row
        self.queue.clear();
    }

    /// The free part of row `r`: its first free coefficient and a hash of the support and
    /// the coefficients divided by the first one.
    fn row_pattern(&self, r: usize) -> (f64, u64) {
        let mut first = 0.0;
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for k in self.rows.ptr[r]..self.rows.ptr[r + 1] {
            let (j, a) = (self.rows.idx[k], self.rows.val[k]);
            if self.fixed[j].is_some() {
                continue;
            }
            if first == 0.0 {
                first = a;
            }
            for w in [j as u64, (a / first).to_bits()] {
                h = (h ^ w).wrapping_mul(0x0000_0100_0000_01b3);
                h ^= h >> 29;
            }
        }
        (first, h)
    }

    /// Rows `r` and `r0` have the same free support and coefficients proportional with the
    /// factors `f` and `f0` (their first free coefficients).
    fn same_pattern(&self, r0: usize, f0: f64, r: usize, f: f64) -> bool {
        let free = |r: usize| {
            (self.rows.ptr[r]..self.rows.ptr[r + 1])
                .filter(|&k| self.fixed[self.rows.idx[k]].is_none())
        };
        let mut a = free(r0);
        let mut b = free(r);
        loop {
            match (a.next(), b.next()) {
                (None, None) => return true,
                (Some(x), Some(y)) => {
                    if self.rows.idx[x] != self.rows.idx[y]
                        || (self.rows.val[x] / f0).to_bits() != (self.rows.val[y] / f).to_bits()
                    {
                        return false;
                    }
                }
                _ => return false,
            }
        }
    }

    /// Merge live rows with the same free support and proportional coefficients into the
    /// first of them (with the intersected bounds).
    fn merge_duplicates(&mut self) -> Result<(), Infeasibility> {
        let m = self.alive.len();
        let mut pats: Vec<(u64, usize, f64)> = Vec::with_capacity(m);
        for r in 0..m {
            if self.alive[r] {
                let (f, h) = self.row_pattern(r);
                if f != 0.0 {
                    pats.push((h, r, f));
                }
            }
        }
        pats.sort_unstable_by(|x, y| x.0.cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut g = 0;
        while g < pats.len() {
            let mut e = g + 1;
            while e < pats.len() && pats[e].0 == pats[g].0 {
                e += 1;
            }
            for i in g + 1..e {
                let (_, r, f) = pats[i];
                for i0 in g..i {
                    let (_, r0, f0) = pats[i0];
                    if self.alive[r0] && self.same_pattern(r0, f0, r, f) {
                        self.merge_rows(r0, f0, r, f)?;
                        break;
                    }
                }
            }
            g = e;
        }
        Ok(())
    }

    /// Merge row `r` (free part `f / f0` times that of `r0`) into `r0`.
    fn merge_rows(&mut self, r0: usize, f0: f64, r: usize, f: f64) -> Result<(), Infeasibility> {
        let cst0 = self.row_constant(r0);
        let cst = self.row_constant(r);
        let t = f / f0;
        let (lo, hi) = (self.rlo[r] - cst, self.rhi[r] - cst);
        // the free activity y0 of r0 satisfies lo <= t y0 <= hi
        let (l0, h0) = if t > 0.0 {
            (lo / t, hi / t)
        } else {
            (hi / t, lo / t)
        };
        let nl = (self.rlo[r0] - cst0).max(l0);
        let nh = (self.rhi[r0] - cst0).min(h0);
        let scale = 1.0 + finite_max(nl, nh);
        if nl > nh + self.s.tol * scale {
            return Err(Infeasibility::ContradictingMultiples {
                row: self.row_name(r0),
                other: self.row_name(r),
            });
        }
        let (nl, nh) = if nl > nh {
            let mid = 0.5 * (nl + nh);
            (mid, mid)
        } else {
            (nl, nh)
        };
        self.rlo[r0] = nl + cst0;
        self.rhi[r0] = nh + cst0;
        self.kill(r);
        if !self.inq[r0] {
            self.inq[r0] = true;
            self.queue.push(r0);
        }
        self.stats.duplicate_rows += 1;
        Ok(())
    }

    fn row_constant(&self, r: usize) -> f64 {
        let mut cst = 0.0;
        for k in self.rows.ptr[r]..self.rows.ptr[r + 1] {
            if let Some(v) = self.fixed[self.rows.idx[k]] {
                cst += self.rows.val[k] * v;
            }
        }
        cst
    }

    fn build(self, names: bool) -> Presolved {
        let p = self.p;
        let name = |s: &String| if names { s.clone() } else { String::new() };
        let n = self.n;
        let mut kept = Vec::new();
        let mut new_index = vec![usize::MAX; n];
        for j in 0..n {
            if self.fixed[j].is_none() {
                new_index[j] = kept.len();
                kept.push(j);
            }
        }
        let mut out = Miqp::new(name(&p.name));
        out.vars = kept
            .iter()
            .map(|&j| Variable {
                name: name(&p.vars[j].name),
                lb: self.lb[j],
                ub: self.ub[j],
                binary: self.binary[j],
            })
            .collect();
        out.q = kept.iter().map(|&j| p.q[j]).collect();
        let mut c = p.c;
        for j in 0..n {
            if let Some(v) = self.fixed[j] {
                c += p.q[j] * v;
            }
        }
        let mut quad = Vec::with_capacity(p.quad.len());
        for (&(i, j), &v) in &p.quad {
            if v == 0.0 {
                continue;
            }
            match (self.fixed[i], self.fixed[j]) {
                (Some(a), Some(b)) => {
                    c += if i == j { 0.5 * v * a * a } else { v * a * b };
                }
                (Some(a), None) => out.q[new_index[j]] += v * a,
                (None, Some(b)) => out.q[new_index[i]] += v * b,
                // new indices are increasing: the keys stay sorted and distinct
                (None, None) => quad.push(((new_index[i], new_index[j]), v)),
            }
        }
        out.quad = quad.into_iter().collect::<BTreeMap<_, _>>();
        out.c = c;
        let mut row_kept = Vec::new();
        for r in 0..self.alive.len() {
            if !self.alive[r] {
                continue;
            }
            let mut cst = 0.0;
            let mut coeffs = Vec::with_capacity(self.rows.ptr[r + 1] - self.rows.ptr[r]);
            for k in self.rows.ptr[r]..self.rows.ptr[r + 1] {
                let (j, a) = (self.rows.idx[k], self.rows.val[k]);
                match self.fixed[j] {
                    Some(v) => cst += a * v,
                    None => coeffs.push((new_index[j], a)),
                }
            }
            out.rows.push(Row {
                name: name(&p.rows[r].name),
                coeffs,
                lo: self.rlo[r] - cst,
                hi: self.rhi[r] - cst,
            });
            row_kept.push(r);
        }
        Presolved {
            problem: out,
            kept,
            value: self.fixed,
            row_kept,
            stats: self.stats,
            orig_binary: self.binary,
            indicators: self.indicators,
            aggregated: Vec::new(),
        }
    }
}

/// The larger magnitude of the finite ones of `a`, `b` (0 if none).
fn finite_max(a: f64, b: f64) -> f64 {
    let f = |v: f64| if v.is_finite() { v.abs() } else { 0.0 };
    f(a).max(f(b))
}
