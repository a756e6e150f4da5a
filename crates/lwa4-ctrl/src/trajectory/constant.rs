//! A constant target: regulation to a fixed point.

use lwa4_kin::math::Vec3;

use super::{Setpoint, Trajectory};
use crate::error::{Result, check_finite};

/// `x_d(t) = x`, `ẋ_d = ẍ_d = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantTarget {
    x: Vec3,
}

impl ConstantTarget {
    /// A target at the world point `x` (m); fails on NaN or infinities.
    pub fn new(x: Vec3) -> Result<ConstantTarget> {
        check_finite("target", x.as_slice())?;
        Ok(ConstantTarget { x })
    }

    /// The target point.
    pub fn point(&self) -> Vec3 {
        self.x
    }
}

impl Trajectory for ConstantTarget {
    fn sample(&self, _t: f64) -> Setpoint {
        Setpoint::at_rest(self.x)
    }
    fn start_time(&self) -> f64 {
        0.0
    }
    fn end_time(&self) -> f64 {
        0.0
    }
}
