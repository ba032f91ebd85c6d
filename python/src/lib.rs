//! `hysc._hysc`, the native half of the Python package `hysc`: thin pyo3 wrappers over the
//! library entry points (`compiler::compile_source`, `compiler::check`, the JSON export's
//! named fields, `runtime::miqp`, `runtime::mpc::hybrid`). Arrays cross as little-endian
//! `float64` bytes with their shape or as lists; the pure-Python layer (`hysc/__init__.py`)
//! turns them into numpy arrays, so this crate needs no numpy bindings (see python/README.md).
//!
//! Errors on user input raise `hysc.HyscError` with a readable message (for models, the
//! rendered diagnostics as `hysc` prints them, without colour); nothing here panics on user
//! data: indices and lengths are checked before they reach the library.

use compiler::mld::Mld;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use runtime::miqp::lp_format::{read_lp, write_lp};
use runtime::miqp::{MiqpResult, MiqpSettings, MiqpSolver};
use runtime::mpc::hybrid::{
    run_closed_loop, HybridMpc as RtHybridMpc, HybridSpec, ReferenceSchedule, SolverSpec,
};
use std::collections::BTreeMap;

create_exception!(
    _hysc,
    HyscError,
    PyException,
    "A user error of hysc: a model that does not parse or compile (the message is the \
     rendered diagnostic), a bad configuration, a bad LP file, inconsistent sizes."
);

fn err(msg: impl std::fmt::Display) -> PyErr {
    HyscError::new_err(msg.to_string())
}

/// Little-endian f64 bytes of `v`.
fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyBytes> {
    let raw: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    PyBytes::new(py, &raw)
}

/// How deep [`to_toml`] follows nested dicts and lists (configurations need 3 levels; the
/// limit keeps a pathological value from exhausting the stack).
const MAX_DEPTH: usize = 32;

/// A Python value as TOML data, so that the runtime's serde types (one spelling of every key)
/// read Python dicts exactly as they read configuration files. `None` entries of a dict are
/// left out (no value); objects with `tolist` (numpy arrays and scalars) are read through it.
fn to_toml(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    to_toml_at(obj, at, 0)
}

fn to_toml_at(obj: &Bound<'_, PyAny>, at: &str, depth: usize) -> PyResult<toml::Value> {
    if depth > MAX_DEPTH {
        return Err(PyTypeError::new_err(format!(
            "{at}: nested more than {MAX_DEPTH} levels deep"
        )));
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract::<bool>()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return match obj.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => Ok(toml::Value::Float(obj.extract::<f64>()?)),
        };
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract::<f64>()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{at}: keys must be strings")))?;
            if v.is_none() {
                continue;
            }
            let path = if at.is_empty() {
                key.clone()
            } else {
                format!("{at}.{key}")
            };
            t.insert(key, to_toml_at(&v, &path, depth + 1)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            out.push(to_toml_at(&v?, &format!("{at}[{i}]"), depth + 1)?);
        }
        return Ok(toml::Value::Array(out));
    }
    if obj.hasattr("tolist")? {
        let l = obj.call_method0("tolist")?;
        if !l.is(obj) {
            return to_toml_at(&l, at, depth + 1);
        }
    }
    Err(PyTypeError::new_err(format!(
        "{}: cannot use a value of type {}",
        if at.is_empty() { "value" } else { at },
        obj.get_type().name()?
    )))
}

/// Read a serde type of the runtime from a Python dict (unknown keys are errors).
fn from_py<T: serde::de::DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let v = to_toml(obj, "")?;
    if !matches!(v, toml::Value::Table(_)) {
        return Err(PyTypeError::new_err(format!("{what} must be a dict")));
    }
    v.try_into::<T>().map_err(|e| err(format!("{what}: {e}")))
}

fn params_of(
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<BTreeMap<String, compiler::params::ParamValue>> {
    let mut out = BTreeMap::new();
    if let Some(p) = params {
        for (k, v) in p.iter() {
            let name: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err("parameter names must be strings"))?;
            let value = to_toml(&v, &name)?;
            let pv = compiler::params::from_toml_value(&name, &value).map_err(err)?;
            out.insert(name, pv);
        }
    }
    Ok(out)
}

