//! Posture optimisation for the static impact force (thesis §5.5.3).
//!
//! Thesis eq. 5.34: `f(q) = k uᵀ (J Jᵀ) u`, the denominator of Chiu's task-compatibility
//! index (eq. 5.33) along the unit direction `u` of the contact force.
//!
//! - §5.5.3.1, **maximise** the impact force: small `f` means a large force transmission
//!   ratio along `u`, so `g = −∇f`;
//! - §5.5.3.2, **minimise** it: `g = +∇f`.
//!
//! Gradient and its time derivative from the kinematic Hessian, as in
//! [`lwa4_kin::measures::compatibility_terms`], evaluated in O(n) by the contraction of
//! `hessian.rs`: `b_c = (uᵀJ_c) u`, `ḃ_c = (uᵀJ̇_c) u`.

use lwa4_kin::math::Vec3;
use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::{Objective, ObjectiveState};
use crate::error::{Result, check_nonneg, unit};

/// Whether the impact force along `u` is maximised or minimised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImpactMode {
    /// §5.5.3.1: `g = −∇f`.
    Maximize,
    /// §5.5.3.2: `g = +∇f`.
    Minimize,
}

/// `f = k uᵀ J Jᵀ u` (thesis eq. 5.34) with `g = ∓∇f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactForce {
    k: f64,
    u: Vec3,
    mode: ImpactMode,
}

impl ImpactForce {
    /// Gain `k` (finite, ≥ 0; the thesis uses 30 to maximise, 100 to minimise, §6.3.4),
    /// direction `u` (normalised here; zero or non-finite is an error) and the mode.
    pub fn new(k: f64, u: Vec3, mode: ImpactMode) -> Result<ImpactForce> {
        check_nonneg("impact k", k)?;
        Ok(ImpactForce { k, u: unit("impact direction u", &u)?, mode })
    }

    /// The gain `k`.
    pub fn k(&self) -> f64 {
        self.k
    }

    /// The unit direction `u`.
    pub fn direction(&self) -> Vec3 {
        self.u
    }

    /// Maximise or minimise.
    pub fn mode(&self) -> ImpactMode {
        self.mode
    }
}

impl Objective for ImpactForce {
    fn name(&self) -> &'static str {
        "impact_force"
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
        // g = ∓k ∇(uᵀAu): the sign and k folded into b.
        let s = match self.mode {
            ImpactMode::Maximize => -self.k,
            ImpactMode::Minimize => self.k,
        };
        let u = self.u;
        let su = u * s;
        let c_val = lwa4_kin::math::ut_jjt_u(j, &u);
        let b = |c: usize| {
            let (jc, jdc) = (lwa4_kin::math::lin_col(j, c), lwa4_kin::math::lin_col(jd, c));
            (su * u.dot(&jc), su * u.dot(&jdc))
        };
        super::hessian::contract(robot, j, jd, b, g, g_dot);
        Ok(self.k * c_val)
    }
}
