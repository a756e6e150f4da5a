//! The one error type of `lwa4-sim`.
//!
//! Every fallible call returns [`SimError`]; nothing in this crate panics on user input.
//! Messages are one line and say what to change (the CLI prints them as they are).

use std::path::PathBuf;

use thiserror::Error;

/// Errors of scenario loading and validation, of a run, and of writing its results (the
/// MCAP recording, the plots, the live view: [`crate::record`]).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// A scenario field has a value the simulation cannot run with.
    #[error("invalid scenario: {field}: {reason}")]
    InvalidScenario {
        /// The offending field, as a path (`sim.dt`, `obstacles[1].radius`).
        field: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// No built-in scenario has this name.
    #[error("unknown scenario '{name}'; built-in scenarios: {known} (or pass a .json/.toml scenario file)")]
    UnknownScenario {
        /// The name asked for.
        name: String,
        /// Comma-separated built-in names.
        known: String,
    },
    /// A scenario file is not valid JSON/TOML or does not match the scenario schema.
    #[error("cannot parse {what}: {reason}")]
    Parse {
        /// The file or text that failed.
        what: String,
        /// The parser's message.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("cannot access {path}: {reason}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        reason: String,
    },
    /// Building the robot model failed (URDF, DH, bad masses).
    #[error("robot model: {0}")]
    Kin(#[from] lwa4_kin::KinError),
    /// Building the controller from its spec failed (a bad gain, objective, obstacle...).
    #[error("controller: {0}")]
    Ctrl(#[from] lwa4_ctrl::CtrlError),
    /// The controller failed during the run (e.g. the exact pseudo-inverse at a singular
    /// configuration).
    #[error("controller failed at t = {t:.4} s: {source}")]
    Control {
        /// Simulation time, s.
        t: f64,
        /// The controller's error.
        source: lwa4_ctrl::CtrlError,
    },
    /// An output file or directory (recording, plot) could not be created or written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The Foxglove SDK's MCAP writer failed.
    #[error("cannot write the MCAP recording {path}: {source}")]
    Mcap {
        /// The recording.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: foxglove::FoxgloveError,
    },
    /// Drawing a plot failed.
    #[error("cannot draw the plot {path}: {message}")]
    Plot {
        /// The PNG file.
        path: PathBuf,
        /// What the plotting backend reported.
        message: String,
    },
    /// A recorded signal handed to an output has a row count different from the number of
    /// samples.
    #[error("series: `{what}` has {found} samples, expected {expected} (one per entry of `t`) or none")]
    SeriesLength {
        /// The field of [`Series`](crate::series::Series).
        what: &'static str,
        /// `Series::t.len()`.
        expected: usize,
        /// Its row count.
        found: usize,
    },
    /// The series or the run info handed to an output is inconsistent in another way
    /// (widths, indices, times, a plot size).
    #[error("series: {0}")]
    SeriesShape(String),
    /// The live view's websocket server could not start (feature `live`).
    #[cfg(feature = "live")]
    #[error("cannot start the Foxglove websocket server: {source}")]
    Live {
        /// The underlying error.
        #[source]
        source: foxglove::FoxgloveError,
    },
    /// The embedded font could not be registered with the plotting library.
    #[error("the embedded DejaVu Sans font could not be loaded")]
    Font,
    /// The plant's forward dynamics failed (the mass matrix is not positive definite).
    #[error("plant dynamics failed at t = {t:.4} s: {source}")]
    Dynamics {
        /// Simulation time, s.
        t: f64,
        /// The kinematics/dynamics error.
        source: lwa4_kin::KinError,
    },
    /// The state became non-finite: the closed loop diverged.
    #[error("simulation diverged at t = {t:.4} s: {what} is not finite (try a smaller step, sim.dt)")]
    Diverged {
        /// Simulation time, s.
        t: f64,
        /// Which quantity.
        what: String,
    },
    /// A sweep file or a sweep's output directory is not usable (a bad axis, path or value,
    /// a directory holding another sweep).
    #[error("invalid sweep: {what}: {reason}")]
    Sweep {
        /// The part of the sweep at fault (`axes[1] (controller.gains.kn)`, `samples`, a directory).
        what: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// The adaptive integrator could not meet its tolerance with a step above the minimum.
    #[error(
        "adaptive step fell to {h:e} s at t = {t:.4} s without meeting the tolerance (loosen sim.tolerance or use a fixed step)"
    )]
    StepTooSmall {
        /// Simulation time, s.
        t: f64,
        /// The rejected step, s.
        h: f64,
    },
    /// A step no longer advances the time (`t + h == t`: the step is below one unit in the
    /// last place of `t`).
    #[error("the step {h:e} s no longer advances t = {t} s (below its rounding; raise sim.max_step or sim.dt)")]
    Stalled {
        /// Simulation time, s.
        t: f64,
        /// The step, s.
        h: f64,
    },
    /// The run reached [`SimSpec::MAX_STEPS`](crate::SimSpec::MAX_STEPS) steps before its end
    /// (an adaptive step kept small by its error control).
    #[error(
        "the run reached {steps} steps at t = {t:.4} s, the limit of one run (loosen sim.tolerance or shorten sim.duration)"
    )]
    TooManySteps {
        /// Simulation time, s.
        t: f64,
        /// Steps taken.
        steps: usize,
    },
    /// A buffer sized from the input could not be allocated (the recording of a very long
    /// run, ...): the allocation failed instead of aborting the process.
    #[error("out of memory: {what} needs {bytes} bytes")]
    OutOfMemory {
        /// What was being allocated.
        what: String,
        /// The size asked for, bytes.
        bytes: u128,
    },
    /// The run was stopped from outside (Ctrl-C, SIGINT, a cancel flag) before its end.
    #[error("interrupted at t = {t:.4} s")]
    Interrupted {
        /// Simulation time when it stopped, s.
        t: f64,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, SimError>;

impl SimError {
    /// An [`SimError::InvalidScenario`] for `field`.
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> SimError {
        SimError::InvalidScenario { field: field.into(), reason: reason.into() }
    }
}
