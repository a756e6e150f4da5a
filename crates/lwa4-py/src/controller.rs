//! `lwa4.Controller` and the trajectories it tracks.
//!
//! - The trajectory classes wrap an `Arc<dyn lwa4_ctrl::Trajectory>`:
//!   `ReferenceTrajectory` (docs/design.md §5, from the tool point at `q0`), `PathTrajectory`
//!   (lines, arcs and holds with quintic timing, built from `PathSegment`s),
//!   `ConstantTarget` and `SampledTrajectory` (a clamped cubic spline through samples).
//!   All derive from `lwa4.Trajectory`, whose `sample(t)` returns `(x_d, ẋ_d, ẍ_d)`.
//! - `Controller` wraps one [`lwa4_ctrl::Controller`]: thesis eq. 5.9 with the subtask of
//!   eq. 5.14. `step(t, q, qd)` returns the torque and a dict with every field of
//!   [`lwa4_ctrl::StepOutput`]; `torque(t, q, qd)` only the torque (cheaper);
//!   `torque_batch` takes `(N,)`, `(N, n)`, `(N, n)` arrays, releases the GIL and uses all
//!   cores.
//!
//! # Threads
//!
//! As `lwa4.Robot` (see [`crate::robot`]): the class is `frozen`; the working controller
//! sits behind a `Mutex` that is only `try_lock`ed; a thread that finds it taken steps a
//! fresh clone of the pristine `template` instead of waiting. A step depends only on its
//! inputs (the controller keeps no history between steps), so every path gives the same
//! numbers. Batch calls clone the template once per rayon task.

use std::sync::{Arc, Mutex, MutexGuard, TryLockError};

use lwa4_ctrl::{
    ConstantTarget, Controller, ControllerSpec, CtrlError, LimitsMode, LimitsSpec, Path, PathSegment,
    ReferenceTrajectory, SampledTrajectory, SceneSpec, Setpoint, StackOutput, StepOutput, TaskController, Trajectory,
};
use lwa4_kin::math::Vec3;
use numpy::{PyArray1, PyArrayDyn};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::batch;
use crate::conversion::{
    any_vector, array_out, class_arg, enum_arg, enum_name, finite_out, gain, gain_out, list_of, pinv_policy, points,
    rows_all, tagged_field, vec_out, vec3, vector,
};
use crate::error::{self, ctrl_err, ctrl_err_at};
use crate::objectives::{PySphere, objective_arg, objective_object};
use crate::robot::PyRobot;
use crate::tasks::levels_arg;

type Vector1<'py> = Bound<'py, PyArray1<f64>>;
type Array<'py> = Bound<'py, PyArrayDyn<f64>>;

// ---------------------------------------------------------------------- trajectories

/// Base class of the desired tool trajectories ``x_d(t)`` with analytic ``ẋ_d``, ``ẍ_d``
/// (world frame, m, m/s, m/s²). Before its start and after its end a trajectory holds its
/// end points at rest.
#[pyclass(module = "lwa4", name = "Trajectory", frozen, subclass)]
pub struct PyTrajectory {
    /// The Rust trajectory, shared with the controllers built on it.
    pub inner: Arc<dyn Trajectory>,
}

fn setpoint<'py>(py: Python<'py>, sp: &Setpoint) -> PyResult<(Vector1<'py>, Vector1<'py>, Vector1<'py>)> {
    finite_setpoint(sp)?;
    Ok((vec_out(py, sp.x.as_slice()), vec_out(py, sp.x_dot.as_slice()), vec_out(py, sp.x_ddot.as_slice())))
}

/// A setpoint handed to Python is finite (`lwa4.NonFiniteError` naming the part otherwise).
fn finite_setpoint(sp: &Setpoint) -> PyResult<()> {
    finite_out("x_d", sp.x.as_slice())?;
    finite_out("x_d_dot", sp.x_dot.as_slice())?;
    finite_out("x_d_ddot", sp.x_ddot.as_slice())
}

#[pymethods]
impl PyTrajectory {
    /// ``(x_d, ẋ_d, ẍ_d)`` at time ``t`` (each (3,)).
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<(Vector1<'py>, Vector1<'py>, Vector1<'py>)> {
        if !t.is_finite() {
            return Err(error::non_finite(format!("t is not finite ({t})")));
        }
        setpoint(py, &self.inner.sample(t))
    }

    /// ``(x_d, ẋ_d, ẍ_d)`` at every time of ``t`` (N,): three (N, 3) arrays.
    fn sample_many<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<(Array<'py>, Array<'py>, Array<'py>)> {
        let ts = any_vector(t, "t")?;
        if let Some(i) = ts.iter().position(|x| !x.is_finite()) {
            return Err(error::non_finite(format!("t[{i}] is not finite ({})", ts[i])));
        }
        let (mut x, mut v, mut a) = (Vec::with_capacity(3 * ts.len()), Vec::new(), Vec::new());
        for &ti in &ts {
            let sp = self.inner.sample(ti);
            finite_setpoint(&sp)?;
            x.extend_from_slice(sp.x.as_slice());
            v.extend_from_slice(sp.x_dot.as_slice());
            a.extend_from_slice(sp.x_ddot.as_slice());
        }
        let n = ts.len();
        Ok((array_out(py, &[n, 3], x)?, array_out(py, &[n, 3], v)?, array_out(py, &[n, 3], a)?))
    }

