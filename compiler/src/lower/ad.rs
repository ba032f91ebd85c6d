//! AD: `d <-> [h <= 0]` with `M`, `m` the upper and lower bound of `h` and `eps` the
//! tolerance: `h <= M (1 - d)` and `h >= eps + (m - eps) d`. Also the binaries the compiler
//! adds for comparisons inside logic expressions, DA conditions and mixed MUST items.

use super::Ctx;
use crate::ir::{Affine, BoundsOverride, Rel, VarId, VarKind, VarType};
use crate::logic::{Lit, Nnf};
use dsl::diagnostic::Diagnostic;

impl Ctx<'_> {
    /// Given `[min, max]` of a deprecated bounds list, swapped with a warning when reversed.
    pub(crate) fn given_pair(&mut self, g: &Option<BoundsOverride>) -> Option<(f64, f64)> {
        let g = (*g)?;
        if g.min > g.max {
            let it = self.item();
            self.diags.push(
                Diagnostic::warning(
                    format!(
                        "the given bounds [{}, {}] are reversed; using [{}, {}]",
                        crate::print::listing_num(g.min),
                        crate::print::listing_num(g.max),
                        crate::print::listing_num(g.max),
                        crate::print::listing_num(g.min)
                    ),
                    it.source.span,
                )
                .with_label("min larger than max"),
            );
            Some((g.max, g.min))
        } else {
            Some((g.min, g.max))
        }
    }

    /// Lower the AD item `d <-> [h <= 0]`.
    pub(crate) fn lower_ad(&mut self, d: VarId, h: &Affine, given: &Option<BoundsOverride>) {
        if !self.expect_var(d, VarType::Bool, &[VarKind::Aux]) {
            return;
        }
        let g = self.given_pair(given);
        let eps = given.and_then(|g| g.eps).unwrap_or(self.eps);
        self.ad_rows(d, h, g, eps, "");
    }

    /// The two rows of `d <-> [h <= 0]`; `label` prefixes the part text (for added binaries).
    pub(crate) fn ad_rows(
        &mut self,
        d: usize,
        h: &Affine,
        given: Option<(f64, f64)>,
        eps: f64,
        label: &str,
    ) {
        let htext = self.affine_text(h);
        let Some(b) = self.site_bound(h, given, format!("h = {htext}")) else {
            return;
        };
        self.hygiene_ad(d, h, b, eps, given.is_some());
        let (m, big_m) = (b.lo, b.hi);
        let dn = self.name(d);
        if big_m <= 0.0 || m > 0.0 {
            let it = self.item();
            let (val, why) = if big_m <= 0.0 {
                (
                    1,
                    format!("{htext} <= {} <= 0", crate::print::listing_num(big_m)),
                )
            } else {
                (
                    0,
                    format!("{htext} >= {} > 0", crate::print::listing_num(m)),
                )
            };
            self.diags.push(
                Diagnostic::warning(
                    format!(
                        "the condition of `{dn}` is always {} within the bounds ({why}): `{dn}` is always {val}",
                        if val == 1 { "true" } else { "false" }
                    ),
                    it.source.span,
                )
                .with_label("constant condition"),
            );
        }
        // h + M d - M <= 0
        let mut r1 = h.clone().add_scaled(&Affine::var(d), big_m);
        r1.constant -= big_m;
        self.emit(
            r1,
            format!(
                "{label}{dn} = 1 -> {htext} <= 0 (M = {})",
                crate::print::listing_num(big_m)
            ),
        );
        // -h + (m - eps) d + eps <= 0
        let mut r2 = h.clone().scale(-1.0).add_scaled(&Affine::var(d), m - eps);
        r2.constant += eps;
        self.emit(
            r2,
            format!(
                "{label}{dn} = 0 -> {htext} >= {} (m = {})",
                crate::print::listing_num(eps),
                crate::print::listing_num(m)
            ),
        );
    }

    /// A formula equivalent to the comparison `[f rel 0]`: a constant, or the literal of a
    /// binary defined by AD rows (shared between identical comparisons).
    pub(crate) fn cmp_nnf(&mut self, f: &Affine, rel: Rel) -> Nnf {
        let f = f.clone().normalize();
        let h = match rel {
            Rel::Le => f,
            Rel::Ge => f.scale(-1.0),
            Rel::Lt => {
                let mut h = f;
                h.constant += self.eps;
                h
            }
            Rel::Gt => {
                let mut h = f.scale(-1.0);
                h.constant += self.eps;
                h
            }
            Rel::Eq => {
                let a = self.cmp_nnf(&f, Rel::Le);
                let b = self.cmp_nnf(&f, Rel::Ge);
                return Nnf::and(vec![a, b]);
            }
        };
        if h.terms.is_empty() {
            return Nnf::Const(h.constant <= 0.0);
        }
        let key = (
            h.terms
                .iter()
                .map(|&(v, c)| (v, super::f64_key(c)))
                .collect::<Vec<_>>(),
            super::f64_key(h.constant),
        );
        if let Some(&c) = self.cmp_memo.get(&key) {
            return Nnf::Lit(Lit::pos(c));
        }
        let meaning = format!("[{} <= 0]", self.affine_text(&h));
        let c = self.new_binary("_ad", meaning.clone());
        self.cmp_memo.insert(key, c);
        let label = format!("{} <-> {meaning}: ", self.name(c));
        let eps = self.eps;
        self.ad_rows(c, &h, None, eps, &label);
        Nnf::Lit(Lit::pos(c))
    }
}
