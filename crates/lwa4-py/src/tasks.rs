//! `lwa4.tasks`: the tasks and levels of a task stack (docs/design.md §12) as values.
//!
//! Every task class wraps one [`lwa4_ctrl::task::TaskSpec`] — the serde data a scenario's
//! `controller.tasks` holds — and [`PyLevel`] one [`lwa4_ctrl::task::LevelSpec`]. A
//! constructor puts the keywords it was given into a dict `{"type": "pose", ...}` and reads
//! it with that serde type, so the keywords *are* the file's field names, omitted ones take
//! the Rust defaults, and a value of the wrong shape is the error a scenario file gets
//! (`lwa4.ScenarioError`); then [`TaskSpec::check`] / [`LevelSpec::check`] run the checks
//! that need no robot (a bad axis string or a negative gain: `lwa4.ParameterError`; a NaN:
//! `lwa4.NonFiniteError`). Link names and joint counts are checked when a controller or a
//! run builds the stack for its robot. No check and no default lives here.
//!
//! | Python | Rust | rows |
//! |---|---|---|
//! | `Position(frame, axes, reference, kp, kv, *, offset, rpy)` | `TaskSpec::Position` | 1–3 |
//! | `Orientation(frame, reference, kp, kv, *, offset, rpy)` | `TaskSpec::Orientation` | 3 |
//! | `Pose(frame, position, orientation, kp, kv, kp_rot, kv_rot, *, offset, rpy)` | `TaskSpec::Pose` | 6 |
//! | `Posture(reference, kp, kv)` | `TaskSpec::Posture` | n |
//! | `Level(tasks, pinv, threshold, max_damping, weight)` | `LevelSpec` | the sum |
//!
//! Short forms of a reference: a `str` is its `"type"` (`"initial"`, `"reference"`), a
//! dict is the scenario data itself, anything else the `constant` variant's value (a point
//! (3,) for a position, roll-pitch-yaw (3,) for an orientation, `q` (n,) for a posture).

use lwa4_ctrl::PinvPolicy;
use lwa4_ctrl::task::{FrameSpec, LevelSpec, TaskSpec};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::conversion::{enum_name, from_py, pinv_policy, tagged_field, to_py, type_name};
use crate::error::{self, ctrl_err};

// ------------------------------------------------------------------------------ tasks

/// Base class of the tasks of ``lwa4.tasks``: a checked scenario task.
///
/// ``to_dict()`` gives its scenario data (every default filled in), ``Task.from_dict(d)``
/// makes the task of such data (as its own class), and tasks pickle through that form.
#[pyclass(module = "lwa4.tasks", name = "Task", frozen, subclass)]
#[derive(Clone)]
pub struct PyTask {
    /// The serde data.
    pub spec: TaskSpec,
}

impl PyTask {
    fn checked(spec: TaskSpec) -> PyResult<PyTask> {
        spec.check().map_err(ctrl_err)?;
        Ok(PyTask { spec })
    }
}

/// Wraps `spec` (checked) in the Python class of its kind.
pub fn task_object(py: Python<'_>, spec: TaskSpec) -> PyResult<Py<PyAny>> {
    let base = PyTask::checked(spec)?;
    let init = PyClassInitializer::from(base.clone());
    Ok(match &base.spec {
        TaskSpec::Position { .. } => Py::new(py, init.add_subclass(Position))?.into_any(),
        TaskSpec::Orientation { .. } => Py::new(py, init.add_subclass(Orientation))?.into_any(),
        TaskSpec::Pose { .. } => Py::new(py, init.add_subclass(Pose))?.into_any(),
        TaskSpec::Posture { .. } => Py::new(py, init.add_subclass(Posture))?.into_any(),
    })
}

/// The task of `kind` from the fields given (`None`: not given, the serde default), read
/// as scenario data.
fn task_from(py: Python<'_>, kind: &str, fields: &[(&str, Option<Bound<'_, PyAny>>)]) -> PyResult<PyTask> {
    let d = PyDict::new(py);
    d.set_item("type", kind)?;
    for (key, value) in fields {
        if let Some(v) = value
            && !v.is_none()
        {
            d.set_item(*key, v)?;
        }
    }
    PyTask::checked(from_py(&d, "task")?)
}

