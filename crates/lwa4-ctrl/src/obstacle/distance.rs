//! Link–obstacle distance, critical point and their time derivatives.
//!
//! The critical point `X_c` (thesis §5.5.4) is the point of the link segment `A→B` nearest
//! to the obstacle centre `X_o`, found by parry3d's segment point projection
//! (`Segment::project_local_point_and_get_location`). Thesis eqs. 5.42–5.46:
//!
//! `e = (B − A)/l` (5.42), `β = eᵀ(X_o − A)` (5.43), `X_c = A + β e` (5.44),
//! `d = ‖X_c − X_o‖` (5.45), `u = (X_c − X_o)/d` (5.46),
//!
//! so `u` points from the obstacle to the link: the escape direction.
//!
//! Deviation: eq. 5.43 does not clamp `β`, so for an obstacle beyond the end of a link the
//! thesis's critical point lies on the link's extension, off the body. Here `β` is
//! clamped to `[0, l]` (parry's projection does exactly that): `X_c` is always on the link.
//!
//! With radii, the links are capsules of radius `r_l` and the obstacle a ball of radius
//! `r_o`; the reported distance is the signed surface distance
//! `d = ‖X_c − X_o‖ − r_l − r_o` (negative when they intersect; with both radii zero it
//! is the thesis's `d`). The critical point stays on the segment axis.
//!
//! # Time derivatives (for `ġ`)
//!
//! The ends move with the link (`Ȧ`, `Ḃ`) and the obstacle with `Ẋ_o`. Inside the segment
//! (`0 < β < l`): `ė = (Ḃ − Ȧ)/l − e eᵀ(Ḃ − Ȧ)/l`, `β̇ = ėᵀ(X_o − A) + eᵀ(Ẋ_o − Ȧ)`,
//! `Ẋ_c = Ȧ + β̇ e + β ė` (the critical point slides along the link); at an end `Ẋ_c` is
//! that end's velocity. Then with `δ = ‖X_c − X_o‖`, `r = Ẋ_c − X_o` rate
//! `ṙ = Ẋ_c − Ẋ_o`: `ḋ = δ̇ = uᵀ ṙ`, `u̇ = (ṙ − u δ̇)/δ`.
//!
//! **Degenerate case.** When the centre lies on the segment (`δ < 10⁻¹²` m) `u` is
//! undefined. The fallback escape direction is the unit vector perpendicular to the
//! segment nearest to world `+z` (or to `+x` when the segment is vertical), with
//! `u̇ = 0`: bounded and finite, never NaN.

use lwa4_kin::math::Vec3;
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::{Segment, SegmentPointLocation};

/// Centre distances below this (m) use the fallback direction.
pub const DEGENERATE_DISTANCE: f64 = 1e-12;

/// Geometry of one (link segment, obstacle) pair at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairGeometry {
    /// Index of the link segment.
    pub segment: usize,
    /// Index of the obstacle.
    pub sphere: usize,
    /// The link the segment is fixed in.
    pub link: usize,
    /// Critical point `X_c` (world), m.
    pub critical: Vec3,
    /// Its velocity `Ẋ_c` (sliding along the segment included), m/s.
    pub critical_dot: Vec3,
    /// `β ∈ [0, l]`, distance of `X_c` from the proximal end, m.
    pub beta: f64,
    /// Unit escape direction `u` (obstacle → link), eq. 5.46.
    pub u: Vec3,
    /// `u̇`, 1/s.
    pub u_dot: Vec3,
    /// Centre distance `‖X_c − X_o‖`, m (eq. 5.45).
    pub center_distance: f64,
    /// Signed surface distance `d = ‖X_c − X_o‖ − r_l − r_o`, m (negative: intersecting).
    pub distance: f64,
    /// `ḋ`, m/s.
    pub distance_dot: f64,
    /// True when the fallback direction was used (centre on the segment).
    pub degenerate: bool,
}

#[inline]
fn to_p(v: &Vec3) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

#[inline]
fn from_p(v: PVec) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// The fallback escape direction: perpendicular to `e`, nearest to `+z` (or `+x`).
#[inline]
pub fn fallback_direction(e: &Vec3) -> Vec3 {
    let pick = if e.cross(&Vec3::z()).norm() > 1e-6 { Vec3::z() } else { Vec3::x() };
    let v = pick - e * e.dot(&pick);
    v / v.norm()
}

/// Distance geometry of the segment `a→b` (moving with `a_dot`, `b_dot`, length > 0) and
/// the obstacle centre `center` (moving with `center_dot`), for link radius `r_link` and
/// obstacle radius `r_obs`. See the module docs for the formulas.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn pair_geometry(
    a: &Vec3,
    b: &Vec3,
    a_dot: &Vec3,
    b_dot: &Vec3,
    center: &Vec3,
    center_dot: &Vec3,
    r_link: f64,
    r_obs: f64,
) -> PairGeometry {
    let seg = Segment::new(to_p(a), to_p(b));
    let (proj, loc) = seg.project_local_point_and_get_location(to_p(center), true);
    let critical = from_p(proj.point);
    let ab = b - a;
    let l = ab.norm();
    let e = ab / l;
    let (beta, critical_dot) = match loc {
        SegmentPointLocation::OnVertex(0) => (0.0, *a_dot),
        SegmentPointLocation::OnVertex(_) => (l, *b_dot),
        SegmentPointLocation::OnEdge(bc) => {
            let beta = bc[1] * l;
            let dab = b_dot - a_dot;
            let e_dot = (dab - e * e.dot(&dab)) / l;
            let beta_dot = e_dot.dot(&(center - a)) + e.dot(&(center_dot - a_dot));
            (beta, a_dot + e * beta_dot + e_dot * beta)
        }
    };
    let r = critical - center;
    let r_dot = critical_dot - center_dot;
    let delta = r.norm();
    let (u, u_dot, delta_dot, degenerate) = if delta >= DEGENERATE_DISTANCE {
        let u = r / delta;
        let dd = u.dot(&r_dot);
        (u, (r_dot - u * dd) / delta, dd, false)
    } else {
        (fallback_direction(&e), Vec3::zeros(), 0.0, true)
    };
    PairGeometry {
        segment: 0,
        sphere: 0,
        link: 0,
        critical,
        critical_dot,
        beta,
        u,
        u_dot,
        center_distance: delta,
        distance: delta - r_link - r_obs,
        distance_dot: delta_dot,
        degenerate,
    }
}