    /// First time at which the trajectory moves, s.
    #[getter]
    fn start_time(&self) -> f64 {
        self.inner.start_time()
    }

    /// Time after which it holds still, s (may be ``inf``).
    #[getter]
    fn end_time(&self) -> f64 {
        self.inner.end_time()
    }
}

fn trajectory(t: impl Trajectory + 'static) -> PyTrajectory {
    PyTrajectory { inner: Arc::new(t) }
}

fn xyz(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The reference path of the thesis experiments (docs/design.md §5; thesis Fig. 6.3), starting at
/// the tool point of ``robot`` at ``q0`` (default: ``lwa4.LWA4_Q0``): 20 s of lines and a
/// half circle, quintic timing, at rest at every corner. ``ReferenceTrajectory.at(p0)``
/// starts it at a given point.
#[pyclass(module = "lwa4", name = "ReferenceTrajectory", extends = PyTrajectory, frozen)]
pub struct PyReferenceTrajectory {
    p0: Vec3,
}

#[pymethods]
impl PyReferenceTrajectory {
    #[new]
    #[pyo3(signature = (robot, q0=None))]
    fn new(robot: &Bound<'_, PyAny>, q0: Option<&Bound<'_, PyAny>>) -> PyResult<PyClassInitializer<Self>> {
        let model = class_arg::<PyRobot>(robot, "robot", "Robot")?.model();
        let q0 = match q0 {
            Some(q) => vector(q, "q0", model.dof())?.as_slice().to_vec(),
            None if model.dof() == lwa4_kin::LWA4_Q0.len() => lwa4_kin::LWA4_Q0.to_vec(),
            None => return Err(error::dimension(format!("q0: required for a robot with {} joints", model.dof()))),
        };
        let r = ReferenceTrajectory::from_robot(&model, &q0).map_err(ctrl_err)?;
        let p0 = r.start_point();
        Ok(PyClassInitializer::from(trajectory(r)).add_subclass(PyReferenceTrajectory { p0 }))
    }

    /// The reference path starting at the world point ``p0`` (3,).
    #[staticmethod]
    fn at(py: Python<'_>, p0: &Bound<'_, PyAny>) -> PyResult<Py<PyReferenceTrajectory>> {
        let p0 = vec3(p0, "p0")?;
        let r = ReferenceTrajectory::new(p0).map_err(ctrl_err)?;
        Py::new(py, PyClassInitializer::from(trajectory(r)).add_subclass(PyReferenceTrajectory { p0 }))
    }

    /// The start (and end) point ``p0`` (3,).
    #[getter]
    fn start_point<'py>(&self, py: Python<'py>) -> Vector1<'py> {
        vec_out(py, self.p0.as_slice())
    }

    /// Times of the corners, s: ``[0, 4, 8, 14, 17, 20]``.
    #[getter]
    fn corner_times(&self) -> Vec<f64> {
        lwa4_ctrl::trajectory::REFERENCE_CORNERS.to_vec()
    }

    /// Pickles as ``ReferenceTrajectory.at(start_point)`` (the path is a function of it).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        crate::pickle::reduce(py.get_type::<Self>().getattr("at")?, (xyz(&self.p0),))
    }
}

/// One segment of a ``PathTrajectory``: ``PathSegment.line(to, duration)``,
/// ``PathSegment.arc(center, axis, angle, duration)`` or ``PathSegment.hold(duration)``
/// (world points, m; angles rad; durations s > 0).
#[pyclass(module = "lwa4", name = "PathSegment", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyPathSegment {
    seg: PathSegment,
}

#[pymethods]
impl PyPathSegment {
    /// A straight line from the current point to ``to`` (3,).
    #[staticmethod]
    fn line(to: &Bound<'_, PyAny>, duration: f64) -> PyResult<Self> {
        Ok(PyPathSegment { seg: PathSegment::Line { to: vec3(to, "to")?, duration } })
    }

    /// The current point turned by ``angle`` about the line through ``center`` (3,) along
    /// ``axis`` (3,) (right-hand rule).
    #[staticmethod]
    fn arc(center: &Bound<'_, PyAny>, axis: &Bound<'_, PyAny>, angle: f64, duration: f64) -> PyResult<Self> {
        Ok(PyPathSegment {
            seg: PathSegment::Arc { center: vec3(center, "center")?, axis: vec3(axis, "axis")?, angle, duration },
        })
    }

    /// Stay at the current point.
    #[staticmethod]
    fn hold(duration: f64) -> Self {
        PyPathSegment { seg: PathSegment::Hold { duration } }
    }

    /// ``"line"``, ``"arc"`` or ``"hold"``.
    #[getter]
    fn kind(&self) -> String {
        enum_name(&self.seg)
    }

    /// Duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.seg.duration()
    }

    fn __repr__(&self) -> String {
        match self.seg {
            PathSegment::Line { to, duration } => {
                format!("PathSegment.line([{}, {}, {}], {duration})", to.x, to.y, to.z)
            }
            PathSegment::Arc { center: c, axis: a, angle, duration } => format!(
                "PathSegment.arc([{}, {}, {}], [{}, {}, {}], {angle}, {duration})",
                c.x, c.y, c.z, a.x, a.y, a.z
            ),
            PathSegment::Hold { duration } => format!("PathSegment.hold({duration})"),
        }
    }

    /// Pickles as the ``line``/``arc``/``hold`` call that made it.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let ty = py.get_type::<Self>();
        match self.seg {
            PathSegment::Line { to, duration } => crate::pickle::reduce(ty.getattr("line")?, (xyz(&to), duration)),
            PathSegment::Arc { center, axis, angle, duration } => {
                crate::pickle::reduce(ty.getattr("arc")?, (xyz(&center), xyz(&axis), angle, duration))
            }
            PathSegment::Hold { duration } => crate::pickle::reduce(ty.getattr("hold")?, (duration,)),
        }
    }
}

