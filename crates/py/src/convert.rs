//! Values between Python and the core: keyword arguments into TOML tables (the scenario's
//! keys), JSON values (summaries, events, configurations) into Python objects, numpy arrays
//! of states in and out, and the core's errors as Python exceptions.

use numpy::{
    AllowTypeChange, PyArrayDyn, PyArrayLike, PyArrayMethods, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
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

/// A Python value as a TOML value; `path` names it in errors (`controller.pd.kp`).
pub fn to_toml(v: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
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
        return Ok(toml::Value::Table(table(d, path)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, x) in v.try_iter()?.enumerate() {
            out.push(to_toml(&x?, &format!("{path}[{i}]"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    // numpy arrays and scalars, and anything else with `tolist` (an ndarray's nested lists).
    if v.hasattr("tolist")? {
        let l = v.call_method0("tolist")?;
        if !l.is(v) {
            return to_toml(&l, path);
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
        t.insert(key, to_toml(&v, &sub)?);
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

/// A serialisable configuration as a Python dict (through TOML's data model: the
/// scenario's keys and values).
pub fn config_to_py<T: serde::Serialize>(py: Python<'_>, v: &T) -> PyResult<Py<PyAny>> {
    let j = serde_json::to_value(v).map_err(runtime_error)?;
    json_to_py(py, &j)
}

/// A float64 array argument: a numpy array, or anything numpy turns into one.
pub type ArrayArg<'py> = PyArrayLike<'py, f64, numpy::IxDyn, AllowTypeChange>;

/// An array argument's values (row-major) and shape, every value checked finite.
pub fn values(a: &ArrayArg<'_>, name: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let (v, shape) = borrowed(a, name)?;
    Ok((v.into_owned(), shape))
}

/// [`values`] without a copy where the array is contiguous.
pub fn borrowed<'a>(
    a: &'a ArrayArg<'_>,
    name: &str,
) -> PyResult<(std::borrow::Cow<'a, [f64]>, Vec<usize>)> {
    let shape = a.shape().to_vec();
    let v: std::borrow::Cow<'a, [f64]> = match a.as_slice() {
        Ok(s) => std::borrow::Cow::Borrowed(s),
        Err(_) => std::borrow::Cow::Owned(a.as_array().iter().copied().collect()),
    };
    finite(&v, &shape, name)?;
    Ok((v, shape))
}

/// A dynamics argument, read in place where it can be: a C-contiguous float64 array
/// (`Borrowed`, numpy's shared borrow held: nothing writes it while the GIL is released), or
/// anything else numpy turns into one (`Converted`).
pub enum Arg<'py> {
    /// One state (1-D): read in place under the GIL, which the call keeps throughout, so no
    /// other Python code runs while it is read (numpy's borrow registry costs more than the
    /// call).
    Held(Bound<'py, PyArrayDyn<f64>>),
    Borrowed(PyReadonlyArrayDyn<'py, f64>),
    Converted(ArrayArg<'py>),
}

impl<'py> Arg<'py> {
    pub fn new(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Self> {
        if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
            if a.is_c_contiguous() && a.ndim() == 1 {
                return Ok(Arg::Held(a.clone()));
            }
            if a.is_c_contiguous() {
                if let Ok(r) = a.try_readonly() {
                    return Ok(Arg::Borrowed(r));
                }
            }
        }
        obj.extract::<ArrayArg<'py>>()
            .map(Arg::Converted)
            .map_err(|_| {
                value_error(format!(
                    "{name} is {}, expected an array of numbers",
                    obj.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_default()
                ))
            })
    }

    /// The values (row-major, without a copy where contiguous) and shape, every value
    /// checked finite.
    pub fn values(&self, name: &str) -> PyResult<(std::borrow::Cow<'_, [f64]>, Vec<usize>)> {
        match self {
            Arg::Held(a) => {
                // SAFETY: contiguous float64 (checked in `new`); the GIL is held from here to
                // the end of the call's use of the slice (one-state calls never release it),
                // so nothing can write the array meanwhile.
                let s = unsafe { a.as_slice() }.map_err(runtime_error)?;
                let shape = a.shape().to_vec();
                finite(s, &shape, name)?;
                Ok((std::borrow::Cow::Borrowed(s), shape))
            }
            Arg::Borrowed(r) => {
                let s = r.as_slice().map_err(runtime_error)?;
                let shape = r.shape().to_vec();
                finite(s, &shape, name)?;
                Ok((std::borrow::Cow::Borrowed(s), shape))
            }
            Arg::Converted(a) => borrowed(a, name),
        }
    }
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
    let arg = Arg::new(a, name)?;
    let (v, shape) = arg.values(name)?;
    if shape != [n] {
        return Err(value_error(format!(
            "{name} has shape {}, expected ({n},)",
            shape_text(&shape)
        )));
    }
    Ok(v.into_owned())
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
