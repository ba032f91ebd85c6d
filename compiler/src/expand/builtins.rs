//! The built-in functions (`sqrt`, `SUM`, ...) and indexing by call syntax.

use super::*;

impl<'a> Expander<'a> {
    pub(super) fn call(&mut self, e: &Expr, name: &dsl::ast::Ident, args: &[Expr]) -> R<Val> {
        if let Some(s) = self.syms.get(&name.name) {
            if !self.loops.iter().any(|(n, _)| *n == name.name) {
                let v = self.name_value(s, name.span)?;
                return Ok(self.select(&v, &name.name, args, e.span)?.0);
            }
        }
        let f = name.name.as_str();
        let math: Option<fn(f64) -> f64> = match f {
            "exp" => Some(f64::exp),
            "sqrt" => Some(f64::sqrt),
            "log" => Some(f64::ln),
            "log10" => Some(f64::log10),
            "log2" => Some(f64::log2),
            "cos" => Some(f64::cos),
            "sin" => Some(f64::sin),
            "tan" => Some(f64::tan),
            "abs" => Some(f64::abs),
            "round" => Some(f64::round),
            "ceil" => Some(f64::ceil),
            "floor" => Some(f64::floor),
            _ => None,
        };
        if math.is_none() && !matches!(f, "SUM" | "TRANSPOSE") {
            if self.loops.iter().any(|(n, _)| *n == name.name) {
                self.err(Diagnostic::error(
                    format!("the loop variable `{f}` cannot be indexed"),
                    e.span,
                ));
            } else {
                self.undefined(f, name.span);
            }
            return Err(());
        }
        if args.len() != 1 {
            self.err(
                Diagnostic::error(
                    format!("`{f}` takes one argument, not {}", args.len()),
                    e.span,
                )
                .with_label("wrong number of arguments"),
            );
            return Err(());
        }
        let v = self.eval(&args[0])?;
        match f {
            "SUM" => {
                self.need_real(&v, &args[0])?;
                let sum = |it: &mut dyn Iterator<Item = &S>| {
                    it.fold(Affine::default(), |acc, s| match s {
                        S::R(a) => acc.add_scaled(a, 1.0),
                        S::B(_) => acc,
                    })
                };
                if v.r == 1 || v.c == 1 {
                    Ok(Val::scalar(S::R(sum(&mut v.d.iter()))))
                } else {
                    let d = (0..v.c)
                        .map(|j| S::R(sum(&mut (0..v.r).map(|i| &v.d[i * v.c + j]))))
                        .collect();
                    Ok(Val { r: 1, c: v.c, d })
                }
            }
            "TRANSPOSE" => {
                let mut d = Vec::with_capacity(v.len());
                for j in 0..v.c {
                    for i in 0..v.r {
                        d.push(v.d[i * v.c + j].clone());
                    }
                }
                Ok(Val { r: v.c, c: v.r, d })
            }
            _ => {
                self.need_real(&v, &args[0])?;
                if !v.is_const() {
                    self.err(
                        Diagnostic::error(
                            format!("`{}` is not affine: a variable inside `{f}`", expr_text(e)),
                            e.span,
                        )
                        .with_label("function of a variable")
                        .with_secondary(args[0].span, "depends on a variable"),
                    );
                    return Err(());
                }
                let func = math.expect("checked above");
                let mut d = Vec::with_capacity(v.len());
                for s in &v.d {
                    let x = match s {
                        S::R(a) => a.constant,
                        S::B(_) => unreachable!(),
                    };
                    let domain = match f {
                        "sqrt" if x < 0.0 => {
                            Some(format!("sqrt of the negative number {}", fmt_num(x)))
                        }
                        "log" | "log10" | "log2" if x <= 0.0 => {
                            Some(format!("{f} of the non-positive number {}", fmt_num(x)))
                        }
                        _ => None,
                    };
                    if let Some(msg) = domain {
                        self.err(
                            Diagnostic::error(msg, e.span)
                                .with_secondary(args[0].span, format!("this is {}", fmt_num(x))),
                        );
                        return Err(());
                    }
                    d.push(S::R(Affine::constant(self.finite(func(x), e)?)));
                }
                Ok(Val { r: v.r, c: v.c, d })
            }
        }
    }

    // ----- items --------------------------------------------------------------------------
}
