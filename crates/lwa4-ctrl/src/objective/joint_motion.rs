//! Joint-motion minimisation (thesis §5.5.1).
//!
//! `f(q) = 0`, so `g = 0` and `ġ = 0`: the subtask of eq. 5.14 reduces to
//! `θ̈_N = K_N ė_N = −K_N P q̇`, which drives the null-space velocity `θ̇_N = P q̇` to zero
//! and with it the self-motion that free motion (θ̈_N = 0) leaves uncontrolled.
//!
//! **About `k`.** Thesis §6.3.2 reports "k is tuned to 50" for this run. With `f ≡ 0` the
//! gradient is `k·∇0 = 0` for every `k`, so `k` has no effect on the control law; the
//! only gain that acts is `K_N`. The parameter is kept (and recorded) so a scenario can
//! carry the thesis's value, and is validated like every other gain, but it changes
//! nothing.

use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;

use super::{Objective, ObjectiveState};
use crate::error::{Result, check_nonneg};

/// Joint-motion minimisation: `g = 0`. See the module docs (the thesis's `k` is inert).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMotion {
    k: f64,
}

impl JointMotion {
    /// With the thesis's (inert) gain `k` (finite, ≥ 0).
    pub fn new(k: f64) -> Result<JointMotion> {
        check_nonneg("joint motion k", k)?;
        Ok(JointMotion { k })
    }

    /// The recorded gain `k` (no effect; see the module docs).
    pub fn k(&self) -> f64 {
        self.k
    }
}

impl Objective for JointMotion {
    fn name(&self) -> &'static str {
        "joint_motion"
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
        g.fill(0.0);
        g_dot.fill(0.0);
        Ok(0.0)
    }
}
