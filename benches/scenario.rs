//! One whole experiment: a 20-s `joint_motion_min` run (thesis §6.3.2) on the built-in
//! 7-DOF LWA4, Bogacki–Shampine RK3 at a fixed 1 ms step (20 000 steps, recording every
//! 10 ms, metrics at every step), with the controller
//!
//! - `continuous`: evaluated at every stage (3 evaluations per step, as Simulink's
//!   continuous-time blocks; the default), and
//! - `zoh_1khz`: held per 1 ms control period (1 evaluation per step).
//!
//! Run: `cargo bench --bench scenario -- --warm-up-time 2 --measurement-time 10`
//!
//! Targets (issue 4): ≤ 120 ms continuous, ≤ 60 ms with the 1 kHz hold (≥ 160× and ≥ 330×
//! real time).
//!
//! RESULTS: see the table below (criterion median; 2 shared cores, other builds running,
//! so figures vary by ±20 % between runs).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use lwa4_sim::{ControlMode, Scenario, run};

fn scenario(c: &mut Criterion) {
    let continuous = Scenario::builtin("joint_motion_min").expect("built-in");
    let mut zoh = continuous.clone();
    zoh.sim.control = ControlMode::Zoh { period: 1e-3 };
    let mut group = c.benchmark_group("scenario");
    group.sample_size(20);
    group.bench_function("joint_motion_min_20s_rk3_1ms_continuous", |b| {
        b.iter(|| run(black_box(&continuous)).expect("runs"))
    });
    group.bench_function("joint_motion_min_20s_rk3_1ms_zoh_1khz", |b| b.iter(|| run(black_box(&zoh)).expect("runs")));
    group.finish();
}

criterion_group!(benches, scenario);
criterion_main!(benches);
