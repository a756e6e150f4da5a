//! The MCAP recording of a run (see the [module docs](super) for topics and frames).
//!
//! Written with the Foxglove SDK on a private [`foxglove::Context`], so several recordings
//! can be written at once from different threads without seeing each other's channels.
//! Chunked and indexed (Foxglove seeks without scanning), uncompressed: mcap's zstd and lz4
//! are C libraries that cost ~25 s of build time, and a 20-s run is a few MB.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use foxglove::{Context, McapWriteOptions};

use super::scene::{SceneLogger, TRACE_MESSAGES, Topics, time_ns};
use super::{RunInfo, Shape, check};
use crate::error::{Result, SimError};
use crate::series::Series;

/// What [`write_mcap`] wrote: messages per topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct McapSummary {
    /// `/tf` messages (one per sample when frames are recorded).
    pub tf: usize,
    /// `/scene` messages (one per sample).
    pub scene: usize,
    /// `/scene/path` messages (one).
    pub path: usize,
    /// `/scene/trace` messages (at most 100 and the last sample).
    pub trace: usize,
    /// `/signals` messages (one per sample).
    pub signals: usize,
}

/// Writes the recording of `series` to `path` (created or truncated) and returns how many
/// messages went to each topic.
///
/// An empty series gives a valid recording with the static scene only. Non-finite values
/// never reach the 3D scene (a NaN pose or point is left out of that sample); in
/// `/signals` they are JSON `null`.
///
/// # Errors
/// [`SimError::SeriesLength`]/[`SimError::SeriesShape`] for an inconsistent series or run
/// info, [`SimError::Write`] when the file cannot be created,
/// [`SimError::Mcap`] when the writer fails.
pub fn write_mcap(series: &Series, info: &RunInfo, path: &Path) -> Result<McapSummary> {
    let shape = check(series, info)?;
    // Written under a temporary name and renamed: `path` is never a truncated recording.
    crate::atomic::with_temp_file(path, |tmp| write_mcap_to(series, info, &shape, path, tmp))
}

/// [`write_mcap`] into the file `tmp` (errors name `path`).
fn write_mcap_to(series: &Series, info: &RunInfo, shape: &Shape, path: &Path, tmp: &Path) -> Result<McapSummary> {
    let shape = *shape;
    let io = |source| SimError::Write { path: path.to_path_buf(), source };
    let mcap = |source| SimError::Mcap { path: path.to_path_buf(), source };
    let file = File::create(tmp).map_err(io)?;

    let ctx = Context::new();
    let options = McapWriteOptions::default().compression(None);
    let writer = ctx.mcap_writer_with_options(options).create(BufWriter::new(file)).map_err(mcap)?;
    let topics = Topics::new(&ctx, series, info, &shape).map_err(|m| SimError::SeriesShape(m.to_string()))?;
    let mut logger = SceneLogger::new(shape, topics, shape.len.div_ceil(TRACE_MESSAGES));

    let start = series.t.first().map_or(0, |&t| time_ns(t));
    logger.log_static(series, info, start);
    for (i, &t) in series.t.iter().enumerate() {
        logger.log_sample(series, info, i, time_ns(t))?;
    }
    writer.write_metadata("lwa4", metadata(series, info)).map_err(mcap)?;
    let counts = logger.counts;
    drop(logger);
    writer.close().map_err(mcap)?;
    Ok(McapSummary { tf: counts[0], scene: counts[1], path: counts[2], trace: counts[3], signals: counts[4] })
}

/// The `lwa4` metadata record: run name, title, joint names, clearance labels, the run info.
fn metadata(series: &Series, info: &RunInfo) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("name".to_string(), info.name.clone());
    m.insert("title".to_string(), info.display_title().to_string());
    m.insert("samples".to_string(), series.len().to_string());
    m.insert("clearance_labels".to_string(), series.clearance_labels.join(","));
    m.insert("run_info".to_string(), serde_json::to_string(info).unwrap_or_default());
    m
}
