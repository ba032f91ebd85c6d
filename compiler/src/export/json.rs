//! The MLD as JSON, exactly the layout of `cli.md`: HYSDEL 2's field names; matrices as arrays
//! of rows (an empty matrix keeps its shape: `nx` empty rows, say); vectors as arrays;
//! infinite bounds as the strings `"Inf"` / `"-Inf"`; `names: {x, u, y, d, z}`;
//! `rows: [{section, line, text, equality}]`. Also the reader of that layout.
#![allow(non_snake_case)]

use crate::mld::{Mat, Mld, RowSource};
use dsl::ast::{SectionKind, Span};
use serde_json::Value;

fn push_number(out: &mut String, v: f64) {
    if v == 0.0 {
        out.push('0');
    } else if v.is_finite() {
        out.push_str(&super::exact(v));
    } else if v.is_nan() {
        out.push_str("\"NaN\"");
    } else if v > 0.0 {
        out.push_str("\"Inf\"");
    } else {
        out.push_str("\"-Inf\"");
    }
}

fn string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

fn push_vector(out: &mut String, v: &[f64]) {
    out.push('[');
    for (i, &x) in v.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        push_number(out, x);
    }
    out.push(']');
}

fn vector(v: &[f64]) -> String {
    let mut s = String::new();
    push_vector(&mut s, v);
    s
}

fn matrix(m: &Mat) -> String {
    if m.nrows == 0 {
        return "[]".into();
    }
    let mut s = String::with_capacity(m.nrows * (m.ncols * 3 + 8));
    s.push_str("[\n");
    for i in 0..m.nrows {
        if i > 0 {
            s.push_str(",\n");
        }
        s.push_str("    ");
        push_vector(&mut s, m.row(i));
    }
    s.push_str("\n  ]");
    s
}

fn names(v: &[String]) -> String {
    format!(
        "[{}]",
        v.iter().map(|s| string(s)).collect::<Vec<_>>().join(", ")
    )
}

/// The MLD as JSON text (one matrix row per line).
pub fn to_json(m: &Mld) -> String {
    let mut f: Vec<(String, String)> = Vec::new();
    let mut put = |k: &str, v: String| f.push((k.to_string(), v));
    put("name", string(&m.name));
    for (k, v) in m.named_counts() {
        put(k, v.to_string());
    }
    for (k, mat) in m.named_matrices() {
        put(k, matrix(mat));
    }
    for (k, v) in m.named_vectors() {
        put(k, vector(v));
    }
    for (k, v) in m.named_bounds() {
        put(k, vector(v));
    }
    put(
        "names",
        format!(
            "{{\"x\": {}, \"u\": {}, \"y\": {}, \"d\": {}, \"z\": {}}}",
            names(&m.names.x),
            names(&m.names.u),
            names(&m.names.y),
            names(&m.names.d),
            names(&m.names.z)
        ),
    );
    let rows: Vec<String> = m
        .rows
        .iter()
        .map(|r| {
            format!(
                "    {{\"section\": {}, \"line\": {}, \"text\": {}, \"equality\": {}}}",
                string(crate::lower::section_name(r.section)),
                r.line,
                string(&r.text),
                r.equality
            )
        })
        .collect();
    put(
        "rows",
        if rows.is_empty() {
            "[]".into()
        } else {
            format!("[\n{}\n  ]", rows.join(",\n"))
        },
    );
    let body: Vec<String> = f
        .into_iter()
        .map(|(k, v)| format!("  {}: {v}", string(&k)))
        .collect();
    format!("{{\n{}\n}}\n", body.join(",\n"))
}

fn section_of(s: &str) -> Option<SectionKind> {
    use SectionKind as S;
    Some(match s {
        "AUX" => S::Aux,
        "AD" => S::Ad,
        "DA" => S::Da,
        "LOGIC" => S::Logic,
        "LINEAR" => S::Linear,
        "CONTINUOUS" => S::Continuous,
        "AUTOMATA" => S::Automata,
        "MUST" => S::Must,
        "OUTPUT" => S::Output,
        _ => return None,
    })
}

fn get_num(v: &Value, what: &str) -> Result<f64, String> {
    match v {
        Value::Number(n) => n.as_f64().ok_or_else(|| format!("{what}: not a number")),
        Value::String(s) if s == "Inf" => Ok(f64::INFINITY),
        Value::String(s) if s == "-Inf" => Ok(f64::NEG_INFINITY),
        Value::String(s) if s == "NaN" => Ok(f64::NAN),
        _ => Err(format!("{what}: expected a number, \"Inf\" or \"-Inf\"")),
    }
}

fn field<'a>(o: &'a Value, k: &str) -> Result<&'a Value, String> {
    o.get(k).ok_or_else(|| format!("missing field `{k}`"))
}

fn get_count(o: &Value, k: &str) -> Result<usize, String> {
    field(o, k)?
        .as_u64()
        .map(|v| v as usize)
        .ok_or_else(|| format!("`{k}` must be a non-negative integer"))
}

fn get_vec(o: &Value, k: &str, len: usize) -> Result<Vec<f64>, String> {
    let a = field(o, k)?
        .as_array()
        .ok_or_else(|| format!("`{k}` must be an array"))?;
    if a.len() != len {
        return Err(format!("`{k}` has {} entries, expected {len}", a.len()));
    }
    a.iter()
        .enumerate()
        .map(|(i, v)| get_num(v, &format!("{k}[{i}]")))
        .collect()
}

