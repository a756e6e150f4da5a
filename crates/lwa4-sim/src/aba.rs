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
//! The plant uses this by default; [`ForwardDynamics::Crba`] selects `lwa4-kin`'s
//! `M⁻¹(τ − C q̇ − G)` by CRBA and Cholesky instead, and the tests check that the two agree.

use lwa4_kin::math::{Mat3, Vec3};
use lwa4_kin::spatial::{Force, Motion};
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

/// A symmetric 6×6 articulated inertia as 3×3 blocks `[[a, b], [bᵀ, c]]`.
#[derive(Debug, Clone, Copy, Default)]
struct Articulated {
    a: Mat3,
    b: Mat3,
    c: Mat3,
}

impl Articulated {
    #[inline]
    fn apply(&self, m: &Motion) -> Force {
        Force { n: self.a * m.w + self.b * m.v, f: self.b.tr_mul(&m.w) + self.c * m.v }
    }
}

/// Per-link constants and the three passes' scratch, allocated once.
#[derive(Debug, Clone)]
pub struct Aba {
    /// Mass of each link, kg.
    mass: Vec<f64>,
    /// Centre of mass in the body frame `B_k`, m.
    com: Vec<Vec3>,
    /// Rotational inertia about the centre of mass, body-frame axes, kg·m².
    inertia: Vec<Mat3>,
    ia: Vec<Articulated>,
    pa: Vec<Force>,
    c: Vec<Motion>,
    u_vec: Vec<Force>,
    d: Vec<f64>,
    u: Vec<f64>,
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
            inertia.push(body.inertia);
        }
        Ok(Aba {
            mass,
            com,
            inertia,
            ia: vec![Articulated::default(); n + 1],
            pa: vec![Force::ZERO; n + 1],
            c: vec![Motion::ZERO; n + 1],
            u_vec: vec![Force::ZERO; n + 1],
            d: vec![0.0; n + 1],
            u: vec![0.0; n + 1],
        })
    }

    /// `q̈` of eq. 5.8 (without friction and disturbance: pass `τ − F − ξ_d` as `tau`) from
    /// the position stage of `ws` (forward kinematics at `q`), into `qdd`. Fills `ws.vel`
    /// and `ws.acc` (body velocities and accelerations). Fails if an articulated inertia
    /// is not positive along its joint axis (a massless distal chain).
    pub fn forward_dynamics(
        &mut self,
        robot: &Robot,
        ws: &mut Workspace,
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<()> {
        let n = robot.dof();
        // Pass 1 (outward): velocities, velocity products, rigid inertias and bias forces.
        ws.vel[0] = Motion::ZERO;
        for k in 1..=n {
            let c = k - 1;
            let sqd = ws.motion[c].scaled(qd[c]);
            let v = ws.vel[k - 1].add(&sqd);
            ws.vel[k] = v;
            // c_k = v_k × S_k q̇_k
            self.c[k] = v.cross_motion(&sqd);
            // I_k about the world origin: I_O = R I_c Rᵀ + m(|x|² 1 − x xᵀ), h = m x.
            let r = &ws.rot[k];
            let x = ws.pos[k] + r * self.com[c];
            let m = self.mass[c];
            let ic = r * self.inertia[c] * r.transpose();
            let io = ic + (Mat3::from_diagonal_element(x.norm_squared()) - x * x.transpose()) * m;
            let h = x * m;
            let body = Articulated { a: io, b: h.cross_matrix(), c: Mat3::from_diagonal_element(m) };
            // p_k = v_k ×* I_k v_k
            let iv = body.apply(&v);
            self.pa[k] = v.cross_force(&iv);
            self.ia[k] = body;
        }
        // Pass 2 (inward): articulated inertias and bias forces.
        for k in (1..=n).rev() {
            let c = k - 1;
            let s = ws.motion[c];
            let ia = self.ia[k];
            let uv = ia.apply(&s);
            let d = s.dot(&uv);
            if d.is_nan() || d <= 0.0 || d.is_infinite() {
                return Err(SimError::Dynamics {
                    t: f64::NAN,
                    source: lwa4_kin::KinError::Singular(format!(
                        "articulated inertia of joint {k} about its axis is {d:e}: the chain beyond it has no mass"
                    )),
                });
            }
            let u = tau[c] - s.dot(&self.pa[k]);
            self.u_vec[k] = uv;
            self.d[k] = d;
            self.u[k] = u;
            if k > 1 {
                // I^a = I^A − U Uᵀ / D
                let inv_d = 1.0 / d;
                let ia_red = Articulated {
                    a: ia.a - uv.n * uv.n.transpose() * inv_d,
                    b: ia.b - uv.n * uv.f.transpose() * inv_d,
                    c: ia.c - uv.f * uv.f.transpose() * inv_d,
                };
                // p^a = p^A + I^a c + U u / D
                let ic = ia_red.apply(&self.c[k]);
                let s_u = u * inv_d;
                let pa = Force { n: self.pa[k].n + ic.n + uv.n * s_u, f: self.pa[k].f + ic.f + uv.f * s_u };
                let parent = &mut self.ia[k - 1];
                parent.a += ia_red.a;
                parent.b += ia_red.b;
                parent.c += ia_red.c;
                self.pa[k - 1].add_assign(&pa);
            }
        }
        // Pass 3 (outward): accelerations, gravity as the base's upward acceleration.
        ws.acc[0] = Motion { w: Vec3::zeros(), v: -robot.gravity() };
        for k in 1..=n {
            let c = k - 1;
            let a_prime = ws.acc[k - 1].add(&self.c[k]);
            let uv = &self.u_vec[k];
            let qdd_k = (self.u[k] - (a_prime.w.dot(&uv.n) + a_prime.v.dot(&uv.f))) / self.d[k];
            qdd[c] = qdd_k;
            ws.acc[k] = a_prime.add(&ws.motion[c].scaled(qdd_k));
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
}
