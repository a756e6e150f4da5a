//! Joint-space mass matrix by the composite rigid body algorithm.
//!
//! Featherstone, *Rigid Body Dynamics Algorithms* (2008), §6.2 (Walker and Orin 1982).
//! The kinetic energy of thesis eq. 4.20–4.21 is `½ q̇ᵀ M q̇`; with world-frame motion
//! subspaces `S_k` and composite inertias `I^c_k = Σ_{j ≥ k} I_j` (for a chain),
//!
//! `M_ij = S_iᵀ I^c_{max(i,j)} S_j`.
//!
//! [`composite_inertias_from_state`] stores the world and composite inertias of the pass
//! for a caller who wants them ([`crba()`] keeps them in registers).

use nalgebra::DMatrix;

use crate::error::{Result, check_result};
use crate::fk::checked_position_stage;
use crate::math::Mat3;
use crate::robot::Robot;
use crate::spatial::{Motion, SpatialInertia};
use crate::workspace::Workspace;

/// Lanes of the vector pass over a row of `M`.
pub(crate) const LANES: usize = 4;

/// Entries per component of the workspace's `crba_f` scratch, less one vector of padding:
/// `n` rounded up to whole vectors of [`LANES`].
pub(crate) fn lanes_len(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// A spatial inertia about the world origin with its (exactly) symmetric rotational part
/// kept by six entries `xx, xy, xz, yy, yz, zz`.
#[derive(Clone, Copy)]
struct Body {
    m: f64,
    h: [f64; 3],
    i: [f64; 6],
}

impl Body {
    /// Body `b`'s spatial inertia about the world origin from the position stage,
    /// `SpatialInertia::from_com(m, c, R I_c Rᵀ)` with `c = o + R c_body`: the same
    /// operations in the same order as the matrix form (the unit test keeps it), but only
    /// the upper triangle of the symmetric parts: `R I_c Rᵀ` as `(R I_c) Rᵀ`, its entry
    /// `(r, c)` mirrored from `(c, r)`, and `I_O = R I_c Rᵀ + m (|c|² 1 − c cᵀ)`, whose
    /// entries `c_r c_c = c_c c_r` are symmetric to the bit.
    #[inline(always)]
    fn world(link: &crate::inertia::Inertia, r: &Mat3, o: &crate::math::Vec3) -> Body {
        let (m, com, ic) = (link.mass, &link.com, &link.inertia);
        // Rows of R and the columns of I_c (so `ri[row][k] = R_row · I_c[:, k]`, left to right).
        let row = |i: usize| [r[(i, 0)], r[(i, 1)], r[(i, 2)]];
        let (r0, r1, r2) = (row(0), row(1), row(2));
        let dot = |a: &[f64; 3], x: f64, y: f64, z: f64| (a[0] * x + a[1] * y) + a[2] * z;
        let c = [
            o.x + dot(&r0, com.x, com.y, com.z),
            o.y + dot(&r1, com.x, com.y, com.z),
            o.z + dot(&r2, com.x, com.y, com.z),
        ];
        let ri = |a: &[f64; 3]| {
            [
                dot(a, ic[(0, 0)], ic[(1, 0)], ic[(2, 0)]),
                dot(a, ic[(0, 1)], ic[(1, 1)], ic[(2, 1)]),
                dot(a, ic[(0, 2)], ic[(1, 2)], ic[(2, 2)]),
            ]
        };
        let (q0, q1, q2) = (ri(&r0), ri(&r1), ri(&r2));
        let nsq = (c[0] * c[0] + c[1] * c[1]) + c[2] * c[2];
        // (R I_c Rᵀ)_rc = (R I_c)_r · R_c, plus m (δ_rc |c|² − c_r c_c).
        let e = |q: &[f64; 3], rc: &[f64; 3], d: f64, a: usize, b: usize| {
            dot(q, rc[0], rc[1], rc[2]) + (d - c[a] * c[b]) * m
        };
        let i = [
            e(&q0, &r0, nsq, 0, 0),
            e(&q0, &r1, 0.0, 0, 1),
            e(&q0, &r2, 0.0, 0, 2),
            e(&q1, &r1, nsq, 1, 1),
            e(&q1, &r2, 0.0, 1, 2),
            e(&q2, &r2, nsq, 2, 2),
        ];
        Body { m, h: [c[0] * m, c[1] * m, c[2] * m], i }
    }

    /// `self + o`, entry by entry.
    #[inline(always)]
    fn add(&self, o: &Body) -> Body {
        let mut i = [0.0; 6];
        for k in 0..6 {
            i[k] = self.i[k] + o.i[k];
        }
        Body { m: self.m + o.m, h: [self.h[0] + o.h[0], self.h[1] + o.h[1], self.h[2] + o.h[2]], i }
    }

    /// As the public type.
    #[inline(always)]
    fn spatial(&self) -> SpatialInertia {
        let i = &self.i;
        SpatialInertia {
            m: self.m,
            h: crate::math::Vec3::new(self.h[0], self.h[1], self.h[2]),
            i: Mat3::new(i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5]),
        }
    }

    /// `SpatialInertia::apply`: the momentum `(I_O ω + h × v, m v − h × ω)` of motion `s`,
    /// as six numbers `(n, f)`.
    #[inline(always)]
    fn apply(&self, s: &Motion) -> [f64; 6] {
        let (w, v, h, i) = (&s.w, &s.v, &self.h, &self.i);
        [
            ((i[0] * w.x + i[1] * w.y) + i[2] * w.z) + (h[1] * v.z - h[2] * v.y),
            ((i[1] * w.x + i[3] * w.y) + i[4] * w.z) + (h[2] * v.x - h[0] * v.z),
            ((i[2] * w.x + i[4] * w.y) + i[5] * w.z) + (h[0] * v.y - h[1] * v.x),
            v.x * self.m - (h[1] * w.z - h[2] * w.y),
            v.y * self.m - (h[2] * w.x - h[0] * w.z),
            v.z * self.m - (h[0] * w.y - h[1] * w.x),
        ]
    }
}

