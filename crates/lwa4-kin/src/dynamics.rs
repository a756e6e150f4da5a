//! Gravity, forward dynamics and energy.
//!
//! - `G(q)` (thesis eq. 4.32) from the composite masses and first moments alone:
//!   `G_k = S_kᵀ (h^c_k × (−g), −m^c_k g)`, with `m^c_k`, `h^c_k` the mass and first moment
//!   of links k..n.
//! - Forward dynamics by the mass matrix (thesis eq. 5.8 solved for `q̈`, no friction or
//!   disturbance): `q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q))`, `C q̇ + G` by RNEA, `M` by CRBA and
//!   factorised by Cholesky in place ([`forward_dynamics_crba`], O(n³)). `Robot`'s forward
//!   dynamics, [`crate::forward_dynamics`], is the articulated-body algorithm
//!   ([`crate::aba`], O(n)); this route stays for cross-checks and for callers that want
//!   `M`, its factor and the bias left in the workspace.
//! - Energies: `K = ½ q̇ᵀ M q̇` (eq. 4.21), computed body by body as
//!   `½ Σ (m_k |ċ_k|² + ω_kᵀ I_k ω_k)` (eq. 4.20);
//!   `P = −Σ m_k gᵀ c_k` (eq. 4.23).
//!
//! Deviation: thesis eq. 4.22 writes `P_i = gᵀ r_ci m_i` with `g = (0, 0, −9.81)`, which
//! is negative above the base; the potential energy of a body lifted against gravity is
//! `−m gᵀ c`, used here, so that `∂P/∂q = G(q)` holds with the same sign as eq. 4.32.

use nalgebra::{DMatrix, DVector};

use crate::error::{KinError, Result, check_result, check_vec};
use crate::fk::{checked_position_stage, forward_kinematics_unchecked, forward_velocity_unchecked};
use crate::math::Vec3;
use crate::robot::Robot;
use crate::workspace::Workspace;

/// Gravity torques from the position stage in `ws`, into `ws.gravity`.
pub fn gravity_from_state<'w>(robot: &Robot, ws: &'w mut Workspace) -> &'w DVector<f64> {
    let n = robot.dof();
    let a0 = -robot.gravity;
    let mut m = 0.0;
    let mut h = Vec3::zeros();
    for c in (0..n).rev() {
        let b = c + 1;
        let i = &robot.links[c].inertia_body;
        m += i.mass;
        h += (ws.pos[b] + ws.rot[b] * i.com) * i.mass;
        let s = &ws.motion[c];
        ws.gravity[c] = s.w.dot(&h.cross(&a0)) + s.v.dot(&(a0 * m));
    }
    &ws.gravity
}

/// Gravity torques `G(q)` (thesis eq. 4.32): the torques that hold the arm still at `q`.
/// Result in `ws.gravity`.
pub fn gravity<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DVector<f64>> {
    checked_position_stage(robot, ws, q, &[])?;
    gravity_from_state(robot, ws);
    check_result("gravity", ws.gravity.as_slice())?;
    Ok(&ws.gravity)
}

/// Cholesky factorisation `M = L Lᵀ` of the symmetric `m` into the lower triangle of `l`,
/// in place (no allocation). Fails when `m` is not positive definite.
pub fn cholesky_in_place(m: &DMatrix<f64>, l: &mut DMatrix<f64>) -> Result<()> {
    let n = m.nrows();
    for j in 0..n {
        let mut s = m[(j, j)];
        for k in 0..j {
            s -= l[(j, k)] * l[(j, k)];
        }
        if s <= 0.0 || !s.is_finite() {
            return Err(KinError::Singular(format!(
                "mass matrix is not positive definite (pivot {j} = {s:e}); does a link have zero mass and inertia?"
            )));
        }
        let d = s.sqrt();
        l[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / d;
        }
        for i in 0..j {
            l[(i, j)] = 0.0;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place (`x` holds `b` on entry).
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, x: &mut DVector<f64>) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[(i, k)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
}

/// The checks shared by the forward-dynamics entry points ([`crate::forward_dynamics`],
/// [`forward_dynamics_crba`] and their `_from_state` forms): the workspace is `robot`'s,
/// `q` (when given), `qd` and `tau` have n finite entries; then the position stage at `q`.
pub(crate) fn forward_dynamics_inputs(
    robot: &Robot,
    ws: &mut Workspace,
    q: Option<&[f64]>,
    qd: &[f64],
    tau: &[f64],
) -> Result<()> {
    ws.check(robot)?;
    if let Some(q) = q {
        check_vec("q", q, robot.dof())?;
    }
    check_vec("qd", qd, robot.dof())?;
    check_vec("tau", tau, robot.dof())?;
    if let Some(q) = q {
        forward_kinematics_unchecked(robot, ws, q);
    }
    Ok(())
}

/// Forward dynamics by the mass matrix, from the position stage: `q̈ = M⁻¹ (τ − C q̇ − G)`
/// into `ws.qdd` (the same accelerations as [`crate::forward_dynamics_from_state`], to
/// round-off). Also leaves `M` in `ws.mass`, its factor in `ws.chol` and the bias in
/// `ws.tau`. Checks the workspace and `qd`, `tau` (lengths, finite), unlike the other staged
/// functions. Interchangeable with the ABA's form by design: the same signature, the same
/// checks, the same result to round-off.
// Deliberate repetition: the signature of `forward_dynamics_from_state` (aba.rs); the checks are shared.
pub fn forward_dynamics_crba_from_state<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    forward_dynamics_inputs(robot, ws, None, qd, tau)?;
    forward_dynamics_crba_staged(robot, ws, qd, tau)
}

/// [`forward_dynamics_crba_from_state`] after the checks.
fn forward_dynamics_crba_staged<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    crate::rnea::rnea_from_state(robot, ws, qd, None, true);
    crate::crba::crba_from_state(robot, ws);
    cholesky_in_place(&ws.mass, &mut ws.chol)?;
    for c in 0..robot.dof() {
        ws.qdd[c] = tau[c] - ws.tau[c];
    }
    cholesky_solve_in_place(&ws.chol, &mut ws.qdd);
    Ok(&ws.qdd)
}

