//! Potential-energy minimisation (thesis ch. 7, future work; docs/design.md §4).
//!
//! `f(q) = −k P(q)` maximised, so `g = ∇f = −k G(q)` (since `∂P/∂q = G`, thesis eq. 4.32;
//! see `lwa4_kin::dynamics` for the sign of `P`), and `ġ = −k Ġ` with
//! `Ġ = (∂G/∂q) q̇` from [`lwa4_kin::gravity_dot_from_state`].

use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;

use super::{Objective, ObjectiveState};
use crate::error::{Result, check_nonneg};

/// `f = −k P(q)`, `g = −k G(q)`, `ġ = −k Ġ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PotentialEnergy {
    k: f64,
}

impl PotentialEnergy {
    /// With gain `k` (finite, ≥ 0).
    pub fn new(k: f64) -> Result<PotentialEnergy> {
        check_nonneg("potential energy k", k)?;
        Ok(PotentialEnergy { k })
    }

    /// The gain `k`.
    pub fn k(&self) -> f64 {
        self.k
    }
}

impl Objective for PotentialEnergy {
    fn name(&self) -> &'static str {
        "potential_energy"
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
        let p = lwa4_kin::potential_energy_from_state(robot, ws);
        let gr = lwa4_kin::gravity_from_state(robot, ws);
        g.copy_from(gr);
        g.scale_mut(-self.k);
        let gd = lwa4_kin::gravity_dot_from_state(robot, ws);
        g_dot.copy_from(gd);
        g_dot.scale_mut(-self.k);
        Ok(-self.k * p)
    }
}