/// [`Body::world`] in column form for AVX: `R I_c` and `(R I_c) Rᵀ` column by column, a
/// column of three entries per register, the scalars (entries of `I_c`, rows of `R`, `c`)
/// broadcast. Every entry is the same products summed in the same order as the scalar
/// form — lane `r` of column `j` of `(R I_c) Rᵀ` is `(R I_c)_r · R_j` left to right — so
/// the same bits; the lanes below the diagonal (`(R I_c)_j · R_r`, `r > j`, summed
/// otherwise) are dropped and the upper triangle kept, as there.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
fn world_avx(link: &crate::inertia::Inertia, r: &Mat3, o: &crate::math::Vec3) -> Body {
    use std::arch::x86_64::*;
    let (m, com, ic) = (link.mass, &link.com, &link.inertia);
    // Column k of a 3×3 matrix (column-major storage) in lanes 0..3, lane 3 zero.
    let col = |a: &Mat3, k: usize| _mm256_set_pd(0.0, a[(2, k)], a[(1, k)], a[(0, k)]);
    // `a x + b y + c z`, the scalars broadcast, summed left to right.
    let comb = |a: __m256d, x: f64, b: __m256d, y: f64, c: __m256d, z: f64| {
        let ax = _mm256_mul_pd(a, _mm256_set1_pd(x));
        let by = _mm256_mul_pd(b, _mm256_set1_pd(y));
        let cz = _mm256_mul_pd(c, _mm256_set1_pd(z));
        _mm256_add_pd(_mm256_add_pd(ax, by), cz)
    };
    let lanes = |v: __m256d| {
        let mut out = [0.0; 4];
        // SAFETY: `out` holds four f64.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), v) };
        out
    };
    let (r0, r1, r2) = (col(r, 0), col(r, 1), col(r, 2));
    // c = o + R c_body; lane r: o_r + (R_r0 c_x + R_r1 c_y) + R_r2 c_z.
    let cv = _mm256_add_pd(col_vec(o), comb(r0, com.x, r1, com.y, r2, com.z));
    let c = lanes(cv);
    // (R I_c)[:, k] = R[:, 0] I_0k + R[:, 1] I_1k + R[:, 2] I_2k.
    let ri = [0, 1, 2].map(|k| comb(r0, ic[(0, k)], r1, ic[(1, k)], r2, ic[(2, k)]));
    let nsq = (c[0] * c[0] + c[1] * c[1]) + c[2] * c[2];
    let mv = _mm256_set1_pd(m);
    // Column j of (R I_c) Rᵀ + m (|c|² 1 − c cᵀ): lane r is (R I_c)_r · R_j + (δ_rj |c|² − c_r c_j) m.
    let column = |j: usize, d: __m256d| {
        let w = comb(ri[0], r[(j, 0)], ri[1], r[(j, 1)], ri[2], r[(j, 2)]);
        let cc = _mm256_mul_pd(cv, _mm256_set1_pd(c[j]));
        lanes(_mm256_add_pd(w, _mm256_mul_pd(_mm256_sub_pd(d, cc), mv)))
    };
    let w0 = column(0, _mm256_set_pd(0.0, 0.0, 0.0, nsq));
    let w1 = column(1, _mm256_set_pd(0.0, 0.0, nsq, 0.0));
    let w2 = column(2, _mm256_set_pd(0.0, nsq, 0.0, 0.0));
    Body { m, h: [c[0] * m, c[1] * m, c[2] * m], i: [w0[0], w1[0], w2[0], w1[1], w2[1], w2[2]] }
}

