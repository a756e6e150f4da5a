//! Desired tool-point trajectories `x_d(t)`, with analytic `ẋ_d(t)` and `ẍ_d(t)`.
//!
//! The main task of thesis eq. 5.9 needs the desired position, velocity and acceleration of
//! the tool point at every control instant. A [`Trajectory`] returns all three as a
//! [`Setpoint`]; every implementation here differentiates analytically (the tests compare
//! against central differences):
//!
//! | type | what | file |
//! |---|---|---|
//! | [`ReferenceTrajectory`] | the docs/design.md §5 path of the thesis experiments (Fig. 6.3) | `reference.rs` |
//! | [`Path`] | lines, circular arcs and holds, each with quintic time scaling | `path.rs` |
//! | [`ConstantTarget`] | a fixed point (regulation) | `constant.rs` |
//! | [`SampledTrajectory`] | user samples through a clamped cubic spline | `samples.rs` |
//!
//! Before its start time and after its end time a trajectory holds its first and last point
//! at rest, so any `t` (finite) is valid.
//!
//! # Quintic time scaling
//!
//! Each path segment runs its geometric parameter `s` from 0 to 1 with
//! `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, `τ = (t − t_start)/T` (Lynch & Park, *Modern Robotics*, 2017,
//! §9.2.2.1): `s`, `ṡ` and `s̈` are 0/1, 0, 0 at both ends, so velocity and acceleration
//! vanish at every corner (docs/design.md §5).

mod constant;
mod path;
mod reference;
mod samples;

pub use constant::ConstantTarget;
pub use path::{Path, PathSegment};
pub use reference::{REFERENCE_CORNERS, ReferenceTrajectory};
pub use samples::{CubicSpline3, MIN_SAMPLE_INTERVAL, SampledTrajectory};

use lwa4_kin::math::Vec3;

/// Desired position, velocity and acceleration of the tool point at one instant (world
/// frame, m, m/s, m/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Setpoint {
    /// `x_d`, m.
    pub x: Vec3,
    /// `ẋ_d`, m/s.
    pub x_dot: Vec3,
    /// `ẍ_d`, m/s².
    pub x_ddot: Vec3,
}

impl Setpoint {
    /// A point at rest.
    pub fn at_rest(x: Vec3) -> Setpoint {
        Setpoint { x, x_dot: Vec3::zeros(), x_ddot: Vec3::zeros() }
    }
}

/// A desired tool-point trajectory: `x_d(t)`, `ẋ_d(t)`, `ẍ_d(t)` for any finite `t`.
///
/// Implementations must be cheap and allocation-free in [`Trajectory::sample`]: the
/// controller calls it once per step. Shared between controllers as
/// `Arc<dyn Trajectory>` (hence `Send + Sync`).
pub trait Trajectory: Send + Sync + std::fmt::Debug {
    /// Setpoint at time `t` (s). Before [`Trajectory::start_time`] and after
    /// [`Trajectory::end_time`] the trajectory holds its end points at rest.
    fn sample(&self, t: f64) -> Setpoint;
    /// First time at which the trajectory moves, s.
    fn start_time(&self) -> f64;
    /// Time after which the trajectory holds still, s (`+∞` is allowed).
    fn end_time(&self) -> f64;
}

/// Quintic time scaling `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` and its first two derivatives with
/// respect to `τ`, for `τ` clamped to `[0, 1]`.
#[inline]
pub fn quintic_scaling(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let t3 = t2 * t;
    let s = t3 * (10.0 - 15.0 * t + 6.0 * t2);
    let ds = 30.0 * t2 * (1.0 - 2.0 * t + t2);
    let dds = 60.0 * t * (1.0 - 3.0 * t + 2.0 * t2);
    (s, ds, dds)
}
