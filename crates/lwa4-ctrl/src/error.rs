//! The one error type of `lwa4-ctrl`.
//!
//! Every fallible call returns [`CtrlError`]; nothing in this crate panics on user input.
//! Kinematics errors (wrong lengths, NaN in `q`, a workspace for another robot) arrive
//! wrapped as [`CtrlError::Kin`].

use lwa4_kin::KinError;
use thiserror::Error;

/// Errors of controller construction and of the control step.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CtrlError {
    /// An error of the kinematics/dynamics layer (wrong length, NaN in `q`/`q̇`, ...).
    #[error(transparent)]
    Kin(#[from] KinError),
    /// A parameter is out of its domain: a negative or NaN gain, a zero direction `u`, a
    /// negative radius, an influence distance not beyond the safety distance, ...
    #[error("invalid parameter {what}: {reason}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// Why, and what is accepted.
        reason: String,
    },
    // Deliberate repetition: these variants match `KinError`'s (same wording), because each
    // crate has its one error enum (house rule) and ctrl checks its own inputs.
    /// An input vector has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// The size needed.
        expected: usize,
        /// The size passed.
        got: usize,
    },
    /// An input contains NaN or an infinity.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Index of the first offending element.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A result came out NaN or infinite from finite inputs (a product overflowed: the
    /// inputs are too large); `what` names the result.
    #[error("{what}[{index}] overflowed to {value}: the inputs are too large for f64 arithmetic")]
    NonFiniteResult {
        /// Which result.
        what: &'static str,
        /// Index of the first offending element.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// `J Jᵀ` is (numerically) singular, so the exact pseudo-inverse `Jᵀ(J Jᵀ)⁻¹` (thesis
    /// eq. 5.7) does not exist. Recover by choosing the damped or SVD policy
    /// ([`crate::PinvPolicy`]), which stay bounded at singularities.
    #[error(
        "singular configuration: J Jᵀ is singular (σ_min = {sigma_min:e}); the exact pseudo-inverse is undefined here, use the damped or svd policy"
    )]
    Singular {
        /// Smallest singular value of the 3×n position Jacobian.
        sigma_min: f64,
    },
    /// An objective was evaluated before [`crate::Objective::prepare`] bound it to this
    /// robot (or it was prepared for a robot with another number of joints).
    #[error("objective '{objective}' is not prepared for this robot: call prepare(&robot) first")]
    NotPrepared {
        /// The objective's name.
        objective: &'static str,
    },
    /// A name that is not one of an enum's serde names (see [`crate::names`]): an unknown
    /// integrator, model, policy or law. Recover by using one of `expected`.
    #[error("{what}: unknown name '{got}'; expected one of {}", crate::names::quoted(expected))]
    UnknownName {
        /// The setting, e.g. `"integrator"` or `"--model"`.
        what: String,
        /// The name given.
        got: String,
        /// Every valid name.
        expected: Vec<&'static str>,
    },
    /// The robot's geometry does not allow the requested construction (e.g. a robot with
    /// no link of non-zero length at q = 0).
    #[error("geometry: {0}")]
    Geometry(String),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, CtrlError>;

/// Checks that `v` has `expected` elements, all finite.
pub(crate) fn check_vec(what: &'static str, v: &[f64], expected: usize) -> Result<()> {
    if v.len() != expected {
        return Err(CtrlError::DimensionMismatch { what, expected, got: v.len() });
    }
    check_finite(what, v)
}

/// Checks that every element of `v` is finite.
pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<()> {
    match lwa4_kin::bounds::first_non_finite(v) {
        Some((index, value)) => Err(CtrlError::NonFinite { what, index, value }),
        None => Ok(()),
    }
}

/// Checks that a scalar parameter is finite and `≥ 0`.
pub(crate) fn check_nonneg(what: &'static str, v: f64) -> Result<()> {
    if !v.is_finite() || v < 0.0 {
        return Err(CtrlError::InvalidParameter { what, reason: format!("must be finite and ≥ 0, got {v}") });
    }
    Ok(())
}

/// Checks that a scalar parameter is finite and `> 0`.
pub(crate) fn check_pos(what: &'static str, v: f64) -> Result<()> {
    if !v.is_finite() || v <= 0.0 {
        return Err(CtrlError::InvalidParameter { what, reason: format!("must be finite and > 0, got {v}") });
    }
    Ok(())
}

/// Checks that a scalar parameter is finite.
pub(crate) fn check_scalar(what: &'static str, v: f64) -> Result<()> {
    if !v.is_finite() {
        return Err(CtrlError::InvalidParameter { what, reason: format!("must be finite, got {v}") });
    }
    Ok(())
}

/// Returns `u / |u|`, or an error when `u` is zero or not finite.
pub(crate) fn unit(what: &'static str, u: &lwa4_kin::math::Vec3) -> Result<lwa4_kin::math::Vec3> {
    check_finite(what, u.as_slice())?;
    let n = u.norm();
    if n < 1e-12 {
        return Err(CtrlError::InvalidParameter { what, reason: "direction must be non-zero".into() });
    }
    Ok(u / n)
}

/// Checks that every entry of `v` is finite (else [`CtrlError::NonFinite`]) and at most
/// `max` in magnitude (else [`CtrlError::InvalidParameter`] naming `unit` and the bound of
/// [`lwa4_kin::bounds`] it comes from): the range check of a parameter whose products with
/// time or velocity could overflow.
pub(crate) fn check_bounded(what: &'static str, v: &[f64], max: f64, bound: &str) -> Result<()> {
    check_finite(what, v)?;
    match lwa4_kin::bounds::first_beyond(v, max) {
        Some((i, x)) => Err(CtrlError::InvalidParameter {
            what,
            reason: format!("component {i} is {x:e}, beyond ±{max:e} (lwa4_kin::bounds::{bound})"),
        }),
        None => Ok(()),
    }
}

/// Checks that every element of the result `v` is finite, else [`CtrlError::NonFiniteResult`].
#[inline]
pub(crate) fn check_result(what: &'static str, v: &[f64]) -> Result<()> {
    match lwa4_kin::bounds::first_non_finite(v) {
        Some((index, value)) => Err(CtrlError::NonFiniteResult { what, index, value }),
        None => Ok(()),
    }
}
