//! The PWA form as JSON (the layout of `cli.md`, documented on [`to_json`]) and as a readable
//! listing ([`to_text`]).

use super::{Pwa, Region};
use crate::export::{affine_text, exact, num};
use crate::ir::Affine;
use crate::mld::{Mat, VecKind};
use serde_json::{json, Value};

fn number(v: f64) -> Value {
    if v.is_finite() {
        // the shortest text that reads back to the same f64, as the MLD export writes it
        serde_json::from_str(&exact(v)).unwrap_or(Value::Null)
    } else if v.is_nan() {
        Value::String("NaN".into())
    } else if v > 0.0 {
        Value::String("Inf".into())
    } else {
        Value::String("-Inf".into())
    }
}

fn vector(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| number(x)).collect())
}

fn rows(m: &Mat) -> Value {
    Value::Array((0..m.nrows).map(|i| vector(m.row(i))).collect())
}

fn region_json(p: &Pwa, r: &Region) -> Value {
    let pick = |vec: VecKind| -> Vec<u8> {
        p.binaries
            .iter()
            .zip(&r.mode)
            .filter(|(b, _)| b.vec == vec)
            .map(|(_, &v)| u8::from(v))
            .collect()
    };
    let mode: serde_json::Map<String, Value> = p
        .binaries
        .iter()
        .zip(&r.mode)
        .map(|(&b, &v)| (p.binary_name(b).to_string(), json!(u8::from(v))))
        .collect();
    let mut o = json!({
        "mode": mode,
        "d": p.d_of(r).iter().map(|&v| v as u8).collect::<Vec<_>>(),
        "xb": pick(VecKind::X),
        "ub": pick(VecKind::U),
        "dim": r.dim,
        "well_posed": r.problem.is_none(),
        "problem": r.problem,
        "equality": r.equality,
    });
    let m = o.as_object_mut().expect("an object");
    match &r.maps {
        Some(maps) => {
            m.insert("H".into(), rows(&r.h));
            m.insert("K".into(), vector(&r.k));
            for (k, v) in [
                ("A", rows(&maps.a)),
                ("B", rows(&maps.b)),
                ("f", vector(&maps.f)),
                ("C", rows(&maps.c)),
                ("D", rows(&maps.d)),
                ("g", vector(&maps.g)),
                ("Z", rows(&maps.z)),
                ("z0", vector(&maps.z0)),
            ] {
                m.insert(k.into(), v);
            }
        }
        None => {
            m.insert("H".into(), Value::Null);
            m.insert("K".into(), Value::Null);
            m.insert("lifted".into(), json!({"H": rows(&r.h), "K": vector(&r.k)}));
            for k in ["A", "B", "f", "C", "D", "g", "Z", "z0"] {
                m.insert(k.into(), Value::Null);
            }
        }
    }
    o
}

/// The JSON text. Keys: `name`; `names: {x, u, y, d, z}`; `binaries` (the names of the
/// binaries the regions fix, in search order: Boolean states, Boolean inputs, d);
/// `combinations` (2^n), `examined` (full assignments tested), `empty` (of which without a
/// region), `nodes` (search nodes), `lps`; `well_posed`; `overlaps` (pairs `[i, j]` of 0-based
/// region indices whose interiors intersect; `null` when not checked); `regions`, each with
/// `mode` (binary name to 0/1), `d`, `xb`, `ub` (the values by vector), `dim` (dimension in
/// the real entries of (x, u)), `well_posed`, `problem` (`null` or why not), `equality` (per
/// row of H: tight on the whole region), `H`, `K` (the region `{(x, u) : H [x; u] <= K}`),
/// `A`, `B`, `f` (`x+ = A x + B u + f`), `C`, `D`, `g` (`y = C x + D u + g`), `Z`, `z0`
/// (`z = Z [x; u] + z0`). A region that is not well posed has `H` ... `z0` `null` and
/// `lifted: {H, K}`, its rows over `[x; u; z]`. Matrices are arrays of rows; numbers exact.
pub fn to_json(p: &Pwa) -> String {
    let names: Vec<String> = p
        .binaries
        .iter()
        .map(|&b| p.binary_name(b).to_string())
        .collect();
    let v = json!({
        "name": p.name,
        "names": {"x": p.names.x, "u": p.names.u, "y": p.names.y, "d": p.names.d, "z": p.names.z},
        "binaries": names,
        "combinations": number(p.combinations()),
        "examined": p.leaves,
        "empty": p.empty_leaves,
        "nodes": p.nodes,
        "lps": p.lps,
        "well_posed": p.well_posed(),
        "overlaps": if p.overlaps_checked {
            json!(p.overlaps.iter().map(|&(i, j)| [i, j]).collect::<Vec<_>>())
        } else {
            Value::Null
        },
        "regions": p.regions.iter().map(|r| region_json(p, r)).collect::<Vec<_>>(),
    });
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_else(|_| "{}".into());
    s.push('\n');
    s
}

/// Column names of `[x; u]` (and z after them, for lifted rows).
fn column_names(p: &Pwa) -> Vec<String> {
    p.names
        .x
        .iter()
        .chain(&p.names.u)
        .chain(&p.names.z)
        .cloned()
        .collect()
}

fn affine_of(row: &[f64], constant: f64) -> Affine {
    Affine {
        terms: row
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(j, &v)| (j, v))
            .collect(),
        constant,
    }
}