fn compile_impl(
    source: &str,
    file: &str,
    params: Option<&Bound<'_, PyDict>>,
    tighten: bool,
) -> PyResult<compiler::Compiled> {
    let opts = compiler::Options {
        params: params_of(params)?,
        quiet_overrides: false,
        tighten,
        source: None,
        limits: Default::default(),
    };
    compiler::compile_source(source, file, &opts).map_err(|e| err(e.render(file, source, false)))
}

/// A compiled MLD (the native object behind `hysc.MLD`).
#[pyclass(module = "hysc._hysc", name = "Mld", frozen)]
struct PyMld {
    mld: Mld,
    warnings: String,
}

fn check_len(v: &[f64], n: usize, what: &str) -> PyResult<()> {
    if v.len() != n {
        return Err(err(format!("{what} has {} entries, expected {n}", v.len())));
    }
    Ok(())
}

#[pymethods]
impl PyMld {
    /// Read an MLD from the JSON layout of `hysc compile --format json`.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<PyMld> {
        let mld = compiler::export::json::from_json(text).map_err(err)?;
        Ok(PyMld {
            mld,
            warnings: String::new(),
        })
    }

    /// The SYSTEM's name.
    #[getter]
    fn name(&self) -> String {
        self.mld.name.clone()
    }

    /// The compiler's warnings, rendered (empty when none).
    #[getter]
    fn warnings(&self) -> String {
        self.warnings.clone()
    }

    /// `[(key, count)]` for `nx, nxr, nxb, nu, nur, nub, ny, nyr, nyb, nd, nz, ne`.
    fn counts(&self) -> Vec<(&'static str, usize)> {
        self.mld.named_counts().to_vec()
    }

    /// `[(key, nrows, ncols, float64 bytes row-major)]` for `A, B1, ..., E4`.
    fn matrices<'py>(
        &self,
        py: Python<'py>,
    ) -> Vec<(&'static str, usize, usize, Bound<'py, PyBytes>)> {
        self.mld
            .named_matrices()
            .iter()
            .map(|(k, m)| (*k, m.nrows, m.ncols, f64_bytes(py, &m.data)))
            .collect()
    }

    /// `[(key, float64 bytes)]` for `B5, D5, E5`, then the bounds `xl, xu, ..., zu`.
    fn vectors<'py>(&self, py: Python<'py>) -> Vec<(&'static str, Bound<'py, PyBytes>)> {
        let m = &self.mld;
        m.named_vectors()
            .iter()
            .chain(m.named_bounds().iter())
            .map(|(k, v)| (*k, f64_bytes(py, v)))
            .collect()
    }

    /// `{"x": [...], "u": ..., "y": ..., "d": ..., "z": ...}`.
    fn names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = &self.mld.names;
        let d = PyDict::new(py);
        for (k, v) in [
            ("x", &n.x),
            ("u", &n.u),
            ("y", &n.y),
            ("d", &n.d),
            ("z", &n.z),
        ] {
            d.set_item(k, v.clone())?;
        }
        Ok(d)
    }

    /// `[(section, line, text, equality)]`, one per row of E.
    fn rows(&self) -> Vec<(&'static str, usize, String, bool)> {
        self.mld
            .rows
            .iter()
            .map(|r| {
                (
                    compiler::lower::section_name(r.section),
                    r.line,
                    r.text.clone(),
                    r.equality,
                )
            })
            .collect()
    }

    /// The JSON export (`hysc compile --format json`).
    fn to_json(&self) -> String {
        compiler::export::json::to_json(&self.mld)
    }

    /// The text listing (`hysc compile --format text`).
    fn to_text(&self) -> String {
        compiler::export::text::to_text(&self.mld)
    }

    /// `(x(k+1), y(k))` of the MLD at `x, u, d, z`, and the largest violation of its rows.
    fn step(
        &self,
        x: Vec<f64>,
        u: Vec<f64>,
        d: Vec<f64>,
        z: Vec<f64>,
    ) -> PyResult<(Vec<f64>, Vec<f64>, f64)> {
        let m = &self.mld;
        check_len(&x, m.nx, "x")?;
        check_len(&u, m.nu, "u")?;
        check_len(&d, m.nd, "d")?;
        check_len(&z, m.nz, "z")?;
        let viol = m
            .slacks(&x, &u, &d, &z)
            .iter()
            .fold(0.0f64, |a, s| a.max(-s));
        Ok((m.next_state(&x, &u, &d, &z), m.output(&x, &u, &d, &z), viol))
    }
}

