//! Tasks on a frame fixed on a link: position (any subset of axes), orientation, pose.

// The algorithms index several arrays with one row/column index, as the equations do.
#![allow(clippy::needless_range_loop)]

use std::sync::Arc;

use lwa4_kin::frame::{BodyFrame, frame_jacobian_dot_from_state, frame_jacobian_from_state, frame_pose_from_state};
use lwa4_kin::math::{Iso3, Jacobian, Vec3};
use lwa4_kin::{Robot, Workspace};

use super::orientation::{OrientationReference, orientation_error, quat_of};
use super::{TaskRows, jd_qd6};
use crate::controller::check_gain;
use crate::error::{CtrlError, Result};
use crate::trajectory::Trajectory;

/// Where a task's frame sits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrameTarget {
    /// The robot's tool frame (the thesis's tool point, eq. 4.7; axes of the tip link / DH
    /// frame n).
    Tool,
    /// The frame `L_link · offset` on link `link` (0 = base, 1..=n; `offset` in the link
    /// frame `L_link`, for the LWA4 DH frame `link`). A tool offset is a translation here.
    Link {
        /// Link index.
        link: usize,
        /// Pose of the task frame in the link frame.
        offset: Iso3,
    },
}

impl FrameTarget {
    fn resolve(&self, robot: &Robot) -> Result<BodyFrame> {
        Ok(match self {
            FrameTarget::Tool => BodyFrame::tool(robot),
            FrameTarget::Link { link, offset } => BodyFrame::on_link(robot, *link, offset)?,
        })
    }
}

/// Shared state of a frame task: the resolved frame and its 6×n `J`, `J̇`.
#[derive(Debug, Clone)]
struct FrameState {
    frame: Option<BodyFrame>,
    j: Jacobian,
    jd: Jacobian,
}

impl FrameState {
    fn new() -> FrameState {
        FrameState { frame: None, j: Jacobian::zeros(0), jd: Jacobian::zeros(0) }
    }

    fn prepare(&mut self, robot: &Robot, target: &FrameTarget) -> Result<()> {
        self.frame = Some(target.resolve(robot)?);
        self.j = Jacobian::zeros(robot.dof());
        self.jd = Jacobian::zeros(robot.dof());
        Ok(())
    }

    /// World rotation and origin; fills `J`, `J̇`; returns `J̇ q̇` (6) too.
    fn update(&mut self, ws: &Workspace, qd: &[f64]) -> (lwa4_kin::math::Mat3, Vec3, [f64; 6]) {
        let f = self.frame.expect("prepared");
        let (r, p) = frame_pose_from_state(ws, &f);
        frame_jacobian_from_state(ws, f.link, &p, &mut self.j);
        frame_jacobian_dot_from_state(ws, f.link, &p, &mut self.jd);
        (r, p, jd_qd6(&self.jd, qd))
    }
}

/// Copies row `src` of the 6×n `j`, `jd` into row `dst` of the level buffers.
#[inline]
fn copy_row(j: &Jacobian, jd: &Jacobian, src: usize, r: &mut TaskRows<'_>, dst: usize) {
    for c in 0..j.ncols() {
        r.j[(dst, c)] = j[(src, c)];
        r.j_dot[(dst, c)] = jd[(src, c)];
    }
}

/// Position of a point on a link: `e = x_d − x` on the selected axes (thesis eq. 5.9 for
/// the tool point and all three axes).
#[derive(Debug, Clone)]
pub struct PositionTask {
    /// The point (the frame's origin).
    pub target: FrameTarget,
    /// Which world axes (x, y, z) the task controls (e.g. only z: a height).
    pub axes: [bool; 3],
    /// The reference `x_d(t)` (only the selected components are used).
    pub reference: Arc<dyn Trajectory>,
    /// Diagonal of `K_p` (per world axis), 1/s².
    pub kp: Vec3,
    /// Diagonal of `K_v`, 1/s.
    pub kv: Vec3,
    state: FrameState,
}

impl PositionTask {
    /// A position task (all gains per world axis).
    pub fn new(target: FrameTarget, axes: [bool; 3], reference: Arc<dyn Trajectory>, kp: Vec3, kv: Vec3) -> Self {
        PositionTask { target, axes, reference, kp, kv, state: FrameState::new() }
    }

    /// Number of selected axes.
    pub fn dim(&self) -> usize {
        self.axes.iter().filter(|a| **a).count()
    }

    pub(super) fn prepare(&mut self, robot: &Robot) -> Result<()> {
        if self.dim() == 0 {
            return Err(CtrlError::InvalidParameter {
                what: "position task axes",
                reason: "select at least one axis".into(),
            });
        }
        check_gain("kp", self.kp.as_slice())?;
        check_gain("kv", self.kv.as_slice())?;
        self.state.prepare(robot, &self.target)
    }

    pub(super) fn evaluate(&mut self, ws: &Workspace, t: f64, qd: &[f64], mut r: TaskRows<'_>) {
        let (_, x, jdqd) = self.state.update(ws, qd);
        let sp = self.reference.sample(t);
        let row0 = r.row;
        linear_rows(&self.state, &x, &jdqd, &sp, self.axes, &self.kp, &self.kv, qd, &mut r, row0);
    }
}

/// Orientation of a frame (quaternion error, see [`super::orientation`]).
#[derive(Debug, Clone)]
pub struct OrientationTask {
    /// The frame.
    pub target: FrameTarget,
    /// `Q_d(t)`.
    pub reference: OrientationReference,
    /// Scalar `k_p` (scalar for the convergence property of [`super::orientation`]), 1/s².
    pub kp: f64,
    /// Diagonal of `K_v` (world axes), 1/s.
    pub kv: Vec3,
    state: FrameState,
}

