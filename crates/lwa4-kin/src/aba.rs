//! Forward dynamics by the articulated-body algorithm (ABA), in world coordinates.
//!
//! Featherstone, *Rigid Body Dynamics Algorithms* (Springer 2008), §7.3 (Table 7.1), written
//! in world ("base") coordinates about the world origin, as `lwa4-kin`'s RNEA and CRBA are
//! ([`lwa4_kin::spatial`]): every spatial quantity of every body is expressed in one frame,
//! so the passes need no coordinate transforms. It solves thesis eq. 5.8 for `q̈` in O(n),
//! without forming or factorising the mass matrix:
//!
//! 1. **outward** (base to tip): `v_k = v_{k−1} + S_k q̇_k`, the velocity-product
//!    acceleration `c_k = v_k × S_k q̇_k`, the articulated inertia `I^A_k = I_k` and bias
//!    force `p^A_k = v_k ×* I_k v_k`;
//! 2. **inward** (tip to base): `U_k = I^A_k S_k`, `D_k = S_kᵀ U_k`,
//!    `u_k = τ_k − S_kᵀ p^A_k`, and the parent receives
//!    `I^A_{k−1} += I^A_k − U_k U_kᵀ / D_k` and
//!    `p^A_{k−1} += p^A_k + (I^A_k − U_k U_kᵀ/D_k) c_k + U_k u_k / D_k`;
//! 3. **outward**: with gravity as a base acceleration `a_0 = (0, −g)`,
//!    `a'_k = a_{k−1} + c_k`, `q̈_k = (u_k − U_kᵀ a'_k) / D_k`, `a_k = a'_k + S_k q̈_k`.
//!
//! An articulated inertia is a symmetric 6×6 matrix, kept as its 3×3 blocks
//! `[[A, B], [Bᵀ, C]]` acting on `(ω, v)`: `n = A ω + B v`, `f = Bᵀ ω + C v`. A rigid body
//! (mass `m`, first moment `h`, rotational inertia `I_O` about the origin) is
//! `A = I_O`, `B = [h]×`, `C = m 1` (`lwa4_kin::spatial::SpatialInertia::apply`).
//!
//! # Cost
//!
//! The passes reuse the plant's position stage (world rotations, origins and motion
//! subspaces `S_k = (z_k, o_k × z_k)` from forward kinematics) and read the per-link
//! constants once ([`Aba::new`]). What is left is arithmetic on 3-vectors, about 520
//! floating-point operations per body, and three things keep it down:
//!
//! - `A` and `C` are symmetric and stored by their six entries, so the rank-one reduction
//!   `I^A − U Uᵀ / D` updates 21 numbers, not 36;
//! - the world rotational inertia `R I_c Rᵀ` comes from `I_c`'s eigen-decomposition
//!   `λ 1 + Σ μ_i d_i d_iᵀ` taken once: `λ 1 + Σ μ_i (R d_i)(R d_i)ᵀ` is free for a sphere,
//!   18 multiplications for an axially symmetric body (the built-in arm's cylinders) and 36
//!   at most, against 54 for two 3×3 products;
//! - `p^a = p^A + I^a c + U u / D` is evaluated as `p^A + I^A c + U (u − Uᵀ c) / D`, so
//!   `I^A S` and `I^A c` are one sweep over the blocks, and `c_k = v_{k−1} × S_k q̇_k` (the
//!   `S q̇ × S q̇` part of `v_k × S_k q̇_k` vanishes).
//!
//! On the built-in arm one call takes ≈ 0.43 µs (`benches/scenario.rs`, `plant`), forward
//! kinematics before it ≈ 0.22 µs.
//!
//! The plant uses this by default; [`ForwardDynamics::Crba`] selects `lwa4-kin`'s
//! `M⁻¹(τ − C q̇ − G)` by CRBA and Cholesky instead, and the tests check that the two agree.

use lwa4_kin::math::{Mat3, Vec3};
use lwa4_kin::spatial::Motion;
use lwa4_kin::{Robot, Workspace};
use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};

/// How the plant solves eq. 5.8 for `q̈`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ForwardDynamics {
    /// The articulated-body algorithm, O(n) (this module).
    #[default]
    Aba,
    /// `lwa4-kin`'s mass matrix (CRBA), bias (RNEA) and Cholesky solve, O(n³).
    Crba,
}

