//! # lwa4-py: the Python module `lwa4`
//!
//! A thin pyo3 layer over the lwa4 crates: it converts arguments, calls the Rust function
//! of the same name, converts results and maps errors. No maths lives here.
//!
//! The compiled module is the private `lwa4._lwa4`; the public package `lwa4`
//! (`python/lwa4/__init__.py`) re-exports it, and `python/lwa4/_lwa4.pyi` types it
//! (pydantic-core's layout). The files by concern:
//!
//! | file | what |
//! |---|---|
//! | `lib.rs` | the module and its one export list |
//! | `error.rs` | the exception hierarchy under `lwa4.Error`, the only place mapping Rust errors |
//! | `conversion/` | Python ↔ Rust: arrays (dtype, shape and NaN checks, outputs), scalars and gains, enums by their serde names, scenario data |
//! | `batch.rs` | `(N, n)` batch calls: GIL released, rows spread over cores by rayon, fallible buffers |
//! | `interrupt.rs` | Ctrl-C in a long call: `KeyboardInterrupt` within 50 ms |
//! | `robot.rs` | `lwa4.Robot` (kinematics, dynamics, measures) |
//! | `controller.rs` | `lwa4.Controller` and the trajectories (`ReferenceTrajectory`, ...) |
//! | `objectives.rs` | `lwa4.objectives.*` (thesis §5.5) and `lwa4.Sphere` |
//! | `tasks.rs` | `lwa4.tasks.*`: the tasks and levels of a task stack (docs/design.md §12) |
//! | `sim.rs` | `lwa4.Scenario`, `lwa4.Run`, `lwa4.run`, `lwa4.run_many` |
//! | `pickle.rs` | the exact bytes of `lwa4.Robot` and `lwa4.Run` (`to_bytes`, `from_bytes`, pickling): versioned CBOR, checked on the way in |
//! | `sweep.rs` | `lwa4.Sweep`: a sweep and the rows of any of its indices (`lwa4.sweep` in `python/lwa4/sweep.py` runs it locally or on Ray) |
//!
//! The objective and task classes are exported here and re-exported by
//! `python/lwa4/objectives.py` and `python/lwa4/tasks.py` as the public `lwa4.objectives`
//! and `lwa4.tasks` (their `__module__`).

#![warn(missing_docs)]

pub mod batch;
pub mod controller;
pub mod conversion;
pub mod error;
pub mod interrupt;
pub mod objectives;
pub mod pickle;
pub mod robot;
pub mod sim;
pub mod sweep;
pub mod tasks;

use pyo3::prelude::*;

/// lwa4: self-motion (null-space) control of kinematically redundant arms, with the SCHUNK
/// LWA4 built in. Kinematics and dynamics of serial chains (built-in arm, DH table or
/// URDF), the thesis's controller and objectives, and closed-loop simulations, with numpy
/// arrays in and out.
#[pymodule(name = "_lwa4")]
pub mod lwa4_module {
    use pyo3::prelude::*;

    #[pymodule_export]
    use crate::robot::{PyRobot, urdf_info};

    #[pymodule_export]
    use crate::controller::{
        PyConstantTarget, PyController, PyPathSegment, PyPathTrajectory, PyReferenceTrajectory, PySampledTrajectory,
        PyTrajectory,
    };

    #[pymodule_export]
    use crate::objectives::{
        ImpactForce, JointLimits, JointMotion, Obstacles, PotentialEnergy, PyObjective, PySphere, Singularity, Sum,
    };

    #[pymodule_export]
    use crate::sim::{PyRun, PyScenario, run, run_many, scenario, scenarios};

    #[pymodule_export]
    use crate::sweep::PySweep;

    #[pymodule_export]
    use crate::tasks::{Orientation, Pose, Position, Posture, PyLevel, PyTask};

    /// The thesis start configuration q0 = (0, −25, 0, −35, 0, 0, 0)° in rad.
    #[pymodule_export]
    const LWA4_Q0: [f64; 7] = lwa4_kin::LWA4_Q0;

    /// Distance of the LWA4 tool point from the wrist along z of DH frame 7, m (eq. 4.7).
    #[pymodule_export]
    const LWA4_TOOL: f64 = lwa4_kin::LWA4_TOOL;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        crate::error::register(m)?;
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        Ok(())
    }
}
