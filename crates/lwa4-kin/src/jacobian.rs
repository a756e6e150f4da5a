//! Geometric point Jacobians and their time derivatives.
//!
//! Thesis eq. 4.8–4.15: `ẋ = J q̇` with `J = [J_v; J_ω]`, linear rows first. lwa4's
//! Jacobians are **world-aligned**: they give the classical velocity of a point and the
//! angular velocity of its link, both in base coordinates (Pinocchio's
//! `LOCAL_WORLD_ALIGNED`). For joint `j` with spatial axis `S_j = (ω_j, v_j)`:
//!
//! `J[:, j] = (v_j + ω_j × p, ω_j)` for joints up to the point's link, 0 after it,
//!
//! i.e. `z_j × (p − o_j)` and `z_j` for a revolute joint, `z_j` and 0 for a prismatic one.
//!
//! `J̇` is the plain time derivative of that matrix (classical, not spatial, acceleration):
//! with `Ṡ_j = v_body × S_j`, `J̇[:, j] = (Ṡ_v + Ṡ_ω × p + ω_j × ṗ, Ṡ_ω)`, so that the
//! classical acceleration of the point is `p̈ = J q̈ + J̇ q̇` (thesis eq. 5.3).

use nalgebra::Vector6;

use crate::error::{Result, check_vec};
use crate::fk::{checked_position_stage, forward_kinematics, forward_velocity_unchecked};
use crate::math::{Jacobian, Vec3, set_col};
use crate::robot::Robot;
use crate::spatial::Motion;
use crate::workspace::Workspace;

/// Writes the Jacobian of the world point `p` fixed on link `link` into `out`.
#[inline]
pub(crate) fn fill_point_jacobian(motion: &[Motion], link: usize, p: &Vec3, out: &mut Jacobian) {
    for (c, s) in motion.iter().enumerate() {
        if c < link {
            set_col(out, c, &s.point_velocity(p), &s.w);
        } else {
            set_col(out, c, &Vec3::zeros(), &Vec3::zeros());
        }
    }
}

/// Writes `J̇` of the world point `p` on link `link`, moving with velocity `pd`, into `out`.
#[inline]
pub(crate) fn fill_point_jacobian_dot(
    motion: &[Motion],
    vel: &[Motion],
    link: usize,
    p: &Vec3,
    pd: &Vec3,
    out: &mut Jacobian,
) {
    for (c, s) in motion.iter().enumerate() {
        if c < link {
            // Ṡ = v × S with v the velocity of the body the axis is fixed in.
            let sd = vel[c + 1].cross_motion(s);
            let lin = sd.point_velocity(p) + s.w.cross(pd);
            set_col(out, c, &lin, &sd.w);
        } else {
            set_col(out, c, &Vec3::zeros(), &Vec3::zeros());
        }
    }
}

/// Tool Jacobian (6×n, world-aligned) from the position stage in `ws`.
pub fn tool_jacobian_from_state<'w>(robot: &Robot, ws: &'w mut Workspace) -> &'w Jacobian {
    let n = robot.dof();
    fill_point_jacobian(&ws.motion, n, &ws.tool, &mut ws.jacobian);
    &ws.jacobian
}

/// Tool Jacobian (6×n, world-aligned, rows vx vy vz wx wy wz) at `q`.
pub fn tool_jacobian<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w Jacobian> {
    forward_kinematics(robot, ws, q)?;
    Ok(tool_jacobian_from_state(robot, ws))
}

/// Jacobian of the world point `p` fixed on link `link` (0 = base gives zeros), from the
/// position stage in `ws`, written to `ws.point_jacobian`. `link` must be ≤ n.
pub fn point_jacobian_from_state<'w>(ws: &'w mut Workspace, link: usize, p: &Vec3) -> &'w Jacobian {
    fill_point_jacobian(&ws.motion, link, p, &mut ws.point_jacobian);
    &ws.point_jacobian
}

/// Jacobian (6×n, world-aligned) of the point `point` given in the link frame `L_link`
/// of link `link` (0 = base, 1..=n), at `q`.
pub fn point_jacobian<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    link: usize,
    point: &Vec3,
) -> Result<&'w Jacobian> {
    let p = point_world(robot, ws, q, link, point)?;
    Ok(point_jacobian_from_state(ws, link, &p))
}