/// A piecewise path from ``start`` (3,) at time ``t0``: ``segments`` is a list of
/// ``PathSegment``, each timed by the quintic ``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`` (at rest at
/// every corner).
#[pyclass(module = "lwa4", name = "PathTrajectory", extends = PyTrajectory, frozen)]
pub struct PyPathTrajectory {
    path: Path,
    /// The constructor's arguments, for pickling.
    t0: f64,
    segments: Vec<PathSegment>,
}

#[pymethods]
impl PyPathTrajectory {
    #[new]
    #[pyo3(signature = (start, segments, t0=0.0))]
    fn new(start: &Bound<'_, PyAny>, segments: &Bound<'_, PyAny>, t0: f64) -> PyResult<PyClassInitializer<Self>> {
        let start = vec3(start, "start")?;
        let segs = list_of(segments, "segments", "PathSegment", false, |s: &Bound<'_, PyPathSegment>| s.get().seg)?;
        let path = Path::new(start, t0, &segs).map_err(ctrl_err)?;
        Ok(PyClassInitializer::from(trajectory(path.clone())).add_subclass(PyPathTrajectory {
            path,
            t0,
            segments: segs,
        }))
    }

    /// First point (3,).
    #[getter]
    fn start_point<'py>(&self, py: Python<'py>) -> Vector1<'py> {
        vec_out(py, self.path.start_point().as_slice())
    }

    /// Last point (3,).
    #[getter]
    fn end_point<'py>(&self, py: Python<'py>) -> Vector1<'py> {
        vec_out(py, self.path.end_point().as_slice())
    }

    /// ``t0`` and the end time of every segment, s.
    #[getter]
    fn corner_times(&self) -> Vec<f64> {
        self.path.corner_times()
    }

    /// Pickles as ``PathTrajectory(start, segments, t0)``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let segments = self.segments.iter().map(|&seg| PyPathSegment { seg }).collect::<Vec<_>>();
        crate::pickle::reduce(py.get_type::<Self>().into_any(), (xyz(&self.path.start_point()), segments, self.t0))
    }
}

/// Regulation to a fixed point ``x`` (3,): ``x_d = x``, ``ẋ_d = ẍ_d = 0``.
#[pyclass(module = "lwa4", name = "ConstantTarget", extends = PyTrajectory, frozen)]
pub struct PyConstantTarget {
    x: Vec3,
}

#[pymethods]
impl PyConstantTarget {
    #[new]
    fn new(x: &Bound<'_, PyAny>) -> PyResult<PyClassInitializer<Self>> {
        let x = vec3(x, "x")?;
        let c = ConstantTarget::new(x).map_err(ctrl_err)?;
        Ok(PyClassInitializer::from(trajectory(c)).add_subclass(PyConstantTarget { x }))
    }

    /// The target (3,).
    #[getter]
    fn point<'py>(&self, py: Python<'py>) -> Vector1<'py> {
        vec_out(py, self.x.as_slice())
    }

    /// Pickles as ``ConstantTarget(point)``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        crate::pickle::reduce(py.get_type::<Self>().into_any(), (xyz(&self.x),))
    }
}

/// Through user samples: points ``x`` (N, 3) at strictly increasing times ``t`` (N,),
/// N ≥ 2, by a clamped cubic spline (C² inside, zero end velocities).
#[pyclass(module = "lwa4", name = "SampledTrajectory", extends = PyTrajectory, frozen)]
pub struct PySampledTrajectory {
    /// The samples, for pickling.
    times: Vec<f64>,
    points: Vec<Vec3>,
}

#[pymethods]
impl PySampledTrajectory {
    #[new]
    fn new(t: &Bound<'_, PyAny>, x: &Bound<'_, PyAny>) -> PyResult<PyClassInitializer<Self>> {
        let times = any_vector(t, "t")?;
        let pts = points(x, "x")?;
        let s = SampledTrajectory::new(&times, &pts).map_err(ctrl_err)?;
        Ok(PyClassInitializer::from(trajectory(s)).add_subclass(PySampledTrajectory { times, points: pts }))
    }

    /// Pickles as ``SampledTrajectory(t, x)``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let x = self.points.iter().map(xyz).collect::<Vec<_>>();
        crate::pickle::reduce(py.get_type::<Self>().into_any(), (self.times.clone(), x))
    }
}

// ------------------------------------------------------------------------ controller

