//! Manipulability and task-compatibility measures of the 3×n position Jacobian, with
//! analytic gradients and their time derivatives.
//!
//! With `J` the position rows of the tool Jacobian and `A = J Jᵀ` (3×3,
//! [`crate::math::jjt`]):
//!
//! - thesis eq. 5.27: manipulability `w = √det(J Jᵀ)`; eq. 5.29 uses `det(J Jᵀ) = w²`;
//! - thesis eq. 5.33/5.34: task-compatibility index `c = uᵀ J Jᵀ u` for a unit direction u.
//!
//! # Gradients from the kinematic Hessian
//!
//! The derivative of column j of J with respect to `q_k` is (for joints that are all
//! revolute; a prismatic `min(j, k)` gives 0)
//!
//! `∂J_j/∂q_k = z_min(j,k) × J_max(j,k)`,
//!
//! because rotating about `z_k` turns everything distal to joint k. Then, with
//! `adj(A)` the adjugate (valid at singularities too),
//!
//! - `∂det A/∂q_k = tr(adj(A) ∂A/∂q_k) = 2 Σ_j (adj(A) J_j) · ∂J_j/∂q_k`,
//! - `∂c/∂q_k = 2 Σ_j (uᵀJ_j)(uᵀ ∂J_j/∂q_k)`,
//! - `∂w/∂q_k = (∂det A/∂q_k) / (2w)` (undefined at `w = 0`).
//!
//! The time derivatives `ġ = (∂g/∂q) q̇` follow by the product rule from `J̇`
//! (its angular rows are `ż_j`): `d/dt ∂J_j/∂q_k = ż_min × J_max + z_min × J̇_max`, and
//! `d/dt adj(A)` from the Cayley–Hamilton form
//! `adj(A) = ½[(tr A)² − tr A²] 1 − (tr A) A + A²`.

use nalgebra::DVector;

use crate::error::{KinError, Result, check_result, check_vec};
use crate::fk::{checked_position_stage, forward_velocity_unchecked};
use crate::jacobian::{tool_jacobian_dot_from_state, tool_jacobian_from_state};
use crate::math::{Jacobian, Mat3, Vec3, ang_col, jjt, jjt_dot, lin_col, ut_jjt_u};
use crate::robot::Robot;
use crate::workspace::Workspace;

/// Adjugate of a 3×3 matrix (Cayley–Hamilton form).
#[inline]
pub fn adjugate3(a: &Mat3) -> Mat3 {
    let tr = a.trace();
    let a2 = a * a;
    Mat3::from_diagonal_element(0.5 * (tr * tr - a2.trace())) - a * tr + a2
}

/// Time derivative of [`adjugate3`] along `ȧ`.
#[inline]
pub fn adjugate3_dot(a: &Mat3, ad: &Mat3) -> Mat3 {
    let tr = a.trace();
    let trd = ad.trace();
    Mat3::from_diagonal_element(tr * trd - (a * ad).trace()) - a * trd - ad * tr + ad * a + a * ad
}

/// `∂J_j/∂q_k` (position rows) from the tool Jacobian, see the module docs.
#[inline]
fn hess(robot: &Robot, j: &Jacobian, k: usize, c: usize) -> Vec3 {
    let (lo, hi) = if k <= c { (k, c) } else { (c, k) };
    if robot.is_revolute(lo) { ang_col(j, lo).cross(&lin_col(j, hi)) } else { Vec3::zeros() }
}

/// `d/dt ∂J_j/∂q_k` from `J` and `J̇`.
#[inline]
fn hess_dot(robot: &Robot, j: &Jacobian, jd: &Jacobian, k: usize, c: usize) -> Vec3 {
    let (lo, hi) = if k <= c { (k, c) } else { (c, k) };
    if robot.is_revolute(lo) {
        ang_col(jd, lo).cross(&lin_col(j, hi)) + ang_col(j, lo).cross(&lin_col(jd, hi))
    } else {
        Vec3::zeros()
    }
}

