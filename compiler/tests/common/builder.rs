//! Hand-built IR models and MLD row inspection (the `core_*` tests).

use compiler::ir::{Affine, BoolExpr, Item, ItemKind, Model, Source, Var, VarId, VarKind, VarType};
use compiler::mld::Mld;
use dsl::ast::{SectionKind, Span};
use std::collections::BTreeMap;

/// Builds an [`ir::Model`] by hand.
pub struct Builder {
    pub m: Model,
    next_span: usize,
}

impl Builder {
    pub fn new(name: &str) -> Self {
        Builder {
            m: Model {
                name: name.into(),
                vars: Vec::new(),
                items: Vec::new(),
                mld_epsilon: 1e-6,
            },
            next_span: 0,
        }
    }
    fn span(&mut self) -> Span {
        self.next_span += 10;
        Span::new(self.next_span, self.next_span + 5)
    }
    pub fn var(&mut self, name: &str, kind: VarKind, ty: VarType, b: Option<(f64, f64)>) -> VarId {
        let (lo, hi, declared) = match (ty, b) {
            (VarType::Bool, _) => (0.0, 1.0, false),
            (_, Some((l, h))) => (l, h, true),
            _ => (f64::NEG_INFINITY, f64::INFINITY, false),
        };
        let span = self.span();
        self.m.vars.push(Var {
            name: name.into(),
            kind,
            ty,
            lo,
            hi,
            declared_bounds: declared,
            span,
        });
        self.m.vars.len() - 1
    }
    pub fn real(&mut self, name: &str, kind: VarKind, lo: f64, hi: f64) -> VarId {
        self.var(name, kind, VarType::Real, Some((lo, hi)))
    }
    pub fn free(&mut self, name: &str, kind: VarKind) -> VarId {
        self.var(name, kind, VarType::Real, None)
    }
    pub fn boolean(&mut self, name: &str, kind: VarKind) -> VarId {
        self.var(name, kind, VarType::Bool, None)
    }
    pub fn item(&mut self, section: SectionKind, text: &str, kind: ItemKind) -> usize {
        let span = self.span();
        let line = self.m.items.len() + 10;
        self.m.items.push(Item {
            kind,
            source: Source {
                section,
                line,
                span,
                text: text.into(),
            },
        });
        self.m.items.len() - 1
    }
}

/// `sum c_i v_i + c`.
pub fn aff(terms: &[(VarId, f64)], c: f64) -> Affine {
    Affine {
        terms: terms.to_vec(),
        constant: c,
    }
    .normalize()
}

pub fn var(v: VarId) -> BoolExpr {
    BoolExpr::Var(v)
}
pub fn not(e: BoolExpr) -> BoolExpr {
    BoolExpr::Not(Box::new(e))
}
pub fn and(v: Vec<BoolExpr>) -> BoolExpr {
    BoolExpr::And(v)
}
pub fn or(v: Vec<BoolExpr>) -> BoolExpr {
    BoolExpr::Or(v)
}

/// Row `r` of E as `lhs <= rhs` with the variables moved left: `(name -> coefficient, rhs)`.
pub fn row(m: &Mld, r: usize) -> (BTreeMap<String, f64>, f64) {
    let mut t = BTreeMap::new();
    let mut put = |n: &String, v: f64| {
        if v != 0.0 {
            *t.entry(n.clone()).or_insert(0.0) += v;
        }
    };
    for j in 0..m.nx {
        put(&m.names.x[j], -m.E4.get(r, j));
    }
    for j in 0..m.nu {
        put(&m.names.u[j], -m.E1.get(r, j));
    }
    for j in 0..m.nd {
        put(&m.names.d[j], m.E2.get(r, j));
    }
    for j in 0..m.nz {
        put(&m.names.z[j], m.E3.get(r, j));
    }
    (t, m.E5[r])
}

/// Expected row from `(name, coefficient)` pairs and the right-hand side.
pub fn want(terms: &[(&str, f64)], rhs: f64) -> (BTreeMap<String, f64>, f64) {
    (
        terms.iter().map(|(n, c)| (n.to_string(), *c)).collect(),
        rhs,
    )
}

fn same(a: &(BTreeMap<String, f64>, f64), b: &(BTreeMap<String, f64>, f64)) -> bool {
    a.0.len() == b.0.len()
        && a.0.iter().all(|(k, v)| {
            b.0.get(k)
                .is_some_and(|w| (v - w).abs() <= 1e-12 * (1.0 + v.abs()))
        })
        && (a.1 - b.1).abs() <= 1e-12 * (1.0 + a.1.abs())
}

/// Assert that the rows of `m` are exactly `expected` (in any order).
pub fn assert_rows(m: &Mld, expected: &[(BTreeMap<String, f64>, f64)]) {
    let got: Vec<_> = (0..m.ne).map(|r| row(m, r)).collect();
    let mut used = vec![false; got.len()];
    for e in expected {
        let k = got
            .iter()
            .enumerate()
            .position(|(i, g)| !used[i] && same(g, e));
        match k {
            Some(k) => used[k] = true,
            None => panic!("expected row {e:?} not found in {got:#?}"),
        }
    }
    assert_eq!(
        got.len(),
        expected.len(),
        "extra rows: {:#?}",
        got.iter()
            .zip(&used)
            .filter(|(_, u)| !**u)
            .map(|(g, _)| g)
            .collect::<Vec<_>>()
    );
}
