//! Joint-space mass matrix by the composite rigid body algorithm.
//!
//! Featherstone, *Rigid Body Dynamics Algorithms* (2008), §6.2 (Walker and Orin 1982).
//! The kinetic energy of thesis eq. 4.20–4.21 is `½ q̇ᵀ M q̇`; with world-frame motion
//! subspaces `S_k` and composite inertias `I^c_k = Σ_{j ≥ k} I_j` (for a chain),
//!
//! `M_ij = S_iᵀ I^c_{max(i,j)} S_j`.
//!
//! The composites are also what [`crate::gravity`] needs.

use nalgebra::DMatrix;

use crate::error::{Result, check_vec};
use crate::fk::forward_kinematics_unchecked;
use crate::rnea::world_inertias_from_state;
use crate::robot::Robot;
use crate::spatial::SpatialInertia;
use crate::workspace::Workspace;

/// Fills `ws.composite` (subtree inertias) from `ws.inertia`.
pub(crate) fn composites(robot: &Robot, ws: &mut Workspace) {
    let n = robot.dof();
    ws.composite[n] = ws.inertia[n];
    for b in (1..n).rev() {
        ws.composite[b] = ws.inertia[b].add(&ws.composite[b + 1]);
    }
    ws.composite[0] = SpatialInertia::default();
}

/// Mass matrix from the position stage in `ws`, into `ws.mass` (symmetric, n×n).
pub fn crba_from_state<'w>(robot: &Robot, ws: &'w mut Workspace) -> &'w DMatrix<f64> {
    let n = robot.dof();
    world_inertias_from_state(robot, ws);
    composites(robot, ws);
    for c in 0..n {
        // F = I^c_c S_c; M[r, c] = S_rᵀ F for r ≤ c.
        let f = ws.composite[c + 1].apply(&ws.motion[c]);
        for r in 0..=c {
            let m = ws.motion[r].dot(&f);
            ws.mass[(r, c)] = m;
            ws.mass[(c, r)] = m;
        }
    }
    &ws.mass
}

/// Joint-space mass (inertia) matrix `M(q)` (thesis eq. 4.21), symmetric positive
/// definite for a physical robot. Result in `ws.mass`.
pub fn crba<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DMatrix<f64>> {
    ws.check(robot)?;
    check_vec("q", q, robot.dof())?;
    forward_kinematics_unchecked(robot, ws, q);
    Ok(crba_from_state(robot, ws))
}
