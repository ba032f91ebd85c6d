//! Statements: FOR loops and the items of every section (AD, DA, LOGIC, LINEAR, CONTINUOUS,
//! AUTOMATA, MUST, OUTPUT) to scalar IR items.

use super::*;

impl<'a> Expander<'a> {
    pub(super) fn stmt(&mut self, section: SectionKind, s: &Stmt) {
        match s {
            Stmt::For(l) => {
                let vals = match &l.range.kind {
                    ExprKind::Range { start, step, end } => {
                        self.range(start, step.as_deref(), end, l.range.span)
                    }
                    _ => {
                        let saved = self.ctx;
                        self.ctx = Ctx::Const("a FOR range");
                        let v = self.eval(&l.range);
                        self.ctx = saved;
                        v.and_then(|v| {
                            if v.is_real() && v.is_const() {
                                Ok(v.d
                                    .iter()
                                    .map(|s| if let S::R(a) = s { a.constant } else { 0.0 })
                                    .collect())
                            } else {
                                self.err(Diagnostic::error(
                                    "a FOR range must be constant numbers",
                                    l.range.span,
                                ));
                                Err(())
                            }
                        })
                    }
                };
                let Ok(vals) = vals else { return };
                if vals.is_empty() {
                    self.err(
                        Diagnostic::error(format!("the FOR range `{}` is empty", expr_text(&l.range)), l.range.span)
                            .with_label("no values")
                            .with_note("the loop body would never be used; check the range (a descending range needs a negative step)"),
                    );
                    return;
                }
                for v in vals {
                    if self.past_item_limit(l.range.span) {
                        return;
                    }
                    self.loops.push((l.var.name.clone(), v));
                    for s in &l.body {
                        self.stmt(section, s);
                    }
                    self.loops.pop();
                }
            }
            Stmt::Item(Item::Assign(a)) => {
                if section == SectionKind::Must {
                    self.err(
                        Diagnostic::error("a MUST item is a constraint, not an assignment", a.span)
                            .with_label("`=` here")
                            .with_note("write `==` for an equality constraint"),
                    );
                    return;
                }
                let _ = self.assign(section, a);
            }
            Stmt::Item(Item::Must(m)) => {
                if section != SectionKind::Must {
                    self.err(
                        Diagnostic::error(
                            format!(
                                "a {} item must be an assignment `lhs = ...;`",
                                section.keyword()
                            ),
                            m.span,
                        )
                        .with_label("no `=`"),
                    );
                    return;
                }
                let _ = self.must(&m.expr, m.span);
            }
        }
    }

    pub(super) fn source(&self, section: SectionKind, span: Span, text: String) -> Source {
        Source {
            section,
            line: self.line(span),
            span,
            text,
        }
    }

    pub(super) fn push_item(&mut self, section: SectionKind, span: Span, kind: ItemKind) {
        let text = self.item_text(&kind);
        let source = self.source(section, span, text);
        self.items.push(ir::Item { kind, source });
    }

    pub(super) fn item_text(&self, k: &ItemKind) -> String {
        let v = &self.vars;
        let n = |i: VarId| v[i].name.clone();
        match k {
            ItemKind::Ad { d, h, .. } => format!("{} = {} <= 0", n(*d), fmt_affine(h, v)),
            ItemKind::Da {
                z,
                cond,
                then,
                otherwise,
                ..
            } => format!(
                "{} = IF {} THEN {} ELSE {}",
                n(*z),
                fmt_bool(cond, v),
                fmt_affine(then, v),
                fmt_affine(otherwise, v)
            ),
            ItemKind::Logic { d, expr } => format!("{} = {}", n(*d), fmt_bool(expr, v)),
            ItemKind::Linear { z, f } => format!("{} = {}", n(*z), fmt_affine(f, v)),
            ItemKind::Continuous { x, f } => format!("{}(k+1) = {}", n(*x), fmt_affine(f, v)),
            ItemKind::Automata { x, expr } => format!("{}(k+1) = {}", n(*x), fmt_bool(expr, v)),
            ItemKind::MustAffine { f, rel } => format!("{} {} 0", fmt_affine(f, v), rel_text(*rel)),
            ItemKind::MustLogic { expr } => fmt_bool(expr, v),
            ItemKind::OutputReal { y, f } => format!("{} = {}", n(*y), fmt_affine(f, v)),
            ItemKind::OutputBool { y, expr } => format!("{} = {}", n(*y), fmt_bool(expr, v)),
        }
    }

