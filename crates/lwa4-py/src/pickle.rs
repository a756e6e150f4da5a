//! Exact pickling of `lwa4.Robot` and `lwa4.Run`: their bytes (`to_bytes` /
//! `from_bytes`, what `__reduce__` hands to `pickle`).
//!
//! # The format
//!
//! CBOR (RFC 8949, `ciborium`) of an envelope `{format, version, checksum, data}`:
//!
//! - `format` names the class (`"lwa4.Robot"`, `"lwa4.Run"`): a Run's bytes given to
//!   `Robot.from_bytes` say so instead of failing somewhere inside;
//! - `version` is [`VERSION`]: bytes of another version are refused with both numbers;
//! - `data` is a byte string, the CBOR of the value: a Robot's [`lwa4_kin::RobotState`]
//!   (its stored fields, bit for bit; `lwa4_kin::state` says why that and not its URDF), a
//!   Run's scenario (its JSON, as `Scenario` pickles) with its series, metrics and
//!   description;
//! - `checksum` is the 64-bit FNV-1a hash of `data` ([`fnv1a`], the sweeps' hash of an
//!   axis name): a flipped bit in a float would still decode, as a different model; with
//!   the checksum every corruption of the bytes is an error. (It is not a signature: bytes changed on purpose with the checksum
//!   recomputed get through to the checks below.)
//!
//! CBOR because it keeps every `f64` as it is — `inf` limits, the NaN of an undefined
//! objective, `-0.0` — and JSON keeps none of them; because it is self-describing (a
//! missing, unknown or mistyped field is an error naming it, as serde's JSON errors are);
//! and because it is small (a float is at most 9 bytes).
//!
//! # Bytes from elsewhere
//!
//! Unpickling runs what the bytes say, so a pickle from an untrusted source is never safe
//! (Python's own warning). What lwa4 does guarantee: bytes that are not what `to_bytes`
//! wrote — cut, altered, from another class or version — raise an `lwa4.Error`
//! (`InputError` for bytes that do not decode; the model's own class, `InertiaError`,
//! `ParameterError`, ..., for a model that decodes but is not physical), never a panic
//! and never a wrong object: a Robot is rebuilt through every check of
//! `Robot::from_parts`, a Run's series is checked for the shapes the writers index by
//! ([`check_run`]) before any array is made from it.

use lwa4_kin::{Robot, RobotState};
use lwa4_sim::record::RunInfo;
use lwa4_sim::series::{Series, Trace};
use lwa4_sim::sweep::sample::fnv1a;
use lwa4_sim::{Metrics, RunResult, Scenario};
use pyo3::prelude::*;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::{self, kin_err_in};

/// The version of the envelope and of what it holds; bytes of another version are refused.
pub const VERSION: u32 = 1;

/// The `format` of a Robot's bytes.
pub const ROBOT: &str = "lwa4.Robot";
/// The `format` of a Run's bytes.
pub const RUN: &str = "lwa4.Run";

/// What the bytes are: the class, the version and the checksum of `data`, the CBOR of the
/// value as a byte string (`ciborium::Value::Bytes`: serde would write a `Vec<u8>` as a
/// list of numbers).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Envelope {
    format: String,
    version: u32,
    checksum: u64,
    data: ciborium::Value,
}

/// `data` as the bytes of `format`.
fn encode<T: Serialize>(format: &str, data: &T) -> PyResult<Vec<u8>> {
    let failed = |e: String| error::input(format!("{format}.to_bytes: cannot encode ({e})"));
    let mut inner = Vec::new();
    ciborium::into_writer(data, &mut inner).map_err(|e| failed(e.to_string()))?;
    let (checksum, size) = (fnv1a(&inner), inner.len());
    let env = Envelope { format: format.into(), version: VERSION, checksum, data: ciborium::Value::Bytes(inner) };
    let mut out = Vec::with_capacity(size + 64);
    ciborium::into_writer(&env, &mut out).map_err(|e| failed(e.to_string()))?;
    Ok(out)
}

/// The value of bytes of `format`: the envelope checked first (class, version, checksum),
/// then the value decoded.
fn decode<T: DeserializeOwned>(format: &str, bytes: &[u8]) -> PyResult<T> {
    let bad = |why: String| error::input(format!("{format}.from_bytes: {why}"));
    let env: Envelope = ciborium::from_reader(bytes)
        .map_err(|e| bad(format!("not the bytes of an lwa4 object (to_bytes / pickle): {e}")))?;
    if env.format != format {
        return Err(bad(format!("these are the bytes of {:?}, not of {format}", env.format)));
    }
    if env.version != VERSION {
        return Err(bad(format!(
            "format version {} is not this lwa4's ({VERSION}); save it again with the lwa4 that wrote it",
            env.version
        )));
    }
    let ciborium::Value::Bytes(data) = env.data else {
        return Err(bad("the data is not a byte string".into()));
    };
    if fnv1a(&data) != env.checksum {
        return Err(bad("the checksum does not match the data: the bytes were changed or cut".into()));
    }
    ciborium::from_reader(data.as_slice()).map_err(|e| bad(format!("the {format} data is not valid: {e}")))
}

