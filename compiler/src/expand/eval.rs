//! Evaluation of expressions to values: names, operators with broadcasting, affinity,
//! matrices, indices and selections.

use super::*;

impl<'a> Expander<'a> {
    /// The value of a declared name used in an expression.
    pub(super) fn name_value(&mut self, sym: usize, span: Span) -> R<Val> {
        let symbol = self.syms.list[sym].clone();
        match symbol.kind {
            SymbolKind::Param => self.param_value(sym),
            SymbolKind::Var(kind) => {
                match self.ctx {
                    Ctx::Item => {}
                    Ctx::Param(p) => {
                        let pname = self.syms.list[p].name.clone();
                        self.err(
                            Diagnostic::error(
                                format!(
                                    "parameter `{pname}` is defined using the variable `{}`",
                                    symbol.name
                                ),
                                span,
                            )
                            .with_label("a variable")
                            .with_secondary(symbol.span, "declared here")
                            .with_note("a parameter's value must be constant"),
                        );
                        return Err(());
                    }
                    Ctx::Bound => {
                        self.err(
                            Diagnostic::error(
                                format!(
                                    "bounds must be constant, but `{}` is a variable",
                                    symbol.name
                                ),
                                span,
                            )
                            .with_label("a variable"),
                        );
                        return Err(());
                    }
                    Ctx::Const(what) => {
                        self.err(
                            Diagnostic::error(
                                format!(
                                    "{what} must be constant, but `{}` is a variable",
                                    symbol.name
                                ),
                                span,
                            )
                            .with_label("a variable"),
                        );
                        return Err(());
                    }
                }
                if kind == VarKind::Output {
                    self.err(
                        Diagnostic::error(format!("the output `{}` is read here", symbol.name), span)
                            .with_label("outputs may not be read")
                            .with_secondary(symbol.span, "declared as an output")
                            .with_note("use the expression that defines it, or an AUX variable defined in LINEAR/LOGIC"),
                    );
                    return Err(());
                }
                self.var_val(sym).ok_or(())
            }
        }
    }

    pub(super) fn undefined(&mut self, name: &str, span: Span) {
        let mut d =
            Diagnostic::error(format!("`{name}` is not declared"), span).with_label("unknown name");
        if let Some(s) = resolve::suggest(&self.syms, name) {
            d = d.with_note(format!("did you mean `{s}`?"));
        }
        self.err(d);
    }

