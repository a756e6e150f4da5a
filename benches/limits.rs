//! One control step with hard limits enforced (`Controller::step` with
//! `Controller::set_limits`: the box on q̈ (B1–B3), the torque rows (B4) and saturation in
//! the null space, docs/design.md §13) on the built-in 7-DOF LWA4, singularity avoidance,
//! full `N_c`, exact J⁺:
//!
//! - `unlimited`: the same step without limits (the reference);
//! - `none_saturated`: LWA4D limits, at the path's start (the command inside every bound:
//!   the box and torque rows are formed and checked, q̈ is returned unchanged);
//! - `three_saturated`: LWA4D limits, a state where SNS saturates three joints (box rows);
//! - `torque_active`: a derated arm (efforts 20, 25, 6, 8, 2, 1, 0.5 N·m), a state where SNS
//!   saturates at least one torque row (`C = [I; M]`, Gram–Schmidt over general rows).
//!
//! The saturated states are the first of a seeded search (SplitMix, set-up only) whose
//! report matches; the case names say what the state does, and set-up panics otherwise.
//!
//! Run: `cargo bench --bench limits -- --warm-up-time 1 --measurement-time 3`
//! (`LWA4_BENCH_CLOCK=thread` to measure thread CPU time instead of wall time.)
//!
//! Targets (issue 12): ≤ 4 µs none / three saturated; ≤ 10 µs with torque limits active.
//! Published per-step figures of QP-based whole-body controllers, for scale: TSID
//! (Pinocchio + eiquadprog, one HQP per control step) 50–400 µs depending on robot and
//! tasks; OpenSoT ≈ 10 µs per QP solve for a 7-DOF arm (qpOASES, warm-started). Both solve a
//! general QP; SNS is a finite sequence of dense projections (no solver).
//!
//! Measured (criterion median, `LWA4_BENCH_CLOCK=thread`, `--warm-up-time 1
//! --measurement-time 3`, 2026-12-21, the 2-core machine heavily loaded: load average 9.6,
//! a cargo build running beside it):
//!
//! | case | SNS report | µs | target |
//! |---|---|---|---|
//! | unlimited | — | 1.82 | — |
//! | none_saturated | unconstrained | 1.96 | ≤ 4 |
//! | three_saturated | s = 0.087, 3 joints saturated | 8.08 | ≤ 4: **not met** |
//! | torque_active | s = 0.034, 2 joints + 1 torque row | 10.43 | ≤ 10: **not met** (by 4 %) |
//!
//! Both saturated states scale the task, so both SNS stages run in full (S1 up to its rank
//! limit, then S2), each iteration with a 3×3 eigen-decomposition and the policy's `Ω`; the
//! torque case adds two 7×7 products per iteration. Not yet optimised (e.g. starting S2 from
//! S1's saturated rows, or one eigen-decomposition per iteration instead of two).

mod common;

use std::hint::black_box;
use std::sync::Arc;

use common::SplitMix;
use criterion::Criterion;
use criterion::measurement::Measurement;
use lwa4_ctrl::{BiasModel, Controller, ControllerConfig, EnforcedLimits, ReferenceTrajectory, Singularity};
use lwa4_kin::{LWA4_Q0, Robot};

/// The derated efforts of `torque_active`, N·m.
const DERATED: [f64; 7] = [20.0, 25.0, 6.0, 8.0, 2.0, 1.0, 0.5];

fn controller(robot: &Robot, limits: Option<EnforcedLimits>) -> Controller {
    let traj = Arc::new(ReferenceTrajectory::from_robot(robot, &LWA4_Q0).unwrap());
    let cfg = ControllerConfig { model: BiasModel::Full, ..ControllerConfig::thesis(7) };
    let mut c = Controller::new(robot, traj, Some(Box::new(Singularity::new(50.0).unwrap())), cfg).unwrap();
    c.set_limits(limits).unwrap();
    c
}

/// The first seeded state `(t, q, q̇)` whose limited step's report satisfies `want`.
fn find(c: &mut Controller, seed: u64, want: impl Fn(&lwa4_ctrl::SnsReport) -> bool) -> (f64, Vec<f64>, Vec<f64>) {
    let mut rng = SplitMix(seed);
    let lim = c.limits().unwrap().limits.clone();
    for _ in 0..100_000 {
        let q: Vec<f64> = LWA4_Q0.iter().map(|q| q + 0.3 * (2.0 * rng.next() - 1.0)).collect();
        let qd: Vec<f64> = lim.iter().map(|l| 0.3 * l.velocity * (2.0 * rng.next() - 1.0)).collect();
        let t = 20.0 * rng.next();
        if c.step(t, &q, &qd).is_ok_and(|o| want(&o.limits)) {
            return (t, q, qd);
        }
    }
    panic!("no state found for the bench case");
}

fn limits<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let robot = Robot::lwa4();
    let mut free = controller(&robot, None);
    let mut none = controller(&robot, Some(EnforcedLimits::of(&robot)));
    let (q0, qd0) = (LWA4_Q0.to_vec(), vec![0.0; 7]);
    assert_eq!(none.step(0.0, &q0, &qd0).unwrap().limits, lwa4_ctrl::SnsReport::UNCONSTRAINED);
    let mut three = controller(&robot, Some(EnforcedLimits::of(&robot)));
    let s3 = find(&mut three, 3, |r| r.feasible && r.saturated == 3 && r.saturated_torques == 0);
    let mut derated = EnforcedLimits::of(&robot);
    for (l, e) in derated.limits.iter_mut().zip(DERATED) {
        l.effort = e;
    }
    let mut torque = controller(&robot, Some(derated));
    let st = find(&mut torque, 4, |r| r.feasible && r.saturated_torques > 0);
    println!("three_saturated: {:?}", three.step(s3.0, &s3.1, &s3.2).unwrap().limits);
    println!("torque_active: {:?}", torque.step(st.0, &st.1, &st.2).unwrap().limits);

    let mut group = c.benchmark_group("limited_step");
    group.bench_function("unlimited", |b| {
        b.iter(|| black_box(free.step(black_box(s3.0), black_box(&s3.1), black_box(&s3.2)).unwrap().tau[0]))
    });
    group.bench_function("none_saturated", |b| {
        b.iter(|| black_box(none.step(black_box(0.0), black_box(&q0), black_box(&qd0)).unwrap().tau[0]))
    });
    group.bench_function("three_saturated", |b| {
        b.iter(|| black_box(three.step(black_box(s3.0), black_box(&s3.1), black_box(&s3.2)).unwrap().tau[0]))
    });
    group.bench_function("torque_active", |b| {
        b.iter(|| black_box(torque.step(black_box(st.0), black_box(&st.1), black_box(&st.2)).unwrap().tau[0]))
    });
    group.finish();
}

fn main() {
    common::run(limits, limits);
}
