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
//! --measurement-time 3`), 2026-12-25 by h12s, main 4ccb1d6 ("before") and this SNS
//! ("after") run alternately in the same two minutes, twice each, on the 2-core machine
//! heavily loaded by other builds (load average 11–12.7); the range is over the two runs:
//!
//! | case | SNS report | before, µs | after, µs | target |
//! |---|---|---|---|---|
//! | unlimited | — | 1.42–1.57 | 1.40 | — |
//! | none_saturated | unconstrained | 1.59–1.69 | 1.65–1.70 | ≤ 4: met |
//! | three_saturated | s = 0.087, 3 joints saturated | 6.32–6.74 | 3.60–3.72 | ≤ 4: met |
//! | torque_active | s = 0.034, 2 joints + 1 torque row | 6.98–7.14 | 4.82–5.48 | ≤ 10: met |
//!
//! Instruction counts (callgrind, robust to load; the same states stepped 3000 times, per
//! step): unlimited 16.8 k; three_saturated 69.6 k before, 40.9 k after; torque_active
//! 72.2 k before, 58.1 k after (divisions, saved in the scale scan, count little here and
//! cost more time). On an idle machine main measured 1.36, 2.23, 6.02, 6.56 µs.
//!
//! Both saturated states scale the task, so both SNS stages run (S1 up to its rank limit,
//! then S2). What made the difference (sns.rs module docs, "Cost"; every shortcut bitwise the
//! plain computation's): `J P` updated by one rank-one term per saturated row, not re-formed;
//! joint rows projected by zeroing; `Ω` formed once per set of saturated rows and reused by
//! S2 while it saturates S1's rows; the rank test and `Ω` read off `det` and the 2×2 minors
//! of `(JP)(JP)ᵀ` (no eigenvalues) when those decide them; the torque products skipped when
//! a bound proves every torque row clear; divisions in the scale scan only where a quotient
//! can bind.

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