    /// The scalar variables of a left-hand side, checked for kind and type.
    pub(super) fn lhs(
        &mut self,
        section: SectionKind,
        lv: &LValue,
    ) -> R<(Vec<VarId>, usize, usize, VarType)> {
        let name = &lv.name.name;
        let Some(sym) = self.syms.get(name) else {
            self.undefined(name, lv.name.span);
            return Err(());
        };
        let symbol = self.syms.list[sym].clone();
        let SymbolKind::Var(kind) = symbol.kind else {
            self.err(
                Diagnostic::error(
                    format!("lhs `{name}` is a parameter, not a variable"),
                    lv.name.span,
                )
                .with_secondary(symbol.span, "declared as a parameter")
                .with_note(format!(
                    "{} defines {}",
                    section.keyword(),
                    expected_lhs(section)
                )),
            );
            return Err(());
        };
        let ty = if symbol.ty == ScalarType::Real {
            VarType::Real
        } else {
            VarType::Bool
        };
        let ok = match section {
            SectionKind::Ad | SectionKind::Logic => kind == VarKind::Aux && ty == VarType::Bool,
            SectionKind::Da | SectionKind::Linear => kind == VarKind::Aux && ty == VarType::Real,
            SectionKind::Continuous => kind == VarKind::State && ty == VarType::Real,
            SectionKind::Automata => kind == VarKind::State && ty == VarType::Bool,
            SectionKind::Output => kind == VarKind::Output,
            SectionKind::Must | SectionKind::Aux => false,
        };
        if !ok {
            let what = format!(
                "{} {}",
                if ty == VarType::Real { "REAL" } else { "BOOL" },
                kind_noun(kind)
            );
            let mut d = Diagnostic::error(
                format!(
                    "lhs `{name}` is not {}: it is a {what}",
                    expected_lhs(section)
                ),
                lv.name.span,
            )
            .with_label(format!(
                "{} defines {}",
                section.keyword(),
                expected_lhs(section)
            ))
            .with_secondary(symbol.span, format!("declared here as a {what}"));
            if let Some(better) = section_for(kind, ty) {
                d = d.with_note(format!("a {what} is defined in {better}"));
            }
            self.err(d);
            return Err(());
        }
        let val = self.var_val(sym).ok_or(())?;
        let (sel, lin) = if lv.indices.is_empty() {
            let n = val.len();
            (val, (0..n).collect::<Vec<_>>())
        } else {
            self.select(&val, name, &lv.indices, lv.span)?
        };
        let first = self.varinfo[sym].as_ref().map(|i| i.first).unwrap_or(0);
        let ids: Vec<VarId> = lin.iter().map(|k| first + k).collect();
        self.attempted.extend(ids.iter().copied());
        Ok((ids, sel.r, sel.c, ty))
    }

    /// `(REAL c)` of a compound Boolean expression `c`: a new BOOL aux `_cast<k>` defined by
    /// the LOGIC item `_cast<k> = c`, so the cast is the 0/1 value of that aux.
    pub(super) fn cast_aux(&mut self, expr: BoolExpr, span: Span) -> VarId {
        let v = self.vars.len();
        let k = self
            .vars
            .iter()
            .filter(|x| x.name.starts_with("_cast"))
            .count()
            + 1;
        self.vars.push(ir::Var {
            name: format!("_cast{k}"),
            kind: VarKind::Aux,
            ty: VarType::Bool,
            lo: 0.0,
            hi: 1.0,
            declared_bounds: false,
            span,
        });
        self.defined.push(Some(span));
        self.attempted.insert(v);
        self.push_item(SectionKind::Logic, span, ItemKind::Logic { d: v, expr });
        v
    }

