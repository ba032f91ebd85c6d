//! Values of expressions during expansion: a scalar, vector or matrix of affine forms or
//! Boolean expressions ([`Val`]), and the Boolean connectives with their simplifications.

use crate::ir::{Affine, BoolExpr, Rel};

/// One scalar of an expression's value.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum S {
    R(Affine),
    B(BoolExpr),
}

/// A matrix value (row-major); scalars are 1x1.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Val {
    pub(super) r: usize,
    pub(super) c: usize,
    pub(super) d: Vec<S>,
}

impl Val {
    pub(super) fn scalar(s: S) -> Val {
        Val {
            r: 1,
            c: 1,
            d: vec![s],
        }
    }
    pub(super) fn real(x: f64) -> Val {
        Val::scalar(S::R(Affine::constant(x)))
    }
    pub(super) fn len(&self) -> usize {
        self.d.len()
    }
    pub(super) fn is_scalar(&self) -> bool {
        self.d.len() == 1
    }
    pub(super) fn shape(&self) -> String {
        shape_text(self.r, self.c)
    }
    pub(super) fn is_real(&self) -> bool {
        self.d.iter().all(|s| matches!(s, S::R(_)))
    }
    pub(super) fn is_const(&self) -> bool {
        self.d.iter().all(|s| match s {
            S::R(a) => a.terms.is_empty(),
            S::B(b) => matches!(b, BoolExpr::Const(_)),
        })
    }
}

pub(super) fn shape_text(r: usize, c: usize) -> String {
    if r == 1 && c == 1 {
        "a scalar".to_string()
    } else if c == 1 {
        format!("{r}x1 (a column of {r})")
    } else if r == 1 {
        format!("1x{c} (a row of {c})")
    } else {
        format!("{r}x{c}")
    }
}

pub(super) fn fold_cmp(f: Affine, rel: Rel) -> BoolExpr {
    if f.terms.is_empty() {
        let c = f.constant;
        BoolExpr::Const(match rel {
            Rel::Le => c <= 0.0,
            Rel::Ge => c >= 0.0,
            Rel::Lt => c < 0.0,
            Rel::Gt => c > 0.0,
            Rel::Eq => c == 0.0,
        })
    } else {
        BoolExpr::Cmp(f, rel)
    }
}

pub(super) fn not(b: BoolExpr) -> BoolExpr {
    match b {
        BoolExpr::Const(v) => BoolExpr::Const(!v),
        BoolExpr::Not(inner) => *inner,
        other => BoolExpr::Not(Box::new(other)),
    }
}

pub(super) fn and(a: BoolExpr, b: BoolExpr) -> BoolExpr {
    match (a, b) {
        (BoolExpr::Const(x), o) | (o, BoolExpr::Const(x)) => {
            if x {
                o
            } else {
                BoolExpr::Const(false)
            }
        }
        (BoolExpr::And(mut v), BoolExpr::And(w)) => {
            v.extend(w);
            BoolExpr::And(v)
        }
        (BoolExpr::And(mut v), o) => {
            v.push(o);
            BoolExpr::And(v)
        }
        (a, b) => BoolExpr::And(vec![a, b]),
    }
}

pub(super) fn or(a: BoolExpr, b: BoolExpr) -> BoolExpr {
    match (a, b) {
        (BoolExpr::Const(x), o) | (o, BoolExpr::Const(x)) => {
            if x {
                BoolExpr::Const(true)
            } else {
                o
            }
        }
        (BoolExpr::Or(mut v), BoolExpr::Or(w)) => {
            v.extend(w);
            BoolExpr::Or(v)
        }
        (BoolExpr::Or(mut v), o) => {
            v.push(o);
            BoolExpr::Or(v)
        }
        (a, b) => BoolExpr::Or(vec![a, b]),
    }
}

pub(super) fn implies(a: BoolExpr, b: BoolExpr) -> BoolExpr {
    match (a, b) {
        (BoolExpr::Const(true), o) => o,
        (BoolExpr::Const(false), _) | (_, BoolExpr::Const(true)) => BoolExpr::Const(true),
        (o, BoolExpr::Const(false)) => not(o),
        (a, b) => BoolExpr::Implies(Box::new(a), Box::new(b)),
    }
}

pub(super) fn iff(a: BoolExpr, b: BoolExpr) -> BoolExpr {
    match (a, b) {
        (BoolExpr::Const(x), o) | (o, BoolExpr::Const(x)) => {
            if x {
                o
            } else {
                not(o)
            }
        }
        (a, b) => BoolExpr::Iff(Box::new(a), Box::new(b)),
    }
}

pub(super) fn contains_strict(b: &BoolExpr) -> bool {
    matches!(b, BoolExpr::Cmp(_, Rel::Lt | Rel::Gt))
}

pub(super) fn real_at(v: &Val, k: usize) -> &Affine {
    let s = if v.is_scalar() { &v.d[0] } else { &v.d[k] };
    match s {
        S::R(a) => a,
        S::B(_) => unreachable!("checked real"),
    }
}

pub(super) fn bool_at(v: &Val, k: usize) -> &BoolExpr {
    let s = if v.is_scalar() { &v.d[0] } else { &v.d[k] };
    match s {
        S::B(b) => b,
        S::R(_) => unreachable!("checked bool"),
    }
}

pub(super) fn map_val(v: Val, f: impl Fn(S) -> S) -> Val {
    Val {
        r: v.r,
        c: v.c,
        d: v.d.into_iter().map(f).collect(),
    }
}