    pub(super) fn eval(&mut self, e: &Expr) -> R<Val> {
        match &e.kind {
            ExprKind::Number { value, .. } => {
                if !value.is_finite() {
                    self.err(
                        Diagnostic::error("this number is too large (inf)", e.span)
                            .with_label("not finite"),
                    );
                    return Err(());
                }
                Ok(Val::real(*value))
            }
            ExprKind::Bool(b) => Ok(Val::scalar(S::B(BoolExpr::Const(*b)))),
            ExprKind::Name(id) => {
                if let Some((_, v)) = self.loops.iter().rev().find(|(n, _)| *n == id.name) {
                    return Ok(Val::real(*v));
                }
                match self.syms.get(&id.name) {
                    Some(s) => self.name_value(s, id.span),
                    None => {
                        self.undefined(&id.name, id.span);
                        Err(())
                    }
                }
            }
            ExprKind::Call { name, args } => {
                let v = self.call(e, name, args)?;
                self.finite_val(v, e)
            }
            ExprKind::Paren(x) => self.eval(x),
            ExprKind::Unary { op, expr } => {
                let v = self.eval(expr)?;
                match op {
                    UnaryOp::Plus => {
                        self.need_real(&v, expr)?;
                        Ok(v)
                    }
                    UnaryOp::Neg => {
                        self.need_real(&v, expr)?;
                        Ok(map_val(v, |s| match s {
                            S::R(a) => S::R(a.scale(-1.0)),
                            other => other,
                        }))
                    }
                    UnaryOp::Not => {
                        self.need_bool(&v, expr)?;
                        Ok(map_val(v, |s| match s {
                            S::B(b) => S::B(not(b)),
                            other => other,
                        }))
                    }
                }
            }
            ExprKind::Binary { op, lhs, rhs } => {
                let v = self.binary(e, *op, lhs, rhs)?;
                self.finite_val(v, e)
            }
            ExprKind::Cast { ty, expr } => {
                let v = self.eval(expr)?;
                let mut out = Vec::with_capacity(v.len());
                for s in v.d {
                    out.push(match (ty, s) {
                        (ScalarType::Real, S::R(a)) => S::R(a),
                        (ScalarType::Real, S::B(b)) => S::R(match b {
                            BoolExpr::Const(x) => Affine::constant(f64::from(u8::from(x))),
                            BoolExpr::Var(v) => Affine::var(v),
                            BoolExpr::Not(inner) if matches!(*inner, BoolExpr::Var(_)) => {
                                let BoolExpr::Var(v) = *inner else { unreachable!() };
                                Affine::constant(1.0).add_scaled(&Affine::var(v), -1.0)
                            }
                            compound => Affine::var(self.cast_aux(compound, e.span)),
                        }),
                        (ScalarType::Bool, S::B(b)) => S::B(b),
                        (ScalarType::Bool, S::R(a)) => {
                            if a.terms.is_empty() {
                                S::B(BoolExpr::Const(a.constant != 0.0))
                            } else {
                                self.err(
                                    Diagnostic::error(
                                        format!("`(BOOL {})` casts a real expression with variables", expr_text(expr)),
                                        e.span,
                                    )
                                    .with_label("only a constant can be cast to BOOL")
                                    .with_note("use a comparison in AD to turn a real expression into a Boolean"),
                                );
                                return Err(());
                            }
                        }
                    });
                }
                Ok(Val {
                    r: v.r,
                    c: v.c,
                    d: out,
                })
            }
            ExprKind::Matrix(rows) => self.matrix(e, rows),
            ExprKind::Range { start, step, end } => {
                let vals = self.range(start, step.as_deref(), end, e.span)?;
                let n = vals.len();
                Ok(Val {
                    r: 1,
                    c: n,
                    d: vals
                        .into_iter()
                        .map(|x| S::R(Affine::constant(x)))
                        .collect(),
                })
            }
            ExprKind::IfThenElse { .. } => {
                let d = if self.in_da_branch {
                    Diagnostic::error("nested IF in a DA item", e.span)
                        .with_label("an IF inside a THEN or ELSE value")
                        .with_note("declare a REAL AUX for the inner IF, define it with its own DA item and use it here")
                } else {
                    Diagnostic::error("`IF ... THEN ... ELSE` stands only as the whole right-hand side of a DA item", e.span)
                        .with_label("not allowed here")
                };
                self.err(d);
                Err(())
            }
        }
    }

    pub(super) fn range(
        &mut self,
        start: &Expr,
        step: Option<&Expr>,
        end: &Expr,
        span: Span,
    ) -> R<Vec<f64>> {
        let saved = self.ctx;
        if self.ctx == Ctx::Item {
            self.ctx = Ctx::Const("a range");
        }
        let res = (|| {
            let a = self.eval(start);
            let s = step.map(|s| self.eval(s));
            let b = self.eval(end);
            let a = self.const_real_scalar(&a?, start, "the start of a range")?;
            let s = match (s, step) {
                (Some(v), Some(se)) => self.const_real_scalar(&v?, se, "the step of a range")?,
                _ => 1.0,
            };
            let b = self.const_real_scalar(&b?, end, "the end of a range")?;
            if s == 0.0 {
                self.err(
                    Diagnostic::error("the step of a range is 0", step.map_or(span, |s| s.span))
                        .with_label("step 0"),
                );
                return Err(());
            }
            let n = ((b - a) / s + 1e-9).floor();
            let max = self.opts.limits.max_elements;
            if n >= max as f64 {
                self.err(
                    Diagnostic::error(format!("this range has more than {max} values"), span)
                        .with_note("the limit is `--max-elements` (compiler::Options::limits)"),
                );
                return Err(());
            }
            if n < 0.0 {
                return Ok(Vec::new());
            }
            Ok((0..=n as usize).map(|k| a + k as f64 * s).collect())
        })();
        self.ctx = saved;
        res
    }

