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

    /// An inequality `sum a_j x_j <= rhs` over the original variables (valid for the original
    /// problem's mixed-binary points) as one over the reduced variables, valid for every
    /// point whose postsolve is feasible: aggregated variables by their definitions, removed
    /// ones by their values, indicator binaries (whose value postsolve chooses) relaxed by
    /// their bounds `[0, 1]`. `None` when an index is out of range or a number overflows.
    pub fn reduce_row(
        &self,
        coeffs: &[(usize, f64)],
        rhs: f64,
    ) -> Option<(Vec<(usize, f64)>, f64)> {
        let n = self.value.len();
        let mut a = vec![0.0; n];
        for &(j, v) in coeffs {
            *a.get_mut(j)? += v;
        }
        let mut rhs = rhs;
        // definitions in elimination order: each one's terms are eliminated later, if at all
        for d in &self.aggregated {
            let v = std::mem::take(&mut a[d.var]);
            if v != 0.0 {
                rhs -= v * d.c0;
                for &(k, g) in &d.terms {
                    a[k] += v * g;
                }
            }
        }
        for ind in &self.indicators {
            let v = std::mem::take(&mut a[ind.var]);
            // v y >= min(0, v) for y in [0, 1]
            rhs -= v.min(0.0);
        }
        for (j, val) in self.value.iter().enumerate() {
            if let Some(val) = val {
                rhs -= std::mem::take(&mut a[j]) * val;
            }
        }
        let out: Vec<(usize, f64)> = self
            .kept
            .iter()
            .enumerate()
            .filter(|(_, &j)| a[j] != 0.0)
            .map(|(k, &j)| (k, a[j]))
            .collect();
        (rhs.is_finite() && out.iter().all(|e| e.1.is_finite())).then_some((out, rhs))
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

mod dual;
mod rows;
mod work;

/// The larger magnitude of the finite ones of `a`, `b` (0 if none).
pub(super) fn finite_max(a: f64, b: f64) -> f64 {
    let f = |v: f64| if v.is_finite() { v.abs() } else { 0.0 };
    f(a).max(f(b))
}
