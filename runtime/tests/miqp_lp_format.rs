//! CPLEX LP files: write -> read gives the same optimum; the accepted syntax; malformed files
//! give the line and what was expected.
#![allow(non_snake_case)]

mod common;

use common::random::{random_miqp, Options};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use runtime::miqp::lp_format::{read_lp, write_lp};
use runtime::miqp::{self, Miqp, MiqpSettings, MiqpStatus};

const INF: f64 = f64::INFINITY;

fn settings() -> MiqpSettings {
    MiqpSettings {
        abs_gap: 1e-9,
        rel_gap: 1e-9,
        ..Default::default()
    }
}

#[test]
fn lp_round_trip_same_optimum() {
    let mut rng = SmallRng::seed_from_u64(21);
    for case in 0..60 {
        let nc = rng.random_range(0..=6);
        let nb = rng.random_range(1..=6);
        let o = Options {
            tight: case % 3 == 2,
            presolve_targets: case % 2 == 1,
            lp_names: true,
        };
        let p = random_miqp(&mut rng, nc, nb, o);
        let text = write_lp(&p);
        let back = read_lp(&text).unwrap_or_else(|e| panic!("case {case}: {e}\n{text}"));
        assert!(!back.maximize);
        let q = back.miqp;
        assert_eq!(q.n(), p.n(), "case {case}");
        assert_eq!(q.binaries().len(), p.binaries().len(), "case {case}");
        let a = miqp::solve(&p, &settings()).unwrap();
        let b = miqp::solve(&q, &settings()).unwrap();
        assert_eq!(a.status, b.status, "case {case}");
        if a.status == MiqpStatus::Optimal {
            assert!(
                (a.objective - b.objective).abs() <= 1e-9 * a.objective.abs().max(1.0),
                "case {case}: {} vs {}\n{text}",
                a.objective,
                b.objective
            );
        }
        // writing the read problem again gives the same text (names are already clean)
        let text2 = write_lp(&q);
        let again = read_lp(&text2).unwrap();
        assert_eq!(write_lp(&again.miqp), text2, "case {case}");
    }
}

#[test]
fn lp_reads_cplex_and_gurobi_syntax() {
    let text = r"\ a comment line
\Problem name: demo
MAXIMIZE
 profit: 3 x + 2y
   - 0.5 z + [ - x ^2 - 2 x * y
   - y ^ 2 ] / 2 + 7      \ constant last
such that
 c1: x + y =< 4
 c2: x - y => -2
  -z + x = 0.5
 R4: 2 d1 + d2 >= 1
bounds
 -inf <= x <= 3
 y >= -1
 y <= 1e30
 z free
 0 <= g <= 1
Binary
 d1 d2
General
 g
end
";
    let lp = read_lp(text).unwrap();
    assert!(lp.maximize);
    assert_eq!(lp.objective_name, "profit");
    let p = &lp.miqp;
    let names: Vec<&str> = p.vars.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["x", "y", "z", "d1", "d2", "g"]);
    assert_eq!(p.m(), 4);
    assert_eq!(p.rows[2].name, "R3");
    assert_eq!((p.rows[2].lo, p.rows[2].hi), (0.5, 0.5));
    assert_eq!((p.rows[0].lo, p.rows[0].hi), (-INF, 4.0));
    assert_eq!((p.rows[1].lo, p.rows[1].hi), (-2.0, INF));
    assert_eq!((p.vars[0].lb, p.vars[0].ub), (-INF, 3.0));
    assert_eq!((p.vars[1].lb, p.vars[1].ub), (-1.0, INF));
    assert_eq!((p.vars[2].lb, p.vars[2].ub), (-INF, INF));
    assert_eq!(p.binaries(), vec![3, 4, 5]);
    // minimization form: -(3x + 2y - 0.5z - 1/2(x^2 + 2xy + y^2) + 7)
    assert_eq!(p.q[0], -3.0);
    assert_eq!(p.q[1], -2.0);
    assert_eq!(p.q[2], 0.5);
    assert_eq!(p.c, -7.0);
    assert_eq!(p.quad.get(&(0, 0)), Some(&1.0));
    assert_eq!(p.quad.get(&(0, 1)), Some(&1.0));
    assert_eq!(p.quad.get(&(1, 1)), Some(&1.0));
    // optimum: max 3x + 2y - 0.5 z - (x+y)^2/2 + 7 with z = x - 0.5
    let r = miqp::solve(p, &settings()).unwrap();
    assert_eq!(r.status, MiqpStatus::Optimal);
    let x = r.x.unwrap();
    // stationarity in x, y: 3 - 0.5 - s = 0 and 2 - s = 0 cannot both hold; s = x + y
    // the optimum is on y's upper side ... check against a fine grid instead of by hand
    let f = |x: f64, y: f64| 3.0 * x + 2.0 * y - 0.5 * (x - 0.5) - 0.5 * (x + y).powi(2) + 7.0;
    let mut best = f64::NEG_INFINITY;
    for i in 0..=800 {
        for k in 0..=800 {
            let (xx, yy) = (-2.0 + 5.0 * i as f64 / 800.0, -1.0 + 5.0 * k as f64 / 800.0);
            if xx <= 3.0 && xx + yy <= 4.0 && xx - yy >= -2.0 {
                best = best.max(f(xx, yy));
            }
        }
    }
    let ours = lp.file_objective(r.objective);
    assert!(
        ours >= best - 1e-9 && ours <= best + 1e-3,
        "ours {ours} grid {best}"
    );
    assert!((f(x[0], x[1]) - ours).abs() < 1e-9);
}