impl OrientationTask {
    /// An orientation task.
    pub fn new(target: FrameTarget, reference: OrientationReference, kp: f64, kv: Vec3) -> Self {
        OrientationTask { target, reference, kp, kv, state: FrameState::new() }
    }

    pub(super) fn prepare(&mut self, robot: &Robot) -> Result<()> {
        check_gain("kp", &[self.kp])?;
        check_gain("kv", self.kv.as_slice())?;
        self.state.prepare(robot, &self.target)
    }

    pub(super) fn evaluate(&mut self, ws: &Workspace, t: f64, qd: &[f64], mut r: TaskRows<'_>) {
        let (rot, _, jdqd) = self.state.update(ws, qd);
        let row0 = r.row;
        angular_rows(&self.state, &rot, &self.reference, t, self.kp, &self.kv, qd, &jdqd, &mut r, row0);
    }
}

/// The position rows of the selected `axes` from `row0` on (position and pose tasks): J
/// and J̇ rows, e = x_d − x, ė = ẋ_d − J q̇ and a = ẍ_d + K_v ė + K_p e − (J̇q̇)_k — the same
/// operations, in the same order, as `crate::main_task::task_command` (eq. 5.9).
#[allow(clippy::too_many_arguments)]
fn linear_rows(
    st: &FrameState,
    x: &Vec3,
    jdqd: &[f64; 6],
    sp: &crate::trajectory::Setpoint,
    axes: [bool; 3],
    kp: &Vec3,
    kv: &Vec3,
    qd: &[f64],
    r: &mut TaskRows<'_>,
    row0: usize,
) {
    for (row, k) in (row0..).zip((0..3).filter(|&k| axes[k])) {
        copy_row(&st.j, &st.jd, k, r, row);
        let mut xd = 0.0;
        for c in 0..qd.len() {
            xd += st.j[(k, c)] * qd[c];
        }
        let e = sp.x[k] - x[k];
        let ed = sp.x_dot[k] - xd;
        r.e[row] = e;
        r.e_dot[row] = ed;
        r.a[row] = sp.x_ddot[k] + kv[k] * ed + kp[k] * e - jdqd[k];
    }
}

#[allow(clippy::too_many_arguments)]
#[inline]
fn angular_rows(
    st: &FrameState,
    rot: &lwa4_kin::math::Mat3,
    reference: &OrientationReference,
    t: f64,
    kp: f64,
    kv: &Vec3,
    qd: &[f64],
    jdqd: &[f64; 6],
    r: &mut TaskRows<'_>,
    row0: usize,
) {
    let sp = reference.sample(t);
    let (e_o, _) = orientation_error(&sp.q, &quat_of(rot));
    for k in 0..3 {
        let row = row0 + k;
        copy_row(&st.j, &st.jd, 3 + k, r, row);
        let mut w = 0.0;
        for c in 0..qd.len() {
            w += st.j[(3 + k, c)] * qd[c];
        }
        let dw = sp.w[k] - w;
        r.e[row] = e_o[k];
        r.e_dot[row] = dw;
        r.a[row] = sp.w_dot[k] + kv[k] * dw + kp * e_o[k] - jdqd[3 + k];
    }
}

/// Pose of a frame: position rows (x, y, z) then orientation rows.
#[derive(Debug, Clone)]
pub struct PoseTask {
    /// The frame (tool offset included).
    pub target: FrameTarget,
    /// Origin reference `x_d(t)`.
    pub position: Arc<dyn Trajectory>,
    /// Orientation reference `Q_d(t)`.
    pub orientation: OrientationReference,
    /// Position `K_p` (diagonal), 1/s².
    pub kp: Vec3,
    /// Position `K_v` (diagonal), 1/s.
    pub kv: Vec3,
    /// Orientation `k_p` (scalar), 1/s².
    pub kp_rot: f64,
    /// Orientation `K_v` (diagonal), 1/s.
    pub kv_rot: Vec3,
    state: FrameState,
}

impl PoseTask {
    /// A pose task.
    pub fn new(
        target: FrameTarget,
        position: Arc<dyn Trajectory>,
        orientation: OrientationReference,
        kp: Vec3,
        kv: Vec3,
        kp_rot: f64,
        kv_rot: Vec3,
    ) -> Self {
        PoseTask { target, position, orientation, kp, kv, kp_rot, kv_rot, state: FrameState::new() }
    }

    pub(super) fn prepare(&mut self, robot: &Robot) -> Result<()> {
        check_gain("kp", self.kp.as_slice())?;
        check_gain("kv", self.kv.as_slice())?;
        check_gain("kp_rot", &[self.kp_rot])?;
        check_gain("kv_rot", self.kv_rot.as_slice())?;
        self.state.prepare(robot, &self.target)
    }

    pub(super) fn evaluate(&mut self, ws: &Workspace, t: f64, qd: &[f64], mut r: TaskRows<'_>) {
        let (rot, x, jdqd) = self.state.update(ws, qd);
        let sp = self.position.sample(t);
        let row0 = r.row;
        linear_rows(&self.state, &x, &jdqd, &sp, [true; 3], &self.kp, &self.kv, qd, &mut r, row0);
        let row0 = r.row + 3;
        angular_rows(&self.state, &rot, &self.orientation, t, self.kp_rot, &self.kv_rot, qd, &jdqd, &mut r, row0);
    }
}
