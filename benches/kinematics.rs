//! Kinematics benchmarks of the built-in 7-DOF LWA4 (`Robot::lwa4()`), one call each, at a
//! fixed pseudo-random state (seeded, inside the joint limits).
//!
//! Run: `cargo bench --bench kinematics -- --warm-up-time 1 --measurement-time 3`
//! (`LWA4_BENCH_CLOCK=thread` to measure thread CPU time instead of wall time.)
//!
//! Machine: 2 vCPUs of an "AMD EPYC" VM at 2.6 GHz, 23 GB, Linux; rustc 1.95.0, bench
//! profile (opt-level 3, thin LTO, codegen-units 1), no target-cpu flags (SSE2 only).
//! Other jobs were compiling on both cores throughout (load average 2–5), so wall times
//! varied by up to 1.8× between runs; the figures are medians, the best of four wall-clock
//! runs and of two thread-CPU-time runs (`LWA4_BENCH_CLOCK=thread`, see `common/mod.rs`).
//!
//! | call (7-DOF LWA4) | wall | thread CPU | target |
//! |---|---|---|---|
//! | forward_kinematics | 233 ns | 250 ns | |
//! | tool_position | 234 ns | 270 ns | |
//! | link_poses (8 frames as Iso3) | 465 ns | 497 ns | |
//! | tool_jacobian | 257 ns | 270 ns | ≤ 300 ns |
//! | point_jacobian | 279 ns | 315 ns | |
//! | tool_jacobian_dot | 351 ns | 328 ns | |
//! | tool_jdot_qd | 361 ns | 312 ns | |
//! | manipulability | 331 ns | 284 ns | |
//! | manipulability_gradient | 495 ns | 532 ns | ≤ 1.5 µs |
//! | manipulability_gradient_dot | 1.37 µs | 1.12 µs | |
//! | det_jjt_gradient | 444 ns | 490 ns | |
//! | det_jjt_gradient_dot | 1.20 µs | 1.05 µs | |
//! | compatibility_gradient | 493 ns | 490 ns | |
//! | compatibility_gradient_dot | 1.05 µs | 1.03 µs | |
//!
//! Every call includes forward kinematics (seven `sin_cos`, about 75 ns of it) and the
//! argument checks. Before the FK/`link_poses` work of this issue: forward_kinematics
//! 287 ns, link_poses 12.7 µs, tool_jacobian 336 ns (first run, similar load).
//!
//! Issue 15 (ahead of Pinocchio), side by side: the loop of `benches/side_by_side.rs`
//! (Pinocchio's timing loop, call for call: 1000 states, best of 7 sweeps of 200 each; for
//! these figures built against `lwa4-kin` alone with the bench profile's settings, the
//! whole bench build being too slow on the loaded VM that day) against
//! Pinocchio 4.1's C++ (the `pin` wheel's headers, `-O3 -march=native`, its clock switched
//! to the thread's CPU time), interleaved Pinocchio, lwa4, lwa4 before, twice, 2026-12-15
//! 14:53–15:01 UTC, thread CPU time (`LWA4_BENCH_CLOCK=thread`): the VM's other jobs held
//! the load average at 15–20 throughout, so wall times were 3× inflated and useless. Medians
//! of the two rounds, ns:
//!
//! | call | LWA4 before | LWA4 now | Pinocchio | ratio | Panda before | Panda now | Pinocchio | ratio |
//! |---|---|---|---|---|---|---|---|---|
//! | forward_kinematics | 190 | 126 | 222 | **0.57** | 192 | 126 | 195 | 0.65 |
//! | tool_jacobian | 206 | 136 | 364 | **0.37** | 209 | 139 | 346 | **0.40** |
//!
//! (Panda: `models/panda/panda.urdf` to `panda_hand_tcp` for lwa4, the same chain without
//! the fingers, `benches/models/panda_arm.urdf`, for Pinocchio, whose joints there are all
//! its specialised `JointModelRZ`.) Where forward kinematics spends its instructions
//! (callgrind, per call on the LWA4, load-independent): before, 2 700 — the seven
//! `sin_cos` (glibc's `sincos`) 770, the nalgebra products of the chain 1 850 (the
//! Rodrigues matrix, `R_{k−1}` times it, the placement offset and the axis, with their
//! bounds checks; `R_{k−1}` spilled around every `sin_cos` call, which clobbers all vector
//! registers), argument checks and the call < 100. Now 2 000: `sin_cos` the same 770 (now
//! taken ahead of the chain, eight joints at a time), the chain 1 170 (`R_{k−1}` three AVX
//! columns held in registers, the five products with it in one pass; SSE2 where the CPU has
//! no AVX). The results are bitwise those of before (`fk::tests`,
//! `kernel_equals_the_matrix_form_bit_for_bit`), so every thesis figure stays as it was;
//! the Panda's 0.65 is the part left: glibc's `sincos` is a third of our call and the same
//! in both, and a vectorised sine would change the last bits of every result.
//!
//! Issue 15, second round (2026-12-21): the sines and cosines are now ours,
//! `lwa4_kin::trig` (Cody–Waite reduction, fdlibm's kernels, four angles per AVX vector,
//! no fused multiply-add, so the AVX and portable builds give the same bits on every
//! x86-64 CPU; within 1 ulp of glibc's, equal to them for 94 % of angles), and the finite
//! scan behind every argument and result check (`bounds::first_non_finite`) tests eight
//! entries per step. Instructions per call on the LWA4 (callgrind, load-independent; the
//! Panda's FK is the same count), before → after: forward_kinematics 2 020 → 1 448 (the
//! seven `sincos` calls were 770 of them; the four-lane version is about 200),
//! tool_jacobian 2 557 → 1 866, gravity 2 821 → 2 296, rnea 5 890 → 5 457, bias
//! 5 699 → 5 227, forward_dynamics 7 789 → 7 289. The price: the last bit of `sin q`/`cos q`
//! differs from glibc's for about 6 % of angles, so results are no longer bitwise those of
//! before (`fk::tests` still pins the chain to the matrix form bit for bit, with the new
//! sine in both), and every run's trajectory moves at round-off level.
//!
//! Timed the same day, lwa4 before and after interleaved twice (18:10–18:14 UTC, load
//! average 17–21, thread CPU time, the loop of `side_by_side.rs` built against `lwa4-kin`
//! alone; absolute figures about 1.5× the quieter ones above, only the ratios mean much),
//! ns, LWA4 / Panda: forward_kinematics 189–205 → 156–162 / 199–247 → 159–172,
//! tool_jacobian 234–265 → 188–194 / 242–260 → 190–271, crba 485–631 → 426–427 /
//! 483–503 → 406–412.
//!
//! Third round (2026-12-21, 21:10–21:21 UTC, load 9.4–11.6, interleaved with Pinocchio
//! twice, thread CPU time, medians; every call side by side in `benches/dynamics.rs`'s
//! header): forward_kinematics 148 ns against Pinocchio's 395 (**0.38**) on the LWA4, 145
//! against 313 (**0.46**) on the Panda; tool_jacobian 188 / 568 (**0.33**), 177 / 472
//! (**0.38**).
//!
//! Fourth round (2026-12-25, 13:30–13:35 UTC, load 11.1–12.3, interleaved with Pinocchio
//! three times, thread CPU time, medians; the kinematics code unchanged, every call side by
//! side in `benches/dynamics.rs`'s header; measured by h15): forward_kinematics 119 ns
//! against Pinocchio's 276 (**0.43**) on the LWA4, 132 against 249 (**0.53**) on the Panda;
//! tool_jacobian 147 / 470 (**0.31**), 142 / 420 (**0.34**). The timing script as
//! it stands (wall clock), 12:53 UTC, load about 5, LWA4: forwardKinematics 342 ns, frame
//! Jacobian 688, crba 529, aba 2 411.

mod common;

use std::hint::black_box;

use common::SplitMix;
use criterion::Criterion;
use criterion::measurement::Measurement;
use lwa4_kin::{Robot, Workspace};
use nalgebra::Vector3;

fn kinematics<M: Measurement + 'static>(c: &mut Criterion<M>) {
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

/// The same first calls on the Franka Emika Panda (`models/panda/panda.urdf`, tip
/// `panda_hand_tcp`), the second real arm of the side-by-side figures.
fn panda<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let robot = common::panda();
    let mut ws = Workspace::new(&robot);
    let mut rng = SplitMix(2);
    let q = rng.vec(7, 1.0);
    c.bench_function("panda/forward_kinematics", |b| {
        b.iter(|| lwa4_kin::forward_kinematics(&robot, &mut ws, black_box(&q)).unwrap())
    });
    c.bench_function("panda/tool_jacobian", |b| {
        b.iter(|| {
            lwa4_kin::tool_jacobian(&robot, &mut ws, black_box(&q)).unwrap();
        })
    });
}

fn all<M: Measurement + 'static>(c: &mut Criterion<M>) {
    kinematics(c);
    panda(c);
}

fn main() {
    common::run(all, all);
}
