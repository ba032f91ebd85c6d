//! Cutting planes at the root: rounds of complemented mixed-integer rounding cuts (`mir`),
//! each separated at the continuous relaxation's optimum and added as rows, before the
//! branch-and-bound. A cut is a valid inequality of the mixed-binary set (derived from the
//! rows and bounds alone), so the optimum is unchanged; the relaxation is tighter. Rounds stop
//! when no cut is found, the bound gains less than `min_gain`, or the time is up; the cuts
//! slack at the last relaxation are dropped again (they do not change the root bound, and each
//! row costs at every node).

mod mir;

use super::bnb::MiqpSettings;
use super::merge_coeffs;
use super::presolve::Presolved;
use super::{Miqp, Row};
use crate::qp::active_set::objective_of;
use crate::qp::{ActiveConstraint, ActiveSetSolver, LdpStatus};
use crate::sparse::Csr;
use mir::{tidy, Cut, SepLimits, Separator};
use std::time::Instant;

/// Settings of the root cuts ([`MiqpSettings::cuts`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutSettings {
    /// Separation rounds at the root (0: no cuts). Default 10.
    pub rounds: usize,
    /// Rows aggregated onto a starting row to eliminate continuous variables between their
    /// bounds (Marchand-Wolsey). Default 5.
    pub max_aggregations: usize,
    /// Starting rows in a row (tight rows first) that yield no cut end a round's separation
    /// (SCIP's `maxfailsroot`). Default 100.
    pub max_fails: usize,
    /// Least violation of a cut over its Euclidean norm at the relaxation's point. Default 1e-4.
    pub min_efficacy: f64,
    /// Cuts added per round at most (the most efficacious, not nearly parallel). Default 100.
    pub max_per_round: usize,
    /// Rounds stop when a round raises the root bound by less than this fraction of the gap
    /// between the first relaxation and the incumbent (without one, of `1 + |bound|`). Default
    /// 0.05: the later rounds of a fixed-charge network closed a few per cent each while their
    /// cuts made each re-solve longer.
    pub min_gain: f64,
    /// Cuts only for a search that reaches this many nodes without them: the rounds run then,
    /// and the search restarts on the problem with the cuts, from its incumbent, if they pay
    /// (`min_closed`) (0: cuts before the first node). Default 100: most problems that the
    /// search proves in a few nodes would only pay for the rounds and the longer node QPs
    /// (measured in docs/solvers.md).
    pub after_nodes: usize,
    /// Also when the search without cuts has taken this many times its root's time, before
    /// `after_nodes` nodes (node LPs of a few hundred variables can take 0.1 s each; the rounds
    /// cost a few root solves). Default 20.
    pub after_root_times: f64,
    /// With `after_nodes`, the search restarts with the cuts only when they raise the root
    /// bound by at least this fraction of its gap to the search's incumbent. Default 0.1.
    pub min_closed: f64,
}

impl Default for CutSettings {
    fn default() -> Self {
        CutSettings {
            rounds: 10,
            max_aggregations: 5,
            max_fails: 100,
            min_efficacy: 1e-4,
            max_per_round: 100,
            min_gain: 0.05,
            after_nodes: 100,
            after_root_times: 20.0,
            min_closed: 0.1,
        }
    }
}

/// What the root cuts did.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct CutStats {
    /// Separation rounds run.
    pub rounds: usize,
    /// Cuts added over all rounds.
    pub separated: usize,
    /// Cuts kept for the branch-and-bound (those active at the last relaxation).
    pub kept: usize,
    /// The relaxation's optimum before the cuts.
    pub root_bound_before: f64,
    /// The relaxation's optimum with the cuts.
    pub root_bound_after: f64,
}

/// The problem before presolve, where a user's formulation shows its structure (variable
/// upper bounds `x <= u y` that aggregation substitutes away), and the map to the presolved one.
#[derive(Debug, Clone, Copy)]
pub struct Origin<'a> {
    /// The problem as posed.
    pub problem: &'a Miqp,
    /// Its presolve.
    pub presolved: &'a Presolved,
}

