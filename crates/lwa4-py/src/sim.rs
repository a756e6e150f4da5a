//! `lwa4.Scenario`, `lwa4.Run` and `lwa4.run` / `lwa4.run_many`: the closed-loop
//! simulations of `lwa4-sim` (thesis chapter 6).
//!
//! - [`PyScenario`] wraps one [`lwa4_sim::Scenario`] (plain serde data). The common knobs
//!   are attributes with checked setters (a failed setter changes nothing); everything
//!   else is reachable through `to_dict()` / `from_dict()` (the JSON form `lwa4 show`
//!   prints), `to_json()` / `from_json()`, `to_toml()` / `from_toml()`.
//! - [`run`] and [`run_many`] copy the scenarios, apply the keyword overrides (the same
//!   names as the attributes; an unknown one raises `lwa4.ScenarioError` naming it) and
//!   run with the GIL released; `run_many` spreads the runs over all cores with rayon. A
//!   run is deterministic: `run_many` gives bit for bit the series of sequential runs.
//! - [`PyRun`] holds the result: every recorded signal as a read-only numpy array (made
//!   once), the metrics as a dict, and the writers of `lwa4-sim` (`save_mcap`, `plot`,
//!   `save`), also with the GIL released.

use std::path::PathBuf;

use lwa4_sim::record::{write_mcap, write_plots};
use lwa4_sim::series::Trace;
use lwa4_sim::{ControlMode, Overrides, RunResult, SaveOptions, Scenario};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use rayon::prelude::*;

use crate::conversion::{
    any_vector, array_out, enum_from_py, enum_name, gain, gain_out, json_value, pinv_policy, scalar, tagged_field,
    to_py, vec_out,
};
use crate::error::{self, ctrl_err, sim_err, sim_err_at};
use crate::interrupt::interruptible;
use crate::objectives::{objective_arg, objective_object};
use crate::robot::PyRobot;

// --------------------------------------------------------------------------- scenario

/// One closed-loop experiment as data (``lwa4-sim``'s ``Scenario``).
///
/// ``lwa4.scenario("impact_max")`` gives a built-in one (``lwa4.scenarios()`` lists
/// them); ``Scenario(name)`` the thesis's free-motion set-up under another name. The
/// common fields are attributes (``dt``, ``duration``, ``model``, ``pinv``, ``objective``,
/// ``kp``, ...; see ``Scenario.OVERRIDES``), checked when set; the whole value is
/// ``to_dict()`` / ``from_dict()``.
///
/// >>> import lwa4
/// >>> s = lwa4.scenario("singularity")
/// >>> s.objective
/// Singularity(k=50)
/// >>> s.duration = 1.0
/// >>> lwa4.Scenario.from_json(s.to_json()) == s
/// True
#[pyclass(module = "lwa4", name = "Scenario", eq)]
#[derive(Clone, PartialEq)]
pub struct PyScenario {
    /// The scenario.
    pub inner: Scenario,
}

/// Names accepted by `Scenario.replace`, `lwa4.run` and `lwa4.run_many`: the settings of
/// [`Overrides`], in the order it applies them (the CLI's `--dt` follows the same rule).
pub const OVERRIDES: [&str; 23] = Overrides::NAMES;

