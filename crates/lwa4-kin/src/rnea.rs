//! Recursive Newton–Euler inverse dynamics, `τ = RNEA(q, q̇, q̈)`.
//!
//! Featherstone, *Rigid Body Dynamics Algorithms* (2008), §5.3, in world coordinates. It
//! evaluates the left side of thesis eq. 4.34 / 5.8 without friction or disturbance,
//! `τ = M(q) q̈ + C(q, q̇) q̇ + G(q)`, in O(n):
//!
//! - forward pass, base to tip: `v_k = v_{k−1} + S_k q̇_k`,
//!   `a_k = a_{k−1} + S_k q̈_k + v_k × S_k q̇_k`, with gravity as a base acceleration
//!   `a_0 = (0, −g)`; body force `f_k = I_k a_k + v_k ×* I_k v_k`;
//! - backward pass, tip to base: `τ_k = S_kᵀ f_k`, `f_{k−1} += f_k`.

use nalgebra::DVector;

use crate::error::{Result, check_result};
use crate::fk::checked_position_stage;
use crate::inertia::Inertia;
use crate::math::{Mat3, Vec3};
use crate::robot::Robot;
use crate::spatial::{Force, Motion};
use crate::workspace::Workspace;

/// Spatial momentum `I m` of a body (about the world origin) moving with `m = (ω, v_O)`,
/// without forming its world spatial inertia: with `c` the world centre of mass and `R` the
/// body rotation, `p = mass (v_O + ω × c)`, `L_O = R I_c Rᵀ ω + c × p`
/// (Featherstone 2008, eq. 2.62–2.63, shifted to the world origin).
#[inline(always)]
pub(crate) fn momentum(body: &Inertia, r: &Mat3, c: &Vec3, m: &Motion) -> Force {
    let p = (m.v + m.w.cross(c)) * body.mass;
    Force { n: r * (body.inertia * r.tr_mul(&m.w)) + c.cross(&p), f: p }
}

/// Forward pass (velocities, accelerations, body forces) and backward pass (joint
/// torques) over the position stage in `ws`. `gravity` switches the base acceleration.
/// Fills `ws.vel`, `ws.acc`, `ws.force` and `ws.tau`.
pub(crate) fn rnea_from_state(robot: &Robot, ws: &mut Workspace, qd: &[f64], qdd: Option<&[f64]>, gravity: bool) {
    let n = robot.dof();
    // RneaForwardStep, with gravity as a base acceleration a_0 = (0, −g).
    ws.vel[0] = Motion::ZERO;
    ws.acc[0] = Motion { w: Vec3::zeros(), v: if gravity { -robot.gravity } else { Vec3::zeros() } };
    for c in 0..n {
        let b = c + 1;
        let s = ws.motion[c];
        // v_k = v_{k−1} + S_k q̇_k
        let sqd = s.scaled(qd[c]);
        let v = ws.vel[b - 1].add(&sqd);
        // a_k = a_{k−1} + S_k q̈_k + v_k × S_k q̇_k
        let mut a = ws.acc[b - 1].add(&v.cross_motion(&sqd));
        if let Some(qdd) = qdd {
            a = a.add(&s.scaled(qdd[c]));
        }
        ws.vel[b] = v;
        ws.acc[b] = a;
        // f_k = I_k a_k + v_k ×* I_k v_k
        let body = &robot.links[c].inertia_body;
        let r = &ws.rot[b];
        let com = ws.pos[b] + r * body.com;
        let mut f = momentum(body, r, &com, &a);
        f.add_assign(&v.cross_force(&momentum(body, r, &com, &v)));
        ws.force[b] = f;
    }
    // RneaBackwardStep: τ_k = S_kᵀ f_k, f_{k−1} += f_k.
    ws.force[0] = Force::ZERO;
    for c in (0..n).rev() {
        let b = c + 1;
        ws.tau[c] = ws.motion[c].dot(&ws.force[b]);
        let f = ws.force[b];
        ws.force[b - 1].add_assign(&f);
    }
}

/// Inverse dynamics: joint torques `τ` that produce accelerations `qdd` at `(q, qd)`,
/// gravity included (thesis eq. 4.34). Result in `ws.tau`.
pub fn rnea<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<&'w DVector<f64>> {
    checked_position_stage(robot, ws, q, &[("qd", qd), ("qdd", qdd)])?;
    rnea_from_state(robot, ws, qd, Some(qdd), true);
    check_result("rnea", ws.tau.as_slice())?;
    Ok(&ws.tau)
}

/// Nonlinear effects `C(q, q̇) q̇ + G(q)` = `RNEA(q, q̇, 0)`. Result in `ws.tau`.
pub fn bias<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64], qd: &[f64]) -> Result<&'w DVector<f64>> {
    checked_position_stage(robot, ws, q, &[("qd", qd)])?;
    rnea_from_state(robot, ws, qd, None, true);
    check_result("bias", ws.tau.as_slice())?;
    Ok(&ws.tau)
}

/// [`bias`] from the position stage in `ws` (`qd` of length n). Result in `ws.tau`.
pub fn bias_from_state<'w>(robot: &Robot, ws: &'w mut Workspace, qd: &[f64]) -> &'w DVector<f64> {
    rnea_from_state(robot, ws, qd, None, true);
    &ws.tau
}

/// Coriolis and centrifugal torques `C(q, q̇) q̇` alone (no gravity). Result in `ws.tau`.
pub fn coriolis<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64], qd: &[f64]) -> Result<&'w DVector<f64>> {
    checked_position_stage(robot, ws, q, &[("qd", qd)])?;
    rnea_from_state(robot, ws, qd, None, false);
    check_result("coriolis", ws.tau.as_slice())?;
    Ok(&ws.tau)
}
