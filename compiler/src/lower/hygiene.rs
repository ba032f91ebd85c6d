//! Numerical hygiene: warnings for badly scaled models and errors for values that are not
//! finite, raised while lowering (so they see the big-M ranges actually used, tightened ones
//! included). The thresholds are [`Hygiene`]'s fields, by default the constants of this module;
//! docs/compiler.md ("Numerical hygiene") explains each.
//!
//! - coefficients: per linear expression of an item (an AD condition, a comparison inside
//!   logic, a DA branch, a LINEAR, CONTINUOUS or OUTPUT right-hand side, a MUST row; a
//!   definition's own variable counts with coefficient 1, as in its row `z - f`), a nonzero
//!   coefficient of magnitude at most [`TINY_COEFFICIENT`], one (or the constant) of at least
//!   [`HUGE_COEFFICIENT`], or a largest / smallest nonzero magnitude above
//!   [`MAX_COEFFICIENT_RATIO`];
//! - big-M: an AD row's `M` or `m - eps`, a DA row's `m2 - M1` or `m1 - M2` of magnitude at
//!   least [`BIG_M`], naming the variable whose bounds contribute most;
//! - AD resolution: a condition whose constant is nonzero but below
//!   [`THRESHOLD_BELOW_EPSILON`] times eps (the gap `(0, eps)` where the MLD has no solution
//!   swallows the threshold), or eps below [`EPSILON_RESOLUTION`] times the largest magnitude
//!   of the condition's range (the rows cannot tell `h <= 0` from `h >= eps` in floating
//!   point);
//! - not finite: a coefficient, a constant or a big-M that is inf or NaN is a located error
//!   (the expansion reports most at the subexpression; this is the net behind it).
//!
//! Warnings of one kind on the scalar items of one source item (a FOR loop, a vector) are
//! reported once, with the count of the others.

use super::{section_item, Ctx};
use crate::bounds::Interval;
use crate::ir::{Affine, BoolExpr, ItemKind, VarId};
use crate::print::short;
use dsl::ast::Span;
use dsl::diagnostic::Diagnostic;

/// Default of [`Hygiene::max_coefficient_ratio`].
pub const MAX_COEFFICIENT_RATIO: f64 = 1e9;
/// Default of [`Hygiene::huge_coefficient`].
pub const HUGE_COEFFICIENT: f64 = 1e12;
/// Default of [`Hygiene::tiny_coefficient`].
pub const TINY_COEFFICIENT: f64 = 1e-12;
/// Default of [`Hygiene::big_m`].
pub const BIG_M: f64 = 1e9;
/// Default of [`Hygiene::epsilon_resolution`].
pub const EPSILON_RESOLUTION: f64 = 1e-12;
/// Default of [`Hygiene::threshold_below_epsilon`].
pub const THRESHOLD_BELOW_EPSILON: f64 = 1.0;

/// Thresholds of the numerical-hygiene warnings ([`super::LowerOptions::hygiene`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hygiene {
    /// Largest over smallest nonzero coefficient magnitude of one linear expression above which
    /// it is badly scaled (default [`MAX_COEFFICIENT_RATIO`], 1e9).
    pub max_coefficient_ratio: f64,
    /// A coefficient or constant of at least this magnitude is huge (default
    /// [`HUGE_COEFFICIENT`], 1e12).
    pub huge_coefficient: f64,
    /// A nonzero coefficient of at most this magnitude is tiny (default [`TINY_COEFFICIENT`],
    /// 1e-12).
    pub tiny_coefficient: f64,
    /// A big-M coefficient of at least this magnitude is warned about (default [`BIG_M`], 1e9).
    pub big_m: f64,
    /// eps below this times the largest magnitude of an AD condition's range is below the
    /// rows' resolution (default [`EPSILON_RESOLUTION`], 1e-12).
    pub epsilon_resolution: f64,
    /// An AD condition whose constant is nonzero and below this times eps in magnitude has a
    /// threshold finer than eps (default [`THRESHOLD_BELOW_EPSILON`], 1; 0 turns it off).
    pub threshold_below_epsilon: f64,
}

impl Default for Hygiene {
    fn default() -> Self {
        Hygiene {
            max_coefficient_ratio: MAX_COEFFICIENT_RATIO,
            huge_coefficient: HUGE_COEFFICIENT,
            tiny_coefficient: TINY_COEFFICIENT,
            big_m: BIG_M,
            epsilon_resolution: EPSILON_RESOLUTION,
            threshold_below_epsilon: THRESHOLD_BELOW_EPSILON,
        }
    }
}

