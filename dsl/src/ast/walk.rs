//! Walks over the expressions of the tree.

use super::*;

impl Expr {
    /// Calls `f` on `self` and every sub-expression, pre-order; in `{ IF c THEN f [..] ELSE g
    /// [..] }` the order is `c`, `f`, both deprecated `[min, max, eps]` lists, `g`. Recursion
    /// depth is bounded by `dsl::MAX_EXPR_DEPTH` for every AST the parser returns.
    pub fn walk<'a>(&'a self, f: &mut impl FnMut(&'a Expr)) {
        walk_with_parent(self, None, &mut |x, _| f(x));
    }
}

impl LegacyBounds {
    /// [`Expr::walk`] over `min`, `max` and `eps`.
    pub fn walk<'a>(&'a self, f: &mut impl FnMut(&'a Expr)) {
        self.min.walk(f);
        self.max.walk(f);
        if let Some(e) = &self.eps {
            e.walk(f);
        }
    }
}

impl Ast {
    /// Every expression of the file (declarations' dimensions, bounds and values, loop ranges,
    /// indices, right-hand sides, bound lists, MUST items), each tree in [`Expr::walk`] order,
    /// the trees in source order.
    pub fn exprs<'x>(&'x self) -> Vec<&'x Expr> {
        let mut out: Vec<&Expr> = Vec::new();
        let mut f = |e: &'x Expr| out.push(e);
        for sec in &self.system.interface {
            for d in &sec.decls {
                d.vars.iter().for_each(|v| decl_exprs(v, &mut f));
            }
        }
        for sec in &self.system.implementation {
            match &sec.body {
                SectionBody::Decls(ds) => ds
                    .iter()
                    .flat_map(|d| &d.vars)
                    .for_each(|v| decl_exprs(v, &mut f)),
                SectionBody::Stmts(ss) => stmt_exprs(ss, &mut f),
            }
        }
        out
    }
}

fn decl_exprs<'e>(v: &'e DeclVar, f: &mut impl FnMut(&'e Expr)) {
    v.dims.iter().for_each(|e| e.walk(f));
    if let Some(b) = &v.bounds {
        for (lo, hi) in &b.rows {
            lo.walk(f);
            hi.walk(f);
        }
    }
    if let Some(e) = &v.value {
        e.walk(f);
    }
}

fn stmt_exprs<'e>(ss: &'e [Stmt], f: &mut impl FnMut(&'e Expr)) {
    for s in ss {
        match s {
            Stmt::For(l) => {
                l.range.walk(f);
                stmt_exprs(&l.body, f);
            }
            Stmt::Item(Item::Assign(a)) => {
                a.lhs.indices.iter().for_each(|e| e.walk(f));
                a.rhs.walk(f);
                if let Some(lb) = &a.legacy_bounds {
                    lb.walk(f);
                }
            }
            Stmt::Item(Item::Must(m)) => m.expr.walk(f),
        }
    }
}

/// Pre-order walk that tells `f` whether the parent is a `|` (for the precedence warning).
pub(crate) fn walk_with_parent<'a>(
    e: &'a Expr,
    parent: Option<&'a Expr>,
    f: &mut impl FnMut(&'a Expr, bool),
) {
    let parent_is_or = matches!(
        parent.map(|p| &p.kind),
        Some(ExprKind::Binary {
            op: BinaryOp::Or,
            ..
        })
    );
    f(e, parent_is_or);
    let me = Some(e);
    match &e.kind {
        ExprKind::Number { .. } | ExprKind::Bool(_) | ExprKind::Name(_) => {}
        ExprKind::Call { args, .. } => args.iter().for_each(|a| walk_with_parent(a, me, f)),
        ExprKind::Unary { expr, .. } | ExprKind::Cast { expr, .. } | ExprKind::Paren(expr) => {
            walk_with_parent(expr, me, f)
        }
        ExprKind::Binary { lhs, rhs, .. } => {
            walk_with_parent(lhs, me, f);
            walk_with_parent(rhs, me, f);
        }
        ExprKind::Matrix(rows) => rows
            .iter()
            .flatten()
            .for_each(|a| walk_with_parent(a, me, f)),
        ExprKind::Range { start, step, end } => {
            walk_with_parent(start, me, f);
            if let Some(s) = step {
                walk_with_parent(s, me, f);
            }
            walk_with_parent(end, me, f);
        }
        ExprKind::IfThenElse {
            cond,
            then,
            then_bounds,
            otherwise,
            else_bounds,
        } => {
            walk_with_parent(cond, me, f);
            walk_with_parent(then, me, f);
            for lb in [then_bounds, else_bounds].into_iter().flatten() {
                walk_with_parent(&lb.min, me, f);
                walk_with_parent(&lb.max, me, f);
                if let Some(x) = &lb.eps {
                    walk_with_parent(x, me, f);
                }
            }
            if let Some(o) = otherwise {
                walk_with_parent(o, me, f);
            }
        }
    }
}