/// A 3-vector in lanes 0..3, lane 3 zero.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
fn col_vec(v: &crate::math::Vec3) -> std::arch::x86_64::__m256d {
    std::arch::x86_64::_mm256_set_pd(0.0, v.z, v.y, v.x)
}

/// Fills the scratch `ws.crba_f` with `F_k = I^c_k S_k`, the composite (subtree) inertias
/// `I^c_k = I_k + I^c_{k+1}` formed in one pass from the tip to the base and held in
/// registers (not stored: [`composite_inertias_from_state`] does that for a caller who
/// wants them); `world` is [`Body::world`] or its AVX form.
#[inline(always)]
fn composite_pass(
    robot: &Robot,
    ws: &mut Workspace,
    world: impl Fn(&crate::inertia::Inertia, &Mat3, &crate::math::Vec3) -> Body,
) {
    let n = robot.dof();
    let w = lanes_len(n) + LANES;
    let links = &robot.links[..n];
    let (rot, pos, motion) = (&ws.rot[..=n], &ws.pos[..=n], &ws.motion[..n]);
    // The six components, the first n entries of each (so no index below is checked twice).
    let mut f = ws.crba_f[..6 * w].chunks_exact_mut(w).map(|c| &mut c[..n]);
    let mut next = || f.next().expect("six components");
    let fc: [&mut [f64]; 6] = [next(), next(), next(), next(), next(), next()];
    let mut comp = Body { m: 0.0, h: [0.0; 3], i: [0.0; 6] };
    for b in (1..=n).rev() {
        let body = world(&links[b - 1].inertia_body, &rot[b], &pos[b]);
        // I^c_n = I_n; I^c_k = I_k + I^c_{k+1}.
        comp = if b == n { body } else { body.add(&comp) };
        let fb = comp.apply(&motion[b - 1]);
        for k in 0..6 {
            fc[k][b - 1] = fb[k];
        }
    }
}

/// Every body's spatial inertia about the world origin into `ws.inertia` (entry 0 left as
/// it is) and the composite (subtree) inertias `I^c_k = I_k + I^c_{k+1}` into
/// `ws.composite` (entry 0 zero), from the position stage in `ws` (Featherstone 2008,
/// §6.2): the values [`crba_from_state`] forms on its way to `M`, bit for bit.
///
/// [`crba()`] no longer stores them itself (no call of the library reads them, and the
/// two 13-number stores per body were a twentieth of its instructions); a caller who wants
/// them calls this after [`crate::forward_kinematics`] or [`crba()`].
pub fn composite_inertias_from_state(robot: &Robot, ws: &mut Workspace) {
    let n = robot.dof();
    let mut comp = Body { m: 0.0, h: [0.0; 3], i: [0.0; 6] };
    for b in (1..=n).rev() {
        let body = Body::world(&robot.links[b - 1].inertia_body, &ws.rot[b], &ws.pos[b]);
        ws.inertia[b] = body.spatial();
        comp = if b == n { body } else { body.add(&comp) };
        ws.composite[b] = comp.spatial();
    }
    ws.composite[0] = SpatialInertia::default();
}

