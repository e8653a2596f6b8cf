//! Model parameters from a Python dict in the card-§10 JSON shape (nested dicts for
//! `thigh`, `shank`, `foot`, `knee`): laid over a base [`ModelParams`] through its serde
//! form, so that missing fields keep the base values and every bad entry is named by its
//! path (`thigh.mass`) before serde sees it.

use biped_dynamics::ModelParams;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat};
use serde_json::{Map, Value};

use crate::core::BindError;

/// `base` with the entries of the dict `obj` laid over it (unchecked: call
/// [`ModelParams::check`]).
pub fn params_from_py(
    base: &ModelParams,
    obj: &Bound<'_, PyAny>,
) -> Result<ModelParams, BindError> {
    let mut value = serde_json::to_value(base)
        .map_err(|e| BindError::input("params", "defaults", e.to_string()))?;
    let dict = obj
        .cast::<PyDict>()
        .map_err(|_| BindError::wrong_type("params", type_name(obj), "a dict"))?;
    if let Value::Object(map) = &mut value {
        overlay(map, dict, "")?;
    }
    serde_json::from_value(value).map_err(|e| BindError::input("params", "dict", e.to_string()))
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string())
}

/// Lays `dict` over `map`; `prefix` is the path of `map` (empty at the top).
fn overlay(
    map: &mut Map<String, Value>,
    dict: &Bound<'_, PyDict>,
    prefix: &str,
) -> Result<(), BindError> {
    for (k, v) in dict.iter() {
        let key: String = k
            .extract()
            .map_err(|_| BindError::wrong_type("params", type_name(&k), "str keys"))?;
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        let expected: Vec<&str> = map.keys().map(String::as_str).collect();
        let reason = format!("unknown parameter; expected one of {}", expected.join(", "));
        let Some(slot) = map.get_mut(&key) else {
            return Err(BindError::input(path, "", reason));
        };
        match slot {
            Value::Object(inner) => {
                let d = v
                    .cast::<PyDict>()
                    .map_err(|_| BindError::wrong_type(path.clone(), type_name(&v), "a dict"))?;
                overlay(inner, d, &path)?;
            }
            _ => *slot = number(&path, &v)?,
        }
    }
    Ok(())
}

/// A finite number (int or float, not bool) as a JSON value.
fn number(path: &str, v: &Bound<'_, PyAny>) -> Result<Value, BindError> {
    let x = crate::args::real(v, path).map_err(|e| match e {
        BindError::Type { .. } => BindError::wrong_type(path, type_name(v), "a number"),
        other => other,
    })?;
    serde_json::Number::from_f64(x)
        .map(Value::Number)
        .ok_or_else(|| BindError::input(path, x, "must be finite"))
}

/// A JSON value (objects and numbers, as [`ModelParams`] serializes) as Python objects.
pub fn value_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Object(map) => {
            let d = PyDict::new(py);
            for (k, x) in map {
                d.set_item(k, value_to_py(py, x)?)?;
            }
            d.into_any()
        }
        Value::Number(n) => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any(),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Null => py.None().into_bound(py),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| value_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            pyo3::types::PyList::new(py, items)?.into_any()
        }
    })
}
