//! Tasks for the task stack ([`crate::stack`]): each gives, at `(t, q, q̇)`, its rows of the
//! Jacobian `J_i`, of the classical `J̇_i`, the commanded task acceleration
//! `a_i = ẍ_{d,i} + K_v ė_i + K_p e_i − J̇_i q̇` (thesis eq. 5.9's bracket, generalised), and
//! the error `e_i`, `ė_i`.
//!
//! | task | rows | error | file |
//! |---|---|---|---|
//! | [`PositionTask`]: a point on any link, any subset of x, y, z | 1–3 | `x_d − x` | `position.rs` |
//! | [`OrientationTask`]: a frame on any link | 3 | quaternion error `2 sgn(η̃) ε̃` | `orientation.rs`, `frame.rs` |
//! | [`PoseTask`]: position + orientation of a frame with a tool offset | 6 | both | `frame.rs` |
//! | [`PostureTask`]: joint space `q_ref(t)` | n | `q_ref − q` | `posture.rs` |
//!
//! Jacobians are world-aligned and `J̇` the classical derivative ([`lwa4_kin::frame`]):
//! `J̇ q̇` is the classical acceleration at `q̈ = 0`, not Pinocchio's spatial one
//! (stack-of-tasks/pinocchio#1205). References come with analytic first and second
//! derivatives. Every task owns its 6×n scratch (allocated in [`Task::prepare`]); evaluating
//! allocates nothing.

// The algorithms index several arrays with one row/column index, as the equations do.
#![allow(clippy::needless_range_loop)]

mod frame;
pub mod orientation;
mod posture;
pub mod spec;

pub use frame::{FrameTarget, OrientationTask, PoseTask, PositionTask};
pub use orientation::{
    MAX_SAMPLED_TURN, OrientationReference, OrientationSetpoint, orientation_error, quat_of, rot_vector,
};
pub use posture::{JointReference, PostureTask};
pub use spec::{FrameSpec, LevelSpec, OrientationSpec, PostureSpec, StackSpec, TaskSpec};

use lwa4_kin::{Robot, Workspace};
use nalgebra::{DMatrix, DVector};

use crate::error::Result;

/// The rows a task writes, starting at row `row` of the level's buffers.
#[derive(Debug)]
pub struct TaskRows<'a> {
    /// First row.
    pub row: usize,
    /// Level Jacobian `J` (rows × n).
    pub j: &'a mut DMatrix<f64>,
    /// Level `J̇` (rows × n).
    pub j_dot: &'a mut DMatrix<f64>,
    /// Commanded task acceleration `a = ẍ_d + K_v ė + K_p e − J̇ q̇`.
    pub a: &'a mut DVector<f64>,
    /// Error `e`.
    pub e: &'a mut DVector<f64>,
    /// Error rate `ė`.
    pub e_dot: &'a mut DVector<f64>,
}

/// One task of a stack level.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum Task {
    /// A point on a link, a subset of axes.
    Position(PositionTask),
    /// A frame's orientation.
    Orientation(OrientationTask),
    /// A frame's position and orientation.
    Pose(PoseTask),
    /// Joint positions.
    Posture(PostureTask),
}

impl Task {
    /// Short name (`"position"`, `"orientation"`, `"pose"`, `"posture"`).
    pub fn kind(&self) -> &'static str {
        match self {
            Task::Position(_) => "position",
            Task::Orientation(_) => "orientation",
            Task::Pose(_) => "pose",
            Task::Posture(_) => "posture",
        }
    }

    /// Number of rows for an `n`-joint robot.
    pub fn dim(&self, n: usize) -> usize {
        match self {
            Task::Position(p) => p.dim(),
            Task::Orientation(_) => 3,
            Task::Pose(_) => 6,
            Task::Posture(_) => n,
        }
    }

    /// Binds the task to `robot`: checks links, lengths and gains, allocates scratch.
    pub fn prepare(&mut self, robot: &Robot) -> Result<()> {
        match self {
            Task::Position(p) => p.prepare(robot),
            Task::Orientation(o) => o.prepare(robot),
            Task::Pose(p) => p.prepare(robot),
            Task::Posture(p) => p.prepare(robot),
        }
    }

    /// Writes the task's rows at `(t, q, q̇)`; the position and velocity stages of `ws` must
    /// hold `(q, q̇)` and the task must be prepared (the stack does both). Allocation-free.
    pub(crate) fn evaluate(&mut self, ws: &Workspace, t: f64, q: &[f64], qd: &[f64], rows: TaskRows<'_>) {
        match self {
            Task::Position(p) => p.evaluate(ws, t, qd, rows),
            Task::Orientation(o) => o.evaluate(ws, t, qd, rows),
            Task::Pose(p) => p.evaluate(ws, t, qd, rows),
            Task::Posture(p) => p.evaluate(t, q, qd, rows),
        }
    }
}

/// `out = J̇ q̇` for the 6×n matrix `jd`, summed over columns in order (the same order as
/// [`lwa4_kin::math::j_mul`], so the position rows are bitwise today's controller's).
#[inline]
pub(crate) fn jd_qd6(jd: &lwa4_kin::math::Jacobian, qd: &[f64]) -> [f64; 6] {
    let mut r = [0.0; 6];
    for (c, x) in qd.iter().enumerate() {
        for (k, rk) in r.iter_mut().enumerate() {
            *rk += jd[(k, c)] * x;
        }
    }
    r
}
