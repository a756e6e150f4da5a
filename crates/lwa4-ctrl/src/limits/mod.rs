//! Hard joint limits at acceleration level: the limits as data, the bounds they put on
//! the next `q̈`, and saturation in the null space (SNS) that keeps the command inside them.
//!
//! # Where the limits come from
//!
//! One place: the robot's [`lwa4_kin::JointLimits`] of every joint — position (URDF
//! `<limit lower upper>`), velocity (`velocity`), effort (`effort`) and acceleration (URDF
//! has none, so `∞` for a loaded URDF; the built-in LWA4's are
//! [`lwa4_kin::LWA4_ACCELERATION_LIMITS`], `v_max / 0.2 s`). A scenario may override any of
//! them ([`LimitsSpec`]: a derated arm, an acceleration limit for a URDF arm), and says
//! whether they are only **measured** (the default: every thesis run stays bitwise what it
//! was) or **enforced** by the controller:
//!
//! ```json
//! "controller": { "limits": { "mode": "enforce", "velocity": 0.3, "acceleration": [2, 2, 2, 2, 2, 6, 6] } }
//! ```
//!
//! A value is a number (every joint alike) or an array (one per joint); `lower`, `upper`,
//! `velocity`, `acceleration`, `effort` replace the robot's, `horizon` and `margin` tune the
//! bounds ([`bounds`]). `--limits enforce` on the command line and `limits="enforce"` in
//! Python set `mode`, by the names of [`LimitsMode`] ([`crate::names`]).
//!
//! # What enforcing means
//!
//! Each step, [`bounds::acceleration_bounds`] turns position (with braking distance),
//! velocity and acceleration limits into a box `q̈_min ≤ q̈ ≤ q̈_max` for the command, and
//! [`sns::Sns`] finds the command of eq. 5.9 inside it: unchanged when the unconstrained
//! `q̈_ref = J⁺a + θ̈_N` is already inside (bitwise), else joints are saturated and the task
//! re-distributed over the others (Flacco, De Luca & Khatib 2015); the subtask gives way
//! first (scaled by `s_N ∈ [0, 1]`), the task is scaled (`s ∈ [0, 1]`) only when even that
//! cannot keep it. docs/design.md §13 gives the formulas and the choices.

pub mod bounds;
pub mod sns;
pub mod stack_sns;

use lwa4_kin::{JointLimits, Robot};
use serde::{Deserialize, Serialize};

use crate::error::{CtrlError, Result};
use crate::spec::GainValue;

pub use bounds::{
    AccelerationBounds, DEFAULT_LIMITS_HORIZON, DEFAULT_LIMITS_MARGIN, TorqueBounds, acceleration_bounds,
    has_torque_limits, torque_bounds,
};
pub use sns::{Sns, SnsReport};
pub use stack_sns::{SnsLevel, StackSns};

/// What the limits do. Its names (`"measure"`, `"enforce"`) are its serde names, read and
/// written by [`crate::names`] in files, on the command line (`--limits`) and in Python
/// (`limits=`) alike.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LimitsMode {
    /// The simulator measures violations; the controller ignores the limits (the thesis).
    #[default]
    Measure,
    /// The controller keeps the commanded `q̈` and `τ` inside the limits ([`sns`]).
    Enforce,
}

/// A scenario's limits: the mode, overrides of the robot's limits and the tuning of the
/// bounds. See the [module docs](self). Every field is optional; `{}` measures the robot's
/// own limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Measure (default) or enforce.
    #[serde(default)]
    pub mode: LimitsMode,
    /// Lower position limits, rad or m (default the robot's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<GainValue>,
    /// Upper position limits, rad or m (default the robot's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper: Option<GainValue>,
    /// Speed limits `|q̇|`, rad/s or m/s (default the robot's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<GainValue>,
    /// Acceleration limits `|q̈|`, rad/s² or m/s² (default the robot's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<GainValue>,
    /// Effort limits `|τ|`, N·m or N (default the robot's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort: Option<GainValue>,
    /// Time constant `h` of the bounds, s (default [`DEFAULT_LIMITS_HORIZON`]).
    #[serde(default = "default_horizon")]
    pub horizon: f64,
    /// Relative margin `ε` inside the position and velocity limits that the controller
    /// keeps (default [`DEFAULT_LIMITS_MARGIN`]).
    #[serde(default = "default_margin")]
    pub margin: f64,
}

serde_defaults! {
    fn default_horizon() -> f64 = DEFAULT_LIMITS_HORIZON;
    fn default_margin() -> f64 = DEFAULT_LIMITS_MARGIN;
}

impl LimitsSpec {
    /// Enforce the robot's own limits, default tuning.
    pub fn enforce() -> LimitsSpec {
        LimitsSpec {
            mode: LimitsMode::Enforce,
            horizon: DEFAULT_LIMITS_HORIZON,
            margin: DEFAULT_LIMITS_MARGIN,
            ..Default::default()
        }
    }

