//! Singularity avoidance (thesis §6.3.3, Figs. 6.12–6.16): f = k det(JJᵀ), k = 50. The
//! thesis: error within 0.2 mm, and the manipulability kept up where free motion's falls
//! towards zero after 12 s (Fig. 6.15).
//!
//! Run: `cargo run --release --example singularity` — prints the metrics and writes
//! `out/singularity/` (metrics.json, scenario.json, run.mcap, plots).

mod common;

fn main() -> std::process::ExitCode {
    common::experiment("singularity", Some(common::vs_free_motion))
}
