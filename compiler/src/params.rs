//! Values of symbolic parameters given at compile time: `--param NAME=VALUE` (repeatable) and
//! `--params FILE.toml`, as the Hybrid Toolbox's `mld(file, params)` supplies them.
//!
//! A value is a scalar, a vector or a matrix ([`ParamValue`]). On the command line it is a
//! number, `TRUE`/`FALSE` (1/0, for BOOL parameters), or a MATLAB-style matrix literal:
//! `[0.5; 0.45; 0.3]` (a column), `[1 2 3]` or `[1, 2, 3]` (a row), `[1, 2; 3, 4]` (rows
//! separated by `;`, entries by commas or blanks); see [`parse_value`].
//!
//! A TOML file holds `NAME = value` pairs at the top level, or in a `[params]` (also
//! `[parameters]`) table, which is then the only place read (so a scenario file with other
//! settings can carry a model's parameters). A value is a number, `true`/`false` (1/0 for BOOL
//! parameters), an array of numbers (a column vector, as a scenario writes lists) or an array
//! of equally long arrays of numbers (a matrix, one array per row); see [`parse_toml`].

use std::collections::BTreeMap;
use std::fmt;

/// Why a parameter value could not be read: the message, and in the `...In` variants the place
/// (parameter, row, entry) around the cause.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A `--param` argument without `=`.
    #[error("`{0}` is not of the form NAME=VALUE")]
    NotAssignment(String),
    /// The text before `=` is not an identifier.
    #[error("`{0}` is not a parameter name")]
    BadName(String),
    /// Nothing after `=`.
    #[error("no value after `=`")]
    NoValue,
    /// The value of the parameter `name` on the command line is wrong.
    #[error("the value of `{name}`: {source}")]
    ValueOf {
        /// The parameter.
        name: String,
        /// What is wrong with its value.
        source: Box<ParamError>,
    },
    /// A matrix literal without its closing bracket.
    #[error("`{0}` lacks the closing `]`")]
    Unclosed(String),
    /// A bracket inside a matrix literal.
    #[error("unexpected `{0}` inside the matrix (write rows as `[1, 2; 3, 4]`)")]
    NestedBracket(char),
    /// A word that is not a number.
    #[error("`{0}` is not a number")]
    NotANumber(String),
    /// A number that is NaN or infinite.
    #[error("`{0}` is not finite (values must be finite)")]
    NotFinite(String),
    /// `[]`.
    #[error("the matrix `[]` is empty")]
    EmptyMatrix,
    /// Row `0` (1-based) of a matrix has no entries.
    #[error("row {0} of the matrix is empty")]
    EmptyRow(usize),
    /// Row `0` (1-based) of a matrix literal has two commas in a row or one at an end.
    #[error("row {0}: an empty entry (two commas, or a comma at an end)")]
    EmptyEntry(usize),
    /// A matrix without rows.
    #[error("a matrix needs at least one row")]
    NoRows,
    /// Rows of different lengths.
    #[error("row {row} has {len} entr{} but row 1 has {cols}", if *len == 1 { "y" } else { "ies" })]
    Ragged {
        /// The first row (1-based) whose length differs from row 1's.
        row: usize,
        /// Its length.
        len: usize,
        /// The length of row 1.
        cols: usize,
    },
    /// Entry `entry` of row `row` (both 1-based) of a matrix is wrong.
    #[error("row {row}, entry {entry}: {source}")]
    MatrixEntry {
        /// The row, 1-based.
        row: usize,
        /// The entry in the row, 1-based.
        entry: usize,
        /// What is wrong with it.
        source: Box<ParamError>,
    },
    /// Entry `entry` (1-based) of a TOML vector is wrong.
    #[error("entry {entry}: {source}")]
    VectorEntry {
        /// The entry, 1-based.
        entry: usize,
        /// What is wrong with it.
        source: Box<ParamError>,
    },
    /// The TOML document does not parse (the TOML reader's message).
    #[error("{0}")]
    Toml(String),
    /// The TOML value of the parameter `name` is wrong.
    #[error("parameter `{name}`: {source}")]
    Parameter {
        /// The parameter.
        name: String,
        /// What is wrong with its value.
        source: Box<ParamError>,
    },
    /// A TOML value of another type (its TOML type name).
    #[error("must be a number, a Boolean or an array of numbers, not {0}")]
    NotAValue(&'static str),
    /// A TOML array entry of another type (its TOML type name).
    #[error("must be a number, not {0}")]
    EntryNotANumber(&'static str),
    /// A TOML number that is NaN or infinite.
    #[error("values must be finite")]
    TomlNotFinite,
    /// `[]` in TOML.
    #[error("the array is empty")]
    EmptyArray,
    /// An array holding both numbers and arrays.
    #[error("arrays and numbers mixed (a matrix is an array of rows)")]
    Mixed,
}

/// The value of one parameter: a `rows` x `cols` matrix of finite numbers, stored row-major.
/// A scalar is 1x1, a column vector n x 1, a row vector 1 x n.
///
/// Expansion gives the parameter this value *and its shape*: a model whose default `k` has 6
/// entries can be compiled with a `k` of 7 entries.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamValue {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// The entries, row after row (`rows * cols` of them).
    pub data: Vec<f64>,
}