fn opt_vector(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<Option<Vec<f64>>> {
    if ob.is_none() { Ok(None) } else { any_vector(ob, what).map(Some) }
}

fn string(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    ob.cast::<PyString>()
        .map(|s| s.to_string())
        .map_err(|_| error::input(format!("{what}: expected a str, got {}", type_name(ob))))
}

fn flag(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<bool> {
    ob.cast::<pyo3::types::PyBool>()
        .map(|b| b.is_true())
        .map_err(|_| error::input(format!("{what}: expected a bool, got {}", type_name(ob))))
}

fn type_name(ob: &Bound<'_, PyAny>) -> String {
    ob.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "object".into())
}

/// Reads the Python value of the override `key` into its field of `o`.
fn read(o: &mut Overrides, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
    let opt_scalar = |v: &Bound<'_, PyAny>| if v.is_none() { Ok(None) } else { scalar(v, key).map(Some) };
    match key {
        "name" => o.name = Some(string(value, key)?),
        "description" => o.description = Some(string(value, key)?),
        "dt" => o.dt = Some(scalar(value, key)?),
        "duration" => o.duration = Some(scalar(value, key)?),
        "record_interval" => o.record_interval = Some(scalar(value, key)?),
        "integrator" => o.integrator = Some(enum_from_py(value, key)?),
        "control_period" => o.control_period = Some(opt_scalar(value)?),
        "model" => o.model = Some(enum_from_py(value, key)?),
        "pinv" => o.pinv = Some(pinv_policy(&string(value, key)?, None, None)?),
        "pinv_threshold" => o.pinv_threshold = Some(opt_scalar(value)?),
        "pinv_damping" => o.pinv_damping = Some(opt_scalar(value)?),
        "kp" => o.kp = Some(gain(value, key)?),
        "kv" => o.kv = Some(gain(value, key)?),
        "kn" => o.kn = Some(gain(value, key)?),
        "objective" => o.objective = Some(objective_arg(Some(value))?),
        "q0" => o.q0 = Some(opt_vector(value, key)?),
        "qd0" => o.qd0 = Some(opt_vector(value, key)?),
        "mass_scale" => o.mass_scale = Some(scalar(value, key)?),
        "plant" => o.plant = Some(enum_from_py(value, key)?),
        "compatibility_direction" => o.compatibility_direction = Some(crate::conversion::vec3(value, key)?),
        "stage_timers" => o.stage_timers = Some(flag(value, key)?),
        "share_kinematics" => o.share_kinematics = Some(flag(value, key)?),
        "limits" => o.limits = Some(enum_from_py(value, key)?),
        other => {
            return Err(error::scenario(format!("unknown override '{other}'; known: {}", OVERRIDES.join(", "))));
        }
    }
    Ok(())
}

/// `s` with `o` applied ([`Overrides::apply`]: one fixed order, `dt` raising the record
/// interval unless it is set too) and checked; `s` itself is unchanged.
fn applied(s: &Scenario, o: &Overrides) -> PyResult<Scenario> {
    let mut out = s.clone();
    o.apply(&mut out).map_err(sim_err)?;
    check(&out)?;
    Ok(out)
}

/// Checks what can be checked without building the robot: the simulator's fields and the
/// gains' values (`lwa4_ctrl::GainsSpec::check_values`; their lengths need the robot and
/// are checked when the run starts).
fn check(s: &Scenario) -> PyResult<()> {
    s.validate().map_err(sim_err)?;
    if let Some(l) = &s.controller.limits {
        l.check_values().map_err(ctrl_err)?;
    }
    s.controller.gains.check_values().map_err(ctrl_err)
}

/// `s`, after a `DeprecationWarning` for each old spelling of the text it was read from
/// (`Scenario::deprecations`).
fn warned(py: Python<'_>, s: Scenario) -> PyResult<Scenario> {
    for note in s.deprecations() {
        error::deprecated(py, note)?;
    }
    Ok(s)
}

/// `s` with the keyword `overrides` applied and checked; `s` itself is unchanged.
fn with_overrides(s: &Scenario, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Scenario> {
    let mut o = Overrides::default();
    if let Some(kw) = overrides {
        // An unknown name first, whatever the values.
        for k in kw.keys() {
            let key: String = k.extract()?;
            if !OVERRIDES.contains(&key.as_str()) {
                return Err(error::scenario(format!("unknown override '{key}'; known: {}", OVERRIDES.join(", "))));
            }
        }
        for (k, v) in kw.iter() {
            read(&mut o, &k.extract::<String>()?, &v)?;
        }
    }
    applied(s, &o)
}

impl PyScenario {
    /// Sets one field through a checked copy (a failed setter changes nothing), by the same
    /// rule as the keyword overrides (setting `dt` alone raises the record interval).
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut o = Overrides::default();
        read(&mut o, key, value)?;
        self.inner = applied(&self.inner, &o)?;
        Ok(())
    }
}

/// A scenario from its dict form (old spellings warned about).
fn scenario_from_dict(d: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    let value = json_value(d, "scenario", 0)?;
    warned(d.py(), Scenario::from_value(value).map_err(sim_err)?)
}

/// Reads a scenario argument: a name (built-in, or a `.json`/`.toml` path), a path, a
/// `Scenario` or its dict.
fn scenario_arg(ob: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    let py = ob.py();
    if let Ok(s) = ob.cast::<PyScenario>() {
        return Ok(s.borrow().inner.clone());
    }
    if let Ok(name) = ob.cast::<PyString>() {
        return warned(py, Scenario::resolve(name.to_str()?).map_err(sim_err)?);
    }
    if ob.cast::<PyDict>().is_ok() {
        return scenario_from_dict(ob);
    }
    if let Ok(p) = ob.extract::<PathBuf>() {
        return warned(py, Scenario::load(p).map_err(sim_err)?);
    }
    Err(error::input(format!("scenario: expected a name, a path, an lwa4.Scenario or its dict, got {}", type_name(ob))))
}

#[pymethods]
impl PyScenario {
    /// The names ``run``/``replace`` accept as keyword overrides.
    #[classattr]
    #[allow(non_snake_case)]
    fn OVERRIDES() -> Vec<&'static str> {
        OVERRIDES.to_vec()
    }

    /// The thesis's free-motion set-up (every default) called ``name``.
    #[new]
    #[pyo3(signature = (name="scenario"))]
    fn new(name: &str) -> PyResult<Self> {
        let s = Scenario::new(name);
        s.validate().map_err(sim_err)?;
        Ok(PyScenario { inner: s })
    }

    /// The built-in scenario ``name`` (one of ``lwa4.scenarios()``).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        Ok(PyScenario { inner: Scenario::builtin(name).map_err(sim_err)? })
    }

    /// Reads a ``.json`` or ``.toml`` scenario file (a relative URDF path in it is taken
    /// relative to the file).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Ok(PyScenario { inner: warned(py, Scenario::load(&path).map_err(sim_err)?)? })
    }

    /// Writes the scenario to ``path``: TOML for a ``.toml`` name, JSON otherwise.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        let text = match path.extension().and_then(|e| e.to_str()) {
            Some("toml") => self.inner.to_toml(),
            _ => self.inner.to_json().map(|j| j + "\n"),
        }
        .map_err(sim_err)?;
        // Under a temporary name, then renamed: `path` is never a half-written file.
        lwa4_sim::atomic::write_file(&path, text.as_bytes()).map_err(sim_err)
    }

    /// The scenario from JSON text.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Self> {
        Ok(PyScenario { inner: warned(py, Scenario::from_json(text).map_err(sim_err)?)? })
    }

    /// Pretty JSON text (what ``lwa4 show`` prints).
    fn to_json(&self) -> PyResult<String> {
        self.inner.to_json().map_err(sim_err)
    }

    /// The scenario from TOML text.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Self> {
        Ok(PyScenario { inner: warned(py, Scenario::from_toml(text).map_err(sim_err)?)? })
    }

    /// TOML text.
    fn to_toml(&self) -> PyResult<String> {
        self.inner.to_toml().map_err(sim_err)
    }

    /// The scenario as plain data (dicts, lists, floats, strings): its JSON form.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner, "scenario")
    }

    /// The scenario of a ``to_dict()`` form (unknown keys raise ``lwa4.ScenarioError``).
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(PyScenario { inner: scenario_from_dict(d)? })
    }

    /// A copy with keyword overrides applied (names: ``Scenario.OVERRIDES``).
    #[pyo3(signature = (**overrides))]
    fn replace(&self, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(PyScenario { inner: with_overrides(&self.inner, overrides)? })
    }

    /// The same scenario with the subtask off (free self-motion), still measuring
    /// clearance against its obstacles: the baseline the thesis compares against.
    fn free_motion_baseline(&self) -> Self {
        PyScenario { inner: self.inner.free_motion_baseline() }
    }

    /// Checks the simulator's fields (raises ``lwa4.ScenarioError``).
    fn validate(&self) -> PyResult<()> {
        check(&self.inner)
    }

    /// The robot model of the scenario (the built-in LWA4 or its URDF).
    fn build_robot(&self) -> PyResult<PyRobot> {
        Ok(PyRobot::new(self.inner.robot.build().map_err(sim_err)?))
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    /// Pickles as ``Scenario.from_json(self.to_json())`` (every float exactly).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        crate::pickle::reduce(py.get_type::<PyScenario>().getattr("from_json")?, (self.to_json()?,))
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        let obj = s.controller.objective.as_ref().map_or("None".to_string(), enum_name);
        format!(
            "Scenario(name={:?}, objective={obj}, dt={}, duration={}, model='{}', pinv='{}')",
            s.name,
            s.sim.dt,
            s.sim.duration,
            enum_name(&s.controller.model),
            enum_name(&s.controller.pinv)
        )
    }

    // ------------------------------------------------------------------ attributes
    //
    // Deliberate repetition: pyo3 needs a getter and a setter per property, each with its
    // own docstring and type; every setter is one call of `PyScenario::set` (one rule).

    /// Name (the output directory and plot titles).
    #[getter]
    fn get_name(&self) -> String {
        self.inner.name.clone()
    }
    #[setter]
    fn set_name(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("name", v)
    }

    /// One line on what the experiment shows.
    #[getter]
    fn get_description(&self) -> String {
        self.inner.description.clone()
    }
    #[setter]
    fn set_description(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("description", v)
    }

    /// Integration step, s (default 1 ms; the thesis's 10 ms). Setting a longer step than
    /// the record interval raises the interval to one step (as ``lwa4 run --dt`` does).
    #[getter]
    fn get_dt(&self) -> f64 {
        self.inner.sim.dt
    }
    #[setter]
    fn set_dt(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("dt", v)
    }

    /// Simulated time, s (default 20).
    #[getter]
    fn get_duration(&self) -> f64 {
        self.inner.sim.duration
    }
    #[setter]
    fn set_duration(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("duration", v)
    }

    /// Time between recorded samples, s (default 10 ms; metrics use every step).
    #[getter]
    fn get_record_interval(&self) -> f64 {
        self.inner.sim.record_interval
    }
    #[setter]
    fn set_record_interval(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("record_interval", v)
    }

    /// ``"rk3"`` (Bogacki–Shampine, the thesis's), ``"rk4"`` or ``"bs23"`` (adaptive).
    #[getter]
    fn get_integrator(&self) -> String {
        enum_name(&self.inner.sim.integrator)
    }
    #[setter]
    fn set_integrator(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("integrator", v)
    }

    /// None: the controller runs at every integrator stage (continuous time, the
    /// thesis's); a period in s: zero-order hold (a whole number of steps).
    #[getter]
    fn get_control_period(&self) -> Option<f64> {
        match self.inner.sim.control {
            ControlMode::Zoh { period } => Some(period),
            _ => None,
        }
    }
    #[setter]
    fn set_control_period(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("control_period", v)
    }

    /// ``N_c`` of eq. 5.9: ``"gravity"`` (the thesis's) or ``"full"``.
    #[getter]
    fn get_model(&self) -> String {
        enum_name(&self.inner.controller.model)
    }
    #[setter]
    fn set_model(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("model", v)
    }

    /// ``"exact"``, ``"damped"`` or ``"svd"`` (setting one uses its default threshold and
    /// damping; then set ``pinv_threshold``, ``pinv_damping``).
    #[getter]
    fn get_pinv(&self) -> String {
        enum_name(&self.inner.controller.pinv)
    }
    #[setter]
    fn set_pinv(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("pinv", v)
    }

    /// Threshold of ``"damped"`` (ε) or ``"svd"`` (σ_c), None for ``"exact"``.
    #[getter]
    fn get_pinv_threshold(&self) -> Option<f64> {
        tagged_field(&self.inner.controller.pinv, "threshold")
    }
    #[setter]
    fn set_pinv_threshold(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("pinv_threshold", v)
    }

    /// ``λ_max`` of ``"damped"``, else None.
    #[getter]
    fn get_pinv_damping(&self) -> Option<f64> {
        tagged_field(&self.inner.controller.pinv, "max_damping")
    }
    #[setter]
    fn set_pinv_damping(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("pinv_damping", v)
    }

    /// ``K_p``: a float or a list of 3.
    #[getter]
    fn get_kp<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        gain_out(py, &self.inner.controller.gains.kp)
    }
    #[setter]
    fn set_kp(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("kp", v)
    }

    /// ``K_v``: a float or a list of 3.
    #[getter]
    fn get_kv<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        gain_out(py, &self.inner.controller.gains.kv)
    }
    #[setter]
    fn set_kv(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("kv", v)
    }

    /// ``K_N``: a float or a list of n.
    #[getter]
    fn get_kn<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        gain_out(py, &self.inner.controller.gains.kn)
    }
    #[setter]
    fn set_kn(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("kn", v)
    }

    /// The subtask objective (an ``lwa4.objectives`` object; None: free self-motion).
    #[getter]
    fn get_objective(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        self.inner.controller.objective.clone().map(|s| objective_object(py, s)).transpose()
    }
    #[setter]
    fn set_objective(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("objective", v)
    }

    /// Start configuration (n,), rad; None: the thesis's q0 for the LWA4.
    #[getter]
    fn get_q0<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray1<f64>>> {
        self.inner.q0.as_ref().map(|q| vec_out(py, q))
    }
    #[setter]
    fn set_q0(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("q0", v)
    }

    /// Start velocities (n,), rad/s; None: at rest.
    #[getter]
    fn get_qd0<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray1<f64>>> {
        self.inner.qd0.as_ref().map(|q| vec_out(py, q))
    }
    #[setter]
    fn set_qd0(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("qd0", v)
    }

    /// The plant's masses and inertias are the controller's times this (default 1).
    #[getter]
    fn get_mass_scale(&self) -> f64 {
        self.inner.plant.mass_scale
    }
    #[setter]
    fn set_mass_scale(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("mass_scale", v)
    }

    /// The physics that simulates the arm (``plant.engine``): ``"lwa4"`` (the default,
    /// eq. 5.8 by lwa4's own dynamics) or ``"rapier"`` (the arm as a rapier3d multibody,
    /// stepped at ``dt`` with the controller held over each step).
    #[getter]
    fn get_plant(&self) -> String {
        enum_name(&self.inner.plant.engine)
    }
    #[setter]
    fn set_plant(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("plant", v)
    }

    /// Direction ``u`` of the recorded ``uᵀ J Jᵀ u`` (3,).
    #[getter]
    fn get_compatibility_direction<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_out(py, self.inner.controller.compatibility_direction.as_slice())
    }
    #[setter]
    fn set_compatibility_direction(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("compatibility_direction", v)
    }

    /// Time the named stages of every step (reported in ``metrics["stage_times_s"]``).
    #[getter]
    fn get_stage_timers(&self) -> bool {
        self.inner.sim.stage_timers
    }
    #[setter]
    fn set_stage_timers(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("stage_timers", v)
    }

    /// Let the plant reuse the controller's forward kinematics at the same ``q`` (bitwise
    /// the same numbers; default on).
    #[getter]
    fn get_share_kinematics(&self) -> bool {
        self.inner.sim.share_kinematics
    }
    #[setter]
    fn set_share_kinematics(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("share_kinematics", v)
    }

    /// Joint limits (``controller.limits.mode``): ``"measure"`` (the default: violations are
    /// counted, the controller is the thesis's) or ``"enforce"`` (the controller keeps q̈
    /// inside the position, velocity and acceleration limits and τ inside the effort
    /// limits; docs/design.md §13).
    #[getter]
    fn get_limits(&self) -> String {
        enum_name(&self.inner.controller.limits.as_ref().map_or(lwa4_ctrl::LimitsMode::Measure, |l| l.mode))
    }
    #[setter]
    fn set_limits(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set("limits", v)
    }
}

