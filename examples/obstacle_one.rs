//! One static point obstacle at (0, −0.05, 0.6) m, v_m = 50 (thesis §6.3.5,
//! Figs. 6.29–6.34 a): the thesis's escape law v_m e^(−d) (eq. 5.41) on line links.
//! The thesis: bounded error, no collision.
//!
//! Run: `cargo run --release --example obstacle_one` — prints the metrics and writes
//! `out/obstacle_one/` (metrics.json, scenario.json, run.mcap, plots).

mod common;

fn main() -> std::process::ExitCode {
    common::experiment("obstacle_one", Some(common::clearance_vs_free_motion))
}
