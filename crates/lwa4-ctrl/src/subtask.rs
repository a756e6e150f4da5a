//! The subtask controller in the null space of `J` (thesis §5.4.2).
//!
//! With `P = I − J⁺J` (see [`crate::pinv`] for `P` under damping) and `g` the objective's
//! gradient ([`crate::objective`]):
//!
//! - thesis eq. 5.4 / 5.22: the null-space velocity `θ̇_N = P q̇`;
//! - thesis eq. 5.13 in the form of eq. 5.22: `ė_N = P g − θ̇_N = P (g − q̇)`;
//! - thesis eq. 5.14: `θ̈_N = P ġ − (J⁺ J̇ J⁺ + J̇⁺) J g + K_N ė_N`, evaluated as
//!   `θ̈_N = P ġ − (J⁺ J̇ J⁺ + J̇⁺) J g + P K_N ė_N` (see the deviation below),
//!
//! with `J̇⁺ = J̇ᵀ W − J⁺ (J̇ Jᵀ + J J̇ᵀ) W` ([`crate::pinv`]; for the exact policy
//! `W = (J Jᵀ)⁻¹`, docs/design.md §4) and `ġ = (∂g/∂q) q̇ + ∂g/∂t`. `J̇` is the classical time
//! derivative of the world-aligned position Jacobian (rows 0..3 of
//! `lwa4_kin::Workspace::jacobian_dot`).
//!
//! Thesis eqs. 5.15–5.17: for full-rank `J` and the exact policy, `J θ̈_N = 0`, so the
//! subtask does not disturb the main task (tested to 1e-10 at random configurations).
//!
//! Deviation: the feedback term is projected, `P K_N ė_N` instead of eq. 5.14's
//! `K_N ė_N`. For the thesis's `K_N = k I` (§6.3: diag{100, …, 100}) the two are equal,
//! since `ė_N = P(g − q̇)` and `P² = P`. For a non-uniform diagonal `K_N` the thesis's
//! eq. 5.17, `J K_N ė_N = 0`, is false (`K_N` does not commute with `P`), and the
//! unprojected term would disturb the main task; the projected one keeps `J θ̈_N = 0` and
//! leaves the Lyapunov argument of eq. 5.21 unchanged (`ė_Nᵀ P K_N ė_N = ė_Nᵀ K_N ė_N`
//! because `P ė_N = ė_N`, `P = Pᵀ`). The tests check both facts.
//!
//! Everything is evaluated through 3-vectors, never forming `J⁺` or `P`:
//! with `y = W J g`, `J⁺ J g = Jᵀ y`, `J⁺ J̇ J⁺ J g = Jᵀ W J̇ Jᵀ y`,
//! `J̇⁺ J g = J̇ᵀ y − Jᵀ W Ȧ y`, `Ȧ = J̇ Jᵀ + J J̇ᵀ`.

use lwa4_kin::math::{Jacobian, Mat3, j_mul, jt_mul_add};
use nalgebra::DVector;

/// Buffers the subtask writes (each of length n).
#[derive(Debug)]
pub struct SubtaskOut<'a> {
    /// `ė_N = P (g − q̇)` (eq. 5.13/5.22).
    pub e_n_dot: &'a mut DVector<f64>,
    /// `θ̇_N = P q̇` (eq. 5.4).
    pub theta_n_dot: &'a mut DVector<f64>,
    /// `θ̈_N` (eq. 5.14).
    pub theta_n_ddot: &'a mut DVector<f64>,
}

/// `out = P x = x − Jᵀ W J x`.
#[inline]
pub fn project(j: &Jacobian, w: &Mat3, x: &[f64], out: &mut DVector<f64>) {
    let y = w * j_mul(j, x);
    out.copy_from_slice(x);
    jt_mul_add(j, &y, -1.0, out);
}

