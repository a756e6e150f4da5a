//! One control step (`Controller::step`: kinematics, J, J̇, pseudo-inverse, objective,
//! subtask, M, N_c) of the built-in 7-DOF LWA4, per objective, at a mid-trajectory state.
//!
//! The state is the arm at t = 10 s of the reference trajectory (on the half circle), from a
//! short closed-loop run with singularity avoidance done once at set-up; every objective
//! is stepped at that same (t, q, q̇). Thesis parameters (§6.3): gains 100, exact J⁺,
//! N_c = gravity; obstacle runs use the two obstacles of §6.3.5.
//!
//! Run: `cargo bench --bench control -- --warm-up-time 1 --measurement-time 3`
//!
//! Targets (issue 3): ≤ 3 µs for free motion, joint motion, singularity and impact;
//! ≤ 6 µs for obstacle avoidance with two spheres.
//!
//! Measured (criterion median, 2026-12-12, 2 cores of an AMD EPYC, machine otherwise idle;
//! under load, e.g. with builds running, the figures rise by 20–40 %):
//!
//! | objective | µs | target |
//! |---|---|---|
//! | free_motion | 0.90 | ≤ 3 |
//! | joint_motion | 0.95 | ≤ 3 |
//! | singularity | 1.27 | ≤ 3 |
//! | impact_max | 1.21 | ≤ 3 |
//! | impact_min | 1.21 | ≤ 3 |
//! | obstacles_thesis_2 (2 point obstacles, lines) | 1.53 | ≤ 6 |
//! | obstacles_soi_2 (2 spheres, capsules, SOI law) | 1.52 | ≤ 6 |
//! | joint_limits | 0.92 | — |
//! | potential_energy | 1.24 | — |

use std::hint::black_box;
use std::sync::Arc;

mod common;

use common::mid_trajectory_state;
use criterion::{Criterion, criterion_group, criterion_main};
use lwa4_ctrl::{
    Controller, ControllerConfig, EscapeLaw, ImpactForce, ImpactMode, JointLimits, JointMotion, Objective, Obstacles,
    PotentialEnergy, ReferenceTrajectory, Singularity, Sphere,
};
use lwa4_kin::{LWA4_Q0, Robot};
use nalgebra::Vector3;

fn control(c: &mut Criterion) {
    let robot = Robot::lwa4();
    let traj = Arc::new(ReferenceTrajectory::from_robot(&robot, &LWA4_Q0).unwrap());
    let t = 10.0;
    let (q, qd) = mid_trajectory_state(&robot, &traj, t);
    let two = || {
        vec![
            Sphere::fixed(Vector3::new(0.15, 0.15, 0.55), 0.0).unwrap(),
            Sphere::fixed(Vector3::new(-0.05, -0.15, 0.65), 0.0).unwrap(),
        ]
    };
    let cases: Vec<(&str, Option<Box<dyn Objective>>)> = vec![
        ("free_motion", None),
        ("joint_motion", Some(Box::new(JointMotion::new(50.0).unwrap()))),
        ("singularity", Some(Box::new(Singularity::new(50.0).unwrap()))),
        ("impact_max", Some(Box::new(ImpactForce::new(30.0, Vector3::x(), ImpactMode::Maximize).unwrap()))),
        ("impact_min", Some(Box::new(ImpactForce::new(100.0, Vector3::x(), ImpactMode::Minimize).unwrap()))),
        ("obstacles_thesis_2", Some(Box::new(Obstacles::new(two(), 0.0, 30.0, EscapeLaw::Thesis).unwrap()))),
        (
            "obstacles_soi_2",
            Some(Box::new(Obstacles::new(two(), 0.04, 30.0, EscapeLaw::Soi { influence: 0.5, safety: 0.02 }).unwrap())),
        ),
        ("joint_limits", Some(Box::new(JointLimits::new(1.0).unwrap()))),
        ("potential_energy", Some(Box::new(PotentialEnergy::new(1.0).unwrap()))),
    ];
    let mut group = c.benchmark_group("control_step");
    for (name, obj) in cases {
        let mut ctrl = Controller::new(&robot, traj.clone(), obj, ControllerConfig::thesis(7)).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                let out = ctrl.step(black_box(t), black_box(&q), black_box(&qd)).unwrap();
                black_box(out.tau[0])
            })
        });
    }
    group.finish();
}

criterion_group!(benches, control);
criterion_main!(benches);