/// A reference argument in its short forms (see the module docs): None stays None, a
/// `str` is `{"type": s}`, a dict is itself, anything else `{"type": "constant", key: x}`.
fn reference<'py>(py: Python<'py>, ob: Option<&Bound<'py, PyAny>>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    let Some(ob) = ob.filter(|o| !o.is_none()) else { return Ok(None) };
    if ob.cast::<PyDict>().is_ok() {
        return Ok(Some(ob.clone()));
    }
    let d = PyDict::new(py);
    if ob.cast::<PyString>().is_ok() {
        d.set_item("type", ob)?;
    } else {
        d.set_item("type", "constant")?;
        d.set_item(key, ob)?;
    }
    Ok(Some(d.into_any()))
}

/// The `frame` argument with `offset=` / `rpy=`: a link name with either becomes
/// `{"link": name, "offset": ..., "rpy": ...}`.
fn frame<'py>(
    py: Python<'py>,
    frame: Option<&Bound<'py, PyAny>>,
    offset: Option<&Bound<'py, PyAny>>,
    rpy: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    let given = |o: Option<&Bound<'py, PyAny>>| o.filter(|o| !o.is_none()).cloned();
    let (offset, rpy) = (given(offset), given(rpy));
    let frame = given(frame);
    if offset.is_none() && rpy.is_none() {
        return Ok(frame);
    }
    let link = match &frame {
        Some(f) if f.cast::<PyString>().is_ok() => f.clone(),
        Some(f) => {
            return Err(error::input(format!(
                "frame: offset= and rpy= need a link name (frame='link_7'), got {}",
                type_name(f)
            )));
        }
        None => return Err(error::input("frame: offset= and rpy= need a link name (frame='link_7')".into())),
    };
    let d = PyDict::new(py);
    d.set_item("link", link)?;
    if let Some(o) = offset {
        d.set_item("offset", o)?;
    }
    if let Some(r) = rpy {
        d.set_item("rpy", r)?;
    }
    Ok(Some(d.into_any()))
}

#[pymethods]
impl PyTask {
    /// Its scenario name (the ``"type"`` of ``to_dict()``): ``"position"``,
    /// ``"orientation"``, ``"pose"`` or ``"posture"``.
    #[getter]
    fn kind(&self) -> String {
        enum_name(&self.spec)
    }

    /// The frame as scenario data (``"tool"``, a link name, or ``{"link", "offset",
    /// "rpy"}``); None for a posture.
    #[getter]
    fn frame<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let f: Option<&FrameSpec> = match &self.spec {
            TaskSpec::Position { frame, .. } | TaskSpec::Orientation { frame, .. } | TaskSpec::Pose { frame, .. } => {
                Some(frame)
            }
            TaskSpec::Posture { .. } => None,
        };
        f.map(|f| to_py(py, f, "frame")).transpose()
    }

    /// The task as scenario data, every default filled in
    /// (``{"type": "position", "frame": "tool", "axes": "xyz", ...}``).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.spec, "task")
    }

    /// The task of scenario data ``{"type": ..., ...}``, as the matching class.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        task_object(py, from_py(d, "task")?)
    }

    /// Pickles as ``Task.from_dict(self.to_dict())``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PyTask>().getattr("from_dict")?;
        PyTuple::new(py, [ctor, PyTuple::new(py, [self.to_dict(py)?])?.into_any()])
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyTask>().is_ok_and(|o| o.get().spec == self.spec)
    }

    fn __repr__(&self) -> String {
        spec_repr(&self.spec)
    }
}

/// `Pose({"frame": "tool", ...})`: the class name and its scenario fields.
fn spec_repr(spec: &TaskSpec) -> String {
    let class = match spec {
        TaskSpec::Position { .. } => "Position",
        TaskSpec::Orientation { .. } => "Orientation",
        TaskSpec::Pose { .. } => "Pose",
        TaskSpec::Posture { .. } => "Posture",
    };
    let mut v = serde_json::to_value(spec).unwrap_or_default();
    if let Some(m) = v.as_object_mut() {
        m.remove("type");
    }
    format!("{class}({v})")
}

