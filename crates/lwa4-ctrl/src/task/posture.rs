//! The posture task: joint positions `q_ref(t)` (useful as a lowest level).
//!
//! `J = I`, `J̇ = 0`, `e = q_ref − q`, `ė = q̇_ref − q̇`, `a = q̈_ref + K_v ė + K_p e`.
//! References: constant, or key postures joined with the quintic timing of
//! [`crate::trajectory::quintic_scaling`] (analytic derivatives).

// The algorithms index several arrays with one row/column index, as the equations do.
#![allow(clippy::needless_range_loop)]

use lwa4_kin::Robot;
use nalgebra::DVector;

use super::TaskRows;
use crate::controller::check_gain;
use crate::error::{CtrlError, Result};
use crate::trajectory::quintic_scaling;

/// A joint-space reference `q_ref(t)`.
#[derive(Debug, Clone, PartialEq)]
pub enum JointReference {
    /// A fixed posture.
    Constant(Vec<f64>),
    /// Key postures at strictly increasing times, quintic timing between them, held at rest
    /// outside.
    Keyframes {
        /// Times, s.
        times: Vec<f64>,
        /// Postures (each of length n).
        postures: Vec<Vec<f64>>,
    },
}

impl JointReference {
    fn validate(&self, n: usize) -> Result<()> {
        let check = |p: &[f64]| crate::error::check_vec("posture reference", p, n);
        match self {
            JointReference::Constant(p) => check(p),
            JointReference::Keyframes { times, postures } => {
                if times.is_empty() || times.len() != postures.len() {
                    return Err(CtrlError::InvalidParameter {
                        what: "posture key frames",
                        reason: "need ≥ 1 key posture and as many times".into(),
                    });
                }
                crate::error::check_finite("posture key frame times", times)?;
                if times.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(CtrlError::InvalidParameter {
                        what: "posture key frames",
                        reason: "times must be strictly increasing".into(),
                    });
                }
                postures.iter().try_for_each(|p| check(p))
            }
        }
    }

    /// Writes `q_ref(t)`, `q̇_ref(t)`, `q̈_ref(t)` (each of length n). Allocation-free.
    pub fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        qd.fill(0.0);
        qdd.fill(0.0);
        match self {
            JointReference::Constant(p) => q.copy_from_slice(p),
            JointReference::Keyframes { times, postures } => {
                let last = times.len() - 1;
                if t <= times[0] {
                    q.copy_from_slice(&postures[0]);
                } else if t >= times[last] {
                    q.copy_from_slice(&postures[last]);
                } else {
                    let i = times.partition_point(|&ti| ti <= t) - 1;
                    let dt = times[i + 1] - times[i];
                    let (s, ds, dds) = quintic_scaling((t - times[i]) / dt);
                    for c in 0..q.len() {
                        let d = postures[i + 1][c] - postures[i][c];
                        q[c] = postures[i][c] + s * d;
                        qd[c] = ds / dt * d;
                        qdd[c] = dds / (dt * dt) * d;
                    }
                }
            }
        }
    }
}

/// Joint-space posture task; see the [module docs](self).
#[derive(Debug, Clone)]
pub struct PostureTask {
    /// The reference.
    pub reference: JointReference,
    /// Diagonal of `K_p` (length n), 1/s².
    pub kp: Vec<f64>,
    /// Diagonal of `K_v` (length n), 1/s.
    pub kv: Vec<f64>,
    sample: [DVector<f64>; 3],
}

impl PostureTask {
    /// A posture task with diagonal gains (length n each).
    pub fn new(reference: JointReference, kp: Vec<f64>, kv: Vec<f64>) -> PostureTask {
        PostureTask { reference, kp, kv, sample: [DVector::zeros(0), DVector::zeros(0), DVector::zeros(0)] }
    }

    pub(super) fn prepare(&mut self, robot: &Robot) -> Result<()> {
        let n = robot.dof();
        self.reference.validate(n)?;
        for (what, g) in [("posture kp", &self.kp), ("posture kv", &self.kv)] {
            if g.len() != n {
                return Err(CtrlError::DimensionMismatch { what, expected: n, got: g.len() });
            }
            check_gain(what, g)?;
        }
        self.sample = [DVector::zeros(n), DVector::zeros(n), DVector::zeros(n)];
        Ok(())
    }

    pub(super) fn evaluate(&mut self, t: f64, q: &[f64], qd: &[f64], r: TaskRows<'_>) {
        let n = q.len();
        let [qr, qdr, qddr] = &mut self.sample;
        self.reference.sample(t, qr.as_mut_slice(), qdr.as_mut_slice(), qddr.as_mut_slice());
        for i in 0..n {
            let row = r.row + i;
            for c in 0..n {
                r.j[(row, c)] = if c == i { 1.0 } else { 0.0 };
                r.j_dot[(row, c)] = 0.0;
            }
            let e = qr[i] - q[i];
            let ed = qdr[i] - qd[i];
            r.e[row] = e;
            r.e_dot[row] = ed;
            r.a[row] = qddr[i] + self.kv[i] * ed + self.kp[i] * e;
        }
    }
}
