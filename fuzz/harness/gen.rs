//! A grammar-based generator of well-formed `.hys` models for the compiler's fuzz target.
//!
//! The fuzzer's bytes drive an [`arbitrary::Unstructured`] that picks a small AST-like
//! [`Model`]: bounded states and inputs, parameters, and AD, DA, LOGIC, LINEAR, CONTINUOUS,
//! AUTOMATA, MUST and OUTPUT items, sometimes a vector state updated in a `FOR` loop. Items read
//! only variables defined before them, so a generated model has no cycle among definitions:
//! it must compile, and `check` must find no counterexample. [`Model`]'s `Display` prints the
//! `.hys` text.
use arbitrary::{Result, Unstructured};
use std::fmt;

/// Coefficients and constants: moderate magnitudes (badly scaled models are another test);
/// the first, 0, only as a constant.
const NUMBERS: &[&str] = &[
    "0", "1", "-1", "0.5", "2", "-3", "10", "0.1", "1e-3", "100", "-0.25", "7",
];

/// A real-valued operand of an affine term.
#[derive(Debug, Clone)]
pub enum Real {
    /// A scalar real variable.
    Var(String),
    /// `(REAL b)` of a Boolean variable.
    FromBool(String),
}

/// One term `coef * operand`.
#[derive(Debug, Clone)]
pub struct Term {
    /// A number or a parameter's name.
    pub coef: String,
    /// The operand.
    pub operand: Real,
}

/// `t1 + t2 + ... + constant`.
#[derive(Debug, Clone)]
pub struct Affine {
    /// The terms (none: a constant).
    pub terms: Vec<Term>,
    /// The constant, if written.
    pub constant: Option<String>,
}