    pub(super) fn need_real(&mut self, v: &Val, e: &Expr) -> R<()> {
        if v.is_real() {
            return Ok(());
        }
        let text = expr_text(e);
        self.err(
            Diagnostic::error(format!("`{text}` is BOOL but is used as a REAL"), e.span)
                .with_label("a Boolean in an arithmetic expression")
                .with_note(format!("write `(REAL {text})` to use it as 0/1")),
        );
        Err(())
    }

    pub(super) fn need_bool(&mut self, v: &Val, e: &Expr) -> R<()> {
        if v.d.iter().all(|s| matches!(s, S::B(_))) {
            return Ok(());
        }
        let inner = strip_parens(e);
        if let ExprKind::Name(id) = &inner.kind {
            if let Some(s) = self.syms.get(&id.name) {
                if self.syms.list[s].kind == SymbolKind::Param
                    && !self.loops.iter().any(|(n, _)| *n == id.name)
                {
                    self.err(
                        Diagnostic::error(format!("REAL parameter `{}` in a logic expression", id.name), e.span)
                            .with_label("a REAL parameter")
                            .with_secondary(self.syms.list[s].span, "declared REAL here")
                            .with_note("only BOOL parameters, Boolean variables and TRUE/FALSE may stand in logic expressions"),
                    );
                    return Err(());
                }
            }
        }
        let text = expr_text(e);
        self.err(
            Diagnostic::error(format!("`{text}` is REAL but is used as a BOOL"), e.span)
                .with_label("a real expression in a logic expression")
                .with_note("compare it (`... <= 0`) in an AD item to get a Boolean"),
        );
        Err(())
    }

    pub(super) fn broadcast(
        &mut self,
        op: &str,
        a: &Val,
        b: &Val,
        e: &Expr,
        le: &Expr,
        re: &Expr,
    ) -> R<(usize, usize)> {
        if a.r == b.r && a.c == b.c {
            Ok((a.r, a.c))
        } else if a.is_scalar() {
            Ok((b.r, b.c))
        } else if b.is_scalar() {
            Ok((a.r, a.c))
        } else {
            self.err(
                Diagnostic::error(
                    format!(
                        "dimension mismatch in `{op}`: {} vs {}",
                        a.shape(),
                        b.shape()
                    ),
                    e.span,
                )
                .with_secondary(le.span, format!("this is {}", a.shape()))
                .with_secondary(re.span, format!("this is {}", b.shape())),
            );
            Err(())
        }
    }

    pub(super) fn binary(&mut self, e: &Expr, op: BinaryOp, le: &Expr, re: &Expr) -> R<Val> {
        let a = self.eval(le);
        let b = self.eval(re);
        let (a, b) = (a?, b?);
        use BinaryOp::*;
        let operands = Operands { e, le, re, a, b };
        match op {
            Add | Sub | ElemMul | ElemDiv | ElemPow => self.elementwise(op, operands),
            Mul => self.product(operands),
            Div | Pow => self.div_pow(op, operands),
            Le | Ge | Lt | Gt | Eq => self.comparison(op, operands),
            And | Or | Implies | ImpliedBy | Iff => self.connective(op, operands),
        }
    }

