//! # Outputs a person looks at: MCAP recordings and thesis-style plots
//!
//! Everything here reads a finished [`Series`] plus a [`RunInfo`] (names, link capsules,
//! desired path) and writes files; nothing touches the simulation's hot loop.
//!
//! - [`write_mcap`]: an MCAP file for [Foxglove](https://foxglove.dev), written with the
//!   official Foxglove SDK (`foxglove` crate), which carries Foxglove's well-known protobuf
//!   schemas and writes through the `mcap` crate. Topics:
//!   - `/tf` — `foxglove.FrameTransforms`: `world → base → link1 → … → linkN → tool`, one
//!     message per sample, stamped with the simulation time;
//!   - `/scene` — `foxglove.SceneUpdate`, one per sample: the arm (a stick figure through
//!     every frame origin, the link capsules as cylinders with spherical caps, lines where
//!     the radius is 0) and the obstacle spheres (moving ones move);
//!   - `/scene/path` — `foxglove.SceneUpdate`, once at the start: the desired tool path and,
//!     for moving obstacles, the path of their centres;
//!   - `/scene/trace` — `foxglove.SceneUpdate`, a few times per second: the tool trace so far;
//!   - `/signals` — JSON, one message per sample with a JSON schema (`lwa4.Signals`), so the
//!     Plot panel offers every field (`/signals.e_mm[0]`, `/signals.manipulability`, …).
//!
//!   Log times are the simulation times in nanoseconds (a run starts at the Unix epoch,
//!   so Foxglove shows 1970-01-01 00:00:00 as t = 0).
//!
//!   To look at a recording: open the `.mcap` in the Foxglove app (*Open local file*). In a
//!   3D panel with display frame `world`, enable `/scene`, `/scene/path` and `/scene/trace`
//!   (the `/tf` frames show as axes); in a Plot panel use paths such as
//!   `/signals.e_mm[0]`, `/signals.qd[1]`, `/signals.tau[3]`, `/signals.manipulability`,
//!   `/signals.clearance_min` (every field's unit is in the schema's descriptions). The
//!   file is chunked and indexed, so seeking is immediate; every per-sample message carries
//!   the whole state, so the scene is right after any seek.
//! - [`write_plots`]: PNG figures in the style of the thesis's chapter 6 (tracking error per
//!   axis, joint velocities, torques T1…Tn, manipulability, objective, subtask error norm,
//!   clearance, arm snapshots each second from two views), drawn with `plotters` and a
//!   DejaVu Sans font embedded in the binary, so no system font is needed.
//! - [`plot_comparison`]: one quantity of several runs on one axis (thesis Figs. 6.10, 6.15).
//! - [`write_plots_with`], [`plot_comparison_with`]: the same with [`PlotOptions`] (which
//!   figures, what size), as `lwa4 reproduce` uses for the figures its report embeds.
//!
//! Every writer checks the series and the run info first and fails with the crate's one
//! error type, [`SimError`]: `SeriesLength`/`SeriesShape` for inconsistent
//! input, `Write` when a file or directory cannot be created, `Mcap`, `Plot` and `Font`
//! when the MCAP writer, the plotting backend or the embedded font fails.
//!
//! With the cargo feature `live`, `live::LiveView` streams the same topics to the Foxglove
//! app over the SDK's websocket server while a simulation runs.

pub(crate) mod font;
mod geometry;
mod info;
#[cfg(feature = "live")]
pub mod live;
mod mcap;
pub(crate) mod plots;
pub(crate) mod scene;

use crate::error::{Result, SimError};
use crate::series::Series;

pub use self::info::{DrawnLimits, LinkPrimitive, LinkSegment, RunInfo, SegmentEnd};
pub use self::mcap::{McapSummary, write_mcap};
pub(crate) use self::plots::write_plots_until;
pub use self::plots::{
    Curve, PlotOptions, Quantity, plot_comparison, plot_comparison_with, plot_lines, write_plots, write_plots_with,
};

/// The sizes of a checked series: every output validates first, then indexes freely.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shape {
    /// Samples.
    pub len: usize,
    /// Joints (0 when no joint signal is recorded).
    pub joints: usize,
    /// Recorded frames (base + links), 0 when `frames` is empty.
    pub frames: usize,
    /// Obstacles.
    pub obstacles: usize,
}

