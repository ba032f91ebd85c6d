//! The grammar reads what language.md says: precedence, associativity, numbers, keywords,
//! comments, HYSDEL 2 and HYSDEL 3 forms. Expressions are checked through a fully
//! parenthesised rendering of the tree.

use dsl::ast::*;

/// Wraps `expr` as the only MUST item (MUST accepts any expression) or as `z = rhs` in `section`.
fn model(section: &str, item: &str) -> String {
    format!(
        "SYSTEM t {{ INTERFACE {{ STATE {{ REAL x [-1, 1]; BOOL d; }} PARAMETER {{ REAL N = 3; }} }}
         IMPLEMENTATION {{ {section} {{ {item} }} }} }}"
    )
}

fn parse_ok(src: &str) -> Ast {
    let out = dsl::parse(src, "t.hys");
    let errors: Vec<_> = out.diagnostics.iter().filter(|d| d.is_error()).collect();
    assert!(
        errors.is_empty(),
        "{}",
        dsl::diagnostic::render(&out.diagnostics, "t.hys", src, false)
    );
    out.ast.expect("ast")
}

fn first_stmt(ast: &Ast) -> &Stmt {
    match &ast.system.implementation[0].body {
        SectionBody::Stmts(s) => &s[0],
        SectionBody::Decls(_) => panic!("stmts expected"),
    }
}

/// Fully parenthesised form of an expression.
fn p(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Number { text, .. } => text.clone(),
        ExprKind::Bool(b) => b.to_string(),
        ExprKind::Name(i) => i.name.clone(),
        ExprKind::Call { name, args } => {
            format!(
                "{}({})",
                name.name,
                args.iter().map(p).collect::<Vec<_>>().join(", ")
            )
        }
        ExprKind::Unary { op, expr } => format!(
            "({}{})",
            match op {
                UnaryOp::Neg => "-",
                UnaryOp::Plus => "+",
                UnaryOp::Not => "~",
            },
            p(expr)
        ),
        ExprKind::Binary { op, lhs, rhs } => {
            format!("({} {} {})", p(lhs), op.symbol(), p(rhs))
        }
        ExprKind::Cast { ty, expr } => format!("cast<{ty:?}>{}", p(expr)),
        ExprKind::Paren(x) => format!("[{}]", p(x)),
        ExprKind::Matrix(rows) => format!(
            "mat{{{}}}",
            rows.iter()
                .map(|r| r.iter().map(p).collect::<Vec<_>>().join(","))
                .collect::<Vec<_>>()
                .join(";")
        ),
        ExprKind::Range { start, step, end } => match step {
            Some(s) => format!("range({}, {}, {})", p(start), p(s), p(end)),
            None => format!("range({}, {})", p(start), p(end)),
        },
        ExprKind::IfThenElse {
            cond,
            then,
            otherwise,
            ..
        } => format!(
            "if({}, {}, {})",
            p(cond),
            p(then),
            otherwise.as_ref().map_or("none".into(), |o| p(o))
        ),
    }
}

fn must(expr: &str) -> String {
    let ast = parse_ok(&model("MUST", &format!("{expr};")));
    match first_stmt(&ast) {
        Stmt::Item(Item::Must(m)) => p(&m.expr),
        _ => panic!("must item"),
    }
}

fn rhs(section: &str, item: &str) -> String {
    let ast = parse_ok(&model(section, item));
    match first_stmt(&ast) {
        Stmt::Item(Item::Assign(a)) => p(&a.rhs),
        _ => panic!("assign item"),
    }
}

#[test]
fn logic_precedence_is_hysdel_2() {
    assert_eq!(must("a | b -> c"), "(a | (b -> c))");
    assert_eq!(must("a -> b | c"), "((a -> b) | c)");
    assert_eq!(must("a -> b -> c"), "((a -> b) -> c)");
    assert_eq!(must("a <- b <-> c"), "((a <- b) <-> c)");
    assert_eq!(must("a & b | c & d"), "((a & b) | (c & d))");
    assert_eq!(must("a & b -> c"), "((a & b) -> c)");
    assert_eq!(must("~a & b"), "((~a) & b)");
    assert_eq!(must("!a && b || c"), "(((~a) & b) | c)");
    assert_eq!(must("~~a"), "(~(~a))");
}

#[test]
fn relations_bind_tighter_than_logic() {
    assert_eq!(must("d -> x <= 0"), "(d -> (x <= 0))");
    assert_eq!(must("~x <= 0"), "(~(x <= 0))");
    assert_eq!(must("-1 <= x <= 1"), "(((-1) <= x) <= 1)");
    assert_eq!(must("x + 1 == 2*x"), "((x + 1) == (2 * x))");
}