/// The thesis's controller (eq. 5.9 with the subtask of eq. 5.14) for one robot.
///
/// ``Controller(robot, trajectory, kp=None, kv=None, kn=None, objective=None,
/// model=None, pinv=None, threshold=None, max_damping=None,
/// compatibility_direction=None, clearance=None, clearance_link_radius=0.0)``
///
/// The arguments are the fields of a scenario's ``controller`` (``lwa4 show``): the
/// controller built here is the one a scenario with the same fields builds, with the same
/// defaults (None: the scenario default) and the same checks and messages.
///
/// - ``kp``, ``kv``: diagonal task gains (a number, or 3 values); ``kn``: the subtask gain
///   ``K_N`` (a number, or n values); finite and ≥ 0; default 100 (the thesis's);
/// - ``objective``: an ``lwa4.objectives`` object or its dict (None: free self-motion,
///   θ̈_N = 0);
/// - ``model``: ``N_c`` = ``"gravity"`` (the default, the thesis's) or ``"full"`` (C q̇ + G);
/// - ``pinv``: ``"exact"`` (the default; J⁺ = Jᵀ(JJᵀ)⁻¹, eq. 5.7; ``lwa4.SingularError``
///   at a singular configuration), ``"damped"`` (damped least squares below ``threshold``
///   = ε on σ_min, with ``max_damping`` = λ_max; defaults 0.04, 0.04) or ``"svd"``
///   (singular values ≤ ``threshold`` dropped; default 0.01);
/// - ``compatibility_direction``: ``u`` of the ``uᵀ J Jᵀ u`` diagnostic (default (1, 0, 0));
/// - ``clearance``: a list of ``lwa4.Sphere`` to report clearances against instead of the
///   objective's obstacles, with link capsules of ``clearance_link_radius`` (does not change
///   the control law).
///
/// ``damping=`` is the old name of ``max_damping=`` (deprecated: a ``DeprecationWarning``).
///
/// ``limits=``: ``None`` or ``"measure"`` (the thesis's controller) or ``"enforce"``: the
/// robot's joint limits (position, velocity, acceleration, effort; derate them with
/// ``Robot.set_limits``) are enforced by saturation in the null space (docs/design.md §13);
/// with ``tasks=`` by its multi-task form (``lwa4_ctrl::limits::stack_sns``: lower levels
/// and the subtask give way first, level 1 is scaled last), for a strict stack only (a
/// ``mode="weighted"`` stack with ``limits="enforce"`` raises ``lwa4.ParameterError``).
///
/// **A task stack** (docs/design.md §12; ``lwa4_ctrl::TaskController``): ``Controller(robot,
/// tasks=[...], objective=None, kn=None, model=None, mode=None, q0=None)`` in place of the
/// trajectory — the levels, highest priority first, each an ``lwa4.tasks`` task, an
/// ``lwa4.tasks.Level``, a list of tasks (one level) or its scenario dict; ``mode``
/// ``"strict"`` (default) or ``"weighted"``; ``objective``, ``kn`` and ``model`` the
/// gradient subtask in the null space of the whole stack (eqs. 5.13–5.14) and ``N_c``;
/// ``q0`` where the stack starts (its references' defaults: the start pose held, the
/// thesis's path for the tool point; default ``lwa4.LWA4_Q0`` for a 7-joint robot). It is
/// the controller a scenario with ``controller.tasks`` builds: ``kp``, ``kv``, ``pinv``
/// (per task and per level instead), ``compatibility_direction`` and ``clearance`` belong
/// to the one-task controller and raise ``lwa4.ParameterError`` with ``tasks``, as does a
/// trajectory; ``mode`` and ``q0`` need ``tasks``.
///
/// ``step(t, q, qd)`` returns ``(tau, diag)``; ``torque(t, q, qd)`` only ``tau``.
///
/// >>> import lwa4, numpy as np
/// >>> r = lwa4.Robot.lwa4()
/// >>> c = lwa4.Controller(r, lwa4.ReferenceTrajectory(r), objective=lwa4.objectives.Singularity(50))
/// >>> tau, diag = c.step(0.0, lwa4.LWA4_Q0, np.zeros(7))
/// >>> round(float(tau.item(1)), 1), float(np.abs(diag.get("e")).max())
/// (14.3, 0.0)
#[pyclass(module = "lwa4", name = "Controller", frozen)]
pub struct PyController {
    dof: usize,
    template: Mutex<Inner>,
    state: Mutex<Inner>,
    /// The spec the controller was built from (its trajectory field unused).
    spec: ControllerSpec,
}

/// The controller behind a `lwa4.Controller`: the thesis's, or a task stack (`tasks=`).
#[derive(Clone)]
enum Inner {
    Thesis(Box<Controller>),
    Stack(Box<TaskController>),
}

/// The output of one step of either kind.
enum Output<'a> {
    Thesis(&'a StepOutput),
    Stack(&'a StackOutput),
}

impl Output<'_> {
    fn tau(&self) -> &[f64] {
        match self {
            Output::Thesis(o) => o.tau.as_slice(),
            Output::Stack(o) => o.tau.as_slice(),
        }
    }
}

