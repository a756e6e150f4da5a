//! The Python exception hierarchy, and the only place that maps Rust errors to it.
//!
//! Every error lwa4 raises on purpose is a subclass of `lwa4.Error`, itself a
//! `ValueError`, so `except ValueError` catches all of them and `except lwa4.Error` only
//! lwa4's. A file that cannot be read raises the matching built-in `OSError` subclass
//! (`FileNotFoundError`, `PermissionError`, `IsADirectoryError`, ...) with `filename` set.
//!
//! | class | raised for | `lwa4_kin::KinError` variants |
//! |---|---|---|
//! | `DimensionError` | wrong shape or length of an input | `DimensionMismatch`, `WorkspaceMismatch` |
//! | `NonFiniteError` | NaN or ±inf in an input, or a result that overflowed (finite inputs too large: `rnea` at `q̇ = 1e200`) | `NonFinite`, `NonFiniteResult` |
//! | `InputError` | not an array of numbers (strings, complex, ragged lists, ...) | — (conversion) |
//! | `UrdfError` | unreadable, malformed or unsupported URDF, tree without a tip | `UrdfParse`, `MalformedUrdf`, `UnsupportedJoint`, `AmbiguousTip` |
//! | `UnknownLinkError` | a link name (base, tip, query) that does not exist | `UnknownLink` |
//! | `ModelError` | a chain without joints, a joint or link index out of range | `InvalidModel` |
//! | `InertiaError` | non-positive mass, inertia not positive definite | `InvalidInertia` |
//! | `ParameterError` | a parameter out of its domain (zero direction, bad limits, an unknown name, ...) | `InvalidParameter` |
//! | `SingularError` | a quantity undefined at this configuration | `Singular` |
//! | `ScenarioError` | a scenario that cannot run: bad field, unknown name or override, unparsable text | — |
//! | `SimulationError` | a run that failed on its way: divergence, adaptive step too small, a step that no longer advances `t`, the step-count limit | — |
//!
//! Two standard exceptions besides: `MemoryError` when an output sized from the input
//! cannot be allocated (a batch of 10⁸ rows, the recording of a very long run), and
//! `KeyboardInterrupt` when Ctrl-C stops a long call.
//!
//! `lwa4_ctrl::CtrlError` and `lwa4_sim::SimError` map onto the same classes
//! ([`ctrl_err`], [`sim_err`]): a wrong length is a `DimensionError`, NaN a
//! `NonFiniteError`, a bad gain or radius a `ParameterError`, the exact pseudo-inverse at a
//! singularity a `SingularError` (also when it stops a run: the message then says when), a
//! scenario field out of range a `ScenarioError`, a file that cannot be read an `OSError`.
//!
//! A Rust panic would surface as `pyo3_runtime.PanicException`; none is reachable from
//! Python input (the tests feed garbage to every method to check that).

use lwa4_ctrl::CtrlError;
use lwa4_kin::KinError;
use lwa4_sim::SimError;
use pyo3::create_exception;
use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyIsADirectoryError, PyKeyboardInterrupt, PyMemoryError,
    PyNotADirectoryError, PyOSError, PyPermissionError, PyValueError,
};
use pyo3::prelude::*;

create_exception!(lwa4, Error, PyValueError, "Base class of every error lwa4 raises on purpose (a ValueError).");
create_exception!(lwa4, DimensionError, Error, "An input has the wrong shape or length; the message gives both.");
create_exception!(
    lwa4,
    NonFiniteError,
    Error,
    "An input contains NaN or an infinity, or a result overflowed to NaN/inf from finite but too large inputs; the message names which and the index. A ValueError like every lwa4.Error (not an ArithmeticError: the same class reports NaN inputs)."
);
create_exception!(
    lwa4,
    InputError,
    Error,
    "An input is not an array of real numbers (strings, complex numbers, ragged lists, booleans, objects)."
);
create_exception!(
    lwa4,
    UrdfError,
    Error,
    "A URDF cannot be parsed, is malformed, uses an unsupported joint, or branches without a tip."
);
create_exception!(lwa4, UnknownLinkError, Error, "A link name does not exist; the message lists the known ones.");
create_exception!(lwa4, ModelError, Error, "The model is invalid, or a joint or link index is out of range.");
create_exception!(lwa4, InertiaError, Error, "Inertial parameters are not physical (mass, positive definiteness).");
create_exception!(lwa4, ParameterError, Error, "A parameter is outside its domain (zero direction, bad limits, ...).");
create_exception!(lwa4, SingularError, Error, "The configuration is singular for the requested quantity.");
create_exception!(
    lwa4,
    ScenarioError,
    Error,
    "A scenario cannot run: a field out of range, an unknown name or override, unparsable JSON/TOML."
);
create_exception!(
    lwa4,
    SimulationError,
    Error,
    "A run failed on its way: the closed loop diverged, or the adaptive step fell below its minimum."
);

