//! Exports: the JSON layout of cli.md (keys, shapes of empty matrices, "Inf"), its round trip,
//! the MATLAB/Octave script (read back by a small reader of the subset it uses, and by Octave
//! itself when it is installed), and the text listing.

mod common;

use common::*;
use compiler::export::{json, matlab, text};
use compiler::ir::{BoolExpr, ItemKind, Rel, VarKind as K, VarType};
use compiler::lower::{build_mld, LowerOptions};
use compiler::mld::Mld;
use dsl::ast::SectionKind as S;
use serde_json::Value;
use std::collections::BTreeMap;

/// nu = 0, ny = 0, nz = 0; x2 unbounded above; rows from AD, MUST == and logic.
fn small() -> Mld {
    let mut b = Builder::new("small");
    let x1 = b.real("x1", K::State, -10.0, 10.0);
    let x2 = b.var("x2", K::State, VarType::Real, Some((0.0, f64::INFINITY)));
    let d = b.boolean("d", K::Aux);
    let e = b.boolean("e", K::Aux);
    b.item(
        S::Ad,
        "d = x1 - 0.1 <= 0",
        ItemKind::Ad {
            d,
            h: aff(&[(x1, 1.0)], -0.1),
            given: None,
        },
    );
    b.item(
        S::Logic,
        "e = ~d",
        ItemKind::Logic {
            d: e,
            expr: not(var(d)),
        },
    );
    b.item(
        S::Must,
        "x1 == 0.3*x2",
        ItemKind::MustAffine {
            f: aff(&[(x1, 1.0), (x2, -0.3)], 0.0),
            rel: Rel::Eq,
        },
    );
    b.item(
        S::Continuous,
        "x1 = 0.1*x1 + 0.2*x2",
        ItemKind::Continuous {
            x: x1,
            f: aff(&[(x1, 0.1), (x2, 0.2)], 0.0),
        },
    );
    build_mld(&b.m, &LowerOptions::default()).unwrap().mld
}

/// With inputs, outputs, z and an added binary.
fn medium() -> Mld {
    let mut b = Builder::new("medium");
    let x = b.real("x", K::State, -1.0, 1.0);
    let u = b.real("u", K::Input, -2.0, 2.0);
    let ub = b.boolean("ub", K::Input);
    let z = b.free("z", K::Aux);
    let y = b.free("y", K::Output);
    b.item(
        S::Da,
        "z = IF ub & [x >= 0] THEN u ELSE -x",
        ItemKind::Da {
            z,
            cond: and(vec![var(ub), BoolExpr::Cmp(aff(&[(x, 1.0)], 0.0), Rel::Ge)]),
            then: aff(&[(u, 1.0)], 0.0),
            then_given: None,
            otherwise: aff(&[(x, -1.0)], 0.0),
            else_given: None,
        },
    );
    b.item(
        S::Continuous,
        "x = 0.5*x + z",
        ItemKind::Continuous {
            x,
            f: aff(&[(x, 0.5), (z, 1.0)], 0.0),
        },
    );
    b.item(
        S::Output,
        "y = z + 1",
        ItemKind::OutputReal {
            y,
            f: aff(&[(z, 1.0)], 1.0),
        },
    );
    build_mld(&b.m, &LowerOptions::default()).unwrap().mld
}

fn shape(v: &Value) -> (usize, Vec<usize>) {
    let rows = v.as_array().unwrap();
    (
        rows.len(),
        rows.iter().map(|r| r.as_array().unwrap().len()).collect(),
    )
}

