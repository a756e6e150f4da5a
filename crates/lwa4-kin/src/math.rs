//! One place fixes precision and the small geometric helpers every algorithm shares.
//!
//! lwa4 computes in `f64` everywhere. Fixed-size 3-D quantities are nalgebra stack
//! types; anything sized by the number of joints `n` is a heap matrix allocated once, in
//! [`crate::Workspace`].
//!
//! # Products with the position rows of a Jacobian
//!
//! The thesis's controller and measures work with the 3×n position rows `J` (rows 0..3) of
//! the 6×n tool Jacobian (thesis eq. 4.8–4.15): `A = J Jᵀ` in the pseudo-inverse
//! `J⁺ = Jᵀ A⁻¹` (eq. 5.10) and the measures (eq. 5.27, 5.34), its derivative `Ȧ`, `J x` and
//! `Jᵀ v`. The helpers below form them without allocating and without copying the rows
//! out, each in one fixed order of summation (column by column, `c = 0..n`), so that every
//! caller — `lwa4-kin`'s measures, `lwa4-ctrl`'s pseudo-inverse, objectives and main task,
//! `lwa4-sim`'s metrics — gets bitwise the same numbers for the same `J`.
//!
//! ```
//! use lwa4_kin::math::{j_mul, jjt, jt_mul, ut_jjt_u, Vec3};
//! use lwa4_kin::{Robot, Workspace, LWA4_Q0};
//! let robot = Robot::lwa4();
//! let mut ws = Workspace::new(&robot);
//! let j = lwa4_kin::tool_jacobian(&robot, &mut ws, &LWA4_Q0)?;
//! let a = jjt(j);
//! // det(J Jᵀ) = w² (thesis eq. 5.29), w = 0.039849 at q0.
//! assert!((a.determinant().sqrt() - 0.039849).abs() < 1e-6);
//! // uᵀ J Jᵀ u = |Jᵀ u|², and J (Jᵀ u) = A u.
//! let u = Vec3::new(0.0, 0.6, 0.8);
//! assert!((ut_jjt_u(j, &u) - u.dot(&(a * u))).abs() < 1e-14);
//! let mut jtu = nalgebra::DVector::zeros(7);
//! jt_mul(j, &u, &mut jtu);
//! assert!((j_mul(j, jtu.as_slice()) - a * u).norm() < 1e-14);
//! # Ok::<(), lwa4_kin::KinError>(())
//! ```

use nalgebra::{DVector, Isometry3, Matrix3, Matrix6xX, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The scalar type of every computation.
pub type Real = f64;
/// A 3-vector (position, axis, linear or angular velocity).
pub type Vec3 = Vector3<Real>;
/// A 3×3 matrix (rotation or inertia tensor).
pub type Mat3 = Matrix3<Real>;
/// A rigid transform (rotation then translation).
pub type Iso3 = Isometry3<Real>;
/// A 6×n Jacobian: rows 0..3 linear velocity, rows 3..6 angular velocity.
pub type Jacobian = Matrix6xX<Real>;

/// Rotation matrix of angle `angle` about the unit axis `axis` (Rodrigues' formula,
/// thesis eq. 3.6: `R = I + sin φ ũ + (1 − cos φ) ũ²`).
#[inline]
pub fn axis_angle(axis: &Vec3, angle: Real) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Mat3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// Rotation about x by `a` (used by the standard DH convention).
#[inline]
pub fn rot_x(a: Real) -> Mat3 {
    axis_angle(&Vec3::x(), a)
}

/// Rotation about z by `a` (used by the standard DH convention).
#[inline]
pub fn rot_z(a: Real) -> Mat3 {
    axis_angle(&Vec3::z(), a)
}

/// Builds an isometry from a rotation matrix and a translation. The rotation must be
/// orthonormal to round-off (a product of rotations): its quaternion is read off by
/// Shepperd's method (`UnitQuaternion::from_rotation_matrix`, a handful of flops, exact to
/// round-off) and normalised. (nalgebra's `UnitQuaternion::from_matrix` would also project
/// an arbitrary matrix onto the rotations, iteratively, ~1.5 µs a call.)
pub fn iso_from(rot: &Mat3, trans: &Vec3) -> Iso3 {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rot));
    Isometry3::from_parts(Translation3::from(*trans), UnitQuaternion::new_normalize(q.into_inner()))
}

/// Rotation matrix of an isometry.
#[inline]
pub fn iso_rot(iso: &Iso3) -> Mat3 {
    *iso.rotation.to_rotation_matrix().matrix()
}

/// Rotation from URDF roll-pitch-yaw angles: `R = Rz(yaw) Ry(pitch) Rx(roll)`
/// (fixed axes x, y, z; thesis §3.1.3 uses the same sequence).
pub fn rpy_to_mat(roll: Real, pitch: Real, yaw: Real) -> Mat3 {
    axis_angle(&Vec3::z(), yaw) * axis_angle(&Vec3::y(), pitch) * axis_angle(&Vec3::x(), roll)
}

