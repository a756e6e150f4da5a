//! Singularity avoidance (thesis §5.5.2).
//!
//! Thesis eq. 5.29: `f(q) = k (w_m)² = k det(J Jᵀ)`, with `w_m = √det(J Jᵀ)` Yoshikawa's
//! manipulability (eq. 5.27) of the 3×n position Jacobian; `g = +∇f` maximises it.
//! The gradient and its time derivative come from the kinematic Hessian in
//! [`lwa4_kin::measures::det_jjt_terms`] (defined at singularities too, through the
//! adjugate).

use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;

use super::{Objective, ObjectiveState};
use crate::error::{Result, check_nonneg};

/// `f = k det(J Jᵀ)`, `g = +∇f` (thesis eq. 5.29).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularityAvoidance {
    k: f64,
}

impl SingularityAvoidance {
    /// With gain `k` (finite, ≥ 0; the thesis uses 50, §6.3.3).
    pub fn new(k: f64) -> Result<SingularityAvoidance> {
        check_nonneg("singularity k", k)?;
        Ok(SingularityAvoidance { k })
    }

    /// The gain `k`.
    pub fn k(&self) -> f64 {
        self.k
    }
}

impl Objective for SingularityAvoidance {
    fn name(&self) -> &'static str {
        "singularity"
    }
    fn prepare(&mut self, _robot: &Robot) -> Result<()> {
        Ok(())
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
        let (det, _) =
            lwa4_kin::measures::det_jjt_terms(robot, &ws.jacobian, Some(&ws.jacobian_dot), g, Some(&mut *g_dot));
        g.scale_mut(self.k);
        g_dot.scale_mut(self.k);
        Ok(self.k * det)
    }
    fn boxed_clone(&self) -> Box<dyn Objective> {
        Box::new(*self)
    }
}
