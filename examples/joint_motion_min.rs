//! Joint-motion minimisation (thesis §6.3.2, Figs. 6.7–6.11): f(q) = 0, so the
//! subtask drives the null-space velocity to zero. The thesis: less error, joint motion and
//! torque than free motion.
//!
//! Run: `cargo run --release --example joint_motion_min` — prints the metrics and writes
//! `out/joint_motion_min/` (metrics.json, scenario.json, run.mcap, plots).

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
    let scenario = Scenario::builtin("joint_motion_min")?;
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
    let saved = lwa4::sim::save(&result, &scenario, "out/joint_motion_min".as_ref(), &SaveOptions::default())?;
    println!("  wrote {}/ ({} plots and run.mcap)", saved.dir.display(), saved.plots.len());
    Ok(())
}
