//! Bound tightening (`--tighten`): the range of every big-M site by linear programming over
//! the model's own constraints (the MLD rows of a first lowering with `d` relaxed to [0, 1],
//! plus the declared bounds of x and u), then a second lowering with the tighter ranges.
//!
//! Sound: the big-M of a row matters only on its inactive side; the active side
//! (`h <= 0` when `d = 1`, `z = f1` when `d = 1`, ...) does not depend on it. So the tightened
//! MLD admits, at every (x, u), a subset of the (d, z) the first one admits, and it keeps the
//! true (d, z) of every point where the model's constraints hold, since its range lies inside
//! the LP range. Every LP bound is widened by a small margin against solver tolerance.
//! Ranges given in the source (`[min, max, eps]`) are left alone.

use crate::bounds::Interval;
use crate::ir::Model;
use crate::lower::{BigM, LowerOptions, LowerOutput, Overrides};
use crate::mld::{ColumnOrigin, Mld, VecKind};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::NonnegativeConeT,
};
use dsl::diagnostic::Diagnostic;

/// Relative safety margin added outwards to every LP bound.
pub const MARGIN: f64 = 1e-6;

/// One big-M site before and after tightening.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// Index of the item in the model.
    pub item: usize,
    /// Section keyword of the item.
    pub section: String,
    /// Source line of the item.
    pub line: usize,
    /// Readable item.
    pub text: String,
    /// Which range (`h = x - 1`, ...).
    pub what: String,
    /// Range from interval arithmetic.
    pub before: Interval,
    /// Range after tightening (equal to `before` where the LP did not help or failed).
    pub after: Interval,
}

/// The result of tightening.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// Every site, in lowering order.
    pub entries: Vec<Entry>,
    /// Sites whose LP did not solve (their range is unchanged).
    pub failed: usize,
    /// Whether the relaxation itself was infeasible (the MUST constraints exclude every
    /// point; nothing was tightened).
    pub infeasible: bool,
}

impl Report {
    /// A readable table: one line per site with the big-M before and after.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        if self.infeasible {
            s.push_str("tighten: the relaxation is infeasible; bounds unchanged\n");
        }
        let changed = self.entries.iter().filter(|e| e.before != e.after).count();
        s.push_str(&format!(
            "tighten: {} big-M sites, {changed} tightened, {} LP failures\n",
            self.entries.len(),
            self.failed
        ));
        for e in &self.entries {
            s.push_str(&format!(
                "  {} line {}: {}  [{}]  [{}, {}] -> [{}, {}]\n",
                e.section,
                e.line,
                e.text,
                e.what,
                crate::print::listing_num(e.before.lo),
                crate::print::listing_num(e.before.hi),
                crate::print::listing_num(e.after.lo),
                crate::print::listing_num(e.after.hi)
            ));
        }
        s
    }
}

/// Column id of the lowering (model variable or added binary) to its LP index
/// (`[x; u; d; z]`).
fn lp_index(mld: &Mld, c: usize) -> Option<usize> {
    let n = mld.var_slots.len();
    let offset = |vec: VecKind, index: usize| -> usize {
        match vec {
            VecKind::X => index,
            VecKind::U => mld.nx + index,
            VecKind::D => mld.nx + mld.nu + index,
            VecKind::Z => mld.nx + mld.nu + mld.nd + index,
            VecKind::Y => usize::MAX,
        }
    };
    if c < n {
        let s = mld.var_slots[c];
        if s.vec == VecKind::Y || s.index == usize::MAX {
            return None;
        }
        Some(offset(s.vec, s.index))
    } else {
        let declared = mld
            .columns
            .d
            .iter()
            .filter(|o| matches!(o, ColumnOrigin::Declared(_)))
            .count();
        let k = declared + (c - n);
        (k < mld.nd).then(|| offset(VecKind::D, k))
    }
}

