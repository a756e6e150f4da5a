//! Writing a run's results to a directory: the one place the CLI, `lwa4 reproduce` and the
//! examples save through.
//!
//! [`save`] writes into `dir`:
//!
//! - `metrics.json` — [`crate::Metrics`], pretty-printed;
//! - `scenario.json` — the scenario that ran (run it again with `lwa4 run scenario.json`);
//! - `run.mcap` — the Foxglove recording ([`crate::record::write_mcap`]), unless disabled;
//! - `*.png` — the thesis-style plots ([`crate::record::write_plots`]), unless disabled.
//!
//! The directory is replaced as a whole ([`crate::atomic`]): never half old, half new.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::atomic::{replace_dir, write_file};
use crate::error::{Result, SimError};
use crate::record::write_plots_until;
use crate::record::{McapSummary, PlotOptions, write_mcap};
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

/// Writes `result` (of `scenario`) into `dir` (created if needed), as a whole: every file
/// goes into a fresh temporary sibling directory, which then replaces `dir` in one step
/// ([`crate::atomic::replace_dir`]), so `dir` holds the previous run's complete set until
/// the new one is complete, and an interrupted or failed save leaves it as it was. A `dir`
/// holding files of other names is filled in place instead, each file replaced whole.
/// See the [module docs](self).
pub fn save(result: &RunResult, scenario: &Scenario, dir: &Path, options: &SaveOptions) -> Result<Saved> {
    save_until(result, scenario, dir, options, &AtomicBool::new(false))
}

/// [`save`] that gives up with [`SimError::Interrupted`] once `stop` is set (checked
/// between the files): the temporary directory is removed and `dir` is left as it was.
pub fn save_until(
    result: &RunResult,
    scenario: &Scenario,
    dir: &Path,
    options: &SaveOptions,
    stop: &AtomicBool,
) -> Result<Saved> {
    let check = || {
        if stop.load(Ordering::Relaxed) { Err(SimError::Interrupted { t: result.metrics.sim_time_s }) } else { Ok(()) }
    };
    let json = serde_json::to_string_pretty(&result.metrics)
        .map_err(|e| SimError::Parse { what: "metrics (to JSON)".into(), reason: e.to_string() })?;
    let scenario_json = scenario.to_json()? + "\n";
    let (mcap, plots) = replace_dir(dir, |tmp| {
        write_file(&tmp.join("metrics.json"), (json + "\n").as_bytes())?;
        write_file(&tmp.join("scenario.json"), scenario_json.as_bytes())?;
        check()?;
        let mcap =
            if options.mcap { Some(write_mcap(&result.series, &result.info, &tmp.join("run.mcap"))?) } else { None };
        check()?;
        let plots = if options.plots {
            write_plots_until(&result.series, &result.info, tmp, &PlotOptions::default(), stop)?
        } else {
            Vec::new()
        };
        check()?;
        Ok((mcap, plots))
    })?;
    // The paths the files have now, in `dir`.
    let moved = |p: &Path| dir.join(p.file_name().unwrap_or_default());
    Ok(Saved {
        dir: dir.to_path_buf(),
        metrics: dir.join("metrics.json"),
        scenario: dir.join("scenario.json"),
        mcap: mcap.map(|summary| (dir.join("run.mcap"), summary)),
        plots: plots.iter().map(|p| moved(p)).collect(),
    })
}
