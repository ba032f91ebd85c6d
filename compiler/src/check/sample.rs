//! The sample points of [`check`](super::check): which variables a point gives (states, inputs,
//! free auxiliaries), their sampling ranges, uniform points, and points at and just beside each
//! threshold.

use crate::ir::{Affine, BoolExpr, ItemKind, Model, Rel, VarId, VarKind, VarType};
use crate::mld::{Mld, VecKind};
use rand::rngs::SmallRng;
use rand::Rng;

/// What a sample gives and where it draws it.
pub(super) struct Sampler<'a> {
    model: &'a Model,
    mld: &'a Mld,
    /// The free auxiliaries (never defined), sampled like inputs.
    pub(super) free: Vec<VarId>,
}

impl<'a> Sampler<'a> {
    pub(super) fn new(model: &'a Model, mld: &'a Mld, free: Vec<VarId>) -> Self {
        Sampler { model, mld, free }
    }

    /// A state, an input or a free auxiliary.
    pub(super) fn is_given(&self, v: VarId) -> bool {
        matches!(self.model.vars[v].kind, VarKind::State | VarKind::Input) || self.free.contains(&v)
    }

    /// The sampling range of `v`: its bounds (an auxiliary's within the MLD's), 100 wide on an
    /// open side.
    pub(super) fn range(&self, v: VarId) -> (f64, f64) {
        let var = &self.model.vars[v];
        if var.ty == VarType::Bool {
            return (0.0, 1.0);
        }
        let (mut lo, mut hi) = (var.lo, var.hi);
        if var.kind == VarKind::Aux {
            let s = self.mld.var_slots[v];
            if s.vec == VecKind::Z {
                lo = lo.max(self.mld.zl[s.index]);
                hi = hi.min(self.mld.zu[s.index]);
            }
        }
        match (lo.is_finite(), hi.is_finite()) {
            (true, true) => (lo, hi),
            (true, false) => (lo, lo + 100.0),
            (false, true) => (hi - 100.0, hi),
            (false, false) => (-100.0, 100.0),
        }
    }

    /// A point uniform in the ranges (Booleans fair coins), 0 on the variables not given.
    pub(super) fn uniform(&self, rng: &mut SmallRng) -> Vec<f64> {
        let mut g = vec![0.0; self.model.vars.len()];
        for (v, gv) in g.iter_mut().enumerate() {
            if !self.is_given(v) {
                continue;
            }
            if self.model.vars[v].ty == VarType::Bool {
                *gv = f64::from(u8::from(rng.random_bool(0.5)));
            } else {
                let (lo, hi) = self.range(v);
                *gv = if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                };
            }
        }
        g
    }

    /// Per threshold whose form (LINEAR definitions substituted) reads only given variables:
    /// points with the form at 0, `-eps`, `eps` and `2 eps`, one real variable of a uniform
    /// point moved.
    pub(super) fn threshold_points(&self, ths: &[Threshold], rng: &mut SmallRng) -> Vec<Vec<f64>> {
        let model = self.model;
        let linear: Vec<Option<&Affine>> = (0..model.vars.len())
            .map(|v| {
                model.items.iter().find_map(|it| match &it.kind {
                    ItemKind::Linear { z, f } if *z == v => Some(f),
                    _ => None,
                })
            })
            .collect();
        let mut points = Vec::new();
        for th0 in ths {
            let mut h = th0.h.clone();
            for _ in 0..16 {
                let Some(&(v, c)) = h
                    .terms
                    .iter()
                    .find(|&&(v, _)| !self.is_given(v) && linear[v].is_some())
                else {
                    break;
                };
                let f = linear[v].expect("checked");
                h = h.add_scaled(&Affine::var(v), -c).add_scaled(f, c);
            }
            let th = Threshold { h, eps: th0.eps };
            if th.h.terms.is_empty() || !th.h.terms.iter().all(|&(v, _)| self.is_given(v)) {
                continue;
            }
            let base = self.uniform(rng);
            for target in [0.0, -th.eps, th.eps, 2.0 * th.eps] {
                if let Some(p) = self.move_to(&th, &base, target) {
                    points.push(p);
                }
            }
        }
        points
    }

    /// `base` with the first real variable of `th` that can be moved within its range so that
    /// the form is `target` moved there, on the intended side despite rounding.
    fn move_to(&self, th: &Threshold, base: &[f64], target: f64) -> Option<Vec<f64>> {
        for &(v, c) in &th.h.terms {
            if self.model.vars[v].ty != VarType::Real {
                continue;
            }
            let h0 = th.h.eval(base);
            let nv = base[v] + (target - h0) / c;
            let (lo, hi) = self.range(v);
            if nv >= lo && nv <= hi {
                let mut p = base.to_vec();
                p[v] = nv;
                // Land on the intended side despite rounding: h <= target at or below 0,
                // h >= target above it.
                for _ in 0..64 {
                    let h = th.h.eval(&p);
                    let wrong = if target <= 0.0 {
                        h > target
                    } else {
                        h < target
                    };
                    if !wrong {
                        break;
                    }
                    let step = (p[v].abs() * f64::EPSILON).max(f64::MIN_POSITIVE);
                    let dir = if target <= 0.0 {
                        -c.signum()
                    } else {
                        c.signum()
                    };
                    p[v] += dir * step;
                }
                return Some(p);
            }
        }
        None
    }
}

/// A threshold form `h` (the condition is `h <= 0`) with its gap width `eps`.
pub(super) struct Threshold {
    pub(super) h: Affine,
    pub(super) eps: f64,
}

/// The thresholds of the model's AD items and affine conditions.
pub(super) fn thresholds(model: &Model) -> Vec<Threshold> {
    fn from_bool(b: &BoolExpr, eps: f64, out: &mut Vec<Threshold>) {
        match b {
            BoolExpr::Cmp(f, rel) => {
                let h = match rel {
                    Rel::Le => f.clone(),
                    Rel::Ge => f.clone().scale(-1.0),
                    Rel::Lt => f.clone().add_scaled(&Affine::constant(eps), 1.0),
                    Rel::Gt => f
                        .clone()
                        .scale(-1.0)
                        .add_scaled(&Affine::constant(eps), 1.0),
                    Rel::Eq => return,
                };
                out.push(Threshold { h, eps });
            }
            BoolExpr::Not(a) => from_bool(a, eps, out),
            BoolExpr::And(v) | BoolExpr::Or(v) => v.iter().for_each(|a| from_bool(a, eps, out)),
            BoolExpr::Implies(a, c) | BoolExpr::Iff(a, c) => {
                from_bool(a, eps, out);
                from_bool(c, eps, out);
            }
            BoolExpr::Const(_) | BoolExpr::Var(_) => {}
        }
    }
    let eps = model.mld_epsilon;
    let mut out = Vec::new();
    for it in &model.items {
        match &it.kind {
            ItemKind::Ad { h, given, .. } => out.push(Threshold {
                h: h.clone(),
                eps: given.and_then(|g| g.eps).unwrap_or(eps),
            }),
            ItemKind::Da { cond, .. } => from_bool(cond, eps, &mut out),
            ItemKind::Logic { expr, .. }
            | ItemKind::Automata { expr, .. }
            | ItemKind::OutputBool { expr, .. }
            | ItemKind::MustLogic { expr } => from_bool(expr, eps, &mut out),
            _ => {}
        }
    }
    out
}
