//! The sweep file's schema: a base scenario and its axes (serde; unknown keys are errors).
//!
//! ```json
//! {
//!   "name": "kn_vs_k",
//!   "base": "singularity",
//!   "seed": 7,
//!   "samples": 20,
//!   "axes": [
//!     { "path": "controller.gains.kn", "values": [10, 50, 100] },
//!     { "path": "controller.objective.k", "dist": { "type": "log_uniform", "low": 1, "high": 100 } }
//!   ],
//!   "plots": ["max_abs_error_m.norm"]
//! }
//! ```

use serde::{Deserialize, Serialize};

/// A parameter study: a base scenario, grid axes and random axes. See [`super`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name of the sweep (plot titles; default `"sweep"`).
    #[serde(default = "SweepSpec::default_name")]
    pub name: String,
    /// The scenario every run starts from: a built-in name, a scenario file (relative to the
    /// sweep file's directory) or a whole scenario inline.
    pub base: BaseSpec,
    /// Seed of the random axes (default 0).
    #[serde(default)]
    pub seed: u64,
    /// Random draws per grid point (needed, and only allowed, with a random axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// The axes, in column order. Grid axes multiply; random axes draw `samples` values.
    pub axes: Vec<AxisSpec>,
    /// Metrics (column names of [`super::METRICS`]) to draw over the axes (default: the
    /// tracking error `max_abs_error_m.norm`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plots: Vec<String>,
}

impl SweepSpec {
    fn default_name() -> String {
        "sweep".into()
    }
}

/// The base scenario of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BaseSpec {
    /// A built-in scenario name or a scenario file.
    Name(String),
    /// A scenario inline (its JSON form, as `lwa4 show` prints it).
    Inline(Box<serde_json::Value>),
}

/// One axis: a field of the scenario by path, and either the values it takes (a grid
/// axis) or the distribution it is drawn from (a random axis).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Dotted path into the scenario's JSON form: object keys, and array indices as
    /// numbers (`controller.gains.kn`, `controller.objective.spheres.0.motion.position.1`,
    /// `plant.mass_scale`, `sim.dt`, `robot`). A missing last key (an optional field) is
    /// added.
    pub path: String,
    /// Column name in the table (default: the path). A random axis's draws are keyed by
    /// it: axes of the same name in two sweeps draw the same values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Grid axis: the values, any JSON values (numbers, names, arrays, objects).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<serde_json::Value>>,
    /// Random axis: the distribution of its values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dist: Option<Distribution>,
}

impl AxisSpec {
    /// The column name: `name`, or else the path.
    pub fn column(&self) -> &str {
        self.name.as_deref().unwrap_or(&self.path)
    }
}

/// The distribution of a random axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Uniform on `[low, high)`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound (> low).
        high: f64,
    },
    /// `exp` of a uniform on `[ln low, ln high)`: every decade equally likely.
    LogUniform {
        /// Lower bound (> 0).
        low: f64,
        /// Upper bound (> low).
        high: f64,
    },
    /// Normal (Box–Muller).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (≥ 0).
        std: f64,
    },
    /// One of the values, each equally likely.
    Choice {
        /// The values (any JSON values; at least one).
        values: Vec<serde_json::Value>,
    },
}
