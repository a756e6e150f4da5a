//! Singularity avoidance (thesis §5.5.2).
//!
//! Thesis eq. 5.29: `f(q) = k (w_m)² = k det(J Jᵀ)`, with `w_m = √det(J Jᵀ)` Yoshikawa's
//! manipulability (eq. 5.27) of the 3×n position Jacobian; `g = +∇f` maximises it.
//! The gradient and its time derivative come from the kinematic Hessian, as in
//! [`lwa4_kin::measures::det_jjt_terms`] (defined at singularities too, through the
//! adjugate), evaluated in O(n) by the contraction of `hessian.rs`:
//! `b_c = adj(A) J_c`, `ḃ_c = adj(A)˙ J_c + adj(A) J̇_c`, `A = J Jᵀ`.

use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;

use super::{Objective, ObjectiveState};
use crate::error::{Result, check_nonneg};

/// Singularity avoidance: `f = k det(J Jᵀ)`, `g = +∇f` (thesis eq. 5.29). `f` is `k` times
/// the *square* of the manipulability `w = √det(J Jᵀ)` (eq. 5.27), not `w` itself; the
/// scenario name is `"singularity"` ([`crate::ObjectiveSpec::Singularity`]), the Python
/// class `lwa4.objectives.Singularity`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singularity {
    k: f64,
}

impl Singularity {
    /// With gain `k` (finite, ≥ 0; the thesis uses 50, §6.3.3).
    pub fn new(k: f64) -> Result<Singularity> {
        check_nonneg("singularity k", k)?;
        Ok(Singularity { k })
    }

    /// The gain `k`.
    pub fn k(&self) -> f64 {
        self.k
    }
}

impl Objective for Singularity {
    fn name(&self) -> &'static str {
        "singularity"
    }
    fn evaluate(
        &mut self,
        robot: &Robot,
        ws: &mut Workspace,
        state: &ObjectiveState<'_>,
        g: &mut DVector<f64>,
        g_dot: &mut DVector<f64>,
    ) -> Result<f64> {
        super::check_buffers(robot, ws, state, g, g_dot)?;
        let (j, jd) = (&ws.jacobian, &ws.jacobian_dot);
        let a = lwa4_kin::math::jjt(j);
        let a_dot = lwa4_kin::math::jjt_dot(j, jd);
        let adj = lwa4_kin::measures::adjugate3(&a) * self.k;
        let adj_d = lwa4_kin::measures::adjugate3_dot(&a, &a_dot) * self.k;
        // k folded into b: g = k ∇det, ġ = k d/dt ∇det.
        let b = |c: usize| {
            let (jc, jdc) = (lwa4_kin::math::lin_col(j, c), lwa4_kin::math::lin_col(jd, c));
            (adj * jc, adj_d * jc + adj * jdc)
        };
        super::hessian::contract(robot, j, jd, b, g, g_dot);
        Ok(self.k * a.determinant())
    }
}