/// The position of a point on any subset of the world axes (1–3 rows, m):
/// ``e = x_d − x``, ``a = ẍ_d + K_v ė + K_p e − J̇q̇`` (thesis eq. 5.9 for the tool point).
///
/// ``frame``: ``"tool"`` (default), a link name (its frame's origin), or a link with
/// ``offset`` (3,) m and ``rpy`` (3,) rad in its frame; ``axes``: any of x, y, z in order
/// (default ``"xyz"``); ``reference``: scenario trajectory data (``{"type": "path",
/// "segments": [...]}``, ...; a path or constant without ``origin`` / ``point`` starts at
/// the task's point), ``"reference"`` (the thesis's path) or a point (3,) held; default:
/// the thesis's path for the tool, the point at q0 held for a link; ``kp``, ``kv``: a
/// number or 3 values (default 100).
#[pyclass(module = "lwa4.tasks", name = "Position", extends = PyTask, frozen)]
pub struct Position;

#[pymethods]
impl Position {
    #[new]
    #[pyo3(signature = (frame=None, axes=None, reference=None, kp=None, kv=None, *, offset=None, rpy=None))]
    #[allow(clippy::too_many_arguments)]
    fn new<'py>(
        py: Python<'py>,
        frame: Option<&Bound<'py, PyAny>>,
        axes: Option<&Bound<'py, PyAny>>,
        reference: Option<&Bound<'py, PyAny>>,
        kp: Option<&Bound<'py, PyAny>>,
        kv: Option<&Bound<'py, PyAny>>,
        offset: Option<&Bound<'py, PyAny>>,
        rpy: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let fields = [
            ("frame", self::frame(py, frame, offset, rpy)?),
            ("axes", axes.cloned()),
            ("reference", self::reference(py, reference, "point")?),
            ("kp", kp.cloned()),
            ("kv", kv.cloned()),
        ];
        Ok(PyClassInitializer::from(task_from(py, "position", &fields)?).add_subclass(Position))
    }
}

/// The orientation of a frame (3 rows, rad): the quaternion error ``e_o = 2 sgn(η̃) ε̃``
/// of ``Q_d ⊗ Q⁻¹`` (``2 sin(θ/2)`` about the error axis, world axes), ``α = ω̇_d + K_v
/// (ω_d − ω) + k_p e_o`` (Siciliano et al. 2009, eq. 3.91; the convergence property is in
/// ``lwa4_ctrl::task::orientation``).
///
/// ``frame`` as for ``Position``; ``reference``: ``"initial"`` (default: the frame's
/// orientation at q0, held), world roll-pitch-yaw (3,) rad, or ``{"type": "keyframes",
/// "times": [...], "rpy": [[...], ...]}`` (slerp with quintic timing, at rest at each key) or
/// ``{"type": "samples", "times": [...], "rpy": [[...], ...]}`` (through every sample without
/// stopping: a C² spline of the rotation vector, within 342° of the first); ``kp`` a number
/// (scalar, for the convergence property), ``kv`` a number or 3 values (default 100).
#[pyclass(module = "lwa4.tasks", name = "Orientation", extends = PyTask, frozen)]
pub struct Orientation;

#[pymethods]
impl Orientation {
    #[new]
    #[pyo3(signature = (frame=None, reference=None, kp=None, kv=None, *, offset=None, rpy=None))]
    fn new<'py>(
        py: Python<'py>,
        frame: Option<&Bound<'py, PyAny>>,
        reference: Option<&Bound<'py, PyAny>>,
        kp: Option<&Bound<'py, PyAny>>,
        kv: Option<&Bound<'py, PyAny>>,
        offset: Option<&Bound<'py, PyAny>>,
        rpy: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let fields = [
            ("frame", self::frame(py, frame, offset, rpy)?),
            ("reference", self::reference(py, reference, "rpy")?),
            ("kp", kp.cloned()),
            ("kv", kv.cloned()),
        ];
        Ok(PyClassInitializer::from(task_from(py, "orientation", &fields)?).add_subclass(Orientation))
    }
}

/// Position and orientation of a frame (6 rows: x y z in m, then the orientation error in
/// rad as ``Orientation``).
///
/// ``frame`` as for ``Position`` (a tool offset: ``frame='link_7', offset=[0, 0, 0.1]``);
/// ``position`` as ``Position``'s ``reference``, ``orientation`` as ``Orientation``'s;
/// ``kp``, ``kv`` the position gains, ``kp_rot`` (a number), ``kv_rot`` the orientation
/// gains (default 100).
#[pyclass(module = "lwa4.tasks", name = "Pose", extends = PyTask, frozen)]
pub struct Pose;

