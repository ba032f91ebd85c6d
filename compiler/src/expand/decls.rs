//! Declarations: variables with their shapes and bounds, and the never-defined warnings.

use super::*;

impl<'a> Expander<'a> {
    pub(super) fn never_defined(&mut self) {
        for i in 0..self.syms.list.len() {
            let (kind, span, name) = match (self.syms.list[i].kind, &self.varinfo[i]) {
                (SymbolKind::Var(k), Some(_)) => {
                    (k, self.syms.list[i].span, self.syms.list[i].name.clone())
                }
                _ => continue,
            };
            let info = self.varinfo[i].as_ref().unwrap();
            let ids: Vec<VarId> = (info.first..info.first + info.r * info.c).collect();
            let undefined: Vec<VarId> = ids
                .iter()
                .copied()
                .filter(|&v| self.defined[v].is_none() && !self.attempted.contains(&v))
                .collect();
            if undefined.is_empty() {
                continue;
            }
            // a long list is cut after the first few names (a flood says nothing more)
            const SHOWN: usize = 8;
            let which = if undefined.len() == ids.len() {
                format!("`{name}`")
            } else {
                let mut w = undefined
                    .iter()
                    .take(SHOWN)
                    .map(|&v| format!("`{}`", self.vars[v].name))
                    .collect::<Vec<_>>()
                    .join(", ");
                if undefined.len() > SHOWN {
                    w.push_str(&format!(" and {} more", undefined.len() - SHOWN));
                }
                w
            };
            let d = match kind {
                VarKind::State => {
                    Diagnostic::warning(format!("state {which} is never updated"), span)
                        .with_label("no CONTINUOUS or AUTOMATA item updates it")
                        .with_note("its next value is 0 (as in HYSDEL 2)")
                }
                VarKind::Aux => {
                    Diagnostic::warning(format!("auxiliary {which} is never defined"), span)
                        .with_label("declared here, defined by no item")
                        .with_note("it is free: whatever optimises over the MLD chooses its value")
                }
                VarKind::Output => {
                    Diagnostic::warning(format!("output {which} is never defined"), span)
                        .with_label("no OUTPUT item defines it")
                        .with_note("its value is 0")
                }
                VarKind::Input => continue,
            };
            self.err(d);
        }
    }

    // ----- parameters -------------------------------------------------------------------

    pub(super) fn declare_var(&mut self, sym: usize, kind: VarKind) {
        let symbol = self.syms.list[sym].clone();
        let decl = symbol.decl.expect("variables have declarations");
        let (r, c) = if decl.dims.is_empty() {
            (1, 1)
        } else {
            self.dims(&decl.dims).unwrap_or((1, 1))
        };
        let n = r * c;
        let ty = match symbol.ty {
            ScalarType::Real => VarType::Real,
            ScalarType::Bool => VarType::Bool,
        };
        if let Some(v) = &decl.value {
            self.err(
                Diagnostic::error(
                    format!("variable `{}` cannot have a value", symbol.name),
                    v.span,
                )
                .with_label("only parameters take `= value`"),
            );
        }
        let mut lo = vec![
            if ty == VarType::Bool {
                0.0
            } else {
                f64::NEG_INFINITY
            };
            n
        ];
        let mut hi = vec![
            if ty == VarType::Bool {
                1.0
            } else {
                f64::INFINITY
            };
            n
        ];
        let mut declared = false;
        if let Some(b) = &decl.bounds {
            if ty == VarType::Bool {
                self.err(
                    Diagnostic::error(format!("BOOL `{}` cannot have bounds", symbol.name), b.span)
                        .with_label("a Boolean is 0 or 1"),
                );
            } else if let Ok((l, h)) = self.bounds(&symbol.name, &b.rows, n, b.span) {
                for k in 0..n {
                    if l[k] > h[k] {
                        let which = if n > 1 {
                            format!("`{}`", elem_name(&symbol.name, r, c, k))
                        } else {
                            format!("`{}`", symbol.name)
                        };
                        let span = if b.rows.len() == n {
                            b.rows[k].0.span.join(b.rows[k].1.span)
                        } else {
                            b.span
                        };
                        self.err(
                            Diagnostic::error(
                                format!(
                                    "lower bound {} of {which} is larger than its upper bound {}",
                                    fmt_num(l[k]),
                                    fmt_num(h[k])
                                ),
                                span,
                            )
                            .with_label("empty interval")
                            .with_note("write the bounds as [lower, upper]"),
                        );
                    }
                }
                lo = l;
                hi = h;
                declared = true;
            }
        }
        let first = self.vars.len();
        for k in 0..n {
            self.vars.push(ir::Var {
                name: if decl.dims.is_empty() {
                    symbol.name.clone()
                } else {
                    elem_name(&symbol.name, r, c, k)
                },
                kind,
                ty,
                lo: lo[k],
                hi: hi[k],
                declared_bounds: declared,
                span: decl.span,
            });
        }
        self.varinfo[sym] = Some(VarInfo { first, r, c });
    }

    pub(super) fn bounds(
        &mut self,
        name: &str,
        rows: &[(Expr, Expr)],
        n: usize,
        span: Span,
    ) -> R<(Vec<f64>, Vec<f64>)> {
        let saved = std::mem::replace(&mut self.ctx, Ctx::Bound);
        let res = self.bounds_inner(name, rows, n, span);
        self.ctx = saved;
        res
    }

    pub(super) fn bounds_inner(
        &mut self,
        name: &str,
        rows: &[(Expr, Expr)],
        n: usize,
        span: Span,
    ) -> R<(Vec<f64>, Vec<f64>)> {
        let mut lo = Vec::new();
        let mut hi = Vec::new();
        let mut failed = false;
        for (l, h) in rows {
            for (e, out) in [(l, &mut lo), (h, &mut hi)] {
                match self.eval(e) {
                    Ok(v) => {
                        if !v.is_real() {
                            self.err(
                                Diagnostic::error("a bound must be a number", e.span)
                                    .with_label("BOOL"),
                            );
                            failed = true;
                            continue;
                        }
                        if !v.is_const() {
                            failed = true;
                            continue;
                        }
                        for s in &v.d {
                            if let S::R(a) = s {
                                out.push(a.constant);
                            }
                        }
                    }
                    Err(()) => failed = true,
                }
            }
        }
        if failed {
            return Err(());
        }
        let expand = |v: Vec<f64>| if v.len() == 1 { vec![v[0]; n] } else { v };
        let (lo, hi) = (expand(lo), expand(hi));
        if lo.len() != n || hi.len() != n {
            self.err(
                Diagnostic::error(
                    format!(
                        "`{name}` has {n} element{} but its bounds give {} lower and {} upper values",
                        if n == 1 { "" } else { "s" },
                        lo.len(),
                        hi.len()
                    ),
                    span,
                )
                .with_label("dimension mismatch")
                .with_note("give one row `lo, hi` for all elements, or one row per element"),
            );
            return Err(());
        }
        Ok((lo, hi))
    }

    // ----- expressions --------------------------------------------------------------------

    pub(super) fn var_val(&self, sym: usize) -> Option<Val> {
        let info = self.varinfo[sym].as_ref()?;
        let ty = self.syms.list[sym].ty;
        let d = (0..info.r * info.c)
            .map(|k| {
                let v = info.first + k;
                match ty {
                    ScalarType::Real => S::R(Affine::var(v)),
                    ScalarType::Bool => S::B(BoolExpr::Var(v)),
                }
            })
            .collect();
        Some(Val {
            r: info.r,
            c: info.c,
            d,
        })
    }
}