/// Compile `.hys` source text (named `file` in diagnostics) with parameter values.
#[pyfunction]
#[pyo3(signature = (source, file, params=None, tighten=false))]
fn compile(
    source: &str,
    file: &str,
    params: Option<&Bound<'_, PyDict>>,
    tighten: bool,
) -> PyResult<PyMld> {
    let c = compile_impl(source, file, params, tighten)?;
    let all = c.all_warnings();
    let warnings = if all.is_empty() {
        String::new()
    } else {
        dsl::diagnostic::render(&all, file, source, false)
    };
    Ok(PyMld {
        mld: c.mld,
        warnings,
    })
}

/// Compile and check the MLD against the model's meaning (`hysc check`): returns
/// `(passed, text)`, `text` being what `hysc check` prints.
// the keyword arguments of a Python function, one per `hysc check` option
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (source, file, params=None, samples=200, seed=1, max_nodes=20000, tighten=false))]
fn check(
    py: Python<'_>,
    source: &str,
    file: &str,
    params: Option<&Bound<'_, PyDict>>,
    samples: usize,
    seed: u64,
    max_nodes: usize,
    tighten: bool,
) -> PyResult<(bool, String)> {
    let c = compile_impl(source, file, params, tighten)?;
    let opts = compiler::check::CheckOptions {
        samples,
        seed,
        max_nodes,
        ..Default::default()
    };
    // the check can take seconds: let other Python threads run
    let report = py.detach(|| compiler::check::check(&c.model, &c.mld, &opts));
    let m = &c.mld;
    let text = format!(
        "{file}: nx={} nu={} ny={} nd={} nz={} ne={}\n{}",
        m.nx,
        m.nu,
        m.ny,
        m.nd,
        m.nz,
        m.ne,
        report.to_text()
    );
    Ok((report.passed(), text))
}

/// Settings of a plain MIQP solve from the keys of `[solver]`.
fn miqp_settings(settings: Option<&Bound<'_, PyAny>>) -> PyResult<MiqpSettings> {
    let mut s = MiqpSettings::default();
    if let Some(obj) = settings.filter(|o| !o.is_none()) {
        let spec: SolverSpec = from_py(obj, "settings")?;
        if spec.aux_regularization.is_some() {
            return Err(err(
                "settings: aux_regularization applies to a hybrid MPC only",
            ));
        }
        spec.apply(&mut s);
        if let Some(v) = spec.binary_regularization {
            s.binary_regularization = v;
        }
    }
    Ok(s)
}

/// A solve's outcome as a dict (`x` as float64 bytes, `None` without incumbent).
fn result_dict<'py>(
    py: Python<'py>,
    r: &MiqpResult,
    objective: f64,
    bound: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("status", r.status.as_str())?;
    d.set_item("objective", objective)?;
    d.set_item("best_bound", bound)?;
    d.set_item("gap", r.gap)?;
    d.set_item("x", r.x.as_ref().map(|x| f64_bytes(py, x)))?;
    d.set_item("nodes", r.nodes)?;
    d.set_item("qp_solves", r.qp_solves)?;
    d.set_item("qp_iterations", r.qp_iterations)?;
    d.set_item("solve_time_s", r.solve_time_s)?;
    Ok(d)
}