    pub(super) fn mark_defined(&mut self, v: VarId, span: Span, section: SectionKind) -> R<()> {
        if let Some(first) = self.defined[v] {
            let name = self.vars[v].name.clone();
            self.err(
                Diagnostic::error(format!("`{name}` is defined twice"), span)
                    .with_label(format!("defined again here ({})", section.keyword()))
                    .with_secondary(first, "first defined here")
                    .with_note("a variable is defined by exactly one item"),
            );
            return Err(());
        }
        self.defined[v] = Some(span);
        Ok(())
    }

    /// Elements of `v` for an lhs of `n` elements shaped (r, c): equal shapes, or a scalar.
    pub(super) fn fit(
        &mut self,
        v: &Val,
        n: usize,
        r: usize,
        c: usize,
        e: &Expr,
        lv: &LValue,
    ) -> R<()> {
        if v.is_scalar()
            || (v.r == r && v.c == c)
            || (v.len() == n && (v.r == 1 || v.c == 1) && (r == 1 || c == 1))
        {
            return Ok(());
        }
        self.err(
            Diagnostic::error(
                format!(
                    "dimension mismatch: `{}` is {} but the right-hand side is {}",
                    expr_text_lv(lv),
                    shape_text(r, c),
                    v.shape()
                ),
                e.span,
            )
            .with_label(format!("this is {}", v.shape()))
            .with_secondary(lv.span, format!("this is {}", shape_text(r, c))),
        );
        Err(())
    }

    pub(super) fn assign(&mut self, section: SectionKind, a: &dsl::ast::Assign) -> R<()> {
        let lhs = self.lhs(section, &a.lhs);
        let rhs = strip_parens(&a.rhs);
        if let (Some(lb), false) = (&a.legacy_bounds, section == SectionKind::Ad) {
            self.err(
                Diagnostic::error(
                    "a `[min, max, eps]` list after an item is allowed only in AD",
                    lb.span,
                )
                .with_note("in DA it may follow the THEN and ELSE values"),
            );
        }
        match section {
            SectionKind::Ad => self.ad(a, rhs, lhs),
            SectionKind::Da => self.da(a, rhs, lhs),
            _ => {
                let v = self.eval(&a.rhs);
                let (ids, r, c, ty) = lhs?;
                let v = v?;
                let want_real = ty == VarType::Real;
                if v.is_real() != want_real
                    || !(v.is_real() || v.d.iter().all(|s| matches!(s, S::B(_))))
                {
                    let lname = expr_text_lv(&a.lhs);
                    let d = if want_real {
                        Diagnostic::error(
                            format!("`{lname}` is REAL but the right-hand side is BOOL"),
                            a.rhs.span,
                        )
                        .with_label("a Boolean expression")
                        .with_note(format!(
                            "write `(REAL {})` to use it as 0/1",
                            expr_text(&a.rhs)
                        ))
                    } else {
                        let mut d = Diagnostic::error(
                            format!("`{lname}` is BOOL but the right-hand side is REAL"),
                            a.rhs.span,
                        )
                        .with_label("a real expression");
                        if let ExprKind::Name(id) = &rhs.kind {
                            if let Some(s) = self.syms.get(&id.name) {
                                if self.syms.list[s].kind == SymbolKind::Param {
                                    d.message = format!(
                                        "REAL parameter `{}` in a logic expression",
                                        id.name
                                    );
                                }
                            }
                        }
                        d.with_note("a Boolean comes from TRUE/FALSE, Boolean variables, or a comparison in AD")
                    };
                    self.err(d);
                    return Err(());
                }
                self.fit(&v, ids.len(), r, c, &a.rhs, &a.lhs)?;
                for (k, &id) in ids.iter().enumerate() {
                    let s = if v.is_scalar() { &v.d[0] } else { &v.d[k] };
                    let kind = match (section, s) {
                        (SectionKind::Logic, S::B(b)) => ItemKind::Logic {
                            d: id,
                            expr: b.clone(),
                        },
                        (SectionKind::Automata, S::B(b)) => ItemKind::Automata {
                            x: id,
                            expr: b.clone(),
                        },
                        (SectionKind::Output, S::B(b)) => ItemKind::OutputBool {
                            y: id,
                            expr: b.clone(),
                        },
                        (SectionKind::Linear, S::R(f)) => ItemKind::Linear {
                            z: id,
                            f: f.clone(),
                        },
                        (SectionKind::Continuous, S::R(f)) => ItemKind::Continuous {
                            x: id,
                            f: f.clone(),
                        },
                        (SectionKind::Output, S::R(f)) => ItemKind::OutputReal {
                            y: id,
                            f: f.clone(),
                        },
                        _ => continue,
                    };
                    if self.mark_defined(id, a.span, section).is_ok() {
                        self.push_item(section, a.span, kind);
                    }
                }
                Ok(())
            }
        }
    }

