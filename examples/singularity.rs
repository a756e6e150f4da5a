//! Singularity avoidance (thesis §6.3.3, Figs. 6.12–6.16): f = k det(JJᵀ), k = 50. The
//! thesis: error within 0.2 mm, and the manipulability kept up where free motion's falls
//! towards zero after 12 s (Fig. 6.15).
//!
//! Run: `cargo run --release --example singularity` — prints the metrics and writes
//! `out/singularity/` (metrics.json, scenario.json, run.mcap, plots).

use lwa4::sim::{SaveOptions, Scenario, SimError};

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), SimError> {
    let scenario = Scenario::builtin("singularity")?;
    let result = lwa4::sim::run(&scenario)?;
    print!("{}", result.metrics.table());
    // The thesis compares against free self-motion.
    let free = lwa4::sim::run(&Scenario::builtin("free_motion")?)?.metrics;
    let m = &result.metrics;
    println!(
        "  vs free motion: max ‖q̇‖ {:.3} vs {:.3} rad/s, max |τ| {:.2} vs {:.2} N·m, min √det(JJᵀ) {:.4} vs {:.4}",
        m.max_joint_speed.overall,
        free.max_joint_speed.overall,
        m.max_abs_torque.overall,
        free.max_abs_torque.overall,
        m.manipulability_min,
        free.manipulability_min
    );
    let saved = lwa4::sim::save(&result, &scenario, "out/singularity".as_ref(), &SaveOptions::default())?;
    println!("  wrote {}/ ({} plots and run.mcap)", saved.dir.display(), saved.plots.len());
    Ok(())
}
