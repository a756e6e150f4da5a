//! Reading poses and points out of a checked [`Series`]: the shared geometry of the 3D
//! scene and the snapshot plots.

use super::info::SegmentEnd;
use crate::series::Series;

/// Origin of recorded frame `k` at sample `i` (None when not recorded or not finite).
pub(crate) fn frame_origin(series: &Series, i: usize, k: usize) -> Option<[f64; 3]> {
    let row = series.frames.data.get(i * series.frames.width..(i + 1) * series.frames.width)?;
    let p = row.get(7 * k..7 * k + 3)?;
    finite([p[0], p[1], p[2]])
}

/// Pose of recorded frame `k` at sample `i`: origin and unit quaternion `[x, y, z, w]`
/// (re-normalised; None when not recorded, not finite or of zero norm).
pub(crate) fn frame_pose(series: &Series, i: usize, k: usize) -> Option<([f64; 3], [f64; 4])> {
    let row = series.frames.data.get(i * series.frames.width..(i + 1) * series.frames.width)?;
    let f = row.get(7 * k..7 * k + 7)?;
    let p = finite([f[0], f[1], f[2]])?;
    let norm = (f[3] * f[3] + f[4] * f[4] + f[5] * f[5] + f[6] * f[6]).sqrt();
    if !(norm.is_finite() && norm > 1e-12) {
        return None;
    }
    Some((p, [f[3] / norm, f[4] / norm, f[5] / norm, f[6] / norm]))
}

/// Tool point at sample `i`.
pub(crate) fn tool(series: &Series, i: usize) -> Option<[f64; 3]> {
    row3(&series.x, i)
}

/// Row `i` of a 3-wide trace, if present and finite.
pub(crate) fn row3(trace: &crate::series::Trace, i: usize) -> Option<[f64; 3]> {
    if trace.width != 3 || i >= trace.len() {
        return None;
    }
    let r = trace.row(i);
    finite([r[0], r[1], r[2]])
}

/// Point of a segment end at sample `i`.
pub(crate) fn end_point(series: &Series, i: usize, end: SegmentEnd) -> Option<[f64; 3]> {
    match end {
        SegmentEnd::Frame(k) => frame_origin(series, i, k),
        SegmentEnd::Tool => tool(series, i),
    }
}

/// Centre of obstacle `j` at sample `i`.
pub(crate) fn obstacle_centre(series: &Series, i: usize, j: usize) -> Option<[f64; 3]> {
    let w = series.obstacles.width;
    let c = series.obstacles.data.get(i * w + 3 * j..i * w + 3 * j + 3)?;
    finite([c[0], c[1], c[2]])
}

/// The stick figure at sample `i`: every finite frame origin, base first, then the tool.
pub(crate) fn stick(series: &Series, frames: usize, i: usize, out: &mut Vec<[f64; 3]>) {
    out.clear();
    out.extend((0..frames).filter_map(|k| frame_origin(series, i, k)));
    out.extend(tool(series, i));
}

/// `p` if all components are finite.
pub(crate) fn finite(p: [f64; 3]) -> Option<[f64; 3]> {
    p.iter().all(|v| v.is_finite()).then_some(p)
}

/// Hamilton product of unit quaternions `[x, y, z, w]`.
pub(crate) fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// Conjugate (= inverse for a unit quaternion).
pub(crate) fn quat_conj(q: [f64; 4]) -> [f64; 4] {
    [-q[0], -q[1], -q[2], q[3]]
}

/// Rotates `v` by the unit quaternion `q`: v' = v + 2w(u × v) + 2u × (u × v), u = (x, y, z).
pub(crate) fn quat_rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let u = [q[0], q[1], q[2]];
    let w = q[3];
    let c1 = cross(u, v);
    let c2 = cross(u, c1);
    [v[0] + 2.0 * (w * c1[0] + c2[0]), v[1] + 2.0 * (w * c1[1] + c2[1]), v[2] + 2.0 * (w * c1[2] + c2[2])]
}

/// Cross product.
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `a − b`.
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Euclidean norm.
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// The unit quaternion turning +z onto the unit vector `d` (shortest arc; a half turn about
/// x when `d` is −z).
pub(crate) fn quat_z_to(d: [f64; 3]) -> [f64; 4] {
    // q = (z × d, 1 + z·d), normalised: half the angle between z and d.
    let w = 1.0 + d[2];
    if w < 1e-12 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let (x, y) = (-d[1], d[0]);
    let n = (x * x + y * y + w * w).sqrt();
    [x / n, y / n, 0.0, w / n]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_to_direction_rotates_z_onto_it() {
        for d in [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [0.0, 0.0, 1.0], [0.6, 0.0, 0.8]] {
            let r = quat_rotate(quat_z_to(d), [0.0, 0.0, 1.0]);
            for k in 0..3 {
                assert!((r[k] - d[k]).abs() < 1e-12, "{d:?} → {r:?}");
            }
        }
    }

    #[test]
    fn product_with_conjugate_is_identity_and_rotation_composes() {
        let a = [0.1f64, -0.3, 0.2, 0.9];
        let n = a.iter().map(|v| v * v).sum::<f64>().sqrt();
        let a = a.map(|v| v / n);
        let b = quat_z_to([0.0, 1.0, 0.0]);
        let id = quat_mul(quat_conj(a), a);
        assert!((id[3] - 1.0).abs() < 1e-12 && id[0].abs() + id[1].abs() + id[2].abs() < 1e-12);
        let v = [0.3, -0.7, 1.1];
        let lhs = quat_rotate(quat_mul(a, b), v);
        let rhs = quat_rotate(a, quat_rotate(b, v));
        for k in 0..3 {
            assert!((lhs[k] - rhs[k]).abs() < 1e-12);
        }
    }
}