/// `p` with root cuts added as rows (named `cut0`, `cut1`, ...), and what was done; `None`
/// when no cut is kept (or the relaxation is not solved to optimality). With `origin`, cuts
/// are also separated on the problem before presolve, at the postsolved point, and mapped
/// ([`Presolved::reduce_row`]). `incumbent`, a known objective value, measures the rounds'
/// gains against the gap. The rounds end by `settings.time_limit_s` after `t0`.
pub fn with_root_cuts(
    p: &Miqp,
    origin: Option<Origin<'_>>,
    incumbent: Option<f64>,
    settings: &MiqpSettings,
    t0: Instant,
) -> Option<(Miqp, CutStats)> {
    let cs = settings.cuts;
    if cs.rounds == 0 || !p.vars.iter().any(|v| v.binary) {
        return None;
    }
    let mut relax = Relaxation::new(p, settings);
    relax
        .qp
        .set_deadline(super::bnb::deadline(t0, settings.time_limit_s));
    let time_left = |s: &MiqpSettings| s.time_limit_s - t0.elapsed().as_secs_f64();
    let (mut bound, mut x) = relax.solve(&[], time_left(settings))?;
    let mut stats = CutStats {
        root_bound_before: bound,
        root_bound_after: bound,
        ..Default::default()
    };
    let lim = SepLimits {
        max_aggregations: cs.max_aggregations,
        max_fails: cs.max_fails,
        min_efficacy: cs.min_efficacy,
    };
    let mut cuts: Vec<Row> = Vec::new();
    let mut work = p.clone();
    let (lb, ub) = p.var_bounds();
    // the problem before presolve with its own cuts (the source of rank-2 cuts there)
    let mut work0 = origin.map(|o| o.problem.clone());
    for _ in 0..cs.rounds {
        if time_left(settings) <= 0.0 {
            break;
        }
        let mut cands: Vec<(Cut, Option<Row>)> = Separator::new(&work)
            .separate(&x, lim)
            .into_iter()
            .map(|c| (c, None))
            .collect();
        if let (Some(o), Some(w0)) = (origin, work0.as_ref()) {
            let x0 = o.presolved.postsolve(&x);
            for c0 in Separator::new(w0).separate(&x0, lim) {
                let Some((coeffs, rhs)) = o
                    .presolved
                    .reduce_row(&c0.coeffs, c0.rhs)
                    .and_then(|(c, r)| tidy(c, r, &lb, &ub, &x))
                else {
                    continue;
                };
                if let Some(c) = Cut::at(coeffs, rhs, &x, lim.min_efficacy) {
                    let row0 = Row {
                        name: String::new(),
                        coeffs: c0.coeffs,
                        lo: f64::NEG_INFINITY,
                        hi: c0.rhs,
                    };
                    cands.push((c, Some(row0)));
                }
            }
        }
        let found = select(cands, cs.max_per_round);
        if found.is_empty() {
            break;
        }
        stats.rounds += 1;
        stats.separated += found.len();
        for (c, row0) in found {
            let row = Row {
                name: format!("cut{}", cuts.len()),
                coeffs: c.coeffs,
                lo: f64::NEG_INFINITY,
                hi: c.rhs,
            };
            work.rows.push(row.clone());
            cuts.push(row);
            if let (Some(w0), Some(r0)) = (work0.as_mut(), row0) {
                w0.rows.push(r0);
            }
        }
        let Some((b, xn)) = relax.solve(&cuts, time_left(settings)) else {
            // keep the cuts (valid whatever the relaxation did), not the point
            break;
        };
        let gain = b - bound;
        bound = b.max(bound);
        x = xn;
        stats.root_bound_after = bound;
        let scale = incumbent.map_or(1.0 + bound.abs(), |z| z - stats.root_bound_before);
        if gain < cs.min_gain * scale {
            break;
        }
    }
    // the cuts active at the last point
    let mut out = p.clone();
    for row in cuts {
        let act: f64 = row.coeffs.iter().map(|&(j, v)| v * x[j]).sum();
        let scale: f64 = row
            .coeffs
            .iter()
            .map(|&(j, v)| (v * x[j]).abs())
            .sum::<f64>();
        if act >= row.hi - 1e-6 * (1.0 + scale + row.hi.abs()) {
            out.rows.push(Row {
                name: format!("cut{}", stats.kept),
                ..row
            });
            stats.kept += 1;
        }
    }
    (stats.kept > 0).then_some((out, stats))
}