/// `(ctor, args)`: what `__reduce__` returns to pickle an object as `ctor(*args)` (a Robot
/// and a Run as `from_bytes(bytes)`, a trajectory as the call that built it).
pub(crate) fn reduce<'py>(
    ctor: Bound<'py, PyAny>,
    args: impl IntoPyObject<'py, Target = pyo3::types::PyTuple, Output = Bound<'py, pyo3::types::PyTuple>>,
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    let py = ctor.py();
    let args = args.into_pyobject(py).map_err(Into::into)?;
    pyo3::types::PyTuple::new(py, [ctor, args.into_any()])
}

/// A Robot's bytes: its [`RobotState`].
pub fn robot_bytes(robot: &Robot) -> PyResult<Vec<u8>> {
    encode(ROBOT, &robot.to_state())
}

/// The Robot of `bytes`, through every check of `Robot::from_state`.
pub fn robot_from_bytes(bytes: &[u8]) -> PyResult<Robot> {
    let state: RobotState = decode(ROBOT, bytes)?;
    Robot::from_state(&state).map_err(|e| kin_err_in(e, &format!("{ROBOT}.from_bytes: ")))
}

#[derive(Serialize)]
struct RunOut<'a> {
    scenario: String,
    series: &'a Series,
    metrics: &'a Metrics,
    info: &'a RunInfo,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RunIn {
    scenario: String,
    series: Series,
    metrics: Metrics,
    info: RunInfo,
}

/// A Run's bytes: its scenario's JSON (exact: `Scenario` pickles so), series, metrics and
/// description.
pub fn run_bytes(result: &RunResult, scenario: &Scenario) -> PyResult<Vec<u8>> {
    let scenario = scenario.to_json().map_err(error::sim_err)?;
    encode(RUN, &RunOut { scenario, series: &result.series, metrics: &result.metrics, info: &result.info })
}

/// The run of `bytes`: the scenario read as `Scenario.from_json` reads it, the series
/// checked by [`check_run`].
pub fn run_from_bytes(bytes: &[u8]) -> PyResult<(RunResult, Scenario)> {
    let r: RunIn = decode(RUN, bytes)?;
    let scenario =
        Scenario::from_json(&r.scenario).map_err(|e| error::input(format!("{RUN}.from_bytes: its scenario: {e}")))?;
    check_run(&r.series, &r.info).map_err(|why| error::input(format!("{RUN}.from_bytes: {why}")))?;
    Ok((RunResult { series: r.series, metrics: r.metrics, info: r.info }, scenario))
}

/// Checks what the arrays of `lwa4.Run` index by: the exact widths a run of `n` joints
/// records (`q`, `qd`, `tau`, `e_n`: n; `x`, `x_d`, `e`: 3; `frames`: 7(n + 1);
/// `clearance`: one column per label; `obstacles`: 3 per radius), one row per sample in
/// every signal, and one name per joint and obstacle; then everything else the writers
/// (`save_mcap`, `plot`) check ([`lwa4_sim::record::check_series`]: times, a stack's
/// levels, radii, link segments). A run the run loop recorded always passes.
pub fn check_run(s: &Series, info: &RunInfo) -> Result<(), String> {
    let n = s.q.width;
    if n == 0 {
        return Err("the series has no joint (q has width 0)".into());
    }
    let len = s.t.len();
    let traces: [(&str, &Trace, usize); 10] = [
        ("q", &s.q, n),
        ("qd", &s.qd, n),
        ("tau", &s.tau, n),
        ("e_n", &s.e_n, n),
        ("x", &s.x, 3),
        ("x_d", &s.x_d, 3),
        ("e", &s.e, 3),
        ("frames", &s.frames, 7 * (n + 1)),
        ("clearance", &s.clearance, s.clearance_labels.len()),
        ("obstacles", &s.obstacles, 3 * s.obstacle_radii.len()),
    ];
    for (name, tr, width) in traces {
        if tr.width != width {
            return Err(format!("{name} has width {}, a run of {n} joints records {width}", tr.width));
        }
        if Some(tr.data.len()) != len.checked_mul(width) {
            return Err(format!("{name} holds {} values, {len} samples of {width} are {}", tr.data.len(), len * width));
        }
    }
    for (name, v) in
        [("manipulability", &s.manipulability), ("impact_index", &s.impact_index), ("objective", &s.objective)]
    {
        if v.len() != len {
            return Err(format!("{name} has {} samples, t has {len}", v.len()));
        }
    }
    if !info.joint_names.is_empty() && info.joint_names.len() != n {
        return Err(format!("{} joint names for {n} joints", info.joint_names.len()));
    }
    if !info.obstacle_names.is_empty() && info.obstacle_names.len() != s.obstacle_radii.len() {
        return Err(format!("{} obstacle names for {} obstacles", info.obstacle_names.len(), s.obstacle_radii.len()));
    }
    lwa4_sim::record::check_series(s, info).map_err(|e| e.to_string())
}
