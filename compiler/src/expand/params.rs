//! Parameters: their values (in any order, cycles refused), values given at compile time,
//! and the constants of dimensions, indices and ranges.

use super::*;

impl<'a> Expander<'a> {
    pub(super) fn param_value(&mut self, sym: usize) -> R<Val> {
        match &self.pstate[sym] {
            PState::Done(v) => return Ok(v.clone()),
            PState::Failed => return Err(()),
            PState::Busy => {
                let start = self.pstack.iter().position(|&s| s == sym).unwrap_or(0);
                let mut chain: Vec<String> = self.pstack[start..]
                    .iter()
                    .map(|&s| self.syms.list[s].name.clone())
                    .collect();
                chain.push(self.syms.list[sym].name.clone());
                let span = self.syms.list[sym].span;
                let mut d = Diagnostic::error(
                    format!("parameters defined in a cycle: {}", chain.join(" -> ")),
                    span,
                )
                .with_label("its value needs itself");
                for &s in &self.pstack[start + 1..] {
                    d = d.with_secondary(self.syms.list[s].span, "part of the cycle");
                }
                self.err(d);
                for &s in &self.pstack[start..] {
                    self.pstate[s] = PState::Failed;
                }
                return Err(());
            }
            PState::Todo => {}
        }
        let symbol = self.syms.list[sym].clone();
        let decl = match symbol.decl {
            None => {
                let v = resolve::PREDEFINED
                    .iter()
                    .find(|(n, _)| *n == symbol.name)
                    .map(|(_, v)| *v)
                    .unwrap_or(0.0);
                let val = Val::real(v);
                self.pstate[sym] = PState::Done(val.clone());
                return Ok(val);
            }
            Some(d) => d,
        };
        self.pstate[sym] = PState::Busy;
        self.pstack.push(sym);
        let saved_ctx = std::mem::replace(&mut self.ctx, Ctx::Param(sym));
        let saved_loops = std::mem::take(&mut self.loops);
        let saved_da = std::mem::replace(&mut self.in_da_branch, false);
        let result = self.param_compute(sym, decl);
        self.ctx = saved_ctx;
        self.loops = saved_loops;
        self.in_da_branch = saved_da;
        self.pstack.pop();
        if matches!(self.pstate[sym], PState::Failed) {
            return Err(());
        }
        match result {
            Ok(v) => {
                self.pstate[sym] = PState::Done(v.clone());
                Ok(v)
            }
            Err(()) => {
                self.pstate[sym] = PState::Failed;
                Err(())
            }
        }
    }

    pub(super) fn param_compute(&mut self, sym: usize, decl: &'a DeclVar) -> R<Val> {
        let symbol = self.syms.list[sym].clone();
        if let Some(b) = &decl.bounds {
            self.err(
                Diagnostic::error(
                    format!("parameter `{}` cannot have bounds", symbol.name),
                    b.span,
                )
                .with_label("bounds belong to variables"),
            );
        }
        let given = self.opts.params.get(&symbol.name);
        let val = match &decl.value {
            None => match given {
                Some(x) => self.given_value(sym, x)?,
                None => {
                    self.missing.push((symbol.name.clone(), symbol.span));
                    return Err(());
                }
            },
            Some(e) => {
                if let Some(x) = given {
                    let v = self.given_value(sym, x)?;
                    if !self.opts.quiet_overrides {
                        self.err(
                            Diagnostic::warning(
                                format!(
                                    "--param {}={} overrides the value given in the model",
                                    symbol.name,
                                    fmt_given(x)
                                ),
                                e.span,
                            )
                            .with_label("this value is not used"),
                        );
                    }
                    v
                } else {
                    let v = self.eval(e)?;
                    match symbol.ty {
                        ScalarType::Real if !v.is_real() => {
                            self.err(
                                Diagnostic::error(
                                    format!("REAL parameter `{}` has a Boolean value", symbol.name),
                                    e.span,
                                )
                                .with_label("this is BOOL")
                                .with_note("declare it BOOL, or write `(REAL ...)` for 0/1"),
                            );
                            return Err(());
                        }
                        ScalarType::Bool if v.is_real() => {
                            self.err(
                                Diagnostic::error(
                                    format!("BOOL parameter `{}` has a REAL value", symbol.name),
                                    e.span,
                                )
                                .with_label("this is REAL")
                                .with_note(
                                    "a BOOL parameter is TRUE, FALSE or a Boolean expression",
                                ),
                            );
                            return Err(());
                        }
                        _ => {}
                    }
                    v
                }
            }
        };
        if !decl.dims.is_empty() {
            let (r, c) = self.dims(&decl.dims)?;
            if (r, c) != (val.r, val.c)
                && !(val.len() == r * c && (val.r == 1 || val.c == 1) && (r == 1 || c == 1))
            {
                let mut d = Diagnostic::error(
                    format!(
                        "parameter `{}` is declared {} but its value is {}",
                        symbol.name,
                        shape_text(r, c),
                        val.shape()
                    ),
                    decl.span,
                )
                .with_label("dimension mismatch");
                if given.is_some() {
                    d = d.with_note(
                        "its value is the one given at compile time (--param, --params)",
                    );
                }
                self.err(d);
                return Err(());
            }
        }
        Ok(val)
    }

