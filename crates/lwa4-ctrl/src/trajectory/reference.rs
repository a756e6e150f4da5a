//! The reference trajectory of the thesis experiments (thesis Fig. 6.3; the numbers are
//! docs/design.md §5's, since the thesis gives none).
//!
//! `p0` is the tool point at the start configuration `q0`; offsets from `p0`, in metres,
//! each segment with quintic time scaling (zero velocity and acceleration at every corner):
//!
//! | t (s) | segment |
//! |---|---|
//! | 0–4 | line (0, 0, 0) → (0, 0.15, 0) |
//! | 4–8 | line (0, 0.15, 0) → (0, 0.15, −0.15) |
//! | 8–14 | half circle, radius 0.15, centre (0, 0, −0.15): (−0.15 sin φ, 0.15 cos φ, −0.15), φ = π s |
//! | 14–17 | line (0, −0.15, −0.15) → (0, −0.15, 0) |
//! | 17–20 | line (0, −0.15, 0) → (0, 0, 0) |
//!
//! The half circle is the start point (0, 0.15, −0.15) rotated about the vertical axis
//! through the centre by `φ = π s`: `R_z(φ) (0, 0.15, 0) = (−0.15 sin φ, 0.15 cos φ, 0)`.

use lwa4_kin::math::Vec3;
use lwa4_kin::{Robot, Workspace};

use super::{Path, PathSegment, Setpoint, Trajectory};
use crate::error::Result;

/// Times of the corners of the reference path, s: start, the four corners, end.
pub const REFERENCE_CORNERS: [f64; 6] = [0.0, 4.0, 8.0, 14.0, 17.0, 20.0];

/// The docs/design.md §5 reference path, starting at `p0`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceTrajectory {
    p0: Vec3,
    path: Path,
}

impl ReferenceTrajectory {
    /// The reference path starting at the world point `p0` (m).
    pub fn new(p0: Vec3) -> Result<ReferenceTrajectory> {
        let o = |x: f64, y: f64, z: f64| p0 + Vec3::new(x, y, z);
        let segments = [
            PathSegment::Line { to: o(0.0, 0.15, 0.0), duration: 4.0 },
            PathSegment::Line { to: o(0.0, 0.15, -0.15), duration: 4.0 },
            PathSegment::Arc {
                center: o(0.0, 0.0, -0.15),
                axis: Vec3::z(),
                angle: std::f64::consts::PI,
                duration: 6.0,
            },
            PathSegment::Line { to: o(0.0, -0.15, 0.0), duration: 3.0 },
            PathSegment::Line { to: o(0.0, 0.0, 0.0), duration: 3.0 },
        ];
        Ok(ReferenceTrajectory { p0, path: Path::new(p0, 0.0, &segments)? })
    }

    /// The reference path starting at the tool point of `robot` at `q0` (docs/design.md §5).
    pub fn from_robot(robot: &Robot, q0: &[f64]) -> Result<ReferenceTrajectory> {
        let mut ws = Workspace::new(robot);
        let p0 = lwa4_kin::tool_position(robot, &mut ws, q0)?;
        ReferenceTrajectory::new(p0)
    }

    /// The start (and end) point `p0`.
    pub fn start_point(&self) -> Vec3 {
        self.p0
    }

    /// The underlying [`Path`].
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Trajectory for ReferenceTrajectory {
    fn sample(&self, t: f64) -> Setpoint {
        self.path.sample(t)
    }
    fn start_time(&self) -> f64 {
        0.0
    }
    fn end_time(&self) -> f64 {
        20.0
    }
}