    pub(super) fn legacy(&mut self, lb: &LegacyBounds) -> R<BoundsOverride> {
        let saved = std::mem::replace(&mut self.ctx, Ctx::Const("an entry of `[min, max, eps]`"));
        let res = (|| {
            let mn = self.eval(&lb.min);
            let mx = self.eval(&lb.max);
            let ep = lb.eps.as_ref().map(|e| self.eval(e));
            let mut min = self.const_real_scalar(&mn?, &lb.min, "an entry of `[min, max, eps]`")?;
            let mut max = self.const_real_scalar(&mx?, &lb.max, "an entry of `[min, max, eps]`")?;
            let eps = match (ep, &lb.eps) {
                (Some(v), Some(e)) => {
                    Some(self.const_real_scalar(&v?, e, "an entry of `[min, max, eps]`")?)
                }
                _ => None,
            };
            if min > max {
                self.err(
                    Diagnostic::warning(
                        format!(
                            "`[min, max]` is reversed ({} > {}); used as [{}, {}]",
                            fmt_num(min),
                            fmt_num(max),
                            fmt_num(max),
                            fmt_num(min)
                        ),
                        lb.span,
                    )
                    .with_label("min above max: swapped"),
                );
                std::mem::swap(&mut min, &mut max);
            }
            if let Some(e) = eps {
                if e.is_nan() || e < 0.0 {
                    self.err(Diagnostic::error(
                        "the eps of `[min, max, eps]` must not be negative",
                        lb.span,
                    ));
                    return Err(());
                }
            }
            Ok(BoundsOverride { min, max, eps })
        })();
        self.ctx = saved;
        res
    }

