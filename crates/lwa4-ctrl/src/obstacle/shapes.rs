//! Link–obstacle distance for the URDF's convex collision primitives (sphere, box,
//! cylinder, capsule: [`lwa4_kin::Primitive`], the convex shapes parry3d-f64 has as
//! `Ball`, `Cuboid`, `Cylinder`, `Capsule`), with the derivatives the obstacle objective
//! needs.
//!
//! # Distance and gradient
//!
//! A [`LinkShape`] `S` is fixed in the body of `link`, at pose `(R, o)` in the world. The
//! **witness point** `p ∈ ∂S` is the point of the surface nearest to the obstacle centre
//! `c` (the metric projection onto `∂S`, `p = o + R Π(c_b)`, `c_b = Rᵀ(c − o)`, computed
//! in closed form per primitive below). With `σ = +1` when `c` is outside `S` and `−1`
//! inside, and the obstacle radius `r_o`:
//!
//! `d = σ ‖p − c‖ − r_o` (signed surface distance, negative when they intersect),
//! `u = σ (p − c)/‖p − c‖` (unit escape direction: obstacle → link outside, the way the
//! surface must move to leave the centre inside; `u = −n`, `n` the outward normal at `p`).
//!
//! `u` plays the role of the capsule's `u` of thesis eq. 5.46 and `p` that of the critical
//! point `X_c` (eq. 5.44). For a rigid body the distance gradient is
//!
//! `∂d/∂q = uᵀ J_p(p)`, `J_p(p)` the 3×n position Jacobian of the body point at `p`,
//!
//! the envelope theorem (the witness point's own slide over `∂S` is tangent, orthogonal to
//! `u`); it is the `−nᵀ J` of Khatib, "Real-time obstacle avoidance for manipulators and
//! mobile robots", IJRR 5(1), 1986, §IV, and of Ericson, *Real-Time Collision Detection*,
//! 2005, §5.1 for the closest points. The objective's `g = Σ J_cᵀ s(d) u` (eq. 5.48) uses
//! exactly these `p`, `u`, `d`.
//!
//! # Time derivatives (for `ġ`)
//!
//! `ġ` needs `ḋ`, `u̇` and the witness point's velocity `ṗ` (the objective differentiates
//! `J_p(p(t))` along it). With the body's twist giving `v_B(x)` at a world point `x`, the
//! centre moves relative to the body as `ċ_b = Rᵀ(ċ − v_B(c))`, and
//!
//! `ṗ = v_B(p) + R DΠ(c_b) ċ_b`, `ṙ = ṗ − ċ` (`r = p − c`, `δ = ‖r‖`),
//! `ḋ = uᵀ ṙ`, `u̇ = σ (ṙ − u ḋ)/δ`,
//!
//! where `DΠ` is the Jacobian of the projection in the region of `c_b` (the derivative of
//! the metric projection onto a convex set: identity along the free directions of a face,
//! zero across it, `(ρ_s/ρ)(I − n nᵀ)` over a curved feature of radius `ρ_s` seen from
//! distance `ρ` — Holmes, "Smoothness of the metric projection", 1973):
//!
//! | primitive | region of `c_b` | `p_b = Π(c_b)` | `DΠ` |
//! |---|---|---|---|
//! | sphere `r` | any | `r c_b/‖c_b‖` | `(r/‖c_b‖)(I − n nᵀ)`, `n = c_b/‖c_b‖` |
//! | box `h` (half sides) | outside | `clamp(c_b, −h, h)` | `diag(1 where not clamped, 0 where clamped)` |
//! | box | inside | `c_b` with coordinate `k` (nearest face) set to `±h_k` | `diag` with 0 at `k` |
//! | cylinder `r`, `±H` on z | per axis | radial: `c_xy` or `r n_xy`; axial: `c_z` or `±H` | `I₂` or `(r/ρ)(I₂ − n nᵀ)`; 1 or 0 |
//! | cylinder | inside | nearest of the side (`r n_xy`, `c_z`) and the cap (`c_xy`, `±H`) | as the region's |
//! | capsule `r`, `±H` on z | any | `x + r n`, `x = (0, 0, clamp(c_z))`, `n = (c_b − x)/‖c_b − x‖` | `D_x + (r/‖c_b − x‖)(I − n nᵀ)(I − D_x)`, `D_x = diag(0, 0, 1 if not clamped)` |
//!
//! Outside a convex shape `d` is C¹ in the centre and `u` continuous; `ṗ` jumps between
//! regions (an edge, a rim), staying finite. Every derivative is checked against finite
//! differences in `tests/shapes.rs`, the projection against parry3d-f64's
//! `project_local_point` and the distance against coal (hpp-fcl) in
//! `crates/lwa4-py/tests/test_collision_shapes.py`.
//!
//! # Degenerate cases (documented rules, never NaN)
//!
//! - **The nearest feature is not unique inside**: the box face is the first nearest of
//!   x, y, z (sign of the coordinate, − for 0, as parry); in a cylinder the side wins a tie
//!   with a cap, and a cap is the `+z` one for `c_z ≥ 0`. `u` jumps there (the normal of a
//!   medial surface is not defined); `g` stays finite.
//! - **The projection direction is undefined** (centre at a sphere's centre, on a
//!   cylinder's axis with the side nearest, on a capsule's axis: distance from the axis
//!   below [`DEGENERATE_DISTANCE`]): `u` is the capsules' fallback,
//!   [`fallback_direction`] of the axis (the sphere: world `+z`), `p` the surface point
//!   along `−u`, `ṗ = v_B(p)`, `u̇ = 0`, `ḋ = 0` — the rule of the capsule segments.
//! - **The centre on the surface** (`δ < DEGENERATE_DISTANCE`): `u = −n`, the outward
//!   normal of the region (on an edge or a rim: of the first clamped axis, x, y, z, then
//!   the radial one), `d = −r_o`, `ḋ = uᵀ ṙ`, `u̇ = 0`.

