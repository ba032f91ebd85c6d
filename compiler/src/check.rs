//! `hysc check`: does the MLD mean the model? Samples admissible (x, u) and compares the
//! MLD with [`crate::eval`] (the model's meaning straight from the IR).
//!
//! At each sample (uniform in the declared bounds, plus points at and just beside every
//! threshold `h <= 0` of AD items and affine conditions whose form reads only x and u):
//! 1. the evaluator's (d, z), completed by some values of the binaries the compiler added,
//!    satisfy every MLD inequality;
//! 2. a search over every (d, z) the inequalities admit (depth-first over the binaries with
//!    bound propagation, an LP over z at the leaves when propagation does not pin z) finds no
//!    other declared d, no z differing by more than the tolerance, and the same x(k+1) and y(k)
//!    to 1e-9 (relative);
//! 3. where a MUST item is violated, the MLD admits no (d, z) at all.
//!
//! Points strictly inside the `(0, eps)` gap of a threshold (where the MLD by design has no
//! solution: `eps = MLD_epsilon`) are skipped and counted. Points whose verdict rests on a
//! tolerance are counted as "cannot decide at tolerance" ([`ToleranceCase`], the first one
//! reported with its item and margin), which is not a pass: a MUST item violated only within
//! its band ([`MUST_TOL`], 1e-7 relative), the model's own (d, z) satisfying a row only within
//! the search's tolerance ([`FEAS_TOL`], 1e-9 relative to the row's activity) and not up to
//! rounding, and another d the MLD admits only within that tolerance (a point nearer a
//! threshold than the tolerance resolves: with a big-M of 700 it spans more than `eps`). Free
//! auxiliaries (never defined) are sampled like inputs and fixed in the MLD.
//!
//! The search's bound propagation is this module's own, on purpose: `check` is an independent
//! witness of the compiler's output, so it shares no code with the runtime's propagation
//! (`runtime::miqp::propagation`, presolve, the branch-and-bound) that solves the same rows.

use crate::eval::{EvalError, Evaluation, Evaluator};
use crate::ir::{ItemKind, Model, VarId, VarKind};
use crate::mld::{Mld, RowSource, VecKind};
use rand::rngs::SmallRng;
use rand::SeedableRng;
use sample::{thresholds, Sampler, Threshold};

mod admit;
mod report;
mod sample;

use admit::*;
pub use admit::{FEAS_TOL, MUST_TOL};
pub use report::{CheckOptions, CheckReport, Counterexample, ToleranceCase};

/// The first entry of `got` (the MLD's x(k+1) or y(k)) that differs from the model's value by
/// more than 1e-9 (relative): the message and the row it comes from.
fn mismatch(
    what: &str,
    got: &[f64],
    want: impl Iterator<Item = f64>,
    names: &[String],
    rows: &[Option<RowSource>],
) -> Option<(String, Option<String>)> {
    for (i, want) in want.enumerate() {
        if (got[i] - want).abs() > 1e-9 * (1.0 + want.abs()) {
            return Some((
                format!(
                    "{what} differs: the MLD gives {} = {} but the model says {}",
                    names[i], got[i], want
                ),
                rows[i].as_ref().map(row_text),
            ));
        }
    }
    None
}

fn row_text(r: &RowSource) -> String {
    format!("{}  [{}, line {}]", r.text, r.section.keyword(), r.line)
}

/// [`row_text`] with the row's number and which part of the item's lowering it is.
fn row_part_text(mld: &Mld, i: usize) -> String {
    let r = &mld.rows[i];
    if r.part.is_empty() {
        format!("{}, row {}", row_text(r), i + 1)
    } else {
        format!("{}, row {}: {}", row_text(r), i + 1, r.part)
    }
}

fn item_text(model: &Model, i: usize) -> String {
    let s = &model.items[i].source;
    format!("{}  [{}, line {}]", s.text, s.section.keyword(), s.line)
}