/// The inequalities of a region, readable: one-variable rows merged into ranges
/// (`-10 <= x(2) <= 10`), opposite pairs as equalities, the others as `terms <= constant`.
fn inequality_lines(cols: &[String], r: &Region) -> Vec<String> {
    let name = |j: usize| cols[j].clone();
    let n = r.h.ncols;
    let mut lo = vec![f64::NEG_INFINITY; n];
    let mut hi = vec![f64::INFINITY; n];
    let mut single = vec![false; r.h.nrows];
    for (i, one) in single.iter_mut().enumerate() {
        let nz: Vec<usize> = (0..n).filter(|&j| r.h.get(i, j) != 0.0).collect();
        if let [j] = nz[..] {
            let a = r.h.get(i, j);
            *one = true;
            if a > 0.0 {
                hi[j] = hi[j].min(r.k[i] / a);
            } else {
                lo[j] = lo[j].max(r.k[i] / a);
            }
        }
    }
    let mut out = Vec::new();
    for j in 0..n {
        match (lo[j].is_finite(), hi[j].is_finite()) {
            (true, true) if lo[j] == hi[j] => out.push(format!("{} = {}", name(j), num(lo[j]))),
            (true, true) => out.push(format!("{} <= {} <= {}", num(lo[j]), name(j), num(hi[j]))),
            (true, false) => out.push(format!("{} >= {}", name(j), num(lo[j]))),
            (false, true) => out.push(format!("{} <= {}", name(j), num(hi[j]))),
            (false, false) => {}
        }
    }
    let mut used = single.clone();
    for i in 0..r.h.nrows {
        if used[i] {
            continue;
        }
        used[i] = true;
        let f = affine_text(&affine_of(r.h.row(i), 0.0), &name);
        let partner = (i + 1..r.h.nrows).find(|&j| {
            !used[j] && (0..n).all(|c| r.h.get(i, c) == -r.h.get(j, c)) && r.k[i] == -r.k[j]
        });
        match partner {
            Some(j) => {
                used[j] = true;
                out.push(format!("{f} = {}", num(r.k[i])));
            }
            None => out.push(format!("{f} <= {}", num(r.k[i]))),
        }
    }
    out
}

fn map_lines(p: &Pwa, r: &Region) -> Vec<String> {
    let cols = column_names(p);
    let name = |j: usize| cols[j].clone();
    let Some(m) = &r.maps else { return Vec::new() };
    let mut out = Vec::new();
    let (nx, nu) = (p.nx, p.nu);
    let lhs = |a: &Mat, b: &Mat, c: f64, i: usize| {
        let mut row: Vec<f64> = a.row(i).to_vec();
        row.extend_from_slice(b.row(i));
        debug_assert_eq!(row.len(), nx + nu);
        affine_text(&affine_of(&row, c), &name)
    };
    for i in 0..p.nx {
        out.push(format!(
            "{}(k+1) = {}",
            p.names.x[i],
            lhs(&m.a, &m.b, m.f[i], i)
        ));
    }
    for i in 0..p.ny {
        out.push(format!("{} = {}", p.names.y[i], lhs(&m.c, &m.d, m.g[i], i)));
    }
    out
}

/// A readable listing: a header with the counts, then per region its mode, its inequalities
/// in the names of x and u, and its dynamics and outputs as affine expressions.
pub fn to_text(p: &Pwa) -> String {
    let mut s = format!(
        "PWA form of SYSTEM {}: {} region{} ({} of {} combinations of {} binar{} examined, {} empty; {} search nodes, {} LPs)\n",
        p.name,
        p.regions.len(),
        if p.regions.len() == 1 { "" } else { "s" },
        p.leaves,
        num(p.combinations()),
        p.binaries.len(),
        if p.binaries.len() == 1 { "y" } else { "ies" },
        p.empty_leaves,
        p.nodes,
        p.lps,
    );
    let posed = if !p.overlaps_checked {
        "overlaps not checked".to_string()
    } else if p.well_posed() {
        "well posed: z unique on every region, no two regions overlap".to_string()
    } else {
        let bad = p.regions.iter().filter(|r| r.problem.is_some()).count();
        format!(
            "NOT well posed: {bad} region{} with a non-unique z, {} overlapping pair{}{}",
            if bad == 1 { "" } else { "s" },
            p.overlaps.len(),
            if p.overlaps.len() == 1 { "" } else { "s" },
            p.overlaps
                .iter()
                .map(|&(i, j)| format!(" ({}, {})", i + 1, j + 1))
                .collect::<String>()
        )
    };
    s.push_str(&format!("{posed}\n"));
    s.push_str("  x(k+1) = A_i x + B_i u + f_i, y(k) = C_i x + D_i u + g_i on region i\n");
    let cols = column_names(p);
    for (i, r) in p.regions.iter().enumerate() {
        s.push_str(&format!("\nregion {}: {}\n", i + 1, p.mode_text(r)));
        if let Some(problem) = &r.problem {
            s.push_str(&format!("  {problem}\n  where (rows over x, u and z)\n"));
        } else {
            s.push_str(&format!("  where (dimension {})\n", r.dim));
        }
        for l in inequality_lines(&cols, r) {
            s.push_str(&format!("    {l}\n"));
        }
        let maps = map_lines(p, r);
        if !maps.is_empty() {
            s.push_str("  dynamics and outputs\n");
            for l in maps {
                s.push_str(&format!("    {l}\n"));
            }
        }
    }
    s
}