/// The LP relaxation `A v <= b` of an MLD over `v = [x; u; d; z]`, with the box `lo <= v <=
/// hi` (declared bounds of x and u, [0, 1] for d, the interval bounds of z, which every point
/// of the model meets) among its rows.
struct Relaxation {
    n: usize,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

fn relaxation(mld: &Mld) -> Relaxation {
    let (nx, nu, nd, nz) = (mld.nx, mld.nu, mld.nd, mld.nz);
    let n = nx + nu + nd + nz;
    // rows as (col, value) lists
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut b = Vec::new();
    for r in 0..mld.ne {
        let mut row = Vec::new();
        for j in 0..nx {
            let v = -mld.E4.get(r, j);
            if v != 0.0 {
                row.push((j, v));
            }
        }
        for j in 0..nu {
            let v = -mld.E1.get(r, j);
            if v != 0.0 {
                row.push((nx + j, v));
            }
        }
        for j in 0..nd {
            let v = mld.E2.get(r, j);
            if v != 0.0 {
                row.push((nx + nu + j, v));
            }
        }
        for j in 0..nz {
            let v = mld.E3.get(r, j);
            if v != 0.0 {
                row.push((nx + nu + nd + j, v));
            }
        }
        rows.push(row);
        b.push(mld.E5[r]);
    }
    let (mut vlo, mut vhi) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
    let mut bound = |j: usize, lo: f64, hi: f64| {
        vlo[j] = lo;
        vhi[j] = hi;
        if hi.is_finite() {
            rows.push(vec![(j, 1.0)]);
            b.push(hi);
        }
        if lo.is_finite() {
            rows.push(vec![(j, -1.0)]);
            b.push(-lo);
        }
    };
    for j in 0..nx {
        bound(j, mld.xl[j], mld.xu[j]);
    }
    for j in 0..nu {
        bound(nx + j, mld.ul[j], mld.uu[j]);
    }
    for j in 0..nd {
        bound(nx + nu + j, 0.0, 1.0);
    }
    for j in 0..nz {
        bound(nx + nu + nd + j, mld.zl[j], mld.zu[j]);
    }
    let m = rows.len();
    Relaxation {
        n,
        a: crate::lp::csc_from_rows(m, n, &rows),
        b,
        lo: vlo,
        hi: vhi,
    }
}

/// A lower bound on `min q'v + c` over the relaxation that holds whatever the accuracy of the
/// dual `y` (Neumaier and Shcherbina's safe bound): with `y+ = max(y, 0)` and `r = q + A'y+`,
/// every feasible `v` has `q'v >= r'v - b'y+ >= sum_j min(r_j lo_j, r_j hi_j) - b'y+`. An
/// interior-point solver on badly scaled rows (coefficients of 1e6 beside 1e-3) can stop
/// "solved" at a point far from the optimum; this bound is valid anyway. `None` when a
/// residual meets an infinite bound.
fn safe_lower_bound(rel: &Relaxation, q: &[f64], c: f64, y: &[f64]) -> Option<f64> {
    let a = &rel.a;
    let yp: Vec<f64> = y.iter().map(|v| v.max(0.0)).collect();
    let mut bound = c - rel.b.iter().zip(&yp).map(|(b, y)| b * y).sum::<f64>();
    // The floating-point sums are off by at most `(terms + 2) EPSILON` times their absolute
    // terms; a solver that stops "solved" with a diverging dual (1e13 on badly scaled rows)
    // makes that error large, and the bound then says so instead of cutting the range.
    let gamma = (rel.b.len() + rel.n + 2) as f64 * f64::EPSILON;
    let mut slack = rel
        .b
        .iter()
        .zip(&yp)
        .map(|(b, y)| (b * y).abs())
        .sum::<f64>()
        + c.abs();
    for (j, qj) in q.iter().enumerate().take(rel.n) {
        let mut r = *qj;
        let mut mag = qj.abs();
        for k in a.colptr[j]..a.colptr[j + 1] {
            let t = a.nzval[k] * yp[a.rowval[k]];
            r += t;
            mag += t.abs();
        }
        let term = if r > 0.0 {
            r * rel.lo[j]
        } else if r < 0.0 {
            r * rel.hi[j]
        } else {
            0.0
        };
        if !term.is_finite() {
            return None;
        }
        bound += term;
        if mag > 0.0 {
            let reach = rel.lo[j].abs().max(rel.hi[j].abs());
            if reach.is_finite() {
                slack += (mag + r.abs()) * reach;
            }
        }
    }
    let bound = bound - gamma * slack;
    bound.is_finite().then_some(bound)
}

enum LpResult {
    Value(f64),
    Infeasible,
    Failed,
}

/// `min q'v + c` over the relaxation.
fn minimize(rel: &Relaxation, q: &[f64], c: f64) -> LpResult {
    let p = CscMatrix::zeros((rel.n, rel.n));
    let cones = [NonnegativeConeT(rel.b.len())];
    let settings = match DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
    {
        Ok(s) => s,
        Err(_) => return LpResult::Failed,
    };
    let mut solver = match DefaultSolver::new(&p, q, &rel.a, &rel.b, &cones, settings) {
        Ok(s) => s,
        Err(_) => return LpResult::Failed,
    };
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved => match safe_lower_bound(rel, q, c, &sol.z) {
            Some(v) => LpResult::Value(v),
            None => LpResult::Failed,
        },
        SolverStatus::PrimalInfeasible => LpResult::Infeasible,
        _ => LpResult::Failed,
    }
}

