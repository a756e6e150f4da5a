//! Static impact force maximisation along x (thesis §6.3.4.1, Figs. 6.17–6.22):
//! f = k uᵀJJᵀu with u = (1, 0, 0), k = 30, g = −∇f. The arm turns joint 2's axis towards x
//! at ≈ 2 s (joints 1 and 3 move fast), lowering uᵀJJᵀu. The thesis: error within 1.5 mm,
//! torque within 13 N·m.
//!
//! This is the README's first command:
//!
//! ```text
//! cargo run --release --example impact_max
//! ```
//!
//! It prints the metrics and writes `out/impact_max/`: `metrics.json`, `scenario.json`,
//! `run.mcap` (open it in Foxglove: the 3D panel animates the arm, `/signals` has every
//! signal for plot panels) and the thesis-style plots (`*.png`).

mod common;

fn main() -> std::process::ExitCode {
    common::experiment("impact_max", None)
}
