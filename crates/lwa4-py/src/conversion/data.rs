//! Scenario data: serde values ↔ Python objects, through JSON (dicts, lists, floats,
//! strings, None), so a dict in Python is exactly what a scenario file holds.

use numpy::PyUntypedArray;
use pyo3::prelude::*;
use pyo3::types::PyBool;

use super::type_name;
use crate::error;

/// A serde value as a Python object (through JSON: dicts, lists, floats, strings, None).
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, value: &T, what: &str) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| error::input(format!("{what}: cannot convert ({e})")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A serde value from a Python object through [`json_value`]; a field the schema does not
/// know, a missing or mistyped one raises `lwa4.ScenarioError` naming it.
pub fn from_py<T: serde::de::DeserializeOwned>(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let v = json_value(ob, what, 0)?;
    serde_json::from_value(v).map_err(|e| error::scenario(format!("{what}: {e}")))
}

/// A Python object as JSON data: `None`, bools, ints, finite floats, strings, dicts with
/// string keys, lists and tuples; numpy arrays and scalars (by `tolist()`), and any object
/// with a `to_dict()` method (lwa4's objectives, spheres, scenarios).
pub fn json_value(ob: &Bound<'_, PyAny>, what: &str, depth: usize) -> PyResult<serde_json::Value> {
    use pyo3::types::{PyDict, PyFloat, PyInt, PyList, PyTuple};
    use serde_json::Value;
    if depth > 64 {
        return Err(error::input(format!("{what}: nested too deeply")));
    }
    if ob.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = ob.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if ob.is_instance_of::<PyInt>() {
        if let Ok(i) = ob.extract::<i64>() {
            return Ok(Value::from(i));
        }
        return Err(error::input(format!("{what}: integer {ob} out of range")));
    }
    if ob.is_instance_of::<PyFloat>() {
        let x: f64 = ob.extract()?;
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| error::non_finite(format!("{what}: {x} is not finite")));
    }
    if let Ok(s) = ob.cast::<pyo3::types::PyString>() {
        return Ok(Value::String(s.to_str()?.to_string()));
    }
    if let Ok(d) = ob.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| error::input(format!("{what}: dict keys must be strings, got {}", type_name(&k))))?;
            let inner = format!("{what}.{key}");
            map.insert(key, json_value(&v, &inner, depth + 1)?);
        }
        return Ok(Value::Object(map));
    }
    if ob.is_instance_of::<PyList>() || ob.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, v) in ob.try_iter()?.enumerate() {
            out.push(json_value(&v?, &format!("{what}[{i}]"), depth + 1)?);
        }
        return Ok(Value::Array(out));
    }
    if ob.cast::<PyUntypedArray>().is_ok() || ob.hasattr("dtype")? {
        if let Ok(list) = ob.call_method0("tolist") {
            return json_value(&list, what, depth + 1);
        }
    }
    if ob.hasattr("to_dict")? {
        let d = ob.call_method0("to_dict")?;
        return json_value(&d, what, depth + 1);
    }
    Err(error::input(format!("{what}: cannot use {} as scenario data", type_name(ob))))
}
