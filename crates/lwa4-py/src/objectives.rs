//! `lwa4.objectives` and `lwa4.Sphere`: the subtask objectives of thesis §5.5 as values.
//!
//! Every objective class wraps one [`lwa4_ctrl::ObjectiveSpec`] — the serde data a scenario
//! file carries — so the same object configures a [`crate::controller::PyController`] and
//! a [`crate::sim::PyScenario`], and `to_dict()` shows exactly what a scenario file would
//! hold. A constructor builds the Rust objective once to validate its parameters (a
//! negative gain, a zero direction `u`, NaN, `influence ≤ safety` raise
//! `lwa4.ParameterError` / `lwa4.NonFiniteError`); a controller builds its own from the
//! spec. No maths here.
//!
//! Each class has its scenario type's name (`Singularity` ↔ `"singularity"`), and its
//! defaults are the spec's constants (`lwa4_ctrl::spec::THESIS_OBJECTIVE_GAIN`, ...); the
//! literal in a `text_signature` only shows them in `help()`, and the tests check that it
//! equals the scenario default.
//!
//! | Python | Rust | thesis |
//! |---|---|---|
//! | `JointMotion(k=50)` | `ObjectiveSpec::JointMotion` | §5.5.1 |
//! | `Singularity(k=50)` (deprecated alias `Manipulability`) | `ObjectiveSpec::Singularity`, `f = k det(J Jᵀ)` | §5.5.2, eq. 5.29 |
//! | `ImpactForce(k, u=(1,0,0), maximize=True)` | `ObjectiveSpec::ImpactForce`, `f = k uᵀ J Jᵀ u` | §5.5.3, eq. 5.34 |
//! | `Obstacles(spheres, vm=50, law="thesis", link_radius=0, influence, safety)` | `ObjectiveSpec::Obstacles` | §5.5.4, eqs. 5.41–5.48 |
//! | `JointLimits(k=1)` | `ObjectiveSpec::JointLimits` | ch. 7 |
//! | `PotentialEnergy(k=1)` | `ObjectiveSpec::PotentialEnergy` | ch. 7 |
//! | `Sum([(w, objective), ...])` | `ObjectiveSpec::Sum` | docs/design.md §4 |

use lwa4_ctrl::spec::{DEFAULT_OBJECTIVE_GAIN, THESIS_ESCAPE_SPEED, THESIS_OBJECTIVE_GAIN, default_direction};
use lwa4_ctrl::{EscapeLaw, MotionSpec, ObjectiveSpec, SphereSpec, WeightedObjectiveSpec};
use nalgebra::DVector;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::conversion::{
    any_vector, class_arg, enum_name, escape_law, finite_out, finite_time, from_py, list_of, scalar, to_py, vec_out,
    vec3, vector,
};
use crate::error::{self, ctrl_err};
use crate::robot::PyRobot;

type Vector1<'py> = Bound<'py, numpy::PyArray1<f64>>;

// ----------------------------------------------------------------------------- spheres

/// A spherical obstacle (radius 0: the thesis's point obstacle), static or moving.
///
/// ``Sphere(center, radius=0.0, velocity=None)``: at rest at ``center`` (3,), m, or, with
/// ``velocity`` (3,), m/s, moving uniformly from ``center`` at t = 0. Other motions:
/// ``Sphere.circular(...)`` and ``Sphere.samples(...)``.
///
/// >>> import lwa4
/// >>> s = lwa4.Sphere([0.1, 0.0, 0.5], 0.05, velocity=[0.0, -0.04, 0.0])
/// >>> [round(float(x), 3) for x in s.position(10.0)]
/// [0.1, -0.4, 0.5]
#[pyclass(module = "lwa4", name = "Sphere", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySphere {
    /// The serde data.
    pub spec: SphereSpec,
    built: lwa4_ctrl::Sphere,
}

impl PySphere {
    /// Validates `spec` by building the sphere.
    pub fn from_spec(spec: SphereSpec) -> PyResult<PySphere> {
        let built = spec.build().map_err(ctrl_err)?;
        Ok(PySphere { spec, built })
    }
}