    /// `+ - .* ./ .^`: real operands, element by element with broadcasting.
    fn elementwise(&mut self, op: BinaryOp, o: Operands<'_>) -> R<Val> {
        use BinaryOp::*;
        let Operands { e, le, re, a, b } = o;
        self.need_real(&a, le)?;
        self.need_real(&b, re)?;
        let sym = match op {
            Add => "+",
            Sub => "-",
            ElemMul => ".*",
            ElemDiv => "./",
            _ => ".^",
        };
        let (r, c) = self.broadcast(sym, &a, &b, e, le, re)?;
        let mut out = Vec::with_capacity(r * c);
        for k in 0..r * c {
            let x = real_at(&a, k);
            let y = real_at(&b, k);
            out.push(S::R(match op {
                Add => x.clone().add_scaled(y, 1.0),
                Sub => x.clone().add_scaled(y, -1.0),
                ElemMul => self.mul_affine(x, y, e)?,
                ElemDiv => self.div_affine(x, y, e, re)?,
                _ => self.pow_affine(x, y, e, le)?,
            }));
        }
        Ok(Val { r, c, d: out })
    }

    /// `*`: a scalar times anything, or the matrix product.
    fn product(&mut self, o: Operands<'_>) -> R<Val> {
        let Operands { e, le, re, a, b } = o;
        self.need_real(&a, le)?;
        self.need_real(&b, re)?;
        if a.is_scalar() || b.is_scalar() {
            let (r, c) = if a.is_scalar() {
                (b.r, b.c)
            } else {
                (a.r, a.c)
            };
            let mut out = Vec::with_capacity(r * c);
            for k in 0..r * c {
                out.push(S::R(self.mul_affine(real_at(&a, k), real_at(&b, k), e)?));
            }
            return Ok(Val { r, c, d: out });
        }
        if a.c != b.r {
            self.err(
                Diagnostic::error(
                    format!("dimension mismatch in `*`: {} times {}", a.shape(), b.shape()),
                    e.span,
                )
                .with_secondary(le.span, format!("this is {}", a.shape()))
                .with_secondary(re.span, format!("this is {}", b.shape()))
                .with_note("a matrix product needs the columns of the left to equal the rows of the right; use `.*` element by element"),
            );
            return Err(());
        }
        let mut out = Vec::with_capacity(a.r * b.c);
        for i in 0..a.r {
            for j in 0..b.c {
                let mut acc = Affine::default();
                for k in 0..a.c {
                    let p =
                        self.mul_affine(real_at(&a, i * a.c + k), real_at(&b, k * b.c + j), e)?;
                    acc = acc.add_scaled(&p, 1.0);
                }
                out.push(S::R(acc));
            }
        }
        Ok(Val {
            r: a.r,
            c: b.c,
            d: out,
        })
    }

    /// `/` and `^`: by a scalar only (`^` of a scalar only).
    fn div_pow(&mut self, op: BinaryOp, o: Operands<'_>) -> R<Val> {
        use BinaryOp::*;
        let Operands { e, le, re, a, b } = o;
        self.need_real(&a, le)?;
        self.need_real(&b, re)?;
        if !b.is_scalar() {
            let o = if op == Div { "/" } else { "^" };
            let eo = if op == Div { "./" } else { ".^" };
            self.err(
                Diagnostic::error(
                    format!(
                        "the right operand of `{o}` must be a scalar, but it is {}",
                        b.shape()
                    ),
                    re.span,
                )
                .with_label("not a scalar")
                .with_note(format!("use `{eo}` element by element")),
            );
            return Err(());
        }
        if op == Pow && !a.is_scalar() {
            self.err(
                Diagnostic::error(format!("`^` of {} is not supported", a.shape()), le.span)
                    .with_note("use `.^` element by element"),
            );
            return Err(());
        }
        let y = real_at(&b, 0).clone();
        let mut out = Vec::with_capacity(a.len());
        for k in 0..a.len() {
            let x = real_at(&a, k);
            out.push(S::R(if op == Div {
                self.div_affine(x, &y, e, re)?
            } else {
                self.pow_affine(x, &y, e, le)?
            }));
        }
        Ok(Val {
            r: a.r,
            c: a.c,
            d: out,
        })
    }