// -------------------------------------------------------------------------------- run

/// The result of one run: the recorded series (read-only numpy arrays, one row per
/// sample every ``record_interval``), the metrics and the scenario that ran.
///
/// Arrays: ``t`` (N,); ``q``, ``qd``, ``tau``, ``e_n`` (N, n); ``x``, ``x_d``, ``e``
/// (N, 3); ``manipulability``, ``impact_index``, ``objective`` (N,); ``clearance``
/// (N, pairs) with ``clearance_labels``; ``frames`` (N, n + 1, 7) of world link frames
/// (``x y z qx qy qz qw``, base first); ``obstacles`` (N, k, 3) of obstacle centres.
#[pyclass(module = "lwa4", name = "Run", frozen)]
pub struct PyRun {
    result: RunResult,
    scenario: Scenario,
    arrays: Py<PyDict>,
}

fn trace_array<'py>(py: Python<'py>, tr: &Trace, n: usize, inner: Option<usize>) -> PyResult<Bound<'py, PyAny>> {
    let shape = match inner {
        Some(k) => vec![n, tr.width / k.max(1), k],
        None => vec![n, tr.width],
    };
    let mut data = tr.data.clone();
    data.resize(shape.iter().product(), f64::NAN);
    Ok(array_out(py, &shape, data)?.into_any())
}