/// Free self-motion (thesis §6.3.1): `θ̈_N = 0`. Also reports `θ̇_N = P q̇` and
/// `ė_N = −θ̇_N` (eq. 5.13 with `g = 0`).
pub fn free_self_motion(j: &Jacobian, w: &Mat3, qd: &[f64], out: SubtaskOut<'_>) {
    project(j, w, qd, out.theta_n_dot);
    for c in 0..qd.len() {
        out.e_n_dot[c] = -out.theta_n_dot[c];
        out.theta_n_ddot[c] = 0.0;
    }
}

/// Thesis eqs. 5.13, 5.14, 5.22: fills `ė_N`, `θ̇_N`, `θ̈_N` from `J`, `J̇` (position rows),
/// `W` ([`crate::pinv::weights`]), `Ȧ = J̇ Jᵀ + J J̇ᵀ`, the gradient `g`, its derivative
/// `ġ`, `q̇` and the diagonal of `K_N`. Allocation-free.
#[allow(clippy::too_many_arguments)]
pub fn subtask_acceleration(
    j: &Jacobian,
    jd: &Jacobian,
    w: &Mat3,
    a_dot: &Mat3,
    g: &DVector<f64>,
    g_dot: &DVector<f64>,
    qd: &[f64],
    kn: &DVector<f64>,
    out: SubtaskOut<'_>,
) {
    let n = qd.len();
    // θ̇_N = P q̇ (eq. 5.4, 5.22)
    project(j, w, qd, out.theta_n_dot);
    // y = W J g;  J⁺J g = Jᵀ y
    let y = w * j_mul(j, g.as_slice());
    // ė_N = P g − θ̇_N = (g − Jᵀ y) − θ̇_N  (eq. 5.13)
    for c in 0..n {
        out.e_n_dot[c] = g[c] - out.theta_n_dot[c];
    }
    jt_mul_add(j, &y, -1.0, out.e_n_dot);
    // θ̈_N = P ġ − (J⁺ J̇ J⁺ + J̇⁺) J g + P K_N ė_N  (eq. 5.14, feedback projected)
    //   P ġ = ġ − Jᵀ W J ġ,  P K_N ė_N = K_N ė_N − Jᵀ W J K_N ė_N
    //   J⁺ J̇ J⁺ J g = Jᵀ W J̇ (Jᵀ y)
    //   J̇⁺ J g = J̇ᵀ y − Jᵀ W Ȧ y
    let t = out.theta_n_ddot;
    for c in 0..n {
        // J̇ᵀ y, column c of the position rows of J̇
        let jdt_y = jd[(0, c)] * y.x + jd[(1, c)] * y.y + jd[(2, c)] * y.z;
        t[c] = g_dot[c] - jdt_y + kn[c] * out.e_n_dot[c];
    }
    // J̇ (Jᵀ y): J̇ times the n-vector Jᵀ y, without storing it.
    let mut jd_jty = lwa4_kin::math::Vec3::zeros();
    for c in 0..n {
        let jty = j[(0, c)] * y.x + j[(1, c)] * y.y + j[(2, c)] * y.z;
        jd_jty.x += jd[(0, c)] * jty;
        jd_jty.y += jd[(1, c)] * jty;
        jd_jty.z += jd[(2, c)] * jty;
    }
    let jgd = j_mul(j, g_dot.as_slice());
    // J K_N ė_N
    let mut jke = lwa4_kin::math::Vec3::zeros();
    for c in 0..n {
        let ke = kn[c] * out.e_n_dot[c];
        jke.x += j[(0, c)] * ke;
        jke.y += j[(1, c)] * ke;
        jke.z += j[(2, c)] * ke;
    }
    // Everything of the form Jᵀ (W z): −W J ġ − W J̇ Jᵀ y + W Ȧ y − W J K_N ė_N
    let z = w * (a_dot * y - jgd - jd_jty - jke);
    jt_mul_add(j, &z, 1.0, t);
}
