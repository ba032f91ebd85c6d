//! DA: `z = IF c THEN f1 ELSE f2` with bounds `(m1, M1)` of f1 and `(m2, M2)` of f2:
//! `(m2 - M1) d + z <= f2`, `(m1 - M2) d - z <= -f2`, `(m1 - M2)(1 - d) + z <= f1`,
//! `(m2 - M1)(1 - d) - z <= -f1`. A condition that is not a single literal gets a binary first.

use super::Ctx;
use crate::ir::{Affine, BoolExpr, BoundsOverride, VarId, VarKind, VarType};
use crate::logic::Nnf;
use dsl::diagnostic::Diagnostic;

impl Ctx<'_> {
    /// Lower the DA item `z = IF cond THEN then ELSE otherwise`.
    pub(crate) fn lower_da(
        &mut self,
        z: VarId,
        cond: &BoolExpr,
        then: &Affine,
        then_given: &Option<BoundsOverride>,
        otherwise: &Affine,
        else_given: &Option<BoundsOverride>,
    ) {
        if !self.expect_var(z, VarType::Real, &[VarKind::Aux]) {
            return;
        }
        let g1 = self.given_pair(then_given);
        let g2 = self.given_pair(else_given);
        let c = self.nnf_of(cond);
        let zf = Affine::var(z);
        let zn = self.name(z);
        let lit = match c {
            Nnf::Const(b) => {
                let it = self.item();
                self.diags.push(
                    Diagnostic::warning(
                        format!(
                            "logic expression always {}: `{zn}` is always its {} value",
                            if b { "true" } else { "false" },
                            if b { "THEN" } else { "ELSE" }
                        ),
                        it.source.span,
                    )
                    .with_label("constant condition"),
                );
                let f = if b { then } else { otherwise };
                let text = self.affine_text(f);
                self.emit_eq(zf.add_scaled(f, -1.0), format!("{zn} = {text}"));
                return;
            }
            c => self.literal_of(&c),
        };
        let (d, f1, f2, g1, g2) = if lit.neg {
            (lit.var, otherwise, then, g2, g1)
        } else {
            (lit.var, then, otherwise, g1, g2)
        };
        let t1 = self.affine_text(f1);
        let t2 = self.affine_text(f2);
        let Some(b1) = self.site_bound(f1, g1, format!("{zn} when {} = 1: {t1}", self.name(d)))
        else {
            return;
        };
        let Some(b2) = self.site_bound(f2, g2, format!("{zn} when {} = 0: {t2}", self.name(d)))
        else {
            return;
        };
        if self.hygiene_da(z, d, (f1, b1, g1.is_some()), (f2, b2, g2.is_some())) {
            return;
        }
        let (m1, big_m1, m2, big_m2) = (b1.lo, b1.hi, b2.lo, b2.hi);
        let dv = Affine::var(d);
        let dn = self.name(d);
        // (m2 - M1) d + z - f2 <= 0
        let r1 = zf.clone().add_scaled(f2, -1.0).add_scaled(&dv, m2 - big_m1);
        self.emit(r1, format!("{dn} = 0 -> {zn} <= {t2}"));
        // (m1 - M2) d - z + f2 <= 0
        let r2 = zf
            .clone()
            .scale(-1.0)
            .add_scaled(f2, 1.0)
            .add_scaled(&dv, m1 - big_m2);
        self.emit(r2, format!("{dn} = 0 -> {zn} >= {t2}"));
        // (m1 - M2)(1 - d) + z - f1 <= 0
        let mut r3 = zf
            .clone()
            .add_scaled(f1, -1.0)
            .add_scaled(&dv, -(m1 - big_m2));
        r3.constant += m1 - big_m2;
        self.emit(r3, format!("{dn} = 1 -> {zn} <= {t1}"));
        // (m2 - M1)(1 - d) - z + f1 <= 0
        let mut r4 = zf
            .scale(-1.0)
            .add_scaled(f1, 1.0)
            .add_scaled(&dv, -(m2 - big_m1));
        r4.constant += m2 - big_m1;
        self.emit(r4, format!("{dn} = 1 -> {zn} >= {t1}"));
    }
}
