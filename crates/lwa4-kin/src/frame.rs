//! Frames fixed on any link: world pose, 6×n Jacobian, its classical time derivative and
//! `J̇ q̇`, for the task stack of `lwa4-ctrl` (position, orientation and pose tasks on any
//! link, not only the tool point).
//!
//! A [`BodyFrame`] is a frame rigidly attached to link `k` (0 = base), stored as its pose
//! `(R_f, t_f)` in the body frame `B_k` of [`crate::robot`]. Its world pose is
//! `R = R_{B_k} R_f`, `p = o_{B_k} + R_{B_k} t_f` (thesis eq. 4.3–4.7 for the tool).
//!
//! The Jacobian is the world-aligned one of [`crate::jacobian`] (Pinocchio's
//! `LOCAL_WORLD_ALIGNED`): rows `v` (the classical velocity of the frame origin) then `ω`
//! (the angular velocity of link `k`); its time derivative is the *classical* one, so that
//! `(p̈, ω̇) = J q̈ + J̇ q̇` — the second derivative of the origin and the derivative of the
//! angular velocity — and **not** the spatial acceleration `(a_O, α)` that Pinocchio's
//! `getFrameAcceleration` returns (which lacks `ω × v`; stack-of-tasks/pinocchio#1205).
//! [`velocity_product_from_state`] computes the same `J̇ q̇` by an independent acceleration
//! pass; the tests compare both and check them against Pinocchio and central differences.

use crate::jacobian::{fill_point_jacobian, fill_point_jacobian_dot};
use crate::math::{Iso3, Jacobian, Mat3, Vec3, iso_rot};
use crate::robot::Robot;
use crate::spatial::Motion;
use crate::workspace::Workspace;
use crate::{KinError, Result};

/// A frame fixed on link `link` (0 = base, 1..=n), as its pose in the body frame `B_link`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyFrame {
    /// The link the frame is fixed on (0 = base).
    pub link: usize,
    /// Rotation of the frame in `B_link`.
    pub rot: Mat3,
    /// Origin of the frame in `B_link`, m.
    pub trans: Vec3,
}

impl BodyFrame {
    /// The robot's tool frame: the tool frame's axes (the tip link, or DH frame n) with the
    /// origin at the tool point. Its world origin is bitwise `Workspace::tool`.
    pub fn tool(robot: &Robot) -> BodyFrame {
        BodyFrame { link: robot.dof(), rot: iso_rot(&robot.tool_frame), trans: robot.tool_point_body }
    }

    /// The frame `L_link · offset` (`offset` given in the link frame `L_link` of
    /// [`crate::robot`]; for the built-in LWA4 DH frame `link`). `link` ≤ n.
    pub fn on_link(robot: &Robot, link: usize, offset: &Iso3) -> Result<BodyFrame> {
        crate::error::check_finite("frame offset", offset.translation.vector.as_slice())?;
        crate::error::check_finite("frame offset", offset.rotation.coords.as_slice())?;
        if link == 0 {
            return Ok(BodyFrame { link, rot: iso_rot(offset), trans: offset.translation.vector });
        }
        if link > robot.dof() {
            return Err(KinError::InvalidModel(format!("link index {link} out of range (0..={})", robot.dof())));
        }
        let f = robot.links[link - 1].frame * offset;
        Ok(BodyFrame { link, rot: iso_rot(&f), trans: f.translation.vector })
    }
}

/// World rotation and origin of `f` from the position stage in `ws`
/// ([`crate::forward_kinematics`]).
#[inline]
pub fn frame_pose_from_state(ws: &Workspace, f: &BodyFrame) -> (Mat3, Vec3) {
    let r = ws.rot[f.link];
    (r * f.rot, ws.pos[f.link] + r * f.trans)
}

