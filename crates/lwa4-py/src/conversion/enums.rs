//! Enums by their serde names: the names a scenario file uses are the names Python takes
//! and returns (`model="full"`, `integrator="rk4"`, `pinv="damped"`, `law="soi"`), read and
//! written by [`lwa4_ctrl::names`]; no name table lives here.
//!
//! - A *unit* enum ([`lwa4_ctrl::BiasModel`], `IntegratorKind`, ...) is one string:
//!   [`enum_arg`] reads it (an unknown name raises `lwa4.ParameterError` listing the valid
//!   ones), [`enum_name`] writes it.
//! - A *tagged* enum with fields ([`lwa4_ctrl::PinvPolicy`], [`lwa4_ctrl::EscapeLaw`]) is a
//!   name plus keyword arguments in Python (`pinv="damped", threshold=0.05`): [`tagged`]
//!   assembles the scenario data `{"type": "damped", "threshold": 0.05}` from them and reads
//!   it through serde, so omitted fields take the Rust defaults and a field that does not
//!   belong to the variant is the same error a scenario file gets. [`tagged_field`] reads
//!   a field back.

use lwa4_ctrl::{EscapeLaw, PinvPolicy, names};
use pyo3::prelude::*;
use pyo3::types::PyString;
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::type_name;
use crate::error::{self, ctrl_err};

/// Reads the unit enum `T` from its serde name `text`; `what` names the argument.
pub fn enum_arg<T: DeserializeOwned>(what: &str, text: &str) -> PyResult<T> {
    names::parse(what, text).map_err(ctrl_err)
}

/// Reads the unit enum `T` from a Python `str` (anything else raises `lwa4.InputError`).
pub fn enum_from_py<T: DeserializeOwned>(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let s =
        ob.cast::<PyString>().map_err(|_| error::input(format!("{what}: expected a str, got {}", type_name(ob))))?;
    enum_arg(what, s.to_str()?)
}

/// The serde name of `value` (a unit variant's name, or a tagged variant's `"type"`).
pub fn enum_name<T: Serialize>(value: &T) -> String {
    names::name(value)
}

/// Reads the tagged enum `T` from its variant `name` and the given `fields` (`None`: not
/// given, the Rust default); a serde error raises `lwa4.ParameterError` as
/// `what='name': reason`.
pub fn tagged<T: DeserializeOwned>(what: &str, name: &str, fields: &[(&str, Option<f64>)]) -> PyResult<T> {
    let mut map = serde_json::Map::new();
    map.insert("type".into(), serde_json::Value::String(name.into()));
    for (key, value) in fields {
        if let Some(x) = value {
            let number = serde_json::Number::from_f64(*x)
                .ok_or_else(|| error::non_finite(format!("{what}: {key} is not finite ({x})")))?;
            map.insert((*key).into(), serde_json::Value::Number(number));
        }
    }
    serde_json::from_value(serde_json::Value::Object(map))
        .map_err(|e| error::parameter(format!("{what}='{name}': {e}")))
}

/// The number field `key` of a tagged enum value (`None` when its variant has no such
/// field).
pub fn tagged_field<T: Serialize>(value: &T, key: &str) -> Option<f64> {
    serde_json::to_value(value).ok()?.get(key)?.as_f64()
}

/// `pinv=name` with `threshold=` and `max_damping=` (see [`PinvPolicy`]), validated.
pub fn pinv_policy(name: &str, threshold: Option<f64>, max_damping: Option<f64>) -> PyResult<PinvPolicy> {
    let p: PinvPolicy = tagged("pinv", name, &[("threshold", threshold), ("max_damping", max_damping)])?;
    p.validate().map_err(ctrl_err)?;
    Ok(p)
}

/// `law=name` with `influence=` and `safety=` (see [`EscapeLaw`]), validated.
pub fn escape_law(name: &str, influence: Option<f64>, safety: Option<f64>) -> PyResult<EscapeLaw> {
    let law: EscapeLaw = tagged("law", name, &[("influence", influence), ("safety", safety)])?;
    law.validate().map_err(ctrl_err)?;
    Ok(law)
}