#[pymethods]
impl Pose {
    #[new]
    #[pyo3(signature = (
        frame=None, position=None, orientation=None, kp=None, kv=None, kp_rot=None, kv_rot=None, *, offset=None,
        rpy=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new<'py>(
        py: Python<'py>,
        frame: Option<&Bound<'py, PyAny>>,
        position: Option<&Bound<'py, PyAny>>,
        orientation: Option<&Bound<'py, PyAny>>,
        kp: Option<&Bound<'py, PyAny>>,
        kv: Option<&Bound<'py, PyAny>>,
        kp_rot: Option<&Bound<'py, PyAny>>,
        kv_rot: Option<&Bound<'py, PyAny>>,
        offset: Option<&Bound<'py, PyAny>>,
        rpy: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let fields = [
            ("frame", self::frame(py, frame, offset, rpy)?),
            ("position", self::reference(py, position, "point")?),
            ("orientation", self::reference(py, orientation, "rpy")?),
            ("kp", kp.cloned()),
            ("kv", kv.cloned()),
            ("kp_rot", kp_rot.cloned()),
            ("kv_rot", kv_rot.cloned()),
        ];
        Ok(PyClassInitializer::from(task_from(py, "pose", &fields)?).add_subclass(Pose))
    }
}

/// Joint positions (n rows, rad): ``e = q_ref − q`` (a natural lowest level).
///
/// ``reference``: ``"initial"`` (default: q0 held), a posture ``q`` (n,), or ``{"type":
/// "keyframes", "times": [...], "postures": [[...], ...]}`` (quintic timing); ``kp``,
/// ``kv``: a number or n values (default 100).
#[pyclass(module = "lwa4.tasks", name = "Posture", extends = PyTask, frozen)]
pub struct Posture;

#[pymethods]
impl Posture {
    #[new]
    #[pyo3(signature = (reference=None, kp=None, kv=None))]
    fn new<'py>(
        py: Python<'py>,
        reference: Option<&Bound<'py, PyAny>>,
        kp: Option<&Bound<'py, PyAny>>,
        kv: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let fields = [("reference", self::reference(py, reference, "q")?), ("kp", kp.cloned()), ("kv", kv.cloned())];
        Ok(PyClassInitializer::from(task_from(py, "posture", &fields)?).add_subclass(Posture))
    }
}

// ----------------------------------------------------------------------------- levels

/// One level of a stack: its tasks (rows stacked in order), the pseudo-inverse policy of
/// its projected Jacobian and its weight in weighted mode.
///
/// ``Level(tasks, pinv=None, threshold=None, max_damping=None, weight=None)``: ``tasks`` a
/// task or a list of tasks; ``pinv`` ``"exact"`` (default), ``"damped"`` (with
/// ``threshold``, ``max_damping``) or ``"svd"`` (``threshold``) — the names of
/// ``lwa4.Controller``; ``weight`` finite and ≥ 0 (default 1).
#[pyclass(module = "lwa4.tasks", name = "Level", frozen)]
#[derive(Clone)]
pub struct PyLevel {
    /// The serde data.
    pub spec: LevelSpec,
}

impl PyLevel {
    fn checked(spec: LevelSpec) -> PyResult<PyLevel> {
        spec.check().map_err(ctrl_err)?;
        Ok(PyLevel { spec })
    }
}

