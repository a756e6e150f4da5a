//! Robots from a standard Denavit–Hartenberg table.
//!
//! Thesis §3.1.2, eq. 3.8 and Table 4.1: standard DH, frame `k` attached to link `k`,
//! `H^(k−1,k) = Rz(θ_k) Tz(d_k) Tx(a_k) Rx(α_k)`, joint `k` acting about (or along) the
//! `z` axis of frame `k−1`. With `θ_k = θ⁰_k + q_k` for a revolute joint and
//! `d_k = d⁰_k + q_k` for a prismatic one.
//!
//! # Mapping to the body-frame model
//!
//! Because `Rz` commutes with `Tz`, and `Tx(a)` with `Rx(α)`,
//! `H^(k−1,k) = [Tz(d) Rz(θ⁰) Rx(α)] · Rot(Rx(−α) ẑ, q) · Tx(a)`,
//! so the body frame `B_k` has its origin on joint `k`'s axis, the joint placement in the
//! parent body is `Tx(a_{k−1}) Tz(d_k) Rz(θ⁰_k) Rx(α_k)`, the axis in `B_k` is
//! `(0, sin α_k, cos α_k)`, and the DH frame is `L_k = B_k · Tx(a_k)`. (For a prismatic
//! joint `Rz(θ_k)` comes before `Tz(d⁰_k)` and the motion is a slide along the same axis.)

use crate::error::{KinError, Result};
use crate::inertia::Inertia;
use crate::math::{Iso3, Real, Vec3, iso_from, rot_x, rot_z};
use crate::robot::{Joint, JointKind, JointLimits, Link, Robot};

/// One row of a standard DH table.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DhRow {
    /// Revolute (θ varies) or prismatic (d varies).
    pub kind: JointKind,
    /// Offset `d` along `z_{k−1}`, m (its value at `q = 0` for a prismatic joint).
    pub d: Real,
    /// Length `a` along `x_k`, m.
    pub a: Real,
    /// Twist `α` about `x_k`, rad.
    pub alpha: Real,
    /// Angle `θ` about `z_{k−1}` at `q = 0`, rad.
    pub theta: Real,
}

impl DhRow {
    /// A revolute row with zero angle offset.
    pub const fn revolute(d: Real, a: Real, alpha: Real) -> DhRow {
        DhRow { kind: JointKind::Revolute, d, a, alpha, theta: 0.0 }
    }

    /// A prismatic row with fixed angle `theta`.
    pub const fn prismatic(theta: Real, a: Real, alpha: Real) -> DhRow {
        DhRow { kind: JointKind::Prismatic, d: 0.0, a, alpha, theta }
    }
}

impl Robot {
    /// Builds a robot from a standard DH table (see the [module docs](crate::dh)).
    ///
    /// Links are massless and joints unlimited until set with [`Robot::set_inertia`] and
    /// [`Robot::set_limits`]; the tool point is `tool_offset` in DH frame `n`; gravity is
    /// (0, 0, −9.81) m/s².
    pub fn from_dh(rows: &[DhRow], tool_offset: Vec3) -> Result<Robot> {
        if rows.is_empty() {
            return Err(KinError::InvalidModel("empty DH table".into()));
        }
        for (k, r) in rows.iter().enumerate() {
            if ![r.d, r.a, r.alpha, r.theta].iter().all(|v| v.is_finite()) {
                return Err(KinError::InvalidParameter {
                    what: "DH table",
                    reason: format!("row {} has a non-finite entry", k + 1),
                });
            }
        }
        let mut joints = Vec::with_capacity(rows.len());
        let mut links = Vec::with_capacity(rows.len());
        let mut prev_a = 0.0;
        for (k, r) in rows.iter().enumerate() {
            // Tx(a_{k−1}) Tz(d⁰) Rz(θ⁰) Rx(α) (Rz and Tz commute, so this serves both
            // kinds): translation a_{k−1} x̂ + d⁰ ẑ, rotation Rz(θ⁰) Rx(α).
            let rot = rot_z(r.theta) * rot_x(r.alpha);
            let trans = Vec3::new(prev_a, 0.0, r.d);
            joints.push(Joint {
                name: format!("joint_{}", k + 1),
                kind: r.kind,
                placement: iso_from(&rot, &trans),
                axis: Vec3::new(0.0, r.alpha.sin(), r.alpha.cos()),
                limits: JointLimits::UNLIMITED,
            });
            links.push(Link {
                name: format!("link_{}", k + 1),
                frame: Iso3::translation(r.a, 0.0, 0.0),
                inertia_body: Inertia::zero(),
            });
            prev_a = r.a;
        }
        let tool_frame = links.last().map(|l| l.frame).unwrap_or_else(Iso3::identity);
        Robot::from_parts(
            "dh_robot",
            "base",
            joints,
            links,
            "tool",
            tool_frame,
            tool_offset,
            Vec3::new(0.0, 0.0, -9.81),
        )
    }
}
