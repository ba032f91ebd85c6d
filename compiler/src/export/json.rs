//! The MLD as JSON, exactly the layout of `cli.md`: HYSDEL 2's field names; matrices as arrays
//! of rows (an empty matrix keeps its shape: `nx` empty rows, say); vectors as arrays;
//! infinite bounds as the strings `"Inf"` / `"-Inf"`; `names: {x, u, y, d, z}`;
//! `rows: [{section, line, text, equality}]`. Also the reader of that layout.
#![allow(non_snake_case)]

use crate::mld::{Mat, Mld, RowSource, ShapeError};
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
                string(r.section.keyword()),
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

/// Why [`from_json`] could not read an MLD: the first problem found, with the field (and entry)
/// it is in.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JsonError {
    /// The text is not JSON (serde_json's message).
    #[error("not JSON: {0}")]
    NotJson(String),
    /// A required field is absent.
    #[error("missing field `{0}`")]
    MissingField(String),
    /// A field that must be a string is not.
    #[error("`{0}` must be a string")]
    NotString(&'static str),
    /// A count (`nx`, `line`, ...) that is not a non-negative integer.
    #[error("`{0}` must be a non-negative integer")]
    NotCount(String),
    /// A vector field (or `rows`) that is not an array.
    #[error("`{0}` must be an array")]
    NotArray(String),
    /// A vector field (or `rows`) of the wrong length.
    #[error("`{field}` has {len} entries, expected {want}")]
    Length {
        /// The field.
        field: String,
        /// Its length.
        len: usize,
        /// The length the counts ask for.
        want: usize,
    },
    /// A matrix field that is not an array.
    #[error("`{0}` must be an array of rows")]
    NotRows(String),
    /// A matrix with the wrong number of rows.
    #[error("`{field}` has {len} rows, expected {want}")]
    RowCount {
        /// The matrix.
        field: String,
        /// Its rows.
        len: usize,
        /// The rows the counts ask for.
        want: usize,
    },
    /// A matrix row (0-based) that is not an array.
    #[error("`{field}` row {row} must be an array")]
    RowNotArray {
        /// The matrix.
        field: String,
        /// The row, 0-based.
        row: usize,
    },
    /// A matrix row (0-based) of the wrong length.
    #[error("`{field}` row {row} has {len} entries, expected {want}")]
    RowLength {
        /// The matrix.
        field: String,
        /// The row, 0-based.
        row: usize,
        /// Its length.
        len: usize,
        /// The columns the counts ask for.
        want: usize,
    },
    /// An entry (`A[0][1]`, `xl[2]`; 0-based) that is a JSON number out of `f64`'s reach.
    #[error("{field}{}: not a number", index_text(index))]
    NotANumber {
        /// The matrix or vector.
        field: String,
        /// The entry's index (one for a vector, row and column for a matrix).
        index: Vec<usize>,
    },
    /// An entry that is neither a number nor `"Inf"`, `"-Inf"`, `"NaN"`.
    #[error("{field}{}: expected a number, \"Inf\" or \"-Inf\"", index_text(index))]
    BadNumber {
        /// The matrix or vector.
        field: String,
        /// The entry's index (one for a vector, row and column for a matrix).
        index: Vec<usize>,
    },
    /// `names.<kind>` is not an array.
    #[error("names.{0} must be an array")]
    NamesNotArray(String),
    /// `names.<kind>` has the wrong length.
    #[error("names.{kind} has {len} entries, expected {want}")]
    NamesLength {
        /// `x`, `u`, `y`, `d` or `z`.
        kind: String,
        /// Its length.
        len: usize,
        /// The count of that kind.
        want: usize,
    },
    /// `names.<kind>` holds something else than strings.
    #[error("names.{0} must hold strings")]
    NamesNotStrings(String),
    /// `rows[i].section` (0-based) is not a section keyword.
    #[error("rows[{0}].section is not a section keyword")]
    RowSection(usize),
    /// `rows[i].text` is not a string.
    #[error("rows[{0}].text must be a string")]
    RowText(usize),
    /// `rows[i].equality` is not a Boolean.
    #[error("rows[{0}].equality must be true or false")]
    RowEquality(usize),
    /// The fields read do not make a consistent MLD.
    #[error(transparent)]
    Shape(#[from] ShapeError),
}

/// `[i]` or `[i][j]`.
fn index_text(index: &[usize]) -> String {
    index.iter().map(|i| format!("[{i}]")).collect()
}

fn get_num(v: &Value, field: &str, index: &[usize]) -> Result<f64, JsonError> {
    match v {
        Value::Number(n) => n.as_f64().ok_or_else(|| JsonError::NotANumber {
            field: field.to_string(),
            index: index.to_vec(),
        }),
        Value::String(s) if s == "Inf" => Ok(f64::INFINITY),
        Value::String(s) if s == "-Inf" => Ok(f64::NEG_INFINITY),
        Value::String(s) if s == "NaN" => Ok(f64::NAN),
        _ => Err(JsonError::BadNumber {
            field: field.to_string(),
            index: index.to_vec(),
        }),
    }
}

fn field<'a>(o: &'a Value, k: &str) -> Result<&'a Value, JsonError> {
    o.get(k)
        .ok_or_else(|| JsonError::MissingField(k.to_string()))
}