/// Runs forward kinematics and returns the world position of `point` (in `L_link`).
fn point_world(robot: &Robot, ws: &mut Workspace, q: &[f64], link: usize, point: &Vec3) -> Result<Vec3> {
    if link != 0 {
        robot.check_link(link)?;
    }
    crate::error::check_finite("point", point.as_slice())?;
    forward_kinematics(robot, ws, q)?;
    Ok(if link == 0 {
        *point
    } else {
        let f = &robot.links[link - 1].frame;
        ws.pos[link] + ws.rot[link] * f.transform_point(&(*point).into()).coords
    })
}

/// `J̇` of the world point `p` on link `link` moving with world velocity `pd`, from the
/// position and velocity stages in `ws`, into `ws.point_jacobian_dot`.
///
/// For a point fixed on the link, `pd = ws.vel[link].point_velocity(p)`; a point that
/// slides over the link (the critical point of obstacle avoidance) passes its own velocity.
pub fn point_jacobian_dot_from_state<'w>(ws: &'w mut Workspace, link: usize, p: &Vec3, pd: &Vec3) -> &'w Jacobian {
    fill_point_jacobian_dot(&ws.motion, &ws.vel, link, p, pd, &mut ws.point_jacobian_dot);
    &ws.point_jacobian_dot
}

/// `J̇` (6×n) of the point `point` (in `L_link`) fixed on link `link`, at `(q, q̇)`.
pub fn point_jacobian_dot<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    link: usize,
    point: &Vec3,
) -> Result<&'w Jacobian> {
    check_vec("qd", qd, robot.dof())?;
    let p = point_world(robot, ws, q, link, point)?;
    forward_velocity_unchecked(robot, ws, qd);
    let pd = ws.vel[link].point_velocity(&p);
    Ok(point_jacobian_dot_from_state(ws, link, &p, &pd))
}

/// Tool `J̇` from the position and velocity stages in `ws`, into `ws.jacobian_dot`.
pub fn tool_jacobian_dot_from_state<'w>(robot: &Robot, ws: &'w mut Workspace) -> &'w Jacobian {
    let n = robot.dof();
    let pd = ws.vel[n].point_velocity(&ws.tool);
    fill_point_jacobian_dot(&ws.motion, &ws.vel, n, &ws.tool, &pd, &mut ws.jacobian_dot);
    &ws.jacobian_dot
}

/// Time derivative `J̇` (6×n) of the world-aligned tool Jacobian at `(q, q̇)`.
pub fn tool_jacobian_dot<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64], qd: &[f64]) -> Result<&'w Jacobian> {
    checked_position_stage(robot, ws, q, &[("qd", qd)])?;
    forward_velocity_unchecked(robot, ws, qd);
    Ok(tool_jacobian_dot_from_state(robot, ws))
}

/// `J̇ q̇` of the tool point: its classical linear acceleration and the angular
/// acceleration of link n when `q̈ = 0`, as `(ax, ay, az, αx, αy, αz)`.
///
/// Computed by an acceleration pass, `a_k = a_{k−1} + v_k × S_k q̇_k`, and
/// `p̈ = a_v + a_ω × p + ω × ṗ` — independently of [`tool_jacobian_dot`], which the tests
/// use as a cross-check.
pub fn tool_jdot_qd(robot: &Robot, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> Result<Vector6<f64>> {
    checked_position_stage(robot, ws, q, &[("qd", qd)])?;
    forward_velocity_unchecked(robot, ws, qd);
    Ok(tool_jdot_qd_from_state(robot, ws, qd))
}

/// [`tool_jdot_qd`] from the position and velocity stages in `ws` (fills `ws.acc`).
pub fn tool_jdot_qd_from_state(robot: &Robot, ws: &mut Workspace, qd: &[f64]) -> Vector6<f64> {
    let n = robot.dof();
    ws.acc[0] = Motion::ZERO;
    for c in 0..n {
        let sqd = ws.motion[c].scaled(qd[c]);
        ws.acc[c + 1] = ws.acc[c].add(&ws.vel[c + 1].cross_motion(&sqd));
    }
    let p = ws.tool;
    let v = ws.vel[n];
    let a = ws.acc[n];
    let lin = a.point_velocity(&p) + v.w.cross(&v.point_velocity(&p));
    Vector6::new(lin.x, lin.y, lin.z, a.w.x, a.w.y, a.w.z)
}