/// Check `mld` against the meaning of `model`.
pub fn check(model: &Model, mld: &Mld, opts: &CheckOptions) -> CheckReport {
    let mut report = CheckReport::default();
    // With definitions in a cycle there is no evaluation order: every (d, z) the MLD admits is
    // checked against the definitions themselves, and must be the only one (well-posedness).
    let (ev, cyclic) = match Evaluator::new(model) {
        Ok(e) => (e, None),
        Err(EvalError::Cycle(vs)) => {
            let names: Vec<&str> = vs.iter().map(|&v| model.vars[v].name.as_str()).collect();
            (Evaluator::with_cycles(model), Some(names.join(" -> ")))
        }
    };
    report.cyclic = cyclic.clone();
    let mut rng = SmallRng::seed_from_u64(opts.seed);
    let sampler = Sampler::new(model, mld, ev.free().to_vec());
    // The sample list: uniform points, then threshold points.
    let mut points: Vec<(Vec<f64>, bool)> = (0..opts.samples)
        .map(|_| (sampler.uniform(&mut rng), false))
        .collect();
    let ths = thresholds(model);
    points.extend(
        sampler
            .threshold_points(&ths, &mut rng)
            .into_iter()
            .map(|p| (p, true)),
    );
    let mut run = SampleRun {
        model,
        mld,
        opts,
        ev: &ev,
        sampler: &sampler,
        cyclic: cyclic.as_deref(),
        ths: &ths,
        prob: Problem::new(mld, opts.max_nodes),
        xs: slots_of(mld, VecKind::X),
        us: slots_of(mld, VecKind::U),
    };
    let mut draws = opts.samples;
    let mut next = 0usize;
    loop {
        if next == points.len() {
            // Draw more uniform points until `samples` of them are admissible (at most 10x).
            let want = opts.samples.saturating_sub(report.admissible);
            if report.failure.is_some() || want == 0 || draws >= 10 * opts.samples {
                break;
            }
            let batch = want.min(10 * opts.samples - draws);
            for _ in 0..batch {
                points.push((sampler.uniform(&mut rng), false));
            }
            draws += batch;
        }
        let si = next;
        next += 1;
        let (given, at_threshold) = &points[si];
        report.samples += 1;
        if *at_threshold {
            report.threshold += 1;
        } else {
            report.uniform += 1;
        }
        match run.sample(si, given) {
            Verdict::Skipped => report.skipped += 1,
            Verdict::Admissible => report.admissible += 1,
            Verdict::MustViolating => report.must_violating += 1,
            Verdict::Undecided => report.undecided += 1,
            Verdict::CannotDecide(t) => {
                report.cannot_decide += 1;
                report.tolerance_case.get_or_insert(*t);
            }
            Verdict::Failed(f) => {
                report.failure = Some(f);
                break;
            }
        }
    }
    report.nodes = run.prob.nodes;
    report.lps = run.prob.lps;
    report
}

/// What one sample showed.
enum Verdict {
    /// In a threshold gap or on a MUST boundary.
    Skipped,
    /// MUST holds and the MLD agrees with the model.
    Admissible,
    /// MUST is violated and the MLD admits no (d, z).
    MustViolating,
    /// A search limit was hit, or the search could not decide.
    Undecided,
    /// The verdict rests on the tolerance.
    CannotDecide(Box<ToleranceCase>),
    /// The MLD disagrees with the model here.
    Failed(Counterexample),
}

/// The (d, z) columns of one sample's search: bounds (free auxiliaries fixed), the evaluator's
/// values as preferred ones, and which columns are declared auxiliaries.
struct Columns {
    lo: Vec<f64>,
    hi: Vec<f64>,
    prefer: Vec<f64>,
    declared: Vec<bool>,
}

/// The state shared by the samples of one [`check`].
struct SampleRun<'a> {
    model: &'a Model,
    mld: &'a Mld,
    opts: &'a CheckOptions,
    ev: &'a Evaluator<'a>,
    sampler: &'a Sampler<'a>,
    /// The definitions' cycle, when they have one.
    cyclic: Option<&'a str>,
    ths: &'a [Threshold],
    prob: Problem<'a>,
    xs: Vec<VarId>,
    us: Vec<VarId>,
}