    /// `<= >= < > ==` of reals (element by element), `==` of Booleans as `<->`.
    fn comparison(&mut self, op: BinaryOp, o: Operands<'_>) -> R<Val> {
        use BinaryOp::*;
        let Operands { e, le, re, a, b } = o;
        if op == Eq && !a.is_real() && !b.is_real() {
            let (r, c) = self.broadcast("==", &a, &b, e, le, re)?;
            let d = (0..r * c)
                .map(|k| S::B(iff(bool_at(&a, k).clone(), bool_at(&b, k).clone())))
                .collect();
            return Ok(Val { r, c, d });
        }
        if matches!(
            strip_parens_kind(le),
            ExprKind::Binary {
                op: Le | Ge | Lt | Gt | Eq,
                ..
            }
        ) && matches!(le.kind, ExprKind::Binary { .. })
        {
            self.err(
                Diagnostic::error("chained comparisons are allowed only in MUST", e.span)
                    .with_label("`a <= x <= b`")
                    .with_note("write two comparisons"),
            );
            return Err(());
        }
        self.need_real(&a, le)?;
        self.need_real(&b, re)?;
        let (r, c) = self.broadcast(op.symbol(), &a, &b, e, le, re)?;
        let rel = match op {
            Le => Rel::Le,
            Ge => Rel::Ge,
            Lt => Rel::Lt,
            Gt => Rel::Gt,
            _ => Rel::Eq,
        };
        let d = (0..r * c)
            .map(|k| {
                S::B(fold_cmp(
                    real_at(&a, k).clone().add_scaled(real_at(&b, k), -1.0),
                    rel,
                ))
            })
            .collect();
        Ok(Val { r, c, d })
    }

    /// `& | -> <- <->` of Booleans, element by element with broadcasting.
    fn connective(&mut self, op: BinaryOp, o: Operands<'_>) -> R<Val> {
        use BinaryOp::*;
        let Operands { e, le, re, a, b } = o;
        let ra = self.need_bool(&a, le);
        let rb = self.need_bool(&b, re);
        ra?;
        rb?;
        let (r, c) = self.broadcast(op.symbol(), &a, &b, e, le, re)?;
        let d = (0..r * c)
            .map(|k| {
                let x = bool_at(&a, k).clone();
                let y = bool_at(&b, k).clone();
                S::B(match op {
                    And => and(x, y),
                    Or => or(x, y),
                    Implies => implies(x, y),
                    ImpliedBy => implies(y, x),
                    _ => iff(x, y),
                })
            })
            .collect();
        Ok(Val { r, c, d })
    }

    pub(super) fn mul_affine(&mut self, x: &Affine, y: &Affine, e: &Expr) -> R<Affine> {
        if x.terms.is_empty() {
            let v = x.constant * y.constant;
            if y.terms.is_empty() {
                return self.finite(v, e).map(Affine::constant);
            }
            return Ok(y.clone().scale(x.constant));
        }
        if y.terms.is_empty() {
            return Ok(x.clone().scale(y.constant));
        }
        self.err(
            Diagnostic::error(
                format!("`{}` is not affine: it multiplies two variables", expr_text(e)),
                e.span,
            )
            .with_label("product of variables")
            .with_note("an affine expression is a sum of constant coefficients times variables plus a constant"),
        );
        Err(())
    }

    pub(super) fn div_affine(&mut self, x: &Affine, y: &Affine, e: &Expr, re: &Expr) -> R<Affine> {
        if !y.terms.is_empty() {
            self.err(
                Diagnostic::error(
                    format!("`{}` is not affine: it divides by a variable", expr_text(e)),
                    e.span,
                )
                .with_label("division by a variable")
                .with_secondary(re.span, "depends on a variable"),
            );
            return Err(());
        }
        if y.constant == 0.0 {
            self.err(
                Diagnostic::error(format!("division by zero in `{}`", expr_text(e)), e.span)
                    .with_secondary(re.span, "this is 0"),
            );
            return Err(());
        }
        if x.terms.is_empty() {
            return self
                .finite(x.constant / y.constant, e)
                .map(Affine::constant);
        }
        Ok(x.clone().scale(1.0 / y.constant))
    }

