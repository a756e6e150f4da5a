//! Dynamics benchmarks of the built-in 7-DOF LWA4 (`Robot::lwa4()`), one call each, at a
//! fixed pseudo-random state (seeded, inside the joint limits).
//!
//! Run: `cargo bench --bench dynamics -- --warm-up-time 1 --measurement-time 3`
//! (`LWA4_BENCH_CLOCK=thread` to measure thread CPU time instead of wall time.)
//!
//! Machine: 2 vCPUs of an "AMD EPYC" VM at 2.6 GHz, 23 GB, Linux; rustc 1.95.0, bench
//! profile (opt-level 3, thin LTO, codegen-units 1), no target-cpu flags (SSE2 only).
//! Other jobs were compiling on both cores throughout (load average 2–5), so wall times
//! varied by up to 1.5× between runs; the figures are medians, the best of four wall-clock
//! runs and of two thread-CPU-time runs (`LWA4_BENCH_CLOCK=thread`, see `common/mod.rs`).
//!
//! | call (7-DOF LWA4) | wall | thread CPU | target |
//! |---|---|---|---|
//! | rnea | 492 ns | 524 ns | ≤ 600 ns |
//! | gravity | 296 ns | 279 ns | |
//! | gravity_dot | 360 ns | 354 ns | |
//! | bias | 525 ns | 492 ns | |
//! | crba | 485 ns | 428 ns | ≤ 800 ns |
//! | forward_dynamics_crba (RNEA + CRBA + Cholesky) | 964 ns | 959 ns | |
//! | kinetic_energy | 378 ns | 361 ns | |
//! | potential_energy | 264 ns | 268 ns | |
//!
//! Every call includes forward kinematics (≈ 230 ns, a third of it `sin_cos`) and the
//! argument checks. Before this work: rnea 655 ns, crba 561 ns (first run, similar load).
//! The table predates `forward_dynamics` by the articulated-body algorithm (then in the
//! plant, `forward_dynamics_crba` was `forward_dynamics`); `benches/scenario.rs`'s
//! `plant/kinematics_and_aba` measured the same work, forward kinematics plus ABA, at 0.63 µs.
//!
//! Issue 8 (ABA moved into lwa4-kin), the bench binaries of before and after run A/B in the
//! same minutes on the same VM, quieter (load ≈ 1), wall-clock medians: `forward_dynamics`
//! (now ABA) 624–699 ns against 809–912 ns for the RNEA + CRBA + Cholesky route it replaced
//! (`forward_dynamics_crba`, unchanged: 852–915 ns); gravity 237–253 ns (before 234–248),
//! gravity_dot 290–306 ns (before 295–312), rnea 445–461 ns (before 446–450).
//!
//! Issue 15 (ahead of Pinocchio), side by side, measured as in `benches/kinematics.rs`
//! (`benches/side_by_side.rs` against Pinocchio 4.1 `-O3 -march=native`, thread CPU time,
//! interleaved, 2026-12-15 14:53–15:01 UTC, load average 15–20; medians of two rounds, ns;
//! forward dynamics: ours with forward kinematics, Pinocchio's `aba`, which includes them):
//!
//! | call | LWA4 before | LWA4 now | Pinocchio | ratio | Panda before | Panda now | Pinocchio | ratio |
//! |---|---|---|---|---|---|---|---|---|
//! | rnea | 416 | 353 | 862 | **0.41** | 422 | 358 | 822 | **0.44** |
//! | bias (`nonLinearEffects`) | 408 | 341 | 898 | **0.38** | 413 | 347 | 887 | **0.39** |
//! | gravity | 230 | 165 | 512 | **0.32** | 232 | 165 | 508 | **0.32** |
//! | crba | 365 | 298 | 424 | 0.70 | 368 | 302 | 378 | 0.80 |
//! | forward_dynamics (ABA) | 571 | 514 | 1785 | **0.29** | 610 | 549 | 1698 | **0.32** |
//!
//! CRBA is bitwise what it was (`crba::tests::passes_equal_the_matrix_form_bit_for_bit`)
//! and 20 % faster, mostly from the faster forward kinematics in it; the mass-matrix pass
//! itself (≈ 170 ns after forward kinematics, ≈ 175 before) is dominated by the seven world
//! inertias `R I_c Rᵀ + m(|c|² 1 − c cᵀ)` (≈ 125 flops each, kept in their old order for
//! the bits) — a structure-of-arrays pass over four bodies at a time is what is left to win
//! the 0.6.
//!
//! Issue 15, third round (2026-12-21): the world inertias in column form on AVX
//! (`crba::world_avx`: a column of `R I_c Rᵀ` per register, the same products in the same
//! order, so bitwise the scalar form). Side by side as above — `benches/side_by_side.rs`'s
//! loop built against `lwa4-kin` alone (bench profile settings), lwa4 before and after this
//! change, and Pinocchio 4.1 (`-O3 -march=native`, clock switched to the thread's CPU
//! time) — interleaved Pinocchio, before, after, LWA4 then Panda, twice, 21:10–21:21 UTC,
//! load average 9.4–11.6 (other sessions compiling on both cores), thread CPU time;
//! medians of the two rounds, ns (forward dynamics: ours with forward kinematics, by ABA;
//! Pinocchio's `aba`, which includes them):
//!
//! | call | LWA4 before | LWA4 now | Pinocchio | ratio | Panda before | Panda now | Pinocchio | ratio |
//! |---|---|---|---|---|---|---|---|---|
//! | forward_kinematics | 145 | 148 | 395 | **0.38** | 145 | 145 | 313 | **0.46** |
//! | tool_jacobian | 179 | 188 | 568 | **0.33** | 178 | 177 | 472 | **0.38** |
//! | rnea | 462 | 464 | 1227 | **0.38** | 457 | 456 | 1087 | **0.42** |
//! | bias (`nonLinearEffects`) | 441 | 435 | 1174 | **0.37** | 439 | 431 | 1133 | **0.38** |
//! | gravity | 216 | 219 | 707 | **0.31** | 214 | 213 | 675 | **0.32** |
//! | crba | 387 | 361 | 720 | **0.50** | 367 | 342 | 623 | **0.55** |
//! | forward_dynamics (ABA) | 686 | 688 | 2714 | **0.25** | 700 | 708 | 2519 | **0.28** |
//!
//! Only crba changed; the other columns are the same code, so their before/after spread
//! (up to 5 %) is the noise. crba alone, before and after alternated four more times
//! (21:16–21:18, same load): LWA4 medians 391 → 369 ns, Panda 380 → 371 ns. Read the
//! ratios with what the neighbours do: against the LWA4 run of 2026-12-15 above (a load
//! of 15–20 too), Pinocchio's times are 1.4–1.8× those of that day (crba 424 → 720 ns) and
//! ours 1.2–1.3× (crba 298 → 361 ns), so the same code gives very different ratios on
//! different days of this shared VM; crba's 0.70/0.80 there is the one still to beat.
//!
//! Confirmed with the bench binary itself (`cargo bench --bench side_by_side`, the whole
//! workspace's bench build) once more, 21:36–21:37 UTC, load average 2.8–4.0, thread CPU
//! time, Pinocchio run before and after: LWA4 / Panda, ns, ours against Pinocchio's —
//! forward_kinematics 148 / 360–361 (0.41), 143 / 312 (0.46); tool_jacobian 184 / 526
//! (0.35), 177 / 464 (0.38); rnea 448 / 1191 (0.38), 450 / 1068 (0.42); bias 430 / 1160
//! (0.37), 428 / 1126 (0.38); gravity 222 / 674 (0.33), 210 / 670 (0.31); crba 336 /
//! 658–676 (0.50–0.51), 342 / 627 (0.55); forward_dynamics 676 / 2578–2599 (0.26), 686 /
//! 2456 (0.28). Pinocchio's crba stayed at 658–676 ns at this lighter load, so its 424 ns
//! of 2026-12-15 is not load alone (that day's VM, or build, differed); criterion's `crba`
//! here (`--warm-up-time 1 --measurement-time 3`, thread CPU): 358–406 ns, estimate 380.
//!
//! Where crba's instructions go (callgrind, per call on the LWA4, after): 4 250 in all —
//! forward kinematics 1 274, the argument and result checks about 300, the mass-matrix
//! passes (`crba_avx`) 2 677, of which the stores of the public `ws.inertia` and
//! `ws.composite` (full 3×3 matrices) 210, the `I^c_k S_k` scratch 196 and the scatter of
//! `M`'s entries into both triangles about 340; the rest the seven world inertias, the
//! composites and `I^c_k S_k`. Tried and not kept, by the same count: leaving out the
//! `ws.inertia`/`ws.composite` stores (−42 only), each column of `M` formed inside the
//! composite pass with contiguous stores and the lower triangle mirrored afterwards
//! (+330), the row pass storing contiguously and mirroring (+190). (The count before this
//! change is not available: valgrind 3.19 stops at an AVX move LLVM emitted in the old
//! `crba_avx`.)
//!
//! Issue 15, fourth round (2026-12-25): CRBA's passes without their dead stores and
//! per-entry index checks. `crba()` no longer stores `ws.inertia`/`ws.composite` (nothing in
//! the workspace read them; `lwa4_kin::composite_inertias_from_state` fills them on request,
//! bitwise the values the pass forms), the `I^c_k S_k` scratch is written through six
//! component slices of length n, and on AVX the row pass (`crba::mass_rows_avx`,
//! intrinsics, the same products and sums in the same order) stores each vector of `M`'s
//! column down the column in one store and lane by lane across the row, with no bounds
//! check per entry (the portable pass is unchanged; both stay bitwise the matrix form,
//! `crba::tests::passes_equal_the_matrix_form_bit_for_bit`). Instructions per crba call
//! (callgrind; `crates/lwa4-kin/examples/call_counts.rs`, the count at K = 2000 less that
//! at K = 1000, over 1000; load-independent), before → after: LWA4 4 355 → 3 939 (−9.6 %),
//! Panda 4 354 → 3 937; forward_kinematics (1 446), rnea (5 540) and forward_dynamics
//! (7 320) unchanged. Where they go (a build with line tables, 3 911 in all): forward
//! kinematics 1 320; the passes 2 260, of which `I^c_k S_k` (`Body::apply`, scalar) about
//! 420 and the rest the seven world inertias `R I_c Rᵀ + m(…)` with their unpacking into
//! the scalar composite (the larger part) and the row pass; the checks of `q` and `M` with
//! the call about 300. Tried and not kept, by the same
//! count: the lower triangle stored contiguously and mirrored afterwards (4 491), and the
//! composite held in AVX registers with `I^c_k S_k` formed three lanes at a time (3 975:
//! the lane shuffles and the permuted loads of `S_k` for the cross products cost more than
//! the scalar form saves). Pinocchio's binary cannot be counted the same way: valgrind 3.19
//! stops at the AVX-512 instructions `-march=native` emits on this EPYC.
//!
//! Side by side (the loop of `benches/side_by_side.rs` built against `lwa4-kin` alone with
//! the bench profile's settings, before and after this change, and Pinocchio 4.1 built by
//! the timing script, `-O3 -march=native`, its clock switched to the thread's CPU
//! time), interleaved Pinocchio, before, after, LWA4 then Panda, three rounds, 13:30–13:35
//! UTC, load average 11.1–12.3 (four other sessions building; a clippy run of ours on
//! the other core), thread CPU time, medians of the three rounds, ns (measured by h15):
//!
//! | call | LWA4 before | LWA4 now | Pinocchio | ratio | Panda before | Panda now | Pinocchio | ratio |
//! |---|---|---|---|---|---|---|---|---|
//! | forward_kinematics | 121 | 119 | 276 | **0.43** | 122 | 132 | 249 | **0.53** |
//! | tool_jacobian | 143 | 147 | 470 | **0.31** | 147 | 142 | 420 | **0.34** |
//! | rnea | 384 | 403 | 1006 | **0.40** | 605 | 438 | 944 | **0.46** |
//! | bias (`nonLinearEffects`) | 362 | 364 | 1067 | **0.34** | 449 | 379 | 1004 | **0.38** |
//! | gravity | 170 | 171 | 599 | **0.28** | 186 | 170 | 548 | **0.31** |
//! | crba | 303 | 271 | 528 | **0.51** | 309 | 275 | 473 | **0.58** |
//! | forward_dynamics (ABA) | 573 | 590 | 2281 | **0.26** | 640 | 581 | 2021 | **0.29** |
//!
//! Only crba changed (its three rounds: LWA4 303/308/287 → 281/271/271 ns, Panda
//! 297/464/309 → 291/273/275 ns); the other columns are the same code, so their before/after
//! spread (up to 30 % for the Panda's rnea at this load) is the noise. Pinocchio's crba ran
//! 527–547 ns (LWA4) and 470–761 ns (Panda) here, against 379–424 ns in the issue and in the
//! 2026-12-15 round above: crba's ratio against the quietest Pinocchio figure seen (424 ns)
//! would be 0.64, so the 0.6 holds side by side in the same minutes but not against every
//! day's figures. The timing script as it stands (wall clock) with our loop on the
//! wall clock, interleaved twice, 13:47–13:52 UTC, load 12.6–14.4: every figure 2–4×
//! inflated (Pinocchio's crba 1 731–2 357 ns on the LWA4, 1 538–1 596 on the Panda; ours
//! 851–982 and 808–854 after, 872–906 and 865–905 before), so at this load only the
//! thread-CPU columns above mean anything. This bench itself after the change
//! (`--warm-up-time 1 --measurement-time 3`, thread CPU, 14:07 UTC, load 12.6–13.1, two
//! runs; no before build of the whole bench in time for an A/B): crba 317 / 320 ns,
//! forward_dynamics_crba 769 / 762 ns, panda/crba 352 / 321 ns.

