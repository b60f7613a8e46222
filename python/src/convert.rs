//! Values across the boundary: JSON and TOML values to Python objects, and
//! Python values to the TOML text of a `--set KEY=VALUE` override.

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use pyo3::IntoPyObjectExt;

use crate::errors::scenario_error;

/// A JSON value as Python (null → None, objects → dicts, in order).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_bound_py_any(py)?,
        Value::Number(n) => {
            if let Some(i) = n.as_u64() {
                i.into_bound_py_any(py)?
            } else if let Some(i) = n.as_i64() {
                i.into_bound_py_any(py)?
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?
            }
        }
        Value::String(s) => s.into_bound_py_any(py)?,
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, item) in map {
                dict.set_item(k, json_to_py(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// A TOML value as Python.
pub fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    use toml::Value;
    Ok(match v {
        Value::String(s) => s.into_bound_py_any(py)?,
        Value::Integer(i) => i.into_bound_py_any(py)?,
        Value::Float(f) => f.into_bound_py_any(py)?,
        Value::Boolean(b) => b.into_bound_py_any(py)?,
        Value::Datetime(d) => d.to_string().into_bound_py_any(py)?,
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(toml_to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Table(t) => {
            let dict = PyDict::new(py);
            for (k, item) in t {
                dict.set_item(k, toml_to_py(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// A Python value as TOML: bool, int, float, str, or a list/tuple of them.
fn py_to_toml(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    let py = v.py();
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let Ok(i) = v.extract::<i64>() else {
            return Err(scenario_error(
                py,
                format!("--set {key}={v}: the integer does not fit in 64 bits"),
            ));
        };
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for item in v.try_iter()? {
            items.push(py_to_toml(key, &item?)?);
        }
        return Ok(toml::Value::Array(items));
    }
    // numpy scalars and other numbers: through float().
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(scenario_error(
        py,
        format!(
            "--set {key}: a value must be a number, a string, a boolean or a list, not {}",
            v.get_type().name()?
        ),
    ))
}

/// The `KEY=VALUE` override for a Python value (its TOML spelling: floats
/// in shortest round-trip form; a string bare, as typed on the command line,
/// unless TOML would read it as something else, then quoted).
pub fn set_arg(key: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    let value = py_to_toml(key, v)?;
    if let toml::Value::String(s) = &value {
        let reads_as_other = toml::from_str::<toml::Table>(&format!("v = {s}")).is_ok();
        if !reads_as_other && !s.is_empty() && s.trim() == s {
            return Ok(format!("{key}={s}"));
        }
    }
    Ok(format!("{key}={}", toml_text(&value)))
}

/// TOML text of a value (floats: shortest round-trip digits).
fn toml_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => float_text(*f),
        toml::Value::Array(items) => {
            let inner: Vec<String> = items.iter().map(toml_text).collect();
            format!("[{}]", inner.join(", "))
        }
        other => other.to_string(),
    }
}

/// A float as TOML: shortest round-trip digits (`nan`, `inf`, `-inf`).
pub fn float_text(f: f64) -> String {
    if f.is_nan() {
        "nan".into()
    } else if f.is_infinite() {
        if f > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        // `{:?}` is the shortest round-trip form, with `.0` or an exponent.
        format!("{f:?}")
    }
}
