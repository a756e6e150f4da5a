//! The kinematic-Hessian contraction behind the singularity and impact objectives, in O(n).
//!
//! Both gradients have the form (see `lwa4_kin::measures` for the derivation)
//!
//! `g_k = 2 Σ_c b_c · ∂J_c/∂q_k`, `ġ_k = 2 Σ_c (ḃ_c · ∂J_c/∂q_k + b_c · d/dt ∂J_c/∂q_k)`,
//!
//! with `∂J_c/∂q_k = z_lo × J_hi` (`lo = min(k, c)`, `hi = max(k, c)`, zero when joint `lo`
//! is prismatic), `J_c` the position column and `z_c` the angular column of the tool
//! Jacobian, and
//!
//! - `det(J Jᵀ)` (thesis eq. 5.29): `b_c = adj(A) J_c`, `ḃ_c = adj(A)˙ J_c + adj(A) J̇_c`;
//! - `uᵀ J Jᵀ u` (thesis eq. 5.34): `b_c = (uᵀJ_c) u`, `ḃ_c = (uᵀJ̇_c) u`.
//!
//! `lwa4_kin::measures::det_jjt_terms` / `compatibility_terms` evaluate the double sum
//! directly, O(n²). Splitting it at `c = k` with `b·(z × J) = J·(b × z) = z·(J × b)` gives
//! prefix and suffix sums:
//!
//! `g_k = 2 (J_k · P_k + z_k · S_k)`, `P_k = Σ_{c ≤ k} b_c × z_c`, `S_k = Σ_{c > k} J_c × b_c`,
//!
//! and by the product rule `ġ_k = 2 (J̇_k · P_k + J_k · Ṗ_k + ż_k · S_k + z_k · Ṡ_k)`, with
//! `Ṗ_k = Σ_{c ≤ k} (ḃ_c × z_c + b_c × ż_c)` and `Ṡ_k = Σ_{c > k} (J̇_c × b_c + J_c × ḃ_c)`
//! (prismatic `c` drop out of `P`, a prismatic `k` has no `S` term). Same numbers, O(n);
//! the tests compare both against `lwa4_kin` and against finite differences.

use lwa4_kin::Robot;
use lwa4_kin::math::{Jacobian, Vec3, ang_col, lin_col};
use nalgebra::DVector;

/// Fills `g` and `g_dot` (length n) from `b_c`, `ḃ_c` given as closures of the column.
#[inline]
pub(crate) fn contract(
    robot: &Robot,
    j: &Jacobian,
    jd: &Jacobian,
    b: impl Fn(usize) -> (Vec3, Vec3),
    g: &mut DVector<f64>,
    g_dot: &mut DVector<f64>,
) {
    let n = robot.dof();
    // Suffix sums S_k, Ṡ_k, stored in g and g_dot as we go down: first accumulate from the
    // tip, writing z_k · S_k (and its derivative) before adding column k.
    let mut s = Vec3::zeros();
    let mut sd = Vec3::zeros();
    for k in (0..n).rev() {
        if robot.is_revolute(k) {
            let (z, zd) = (ang_col(j, k), ang_col(jd, k));
            g[k] = z.dot(&s);
            g_dot[k] = zd.dot(&s) + z.dot(&sd);
        } else {
            g[k] = 0.0;
            g_dot[k] = 0.0;
        }
        let (bk, bdk) = b(k);
        let (jk, jdk) = (lin_col(j, k), lin_col(jd, k));
        s += jk.cross(&bk);
        sd += jdk.cross(&bk) + jk.cross(&bdk);
    }
    // Prefix sums P_k, Ṗ_k (including c = k).
    let mut p = Vec3::zeros();
    let mut pd = Vec3::zeros();
    for k in 0..n {
        if robot.is_revolute(k) {
            let (bk, bdk) = b(k);
            let (z, zd) = (ang_col(j, k), ang_col(jd, k));
            p += bk.cross(&z);
            pd += bdk.cross(&z) + bk.cross(&zd);
        }
        let (jk, jdk) = (lin_col(j, k), lin_col(jd, k));
        g[k] = 2.0 * (g[k] + jk.dot(&p));
        g_dot[k] = 2.0 * (g_dot[k] + jdk.dot(&p) + jk.dot(&pd));
    }
}