impl ParamValue {
    /// A 1x1 value.
    pub fn scalar(x: f64) -> ParamValue {
        ParamValue {
            rows: 1,
            cols: 1,
            data: vec![x],
        }
    }

    /// A column vector (n x 1).
    pub fn column(data: Vec<f64>) -> ParamValue {
        ParamValue {
            rows: data.len(),
            cols: 1,
            data,
        }
    }

    /// A row vector (1 x n).
    pub fn row(data: Vec<f64>) -> ParamValue {
        ParamValue {
            rows: 1,
            cols: data.len(),
            data,
        }
    }

    /// A matrix from its rows, which must be non-empty and of one length.
    pub fn matrix(rows: Vec<Vec<f64>>) -> Result<ParamValue, ParamError> {
        let cols = match rows.first() {
            None => return Err(ParamError::NoRows),
            Some(r) => r.len(),
        };
        if cols == 0 {
            return Err(ParamError::EmptyRow(1));
        }
        if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != cols) {
            return Err(ParamError::Ragged {
                row: i + 1,
                len: r.len(),
                cols,
            });
        }
        Ok(ParamValue {
            rows: rows.len(),
            cols,
            data: rows.into_iter().flatten().collect(),
        })
    }

    /// Whether the value is 1x1.
    pub fn is_scalar(&self) -> bool {
        self.rows == 1 && self.cols == 1
    }

    /// The number, if the value is 1x1.
    pub fn as_scalar(&self) -> Option<f64> {
        if self.is_scalar() {
            self.data.first().copied()
        } else {
            None
        }
    }

    /// Entry (`i`, `j`), zero-based.
    ///
    /// # Panics
    ///
    /// If the index is out of range.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        assert!(i < self.rows && j < self.cols, "index out of range");
        self.data[i * self.cols + j]
    }
}

impl From<f64> for ParamValue {
    fn from(x: f64) -> ParamValue {
        ParamValue::scalar(x)
    }
}

impl From<Vec<f64>> for ParamValue {
    /// A column vector.
    fn from(v: Vec<f64>) -> ParamValue {
        ParamValue::column(v)
    }
}

/// The literal [`parse_value`] reads: the number of a scalar, else `[a, b; c, d]`.
impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(x) = self.as_scalar() {
            return write!(f, "{x}");
        }
        f.write_str("[")?;
        for i in 0..self.rows {
            if i > 0 {
                f.write_str("; ")?;
            }
            for j in 0..self.cols {
                if j > 0 {
                    f.write_str(", ")?;
                }
                write!(f, "{}", self.data[i * self.cols + j])?;
            }
        }
        f.write_str("]")
    }
}

