//! Two static point obstacles at (0.15, 0.15, 0.55) and (−0.05, −0.15, 0.65) m,
//! v_m = 30 (thesis §6.3.5, Figs. 6.29–6.34 b). The thesis: bounded error, no collision.
//!
//! Run: `cargo run --release --example obstacle_two` — prints the metrics and writes
//! `out/obstacle_two/` (metrics.json, scenario.json, run.mcap, plots).

mod common;

fn main() -> std::process::ExitCode {
    common::experiment("obstacle_two", Some(common::clearance_vs_free_motion))
}
