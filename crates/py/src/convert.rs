//! Values between Python and the core: keyword arguments into TOML tables (the scenario's
//! keys), JSON values (summaries, events, configurations) into Python objects, numpy arrays
//! of states in and out, and the core's errors as Python exceptions.

use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// Bad input (a field, its value, what was expected): `ValueError` with the core's message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A run or step that could not go on: `RuntimeError` with the core's message.
pub fn runtime_error(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

/// How deeply a configuration value may nest (a dict or list that contains itself would
/// otherwise recurse without end).
const MAX_DEPTH: usize = 32;

/// A Python value as a TOML value; `path` names it in errors (`controller.pd.kp`).
pub fn to_toml(v: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    to_toml_at(v, path, 0)
}

fn to_toml_at(v: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<toml::Value> {
    if depth > MAX_DEPTH {
        return Err(value_error(format!(
            "{path} nests deeper than {MAX_DEPTH} levels, expected a configuration value (does it contain itself?)"
        )));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v
            .extract()
            .map_err(|_| value_error(format!("{path} is {v}, expected an integer of 64 bits")))?;
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        let x: f64 = v.extract()?;
        if !x.is_finite() {
            return Err(value_error(format!(
                "{path} is {x}, expected a finite number"
            )));
        }
        return Ok(toml::Value::Float(x));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(table_at(d, path, depth + 1)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, x) in v.try_iter()?.enumerate() {
            out.push(to_toml_at(&x?, &format!("{path}[{i}]"), depth + 1)?);
        }
        return Ok(toml::Value::Array(out));
    }
    // numpy arrays and scalars, and anything else with `tolist` (an ndarray's nested lists).
    if v.hasattr("tolist")? {
        let l = v.call_method0("tolist")?;
        if !l.is(v) {
            return to_toml_at(&l, path, depth + 1);
        }
    }
    Err(value_error(format!(
        "{path} is {} of type {}, expected a number, a boolean, a string, a list or a dict",
        v.repr()?,
        v.get_type().name()?
    )))
}

/// A dict of keyword arguments as a TOML table under `path` (`controller`).
pub fn table(d: &Bound<'_, PyDict>, path: &str) -> PyResult<toml::Table> {
    table_at(d, path, 0)
}

fn table_at(d: &Bound<'_, PyDict>, path: &str, depth: usize) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| value_error(format!("a key of {path} is {k}, expected a string")))?;
        let sub = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        if v.is_none() {
            continue;
        }
        t.insert(key, to_toml_at(&v, &sub, depth)?);
    }
    Ok(t)
}

/// A JSON value as a Python object (`null` as `None`).
pub fn json_to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any().unbind()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any().unbind()
            } else {
                n.as_f64()
                    .unwrap_or(f64::NAN)
                    .into_pyobject(py)?
                    .into_any()
                    .unbind()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any().unbind()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// An estimate as a dict: parameter name to value, and `payload` (the payload report: mass,
/// centre of mass, inertia about it in the tip frame, the exports) where the estimate is a
/// payload on `model`'s tip body.
pub fn estimate_dict(
    py: Python<'_>,
    par: &sacm_core::estimation::Parameterization,
    theta: &[f64],
    model: &sacm_core::model::Model,
) -> PyResult<Py<PyAny>> {
    let d = PyDict::new(py);
    for (name, v) in par.names().iter().zip(theta) {
        d.set_item(name, *v)?;
    }
    if par.payload().is_some() {
        let report =
            sacm_core::estimation::payload_report(par, model, theta, None).map_err(value_error)?;
        if let Some(r) = report {
            let j = sacm_io::run_summary::payload_report_json(&r);
            d.set_item("payload", json_to_py(py, &j)?)?;
        }
    }
    Ok(d.into_any().unbind())
}

/// A serialisable configuration as a Python dict (through TOML's data model: the
/// scenario's keys and values).
pub fn config_to_py<T: serde::Serialize>(py: Python<'_>, v: &T) -> PyResult<Py<PyAny>> {
    let j = serde_json::to_value(v).map_err(runtime_error)?;
    json_to_py(py, &j)
}

/// A dynamics or state argument, read in place where it can be.
pub enum Arg<'py> {
    /// One state (1-D, C-contiguous, aligned float64): read under the GIL, which one-state
    /// calls never release, so no other Python code runs while it is read (numpy's borrow
    /// registry costs more than the thesis arm's RNEA).
    Held(Bound<'py, PyArrayDyn<f64>>),
    /// A batch: numpy's shared borrow held while the GIL is released, against other Rust
    /// code; as with numpy's own GIL-free loops, another Python thread must not write the
    /// array meanwhile.
    Borrowed(PyReadonlyArrayDyn<'py, f64>),
}

impl<'py> Arg<'py> {
    /// `obj` as it is when it is a usable float64 array, else as numpy converts it
    /// (`numpy.require(numpy.asarray(obj), float64, "CA")`: lists, integer arrays, strided or
    /// misaligned views); objects and complex numbers are refused.
    pub fn new(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Self> {
        if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
            if let Some(arg) = Self::direct(a) {
                return Ok(arg);
            }
        }
        let np = obj.py().import("numpy")?;
        let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
            value_error(format!(
                "{name} is {}, expected an array of numbers ({e})",
                short_repr(obj)
            ))
        })?;
        let dtype = arr.getattr("dtype")?;
        let kind: String = dtype.getattr("kind")?.extract()?;
        if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
            return Err(value_error(format!(
                "{name} is {} (dtype {}), expected an array of real numbers",
                short_repr(obj),
                dtype.str()?
            )));
        }
        let arr = np.call_method1("require", (arr, "float64", "CA"))?;
        let a = arr.cast::<PyArrayDyn<f64>>()?;
        Self::direct(a).ok_or_else(|| {
            runtime_error(format!(
                "{name}: numpy.require did not give an aligned C-contiguous array"
            ))
        })
    }

    fn direct(a: &Bound<'py, PyArrayDyn<f64>>) -> Option<Self> {
        if !a.is_c_contiguous() {
            return None;
        }
        if a.ndim() == 1 {
            // SAFETY: only tried here (alignment and contiguity); see `values`.
            return unsafe { a.as_slice() }
                .is_ok()
                .then(|| Arg::Held(a.clone()));
        }
        let r = a.try_readonly().ok()?;
        r.as_slice().is_ok().then_some(Arg::Borrowed(r))
    }

    /// The values (row-major, in place) and shape, every value checked finite.
    pub fn values(&self, name: &str) -> PyResult<(&[f64], Vec<usize>)> {
        let (s, shape) = self.raw()?;
        finite(s, &shape, name)?;
        Ok((s, shape))
    }

    /// [`Arg::values`] without the finiteness check.
    fn raw(&self) -> PyResult<(&[f64], Vec<usize>)> {
        let (s, shape) = match self {
            // SAFETY: contiguous, aligned float64 (checked in `direct`); the GIL is held from
            // here to the end of the call's use of the slice (one-state calls never release
            // it), so nothing can write the array meanwhile.
            Arg::Held(a) => (unsafe { a.as_slice() }, a.shape().to_vec()),
            Arg::Borrowed(r) => (r.as_slice(), r.shape().to_vec()),
        };
        Ok((s.map_err(runtime_error)?, shape))
    }
}