impl SampleRun<'_> {
    /// The column of auxiliary `v` (d first, then z).
    fn column(&self, v: VarId) -> usize {
        let s = self.mld.var_slots[v];
        if s.vec == VecKind::D {
            s.index
        } else {
            self.mld.nd + s.index
        }
    }

    /// Whether the evaluation `e` lies strictly inside the gap of a threshold.
    fn in_gap(&self, e: &Evaluation) -> bool {
        self.ths
            .iter()
            .filter(|t| {
                self.cyclic.is_none() || t.h.terms.iter().all(|&(v, _)| self.sampler.is_given(v))
            })
            .any(|t| {
                let h = t.h.eval(&e.values);
                let tol = 1e-9
                    * (1.0
                        + t.h
                            .terms
                            .iter()
                            .map(|&(v, c)| (c * e.values[v]).abs())
                            .sum::<f64>());
                h > 0.0 && h < t.eps - tol
            })
    }

    fn columns(&self, e: &Evaluation) -> Columns {
        let (nd, ncol) = (self.mld.nd, self.mld.nd + self.mld.nz);
        let mut lo = vec![0.0; ncol];
        let mut hi: Vec<f64> = (0..ncol)
            .map(|j| if j < nd { 1.0 } else { f64::INFINITY })
            .collect();
        for l in lo.iter_mut().skip(nd) {
            *l = f64::NEG_INFINITY;
        }
        // Free auxiliaries are fixed to their sampled values.
        for &v in &self.sampler.free {
            let j = self.column(v);
            lo[j] = e.values[v];
            hi[j] = e.values[v];
        }
        // The evaluator's declared (d, z) as preferred / fixed values.
        let mut prefer = vec![0.0; ncol];
        let mut declared = vec![false; ncol];
        for (v, var) in self.model.vars.iter().enumerate() {
            if var.kind != VarKind::Aux {
                continue;
            }
            let j = self.column(v);
            prefer[j] = e.values[v];
            declared[j] = true;
        }
        Columns {
            lo,
            hi,
            prefer,
            declared,
        }
    }

    /// Check sample `si`, the point `given`.
    fn sample(&mut self, si: usize, given: &[f64]) -> Verdict {
        let e = self.ev.eval(given);
        // MUST status with a tolerance band.
        let (mut must_ok, boundary, violated_item) = must_status(self.model, &e);
        if self.cyclic.is_some() {
            // The evaluation's auxiliaries mean nothing here; MUST is judged per MLD solution.
            must_ok = true;
        }
        if self.in_gap(&e) {
            return Verdict::Skipped;
        }
        let point: Vec<(String, f64)> = self
            .model
            .vars
            .iter()
            .enumerate()
            .filter(|(v, _)| self.sampler.is_given(*v))
            .map(|(v, var)| (var.name.clone(), given[v]))
            .collect();
        if let (Some(b), true, None) = (boundary, must_ok, self.cyclic) {
            // Violated only within the band: whether MUST holds rests on the tolerance.
            return Verdict::CannotDecide(Box::new(ToleranceCase {
                sample: si,
                point,
                tolerance: MUST_TOL,
                band: MUST_TOL * b.scale,
                margin: b.violation,
                what: format!(
                    "MUST is violated only within its tolerance here (by `{}`): whether the point \
                     is admissible rests on the tolerance",
                    self.model.items[b.item].source.text
                ),
                item: item_text(self.model, b.item),
            }));
        }
        let x: Vec<f64> = self.xs.iter().map(|&v| given[v]).collect();
        let u: Vec<f64> = self.us.iter().map(|&v| given[v]).collect();
        self.prob.set_rhs(&x, &u);
        let cols = self.columns(&e);
        let fail = |what: String, item: Option<String>| Counterexample {
            sample: si,
            point: point.clone(),
            what,
            item,
        };
        if let Some(cycle) = self.cyclic {
            return self.cyclic_sample(given, &x, &u, &cols, cycle, &fail);
        }
        let mld = self.mld;
        let undecided = |w: Violation, what: String| {
            Verdict::CannotDecide(Box::new(ToleranceCase {
                sample: si,
                point: point.clone(),
                tolerance: FEAS_TOL,
                band: FEAS_TOL * w.scale,
                margin: w.violation,
                what,
                item: row_part_text(mld, w.row),
            }))
        };
        self.acyclic_sample(&e, must_ok, violated_item, &x, &u, &cols, &fail, &undecided)
    }

    /// Definitions in a cycle: every (d, z) the MLD admits satisfies the definitions and MUST,
    /// agrees with the model, and is the only one.
    fn cyclic_sample(
        &mut self,
        given: &[f64],
        x: &[f64],
        u: &[f64],
        cols: &Columns,
        cycle: &str,
        fail: &dyn Fn(String, Option<String>) -> Counterexample,
    ) -> Verdict {
        let (model, mld, opts, ev) = (self.model, self.mld, self.opts, self.ev);
        let free = &self.sampler.free;
        let (nd, ncol) = (mld.nd, mld.nd + mld.nz);
        let Columns {
            lo,
            hi,
            prefer,
            declared,
        } = cols;
        let mut first: Option<Vec<f64>> = None;
        let mut failure: Option<Counterexample> = None;
        let mut leaves = 0usize;
        let mut conflict = None;
        let res = search(
            &mut self.prob,
            lo.clone(),
            hi.clone(),
            prefer,
            &mut |leaf| {
                leaves += 1;
                let mut vals = given.to_vec();
                let mut mine = prefer.clone();
                for (v, var) in model.vars.iter().enumerate() {
                    if var.kind != VarKind::Aux || free.contains(&v) {
                        continue;
                    }
                    let s = mld.var_slots[v];
                    let (j, x) = if s.vec == VecKind::D {
                        (s.index, leaf.d[s.index])
                    } else {
                        (nd + s.index, leaf.z[s.index])
                    };
                    vals[v] = x;
                    mine[j] = x;
                }
                if let Some(i) = ev.definition_violated(&vals, opts.z_tol) {
                    failure = Some(fail(
                        "the MLD admits a (d, z) that violates this definition".into(),
                        Some(item_text(model, i)),
                    ));
                    return false;
                }
                let ee = ev.eval_at(&vals);
                let (ok, _, bad) = must_status(model, &ee);
                if !ok {
                    let i = bad.unwrap_or(0);
                    failure = Some(fail(
                        "the MLD admits a (d, z) that violates MUST".into(),
                        Some(item_text(model, i)),
                    ));
                    return false;
                }
                if let Some(f) = compare_leaf(model, mld, &ee, x, u, leaf, declared, &mine, opts) {
                    failure = Some(fail(f.0, f.1));
                    return false;
                }
                match &first {
                    None => first = Some(mine),
                    Some(prev) => {
                        if let Some(j) = (0..ncol).find(|&j| {
                            declared[j]
                                && (prev[j] - mine[j]).abs() > opts.z_tol * (1.0 + prev[j].abs())
                        }) {
                            let name = if j < nd {
                                &mld.names.d[j]
                            } else {
                                &mld.names.z[j - nd]
                            };
                            failure = Some(fail(
                                format!(
                                    "not well posed: the MLD admits two (d, z), with {name} = \
                                     {} and {}",
                                    prev[j], mine[j]
                                ),
                                Some(format!("the cycle {cycle}")),
                            ));
                            return false;
                        }
                    }
                }
                true
            },
            &mut conflict,
        );
        if let Some(f) = failure {
            Verdict::Failed(f)
        } else if !matches!(res, Search::Done) {
            Verdict::Undecided
        } else if leaves == 0 {
            Verdict::MustViolating
        } else {
            Verdict::Admissible
        }
    }

    /// Step 1 where MUST holds: the evaluator's point, completed by added binaries, is
    /// feasible. `Some` verdict when the sample ends here: undecided (search limit), cannot
    /// decide (only within the tolerance) or failed.
    fn own_point(
        &mut self,
        x: &[f64],
        u: &[f64],
        cols: &Columns,
        fail: &dyn Fn(String, Option<String>) -> Counterexample,
        undecided: &dyn Fn(Violation, String) -> Verdict,
    ) -> Option<Verdict> {
        let mld = self.mld;
        let Columns {
            lo,
            hi,
            prefer,
            declared,
        } = cols;
        let nodes_before = self.prob.nodes;
        let (mut l1, mut h1) = (lo.clone(), hi.clone());
        for j in 0..lo.len() {
            if declared[j] {
                l1[j] = prefer[j];
                h1[j] = prefer[j];
            }
        }
        let mut found = false;
        // The completion's worst row beyond rounding, while no completion holds exactly:
        // then the model's own point satisfies the MLD only within the tolerance.
        let mut inexact: Option<Violation> = None;
        let mut leaves = 0usize;
        let mut conflict = None;
        let model_z = &prefer[mld.nd..];
        let res = search(
            &mut self.prob,
            l1,
            h1,
            prefer,
            &mut |leaf| {
                found = true;
                leaves += 1;
                match worst_violation(mld, x, u, &leaf.d, model_z) {
                    None => {
                        inexact = None;
                        false
                    }
                    Some(w) => {
                        if inexact.is_none_or(|b| w.relative() < b.relative()) {
                            inexact = Some(w);
                        }
                        // a few other completions of the added binaries may hold exactly
                        leaves < INEXACT_LEAVES
                    }
                }
            },
            &mut conflict,
        );
        if matches!(res, Search::Limit) && !found {
            self.prob.nodes = self.prob.nodes.max(nodes_before);
            return Some(Verdict::Undecided);
        }
        if let Some(w) = inexact {
            return Some(undecided(
                w,
                "the model's own (d, z) satisfy this row of the MLD only within the \
                 tolerance: whether the MLD admits them rests on it"
                    .into(),
            ));
        }
        if !found {
            let near = conflict
                .and_then(|r| within_tolerance(mld, r, x, u, prefer, declared))
                .or_else(|| completed_within_tolerance(mld, x, u, prefer, declared));
            if let Some(w) = near {
                // the search's bounds on the variables are stricter than its row tolerance
                return Some(undecided(
                    w,
                    "the model's own (d, z) violate this row of the MLD only within the \
                     tolerance: whether the MLD admits them rests on it"
                        .into(),
                ));
            }
            let item = conflict.map(|r| row_text(&mld.rows[r]));
            return Some(Verdict::Failed(fail(
                "the model's own (d, z) violate the MLD inequalities (no values of the \
                 added binaries complete them)"
                    .into(),
                item,
            )));
        }
        None
    }

    /// Definitions in order: 1. the evaluator's point, completed by added binaries, is
    /// feasible (where MUST holds); 2./3. every (d, z) the MLD admits agrees with the model,
    /// and there is none where MUST is violated.
    #[allow(clippy::too_many_arguments)]
    fn acyclic_sample(
        &mut self,
        e: &Evaluation,
        must_ok: bool,
        violated_item: Option<usize>,
        x: &[f64],
        u: &[f64],
        cols: &Columns,
        fail: &dyn Fn(String, Option<String>) -> Counterexample,
        undecided: &dyn Fn(Violation, String) -> Verdict,
    ) -> Verdict {
        let (model, mld, opts) = (self.model, self.mld, self.opts);
        let Columns {
            lo,
            hi,
            prefer,
            declared,
        } = cols;
        if must_ok {
            // 1. The evaluator's point, completed by added binaries, is feasible.
            if let Some(v) = self.own_point(x, u, cols, fail, undecided) {
                return v;
            }
        }
        // 2./3. Every (d, z) the MLD admits.
        let mut failure: Option<Counterexample> = None;
        let mut leaves = 0usize;
        let mut conflict = None;
        // A leaf that contradicts the model but satisfies the rows only within the search's
        // tolerance: the point is closer to a threshold than that tolerance resolves (a big-M
        // row scales it far past `eps`), so the sample cannot decide (the row it rests on).
        let mut tolerance_only: Option<Violation> = None;
        let nd = mld.nd;
        let res = search(
            &mut self.prob,
            lo.clone(),
            hi.clone(),
            prefer,
            &mut |leaf| {
                leaves += 1;
                // Only claims about d are re-judged.
                let d_claim =
                    !must_ok || (0..nd).any(|j| declared[j] && (leaf.d[j] - prefer[j]).abs() > 0.5);
                // z as the leaf has it (pinned only to 1e-7) or as the model defines it: the
                // smaller violation beyond rounding, none when either holds exactly
                // Beyond EXACT_TOL first; then beyond float rounding alone (ROUNDING_TOL),
                // where a row's terms (a big-M of 1e6 against eps = 1e-6) are too large for
                // EXACT_TOL to resolve the contradiction either way.
                let inexact = if d_claim {
                    let model_z = &prefer[nd..];
                    let both = |tol: f64| match (
                        violation_beyond(mld, x, u, &leaf.d, &leaf.z, tol),
                        violation_beyond(mld, x, u, &leaf.d, model_z, tol),
                    ) {
                        (Some(a), Some(b)) => {
                            Some(if a.relative() <= b.relative() { a } else { b })
                        }
                        _ => None,
                    };
                    both(EXACT_TOL).or_else(|| both(ROUNDING_TOL))
                } else {
                    None
                };
                if !must_ok {
                    if let Some(w) = inexact {
                        tolerance_only.get_or_insert(w);
                        return true;
                    }
                    let i = violated_item.unwrap_or(0);
                    failure = Some(fail(
                        format!(
                            "MUST is violated here (by `{}`) but the MLD admits a (d, z)",
                            model.items[i].source.text
                        ),
                        Some(item_text(model, i)),
                    ));
                    return false;
                }
                if let Some(f) = compare_leaf(model, mld, e, x, u, leaf, declared, prefer, opts) {
                    if let Some(w) = inexact {
                        tolerance_only.get_or_insert(w);
                        return true;
                    }
                    failure = Some(fail(f.0, f.1));
                    return false;
                }
                true
            },
            &mut conflict,
        );
        if let Some(f) = failure {
            return Verdict::Failed(f);
        }
        if let Some(w) = tolerance_only {
            return undecided(
                w,
                "the MLD also admits a (d, z) that contradicts the model but satisfies this row \
                 only within the tolerance: the point is nearer a threshold than the tolerance \
                 resolves"
                    .into(),
            );
        }
        match res {
            Search::Limit | Search::Inconclusive => Verdict::Undecided,
            Search::Done if !must_ok => Verdict::MustViolating,
            Search::Done if leaves == 0 => Verdict::Failed(fail(
                "MUST holds here but the MLD admits no (d, z)".into(),
                conflict.map(|r| row_text(&mld.rows[r])),
            )),
            Search::Done => Verdict::Admissible,
        }
    }
}

