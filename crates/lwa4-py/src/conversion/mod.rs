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
