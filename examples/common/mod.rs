//! What every experiment example does: run a built-in scenario, print its metrics, compare
//! it with what the thesis compares it against, and write `out/<name>/` (metrics.json,
//! scenario.json, run.mcap, plots). Errors are one line on stderr and exit code 2, as the
//! `lwa4` command line's.

use std::process::ExitCode;

use lwa4::sim::{Metrics, RunResult, SaveOptions, Scenario, SimError};

/// A comparison printed after the metrics table.
pub type Compare = fn(&Scenario, &RunResult) -> Result<(), SimError>;

/// Runs the built-in scenario `name`, prints its metrics and `compare`, and saves the run.
pub fn experiment(name: &str, compare: Option<Compare>) -> ExitCode {
    match run(name, compare) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(name: &str, compare: Option<Compare>) -> Result<(), SimError> {
    let scenario = Scenario::builtin(name)?;
    let result = lwa4::sim::run(&scenario)?;
    print!("{}", result.metrics.table());
    if let Some(compare) = compare {
        compare(&scenario, &result)?;
    }
    let dir = format!("out/{name}");
    let saved = lwa4::sim::save(&result, &scenario, dir.as_ref(), &SaveOptions::default())?;
    println!("  wrote {}/ ({} plots and run.mcap)", saved.dir.display(), saved.plots.len());
    Ok(())
}

/// Joint speed, torque and manipulability against free self-motion (θ̈_N = 0), the run
/// the thesis compares its subtasks with.
#[allow(dead_code)] // not every example compares with free motion
pub fn vs_free_motion(_: &Scenario, result: &RunResult) -> Result<(), SimError> {
    let free: Metrics = lwa4::sim::run(&Scenario::builtin("free_motion")?)?.metrics;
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
    Ok(())
}

/// Minimum clearance against the same arm without avoidance (free self-motion), measured
/// against the same obstacles.
#[allow(dead_code)] // only the obstacle examples have clearances
pub fn clearance_vs_free_motion(scenario: &Scenario, result: &RunResult) -> Result<(), SimError> {
    let free = lwa4::sim::run(&scenario.free_motion_baseline())?.metrics;
    let mm = |c: Option<f64>| c.map_or(f64::NAN, |c| c * 1e3);
    println!(
        "  min clearance {:.1} mm; without avoidance (free self-motion) {:.1} mm",
        mm(result.metrics.min_clearance_m),
        mm(free.min_clearance_m)
    );
    Ok(())
}
