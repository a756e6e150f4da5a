//! Static impact force minimisation along x (thesis §6.3.4.2, Figs. 6.23–6.28):
//! f = k uᵀJJᵀu, k = 100, g = +∇f: uᵀJJᵀu is raised, the arm passes near the extended
//! singularity, and joint 2 carries the largest torque.
//!
//! Run: `cargo run --release --example impact_min` — prints the metrics and writes
//! `out/impact_min/` (metrics.json, scenario.json, run.mcap, plots).

mod common;

fn main() -> std::process::ExitCode {
    common::experiment("impact_min", None)
}