/// A symmetric 3×3 matrix by its six distinct entries.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Sym3 {
    xx: f64,
    yy: f64,
    zz: f64,
    xy: f64,
    xz: f64,
    yz: f64,
}

impl Sym3 {
    /// `s 1`.
    #[inline(always)]
    fn scalar(s: f64) -> Sym3 {
        Sym3 { xx: s, yy: s, zz: s, xy: 0.0, xz: 0.0, yz: 0.0 }
    }

    /// `self += s u uᵀ`.
    #[inline(always)]
    fn add_outer(&mut self, u: &Vec3, s: f64) {
        let su = u * s;
        self.xx += su.x * u.x;
        self.yy += su.y * u.y;
        self.zz += su.z * u.z;
        self.xy += su.x * u.y;
        self.xz += su.x * u.z;
        self.yz += su.y * u.z;
    }

    /// `self += o − s u uᵀ` (the rank-one reduction of the inward pass, added to the parent).
    #[inline(always)]
    fn add_reduced(&mut self, o: &Sym3, u: &Vec3, s: f64) {
        let su = u * s;
        self.xx += o.xx - su.x * u.x;
        self.yy += o.yy - su.y * u.y;
        self.zz += o.zz - su.z * u.z;
        self.xy += o.xy - su.x * u.y;
        self.xz += o.xz - su.x * u.z;
        self.yz += o.yz - su.y * u.z;
    }
}

/// A rotational inertia `I_c` as `λ 1 + Σ_i μ_i d_i d_iᵀ` (its eigen-decomposition about the
/// smallest eigenvalue's multiple eigenspace), so that the world inertia `R I_c Rᵀ =
/// λ 1 + Σ μ_i (R d_i)(R d_i)ᵀ` costs 18 multiplications per term: none for a sphere, one
/// term for an axially symmetric body (a cylinder), two at most — instead of the 54 of two
/// 3×3 products.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RotInertia {
    lambda: f64,
    terms: [(f64, Vec3); 2],
    len: usize,
}

impl RotInertia {
    fn new(i: &Mat3) -> RotInertia {
        let sym = (i + i.transpose()) * 0.5;
        let eig = nalgebra::SymmetricEigen::new(sym);
        let (vals, vecs) = (eig.eigenvalues, eig.eigenvectors);
        let scale = vals.amax().max(f64::MIN_POSITIVE);
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-13 * scale;
        // The base λ: an eigenvalue that repeats if one does (fewer terms), else the smallest.
        let (x, y, z) = (vals[0], vals[1], vals[2]);
        let base = if same(x, y) || same(x, z) {
            0
        } else if same(y, z) {
            1
        } else {
            vals.imin()
        };
        let lambda = vals[base];
        let mut terms = [(0.0, Vec3::zeros()); 2];
        let mut len = 0;
        for k in (0..3).filter(|&k| k != base) {
            let mu = vals[k] - lambda;
            if !same(vals[k], lambda) {
                terms[len] = (mu, vecs.column(k).into_owned());
                len += 1;
            }
        }
        RotInertia { lambda, terms, len }
    }

    /// `R I_c Rᵀ`.
    #[inline(always)]
    fn rotated(&self, r: &Mat3) -> Sym3 {
        let mut out = Sym3::scalar(self.lambda);
        for (mu, d) in &self.terms[..self.len] {
            out.add_outer(&(r * d), *mu);
        }
        out
    }
}

/// One body's scratch of the three passes, kept together.
///
/// Its articulated inertia `I^A_k` (the rigid body's, then its subtree's) is a symmetric
/// 6×6 matrix kept as 3×3 blocks `[[a, b], [bᵀ, c]]` (`a`, `c` symmetric) acting on
/// `(ω, v)`: `n = a ω + b v`, `f = bᵀ ω + c v`.
#[derive(Debug, Clone, Copy, Default)]
struct BodyScratch {
    a: Sym3,
    b: Mat3,
    c: Sym3,
    /// Articulated bias force `p^A_k` (moment, force).
    pa_n: Vec3,
    pa_f: Vec3,
    /// Velocity-product acceleration `c_k = v_k × S_k q̇_k`.
    c_w: Vec3,
    c_v: Vec3,
    /// `U_k = I^A_k S_k`.
    u_n: Vec3,
    u_f: Vec3,
    /// `1 / D_k`, `D_k = S_kᵀ U_k`.
    d_inv: f64,
    /// `u_k = τ_k − S_kᵀ p^A_k`.
    u: f64,
}