/// Adds the exception classes to the module (called from the module initialiser).
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    macro_rules! add {
        ($($class:ident),*) => {
            $(m.add(stringify!($class), py.get_type::<$class>())?;)*
        };
    }
    add!(
        Error,
        DimensionError,
        NonFiniteError,
        InputError,
        UrdfError,
        UnknownLinkError,
        ModelError,
        InertiaError,
        ParameterError,
        SingularError,
        ScenarioError,
        SimulationError
    );
    Ok(())
}

/// Maps a `lwa4_kin` error to its Python class; the message is the Rust error's text.
pub fn kin_err(e: KinError) -> PyErr {
    classed(e, "", kin_class)
}

/// [`kin_err`] for row `row` of a batch call: the message starts with `row {row}: `.
pub fn kin_err_at(e: KinError, row: usize) -> PyErr {
    classed(e, &format!("row {row}: "), kin_class)
}

/// [`kin_err`] with the message prefixed by `prefix` (what was being done: a pickle's
/// `Robot.from_bytes: `).
pub fn kin_err_in(e: KinError, prefix: &str) -> PyErr {
    classed(e, prefix, kin_class)
}

/// The error `e` as its Python class (`class`), with the message `{prefix}{e}`: the one
/// body of every `*_err` and `*_err_at` here.
fn classed<E: std::fmt::Display>(e: E, prefix: &str, class: fn(&E, String) -> PyErr) -> PyErr {
    let msg = format!("{prefix}{e}");
    class(&e, msg)
}

/// The class of a `KinError`, raised with the message `msg`. Deliberate repetition (with
/// `ctrl_class`, `sim_class`): one table per error enum, each variant named on its own.
fn kin_class(e: &KinError, msg: String) -> PyErr {
    match e {
        KinError::DimensionMismatch { .. } | KinError::WorkspaceMismatch { .. } => DimensionError::new_err(msg),
        KinError::NonFinite { .. } | KinError::NonFiniteResult { .. } => NonFiniteError::new_err(msg),
        KinError::UrdfParse(_)
        | KinError::MalformedUrdf { .. }
        | KinError::UnsupportedJoint { .. }
        | KinError::AmbiguousTip { .. } => UrdfError::new_err(msg),
        KinError::UnknownLink { .. } => UnknownLinkError::new_err(msg),
        KinError::InvalidModel(_) => ModelError::new_err(msg),
        KinError::InvalidInertia { .. } => InertiaError::new_err(msg),
        KinError::InvalidParameter { .. } => ParameterError::new_err(msg),
        KinError::Singular(_) => SingularError::new_err(msg),
        KinError::Io { .. } => PyOSError::new_err(msg),
        // `KinError` is non-exhaustive: a variant added later is still an lwa4.Error.
        _ => Error::new_err(msg),
    }
}

/// Maps a `lwa4_ctrl` error to its Python class; the message is the Rust error's text.
pub fn ctrl_err(e: CtrlError) -> PyErr {
    classed(e, "", ctrl_class)
}

/// [`ctrl_err`] for row `row` of a batch call: the message starts with `row {row}: `.
pub fn ctrl_err_at(e: CtrlError, row: usize) -> PyErr {
    classed(e, &format!("row {row}: "), ctrl_class)
}

/// [`ctrl_err`] with the message prefixed by `prefix` (which argument: `tasks[1]: `).
pub fn ctrl_err_in(e: CtrlError, prefix: &str) -> PyErr {
    classed(e, prefix, ctrl_class)
}

/// The class of a `CtrlError`, raised with the message `msg`.
fn ctrl_class(e: &CtrlError, msg: String) -> PyErr {
    match e {
        CtrlError::Kin(k) => kin_class(k, msg),
        CtrlError::InvalidParameter { .. } => ParameterError::new_err(msg),
        CtrlError::DimensionMismatch { .. } => DimensionError::new_err(msg),
        CtrlError::NonFinite { .. } | CtrlError::NonFiniteResult { .. } => NonFiniteError::new_err(msg),
        CtrlError::Singular { .. } => SingularError::new_err(msg),
        CtrlError::Geometry(_) => ModelError::new_err(msg),
        CtrlError::UnknownName { .. } => ParameterError::new_err(msg),
        // NotPrepared cannot reach Python (the binding always builds through a controller);
        // a variant added later is still an lwa4.Error.
        _ => Error::new_err(msg),
    }
}

/// Maps a `lwa4_sim` error to its Python class; the message is the Rust error's text.
pub fn sim_err(e: SimError) -> PyErr {
    classed(e, "", sim_class)
}

