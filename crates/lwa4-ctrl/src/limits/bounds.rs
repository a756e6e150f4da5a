//! The box the limits put on the next joint acceleration.
//!
//! For joint `i` with position limits `[Q⁻, Q⁺]`, speed limit `V`, acceleration limit `A`
//! and the controller's time constant `h`, this module gives `q̈_min ≤ q̈ ≤ q̈_max` such that
//! a command inside it keeps `Q⁻ ≤ q ≤ Q⁺` and `|q̇| ≤ V` for all later time, and the joint
//! can always still stop before its position limit with the acceleration `A` it has.
//!
//! **Braking distance** (Flacco, De Luca & Khatib, "Control of redundant robots under hard
//! joint constraints: saturation in the null space", IEEE T-RO 31(3), 2015, §III: the
//! velocity box is intersected with `±√(2 A d)`, the speed from which a joint decelerating
//! at `A` stops within the distance `d` left to its limit). With `d⁺ = Q⁺ − q`,
//! `d⁻ = q − Q⁻` the admissible speeds are
//!
//! ```text
//! v⁺(q) = min(V, √(2 A d⁺)),     v⁻(q) = max(−V, −√(2 A d⁻))                      (B1)
//! ```
//!
//! (`d/h` in place of `√(2 A d)` when `A = ∞`: an exponential approach in time `h`).
//!
//! **From velocity to acceleration.** The paper's acceleration-level box (§V) bounds the
//! `q̈` held over one sampling period `T`: `(v⁻ − q̇)/T ≤ q̈ ≤ (v⁺ − q̇)/T`, `|q̈| ≤ A`. Our
//! controller is evaluated continuously (at every Runge–Kutta stage, as the thesis's
//! Simulink model), so we use the same bounds as a barrier condition in continuous time:
//! `φ⁺ = v⁺(q) − q̇ ≥ 0` stays invariant when `φ̇⁺ ≥ −φ⁺/h`, i.e.
//!
//! ```text
//! q̈ ≤ (v⁺(q) − q̇)/h + (∂v⁺/∂q) q̇,      q̈ ≥ (v⁻(q) − q̇)/h + (∂v⁻/∂q) q̇          (B2)
//! ```
//!
//! with `∂v⁺/∂q = −A/√(2 A d⁺)` on the braking branch (0 on the `V` branch, `−1/h` on
//! the `d/h` branch). The second term is the paper's braking made exact: on the braking
//! branch at `q̇ = v⁺` it is `−A`, the deceleration the joint has; for `q̇ ≤ v⁺` it is never
//! below `−A`, so (B2) and `|q̈| ≤ A` are compatible whenever the state is inside. Both
//! sides are then clipped to `[−A, A]`                                              (B3)
//! (so a state pushed outside by a disturbance brakes at full `A`), and if the two sides
//! cross (only outside the limits) both become their midpoint.
//!
//! **Margin.** The controller aims at `Q⁺ − ε (Q⁺ − Q⁻)`, `Q⁻ + ε (Q⁺ − Q⁻)` and
//! `(1 − ε) V`, so the integrator's error between evaluations stays inside the true limits
//! the simulator measures against (docs/design.md §13).

use lwa4_kin::JointLimits;
use nalgebra::DVector;

/// Default time constant `h` of (B2), s: a joint reaches its speed limit like `e^{−t/h}`.
/// 10 ms: the thesis's `K_v = 100 /s` rate.
pub const DEFAULT_LIMITS_HORIZON: f64 = 0.01;
/// Default relative margin `ε` the controller keeps inside position and speed limits.
pub const DEFAULT_LIMITS_MARGIN: f64 = 1e-4;

/// The box on `q̈` of one step (length n each).
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerationBounds {
    /// `q̈_min`, rad/s².
    pub lower: DVector<f64>,
    /// `q̈_max`, rad/s².
    pub upper: DVector<f64>,
}

impl AccelerationBounds {
    /// Unbounded, for `n` joints.
    pub fn new(n: usize) -> AccelerationBounds {
        AccelerationBounds {
            lower: DVector::from_element(n, f64::NEG_INFINITY),
            upper: DVector::from_element(n, f64::INFINITY),
        }
    }

    /// True when `lower[i] ≤ x[i] ≤ upper[i]` for every joint.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.iter().zip(self.lower.iter().zip(self.upper.iter())).all(|(x, (l, u))| *l <= *x && *x <= *u)
    }
}

