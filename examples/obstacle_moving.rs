//! A moving obstacle (ours; the thesis's title promises moving obstacles, its runs
//! are static): a 5 cm sphere crosses the elbow at 4 cm/s; links are 4 cm capsules and the
//! escape follows the surface-of-influence law. The same run without avoidance (free
//! self-motion, same sphere) collides; this one does not.
//!
//! Run: `cargo run --release --example obstacle_moving` — prints the metrics and writes
//! `out/obstacle_moving/` (metrics.json, scenario.json, run.mcap, plots).

mod common;

fn main() -> std::process::ExitCode {
    common::experiment("obstacle_moving", Some(common::clearance_vs_free_motion))
}
