//! Forward dynamics by the articulated-body algorithm (ABA): `Robot`'s forward dynamics.
//!
//! Featherstone, *Rigid Body Dynamics Algorithms* (Springer, 2008), ch. 7, §7.3 (Table 7.1),
//! written in world ("base") coordinates about the world origin, as this crate's RNEA and
//! CRBA are ([`crate::spatial`]): every spatial quantity of every body is expressed in one
//! frame, so the passes need no coordinate transforms. It solves thesis eq. 5.8 (without
//! friction and disturbance) for `q̈` in O(n), without forming or factorising the mass
//! matrix — Pinocchio's `aba`, beside its `rnea` and `crba` as here:
//!
//! 1. **velocity pass** (outward, base to tip): `v_k = v_{k−1} + S_k q̇_k`, the
//!    velocity-product acceleration `c_k = v_k × S_k q̇_k`, the articulated inertia
//!    `I^A_k = I_k` and bias force `p^A_k = v_k ×* I_k v_k`;
//! 2. **articulated pass** (inward, tip to base): `U_k = I^A_k S_k`, `D_k = S_kᵀ U_k`,
//!    `u_k = τ_k − S_kᵀ p^A_k`, and the parent receives
//!    `I^A_{k−1} += I^A_k − U_k U_kᵀ / D_k` and
//!    `p^A_{k−1} += p^A_k + (I^A_k − U_k U_kᵀ/D_k) c_k + U_k u_k / D_k`;
//! 3. **acceleration pass** (outward): with gravity as a base acceleration `a_0 = (0, −g)`,
//!    `a'_k = a_{k−1} + c_k`, `q̈_k = (u_k − U_kᵀ a'_k) / D_k`, `a_k = a'_k + S_k q̈_k`.
//!
//! ```
//! use lwa4_kin::{Robot, Workspace, LWA4_Q0};
//! let robot = Robot::lwa4();
//! let mut ws = Workspace::new(&robot);
//! // Holding torques G(q0) leave the arm at rest: q̈ = 0.
//! let g = lwa4_kin::gravity(&robot, &mut ws, &LWA4_Q0)?.clone();
//! let qdd = lwa4_kin::forward_dynamics(&robot, &mut ws, &LWA4_Q0, &[0.0; 7], g.as_slice())?;
//! assert!(qdd.amax() < 1e-12);
//! // The mass-matrix route gives the same accelerations.
//! let tau = [1.0, 12.0, -0.5, 5.0, 0.2, -0.3, 0.1];
//! let a = lwa4_kin::forward_dynamics(&robot, &mut ws, &LWA4_Q0, &[0.3; 7], &tau)?.clone();
//! let b = lwa4_kin::forward_dynamics_crba(&robot, &mut ws, &LWA4_Q0, &[0.3; 7], &tau)?;
//! assert!((a - b).amax() < 1e-10);
//! # Ok::<(), lwa4_kin::KinError>(())
//! ```
//!
//! An articulated inertia is a symmetric 6×6 matrix, kept as its 3×3 blocks
//! `[[A, B], [Bᵀ, C]]` acting on `(ω, v)`: `n = A ω + B v`, `f = Bᵀ ω + C v`. A rigid body
//! (mass `m`, first moment `h`, rotational inertia `I_O` about the origin) is
//! `A = I_O`, `B = [h]×`, `C = m 1` ([`crate::spatial::SpatialInertia::apply`]).
//!
//! # Cost
//!
//! The passes reuse the position stage (world rotations, origins and motion subspaces
//! `S_k = (z_k, o_k × z_k)` from forward kinematics) and per-link constants the [`Robot`]
//! derives once from its inertias. What is left is arithmetic on 3-vectors, about 520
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
//! On the built-in arm the passes take ≈ 0.43 µs (`benches/scenario.rs`, `plant`), forward
//! kinematics before them ≈ 0.22 µs. [`crate::forward_dynamics_crba`] solves the same
//! equation as `M⁻¹(τ − C q̇ − G)` by RNEA, CRBA and a Cholesky solve (O(n³), and it leaves
//! `M` in the workspace); the tests check that the two agree.

use nalgebra::DVector;