mod common;

use std::hint::black_box;

use common::SplitMix;
use criterion::Criterion;
use criterion::measurement::Measurement;
use lwa4_kin::{Robot, Workspace};

fn dynamics<M: Measurement + 'static>(c: &mut Criterion<M>) {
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
    c.bench_function("forward_dynamics_crba", |b| {
        b.iter(|| {
            lwa4_kin::forward_dynamics_crba(&robot, &mut ws, black_box(&q), black_box(&qd), black_box(&tau)).unwrap();
        })
    });
    c.bench_function("kinetic_energy", |b| {
        b.iter(|| lwa4_kin::kinetic_energy(&robot, &mut ws, black_box(&q), black_box(&qd)).unwrap())
    });
    c.bench_function("potential_energy", |b| {
        b.iter(|| lwa4_kin::potential_energy(&robot, &mut ws, black_box(&q)).unwrap())
    });
}

/// The same calls on the Franka Emika Panda (`models/panda/panda.urdf`, tip `panda_hand_tcp`).
fn panda<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let robot = common::panda();
    let mut ws = Workspace::new(&robot);
    let mut rng = SplitMix(2);
    let q = rng.vec(7, 1.0);
    let qd = rng.vec(7, 0.4);
    let qdd = rng.vec(7, 2.0);
    let tau = rng.vec(7, 10.0);
    c.bench_function("panda/rnea", |b| {
        b.iter(|| {
            lwa4_kin::rnea(&robot, &mut ws, black_box(&q), black_box(&qd), black_box(&qdd)).unwrap();
        })
    });
    c.bench_function("panda/gravity", |b| {
        b.iter(|| {
            lwa4_kin::gravity(&robot, &mut ws, black_box(&q)).unwrap();
        })
    });
    c.bench_function("panda/bias", |b| {
        b.iter(|| {
            lwa4_kin::bias(&robot, &mut ws, black_box(&q), black_box(&qd)).unwrap();
        })
    });
    c.bench_function("panda/crba", |b| {
        b.iter(|| {
            lwa4_kin::crba(&robot, &mut ws, black_box(&q)).unwrap();
        })
    });
    c.bench_function("panda/forward_dynamics", |b| {
        b.iter(|| {
            lwa4_kin::forward_dynamics(&robot, &mut ws, black_box(&q), black_box(&qd), black_box(&tau)).unwrap();
        })
    });
}

fn all<M: Measurement + 'static>(c: &mut Criterion<M>) {
    dynamics(c);
    panda(c);
}

fn main() {
    common::run(all, all);
}