    pub(super) fn pow_affine(&mut self, x: &Affine, y: &Affine, e: &Expr, le: &Expr) -> R<Affine> {
        if !y.terms.is_empty() || !x.terms.is_empty() {
            self.err(
                Diagnostic::error(
                    format!("`{}` is not affine: a power of a variable", expr_text(e)),
                    e.span,
                )
                .with_label("power of a variable")
                .with_secondary(le.span, "depends on a variable"),
            );
            return Err(());
        }
        let v = x.constant.powf(y.constant);
        self.finite(v, e).map(Affine::constant)
    }

    /// `v` when every coefficient and constant of its real entries is finite; otherwise a
    /// located error naming the first that is not (huge values overflow: `1e200*(1e200*x)`,
    /// `1e308 + 1e308`, or `inf*0` in a constant).
    pub(super) fn finite_val(&mut self, v: Val, e: &Expr) -> R<Val> {
        let bad = v.d.iter().find_map(|s| match s {
            S::R(a) => a
                .terms
                .iter()
                .find(|t| !t.1.is_finite())
                .map(|&(var, c)| (Some(var), c))
                .or_else(|| (!a.constant.is_finite()).then_some((None, a.constant))),
            S::B(_) => None,
        });
        let Some((var, c)) = bad else {
            return Ok(v);
        };
        let value = if c.is_nan() { "NaN" } else { "inf" };
        let message = match var {
            Some(var) => format!(
                "the coefficient of `{}` in `{}` evaluates to {value}",
                self.vars[var].name,
                expr_text(e)
            ),
            None => format!("`{}` evaluates to {value}", expr_text(e)),
        };
        self.err(
            Diagnostic::error(message, e.span)
                .with_label("not a finite number")
                .with_note(
                    "the values overflow floating point (beyond about 1.8e308): rescale the model",
                ),
        );
        Err(())
    }