#[test]
fn arithmetic_precedence() {
    assert_eq!(rhs("LINEAR", "z = 2^3^2;"), "((2 ^ 3) ^ 2)");
    assert_eq!(rhs("LINEAR", "z = -2^2;"), "(-(2 ^ 2))");
    assert_eq!(rhs("LINEAR", "z = a +-b;"), "(a + (-b))");
    assert_eq!(rhs("LINEAR", "z = a - b - c;"), "((a - b) - c)");
    assert_eq!(rhs("LINEAR", "z = a*b/c;"), "((a * b) / c)");
    assert_eq!(rhs("LINEAR", "z = a + b*c;"), "(a + (b * c))");
    assert_eq!(rhs("LINEAR", "z = -a*b;"), "((-a) * b)");
    assert_eq!(rhs("LINEAR", "z = 10^-3*x;"), "((10 ^ (-3)) * x)");
    assert_eq!(
        rhs("LINEAR", "z = 2.*x + y.^2 - u./v;"),
        "(((2 .* x) + (y .^ 2)) - (u ./ v))"
    );
    assert_eq!(rhs("LINEAR", "z = (a + b)*c;"), "([(a + b)] * c)");
}

#[test]
fn lexical_forms() {
    for (text, value) in [
        ("5", 5.0),
        ("5.", 5.0),
        (".5", 0.5),
        ("1e-3", 1e-3),
        ("1E3", 1e3),
        ("8.004140180802870e+02", 800.414018080287),
    ] {
        let ast = parse_ok(&model("LINEAR", &format!("z = {text};")));
        match first_stmt(&ast) {
            Stmt::Item(Item::Assign(a)) => match &a.rhs.kind {
                ExprKind::Number { value: v, text: t } => {
                    assert_eq!(t, text);
                    assert_eq!(*v, value);
                }
                k => panic!("{k:?}"),
            },
            _ => panic!(),
        }
    }
    // `<-` is one token; `< -` is a comparison with a negative number.
    assert_eq!(must("x <-1"), "(x <- 1)");
    assert_eq!(must("x >= -1"), "(x >= (-1))");
    assert_eq!(rhs("AD", "d = x < -1;"), "(x < (-1))");
}

#[test]
fn only_upper_case_keywords_are_reserved() {
    let src = "SYSTEM t { INTERFACE { STATE { REAL real [0, 1], If [0, 1]; }
        PARameter { } } IMPLEMENTATION { } }";
    let out = dsl::parse(src, "t.hys");
    assert!(out.ast.is_none(), "PARameter is not a keyword");
    let src = "SYSTEM t { INTERFACE { STATE { REAL real [0, 1], If [0, 1]; } }
        IMPLEMENTATION { CONTINUOUS { real = floor(If) + REALx; } } }";
    let ast = parse_ok(src);
    match first_stmt(&ast) {
        Stmt::Item(Item::Assign(a)) => {
            assert_eq!(a.lhs.name.name, "real");
            assert_eq!(p(&a.rhs), "(floor(If) + REALx)");
        }
        _ => panic!(),
    }
}