/// Roll-pitch-yaw angles of a rotation matrix, inverse of [`rpy_to_mat`].
pub fn mat_to_rpy(r: &Mat3) -> (Real, Real, Real) {
    let pitch = (-r[(2, 0)]).atan2((r[(0, 0)].powi(2) + r[(1, 0)].powi(2)).sqrt());
    if (r[(0, 0)].abs() + r[(1, 0)].abs()) < 1e-12 {
        // Gimbal lock: yaw and roll are not separable; put it all into roll.
        let roll = if pitch > 0.0 { r[(0, 1)].atan2(r[(1, 1)]) } else { -(r[(0, 1)].atan2(r[(1, 1)])) };
        (roll, pitch, 0.0)
    } else {
        let yaw = r[(1, 0)].atan2(r[(0, 0)]);
        let roll = r[(2, 1)].atan2(r[(2, 2)]);
        (roll, pitch, yaw)
    }
}

/// Linear part (rows 0..3) of column `c` of a 6×n Jacobian.
#[inline]
pub fn lin_col(j: &Jacobian, c: usize) -> Vec3 {
    Vec3::new(j[(0, c)], j[(1, c)], j[(2, c)])
}

/// Angular part (rows 3..6) of column `c` of a 6×n Jacobian.
#[inline]
pub fn ang_col(j: &Jacobian, c: usize) -> Vec3 {
    Vec3::new(j[(3, c)], j[(4, c)], j[(5, c)])
}

/// Writes a linear and an angular 3-vector into column `c` of a 6×n Jacobian.
#[inline]
pub fn set_col(j: &mut Jacobian, c: usize, lin: &Vec3, ang: &Vec3) {
    j[(0, c)] = lin.x;
    j[(1, c)] = lin.y;
    j[(2, c)] = lin.z;
    j[(3, c)] = ang.x;
    j[(4, c)] = ang.y;
    j[(5, c)] = ang.z;
}

/// `A = J Jᵀ` of the position rows (0..3) of a 6×n Jacobian, a symmetric positive
/// semi-definite 3×3 matrix: `A = Σ_c J_c J_cᵀ`, summed over the columns in order.
#[inline]
pub fn jjt(j: &Jacobian) -> Mat3 {
    let mut a = Mat3::zeros();
    for c in 0..j.ncols() {
        let v = lin_col(j, c);
        a += v * v.transpose();
    }
    a
}

/// `Ȧ = J̇ Jᵀ + J J̇ᵀ`, the time derivative of [`jjt`], from the position rows of `J` and
/// `J̇`: `Σ_c (P_c + P_cᵀ)` with `P_c = J̇_c J_cᵀ`, summed over the columns in order.
#[inline]
pub fn jjt_dot(j: &Jacobian, jd: &Jacobian) -> Mat3 {
    let mut a = Mat3::zeros();
    for c in 0..j.ncols() {
        let v = lin_col(j, c);
        let vd = lin_col(jd, c);
        let p = vd * v.transpose();
        a += p + p.transpose();
    }
    a
}

/// `uᵀ J Jᵀ u = |Jᵀ u|² = Σ_c (u · J_c)²` of the position rows (the task-compatibility
/// index of thesis eq. 5.34 without its gain, for a unit `u`), summed over the columns in
/// order. Equal to `u · (jjt(j) u)` up to round-off, not bitwise.
#[inline]
pub fn ut_jjt_u(j: &Jacobian, u: &Vec3) -> Real {
    let mut s = 0.0;
    for c in 0..j.ncols() {
        s += u.dot(&lin_col(j, c)).powi(2);
    }
    s
}

/// `J x` of the position rows, a 3-vector (`x` of length n: a joint velocity, say).
#[inline]
pub fn j_mul(j: &Jacobian, x: &[Real]) -> Vec3 {
    let mut r = Vec3::zeros();
    for (c, xc) in x.iter().enumerate() {
        r.x += j[(0, c)] * xc;
        r.y += j[(1, c)] * xc;
        r.z += j[(2, c)] * xc;
    }
    r
}

/// `out = Jᵀ v` of the position rows (`out` of length n).
#[inline]
pub fn jt_mul(j: &Jacobian, v: &Vec3, out: &mut DVector<Real>) {
    for c in 0..j.ncols() {
        out[c] = j[(0, c)] * v.x + j[(1, c)] * v.y + j[(2, c)] * v.z;
    }
}

/// `out += s Jᵀ v` of the position rows (`out` of length n).
#[inline]
pub fn jt_mul_add(j: &Jacobian, v: &Vec3, s: Real, out: &mut DVector<Real>) {
    for c in 0..j.ncols() {
        out[c] += s * (j[(0, c)] * v.x + j[(1, c)] * v.y + j[(2, c)] * v.z);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_round_trip() {
        for &(r, p, y) in &[(0.1, -0.4, 2.0), (-1.5, 0.3, -3.0), (0.0, 0.0, 0.0)] {
            let m = rpy_to_mat(r, p, y);
            let (r2, p2, y2) = mat_to_rpy(&m);
            assert!((rpy_to_mat(r2, p2, y2) - m).norm() < 1e-12);
        }
        let m = rpy_to_mat(0.3, std::f64::consts::FRAC_PI_2, 0.2);
        let (r2, p2, y2) = mat_to_rpy(&m);
        assert!((rpy_to_mat(r2, p2, y2) - m).norm() < 1e-9);
    }

    #[test]
    fn rodrigues_is_a_rotation() {
        let a = Vec3::new(1.0, 2.0, -0.5).normalize();
        let r = axis_angle(&a, 0.7);
        assert!((r * r.transpose() - Mat3::identity()).norm() < 1e-14);
        assert!((r * a - a).norm() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
    }
}