    pub(super) fn ad(
        &mut self,
        a: &dsl::ast::Assign,
        rhs: &Expr,
        lhs: R<(Vec<VarId>, usize, usize, VarType)>,
    ) -> R<()> {
        let ExprKind::Binary { op, lhs: f, rhs: g } = &rhs.kind else {
            let _ = self.eval(&a.rhs);
            self.err(
                Diagnostic::error(
                    "an AD item needs a comparison: `d = f <= g;` (or >=, <, >)",
                    a.rhs.span,
                )
                .with_label("not a comparison")
                .with_note("a Boolean combination of variables is defined in LOGIC"),
            );
            return Err(());
        };
        let rel = match op {
            BinaryOp::Le => Rel::Le,
            BinaryOp::Ge => Rel::Ge,
            BinaryOp::Lt => Rel::Lt,
            BinaryOp::Gt => Rel::Gt,
            BinaryOp::Eq => {
                self.err(
                    Diagnostic::error(
                        "an AD condition is `<=`, `>=`, `<` or `>`, not `==`",
                        rhs.span,
                    )
                    .with_label("equality condition")
                    .with_note("write two AD items (f <= g and f >= g) and combine them in LOGIC"),
                );
                return Err(());
            }
            _ => {
                let _ = self.eval(&a.rhs);
                self.err(
                    Diagnostic::error(
                        "an AD item needs a single comparison `f <= g` (or >=, <, >)",
                        a.rhs.span,
                    )
                    .with_label("not a single comparison")
                    .with_note("combine conditions in LOGIC, one AD item per comparison"),
                );
                return Err(());
            }
        };
        if matches!(
            strip_parens_kind(f),
            ExprKind::Binary {
                op: BinaryOp::Le | BinaryOp::Ge | BinaryOp::Lt | BinaryOp::Gt,
                ..
            }
        ) {
            self.err(
                Diagnostic::error(
                    "an AD item needs a single comparison, not a chain",
                    a.rhs.span,
                )
                .with_label("chained comparison")
                .with_note("use one AD item per comparison and combine them in LOGIC"),
            );
            return Err(());
        }
        let fv = self.eval(f);
        let gv = self.eval(g);
        let given = match &a.legacy_bounds {
            None => Ok(None),
            Some(lb) => {
                let zero_rhs =
                    matches!(strip_parens_kind(g), ExprKind::Number { value, .. } if *value == 0.0);
                if !zero_rhs || !matches!(rel, Rel::Le | Rel::Ge) {
                    self.err(
                        Diagnostic::error("the deprecated `[min, max, eps]` list needs the form `d = f <= 0 [min, max, eps];`", lb.span)
                            .with_secondary(rhs.span, "compare with a literal 0 using <= or >="),
                    );
                    Err(())
                } else {
                    self.legacy(lb).map(|b| {
                        Some(if rel == Rel::Ge {
                            BoundsOverride {
                                min: -b.max,
                                max: -b.min,
                                eps: b.eps,
                            }
                        } else {
                            b
                        })
                    })
                }
            }
        };
        let (ids, r, c, _) = lhs?;
        let (fv, gv, given) = (fv?, gv?, given?);
        self.need_real(&fv, f)?;
        self.need_real(&gv, g)?;
        let (hr, hc) = self.broadcast(op.symbol(), &fv, &gv, rhs, f, g)?;
        let hv = Val {
            r: hr,
            c: hc,
            d: vec![S::R(Affine::default()); hr * hc],
        };
        self.fit(&hv, ids.len(), r, c, &a.rhs, &a.lhs)?;
        let eps = self.mld_epsilon;
        for (k, &id) in ids.iter().enumerate() {
            let kk = if hv.is_scalar() { 0 } else { k };
            let diff = real_at(&fv, kk).clone().add_scaled(real_at(&gv, kk), -1.0);
            let h = match rel {
                Rel::Le => diff,
                Rel::Ge => diff.scale(-1.0),
                Rel::Lt => diff.add_scaled(&Affine::constant(eps), 1.0),
                _ => diff.scale(-1.0).add_scaled(&Affine::constant(eps), 1.0),
            };
            if h.terms.is_empty() {
                let name = self.vars[id].name.clone();
                self.err(
                    Diagnostic::warning(
                        format!(
                            "the condition of `{name}` is constant: `{name}` is always {}",
                            if h.constant <= 0.0 { "TRUE" } else { "FALSE" }
                        ),
                        rhs.span,
                    )
                    .with_label("no variable in this comparison"),
                );
            }
            if self.mark_defined(id, a.span, SectionKind::Ad).is_ok() {
                self.push_item(SectionKind::Ad, a.span, ItemKind::Ad { d: id, h, given });
            }
        }
        Ok(())
    }