impl Inner {
    fn step(&mut self, t: f64, q: &[f64], qd: &[f64]) -> Result<Output<'_>, CtrlError> {
        Ok(match self {
            Inner::Thesis(c) => Output::Thesis(c.step(t, q, qd)?),
            Inner::Stack(c) => Output::Stack(c.step(t, q, qd)?),
        })
    }

    fn robot(&self) -> &lwa4_kin::Robot {
        match self {
            Inner::Thesis(c) => c.robot(),
            Inner::Stack(c) => c.robot(),
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // Every holder only runs Rust code that does not panic on valid input; a poisoned
    // lock still holds a usable controller (each step overwrites all its scratch).
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl PyController {
    /// `Ok` for the thesis's one-task controller; for a task stack the `AttributeError` of a
    /// getter that only the one-task controller has (`name`: `kp`, `kv`, `pinv`, …).
    fn one_task(&self, name: &str) -> PyResult<()> {
        match self.spec.tasks {
            None => Ok(()),
            Some(_) => Err(pyo3::exceptions::PyAttributeError::new_err(format!(
                "Controller.{name}: a task-stack controller has no single {name}: each task (level) has its own, read Controller.tasks"
            ))),
        }
    }

    /// Runs `f` with the working controller when free, else with a fresh clone of the
    /// template (see the module docs).
    fn with_ctrl<T>(&self, f: impl FnOnce(&mut Inner) -> T) -> T {
        match self.state.try_lock() {
            Ok(mut c) => f(&mut c),
            Err(TryLockError::Poisoned(p)) => f(&mut p.into_inner()),
            Err(TryLockError::WouldBlock) => {
                let mut c = lock(&self.template).clone();
                f(&mut c)
            }
        }
    }

    /// The body of ``step`` and ``torque``: reads ``q``, ``qd`` (n,), runs one control step
    /// at ``t`` ([`Self::with_ctrl`]) and hands its output to `f`.
    fn step_then<T>(
        &self,
        t: f64,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        f: impl FnOnce(&Output<'_>) -> PyResult<T>,
    ) -> PyResult<T> {
        let q = vector(q, "q", self.dof)?;
        let qd = vector(qd, "qd", self.dof)?;
        self.with_ctrl(|c| f(&c.step(t, q.as_slice(), qd.as_slice()).map_err(ctrl_err)?))
    }
}

/// Every field of a step's output as a dict (arrays are new float64 arrays; the keys are
/// interned Python strings, made once).
fn diagnostics<'py>(py: Python<'py>, o: &StepOutput) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let v = |s: &[f64]| vec_out(py, s);
    d.set_item(intern!(py, "t"), o.t)?;
    d.set_item(intern!(py, "tau"), v(o.tau.as_slice()))?;
    d.set_item(intern!(py, "x"), v(o.x.as_slice()))?;
    d.set_item(intern!(py, "x_dot"), v(o.x_dot.as_slice()))?;
    d.set_item(intern!(py, "x_d"), v(o.x_d.as_slice()))?;
    d.set_item(intern!(py, "x_d_dot"), v(o.x_d_dot.as_slice()))?;
    d.set_item(intern!(py, "x_d_ddot"), v(o.x_d_ddot.as_slice()))?;
    d.set_item(intern!(py, "e"), v(o.e.as_slice()))?;
    d.set_item(intern!(py, "e_dot"), v(o.e_dot.as_slice()))?;
    d.set_item(intern!(py, "qdd_ref"), v(o.qdd_ref.as_slice()))?;
    d.set_item(intern!(py, "g"), v(o.g.as_slice()))?;
    d.set_item(intern!(py, "g_dot"), v(o.g_dot.as_slice()))?;
    d.set_item(intern!(py, "e_n_dot"), v(o.e_n_dot.as_slice()))?;
    d.set_item(intern!(py, "theta_n_dot"), v(o.theta_n_dot.as_slice()))?;
    d.set_item(intern!(py, "theta_n_ddot"), v(o.theta_n_ddot.as_slice()))?;
    d.set_item(intern!(py, "objective"), o.objective)?;
    d.set_item(intern!(py, "manipulability"), o.manipulability)?;
    d.set_item(intern!(py, "det_jjt"), o.det_jjt)?;
    d.set_item(intern!(py, "compatibility"), o.compatibility)?;
    d.set_item(intern!(py, "sigma_min"), o.sigma_min)?;
    d.set_item(intern!(py, "damping"), o.damping)?;
    d.set_item(intern!(py, "clearance"), v(&o.clearance))?;
    d.set_item(intern!(py, "min_clearance"), o.min_clearance)?;
    limits_items(py, &d, &o.qdd_bounds, &o.torque_bounds, &o.limits)?;
    Ok(d)
}

/// The limits' fields of a step (both controllers): the box on `q̈`, the torque rows'
/// bounds on `M q̈`, and the SNS report.
fn limits_items(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    qdd: &lwa4_ctrl::limits::AccelerationBounds,
    torque: &lwa4_ctrl::limits::TorqueBounds,
    report: &lwa4_ctrl::SnsReport,
) -> PyResult<()> {
    let v = |s: &[f64]| vec_out(py, s);
    d.set_item(intern!(py, "qdd_lower"), v(qdd.lower.as_slice()))?;
    d.set_item(intern!(py, "qdd_upper"), v(qdd.upper.as_slice()))?;
    d.set_item(intern!(py, "mqdd_lower"), v(torque.lower.as_slice()))?;
    d.set_item(intern!(py, "mqdd_upper"), v(torque.upper.as_slice()))?;
    d.set_item(intern!(py, "task_scale"), report.task_scale)?;
    d.set_item(intern!(py, "subtask_scale"), report.subtask_scale)?;
    d.set_item(intern!(py, "saturated"), report.saturated)?;
    d.set_item(intern!(py, "saturated_torques"), report.saturated_torques)?;
    d.set_item(intern!(py, "limits_feasible"), report.feasible)?;
    Ok(())
}

/// Every field of a task stack's step as a dict; ``levels`` a list of one dict per level.
fn stack_diagnostics<'py>(py: Python<'py>, o: &StackOutput) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let v = |s: &[f64]| vec_out(py, s);
    d.set_item(intern!(py, "t"), o.t)?;
    d.set_item(intern!(py, "tau"), v(o.tau.as_slice()))?;
    d.set_item(intern!(py, "qdd_ref"), v(o.qdd_ref.as_slice()))?;
    d.set_item(intern!(py, "g"), v(o.g.as_slice()))?;
    d.set_item(intern!(py, "g_dot"), v(o.g_dot.as_slice()))?;
    d.set_item(intern!(py, "e_n_dot"), v(o.e_n_dot.as_slice()))?;
    d.set_item(intern!(py, "theta_n_dot"), v(o.theta_n_dot.as_slice()))?;
    d.set_item(intern!(py, "theta_n_ddot"), v(o.theta_n_ddot.as_slice()))?;
    d.set_item(intern!(py, "objective"), o.objective)?;
    d.set_item(intern!(py, "null_dim"), o.null_dim)?;
    limits_items(py, &d, &o.qdd_bounds, &o.torque_bounds, &o.limits)?;
    let levels = pyo3::types::PyList::empty(py);
    for l in &o.levels {
        let ld = PyDict::new(py);
        ld.set_item(intern!(py, "dim"), l.dim)?;
        ld.set_item(intern!(py, "e"), v(l.e.as_slice()))?;
        ld.set_item(intern!(py, "e_dot"), v(l.e_dot.as_slice()))?;
        ld.set_item(intern!(py, "commanded"), v(l.commanded.as_slice()))?;
        ld.set_item(intern!(py, "achieved"), v(l.achieved.as_slice()))?;
        ld.set_item(intern!(py, "rank"), l.rank)?;
        ld.set_item(intern!(py, "sigma_min"), l.sigma_min)?;
        ld.set_item(intern!(py, "damping"), l.damping)?;
        ld.set_item(intern!(py, "scale"), l.scale)?;
        ld.set_item(intern!(py, "exact"), l.exact)?;
        levels.append(ld)?;
    }
    d.set_item(intern!(py, "levels"), levels)?;
    Ok(d)
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (
        robot, trajectory=None, kp=None, kv=None, kn=None, objective=None, model=None, pinv=None,
        threshold=None, max_damping=None, compatibility_direction=None, clearance=None, clearance_link_radius=0.0,
        *, damping=None, limits=None, tasks=None, mode=None, q0=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: &Bound<'_, PyAny>,
        trajectory: Option<&Bound<'_, PyAny>>,
        kp: Option<&Bound<'_, PyAny>>,
        kv: Option<&Bound<'_, PyAny>>,
        kn: Option<&Bound<'_, PyAny>>,
        objective: Option<&Bound<'_, PyAny>>,
        model: Option<&str>,
        pinv: Option<&str>,
        threshold: Option<f64>,
        max_damping: Option<f64>,
        compatibility_direction: Option<&Bound<'_, PyAny>>,
        clearance: Option<&Bound<'_, PyAny>>,
        clearance_link_radius: f64,
        damping: Option<f64>,
        limits: Option<&str>,
        tasks: Option<&Bound<'_, PyAny>>,
        mode: Option<&str>,
        q0: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let robot = class_arg::<PyRobot>(robot, "robot", "Robot")?;
        let tasks = tasks.filter(|t| !t.is_none());
        let trajectory = match (trajectory.filter(|t| !t.is_none()), tasks) {
            (Some(_), Some(_)) => {
                return Err(error::parameter(
                    "trajectory: a task stack (tasks=) takes its references per task, not a trajectory".into(),
                ));
            }
            (Some(t), None) => Some(class_arg::<PyTrajectory>(t, "trajectory", "Trajectory")?),
            (None, Some(_)) => None,
            (None, None) => {
                return Err(pyo3::exceptions::PyTypeError::new_err(
                    "Controller: give a trajectory (the thesis's controller) or tasks=[...] (a task stack)",
                ));
            }
        };
        let mut spec = ControllerSpec::default();
        if let Some(t) = tasks {
            spec.tasks = Some(levels_arg(t)?);
            if compatibility_direction.is_some_and(|u| !u.is_none()) {
                return Err(error::parameter(
                    "compatibility_direction: the uᵀ J Jᵀ u diagnostic belongs to the thesis's one-task controller, not to tasks=".into(),
                ));
            }
        }
        if let Some(m) = mode {
            spec.mode = enum_arg("mode", m)?;
        }
        for (field, ob, what) in
            [(&mut spec.gains.kp, kp, "kp"), (&mut spec.gains.kv, kv, "kv"), (&mut spec.gains.kn, kn, "kn")]
        {
            if let Some(o) = ob {
                *field = gain(o, what)?;
            }
        }
        spec.objective = objective_arg(objective)?;
        if let Some(m) = model {
            spec.model = enum_arg("model", m)?;
        }
        let max_damping = match (max_damping, damping) {
            (Some(_), Some(_)) => {
                return Err(error::parameter("damping is the old name of max_damping: give only max_damping".into()));
            }
            (None, Some(d)) => {
                error::deprecated(
                    py,
                    "Controller(damping=...) is deprecated: write max_damping=... (its scenario name)",
                )?;
                Some(d)
            }
            (m, None) => m,
        };
        if pinv.is_some() || threshold.is_some() || max_damping.is_some() {
            let name = pinv.map_or_else(|| enum_name(&spec.pinv), str::to_string);
            spec.pinv = pinv_policy(&name, threshold, max_damping)?;
        }
        if let Some(u) = compatibility_direction {
            spec.compatibility_direction = vec3(u, "compatibility_direction")?;
        }
        if let Some(list) = clearance
            && !list.is_none()
        {
            let spheres = list_of(list, "clearance", "Sphere", false, |s: &Bound<'_, PySphere>| s.get().spec.clone())?;
            spec.clearance = Some(SceneSpec { spheres, link_radius: clearance_link_radius });
        }
        if let Some(m) = limits {
            spec.limits = Some(LimitsSpec { mode: enum_arg("limits", m)?, ..LimitsSpec::enforce() });
        }
        let r = robot.model();
        let c = match trajectory {
            Some(trajectory) => {
                if q0.is_some_and(|q| !q.is_none()) {
                    return Err(error::parameter(
                        "q0: the thesis's controller starts where its trajectory does; q0 is for tasks=".into(),
                    ));
                }
                Inner::Thesis(Box::new(spec.build_tracking(&r, Arc::clone(&trajectory.inner)).map_err(ctrl_err)?))
            }
            None => {
                let q0 = match q0.filter(|q| !q.is_none()) {
                    Some(q) => vector(q, "q0", r.dof())?.as_slice().to_vec(),
                    None if r.dof() == lwa4_kin::LWA4_Q0.len() => lwa4_kin::LWA4_Q0.to_vec(),
                    None => {
                        return Err(error::dimension(format!("q0: required for a robot with {} joints", r.dof())));
                    }
                };
                if spec.clearance.is_some() {
                    return Err(error::parameter(
                        "clearance: a task-stack controller reports no clearances (clearance= belongs to the thesis's one-task controller)"
                            .into(),
                    ));
                }
                Inner::Stack(Box::new(spec.build_stack(&r, &q0).map_err(ctrl_err)?))
            }
        };
        Ok(PyController { dof: r.dof(), template: Mutex::new(c.clone()), state: Mutex::new(c), spec })
    }

    /// One control step at time ``t`` (s), positions ``q`` and velocities ``qd`` (n,):
    /// ``(tau, diag)`` with ``tau`` (n,) N·m and ``diag`` a dict of every quantity of the
    /// step: ``t``, ``tau``, ``x``, ``x_dot``, ``x_d``, ``x_d_dot``, ``x_d_ddot``, ``e``,
    /// ``e_dot`` (3,); ``qdd_ref``, ``g``, ``g_dot``, ``e_n_dot``, ``theta_n_dot``,
    /// ``theta_n_ddot`` (n,); ``objective`` (NaN where undefined), ``manipulability``,
    /// ``det_jjt``, ``compatibility``, ``sigma_min``, ``damping`` (floats); ``clearance``
    /// (pairs,) m and ``min_clearance`` (``inf`` without obstacles); with limits enforced,
    /// the bounds of the step, ``qdd_lower ≤ qdd_ref ≤ qdd_upper`` and ``mqdd_lower ≤ M
    /// qdd_ref ≤ mqdd_upper`` (n,) (``±inf`` otherwise), and what SNS did: ``task_scale``,
    /// ``subtask_scale`` (floats in [0, 1]), ``saturated``, ``saturated_torques`` (ints),
    /// ``limits_feasible`` (bool).
    /// (pairs,) m and ``min_clearance`` (``inf`` without obstacles). For a task stack:
    /// ``t``, ``tau``, ``qdd_ref``, ``g``, ``g_dot``, ``e_n_dot``, ``theta_n_dot``,
    /// ``theta_n_ddot``, ``objective``, ``null_dim`` (the dimension left to the subtask) and
    /// ``levels``, one dict per level: ``dim``, ``e``, ``e_dot``, ``commanded`` (``a_k``),
    /// ``achieved`` (``J_k q̈``) (dim,), ``rank``, ``sigma_min`` of its projected Jacobian,
    /// ``damping`` (λ² of its policy), ``scale`` (``s_k`` in [0, 1]: ``J_k q̈ = s_k a_k``
    /// under enforced limits; 1 otherwise) and ``exact`` (bool: that equation holds by
    /// construction); and the limits' fields of the one-task controller (``qdd_lower``,
    /// ``qdd_upper``, ``mqdd_lower``, ``mqdd_upper``, ``task_scale`` — level 1's ``s_1`` —,
    /// ``subtask_scale``, ``saturated``, ``saturated_torques``, ``limits_feasible``).
    // Deliberate repetition (`step`, `torque`): pyo3 needs one method per Python name with
    // its own signature and docstring; their body is `step_then`.
    fn step<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<(Vector1<'py>, Bound<'py, PyDict>)> {
        self.step_then(t, q, qd, |out| {
            let diag = match out {
                Output::Thesis(o) => diagnostics(py, o)?,
                Output::Stack(o) => stack_diagnostics(py, o)?,
            };
            Ok((vec_out(py, out.tau()), diag))
        })
    }

    /// The torque of ``step`` alone (n,), without the diagnostics dict.
    fn torque<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Vector1<'py>> {
        self.step_then(t, q, qd, |out| Ok(vec_out(py, out.tau())))
    }

    /// ``torque`` for every row: times ``t`` (N,), ``q`` and ``qd`` (N, n); returns
    /// (N, n). Releases the GIL and uses all cores; results equal per-call ones bit for bit.
    fn torque_batch<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Array<'py>> {
        let n = self.dof;
        let (rows_n, [q, qd]) = rows_all([(q, "q"), (qd, "qd")], n, n)?;
        let ts = any_vector(t, "t")?;
        if ts.len() != rows_n {
            return Err(error::dimension(format!(
                "t: expected shape ({rows_n},) (as many rows as q), got ({},)",
                ts.len()
            )));
        }
        let template = &self.template;
        let inputs = [(&ts[..], 1), (&q[..], n), (&qd[..], n)];
        let out = batch::run_with(
            py,
            rows_n,
            inputs,
            n,
            || lock(template).clone(),
            |c: &mut Inner, [t, q, qd], o| {
                o.copy_from_slice(c.step(t[0], q, qd)?.tau());
                Ok(())
            },
            ctrl_err_at,
        )?;
        array_out(py, &[rows_n, n], out)
    }

    /// Number of joints n.
    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }

    /// A copy of the robot model the controller computes with.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot::new(lock(&self.template).robot().clone())
    }

    /// ``K_p`` as given (a float or an array). A task stack has no single ``K_p`` (each
    /// task has its own, ``Controller.tasks``): ``AttributeError``.
    #[getter]
    fn kp<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.one_task("kp")?;
        gain_out(py, &self.spec.gains.kp)
    }

    /// ``K_v`` as given (a float or an array); ``AttributeError`` for a task stack, as ``kp``.
    #[getter]
    fn kv<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.one_task("kv")?;
        gain_out(py, &self.spec.gains.kv)
    }

    /// ``K_N`` as given (a float or an array).
    #[getter]
    fn kn<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        gain_out(py, &self.spec.gains.kn)
    }

    /// ``"gravity"`` or ``"full"``.
    #[getter]
    fn model(&self) -> String {
        enum_name(&self.spec.model)
    }

    /// ``"measure"`` or ``"enforce"`` (``controller.limits.mode``).
    #[getter]
    fn limits(&self) -> String {
        enum_name(&self.spec.limits.as_ref().map_or(LimitsMode::Measure, |l| l.mode))
    }

    /// ``"exact"``, ``"damped"`` or ``"svd"``. A task stack has a policy per level
    /// (``Controller.tasks``): ``AttributeError``.
    #[getter]
    fn pinv(&self) -> PyResult<String> {
        self.one_task("pinv")?;
        Ok(enum_name(&self.spec.pinv))
    }

    /// The policy's threshold (ε or σ_c), None for ``"exact"``; ``AttributeError`` for a task
    /// stack, as ``pinv``.
    #[getter]
    fn threshold(&self) -> PyResult<Option<f64>> {
        self.one_task("threshold")?;
        Ok(tagged_field(&self.spec.pinv, "threshold"))
    }

    /// ``λ_max`` of ``"damped"``, else None; ``AttributeError`` for a task stack, as ``pinv``.
    #[getter]
    fn max_damping(&self) -> PyResult<Option<f64>> {
        self.one_task("max_damping")?;
        Ok(tagged_field(&self.spec.pinv, "max_damping"))
    }

    /// The old name of ``max_damping`` (deprecated: a ``DeprecationWarning``).
    #[getter]
    fn damping(&self, py: Python<'_>) -> PyResult<Option<f64>> {
        error::deprecated(py, "Controller.damping is deprecated: read Controller.max_damping (its scenario name)")?;
        self.max_damping()
    }

    /// Bound on ‖J⁺‖₂ of the policy (``inf`` for ``"exact"``).
    #[getter]
    fn pinv_norm_bound(&self) -> f64 {
        match &*lock(&self.template) {
            Inner::Thesis(c) => c.config().pinv.pinv_norm_bound(),
            // Per level in a stack: the largest of its levels' bounds.
            Inner::Stack(c) => c.levels().iter().map(|l| l.pinv.pinv_norm_bound()).fold(0.0, f64::max),
        }
    }

    /// The objective (None: free self-motion).
    #[getter]
    fn objective(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        self.spec.objective.clone().map(|s| objective_object(py, s)).transpose()
    }

    /// ``(link, obstacle)`` of every entry of ``diag["clearance"]``.
    #[getter]
    fn clearance_pairs(&self) -> Vec<(usize, usize)> {
        match &*lock(&self.template) {
            Inner::Thesis(c) => c.clearance_pairs(),
            Inner::Stack(_) => Vec::new(),
        }
    }

    /// The task stack's levels (``lwa4.tasks.Level``, highest priority first), None for the
    /// thesis's one-task controller.
    #[getter]
    fn tasks(&self) -> Option<Vec<crate::tasks::PyLevel>> {
        self.spec.tasks.as_ref().map(|t| t.iter().map(|l| crate::tasks::PyLevel { spec: l.clone() }).collect())
    }

    /// ``"strict"`` or ``"weighted"`` (the stack's priority mode).
    #[getter]
    fn mode(&self) -> String {
        enum_name(&self.spec.mode)
    }

    fn __repr__(&self) -> String {
        let obj = self.spec.objective.as_ref().map_or_else(|| "None".to_string(), enum_name);
        if let Some(t) = &self.spec.tasks {
            return format!(
                "Controller(dof={}, tasks={} levels, mode='{}', objective={obj}, model='{}')",
                self.dof,
                t.len(),
                enum_name(&self.spec.mode),
                enum_name(&self.spec.model)
            );
        }
        format!(
            "Controller(dof={}, objective={obj}, model='{}', pinv='{}')",
            self.dof,
            enum_name(&self.spec.model),
            enum_name(&self.spec.pinv)
        )
    }
}
