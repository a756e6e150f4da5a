//! lwa4's side of a side-by-side comparison with Pinocchio, call for call the loop of the
//! Pinocchio timing program used for the figures in `benches/kinematics.rs` and
//! `benches/dynamics.rs`: 1000 states with entries uniform in [−1, 1], each call run over all
//! of them 200 times, best of 7 such sweeps, printed in ns per call.
//!
//! Run: `cargo bench --bench side_by_side [-- URDF TIP]` (default: the built-in LWA4;
//! `models/panda/panda.urdf panda_hand_tcp` for the Panda). `LWA4_BENCH_CLOCK=thread` times
//! with the benchmark thread's CPU clock (what the code costs on a machine shared with other
//! jobs), as the Pinocchio side must then do too (its `steady_clock` swapped for
//! `clock_gettime(CLOCK_THREAD_CPUTIME_ID)`).
//!
//! The calls, Pinocchio's name first: `forwardKinematics` = `forward_kinematics`;
//! `computeFrameJacobian(LOCAL_WORLD_ALIGNED)` = `tool_jacobian`; `rnea` = `rnea`;
//! `nonLinearEffects` = `bias`; `computeGeneralizedGravity` = `gravity`; `crba` = `crba`;
//! `aba` (kinematics included) = `forward_dynamics` (kinematics included).

mod common;

use std::hint::black_box;

use common::SplitMix;
use lwa4_kin::{Robot, UrdfOptions, Workspace};

const STATES: usize = 1000;

fn main() {
    // Cargo passes `--bench` to a harness-less bench; the rest are ours.
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let robot = match args.as_slice() {
        [] => Robot::lwa4(),
        [urdf, tip, ..] => {
            let options = UrdfOptions { tip: Some(tip.clone()), ..Default::default() };
            Robot::from_urdf_file(urdf, &options).expect("the URDF loads")
        }
        [_] => panic!("usage: side_by_side [URDF TIP]"),
    };
    let thread = std::env::var("LWA4_BENCH_CLOCK").is_ok_and(|c| c == "thread");
    let now = || if thread { common::thread_cpu_ns() } else { common::wall_ns() };
    let n = robot.dof();
    let mut ws = Workspace::new(&robot);
    let mut rng = SplitMix(2);
    let mut states = || (0..STATES).map(|_| rng.vec(n, 1.0)).collect::<Vec<_>>();
    let (qs, vs, ts) = (states(), states(), states());
    println!("{} ({n} joints), clock: {}", robot.name(), if thread { "thread CPU" } else { "wall" });
    let mut bench = |name: &str, f: &mut dyn FnMut(&mut Workspace, usize)| {
        for i in 0..STATES {
            f(&mut ws, i);
        }
        let mut best = f64::INFINITY;
        for _ in 0..7 {
            let t0 = now();
            for _ in 0..200 {
                for i in 0..STATES {
                    f(&mut ws, i);
                }
            }
            best = best.min((now() - t0) / (200 * STATES) as f64);
        }
        println!("{name:<28} {best:8.1} ns");
    };
    let r = &robot;
    bench("forward_kinematics", &mut |ws, i| lwa4_kin::forward_kinematics(r, ws, black_box(&qs[i])).unwrap());
    bench("tool_jacobian", &mut |ws, i| {
        black_box(lwa4_kin::tool_jacobian(r, ws, black_box(&qs[i])).unwrap());
    });
    bench("rnea", &mut |ws, i| {
        black_box(lwa4_kin::rnea(r, ws, black_box(&qs[i]), &vs[i], &ts[i]).unwrap());
    });
    bench("bias", &mut |ws, i| {
        black_box(lwa4_kin::bias(r, ws, black_box(&qs[i]), &vs[i]).unwrap());
    });
    bench("gravity", &mut |ws, i| {
        black_box(lwa4_kin::gravity(r, ws, black_box(&qs[i])).unwrap());
    });
    bench("crba", &mut |ws, i| {
        black_box(lwa4_kin::crba(r, ws, black_box(&qs[i])).unwrap());
    });
    bench("forward_dynamics", &mut |ws, i| {
        black_box(lwa4_kin::forward_dynamics(r, ws, black_box(&qs[i]), &vs[i], &ts[i]).unwrap());
    });
}
