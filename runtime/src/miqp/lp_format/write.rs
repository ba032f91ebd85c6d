//! The writer: any `Miqp` as an LP file that CPLEX, Gurobi, SCIP, HiGHS and our reader read
//! with the same optimum.

use super::Miqp;
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;

const KEYWORDS: &[&str] = &[
    "st",
    "s.t.",
    "st.",
    "subject",
    "such",
    "to",
    "that",
    "bounds",
    "bound",
    "min",
    "max",
    "minimize",
    "maximize",
    "minimise",
    "maximise",
    "minimum",
    "maximum",
    "binary",
    "binaries",
    "bin",
    "general",
    "generals",
    "gen",
    "integers",
    "integer",
    "end",
    "free",
    "inf",
    "infinity",
    "semi",
    "semis",
    "semi-continuous",
    "sos",
    // sections the reader refuses by name (see `section_keyword`)
    "sos1",
    "sos2",
    "pwl",
    "lazy",
    "user",
];

/// A name every LP reader accepts, unique among `used`.
fn sanitize(raw: &str, fallback: &str, used: &mut HashSet<String>) -> String {
    let mut s: String = raw
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    while s.ends_with('_') && s.len() > 1 && raw.ends_with(']') {
        s.pop();
    }
    if s.is_empty() {
        s = fallback.to_string();
    }
    let first = s.chars().next().unwrap_or('_');
    let exp_like = {
        let mut it = s.chars();
        matches!(it.next(), Some('e') | Some('E'))
            && matches!(it.next(), None | Some('0'..='9') | Some('e') | Some('E'))
    };
    if first.is_ascii_digit()
        || first == '.'
        || exp_like
        || KEYWORDS.contains(&s.to_ascii_lowercase().as_str())
    {
        s.insert(0, '_');
    }
    if s.len() > 200 {
        s.truncate(200);
    }
    let mut cand = s.clone();
    let mut k = 2;
    while used.contains(&cand.to_ascii_lowercase()) {
        cand = format!("{s}_{k}");
        k += 1;
    }
    used.insert(cand.to_ascii_lowercase());
    cand
}

pub(super) fn num(v: f64) -> String {
    if v == f64::INFINITY {
        "+inf".into()
    } else if v == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        let s = format!("{v:?}");
        s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
    }
}

/// Appends `sign coef name`-style terms, breaking lines before 200 characters.
struct Line<'a> {
    out: &'a mut String,
    len: usize,
    first: bool,
}

impl Line<'_> {
    fn term(&mut self, coef: f64, body: &str) {
        let mut t = String::new();
        if coef < 0.0 {
            t.push_str("- ");
        } else if !self.first {
            t.push_str("+ ");
        }
        let a = coef.abs();
        if a != 1.0 || body.is_empty() {
            t.push_str(&num(a));
            if !body.is_empty() {
                t.push(' ');
            }
        }
        t.push_str(body);
        self.raw(&t);
        self.first = false;
    }
    fn raw(&mut self, t: &str) {
        if self.len + t.len() > 200 {
            self.out.push_str("\n   ");
            self.len = 3;
        }
        self.out.push(' ');
        self.out.push_str(t);
        self.len += t.len() + 1;
    }
}

