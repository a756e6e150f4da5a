//! User-supplied samples, interpolated by a **clamped cubic spline** with zero end slopes.
//!
//! Given times `t_0 < … < t_N` and points `x_i` (N ≥ 1), the spline is the C² piecewise
//! cubic through every sample with `ẋ(t_0) = ẋ(t_N) = 0` (de Boor, *A Practical Guide to
//! Splines*, 2001, ch. IV "complete" spline; Burden & Faires, *Numerical Analysis*, §3.5,
//! Algorithm 3.5). On `[t_i, t_{i+1}]`, `h = t_{i+1} − t_i`, with second derivatives `M_i`:
//!
//! `x(t) = M_i (t_{i+1} − t)³/(6h) + M_{i+1} (t − t_i)³/(6h)
//!        + (x_i/h − M_i h/6)(t_{i+1} − t) + (x_{i+1}/h − M_{i+1} h/6)(t − t_i)`,
//!
//! and the `M_i` solve the diagonally dominant tridiagonal system of the continuity of
//! `ẋ` (solved once, by the Thomas algorithm, at construction).
//!
//! Why this interpolation: position, velocity and acceleration are continuous inside the
//! samples (the controller feeds `ẍ_d` forward, so a jump in `ẍ_d` would be a torque
//! step), and the zero end slopes match the hold at rest before the first and after the
//! last sample, so `x_d` and `ẋ_d` are continuous for all `t` (`ẍ_d` may jump at the two
//! ends). The spline passes exactly through the samples.

use lwa4_kin::math::Vec3;

use super::{Setpoint, Trajectory};
use lwa4_kin::bounds::{MAX_LENGTH, MAX_TIME};

use crate::error::{CtrlError, Result, check_bounded};

/// Shortest interval between two sample times, s. With points within
/// `lwa4_kin::bounds::MAX_LENGTH` it bounds the spline's velocity (≤ 2e15 m/s) and
/// acceleration (≤ 1e25 m/s²), so that samples 1e-300 s apart are an error at construction
/// instead of an infinite acceleration at run time.
pub const MIN_SAMPLE_INTERVAL: f64 = 1e-9;

/// A clamped (zero end velocity) cubic spline through 3-D samples. See the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline3 {
    t: Vec<f64>,
    x: Vec<Vec3>,
    m: Vec<Vec3>,
}

