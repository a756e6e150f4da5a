//! Free self-motion (thesis §6.3.1, Figs. 6.4–6.6): only the end-effector task is
//! controlled, θ̈_N = 0. The thesis reports an error within 0.5 mm per axis, joint speeds up
//! to 1.2 rad/s and torques up to 15 N·m. With our inertias and N_c = G only, the neglected
//! Coriolis and centrifugal torques drive the null-space motion, which free self-motion does
//! not control, and from ≈ 10 s the error and the joint speeds leave those figures — at the
//! same point of the path however slowly it is run, and before the arm comes near the
//! singular stretch (the free-motion section of docs/reproduction.md has the numbers).
//! `cargo run --release -- run free_motion --model full` is the same run with N_c = C q̇ + G.
//!
//! Run: `cargo run --release --example free_motion` — prints the metrics and writes
//! `out/free_motion/` (metrics.json, scenario.json, run.mcap, plots).

mod common;

fn main() -> std::process::ExitCode {
    common::experiment("free_motion", None)
}
