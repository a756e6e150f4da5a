//! Spherical obstacles and their motion `p_o(t)`, `ṗ_o(t)`.
//!
//! The thesis's obstacles are points (§6.3.5, "the obstacle placement is taken as the mass
//! center"); here a sphere of radius `r ≥ 0` (0 is the thesis's point) that is static or
//! moves:
//!
//! | motion | `p_o(t)` | `ṗ_o(t)` |
//! |---|---|---|
//! | static | `p` | 0 |
//! | linear | `p_0 + v t` | `v` |
//! | circular | `c + R(a, ω t)(p_0 − c)` | `ω a × (p_o − c)` |
//! | samples | clamped cubic spline ([`crate::CubicSpline3`]) | its derivative |

use lwa4_kin::bounds::{MAX_LENGTH, MAX_SPEED};
use lwa4_kin::math::{Vec3, axis_angle};

use crate::error::{Result, check_bounded, check_nonneg, unit};
use crate::trajectory::CubicSpline3;

// Deliberate repetition: `crate::spec::MotionSpec` mirrors these variants as the strict
// serde file format (samples as lists, not a built spline); this is the validated runtime form.
/// How an obstacle's centre moves.
#[derive(Debug, Clone, PartialEq)]
pub enum ObstacleMotion {
    /// At rest at `position` (m).
    Static {
        /// Centre, m.
        position: Vec3,
    },
    /// Uniform straight motion: `p = start + velocity · t`.
    Linear {
        /// Centre at `t = 0`, m.
        start: Vec3,
        /// Velocity, m/s.
        velocity: Vec3,
    },
    /// Uniform circular motion: `start` rotated about the line through `center` along the
    /// unit `axis` by `angular_velocity · t` (rad/s, right-hand rule).
    Circular {
        /// A point on the rotation axis, m.
        center: Vec3,
        /// Rotation axis (unit).
        axis: Vec3,
        /// Centre at `t = 0`, m.
        start: Vec3,
        /// Angular velocity, rad/s.
        angular_velocity: f64,
    },
    /// Through samples (a clamped cubic spline; at rest outside the sample times).
    Samples(CubicSpline3),
}

impl ObstacleMotion {
    /// A static obstacle at `position`.
    pub fn fixed(position: Vec3) -> ObstacleMotion {
        ObstacleMotion::Static { position }
    }

    /// Checks that every number is finite and the circular axis non-zero (normalising it),
    /// positions within `lwa4_kin::bounds::MAX_LENGTH` m and speeds within
    /// `lwa4_kin::bounds::MAX_SPEED` (m/s, rad/s), so that `p_o(t)`, `ṗ_o(t)` stay finite.
    pub fn validated(self) -> Result<ObstacleMotion> {
        match self {
            ObstacleMotion::Static { position } => {
                check_bounded("obstacle position", position.as_slice(), MAX_LENGTH, "MAX_LENGTH")?;
                Ok(ObstacleMotion::Static { position })
            }
            ObstacleMotion::Linear { start, velocity } => {
                check_bounded("obstacle start", start.as_slice(), MAX_LENGTH, "MAX_LENGTH")?;
                check_bounded("obstacle velocity", velocity.as_slice(), MAX_SPEED, "MAX_SPEED")?;
                Ok(ObstacleMotion::Linear { start, velocity })
            }
            ObstacleMotion::Circular { center, axis, start, angular_velocity } => {
                check_bounded("obstacle circle centre", center.as_slice(), MAX_LENGTH, "MAX_LENGTH")?;
                check_bounded("obstacle start", start.as_slice(), MAX_LENGTH, "MAX_LENGTH")?;
                check_bounded("obstacle angular velocity", &[angular_velocity], MAX_SPEED, "MAX_SPEED")?;
                let axis = unit("obstacle circle axis", &axis)?;
                Ok(ObstacleMotion::Circular { center, axis, start, angular_velocity })
            }
            ObstacleMotion::Samples(s) => Ok(ObstacleMotion::Samples(s)),
        }
    }

    /// Centre and its velocity at time `t`.
    #[inline]
    pub fn state(&self, t: f64) -> (Vec3, Vec3) {
        match self {
            ObstacleMotion::Static { position } => (*position, Vec3::zeros()),
            ObstacleMotion::Linear { start, velocity } => (start + velocity * t, *velocity),
            ObstacleMotion::Circular { center, axis, start, angular_velocity } => {
                let r = axis_angle(axis, angular_velocity * t) * (start - center);
                (center + r, axis.cross(&r) * *angular_velocity)
            }
            ObstacleMotion::Samples(s) => {
                let sp = s.eval(t);
                (sp.x, sp.x_dot)
            }
        }
    }
}

/// A spherical obstacle of radius `r ≥ 0` (0: the thesis's point obstacle).
#[derive(Debug, Clone, PartialEq)]
pub struct Sphere {
    radius: f64,
    motion: ObstacleMotion,
}

impl Sphere {
    /// A sphere with the given radius (m, finite, ≥ 0) and motion.
    pub fn new(radius: f64, motion: ObstacleMotion) -> Result<Sphere> {
        check_nonneg("obstacle radius", radius)?;
        Ok(Sphere { radius, motion: motion.validated()? })
    }

    /// A static sphere at `center`.
    pub fn fixed(center: Vec3, radius: f64) -> Result<Sphere> {
        Sphere::new(radius, ObstacleMotion::fixed(center))
    }

    /// Radius, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The motion.
    pub fn motion(&self) -> &ObstacleMotion {
        &self.motion
    }

    /// Centre at time `t`, m.
    pub fn position(&self, t: f64) -> Vec3 {
        self.motion.state(t).0
    }

    /// Centre and velocity at time `t`.
    pub fn state(&self, t: f64) -> (Vec3, Vec3) {
        self.motion.state(t)
    }
}