fn read_only<'py>(a: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let kw = PyDict::new(a.py());
    kw.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kw))?;
    Ok(a)
}

impl PyRun {
    fn new(py: Python<'_>, result: RunResult, scenario: Scenario) -> PyResult<PyRun> {
        let s = &result.series;
        let n = s.len();
        let d = PyDict::new(py);
        let put = |k: &str, a: Bound<'_, PyAny>| d.set_item(k, read_only(a)?);
        put("t", vec_out(py, &s.t).into_any())?;
        put("q", trace_array(py, &s.q, n, None)?)?;
        put("qd", trace_array(py, &s.qd, n, None)?)?;
        put("tau", trace_array(py, &s.tau, n, None)?)?;
        put("x", trace_array(py, &s.x, n, None)?)?;
        put("x_d", trace_array(py, &s.x_d, n, None)?)?;
        put("e", trace_array(py, &s.e, n, None)?)?;
        put("e_n", trace_array(py, &s.e_n, n, None)?)?;
        put("manipulability", vec_out(py, &s.manipulability).into_any())?;
        put("impact_index", vec_out(py, &s.impact_index).into_any())?;
        put("objective", vec_out(py, &s.objective).into_any())?;
        put("clearance", trace_array(py, &s.clearance, n, None)?)?;
        put("frames", trace_array(py, &s.frames, n, Some(7))?)?;
        put("obstacles", trace_array(py, &s.obstacles, n, Some(3))?)?;
        put("obstacle_radii", vec_out(py, &s.obstacle_radii).into_any())?;
        Ok(PyRun { result, scenario, arrays: d.unbind() })
    }

