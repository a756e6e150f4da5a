//! Joint-limit avoidance (thesis ch. 7, future work; docs/design.md §4).
//!
//! `f(q) = −k Σ_i ((q_i − q̄_i)/(q_max,i − q_min,i))²`, `q̄_i = (q_max,i + q_min,i)/2`,
//! maximised (`g = +∇f`):
//!
//! `g_i = −2k (q_i − q̄_i)/Δ_i²`, `ġ_i = −2k q̇_i/Δ_i²`, `Δ_i = q_max,i − q_min,i`,
//!
//! which pulls every joint toward the middle of its range. Joints without finite position
//! limits contribute nothing (`g_i = 0`); a robot with no limited joint is an error.

use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;

use super::{Objective, ObjectiveState};
use crate::error::{CtrlError, Result, check_nonneg};

/// `f = −k Σ((q_i − q̄_i)/Δ_i)²`, `g = +∇f`, limits from the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    k: f64,
    mid: Vec<f64>,
    /// `1/Δ_i²`, 0 for an unlimited joint.
    inv_range_sq: Vec<f64>,
}

impl JointLimits {
    /// With gain `k` (finite, ≥ 0). The limits are read from the robot in
    /// [`Objective::prepare`].
    pub fn new(k: f64) -> Result<JointLimits> {
        check_nonneg("joint limits k", k)?;
        Ok(JointLimits { k, mid: vec![], inv_range_sq: vec![] })
    }

    /// The gain `k`.
    pub fn k(&self) -> f64 {
        self.k
    }
}

impl Objective for JointLimits {
    fn name(&self) -> &'static str {
        "joint_limits"
    }
    fn prepare(&mut self, robot: &Robot) -> Result<()> {
        let lim = robot.limits();
        self.mid = lim.iter().map(|l| if l.has_position_limits() { 0.5 * (l.lower + l.upper) } else { 0.0 }).collect();
        self.inv_range_sq = lim
            .iter()
            .map(|l| {
                let d = l.upper - l.lower;
                if l.has_position_limits() && d > 0.0 { 1.0 / (d * d) } else { 0.0 }
            })
            .collect();
        if self.inv_range_sq.iter().all(|&x| x == 0.0) {
            return Err(CtrlError::InvalidParameter {
                what: "joint limits",
                reason: "the robot has no joint with finite, distinct position limits".into(),
            });
        }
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
        if self.mid.len() != robot.dof() {
            return Err(CtrlError::NotPrepared { objective: self.name() });
        }
        let mut f = 0.0;
        for i in 0..robot.dof() {
            let r = self.inv_range_sq[i];
            let dq = state.q[i] - self.mid[i];
            f -= self.k * dq * dq * r;
            g[i] = -2.0 * self.k * dq * r;
            g_dot[i] = -2.0 * self.k * state.qd[i] * r;
        }
        Ok(f)
    }
}