impl BodyScratch {
    /// `I^A (s_w, s_v)` and `I^A (c_w, c_v)` in one sweep over the blocks (each entry read
    /// once, the two products side by side).
    #[inline(always)]
    fn apply_two(&self, sw: &Vec3, sv: &Vec3, cw: &Vec3, cv: &Vec3) -> [Vec3; 4] {
        let (a, c) = (&self.a, &self.c);
        let b = &*self.b; // m_ij: row i, column j
        let dot = |r0: f64, r1: f64, r2: f64, x: &Vec3| r0 * x.x + r1 * x.y + r2 * x.z;
        // n = a ω + b v (rows of a and b), f = bᵀ ω + c v (columns of b, rows of c).
        let n = |w: &Vec3, v: &Vec3| {
            Vec3::new(
                dot(a.xx, a.xy, a.xz, w) + dot(b.m11, b.m12, b.m13, v),
                dot(a.xy, a.yy, a.yz, w) + dot(b.m21, b.m22, b.m23, v),
                dot(a.xz, a.yz, a.zz, w) + dot(b.m31, b.m32, b.m33, v),
            )
        };
        let f = |w: &Vec3, v: &Vec3| {
            Vec3::new(
                dot(b.m11, b.m21, b.m31, w) + dot(c.xx, c.xy, c.xz, v),
                dot(b.m12, b.m22, b.m32, w) + dot(c.xy, c.yy, c.yz, v),
                dot(b.m13, b.m23, b.m33, w) + dot(c.xz, c.yz, c.zz, v),
            )
        };
        [n(sw, sv), f(sw, sv), n(cw, cv), f(cw, cv)]
    }
}

/// Per-link constants (read once from the robot) and the passes' scratch, allocated once.
#[derive(Debug, Clone)]
pub struct Aba {
    /// Mass of each link, kg.
    mass: Vec<f64>,
    /// Centre of mass in the body frame `B_k`, m.
    com: Vec<Vec3>,
    /// Rotational inertia about the centre of mass, body-frame axes.
    inertia: Vec<RotInertia>,
    /// Index 0 is the base (never read); 1..=n the links.
    bodies: Vec<BodyScratch>,
}

impl Aba {
    /// Reads the inertial parameters of `robot` (once).
    pub fn new(robot: &Robot) -> Result<Aba> {
        let n = robot.dof();
        let mut mass = Vec::with_capacity(n);
        let mut com = Vec::with_capacity(n);
        let mut inertia = Vec::with_capacity(n);
        for (k, link) in robot.links().iter().enumerate() {
            // Robot::inertia is in the link frame L_k; the passes run on body frames B_k.
            let body = robot.inertia(k + 1).map_err(SimError::Kin)?.transformed(&link.frame);
            mass.push(body.mass);
            com.push(body.com);
            inertia.push(RotInertia::new(&body.inertia));
        }
        Ok(Aba { mass, com, inertia, bodies: vec![BodyScratch::default(); n + 1] })
    }

