//! The one error type of `lwa4-kin`.
//!
//! Every fallible call returns [`KinError`]; nothing in this crate panics on user input.
//! Each variant names what was wrong so the message alone tells how to recover.

use thiserror::Error;

/// Errors of model construction and of the kinematics/dynamics calls.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum KinError {
    /// An input vector or matrix has the wrong size.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// The size the robot needs.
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
    /// A result came out NaN or infinite from finite inputs: a product overflowed (for
    /// example `rnea` at `q̇ = 1e200`, whose velocities enter squared). The inputs were
    /// finite and the model within [`crate::bounds`], so the inputs are too large.
    #[error("{what}[{index}] overflowed to {value}: the inputs are too large for f64 arithmetic")]
    NonFiniteResult {
        /// Which result (`rnea`, `forward_dynamics`, `kinetic_energy`, ...).
        what: &'static str,
        /// Index of the first offending element.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A workspace built for another robot was passed.
    #[error(
        "workspace was built for a {workspace_dof}-joint robot, this robot has {robot_dof} joints: build one with Workspace::new(&robot)"
    )]
    WorkspaceMismatch {
        /// Joints of the robot.
        robot_dof: usize,
        /// Joints the workspace was sized for.
        workspace_dof: usize,
    },
    /// The URDF text could not be read or parsed as XML.
    #[error("cannot read URDF: {0}")]
    UrdfParse(String),
    /// The URDF parsed but describes something lwa4 cannot model, or is inconsistent.
    #[error("malformed URDF ({element}): {reason}")]
    MalformedUrdf {
        /// The offending link or joint (`link 'x'`, `joint 'y'`).
        element: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A joint type other than revolute, continuous, prismatic or fixed lies on the chain.
    #[error(
        "joint '{joint}' has type '{kind}', which is not supported (revolute, continuous, prismatic and fixed are)"
    )]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A link name given as base or tip (or queried) does not exist.
    #[error("unknown link '{name}'; known links: {known}")]
    UnknownLink {
        /// The name asked for.
        name: String,
        /// Comma-separated known names.
        known: String,
    },
    /// The URDF branches and no tip link was given.
    #[error("the URDF is a tree with several leaf links; choose a tip, one of: {candidates}")]
    AmbiguousTip {
        /// Comma-separated leaf link names.
        candidates: String,
    },
    /// The chosen chain has no moving joint, or an index is out of range.
    #[error("invalid model: {0}")]
    InvalidModel(String),
    /// A link's inertial parameters are not physical.
    #[error("link '{link}': {reason}")]
    InvalidInertia {
        /// Link name.
        link: String,
        /// Why (non-positive mass, inertia not positive definite, ...).
        reason: String,
    },
    /// A scalar parameter is out of its domain (negative radius, zero direction, ...).
    #[error("invalid parameter {what}: {reason}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// Why.
        reason: String,
    },
    /// The configuration is singular for the requested quantity.
    #[error("singular configuration: {0}")]
    Singular(String),
    /// Reading a file failed.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        reason: String,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, KinError>;

/// Checks that `v` has `expected` elements, all finite.
pub(crate) fn check_vec(what: &'static str, v: &[f64], expected: usize) -> Result<()> {
    check_len(what, v, expected)?;
    check_finite(what, v)
}

/// Checks that `v` has `expected` elements.
pub(crate) fn check_len(what: &'static str, v: &[f64], expected: usize) -> Result<()> {
    if v.len() != expected {
        return Err(KinError::DimensionMismatch { what, expected, got: v.len() });
    }
    Ok(())
}

/// Checks that every element of `v` is finite.
pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<()> {
    match crate::bounds::first_non_finite(v) {
        Some((index, value)) => Err(KinError::NonFinite { what, index, value }),
        None => Ok(()),
    }
}

/// Checks that every element of the result `v` of the call `what` is finite (one pass, at
/// the API boundary), else [`KinError::NonFiniteResult`].
#[inline]
pub(crate) fn check_result(what: &'static str, v: &[f64]) -> Result<()> {
    match crate::bounds::first_non_finite(v) {
        Some((index, value)) => Err(KinError::NonFiniteResult { what, index, value }),
        None => Ok(()),
    }
}