    fn array<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.arrays.bind(py).get_item(key)?.ok_or_else(|| error::input(format!("internal: no array {key}")))
    }
}

fn pathlib<'py>(py: Python<'py>, p: &std::path::Path) -> PyResult<Bound<'py, PyAny>> {
    py.import("pathlib")?.getattr("Path")?.call1((p.display().to_string(),))
}

#[pymethods]
impl PyRun {
    // Deliberate repetition: pyo3 needs one getter per array property (each its docstring);
    // every one is a call of `PyRun::array`.

    /// Sample times (N,), s.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "t")
    }
    /// Joint positions (N, n), rad.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "q")
    }
    /// Joint velocities (N, n), rad/s.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "qd")
    }
    /// Applied torques (N, n), N·m.
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "tau")
    }
    /// Tool positions (N, 3), m.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "x")
    }
    /// Desired tool positions (N, 3), m.
    #[getter]
    fn x_d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "x_d")
    }
    /// Tracking error ``e = x_d − x`` (N, 3), m.
    #[getter]
    fn e<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "e")
    }
    /// Subtask error ``ė_N`` (eq. 5.13) (N, n), rad/s.
    #[getter]
    fn e_n<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "e_n")
    }
    /// Manipulability ``√det(J Jᵀ)`` (N,).
    #[getter]
    fn manipulability<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "manipulability")
    }
    /// ``uᵀ J Jᵀ u`` along the scenario's direction (N,), m².
    #[getter]
    fn impact_index<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "impact_index")
    }
    /// Objective value ``f`` (N,) (NaN where undefined).
    #[getter]
    fn objective<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "objective")
    }
    /// Signed link–obstacle clearances (N, pairs), m.
    #[getter]
    fn clearance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "clearance")
    }
    /// World link frames (N, n + 1, 7): ``x y z qx qy qz qw``, base first.
    #[getter]
    fn frames<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "frames")
    }
    /// Obstacle centres (N, k, 3), m.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "obstacles")
    }
    /// Obstacle radii (k,), m.
    #[getter]
    fn obstacle_radii<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "obstacle_radii")
    }
    /// ``"<segment>/<obstacle>"`` of every clearance column.
    #[getter]
    fn clearance_labels(&self) -> Vec<String> {
        self.result.series.clearance_labels.clone()
    }
    /// Joint names.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.result.info.joint_names.clone()
    }
    /// A task stack's levels, highest priority first (empty for the thesis's controller):
    /// one dict per level with ``label``, ``parts`` (each ``label``, ``unit``, ``start``,
    /// ``len``: the rows of one task, or half a pose), ``e`` (N, rows) the task error (m
    /// for position rows, rad for orientation ``2 sin(θ/2)`` and joint rows), ``rank``,
    /// ``sigma_min`` (N,) of the projected Jacobian and ``residual`` (N,)
    /// ``‖J_k q̈ − a_k‖``.
    #[getter]
    fn levels<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let s = &self.result.series;
        let n = s.len();
        s.levels
            .iter()
            .map(|l| {
                let d = PyDict::new(py);
                d.set_item("label", &l.label)?;
                d.set_item("parts", crate::conversion::to_py(py, &l.parts, "parts")?)?;
                d.set_item("e", read_only(trace_array(py, &l.e, n, None)?)?)?;
                d.set_item("rank", read_only(vec_out(py, &l.rank).into_any())?)?;
                d.set_item("sigma_min", read_only(vec_out(py, &l.sigma_min).into_any())?)?;
                d.set_item("residual", read_only(vec_out(py, &l.residual).into_any())?)?;
                Ok(d)
            })
            .collect()
    }
    /// A task stack's orientation and pose task frames: one dict per task with ``label``,
    /// ``reference`` and ``actual`` (N, 7) world poses ``x y z qx qy qz qw``.
    #[getter]
    fn task_frames<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let s = &self.result.series;
        let n = s.len();
        s.task_frames
            .iter()
            .map(|f| {
                let d = PyDict::new(py);
                d.set_item("label", &f.label)?;
                d.set_item("reference", read_only(trace_array(py, &f.reference, n, None)?)?)?;
                d.set_item("actual", read_only(trace_array(py, &f.actual, n, None)?)?)?;
                Ok(d)
            })
            .collect()
    }
    /// Number of samples N.
    fn __len__(&self) -> usize {
        self.result.series.len()
    }

    /// The metrics (``metrics.json``: errors, speeds, torques, manipulability, clearance,
    /// limit violations, wall time, ...), computed at every integration step; a new dict
    /// on every access.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.result.metrics, "metrics")
    }

    /// The metrics as the table ``lwa4 run`` prints.
    fn metrics_table(&self) -> String {
        self.result.metrics.table()
    }

    /// A copy of the scenario that ran (overrides applied).
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario { inner: self.scenario.clone() }
    }

    /// What the outputs know about the run (names, link segments, labels) as a dict.
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.result.info, "info")
    }

    /// Writes the Foxglove MCAP recording to ``path`` and returns the messages per topic
    /// (``tf``, ``scene``, ``path``, ``trace``, ``signals``). Releases the GIL.
    fn save_mcap<'py>(&self, py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.result;
        let summary = py.detach(|| write_mcap(&r.series, &r.info, &path)).map_err(sim_err)?;
        let d = PyDict::new(py);
        d.set_item("tf", summary.tf)?;
        d.set_item("scene", summary.scene)?;
        d.set_item("path", summary.path)?;
        d.set_item("trace", summary.trace)?;
        d.set_item("signals", summary.signals)?;
        Ok(d)
    }

    /// Writes the thesis-style PNG plots into ``dir`` (created if needed) and returns
    /// their paths. Releases the GIL.
    fn plot<'py>(&self, py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyList>> {
        let r = &self.result;
        let files = py
            .detach(|| {
                std::fs::create_dir_all(&dir)
                    .map_err(|e| lwa4_sim::SimError::Io { path: dir.display().to_string(), reason: e.to_string() })?;
                write_plots(&r.series, &r.info, &dir)
            })
            .map_err(sim_err)?;
        let list = PyList::empty(py);
        for f in files {
            list.append(pathlib(py, &f)?)?;
        }
        Ok(list)
    }

    /// Writes ``metrics.json``, ``scenario.json``, ``run.mcap`` (unless ``mcap=False``)
    /// and the plots (unless ``plots=False``) into ``dir``; returns a dict of the paths
    /// (``dir``, ``metrics``, ``scenario``, ``mcap`` or None, ``plots``).
    #[pyo3(signature = (dir, mcap=true, plots=true))]
    fn save<'py>(&self, py: Python<'py>, dir: PathBuf, mcap: bool, plots: bool) -> PyResult<Bound<'py, PyDict>> {
        let (r, s) = (&self.result, &self.scenario);
        let saved = interruptible(py, |stop| lwa4_sim::save_until(r, s, &dir, &SaveOptions { mcap, plots }, stop))?
            .map_err(sim_err)?;
        let d = PyDict::new(py);
        d.set_item("dir", pathlib(py, &saved.dir)?)?;
        d.set_item("metrics", pathlib(py, &saved.metrics)?)?;
        d.set_item("scenario", pathlib(py, &saved.scenario)?)?;
        d.set_item("mcap", saved.mcap.as_ref().map(|(p, _)| pathlib(py, p)).transpose()?)?;
        let list = PyList::empty(py);
        for f in &saved.plots {
            list.append(pathlib(py, f)?)?;
        }
        d.set_item("plots", list)?;
        Ok(d)
    }

    /// The run's exact bytes: its scenario, every recorded series (NaN and ``inf`` as
    /// they are), the metrics and the description the writers read. ``Run.from_bytes``
    /// gives the same run back (arrays, metrics, ``save_mcap``, ``plot``); a Run pickles so.
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        Ok(pyo3::types::PyBytes::new(py, &crate::pickle::run_bytes(&self.result, &self.scenario)?))
    }

    /// The run of ``to_bytes``'s bytes, bit for bit. Bytes that are not a Run's (cut,
    /// altered, another class or format version, a series whose shapes do not fit
    /// together) raise ``lwa4.InputError``.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let (result, scenario) = crate::pickle::run_from_bytes(data)?;
        PyRun::new(py, result, scenario)
    }

    /// Pickles as ``Run.from_bytes(self.to_bytes())`` (exact).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        crate::pickle::reduce(py.get_type::<PyRun>().getattr("from_bytes")?, (self.to_bytes(py)?,))
    }

    fn __repr__(&self) -> String {
        let m = &self.result.metrics;
        format!(
            "Run(scenario={:?}, samples={}, max_abs_error_m={:.3e}, wall_time_s={:.3})",
            self.scenario.name,
            self.result.series.len(),
            m.max_abs_error_m.norm,
            m.wall_time_s
        )
    }
}