/// `obj`'s repr, cut to 60 characters.
fn short_repr(obj: &Bound<'_, PyAny>) -> String {
    let r = obj.repr().map(|r| r.to_string()).unwrap_or_default();
    match r.char_indices().nth(60) {
        Some((i, _)) => format!("{}...", &r[..i]),
        None => r,
    }
}

/// An argument's values (row-major, copied) and shape, every value checked finite.
pub fn values(a: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let arg = Arg::new(a, name)?;
    let (v, shape) = arg.values(name)?;
    Ok((v.to_vec(), shape))
}

fn finite(v: &[f64], shape: &[usize], name: &str) -> PyResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(value_error(format!(
            "{name}{} is {}, expected a finite number",
            index_text(i, shape),
            v[i]
        ))),
    }
}

/// A one-state argument (`(n,)`): its values, checked.
pub fn state(a: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    let v = measurement(a, name, n)?;
    finite(&v, &[n], name)?;
    Ok(v)
}

/// A measurement (`(n,)`): its values, shape checked, not their finiteness (a non-finite
/// measurement is a sensor fault, which the controller's measurement guard handles).
pub fn measurement(a: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    let arg = Arg::new(a, name)?;
    let (v, shape) = arg.raw()?;
    if shape != [n] {
        return Err(value_error(format!(
            "{name} has shape {}, expected ({n},)",
            shape_text(&shape)
        )));
    }
    Ok(v.to_vec())
}

/// The keyword table of a controller or estimator class, `kind` set to the class's kind
/// (giving it is an error: the class is the kind).
pub fn kind_table(
    config: Option<&Bound<'_, PyDict>>,
    path: &str,
    kind: &str,
    class: &str,
) -> PyResult<toml::Table> {
    let mut t = match config {
        Some(d) => table(d, path)?,
        None => toml::Table::new(),
    };
    if t.contains_key("kind") {
        return Err(value_error(format!(
            "kind is given to sacm.{class}, expected none: the class is the kind ('{kind}')"
        )));
    }
    t.insert("kind".into(), toml::Value::String(kind.into()));
    Ok(t)
}

/// `[k, j]` of flat index `i` in `shape`.
fn index_text(i: usize, shape: &[usize]) -> String {
    let mut idx = vec![0; shape.len()];
    let mut r = i;
    for (d, &s) in shape.iter().enumerate().rev() {
        if s > 0 {
            idx[d] = r % s;
            r /= s;
        }
    }
    let parts: Vec<String> = idx.iter().map(|x| x.to_string()).collect();
    format!("[{}]", parts.join(", "))
}

/// A shape as Python writes it: `(3,)`, `(4, 3)`.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [a] => format!("({a},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|x| x.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// A state argument: one state (`(n,)`) or a batch (`(N, n)`); `None` for one state,
/// `Some(N)` for a batch.
pub fn batch_of(shape: &[usize], n: usize, name: &str) -> PyResult<Option<usize>> {
    match shape {
        [m] if *m == n => Ok(None),
        [b, m] if *m == n => Ok(Some(*b)),
        _ => Err(value_error(format!(
            "{name} has shape {}, expected ({n},) or (N, {n})",
            shape_text(shape)
        ))),
    }
}

/// `lock`: joints fixed at a position, `{"joint": value}` (rad or m).
pub fn locks(lock: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, f64)>> {
    let mut out = Vec::new();
    if let Some(d) = lock {
        for (k, v) in d.iter() {
            let name: String = k
                .extract()
                .map_err(|_| value_error(format!("a key of lock is {k}, expected a joint name")))?;
            let x: f64 = v.extract().map_err(|_| {
                value_error(format!(
                    "lock[{name:?}] is {v}, expected a number (rad or m)"
                ))
            })?;
            out.push((name, x));
        }
    }
    Ok(out)
}
