//! Python ↔ Rust conversions, one file per kind of value (polars' `conversion/` layout).
//! No maths and no rules here: a value is read, handed to the lwa4 crates, which check it,
//! and their results are written back.
//!
//! | file | converts |
//! |---|---|
//! | `arrays.rs` | numpy arrays and array-likes ↔ slices, `Vec3`, `Mat3`, nalgebra matrices (shape and NaN checks of batch inputs) |
//! | `scalars.rs` | numbers ↔ `f64`, gains ↔ [`lwa4_ctrl::GainValue`] |
//! | `enums.rs` | strings ↔ enums by their serde names ([`lwa4_ctrl::names`]); a name plus keyword arguments ↔ a tagged enum (`pinv=`, `law=`) |
//! | `data.rs` | Python dicts and lists ↔ serde values (scenario data) |
//!
//! Everything is re-exported here, so a caller writes `crate::conversion::vector`.

mod arrays;
mod data;
mod enums;
mod scalars;

pub use arrays::*;
pub use data::*;
pub use enums::*;
pub use scalars::*;

use pyo3::prelude::*;

/// The Python type name of `ob`, for messages.
pub(crate) fn type_name(ob: &Bound<'_, PyAny>) -> String {
    ob.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "object".into())
}

/// Reads the list (any iterable) argument `what` of `lwa4.{class}` objects, `f` taking
/// what the caller keeps of each. Errors (`lwa4.InputError`): `{what}: expected a list of
/// lwa4.{class}`, and `{what}[i]: expected an lwa4.{class}`, followed by `, got {type}`
/// when `name_got`.
pub(crate) fn list_of<T: pyo3::type_object::PyTypeCheck, R>(
    ob: &Bound<'_, PyAny>,
    what: &str,
    class: &str,
    name_got: bool,
    f: impl Fn(&Bound<'_, T>) -> R,
) -> PyResult<Vec<R>> {
    let items = ob.try_iter().map_err(|_| crate::error::input(format!("{what}: expected a list of lwa4.{class}")))?;
    let mut out = Vec::new();
    for (i, item) in items.enumerate() {
        let item = item?;
        let t = item.cast::<T>().map_err(|_| {
            let got = match name_got {
                true => format!(", got {}", item.get_type().name().map(|n| n.to_string()).unwrap_or_default()),
                false => String::new(),
            };
            crate::error::input(format!("{what}[{i}]: expected an lwa4.{class}{got}"))
        })?;
        out.push(f(t));
    }
    Ok(out)
}

/// Reads the argument `what` that must be an `lwa4.{class}` (the pyclass `T`), else a
/// `TypeError` saying so: `robot: expected an lwa4.Robot, got str` (instead of pyo3's
/// generic extraction message).
pub(crate) fn class_arg<'py, T: pyo3::PyClass>(
    ob: &Bound<'py, PyAny>,
    what: &str,
    class: &str,
) -> PyResult<PyRef<'py, T>> {
    match ob.cast::<T>() {
        Ok(b) => Ok(b.borrow()),
        Err(_) => Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "{what}: expected an lwa4.{class}, got {}",
            type_name(ob)
        ))),
    }
}
