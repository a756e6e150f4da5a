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
//! tested against central differences). Key frames stop at each key (`ω_d = 0` there).
//!
//! **Sampled** orientations `(t_i, Q_i)` (a recording, a planner's output) pass through
//! every sample *without* stopping: in the chart of the first sample,
//! `Q(t) = Exp(r(t)) ⊗ Q_0`, with `r_i` the world rotation vector of `Q_i ⊗ Q_0⁻¹` — each
//! taken on the branch nearest the previous one (`θ̂(θ − 2π)` or `θ̂ θ`), so a turn past
//! π from the first sample stays continuous — and `r(t)` the clamped cubic spline through
//! the `r_i` of [`crate::trajectory::CubicSpline3`] (C², at rest outside the samples, as
//! for sampled positions). The world angular velocity and acceleration are then exact:
//!
//! - (O1) `ω = J_l(r) ṙ`, `J_l(r) = I + a(θ) [r]× + b(θ) [r]×²`,
//!   `a = (1 − cos θ)/θ²`, `b = (θ − sin θ)/θ³`, `θ = |r|` (the left Jacobian of SO(3):
//!   Barfoot, *State Estimation for Robotics*, 2017, eq. 7.77a; Chirikjian 2012);
//! - (O2) `ω̇ = J_l(r) r̈ + ȧ (r × ṙ) + ḃ r × (r × ṙ) + b ṙ × (r × ṙ)`, the time derivative of
//!   (O1) (`[ṙ]× ṙ = 0`), with `ȧ = α(θ) rᵀṙ`, `ḃ = β(θ) rᵀṙ`, `α = a′(θ)/θ`, `β = b′(θ)/θ`
//!   (power series below θ = 1, where the closed forms cancel).
//!
//! `J_l` is singular at θ = 2π, so the samples and the spline between them must stay within
//! [`MAX_SAMPLED_TURN`] of the first sample (checked at construction, a typed error
//! otherwise); consecutive samples are joined the shortest way, so they must be less than π
//! apart (sample a fast rotation densely enough).

use lwa4_kin::math::{Mat3, Vec3};
use nalgebra::{Quaternion, Rotation3, UnitQuaternion};

use crate::error::{CtrlError, Result};
use crate::trajectory::{CubicSpline3, quintic_scaling};

/// How far, rad, a sampled orientation reference may turn from its first sample (the
/// spline included): 1.9 π = 342°, short of the chart's singularity at 2π
/// ([module docs](self)).
pub const MAX_SAMPLED_TURN: f64 = 1.9 * std::f64::consts::PI;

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
    /// Samples at increasing times, passed through without stopping (a C² spline of the
    /// rotation vector in the first sample's chart, (O1)–(O2)); at rest before the first and
    /// after the last.
    Samples {
        /// The orientation of the first sample, the chart's origin.
        q0: UnitQuaternion<f64>,
        /// The spline of `r(t)`, `Q(t) = Exp(r(t)) ⊗ Q_0`.
        spline: CubicSpline3,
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

    /// Samples `(t_i, Q_i)`: at least two, times as for sampled positions
    /// ([`CubicSpline3::new`]), every sample and the spline between them within
    /// [`MAX_SAMPLED_TURN`] of the first (see the [module docs](self)).
    pub fn samples(times: &[f64], frames: &[UnitQuaternion<f64>]) -> Result<OrientationReference> {
        if times.len() != frames.len() {
            return Err(CtrlError::DimensionMismatch {
                what: "orientation samples",
                expected: times.len(),
                got: frames.len(),
            });
        }
        for f in frames {
            crate::error::check_finite("orientation sample", f.coords.as_slice())?;
        }
        let Some(&q0) = frames.first() else {
            return Err(CtrlError::InvalidParameter {
                what: "orientation samples",
                reason: "need at least 2 samples, got 0".into(),
            });
        };
        let mut r: Vec<Vec3> = Vec::with_capacity(frames.len());
        for f in frames {
            let principal = rot_vector(&(f * q0.inverse()));
            let theta = principal.norm();
            let mut best = principal;
            if let (Some(prev), true) = (r.last(), theta > 0.0) {
                // The other branch of the same rotation: θ̂ (θ − 2π).
                let other = principal * ((theta - 2.0 * std::f64::consts::PI) / theta);
                if (other - prev).norm() < (principal - prev).norm() {
                    best = other;
                }
            }
            r.push(best);
        }
        let spline = CubicSpline3::new(times, &r)?;
        let too_far = |i: usize, t: f64, theta: f64| CtrlError::InvalidParameter {
            what: "orientation samples",
            reason: format!(
                "the reference turns {:.1}° from the first sample at t = {t} s (near sample {i}), more than \
                 {:.0}° (lwa4_ctrl::task::MAX_SAMPLED_TURN, the chart's limit): split the reference",
                theta.to_degrees(),
                MAX_SAMPLED_TURN.to_degrees()
            ),
        };
        // The samples, and the spline at 32 points per interval (a cubic's overshoot).
        for (i, w) in times.windows(2).enumerate() {
            for k in 0..=32 {
                let t = w[0] + (w[1] - w[0]) * (k as f64 / 32.0);
                let theta = spline.eval(t).x.norm();
                if theta > MAX_SAMPLED_TURN {
                    return Err(too_far(i + usize::from(k > 16), t, theta));
                }
            }
        }
        Ok(OrientationReference::Samples { q0, spline })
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
            OrientationReference::Samples { q0, spline } => {
                let p = spline.eval(t);
                let (r, rd, rdd) = (p.x, p.x_dot, p.x_ddot);
                let c = exp_coefficients(r.norm());
                // (O1) ω = J_l(r) ṙ.
                let rxrd = r.cross(&rd);
                let w = rd + rxrd * c.a + r.cross(&rxrd) * c.b;
                // (O2) ω̇ = J_l(r) r̈ + ȧ r×ṙ + ḃ r×(r×ṙ) + b ṙ×(r×ṙ).
                let rxrdd = r.cross(&rdd);
                let jl_rdd = rdd + rxrdd * c.a + r.cross(&rxrdd) * c.b;
                let dot = r.dot(&rd);
                let w_dot = jl_rdd + rxrd * (c.alpha * dot) + r.cross(&rxrd) * (c.beta * dot) + rd.cross(&rxrd) * c.b;
                OrientationSetpoint { q: UnitQuaternion::from_scaled_axis(r) * q0, w, w_dot }
            }
        }
    }
}