use lwa4_kin::Primitive;
use lwa4_kin::math::{Iso3, Mat3, Vec3, iso_rot};
use lwa4_kin::spatial::Motion;

use super::distance::{DEGENERATE_DISTANCE, PairGeometry, fallback_direction};

/// A collision primitive fixed in the body of `link` (from [`lwa4_kin::CollisionShape`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkShape {
    /// The body it is fixed in (0 = base).
    pub link: usize,
    /// Rotation of the shape frame in the body frame.
    pub rot: Mat3,
    /// Origin of the shape frame in the body frame, m.
    pub trans: Vec3,
    /// The shape.
    pub primitive: Primitive,
    /// The URDF link it comes from.
    pub source: String,
}

impl LinkShape {
    /// The shape `primitive` at `pose` in the body frame of `link`.
    pub fn new(link: usize, pose: &Iso3, primitive: Primitive, source: impl Into<String>) -> LinkShape {
        LinkShape { link, rot: iso_rot(pose), trans: pose.translation.vector, primitive, source: source.into() }
    }

    /// A label such as `"cylinder of panda_link3 (link 3)"`.
    pub fn label(&self) -> String {
        format!("{} of {} (link {})", self.primitive.kind(), self.source, self.link)
    }

    /// World rotation and origin of the shape frame, from the body pose `(r_b, p_b)`.
    #[inline]
    pub fn world_pose(&self, r_b: &Mat3, p_b: &Vec3) -> (Mat3, Vec3) {
        (r_b * self.rot, p_b + r_b * self.trans)
    }
}

/// The projection of a point `c` (shape frame) onto the surface, with its region.
#[derive(Debug, Clone, Copy)]
pub struct Projection {
    /// The witness point `p_b` on the surface.
    pub point: Vec3,
    /// True when `c` is inside the shape.
    pub inside: bool,
    /// Outward unit normal of the region at `p_b` (used when `c` is on the surface).
    pub normal: Vec3,
    /// `DΠ`, the Jacobian of the projection at `c` (module docs).
    pub jacobian: Mat3,
    /// True when the direction is undefined (`c` on a centre or an axis); `point` and
    /// `normal` then follow the fallback `normal` given to [`project`].
    pub degenerate: bool,
}