/// Names with brackets as gurobipy writes them (`addVars` names `w[0]`, `p[0,1]`): before, the
/// reader stopped at the `[` and refused every such file. A `[` at a token's start still opens
/// the quadratic part, and a `]` without its `[` in the name still closes it (`y]`).
#[test]
fn lp_reads_bracketed_names_as_gurobi_writes_them() {
    let text = r"Minimize
 obj: 2 w[0] + p[0,1] + [ 2 w[0] ^2 + 2 w[0] * p[0,1] + 2 p[0,1] ^2
  + 2 y^2 + 2 p[0,1]*y] / 2
Subject To
 budget[0]: w[0] + p[0,1] + y >= 1
 link[0,1]: p[0,1] - z[1] <= 0
Bounds
 w[0] <= 1
Binaries
 z[1]
End
";
    let lp = read_lp(text).unwrap();
    let p = &lp.miqp;
    let names: Vec<&str> = p.vars.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["w[0]", "p[0,1]", "y", "z[1]"]);
    assert_eq!(p.rows[0].name, "budget[0]");
    assert_eq!(p.rows[1].name, "link[0,1]");
    assert_eq!((p.vars[0].lb, p.vars[0].ub), (0.0, 1.0));
    assert_eq!(p.binaries(), vec![3]);
    // `P` of `1/2 x'Px`: the squares twice, the products once
    assert_eq!(p.quad.get(&(0, 0)), Some(&2.0));
    assert_eq!(p.quad.get(&(0, 1)), Some(&1.0));
    assert_eq!(p.quad.get(&(1, 2)), Some(&1.0));
    assert_eq!(p.quad.get(&(2, 2)), Some(&2.0));
    // min 2a + b + a^2 + ab + b^2 + y^2 + by, a + b + y >= 1, b <= z: at the optimum the
    // row binds; written back (names sanitized) and read again: the same optimum
    let r = miqp::solve(p, &settings()).unwrap();
    assert_eq!(r.status, MiqpStatus::Optimal);
    let again = read_lp(&write_lp(p)).unwrap().miqp;
    let r2 = miqp::solve(&again, &settings()).unwrap();
    assert!((r.objective - r2.objective).abs() < 1e-9);
    let x = r.x.unwrap();
    assert!(x[0] + x[1] + x[2] >= 1.0 - 1e-9);
}