fn is_name(name: &str) -> bool {
    name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Parse one `NAME=VALUE` argument; the value as [`parse_value`] reads it.
pub fn parse_assignment(arg: &str) -> Result<(String, ParamValue), ParamError> {
    let (name, value) = arg
        .split_once('=')
        .ok_or_else(|| ParamError::NotAssignment(arg.to_string()))?;
    let name = name.trim();
    if !is_name(name) {
        return Err(ParamError::BadName(name.to_string()));
    }
    let v = parse_value(value).map_err(|e| ParamError::ValueOf {
        name: name.to_string(),
        source: Box::new(e),
    })?;
    Ok((name.to_string(), v))
}

/// Parse a value: a number, `TRUE`/`FALSE` (also lower case; 1/0), or a MATLAB-style matrix
/// literal in brackets whose rows are separated by `;` (or line breaks) and whose entries are
/// numbers separated by commas and/or blanks: `[0.5; 0.45]` is a column, `[1 2 3]` a row,
/// `[1, 2; 3, 4]` a 2x2 matrix. A trailing `;` is allowed. Entries are plain numbers (no
/// arithmetic: `[1 -2]` has two entries, `[1 - 2]` is refused); every number must be finite.
pub fn parse_value(text: &str) -> Result<ParamValue, ParamError> {
    let text = text.trim();
    if let Some(inner) = text.strip_prefix('[') {
        let inner = inner
            .strip_suffix(']')
            .ok_or_else(|| ParamError::Unclosed(text.to_string()))?;
        return parse_matrix(inner);
    }
    let x = match text {
        "TRUE" | "true" => 1.0,
        "FALSE" | "false" => 0.0,
        "" => return Err(ParamError::NoValue),
        _ => number(text)?,
    };
    Ok(ParamValue::scalar(x))
}

/// A finite number.
fn number(s: &str) -> Result<f64, ParamError> {
    let x = s
        .parse::<f64>()
        .map_err(|_| ParamError::NotANumber(s.to_string()))?;
    if !x.is_finite() {
        return Err(ParamError::NotFinite(s.to_string()));
    }
    Ok(x)
}

/// The inside of `[...]`.
fn parse_matrix(inner: &str) -> Result<ParamValue, ParamError> {
    if let Some(c) = inner.chars().find(|c| matches!(c, '[' | ']')) {
        return Err(ParamError::NestedBracket(c));
    }
    let mut rows: Vec<&str> = inner.split([';', '\n']).collect();
    // A trailing `;` (MATLAB accepts `[1; 2;]`).
    if rows.len() > 1 && rows.last().is_some_and(|r| r.trim().is_empty()) {
        rows.pop();
    }
    if rows.len() == 1 && rows[0].trim().is_empty() {
        return Err(ParamError::EmptyMatrix);
    }
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let row = row.trim();
        if row.is_empty() {
            return Err(ParamError::EmptyRow(i + 1));
        }
        let mut entries = Vec::new();
        for field in row.split(',') {
            let field = field.trim();
            if field.is_empty() {
                return Err(ParamError::EmptyEntry(i + 1));
            }
            for tok in field.split_whitespace() {
                let x = number(tok).map_err(|e| ParamError::MatrixEntry {
                    row: i + 1,
                    entry: entries.len() + 1,
                    source: Box::new(e),
                })?;
                entries.push(x);
            }
        }
        out.push(entries);
    }
    ParamValue::matrix(out)
}