/// One side of (B1)–(B2): the upper bound on `q̈` from the distance `d ≥ …` left to the
/// upper limit, the speed limit `v`, acceleration `a`, horizon `h`, at speed `qd`. The lower
/// side is this with `d = q − Q⁻`, `qd → −qd`, negated.
#[inline]
fn upper_side(d: f64, v: f64, a: f64, h: f64, qd: f64) -> f64 {
    // Braking speed √(2 A d) (or d/h when A = ∞), signed: beyond the limit it points back.
    let (vb, slope_qd) = if d == f64::INFINITY {
        (f64::INFINITY, 0.0)
    } else if a.is_finite() {
        let vb = (2.0 * a * d.abs()).sqrt().copysign(d);
        // (∂v/∂q) q̇ = −A q̇ / √(2 A d); at or beyond the limit moving on: brake fully.
        let ff = if vb > 0.0 {
            -a * qd / vb
        } else if qd > 0.0 {
            f64::NEG_INFINITY
        } else {
            0.0
        };
        (vb, ff)
    } else {
        (d / h, -qd / h)
    };
    if v <= vb {
        // Speed-limit branch (B1): ∂v/∂q = 0.
        (v - qd) / h
    } else {
        (vb - qd) / h + slope_qd
    }
}

/// (B1)–(B3) for every joint: fills `out` with the box on `q̈` at `(q, q̇)` for the limits
/// `lim`, horizon `h` (s) and margin `ε`. Allocation-free; `q`, `qd`, `lim` of the same
/// length as `out`'s vectors. Infinite limits give infinite sides.
pub fn acceleration_bounds(lim: &[JointLimits], h: f64, eps: f64, q: &[f64], qd: &[f64], out: &mut AccelerationBounds) {
    for (i, l) in lim.iter().enumerate() {
        let range = l.upper - l.lower;
        let shrink = if range.is_finite() { eps * range } else { 0.0 };
        let v = (1.0 - eps) * l.velocity;
        let a = l.acceleration;
        let d_up = (l.upper - shrink) - q[i];
        let d_lo = q[i] - (l.lower + shrink);
        let up = upper_side(d_up, v, a, h, qd[i]).clamp(-a, a);
        let lo = (-upper_side(d_lo, v, a, h, -qd[i])).clamp(-a, a);
        let (lo, up) = if lo > up {
            let m = 0.5 * (lo + up);
            (m, m)
        } else {
            (lo, up)
        };
        out.lower[i] = lo;
        out.upper[i] = up;
    }
}

/// The bounds the effort limits put on `M q̈` (length n each): see [`torque_bounds`].
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueBounds {
    /// `−(1 − ε) τ̄ − N_c`, N·m.
    pub lower: DVector<f64>,
    /// `(1 − ε) τ̄ − N_c`, N·m.
    pub upper: DVector<f64>,
}

impl TorqueBounds {
    /// Unbounded, for `n` joints.
    pub fn new(n: usize) -> TorqueBounds {
        TorqueBounds {
            lower: DVector::from_element(n, f64::NEG_INFINITY),
            upper: DVector::from_element(n, f64::INFINITY),
        }
    }

    /// True when `lower[i] ≤ x[i] ≤ upper[i]` for every joint (`x = M q̈`).
    pub fn contains(&self, x: &[f64]) -> bool {
        x.iter().zip(self.lower.iter().zip(self.upper.iter())).all(|(x, (l, u))| *l <= *x && *x <= *u)
    }
}

/// True when some joint of `lim` has a finite effort limit (so the torque rows of SNS are
/// worth their cost).
pub fn has_torque_limits(lim: &[JointLimits]) -> bool {
    lim.iter().any(|l| l.effort.is_finite())
}

/// The torque limits as rows on `q̈`: with the controller's law `τ = M q̈ + N_c` (eq. 5.9)
/// and effort limits `τ̄`,
///
/// ```text
/// −(1 − ε) τ̄ − N_c ≤ M q̈ ≤ (1 − ε) τ̄ − N_c                                         (B4)
/// ```
///
/// `ε` the same relative margin as the position and speed limits', so rounding in
/// `M q̈ + N_c` cannot carry the applied torque past `τ̄`. `n_c` is the controller's `N_c`
/// (gravity, or `C q̇ + G` with the full model) — the torque is the controller's output, so
/// the rows bound exactly what is applied, whichever model it uses. Allocation-free.
pub fn torque_bounds(lim: &[JointLimits], eps: f64, n_c: &[f64], out: &mut TorqueBounds) {
    for (i, l) in lim.iter().enumerate() {
        let t = (1.0 - eps) * l.effort;
        out.lower[i] = -t - n_c[i];
        out.upper[i] = t - n_c[i];
    }
}