    /// The value of parameter `sym` given at compile time, with its shape.
    pub(super) fn given_value(&mut self, sym: usize, x: &ParamValue) -> R<Val> {
        let symbol = &self.syms.list[sym];
        let (name, span, ty) = (symbol.name.clone(), symbol.span, symbol.ty);
        if x.data.is_empty() || x.data.len() != x.rows * x.cols {
            self.err(
                Diagnostic::error(
                    format!(
                        "the value given for parameter `{name}` has {} entries for {}x{}",
                        x.data.len(),
                        x.rows,
                        x.cols
                    ),
                    span,
                )
                .with_label("given at compile time")
                .with_note("a value is a scalar, a vector or a matrix with at least one entry"),
            );
            return Err(());
        }
        if x.data.iter().any(|v| !v.is_finite()) {
            self.err(
                Diagnostic::error(
                    format!("the value given for parameter `{name}` is not finite"),
                    span,
                )
                .with_label("given at compile time"),
            );
            return Err(());
        }
        match ty {
            ScalarType::Real => Ok(Val {
                r: x.rows,
                c: x.cols,
                d: x.data.iter().map(|&v| S::R(Affine::constant(v))).collect(),
            }),
            ScalarType::Bool => match x.as_scalar() {
                Some(v) => Ok(Val::scalar(S::B(BoolExpr::Const(v != 0.0)))),
                None => {
                    self.err(
                        Diagnostic::error(
                            format!(
                                "BOOL parameter `{name}` is given a value of {}",
                                shape_text(x.rows, x.cols)
                            ),
                            span,
                        )
                        .with_label("a BOOL parameter is a scalar")
                        .with_note("give TRUE, FALSE (or 1, 0)"),
                    );
                    Err(())
                }
            },
        }
    }

    // ----- variables ----------------------------------------------------------------------

    pub(super) fn dims(&mut self, dims: &[Expr]) -> R<(usize, usize)> {
        if dims.len() > 2 {
            self.err(
                Diagnostic::error(
                    "at most two dimensions (rows, columns) are supported",
                    dims[2].span,
                )
                .with_label("third dimension"),
            );
            return Err(());
        }
        let mut out = [1usize, 1usize];
        for (k, e) in dims.iter().enumerate() {
            out[k] = self.const_int(e, "a dimension", 1)?;
        }
        let max = self.opts.limits.max_elements;
        if out[0].checked_mul(out[1]).is_none_or(|n| n > max) {
            let span = dims[0].span.join(dims[dims.len() - 1].span);
            self.err(
                Diagnostic::error(
                    format!(
                        "a declaration of {} x {} elements is past the limit of {max}",
                        out[0], out[1]
                    ),
                    span,
                )
                .with_label("too many elements")
                .with_note("the limit is `--max-elements` (compiler::Options::limits)"),
            );
            return Err(());
        }
        Ok((out[0], out[1]))
    }

    /// A constant integer >= `min`.
    pub(super) fn const_int(&mut self, e: &Expr, what: &'static str, min: i64) -> R<usize> {
        let saved = self.ctx;
        if self.ctx == Ctx::Item {
            self.ctx = Ctx::Const(what);
        }
        let v = self.eval(e);
        self.ctx = saved;
        let v = v?;
        let x = self.const_real_scalar(&v, e, what)?;
        if (x - x.round()).abs() > 1e-9 || x.round() < min as f64 {
            self.err(
                Diagnostic::error(
                    format!("{what} must be an integer >= {min}, not {}", fmt_num(x)),
                    e.span,
                )
                .with_label(format!("this is {}", fmt_num(x))),
            );
            return Err(());
        }
        Ok(x.round() as usize)
    }

    pub(super) fn const_real_scalar(&mut self, v: &Val, e: &Expr, what: &str) -> R<f64> {
        if !v.is_scalar() {
            self.err(
                Diagnostic::error(
                    format!(
                        "{what} must be a scalar, but `{}` is {}",
                        expr_text(e),
                        v.shape()
                    ),
                    e.span,
                )
                .with_label("not a scalar"),
            );
            return Err(());
        }
        match &v.d[0] {
            S::R(a) if a.terms.is_empty() => Ok(a.constant),
            S::R(_) => {
                self.err(
                    Diagnostic::error(format!("{what} must be constant"), e.span)
                        .with_label("depends on a variable"),
                );
                Err(())
            }
            S::B(_) => {
                self.err(
                    Diagnostic::error(format!("{what} must be a number, not a Boolean"), e.span)
                        .with_label("BOOL"),
                );
                Err(())
            }
        }
    }
}