/// A MUST item violated only within its band.
#[derive(Debug, Clone, Copy)]
struct Boundary {
    item: usize,
    violation: f64,
    scale: f64,
}

/// `(holds, the first item violated only within the band, first violated item)` with a
/// tolerance band of [`MUST_TOL`] (relative).
fn must_status(model: &Model, e: &Evaluation) -> (bool, Option<Boundary>, Option<usize>) {
    let mut must_ok = true;
    let mut boundary = None;
    let mut violated_item = None;
    for &(i, viol) in &e.must {
        if viol <= 0.0 {
            continue;
        }
        let scale = match &model.items[i].kind {
            ItemKind::MustAffine { f, .. } => {
                1.0 + f.constant.abs()
                    + f.terms
                        .iter()
                        .map(|&(v, c)| (c * e.values[v]).abs())
                        .sum::<f64>()
            }
            _ => 1.0,
        };
        if viol.is_infinite() || viol > MUST_TOL * scale {
            must_ok = false;
            violated_item.get_or_insert(i);
        } else {
            boundary.get_or_insert(Boundary {
                item: i,
                violation: viol,
                scale,
            });
        }
    }
    (must_ok, boundary, violated_item)
}

fn slots_of(mld: &Mld, vec: VecKind) -> Vec<VarId> {
    let n = match vec {
        VecKind::X => mld.nx,
        VecKind::U => mld.nu,
        VecKind::Y => mld.ny,
        VecKind::D => mld.nd,
        VecKind::Z => mld.nz,
    };
    let mut out = vec![usize::MAX; n];
    for (v, s) in mld.var_slots.iter().enumerate() {
        if s.vec == vec && s.index < n {
            out[s.index] = v;
        }
    }
    out
}