use crate::dynamics::forward_dynamics_inputs;
use crate::error::{KinError, Result, check_len, check_result};
use crate::math::{Mat3, Vec3};
use crate::robot::Robot;
use crate::spatial::Motion;
use crate::workspace::Workspace;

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

    /// `self += o − s u uᵀ` (the rank-one reduction of the articulated pass, added to the
    /// parent).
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
pub(crate) struct RotInertia {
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

/// The constants of one link the passes read, derived once from its inertia (kept in the
/// [`Robot`], refreshed whenever an inertia changes): mass, centre of mass in the body frame
/// `B_k`, and the rotational inertia about it (body-frame axes) as a [`RotInertia`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AbaLink {
    mass: f64,
    com: Vec3,
    inertia: RotInertia,
}

impl AbaLink {
    /// From a link's inertia in its body frame.
    pub(crate) fn new(body: &crate::inertia::Inertia) -> AbaLink {
        AbaLink { mass: body.mass, com: body.com, inertia: RotInertia::new(&body.inertia) }
    }
}

/// One body's scratch of the three passes, kept together (`n + 1` of them in the
/// [`Workspace`], index 0 the base).
///
/// Its articulated inertia `I^A_k` (the rigid body's, then its subtree's) is a symmetric
/// 6×6 matrix kept as 3×3 blocks `[[a, b], [bᵀ, c]]` (`a`, `c` symmetric) acting on
/// `(ω, v)`: `n = a ω + b v`, `f = bᵀ ω + c v`.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct AbaBody {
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

impl AbaBody {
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

/// Pass 1 (outward): body velocities into `ws.vel`; each body's velocity product, rigid
/// inertia about the world origin and bias force into its scratch.
fn velocity_pass(robot: &Robot, ws: &mut Workspace, qd: &[f64]) {
    let n = robot.dof();
    let qd = &qd[..n];
    let links = &robot.aba[..n];
    let bodies = &mut ws.aba[..=n];
    let (rot, pos, motion) = (&ws.rot[..=n], &ws.pos[..=n], &ws.motion[..n]);
    let vel = &mut ws.vel[..=n];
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
        let link = &links[c];
        let m = link.mass;
        let x = pos[k] + r * link.com;
        let h = x * m;
        let mut a = link.inertia.rotated(r);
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
}

/// Pass 2 (inward): articulated inertias and bias forces, each body's `U`, `1/D` and `u`.
/// Fails if an articulated inertia is not positive along its joint axis.
fn articulated_pass(robot: &Robot, ws: &mut Workspace, tau: &[f64]) -> Result<()> {
    let n = robot.dof();
    let tau = &tau[..n];
    let bodies = &mut ws.aba[..=n];
    let motion = &ws.motion[..n];
    for c in (0..n).rev() {
        let k = c + 1;
        let s = &motion[c];
        let (head, tail) = bodies.split_at_mut(k);
        let b = &mut tail[0];
        let [u_n, u_f, ic_n, ic_f] = b.apply_two(&s.w, &s.v, &b.c_w, &b.c_v);
        let d = s.w.dot(&u_n) + s.v.dot(&u_f);
        if !(d > 0.0 && d < f64::INFINITY) {
            // For a chain D_k > 0 at every joint exactly when M(q) is positive definite.
            return Err(KinError::Singular(format!(
                "mass matrix is not positive definite: the articulated inertia of joint {k} about its axis is \
                 {d:e} (does the chain beyond it have no mass?)"
            )));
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
    Ok(())
}

/// Pass 3 (outward): joint accelerations into `ws.qdd`, body accelerations into `ws.acc`,
/// gravity as the base's upward acceleration.
fn acceleration_pass(robot: &Robot, ws: &mut Workspace) {
    let n = robot.dof();
    let bodies = &ws.aba[..=n];
    let motion = &ws.motion[..n];
    let qdd = &mut ws.qdd.as_mut_slice()[..n];
    let acc = &mut ws.acc[..=n];
    let (mut aw, mut av) = (Vec3::zeros(), -robot.gravity);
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
}

/// The articulated-body algorithm over the position stage in `ws` (forward kinematics at
/// `q`): its three passes, `q̈` into `ws.qdd`, body velocities and accelerations into
/// `ws.vel` and `ws.acc`.
///
/// Checks sizes (the workspace is `robot`'s, `qd` and `tau` have n entries) but, unlike
/// [`forward_dynamics_from_state`], not finiteness: non-finite velocities or torques give
/// non-finite accelerations, as IEEE arithmetic does, for a caller that detects divergence
/// on its own state (the simulator's plant). Fails only on sizes and where
/// [`forward_dynamics_from_state`] reports a singular mass matrix.
pub fn aba_from_state<'w>(robot: &Robot, ws: &'w mut Workspace, qd: &[f64], tau: &[f64]) -> Result<&'w DVector<f64>> {
    ws.check(robot)?;
    check_len("qd", qd, robot.dof())?;
    check_len("tau", tau, robot.dof())?;
    aba_passes(robot, ws, qd, tau)
}

/// The three passes, after the checks.
fn aba_passes<'w>(robot: &Robot, ws: &'w mut Workspace, qd: &[f64], tau: &[f64]) -> Result<&'w DVector<f64>> {
    velocity_pass(robot, ws, qd);
    articulated_pass(robot, ws, tau)?;
    acceleration_pass(robot, ws);
    Ok(&ws.qdd)
}