/// `M_rc = S_rᵀ F_c` for `c ≥ r` (Featherstone 2008, §6.2, for a chain; thesis eq. 4.21), row by row, a
/// vector of [`LANES`] columns at a time, into both triangles of `ws.mass`.
#[inline(always)]
fn mass_rows(robot: &Robot, ws: &mut Workspace) {
    let n = robot.dof();
    let w = lanes_len(n) + LANES;
    let motion = &ws.motion[..n];
    let f = &ws.crba_f[..6 * w];
    let (n0, rest) = f.split_at(w);
    let (n1, rest) = rest.split_at(w);
    let (n2, rest) = rest.split_at(w);
    let (f0, rest) = rest.split_at(w);
    let (f1, f2) = rest.split_at(w);
    let mass = &mut ws.mass.as_mut_slice()[..n * n];
    for r in 0..n {
        let s = &motion[r];
        let mut c0 = r;
        while c0 < n {
            // Columns c0 .. c0 + LANES (the scratch is padded, so the vector never runs out).
            let lane = |a: &[f64]| -> [f64; LANES] { a[c0..c0 + LANES].try_into().expect("padded scratch") };
            let (a0, a1, a2, b0, b1, b2) = (lane(n0), lane(n1), lane(n2), lane(f0), lane(f1), lane(f2));
            let mut out = [0.0; LANES];
            for l in 0..LANES {
                out[l] = ((s.w.x * a0[l] + s.w.y * a1[l]) + s.w.z * a2[l])
                    + ((s.v.x * b0[l] + s.v.y * b1[l]) + s.v.z * b2[l]);
            }
            let len = LANES.min(n - c0);
            for l in 0..len {
                mass[r * n + c0 + l] = out[l];
                mass[(c0 + l) * n + r] = out[l];
            }
            c0 += LANES;
        }
    }
}

/// [`mass_rows`] in AVX intrinsics: the same products and sums in the same order (so the
/// same bits), the scratch read by unaligned vector loads and each vector of `M`'s column
/// stored both down the column (lower triangle) and, lane by lane, across the row (upper)
/// without a bounds check per entry.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
fn mass_rows_avx(robot: &Robot, ws: &mut Workspace) {
    use std::arch::x86_64::*;
    let n = robot.dof();
    let w = lanes_len(n) + LANES;
    let motion = &ws.motion[..n];
    let f = &ws.crba_f[..6 * w];
    let mass = &mut ws.mass.as_mut_slice()[..n * n];
    let (fp, mp) = (f.as_ptr(), mass.as_mut_ptr());
    for (r, s) in motion.iter().enumerate() {
        let [wx, wy, wz, vx, vy, vz] = [s.w.x, s.w.y, s.w.z, s.v.x, s.v.y, s.v.z].map(|x| _mm256_set1_pd(x));
        let mut c0 = r;
        while c0 < n {
            // SAFETY: c0 < n ≤ lanes_len(n), so c0 + LANES ≤ w and each load stays inside
            // its component's w entries of the 6 w.
            let ld = |k: usize| unsafe { _mm256_loadu_pd(fp.add(k * w + c0)) };
            let a = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(wx, ld(0)), _mm256_mul_pd(wy, ld(1))),
                _mm256_mul_pd(wz, ld(2)),
            );
            let b = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(vx, ld(3)), _mm256_mul_pd(vy, ld(4))),
                _mm256_mul_pd(vz, ld(5)),
            );
            let out = _mm256_add_pd(a, b);
            let (lo, hi) = (_mm256_castpd256_pd128(out), _mm256_extractf128_pd::<1>(out));
            let len = n - c0;
            // SAFETY: entries (c0 + l, r) at r n + c0 + l and (r, c0 + l) at (c0 + l) n + r
            // for l < len = n − c0: both below n n, as c0 + l < n and r < n.
            unsafe {
                let (low, up) = (mp.add(r * n + c0), mp.add(c0 * n + r));
                if len >= LANES {
                    _mm256_storeu_pd(low, out);
                } else {
                    _mm_storel_pd(low, lo);
                    if len > 1 {
                        _mm_storeh_pd(low.add(1), lo);
                    }
                    if len > 2 {
                        _mm_storel_pd(low.add(2), hi);
                    }
                }
                _mm_storel_pd(up, lo);
                if len > 1 {
                    _mm_storeh_pd(up.add(n), lo);
                }
                if len > 2 {
                    _mm_storel_pd(up.add(2 * n), hi);
                }
                if len > 3 {
                    _mm_storeh_pd(up.add(3 * n), hi);
                }
            }
            c0 += LANES;
        }
    }
}

