//! Scalars and gains: a Python number (an int is accepted, a bool is not) as `f64`, and a
//! gain — a number or a 1-D array — as [`lwa4_ctrl::GainValue`] and back.

use numpy::PyUntypedArrayMethods;
use pyo3::prelude::*;
use pyo3::types::PyBool;

use super::arrays::{float_array, shape_str, vec_out};
use super::type_name;
use crate::error;

/// Reads a scalar `float` (an int is accepted; a bool is not).
pub fn scalar(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    if ob.is_instance_of::<PyBool>() {
        return Err(error::input(format!("{what}: expected a number, got a bool")));
    }
    ob.extract::<f64>().map_err(|_| error::input(format!("{what}: expected a number, got {}", type_name(ob))))
}

/// Reads a gain: a number (the same on every axis/joint) or a 1-D array (one per axis or
/// joint; its length is checked when the gains are built).
pub fn gain(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<lwa4_ctrl::GainValue> {
    if !ob.is_instance_of::<PyBool>()
        && let Ok(x) = ob.extract::<f64>()
    {
        return Ok(lwa4_ctrl::GainValue::Scalar(x));
    }
    let a = float_array(ob, what)?;
    let shape = a.shape();
    match shape {
        [] => Ok(lwa4_ctrl::GainValue::Scalar(a.as_array().iter().copied().next().unwrap_or(f64::NAN))),
        [_] => Ok(lwa4_ctrl::GainValue::Vector(a.as_array().iter().copied().collect())),
        _ => Err(error::dimension(format!("{what}: expected a number or shape (k,), got {}", shape_str(shape)))),
    }
}

/// The Python value of a gain: a float or a list.
pub fn gain_out<'py>(py: Python<'py>, g: &lwa4_ctrl::GainValue) -> PyResult<Bound<'py, PyAny>> {
    Ok(match g {
        lwa4_ctrl::GainValue::Scalar(x) => x.into_pyobject(py)?.into_any(),
        lwa4_ctrl::GainValue::Vector(v) => vec_out(py, v).into_any(),
    })
}