/// The tasks of a `tasks` argument: one task, or an iterable of tasks.
fn task_list(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<TaskSpec>> {
    if let Ok(t) = ob.cast::<PyTask>() {
        return Ok(vec![t.get().spec.clone()]);
    }
    crate::conversion::list_of(ob, what, "tasks task", true, |t: &Bound<'_, PyTask>| t.get().spec.clone())
}

#[pymethods]
impl PyLevel {
    #[new]
    #[pyo3(signature = (tasks, pinv=None, threshold=None, max_damping=None, weight=None))]
    fn new(
        py: Python<'_>,
        tasks: &Bound<'_, PyAny>,
        pinv: Option<&str>,
        threshold: Option<f64>,
        max_damping: Option<f64>,
        weight: Option<f64>,
    ) -> PyResult<Self> {
        let tasks = task_list(tasks, "tasks")?;
        let policy = if pinv.is_some() || threshold.is_some() || max_damping.is_some() {
            let name = pinv.map_or_else(|| enum_name(&PinvPolicy::default()), str::to_string);
            pinv_policy(&name, threshold, max_damping)?
        } else {
            PinvPolicy::default()
        };
        // The long form through serde, so an omitted weight is the file format's default.
        let d = PyDict::new(py);
        d.set_item("tasks", to_py(py, &tasks, "tasks")?)?;
        d.set_item("pinv", to_py(py, &policy, "pinv")?)?;
        if let Some(w) = weight {
            d.set_item("weight", w)?;
        }
        PyLevel::checked(from_py(&d, "level")?)
    }

    /// The level of scenario data: a task (``{"type": ...}``) or ``{"tasks": [...],
    /// "pinv": ..., "weight": ...}``.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        PyLevel::checked(from_py(d, "level")?)
    }

    /// The level as scenario data (the short form, the task itself, when it is one task
    /// with the default policy and weight).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.spec, "level")
    }

    /// Its tasks, as ``lwa4.tasks`` objects.
    #[getter]
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items = self.spec.tasks.iter().map(|t| task_object(py, t.clone())).collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, items)
    }

    /// ``"exact"``, ``"damped"`` or ``"svd"``.
    #[getter]
    fn pinv(&self) -> String {
        enum_name(&self.spec.pinv)
    }

    /// The policy's threshold, None for ``"exact"``.
    #[getter]
    fn threshold(&self) -> Option<f64> {
        tagged_field(&self.spec.pinv, "threshold")
    }

    /// ``λ_max`` of ``"damped"``, else None.
    #[getter]
    fn max_damping(&self) -> Option<f64> {
        tagged_field(&self.spec.pinv, "max_damping")
    }

    /// The weight in weighted mode.
    #[getter]
    fn weight(&self) -> f64 {
        self.spec.weight
    }

    /// Pickles as ``Level.from_dict(self.to_dict())``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PyLevel>().getattr("from_dict")?;
        PyTuple::new(py, [ctor, PyTuple::new(py, [self.to_dict(py)?])?.into_any()])
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyLevel>().is_ok_and(|o| o.get().spec == self.spec)
    }

    fn __repr__(&self) -> String {
        let tasks = self.spec.tasks.iter().map(spec_repr).collect::<Vec<_>>().join(", ");
        format!(
            "Level([{tasks}], pinv={}, weight={})",
            serde_json::to_string(&self.spec.pinv).unwrap_or_default(),
            self.spec.weight
        )
    }
}

/// Reads a controller's `tasks=` argument: a list whose items are levels — a task (a level
/// of one), a `Level`, a list of tasks (a level of several) or scenario data (a dict) —
/// highest priority first. Every level checked ([`LevelSpec::check`]).
pub fn levels_arg(ob: &Bound<'_, PyAny>) -> PyResult<Vec<LevelSpec>> {
    if ob.cast::<PyTask>().is_ok() || ob.cast::<PyLevel>().is_ok() || ob.cast::<PyString>().is_ok() {
        return Err(error::input(format!(
            "tasks: expected a list of levels (lwa4.tasks tasks, Levels or lists of tasks), got one {}: write tasks=[...]",
            type_name(ob)
        )));
    }
    let items = ob.try_iter().map_err(|_| {
        error::input(format!(
            "tasks: expected a list of lwa4.tasks tasks, Levels or lists of tasks, got {}",
            type_name(ob)
        ))
    })?;
    let mut out = Vec::new();
    for (i, item) in items.enumerate() {
        let item = item?;
        let what = format!("tasks[{i}]");
        let level = if let Ok(t) = item.cast::<PyTask>() {
            LevelSpec::single(t.get().spec.clone())
        } else if let Ok(l) = item.cast::<PyLevel>() {
            l.get().spec.clone()
        } else if item.cast::<PyDict>().is_ok() {
            from_py(&item, &what)?
        } else if item.cast::<PyList>().is_ok() || item.cast::<PyTuple>().is_ok() {
            LevelSpec::new(task_list(&item, &what)?)
        } else {
            return Err(error::input(format!(
                "{what}: expected an lwa4.tasks task, a Level, a list of tasks or a dict, got {}",
                type_name(&item)
            )));
        };
        level.check().map_err(|e| error::ctrl_err_in(e, &format!("{what}: ")))?;
        out.push(level);
    }
    if out.is_empty() {
        return Err(error::parameter("tasks: give at least one level".into()));
    }
    Ok(out)
}