#[test]
fn comments_anywhere() {
    let src = "/* head */ SYSTEM t // name\n { INTERFACE { STATE { REAL /* a */ x /* b */ [ -1 , /* c */ 1 ] ; } }
        IMPLEMENTATION { CONTINUOUS { x /* d */ = // e\n x /* f */ + 1 ; } } } // tail";
    let ast = parse_ok(src);
    assert_eq!(ast.comments.len(), 9);
    assert_eq!(ast.comments[1].text, "// name");
    assert_eq!(ast.comments[1].kind, CommentKind::Line);
}

#[test]
fn hysdel2_forms() {
    // Casts, legacy bounds in AD and DA, symbolic parameters, several names with values.
    let src = "SYSTEM t { INTERFACE { STATE { REAL x [-1, 1]; BOOL b; }
        PARAMETER { REAL Ts, alpha; REAL Je = 0.2, Jv = 0.8; REAL e = MLD_epsilon; REAL w = 2*pi; } }
        IMPLEMENTATION { AUX { REAL z; BOOL d; }
          AD { d = x - 1 <= 0 [-2, 0, 1e-6]; }
          DA { z = { IF d THEN x [-1, 1] ELSE 2*x [-2, 2, 0] }; }
          CONTINUOUS { x = (REAL b) + z; }
          AUTOMATA { b = d; }; } }";
    let ast = parse_ok(src);
    let imp = &ast.system.implementation;
    match &imp[1].body {
        SectionBody::Stmts(s) => match &s[0] {
            Stmt::Item(Item::Assign(a)) => {
                let lb = a.legacy_bounds.as_ref().expect("legacy bounds");
                assert!(lb.eps.is_some());
            }
            _ => panic!(),
        },
        _ => panic!(),
    }
    match &imp[2].body {
        SectionBody::Stmts(s) => match &s[0] {
            Stmt::Item(Item::Assign(a)) => match &a.rhs.kind {
                ExprKind::IfThenElse {
                    then_bounds,
                    else_bounds,
                    otherwise,
                    ..
                } => {
                    assert!(then_bounds.as_ref().is_some_and(|b| b.eps.is_none()));
                    assert!(else_bounds.as_ref().is_some_and(|b| b.eps.is_some()));
                    assert!(otherwise.is_some());
                }
                k => panic!("{k:?}"),
            },
            _ => panic!(),
        },
        _ => panic!(),
    }
    assert_eq!(rhs("CONTINUOUS", "x = (REAL d) + 1;"), "(cast<Real>d + 1)");
    assert!(imp[4].stray_semicolon.is_some());
    let params = &ast.system.interface[1].decls;
    assert_eq!(params[0].vars.len(), 2);
    assert!(params[0].vars[0].value.is_none());
    assert_eq!(params[1].vars.len(), 2);
    // DA without ELSE means ELSE 0.
    assert_eq!(rhs("DA", "z = { IF d THEN x };"), "if(d, x, none)");
}

#[test]
fn hysdel3_forms() {
    let src = "SYSTEM t { INTERFACE { STATE { REAL x(3) [0, 1; 0, 1; 0, 2]; BOOL m(2, 2); }
        PARAMETER { REAL A = [1, 0; 0.5, 1]; REAL N = 3; } }
        IMPLEMENTATION { AUX { REAL z(3); }
          LINEAR { FOR (i = 1:N) { z(i) = A(1, 1)*x(i); } }
          MUST { FOR (i = 1:2:N) { FOR (j = 1:2) { x(i) <= j; } } x(1:2) >= 0; }
          DA { z = { IF m(1, 1) THEN x ELSE [0; 0; 0] }; } } }";
    let ast = parse_ok(src);
    let st = &ast.system.interface[0].decls[0].vars[0];
    assert_eq!(st.dims.len(), 1);
    assert_eq!(st.bounds.as_ref().unwrap().rows.len(), 3);
    match &ast.system.implementation[2].body {
        SectionBody::Stmts(s) => {
            match &s[0] {
                Stmt::For(f) => {
                    assert_eq!(p(&f.range), "range(1, 2, N)");
                    assert!(
                        matches!(&f.body[0], Stmt::For(inner) if p(&inner.range) == "range(1, 2)")
                    );
                }
                _ => panic!(),
            }
            match &s[1] {
                Stmt::Item(Item::Must(m)) => assert_eq!(p(&m.expr), "(x(range(1, 2)) >= 0)"),
                _ => panic!(),
            }
        }
        _ => panic!(),
    }
    assert_eq!(
        rhs("LINEAR", "z = A*x + SUM(x) + TRANSPOSE(x)*x;"),
        "(((A * x) + SUM(x)) + (TRANSPOSE(x) * x))"
    );
}

#[test]
fn interface_sections_repeat_in_any_order() {
    let src = "SYSTEM t { IMPLEMENTATION { } INTERFACE { INPUT { } STATE { REAL x; } STATE { BOOL b; } } INTERFACE { } }";
    let ast = parse_ok(src);
    assert_eq!(ast.system.interface.len(), 3);
}

#[test]
fn precedence_warning_only_where_mixed_without_parentheses() {
    let warns = |e: &str| {
        dsl::parse(&model("MUST", &format!("{e};")), "t.hys")
            .diagnostics
            .iter()
            .filter(|d| !d.is_error())
            .count()
    };
    assert_eq!(warns("a | b -> c"), 1);
    assert_eq!(warns("a | (b -> c)"), 0);
    assert_eq!(warns("(a | b) -> c"), 0);
    assert_eq!(warns("a | b | c -> d"), 1);
    assert_eq!(warns("a & b -> c"), 0);
    assert_eq!(warns("a <-> b | c"), 1);
}

#[test]
fn byte_order_mark_and_crlf_are_white_space() {
    let src =
        "\u{feff}SYSTEM t {\r\n INTERFACE { STATE { REAL x; } } // c\r\n IMPLEMENTATION { } }\r\n";
    let ast = parse_ok(src);
    assert_eq!(ast.comments[0].text, "// c");
}
