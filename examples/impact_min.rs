//! Static impact force minimisation along x (thesis §6.3.4.2, Figs. 6.23–6.28):
//! f = k uᵀJJᵀu, k = 100, g = +∇f: uᵀJJᵀu is raised, the arm passes near the extended
//! singularity, and joint 2 carries the largest torque.
//!
//! Run: `cargo run --release --example impact_min` — prints the metrics and writes
//! `out/impact_min/` (metrics.json, scenario.json, run.mcap, plots).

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
    let scenario = Scenario::builtin("impact_min")?;
    let result = lwa4::sim::run(&scenario)?;
    print!("{}", result.metrics.table());
    let saved = lwa4::sim::save(&result, &scenario, "out/impact_min".as_ref(), &SaveOptions::default())?;
    println!("  wrote {}/ ({} plots and run.mcap)", saved.dir.display(), saved.plots.len());
    Ok(())
}