/// Relative tolerance of [`worst_violation`]: rounding only.
const EXACT_TOL: f64 = 1e-11;

/// Relative violation that floating-point rounding of a row's terms cannot produce (about 50
/// units of the last place): a contradicting (d, z) that violates a row by more than this, but
/// by less than [`EXACT_TOL`], is decided by the tolerance, not by the MLD.
const ROUNDING_TOL: f64 = 1e-14;

/// How many completions of the added binaries step 1 looks at for one that satisfies the
/// rows up to rounding, once the first does only within the tolerance.
const INEXACT_LEAVES: usize = 8;

/// A row that `(d, z)` violates beyond rounding: its index, the violation and its scale (1
/// plus the row's absolute activity).
#[derive(Debug, Clone, Copy)]
struct Violation {
    row: usize,
    violation: f64,
    scale: f64,
}

impl Violation {
    fn relative(&self) -> f64 {
        self.violation / self.scale
    }
}

/// Row `i`'s slack at `(x, u, d, z)` and its scale (1 plus the row's absolute activity).
fn row_slack(mld: &Mld, i: usize, x: &[f64], u: &[f64], d: &[f64], z: &[f64]) -> (f64, f64) {
    let dot = |row: &[f64], v: &[f64]| -> (f64, f64) {
        row.iter()
            .zip(v)
            .fold((0.0, 0.0), |(s, a), (c, w)| (s + c * w, a + (c * w).abs()))
    };
    let (eu, au) = dot(mld.E1.row(i), u);
    let (ex, ax) = dot(mld.E4.row(i), x);
    let (ed, ad) = dot(mld.E2.row(i), d);
    let (ez, az) = dot(mld.E3.row(i), z);
    let slack = mld.E5[i] + eu + ex - ed - ez;
    (slack, 1.0 + mld.E5[i].abs() + au + ax + ad + az)
}