/// `(ρ_s/ρ)(I − n nᵀ)` in the plane of the unit vector `n` (a curved feature).
#[inline]
fn curved(n: &Vec3, scale: f64) -> Mat3 {
    (Mat3::identity() - n * n.transpose()) * scale
}

/// Projects `c` (shape frame) onto the surface of `prim`. `fallback` is the outward
/// normal (shape frame, perpendicular to the axis for a cylinder and a capsule) used when
/// the direction is undefined. See the module docs for the formulas and the rules.
pub fn project(prim: &Primitive, c: &Vec3, fallback: &Vec3) -> Projection {
    match *prim {
        Primitive::Sphere { radius } => {
            let rho = c.norm();
            if rho < DEGENERATE_DISTANCE {
                return Projection {
                    point: fallback * radius,
                    inside: true,
                    normal: *fallback,
                    jacobian: Mat3::zeros(),
                    degenerate: true,
                };
            }
            let n = c / rho;
            Projection {
                point: n * radius,
                inside: rho < radius,
                normal: n,
                jacobian: curved(&n, radius / rho),
                degenerate: false,
            }
        }
        Primitive::Box { size } => {
            let h = Vec3::new(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0);
            let outside = (0..3).any(|k| c[k].abs() > h[k]);
            if outside {
                let mut p = *c;
                let mut jac = Mat3::identity();
                let mut normal = None;
                for k in 0..3 {
                    if c[k].abs() > h[k] {
                        p[k] = h[k].copysign(c[k]);
                        jac[(k, k)] = 0.0;
                        normal.get_or_insert_with(|| Vec3::ith(k, 1.0f64.copysign(c[k])));
                    }
                }
                let normal = normal.unwrap_or_else(Vec3::z);
                return Projection { point: p, inside: false, normal, jacobian: jac, degenerate: false };
            }
            // Inside: the nearest face, first of x, y, z on a tie; − for a zero coordinate.
            let depth = |k: usize| h[k] - c[k].abs();
            let k = (0..3).fold(0, |best, k| if depth(k) < depth(best) { k } else { best });
            let s = if c[k] > 0.0 { 1.0 } else { -1.0 };
            let mut p = *c;
            p[k] = s * h[k];
            let mut jac = Mat3::identity();
            jac[(k, k)] = 0.0;
            Projection { point: p, inside: true, normal: Vec3::ith(k, s), jacobian: jac, degenerate: false }
        }
        Primitive::Cylinder { radius, length } => {
            let hh = length / 2.0;
            let rho = (c.x * c.x + c.y * c.y).sqrt();
            let axial_out = c.z.abs() > hh;
            let radial_out = rho > radius;
            let cap_sign = if c.z >= 0.0 { 1.0 } else { -1.0 };
            let side = |p: &mut Vec3, jac: &mut Mat3| {
                let n = Vec3::new(c.x / rho, c.y / rho, 0.0);
                p.x = radius * n.x;
                p.y = radius * n.y;
                let d = curved(&n, radius / rho);
                for i in 0..2 {
                    for j in 0..2 {
                        jac[(i, j)] = d[(i, j)];
                    }
                }
                n
            };
            let mut p = *c;
            let mut jac = Mat3::identity();
            if axial_out || radial_out {
                let mut normal = None;
                if axial_out {
                    p.z = cap_sign * hh;
                    jac[(2, 2)] = 0.0;
                    normal = Some(Vec3::new(0.0, 0.0, cap_sign));
                }
                if radial_out {
                    let n = side(&mut p, &mut jac);
                    normal.get_or_insert(n);
                }
                let normal = normal.unwrap_or_else(Vec3::z);
                return Projection { point: p, inside: false, normal, jacobian: jac, degenerate: false };
            }
            // Inside: the side unless a cap is strictly nearer.
            if hh - c.z.abs() < radius - rho {
                p.z = cap_sign * hh;
                jac[(2, 2)] = 0.0;
                return Projection {
                    point: p,
                    inside: true,
                    normal: Vec3::new(0.0, 0.0, cap_sign),
                    jacobian: jac,
                    degenerate: false,
                };
            }
            if rho < DEGENERATE_DISTANCE {
                let point = Vec3::new(radius * fallback.x, radius * fallback.y, c.z);
                return Projection {
                    point,
                    inside: true,
                    normal: *fallback,
                    jacobian: Mat3::zeros(),
                    degenerate: true,
                };
            }
            let n = side(&mut p, &mut jac);
            Projection { point: p, inside: true, normal: n, jacobian: jac, degenerate: false }
        }
        Primitive::Capsule { radius, length } => {
            let hh = length / 2.0;
            let z = c.z.clamp(-hh, hh);
            let x = Vec3::new(0.0, 0.0, z);
            let mut dx = Mat3::zeros();
            if c.z.abs() <= hh {
                dx[(2, 2)] = 1.0;
            }
            let v = c - x;
            let dist = v.norm();
            if dist < DEGENERATE_DISTANCE {
                return Projection {
                    point: x + fallback * radius,
                    inside: true,
                    normal: *fallback,
                    jacobian: Mat3::zeros(),
                    degenerate: true,
                };
            }
            let n = v / dist;
            let jac = dx + curved(&n, radius / dist) * (Mat3::identity() - dx);
            Projection { point: x + n * radius, inside: dist < radius, normal: n, jacobian: jac, degenerate: false }
        }
    }
}