/// Mass matrix from the position stage in `ws`, into `ws.mass` (symmetric, n×n).
///
/// Composite inertias `I^c_k` from the tip to the base, `F_k = I^c_k S_k`, then
/// `M_rc = S_rᵀ F_max(r,c)`. Bitwise the values of the plain form
/// `M_rc = motion[r].dot(&composite[c + 1].apply(&motion[c]))` (kept by the unit test),
/// computed with less work: the symmetric 3×3 parts by their upper triangles, no
/// intermediate `R I_c` product stored (on AVX, `R I_c Rᵀ` a column per register), and
/// each row of `M` a few vector operations.
pub fn crba_from_state<'w>(robot: &Robot, ws: &'w mut Workspace) -> &'w DMatrix<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked just above).
            unsafe { crba_avx(robot, ws) };
            return &ws.mass;
        }
    }
    composite_pass(robot, ws, Body::world);
    mass_rows(robot, ws);
    &ws.mass
}

/// The same passes compiled for AVX: the same operations (no fused multiply-adds), wider
/// registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn crba_avx(robot: &Robot, ws: &mut Workspace) {
    // (The closure inherits this function's AVX, so calls `world_avx` safely.)
    composite_pass(robot, ws, |l, r, o| world_avx(l, r, o));
    mass_rows_avx(robot, ws);
}

/// Joint-space mass (inertia) matrix `M(q)` (thesis eq. 4.21), symmetric positive
/// definite for a physical robot. Result in `ws.mass`.
pub fn crba<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DMatrix<f64>> {
    checked_position_stage(robot, ws, q, &[])?;
    crba_from_state(robot, ws);
    check_result("mass_matrix", ws.mass.as_slice())?;
    Ok(&ws.mass)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fk::forward_kinematics;

    /// The mass matrix in its plain nalgebra form (the implementation before the passes
    /// above), kept as the reference they must equal bit for bit.
    fn reference(robot: &Robot, ws: &mut Workspace) -> DMatrix<f64> {
        let n = robot.dof();
        let mut inertia = vec![SpatialInertia::default(); n + 1];
        for (k, link) in robot.links.iter().enumerate() {
            let b = k + 1;
            let i = &link.inertia_body;
            let r = &ws.rot[b];
            let c = ws.pos[b] + r * i.com;
            let ri = r * i.inertia;
            let mut ic = Mat3::zeros();
            for row in 0..3 {
                for col in row..3 {
                    let v = ri[(row, 0)] * r[(col, 0)] + ri[(row, 1)] * r[(col, 1)] + ri[(row, 2)] * r[(col, 2)];
                    ic[(row, col)] = v;
                    ic[(col, row)] = v;
                }
            }
            inertia[b] = SpatialInertia::from_com(i.mass, &c, &ic);
        }
        let mut composite = vec![SpatialInertia::default(); n + 1];
        composite[n] = inertia[n];
        for b in (1..n).rev() {
            composite[b] = inertia[b].add(&composite[b + 1]);
        }
        let mut mass = DMatrix::zeros(n, n);
        for c in 0..n {
            let f = composite[c + 1].apply(&ws.motion[c]);
            for r in 0..=c {
                let m = ws.motion[r].dot(&f);
                mass[(r, c)] = m;
                mass[(c, r)] = m;
            }
        }
        composite_inertias_from_state(robot, ws);
        assert_eq!(inertia[1..], ws.inertia[1..]);
        assert_eq!(composite, ws.composite);
        mass
    }

    #[test]
    fn passes_equal_the_matrix_form_bit_for_bit() {
        let mut robots = crate::fk::tests::robots();
        // Masses on the DH robot too (Robot::from_dh has none).
        let mut dh = robots.remove(1);
        for k in 1..=dh.dof() {
            let i = crate::inertia::Inertia::solid_sphere(
                0.5 + k as f64,
                0.05,
                crate::math::Vec3::new(0.01, -0.02, 0.03 * k as f64),
            );
            dh.set_inertia(k, i).unwrap();
        }
        robots.push(dh);
        for robot in robots {
            let mut ws = Workspace::new(&robot);
            for q in crate::fk::tests::configurations(robot.dof()) {
                forward_kinematics(&robot, &mut ws, &q).unwrap();
                let m = crba_from_state(&robot, &mut ws).clone();
                let want = reference(&robot, &mut ws);
                let bits = |m: &DMatrix<f64>| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&m), bits(&want), "{} at {q:?}", robot.name());
                composite_pass(&robot, &mut ws, Body::world);
                mass_rows(&robot, &mut ws);
                assert_eq!(bits(&ws.mass), bits(&want), "{} at {q:?} (portable passes)", robot.name());
            }
        }
    }
}
