//! Orientation references and the orientation error (the angular part of pose tasks).
//!
//! # Error: the unit-quaternion error
//!
//! With `Q` the frame's orientation and `Q_d` the reference (world frame), the error
//! quaternion is `Q̃ = Q_d ⊗ Q⁻¹ = (η̃, ε̃)` (a rotation expressed in world axes) and the
//! error vector is
//!
//! `e_o = 2 sgn(η̃) ε̃ = 2 sin(θ/2) u` (θ ∈ [0, π] the angle, u the axis, of `R_d Rᵀ`),
//!
//! equal to the rotation vector `θ u` to second order. The commanded angular acceleration is
//! `α = ω̇_d + K_v (ω_d − ω) + k_p e_o` (Siciliano, Sciavicco, Villani, Oriolo, *Robotics*,
//! 2009, eq. 3.91 for the quaternion error and §8.6.2 / Caccavale, Natale, Siciliano,
//! Villani 1998 for its resolved-acceleration use).
//!
//! **Convergence property.** If the level's rows are met (`ω̇ = α`), then with
//! `Δω = ω_d − ω` the closed loop is exactly `Δω̇ + K_v Δω + k_p e_o = 0`. Since
//! `dη̃/dt = −½ ε̃ᵀ Δω` holds exactly for the world-frame error quaternion, the function
//! `V = 4 k_p (1 − |η̃|) + ½ Δωᵀ Δω` has `V̇ = −Δωᵀ K_v Δω ≤ 0`, and by LaSalle the error
//! converges to `Q̃ = ±1` (zero rotation) from every initial error with `θ < π`, for any
//! scalar `k_p > 0` and positive diagonal `K_v` (the tests integrate it and check `V`).
//! Why the quaternion and not the rotation log: the log error `log(R_d Rᵀ)` would need the
//! inverse of the SO(3) Jacobian and its derivative to make its dynamics linear, is
//! discontinuous at θ = π and costs a trigonometric inverse; the quaternion error is
//! polynomial in the entries, smooth everywhere, and has the global (up to θ = π) Lyapunov
//! function above. Its price: `e_o` is not linear in θ (`2 sin(θ/2)`), so the angular error
//! is not a second-order linear system in θ; the *linear* identity holds for `(e_o, Δω)`.
//! That is why the proportional gain is a scalar (a diagonal `K_p` does not keep `V̇ ≤ 0`).
//!
//! # References
//!
//! [`OrientationReference::Constant`], or key frames `(t_i, Q_i)` joined by slerp with the
//! quintic timing of [`crate::trajectory::quintic_scaling`]: between `t_i` and `t_{i+1}`,
//! `Q(t) = exp(s(τ) θ_i u_i / 2) ⊗ Q_i` with `θ_i u_i` the world rotation vector of
//! `Q_{i+1} ⊗ Q_i⁻¹` (shortest way), so `ω_d = ṡ θ_i u_i`, `ω̇_d = s̈ θ_i u_i` (analytic;
//! tested against central differences).

use lwa4_kin::math::{Mat3, Vec3};
use nalgebra::{Quaternion, Rotation3, UnitQuaternion};

use crate::error::{CtrlError, Result};
use crate::trajectory::quintic_scaling;

/// The desired orientation, angular velocity and angular acceleration at one instant
/// (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationSetpoint {
    /// `Q_d`.
    pub q: UnitQuaternion<f64>,
    /// `ω_d`, rad/s.
    pub w: Vec3,
    /// `ω̇_d`, rad/s².
    pub w_dot: Vec3,
}

/// A reference orientation `Q_d(t)` with analytic `ω_d`, `ω̇_d`.
#[derive(Debug, Clone, PartialEq)]
pub enum OrientationReference {
    /// A fixed orientation.
    Constant(UnitQuaternion<f64>),
    /// Key frames at increasing times, slerp with quintic timing between them; held at
    /// rest before the first and after the last.
    Keyframes {
        /// Times, s (strictly increasing).
        times: Vec<f64>,
        /// Orientations (same length).
        frames: Vec<UnitQuaternion<f64>>,
        /// World rotation vector `θ_i u_i` of each segment (length − 1), precomputed.
        rotvec: Vec<Vec3>,
    },
}