/// Lower `model`, tighten every big-M site of that first lowering by LP, and lower again with
/// the tighter ranges: the second lowering and the report.
pub fn lower_tightened(
    model: &Model,
    opts: &LowerOptions,
) -> Result<(LowerOutput, Report), Vec<Diagnostic>> {
    let first = crate::lower::build_mld(model, opts)?;
    let (overrides, report) = tighten(&first);
    let out = crate::lower::lower_with(model, opts, &overrides)?;
    Ok((out, report))
}

/// Tighten every big-M site of a first lowering. Returns the overrides for the second
/// lowering (keyed by `(item, ordinal)`) and the report.
pub fn tighten(first: &LowerOutput) -> (Overrides, Report) {
    let mld = &first.mld;
    let rel = relaxation(mld);
    let mut overrides = Overrides::new();
    let mut report = Report::default();
    // Feasibility of the relaxation at all.
    if let LpResult::Infeasible = minimize(&rel, &vec![0.0; rel.n], 0.0) {
        report.infeasible = true;
    }
    for site in &first.big_m {
        let before = Interval::new(site.lo, site.hi);
        let mut after = before;
        if !site.given && !report.infeasible {
            match site_range(mld, &rel, site) {
                Some(r) => {
                    after = Interval::new(r.lo.max(before.lo), r.hi.min(before.hi));
                    if after.lo > after.hi {
                        after = before;
                    }
                    overrides.insert((site.item, site.ordinal), after);
                }
                None => report.failed += 1,
            }
        }
        let (section, line, text) = mld
            .rows
            .iter()
            .find(|r| r.item == Some(site.item))
            .map(|r| (r.section.keyword().to_string(), r.line, r.text.clone()))
            .unwrap_or_default();
        report.entries.push(Entry {
            item: site.item,
            section,
            line,
            text,
            what: site.what.clone(),
            before,
            after,
        });
    }
    (overrides, report)
}

fn site_range(mld: &Mld, rel: &Relaxation, site: &BigM) -> Option<Interval> {
    let mut q = vec![0.0; rel.n];
    for &(c, a) in &site.f.terms {
        q[lp_index(mld, c)?] += a;
    }
    let lo = match minimize(rel, &q, site.f.constant) {
        LpResult::Value(v) => v,
        _ => return None,
    };
    let neg: Vec<f64> = q.iter().map(|v| -v).collect();
    let hi = match minimize(rel, &neg, -site.f.constant) {
        LpResult::Value(v) => -v,
        _ => return None,
    };
    let pad = |v: f64| MARGIN * (1.0 + v.abs());
    Some(Interval::new(lo - pad(lo), hi + pad(hi)))
}