// --------------------------------------------------------------------------- functions

/// Names of the built-in scenarios: the thesis's (docs/design.md §6, in its order), then
/// the task-stack experiments (docs/design.md §12).
#[pyfunction]
pub fn scenarios() -> Vec<&'static str> {
    lwa4_sim::BUILTIN.iter().chain(&lwa4_sim::STACK_SCENARIOS).copied().collect()
}

/// The scenario ``name``: a built-in one (``lwa4.scenarios()``) or a ``.json``/``.toml``
/// file.
#[pyfunction]
pub fn scenario(name: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
    Ok(PyScenario { inner: scenario_arg(name)? })
}

/// Runs a scenario (a name, a file, an ``lwa4.Scenario`` or its dict) to its end with the
/// keyword overrides applied (``Scenario.OVERRIDES``: ``dt``, ``duration``, ``model``,
/// ``integrator``, ``pinv``, ``record_interval``, ``control_period``, ``objective``,
/// ``plant`` (``"rapier"``: the arm as a rapier3d multibody, docs/plants.md), ...;
/// an unknown name raises ``lwa4.ScenarioError``), in one fixed order and by the CLI's
/// rule: ``dt`` alone raises the record interval to one step, ``dt`` with
/// ``record_interval`` takes both as given. Releases the GIL while it runs.
///
/// >>> import lwa4
/// >>> r = lwa4.run("impact_max", duration=0.5)
/// >>> r.q.shape, r.metrics.get("max_abs_error_m").get("norm") < 1e-3
/// ((51, 7), True)
#[pyfunction]
#[pyo3(signature = (scenario, **overrides))]
pub fn run(py: Python<'_>, scenario: &Bound<'_, PyAny>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<PyRun> {
    let s = with_overrides(&scenario_arg(scenario)?, overrides)?;
    // Ctrl-C raises KeyboardInterrupt within 50 ms (interrupt.rs).
    let result = interruptible(py, |stop| lwa4_sim::run_until(&s, &mut |_| {}, stop))?.map_err(sim_err)?;
    PyRun::new(py, result, s)
}

/// Runs several scenarios in parallel (rayon, all cores; ``RAYON_NUM_THREADS``
/// overrides) with the GIL released, each with the same keyword overrides; returns the
/// runs in order. Every run is deterministic: the series equal sequential ``run`` calls
/// bit for bit.
///
/// Errors name the item: an item that is not a valid scenario raises before anything
/// runs, its error's class with the message prefixed ``item {i}: ``. When items fail while
/// running, every other run still finishes, and the first failed item's error is raised
/// (its class, message prefixed ``item {i}: ``) carrying what was done: ``e.results``, the
/// list of runs in order with ``None`` for each failed item, and ``e.errors``, a dict
/// from each failed item's index to its error.
///
/// >>> import lwa4
/// >>> bad = lwa4.scenario("free_motion").replace(q0=[0.0] * 7)  # straight arm: exact J⁺ undefined
/// >>> try:
/// ...     lwa4.run_many(["free_motion", bad], duration=0.1)
/// ... except lwa4.SingularError as e:
/// ...     [r is None for r in e.results], list(e.errors)
/// ([False, True], [1])
#[pyfunction]
#[pyo3(signature = (scenarios, **overrides))]
pub fn run_many(
    py: Python<'_>,
    scenarios: &Bound<'_, PyAny>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<Py<PyRun>>> {
    let mut list = Vec::new();
    let items = scenarios.try_iter().map_err(|_| {
        error::input("scenarios: expected a list of names, paths, lwa4.Scenario objects or dicts".into())
    })?;
    for (i, item) in items.enumerate() {
        let s = item.and_then(|item| with_overrides(&scenario_arg(&item)?, overrides));
        list.push(s.map_err(|e| error::at_item(py, e, i))?);
    }
    let results: Vec<_> =
        interruptible(py, |stop| list.par_iter().map(|s| lwa4_sim::run_until(s, &mut |_| {}, stop)).collect())?;
    let mut out = Vec::with_capacity(results.len());
    let mut errors: Vec<(usize, PyErr)> = Vec::new();
    for (i, (r, s)) in results.into_iter().zip(list).enumerate() {
        match r {
            Ok(run) => out.push(Some(Py::new(py, PyRun::new(py, run, s)?)?)),
            Err(e) => {
                errors.push((i, sim_err_at(e, i)));
                out.push(None);
            }
        }
    }
    let Some((_, first)) = errors.first() else {
        return Ok(out.into_iter().flatten().collect());
    };
    let first = first.clone_ref(py);
    let by_index = PyDict::new(py);
    for (i, e) in errors {
        by_index.set_item(i, e.into_value(py))?;
    }
    let value = first.value(py);
    value.setattr("results", PyList::new(py, out)?)?;
    value.setattr("errors", by_index)?;
    Err(first)
}