/// The row that `(d, z)` violates most beyond rounding at `(x, u)` (relative to the row's
/// absolute activity, [`EXACT_TOL`]), or `None` when every row holds up to rounding, not only
/// within the search's tolerance.
fn worst_violation(mld: &Mld, x: &[f64], u: &[f64], d: &[f64], z: &[f64]) -> Option<Violation> {
    violation_beyond(mld, x, u, d, z, EXACT_TOL)
}

/// [`worst_violation`] with the relative tolerance `tol`.
fn violation_beyond(
    mld: &Mld,
    x: &[f64],
    u: &[f64],
    d: &[f64],
    z: &[f64],
    tol: f64,
) -> Option<Violation> {
    let slacks = mld.slacks(x, u, d, z);
    let mut worst: Option<Violation> = None;
    for (i, &slack) in slacks.iter().enumerate() {
        if slack >= 0.0 {
            continue;
        }
        let (_, scale) = row_slack(mld, i, x, u, d, z);
        if slack < -tol * scale && worst.is_none_or(|w| -slack / scale > w.relative()) {
            worst = Some(Violation {
                row: i,
                violation: -slack,
                scale,
            });
        }
    }
    worst
}

/// Most binaries added by the compiler in one row whose values [`within_tolerance`] tries.
const WITHIN_TOLERANCE_BINARIES: usize = 6;