/// `det(J Jᵀ)`, its gradient (into `grad`) and, when `jd` is given, the gradient's time
/// derivative (into `grad_dot`), from a tool Jacobian `j` and its derivative `jd`.
/// Returns `(det, d det/dt)` (the latter 0 without `jd`).
pub fn det_jjt_terms(
    robot: &Robot,
    j: &Jacobian,
    jd: Option<&Jacobian>,
    grad: &mut DVector<f64>,
    grad_dot: Option<&mut DVector<f64>>,
) -> (f64, f64) {
    let n = robot.dof();
    let a = jjt(j);
    let adj = adjugate3(&a);
    let det = a.determinant();
    for k in 0..n {
        let mut g = 0.0;
        for c in 0..n {
            g += (adj * lin_col(j, c)).dot(&hess(robot, j, k, c));
        }
        grad[k] = 2.0 * g;
    }
    let (Some(jd), Some(grad_dot)) = (jd, grad_dot) else {
        return (det, 0.0);
    };
    let ad = jjt_dot(j, jd);
    let adj_d = adjugate3_dot(&a, &ad);
    for k in 0..n {
        let mut g = 0.0;
        for c in 0..n {
            let b = adj * lin_col(j, c);
            let bd = adj_d * lin_col(j, c) + adj * lin_col(jd, c);
            g += bd.dot(&hess(robot, j, k, c)) + b.dot(&hess_dot(robot, j, jd, k, c));
        }
        grad_dot[k] = 2.0 * g;
    }
    (det, (adj * ad).trace())
}

/// `uᵀ J Jᵀ u`, its gradient and optionally the gradient's time derivative (see
/// [`det_jjt_terms`]). `u` must be a unit vector.
pub fn compatibility_terms(
    robot: &Robot,
    j: &Jacobian,
    jd: Option<&Jacobian>,
    u: &Vec3,
    grad: &mut DVector<f64>,
    grad_dot: Option<&mut DVector<f64>>,
) -> f64 {
    let n = robot.dof();
    let c_val = ut_jjt_u(j, u);
    for k in 0..n {
        let mut g = 0.0;
        for c in 0..n {
            g += u.dot(&lin_col(j, c)) * u.dot(&hess(robot, j, k, c));
        }
        grad[k] = 2.0 * g;
    }
    if let (Some(jd), Some(grad_dot)) = (jd, grad_dot) {
        for k in 0..n {
            let mut g = 0.0;
            for c in 0..n {
                g += u.dot(&lin_col(jd, c)) * u.dot(&hess(robot, j, k, c))
                    + u.dot(&lin_col(j, c)) * u.dot(&hess_dot(robot, j, jd, k, c));
            }
            grad_dot[k] = 2.0 * g;
        }
    }
    c_val
}

fn unit(u: &Vec3) -> Result<Vec3> {
    crate::error::check_finite("u", u.as_slice())?;
    let n = u.norm();
    if n < 1e-12 {
        return Err(KinError::InvalidParameter { what: "u", reason: "direction must be non-zero".into() });
    }
    Ok(u / n)
}