/// A Boolean expression over Boolean variables.
#[derive(Debug, Clone)]
pub enum BoolExpr {
    /// A Boolean variable or parameter.
    Var(String),
    /// `TRUE` or `FALSE`.
    Const(bool),
    /// `~e`.
    Not(Box<BoolExpr>),
    /// `(a OP b)` with OP one of `&`, `|`, `->`, `<-`, `<->`.
    Bin(&'static str, Box<BoolExpr>, Box<BoolExpr>),
}

/// An item of IMPLEMENTATION.
#[derive(Debug, Clone)]
pub enum Item {
    /// `d = f REL c;`
    Ad(String, Affine, &'static str, String),
    /// `z = { IF c THEN f [ELSE g] };`
    Da(String, BoolExpr, Affine, Option<Affine>),
    /// `d = c;`
    Logic(String, BoolExpr),
    /// `z = f;`
    Linear(String, Affine),
    /// `x = f;`
    Continuous(String, Affine),
    /// `b = c;`
    Automata(String, BoolExpr),
    /// `f REL c;` (`<=`, `>=`).
    MustReal(Affine, &'static str, String),
    /// A Boolean MUST.
    MustBool(BoolExpr),
    /// `y = f;`
    OutReal(String, Affine),
    /// `y = c;`
    OutBool(String, BoolExpr),
}

/// A vector state `v(n)` in `[lo, hi]` with `FOR (i = 1:n) { v(i) = a*v(i) + f; }`.
#[derive(Debug, Clone)]
pub struct VectorState {
    /// Its name.
    pub name: String,
    /// Its length.
    pub len: usize,
    /// Bounds of every element.
    pub bounds: (i32, i32),
    /// The coefficient of `v(i)`.
    pub coef: String,
    /// The rest of the update (scalars only).
    pub rest: Affine,
}

/// A generated model.
#[derive(Debug, Clone, Default)]
pub struct Model {
    /// `REAL x [lo, hi];` states.
    pub real_states: Vec<(String, (i32, i32))>,
    /// `BOOL b;` states.
    pub bool_states: Vec<String>,
    /// `REAL u [lo, hi];` inputs.
    pub real_inputs: Vec<(String, (i32, i32))>,
    /// `BOOL u;` inputs.
    pub bool_inputs: Vec<String>,
    /// `REAL p = value;` parameters.
    pub params: Vec<(String, String)>,
    /// REAL AUX variables.
    pub real_aux: Vec<String>,
    /// BOOL AUX variables.
    pub bool_aux: Vec<String>,
    /// `REAL y;` outputs.
    pub real_outputs: Vec<String>,
    /// `BOOL y;` outputs.
    pub bool_outputs: Vec<String>,
    /// A vector state, if any.
    pub vector: Option<VectorState>,
    /// The items in order.
    pub items: Vec<Item>,
}

/// Variables in scope while generating.
#[derive(Default)]
struct Scope {
    reals: Vec<String>,
    bools: Vec<String>,
    params: Vec<String>,
}

fn number(u: &mut Unstructured<'_>) -> Result<String> {
    Ok(u.choose(NUMBERS)?.to_string())
}

fn bounds(u: &mut Unstructured<'_>) -> Result<(i32, i32)> {
    let lo = u.int_in_range(-20..=5)?;
    let width = u.int_in_range(1..=30)?;
    Ok((lo, lo + width))
}

fn affine(u: &mut Unstructured<'_>, s: &Scope) -> Result<Affine> {
    let n = u.int_in_range(0..=3)?;
    let mut terms = Vec::new();
    for _ in 0..n {
        // a zero coefficient would leave no variable in a MUST item (always true or false)
        let coef = if !s.params.is_empty() && u.ratio(1, 4)? {
            u.choose(&s.params)?.clone()
        } else {
            u.choose(&NUMBERS[1..])?.to_string()
        };
        let operand = if !s.bools.is_empty() && u.ratio(1, 5)? {
            Real::FromBool(u.choose(&s.bools)?.clone())
        } else if !s.reals.is_empty() {
            Real::Var(u.choose(&s.reals)?.clone())
        } else {
            continue;
        };
        terms.push(Term { coef, operand });
    }
    let constant = if terms.is_empty() || u.arbitrary()? {
        Some(number(u)?)
    } else {
        None
    };
    Ok(Affine { terms, constant })
}

fn bool_expr(u: &mut Unstructured<'_>, s: &Scope, depth: u32) -> Result<BoolExpr> {
    let leaf = depth == 0 || u.ratio(1, 2)?;
    if leaf {
        if s.bools.is_empty() || u.ratio(1, 10)? {
            return Ok(BoolExpr::Const(u.arbitrary()?));
        }
        return Ok(BoolExpr::Var(u.choose(&s.bools)?.clone()));
    }
    if u.ratio(1, 4)? {
        return Ok(BoolExpr::Not(Box::new(bool_expr(u, s, depth - 1)?)));
    }
    let op = *u.choose(&["&", "|", "->", "<-", "<->"])?;
    Ok(BoolExpr::Bin(
        op,
        Box::new(bool_expr(u, s, depth - 1)?),
        Box::new(bool_expr(u, s, depth - 1)?),
    ))
}

impl Model {
    /// Draw a model from `u` (small: at most a few variables of each kind and 12 items).
    pub fn generate(u: &mut Unstructured<'_>) -> Result<Model> {
        let mut m = Model::default();
        let mut s = Scope::default();
        for i in 0..u.int_in_range(1..=3)? {
            m.real_states.push((format!("x{i}"), bounds(u)?));
        }
        for i in 0..u.int_in_range(0..=2)? {
            m.bool_states.push(format!("s{i}"));
        }
        for i in 0..u.int_in_range(0..=2)? {
            m.real_inputs.push((format!("u{i}"), bounds(u)?));
        }
        for i in 0..u.int_in_range(0..=2)? {
            m.bool_inputs.push(format!("e{i}"));
        }
        for i in 0..u.int_in_range(0..=2)? {
            let value = if i > 0 && u.ratio(1, 3)? {
                format!("2*p{} + {}", i - 1, number(u)?)
            } else {
                number(u)?
            };
            m.params.push((format!("p{i}"), value));
            s.params.push(format!("p{i}"));
        }
        s.reals.extend(m.real_states.iter().map(|v| v.0.clone()));
        s.reals.extend(m.real_inputs.iter().map(|v| v.0.clone()));
        s.bools.extend(m.bool_states.iter().cloned());
        s.bools.extend(m.bool_inputs.iter().cloned());
        // AUX items: each reads only what is defined before it.
        for i in 0..u.int_in_range(0..=6)? {
            match u.int_in_range(0..=3)? {
                0 => {
                    let name = format!("d{i}");
                    let rel = *u.choose(&["<=", ">=", "<", ">"])?;
                    let f = affine(u, &s)?;
                    m.items.push(Item::Ad(name.clone(), f, rel, number(u)?));
                    m.bool_aux.push(name.clone());
                    s.bools.push(name);
                }
                1 => {
                    let name = format!("z{i}");
                    let c = bool_expr(u, &s, 2)?;
                    let then = affine(u, &s)?;
                    let other = if u.arbitrary()? {
                        Some(affine(u, &s)?)
                    } else {
                        None
                    };
                    m.items.push(Item::Da(name.clone(), c, then, other));
                    m.real_aux.push(name.clone());
                    s.reals.push(name);
                }
                2 => {
                    let name = format!("d{i}");
                    m.items
                        .push(Item::Logic(name.clone(), bool_expr(u, &s, 3)?));
                    m.bool_aux.push(name.clone());
                    s.bools.push(name);
                }
                _ => {
                    let name = format!("z{i}");
                    m.items.push(Item::Linear(name.clone(), affine(u, &s)?));
                    m.real_aux.push(name.clone());
                    s.reals.push(name);
                }
            }
        }
        for (x, _) in m.real_states.clone() {
            if u.ratio(9, 10)? {
                m.items.push(Item::Continuous(x, affine(u, &s)?));
            }
        }
        for b in m.bool_states.clone() {
            if u.ratio(9, 10)? {
                m.items.push(Item::Automata(b, bool_expr(u, &s, 3)?));
            }
        }
        if u.ratio(1, 4)? {
            let name = "v".to_string();
            let len = u.int_in_range(1..=3)?;
            m.vector = Some(VectorState {
                name,
                len,
                bounds: bounds(u)?,
                coef: number(u)?,
                rest: affine(u, &s)?,
            });
        }
        for _ in 0..u.int_in_range(0..=2)? {
            let f = affine(u, &s)?;
            if u.arbitrary()? && !f.terms.is_empty() {
                let rel = *u.choose(&["<=", ">="])?;
                m.items.push(Item::MustReal(f, rel, number(u)?));
            } else {
                m.items.push(Item::MustBool(bool_expr(u, &s, 2)?));
            }
        }
        for i in 0..u.int_in_range(0..=2)? {
            if u.arbitrary()? {
                let y = format!("y{i}");
                m.items.push(Item::OutReal(y.clone(), affine(u, &s)?));
                m.real_outputs.push(y);
            } else {
                let y = format!("w{i}");
                m.items.push(Item::OutBool(y.clone(), bool_expr(u, &s, 2)?));
                m.bool_outputs.push(y);
            }
        }
        Ok(m)
    }
}

impl fmt::Display for Affine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        for t in &self.terms {
            if !first {
                f.write_str(" + ")?;
            }
            first = false;
            match &t.operand {
                Real::Var(v) => write!(f, "{}*{v}", paren(&t.coef))?,
                Real::FromBool(b) => write!(f, "{}*(REAL {b})", paren(&t.coef))?,
            }
        }
        if let Some(c) = &self.constant {
            if !first {
                f.write_str(" + ")?;
            }
            f.write_str(&paren(c))?;
        }
        Ok(())
    }
}

/// Negative numbers in parentheses: `2*(-3)` reads the same in every position.
fn paren(s: &str) -> String {
    if s.starts_with('-') {
        format!("({s})")
    } else {
        s.to_string()
    }
}

impl fmt::Display for BoolExpr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BoolExpr::Var(v) => f.write_str(v),
            BoolExpr::Const(true) => f.write_str("TRUE"),
            BoolExpr::Const(false) => f.write_str("FALSE"),
            BoolExpr::Not(e) => write!(f, "~{e}"),
            BoolExpr::Bin(op, a, b) => write!(f, "({a} {op} {b})"),
        }
    }
}