impl OrientationReference {
    /// A constant orientation from a rotation matrix (re-orthonormalised by Shepperd's method).
    pub fn constant(r: &Mat3) -> OrientationReference {
        OrientationReference::Constant(quat_of(r))
    }

    /// Key frames `(t_i, R_i)`: at least one, times finite and strictly increasing.
    pub fn keyframes(times: &[f64], frames: &[UnitQuaternion<f64>]) -> Result<OrientationReference> {
        let bad = |reason: String| CtrlError::InvalidParameter { what: "orientation key frames", reason };
        if times.is_empty() || times.len() != frames.len() {
            return Err(bad(format!(
                "need ≥ 1 key frame and as many times ({} times, {} frames)",
                times.len(),
                frames.len()
            )));
        }
        crate::error::check_finite("key frame times", times)?;
        if times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(bad("times must be strictly increasing".into()));
        }
        for f in frames {
            crate::error::check_finite("key frame", f.coords.as_slice())?;
        }
        let rotvec = frames.windows(2).map(|w| rot_vector(&(w[1] * w[0].inverse()))).collect();
        Ok(OrientationReference::Keyframes { times: times.to_vec(), frames: frames.to_vec(), rotvec })
    }

    /// The setpoint at `t` (allocation-free).
    pub fn sample(&self, t: f64) -> OrientationSetpoint {
        match self {
            OrientationReference::Constant(q) => OrientationSetpoint { q: *q, w: Vec3::zeros(), w_dot: Vec3::zeros() },
            OrientationReference::Keyframes { times, frames, rotvec } => {
                let last = times.len() - 1;
                if t <= times[0] || last == 0 {
                    let q = if t <= times[0] { frames[0] } else { frames[last] };
                    return OrientationSetpoint { q, w: Vec3::zeros(), w_dot: Vec3::zeros() };
                }
                if t >= times[last] {
                    return OrientationSetpoint { q: frames[last], w: Vec3::zeros(), w_dot: Vec3::zeros() };
                }
                let i = times.partition_point(|&ti| ti <= t) - 1;
                let dt = times[i + 1] - times[i];
                let (s, ds, dds) = quintic_scaling((t - times[i]) / dt);
                let rv = rotvec[i];
                let q = UnitQuaternion::from_scaled_axis(rv * s) * frames[i];
                OrientationSetpoint { q, w: rv * (ds / dt), w_dot: rv * (dds / (dt * dt)) }
            }
        }
    }
}

/// The unit quaternion of a rotation matrix (Shepperd's method, normalised).
#[inline]
pub fn quat_of(r: &Mat3) -> UnitQuaternion<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    UnitQuaternion::new_normalize(q.into_inner())
}

/// World rotation vector `θ u` (θ ∈ [0, π]) of a unit quaternion, the shortest way.
pub fn rot_vector(q: &UnitQuaternion<f64>) -> Vec3 {
    let c: &Quaternion<f64> = q.as_ref();
    let (w, v) = if c.w < 0.0 { (-c.w, -c.imag()) } else { (c.w, c.imag()) };
    let s = v.norm();
    if s < 1e-300 {
        return Vec3::zeros();
    }
    v * (2.0 * s.atan2(w) / s)
}

/// The orientation error `e_o = 2 sgn(η̃) ε̃` of `Q̃ = Q_d ⊗ Q⁻¹` (see the [module docs](self)),
/// and `η̃` with the same sign choice (`|η̃|`).
#[inline]
pub fn orientation_error(q_d: &UnitQuaternion<f64>, q: &UnitQuaternion<f64>) -> (Vec3, f64) {
    let e = q_d * q.inverse();
    let c: &Quaternion<f64> = e.as_ref();
    if c.w < 0.0 { (-2.0 * c.imag(), -c.w) } else { (2.0 * c.imag(), c.w) }
}