#[pymethods]
impl PySphere {
    #[new]
    #[pyo3(signature = (center, radius=0.0, velocity=None))]
    fn new(center: &Bound<'_, PyAny>, radius: f64, velocity: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let c = vec3(center, "center")?;
        let motion = match velocity {
            None => MotionSpec::Static { position: c },
            Some(v) => MotionSpec::Linear { start: c, velocity: vec3(v, "velocity")? },
        };
        PySphere::from_spec(SphereSpec { radius, motion })
    }

    /// Uniform circular motion: the centre starts at ``start`` (3,) and turns about the
    /// line through ``center`` (3,) along ``axis`` (3,, normalised, non-zero) at
    /// ``angular_velocity`` rad/s (right-hand rule).
    #[staticmethod]
    #[pyo3(signature = (center, axis, start, angular_velocity, radius=0.0))]
    fn circular(
        center: &Bound<'_, PyAny>,
        axis: &Bound<'_, PyAny>,
        start: &Bound<'_, PyAny>,
        angular_velocity: f64,
        radius: f64,
    ) -> PyResult<Self> {
        let motion = MotionSpec::Circular {
            center: vec3(center, "center")?,
            axis: vec3(axis, "axis")?,
            start: vec3(start, "start")?,
            angular_velocity,
        };
        PySphere::from_spec(SphereSpec { radius, motion })
    }

    /// Through samples: centres ``points`` (N, 3) at strictly increasing ``times`` (N,),
    /// N ≥ 2, by a clamped cubic spline; at rest outside the sampled times.
    #[staticmethod]
    #[pyo3(signature = (times, points, radius=0.0))]
    fn samples(times: &Bound<'_, PyAny>, points: &Bound<'_, PyAny>, radius: f64) -> PyResult<Self> {
        let times = any_vector(times, "times")?;
        let points = crate::conversion::points(points, "points")?;
        PySphere::from_spec(SphereSpec { radius, motion: MotionSpec::Samples { times, points } })
    }

    /// A sphere from its ``to_dict()`` form.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        PySphere::from_spec(from_py(d, "sphere")?)
    }

    /// The sphere as scenario data: ``{"radius": r, "motion": {"type": ..., ...}}``.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.spec, "sphere")
    }

    /// Pickles as ``Sphere.from_dict(self.to_dict())``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let ctor = py.get_type::<PySphere>().getattr("from_dict")?;
        pyo3::types::PyTuple::new(py, [ctor, pyo3::types::PyTuple::new(py, [self.to_dict(py)?])?.into_any()])
    }

    /// Radius, m.
    #[getter]
    fn radius(&self) -> f64 {
        self.spec.radius
    }

    /// ``"static"``, ``"linear"``, ``"circular"`` or ``"samples"``.
    #[getter]
    fn motion(&self) -> String {
        enum_name(&self.spec.motion)
    }

    /// Centre at time ``t`` (3,), m. ``t`` must be finite (``lwa4.NonFiniteError``, as
    /// ``Trajectory.sample``), and so must the result (a time so large that the centre
    /// overflows raises ``lwa4.NonFiniteError``).
    fn position<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Vector1<'py>> {
        finite_time(t)?;
        let p = self.built.position(t);
        finite_out("Sphere.position", p.as_slice())?;
        Ok(vec_out(py, p.as_slice()))
    }

    /// Velocity of the centre at time ``t`` (3,), m/s (``t`` and the result finite, as
    /// ``position``).
    fn velocity<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Vector1<'py>> {
        finite_time(t)?;
        let v = self.built.state(t).1;
        finite_out("Sphere.velocity", v.as_slice())?;
        Ok(vec_out(py, v.as_slice()))
    }

    fn __repr__(&self) -> String {
        format!("Sphere({})", serde_json::to_string(&self.spec).unwrap_or_default())
    }
}

// ------------------------------------------------------------------------- objectives

/// Base class of the subtask objectives of ``lwa4.objectives`` (thesis §5.5).
///
/// An objective is a value: its parameters are checked when it is made, ``to_dict()``
/// gives its scenario data, and ``evaluate(robot, q, qd, t)`` returns ``(f, g, ġ)``
/// (``f`` is NaN where the objective defines none).
#[pyclass(module = "lwa4.objectives", name = "Objective", frozen, subclass)]
#[derive(Clone)]
pub struct PyObjective {
    /// The serde data.
    pub spec: ObjectiveSpec,
}