    pub(super) fn da(
        &mut self,
        a: &dsl::ast::Assign,
        rhs: &Expr,
        lhs: R<(Vec<VarId>, usize, usize, VarType)>,
    ) -> R<()> {
        let ExprKind::IfThenElse {
            cond,
            then,
            then_bounds,
            otherwise,
            else_bounds,
        } = &rhs.kind
        else {
            let _ = self.eval(&a.rhs);
            self.err(
                Diagnostic::error("a DA item needs `{ IF c THEN f ELSE g }`", a.rhs.span)
                    .with_label("not an IF")
                    .with_note("an affine definition without a condition belongs in LINEAR"),
            );
            return Err(());
        };
        let cv = self.eval(cond);
        self.in_da_branch = true;
        let tv = self.eval(then);
        let ov = otherwise.as_ref().map(|o| self.eval(o));
        self.in_da_branch = false;
        let tg = then_bounds.as_ref().map(|b| self.legacy(b));
        let og = else_bounds.as_ref().map(|b| self.legacy(b));
        let (ids, r, c, _) = lhs?;
        let cv = cv?;
        let tv = tv?;
        let ov = match ov {
            Some(v) => Some(v?),
            None => None,
        };
        let tg = tg.transpose()?;
        let og = og.transpose()?;
        let cr = self.need_bool(&cv, cond);
        let tr = self.need_real(&tv, then);
        let or_ = match (&ov, otherwise) {
            (Some(v), Some(o)) => self.need_real(v, o),
            _ => Ok(()),
        };
        cr?;
        tr?;
        or_?;
        let ov = ov.unwrap_or_else(|| Val::real(0.0));
        self.fit(&cv, ids.len(), r, c, cond, &a.lhs)?;
        self.fit(&tv, ids.len(), r, c, then, &a.lhs)?;
        if let Some(o) = otherwise {
            self.fit(&ov, ids.len(), r, c, o, &a.lhs)?;
        }
        for (k, &id) in ids.iter().enumerate() {
            let at = |v: &Val| {
                if v.is_scalar() {
                    v.d[0].clone()
                } else {
                    v.d[k].clone()
                }
            };
            let (S::B(cb), S::R(t), S::R(o)) = (at(&cv), at(&tv), at(&ov)) else {
                continue;
            };
            if self.mark_defined(id, a.span, SectionKind::Da).is_ok() {
                self.push_item(
                    SectionKind::Da,
                    a.span,
                    ItemKind::Da {
                        z: id,
                        cond: cb,
                        then: t,
                        then_given: tg,
                        otherwise: o,
                        else_given: og,
                    },
                );
            }
        }
        Ok(())
    }

