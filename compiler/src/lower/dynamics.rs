//! CONTINUOUS `x(k+1) = f` into rows of A, B1, B2, B3 with the constant in B5; AUTOMATA
//! `xb(k+1) = expr` likewise, through a binary equal to expr (a B2 column) unless expr is a
//! literal or a constant; OUTPUT `y = f` / `y = expr` into C, D1, D2, D3, D5. A state never
//! updated keeps a zero row (next value 0, as HYSDEL 2).

use super::Ctx;
use crate::ir::{Affine, BoolExpr, VarId, VarKind, VarType};
use crate::logic::{Lit, Nnf};

impl Ctx<'_> {
    fn lit_affine(l: Lit) -> Affine {
        if l.neg {
            Affine {
                terms: vec![(l.var, -1.0)],
                constant: 1.0,
            }
        } else {
            Affine::var(l.var)
        }
    }

    /// The 0/1 value of a Boolean expression as an affine form over columns.
    fn bool_value(&mut self, expr: &BoolExpr, what: &str) -> Affine {
        let mut e = self.nnf_of(expr);
        if let Some(b) = self.constant_logic(&e, what, false) {
            e = Nnf::Const(b);
        }
        match e {
            Nnf::Const(b) => Affine::constant(if b { 1.0 } else { 0.0 }),
            Nnf::Lit(l) => Self::lit_affine(l),
            f => {
                let l = self.literal_of(&f);
                Self::lit_affine(l)
            }
        }
    }

    /// Lower the CONTINUOUS item `x(k+1) = f`.
    pub(crate) fn lower_continuous(&mut self, x: VarId, f: &Affine) {
        self.define(x, VarType::Real, VarKind::State, |_| f.clone());
    }

    /// Lower the AUTOMATA item `xb(k+1) = expr`.
    pub(crate) fn lower_automata(&mut self, x: VarId, expr: &BoolExpr) {
        self.define(x, VarType::Bool, VarKind::State, |l| {
            let xn = l.name(x);
            l.bool_value(expr, &format!(": `{xn}(k+1)` is constant"))
        });
    }

    /// Lower the OUTPUT item `y = f` of a real output.
    pub(crate) fn lower_output_real(&mut self, y: VarId, f: &Affine) {
        self.define(y, VarType::Real, VarKind::Output, |_| f.clone());
    }

    /// Lower the OUTPUT item `y = expr` of a Boolean output.
    pub(crate) fn lower_output_bool(&mut self, y: VarId, expr: &BoolExpr) {
        self.define(y, VarType::Bool, VarKind::Output, |l| {
            let yn = l.name(y);
            l.bool_value(expr, &format!(": `{yn}` is constant"))
        });
    }

    /// Record the defining form of state `x(k+1)` or output `y` (the first definition is kept)
    /// when `v` is of the expected type and kind.
    fn define(
        &mut self,
        v: VarId,
        ty: VarType,
        kind: VarKind,
        form: impl FnOnce(&mut Self) -> Affine,
    ) {
        if !self.expect_var(v, ty, &[kind]) {
            return;
        }
        let f = form(self);
        let src = self.source(String::new(), false);
        let defs = if kind == VarKind::State {
            &mut self.x_def
        } else {
            &mut self.y_def
        };
        defs.entry(v).or_insert((f, src));
    }
}
