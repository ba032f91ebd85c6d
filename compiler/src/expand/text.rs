//! Readable text for messages and source maps: given values, numbers, affine and Boolean
//! forms, AST expressions and left-hand sides, and the HYSDEL 2.0.5 exponent warning.

use crate::ir::{self, Affine, BoolExpr, Rel};
use crate::params::ParamValue;
use crate::print::{self, Style};
use dsl::ast::{Ast, Expr, ExprKind, ExprStyle, LValue};
use dsl::diagnostic::Diagnostic;

/// A value given at compile time, for messages: the number of a scalar, `[1, 2; 3, 4]` for a
/// small matrix, its shape for a larger one.
pub(super) fn fmt_given(x: &ParamValue) -> String {
    if let Some(v) = x.as_scalar() {
        return fmt_num(v);
    }
    if x.data.len() > 16 || x.data.len() != x.rows * x.cols {
        return format!("[...] ({}x{})", x.rows, x.cols);
    }
    let rows: Vec<String> = x
        .data
        .chunks(x.cols.max(1))
        .map(|r| r.iter().map(|&v| fmt_num(v)).collect::<Vec<_>>().join(", "))
        .collect();
    format!("[{}]", rows.join("; "))
}

/// A number as short as it reads exactly ([`crate::print`], source style).
pub fn fmt_num(x: f64) -> String {
    print::num(x, Style::Source)
}

/// `2*x + z(2) - 1` using the model's variable names ([`crate::print`], source style).
pub fn fmt_affine(a: &Affine, vars: &[ir::Var]) -> String {
    print::affine(a, &|v| vars[v].name.clone(), Style::Source)
}

pub(super) fn rel_text(rel: Rel) -> &'static str {
    match rel {
        Rel::Le => "<=",
        Rel::Ge => ">=",
        Rel::Lt => "<",
        Rel::Gt => ">",
        Rel::Eq => "==",
    }
}

/// A Boolean expression with explicit parentheses around every compound operand.
pub fn fmt_bool(b: &BoolExpr, vars: &[ir::Var]) -> String {
    fn operand(b: &BoolExpr, vars: &[ir::Var]) -> String {
        match b {
            BoolExpr::Const(_) | BoolExpr::Var(_) | BoolExpr::Not(_) | BoolExpr::Cmp(..) => {
                fmt_bool(b, vars)
            }
            _ => format!("({})", fmt_bool(b, vars)),
        }
    }
    match b {
        BoolExpr::Const(true) => "TRUE".into(),
        BoolExpr::Const(false) => "FALSE".into(),
        BoolExpr::Var(v) => vars[*v].name.clone(),
        BoolExpr::Not(a) => format!("~{}", operand(a, vars)),
        BoolExpr::And(v) => v
            .iter()
            .map(|a| operand(a, vars))
            .collect::<Vec<_>>()
            .join(" & "),
        BoolExpr::Or(v) => v
            .iter()
            .map(|a| operand(a, vars))
            .collect::<Vec<_>>()
            .join(" | "),
        BoolExpr::Implies(a, c) => format!("{} -> {}", operand(a, vars), operand(c, vars)),
        BoolExpr::Iff(a, c) => format!("{} <-> {}", operand(a, vars), operand(c, vars)),
        BoolExpr::Cmp(f, rel) => format!("({} {} 0)", fmt_affine(f, vars), rel_text(*rel)),
    }
}

/// Source-like text of an AST expression (for messages): [`Expr::display`] in the item style.
pub fn expr_text(e: &Expr) -> String {
    e.display(ExprStyle::Item).to_string()
}

/// The HYSDEL 2.0.5 misreading of `1E-1` (as `1 - 1`): warnings where a number is written so.
pub(super) fn exponent_warnings(ast: &Ast, diags: &mut Vec<Diagnostic>) {
    for e in ast.exprs() {
        if let ExprKind::Number { text, value } = &e.kind {
            if let Some(pos) = text.find(['E']) {
                let rest = &text[pos + 1..];
                if rest.starts_with('-') || rest.starts_with('+') {
                    let mant = &text[..pos];
                    let hys = format!("{mant} {} {}", &rest[..1], &rest[1..]);
                    diags.push(
                        Diagnostic::warning(
                            format!("`{text}` means {} here, but HYSDEL 2.0.5 reads it as `{hys}`", fmt_num(*value)),
                            e.span,
                        )
                        .with_label("upper-case exponent with a sign")
                        .with_note("the file's meaning differs from HYSDEL 2.0.5; write the exponent with a lower-case `e` (or the plain number) if it is meant for both compilers"),
                    );
                }
            }
        }
    }
}

pub(super) fn strip_parens(e: &Expr) -> &Expr {
    match &e.kind {
        ExprKind::Paren(x) => strip_parens(x),
        _ => e,
    }
}

pub(super) fn strip_parens_kind(e: &Expr) -> &ExprKind {
    &strip_parens(e).kind
}

pub(super) fn expr_text_lv(lv: &LValue) -> String {
    if lv.indices.is_empty() {
        lv.name.name.clone()
    } else {
        format!(
            "{}({})",
            lv.name.name,
            lv.indices
                .iter()
                .map(expr_text)
                .collect::<Vec<_>>()
                .join(",")
        )
    }
}

pub(super) fn elem_name(name: &str, r: usize, c: usize, k: usize) -> String {
    if r == 1 || c == 1 {
        format!("{name}({})", k + 1)
    } else {
        format!("{name}({},{})", k / c + 1, k % c + 1)
    }
}
