//! # lwa4-kin: robot model, kinematics and dynamics
//!
//! An immutable [`Robot`] (a serial chain: the built-in SCHUNK LWA4, a DH table or a URDF
//! chain) plus a preallocated [`Workspace`], in the manner of Pinocchio's `Model`/`Data`.
//! Every algorithm takes `(&Robot, &mut Workspace, inputs…)`, checks its inputs, writes
//! into the workspace and allocates nothing:
//!
//! | quantity | function | thesis |
//! |---|---|---|
//! | tool point, link frames | [`tool_position`], [`link_poses`] | eq. 4.3–4.7 |
//! | 6×n point Jacobian (world-aligned) | [`tool_jacobian`], [`point_jacobian`] | eq. 4.8–4.15 |
//! | `J̇`, `J̇ q̇` | [`tool_jacobian_dot`], [`tool_jdot_qd`] | eq. 5.3 |
//! | any frame on any link: pose, `J`, `J̇`, `J̇ q̇` | [`frame`] | eq. 4.3–4.15, 5.3 |
//! | `τ = M q̈ + C q̇ + G` | [`rnea()`], [`bias`], [`gravity`] | eq. 4.34 |
//! | `M(q)` | [`crba()`] | eq. 4.21 |
//! | `q̈ = M⁻¹(τ − C q̇ − G)`, articulated-body algorithm, O(n) | [`forward_dynamics`], [`aba_from_state`] | eq. 5.8 |
//! | the same by CRBA + RNEA + Cholesky, O(n³) | [`forward_dynamics_crba`] | eq. 5.8 |
//! | energies | [`kinetic_energy`], [`potential_energy`] | eq. 4.21, 4.23 |
//! | manipulability and gradients | [`measures`] | eq. 5.27, 5.29, 5.34 |
//!
//! A model saves and restores exactly, to the last bit, whatever made it: [`Robot::to_state`],
//! [`Robot::from_state`] and `serde` on [`Robot`] itself ([`state`]).
//!
//! ```
//! use lwa4_kin::{Robot, Workspace, LWA4_Q0};
//! let robot = Robot::lwa4();
//! let mut ws = Workspace::new(&robot);
//! let g = lwa4_kin::gravity(&robot, &mut ws, &LWA4_Q0)?;
//! assert!((g[1] - 14.2).abs() < 0.1); // N·m on joint 2 (docs/design.md §3)
//! let w = lwa4_kin::manipulability(&robot, &mut ws, &LWA4_Q0)?;
//! assert!((w - 0.039849).abs() < 1e-6);
//! # Ok::<(), lwa4_kin::KinError>(())
//! ```
//!
//! Conventions: SI units; Jacobian rows `vx vy vz ωx ωy ωz`; link `k` (1..=n) is moved by
//! joint `k`, link 0 is the base; see [`robot`] for frames.

#![warn(missing_docs)]
// The algorithms index several per-joint arrays with one joint index, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod aba;
pub mod bounds;
pub mod crba;
pub mod dh;
pub mod dynamics;
pub mod error;
pub mod fk;
pub mod frame;
pub mod inertia;
pub mod jacobian;
pub mod lwa4;
pub mod math;
pub mod measures;
pub mod rnea;
pub mod robot;
pub mod spatial;
pub mod state;
pub mod trig;
pub mod urdf;
pub mod workspace;
pub mod xml_guard;

pub use aba::{aba_from_state, forward_dynamics, forward_dynamics_from_state};
pub use crba::{composite_inertias_from_state, crba, crba_from_state};
pub use dh::DhRow;
pub use dynamics::{
    forward_dynamics_crba, forward_dynamics_crba_from_state, gravity, gravity_dot, gravity_dot_from_state,
    gravity_from_state, kinetic_energy, potential_energy, potential_energy_from_state,
};
pub use error::{KinError, Result};
pub use fk::{
    forward_kinematics, forward_velocity, link_origin_from_state, link_poses, link_poses_from_state, tool_position,
};
pub use frame::{
    BodyFrame, frame_jacobian_dot_from_state, frame_jacobian_from_state, frame_jdot_qd_from_state, frame_kinematics,
    frame_pose_from_state, velocity_product_from_state,
};
pub use inertia::Inertia;
pub use jacobian::{
    point_jacobian, point_jacobian_dot, point_jacobian_dot_from_state, point_jacobian_from_state, tool_jacobian,
    tool_jacobian_dot, tool_jacobian_dot_from_state, tool_jacobian_from_state, tool_jdot_qd, tool_jdot_qd_from_state,
};
pub use lwa4::{LWA4_ACCELERATION_LIMITS, LWA4_DH, LWA4_Q0, LWA4_TOOL};
pub use measures::{
    compatibility, compatibility_gradient, compatibility_gradient_dot, det_jjt, det_jjt_gradient, det_jjt_gradient_dot,
    manipulability, manipulability_gradient, manipulability_gradient_dot,
};
pub use rnea::{bias, bias_from_state, coriolis, rnea};
pub use robot::{Joint, JointKind, JointLimits, Link, Robot};
pub use state::RobotState;
pub use urdf::{ClearanceGeometry, CollisionGeometry, CollisionShape, Primitive, UrdfOptions, UrdfReport};
pub use workspace::Workspace;