/// Read a CPLEX LP file and solve it with our branch-and-bound (`hysc solve`); objective and
/// bound in the file's sense (`Maximize` gives the maximum).
#[pyfunction]
#[pyo3(signature = (path, settings=None))]
fn solve_lp<'py>(
    py: Python<'py>,
    path: &str,
    settings: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = miqp_settings(settings)?;
    let text =
        std::fs::read_to_string(path).map_err(|e| err(format!("cannot read {path}: {e}")))?;
    let lp = read_lp(&text).map_err(|e| err(e.render(path, &text, false)))?;
    let r = py
        .detach(|| MiqpSolver::new(s).solve(&lp.miqp, None))
        .map_err(|e| err(format!("{path}: {e}")))?;
    result_dict(
        py,
        &r,
        lp.file_objective(r.objective),
        lp.file_objective(r.best_bound),
    )
}

/// A mixed-binary QP `min 1/2 x'Px + q'x + c s.t. lo <= a'x <= hi, lb <= x <= ub`
/// (the native object behind `hysc.Miqp`).
#[pyclass(module = "hysc._hysc", name = "Miqp")]
#[derive(Clone)]
struct PyMiqp {
    p: runtime::miqp::Miqp,
}

impl PyMiqp {
    fn index(&self, j: usize, what: &str) -> PyResult<()> {
        if j >= self.p.n() {
            return Err(err(format!(
                "{what}: variable {j} does not exist ({} variables)",
                self.p.n()
            )));
        }
        Ok(())
    }
}

#[pymethods]
impl PyMiqp {
    #[new]
    #[pyo3(signature = (name="miqp"))]
    fn new(name: &str) -> Self {
        PyMiqp {
            p: runtime::miqp::Miqp::new(name),
        }
    }

    /// Read a problem from CPLEX LP text; returns `(problem, maximize)` (a `Maximize` file is
    /// stored negated).
    #[staticmethod]
    fn from_lp(text: &str) -> PyResult<(PyMiqp, bool)> {
        let lp = read_lp(text).map_err(|e| err(e.render("<lp text>", text, false)))?;
        Ok((PyMiqp { p: lp.miqp }, lp.maximize))
    }

    /// Number of variables.
    #[getter]
    fn n(&self) -> usize {
        self.p.n()
    }

    /// Number of rows.
    #[getter]
    fn m(&self) -> usize {
        self.p.m()
    }

    /// Variable names in order.
    fn var_names(&self) -> Vec<String> {
        self.p.vars.iter().map(|v| v.name.clone()).collect()
    }

    /// Indices of the binary variables.
    fn binaries(&self) -> Vec<usize> {
        self.p.binaries()
    }

    /// Add a continuous variable; returns its index.
    fn add_var(&mut self, name: &str, lb: f64, ub: f64) -> usize {
        self.p.add_var(name, lb, ub)
    }

    /// Add a binary variable; returns its index.
    fn add_binary(&mut self, name: &str) -> usize {
        self.p.add_binary(name)
    }

    /// Add the row `lo <= sum vals[k] x[cols[k]] <= hi`; returns its index.
    fn add_row(
        &mut self,
        name: &str,
        cols: Vec<usize>,
        vals: Vec<f64>,
        lo: f64,
        hi: f64,
    ) -> PyResult<usize> {
        if cols.len() != vals.len() {
            return Err(err(format!(
                "row {name}: {} columns but {} coefficients",
                cols.len(),
                vals.len()
            )));
        }
        for &j in &cols {
            self.index(j, &format!("row {name}"))?;
        }
        Ok(self
            .p
            .add_row(name, cols.into_iter().zip(vals).collect(), lo, hi))
    }

    /// Add `v` to `P_ij` and `P_ji` (the objective gains `v x_i x_j`, or `v/2 x_i^2`).
    fn add_quadratic(&mut self, i: usize, j: usize, v: f64) -> PyResult<()> {
        self.index(i, "quadratic term")?;
        self.index(j, "quadratic term")?;
        self.p.add_quadratic(i, j, v);
        Ok(())
    }

    /// Add `v` to the linear cost of variable `j`.
    fn add_linear(&mut self, j: usize, v: f64) -> PyResult<()> {
        self.index(j, "linear term")?;
        self.p.add_linear(j, v);
        Ok(())
    }