/// HiGHS ends every LP file it writes with an empty `semi` section: an unsupported section
/// without entries is read (and one with entries still refused, above).
#[test]
fn lp_empty_unsupported_sections_are_read() {
    let text = "\\ File written by HiGHS .lp file handler\nmin\n obj: +2 c0 +1 c1\nst\n r0: +1 c0 +1 c1 >= 1\nbounds\n c0 <= 4\nbin\n c1\nsemi\nsos2\nend\n";
    let p = read_lp(text).unwrap().miqp;
    assert_eq!(p.n(), 2);
    assert_eq!(p.binaries(), vec![1]);
    let r = miqp::solve(&p, &settings()).unwrap();
    assert_eq!(r.status, MiqpStatus::Optimal);
    assert!((r.objective - 1.0).abs() < 1e-9, "{}", r.objective);
    let e = read_lp("min\n obj: x\nsemi\n x\nend\n").expect_err("a semi-continuous x");
    assert_eq!(e.line, 3, "{e}");
}

/// Row names that are numbers, as SCIP writes the rows of MPS files (MIPLIB's egout: `001:`,
/// dcmulti: `2:`); SCIP, HiGHS and Gurobi read them, and the reader refused them. A number
/// glued to a name stays a coefficient (`2y` is 2 y, as CPLEX, SCIP and HiGHS read it).
#[test]
fn lp_reads_numeric_row_names() {
    let text = "Minimize\n obj: x + 2y\nSubject To\n 001: x + y >= 1\n 2: x - y <= 0.5\n c: 2y <= 3\nEnd\n";
    let p = read_lp(text).unwrap().miqp;
    let names: Vec<&str> = p.rows.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["001", "2", "c"]);
    assert_eq!(p.n(), 2);
    assert_eq!(p.q, vec![1.0, 2.0]);
    assert_eq!(p.rows[2].coeffs, vec![(1, 2.0)]);
    let r = miqp::solve(&p, &settings()).unwrap();
    assert_eq!(r.status, MiqpStatus::Optimal);
    // x = 0.75, y = 0.25
    assert!((r.objective - 1.25).abs() < 1e-9, "{}", r.objective);
}

/// A row without variables (MIPLIB's p0033 has `ZBESTROW: <= +0` as SCIP writes it; CPLEX,
/// Gurobi, SCIP and HiGHS read it, the reader refused it): kept, satisfied or infeasible by its
/// bounds with presolve and without, and written back.
#[test]
fn lp_rows_without_variables_are_read() {
    let ok = "Minimize\n obj: x + y\nSubject To\n c: x + y >= 1\n e: <= 0\n f: >= -2\nEnd\n";
    let bad = "Minimize\n obj: x + y\nSubject To\n c: x + y >= 1\n e: >= 1\nEnd\n";
    for presolve in [true, false] {
        let s = MiqpSettings {
            presolve,
            ..settings()
        };
        let p = read_lp(ok).unwrap().miqp;
        assert_eq!(p.m(), 3);
        assert!(p.rows[1].coeffs.is_empty());
        let r = miqp::solve(&p, &s).unwrap();
        assert_eq!(r.status, MiqpStatus::Optimal, "presolve {presolve}");
        assert!((r.objective - 1.0).abs() < 1e-9);
        let back = read_lp(&write_lp(&p)).unwrap().miqp;
        assert_eq!(back.m(), 3);
        assert_eq!(miqp::solve(&back, &s).unwrap().status, MiqpStatus::Optimal);
        let p = read_lp(bad).unwrap().miqp;
        let r = miqp::solve(&p, &s).unwrap();
        assert_eq!(r.status, MiqpStatus::Infeasible, "presolve {presolve}");
    }
}

