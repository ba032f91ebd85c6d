//! Expressions as text: the one printer of [`Expr`], in the canonical layout of `hysc fmt`
//! ([`Display`](std::fmt::Display)) or the compiler's shorter text of an item
//! ([`ExprStyle::Item`]).

use super::*;
use std::fmt;

/// How [`Expr::display`] writes an expression. Both keep the parentheses of the tree and add
/// none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExprStyle {
    /// The canonical layout (`hysc fmt`): no space around `* / ^ .* ./ .^` (a space after a
    /// number's trailing `.`), one space around every other operator, deprecated
    /// `[min, max, eps]` lists kept.
    #[default]
    Canonical,
    /// The text of an item in the compiler's messages and source maps: no space around
    /// `* / ^` only, deprecated `[min, max, eps]` lists of `{ IF ... }` left out.
    Item,
}

/// An expression with the style to write it in (what [`Expr::display`] returns).
#[derive(Debug, Clone, Copy)]
pub struct Styled<'a> {
    expr: &'a Expr,
    style: ExprStyle,
}

impl Expr {
    /// The expression as text in `style`; `to_string()` is the canonical style.
    pub fn display(&self, style: ExprStyle) -> Styled<'_> {
        Styled { expr: self, style }
    }
}

impl fmt::Display for Styled<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::new();
        write_styled(&mut s, self.expr, self.style);
        f.write_str(&s)
    }
}

impl fmt::Display for Expr {
    /// The canonical text (parentheses as in the tree, no others).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.display(ExprStyle::Canonical).fmt(f)
    }
}

impl BinaryOp {
    /// The operator as written (`&` and `|`, not `&&` and `||`).
    pub fn symbol(self) -> &'static str {
        match self {
            BinaryOp::Add => "+",
            BinaryOp::Sub => "-",
            BinaryOp::Mul => "*",
            BinaryOp::Div => "/",
            BinaryOp::Pow => "^",
            BinaryOp::ElemMul => ".*",
            BinaryOp::ElemDiv => "./",
            BinaryOp::ElemPow => ".^",
            BinaryOp::Le => "<=",
            BinaryOp::Ge => ">=",
            BinaryOp::Lt => "<",
            BinaryOp::Gt => ">",
            BinaryOp::Eq => "==",
            BinaryOp::And => "&",
            BinaryOp::Or => "|",
            BinaryOp::Implies => "->",
            BinaryOp::ImpliedBy => "<-",
            BinaryOp::Iff => "<->",
        }
    }

    /// Whether `style` writes the operator without spaces around it.
    fn tight(self, style: ExprStyle) -> bool {
        use BinaryOp::*;
        match style {
            ExprStyle::Canonical => matches!(self, Mul | Div | Pow | ElemMul | ElemDiv | ElemPow),
            ExprStyle::Item => matches!(self, Mul | Div | Pow),
        }
    }
}

impl UnaryOp {
    /// The operator as written (`~`, not `!`).
    pub fn symbol(self) -> char {
        match self {
            UnaryOp::Neg => '-',
            UnaryOp::Plus => '+',
            UnaryOp::Not => '~',
        }
    }
}

impl ScalarType {
    /// `REAL` or `BOOL`.
    pub fn keyword(self) -> &'static str {
        match self {
            ScalarType::Real => "REAL",
            ScalarType::Bool => "BOOL",
        }
    }
}

impl SectionKind {
    /// Every section kind, in the order of the language reference.
    pub const ALL: [SectionKind; 9] = [
        SectionKind::Aux,
        SectionKind::Ad,
        SectionKind::Da,
        SectionKind::Logic,
        SectionKind::Linear,
        SectionKind::Continuous,
        SectionKind::Automata,
        SectionKind::Must,
        SectionKind::Output,
    ];

