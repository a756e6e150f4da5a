//! # lwa4
//!
//! Self-motion (null-space) control of kinematically redundant serial arms, with the
//! SCHUNK LWA4 7-DOF arm built in.
//!
//! This facade re-exports the three library crates:
//!
//! - [`kin`] (`lwa4-kin`): robot model (DH table, URDF, the built-in LWA4), forward
//!   kinematics, point Jacobians and their time derivatives, recursive Newton–Euler
//!   dynamics, the composite-rigid-body mass matrix, forward dynamics and the
//!   manipulability measures with analytic gradients;
//! - [`ctrl`] (`lwa4-ctrl`): trajectories, the computed-torque main task (thesis eq. 5.9)
//!   and the null-space subtask controller (eqs. 5.13–5.14) with every objective;
//! - [`sim`] (`lwa4-sim`): the closed-loop simulation, the thesis experiments, MCAP
//!   recordings and plots.
//!
//! The applications on top are crates of their own: `lwa4-cli` is the `lwa4` command line
//! (this package's binary, `src/bin/lwa4.rs`), `lwa4-report` the thesis reproduction
//! report (`lwa4 reproduce`).
//!
//! ```
//! use lwa4::kin::{Robot, Workspace};
//! let robot = Robot::lwa4();
//! let mut ws = Workspace::new(&robot);
//! let p = lwa4::kin::tool_position(&robot, &mut ws, &[0.0; 7]).unwrap();
//! assert!((p.z - 1.020948).abs() < 1e-12);
//! ```

pub use lwa4_ctrl as ctrl;
pub use lwa4_kin as kin;
pub use lwa4_sim as sim;

/// The README's Rust examples, compiled and run as doctests so they stay true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