/// Bounds and right-hand sides from 1e20 on are infinite, as CPLEX, Gurobi, SCIP and HiGHS read
/// them (each stores `y <= 1e20` as its infinity). The reader took 1e30 as the threshold and
/// `min -x - y, y <= 1e20` ended "optimal" at -1e20 where every peer says unbounded.
#[test]
fn lp_bounds_from_1e20_are_infinite() {
    let text = "Minimize\n obj: - x - y\nSubject To\n c: x - y <= 1\n d: x + y >= -1e20\nBounds\n x <= 5e19\n y <= 1e20\nEnd\n";
    let p = read_lp(text).unwrap().miqp;
    assert_eq!(p.vars[0].ub, 5e19);
    assert_eq!(p.vars[1].ub, INF);
    assert_eq!(p.rows[1].lo, -INF);
    let text =
        "Minimize\n obj: - x - y\nSubject To\n c: x - y <= 1\nBounds\n x <= 5\n y <= 1e20\nEnd\n";
    let p = read_lp(text).unwrap().miqp;
    let r = miqp::solve(&p, &settings()).unwrap();
    assert_eq!(r.status, MiqpStatus::Unbounded, "{:?}", r.status);
}

#[test]
fn lp_minimal_and_alternative_keywords() {
    let lp = read_lp("min\n obj: x\nst\n x >= 1\nEnd\n").unwrap();
    let r = miqp::solve(&lp.miqp, &settings()).unwrap();
    assert!((r.objective - 1.0).abs() < 1e-8, "{}", r.objective);
    let lp = read_lp(
        "Minimise\n 2 a + b + [ a^2 ]\nSubject To\n a + b >= 2\nBounds\n a <= 10\nBin\n b\nEnd",
    )
    .unwrap();
    // without '/ 2' the bracket is the plain quadratic: a^2
    assert_eq!(lp.miqp.quad.get(&(0, 0)), Some(&2.0));
    assert_eq!(lp.miqp.binaries(), vec![1]);
    // Gurobi writes the objective constant as a variable `Constant` fixed at 1
    let lp = read_lp(
        "Minimize\n  2 x + d + 5.5 Constant + [ 2 x ^2 ] / 2\nSubject To\n c: x + d >= 1\nBounds\n -3 <= x <= 3\n Constant = 1\nBinaries\n d\nEnd\n",
    )
    .unwrap();
    assert_eq!(lp.miqp.n(), 2);
    assert_eq!(lp.miqp.c, 5.5);
    assert_eq!(lp.miqp.binaries(), vec![1]);
    let r = miqp::solve(&lp.miqp, &settings()).unwrap();
    assert!((r.objective - 6.5).abs() < 1e-9, "{}", r.objective);
    let lp = read_lp("minimum\n x\ns.t.\n c: x >= 1\nend").unwrap();
    assert_eq!(lp.miqp.rows[0].name, "c");
}

#[test]
fn lp_malformed_files_name_line_and_reason() {
    let cases: &[(&str, usize, &str)] = &[
        ("Subject To\n x >= 1\nEnd\n", 1, "Minimize"),
        ("Minimize\n obj: x +\nSubject To\n x >= 1\nEnd\n", 3, "term"),
        (
            "Minimize\n obj: x\nSubject To\n c1: x + y 3\nEnd\n",
            4,
            "relation",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c1: x + y <=\nEnd\n",
            5,
            "number",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c1: x + [ y ^ 2 ] <= 3\nEnd\n",
            4,
            "quadratic rows",
        ),
        (
            "Minimize\n obj: [ x ^ 3 ] / 2\nSubject To\nEnd\n",
            2,
            "exponent 2",
        ),
        ("Minimize\n obj: [ x ^ 2 \nSubject To\nEnd\n", 3, "']'"),
        (
            "Minimize\n obj: x\nSubject To\n c: x >= 1\nBounds\n x <> 3\nEnd\n",
            6,
            "number",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c: x >= 1\nBounds\n 0 <= 3\nEnd\n",
            6,
            "variable in a bound",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c: x >= 1\nGenerals\n x\nEnd\n",
            6,
            "general integer",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c: x >= 1\nSOS\n s1: x:1\nEnd\n",
            5,
            "not supported",
        ),
        ("Minimize\n obj: x # y\nEnd\n", 2, "'+', '-'"),
        (
            "Minimize\n obj: 2 x\nSubject To\n c: x >= 1e\nEnd\n",
            4,
            "malformed number",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c: x ?= 1\nEnd\n",
            4,
            "relation",
        ),
    ];
    for (text, line, what) in cases {
        match read_lp(text) {
            Ok(_) => panic!("accepted malformed file:\n{text}"),
            Err(e) => {
                assert_eq!(e.line, *line, "{text}\n-> {e}");
                assert!(e.message.contains(what), "{text}\n-> {e} (wanted '{what}')");
            }
        }
    }
}

