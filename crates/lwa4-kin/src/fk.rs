//! Forward kinematics: world poses of every body, joint axes and the tool point.
//!
//! Thesis eq. 4.3–4.7 compose one homogeneous transform per link,
//! `H^(0,n) = H^(0,1) H^(1,2) ⋯ H^(n−1,n)`, and the tool point is
//! `P = H^(0,7) [0 0 P_e 1]ᵀ` (eq. 4.7). Here the pass runs over the body frames of
//! [`crate::robot`]: `B_k = B_{k−1} · placement_k · motion_k(q_k)`.
//!
//! # Staged use
//!
//! [`forward_kinematics`] and [`forward_velocity`] fill the position and velocity stages of
//! the [`Workspace`]; the `*_from_state` functions of the other modules then reuse them
//! without recomputing (MuJoCo's `mj_fwdPosition`/`mj_fwdVelocity`). Every convenience
//! function that takes `q` runs the stages itself.
//!
//! The staged functions trust their caller, for speed: the workspace must be the robot's
//! (built by `Workspace::new(&robot)`) and hold the stages they read, slices must have
//! length n and link indices be ≤ n. They check nothing (except
//! [`crate::forward_dynamics_from_state`] and [`crate::forward_dynamics_crba_from_state`],
//! which return a `Result` anyway) and panic on an
//! out-of-range index; the checked functions taking `q` are the safe entry points.

use crate::error::{Result, check_result, check_vec};
use crate::math::{Iso3, Vec3, iso_from};
use crate::robot::{JointKind, Robot};
use crate::spatial::Motion;
use crate::workspace::Workspace;

/// Position stage: fills `ws.rot`, `ws.pos`, `ws.axis`, `ws.motion` and `ws.tool` for
/// configuration `q` (length n, finite).
pub fn forward_kinematics(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Result<()> {
    checked_position_stage(robot, ws, q, &[])
}

/// The entry of every checked function taking `q`: checks the workspace, `q`, then each
/// `(name, slice)` of `also` in order (n finite entries each), and runs the position stage
/// at `q` (nothing is computed when a check fails).
pub(crate) fn checked_position_stage(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    also: &[(&'static str, &[f64])],
) -> Result<()> {
    ws.check(robot)?;
    check_vec("q", q, robot.dof())?;
    for &(what, v) in also {
        check_vec(what, v, robot.dof())?;
    }
    forward_kinematics_unchecked(robot, ws, q);
    Ok(())
}

/// [`forward_kinematics`] without the argument checks (`q.len()` must be `n`).
pub(crate) fn forward_kinematics_unchecked(robot: &Robot, ws: &mut Workspace, q: &[f64]) {
    let n = robot.dof();
    ws.rot[0] = nalgebra::Matrix3::identity();
    ws.pos[0] = Vec3::zeros();
    for c in 0..n {
        let jc = &robot.cache[c];
        let (r_prev, p_prev) = (ws.rot[c], ws.pos[c]);
        // Joint frame in world: B_{k−1} · placement_k; its axis z_k (thesis eq. 4.9).
        let p_joint = p_prev + r_prev * jc.trans;
        let z = r_prev * jc.axis;
        ws.axis[c] = z;
        match robot.joints[c].kind {
            JointKind::Revolute => {
                // B_k = B_{k−1} · P · Rot(a, q_k), Rodrigues folded into P (see JointCache).
                let (s, co) = q[c].sin_cos();
                ws.rot[c + 1] = r_prev * (jc.rot + jc.pk * s + jc.pk2 * (1.0 - co));
                ws.pos[c + 1] = p_joint;
                // S = (z, o × z): unit rotation about the line through o along z.
                ws.motion[c] = Motion { w: z, v: p_joint.cross(&z) };
            }
            JointKind::Prismatic => {
                ws.rot[c + 1] = r_prev * jc.rot;
                ws.pos[c + 1] = p_joint + z * q[c];
                ws.motion[c] = Motion { w: Vec3::zeros(), v: z };
            }
        }
    }
    ws.tool = ws.pos[n] + ws.rot[n] * robot.tool_point_body;
}

/// Velocity stage: fills `ws.vel` (spatial body velocities) for joint velocities `qd`.
/// Requires [`forward_kinematics`] to have run for the current `q`.
///
/// `v_k = v_{k−1} + S_k q̇_k` (Featherstone eq. 3.34, world coordinates).
pub fn forward_velocity(robot: &Robot, ws: &mut Workspace, qd: &[f64]) -> Result<()> {
    ws.check(robot)?;
    check_vec("qd", qd, robot.dof())?;
    forward_velocity_unchecked(robot, ws, qd);
    Ok(())
}

pub(crate) fn forward_velocity_unchecked(robot: &Robot, ws: &mut Workspace, qd: &[f64]) {
    ws.vel[0] = Motion::ZERO;
    for c in 0..robot.dof() {
        ws.vel[c + 1] = ws.vel[c].add(&ws.motion[c].scaled(qd[c]));
    }
}

/// World position of the tool point for configuration `q` (thesis eq. 4.7).
pub fn tool_position(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Result<Vec3> {
    forward_kinematics(robot, ws, q)?;
    check_result("tool_position", ws.tool.as_slice())?;
    Ok(ws.tool)
}

/// World poses of the base and every link frame `L_k` (n + 1 entries: base first), for
/// configuration `q`. For the built-in LWA4 these are the thesis's DH frames 0..7.
pub fn link_poses<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w [Iso3]> {
    forward_kinematics(robot, ws, q)?;
    link_poses_from_state(robot, ws);
    for pose in &ws.link_pose {
        check_result("link_poses", pose.translation.vector.as_slice())?;
    }
    Ok(&ws.link_pose)
}

/// Link frames from the position stage already in `ws` (see [`link_poses`]).
pub fn link_poses_from_state<'w>(robot: &Robot, ws: &'w mut Workspace) -> &'w [Iso3] {
    ws.link_pose[0] = Iso3::identity();
    for (k, jc) in robot.cache.iter().enumerate() {
        let b = k + 1;
        let r = ws.rot[b] * jc.frame_rot;
        let p = ws.pos[b] + ws.rot[b] * jc.frame_trans;
        ws.link_pose[b] = iso_from(&r, &p);
    }
    &ws.link_pose
}

/// World origin of link frame `L_k` from the position stage (`k = 0` is the base), without
/// building the whole pose: `O_k` of the thesis.
#[inline]
pub fn link_origin_from_state(robot: &Robot, ws: &Workspace, k: usize) -> Vec3 {
    if k == 0 {
        return Vec3::zeros();
    }
    ws.pos[k] + ws.rot[k] * robot.cache[k - 1].frame_trans
}