/// `a(θ) = (1 − cos θ)/θ²`, `b(θ) = (θ − sin θ)/θ³` and `α = a′/θ`, `β = b′/θ` of (O1)–(O2).
#[derive(Debug, Clone, Copy)]
struct ExpCoefficients {
    a: f64,
    b: f64,
    alpha: f64,
    beta: f64,
}

/// [`ExpCoefficients`] at `θ ≥ 0`: closed forms from θ = 1, below it their power series
/// `a = Σ (−θ²)^k/(2k+2)!`, `b = Σ (−θ²)^k/(2k+3)!`, `α = Σ_{k≥1} 2k (−1)^k θ^{2k−2}/(2k+2)!`,
/// `β = Σ_{k≥1} 2k (−1)^k θ^{2k−2}/(2k+3)!` to k = 9 (truncation below 1e-20 relative).
fn exp_coefficients(theta: f64) -> ExpCoefficients {
    if theta >= 1.0 {
        let (s, c) = theta.sin_cos();
        let (t2, t3) = (theta * theta, theta * theta * theta);
        let (a, b) = ((1.0 - c) / t2, (theta - s) / t3);
        // a′ = (θ sin θ − 2(1 − cos θ))/θ³, b′ = (1 − cos θ)/θ³ − 3(θ − sin θ)/θ⁴.
        let da = (theta * s - 2.0 * (1.0 - c)) / t3;
        let db = (1.0 - c) / t3 - 3.0 * (theta - s) / (t3 * theta);
        return ExpCoefficients { a, b, alpha: da / theta, beta: db / theta };
    }
    let x = -theta * theta;
    // fa = 1/(2k+2)!, fb = 1/(2k+3)!, pow = x^k, prev = x^{k−1}; α = −Σ_{k≥1} 2k x^{k−1} fa,
    // β = −Σ_{k≥1} 2k x^{k−1} fb ((−1)^k θ^{2k−2} = −x^{k−1}).
    let (mut fa, mut fb) = (0.5, 1.0 / 6.0);
    let (mut a, mut b, mut alpha, mut beta) = (0.0, 0.0, 0.0, 0.0);
    let (mut pow, mut prev) = (1.0, 0.0);
    for k in 0..=9 {
        let kf = k as f64;
        a += pow * fa;
        b += pow * fb;
        alpha -= 2.0 * kf * prev * fa;
        beta -= 2.0 * kf * prev * fb;
        prev = pow;
        pow *= x;
        fa /= (2.0 * kf + 3.0) * (2.0 * kf + 4.0);
        fb /= (2.0 * kf + 4.0) * (2.0 * kf + 5.0);
    }
    ExpCoefficients { a, b, alpha, beta }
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