/// Forward dynamics from the position stage in `ws` (forward kinematics at `q`): the joint
/// accelerations `q̈` under torques `tau` at velocities `qd`, into `ws.qdd`, by the
/// articulated-body algorithm (thesis eq. 5.8 without friction and disturbance: pass
/// `τ − F − ξ_d` as `tau` for those). Also fills `ws.vel` and `ws.acc` (body velocities and
/// accelerations). Checks the workspace and `qd`, `tau` (lengths, finite), unlike the other
/// staged functions.
///
/// Fails with [`KinError::Singular`] if the mass matrix is not positive definite (an
/// articulated inertia is not positive along its joint axis: a massless distal chain).
// Deliberate repetition: one signature with the CRBA form (dynamics.rs); the checks are shared.
pub fn forward_dynamics_from_state<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    forward_dynamics_inputs(robot, ws, None, qd, tau)?;
    aba_passes(robot, ws, qd, tau)
}

/// Forward dynamics: joint accelerations `q̈` under torques `tau` at `(q, qd)` (thesis eq. 5.8
/// without friction and disturbance), by the articulated-body algorithm. Result in
/// `ws.qdd`; see [`forward_dynamics_from_state`].
// Deliberate repetition: the signature of `forward_dynamics_crba`, so the two are interchangeable.
pub fn forward_dynamics<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    forward_dynamics_inputs(robot, ws, Some(q), qd, tau)?;
    aba_passes(robot, ws, qd, tau)?;
    check_result("forward_dynamics", ws.qdd.as_slice())?;
    Ok(&ws.qdd)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `R I_c Rᵀ` from the eigen-decomposition equals the product of matrices, for a sphere
    /// (no term), a cylinder (one) and a general inertia (two), at 50 rotations spread over
    /// axes and angles. (A unit test: `RotInertia` is private; the algorithm's tests are in
    /// `tests/aba.rs`.)
    #[test]
    fn rotated_inertia_matches_the_matrix_product() {
        let general = Mat3::new(0.31, 0.02, -0.05, 0.02, 0.27, 0.04, -0.05, 0.04, 0.12);
        let d = Vec3::new(0.3, -0.5, 0.8).normalize();
        let cylinder = Mat3::identity() * 0.2 + d * d.transpose() * -0.15;
        for (i, terms) in [(Mat3::identity() * 0.07, 0), (cylinder, 1), (general, 2)] {
            let ri = RotInertia::new(&i);
            assert_eq!(ri.len, terms, "{i}");
            for k in 0..50 {
                // Rotation vectors of length up to 3√3 rad along 50 different axes.
                let t = k as f64;
                let axis = Vec3::new((0.7 * t).sin(), (1.3 * t + 0.5).cos(), (0.4 * t + 1.0).sin());
                let r = *nalgebra::Rotation3::new(axis * 3.0).matrix();
                let want = r * i * r.transpose();
                let got = ri.rotated(&r);
                let full = Mat3::new(got.xx, got.xy, got.xz, got.xy, got.yy, got.yz, got.xz, got.yz, got.zz);
                assert!((full - want).amax() < 1e-15, "{full} vs {want}");
            }
        }
    }
}