#[test]
fn json_has_exactly_the_cli_keys_and_shapes() {
    let m = small();
    let v: Value = serde_json::from_str(&json::to_json(&m)).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    let mut want = vec![
        "name", "nx", "nxr", "nxb", "nu", "nur", "nub", "ny", "nyr", "nyb", "nd", "nz", "ne", "A",
        "B1", "B2", "B3", "C", "D1", "D2", "D3", "E1", "E2", "E3", "E4", "B5", "D5", "E5", "xl",
        "xu", "ul", "uu", "yl", "yu", "dl", "du", "zl", "zu", "names", "rows",
    ];
    want.sort();
    let mut got = keys.clone();
    got.sort();
    assert_eq!(got, want);
    assert_eq!((m.nx, m.nu, m.ny, m.nd, m.nz), (2, 0, 0, 2, 0));
    // empty matrices keep their shape
    assert_eq!(shape(&v["B1"]), (2, vec![0, 0]));
    assert_eq!(shape(&v["B3"]), (2, vec![0, 0]));
    assert_eq!(shape(&v["C"]), (0, vec![]));
    assert_eq!(shape(&v["E1"]), (m.ne, vec![0; m.ne]));
    assert_eq!(shape(&v["E2"]), (m.ne, vec![2; m.ne]));
    assert_eq!(shape(&v["A"]), (2, vec![2, 2]));
    assert_eq!(v["D5"].as_array().unwrap().len(), 0);
    assert_eq!(v["xu"][1], Value::String("Inf".into()));
    assert_eq!(v["xl"][1].as_f64(), Some(0.0));
    assert_eq!(v["names"]["x"], serde_json::json!(["x1", "x2"]));
    assert_eq!(v["names"]["u"], serde_json::json!([]));
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), m.ne);
    for r in rows {
        let mut k: Vec<&String> = r.as_object().unwrap().keys().collect();
        k.sort();
        assert_eq!(k, vec!["equality", "line", "section", "text"]);
    }
    assert_eq!(
        rows.iter()
            .filter(|r| r["equality"] == Value::Bool(true))
            .count(),
        2
    );
    assert_eq!(rows[0]["section"], Value::String("AD".into()));
    assert_eq!(rows[0]["text"], Value::String("d = x1 - 0.1 <= 0".into()));
    // numbers are exact
    assert_eq!(v["A"][0][0].as_f64(), Some(0.1));
}

#[test]
fn json_round_trip() {
    for m in [small(), medium()] {
        let text = json::to_json(&m);
        let back = json::from_json(&text).unwrap();
        assert_eq!(back.name, m.name);
        for (a, b) in [
            (&back.A, &m.A),
            (&back.B1, &m.B1),
            (&back.B2, &m.B2),
            (&back.B3, &m.B3),
            (&back.C, &m.C),
            (&back.D1, &m.D1),
            (&back.D2, &m.D2),
            (&back.D3, &m.D3),
            (&back.E1, &m.E1),
            (&back.E2, &m.E2),
            (&back.E3, &m.E3),
            (&back.E4, &m.E4),
        ] {
            assert_eq!(a, b);
        }
        assert_eq!((&back.B5, &back.D5, &back.E5), (&m.B5, &m.D5, &m.E5));
        assert_eq!(
            (&back.xl, &back.xu, &back.ul, &back.uu),
            (&m.xl, &m.xu, &m.ul, &m.uu)
        );
        assert_eq!(
            (&back.yl, &back.yu, &back.zl, &back.zu),
            (&m.yl, &m.yu, &m.zl, &m.zu)
        );
        assert_eq!((&back.dl, &back.du), (&m.dl, &m.du));
        assert_eq!(back.names, m.names);
        assert_eq!(
            (
                back.nx, back.nxr, back.nxb, back.nu, back.nur, back.nub, back.ny, back.nyr,
                back.nyb, back.nd, back.nz, back.ne
            ),
            (m.nx, m.nxr, m.nxb, m.nu, m.nur, m.nub, m.ny, m.nyr, m.nyb, m.nd, m.nz, m.ne)
        );
        for (a, b) in back.rows.iter().zip(&m.rows) {
            assert_eq!(
                (a.section, a.line, &a.text, a.equality),
                (b.section, b.line, &b.text, b.equality)
            );
        }
        // and writing again gives the same text
        assert_eq!(json::to_json(&back), text);
    }
    assert!(json::from_json("{\"name\": \"x\"}").is_err());
}

/// A value of the MATLAB subset the exporter writes.
#[derive(Debug, Clone, PartialEq)]
enum M {
    Mat(usize, usize, Vec<f64>),
    Str(String),
    Cells(Vec<String>),
}

fn parse_num(s: &str) -> f64 {
    match s {
        "Inf" => f64::INFINITY,
        "-Inf" => f64::NEG_INFINITY,
        _ => s.parse().unwrap_or_else(|_| panic!("bad number `{s}`")),
    }
}

fn parse_quoted(s: &str) -> (String, &str) {
    assert!(s.starts_with('\''), "expected a quote at `{s}`");
    let mut out = String::new();
    let b = s.as_bytes();
    let mut i = 1;
    loop {
        assert!(i < b.len(), "unterminated string");
        if b[i] == b'\'' {
            if i + 1 < b.len() && b[i + 1] == b'\'' {
                out.push('\'');
                i += 2;
                continue;
            }
            return (out, &s[i + 1..]);
        }
        let ch = s[i..].chars().next().unwrap();
        out.push(ch);
        i += ch.len_utf8();
    }
}