/// The 6×n world-aligned Jacobian of a frame on link `link` whose world origin is `p`
/// (from [`frame_pose_from_state`]), written into `out` (6×n). Position stage needed.
#[inline]
pub fn frame_jacobian_from_state(ws: &Workspace, link: usize, p: &Vec3, out: &mut Jacobian) {
    fill_point_jacobian(&ws.motion, link, p, out);
}

/// The classical time derivative `J̇` (6×n) of [`frame_jacobian_from_state`], written into
/// `out`. Position and velocity stages needed ([`crate::forward_velocity`]).
#[inline]
pub fn frame_jacobian_dot_from_state(ws: &Workspace, link: usize, p: &Vec3, out: &mut Jacobian) {
    let pd = ws.vel[link].point_velocity(p);
    fill_point_jacobian_dot(&ws.motion, &ws.vel, link, p, &pd, out);
}

/// Velocity-product pass: `ws.acc[k]` = the spatial acceleration of body `k` at `q̈ = 0`,
/// `a_k = a_{k−1} + v_k × S_k q̇_k` (Featherstone 2008 eq. 3.34's derivative, world
/// coordinates). Position and velocity stages needed; `qd` of length n.
pub fn velocity_product_from_state(robot: &Robot, ws: &mut Workspace, qd: &[f64]) {
    ws.acc[0] = Motion::ZERO;
    for c in 0..robot.dof() {
        let sqd = ws.motion[c].scaled(qd[c]);
        ws.acc[c + 1] = ws.acc[c].add(&ws.vel[c + 1].cross_motion(&sqd));
    }
}

/// `J̇ q̇` of a frame on `link` with world origin `p`, as (classical linear acceleration of
/// the origin, angular acceleration) at `q̈ = 0`: `p̈ = a_v + a_ω × p + ω × ṗ`, `ω̇ = a_ω`.
/// Needs [`velocity_product_from_state`] first.
#[inline]
pub fn frame_jdot_qd_from_state(ws: &Workspace, link: usize, p: &Vec3) -> (Vec3, Vec3) {
    let v = ws.vel[link];
    let a = ws.acc[link];
    (a.point_velocity(p) + v.w.cross(&v.point_velocity(p)), a.w)
}

/// Checked convenience: world pose, Jacobian, `J̇` and `J̇ q̇` of `f` at `(q, q̇)`. Returns
/// `(R, p, J, J̇, (p̈₀, ω̇₀))` (allocates the two matrices: for tests and set-up, not the hot
/// path).
#[allow(clippy::type_complexity)]
pub fn frame_kinematics(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    f: &BodyFrame,
) -> Result<(Mat3, Vec3, Jacobian, Jacobian, (Vec3, Vec3))> {
    if f.link > robot.dof() {
        return Err(KinError::InvalidModel(format!("link index {} out of range (0..={})", f.link, robot.dof())));
    }
    crate::forward_kinematics(robot, ws, q)?;
    crate::forward_velocity(robot, ws, qd)?;
    let (r, p) = frame_pose_from_state(ws, f);
    let n = robot.dof();
    let mut j = Jacobian::zeros(n);
    let mut jd = Jacobian::zeros(n);
    frame_jacobian_from_state(ws, f.link, &p, &mut j);
    frame_jacobian_dot_from_state(ws, f.link, &p, &mut jd);
    velocity_product_from_state(robot, ws, qd);
    let acc = frame_jdot_qd_from_state(ws, f.link, &p);
    // The API boundary: one finite check over everything handed back.
    crate::error::check_result("frame rotation", r.as_slice())?;
    crate::error::check_result("frame position", p.as_slice())?;
    crate::error::check_result("frame Jacobian", j.as_slice())?;
    crate::error::check_result("frame Jacobian derivative", jd.as_slice())?;
    crate::error::check_result("frame J̇q̇ (linear)", acc.0.as_slice())?;
    crate::error::check_result("frame J̇q̇ (angular)", acc.1.as_slice())?;
    Ok((r, p, j, jd, acc))
}
