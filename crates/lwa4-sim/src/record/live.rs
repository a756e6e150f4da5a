//! Live view (cargo feature `live`): streams a running simulation to the Foxglove app over
//! the Foxglove SDK's websocket server, on the same topics as the MCAP recording
//! (see the [module docs](super)).
//!
//! Open the Foxglove app, choose *Open connection → Foxglove WebSocket* and connect to
//! `ws://127.0.0.1:8765` (or the port given). Messages are stamped with the wall-clock time
//! at [`LiveView::start`] plus the simulation time, so the app's clock runs with the
//! simulation. Publishing allocates (it builds messages); it is meant for watching a run,
//! not for benchmarks.
//!
//! ```no_run
//! # fn main() -> Result<(), lwa4_sim::SimError> {
//! use lwa4_sim::record::{RunInfo, live::LiveView};
//! use lwa4_sim::series::Series;
//! let info = RunInfo::default();
//! let mut live = LiveView::start("127.0.0.1", 8765, &info)?;
//! let series = Series::default();
//! // … after the run loop records sample i into `series`:
//! # let i = 0;
//! live.publish(&series, i)?;
//! live.stop();
//! # Ok(()) }
//! ```

use std::sync::Arc;

use foxglove::{Context, WebSocketServerHandle};

use super::scene::{SceneLogger, Topics, time_ns};
use super::{RunInfo, check};
use crate::error::{Result, SimError};
use crate::series::Series;

/// Samples between two tool-trace messages of the live view.
const LIVE_TRACE_STRIDE: usize = 10;

/// A running websocket server publishing one run.
pub struct LiveView {
    ctx: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    info: RunInfo,
    logger: Option<SceneLogger>,
    start_ns: u64,
}

impl std::fmt::Debug for LiveView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveView").field("port", &self.port()).field("run", &self.info.name).finish()
    }
}

impl LiveView {
    /// Starts the server on `host:port` (port 0: an ephemeral port, see [`LiveView::port`]).
    /// Must not be called from inside an async runtime (the SDK starts its own).
    ///
    /// # Errors
    /// [`SimError::Live`] when the server cannot bind.
    pub fn start(host: &str, port: u16, info: &RunInfo) -> Result<LiveView> {
        let ctx = Context::new();
        let name = if info.name.is_empty() { "lwa4".to_string() } else { format!("lwa4 {}", info.name) };
        let server = ctx
            .websocket_server()
            .name(name)
            .bind(host, port)
            .start_blocking()
            .map_err(|source| SimError::Live { source })?;
        let start_ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
        Ok(LiveView { ctx, server: Some(server), info: info.clone(), logger: None, start_ns })
    }

    /// The port the server listens on.
    pub fn port(&self) -> u16 {
        self.server.as_ref().map_or(0, WebSocketServerHandle::port)
    }

    /// Publishes sample `i` of `series` (which may still be growing). The first call fixes
    /// the channels from the series' widths and also publishes the static scene.
    ///
    /// # Errors
    /// [`SimError::SeriesShape`]/[`SimError::SeriesLength`] when `i` is not a recorded
    /// sample or the series is inconsistent.
    pub fn publish(&mut self, series: &Series, i: usize) -> Result<()> {
        if i >= series.len() {
            return Err(SimError::SeriesShape(format!("sample {i} is not recorded ({} samples)", series.len())));
        }
        if self.logger.is_none() {
            let shape = check(series, &self.info)?;
            let topics = Topics::new(&self.ctx, series, &self.info, &shape).map_err(SimError::SeriesShape)?;
            let mut logger = SceneLogger::new(shape, topics, LIVE_TRACE_STRIDE);
            logger.log_static(series, &self.info, self.start_ns.saturating_add(time_ns(series.t[0])));
            self.logger = Some(logger);
        }
        let logger = self.logger.as_mut().expect("set above");
        let stamp = self.start_ns.saturating_add(time_ns(series.t[i]));
        logger.log_sample(series, &self.info, i, stamp)
    }

    /// Stops the server and waits for its client tasks to end.
    pub fn stop(mut self) {
        if let Some(server) = self.server.take() {
            server.stop().wait_blocking();
        }
    }
}