/// Row `i`, where the search found no completion of the model's own (d, z) (`prefer`, the
/// declared columns): its least violation over the values of the added binaries it holds,
/// when that lies beyond rounding but within the search's row tolerance ([`FEAS_TOL`]). The
/// search's bounds on single variables are stricter than that tolerance (1e-9 of the
/// variable), so such a point is rejected on the tolerance alone.
fn within_tolerance(
    mld: &Mld,
    i: usize,
    x: &[f64],
    u: &[f64],
    prefer: &[f64],
    declared: &[bool],
) -> Option<Violation> {
    let free: Vec<usize> = (0..mld.nd)
        .filter(|&j| !declared[j] && mld.E2.get(i, j) != 0.0)
        .collect();
    least_over_completions(mld, x, u, prefer, &free, &[i])
        .filter(|b| b.violation > EXACT_TOL * b.scale && b.violation <= FEAS_TOL * b.scale)
}

/// The model's own point, its added binaries completed in every way (at most
/// [`WITHIN_TOLERANCE_BINARIES`] of them): its least worst-row violation when that is within
/// the search's row tolerance ([`FEAS_TOL`]). The search's conflict row is where its
/// propagation noticed the conflict, which a chain of equality rows can carry away from the
/// row the point rests on (an AD threshold reached through LINEAR definitions); this looks at
/// every row.
fn completed_within_tolerance(
    mld: &Mld,
    x: &[f64],
    u: &[f64],
    prefer: &[f64],
    declared: &[bool],
) -> Option<Violation> {
    let free: Vec<usize> = (0..mld.nd).filter(|&j| !declared[j]).collect();
    let rows: Vec<usize> = (0..mld.rows.len()).collect();
    least_over_completions(mld, x, u, prefer, &free, &rows)
        .filter(|b| b.violation <= FEAS_TOL * b.scale)
}

