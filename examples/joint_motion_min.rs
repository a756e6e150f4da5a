//! Joint-motion minimisation (thesis §6.3.2, Figs. 6.7–6.11): f(q) = 0, so the
//! subtask drives the null-space velocity to zero. The thesis: less error, joint motion and
//! torque than free motion.
//!
//! Run: `cargo run --release --example joint_motion_min` — prints the metrics and writes
//! `out/joint_motion_min/` (metrics.json, scenario.json, run.mcap, plots).

mod common;

fn main() -> std::process::ExitCode {
    common::experiment("joint_motion_min", Some(common::vs_free_motion))
}
