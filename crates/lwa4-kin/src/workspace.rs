//! Preallocated scratch and results, the `Data` to [`Robot`]'s `Model`.
//!
//! Every algorithm takes `&Robot` and `&mut Workspace`, writes its results into the
//! fields below and returns a reference to the main one. Nothing allocates after
//! [`Workspace::new`]. Fields are public so a caller can read several results computed
//! one after another without copying; each field says which call fills it.
//!
//! Indexing: per-**body** arrays have `n + 1` entries (0 = base, `k` = link `k`);
//! per-**joint** arrays have `n` entries (joint `k` at index `k − 1`, the Jacobian column).

use nalgebra::{DMatrix, DVector};

use crate::aba::AbaBody;
use crate::error::{KinError, Result};
use crate::math::{Iso3, Jacobian, Mat3, Vec3};
use crate::robot::Robot;
use crate::spatial::{Force, Motion, SpatialInertia};

/// Scratch space and results for one robot. Build with [`Workspace::new`].
#[derive(Debug, Clone)]
// Deliberate repetition: documented data fields; alike other structs in shape only, no shared logic.
pub struct Workspace {
    pub(crate) dof: usize,
    /// World rotation of body frame `B_k`, `n + 1` (filled by every call, forward kinematics).
    pub rot: Vec<Mat3>,
    /// World origin of body frame `B_k`, `n + 1`, m (forward kinematics).
    pub pos: Vec<Vec3>,
    /// World joint axis `z_k`, `n` (forward kinematics).
    pub axis: Vec<Vec3>,
    /// World joint motion subspace `S_k` about the world origin, `n` (forward kinematics).
    pub motion: Vec<Motion>,
    /// World tool point, m (forward kinematics).
    pub tool: Vec3,
    /// World link frames `L_k`, `n + 1` ([`crate::link_poses`]).
    pub link_pose: Vec<Iso3>,
    /// Spatial body velocities, `n + 1` (velocity pass: J̇, RNEA, ABA, kinetic energy).
    pub vel: Vec<Motion>,
    /// Spatial body accelerations, `n + 1` (RNEA, ABA, J̇q̇).
    pub acc: Vec<Motion>,
    /// Spatial body forces, then subtree forces, `n + 1` (RNEA).
    pub force: Vec<Force>,
    /// World spatial inertia of each body, `n + 1`, entry 0 unused
    /// ([`crate::composite_inertias_from_state`] only: [`crate::crba()`] forms them in registers
    /// and does not store them).
    pub inertia: Vec<SpatialInertia>,
    /// Composite (subtree) inertias, `n + 1`, entry 0 zero
    /// ([`crate::composite_inertias_from_state`] only, as `inertia`).
    pub composite: Vec<SpatialInertia>,
    /// 6×n tool Jacobian, world-aligned, rows vx vy vz wx wy wz ([`crate::tool_jacobian`]).
    pub jacobian: Jacobian,
    /// 6×n time derivative of the tool Jacobian ([`crate::tool_jacobian_dot`]).
    pub jacobian_dot: Jacobian,
    /// 6×n Jacobian of an arbitrary point ([`crate::point_jacobian`]).
    pub point_jacobian: Jacobian,
    /// 6×n time derivative of the point Jacobian ([`crate::point_jacobian_dot`]).
    pub point_jacobian_dot: Jacobian,
    /// Joint torques `τ`, n ([`crate::rnea()`], [`crate::bias`]).
    pub tau: DVector<f64>,
    /// Gravity torques `G(q)`, n ([`crate::gravity`]).
    pub gravity: DVector<f64>,
    /// Joint-space mass matrix `M(q)`, n×n ([`crate::crba()`]).
    pub mass: DMatrix<f64>,
    /// Cholesky factor `L` of `M` (lower triangle), n×n ([`crate::forward_dynamics_crba`]).
    pub chol: DMatrix<f64>,
    /// Joint accelerations `q̈`, n ([`crate::forward_dynamics`], [`crate::forward_dynamics_crba`]).
    pub qdd: DVector<f64>,
    /// Per-body scratch of the articulated-body algorithm, `n + 1`, entry 0 unused
    /// ([`crate::forward_dynamics`]): articulated inertias and bias forces, velocity products,
    /// `U_k`, `1/D_k`, `u_k`.
    pub(crate) aba: Vec<AbaBody>,
    /// Gradient of a measure with respect to `q`, n ([`crate::measures`]).
    pub grad: DVector<f64>,
    /// Time derivative of that gradient, n ([`crate::measures`]).
    pub grad_dot: DVector<f64>,
    /// Scratch of the mass-matrix pass ([`crate::crba()`]): the six components of
    /// `I^c_k S_k` for every joint, component by component (structure of arrays, each of
    /// [`crate::crba::lanes_len`] entries and a vector of padding), so that a row of `M` is a few vector operations.
    pub(crate) crba_f: Vec<f64>,
}

impl Workspace {
    /// Allocates every buffer for `robot`.
    pub fn new(robot: &Robot) -> Workspace {
        let n = robot.dof();
        Workspace {
            dof: n,
            rot: vec![Mat3::identity(); n + 1],
            pos: vec![Vec3::zeros(); n + 1],
            axis: vec![Vec3::zeros(); n],
            motion: vec![Motion::ZERO; n],
            tool: Vec3::zeros(),
            link_pose: vec![Iso3::identity(); n + 1],
            vel: vec![Motion::ZERO; n + 1],
            acc: vec![Motion::ZERO; n + 1],
            force: vec![Force::ZERO; n + 1],
            inertia: vec![SpatialInertia::default(); n + 1],
            composite: vec![SpatialInertia::default(); n + 1],
            jacobian: Jacobian::zeros(n),
            jacobian_dot: Jacobian::zeros(n),
            point_jacobian: Jacobian::zeros(n),
            point_jacobian_dot: Jacobian::zeros(n),
            tau: DVector::zeros(n),
            gravity: DVector::zeros(n),
            mass: DMatrix::zeros(n, n),
            chol: DMatrix::zeros(n, n),
            qdd: DVector::zeros(n),
            aba: vec![AbaBody::default(); n + 1],
            grad: DVector::zeros(n),
            grad_dot: DVector::zeros(n),
            crba_f: vec![0.0; 6 * (crate::crba::lanes_len(n) + crate::crba::LANES)],
        }
    }

    /// Number of joints this workspace is sized for.
    pub fn dof(&self) -> usize {
        self.dof
    }

    pub(crate) fn check(&self, robot: &Robot) -> Result<()> {
        if self.dof != robot.dof() {
            return Err(KinError::WorkspaceMismatch { robot_dof: robot.dof(), workspace_dof: self.dof });
        }
        Ok(())
    }
}
