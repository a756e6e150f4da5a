//! Piecewise paths of straight lines, circular arcs and holds, each segment timed by the
//! quintic scaling of [`super::quintic_scaling`].
//!
//! A segment starts where the previous one ended (the first at the path's start point)
//! and lasts `duration` seconds. With `r = p_start − c` and `s = s(τ)`:
//!
//! - **line** to `b`: `p = p_start + (b − p_start) s`,
//!   `ṗ = (b − p_start) s′/T`, `p̈ = (b − p_start) s″/T²`;
//! - **arc** about the unit axis `a` through the centre `c` by `angle` (right-hand rule):
//!   `p = c + R(a, φ) r`, `φ = angle·s`, `ṗ = φ̇ a × (p − c)`,
//!   `p̈ = φ̈ a × (p − c) + φ̇² a × (a × (p − c))`, `φ̇ = angle·s′/T`, `φ̈ = angle·s″/T²`;
//! - **hold**: `p = p_start` at rest.
//!
//! (`s′`, `s″` are derivatives with respect to `τ = (t − t_start)/T`.)

use lwa4_kin::math::{Vec3, axis_angle};
use serde::{Deserialize, Serialize};

use super::{Setpoint, Trajectory, quintic_scaling};
use crate::error::{CtrlError, Result, check_finite, unit};

/// One segment of a [`Path`]. Points are world coordinates (m), durations seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum PathSegment {
    /// Straight line from the current point to `to`.
    Line {
        /// End point, m.
        to: Vec3,
        /// Duration, s (> 0).
        duration: f64,
    },
    /// Circular arc: the current point rotated about the line through `center` along
    /// `axis` by `angle` (rad, right-hand rule; may be negative or exceed 2π).
    Arc {
        /// A point on the rotation axis (the circle's centre when the start lies in the
        /// plane through `center` normal to `axis`), m.
        center: Vec3,
        /// Rotation axis (normalised here; must be non-zero).
        axis: Vec3,
        /// Swept angle, rad.
        angle: f64,
        /// Duration, s (> 0).
        duration: f64,
    },
    /// Stay at the current point.
    Hold {
        /// Duration, s (> 0).
        duration: f64,
    },
}

impl PathSegment {
    /// Duration of the segment, s.
    pub fn duration(&self) -> f64 {
        match *self {
            PathSegment::Line { duration, .. } | PathSegment::Arc { duration, .. } | PathSegment::Hold { duration } => {
                duration
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Line { delta: Vec3 },
    Arc { center: Vec3, axis: Vec3, angle: f64 },
    Hold,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    t_start: f64,
    duration: f64,
    from: Vec3,
    to: Vec3,
    kind: Kind,
}

impl Piece {
    fn sample(&self, t: f64) -> Setpoint {
        let inv_t = 1.0 / self.duration;
        let (s, ds, dds) = quintic_scaling((t - self.t_start) * inv_t);
        match self.kind {
            Kind::Line { delta } => Setpoint {
                x: self.from + delta * s,
                x_dot: delta * (ds * inv_t),
                x_ddot: delta * (dds * inv_t * inv_t),
            },
            Kind::Arc { center, axis, angle } => {
                let r0 = self.from - center;
                let r = axis_angle(&axis, angle * s) * r0;
                let phi_d = angle * ds * inv_t;
                let phi_dd = angle * dds * inv_t * inv_t;
                let a_r = axis.cross(&r);
                Setpoint {
                    x: center + r,
                    x_dot: a_r * phi_d,
                    x_ddot: a_r * phi_dd + axis.cross(&a_r) * (phi_d * phi_d),
                }
            }
            Kind::Hold => Setpoint::at_rest(self.from),
        }
    }
}

/// A piecewise path of [`PathSegment`]s starting at `start` at time `t0`.
///
/// ```
/// use lwa4_ctrl::{Path, PathSegment, Trajectory};
/// use nalgebra::Vector3;
/// let p = Path::new(Vector3::zeros(), 0.0, &[PathSegment::Line { to: Vector3::new(0.0, 0.1, 0.0), duration: 2.0 }])?;
/// let mid = p.sample(1.0);
/// assert!((mid.x.y - 0.05).abs() < 1e-15); // s(½) = ½
/// assert!(p.sample(2.0).x_dot.norm() < 1e-15); // at rest at the corner
/// # Ok::<(), lwa4_ctrl::CtrlError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    start: Vec3,
    t0: f64,
    pieces: Vec<Piece>,
}

impl Path {
    /// Builds the path; fails on non-finite points, non-positive durations or a zero arc
    /// axis. An empty segment list gives a path that holds `start`.
    pub fn new(start: Vec3, t0: f64, segments: &[PathSegment]) -> Result<Path> {
        check_finite("path start", start.as_slice())?;
        check_finite("path start time", &[t0])?;
        let mut pieces = Vec::with_capacity(segments.len());
        let mut t = t0;
        let mut from = start;
        for seg in segments {
            let duration = seg.duration();
            if !duration.is_finite() || duration <= 0.0 {
                return Err(CtrlError::InvalidParameter {
                    what: "path segment duration",
                    reason: format!("must be finite and > 0, got {duration}"),
                });
            }
            let (kind, to) = match *seg {
                PathSegment::Line { to, .. } => {
                    check_finite("line end point", to.as_slice())?;
                    (Kind::Line { delta: to - from }, to)
                }
                PathSegment::Arc { center, axis, angle, .. } => {
                    check_finite("arc centre", center.as_slice())?;
                    check_finite("arc angle", &[angle])?;
                    let axis = unit("arc axis", &axis)?;
                    let to = center + axis_angle(&axis, angle) * (from - center);
                    (Kind::Arc { center, axis, angle }, to)
                }
                PathSegment::Hold { .. } => (Kind::Hold, from),
            };
            pieces.push(Piece { t_start: t, duration, from, to, kind });
            t += duration;
            from = to;
        }
        Ok(Path { start, t0, pieces })
    }

    /// First point of the path.
    pub fn start_point(&self) -> Vec3 {
        self.start
    }

    /// Last point of the path.
    pub fn end_point(&self) -> Vec3 {
        self.pieces.last().map_or(self.start, |p| p.to)
    }

    /// Segment boundaries in time: `t0`, the end of each segment.
    pub fn corner_times(&self) -> Vec<f64> {
        std::iter::once(self.t0).chain(self.pieces.iter().map(|p| p.t_start + p.duration)).collect()
    }
}

impl Trajectory for Path {
    fn sample(&self, t: f64) -> Setpoint {
        if self.pieces.is_empty() || t <= self.t0 {
            return Setpoint::at_rest(self.start);
        }
        // The last piece that starts at or before t.
        let i = self.pieces.partition_point(|p| p.t_start <= t) - 1;
        let piece = &self.pieces[i];
        if t >= piece.t_start + piece.duration {
            return Setpoint::at_rest(piece.to);
        }
        piece.sample(t)
    }
    fn start_time(&self) -> f64 {
        self.t0
    }
    fn end_time(&self) -> f64 {
        self.pieces.last().map_or(self.t0, |p| p.t_start + p.duration)
    }
}
