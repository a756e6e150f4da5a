//! `lwa4.Robot`: a serial-chain model with its kinematics and dynamics.
//!
//! The class wraps an immutable [`lwa4_kin::Robot`] and one preallocated
//! [`lwa4_kin::Workspace`]; every method converts its arguments, calls the `lwa4_kin`
//! function of the same name and converts the result. No maths is done here.
//!
//! # Threads
//!
//! The class is `frozen` (no `&mut self` borrow that a second thread could trip over) and
//! `Sync`:
//!
//! - the model sits behind `RwLock<Arc<Robot>>`: a call clones the `Arc` (two atomic
//!   operations) and drops the lock at once; a setter builds a modified copy and swaps it
//!   in, so a batch running with the GIL released keeps computing on the model it started
//!   with, and a failed setter changes nothing;
//! - the workspace sits behind a `Mutex` that is only ever `try_lock`ed: if another thread
//!   holds it (two threads calling into the same robot at once), the call uses a temporary
//!   workspace instead of waiting. No lock is ever waited for while holding the GIL, so no
//!   interleaving of Python threads can deadlock;
//! - batch calls use one workspace per rayon task, never the shared one.

use std::sync::{Arc, Mutex, RwLock, TryLockError};

use lwa4_kin::math::Vec3;
use lwa4_kin::{DhRow, Inertia, JointKind, KinError, Robot, UrdfOptions, Workspace};
use nalgebra::{Dim, Matrix, RawStorage};
use numpy::{PyArray1, PyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};

use crate::batch;
use crate::conversion::{
    array_out, array_with, float_array, mat_out, mat3, rows_all, shape_str, vec_out, vec3, vector,
};
use crate::conversion::{write_matrix, write_pose};
use crate::error::{self, kin_err};

/// A serial-chain robot: the built-in SCHUNK LWA4, a DH table or a URDF chain.
///
/// Conventions: SI units; ``q`` has one entry per joint (rad, or m for a prismatic
/// joint); Jacobians are 6×n, world-aligned (Pinocchio's ``LOCAL_WORLD_ALIGNED``), rows
/// ``vx vy vz wx wy wz``; link ``k`` (1..=n) is moved by joint ``k``, link 0 is the base.
/// Inputs may be float or int numpy arrays, lists or tuples; outputs are new float64 arrays.
/// Every ``*_batch`` method takes ``(N, n)`` arrays, releases the GIL and uses all cores.
///
/// >>> import lwa4
/// >>> r = lwa4.Robot.lwa4()
/// >>> r.dof
/// 7
/// >>> [round(float(x), 6) for x in r.tool_position([0, 0, 0, 0, 0, 0, 0])]
/// [0.0, 0.0, 1.020948]
/// >>> round(r.manipulability(lwa4.LWA4_Q0), 6)
/// 0.039849
#[pyclass(module = "lwa4", name = "Robot", frozen)]
pub struct PyRobot {
    dof: usize,
    model: RwLock<Arc<Robot>>,
    ws: Mutex<Workspace>,
}

type Array<'py> = Bound<'py, PyArrayDyn<f64>>;
type Vector1<'py> = Bound<'py, PyArray1<f64>>;

impl PyRobot {
    /// Wraps a model (and allocates its workspace).
    pub fn new(robot: Robot) -> Self {
        PyRobot { dof: robot.dof(), ws: Mutex::new(Workspace::new(&robot)), model: RwLock::new(Arc::new(robot)) }
    }

    /// The current model (a cheap `Arc` clone; the lock is released on return).
    pub fn model(&self) -> Arc<Robot> {
        match self.model.read() {
            Ok(g) => Arc::clone(&g),
            Err(poisoned) => Arc::clone(&poisoned.into_inner()),
        }
    }

    /// Runs `f` with the model and a workspace: the shared one when free, else a
    /// temporary one (see the module docs).
    fn with_ws<T>(&self, f: impl FnOnce(&Robot, &mut Workspace) -> T) -> T {
        let model = self.model();
        match self.ws.try_lock() {
            Ok(mut ws) => f(&model, &mut ws),
            // A panic never happens while the lock is held; if it did, the workspace is
            // scratch that every call overwrites, so it is still fine to use.
            Err(TryLockError::Poisoned(p)) => f(&model, &mut p.into_inner()),
            Err(TryLockError::WouldBlock) => f(&model, &mut Workspace::new(&model)),
        }
    }