    /// Remove the quadratic and linear cost and set the constant to 0.
    fn clear_objective(&mut self) {
        self.p.quad.clear();
        self.p.q.iter_mut().for_each(|v| *v = 0.0);
        self.p.c = 0.0;
    }

    /// The constant objective term.
    #[getter]
    fn get_constant(&self) -> f64 {
        self.p.c
    }

    /// Set the constant objective term.
    #[setter]
    fn set_constant(&mut self, c: f64) {
        self.p.c = c;
    }

    /// The objective at `x`.
    fn objective(&self, x: Vec<f64>) -> PyResult<f64> {
        check_len(&x, self.p.n(), "x")?;
        Ok(self.p.objective(&x))
    }

    /// The largest violation of a row or bound at `x`.
    fn max_violation(&self, x: Vec<f64>) -> PyResult<f64> {
        check_len(&x, self.p.n(), "x")?;
        Ok(self.p.max_violation(&x))
    }

    /// The problem in CPLEX LP format.
    fn to_lp(&self) -> String {
        write_lp(&self.p)
    }

    /// Solve with our branch-and-bound; `settings` takes the keys of `[solver]`.
    #[pyo3(signature = (settings=None))]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        settings: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let s = miqp_settings(settings)?;
        let p = &self.p;
        let r = py
            .detach(|| MiqpSolver::new(s).solve(p, None))
            .map_err(err)?;
        result_dict(py, &r, r.objective, r.best_bound)
    }
}

/// A hybrid MPC of eq. (13) on an MLD (the native object behind `hysc.HybridMpc`).
#[pyclass(module = "hysc._hysc", name = "HybridMpc")]
struct PyHybridMpc {
    mpc: RtHybridMpc,
}

fn rows_bytes<'py>(py: Python<'py>, rows: &[Vec<f64>]) -> Bound<'py, PyBytes> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    f64_bytes(py, &flat)
}

#[pymethods]
impl PyHybridMpc {
    #[new]
    fn new(mld: &PyMld, config: &Bound<'_, PyAny>) -> PyResult<Self> {
        let spec: HybridSpec = from_py(config, "config")?;
        let mpc = RtHybridMpc::new(&mld.mld, spec.to_config()).map_err(err)?;
        Ok(PyHybridMpc { mpc })
    }

    /// The horizon `N`.
    #[getter]
    fn horizon(&self) -> usize {
        self.mpc.horizon()
    }

    /// The first penalised output step (1 without feed-through, else 0).
    #[getter]
    fn first_output_step(&self) -> usize {
        self.mpc.first_output_step()
    }

    /// The MIQP as last posed (a copy).
    fn miqp(&self) -> PyMiqp {
        PyMiqp {
            p: self.mpc.miqp().clone(),
        }
    }

    /// Forget the warm start (the previous plan's binaries).
    fn reset_hint(&mut self) {
        self.mpc.reset_hint();
    }