impl PyObjective {
    fn checked(spec: ObjectiveSpec) -> PyResult<PyObjective> {
        spec.build().map_err(ctrl_err)?;
        Ok(PyObjective { spec })
    }
}

/// Wraps `spec` in the Python class of its kind (`Singularity`, `Obstacles`, ...).
pub fn objective_object(py: Python<'_>, spec: ObjectiveSpec) -> PyResult<Py<PyAny>> {
    let base = PyObjective::checked(spec)?;
    let init = PyClassInitializer::from(base.clone());
    Ok(match &base.spec {
        ObjectiveSpec::JointMotion { .. } => Py::new(py, init.add_subclass(JointMotion))?.into_any(),
        ObjectiveSpec::Singularity { .. } => Py::new(py, init.add_subclass(Singularity))?.into_any(),
        ObjectiveSpec::ImpactForce { .. } => Py::new(py, init.add_subclass(ImpactForce))?.into_any(),
        ObjectiveSpec::Obstacles { .. } => Py::new(py, init.add_subclass(Obstacles))?.into_any(),
        ObjectiveSpec::JointLimits { .. } => Py::new(py, init.add_subclass(JointLimits))?.into_any(),
        ObjectiveSpec::PotentialEnergy { .. } => Py::new(py, init.add_subclass(PotentialEnergy))?.into_any(),
        ObjectiveSpec::Sum { .. } => Py::new(py, init.add_subclass(Sum))?.into_any(),
    })
}

/// Reads an objective argument: an `lwa4.objectives` object, its dict form, or None.
pub fn objective_arg(ob: Option<&Bound<'_, PyAny>>) -> PyResult<Option<ObjectiveSpec>> {
    match ob {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => {
            if let Ok(obj) = o.cast::<PyObjective>() {
                return Ok(Some(obj.get().spec.clone()));
            }
            if o.cast::<pyo3::types::PyDict>().is_ok() {
                return Ok(Some(PyObjective::checked(from_py(o, "objective")?)?.spec));
            }
            Err(error::input(format!(
                "objective: expected an lwa4.objectives object, its dict or None, got {}",
                o.get_type().name().map(|n| n.to_string()).unwrap_or_default()
            )))
        }
    }
}

#[pymethods]
impl PyObjective {
    /// Its scenario name (the ``"type"`` of ``to_dict()``): ``"joint_motion"``,
    /// ``"singularity"``, ``"impact_force"``, ``"obstacles"``, ``"joint_limits"``,
    /// ``"potential_energy"``, ``"sum"``.
    #[getter]
    fn kind(&self) -> String {
        enum_name(&self.spec)
    }