fn get_mat(o: &Value, k: &str, r: usize, c: usize) -> Result<Mat, String> {
    let a = field(o, k)?
        .as_array()
        .ok_or_else(|| format!("`{k}` must be an array of rows"))?;
    if a.len() != r {
        return Err(format!("`{k}` has {} rows, expected {r}", a.len()));
    }
    let mut m = Mat::zeros(r, c);
    for (i, row) in a.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| format!("`{k}` row {i} must be an array"))?;
        if row.len() != c {
            return Err(format!(
                "`{k}` row {i} has {} entries, expected {c}",
                row.len()
            ));
        }
        for (j, v) in row.iter().enumerate() {
            m.set(i, j, get_num(v, &format!("{k}[{i}][{j}]"))?);
        }
    }
    Ok(m)
}

fn get_names(o: &Value, k: &str, len: usize) -> Result<Vec<String>, String> {
    let a = field(o, k)?
        .as_array()
        .ok_or_else(|| format!("names.{k} must be an array"))?;
    if a.len() != len {
        return Err(format!("names.{k} has {} entries, expected {len}", a.len()));
    }
    a.iter()
        .map(|v| {
            v.as_str()
                .map(str::to_string)
                .ok_or_else(|| format!("names.{k} must hold strings"))
        })
        .collect()
}

/// Read an MLD back from the JSON layout (source spans, column origins and the IR variable
/// map are not part of the layout and come back empty).
pub fn from_json(text: &str) -> Result<Mld, String> {
    let o: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let name = field(&o, "name")?
        .as_str()
        .ok_or("`name` must be a string")?
        .to_string();
    let c = |k: &str| get_count(&o, k);
    let (nx, nu, ny, nd, nz, ne) = (c("nx")?, c("nu")?, c("ny")?, c("nd")?, c("nz")?, c("ne")?);
    let mut m = Mld::empty(&name, nx, nu, ny, nd, nz);
    m.ne = ne;
    m.nxr = c("nxr")?;
    m.nxb = c("nxb")?;
    m.nur = c("nur")?;
    m.nub = c("nub")?;
    m.nyr = c("nyr")?;
    m.nyb = c("nyb")?;
    m.A = get_mat(&o, "A", nx, nx)?;
    m.B1 = get_mat(&o, "B1", nx, nu)?;
    m.B2 = get_mat(&o, "B2", nx, nd)?;
    m.B3 = get_mat(&o, "B3", nx, nz)?;
    m.C = get_mat(&o, "C", ny, nx)?;
    m.D1 = get_mat(&o, "D1", ny, nu)?;
    m.D2 = get_mat(&o, "D2", ny, nd)?;
    m.D3 = get_mat(&o, "D3", ny, nz)?;
    m.E1 = get_mat(&o, "E1", ne, nu)?;
    m.E2 = get_mat(&o, "E2", ne, nd)?;
    m.E3 = get_mat(&o, "E3", ne, nz)?;
    m.E4 = get_mat(&o, "E4", ne, nx)?;
    m.B5 = get_vec(&o, "B5", nx)?;
    m.D5 = get_vec(&o, "D5", ny)?;
    m.E5 = get_vec(&o, "E5", ne)?;
    m.xl = get_vec(&o, "xl", nx)?;
    m.xu = get_vec(&o, "xu", nx)?;
    m.ul = get_vec(&o, "ul", nu)?;
    m.uu = get_vec(&o, "uu", nu)?;
    m.yl = get_vec(&o, "yl", ny)?;
    m.yu = get_vec(&o, "yu", ny)?;
    m.dl = get_vec(&o, "dl", nd)?;
    m.du = get_vec(&o, "du", nd)?;
    m.zl = get_vec(&o, "zl", nz)?;
    m.zu = get_vec(&o, "zu", nz)?;
    let n = field(&o, "names")?;
    m.names.x = get_names(n, "x", nx)?;
    m.names.u = get_names(n, "u", nu)?;
    m.names.y = get_names(n, "y", ny)?;
    m.names.d = get_names(n, "d", nd)?;
    m.names.z = get_names(n, "z", nz)?;
    let rows = field(&o, "rows")?
        .as_array()
        .ok_or("`rows` must be an array")?;
    if rows.len() != ne {
        return Err(format!("`rows` has {} entries, expected {ne}", rows.len()));
    }
    for (i, r) in rows.iter().enumerate() {
        let sec = field(r, "section")?
            .as_str()
            .and_then(section_of)
            .ok_or_else(|| format!("rows[{i}].section is not a section keyword"))?;
        m.rows.push(RowSource {
            section: sec,
            line: get_count(r, "line")?,
            text: field(r, "text")?
                .as_str()
                .ok_or_else(|| format!("rows[{i}].text must be a string"))?
                .to_string(),
            part: String::new(),
            equality: field(r, "equality")?
                .as_bool()
                .ok_or_else(|| format!("rows[{i}].equality must be true or false"))?,
            item: None,
            span: Span::default(),
        });
    }
    m.x_rows = vec![None; nx];
    m.y_rows = vec![None; ny];
    m.check_shapes()?;
    Ok(m)
}
