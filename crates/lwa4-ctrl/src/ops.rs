//! Small allocation-free products with the position rows (0..3) of a 6×n Jacobian.

use lwa4_kin::math::{Jacobian, Vec3};
use nalgebra::DVector;

/// `J x` (position rows), a 3-vector.
#[inline]
pub(crate) fn j_mul(j: &Jacobian, x: &[f64]) -> Vec3 {
    let mut r = Vec3::zeros();
    for (c, xc) in x.iter().enumerate() {
        r.x += j[(0, c)] * xc;
        r.y += j[(1, c)] * xc;
        r.z += j[(2, c)] * xc;
    }
    r
}

/// `out = Jᵀ v` (position rows).
#[inline]
pub(crate) fn jt_mul(j: &Jacobian, v: &Vec3, out: &mut DVector<f64>) {
    for c in 0..j.ncols() {
        out[c] = j[(0, c)] * v.x + j[(1, c)] * v.y + j[(2, c)] * v.z;
    }
}

/// `out += s Jᵀ v` (position rows).
#[inline]
pub(crate) fn jt_mul_add(j: &Jacobian, v: &Vec3, s: f64, out: &mut DVector<f64>) {
    for c in 0..j.ncols() {
        out[c] += s * (j[(0, c)] * v.x + j[(1, c)] * v.y + j[(2, c)] * v.z);
    }
}