fn get_count(o: &Value, k: &str) -> Result<usize, JsonError> {
    field(o, k)?
        .as_u64()
        .map(|v| v as usize)
        .ok_or_else(|| JsonError::NotCount(k.to_string()))
}

fn get_vec(o: &Value, k: &str, len: usize) -> Result<Vec<f64>, JsonError> {
    let a = field(o, k)?
        .as_array()
        .ok_or_else(|| JsonError::NotArray(k.to_string()))?;
    if a.len() != len {
        return Err(JsonError::Length {
            field: k.to_string(),
            len: a.len(),
            want: len,
        });
    }
    a.iter()
        .enumerate()
        .map(|(i, v)| get_num(v, k, &[i]))
        .collect()
}

fn get_mat(o: &Value, k: &str, r: usize, c: usize) -> Result<Mat, JsonError> {
    let a = field(o, k)?
        .as_array()
        .ok_or_else(|| JsonError::NotRows(k.to_string()))?;
    if a.len() != r {
        return Err(JsonError::RowCount {
            field: k.to_string(),
            len: a.len(),
            want: r,
        });
    }
    let mut m = Mat::zeros(r, c);
    for (i, row) in a.iter().enumerate() {
        let row = row.as_array().ok_or_else(|| JsonError::RowNotArray {
            field: k.to_string(),
            row: i,
        })?;
        if row.len() != c {
            return Err(JsonError::RowLength {
                field: k.to_string(),
                row: i,
                len: row.len(),
                want: c,
            });
        }
        for (j, v) in row.iter().enumerate() {
            m.set(i, j, get_num(v, k, &[i, j])?);
        }
    }
    Ok(m)
}

fn get_names(o: &Value, k: &str, len: usize) -> Result<Vec<String>, JsonError> {
    let a = field(o, k)?
        .as_array()
        .ok_or_else(|| JsonError::NamesNotArray(k.to_string()))?;
    if a.len() != len {
        return Err(JsonError::NamesLength {
            kind: k.to_string(),
            len: a.len(),
            want: len,
        });
    }
    a.iter()
        .map(|v| {
            v.as_str()
                .map(str::to_string)
                .ok_or_else(|| JsonError::NamesNotStrings(k.to_string()))
        })
        .collect()
}

/// Read an MLD back from the JSON layout (source spans, column origins and the IR variable
/// map are not part of the layout and come back empty).
pub fn from_json(text: &str) -> Result<Mld, JsonError> {
    let o: Value = serde_json::from_str(text).map_err(|e| JsonError::NotJson(e.to_string()))?;
    let name = field(&o, "name")?
        .as_str()
        .ok_or(JsonError::NotString("name"))?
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
        .ok_or_else(|| JsonError::NotArray("rows".to_string()))?;
    if rows.len() != ne {
        return Err(JsonError::Length {
            field: "rows".to_string(),
            len: rows.len(),
            want: ne,
        });
    }
    for (i, r) in rows.iter().enumerate() {
        let sec = field(r, "section")?
            .as_str()
            .and_then(section_of)
            .ok_or(JsonError::RowSection(i))?;
        m.rows.push(RowSource {
            section: sec,
            line: get_count(r, "line")?,
            text: field(r, "text")?
                .as_str()
                .ok_or(JsonError::RowText(i))?
                .to_string(),
            part: String::new(),
            equality: field(r, "equality")?
                .as_bool()
                .ok_or(JsonError::RowEquality(i))?,
            item: None,
            span: Span::default(),
        });
    }
    m.x_rows = vec![None; nx];
    m.y_rows = vec![None; ny];
    m.check_shapes()?;
    Ok(m)
}