    /// The body of the per-call methods: reads the `(n,)` inputs in order ([`vector`]; the
    /// first bad one raises), then runs `f(robot, ws, inputs)` with [`Self::with_ws`].
    fn call<const K: usize, T>(
        &self,
        inputs: [(&Bound<'_, PyAny>, &str); K],
        f: impl FnOnce(&Robot, &mut Workspace, [&[f64]; K]) -> Result<T, KinError>,
    ) -> PyResult<T> {
        let mut failed = None;
        let read = inputs.map(|(ob, what)| match failed {
            Some(_) => None,
            None => vector(ob, what, self.dof).map_err(|e| failed = Some(e)).ok(),
        });
        if let Some(e) = failed {
            return Err(e);
        }
        let slices = read.each_ref().map(|v| v.as_ref().map_or(&[][..], |v| v.as_slice()));
        self.with_ws(|r, ws| f(r, ws, slices).map_err(kin_err))
    }

    /// The body of every `*_batch` method: reads the `(N, n)` inputs in order (the first
    /// sets N, [`rows_all`]), runs `f(robot, ws, rows, out)` on every row ([`batch::run`])
    /// and returns the results shaped `(N, *row_shape)` (`&[]`: one float a row).
    fn batch<'py, const K: usize>(
        &self,
        py: Python<'py>,
        inputs: [(&Bound<'py, PyAny>, &str); K],
        row_shape: &[usize],
        f: impl Fn(&Robot, &mut Workspace, [&[f64]; K], &mut [f64]) -> Result<(), KinError> + Sync + Send,
    ) -> PyResult<Array<'py>> {
        let out_width = row_shape.iter().product();
        let (rows_n, data) = rows_all(inputs, self.dof, out_width)?;
        let out = batch::run(py, &self.model(), rows_n, data.each_ref().map(|d| (&d[..], self.dof)), out_width, f)?;
        let mut shape = [rows_n; 4];
        shape[1..=row_shape.len()].copy_from_slice(row_shape);
        array_out(py, &shape[..=row_shape.len()], out)
    }

    /// Replaces the model by a modified copy; on error the model is unchanged.
    fn update(&self, f: impl FnOnce(&mut Robot) -> Result<(), KinError>) -> PyResult<()> {
        let mut robot = (*self.model()).clone();
        f(&mut robot).map_err(kin_err)?;
        let mut guard = match self.model.write() {
            Ok(g) => g,
            Err(poisoned) => poisoned.into_inner(),
        };
        *guard = Arc::new(robot);
        Ok(())
    }

    /// Reads a link argument: an index (0 = base; its range is checked by the `lwa4_kin`
    /// call it goes to) or a link name.
    fn link_arg(&self, model: &Robot, link: &Bound<'_, PyAny>) -> PyResult<usize> {
        if let Ok(name) = link.cast::<PyString>() {
            return model.link_index(name.to_str()?).map_err(kin_err);
        }
        index_arg(link, "link")
    }

    /// Reads a joint argument: an index `0..n` or a joint name (`Robot::check_joint`,
    /// `Robot::joint_index`).
    fn joint_arg(&self, model: &Robot, joint: &Bound<'_, PyAny>) -> PyResult<usize> {
        if let Ok(name) = joint.cast::<PyString>() {
            return model.joint_index(name.to_str()?).map_err(kin_err);
        }
        let c = index_arg(joint, "joint")?;
        model.check_joint(c).map_err(kin_err)?;
        Ok(c)
    }
}

/// A non-negative integer index (not a bool).
fn index_arg(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    if ob.is_instance_of::<PyBool>() {
        return Err(error::input(format!("{what}: expected an index or a name, got a bool")));
    }
    let i: i64 = ob.extract().map_err(|_| {
        error::input(format!(
            "{what}: expected an index or a name, got {}",
            ob.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        ))
    })?;
    usize::try_from(i).map_err(|_| error::model(format!("{what} index {i} is negative")))
}

/// The `joint_types` argument of `from_dh`: a list (any sequence but a string) of names.
fn joint_type_list(ob: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let wrong = || {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "joint_types: expected a list of 'revolute' or 'prismatic', one per dh row, got {}",
            crate::conversion::type_name(ob)
        ))
    };
    if ob.is_instance_of::<pyo3::types::PyString>() {
        return Err(wrong());
    }
    ob.extract::<Vec<String>>().map_err(|_| wrong())
}

fn urdf_options(
    base: Option<String>,
    tip: Option<String>,
    tool_offset: Option<&Bound<'_, PyAny>>,
    locked: Option<std::collections::BTreeMap<String, f64>>,
    drop_locked: bool,
    clearance_geometry: &str,
) -> PyResult<UrdfOptions> {
    let tool_offset = match tool_offset {
        Some(t) => vec3(t, "tool_offset")?,
        None => Vec3::zeros(),
    };
    let locked = locked.unwrap_or_default().into_iter().collect();
    let clearance_geometry =
        lwa4_ctrl::names::parse("clearance_geometry", clearance_geometry).map_err(crate::error::ctrl_err)?;
    Ok(UrdfOptions { base, tip, tool_offset, locked, drop_locked, clearance_geometry })
}

/// Reads and loads a URDF file with its report (the `from_urdf*` and `urdf_info` calls).
/// Reads and loads the URDF file `path` (a str or os.PathLike; anything else is a
/// `TypeError` that says so), for ``from_urdf``, ``from_urdf_with_report`` and ``urdf_info``.
fn load_urdf_file(path: &Bound<'_, PyAny>, opts: &UrdfOptions) -> PyResult<(Robot, lwa4_kin::UrdfReport)> {
    let path: std::path::PathBuf = path.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "path: expected the path of a URDF file (str or os.PathLike), got {}",
            crate::conversion::type_name(path)
        ))
    })?;
    let shown = path.display().to_string();
    let xml = std::fs::read_to_string(&path).map_err(|e| error::io(&shown, &e))?;
    Robot::from_urdf_str_with_report(&xml, opts).map_err(kin_err)
}