impl CubicSpline3 {
    /// Builds the spline through `(times[i], points[i])`. Needs at least two samples, all
    /// finite, points within `lwa4_kin::bounds::MAX_LENGTH` m, times within
    /// `lwa4_kin::bounds::MAX_TIME` s increasing by at least [`MIN_SAMPLE_INTERVAL`].
    pub fn new(times: &[f64], points: &[Vec3]) -> Result<CubicSpline3> {
        if times.len() != points.len() {
            return Err(CtrlError::DimensionMismatch {
                what: "sample points",
                expected: times.len(),
                got: points.len(),
            });
        }
        if times.len() < 2 {
            return Err(CtrlError::InvalidParameter {
                what: "samples",
                reason: format!("need at least 2 samples, got {}", times.len()),
            });
        }
        check_bounded("sample times", times, MAX_TIME, "MAX_TIME")?;
        for p in points {
            check_bounded("sample points", p.as_slice(), MAX_LENGTH, "MAX_LENGTH")?;
        }
        if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(CtrlError::InvalidParameter {
                what: "sample times",
                reason: format!("must increase strictly; t[{}] = {} ≥ t[{}] = {}", i, times[i], i + 1, times[i + 1]),
            });
        }
        if let Some(i) = times.windows(2).position(|w| w[1] - w[0] < MIN_SAMPLE_INTERVAL) {
            return Err(CtrlError::InvalidParameter {
                what: "sample times",
                reason: format!(
                    "t[{}] = {} and t[{}] = {} are {:e} s apart, less than {MIN_SAMPLE_INTERVAL:e} s \
                     (lwa4_ctrl::trajectory::MIN_SAMPLE_INTERVAL)",
                    i,
                    times[i],
                    i + 1,
                    times[i + 1],
                    times[i + 1] - times[i]
                ),
            });
        }
        let n = times.len() - 1;
        let h: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        let slope = |i: usize| (points[i + 1] - points[i]) / h[i];
        // Tridiagonal system sub[i] M_{i−1} + diag[i] M_i + sup[i] M_{i+1} = rhs[i], i = 0..=n.
        let mut diag = vec![0.0; n + 1];
        let mut sup = vec![0.0; n + 1];
        let mut sub = vec![0.0; n + 1];
        let mut rhs = vec![Vec3::zeros(); n + 1];
        diag[0] = 2.0 * h[0];
        sup[0] = h[0];
        rhs[0] = slope(0) * 6.0; // 6((x1 − x0)/h0 − v0), v0 = 0
        for i in 1..n {
            sub[i] = h[i - 1];
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            sup[i] = h[i];
            rhs[i] = (slope(i) - slope(i - 1)) * 6.0;
        }
        sub[n] = h[n - 1];
        diag[n] = 2.0 * h[n - 1];
        rhs[n] = -slope(n - 1) * 6.0; // 6(vN − (xN − x_{N−1})/h), vN = 0
        // Thomas algorithm (forward elimination, back substitution).
        for i in 1..=n {
            let w = sub[i] / diag[i - 1];
            diag[i] -= w * sup[i - 1];
            let r = rhs[i - 1] * w;
            rhs[i] -= r;
        }
        let mut m = vec![Vec3::zeros(); n + 1];
        m[n] = rhs[n] / diag[n];
        for i in (0..n).rev() {
            m[i] = (rhs[i] - m[i + 1] * sup[i]) / diag[i];
        }
        Ok(CubicSpline3 { t: times.to_vec(), x: points.to_vec(), m })
    }

    /// Sample times.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// Sample points.
    pub fn points(&self) -> &[Vec3] {
        &self.x
    }

    /// Position, velocity and acceleration at `t`; the end samples at rest outside
    /// `[t_0, t_N]`.
    pub fn eval(&self, t: f64) -> Setpoint {
        let last = self.t.len() - 1;
        if t.is_nan() || t <= self.t[0] {
            return Setpoint::at_rest(self.x[0]);
        }
        if t >= self.t[last] {
            return Setpoint::at_rest(self.x[last]);
        }
        let i = self.t.partition_point(|&ti| ti <= t) - 1;
        let (t0, t1) = (self.t[i], self.t[i + 1]);
        let h = t1 - t0;
        let (a, b) = (t1 - t, t - t0);
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let c0 = self.x[i] / h - m0 * (h / 6.0);
        let c1 = self.x[i + 1] / h - m1 * (h / 6.0);
        Setpoint {
            x: m0 * (a * a * a / (6.0 * h)) + m1 * (b * b * b / (6.0 * h)) + c0 * a + c1 * b,
            x_dot: m1 * (b * b / (2.0 * h)) - m0 * (a * a / (2.0 * h)) + c1 - c0,
            x_ddot: m0 * (a / h) + m1 * (b / h),
        }
    }
}

/// A trajectory through user samples (a [`CubicSpline3`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SampledTrajectory {
    spline: CubicSpline3,
}

impl SampledTrajectory {
    /// Interpolates `(times[i], points[i])`; see [`CubicSpline3::new`] for the conditions.
    pub fn new(times: &[f64], points: &[Vec3]) -> Result<SampledTrajectory> {
        Ok(SampledTrajectory { spline: CubicSpline3::new(times, points)? })
    }

    /// The spline.
    pub fn spline(&self) -> &CubicSpline3 {
        &self.spline
    }
}

impl Trajectory for SampledTrajectory {
    fn sample(&self, t: f64) -> Setpoint {
        self.spline.eval(t)
    }
    fn start_time(&self) -> f64 {
        self.spline.t[0]
    }
    fn end_time(&self) -> f64 {
        self.spline.t[self.spline.t.len() - 1]
    }
}