/// The most efficacious cuts, at most `max`, skipping one nearly parallel to a cut taken.
/// (A cut may carry its form before presolve.)
fn select<T>(mut cuts: Vec<(Cut, T)>, max: usize) -> Vec<(Cut, T)> {
    cuts.sort_by(|a, b| {
        b.0.efficacy
            .partial_cmp(&a.0.efficacy)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut taken: Vec<(Cut, T)> = Vec::new();
    for c in cuts {
        if taken.len() >= max {
            break;
        }
        if taken
            .iter()
            .all(|t| cosine(&t.0.coeffs, &c.0.coeffs) < 0.999)
        {
            taken.push(c);
        }
    }
    taken
}

/// Cosine of the angle between two sparse vectors sorted by index.
fn cosine(a: &[(usize, f64)], b: &[(usize, f64)]) -> f64 {
    let (mut i, mut k, mut dot) = (0, 0, 0.0);
    while i < a.len() && k < b.len() {
        match a[i].0.cmp(&b[k].0) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => k += 1,
            std::cmp::Ordering::Equal => {
                dot += a[i].1 * b[k].1;
                i += 1;
                k += 1;
            }
        }
    }
    let na = a.iter().map(|e| e.1 * e.1).sum::<f64>().sqrt();
    let nb = b.iter().map(|e| e.1 * e.1).sum::<f64>().sqrt();
    dot / (na * nb)
}

/// The continuous relaxation of `p` (binaries in [0, 1]) with the cuts as extra rows, on the
/// dual active-set QP; each solve starts from the last one's working set (its rows keep their
/// indices; a new cut's row is violated and enters as in a dual simplex step).
struct Relaxation {
    n: usize,
    /// Dense `P` (column-major), `q`, the constant.
    h: Vec<f64>,
    f: Vec<f64>,
    c: f64,
    lb: Vec<f64>,
    ub: Vec<f64>,
    /// `p`'s rows merged, with their bounds; the cuts are appended per solve.
    rows: Vec<Vec<(usize, f64)>>,
    rlo: Vec<f64>,
    rhi: Vec<f64>,
    qp: ActiveSetSolver,
    ws: Vec<ActiveConstraint>,
    a: Csr,
}

impl Relaxation {
    fn new(p: &Miqp, settings: &MiqpSettings) -> Self {
        let n = p.n();
        // column-major, as the QP takes it
        let h = p.dense_P().as_slice().to_vec();
        let (lb, ub) = p.var_bounds();
        let mut rows = Vec::with_capacity(p.m());
        for r in &p.rows {
            let mut m = Vec::new();
            merge_coeffs(&r.coeffs, &mut m);
            m.retain(|e| e.1 != 0.0);
            rows.push(m);
        }
        Relaxation {
            n,
            h,
            f: p.q.clone(),
            c: p.c,
            lb,
            ub,
            rows,
            rlo: p.rows.iter().map(|r| r.lo).collect(),
            rhi: p.rows.iter().map(|r| r.hi).collect(),
            qp: ActiveSetSolver::new(settings.qp.clone()),
            ws: Vec::new(),
            a: Csr::default(),
        }
    }

    /// Optimum and point with the cuts `extra` (sorted coefficients; `None` unless optimal).
    fn solve(&mut self, extra: &[Row], seconds: f64) -> Option<(f64, Vec<f64>)> {
        if seconds <= 0.0 {
            return None;
        }
        self.a.clear();
        let (mut lo, mut hi) = (self.rlo.clone(), self.rhi.clone());
        for r in &self.rows {
            for &(j, v) in r {
                self.a.push(j, v);
            }
            self.a.end_row();
        }
        for r in extra {
            for &(j, v) in &r.coeffs {
                self.a.push(j, v);
            }
            self.a.end_row();
            lo.push(r.lo);
            hi.push(r.hi);
        }
        if !self.qp.load_sparse(self.n, &self.h, &self.f, &self.a) || self.qp.is_nonconvex() {
            return None;
        }
        self.qp.load_bounds(&self.lb, &self.ub, &lo, &hi);
        self.qp.set_working_set(&self.ws);
        let mut st = self.qp.solve_rows(f64::INFINITY);
        if st != LdpStatus::Optimal {
            self.qp.clear_working_set();
            st = self.qp.solve_rows(f64::INFINITY);
        }
        if st != LdpStatus::Optimal {
            return None;
        }
        let x = self.qp.x().to_vec();
        self.qp.working_set_into(&mut self.ws);
        let obj = objective_of(&self.h, &self.f, &x, self.n) + self.c;
        obj.is_finite().then_some((obj, x))
    }
}