/// Checks that every recorded signal has one row per sample (or none), that the widths
/// agree, that times are finite, non-negative and non-decreasing, and that the run info's
/// segments name recorded frames.
pub(crate) fn check(series: &Series, info: &RunInfo) -> Result<Shape> {
    let len = series.t.len();
    let rows = |what: &'static str, found: usize| -> Result<()> {
        if found == 0 || found == len { Ok(()) } else { Err(SimError::SeriesLength { what, expected: len, found }) }
    };
    for (what, trace) in [
        ("q", &series.q),
        ("qd", &series.qd),
        ("tau", &series.tau),
        ("x", &series.x),
        ("x_d", &series.x_d),
        ("e", &series.e),
        ("e_n", &series.e_n),
        ("clearance", &series.clearance),
        ("frames", &series.frames),
        ("obstacles", &series.obstacles),
    ] {
        if trace.width == 0 && !trace.data.is_empty() {
            return Err(SimError::SeriesShape(format!("`{what}` has data but width 0")));
        }
        if trace.width != 0 && trace.data.len() % trace.width != 0 {
            return Err(SimError::SeriesShape(format!(
                "`{what}` holds {} values, not a multiple of its width {}",
                trace.data.len(),
                trace.width
            )));
        }
        rows(what, trace.len())?;
    }
    rows("manipulability", series.manipulability.len())?;
    rows("impact_index", series.impact_index.len())?;
    rows("objective", series.objective.len())?;
    rows("task_scale", series.task_scale.len())?;
    rows("subtask_scale", series.subtask_scale.len())?;
    if let Some(v) = series.task_scale.iter().chain(&series.subtask_scale).find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(SimError::SeriesShape(format!("a limits scale of {v} is outside [0, 1]")));
    }
    for (what, trace) in [("x", &series.x), ("x_d", &series.x_d), ("e", &series.e)] {
        if !trace.is_empty() && trace.width != 3 {
            return Err(SimError::SeriesShape(format!("`{what}` must be 3 wide, is {}", trace.width)));
        }
    }
    let mut joints = 0;
    for (what, trace) in [("q", &series.q), ("qd", &series.qd), ("tau", &series.tau), ("e_n", &series.e_n)] {
        if trace.is_empty() {
            continue;
        }
        if joints == 0 {
            joints = trace.width;
        } else if trace.width != joints {
            return Err(SimError::SeriesShape(format!(
                "`{what}` is {} wide but another joint signal is {joints} wide",
                trace.width
            )));
        }
    }
    let frames = if series.frames.is_empty() {
        0
    } else if series.frames.width % 7 == 0 {
        series.frames.width / 7
    } else {
        return Err(SimError::SeriesShape(format!(
            "`frames` width {} is not 7 per frame (x y z qx qy qz qw)",
            series.frames.width
        )));
    };
    let obstacles = series.obstacle_radii.len();
    if !series.obstacles.is_empty() && series.obstacles.width != 3 * obstacles {
        return Err(SimError::SeriesShape(format!(
            "`obstacles` is {} wide but {obstacles} obstacle radii are given (3 per obstacle)",
            series.obstacles.width
        )));
    }
    if let Some(r) = series.obstacle_radii.iter().find(|r| !(r.is_finite() && **r >= 0.0)) {
        return Err(SimError::SeriesShape(format!("obstacle radius {r} is not a finite, non-negative length")));
    }
    if !series.clearance.is_empty()
        && !series.clearance_labels.is_empty()
        && series.clearance_labels.len() != series.clearance.width
    {
        return Err(SimError::SeriesShape(format!(
            "{} clearance labels for {} clearance columns",
            series.clearance_labels.len(),
            series.clearance.width
        )));
    }
    for level in &series.levels {
        let w = level.e.width;
        if w == 0 || level.e.data.len() % w != 0 {
            return Err(SimError::SeriesShape(format!(
                "level `{}`: error width {w} does not divide its data",
                level.label
            )));
        }
        rows("level error", level.e.len())?;
        rows("level rank", level.rank.len())?;
        rows("level sigma_min", level.sigma_min.len())?;
        rows("level residual", level.residual.len())?;
        if let Some(p) = level.parts.iter().find(|p| p.start + p.len > w) {
            return Err(SimError::SeriesShape(format!(
                "level `{}`: part `{}` rows {}..{} beyond its {w} rows",
                level.label,
                p.label,
                p.start,
                p.start + p.len
            )));
        }
    }
    for f in &series.task_frames {
        for trace in [&f.reference, &f.actual] {
            if trace.width != 7 || trace.data.len() % 7 != 0 {
                return Err(SimError::SeriesShape(format!("task frame `{}`: poses must be 7 wide", f.label)));
            }
            rows("task frame", trace.len())?;
        }
    }
    let mut previous = 0.0;
    for (i, &t) in series.t.iter().enumerate() {
        if !(t.is_finite() && t >= previous) {
            return Err(SimError::SeriesShape(format!(
                "t[{i}] = {t}: sample times must be finite, non-negative and non-decreasing"
            )));
        }
        previous = t;
    }
    for segment in &info.segments {
        for end in [segment.from, segment.to] {
            if let SegmentEnd::Frame(k) = end {
                if k >= frames && frames > 0 {
                    return Err(SimError::SeriesShape(format!(
                        "segment `{}` names frame {k}, but {frames} frames are recorded",
                        segment.label
                    )));
                }
            }
        }
        if !(segment.radius.is_finite() && segment.radius >= 0.0) {
            return Err(SimError::SeriesShape(format!(
                "segment `{}` radius {} is not a finite, non-negative length",
                segment.label, segment.radius
            )));
        }
    }
    Ok(Shape { len, joints, frames, obstacles })
}

/// The check every writer runs before it indexes a series ([`write_mcap`], [`write_plots`]):
/// for a series read from elsewhere (the Python module's `Run.from_bytes`).
pub fn check_series(series: &Series, info: &RunInfo) -> Result<()> {
    check(series, info).map(|_| ())
}
