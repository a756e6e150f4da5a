//! Dynamics benchmarks of the built-in 7-DOF LWA4 (`Robot::lwa4()`), one call each, at a
//! fixed pseudo-random state (seeded, inside the joint limits).
//!
//! Run: `cargo bench --bench dynamics -- --warm-up-time 1 --measurement-time 3`
//!
//! RESULTS-PLACEHOLDER

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use lwa4_kin::{Robot, Workspace};

/// SplitMix64: a fixed, dependency-free state generator.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A vector of `n` values in `[-scale, scale]`.
    fn vec(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| scale * (2.0 * self.next() - 1.0)).collect()
    }
}

fn dynamics(c: &mut Criterion) {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let mut rng = SplitMix(2);
    let q = rng.vec(7, 2.0);
    let qd = rng.vec(7, 0.4);
    let qdd = rng.vec(7, 2.0);
    let tau = rng.vec(7, 10.0);

    c.bench_function("rnea", |b| {
        b.iter(|| {
            lwa4_kin::rnea(&robot, &mut ws, black_box(&q), black_box(&qd), black_box(&qdd)).unwrap();
        })
    });
    c.bench_function("gravity", |b| {
        b.iter(|| {
            lwa4_kin::gravity(&robot, &mut ws, black_box(&q)).unwrap();
        })
    });
    c.bench_function("gravity_dot", |b| {
        b.iter(|| {
            lwa4_kin::gravity_dot(&robot, &mut ws, black_box(&q), black_box(&qd)).unwrap();
        })
    });
    c.bench_function("bias", |b| {
        b.iter(|| {
            lwa4_kin::bias(&robot, &mut ws, black_box(&q), black_box(&qd)).unwrap();
        })
    });
    c.bench_function("crba", |b| {
        b.iter(|| {
            lwa4_kin::crba(&robot, &mut ws, black_box(&q)).unwrap();
        })
    });
    c.bench_function("forward_dynamics", |b| {
        b.iter(|| {
            lwa4_kin::forward_dynamics(&robot, &mut ws, black_box(&q), black_box(&qd), black_box(&tau)).unwrap();
        })
    });
    c.bench_function("kinetic_energy", |b| {
        b.iter(|| lwa4_kin::kinetic_energy(&robot, &mut ws, black_box(&q), black_box(&qd)).unwrap())
    });
    c.bench_function("potential_energy", |b| {
        b.iter(|| lwa4_kin::potential_energy(&robot, &mut ws, black_box(&q)).unwrap())
    });
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