/// The shape's axis in its own frame (z for a cylinder and a capsule; none otherwise).
fn has_axis(prim: &Primitive) -> bool {
    matches!(prim, Primitive::Cylinder { .. } | Primitive::Capsule { .. })
}

/// Distance geometry of `shape` (world pose `(r, o)`, body twist `twist`) and the
/// obstacle centre `c` moving with `c_dot`, radius `r_obs`. See the module docs; the
/// `segment`, `sphere`, `link` fields are left for the caller.
#[inline]
pub fn shape_pair_geometry(
    shape: &LinkShape,
    r: &Mat3,
    o: &Vec3,
    twist: &Motion,
    c: &Vec3,
    c_dot: &Vec3,
    r_obs: f64,
) -> PairGeometry {
    let c_b = r.transpose() * (c - o);
    // The fallback escape direction u (world) is the capsules' rule; the outward normal
    // is −u, in the shape frame.
    let fallback_u = if has_axis(&shape.primitive) { fallback_direction(&r.column(2).into_owned()) } else { Vec3::z() };
    let proj = project(&shape.primitive, &c_b, &(r.transpose() * -fallback_u));
    let p = o + r * proj.point;
    let p_body_vel = twist.point_velocity(&p);
    if proj.degenerate {
        let depth = (p - c).norm();
        return PairGeometry {
            critical: p,
            critical_dot: p_body_vel,
            u: fallback_u,
            u_dot: Vec3::zeros(),
            center_distance: depth,
            distance: -depth - r_obs,
            distance_dot: 0.0,
            degenerate: true,
            ..PairGeometry::default()
        };
    }
    let c_rel_b = r.transpose() * (c_dot - twist.point_velocity(c));
    let p_dot = p_body_vel + r * (proj.jacobian * c_rel_b);
    let rv = p - c;
    let r_dot = p_dot - c_dot;
    let delta = rv.norm();
    let sigma = if proj.inside { -1.0 } else { 1.0 };
    if delta < DEGENERATE_DISTANCE {
        let u = -(r * proj.normal);
        return PairGeometry {
            critical: p,
            critical_dot: p_dot,
            u,
            u_dot: Vec3::zeros(),
            center_distance: delta,
            distance: -r_obs,
            distance_dot: u.dot(&r_dot),
            degenerate: true,
            ..PairGeometry::default()
        };
    }
    let u = rv * (sigma / delta);
    let dd = u.dot(&r_dot);
    PairGeometry {
        critical: p,
        critical_dot: p_dot,
        u,
        u_dot: (r_dot - u * dd) * (sigma / delta),
        center_distance: delta,
        distance: sigma * delta - r_obs,
        distance_dot: dd,
        degenerate: false,
        ..PairGeometry::default()
    }
}
