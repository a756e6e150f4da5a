//! Writing a run's results to a directory: the one place the CLI, `lwa4 reproduce` and the
//! examples save through.
//!
//! [`save`] writes into `dir`:
//!
//! - `metrics.json` — [`crate::Metrics`], pretty-printed;
//! - `scenario.json` — the scenario that ran (run it again with `lwa4 run scenario.json`);
//! - `run.mcap` — the Foxglove recording ([`crate::record::write_mcap`]), unless disabled;
//! - `*.png` — the thesis-style plots ([`crate::record::write_plots`]), unless disabled.

use std::path::{Path, PathBuf};

use crate::error::{Result, SimError};
use crate::record::{McapSummary, write_mcap, write_plots};
use crate::run::RunResult;
use crate::scenario::Scenario;

/// Which files [`save`] writes besides `metrics.json` and `scenario.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SaveOptions {
    /// Write `run.mcap`.
    pub mcap: bool,
    /// Write the PNG plots.
    pub plots: bool,
}

impl Default for SaveOptions {
    fn default() -> Self {
        SaveOptions { mcap: true, plots: true }
    }
}

/// What [`save`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Saved {
    /// The directory.
    pub dir: PathBuf,
    /// `metrics.json`.
    pub metrics: PathBuf,
    /// `scenario.json`.
    pub scenario: PathBuf,
    /// `run.mcap` and its message counts, when written.
    pub mcap: Option<(PathBuf, McapSummary)>,
    /// The PNG files.
    pub plots: Vec<PathBuf>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SimError + '_ {
    move |e| SimError::Io { path: path.display().to_string(), reason: e.to_string() }
}

/// Writes `result` (of `scenario`) into `dir` (created if needed). See the [module docs](self).
pub fn save(result: &RunResult, scenario: &Scenario, dir: &Path, options: &SaveOptions) -> Result<Saved> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let metrics = dir.join("metrics.json");
    let json = serde_json::to_string_pretty(&result.metrics)
        .map_err(|e| SimError::Parse { what: "metrics (to JSON)".into(), reason: e.to_string() })?;
    std::fs::write(&metrics, json + "\n").map_err(io(&metrics))?;
    let scenario_path = dir.join("scenario.json");
    std::fs::write(&scenario_path, scenario.to_json()? + "\n").map_err(io(&scenario_path))?;
    let mcap = if options.mcap {
        let path = dir.join("run.mcap");
        let summary = write_mcap(&result.series, &result.info, &path)?;
        Some((path, summary))
    } else {
        None
    };
    let plots = if options.plots { write_plots(&result.series, &result.info, dir)? } else { Vec::new() };
    Ok(Saved { dir: dir.to_path_buf(), metrics, scenario: scenario_path, mcap, plots })
}