/// What the URDF loader makes of a file, as a dict (the report ``lwa4 urdf-info FILE
/// --json`` prints): ``robot``, ``base``, ``tip``, ``joints`` (name, type, limits,
/// ``<dynamics>`` damping and friction), ``links`` (each chain body's mass and the URDF
/// links merged into it), ``locked`` (joints locked, with the mass they carry),
/// ``dropped`` (subtrees left out, with their mass), ``moving_mass``, ``base_mass``,
/// ``outside_mass``, ``clearance_geometry`` and ``clearance`` (per body: the link geometry
/// clearances use, ``primitives`` or ``capsules``, with the ``<collision>`` primitives
/// and meshes) and ``warnings``. Arguments as ``Robot.from_urdf``.
#[pyfunction]
#[pyo3(signature = (path, base=None, tip=None, tool_offset=None, locked=None, drop_locked=false, clearance_geometry="primitives"))]
#[allow(clippy::too_many_arguments)] // one per Python keyword
pub fn urdf_info<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
    base: Option<String>,
    tip: Option<String>,
    tool_offset: Option<&Bound<'py, PyAny>>,
    locked: Option<std::collections::BTreeMap<String, f64>>,
    drop_locked: bool,
    clearance_geometry: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let opts = urdf_options(base, tip, tool_offset, locked, drop_locked, clearance_geometry)?;
    let (_, report) = load_urdf_file(path, &opts)?;
    crate::conversion::to_py(py, &report, "urdf report")
}

#[pymethods]
impl PyRobot {
    // ----------------------------------------------------------------- construction

    /// The built-in SCHUNK LWA4 (7 revolute joints): thesis Table 4.1 kinematics, tool
    /// point 0.0757 m along z of DH frame 7 (eq. 4.7), lwa4's documented inertias and the
    /// LWA4D joint limits. Link frames are the DH frames 0..7.
    #[staticmethod]
    fn lwa4() -> Self {
        PyRobot::new(Robot::lwa4())
    }

    /// Loads the serial chain of a URDF file.
    ///
    /// ``base``/``tip``: link names bounding the chain (default: the root link, and the
    /// only leaf below it; a branching URDF needs ``tip``). Fixed joints are merged;
    /// subtrees hanging off the chain through moving joints (fingers, a head) are locked
    /// at 0, or at the positions of ``locked`` (a dict joint name → rad or m; a chain
    /// joint listed there becomes fixed), and merged, as Pinocchio's ``buildReducedModel``
    /// does; ``drop_locked=True`` leaves them out instead. The tool point is the origin
    /// of the tip link plus ``tool_offset`` (3,), given in the tip link's frame (default:
    /// zero). ``clearance_geometry``: the link geometry obstacle clearances use,
    /// ``"primitives"`` (the URDF's ``<collision>`` spheres, boxes, cylinders and capsules
    /// where a body has them; capsules for bodies with meshes or nothing) or
    /// ``"capsules"`` (the segments between link frames everywhere). ``lwa4.urdf_info``
    /// says what was merged, locked and dropped, and what clearances use.
    ///
    /// Raises ``FileNotFoundError`` (or another ``OSError``) if the file cannot be read,
    /// ``lwa4.UrdfError`` if it is not a URDF lwa4 can model (xacro included: expand it
    /// first), ``lwa4.UnknownLinkError`` for an unknown ``base`` or ``tip``,
    /// ``lwa4.InertiaError`` for an unphysical link that enters the dynamics,
    /// ``lwa4.ParameterError`` for a bad ``locked`` entry.
    #[staticmethod]
    #[pyo3(signature = (path, base=None, tip=None, tool_offset=None, locked=None, drop_locked=false, clearance_geometry="primitives"))]
    fn from_urdf(
        path: &Bound<'_, PyAny>,
        base: Option<String>,
        tip: Option<String>,
        tool_offset: Option<&Bound<'_, PyAny>>,
        locked: Option<std::collections::BTreeMap<String, f64>>,
        drop_locked: bool,
        clearance_geometry: &str,
    ) -> PyResult<Self> {
        let opts = urdf_options(base, tip, tool_offset, locked, drop_locked, clearance_geometry)?;
        load_urdf_file(path, &opts).map(|(r, _)| PyRobot::new(r))
    }