/// Forward dynamics by the mass matrix: joint accelerations under torques `tau` at
/// `(q, qd)` (thesis eq. 5.8 without friction and disturbance), `M⁻¹ (τ − C q̇ − G)` by RNEA,
/// CRBA and Cholesky. Result in `ws.qdd`; see [`forward_dynamics_crba_from_state`].
// Deliberate repetition: the signature of `forward_dynamics` (aba.rs); the checks are shared.
pub fn forward_dynamics_crba<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    forward_dynamics_inputs(robot, ws, Some(q), qd, tau)?;
    forward_dynamics_crba_staged(robot, ws, qd, tau)?;
    check_result("forward_dynamics_crba", ws.qdd.as_slice())?;
    Ok(&ws.qdd)
}

/// Kinetic energy `½ q̇ᵀ M(q) q̇`, J.
pub fn kinetic_energy(robot: &Robot, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> Result<f64> {
    checked_position_stage(robot, ws, q, &[("qd", qd)])?;
    forward_velocity_unchecked(robot, ws, qd);
    // K = Σ ½ (m |ċ|² + ω_bᵀ I_c ω_b), ω_b = Rᵀω the angular velocity in body axes.
    let mut k = 0.0;
    for (c, link) in robot.links.iter().enumerate() {
        let b = c + 1;
        let i = &link.inertia_body;
        let v = &ws.vel[b];
        let com = ws.pos[b] + ws.rot[b] * i.com;
        let wb = ws.rot[b].tr_mul(&v.w);
        k += 0.5 * (i.mass * v.point_velocity(&com).norm_squared() + wb.dot(&(i.inertia * wb)));
    }
    check_result("kinetic_energy", &[k])?;
    Ok(k)
}

/// Potential energy from the position stage, J (zero at the base height).
pub fn potential_energy_from_state(robot: &Robot, ws: &Workspace) -> f64 {
    let mut p = 0.0;
    for (c, link) in robot.links.iter().enumerate() {
        let b = c + 1;
        let i = &link.inertia_body;
        let com = ws.pos[b] + ws.rot[b] * i.com;
        p -= i.mass * robot.gravity.dot(&com);
    }
    p
}

/// Potential energy `P(q) = −Σ m_k gᵀ c_k` (thesis eq. 4.23, sign as in the module docs), J.
pub fn potential_energy(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Result<f64> {
    checked_position_stage(robot, ws, q, &[])?;
    let p = potential_energy_from_state(robot, ws);
    check_result("potential_energy", &[p])?;
    Ok(p)
}

/// Time derivative of the gravity torques, `Ġ = (∂G/∂q) q̇`, into `ws.grad_dot`, from the
/// position and velocity stages in `ws`.
///
/// Differentiating `G_k = S_kᵀ (h^c_k × a₀, m^c_k a₀)` (with `a₀ = −g`):
/// `Ġ_k = Ṡ_kᵀ(h^c_k × a₀, m^c_k a₀) + S_kᵀ(ḣ^c_k × a₀, 0)`, `Ṡ_k = v_k × S_k`,
/// `ḣ^c_k = Σ_{j ≥ k} m_j ċ_j` with `ċ_j` the velocity of link j's centre of mass.
pub fn gravity_dot_from_state<'w>(robot: &Robot, ws: &'w mut Workspace) -> &'w DVector<f64> {
    let n = robot.dof();
    let a0 = -robot.gravity;
    let mut m = 0.0;
    let mut h = Vec3::zeros();
    let mut hd = Vec3::zeros();
    for c in (0..n).rev() {
        let b = c + 1;
        let i = &robot.links[c].inertia_body;
        let com = ws.pos[b] + ws.rot[b] * i.com;
        m += i.mass;
        h += com * i.mass;
        hd += ws.vel[b].point_velocity(&com) * i.mass;
        let s = &ws.motion[c];
        let sd = ws.vel[b].cross_motion(s);
        ws.grad_dot[c] = sd.w.dot(&h.cross(&a0)) + sd.v.dot(&(a0 * m)) + s.w.dot(&hd.cross(&a0));
    }
    &ws.grad_dot
}

/// `Ġ = (∂G/∂q) q̇` at `(q, q̇)`, into `ws.grad_dot` (see [`gravity_dot_from_state`]).
pub fn gravity_dot<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64], qd: &[f64]) -> Result<&'w DVector<f64>> {
    checked_position_stage(robot, ws, q, &[("qd", qd)])?;
    forward_velocity_unchecked(robot, ws, qd);
    gravity_dot_from_state(robot, ws);
    check_result("gravity_dot", ws.grad_dot.as_slice())?;
    Ok(&ws.grad_dot)
}