    /// The section's keyword (`AUX`, `AD`, ...).
    pub fn keyword(self) -> &'static str {
        match self {
            SectionKind::Aux => "AUX",
            SectionKind::Ad => "AD",
            SectionKind::Da => "DA",
            SectionKind::Logic => "LOGIC",
            SectionKind::Linear => "LINEAR",
            SectionKind::Continuous => "CONTINUOUS",
            SectionKind::Automata => "AUTOMATA",
            SectionKind::Must => "MUST",
            SectionKind::Output => "OUTPUT",
        }
    }

    /// The section kind of a keyword (exact case).
    pub fn from_keyword(kw: &str) -> Option<SectionKind> {
        SectionKind::ALL.into_iter().find(|k| k.keyword() == kw)
    }
}

/// Writes `e` in the canonical style.
pub(crate) fn write_expr(s: &mut String, e: &Expr) {
    write_styled(s, e, ExprStyle::Canonical)
}

fn write_styled(s: &mut String, e: &Expr, style: ExprStyle) {
    let sub = |s: &mut String, x: &Expr| write_styled(s, x, style);
    match &e.kind {
        ExprKind::Number { text, .. } => s.push_str(text),
        ExprKind::Bool(b) => s.push_str(if *b { "TRUE" } else { "FALSE" }),
        ExprKind::Name(id) => s.push_str(&id.name),
        ExprKind::Call { name, args } => {
            s.push_str(&name.name);
            s.push('(');
            write_list_styled(s, args, style);
            s.push(')');
        }
        ExprKind::Unary { op, expr } => {
            s.push(op.symbol());
            sub(s, expr);
        }
        ExprKind::Binary { op, lhs, rhs } => {
            sub(s, lhs);
            if op.tight(style) {
                // `5./2` would read as `5 ./ 2`: keep a number's trailing `.` apart.
                if style == ExprStyle::Canonical && s.ends_with('.') {
                    s.push(' ');
                }
                s.push_str(op.symbol());
            } else {
                s.push(' ');
                s.push_str(op.symbol());
                s.push(' ');
            }
            sub(s, rhs);
        }
        ExprKind::Cast { ty, expr } => {
            s.push('(');
            s.push_str(ty.keyword());
            s.push(' ');
            sub(s, expr);
            s.push(')');
        }
        ExprKind::Paren(inner) => {
            s.push('(');
            sub(s, inner);
            s.push(')');
        }
        ExprKind::Matrix(rows) => {
            s.push('[');
            for (i, r) in rows.iter().enumerate() {
                if i > 0 {
                    s.push_str("; ");
                }
                write_list_styled(s, r, style);
            }
            s.push(']');
        }
        ExprKind::Range { start, step, end } => {
            sub(s, start);
            s.push(':');
            if let Some(st) = step {
                sub(s, st);
                s.push(':');
            }
            sub(s, end);
        }
        ExprKind::IfThenElse {
            cond,
            then,
            then_bounds,
            otherwise,
            else_bounds,
        } => {
            let legacy = |s: &mut String, lb: &Option<Box<LegacyBounds>>| {
                if let (Some(lb), ExprStyle::Canonical) = (lb, style) {
                    s.push(' ');
                    write_legacy(s, lb);
                }
            };
            s.push_str("{ IF ");
            sub(s, cond);
            s.push_str(" THEN ");
            sub(s, then);
            legacy(s, then_bounds);
            if let Some(o) = otherwise {
                s.push_str(" ELSE ");
                sub(s, o);
                legacy(s, else_bounds);
            }
            s.push_str(" }");
        }
    }
}

/// Writes `a, b, c` in the canonical style.
pub(crate) fn write_list(s: &mut String, es: &[Expr]) {
    write_list_styled(s, es, ExprStyle::Canonical)
}

fn write_list_styled(s: &mut String, es: &[Expr], style: ExprStyle) {
    for (i, a) in es.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        write_styled(s, a, style);
    }
}

/// Writes `[min, max, eps]` in the canonical style.
pub(crate) fn write_legacy(s: &mut String, lb: &LegacyBounds) {
    s.push('[');
    write_expr(s, &lb.min);
    s.push_str(", ");
    write_expr(s, &lb.max);
    if let Some(e) = &lb.eps {
        s.push_str(", ");
        write_expr(s, e);
    }
    s.push(']');
}