/// Read `S.a.b = value;` statements (what the exporter writes) into a map.
fn read_matlab(src: &str) -> BTreeMap<String, M> {
    let mut out = BTreeMap::new();
    let mut stmts = Vec::new();
    let mut cur = String::new();
    let mut depth = 0i32;
    for line in src.lines() {
        if depth == 0 && (line.starts_with('%') || line.trim().is_empty()) {
            continue;
        }
        for ch in line.chars() {
            match ch {
                '[' | '{' | '(' => depth += 1,
                ']' | '}' | ')' => depth -= 1,
                _ => {}
            }
        }
        cur.push_str(line);
        cur.push('\n');
        if depth == 0 {
            assert!(
                cur.trim_end().ends_with(';'),
                "statement without `;`: {cur}"
            );
            stmts.push(std::mem::take(&mut cur));
        }
    }
    assert_eq!(depth, 0, "unbalanced brackets");
    for st in stmts {
        let st = st.trim().trim_end_matches(';');
        let (lhs, rhs) = st.split_once(" = ").expect("assignment");
        let rhs = rhs.trim();
        if lhs == "S" {
            assert_eq!(rhs, "struct()");
            continue;
        }
        let key = lhs.strip_prefix("S.").expect("field of S").to_string();
        let val = if let Some(inner) = rhs.strip_prefix("zeros(") {
            let (r, c) = inner.trim_end_matches(')').split_once(", ").unwrap();
            M::Mat(r.parse().unwrap(), c.parse().unwrap(), vec![])
        } else if rhs == "cell(0, 1)" {
            M::Cells(vec![])
        } else if let Some(inner) = rhs.strip_prefix("logical(") {
            match parse_matrix(inner.strip_suffix(')').unwrap()) {
                m @ M::Mat(..) => m,
                o => panic!("{o:?}"),
            }
        } else if rhs.starts_with('[') {
            parse_matrix(rhs)
        } else if let Some(inner) = rhs.strip_prefix('{') {
            let mut rest = inner.trim_end_matches('}');
            let mut cells = Vec::new();
            while !rest.is_empty() {
                let (s, r) = parse_quoted(rest.trim_start());
                cells.push(s);
                rest = r.trim_start().strip_prefix(';').unwrap_or(r).trim_start();
            }
            M::Cells(cells)
        } else if rhs.starts_with('\'') {
            let (s, r) = parse_quoted(rhs);
            assert!(r.is_empty());
            M::Str(s)
        } else {
            M::Mat(1, 1, vec![parse_num(rhs)])
        };
        assert!(out.insert(key.clone(), val).is_none(), "field {key} twice");
    }
    out
}

fn parse_matrix(s: &str) -> M {
    let inner = s
        .trim()
        .strip_prefix('[')
        .unwrap()
        .strip_suffix(']')
        .unwrap();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for line in inner.split(['\n', ';']) {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        rows.push(line.split(',').map(|t| parse_num(t.trim())).collect());
    }
    let c = rows.first().map_or(0, |r| r.len());
    assert!(rows.iter().all(|r| r.len() == c), "ragged matrix {s}");
    M::Mat(rows.len(), c, rows.concat())
}