/// Write `p` in CPLEX LP format.
pub fn write_lp(p: &Miqp) -> String {
    let mut used = HashSet::new();
    // the objective constant is written as Gurobi does: `c Constant` with `Constant = 1`
    used.insert("constant".to_string());
    let vnames: Vec<String> = p
        .vars
        .iter()
        .enumerate()
        .map(|(j, v)| sanitize(&v.name, &format!("x{j}"), &mut used))
        .collect();
    let mut out = String::new();
    let _ = writeln!(out, "\\ Problem: {}", p.name.replace('\n', " "));
    let _ = writeln!(
        out,
        "\\ Written by hysc: {} variables ({} binary), {} rows",
        p.n(),
        p.binaries().len(),
        p.m()
    );
    out.push_str("Minimize\n obj:");
    {
        let mut line = Line {
            out: &mut out,
            len: 5,
            first: true,
        };
        for (j, &qj) in p.q.iter().enumerate() {
            if qj != 0.0 {
                line.term(qj, &vnames[j]);
            }
        }
        if p.c != 0.0 {
            line.term(p.c, "Constant");
        }
        let quad: Vec<_> = p.quad.iter().filter(|(_, &v)| v != 0.0).collect();
        if !quad.is_empty() {
            line.raw(if line.first { "[" } else { "+ [" });
            line.first = true;
            for (&(i, j), &v) in quad {
                if i == j {
                    line.term(v, &format!("{} ^2", vnames[i]));
                } else {
                    line.term(2.0 * v, &format!("{} * {}", vnames[i], vnames[j]));
                }
            }
            line.raw("] / 2");
            line.first = false;
        }
        if line.first {
            line.term(0.0, "");
        }
    }
    out.push_str("\nSubject To\n");
    let mut rused = HashSet::new();
    for (r, row) in p.rows.iter().enumerate() {
        let base = sanitize(&row.name, &format!("c{r}"), &mut rused);
        let mut parts: Vec<(String, &str, f64)> = Vec::new();
        if row.lo == row.hi {
            parts.push((base, "=", row.hi));
        } else {
            match (row.lo > f64::NEG_INFINITY, row.hi < f64::INFINITY) {
                (true, true) => {
                    let lo = sanitize(&format!("{base}_lo"), "", &mut rused);
                    let hi = sanitize(&format!("{base}_hi"), "", &mut rused);
                    parts.push((lo, ">=", row.lo));
                    parts.push((hi, "<=", row.hi));
                }
                (true, false) => parts.push((base, ">=", row.lo)),
                (false, true) => parts.push((base, "<=", row.hi)),
                (false, false) => continue,
            }
        }
        let mut merged: BTreeMap<usize, f64> = BTreeMap::new();
        for &(j, v) in &row.coeffs {
            *merged.entry(j).or_insert(0.0) += v;
        }
        merged.retain(|_, v| *v != 0.0);
        for (name, rel, rhs) in parts {
            let _ = write!(out, " {name}:");
            let mut line = Line {
                out: &mut out,
                len: name.len() + 2,
                first: true,
            };
            if merged.is_empty() && vnames.is_empty() {
                // a row of constants only in a problem without variables: the reader takes a
                // nonzero constant on the left (`c: 6833 = 0`, exactly `0 = -6833`); skipping
                // the row dropped an infeasible one and left its name glued to `Bounds`
                let (lhs, right) = if rhs == 0.0 { (1.0, 1.0) } else { (-rhs, 0.0) };
                line.raw(&format!("{} {rel} {}", num(lhs), num(right)));
                out.push('\n');
                continue;
            }
            if merged.is_empty() {
                line.raw(&format!("0 {}", vnames[0]));
            }
            for (&j, &v) in &merged {
                line.term(v, &vnames[j]);
            }
            line.raw(&format!("{rel} {}", num(rhs)));
            out.push('\n');
        }
    }
    out.push_str("Bounds\n");
    if p.c != 0.0 {
        out.push_str(" Constant = 1\n");
    }
    let mut generals = Vec::new();
    let mut binaries = Vec::new();
    for (j, v) in p.vars.iter().enumerate() {
        let name = &vnames[j];
        let (lb, ub) = if v.binary {
            let (lb, ub) = (v.lb.max(0.0), v.ub.min(1.0));
            if lb == 0.0 && ub == 1.0 {
                binaries.push(name.clone());
                continue;
            }
            generals.push(name.clone());
            (lb, ub)
        } else {
            (v.lb, v.ub)
        };
        let line = if lb == ub {
            format!(" {name} = {}", num(lb))
        } else if lb == f64::NEG_INFINITY && ub == f64::INFINITY {
            format!(" {name} free")
        } else if ub == f64::INFINITY {
            format!(" {name} >= {}", num(lb))
        } else {
            format!(" {} <= {name} <= {}", num(lb), num(ub))
        };
        out.push_str(&line);
        out.push('\n');
    }
    for (title, list) in [("Binaries", &binaries), ("Generals", &generals)] {
        if list.is_empty() {
            continue;
        }
        out.push_str(title);
        out.push('\n');
        for chunk in list.chunks(8) {
            out.push(' ');
            out.push_str(&chunk.join(" "));
            out.push('\n');
        }
    }
    out.push_str("End\n");
    out
}