    pub(super) fn finite(&mut self, v: f64, e: &Expr) -> R<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            self.err(
                Diagnostic::error(
                    format!(
                        "`{}` evaluates to {}",
                        expr_text(e),
                        if v.is_nan() { "NaN" } else { "inf" }
                    ),
                    e.span,
                )
                .with_label("not a finite number"),
            );
            Err(())
        }
    }

    pub(super) fn matrix(&mut self, e: &Expr, rows: &[Vec<Expr>]) -> R<Val> {
        let mut blocks: Vec<Val> = Vec::new();
        let mut failed = false;
        for row in rows {
            let mut parts = Vec::new();
            for x in row {
                match self.eval(x) {
                    Ok(v) => parts.push((v, x)),
                    Err(()) => failed = true,
                }
            }
            if failed {
                continue;
            }
            if parts.is_empty() {
                continue;
            }
            let r = parts[0].0.r;
            if let Some((v, x)) = parts.iter().find(|(v, _)| v.r != r) {
                let d = Diagnostic::error(
                    format!(
                        "entries of a matrix row have different heights: {} and {}",
                        shape_text(r, parts[0].0.c),
                        v.shape()
                    ),
                    x.span,
                )
                .with_secondary(parts[0].1.span, format!("this is {}", parts[0].0.shape()));
                self.err(d);
                failed = true;
                continue;
            }
            let c: usize = parts.iter().map(|(v, _)| v.c).sum();
            let mut d = Vec::with_capacity(r * c);
            for i in 0..r {
                for (v, _) in &parts {
                    d.extend(v.d[i * v.c..(i + 1) * v.c].iter().cloned());
                }
            }
            blocks.push(Val { r, c, d });
        }
        if failed {
            return Err(());
        }
        if blocks.is_empty() {
            return Ok(Val {
                r: 0,
                c: 0,
                d: Vec::new(),
            });
        }
        let c = blocks[0].c;
        if let Some(b) = blocks.iter().find(|b| b.c != c) {
            self.err(
                Diagnostic::error(
                    format!(
                        "rows of a matrix literal have different lengths: {} and {}",
                        c, b.c
                    ),
                    e.span,
                )
                .with_label("every row needs the same number of entries"),
            );
            return Err(());
        }
        let r = blocks.iter().map(|b| b.r).sum();
        Ok(Val {
            r,
            c,
            d: blocks.into_iter().flat_map(|b| b.d).collect(),
        })
    }

    /// Constant 1-based indices (a scalar or a range/vector), checked against `n`.
    pub(super) fn indices(&mut self, e: &Expr, n: usize, name: &str) -> R<Vec<usize>> {
        let saved = self.ctx;
        if self.ctx == Ctx::Item {
            self.ctx = Ctx::Const("an index");
        }
        let v = self.eval(e);
        self.ctx = saved;
        let v = v?;
        if !v.is_real() {
            self.err(Diagnostic::error("an index must be a number", e.span).with_label("BOOL"));
            return Err(());
        }
        if !v.is_const() {
            self.err(
                Diagnostic::error("an index must be constant", e.span)
                    .with_label("depends on a variable")
                    .with_note("indices are numbers, loop variables or parameters"),
            );
            return Err(());
        }
        let mut out = Vec::with_capacity(v.len());
        for s in &v.d {
            let x = match s {
                S::R(a) => a.constant,
                S::B(_) => unreachable!(),
            };
            if (x - x.round()).abs() > 1e-9 {
                self.err(
                    Diagnostic::error(
                        format!("index {} of `{name}` is not an integer", fmt_num(x)),
                        e.span,
                    )
                    .with_label("not an integer"),
                );
                return Err(());
            }
            let k = x.round();
            if k < 1.0 || k > n as f64 {
                self.err(
                    Diagnostic::error(
                        format!(
                            "index {} is out of range for `{name}` (1 to {n})",
                            fmt_num(k)
                        ),
                        e.span,
                    )
                    .with_label(format!("this is {}", fmt_num(k))),
                );
                return Err(());
            }
            out.push(k as usize - 1);
        }
        if out.is_empty() {
            self.err(
                Diagnostic::error(format!("empty index of `{name}`"), e.span)
                    .with_label("selects nothing"),
            );
            return Err(());
        }
        Ok(out)
    }

    /// Select elements of `v` (the value of `name`) by 1 or 2 index expressions.
    pub(super) fn select(
        &mut self,
        v: &Val,
        name: &str,
        args: &[Expr],
        span: Span,
    ) -> R<(Val, Vec<usize>)> {
        match args.len() {
            1 => {
                let idx = self.indices(&args[0], v.len(), name)?;
                // Linear indexing: vectors in their order, matrices column-major (MATLAB).
                let lin: Vec<usize> = idx
                    .iter()
                    .map(|&k| {
                        if v.r == 1 || v.c == 1 {
                            k
                        } else {
                            (k % v.r) * v.c + k / v.r
                        }
                    })
                    .collect();
                let d = lin.iter().map(|&k| v.d[k].clone()).collect();
                let (r, c) = if v.r == 1 {
                    (1, lin.len())
                } else {
                    (lin.len(), 1)
                };
                Ok((Val { r, c, d }, lin))
            }
            2 => {
                let ri = self.indices(&args[0], v.r, &format!("the rows of {name}"));
                let ci = self.indices(&args[1], v.c, &format!("the columns of {name}"));
                let (ri, ci) = (ri?, ci?);
                let mut d = Vec::new();
                let mut lin = Vec::new();
                for &i in &ri {
                    for &j in &ci {
                        d.push(v.d[i * v.c + j].clone());
                        lin.push(i * v.c + j);
                    }
                }
                Ok((
                    Val {
                        r: ri.len(),
                        c: ci.len(),
                        d,
                    },
                    lin,
                ))
            }
            _ => {
                self.err(
                    Diagnostic::error(
                        format!("`{name}` takes one or two indices, not {}", args.len()),
                        span,
                    )
                    .with_label("too many indices"),
                );
                Err(())
            }
        }
    }
}

/// The two operands of a binary operator: the expression, the operand expressions and their
/// values.
struct Operands<'x> {
    e: &'x Expr,
    le: &'x Expr,
    re: &'x Expr,
    a: Val,
    b: Val,
}