    /// `q̈` of eq. 5.8 (without friction and disturbance: pass `τ − F − ξ_d` as `tau`) from
    /// the position stage of `ws` (forward kinematics at `q`), into `qdd`. Fills `ws.vel`
    /// and `ws.acc` (body velocities and accelerations). Fails if an articulated inertia
    /// is not positive along its joint axis (a massless distal chain).
    ///
    /// The caller guarantees what the staged `lwa4-kin` calls require: `ws` is `robot`'s
    /// and holds its position stage, and `qd`, `tau`, `qdd` have length n (the plant's do).
    pub fn forward_dynamics(
        &mut self,
        robot: &Robot,
        ws: &mut Workspace,
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<()> {
        let n = robot.dof();
        let (qd, tau, qdd) = (&qd[..n], &tau[..n], &mut qdd[..n]);
        let bodies = &mut self.bodies[..=n];
        let (mass, com, inertia) = (&self.mass[..n], &self.com[..n], &self.inertia[..n]);
        let (rot, pos, motion) = (&ws.rot[..=n], &ws.pos[..=n], &ws.motion[..n]);
        let vel = &mut ws.vel[..=n];

        // Pass 1 (outward): velocities, velocity products, rigid inertias and bias forces.
        vel[0] = Motion::ZERO;
        let (mut w, mut v) = (Vec3::zeros(), Vec3::zeros());
        for c in 0..n {
            let k = c + 1;
            let s = &motion[c];
            let sw = s.w * qd[c];
            let sv = s.v * qd[c];
            let b = &mut bodies[k];
            // c_k = v_k × S_k q̇_k, with v_k = v_{k−1} + S_k q̇_k; the first body's is
            // exactly zero (v_1 = S_1 q̇_1) and so are the parts of S q̇ × S q̇.
            b.c_w = w.cross(&sw);
            b.c_v = w.cross(&sv) + v.cross(&sw);
            w += sw;
            v += sv;
            // The rigid body about the world origin: centre of mass x, h = m x,
            // a = R I_c Rᵀ + m (|x|² 1 − x xᵀ), b = [h]×, c = m 1.
            let r = &rot[k];
            let m = mass[c];
            let x = pos[k] + r * com[c];
            let h = x * m;
            let mut a = inertia[c].rotated(r);
            let mxx = h.dot(&x);
            a.xx += mxx - h.x * x.x;
            a.yy += mxx - h.y * x.y;
            a.zz += mxx - h.z * x.z;
            a.xy -= h.x * x.y;
            a.xz -= h.x * x.z;
            a.yz -= h.y * x.z;
            // p_k = v_k ×* I_k v_k with I v = (a ω + h × v, m v − h × ω).
            let iv_n = Vec3::new(
                a.xx * w.x + a.xy * w.y + a.xz * w.z,
                a.xy * w.x + a.yy * w.y + a.yz * w.z,
                a.xz * w.x + a.yz * w.y + a.zz * w.z,
            ) + h.cross(&v);
            let iv_f = v * m - h.cross(&w);
            b.pa_n = w.cross(&iv_n) + v.cross(&iv_f);
            b.pa_f = w.cross(&iv_f);
            b.a = a;
            b.b = Mat3::new(0.0, -h.z, h.y, h.z, 0.0, -h.x, -h.y, h.x, 0.0);
            b.c = Sym3::scalar(m);
            vel[k] = Motion { w, v };
        }
        // Pass 2 (inward): articulated inertias and bias forces.
        for c in (0..n).rev() {
            let k = c + 1;
            let s = &motion[c];
            let (head, tail) = bodies.split_at_mut(k);
            let b = &mut tail[0];
            let [u_n, u_f, ic_n, ic_f] = b.apply_two(&s.w, &s.v, &b.c_w, &b.c_v);
            let d = s.w.dot(&u_n) + s.v.dot(&u_f);
            if !(d > 0.0 && d < f64::INFINITY) {
                return Err(SimError::Dynamics {
                    t: f64::NAN,
                    source: lwa4_kin::KinError::Singular(format!(
                        "articulated inertia of joint {k} about its axis is {d:e}: the chain beyond it has no mass"
                    )),
                });
            }
            let d_inv = 1.0 / d;
            let u = tau[c] - (s.w.dot(&b.pa_n) + s.v.dot(&b.pa_f));
            b.u_n = u_n;
            b.u_f = u_f;
            b.d_inv = d_inv;
            b.u = u;
            if c > 0 {
                // The parent receives I^a = I^A − U Uᵀ / D and
                // p^a = p^A + I^a c + U u / D = p^A + I^A c + U (u − Uᵀ c) / D.
                let coeff = (u - (u_n.dot(&b.c_w) + u_f.dot(&b.c_v))) * d_inv;
                let parent = &mut head[c];
                parent.pa_n += b.pa_n + ic_n + u_n * coeff;
                parent.pa_f += b.pa_f + ic_f + u_f * coeff;
                parent.a.add_reduced(&b.a, &u_n, d_inv);
                parent.c.add_reduced(&b.c, &u_f, d_inv);
                parent.b += b.b - (u_n * d_inv) * u_f.transpose();
            }
        }
        // Pass 3 (outward): accelerations, gravity as the base's upward acceleration.
        let acc = &mut ws.acc[..=n];
        let (mut aw, mut av) = (Vec3::zeros(), -robot.gravity());
        acc[0] = Motion { w: aw, v: av };
        for c in 0..n {
            let k = c + 1;
            let b = &bodies[k];
            aw += b.c_w;
            av += b.c_v;
            let qdd_k = (b.u - (aw.dot(&b.u_n) + av.dot(&b.u_f))) * b.d_inv;
            qdd[c] = qdd_k;
            let s = &motion[c];
            aw += s.w * qdd_k;
            av += s.v * qdd_k;
            acc[k] = Motion { w: aw, v: av };
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lwa4_kin::{LWA4_Q0, forward_dynamics, forward_kinematics};

    /// SplitMix64, for reproducible states without a dependency.
    fn rng(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// ABA and CRBA + Cholesky give the same q̈ (both solve eq. 5.8), for the built-in arm
    /// and a URDF robot with offset inertias, at random states.
    #[test]
    fn aba_matches_the_mass_matrix_solution() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut robots = vec![Robot::lwa4()];
        // The repository's URDF of the same arm, and the public LWA4D description (test data
        // next to the repository), whose inertias sit off the link frames.
        robots.push(Robot::from_urdf_file(root.join("models/lwa4.urdf"), &Default::default()).unwrap());
        if let Ok(r) = Robot::from_urdf_file(root.join("../shared/models/lwa4d/lwa4d.urdf"), &Default::default()) {
            robots.push(r);
        }
        // A heavier, lopsided variant: scaled masses.
        robots.push(Robot::lwa4().with_scaled_masses(3.7).unwrap());
        let mut seed = 7u64;
        for robot in &robots {
            let n = robot.dof();
            let mut aba = Aba::new(robot).unwrap();
            let mut ws = Workspace::new(robot);
            let mut ws2 = Workspace::new(robot);
            for trial in 0..200 {
                let q: Vec<f64> =
                    (0..n).map(|i| if trial == 0 { LWA4_Q0[i % 7] } else { 3.0 * rng(&mut seed) }).collect();
                let qd: Vec<f64> = (0..n).map(|_| 2.0 * rng(&mut seed)).collect();
                let tau: Vec<f64> = (0..n).map(|_| 20.0 * rng(&mut seed)).collect();
                forward_kinematics(robot, &mut ws, &q).unwrap();
                let mut qdd = vec![0.0; n];
                aba.forward_dynamics(robot, &mut ws, &qd, &tau, &mut qdd).unwrap();
                let reference = forward_dynamics(robot, &mut ws2, &q, &qd, &tau).unwrap();
                let scale = 1.0 + reference.amax();
                for i in 0..n {
                    assert!(
                        (qdd[i] - reference[i]).abs() < 1e-10 * scale,
                        "{} trial {trial} joint {i}: {} vs {}",
                        robot.name(),
                        qdd[i],
                        reference[i]
                    );
                }
            }
        }
    }

    /// `R I_c Rᵀ` from the eigen-decomposition equals the product of matrices, for a sphere
    /// (no term), a cylinder (one) and a general inertia (two), at random rotations.
    #[test]
    fn rotated_inertia_matches_the_matrix_product() {
        let mut seed = 11u64;
        let general = Mat3::new(0.31, 0.02, -0.05, 0.02, 0.27, 0.04, -0.05, 0.04, 0.12);
        let d = Vec3::new(0.3, -0.5, 0.8).normalize();
        let cylinder = Mat3::identity() * 0.2 + d * d.transpose() * -0.15;
        for (i, terms) in [(Mat3::identity() * 0.07, 0), (cylinder, 1), (general, 2)] {
            let ri = RotInertia::new(&i);
            assert_eq!(ri.len, terms, "{i}");
            for _ in 0..50 {
                let axis = Vec3::new(rng(&mut seed), rng(&mut seed), rng(&mut seed));
                let r = *nalgebra::Rotation3::new(axis * 3.0).matrix();
                let want = r * i * r.transpose();
                let got = ri.rotated(&r);
                let full = Mat3::new(got.xx, got.xy, got.xz, got.xy, got.yy, got.yz, got.xz, got.yz, got.zz);
                assert!((full - want).amax() < 1e-15, "{full} vs {want}");
            }
        }
    }
}