    /// The objective as scenario data (``{"type": "singularity", "k": 50.0}``, ...).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.spec, "objective")
    }

    /// Pickles as ``Objective.from_dict(self.to_dict())`` (its class and parameters, the
    /// floats exactly).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let ctor = py.get_type::<PyObjective>().getattr("from_dict")?;
        pyo3::types::PyTuple::new(py, [ctor, pyo3::types::PyTuple::new(py, [self.to_dict(py)?])?.into_any()])
    }

    /// The objective of a ``to_dict()`` form, as the matching class.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        objective_object(py, from_py(d, "objective")?)
    }

    /// ``(f, g, ġ)`` at time ``t``, positions ``q`` and velocities ``qd`` (default 0) of
    /// ``robot``: the value (NaN where undefined), the gradient the subtask tracks (n,) and
    /// its time derivative ``ġ = (∂g/∂q) q̇ + ∂g/∂t`` (n,).
    #[pyo3(signature = (robot, q, qd=None, t=0.0))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        robot: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        qd: Option<&Bound<'py, PyAny>>,
        t: f64,
    ) -> PyResult<(f64, Vector1<'py>, Vector1<'py>)> {
        let model = class_arg::<PyRobot>(robot, "robot", "Robot")?.model();
        let n = model.dof();
        let q = vector(q, "q", n)?;
        let qd = match qd {
            Some(v) => vector(v, "qd", n)?.as_slice().to_vec(),
            None => vec![0.0; n],
        };
        let mut obj = self.spec.build().map_err(ctrl_err)?;
        let mut ws = lwa4_kin::Workspace::new(&model);
        let (mut g, mut gd) = (DVector::zeros(n), DVector::zeros(n));
        let f = lwa4_ctrl::evaluate_at(obj.as_mut(), &model, &mut ws, t, q.as_slice(), &qd, &mut g, &mut gd)
            .map_err(ctrl_err)?;
        finite_out("gradient", g.as_slice())?;
        finite_out("gradient_dot", gd.as_slice())?;
        Ok((f, vec_out(py, g.as_slice()), vec_out(py, gd.as_slice())))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyObjective>().is_ok_and(|o| o.get().spec == self.spec)
    }

    fn __repr__(&self) -> String {
        match &self.spec {
            ObjectiveSpec::JointMotion { k } => format!("JointMotion(k={k})"),
            ObjectiveSpec::Singularity { k } => format!("Singularity(k={k})"),
            ObjectiveSpec::ImpactForce { k, u, maximize } => {
                format!("ImpactForce(k={k}, u=[{}, {}, {}], maximize={})", u.x, u.y, u.z, py_bool(*maximize))
            }
            ObjectiveSpec::Obstacles { spheres, vm, law, link_radius } => {
                let law = match law {
                    EscapeLaw::Soi { influence, safety } => {
                        format!("law='soi', influence={influence}, safety={safety}")
                    }
                    other => format!("law='{}'", enum_name(other)),
                };
                format!("Obstacles({} spheres, vm={vm}, {law}, link_radius={link_radius})", spheres.len())
            }
            ObjectiveSpec::JointLimits { k } => format!("JointLimits(k={k})"),
            ObjectiveSpec::PotentialEnergy { k } => format!("PotentialEnergy(k={k})"),
            ObjectiveSpec::Sum { terms } => format!("Sum({} terms)", terms.len()),
        }
    }
}

fn py_bool(b: bool) -> &'static str {
    if b { "True" } else { "False" }
}

/// One objective class whose only parameter is the gain ``k``: its `#[pyclass]`, ``__new__``
/// (``k`` defaulting to `$default`, shown as `$text_sig`) and ``k`` getter (`$k_doc`).
/// Deliberate: pyo3 needs a struct and a `#[pymethods]` block per Python class, so the
/// four gain-only classes are written by this one macro.
macro_rules! gain_objective {
    ($(#[doc = $doc:literal])* $ty:ident, $name:literal, $default:ident, $text_sig:literal, $k_doc:literal) => {
        $(#[doc = $doc])*
        #[pyclass(module = "lwa4.objectives", name = $name, extends = PyObjective, frozen)]
        pub struct $ty;

        #[pymethods]
        impl $ty {
            #[new]
            #[pyo3(signature = (k=$default), text_signature = $text_sig)]
            fn new(k: f64) -> PyResult<PyClassInitializer<Self>> {
                Ok(PyClassInitializer::from(base(ObjectiveSpec::$ty { k })?).add_subclass($ty))
            }

            #[doc = $k_doc]
            #[getter]
            fn k(slf: PyRef<'_, Self>) -> f64 {
                match slf.as_super().spec {
                    ObjectiveSpec::$ty { k } => k,
                    _ => f64::NAN,
                }
            }
        }
    };
}

fn base(spec: ObjectiveSpec) -> PyResult<PyObjective> {
    PyObjective::checked(spec)
}

// Deliberate repetition: one `gain_objective!` entry per Python class (its docs, name
// and default gain); the class itself is written once, in the macro.
gain_objective! {
    /// Joint-motion minimisation (thesis §5.5.1): ``g = 0``, so the subtask damps the
    /// null-space velocity. ``k`` is the thesis's (inert) gain, recorded only.
    JointMotion, "JointMotion", THESIS_OBJECTIVE_GAIN, "(k=50.0)",
    "The recorded gain (no effect on the control law)."
}

gain_objective! {
    /// Singularity avoidance (thesis §5.5.2, eq. 5.29): ``f = k det(J Jᵀ)``, ``g = +∇f``
    /// keeps the manipulability ``w = √det(J Jᵀ)`` up (``f`` is ``k w²``, not ``w``). Scenario
    /// name ``"singularity"``; ``Manipulability`` is its deprecated old name.
    Singularity, "Singularity", THESIS_OBJECTIVE_GAIN, "(k=50.0)",
    "The gain ``k``."
}

/// Static impact force (thesis §5.5.3, eq. 5.34): ``f = k uᵀ J Jᵀ u``; ``maximize=True``
/// (§5.5.3.1, ``g = −∇f``) or ``False`` (§5.5.3.2, ``g = +∇f``). ``u`` (3,) is normalised;
/// zero raises ``lwa4.ParameterError``.
#[pyclass(module = "lwa4.objectives", name = "ImpactForce", extends = PyObjective, frozen)]
pub struct ImpactForce;

#[pymethods]
impl ImpactForce {
    #[new]
    #[pyo3(signature = (k, u=None, maximize=true))]
    fn new(k: f64, u: Option<&Bound<'_, PyAny>>, maximize: bool) -> PyResult<PyClassInitializer<Self>> {
        let u = match u {
            Some(u) => vec3(u, "u")?,
            None => default_direction(),
        };
        Ok(PyClassInitializer::from(base(ObjectiveSpec::ImpactForce { k, u, maximize })?).add_subclass(ImpactForce))
    }

    /// The gain ``k``.
    #[getter]
    fn k(slf: PyRef<'_, Self>) -> f64 {
        match slf.as_super().spec {
            ObjectiveSpec::ImpactForce { k, .. } => k,
            _ => f64::NAN,
        }
    }

    /// The direction ``u`` (3,), as given.
    #[getter]
    fn u<'py>(slf: PyRef<'py, Self>) -> Vector1<'py> {
        let py = slf.py();
        match &slf.as_super().spec {
            ObjectiveSpec::ImpactForce { u, .. } => vec_out(py, u.as_slice()),
            _ => vec_out(py, &[]),
        }
    }

    /// True: maximise the impact force; False: minimise it.
    #[getter]
    fn maximize(slf: PyRef<'_, Self>) -> bool {
        matches!(slf.as_super().spec, ObjectiveSpec::ImpactForce { maximize: true, .. })
    }
}