impl Hygiene {
    /// Whether every threshold is a positive number (the ratio at least 1,
    /// `threshold_below_epsilon` at least 0).
    pub fn is_valid(&self) -> bool {
        let pos = |v: f64| v > 0.0 && !v.is_nan();
        pos(self.max_coefficient_ratio)
            && self.max_coefficient_ratio >= 1.0
            && pos(self.huge_coefficient)
            && pos(self.tiny_coefficient)
            && pos(self.big_m)
            && pos(self.epsilon_resolution)
            && self.threshold_below_epsilon >= 0.0
    }
}

/// What a hygiene warning is about (warnings of one kind on one source span are merged).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Coefficients,
    BigM,
    Resolution,
    Threshold,
}

/// A hygiene warning waiting for the end of the lowering.
#[derive(Debug, Clone)]
pub(crate) struct Pending {
    kind: Kind,
    span: Span,
    diag: Diagnostic,
    /// Further scalar items of the same source item with the same kind of warning.
    more: usize,
}

/// How a tiny coefficient is described (the hint differs).
const TINY_PHRASE: &str = "nonzero but at most";

/// One linear expression of an item.
struct Form<'a> {
    f: &'a Affine,
    /// The variable the expression defines (coefficient 1 in its row), if any.
    defined: Option<VarId>,
}

/// The linear expressions of an item, with the variable each defines.
fn forms(kind: &ItemKind) -> Vec<Form<'_>> {
    fn cmps<'a>(e: &'a BoolExpr, out: &mut Vec<Form<'a>>) {
        match e {
            BoolExpr::Cmp(f, _) => out.push(Form { f, defined: None }),
            BoolExpr::Not(a) => cmps(a, out),
            BoolExpr::And(v) | BoolExpr::Or(v) => v.iter().for_each(|x| cmps(x, out)),
            BoolExpr::Implies(a, b) | BoolExpr::Iff(a, b) => {
                cmps(a, out);
                cmps(b, out);
            }
            BoolExpr::Const(_) | BoolExpr::Var(_) => {}
        }
    }
    let mut out = Vec::new();
    match kind {
        ItemKind::Ad { h, .. } => out.push(Form {
            f: h,
            defined: None,
        }),
        ItemKind::Da {
            z,
            cond,
            then,
            otherwise,
            ..
        } => {
            cmps(cond, &mut out);
            out.push(Form {
                f: then,
                defined: Some(*z),
            });
            out.push(Form {
                f: otherwise,
                defined: Some(*z),
            });
        }
        ItemKind::Linear { z: v, f }
        | ItemKind::Continuous { x: v, f }
        | ItemKind::OutputReal { y: v, f } => out.push(Form {
            f,
            defined: Some(*v),
        }),
        ItemKind::MustAffine { f, .. } => out.push(Form { f, defined: None }),
        ItemKind::MustLogic { expr }
        | ItemKind::Logic { expr, .. }
        | ItemKind::Automata { expr, .. }
        | ItemKind::OutputBool { expr, .. } => cmps(expr, &mut out),
    }
    out
}

/// The scaling problems of one expression: `(headline, further facts)`, or `None`.
pub(crate) fn coefficient_facts(
    hy: &Hygiene,
    f: &Affine,
    defined: Option<&str>,
    name: &dyn Fn(VarId) -> String,
) -> Option<(String, Vec<String>)> {
    let mut coefs: Vec<(String, f64)> = f
        .terms
        .iter()
        .filter(|t| t.1 != 0.0)
        .map(|&(v, c)| (format!("`{}`", name(v)), c.abs()))
        .collect();
    if let Some(d) = defined {
        coefs.push((format!("the defined `{d}`"), 1.0));
    }
    let mut facts = Vec::new();
    for (who, c) in &coefs {
        if *c >= hy.huge_coefficient {
            facts.push(format!(
                "{} on {who} is at least {} in magnitude",
                short(*c),
                short(hy.huge_coefficient)
            ));
        }
    }
    if f.constant.abs() >= hy.huge_coefficient {
        facts.push(format!(
            "the constant {} is at least {} in magnitude",
            short(f.constant),
            short(hy.huge_coefficient)
        ));
    }
    for (who, c) in &coefs {
        if *c <= hy.tiny_coefficient {
            facts.push(format!(
                "{} on {who} is {TINY_PHRASE} {} in magnitude",
                short(*c),
                short(hy.tiny_coefficient)
            ));
        }
    }
    let lo = coefs.iter().min_by(|a, b| a.1.total_cmp(&b.1));
    let hi = coefs.iter().max_by(|a, b| a.1.total_cmp(&b.1));
    if let (Some(lo), Some(hi)) = (lo, hi) {
        let ratio = hi.1 / lo.1;
        if ratio > hy.max_coefficient_ratio {
            facts.push(format!(
                "the coefficients span a ratio of {} (from {} on {} to {} on {}), more than {}",
                short(ratio),
                short(lo.1),
                lo.0,
                short(hi.1),
                hi.0,
                short(hy.max_coefficient_ratio)
            ));
        }
    }
    let mut facts = facts.into_iter();
    let head = facts.next()?;
    Some((head, facts.collect()))
}

