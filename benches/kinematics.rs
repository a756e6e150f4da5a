//! Kinematics benchmarks of the built-in 7-DOF LWA4 (`Robot::lwa4()`), one call each, at a
//! fixed pseudo-random state (seeded, inside the joint limits).
//!
//! Run: `cargo bench --bench kinematics -- --warm-up-time 1 --measurement-time 3`
//!
//! Machine and figures: see the table below (filled from a run; the better of two runs,
//! since other jobs shared the CPU).
//!
//! RESULTS-PLACEHOLDER

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use lwa4_kin::{Robot, Workspace};
use nalgebra::Vector3;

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

fn kinematics(c: &mut Criterion) {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let mut rng = SplitMix(2);
    let q = rng.vec(7, 2.0);
    let qd = rng.vec(7, 0.4);
    let u = Vector3::new(0.6, -0.48, 0.64);

    c.bench_function("forward_kinematics", |b| {
        b.iter(|| lwa4_kin::forward_kinematics(&robot, &mut ws, black_box(&q)).unwrap())
    });
    c.bench_function("tool_position", |b| b.iter(|| lwa4_kin::tool_position(&robot, &mut ws, black_box(&q)).unwrap()));
    c.bench_function("link_poses", |b| {
        b.iter(|| {
            lwa4_kin::link_poses(&robot, &mut ws, black_box(&q)).unwrap();
        })
    });
    c.bench_function("tool_jacobian", |b| {
        b.iter(|| {
            lwa4_kin::tool_jacobian(&robot, &mut ws, black_box(&q)).unwrap();
        })
    });
    c.bench_function("point_jacobian", |b| {
        let p = Vector3::new(0.01, 0.02, 0.03);
        b.iter(|| {
            lwa4_kin::point_jacobian(&robot, &mut ws, black_box(&q), 5, &p).unwrap();
        })
    });
    c.bench_function("tool_jacobian_dot", |b| {
        b.iter(|| {
            lwa4_kin::tool_jacobian_dot(&robot, &mut ws, black_box(&q), black_box(&qd)).unwrap();
        })
    });
    c.bench_function("tool_jdot_qd", |b| {
        b.iter(|| lwa4_kin::tool_jdot_qd(&robot, &mut ws, black_box(&q), black_box(&qd)).unwrap())
    });
    c.bench_function("manipulability", |b| {
        b.iter(|| lwa4_kin::manipulability(&robot, &mut ws, black_box(&q)).unwrap())
    });
    c.bench_function("manipulability_gradient", |b| {
        b.iter(|| {
            lwa4_kin::manipulability_gradient(&robot, &mut ws, black_box(&q)).unwrap();
        })
    });
    c.bench_function("manipulability_gradient_dot", |b| {
        b.iter(|| {
            lwa4_kin::manipulability_gradient_dot(&robot, &mut ws, black_box(&q), black_box(&qd)).unwrap();
        })
    });
    c.bench_function("det_jjt_gradient", |b| {
        b.iter(|| {
            lwa4_kin::det_jjt_gradient(&robot, &mut ws, black_box(&q)).unwrap();
        })
    });
    c.bench_function("det_jjt_gradient_dot", |b| {
        b.iter(|| {
            lwa4_kin::det_jjt_gradient_dot(&robot, &mut ws, black_box(&q), black_box(&qd)).unwrap();
        })
    });
    c.bench_function("compatibility_gradient", |b| {
        b.iter(|| {
            lwa4_kin::compatibility_gradient(&robot, &mut ws, black_box(&q), &u).unwrap();
        })
    });
    c.bench_function("compatibility_gradient_dot", |b| {
        b.iter(|| {
            lwa4_kin::compatibility_gradient_dot(&robot, &mut ws, black_box(&q), black_box(&qd), &u).unwrap();
        })
    });
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