#[test]
fn lp_writer_sanitizes_names() {
    let mut p = Miqp::new("names");
    let a = p.add_var("e1", 0.0, 1.0);
    let b = p.add_var("1st var", 0.0, 1.0);
    let c = p.add_var("x[0]", 0.0, 1.0);
    let d = p.add_var("x_0", 0.0, 1.0);
    let e = p.add_var("st", 0.0, 1.0);
    let f = p.add_var("", 0.0, 1.0);
    p.q = vec![1.0; 6];
    p.add_row(
        "row:1",
        vec![(a, 1.0), (b, 1.0), (c, 1.0), (d, 1.0), (e, 1.0), (f, 1.0)],
        1.0,
        INF,
    );
    let text = write_lp(&p);
    let back = read_lp(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let names: Vec<String> = back.miqp.vars.iter().map(|v| v.name.clone()).collect();
    let mut uniq = names.clone();
    uniq.sort();
    uniq.dedup();
    assert_eq!(uniq.len(), 6, "{names:?}");
    assert_eq!(back.miqp.m(), 1);
    let r = miqp::solve(&back.miqp, &settings()).unwrap();
    assert!((r.objective - 1.0).abs() < 1e-9);
}

/// Rows of constants only, in a problem without variables, are written as `name: 0 = rhs` and
/// read back: an infeasible one stays infeasible (fuzz lp finding: the writer left the row's
/// name alone on its line, glued to `Bounds`).
#[test]
fn lp_rows_of_constants_only_round_trip() {
    let p = read_lp("min\nst 6833 = 0.\n").unwrap().miqp;
    assert_eq!((p.n(), p.m()), (0, 1));
    let text = write_lp(&p);
    let back = read_lp(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!((back.miqp.n(), back.miqp.m()), (0, 1), "{text}");
    let r = miqp::solve(&back.miqp, &settings()).unwrap();
    assert_eq!(r.status, miqp::MiqpStatus::Infeasible, "{text}");
    let ok = read_lp("min\nst c: 1 <= 2\n").unwrap().miqp;
    let back = read_lp(&write_lp(&ok)).unwrap().miqp;
    assert_eq!(back.m(), 1);
    assert_eq!(
        miqp::solve(&back, &settings()).unwrap().status,
        miqp::MiqpStatus::Optimal
    );
}

/// Variables and rows named like a section keyword (the ones the reader refuses, such as `sos1`,
/// too) are renamed on writing, so that a bound line never reads as a section (fuzz lp finding).
#[test]
fn lp_writer_renames_every_section_keyword() {
    let words = [
        "sos1", "sos2", "sos", "pwl", "lazy", "user", "semi", "semis", "end", "free", "bounds",
        "bound", "binaries", "bin", "generals", "integers", "st", "subject", "such", "minimize",
        "max",
    ];
    let mut p = Miqp::new("keywords");
    let vars: Vec<usize> = words.iter().map(|w| p.add_var(*w, 0.0, 2.0)).collect();
    p.q = vec![1.0; words.len()];
    for (i, w) in words.iter().enumerate() {
        p.add_row(*w, vec![(vars[i], 1.0)], 1.0, INF);
    }
    let text = write_lp(&p);
    let back = read_lp(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(back.miqp.n(), words.len());
    assert_eq!(back.miqp.m(), words.len());
    let r = miqp::solve(&back.miqp, &settings()).unwrap();
    assert!((r.objective - words.len() as f64).abs() < 1e-9);
}

/// Every error carries the byte span of its token, on the line it names; at the end of the file
/// the span is empty at the end of the last line.
#[test]
fn lp_errors_carry_the_token_span() {
    let cases: &[(&str, &str)] = &[
        (
            "Minimize\n obj: x +\nSubject To\n c: x >= 1\nEnd\n",
            "Subject To",
        ),
        ("Minimize\n obj: x\nSubject To\n c: x >= 1e\nEnd\n", "1e"),
        ("Minimize\n obj: x\nSubject To\n c: x ?= 1\nEnd\n", "?"),
        (
            "Minimize\r\n obj: x\r\nSubject To\r\n c: x y >= 1\r\nEnd\r\n",
            "y",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c: x >= 1\nSOS\n s1: x:1\n",
            "SOS",
        ),
    ];
    for (text, token) in cases {
        let e = read_lp(text).expect_err(text);
        assert_eq!(&text[e.span.start..e.span.end], *token, "{text}\n-> {e}");
        let line = text[..e.span.start].matches('\n').count() + 1;
        assert_eq!(e.line, line, "{text}\n-> {e}");
    }
    let text = "Minimize\n obj: x\nSubject To\n c: x >=\n";
    let e = read_lp(text).expect_err(text);
    assert_eq!((e.line, e.span.start, e.span.end), (4, 36, 36), "{e}");
    let shown = e.render("t.lp", text, false);
    assert!(shown.contains("t.lp:4:9"), "{shown}");
}

/// Numbers that overflow to infinity are errors at the number where no infinity is meaningful
/// (coefficients, constants) or satisfiable (`>= +inf`, `<= -inf`, `= inf`); `nan` is no number.
#[test]
fn lp_nonfinite_values_are_located_errors() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "Minimize\n obj: 1e400 x\nEnd\n",
            "1e400",
            "coefficient of 'x'",
        ),
        ("Minimize\n obj: x + 1e400\nEnd\n", "1e400", "constant term"),
        (
            "Minimize\n obj: [ 1e999 x ^ 2 ] / 2\nEnd\n",
            "1e999",
            "quadratic term",
        ),
        (
            "Minimize\n obj: 1e400 [ x ^ 2 ] / 2\nEnd\n",
            "1e400",
            "quadratic part",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c: x + 1e400 y >= 1\nEnd\n",
            "1e400",
            "'y'",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c: x >= 1e400\nEnd\n",
            "1e400",
            "no value",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c: x = -inf\nEnd\n",
            "-inf",
            "no value",
        ),
        (
            "Minimize\n obj: x\nBounds\n x >= +inf\nEnd\n",
            "+inf",
            "lower bound of 'x'",
        ),
        (
            "Minimize\n obj: x\nBounds\n inf <= x\nEnd\n",
            "inf",
            "lower bound of 'x'",
        ),
        (
            "Minimize\n obj: x\nBounds\n -1 <= x <= -1e30\nEnd\n",
            "-1e30",
            "upper bound",
        ),
        (
            "Minimize\n obj: x\nBounds\n x = 1e300000\nEnd\n",
            "1e300000",
            "fixed at inf",
        ),
        (
            "Minimize\n obj: x\nSubject To\n c: x = nan\nEnd\n",
            "nan",
            "a number",
        ),
    ];
    for (text, token, what) in cases {
        let e = read_lp(text).expect_err(text);
        assert_eq!(&text[e.span.start..e.span.end], *token, "{text}\n-> {e}");
        assert!(e.message.contains(what), "{text}\n-> {e} (wanted '{what}')");
    }
    // infinities where they mean "no bound" stay accepted
    let lp =
        read_lp("Minimize\n obj: x\nSubject To\n c: x <= 1e400\nBounds\n -inf <= x <= inf\nEnd\n")
            .unwrap();
    assert_eq!(lp.miqp.vars[0].lb, f64::NEG_INFINITY);
}