/// The first coefficient or constant of `f` that is not finite, as text (`inf on `x``).
fn not_finite(f: &Affine, name: &dyn Fn(VarId) -> String) -> Option<String> {
    let show = |c: f64| if c.is_nan() { "NaN" } else { "inf" };
    if let Some(&(v, c)) = f.terms.iter().find(|t| !t.1.is_finite()) {
        return Some(format!("the coefficient of `{}` is {}", name(v), show(c)));
    }
    (!f.constant.is_finite()).then(|| format!("the constant is {}", show(f.constant)))
}

impl Ctx<'_> {
    /// An affine form over columns as the messages write it (`2e12*x - 1`).
    fn source_text(&self, f: &Affine) -> String {
        crate::print::affine(f, &|c| self.name(c), crate::print::Style::Source)
    }

    /// An error when a linear expression of the current item has a coefficient or constant
    /// that is not finite; true then (the item is not lowered).
    pub(crate) fn item_not_finite(&mut self) -> bool {
        let it = self.item();
        let bad = forms(&it.kind)
            .iter()
            .find_map(|form| not_finite(form.f, &|c| self.name(c)));
        let Some(what) = bad else {
            return false;
        };
        self.diags.push(
            Diagnostic::error(
                format!("{} is not finite: {what}", section_item(it)),
                it.source.span,
            )
            .with_label("not a finite number")
            .with_note(
                "huge values overflow floating point (beyond about 1.8e308): rescale the model",
            ),
        );
        true
    }

    /// Warn about the coefficients of the current item (after its lowering, so that the note
    /// can give the big-M ranges it used).
    pub(crate) fn scan_coefficients(&mut self) {
        let hy = self.hygiene;
        let it = self.item();
        let found = forms(&it.kind).iter().find_map(|form| {
            let defined = form.defined.map(|v| self.name(v));
            coefficient_facts(&hy, form.f, defined.as_deref(), &|c| self.name(c))
        });
        let Some((head, rest)) = found else {
            return;
        };
        let tiny = std::iter::once(&head)
            .chain(&rest)
            .any(|f| f.contains(TINY_PHRASE));
        let mut d = Diagnostic::warning(
            format!("badly scaled coefficients in {}: {head}", section_item(it)),
            it.source.span,
        )
        .with_label("badly scaled");
        for fact in rest {
            d = d.with_note(fact);
        }
        for site in self.sites.iter().filter(|s| s.item == self.cur) {
            d = d.with_note(format!(
                "the resulting big-M: {} ranges over [{}, {}]",
                self.source_text(&site.f),
                short(site.lo),
                short(site.hi)
            ));
        }
        d = d.with_note(format!(
            "help: rescale the variables (change their units) so that the coefficients of one \
             item lie within a few orders of magnitude{}",
            if tiny {
                "; a tiny coefficient is often a rounding residue or a unit error"
            } else {
                ""
            }
        ));
        let at = self.hygiene_item_start;
        self.push_hygiene_at(Kind::Coefficients, d, at);
    }

    /// An error when a big-M range is not finite (bounds and coefficients overflow); true then.
    pub(crate) fn range_not_finite(&mut self, b: Interval, what: &str) -> bool {
        if b.lo.is_finite() && b.hi.is_finite() && b.lo <= b.hi {
            return false;
        }
        let it = self.item();
        self.diags.push(
            Diagnostic::error(
                format!(
                    "the big-M of {} is not finite: {what} ranges over [{}, {}]",
                    section_item(it),
                    short(b.lo),
                    short(b.hi)
                ),
                it.source.span,
            )
            .with_label("big-M overflows")
            .with_note(
                "the bounds times the coefficients overflow floating point (beyond about \
                 1.8e308): declare tighter bounds or rescale the model",
            ),
        );
        true
    }

    /// The variable of `fs` whose bounds contribute most to their ranges, with its bounds and
    /// coefficient.
    fn dominant(&mut self, fs: &[&Affine]) -> Option<(VarId, Interval, f64)> {
        let n = self.model.vars.len();
        let mut best: Option<(VarId, Interval, f64, f64)> = None;
        for f in fs {
            for &(v, c) in &f.terms {
                if v >= n {
                    continue;
                }
                let Ok(b) = self.bounds.var(v) else {
                    continue;
                };
                let w = c.abs() * b.lo.abs().max(b.hi.abs());
                if best.is_none_or(|x| w > x.3) {
                    best = Some((v, b, c, w));
                }
            }
        }
        best.map(|(v, b, c, _)| (v, b, c))
    }

    /// Which bounds make a big-M (the dominant variable, or the given list): `d` with a note
    /// and a label at the declaration, and the hint to add last.
    fn blame(&mut self, d: Diagnostic, fs: &[&Affine], given: bool) -> (Diagnostic, String) {
        if given {
            return (
                d.with_note("the range is the one given by `[min, max, eps]` in the source"),
                "help: give a tighter `[min, max]`, or rescale the variables".into(),
            );
        }
        match self.dominant(fs) {
            Some((v, b, c)) => {
                let var = &self.model.vars[v];
                let coef = if c == 1.0 {
                    String::new()
                } else {
                    format!(" (coefficient {})", short(c))
                };
                let d = d
                    .with_secondary(var.span, format!("`{}` declared here", var.name))
                    .with_note(format!(
                        "the range comes mostly from `{}` in [{}, {}]{coef}",
                        var.name,
                        short(b.lo),
                        short(b.hi)
                    ));
                let help = format!(
                    "help: declare tighter bounds on `{}`, or compile with `--tighten` (big-M \
                     ranges by LP)",
                    var.name
                );
                (d, help)
            }
            None => (
                d,
                "help: declare tighter bounds, or compile with `--tighten`".into(),
            ),
        }
    }

    /// The note on what a big-M of `big` does to a binary inside an integrality tolerance.
    fn fragile(big: f64) -> String {
        format!(
            "a big-M of this size leaves the rows fragile: a binary off 0 or 1 by 1e-9, inside any \
             solver's integrality tolerance, moves them by {}",
            short(big * 1e-9)
        )
    }

    /// Hygiene of the AD site `d <-> [h <= 0]` with range `b` and tolerance `eps`: big-M,
    /// eps against the range, a threshold finer than eps.
    pub(crate) fn hygiene_ad(&mut self, d: usize, h: &Affine, b: Interval, eps: f64, given: bool) {
        let hy = self.hygiene;
        let it = self.item();
        let span = it.source.span;
        let dn = self.name(d);
        let htext = self.source_text(h);
        let of = if d < self.model.vars.len() {
            format!("`{dn}` in {}", section_item(it))
        } else {
            format!("`{dn}` (a comparison inside {})", section_item(it))
        };
        let big = b.hi.abs().max((b.lo - eps).abs());
        let range = b.lo.abs().max(b.hi.abs());
        let coarse = eps < hy.epsilon_resolution * range;
        let resolution = format!(
            "eps / max(|m|, |M|) = {} is below {}: in floating point the rows `h <= M (1 - d)` and \
             `h >= eps + (m - eps) d` cannot tell h <= 0 from h >= eps = {} at this magnitude, so \
             the strict side is lost",
            short(eps / range),
            short(hy.epsilon_resolution),
            short(eps)
        );
        if big >= hy.big_m {
            let w = Diagnostic::warning(
                format!(
                    "big-M of {} for {of}: h = {htext} ranges over [{}, {}]",
                    short(big),
                    short(b.lo),
                    short(b.hi)
                ),
                span,
            )
            .with_label(format!("M = {}, m = {}", short(b.hi), short(b.lo)));
            let (mut w, help) = self.blame(w, &[h], given);
            w = w.with_note(Self::fragile(big));
            if coarse {
                w = w.with_note(format!(
                    "MLD_epsilon is also too fine for this range: {resolution}"
                ));
            }
            self.push_hygiene(Kind::BigM, w.with_note(help));
        } else if coarse {
            let w = Diagnostic::warning(
                format!(
                    "MLD_epsilon = {} is below the resolution of the condition of {of}: h = {htext} \
                     ranges over [{}, {}]",
                    short(eps),
                    short(b.lo),
                    short(b.hi)
                ),
                span,
            )
            .with_label(format!("eps {} against [{}, {}]", short(eps), short(b.lo), short(b.hi)))
            .with_note(resolution);
            let (w, help) = self.blame(w, &[h], given);
            let help = format!("{help}; or rescale the variables, or raise MLD_epsilon");
            self.push_hygiene(Kind::Resolution, w.with_note(help));
        }
        let c = h.constant;
        if c != 0.0 && c.abs() < hy.threshold_below_epsilon * eps {
            let g = self.source_text(&Affine {
                terms: h.terms.clone(),
                constant: 0.0,
            });
            let holds_zero = if c > 0.0 { ", which holds 0" } else { "" };
            self.push_hygiene(
                Kind::Threshold,
                Diagnostic::warning(
                    format!(
                        "the threshold of {of} is finer than MLD_epsilon: the constant {} of h = \
                         {htext} is nonzero and smaller than eps = {}",
                        short(c),
                        short(eps)
                    ),
                    span,
                )
                .with_label(format!("threshold {} below eps {}", short(c), short(eps)))
                .with_note(format!(
                    "the MLD gives `{dn}` = 1 where h <= 0 and `{dn}` = 0 where h >= eps, and no \
                     value in between: here where {g} lies in ({}, {}){holds_zero}",
                    short(-c),
                    short(eps - c)
                ))
                .with_note(
                    "help: compare with 0 instead (`>= 0` or `> 0`), or rescale the variables so \
                     that the threshold is well above eps",
                ),
            );
        }
    }

    /// Hygiene of the DA site `z = IF d THEN f1 ELSE f2` with ranges `b1`, `b2`: its big-M
    /// `max(|m2 - M1|, |m1 - M2|)`. An error (and true) when that is not finite.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn hygiene_da(
        &mut self,
        z: VarId,
        d: usize,
        (f1, b1, g1): (&Affine, Interval, bool),
        (f2, b2, g2): (&Affine, Interval, bool),
    ) -> bool {
        let k1 = b2.lo - b1.hi;
        let k2 = b1.lo - b2.hi;
        let big = k1.abs().max(k2.abs());
        let (zn, dn) = (self.name(z), self.name(d));
        let (t1, t2) = (self.source_text(f1), self.source_text(f2));
        let it = self.item();
        if !big.is_finite() {
            return self.range_not_finite(
                Interval::new(k1.min(k2), k1.max(k2)),
                &format!("the difference of the branches `{t1}` and `{t2}`"),
            );
        }
        if big < self.hygiene.big_m {
            return false;
        }
        let w = Diagnostic::warning(
            format!(
                "big-M of {} for `{zn}` in {}: `{zn}` is {t1} in [{}, {}] when `{dn}` = 1 and {t2} \
                 in [{}, {}] when `{dn}` = 0",
                short(big),
                section_item(it),
                short(b1.lo),
                short(b1.hi),
                short(b2.lo),
                short(b2.hi)
            ),
            it.source.span,
        )
        .with_label(format!("big-M {}", short(big)));
        let (w, help) = self.blame(w, &[f1, f2], g1 && g2);
        let w = w.with_note(Self::fragile(big)).with_note(help);
        self.push_hygiene(Kind::BigM, w);
        false
    }

    /// Queue a hygiene warning; one of the same kind on the same source item is counted.
    fn push_hygiene(&mut self, kind: Kind, diag: Diagnostic) {
        let at = self.hygiene_pending.len();
        self.push_hygiene_at(kind, diag, at);
    }

    /// [`Ctx::push_hygiene`], a new warning inserted at position `at` of the queue.
    fn push_hygiene_at(&mut self, kind: Kind, diag: Diagnostic, at: usize) {
        let span = diag.span;
        if let Some(p) = self
            .hygiene_pending
            .iter_mut()
            .find(|p| p.kind == kind && p.span == span && span != Span::default())
        {
            p.more += 1;
            return;
        }
        self.hygiene_pending.insert(
            at.min(self.hygiene_pending.len()),
            Pending {
                kind,
                span,
                diag,
                more: 0,
            },
        );
    }

    /// Move the queued hygiene warnings to the diagnostics.
    pub(crate) fn flush_hygiene(&mut self) {
        for p in std::mem::take(&mut self.hygiene_pending) {
            let mut d = p.diag;
            if p.more > 0 {
                let note = format!(
                    "the same holds for {} more scalar item{} of this source item",
                    p.more,
                    if p.more == 1 { "" } else { "s" }
                );
                // before the closing `help:`
                let at = match d.notes.last() {
                    Some(n) if n.starts_with("help:") => d.notes.len() - 1,
                    _ => d.notes.len(),
                };
                d.notes.insert(at, note);
            }
            self.diags.push(d);
        }
    }
}