fn position_stage(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Result<()> {
    checked_position_stage(robot, ws, q, &[])?;
    tool_jacobian_from_state(robot, ws);
    Ok(())
}

fn velocity_stage(robot: &Robot, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> Result<()> {
    check_vec("qd", qd, robot.dof())?;
    position_stage(robot, ws, q)?;
    forward_velocity_unchecked(robot, ws, qd);
    tool_jacobian_dot_from_state(robot, ws);
    Ok(())
}

/// `det(J Jᵀ)` of the tool's position Jacobian (thesis eq. 5.29 without k).
pub fn det_jjt(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Result<f64> {
    position_stage(robot, ws, q)?;
    Ok(jjt(&ws.jacobian).determinant())
}

/// Manipulability `w = √det(J Jᵀ)` (thesis eq. 5.27) of the tool's position Jacobian.
pub fn manipulability(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Result<f64> {
    Ok(det_jjt(robot, ws, q)?.max(0.0).sqrt())
}

/// `∂ det(J Jᵀ)/∂q` into `ws.grad` (analytic, defined everywhere).
pub fn det_jjt_gradient<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DVector<f64>> {
    position_stage(robot, ws, q)?;
    det_jjt_terms(robot, &ws.jacobian, None, &mut ws.grad, None);
    Ok(&ws.grad)
}

/// `d/dt ∂ det(J Jᵀ)/∂q` at `(q, q̇)` into `ws.grad_dot` (gradient left in `ws.grad`).
// Deliberate repetition: one public signature per measure; the work is shared in `det_jjt_terms`.
pub fn det_jjt_gradient_dot<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<&'w DVector<f64>> {
    velocity_stage(robot, ws, q, qd)?;
    det_jjt_terms(robot, &ws.jacobian, Some(&ws.jacobian_dot), &mut ws.grad, Some(&mut ws.grad_dot));
    check_result("det_jjt_gradient_dot", ws.grad_dot.as_slice())?;
    Ok(&ws.grad_dot)
}

/// Relative size of `det(J Jᵀ)` below which [`manipulability_gradient`] and
/// [`manipulability_gradient_dot`] call a configuration singular:
/// `det(J Jᵀ) ≤ SINGULAR_DET_TOLERANCE · (tr J Jᵀ)³`.
///
/// At a singular configuration the round-off in `det` is about `ε (tr J Jᵀ)³` (ε ≈ 2e-16),
/// and `∂w/∂q = ∂det/∂q / 2w` is then the ratio of two round-off values: a number, but a
/// meaningless one. The bound is 50 ε above that noise; in singular values of `J`
/// (σ₁ ≥ σ₂ ≥ σ₃) it is about `σ₂σ₃/σ₁² ≤ 1e-7`.
pub const SINGULAR_DET_TOLERANCE: f64 = 1e-14;

/// Fails with [`KinError::Singular`] when `det` is round-off for the position rows of `j`.
fn check_not_singular(j: &Jacobian, det: f64) -> Result<()> {
    let mut tr = 0.0;
    for c in 0..j.ncols() {
        tr += lin_col(j, c).norm_squared();
    }
    if det <= SINGULAR_DET_TOLERANCE * tr * tr * tr {
        return Err(KinError::Singular(format!(
            "det(J Jᵀ) = {det:e} is zero to round-off (tr J Jᵀ = {tr:e}): the gradient of w = √det is undefined \
             (use det_jjt_gradient)"
        )));
    }
    Ok(())
}

/// `∂w/∂q` into `ws.grad`. Fails at a singular configuration (`w = 0` to round-off, see
/// [`SINGULAR_DET_TOLERANCE`]), where `√det` has no derivative; use [`det_jjt_gradient`] there.
pub fn manipulability_gradient<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DVector<f64>> {
    position_stage(robot, ws, q)?;
    let (det, _) = det_jjt_terms(robot, &ws.jacobian, None, &mut ws.grad, None);
    check_not_singular(&ws.jacobian, det)?;
    let s = 0.5 / det.sqrt();
    ws.grad.scale_mut(s);
    Ok(&ws.grad)
}

/// `d/dt ∂w/∂q` at `(q, q̇)` into `ws.grad_dot` (gradient left in `ws.grad`). Fails at a
/// singular configuration, like [`manipulability_gradient`].
// Deliberate repetition: the signature of `det_jjt_gradient_dot`; the work is in `det_jjt_terms`.
pub fn manipulability_gradient_dot<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<&'w DVector<f64>> {
    velocity_stage(robot, ws, q, qd)?;
    let (det, det_d) = det_jjt_terms(robot, &ws.jacobian, Some(&ws.jacobian_dot), &mut ws.grad, Some(&mut ws.grad_dot));
    check_not_singular(&ws.jacobian, det)?;
    let w = det.sqrt();
    let wd = det_d / (2.0 * w);
    // g_w = g/(2w), ġ_w = ġ/(2w) − g ẇ/(2w²)
    for k in 0..robot.dof() {
        ws.grad_dot[k] = ws.grad_dot[k] / (2.0 * w) - ws.grad[k] * wd / (2.0 * w * w);
        ws.grad[k] /= 2.0 * w;
    }
    check_result("manipulability_gradient_dot", ws.grad_dot.as_slice())?;
    Ok(&ws.grad_dot)
}

/// Task-compatibility index `uᵀ J Jᵀ u` (thesis eq. 5.34 without k) for direction `u`
/// (normalised here; zero or non-finite is an error).
pub fn compatibility(robot: &Robot, ws: &mut Workspace, q: &[f64], u: &Vec3) -> Result<f64> {
    let u = unit(u)?;
    position_stage(robot, ws, q)?;
    let a = jjt(&ws.jacobian);
    Ok(u.dot(&(a * u)))
}

/// `∂(uᵀ J Jᵀ u)/∂q` into `ws.grad`.
pub fn compatibility_gradient<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    u: &Vec3,
) -> Result<&'w DVector<f64>> {
    let u = unit(u)?;
    position_stage(robot, ws, q)?;
    compatibility_terms(robot, &ws.jacobian, None, &u, &mut ws.grad, None);
    Ok(&ws.grad)
}

/// `d/dt ∂(uᵀ J Jᵀ u)/∂q` at `(q, q̇)` into `ws.grad_dot` (gradient left in `ws.grad`).
pub fn compatibility_gradient_dot<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    u: &Vec3,
) -> Result<&'w DVector<f64>> {
    let u = unit(u)?;
    velocity_stage(robot, ws, q, qd)?;
    compatibility_terms(robot, &ws.jacobian, Some(&ws.jacobian_dot), &u, &mut ws.grad, Some(&mut ws.grad_dot));
    check_result("compatibility_gradient_dot", ws.grad_dot.as_slice())?;
    Ok(&ws.grad_dot)
}