/// Read the parameter values of a TOML document: a number or Boolean is a scalar, an array of
/// numbers a column vector, an array of arrays of numbers a matrix (one inner array per row).
/// With a `[params]` (or `[parameters]`) table, only that table is read.
pub fn parse_toml(text: &str) -> Result<BTreeMap<String, ParamValue>, ParamError> {
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ParamError::Toml(e.to_string()))?;
    let mut out = BTreeMap::new();
    // With a `[params]` table (a scenario file), other top-level entries are not parameters.
    let has_table = ["params", "parameters"]
        .iter()
        .any(|k| matches!(table.get(*k), Some(toml::Value::Table(_))));
    let take =
        |t: &toml::Table, out: &mut BTreeMap<String, ParamValue>| -> Result<(), ParamError> {
            for (k, v) in t {
                if matches!(v, toml::Value::Table(_)) {
                    continue;
                }
                out.insert(k.clone(), from_toml_value(k, v)?);
            }
            Ok(())
        };
    if !has_table {
        take(&table, &mut out)?;
    }
    for key in ["params", "parameters"] {
        if let Some(toml::Value::Table(t)) = table.get(key) {
            take(t, &mut out)?;
        }
    }
    Ok(out)
}

/// One parameter's value from TOML data (also what the Python package converts its values
/// to): a number or Boolean is a scalar, an array of numbers a column vector, an array of
/// arrays of numbers a matrix. Messages name the parameter `name`.
pub fn from_toml_value(name: &str, v: &toml::Value) -> Result<ParamValue, ParamError> {
    let named = |e| ParamError::Parameter {
        name: name.to_string(),
        source: Box::new(e),
    };
    match v {
        toml::Value::Boolean(b) => Ok(ParamValue::scalar(f64::from(u8::from(*b)))),
        toml::Value::Array(items) => toml_array(items).map_err(named),
        other => Ok(ParamValue::scalar(toml_number(other).map_err(named)?)),
    }
}

/// A finite TOML number.
fn toml_number(v: &toml::Value) -> Result<f64, ParamError> {
    let x = match v {
        toml::Value::Integer(i) => *i as f64,
        toml::Value::Float(f) => *f,
        other => return Err(ParamError::NotAValue(other.type_str())),
    };
    if !x.is_finite() {
        return Err(ParamError::TomlNotFinite);
    }
    Ok(x)
}