    /// ``from_urdf`` with the loader's report: ``(robot, report)``, the report the dict
    /// ``lwa4.urdf_info`` returns.
    #[staticmethod]
    #[pyo3(signature = (path, base=None, tip=None, tool_offset=None, locked=None, drop_locked=false, clearance_geometry="primitives"))]
    #[allow(clippy::too_many_arguments)] // one per Python keyword
    fn from_urdf_with_report<'py>(
        py: Python<'py>,
        path: &Bound<'py, PyAny>,
        base: Option<String>,
        tip: Option<String>,
        tool_offset: Option<&Bound<'py, PyAny>>,
        locked: Option<std::collections::BTreeMap<String, f64>>,
        drop_locked: bool,
        clearance_geometry: &str,
    ) -> PyResult<(Self, Bound<'py, PyAny>)> {
        let opts = urdf_options(base, tip, tool_offset, locked, drop_locked, clearance_geometry)?;
        let (r, report) = load_urdf_file(path, &opts)?;
        Ok((PyRobot::new(r), crate::conversion::to_py(py, &report, "urdf report")?))
    }

    /// Loads the serial chain of URDF text (see ``from_urdf``).
    #[staticmethod]
    #[pyo3(signature = (xml, base=None, tip=None, tool_offset=None, locked=None, drop_locked=false, clearance_geometry="primitives"))]
    fn from_urdf_string(
        xml: &str,
        base: Option<String>,
        tip: Option<String>,
        tool_offset: Option<&Bound<'_, PyAny>>,
        locked: Option<std::collections::BTreeMap<String, f64>>,
        drop_locked: bool,
        clearance_geometry: &str,
    ) -> PyResult<Self> {
        let opts = urdf_options(base, tip, tool_offset, locked, drop_locked, clearance_geometry)?;
        Robot::from_urdf_str(xml, &opts).map(PyRobot::new).map_err(kin_err)
    }

    /// A robot from a standard DH table (thesis eq. 3.8).
    ///
    /// ``dh``: (n, 3) rows ``(d, a, alpha)``, or (n, 4) rows ``(d, a, alpha, theta)``
    /// (m, m, rad, rad). ``theta`` is the joint angle at q = 0 (revolute) or the fixed
    /// angle (prismatic), ``d`` the offset at q = 0 for a prismatic joint.
    /// ``joint_types``: ``"revolute"`` (default) or ``"prismatic"`` per row.
    /// ``tool_offset`` (3,): the tool point in DH frame n (default: its origin).
    /// Links are massless and joints unlimited until ``set_inertia``/``set_limits``.
    #[staticmethod]
    #[pyo3(signature = (dh, tool_offset=None, joint_types=None))]
    fn from_dh(
        dh: &Bound<'_, PyAny>,
        tool_offset: Option<&Bound<'_, PyAny>>,
        joint_types: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let joint_types = joint_types.filter(|t| !t.is_none()).map(joint_type_list).transpose()?;
        let a = float_array(dh, "dh")?;
        let shape = a.shape().to_vec();
        if shape.len() != 2 || !(shape[1] == 3 || shape[1] == 4) {
            return Err(error::dimension(format!("dh: expected shape (n, 3) or (n, 4), got {}", shape_str(&shape))));
        }
        if let Some(t) = &joint_types
            && t.len() != shape[0]
        {
            return Err(error::dimension(format!(
                "joint_types: expected {} entries (one per dh row), got {}",
                shape[0],
                t.len()
            )));
        }
        let v = a.as_array();
        let mut table = Vec::with_capacity(shape[0]);
        for k in 0..shape[0] {
            let kind = match joint_types.as_ref().map(|t| t[k].as_str()) {
                None | Some("revolute") => JointKind::Revolute,
                Some("prismatic") => JointKind::Prismatic,
                Some(other) => {
                    return Err(error::input(format!(
                        "joint_types[{k}]: expected 'revolute' or 'prismatic', got '{other}'"
                    )));
                }
            };
            let theta = if shape[1] == 4 { v[[k, 3]] } else { 0.0 };
            table.push(DhRow { kind, d: v[[k, 0]], a: v[[k, 1]], alpha: v[[k, 2]], theta });
        }
        let tool = match tool_offset {
            Some(t) => vec3(t, "tool_offset")?,
            None => Vec3::zeros(),
        };
        Robot::from_dh(&table, tool).map(PyRobot::new).map_err(kin_err)
    }

    /// This robot as URDF text: one link per body plus a fixed ``tool`` link at the tool
    /// point. Loading it back gives the same kinematics and dynamics.
    fn to_urdf(&self) -> String {
        self.model().to_urdf()
    }

    /// A copy whose every link mass and inertia is scaled by ``factor`` > 0.
    fn with_scaled_masses(&self, factor: f64) -> PyResult<Self> {
        self.model().with_scaled_masses(factor).map(PyRobot::new).map_err(kin_err)
    }

    /// An independent copy (setters on one do not affect the other).
    fn copy(&self) -> Self {
        PyRobot::new((*self.model()).clone())
    }

    fn __copy__(&self) -> Self {
        self.copy()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.copy()
    }

    /// The model's exact bytes: every stored field bit for bit (joint placements, axes,
    /// limits, link frames and inertias, tool, gravity), whatever made the model — the
    /// built-in arm, a DH table, a URDF with merged or locked bodies, a mass-scaled copy,
    /// the setters. ``Robot.from_bytes`` gives the same model back; a Robot pickles so.
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        Ok(pyo3::types::PyBytes::new(py, &crate::pickle::robot_bytes(&self.model())?))
    }

    /// The model of ``to_bytes``'s bytes, bit for bit. Bytes that are not a Robot's (cut,
    /// altered, another class or format version) raise ``lwa4.InputError``; a model that
    /// fails a check (an unphysical inertia, bad limits, a non-unit axis) raises its class
    /// (``lwa4.InertiaError``, ``lwa4.ParameterError``, ...).
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        crate::pickle::robot_from_bytes(data).map(PyRobot::new)
    }

    /// Pickles as ``Robot.from_bytes(self.to_bytes())`` (exact).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        crate::pickle::reduce(py.get_type::<PyRobot>().getattr("from_bytes")?, (self.to_bytes(py)?,))
    }

    fn __repr__(&self) -> String {
        let m = self.model();
        format!("Robot(name={:?}, dof={}, base={:?}, tool={:?})", m.name(), m.dof(), m.base_name(), m.tool_name())
    }

    // ------------------------------------------------------------------- properties

    /// Number of joints n.
    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }

    /// Robot name.
    #[getter]
    fn name(&self) -> String {
        self.model().name().to_string()
    }

    /// Name of the base link (frame 0).
    #[getter]
    fn base_name(&self) -> String {
        self.model().base_name().to_string()
    }

    /// Name of the frame the tool point is attached to (the URDF tip link).
    #[getter]
    fn tool_name(&self) -> String {
        self.model().tool_name().to_string()
    }

    /// Link names: the base first, then links 1..n (n + 1 names).
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model().link_names()
    }

    /// Joint names in chain order (n names).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model().joint_names()
    }

    /// ``"revolute"`` or ``"prismatic"`` for each joint.
    #[getter]
    fn joint_types(&self) -> Vec<String> {
        self.model().joints().iter().map(|j| crate::conversion::enum_name(&j.kind)).collect()
    }

    /// Gravity vector (3,) in the base frame, m/s² (default (0, 0, −9.81)). Settable.
    #[getter]
    fn get_gravity_vector<'py>(&self, py: Python<'py>) -> Vector1<'py> {
        vec_out(py, self.model().gravity().as_slice())
    }

    #[setter]
    fn set_gravity_vector(&self, g: &Bound<'_, PyAny>) -> PyResult<()> {
        let g = vec3(g, "gravity_vector")?;
        self.update(|r| r.set_gravity(g))
    }

    /// Tool offset (3,), m, in the tool frame (the tip link, or DH frame n). Settable.
    #[getter]
    fn get_tool_offset<'py>(&self, py: Python<'py>) -> Vector1<'py> {
        vec_out(py, self.model().tool_offset().as_slice())
    }

    #[setter]
    fn set_tool_offset(&self, t: &Bound<'_, PyAny>) -> PyResult<()> {
        let t = vec3(t, "tool_offset")?;
        self.update(|r| r.set_tool_offset(t))
    }

    /// Lower position limits (n,), rad or m (−inf where unlimited).
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Vector1<'py> {
        PyArray1::from_iter(py, self.model().joints().iter().map(|j| j.limits.lower))
    }

    /// Upper position limits (n,), rad or m (inf where unlimited).
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Vector1<'py> {
        PyArray1::from_iter(py, self.model().joints().iter().map(|j| j.limits.upper))
    }

    /// Speed limits |q̇| (n,), rad/s or m/s (inf where unlimited).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Vector1<'py> {
        PyArray1::from_iter(py, self.model().joints().iter().map(|j| j.limits.velocity))
    }

    /// Effort limits |τ| (n,), N·m or N (inf where unlimited).
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Vector1<'py> {
        PyArray1::from_iter(py, self.model().joints().iter().map(|j| j.limits.effort))
    }

    /// Total mass of the moving links, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model().total_mass()
    }

    /// Index (0 = base, k = link k) of the link called ``name``.
    fn link_index(&self, name: &str) -> PyResult<usize> {
        self.model().link_index(name).map_err(kin_err)
    }

    /// Sets the limits of one joint (index 0..n or name); ``None`` keeps a value, ``inf``
    /// removes a limit.
    #[pyo3(signature = (joint, lower=None, upper=None, velocity=None, effort=None))]
    fn set_limits(
        &self,
        joint: &Bound<'_, PyAny>,
        lower: Option<f64>,
        upper: Option<f64>,
        velocity: Option<f64>,
        effort: Option<f64>,
    ) -> PyResult<()> {
        let c = self.joint_arg(&self.model(), joint)?;
        self.update(|r| {
            let mut lim = r.joints()[c].limits;
            lim.lower = lower.unwrap_or(lim.lower);
            lim.upper = upper.unwrap_or(lim.upper);
            lim.velocity = velocity.unwrap_or(lim.velocity);
            lim.effort = effort.unwrap_or(lim.effort);
            r.set_limits(c, lim)
        })
    }

    /// Inertia of link ``link`` (1..n, or a name) in its link frame: ``(mass, com, I)``
    /// with ``mass`` in kg, ``com`` (3,) in m and ``I`` (3, 3) in kg·m² about the centre of
    /// mass, axes of the link frame.
    fn inertia<'py>(&self, py: Python<'py>, link: &Bound<'py, PyAny>) -> PyResult<(f64, Vector1<'py>, Array<'py>)> {
        let m = self.model();
        let k = self.link_arg(&m, link)?;
        let i = m.inertia(k).map_err(kin_err)?;
        Ok((i.mass, vec_out(py, i.com.as_slice()), mat_out(py, &i.inertia)?))
    }

    /// Sets the inertia of link ``link`` (1..n, or a name), given in its link frame (see
    /// ``inertia``). Mass must be positive and ``I`` symmetric positive definite (or
    /// everything zero: a massless link).
    fn set_inertia(
        &self,
        link: &Bound<'_, PyAny>,
        mass: f64,
        com: &Bound<'_, PyAny>,
        inertia: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let k = self.link_arg(&self.model(), link)?;
        let com = vec3(com, "com")?;
        let tensor = mat3(inertia, "inertia")?;
        let i = Inertia::new(mass, com, tensor).map_err(kin_err)?;
        self.update(|r| r.set_inertia(k, i))
    }

    // ------------------------------------------------------------------- kinematics
    //
    // Deliberate repetition (kinematics, dynamics, measures): pyo3 needs one method per
    // Python name, each with its own signature and docstring; what they share (reading the
    // inputs, the workspace, the error mapping) is `PyRobot::call`.

    /// World position (3,) of the tool point (thesis eq. 4.7), m.
    fn tool_position<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Vector1<'py>> {
        self.call([(q, "q")], |r, ws, [q]| Ok(vec_out(py, lwa4_kin::tool_position(r, ws, q)?.as_slice())))
    }

    /// World poses of the base and every link frame: (n + 1, 4, 4) homogeneous matrices,
    /// base first. For the built-in LWA4 these are the DH frames 0..7.
    fn link_poses<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        let q = vector(q, "q", self.dof)?;
        let n = self.dof;
        self.with_ws(|r, ws| {
            let poses = lwa4_kin::link_poses(r, ws, q.as_slice()).map_err(kin_err)?;
            array_with(py, &[n + 1, 4, 4], |out| {
                for (k, pose) in poses.iter().enumerate() {
                    write_pose(pose, &mut out[16 * k..16 * (k + 1)]);
                }
            })
        })
    }

    /// Tool Jacobian (6, n), world-aligned, rows vx vy vz wx wy wz (thesis eq. 4.8–4.15).
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        let q = vector(q, "q", self.dof)?;
        self.with_ws(|r, ws| mat_out(py, lwa4_kin::tool_jacobian(r, ws, q.as_slice()).map_err(kin_err)?))
    }

    /// Time derivative J̇ (6, n) of the world-aligned tool Jacobian at (q, q̇): the tool's
    /// classical acceleration is ``J q̈ + J̇ q̇`` (thesis eq. 5.3).
    fn jacobian_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Array<'py>> {
        let q = vector(q, "q", self.dof)?;
        let qd = vector(qd, "qd", self.dof)?;
        self.with_ws(|r, ws| {
            mat_out(py, lwa4_kin::tool_jacobian_dot(r, ws, q.as_slice(), qd.as_slice()).map_err(kin_err)?)
        })
    }

    /// ``J̇ q̇`` (6,): the tool's classical linear acceleration and link n's angular
    /// acceleration when q̈ = 0 (computed by an acceleration pass, not from J̇).
    fn jdot_qd<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<Vector1<'py>> {
        self.call([(q, "q"), (qd, "qd")], |r, ws, [q, qd]| {
            Ok(vec_out(py, lwa4_kin::tool_jdot_qd(r, ws, q, qd)?.as_slice()))
        })
    }

    /// Jacobian (6, n), world-aligned, of the point ``point`` (3,) given in the frame of
    /// link ``link`` (0..n or a name; 0 = base gives zeros).
    fn point_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: &Bound<'py, PyAny>,
        point: &Bound<'py, PyAny>,
    ) -> PyResult<Array<'py>> {
        let q = vector(q, "q", self.dof)?;
        let k = self.link_arg(&self.model(), link)?;
        let p = vec3(point, "point")?;
        self.with_ws(|r, ws| mat_out(py, lwa4_kin::point_jacobian(r, ws, q.as_slice(), k, &p).map_err(kin_err)?))
    }

    /// J̇ (6, n) of the point ``point`` fixed on link ``link`` (see ``point_jacobian``).
    fn point_jacobian_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        link: &Bound<'py, PyAny>,
        point: &Bound<'py, PyAny>,
    ) -> PyResult<Array<'py>> {
        let q = vector(q, "q", self.dof)?;
        let qd = vector(qd, "qd", self.dof)?;
        let k = self.link_arg(&self.model(), link)?;
        let p = vec3(point, "point")?;
        self.with_ws(|r, ws| {
            mat_out(py, lwa4_kin::point_jacobian_dot(r, ws, q.as_slice(), qd.as_slice(), k, &p).map_err(kin_err)?)
        })
    }

    // --------------------------------------------------------------------- dynamics

    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q) (n,), N·m (thesis eq. 4.34), by the
    /// recursive Newton–Euler algorithm.
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Vector1<'py>> {
        self.call([(q, "q"), (qd, "qd"), (qdd, "qdd")], |r, ws, [q, qd, qdd]| {
            Ok(vec_out(py, lwa4_kin::rnea(r, ws, q, qd, qdd)?.as_slice()))
        })
    }

    /// Nonlinear effects C(q, q̇) q̇ + G(q) (n,) = ``rnea(q, qd, 0)``.
    fn bias<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<Vector1<'py>> {
        self.call([(q, "q"), (qd, "qd")], |r, ws, [q, qd]| Ok(vec_out(py, lwa4_kin::bias(r, ws, q, qd)?.as_slice())))
    }

    /// Coriolis and centrifugal torques C(q, q̇) q̇ (n,), without gravity.
    fn coriolis<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<Vector1<'py>> {
        self.call([(q, "q"), (qd, "qd")], |r, ws, [q, qd]| {
            Ok(vec_out(py, lwa4_kin::coriolis(r, ws, q, qd)?.as_slice()))
        })
    }

    /// Gravity torques G(q) (n,), N·m (thesis eq. 4.32): the torques that hold the arm still.
    fn gravity<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Vector1<'py>> {
        self.call([(q, "q")], |r, ws, [q]| Ok(vec_out(py, lwa4_kin::gravity(r, ws, q)?.as_slice())))
    }

    /// Time derivative of the gravity torques, Ġ = (∂G/∂q) q̇ (n,).
    fn gravity_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Vector1<'py>> {
        self.call([(q, "q"), (qd, "qd")], |r, ws, [q, qd]| {
            Ok(vec_out(py, lwa4_kin::gravity_dot(r, ws, q, qd)?.as_slice()))
        })
    }

    /// Joint-space mass matrix M(q) (n, n), symmetric (thesis eq. 4.21), by the composite
    /// rigid body algorithm.
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        let q = vector(q, "q", self.dof)?;
        self.with_ws(|r, ws| mat_out(py, lwa4_kin::crba(r, ws, q.as_slice()).map_err(kin_err)?))
    }

    /// Forward dynamics q̈ = M⁻¹ (τ − C q̇ − G) (n,) (thesis eq. 5.8 without friction), by
    /// the articulated-body algorithm (Featherstone 2008, ch. 7; Pinocchio's ``aba``), O(n),
    /// without forming M. Raises ``lwa4.SingularError`` if M is not positive definite
    /// (massless links).
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Vector1<'py>> {
        self.call([(q, "q"), (qd, "qd"), (tau, "tau")], |r, ws, [q, qd, tau]| {
            Ok(vec_out(py, lwa4_kin::forward_dynamics(r, ws, q, qd, tau)?.as_slice()))
        })
    }

    /// Kinetic energy ½ q̇ᵀ M(q) q̇, J.
    fn kinetic_energy(&self, q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.call([(q, "q"), (qd, "qd")], |r, ws, [q, qd]| lwa4_kin::kinetic_energy(r, ws, q, qd))
    }

    /// Potential energy −Σ m_k gᵀ c_k, J (zero at the base height; ∂P/∂q = G(q)).
    fn potential_energy(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.call([(q, "q")], |r, ws, [q]| lwa4_kin::potential_energy(r, ws, q))
    }

    // --------------------------------------------------------------------- measures

    /// Manipulability w = √det(J Jᵀ) of the 3×n position Jacobian (thesis eq. 5.27).
    fn manipulability(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.call([(q, "q")], |r, ws, [q]| lwa4_kin::manipulability(r, ws, q))
    }

    /// Analytic gradient ∂w/∂q (n,) of the manipulability, from the kinematic Hessian.
    /// Raises ``lwa4.SingularError`` where w = 0 (use ``det_jjt_gradient`` there).
    fn manipulability_gradient<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Vector1<'py>> {
        self.call([(q, "q")], |r, ws, [q]| Ok(vec_out(py, lwa4_kin::manipulability_gradient(r, ws, q)?.as_slice())))
    }

    /// Time derivative d/dt ∂w/∂q (n,) at (q, q̇). Raises ``lwa4.SingularError`` where w = 0.
    fn manipulability_gradient_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Vector1<'py>> {
        self.call([(q, "q"), (qd, "qd")], |r, ws, [q, qd]| {
            Ok(vec_out(py, lwa4_kin::manipulability_gradient_dot(r, ws, q, qd)?.as_slice()))
        })
    }

    /// det(J Jᵀ) of the 3×n position Jacobian (thesis eq. 5.29 without its gain).
    fn det_jjt(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.call([(q, "q")], |r, ws, [q]| lwa4_kin::det_jjt(r, ws, q))
    }

    /// Analytic gradient ∂det(J Jᵀ)/∂q (n,), defined everywhere.
    fn det_jjt_gradient<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Vector1<'py>> {
        self.call([(q, "q")], |r, ws, [q]| Ok(vec_out(py, lwa4_kin::det_jjt_gradient(r, ws, q)?.as_slice())))
    }

    /// Time derivative d/dt ∂det(J Jᵀ)/∂q (n,) at (q, q̇).
    fn det_jjt_gradient_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Vector1<'py>> {
        self.call([(q, "q"), (qd, "qd")], |r, ws, [q, qd]| {
            Ok(vec_out(py, lwa4_kin::det_jjt_gradient_dot(r, ws, q, qd)?.as_slice()))
        })
    }

    /// Task-compatibility index uᵀ J Jᵀ u (thesis eq. 5.34 without its gain) for the
    /// direction ``u`` (3,) (normalised; zero raises ``lwa4.ParameterError``).
    fn compatibility(&self, q: &Bound<'_, PyAny>, u: &Bound<'_, PyAny>) -> PyResult<f64> {
        let q = vector(q, "q", self.dof)?;
        let u = vec3(u, "u")?;
        self.with_ws(|r, ws| lwa4_kin::compatibility(r, ws, q.as_slice(), &u).map_err(kin_err))
    }

    /// Analytic gradient ∂(uᵀ J Jᵀ u)/∂q (n,).
    fn compatibility_gradient<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Vector1<'py>> {
        let q = vector(q, "q", self.dof)?;
        let u = vec3(u, "u")?;
        self.with_ws(|r, ws| {
            let g = lwa4_kin::compatibility_gradient(r, ws, q.as_slice(), &u).map_err(kin_err)?;
            Ok(vec_out(py, g.as_slice()))
        })
    }

    /// Time derivative d/dt ∂(uᵀ J Jᵀ u)/∂q (n,) at (q, q̇).
    fn compatibility_gradient_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Vector1<'py>> {
        let q = vector(q, "q", self.dof)?;
        let qd = vector(qd, "qd", self.dof)?;
        let u = vec3(u, "u")?;
        self.with_ws(|r, ws| {
            let g = lwa4_kin::compatibility_gradient_dot(r, ws, q.as_slice(), qd.as_slice(), &u).map_err(kin_err)?;
            Ok(vec_out(py, g.as_slice()))
        })
    }

    // ------------------------------------------------------------------------ batch
    //
    // Deliberate repetition: pyo3 needs one method per Python name (its own signature and
    // docstring); everything they share is in `PyRobot::batch` and `put`/`put_matrix`.

    /// ``tool_position`` for every row of ``q`` (N, n): (N, 3).
    fn tool_position_batch<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q")], &[3], |r, ws, [q], o| put(o, lwa4_kin::tool_position(r, ws, q)?.as_slice()))
    }

    /// ``link_poses`` for every row of ``q`` (N, n): (N, n + 1, 4, 4).
    fn link_poses_batch<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q")], &[self.dof + 1, 4, 4], |r, ws, [q], o| {
            for (k, pose) in lwa4_kin::link_poses(r, ws, q)?.iter().enumerate() {
                write_pose(pose, &mut o[16 * k..16 * (k + 1)]);
            }
            Ok(())
        })
    }

    /// ``jacobian`` for every row of ``q`` (N, n): (N, 6, n).
    fn jacobian_batch<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q")], &[6, self.dof], |r, ws, [q], o| put_matrix(o, lwa4_kin::tool_jacobian(r, ws, q)?))
    }

    /// ``jacobian_dot`` for every row of ``q``, ``qd`` (N, n): (N, 6, n).
    fn jacobian_dot_batch<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q"), (qd, "qd")], &[6, self.dof], |r, ws, [q, qd], o| {
            put_matrix(o, lwa4_kin::tool_jacobian_dot(r, ws, q, qd)?)
        })
    }

    /// ``jdot_qd`` for every row of ``q``, ``qd`` (N, n): (N, 6).
    fn jdot_qd_batch<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q"), (qd, "qd")], &[6], |r, ws, [q, qd], o| {
            put(o, lwa4_kin::tool_jdot_qd(r, ws, q, qd)?.as_slice())
        })
    }

    /// ``rnea`` for every row of ``q``, ``qd``, ``qdd`` (N, n): (N, n).
    fn rnea_batch<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q"), (qd, "qd"), (qdd, "qdd")], &[self.dof], |r, ws, [q, qd, qdd], o| {
            put(o, lwa4_kin::rnea(r, ws, q, qd, qdd)?.as_slice())
        })
    }

    /// ``bias`` for every row of ``q``, ``qd`` (N, n): (N, n).
    fn bias_batch<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q"), (qd, "qd")], &[self.dof], |r, ws, [q, qd], o| {
            put(o, lwa4_kin::bias(r, ws, q, qd)?.as_slice())
        })
    }

    /// ``gravity`` for every row of ``q`` (N, n): (N, n).
    fn gravity_batch<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q")], &[self.dof], |r, ws, [q], o| put(o, lwa4_kin::gravity(r, ws, q)?.as_slice()))
    }

    /// ``mass_matrix`` for every row of ``q`` (N, n): (N, n, n).
    fn mass_matrix_batch<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q")], &[self.dof, self.dof], |r, ws, [q], o| put_matrix(o, lwa4_kin::crba(r, ws, q)?))
    }

    /// ``forward_dynamics`` (the articulated-body algorithm) for every row of ``q``, ``qd``,
    /// ``tau`` (N, n): (N, n).
    fn forward_dynamics_batch<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q"), (qd, "qd"), (tau, "tau")], &[self.dof], |r, ws, [q, qd, tau], o| {
            put(o, lwa4_kin::forward_dynamics(r, ws, q, qd, tau)?.as_slice())
        })
    }

    /// ``kinetic_energy`` for every row of ``q``, ``qd`` (N, n): (N,).
    fn kinetic_energy_batch<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q"), (qd, "qd")], &[], |r, ws, [q, qd], o| {
            put(o, &[lwa4_kin::kinetic_energy(r, ws, q, qd)?])
        })
    }

    /// ``manipulability`` for every row of ``q`` (N, n): (N,).
    fn manipulability_batch<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q")], &[], |r, ws, [q], o| put(o, &[lwa4_kin::manipulability(r, ws, q)?]))
    }

    /// ``manipulability_gradient`` for every row of ``q`` (N, n): (N, n). Raises
    /// ``lwa4.SingularError`` naming the first singular row.
    fn manipulability_gradient_batch<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q")], &[self.dof], |r, ws, [q], o| {
            put(o, lwa4_kin::manipulability_gradient(r, ws, q)?.as_slice())
        })
    }

    /// ``det_jjt_gradient`` for every row of ``q`` (N, n): (N, n).
    fn det_jjt_gradient_batch<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
        self.batch(py, [(q, "q")], &[self.dof], |r, ws, [q], o| {
            put(o, lwa4_kin::det_jjt_gradient(r, ws, q)?.as_slice())
        })
    }
}

/// Writes one batch row's result (so that a batch closure is one expression).
fn put(o: &mut [f64], v: &[f64]) -> Result<(), KinError> {
    o.copy_from_slice(v);
    Ok(())
}

/// Writes one batch row's matrix result, row-major.
fn put_matrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    o: &mut [f64],
    m: &Matrix<f64, R, C, S>,
) -> Result<(), KinError> {
    write_matrix(m, o);
    Ok(())
}