    pub(super) fn must(&mut self, e: &Expr, span: Span) -> R<()> {
        let top = strip_parens(e);
        if let ExprKind::Binary {
            op: BinaryOp::Le | BinaryOp::Ge | BinaryOp::Lt | BinaryOp::Gt | BinaryOp::Eq,
            ..
        } = &top.kind
        {
            // A relation, possibly chained: collect operands (parenthesised relations are not chained).
            let mut operands: Vec<&Expr> = Vec::new();
            let mut ops: Vec<BinaryOp> = Vec::new();
            let mut cur = top;
            while let ExprKind::Binary {
                op: op @ (BinaryOp::Le | BinaryOp::Ge | BinaryOp::Lt | BinaryOp::Gt | BinaryOp::Eq),
                lhs,
                rhs,
            } = &cur.kind
            {
                operands.push(rhs);
                ops.push(*op);
                cur = lhs;
            }
            operands.push(cur);
            operands.reverse();
            ops.reverse();
            let vals: Vec<R<Val>> = operands.iter().map(|o| self.eval(o)).collect();
            let vals: Vec<Val> = vals.into_iter().collect::<R<Vec<_>>>()?;
            if vals.iter().all(|v| v.is_real()) {
                if let Some(k) = ops
                    .iter()
                    .position(|o| matches!(o, BinaryOp::Lt | BinaryOp::Gt))
                {
                    self.err(
                        Diagnostic::error(
                            format!(
                                "a strict inequality `{}` cannot be a MUST constraint",
                                ops[k].symbol()
                            ),
                            top.span,
                        )
                        .with_label("strict comparison")
                        .with_note("use `<=` or `>=` (with a margin if needed)"),
                    );
                    return Err(());
                }
                for (k, op) in ops.iter().enumerate() {
                    let (a, b) = (&vals[k], &vals[k + 1]);
                    let (r, c) =
                        self.broadcast(op.symbol(), a, b, top, operands[k], operands[k + 1])?;
                    for i in 0..r * c {
                        let diff = real_at(a, i).clone().add_scaled(real_at(b, i), -1.0);
                        let (f, rel) = match op {
                            BinaryOp::Le => (diff, Rel::Le),
                            BinaryOp::Ge => (diff.scale(-1.0), Rel::Le),
                            _ => (diff, Rel::Eq),
                        };
                        if f.terms.is_empty() {
                            let holds = if rel == Rel::Le {
                                f.constant <= 0.0
                            } else {
                                f.constant == 0.0
                            };
                            self.err(
                                Diagnostic::warning(
                                    format!(
                                        "this MUST item is always {}",
                                        if holds { "true" } else { "false" }
                                    ),
                                    top.span,
                                )
                                .with_label("no variable in this constraint"),
                            );
                        }
                        self.push_item(SectionKind::Must, span, ItemKind::MustAffine { f, rel });
                    }
                }
                return Ok(());
            }
            if ops.len() > 1 {
                self.err(Diagnostic::error(
                    "a chained comparison needs real operands",
                    top.span,
                ));
                return Err(());
            }
        }
        let v = self.eval(e)?;
        self.need_bool(&v, e)?;
        for s in v.d {
            if let S::B(b) = s {
                if let BoolExpr::Const(x) = b {
                    self.err(
                        Diagnostic::warning(
                            format!(
                                "this MUST item is always {}",
                                if x { "true" } else { "false" }
                            ),
                            top.span,
                        )
                        .with_label("logic expression with a constant value"),
                    );
                }
                if contains_strict(&b) && matches!(b, BoolExpr::Cmp(..)) {
                    self.err(Diagnostic::error(
                        "a strict inequality cannot be a MUST constraint",
                        top.span,
                    ));
                    return Err(());
                }
                self.push_item(SectionKind::Must, span, ItemKind::MustLogic { expr: b });
            }
        }
        Ok(())
    }
}

pub(super) fn expected_lhs(s: SectionKind) -> &'static str {
    match s {
        SectionKind::Ad | SectionKind::Logic => "a BOOL auxiliary variable",
        SectionKind::Da | SectionKind::Linear => "a REAL auxiliary variable",
        SectionKind::Continuous => "a REAL state",
        SectionKind::Automata => "a BOOL state",
        SectionKind::Output => "an output",
        SectionKind::Must | SectionKind::Aux => "nothing",
    }
}

pub(super) fn kind_noun(k: VarKind) -> &'static str {
    match k {
        VarKind::State => "state",
        VarKind::Input => "input",
        VarKind::Output => "output",
        VarKind::Aux => "auxiliary variable",
    }
}

pub(super) fn section_for(k: VarKind, ty: VarType) -> Option<&'static str> {
    match (k, ty) {
        (VarKind::State, VarType::Real) => Some("CONTINUOUS"),
        (VarKind::State, VarType::Bool) => Some("AUTOMATA"),
        (VarKind::Output, _) => Some("OUTPUT"),
        (VarKind::Aux, VarType::Real) => Some("LINEAR or DA"),
        (VarKind::Aux, VarType::Bool) => Some("LOGIC or AD"),
        (VarKind::Input, _) => None,
    }
}

impl Expander<'_> {
    /// True when the expanded model has grown past `Limits::max_items` (reported once, at the
    /// FOR loop that went past it).
    fn past_item_limit(&mut self, span: Span) -> bool {
        let max = self.opts.limits.max_items;
        if self.items.len() + self.vars.len() <= max {
            return false;
        }
        if !self.item_limit_reported {
            self.item_limit_reported = true;
            self.err(
                Diagnostic::error(
                    format!(
                        "the expanded model is past the limit of {max} scalar variables and items"
                    ),
                    span,
                )
                .with_label("this loop went past it")
                .with_note("the limit is `--max-items` (compiler::Options::limits)"),
            );
        }
        true
    }
}