#[test]
fn matlab_script_defines_every_field() {
    for m in [small(), medium()] {
        let src = matlab::to_matlab(&m);
        let s = read_matlab(&src);
        let mat = |k: &str| match &s[k] {
            M::Mat(r, c, v) => (*r, *c, v.clone()),
            o => panic!("{k}: {o:?}"),
        };
        for (k, mm) in [
            ("A", &m.A),
            ("B1", &m.B1),
            ("B2", &m.B2),
            ("B3", &m.B3),
            ("C", &m.C),
            ("D1", &m.D1),
            ("D2", &m.D2),
            ("D3", &m.D3),
            ("E1", &m.E1),
            ("E2", &m.E2),
            ("E3", &m.E3),
            ("E4", &m.E4),
        ] {
            let (r, c, v) = mat(k);
            assert_eq!((r, c), (mm.nrows, mm.ncols), "{k}");
            if r * c > 0 {
                assert_eq!(v, mm.data, "{k}");
            }
        }
        for (k, v) in [
            ("B5", &m.B5),
            ("D5", &m.D5),
            ("E5", &m.E5),
            ("xl", &m.xl),
            ("xu", &m.xu),
            ("ul", &m.ul),
            ("uu", &m.uu),
            ("yl", &m.yl),
            ("yu", &m.yu),
            ("dl", &m.dl),
            ("du", &m.du),
            ("zl", &m.zl),
            ("zu", &m.zu),
        ] {
            let (r, c, got) = mat(k);
            assert_eq!((r, c), (v.len(), 1), "{k} is a column");
            if !v.is_empty() {
                assert_eq!(&got, v, "{k}");
            }
        }
        for (k, n) in [
            ("nx", m.nx),
            ("nxr", m.nxr),
            ("nxb", m.nxb),
            ("nu", m.nu),
            ("nd", m.nd),
            ("nz", m.nz),
            ("ne", m.ne),
        ] {
            assert_eq!(mat(k), (1, 1, vec![n as f64]), "{k}");
        }
        assert_eq!(s["name"], M::Str(m.name.clone()));
        assert_eq!(s["names.x"], M::Cells(m.names.x.clone()));
        assert_eq!(s["names.d"], M::Cells(m.names.d.clone()));
        assert_eq!(s["names.u"], M::Cells(m.names.u.clone()));
        let texts: Vec<String> = m.rows.iter().map(|r| r.text.clone()).collect();
        assert_eq!(s["rows.text"], M::Cells(texts));
        let eq = mat("rows.equality");
        assert_eq!(
            eq.2.iter().filter(|v| **v == 1.0).count(),
            m.rows.iter().filter(|r| r.equality).count()
        );
    }
}

#[test]
fn matlab_quotes_are_doubled() {
    let mut m = small();
    m.name = "it's".into();
    let src = matlab::to_matlab(&m);
    assert!(src.contains("S.name = 'it''s';"));
    assert_eq!(read_matlab(&src)["name"], M::Str("it's".into()));
}

/// Octave on PATH, or `None` after saying so on stderr; with `HYSC_REQUIRE_OCTAVE=1` (CI,
/// where Octave is installed) a missing Octave fails the test instead.
fn octave() -> Option<std::path::PathBuf> {
    match which("octave") {
        Ok(p) => Some(p),
        Err(()) => {
            assert!(
                std::env::var("HYSC_REQUIRE_OCTAVE").as_deref() != Ok("1"),
                "octave not found on PATH and HYSC_REQUIRE_OCTAVE=1"
            );
            eprintln!("skipped: octave not found (the reader tests check the scripts)");
            None
        }
    }
}

