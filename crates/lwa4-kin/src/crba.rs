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

use crate::error::{Result, check_result};
use crate::fk::checked_position_stage;
use crate::math::Mat3;
use crate::robot::Robot;
use crate::spatial::SpatialInertia;
use crate::workspace::Workspace;

/// Fills `ws.inertia` with every body's spatial inertia about the world origin, from the
/// position stage (RNEA works without it, from body momenta).
fn world_inertias_from_state(robot: &Robot, ws: &mut Workspace) {
    for (k, link) in robot.links.iter().enumerate() {
        let b = k + 1;
        let i = &link.inertia_body;
        let r = &ws.rot[b];
        let c = ws.pos[b] + r * i.com;
        // R I_c Rᵀ, symmetric: the upper triangle of (R I_c) Rᵀ, mirrored.
        let ri = r * i.inertia;
        let mut ic = Mat3::zeros();
        for row in 0..3 {
            for col in row..3 {
                let v = ri[(row, 0)] * r[(col, 0)] + ri[(row, 1)] * r[(col, 1)] + ri[(row, 2)] * r[(col, 2)];
                ic[(row, col)] = v;
                ic[(col, row)] = v;
            }
        }
        ws.inertia[b] = SpatialInertia::from_com(i.mass, &c, &ic);
    }
}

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
    checked_position_stage(robot, ws, q, &[])?;
    crba_from_state(robot, ws);
    check_result("mass_matrix", ws.mass.as_slice())?;
    Ok(&ws.mass)
}
