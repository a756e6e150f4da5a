//! The main task: computed-torque tracking of the tool position (thesis §5.4.1).
//!
//! Thesis eq. 5.9: `τ = M_c {J⁺ (ẍ_d + K_v ė + K_p e − J̇ q̇) + θ̈_N} + N_c`, with
//! `e = x_d − x` the tool-position error, `K_p`, `K_v` diagonal gains, `M_c` the model's
//! mass matrix and `N_c` its nonlinear terms (gravity only in the thesis, §6.1; or the
//! full bias `C q̇ + G`, see [`crate::BiasModel`]).
//!
//! With an exact model, `N_c = C q̇ + G` and full-rank `J`, the closed loop reduces to
//! thesis eq. 5.12, `ë + K_v ė + K_p e = 0` (the controller tests integrate it).
//!
//! This module computes the bracket's task part; [`crate::Controller::step`] assembles the
//! torque.

use lwa4_kin::math::{Jacobian, Mat3, Vec3, jt_mul};
use nalgebra::DVector;

use crate::trajectory::Setpoint;

/// The task-space quantities of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskCommand {
    /// `e = x_d − x`, m.
    pub e: Vec3,
    /// `ė = ẋ_d − ẋ`, m/s.
    pub e_dot: Vec3,
    /// `ẍ_d + K_v ė + K_p e − J̇ q̇`, m/s² (the vector `J⁺` maps to joint space in eq. 5.9).
    pub accel: Vec3,
}

/// Thesis eq. 5.9, inside the bracket: `a = ẍ_d + K_v ė + K_p e − J̇ q̇`, with `e = x_d − x`
/// and `ė = ẋ_d − ẋ` (`ẋ = J q̇`), diagonal gains `kp`, `kv`.
#[inline]
pub fn task_command(sp: &Setpoint, x: &Vec3, x_dot: &Vec3, jdot_qd: &Vec3, kp: &Vec3, kv: &Vec3) -> TaskCommand {
    let e = sp.x - x;
    let e_dot = sp.x_dot - x_dot;
    let accel = sp.x_ddot + kv.component_mul(&e_dot) + kp.component_mul(&e) - jdot_qd;
    TaskCommand { e, e_dot, accel }
}

/// Thesis eq. 5.9: the task part of the joint acceleration, `out = J⁺ a = Jᵀ (W a)`
/// ([`crate::pinv`]).
#[inline]
pub fn task_acceleration(j: &Jacobian, w: &Mat3, accel: &Vec3, out: &mut DVector<f64>) {
    jt_mul(j, &(w * accel), out);
}