    /// Solve one step from `x0` and the previous input; `refs` has the keys `y, x, u, z, d`,
    /// each a vector (constant) or one row per penalised step.
    #[pyo3(signature = (x0, u_prev, refs=None))]
    fn solve<'py>(
        &mut self,
        py: Python<'py>,
        x0: Vec<f64>,
        u_prev: Vec<f64>,
        refs: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let refs = match refs.filter(|r| !r.is_none()) {
            Some(r) => from_py::<ReferenceSchedule>(r, "refs")?.horizon(),
            None => Default::default(),
        };
        let mpc = &mut self.mpc;
        let sol = py.detach(|| mpc.solve(&x0, &u_prev, &refs)).map_err(err)?;
        // the penalised outputs y(f)..y(f+N-1), f = first_output_step: y(1)..y(N) without
        // feed-through, where the decisions of the last step do not enter y(N)
        let m = self.mpc.mld();
        let f = self.mpc.first_output_step();
        let n = sol.u.len();
        let y: Vec<Vec<f64>> = (0..n)
            .map(|j| {
                let k = (j + f).min(n - 1);
                m.output(&sol.x[j + f], &sol.u[k], &sol.d[k], &sol.z[k])
            })
            .collect();
        let d = PyDict::new(py);
        d.set_item("status", sol.status.as_str())?;
        d.set_item("objective", sol.objective)?;
        d.set_item("steps", sol.u.len())?;
        d.set_item("u", rows_bytes(py, &sol.u))?;
        // binaries as 0.0 / 1.0 (the solver may leave a -0.0)
        let bins: Vec<Vec<f64>> = sol
            .d
            .iter()
            .map(|r| r.iter().map(|v| v + 0.0).collect())
            .collect();
        d.set_item("d", rows_bytes(py, &bins))?;
        d.set_item("z", rows_bytes(py, &sol.z))?;
        d.set_item("x", rows_bytes(py, &sol.x))?;
        d.set_item("y", rows_bytes(py, &y))?;
        d.set_item("nodes", sol.nodes())?;
        d.set_item("qp_iterations", sol.qp_iterations())?;
        d.set_item("gap", sol.stats.as_ref().map_or(f64::NAN, |s| s.gap))?;
        d.set_item("solve_time_s", sol.solve_time_s)?;
        d.set_item("presolve_infeasible", sol.presolve_infeasible)?;
        Ok(d)
    }

    /// The receding-horizon loop with the MLD as the plant (`hysc mpc`): `reference` has the
    /// keys of `[reference]` (rows over closed-loop time, the last held).
    #[pyo3(signature = (x0, u0, steps, reference=None, hold=None))]
    fn closed_loop<'py>(
        &mut self,
        py: Python<'py>,
        x0: Vec<f64>,
        u0: Vec<f64>,
        steps: usize,
        reference: Option<&Bound<'py, PyAny>>,
        hold: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let sched: ReferenceSchedule = match reference.filter(|r| !r.is_none()) {
            Some(r) => from_py(r, "reference")?,
            None => Default::default(),
        };
        let n = self.mpc.horizon();
        let out_from = self.mpc.first_output_step();
        let refs = |k: usize| sched.at(k, n, out_from);
        let mpc = &mut self.mpc;
        let res = py
            .detach(|| run_closed_loop(mpc, &x0, &u0, steps, &refs, hold.as_deref()))
            .map_err(err)?;
        let rec = &res.records;
        let col = |f: &dyn Fn(&runtime::mpc::hybrid::StepRecord) -> Vec<f64>| {
            rows_bytes(py, &rec.iter().map(f).collect::<Vec<_>>())
        };
        let d = PyDict::new(py);
        d.set_item("steps", rec.len())?;
        d.set_item("x", col(&|r| r.x.clone()))?;
        d.set_item("u", col(&|r| r.u.clone()))?;
        d.set_item("y", col(&|r| r.y.clone()))?;
        d.set_item("objective", col(&|r| vec![r.objective]))?;
        d.set_item("solve_time_s", col(&|r| vec![r.solve_time_s]))?;
        d.set_item("nodes", rec.iter().map(|r| r.nodes).collect::<Vec<usize>>())?;
        d.set_item(
            "status",
            rec.iter().map(|r| r.status.as_str()).collect::<Vec<_>>(),
        )?;
        d.set_item(
            "applied",
            rec.iter().map(|r| r.applied.as_str()).collect::<Vec<_>>(),
        )?;
        d.set_item("final_x", res.final_x.clone())?;
        d.set_item("fallbacks", res.fallbacks)?;
        d.set_item("infeasible", res.infeasible)?;
        d.set_item("limited", res.limited)?;
        Ok(d)
    }
}

/// The native module.
#[pymodule]
fn _hysc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("HyscError", m.py().get_type::<HyscError>())?;
    m.add_class::<PyMld>()?;
    m.add_class::<PyMiqp>()?;
    m.add_class::<PyHybridMpc>()?;
    m.add_function(wrap_pyfunction!(compile, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(solve_lp, m)?)?;
    Ok(())
}