/// [`sim_err`] for item `i` of a `run_many` call: the message starts with `item {i}: `.
pub fn sim_err_at(e: SimError, i: usize) -> PyErr {
    classed(e, &format!("item {i}: "), sim_class)
}

fn sim_class(e: &SimError, msg: String) -> PyErr {
    match e {
        SimError::InvalidScenario { .. }
        | SimError::UnknownScenario { .. }
        | SimError::Parse { .. }
        | SimError::Sweep { .. } => ScenarioError::new_err(msg),
        SimError::Io { .. } => PyOSError::new_err(msg),
        SimError::Kin(k) | SimError::Dynamics { source: k, .. } => kin_class(k, msg),
        SimError::Ctrl(c) | SimError::Control { source: c, .. } => ctrl_class(c, msg),
        SimError::Write { path, source } => io(&path.display().to_string(), source),
        SimError::Diverged { .. }
        | SimError::StepTooSmall { .. }
        | SimError::Stalled { .. }
        | SimError::TooManySteps { .. } => SimulationError::new_err(msg),
        SimError::OutOfMemory { .. } => PyMemoryError::new_err(msg),
        SimError::Interrupted { .. } => PyKeyboardInterrupt::new_err(msg),
        _ => Error::new_err(msg),
    }
}

/// The error `e` of item `i` of a list argument (`run_many`): the same class, its message
/// prefixed `item {i}: `, the original as `__cause__`. An `OSError` keeps its `errno` and
/// `filename`. Falls back to `e` itself if the class cannot be built from a message.
pub fn at_item(py: Python<'_>, e: PyErr, i: usize) -> PyErr {
    let value = e.value(py);
    let ty = e.get_type(py);
    let rebuilt = if value.is_instance_of::<PyOSError>() && !value.getattr("errno").is_ok_and(|v| v.is_none()) {
        let get = |name: &str| value.getattr(name).ok();
        let strerror = get("strerror").and_then(|s| s.str().ok()).map(|s| s.to_string()).unwrap_or_default();
        ty.call1((get("errno"), format!("item {i}: {strerror}"), get("filename")))
    } else {
        let text = value.str().map(|s| s.to_string()).unwrap_or_default();
        ty.call1((format!("item {i}: {text}"),))
    };
    match rebuilt {
        Ok(new) => {
            let new = PyErr::from_value(new);
            new.set_cause(py, Some(e));
            new
        }
        Err(_) => e,
    }
}

/// Raises a `DeprecationWarning` with `message` (attributed to the caller's line): an old
/// name or spelling that is still accepted for one release.
pub fn deprecated(py: Python<'_>, message: &str) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyDeprecationWarning>();
    let text = std::ffi::CString::new(message.replace('\0', " ")).unwrap_or_default();
    PyErr::warn(py, &category, &text, 1)
}

/// A scenario field or override that is out of range or unknown.
pub fn scenario(msg: String) -> PyErr {
    ScenarioError::new_err(msg)
}

/// A parameter out of its domain, found by the binding (an unknown policy name, ...).
pub fn parameter(msg: String) -> PyErr {
    ParameterError::new_err(msg)
}

/// A shape or length error raised by the conversion layer.
pub fn dimension(msg: String) -> PyErr {
    DimensionError::new_err(msg)
}

/// A NaN or infinity found by the conversion layer.
pub fn non_finite(msg: String) -> PyErr {
    NonFiniteError::new_err(msg)
}

/// An input that is not an array of real numbers.
pub fn input(msg: String) -> PyErr {
    InputError::new_err(msg)
}

/// A joint or link index out of range, found by the binding.
pub fn model(msg: String) -> PyErr {
    ModelError::new_err(msg)
}

/// A file that cannot be read: the built-in `OSError` subclass of its kind, built as
/// `OSError(errno, strerror, filename)` so that `e.errno` and `e.filename` are set.
pub fn io(path: &str, e: &std::io::Error) -> PyErr {
    use std::io::ErrorKind;
    let errno = e.raw_os_error().unwrap_or(0);
    // Rust prints "No such file or directory (os error 2)"; Python's strerror has no suffix.
    let text = e.to_string();
    let strerror = text.strip_suffix(&format!(" (os error {errno})")).unwrap_or(&text).to_string();
    let args = (errno, strerror, path.to_string());
    match e.kind() {
        ErrorKind::NotFound => PyFileNotFoundError::new_err(args),
        ErrorKind::PermissionDenied => PyPermissionError::new_err(args),
        ErrorKind::IsADirectory => PyIsADirectoryError::new_err(args),
        ErrorKind::NotADirectory => PyNotADirectoryError::new_err(args),
        ErrorKind::AlreadyExists => PyFileExistsError::new_err(args),
        _ => PyOSError::new_err(args),
    }
}
