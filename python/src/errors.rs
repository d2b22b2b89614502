//! The library's errors as Python exceptions, and its JSON reports as Python objects.

use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Bad input → `ValueError`, a failed computation → `RuntimeError`, a failed write →
/// `OSError`, an interrupted run → `KeyboardInterrupt`; the message is the command line's.
pub fn to_py(e: fair::Error) -> PyErr {
    let message = e.to_string();
    match e {
        fair::Error::BadInput(_) => PyValueError::new_err(message),
        fair::Error::Compute(_) => PyRuntimeError::new_err(message),
        fair::Error::Output(_) => PyOSError::new_err(message),
        fair::Error::Interrupted(_) => PyKeyboardInterrupt::new_err(message),
    }
}

/// A JSON value as the Python object `json.loads` would give (`null` → `None`, objects →
/// `dict`, arrays → `list`, integers → `int`, other numbers → `float`).
pub fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, json_to_py(py, v)?)?;
            }
            dict.into_any()
        }
    })
}
