//! Two static point obstacles at (0.15, 0.15, 0.55) and (−0.05, −0.15, 0.65) m,
//! v_m = 30 (thesis §6.3.5, Figs. 6.29–6.34 b). The thesis: bounded error, no collision.
//!
//! Run: `cargo run --release --example obstacle_two` — prints the metrics and writes
//! `out/obstacle_two/` (metrics.json, scenario.json, run.mcap, plots).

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
    let scenario = Scenario::builtin("obstacle_two")?;
    let result = lwa4::sim::run(&scenario)?;
    print!("{}", result.metrics.table());
    // The same arm without avoidance, measured against the same obstacles.
    let free = lwa4::sim::run(&scenario.free_motion_baseline())?.metrics;
    let mm = |c: Option<f64>| c.map_or(f64::NAN, |c| c * 1e3);
    println!(
        "  min clearance {:.1} mm; without avoidance (free self-motion) {:.1} mm",
        mm(result.metrics.min_clearance_m),
        mm(free.min_clearance_m)
    );
    let saved = lwa4::sim::save(&result, &scenario, "out/obstacle_two".as_ref(), &SaveOptions::default())?;
    println!("  wrote {}/ ({} plots and run.mcap)", saved.dir.display(), saved.plots.len());
    Ok(())
}
