//! Shared helpers of the lwa4-ctrl tests: a deterministic RNG and central differences.
#![allow(dead_code)]

use lwa4_kin::math::Vec3;
use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;

/// Step of the central differences (Pinocchio's unittests use 1e-8 for first
/// derivatives; 1e-6 balances truncation and rounding for the second-order-in-h error of
/// a central difference of smooth functions).
pub const H: f64 = 1e-6;

/// xorshift64*: deterministic, seedable, no dependency.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
    pub fn vec3(&mut self, lo: f64, hi: f64) -> Vec3 {
        Vec3::new(self.uniform(lo, hi), self.uniform(lo, hi), self.uniform(lo, hi))
    }
    /// A configuration away from q = 0 (each |q_i| ≥ 0.2), within ±2 rad.
    pub fn config(&mut self, n: usize) -> Vec<f64> {
        (0..n)
            .map(|_| {
                let x = self.uniform(0.2, 2.0);
                if self.next_u64() & 1 == 0 { x } else { -x }
            })
            .collect()
    }
}

/// The start of most tests: the LWA4, a workspace for it and an RNG seeded `seed`.
pub fn lwa4_setup(seed: u64) -> (Robot, Workspace, Rng) {
    let robot = Robot::lwa4();
    let ws = Workspace::new(&robot);
    (robot, ws, Rng::new(seed))
}

pub fn axpy(q: &[f64], s: f64, d: &[f64]) -> Vec<f64> {
    q.iter().zip(d).map(|(a, b)| a + s * b).collect()
}

/// Relative-or-absolute closeness `|a − b| ≤ tol · max(1, |b|)` elementwise, with a message.
pub fn assert_close_vec(a: &DVector<f64>, b: &DVector<f64>, tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.amax().max(1.0);
    let err = (a - b).amax();
    assert!(err <= tol * scale, "{what}: max error {err:e} > {tol:e} · {scale:e}\n a = {a:?}\n b = {b:?}");
}

pub fn assert_close3(a: &Vec3, b: &Vec3, tol: f64, what: &str) {
    let scale = b.amax().max(1.0);
    let err = (a - b).amax();
    assert!(err <= tol * scale, "{what}: max error {err:e} > {tol:e}\n a = {a:?}\n b = {b:?}");
}