fn decl_list(f: &mut fmt::Formatter<'_>, kind: &str, names: &[String]) -> fmt::Result {
    if !names.is_empty() {
        writeln!(f, "      {kind} {};", names.join(", "))?;
    }
    Ok(())
}

fn bounded(f: &mut fmt::Formatter<'_>, vars: &[(String, (i32, i32))]) -> fmt::Result {
    for (v, (lo, hi)) in vars {
        writeln!(f, "      REAL {v} [{lo}, {hi}];")?;
    }
    Ok(())
}

impl fmt::Display for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "SYSTEM fuzz {{\n  INTERFACE {{\n    STATE {{")?;
        bounded(f, &self.real_states)?;
        decl_list(f, "BOOL", &self.bool_states)?;
        if let Some(v) = &self.vector {
            let (lo, hi) = v.bounds;
            writeln!(f, "      REAL {}({}) [{lo}, {hi}];", v.name, v.len)?;
        }
        writeln!(f, "    }}\n    INPUT {{")?;
        bounded(f, &self.real_inputs)?;
        decl_list(f, "BOOL", &self.bool_inputs)?;
        writeln!(f, "    }}\n    OUTPUT {{")?;
        decl_list(f, "REAL", &self.real_outputs)?;
        decl_list(f, "BOOL", &self.bool_outputs)?;
        writeln!(f, "    }}\n    PARAMETER {{")?;
        for (p, value) in &self.params {
            writeln!(f, "      REAL {p} = {value};")?;
        }
        writeln!(f, "    }}\n  }}\n  IMPLEMENTATION {{")?;
        if !self.real_aux.is_empty() || !self.bool_aux.is_empty() {
            writeln!(f, "    AUX {{")?;
            decl_list(f, "REAL", &self.real_aux)?;
            decl_list(f, "BOOL", &self.bool_aux)?;
            writeln!(f, "    }}")?;
        }
        for it in &self.items {
            match it {
                Item::Ad(d, g, rel, c) => {
                    writeln!(f, "    AD {{ {d} = {g} {rel} {}; }}", paren(c))?
                }
                Item::Da(z, c, then, None) => {
                    writeln!(f, "    DA {{ {z} = {{ IF {c} THEN {then} }}; }}")?
                }
                Item::Da(z, c, then, Some(other)) => writeln!(
                    f,
                    "    DA {{ {z} = {{ IF {c} THEN {then} ELSE {other} }}; }}"
                )?,
                Item::Logic(d, c) => writeln!(f, "    LOGIC {{ {d} = {c}; }}")?,
                Item::Linear(z, g) => writeln!(f, "    LINEAR {{ {z} = {g}; }}")?,
                Item::Continuous(x, g) => writeln!(f, "    CONTINUOUS {{ {x} = {g}; }}")?,
                Item::Automata(b, c) => writeln!(f, "    AUTOMATA {{ {b} = {c}; }}")?,
                Item::MustReal(g, rel, c) => writeln!(f, "    MUST {{ {g} {rel} {}; }}", paren(c))?,
                Item::MustBool(c) => writeln!(f, "    MUST {{ {c}; }}")?,
                Item::OutReal(y, g) => writeln!(f, "    OUTPUT {{ {y} = {g}; }}")?,
                Item::OutBool(y, c) => writeln!(f, "    OUTPUT {{ {y} = {c}; }}")?,
            }
        }
        if let Some(v) = &self.vector {
            writeln!(
                f,
                "    CONTINUOUS {{ FOR (i = 1:{}) {{ {n}(i) = {}*{n}(i) + {}; }} }}",
                v.len,
                paren(&v.coef),
                v.rest,
                n = v.name
            )?;
        }
        writeln!(f, "  }}\n}}")
    }
}