/// Obstacle avoidance (thesis §5.5.4, eqs. 5.41–5.48): ``g = Σ J_cᵀ v_c``.
///
/// ``spheres``: a list of ``lwa4.Sphere``; ``vm``: the maximum escape speed;
/// ``law="thesis"`` (eq. 5.41, ``v_m e^(−d)``) or ``"soi"`` (surface of influence: 0 beyond
/// ``influence`` m, ``v_m`` inside ``safety`` m, smooth between; both required, with
/// ``0 ≤ safety < influence``); ``link_radius``: the links' capsule radius, m (0: the
/// thesis's lines).
#[pyclass(module = "lwa4.objectives", name = "Obstacles", extends = PyObjective, frozen)]
pub struct Obstacles;

#[pymethods]
impl Obstacles {
    #[new]
    #[pyo3(
        signature = (spheres, vm=THESIS_ESCAPE_SPEED, law=None, link_radius=0.0, influence=None, safety=None),
        text_signature = "(spheres, vm=50.0, law=None, link_radius=0.0, influence=None, safety=None)"
    )]
    fn new(
        spheres: &Bound<'_, PyAny>,
        vm: f64,
        law: Option<&str>,
        link_radius: f64,
        influence: Option<f64>,
        safety: Option<f64>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let list = list_of(spheres, "spheres", "Sphere", true, |s: &Bound<'_, PySphere>| s.get().spec.clone())?;
        let law = match (law, influence, safety) {
            (None, None, None) => EscapeLaw::default(),
            (name, influence, safety) => {
                escape_law(&name.map_or_else(|| enum_name(&EscapeLaw::default()), str::to_string), influence, safety)?
            }
        };
        Ok(PyClassInitializer::from(base(ObjectiveSpec::Obstacles { spheres: list, vm, law, link_radius })?)
            .add_subclass(Obstacles))
    }

    /// The obstacles.
    #[getter]
    fn spheres(slf: PyRef<'_, Self>) -> PyResult<Vec<PySphere>> {
        match &slf.as_super().spec {
            ObjectiveSpec::Obstacles { spheres, .. } => spheres.iter().cloned().map(PySphere::from_spec).collect(),
            _ => Ok(Vec::new()),
        }
    }

    /// Maximum escape speed ``v_m``.
    #[getter]
    fn vm(slf: PyRef<'_, Self>) -> f64 {
        match slf.as_super().spec {
            ObjectiveSpec::Obstacles { vm, .. } => vm,
            _ => f64::NAN,
        }
    }

    /// ``"thesis"`` or ``"soi"``.
    #[getter]
    fn law(slf: PyRef<'_, Self>) -> String {
        match &slf.as_super().spec {
            ObjectiveSpec::Obstacles { law, .. } => enum_name(law),
            _ => String::new(),
        }
    }

    /// Link capsule radius, m.
    #[getter]
    fn link_radius(slf: PyRef<'_, Self>) -> f64 {
        match slf.as_super().spec {
            ObjectiveSpec::Obstacles { link_radius, .. } => link_radius,
            _ => f64::NAN,
        }
    }

    /// Influence distance of ``law="soi"``, m (None for the thesis's law).
    #[getter]
    fn influence(slf: PyRef<'_, Self>) -> Option<f64> {
        match slf.as_super().spec {
            ObjectiveSpec::Obstacles { law: EscapeLaw::Soi { influence, .. }, .. } => Some(influence),
            _ => None,
        }
    }

    /// Safety distance of ``law="soi"``, m (None for the thesis's law).
    #[getter]
    fn safety(slf: PyRef<'_, Self>) -> Option<f64> {
        match slf.as_super().spec {
            ObjectiveSpec::Obstacles { law: EscapeLaw::Soi { safety, .. }, .. } => Some(safety),
            _ => None,
        }
    }
}