    /// True when the controller enforces the limits.
    pub fn enforced(&self) -> bool {
        self.mode == LimitsMode::Enforce
    }

    /// Checks what can be checked without the robot: values not NaN and not negative
    /// (velocity, acceleration, effort), `horizon > 0` finite, `0 ≤ margin < 0.5`.
    pub fn check_values(&self) -> Result<()> {
        check_tuning(self.horizon, self.margin)?;
        for (what, v) in [
            ("limits.lower", &self.lower),
            ("limits.upper", &self.upper),
            ("limits.velocity", &self.velocity),
            ("limits.acceleration", &self.acceleration),
            ("limits.effort", &self.effort),
        ] {
            let Some(v) = v else { continue };
            if let Some(x) = v.values().iter().find(|x| x.is_nan()) {
                return Err(CtrlError::InvalidParameter { what, reason: format!("must not be NaN, got {x}") });
            }
            let magnitude = !matches!(what, "limits.lower" | "limits.upper");
            if magnitude && let Some(x) = v.values().iter().find(|x| **x < 0.0) {
                return Err(CtrlError::InvalidParameter { what, reason: format!("must be ≥ 0, got {x}") });
            }
        }
        Ok(())
    }

    /// The limits of every joint of `robot` with this spec's overrides applied (validated
    /// as the robot's own are: `lower ≤ upper`, magnitudes `≥ 0`).
    pub fn joint_limits(&self, robot: &Robot) -> Result<Vec<JointLimits>> {
        self.check_values()?;
        let n = robot.dof();
        let mut lim = robot.limits();
        let mut apply = |what: &'static str, v: &Option<GainValue>, set: fn(&mut JointLimits, f64)| -> Result<()> {
            if let Some(v) = v {
                for (l, x) in lim.iter_mut().zip(v.expand(what, n)?) {
                    set(l, x);
                }
            }
            Ok(())
        };
        apply("limits.lower", &self.lower, |l, x| l.lower = x)?;
        apply("limits.upper", &self.upper, |l, x| l.upper = x)?;
        apply("limits.velocity", &self.velocity, |l, x| l.velocity = x)?;
        apply("limits.acceleration", &self.acceleration, |l, x| l.acceleration = x)?;
        apply("limits.effort", &self.effort, |l, x| l.effort = x)?;
        // The robot's own check, so a bad override fails as a bad URDF limit does.
        for (c, l) in lim.iter().enumerate() {
            robot.check_limits(c, l)?;
        }
        Ok(lim)
    }

    /// The enforced limits for `robot` (None in measure mode).
    pub fn build(&self, robot: &Robot) -> Result<Option<EnforcedLimits>> {
        let lim = self.joint_limits(robot)?;
        Ok(self.enforced().then_some(EnforcedLimits { limits: lim, horizon: self.horizon, margin: self.margin }))
    }
}

/// `horizon > 0` finite and `0 ≤ margin < 0.5`: the tuning of the bounds, as
/// [`LimitsSpec`] and [`EnforcedLimits`] both carry it.
fn check_tuning(horizon: f64, margin: f64) -> Result<()> {
    crate::error::check_pos("limits.horizon", horizon)?;
    if !(margin.is_finite() && (0.0..0.5).contains(&margin)) {
        return Err(CtrlError::InvalidParameter {
            what: "limits.margin",
            reason: format!("must be finite, ≥ 0 and < 0.5, got {margin}"),
        });
    }
    Ok(())
}

/// Limits the controller enforces: per joint, and the tuning of the bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct EnforcedLimits {
    /// One per joint.
    pub limits: Vec<JointLimits>,
    /// Time constant `h` of the bounds, s.
    pub horizon: f64,
    /// Relative margin `ε` kept inside position and velocity limits.
    pub margin: f64,
}

impl EnforcedLimits {
    /// The robot's own limits, default tuning.
    pub fn of(robot: &Robot) -> EnforcedLimits {
        EnforcedLimits { limits: robot.limits(), horizon: DEFAULT_LIMITS_HORIZON, margin: DEFAULT_LIMITS_MARGIN }
    }

    /// Fails unless these limits fit `robot`: one per joint, each valid by the robot's own
    /// check ([`Robot::check_limits`]), the horizon and margin in range.
    pub fn check(&self, robot: &Robot) -> Result<()> {
        let n = robot.dof();
        if self.limits.len() != n {
            return Err(CtrlError::DimensionMismatch { what: "limits", expected: n, got: self.limits.len() });
        }
        check_tuning(self.horizon, self.margin)?;
        for (c, l) in self.limits.iter().enumerate() {
            robot.check_limits(c, l)?;
        }
        Ok(())
    }
}