/// Over every 0/1 assignment of the binaries `free` (the rest of `d` and `z` from `prefer`):
/// the least, over assignments, of the worst relative violation among `rows`. `None` with more
/// than [`WITHIN_TOLERANCE_BINARIES`] binaries or no rows.
fn least_over_completions(
    mld: &Mld,
    x: &[f64],
    u: &[f64],
    prefer: &[f64],
    free: &[usize],
    rows: &[usize],
) -> Option<Violation> {
    if free.len() > WITHIN_TOLERANCE_BINARIES {
        return None;
    }
    let nd = mld.nd;
    let z = &prefer[nd..];
    let mut best: Option<Violation> = None;
    for mask in 0..(1usize << free.len()) {
        let mut d = prefer[..nd].to_vec();
        for (k, &j) in free.iter().enumerate() {
            d[j] = f64::from(u8::from((mask >> k) & 1 == 1));
        }
        let worst = rows
            .iter()
            .map(|&i| {
                let (slack, scale) = row_slack(mld, i, x, u, &d, z);
                Violation {
                    row: i,
                    violation: (-slack).max(0.0),
                    scale,
                }
            })
            .max_by(|a, b| a.relative().total_cmp(&b.relative()))?;
        if best.is_none_or(|b| worst.relative() < b.relative()) {
            best = Some(worst);
        }
    }
    best
}

/// Compare a feasible leaf with the evaluation: `Some((what, item))` on a difference.
#[allow(clippy::too_many_arguments)]
fn compare_leaf(
    model: &Model,
    mld: &Mld,
    e: &Evaluation,
    x: &[f64],
    u: &[f64],
    leaf: &Leaf,
    declared: &[bool],
    prefer: &[f64],
    opts: &CheckOptions,
) -> Option<(String, Option<String>)> {
    let nd = mld.nd;
    let defining = |j: usize| -> Option<String> {
        let v = mld.var_slots.iter().position(|s| {
            if j < nd {
                s.vec == VecKind::D && s.index == j
            } else {
                s.vec == VecKind::Z && s.index == j - nd
            }
        })?;
        model
            .items
            .iter()
            .position(|it| {
                crate::eval::item_deps(&it.kind).0 == Some(v)
                    && !matches!(
                        it.kind,
                        ItemKind::Continuous { .. } | ItemKind::Automata { .. }
                    )
            })
            .map(|i| item_text(model, i))
    };
    for j in 0..nd {
        if declared[j] && (leaf.d[j] - prefer[j]).abs() > 0.5 {
            return Some((
                format!(
                    "the MLD also admits {} = {} (the model says {})",
                    mld.names.d[j], leaf.d[j], prefer[j]
                ),
                defining(j),
            ));
        }
    }
    for k in 0..mld.nz {
        let j = nd + k;
        let tol = opts.z_tol * (1.0 + prefer[j].abs());
        if leaf.zwidth[k] > tol {
            return Some((
                format!(
                    "z is not unique: {} ranges over an interval of width {:e} in the MLD (the model says {})",
                    mld.names.z[k], leaf.zwidth[k], prefer[j]
                ),
                defining(j),
            ));
        }
        if declared[j] && (leaf.z[k] - prefer[j]).abs() > tol {
            return Some((
                format!(
                    "the MLD gives {} = {} but the model says {}",
                    mld.names.z[k], leaf.z[k], prefer[j]
                ),
                defining(j),
            ));
        }
    }
    // x(k+1) and y(k) from the MLD equations at the model's z (equal to the leaf's z within
    // the tolerance, checked above) and the leaf's d (the added binaries included).
    let zm: Vec<f64> = (0..mld.nz).map(|k| prefer[nd + k]).collect();
    let xn = mld.next_state(x, u, &leaf.d, &zm);
    let want_x = slots_of(mld, VecKind::X).into_iter().map(|v| e.next[v]);
    if let Some(m) = mismatch("x(k+1)", &xn, want_x, &mld.names.x, &mld.x_rows) {
        return Some(m);
    }
    let yv = mld.output(x, u, &leaf.d, &zm);
    let want_y = slots_of(mld, VecKind::Y).into_iter().map(|v| e.values[v]);
    mismatch("y(k)", &yv, want_y, &mld.names.y, &mld.y_rows)
}