// Deliberate repetition: see `gain_objective!` above.
gain_objective! {
    /// Joint-limit avoidance (thesis ch. 7): ``f = −k Σ((q_i − q̄_i)/(q_max,i − q_min,i))²``,
    /// ``g = +∇f``; the limits are the robot's (a robot without any raises when the
    /// controller is built).
    JointLimits, "JointLimits", DEFAULT_OBJECTIVE_GAIN, "(k=1.0)",
    "The gain ``k``."
}

gain_objective! {
    /// Potential-energy minimisation (thesis ch. 7): ``f = −k P(q)``, ``g = −k G(q)``.
    PotentialEnergy, "PotentialEnergy", DEFAULT_OBJECTIVE_GAIN, "(k=1.0)",
    "The gain ``k``."
}

/// A weighted sum ``Σ w_i f_i`` (``g = Σ w_i g_i``) of ``[(weight, objective), ...]``
/// (at least one term; finite weights of any sign).
#[pyclass(module = "lwa4.objectives", name = "Sum", extends = PyObjective, frozen)]
pub struct Sum;

#[pymethods]
impl Sum {
    #[new]
    fn new(terms: &Bound<'_, PyAny>) -> PyResult<PyClassInitializer<Self>> {
        let mut list = Vec::new();
        for (i, item) in terms
            .try_iter()
            .map_err(|_| error::input("terms: expected a list of (weight, objective) pairs".into()))?
            .enumerate()
        {
            let item = item?;
            let pair = item
                .cast::<PyTuple>()
                .ok()
                .filter(|t| t.len() == 2)
                .ok_or_else(|| error::input(format!("terms[{i}]: expected a (weight, objective) pair")))?;
            let weight = scalar(&pair.get_item(0)?, &format!("terms[{i}] weight"))?;
            let obj = objective_arg(Some(&pair.get_item(1)?))?
                .ok_or_else(|| error::input(format!("terms[{i}]: the objective must not be None")))?;
            list.push(WeightedObjectiveSpec { weight, objective: obj });
        }
        Ok(PyClassInitializer::from(base(ObjectiveSpec::Sum { terms: list })?).add_subclass(Sum))
    }

    /// The ``(weight, objective)`` terms.
    #[getter]
    fn terms(slf: PyRef<'_, Self>) -> PyResult<Vec<(f64, Py<PyAny>)>> {
        let py = slf.py();
        match &slf.as_super().spec {
            ObjectiveSpec::Sum { terms } => {
                terms.iter().map(|t| Ok((t.weight, objective_object(py, t.objective.clone())?))).collect()
            }
            _ => Ok(Vec::new()),
        }
    }
}
