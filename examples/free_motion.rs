//! Free self-motion (thesis §6.3.1, Figs. 6.4–6.6): only the end-effector task is
//! controlled, θ̈_N = 0. The thesis reports an error within 0.5 mm per axis, joint speeds up
//! to 1.2 rad/s and torques up to 15 N·m; with our inertias and N_c = G only, the
//! uncontrolled null-space motion grows after the near-singular passage at ≈ 12 s (see
//! docs/reproduction.md). Try `--model full` with the CLI to see the Coriolis terms' share.
//!
//! Run: `cargo run --release --example free_motion` — prints the metrics and writes
//! `out/free_motion/` (metrics.json, scenario.json, run.mcap, plots).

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
    let scenario = Scenario::builtin("free_motion")?;
    let result = lwa4::sim::run(&scenario)?;
    print!("{}", result.metrics.table());
    let saved = lwa4::sim::save(&result, &scenario, "out/free_motion".as_ref(), &SaveOptions::default())?;
    println!("  wrote {}/ ({} plots and run.mcap)", saved.dir.display(), saved.plots.len());
    Ok(())
}