/// Run the script in Octave (when installed) and compare sizes and a few values.
#[test]
fn octave_loads_the_script() {
    let Some(path) = octave() else {
        return;
    };
    let m = medium();
    let dir = std::env::temp_dir().join(format!("hysc-octave-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("mld_medium.m"), matlab::to_matlab(&m)).unwrap();
    let script = "mld_medium; printf('%d %d %d %d %d %d\\n', size(S.A,1), size(S.B1,2), size(S.E2,1), size(S.E2,2), size(S.E3,2), numel(S.names.d)); printf('%.17g %.17g\\n', S.E5(1), S.xu(1)); printf('%d\\n', sum(S.rows.equality));";
    let out = std::process::Command::new(path)
        .args([
            "--no-gui",
            "--quiet",
            "--no-window-system",
            "--eval",
            script,
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "octave failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        format!(
            "{} {} {} {} {} {}",
            m.nx,
            m.nu,
            m.ne,
            m.nd,
            m.nz,
            m.names.d.len()
        )
    );
    let nums: Vec<f64> = lines[1].split(' ').map(|t| t.parse().unwrap()).collect();
    assert_eq!(nums, vec![m.E5[0], m.xu[0]]);
    assert_eq!(
        lines[2],
        m.rows.iter().filter(|r| r.equality).count().to_string()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn which(cmd: &str) -> Result<std::path::PathBuf, ()> {
    let path = std::env::var_os("PATH").ok_or(())?;
    std::env::split_paths(&path)
        .map(|p| p.join(cmd))
        .find(|p| p.is_file())
        .ok_or(())
}

/// The matrices of a script read back, as an MLD (counts, matrices, bounds; B5 and D5 zero
/// when the script has none).
fn mld_of_script(src: &str) -> (Mld, BTreeMap<String, M>) {
    let s = read_matlab(src);
    let count = |k: &str| match &s[k] {
        M::Mat(1, 1, v) => v[0] as usize,
        o => panic!("{k}: {o:?}"),
    };
    let (nx, nu, ny, nd, nz, ne) = (
        count("nx"),
        count("nu"),
        count("ny"),
        count("nd"),
        count("nz"),
        count("ne"),
    );
    let mut m = Mld::empty("read", nx, nu, ny, nd, nz);
    let mat = |k: &str, r: usize, c: usize| match &s[k] {
        M::Mat(rr, cc, v) => {
            assert_eq!((*rr, *cc), (r, c), "{k}");
            compiler::mld::Mat {
                nrows: r,
                ncols: c,
                data: if r * c == 0 { vec![] } else { v.clone() },
            }
        }
        o => panic!("{k}: {o:?}"),
    };
    let col = |k: &str, n: usize| match s.get(k) {
        Some(M::Mat(r, 1, v)) if *r == n => v.clone(),
        Some(M::Mat(0, 1, _)) if n == 0 => vec![],
        None => vec![0.0; n],
        o => panic!("{k}: {o:?}"),
    };
    m.A = mat("A", nx, nx);
    m.B1 = mat("B1", nx, nu);
    m.B2 = mat("B2", nx, nd);
    m.B3 = mat("B3", nx, nz);
    m.C = mat("C", ny, nx);
    m.D1 = mat("D1", ny, nu);
    m.D2 = mat("D2", ny, nd);
    m.D3 = mat("D3", ny, nz);
    m.E1 = mat("E1", ne, nu);
    m.E2 = mat("E2", ne, nd);
    m.E3 = mat("E3", ne, nz);
    m.E4 = mat("E4", ne, nx);
    m.B5 = col("B5", nx);
    m.D5 = col("D5", ny);
    m.E5 = col("E5", ne);
    m.ne = ne;
    (m, s)
}

/// HYSDEL 2's layout without `-5`: no B5, D5 fields; the constants are the columns of the input
/// `_const` = 1 (after the real inputs), and at any (x, u, d, z) the two scripts give the same
/// next state, outputs and row slacks.
#[test]
fn matlab_hysdel2_layout_moves_the_constants_to_a_constant_input() {
    use compiler::export::matlab::{to_matlab_layout, Layout, CONSTANT_INPUT};
    let m = medium();
    assert!(m.D5.iter().any(|v| *v != 0.0), "the case needs a constant");
    let (b5, _) = mld_of_script(&to_matlab_layout(&m, Layout::B5));
    let (h2, fields) = mld_of_script(&to_matlab_layout(&m, Layout::Hysdel2));
    assert!(!fields.contains_key("B5") && !fields.contains_key("D5"));
    assert!(fields.contains_key("E5"));
    assert_eq!(
        (h2.nu, h2.nz, h2.ne, h2.nx, h2.ny),
        (m.nu + 1, m.nz, m.ne, m.nx, m.ny)
    );
    let count = |k: &str| match &fields[k] {
        M::Mat(1, 1, v) => v[0] as usize,
        o => panic!("{k}: {o:?}"),
    };
    assert_eq!((count("nur"), count("nub")), (m.nur + 1, m.nub));
    let k = m.nur;
    match &fields["names.u"] {
        M::Cells(c) => assert_eq!(c[k], CONSTANT_INPUT),
        o => panic!("{o:?}"),
    }
    let entry = |key: &str| match &fields[key] {
        M::Mat(_, 1, v) => v[k],
        o => panic!("{key}: {o:?}"),
    };
    assert_eq!((entry("ul"), entry("uu")), (1.0, 1.0));
    let mut rng = 0x2545f4914f6cdd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng % 2001) as f64 / 1000.0 - 1.0
    };
    for _ in 0..50 {
        let x: Vec<f64> = (0..m.nx).map(|_| next()).collect();
        let u: Vec<f64> = (0..m.nu).map(|_| next()).collect();
        let d: Vec<f64> = (0..m.nd)
            .map(|_| f64::from(u8::from(next() > 0.0)))
            .collect();
        let z: Vec<f64> = (0..m.nz).map(|_| next()).collect();
        let mut u1 = u.clone();
        u1.insert(k, 1.0);
        assert_eq!(
            b5.next_state(&x, &u, &d, &z),
            h2.next_state(&x, &u1, &d, &z)
        );
        assert_eq!(b5.output(&x, &u, &d, &z), h2.output(&x, &u1, &d, &z));
        assert_eq!(b5.slacks(&x, &u, &d, &z), h2.slacks(&x, &u1, &d, &z));
    }
    // without constant terms the layouts differ only by the missing fields
    let s = small();
    let (h2s, f) = mld_of_script(&to_matlab_layout(&s, Layout::Hysdel2));
    assert!(!f.contains_key("B5"));
    assert_eq!((h2s.nu, h2s.nz, h2s.ne), (s.nu, s.nz, s.ne));
    assert_eq!(to_matlab_layout(&s, Layout::B5), matlab::to_matlab(&s));
}

/// Both layouts loaded in Octave: one step of each at the same point agrees (the HYSDEL 2
/// layout with `_const` = 1 as its second input), and the rows hold alike.
#[test]
fn octave_runs_both_layouts_to_the_same_step() {
    use compiler::export::matlab::{to_matlab_layout, Layout};
    let Some(octave) = octave() else {
        return;
    };
    let m = medium();
    let dir = std::env::temp_dir().join(format!("hysc-octave-layouts-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("mld_b5.m"), to_matlab_layout(&m, Layout::B5)).unwrap();
    std::fs::write(dir.join("mld_h2.m"), to_matlab_layout(&m, Layout::Hysdel2)).unwrap();
    let script = "x = 0.25; u = [-0.5; 1]; d = [1; 0]; z = -0.5; \
        mld_b5; S5 = S; mld_h2; S2 = S; \
        x5 = S5.A*x + S5.B1*u + S5.B2*d + S5.B3*z + S5.B5; \
        u2 = [u(1); 1; u(2)]; \
        x2 = S2.A*x + S2.B1*u2 + S2.B2*d + S2.B3*z; \
        y5 = S5.C*x + S5.D1*u + S5.D2*d + S5.D3*z + S5.D5; \
        y2 = S2.C*x + S2.D1*u2 + S2.D2*d + S2.D3*z; \
        s5 = S5.E1*u + S5.E4*x + S5.E5 - S5.E2*d - S5.E3*z; \
        s2 = S2.E1*u2 + S2.E4*x + S2.E5 - S2.E2*d - S2.E3*z; \
        printf('%.17g %.17g %.17g %.17g\\n', x5, x2, y5, y2); \
        printf('%d %d %d %d\\n', isfield(S2, 'B5'), isfield(S2, 'D5'), max(abs(s5 - s2)) == 0, S2.nu);";
    let out = std::process::Command::new(octave)
        .args([
            "--no-gui",
            "--quiet",
            "--no-window-system",
            "--eval",
            script,
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "octave failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    let v: Vec<f64> = lines[0].split(' ').map(|t| t.parse().unwrap()).collect();
    let (x, u, d, z) = ([0.25], [-0.5, 1.0], [1.0, 0.0], [-0.5]);
    assert_eq!((m.nx, m.nu, m.nd, m.nz), (1, 2, 2, 1));
    let want_x = m.next_state(&x, &u, &d, &z)[0];
    let want_y = m.output(&x, &u, &d, &z)[0];
    assert_eq!(v, vec![want_x, want_x, want_y, want_y], "{text}");
    assert_eq!(lines[1], "0 0 1 3", "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn text_listing_names_rows_and_sources() {
    let m = medium();
    let t = text::to_text(&m);
    assert!(t.starts_with("MLD of SYSTEM medium\n"));
    assert!(t.contains("nx = 1 (nxr 1, nxb 0), nu = 2 (nur 1, nub 1)"));
    // one listing line per row, numbered, each with its item
    let ineq = t.split("inequalities").nth(1).unwrap();
    let lines: Vec<&str> = ineq.lines().skip(1).filter(|l| !l.is_empty()).collect();
    assert_eq!(lines.len(), m.ne);
    for (i, l) in lines.iter().enumerate() {
        assert!(l.trim_start().starts_with(&format!("{}", i + 1)), "{l}");
        assert!(l.contains(" <= "), "{l}");
        assert!(l.contains("line "), "{l}");
    }
    assert!(t.contains("DA line 10: z = IF ub & [x >= 0] THEN u ELSE -x"));
    assert!(t.contains("_ad1 <-> [-x <= 0]"), "{t}");
    assert!(t.contains("x(k+1) = 0.5 x + z"));
    assert!(t.contains("y = z + 1"));
    // columns with origins
    assert!(t.contains("added for DA line 10: [-x <= 0]"), "{t}");
}