/// `[1, 2, 3]` (a column) or `[[1, 2], [3, 4]]` (rows).
fn toml_array(items: &[toml::Value]) -> Result<ParamValue, ParamError> {
    if items.is_empty() {
        return Err(ParamError::EmptyArray);
    }
    if items.iter().all(|v| matches!(v, toml::Value::Array(_))) {
        let mut rows = Vec::with_capacity(items.len());
        for (i, row) in items.iter().enumerate() {
            let toml::Value::Array(row) = row else {
                unreachable!()
            };
            let row: Vec<f64> = row
                .iter()
                .enumerate()
                .map(|(j, v)| {
                    toml_entry(v).map_err(|e| ParamError::MatrixEntry {
                        row: i + 1,
                        entry: j + 1,
                        source: Box::new(e),
                    })
                })
                .collect::<Result<_, _>>()?;
            rows.push(row);
        }
        return ParamValue::matrix(rows);
    }
    let data: Vec<f64> = items
        .iter()
        .enumerate()
        .map(|(i, v)| {
            toml_entry(v).map_err(|e| ParamError::VectorEntry {
                entry: i + 1,
                source: Box::new(e),
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(ParamValue::column(data))
}

/// One entry of an array.
fn toml_entry(v: &toml::Value) -> Result<f64, ParamError> {
    match v {
        toml::Value::Integer(_) | toml::Value::Float(_) => toml_number(v),
        toml::Value::Array(_) => Err(ParamError::Mixed),
        other => Err(ParamError::EntryNotANumber(other.type_str())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn val(s: &str) -> ParamValue {
        parse_value(s).unwrap_or_else(|e| panic!("{s}: {e}"))
    }

    fn err(s: &str) -> String {
        parse_assignment(s).expect_err(s).to_string()
    }

    #[test]
    fn assignment_forms() {
        assert_eq!(
            parse_assignment("Ts=0.1").unwrap(),
            ("Ts".into(), 0.1.into())
        );
        assert_eq!(
            parse_assignment(" a1 = -2e3 ").unwrap(),
            ("a1".into(), (-2000.0).into())
        );
        assert_eq!(
            parse_assignment("flag=TRUE").unwrap(),
            ("flag".into(), 1.0.into())
        );
        assert_eq!(parse_assignment("flag=false").unwrap().1, 0.0.into());
        assert!(parse_assignment("Ts").is_err());
        assert!(parse_assignment("1a=2").is_err());
        assert!(parse_assignment("a=x").is_err());
        assert!(parse_assignment("a=inf").is_err());
        assert!(parse_assignment("a=").is_err());
    }

    #[test]
    fn matrix_literals() {
        let k = val("[0.5;0.45;0.3]");
        assert_eq!((k.rows, k.cols), (3, 1));
        assert_eq!(k.data, vec![0.5, 0.45, 0.3]);
        assert_eq!(k, ParamValue::column(vec![0.5, 0.45, 0.3]));
        for s in ["[1 2 3]", "[1,2,3]", "[ 1, 2  3 ]", "[1 ,2 , 3]"] {
            assert_eq!(val(s), ParamValue::row(vec![1.0, 2.0, 3.0]), "{s}");
        }
        let a = val("[1,2;3,4]");
        assert_eq!((a.rows, a.cols), (2, 2));
        assert_eq!(a.data, vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(a.get(1, 0), 3.0);
        assert_eq!(val(" [1 2; 3 4] "), a);
        assert_eq!(val("[1; 2;]"), ParamValue::column(vec![1.0, 2.0]));
        assert_eq!(val("[1 -2e-1 +3]").data, vec![1.0, -0.2, 3.0]);
        assert_eq!(val("[7]"), ParamValue::scalar(7.0));
        assert!(val("[7]").is_scalar());
        assert_eq!(val("[1 2\n 3 4]"), a);
        let (name, v) = parse_assignment("k=[0.5, 1; 2, 3]").unwrap();
        assert_eq!(name, "k");
        assert_eq!(
            v,
            ParamValue::matrix(vec![vec![0.5, 1.0], vec![2.0, 3.0]]).unwrap()
        );
    }

    #[test]
    fn matrix_literal_errors() {
        let e = err("A=[1,2;3]");
        assert!(
            e.contains("`A`") && e.contains("row 2 has 1 entry but row 1 has 2"),
            "{e}"
        );
        let e = err("A=[1 2 3; 4 5]");
        assert!(e.contains("row 2 has 2 entries but row 1 has 3"), "{e}");
        let e = err("k=[1; x; 3]");
        assert!(
            e.contains("row 2, entry 1") && e.contains("`x` is not a number"),
            "{e}"
        );
        let e = err("k=[1, 5/10]");
        assert!(e.contains("`5/10` is not a number"), "{e}");
        let e = err("k=[1 - 2]");
        assert!(e.contains("`-` is not a number"), "{e}");
        let e = err("k=[1, inf]");
        assert!(
            e.contains("row 1, entry 2") && e.contains("not finite"),
            "{e}"
        );
        let e = err("k=[1e999]");
        assert!(e.contains("not finite"), "{e}");
        let e = err("k=[NaN; 1]");
        assert!(e.contains("not finite"), "{e}");
        assert!(err("k=[]").contains("empty"));
        assert!(err("k=[ ; ]").contains("empty"));
        assert!(err("k=[1;;2]").contains("row 2 of the matrix is empty"));
        assert!(err("k=[1,,2]").contains("empty entry"));
        assert!(err("k=[1,2,]").contains("empty entry"));
        assert!(err("k=[1,2").contains("closing `]`"));
        assert!(err("k=[[1,2],[3,4]]").contains("unexpected `[`"));
        assert!(err("k=[TRUE, FALSE]").contains("`TRUE` is not a number"));
    }

    #[test]
    fn value_constructors() {
        assert_eq!(ParamValue::from(2.5), ParamValue::scalar(2.5));
        assert_eq!(ParamValue::scalar(2.5).as_scalar(), Some(2.5));
        assert_eq!(ParamValue::column(vec![1.0, 2.0]).as_scalar(), None);
        assert_eq!(
            ParamValue::from(vec![1.0, 2.0]),
            ParamValue::column(vec![1.0, 2.0])
        );
        let m = ParamValue::matrix(vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]]).unwrap();
        assert_eq!((m.rows, m.cols), (2, 3));
        assert_eq!(m.get(1, 2), 6.0);
        assert!(ParamValue::matrix(vec![]).is_err());
        assert!(ParamValue::matrix(vec![vec![]]).is_err());
        assert!(ParamValue::matrix(vec![vec![1.0], vec![1.0, 2.0]]).is_err());
        assert_eq!(m.to_string(), "[1, 2, 3; 4, 5, 6]");
        assert_eq!(ParamValue::scalar(0.25).to_string(), "0.25");
        assert_eq!(val(&m.to_string()), m);
    }

    #[test]
    fn toml_forms() {
        let m = parse_toml("Ts = 0.1\nN = 3\n[other]\nz = 1").unwrap();
        assert_eq!(m["Ts"], 0.1.into());
        assert_eq!(m["N"], 3.0.into());
        assert!(!m.contains_key("z"));
        let m = parse_toml("name = \"run\"\nk = 2\n[params]\nalpha = true\n").unwrap();
        assert_eq!(m["alpha"], 1.0.into());
        assert!(!m.contains_key("k"), "only [params] is read when present");
        assert!(parse_toml("a = \"x\"").is_err());
        assert!(parse_toml("a = ").is_err());
    }

    #[test]
    fn toml_vectors_and_matrices() {
        let m = parse_toml(
            "name = \"scenario\"\nlist = [1, 2]\n[params]\nM = 7\nk = [0.5, 0.45, 1]\n\
             A = [[1, 2], [3, 4.5], [5, 6]]\nrow = [[1, 2, 3]]\n",
        )
        .unwrap();
        assert_eq!(m["M"], ParamValue::scalar(7.0));
        assert_eq!(m["k"], ParamValue::column(vec![0.5, 0.45, 1.0]));
        let a = &m["A"];
        assert_eq!((a.rows, a.cols), (3, 2));
        assert_eq!(a.data, vec![1.0, 2.0, 3.0, 4.5, 5.0, 6.0]);
        assert_eq!(m["row"], ParamValue::row(vec![1.0, 2.0, 3.0]));
        assert!(!m.contains_key("list"));
        // Without [params], top-level arrays are parameters too.
        let m = parse_toml("k = [1, 2]").unwrap();
        assert_eq!(m["k"], ParamValue::column(vec![1.0, 2.0]));

        let e = parse_toml("[params]\nA = [[1, 2], [3]]")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`A`") && e.contains("row 2 has 1 entry but row 1 has 2"),
            "{e}"
        );
        let e = parse_toml("k = [1, \"x\"]").unwrap_err().to_string();
        assert!(
            e.contains("`k`") && e.contains("entry 2") && e.contains("string"),
            "{e}"
        );
        let e = parse_toml("k = [1, true]").unwrap_err().to_string();
        assert!(e.contains("boolean"), "{e}");
        let e = parse_toml("k = [1, [2]]").unwrap_err().to_string();
        assert!(e.contains("mixed"), "{e}");
        let e = parse_toml("k = []").unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
        let e = parse_toml("A = [[]]").unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
        let e = parse_toml("k = [1, inf]").unwrap_err().to_string();
        assert!(e.contains("`k`") && e.contains("finite"), "{e}");
        let e = parse_toml("k = nan").unwrap_err().to_string();
        assert!(e.contains("finite"), "{e}");
        let e = parse_toml("A = [[1, [2]]]").unwrap_err().to_string();
        assert!(e.contains("row 1, entry 2"), "{e}");
    }
}
