//! Thesis-style PNG figures of a run (chapter 6's plots: error per axis in mm, joint
//! velocities, torques T1…Tn, manipulability, objective, subtask error norm, the arm each
//! second), drawn with `plotters` on its bitmap backend and the embedded DejaVu Sans font.
//!
//! Every figure is titled, its axes carry units, and multi-line figures have a legend beside
//! the plot (never over the data). Ranges come from the finite values only: NaN and ±∞ leave
//! a gap in the line, a constant signal gets a small band around its value, a figure with no
//! finite value at all is not drawn. Long series are reduced to the minimum and maximum per
//! pixel column before drawing, which keeps every peak.

use std::error::Error;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor;

use super::font::ensure_fonts;
use super::geometry::{end_point, obstacle_centre, row3, stick, tool};
use super::{RunInfo, Shape, check};
use crate::error::SimError;
use crate::series::{Series, Trace};

/// Figure size of the time plots, px (the default of [`PlotOptions::size`]).
const SIZE: (u32, u32) = (1200, 680);
/// Size of the arm snapshots, px (the default of [`PlotOptions::snapshot_size`]).
const SNAPSHOT_SIZE: (u32, u32) = (1950, 780);
/// Smallest figure the layout fits in, px.
const MIN_SIZE: (u32, u32) = (480, 320);
/// Width of the legend strip on the right, px.
const LEGEND_W: u32 = 150;
/// Reduce a line to this many (min, max) pairs before drawing.
const BUCKETS: usize = 1500;
const FONT: &str = "sans-serif";

/// MATLAB's line colours (the thesis's figures), then a few more.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0, 114, 189),
    RGBColor(217, 83, 25),
    RGBColor(237, 177, 32),
    RGBColor(126, 47, 142),
    RGBColor(119, 172, 48),
    RGBColor(77, 190, 238),
    RGBColor(162, 20, 47),
    RGBColor(0, 0, 0),
    RGBColor(128, 128, 128),
    RGBColor(255, 0, 255),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A quantity that [`plot_comparison`] draws for several runs on one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Quantity {
    /// Manipulability √det(J Jᵀ) (thesis eq. 5.27; Fig. 6.15 compares free motion with
    /// singularity avoidance).
    Manipulability,
    /// Joint velocity norm ‖q̇‖, rad/s (Fig. 6.10: free motion vs joint-motion minimisation).
    JointSpeedNorm,
    /// Tracking error norm ‖e‖, mm.
    TrackingErrorNorm,
    /// Subtask error norm ‖ė_N‖, rad/s.
    SubtaskErrorNorm,
    /// Task-compatibility index uᵀ J Jᵀ u (eq. 5.34).
    ImpactIndex,
    /// Objective f(q, t).
    Objective,
    /// Minimum link/obstacle clearance, m.
    MinClearance,
    /// Torque norm ‖τ‖, N·m.
    TorqueNorm,
}

impl Quantity {
    /// Axis label with unit.
    pub fn axis_label(self) -> &'static str {
        match self {
            Quantity::Manipulability => "manipulability √det(JJᵀ)",
            Quantity::JointSpeedNorm => "joint velocity norm (rad/s)",
            Quantity::TrackingErrorNorm => "tracking error norm ‖e‖ (mm)",
            Quantity::SubtaskErrorNorm => "subtask error norm (rad/s)",
            Quantity::ImpactIndex => "uᵀJJᵀu (m²)",
            Quantity::Objective => "objective f(q, t)",
            Quantity::MinClearance => "minimum clearance (m)",
            Quantity::TorqueNorm => "torque norm ‖τ‖ (N·m)",
        }
    }

    /// The quantity's values per sample of `series` (empty when not recorded).
    pub fn values(self, series: &Series) -> Vec<f64> {
        match self {
            Quantity::Manipulability => series.manipulability.clone(),
            Quantity::JointSpeedNorm => series.qd.row_norms(),
            Quantity::TrackingErrorNorm => series.e.row_norms().into_iter().map(|v| 1e3 * v).collect(),
            Quantity::SubtaskErrorNorm => series.e_n.row_norms(),
            Quantity::ImpactIndex => series.impact_index.clone(),
            Quantity::Objective => series.objective.clone(),
            Quantity::MinClearance => min_clearance(series),
            Quantity::TorqueNorm => series.tau.row_norms(),
        }
    }
}

/// Minimum over the clearance columns per sample, NaN entries skipped.
fn min_clearance(series: &Series) -> Vec<f64> {
    (0..series.clearance.len())
        .map(|i| series.clearance.row(i).iter().copied().filter(|v| !v.is_nan()).fold(f64::NAN, f64::min))
        .collect()
}

/// One line of a time plot.
struct Line {
    label: String,
    t: Vec<f64>,
    y: Vec<f64>,
    color: RGBColor,
    width: u32,
}

/// What one time plot of [`write_plots`] draws.
enum Curves<'a> {
    /// Every column of a trace, scaled, with a label per column.
    Trace(&'a Trace, f64, fn(usize) -> String),
    /// The norm of a trace's rows, one curve (nothing if the trace was not recorded).
    Norm(&'a str, &'a Trace),
    /// One recorded curve (nothing if it was not recorded).
    Values(String, &'a [f64]),
}

/// A time plot.
struct Figure {
    title: String,
    y_desc: String,
    lines: Vec<Line>,
    /// Horizontal reference lines (value, label).
    refs: Vec<(f64, String)>,
    /// Horizontal limit lines in the colour of the curve they bound (value, curve index).
    bounds: Vec<(f64, usize)>,
}

impl Figure {
    fn new(title: String, y_desc: impl Into<String>) -> Figure {
        Figure { title, y_desc: y_desc.into(), lines: Vec::new(), refs: Vec::new(), bounds: Vec::new() }
    }

    /// Limit lines `lower[j]` and `upper[j]` for curve `j` (the finite ones).
    fn bound_lines(&mut self, lower: impl IntoIterator<Item = f64>, upper: impl IntoIterator<Item = f64>) {
        for (j, (lo, hi)) in lower.into_iter().zip(upper).enumerate() {
            self.bounds.extend([lo, hi].into_iter().filter(|v| v.is_finite()).map(|v| (v, j)));
        }
    }

    fn line(&mut self, label: impl Into<String>, t: &[f64], y: Vec<f64>) {
        let color = color(self.lines.len());
        self.lines.push(Line { label: label.into(), t: t.to_vec(), y, color, width: 2 });
    }

    /// Lines of every column of a trace, scaled by `scale`, labelled `label(j)`.
    fn trace(&mut self, t: &[f64], trace: &Trace, scale: f64, label: impl Fn(usize) -> String) {
        for j in 0..trace.width {
            self.line(label(j), t, trace.column(j).map(|v| scale * v).collect());
        }
    }

    fn has_finite(&self) -> bool {
        self.lines.iter().any(|l| l.y.iter().zip(&l.t).any(|(y, t)| y.is_finite() && t.is_finite()))
    }
}

/// Which figures [`write_plots_with`] draws, and how large.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotOptions {
    /// Width and height of the time plots, px (default 1200 × 680; at least 480 × 320).
    pub size: (u32, u32),
    /// Width and height of `snapshots.png`, px (default 1950 × 780; at least 480 × 320).
    pub snapshot_size: (u32, u32),
    /// Draw only the figures with these file stems (`"tracking_error"`, `"snapshots"`, …);
    /// empty: every figure.
    pub only: Vec<String>,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions { size: SIZE, snapshot_size: SNAPSHOT_SIZE, only: Vec::new() }
    }
}

impl PlotOptions {
    fn wants(&self, stem: &str) -> bool {
        self.only.is_empty() || self.only.iter().any(|s| s == stem)
    }

    fn check(&self) -> Result<(), SimError> {
        for (what, (w, h)) in [("size", self.size), ("snapshot_size", self.snapshot_size)] {
            if w < MIN_SIZE.0 || h < MIN_SIZE.1 || w > 16_384 || h > 16_384 {
                return Err(SimError::SeriesShape(format!(
                    "plot {what} {w} × {h} px: the figures need at least {} × {} px and at most 16384 × 16384",
                    MIN_SIZE.0, MIN_SIZE.1
                )));
            }
        }
        Ok(())
    }
}

/// Writes the figures of one run into `dir` (created if missing) and returns their paths:
/// [`write_plots_with`] with the default [`PlotOptions`] (every figure, full size).
///
/// Files: `tracking_error.png`, `joint_positions.png`, `joint_velocities.png`,
/// `joint_speed_norm.png`, `torques.png`, `manipulability.png`, `impact_index.png`,
/// `objective.png`, `subtask_error.png`, `clearance.png` (with obstacles),
/// `limits_scale.png` (with enforced limits, which the joint plots then draw too), for a task
/// stack `level1_error.png`, `level2_error.png`, … (each part's error norm), and
/// `snapshots.png` (the arm each second, front, side and top views). A figure whose signal
/// is not recorded or has no finite value is skipped; an empty series writes nothing.
///
/// # Errors
/// [`SimError::SeriesLength`]/[`SimError::SeriesShape`] for an inconsistent series or run
/// info, [`SimError::Write`] when `dir` cannot be created, [`SimError::Plot`] when
/// drawing or encoding fails, [`SimError::Font`] if the embedded font is unusable.
pub fn write_plots(series: &Series, info: &RunInfo, dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    write_plots_with(series, info, dir, &PlotOptions::default())
}

/// [`write_plots`] with a choice of figures and sizes (`lwa4 reproduce` embeds a few smaller
/// figures in its report). A size below 480 × 320 px is a [`SimError::SeriesShape`].
pub fn write_plots_with(
    series: &Series,
    info: &RunInfo,
    dir: &Path,
    options: &PlotOptions,
) -> Result<Vec<PathBuf>, SimError> {
    write_plots_until(series, info, dir, options, &AtomicBool::new(false))
}

/// [`write_plots_with`] that stops with [`SimError::Interrupted`] before the next figure
/// once `stop` is set (Ctrl-C during `lwa4 run`'s saving: [`crate::save_until`]).
pub(crate) fn write_plots_until(
    series: &Series,
    info: &RunInfo,
    dir: &Path,
    options: &PlotOptions,
    stop: &AtomicBool,
) -> Result<Vec<PathBuf>, SimError> {
    let stopped = || {
        if stop.load(Ordering::Relaxed) {
            Err(SimError::Interrupted { t: series.t.last().copied().unwrap_or(0.0) })
        } else {
            Ok(())
        }
    };
    options.check()?;
    let shape = check(series, info)?;
    ensure_fonts()?;
    std::fs::create_dir_all(dir).map_err(|source| SimError::Write { path: dir.to_path_buf(), source })?;
    let title = info.display_title();
    let suffix = if title.is_empty() { String::new() } else { format!(" — {title}") };
    let t = &series.t;
    let what = if info.objective_label.is_empty() { "f(q, t)".to_string() } else { info.objective_label.clone() };
    let unit = if info.objective_unit.is_empty() { String::new() } else { format!(" ({})", info.objective_unit) };
    let u = info.impact_direction.map_or(String::new(), |u| format!(", u = ({}, {}, {})", u[0], u[1], u[2]));
    // (file name, title, y axis, curves), in the order the files are written.
    let table = [
        (
            "tracking_error",
            "End-effector position error".to_string(),
            "position error e (mm)".to_string(),
            Curves::Trace(&series.e, 1e3, |j| ["x", "y", "z"].get(j).map_or(format!("e{j}"), |s| format!("{s} axis"))),
        ),
        (
            "joint_positions",
            "Joint positions".into(),
            "joint position q (rad)".into(),
            Curves::Trace(&series.q, 1.0, |j| format!("q{}", j + 1)),
        ),
        (
            "joint_velocities",
            "Joint velocities".into(),
            "joint velocity (rad/s)".into(),
            Curves::Trace(&series.qd, 1.0, |j| format!("q̇{}", j + 1)),
        ),
        (
            "joint_speed_norm",
            "Joint velocities vector norm".into(),
            "joint velocity norm (rad/s)".into(),
            Curves::Norm("‖q̇‖", &series.qd),
        ),
        (
            "torques",
            "Controller output torque signals".into(),
            "torque τ (N·m)".into(),
            Curves::Trace(&series.tau, 1.0, |j| format!("T{}", j + 1)),
        ),
        (
            "manipulability",
            "Manipulability measure".into(),
            "manipulability √det(JJᵀ)".into(),
            Curves::Values("√det(JJᵀ)".into(), &series.manipulability),
        ),
        (
            "impact_index",
            format!("Task-compatibility index uᵀJJᵀu{u}"),
            "uᵀJJᵀu (m²)".into(),
            Curves::Values("uᵀJJᵀu".into(), &series.impact_index),
        ),
        (
            "objective",
            "Objective function magnitude".into(),
            format!("{what}{unit}"),
            Curves::Values(what.clone(), &series.objective),
        ),
        (
            "subtask_error",
            "Subtask error signal norm ‖ė_N‖".into(),
            "subtask error norm (rad/s)".into(),
            Curves::Norm("‖ė_N‖", &series.e_n),
        ),
    ];
    let mut figures: Vec<(String, Figure)> = Vec::new();
    for (name, title, y_desc, curves) in table {
        let mut f = Figure::new(format!("{title}{suffix}"), y_desc);
        match curves {
            Curves::Trace(trace, scale, label) => f.trace(t, trace, scale, label),
            Curves::Norm(label, trace) if !trace.is_empty() => f.line(label, t, trace.row_norms()),
            Curves::Values(label, values) if !values.is_empty() => f.line(label, t, values.to_vec()),
            Curves::Norm(..) | Curves::Values(..) => {}
        }
        figures.push((name.to_string(), f));
    }

    // Enforced limits: each joint's limits in its colour on its plots, and the scales of
    // saturation in the null space over time.
    if let Some(l) = &info.enforced_limits {
        let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<_>>();
        for (name, f) in figures.iter_mut() {
            match name.as_str() {
                "joint_positions" => f.bound_lines(l.lower.iter().copied(), l.upper.iter().copied()),
                "joint_velocities" => f.bound_lines(neg(&l.velocity), l.velocity.iter().copied()),
                "torques" => f.bound_lines(neg(&l.effort), l.effort.iter().copied()),
                _ => {}
            }
        }
    }
    let mut f = Figure::new(format!("Saturation in the null space: scales{suffix}"), "scale (1: in full)");
    if !series.task_scale.is_empty() {
        f.line("task s", t, series.task_scale.clone());
    }
    if !series.subtask_scale.is_empty() {
        f.line("subtask s_N", t, series.subtask_scale.clone());
    }
    figures.push(("limits_scale".to_string(), f));

    let mut f = Figure::new(format!("Link–obstacle clearance{suffix}"), "signed clearance (m)");
    f.trace(t, &series.clearance, 1.0, |j| {
        series.clearance_labels.get(j).cloned().unwrap_or_else(|| format!("pair {}", j + 1))
    });
    if f.has_finite() {
        f.refs.push((0.0, "contact".to_string()));
    }
    figures.push(("clearance".to_string(), f));

    // A task stack: one error plot per level, the norm of each part of its rows (mm for
    // position rows, mrad for orientation 2 sin(θ/2) and joint rows).
    for (k, level) in series.levels.iter().enumerate() {
        let mut f = Figure::new(format!("Level {} task error{suffix}", level.label), "task error norm (mm, mrad)");
        for p in &level.parts {
            let unit = if p.unit == "m" { "mm" } else { "mrad" };
            let y = (0..level.e.len())
                .map(|i| 1e3 * level.e.row(i)[p.start..p.start + p.len].iter().map(|v| v * v).sum::<f64>().sqrt())
                .collect();
            f.line(format!("‖{}‖ ({unit})", p.label), t, y);
        }
        figures.push((format!("level{}_error", k + 1), f));
    }

    let mut written = Vec::new();
    for (name, figure) in figures {
        if options.wants(&name) && figure.has_finite() {
            stopped()?;
            let path = dir.join(format!("{name}.png"));
            draw_sized(&path, options.size, |root| draw_time_plot(root, &figure))?;
            written.push(path);
        }
    }
    if options.wants("snapshots") && shape.len > 0 && (shape.frames > 0 || !series.x.is_empty()) {
        stopped()?;
        let path = dir.join("snapshots.png");
        if draw_snapshots_file(&path, series, info, &shape, options.snapshot_size)? {
            written.push(path);
        }
    }
    Ok(written)
}

/// Draws one quantity of several runs on one axis (e.g. thesis Fig. 6.15: manipulability of
/// free motion and singularity avoidance; Fig. 6.10: ‖q̇‖ of free motion and joint-motion
/// minimisation) and writes it to `path` as PNG. `runs` pairs a legend label with a series.
///
/// # Errors
/// [`SimError::SeriesShape`] when `runs` is empty or no run has a finite value of the
/// quantity, the errors of [`write_plots`] otherwise.
pub fn plot_comparison(runs: &[(&str, &Series)], quantity: Quantity, title: &str, path: &Path) -> Result<(), SimError> {
    plot_comparison_with(runs, quantity, title, path, &PlotOptions::default())
}

/// [`plot_comparison`] at the time-plot size of `options` (its other fields do not apply).
pub fn plot_comparison_with(
    runs: &[(&str, &Series)],
    quantity: Quantity,
    title: &str,
    path: &Path,
    options: &PlotOptions,
) -> Result<(), SimError> {
    options.check()?;
    let mut figure = Figure::new(title.to_string(), quantity.axis_label());
    for (label, series) in runs {
        check(series, &RunInfo::default())?;
        let values = quantity.values(series);
        if values.len() == series.t.len() {
            figure.line(*label, &series.t, values);
        }
    }
    if !figure.has_finite() {
        return Err(SimError::SeriesShape(format!("no run has a finite value of {quantity:?} to compare")));
    }
    if quantity == Quantity::MinClearance {
        figure.refs.push((0.0, "contact".to_string()));
    }
    ensure_fonts()?;
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| SimError::Write { path: parent.to_path_buf(), source })?;
    }
    draw_sized(path, options.size, |root| draw_time_plot(root, &figure))
}

/// One curve of [`plot_lines`]: legend label, times (s), values.
pub type Curve<'a> = (&'a str, &'a [f64], &'a [f64]);

/// Draws `curves` against time on one axis (titled, `y_desc` the value axis's label with
/// its unit, a legend when there are several) into the PNG `path` of `size` px: the time
/// plots' style for series that are not a run's (the impact experiments' contact forces).
pub fn plot_lines(
    curves: &[Curve<'_>],
    title: &str,
    y_desc: &str,
    path: &Path,
    size: (u32, u32),
) -> Result<(), SimError> {
    let mut figure = Figure::new(bounded_title(title).into_owned(), y_desc);
    for (label, t, y) in curves {
        if t.len() != y.len() {
            return Err(SimError::SeriesShape(format!("'{label}': {} times, {} values", t.len(), y.len())));
        }
        figure.line(*label, t, y.to_vec());
    }
    if !figure.has_finite() {
        return Err(SimError::SeriesShape(format!("'{title}': no finite value to plot")));
    }
    let size = (size.0.max(MIN_SIZE.0), size.1.max(MIN_SIZE.1));
    ensure_fonts()?;
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| SimError::Write { path: parent.to_path_buf(), source })?;
    }
    draw_sized(path, size, |root| draw_time_plot(root, &figure))
}

pub(crate) type DrawResult = Result<(), Box<dyn Error>>;

/// Draws `body` on a white canvas of `size` px in memory and writes it to `path` as an RGB
/// PNG (best deflate compression with adaptive filters: the figures are mostly flat colour,
/// a third of the size plotters' own fast encoder writes).
pub(crate) fn draw_sized(
    path: &Path,
    size: (u32, u32),
    body: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult,
) -> Result<(), SimError> {
    let plot_error = |e: Box<dyn Error>| SimError::Plot { path: path.to_path_buf(), message: e.to_string() };
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_error(e.into()))?;
        body(&root).map_err(plot_error)?;
        root.present().map_err(|e| plot_error(e.into()))?;
    }
    // Encoded under a temporary name and renamed: `path` is never a truncated PNG.
    crate::atomic::with_temp_file(path, |tmp| encode_png(path, tmp, size, &pixels))
}

/// Encodes the RGB `pixels` of `size` as a PNG into the file `tmp` (errors name `path`).
fn encode_png(path: &Path, tmp: &Path, size: (u32, u32), pixels: &[u8]) -> Result<(), SimError> {
    let plot_error = |e: Box<dyn Error>| SimError::Plot { path: path.to_path_buf(), message: e.to_string() };
    let file = std::fs::File::create(tmp).map_err(|source| SimError::Write { path: path.to_path_buf(), source })?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Best);
    encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let encode_error = |e: png::EncodingError| match e {
        png::EncodingError::IoError(source) => SimError::Write { path: path.to_path_buf(), source },
        other => plot_error(other.into()),
    };
    let mut writer = encoder.write_header().map_err(encode_error)?;
    writer.write_image_data(pixels).map_err(encode_error)?;
    writer.finish().map_err(encode_error)?;
    Ok(())
}

/// A robust axis range from finite values: padded by 5 %, a band around a constant.
pub(crate) fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= 1e-9 * scale || span == 0.0 {
        let pad = if scale > 0.0 { 0.05 * scale } else { 1.0 };
        return Some((lo - pad, hi + pad));
    }
    let pad = 0.05 * span;
    let (a, b) = (lo - pad, hi + pad);
    // Spans too large for f64 arithmetic: clamp instead of producing ±∞.
    if a.is_finite() && b.is_finite() { Some((a, b)) } else { Some((lo, hi)) }
}

/// Tick label formatter for an axis spanning `span`: enough decimals to tell ticks apart,
/// scientific notation for very small or very large magnitudes.
pub(crate) fn tick_format(span: f64, magnitude: f64) -> impl Fn(&f64) -> String {
    let step = span / 8.0;
    let scientific = magnitude >= 1e5 || (magnitude > 0.0 && magnitude < 1e-3) || step < 1e-4;
    let decimals = if step > 0.0 { (-step.log10().floor()).clamp(0.0, 6.0) as usize } else { 1 };
    move |v: &f64| {
        if v.abs() <= 1e-9 * step.abs() {
            "0".to_string()
        } else if scientific {
            format!("{v:.2e}")
        } else {
            format!("{v:.decimals$}")
        }
    }
}

/// Splits `(t, y)` into runs of finite points and reduces each run to at most [`BUCKETS`]
/// (min, max) pairs in time order.
fn finite_runs(t: &[f64], y: &[f64], t_range: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for (&ti, &yi) in t.iter().zip(y) {
        if ti.is_finite() && yi.is_finite() {
            current.push((ti, yi));
        } else if !current.is_empty() {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    let span = (t_range.1 - t_range.0).max(f64::MIN_POSITIVE);
    runs.into_iter()
        .map(|run| {
            if run.len() <= 2 * BUCKETS {
                return run;
            }
            let mut out = Vec::with_capacity(2 * BUCKETS + 2);
            let mut k = 0;
            while k < run.len() {
                let bucket = ((run[k].0 - t_range.0) / span * BUCKETS as f64) as i64;
                let mut end = k;
                let (mut lo, mut hi) = (k, k);
                while end < run.len() && ((run[end].0 - t_range.0) / span * BUCKETS as f64) as i64 == bucket {
                    if run[end].1 < run[lo].1 {
                        lo = end;
                    }
                    if run[end].1 > run[hi].1 {
                        hi = end;
                    }
                    end += 1;
                }
                let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
                out.push(run[a]);
                if b != a {
                    out.push(run[b]);
                }
                k = end;
            }
            out
        })
        .collect()
}

fn draw_time_plot(root: &DrawingArea<BitMapBackend<'_>, Shift>, fig: &Figure) -> DrawResult {
    let multi = fig.lines.len() > 1;
    let (w, _) = root.dim_in_pixel();
    let root = &draw_title(root, &fig.title, 28, w)?;
    let legend_w = if multi { legend_width(root, fig.lines.iter().map(|l| l.label.as_str()))? } else { 0 };
    let (area, legend) = root.split_horizontally(w - legend_w);
    let t_range = range(fig.lines.iter().flat_map(|l| l.t.iter().copied())).unwrap_or((0.0, 1.0));
    let y_values = fig.lines.iter().flat_map(|l| l.y.iter().zip(&l.t).filter(|(_, t)| t.is_finite()).map(|(y, _)| *y));
    let refs = fig.refs.iter().map(|r| r.0).chain(fig.bounds.iter().map(|b| b.0));
    let (y0, y1) = range(y_values.chain(refs)).unwrap_or((-1.0, 1.0));
    // Time axis from the first to the last sample, without padding.
    let (t0, t1) = {
        let lo =
            fig.lines.iter().flat_map(|l| l.t.iter().copied()).filter(|t| t.is_finite()).fold(f64::INFINITY, f64::min);
        let hi = fig
            .lines
            .iter()
            .flat_map(|l| l.t.iter().copied())
            .filter(|t| t.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        if lo < hi {
            (lo, hi)
        } else if lo.is_finite() {
            (lo - 0.5, lo + 0.5)
        } else {
            t_range
        }
    };
    let y_fmt = tick_format(y1 - y0, y0.abs().max(y1.abs()));
    let x_fmt = tick_format(t1 - t0, t0.abs().max(t1.abs()));
    let mut chart = ChartBuilder::on(&area)
        .margin(18)
        .margin_right(if multi { 8 } else { 28 })
        .x_label_area_size(64)
        .y_label_area_size(110)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    // Deliberate repetition: the time plots' mesh style; the snapshots (below) have their own sizes and greys.
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(fig.y_desc.as_str())
        .label_style((FONT, 19))
        .axis_desc_style((FONT, 22))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_labels(12)
        .y_labels(9)
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(240, 240, 240))
        .axis_style(BLACK.stroke_width(1))
        .draw()?;
    for (value, _) in &fig.refs {
        chart.draw_series(LineSeries::new([(t0, *value), (t1, *value)], BLACK.mix(0.6).stroke_width(1)))?;
    }
    for &(value, j) in &fig.bounds {
        let c = fig.lines.get(j).map_or(BLACK, |l| l.color);
        chart.draw_series(LineSeries::new([(t0, value), (t1, value)], c.mix(0.7).stroke_width(1)))?;
    }
    for line in &fig.lines {
        for run in finite_runs(&line.t, &line.y, (t0, t1)) {
            if run.len() == 1 {
                chart.draw_series(std::iter::once(Circle::new(run[0], 2, line.color.filled())))?;
            } else {
                chart.draw_series(LineSeries::new(run, line.color.stroke_width(line.width)))?;
            }
        }
    }
    if multi {
        draw_legend(&legend, fig.lines.iter().map(|l| (l.label.as_str(), l.color)), 30)?;
    }
    Ok(())
}

/// Longest title drawn, in characters: a longer one (a scenario's `description` can be
/// any length) is cut to this many with "…" before it is measured, so that laying out a
/// title costs the same for a 1-MB description as for a short one. Three lines of a
/// figure hold fewer characters than this, so the cut is never visible as such.
pub const MAX_TITLE_CHARS: usize = 240;

/// `text` cut to [`MAX_TITLE_CHARS`] characters, the last one "…" when it was longer.
pub fn bounded_title(text: &str) -> std::borrow::Cow<'_, str> {
    let mut chars = text.char_indices();
    // `end`: the byte offset of character MAX_TITLE_CHARS − 1, which "…" replaces.
    match (chars.nth(MAX_TITLE_CHARS - 1), chars.next()) {
        (Some((end, _)), Some(_)) => format!("{}…", &text[..end]).into(),
        _ => text.into(),
    }
}

/// Draws `text` centred at the top of `area` and returns the area below it. The text is
/// first cut to [`MAX_TITLE_CHARS`] ([`bounded_title`]); a title wider than `width − 40`
/// px is set smaller (down to 80 % of `max_size`), then wrapped onto up to three lines
/// (breaking first at " — "), and as a last resort cut with "…".
pub(crate) fn draw_title<'a>(
    area: &DrawingArea<BitMapBackend<'a>, Shift>,
    text: &str,
    max_size: u32,
    width: u32,
) -> Result<DrawingArea<BitMapBackend<'a>, Shift>, Box<dyn Error>> {
    let bounded = bounded_title(text);
    let text: &str = &bounded;
    let avail = width.saturating_sub(40).max(100);
    let width_of = |s: &str, size: u32| -> Result<u32, Box<dyn Error>> {
        Ok(area.estimate_text_size(&plain(s), &TextStyle::from((FONT, size).into_font()))?.0)
    };
    let wrap = |size: u32| -> Result<Vec<String>, Box<dyn Error>> {
        let mut lines: Vec<String> = Vec::new();
        for part in text.splitn(2, " — ") {
            let mut line = String::new();
            for word in part.split(' ') {
                let candidate = if line.is_empty() { word.to_string() } else { format!("{line} {word}") };
                if width_of(&candidate, size)? <= avail || line.is_empty() {
                    line = candidate;
                } else {
                    lines.push(std::mem::replace(&mut line, word.to_string()));
                }
            }
            lines.push(line);
        }
        Ok(lines)
    };
    let mut size = max_size;
    let mut lines = vec![text.to_string()];
    // Shrink a little (to 80 % of the size), then wrap rather than set a long title tiny.
    let smallest = (max_size * 4 / 5).max(18);
    while width_of(text, size)? > avail && size > smallest {
        size -= 2;
    }
    if width_of(text, size)? > avail {
        size = max_size - 4;
        lines = wrap(size)?;
        while lines.len() > 3 && size > 16 {
            size -= 2;
            lines = wrap(size)?;
        }
        if lines.len() > 3 {
            lines.truncate(3);
            lines[2].push('…');
        }
    }
    let line_h = (size * 5 / 4) as i32;
    let style = TextStyle::from((FONT, size).into_font())
        .pos(text_anchor::Pos::new(text_anchor::HPos::Left, text_anchor::VPos::Top));
    for (k, line) in lines.iter().enumerate() {
        let left = width as i32 / 2 - width_of(line, size)? as i32 / 2;
        draw_marked(area, line, (left, 10 + k as i32 * line_h), &style)?;
    }
    let height = 14 + line_h * lines.len() as i32;
    Ok(area.split_vertically(height).1)
}

fn legend_style() -> TextStyle<'static> {
    TextStyle::from((FONT, 20).into_font())
        .pos(text_anchor::Pos::new(text_anchor::HPos::Left, text_anchor::VPos::Center))
}

/// Width of a legend strip for `labels`: line sample, gap, the longest label, a margin;
/// at most a third of the figure.
fn legend_width<'a>(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    labels: impl Iterator<Item = &'a str>,
) -> Result<u32, Box<dyn Error>> {
    let style = legend_style();
    let mut widest = 0;
    for label in labels {
        widest = widest.max(area.estimate_text_size(&plain(label), &style)?.0);
    }
    Ok((widest + 62).clamp(LEGEND_W / 2, area.dim_in_pixel().0 / 3))
}

/// U+0307, the combining dot above of q̇.
const COMBINING_DOT: char = '\u{307}';
/// U+0308, the combining diaeresis of θ̈.
const COMBINING_DIAERESIS: char = '\u{308}';

/// The spacing form of a combining mark this module draws: ˙ (U+02D9), ¨ (U+00A8).
fn spacing_mark(c: char) -> Option<char> {
    match c {
        COMBINING_DOT => Some('\u{2d9}'),
        COMBINING_DIAERESIS => Some('\u{a8}'),
        _ => None,
    }
}

/// `text` without its combining marks (what the renderer can place).
fn plain(text: &str) -> String {
    text.chars().filter(|c| spacing_mark(*c).is_none()).collect()
}

/// Draws `text` with its left edge at `pos` (`style` anchored left). plotters' `ab_glyph`
/// renderer places every glyph at the pen position, so a combining mark (q̇, θ̈) would land
/// beside its letter: the text is drawn without it and the spacing form of the mark is
/// centred over the letter it belongs to (raised over tall letters such as θ).
fn draw_marked(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    text: &str,
    pos: (i32, i32),
    style: &TextStyle<'_>,
) -> DrawResult {
    area.draw(&Text::new(plain(text), pos, style.clone()))?;
    let size = style.font.get_size();
    let mut before = String::new();
    for c in text.chars() {
        if let Some(mark) = spacing_mark(c) {
            let Some(base) = before.chars().last() else { continue };
            let with = area.estimate_text_size(&before, style)?.0 as i32;
            let base_w = area.estimate_text_size(&base.to_string(), style)?.0 as i32;
            // The renderer drops side bearings: the mark's ink starts at the pen; a dot is
            // ~2 px wide, a diaeresis about a third of the font size.
            let ink = if mark == '\u{2d9}' { 2 } else { (size * 0.33) as i32 };
            let x = pos.0 + with - base_w / 2 - ink / 2;
            let tall = base.is_uppercase() || "bdfhklθδλ".contains(base);
            let lift = if tall { (size * 0.22) as i32 } else { 0 } + 1;
            area.draw(&Text::new(mark.to_string(), (x, pos.1 - lift), style.clone()))?;
        } else {
            before.push(c);
        }
    }
    Ok(())
}

/// A legend label with its left edge at `pos`, vertically centred ([`draw_marked`]).
fn draw_label(area: &DrawingArea<BitMapBackend<'_>, Shift>, text: &str, pos: (i32, i32)) -> DrawResult {
    draw_marked(area, text, pos, &legend_style())
}

/// A legend in its own strip: a line sample and the label per entry, from `top` px down.
fn draw_legend<'a>(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    entries: impl Iterator<Item = (&'a str, RGBColor)>,
    top: i32,
) -> DrawResult {
    for (k, (label, color)) in entries.enumerate() {
        let y = top + 30 * k as i32;
        area.draw(&PathElement::new(vec![(4, y), (34, y)], color.stroke_width(3)))?;
        draw_label(area, label, (42, y))?;
    }
    Ok(())
}

/// The three projections of the snapshot figure: (title, horizontal axis, vertical axis).
const VIEWS: [(&str, usize, usize); 3] =
    [("front view (y–z)", 1, 2), ("side view (x–z)", 0, 2), ("top view (x–y)", 0, 1)];
const AXES: [&str; 3] = ["x (m)", "y (m)", "z (m)"];

/// Sample indices of the snapshots: one per second from the first sample (at most 41; for
/// runs under 2 s, five evenly spaced), always including the last sample.
fn snapshot_indices(t: &[f64]) -> Vec<usize> {
    let (Some(&t0), Some(&t1)) = (t.first(), t.last()) else { return Vec::new() };
    let duration = t1 - t0;
    let step = if duration < 2.0 { (duration / 4.0).max(f64::MIN_POSITIVE) } else { (duration / 40.0).ceil().max(1.0) };
    let mut out = Vec::new();
    let mut k = 0usize;
    let mut i = 0usize;
    loop {
        let target = t0 + k as f64 * step;
        if target > t1 + 1e-9 || k > 64 {
            break;
        }
        while i + 1 < t.len() && (t[i + 1] - target).abs() <= (t[i] - target).abs() {
            i += 1;
        }
        if out.last() != Some(&i) {
            out.push(i);
        }
        k += 1;
    }
    if out.last() != Some(&(t.len() - 1)) {
        out.push(t.len() - 1);
    }
    out
}

/// Colour of the obstacles.
const OBSTACLE: RGBColor = RGBColor(200, 30, 30);

/// Snapshot colour at fraction `s` ∈ [0, 1] of the run: viridis, dark (start) to green.
fn snapshot_color(s: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 4] =
        [(68.0, 1.0, 84.0), (49.0, 104.0, 142.0), (53.0, 183.0, 121.0), (170.0, 210.0, 40.0)];
    let s = s.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let k = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let lerp = |x: f64, y: f64| (x + f * (y - x)).round() as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Draws `snapshots.png`; false when there is no finite point to draw.
fn draw_snapshots_file(
    path: &Path,
    series: &Series,
    info: &RunInfo,
    shape: &Shape,
    size: (u32, u32),
) -> Result<bool, SimError> {
    let indices = snapshot_indices(&series.t);
    // Everything drawn, to fix one metric scale per view.
    let mut points: Vec<[f64; 3]> = Vec::new();
    let mut sticks: Vec<(usize, Vec<[f64; 3]>)> = Vec::new();
    for &i in &indices {
        let mut s = Vec::new();
        stick(series, shape.frames, i, &mut s);
        points.extend_from_slice(&s);
        sticks.push((i, s));
    }
    let desired: Vec<[f64; 3]> = if info.desired_path.is_empty() {
        (0..series.x_d.len()).filter_map(|i| row3(&series.x_d, i)).collect()
    } else {
        info.desired_path.iter().copied().filter(|p| p.iter().all(|v| v.is_finite())).collect()
    };
    let trace: Vec<[f64; 3]> = (0..shape.len).filter_map(|i| tool(series, i)).collect();
    points.extend_from_slice(&desired);
    points.extend_from_slice(&trace);
    // Obstacles at the snapshot times (all of them when they move).
    let mut obstacles: Vec<(usize, usize, [f64; 3])> = Vec::new();
    let mut obstacle_paths: Vec<Vec<[f64; 3]>> = Vec::new();
    for j in 0..shape.obstacles {
        let first = (0..shape.len).find_map(|i| obstacle_centre(series, i, j));
        let moves = (0..shape.len).filter_map(|i| obstacle_centre(series, i, j)).any(|c| Some(c) != first);
        if moves {
            // The centre's path, and the sphere at five of the snapshot times (in the
            // colour of the arm at that time).
            obstacle_paths.push((0..shape.len).filter_map(|i| obstacle_centre(series, i, j)).collect());
            let picks = indices.len().min(5);
            let chosen = (0..picks).map(|k| indices[k * (indices.len() - 1) / (picks - 1).max(1)]);
            obstacles.extend(chosen.filter_map(|i| obstacle_centre(series, i, j).map(|c| (j, i, c))));
        } else if let Some(c) = first {
            obstacles.push((j, usize::MAX, c));
        }
    }
    let mut bounds: Vec<[f64; 3]> = points.clone();
    for &(j, _, c) in &obstacles {
        let r = series.obstacle_radii[j];
        bounds.push([c[0] - r, c[1] - r, c[2] - r]);
        bounds.push([c[0] + r, c[1] + r, c[2] + r]);
    }
    if bounds.is_empty() {
        return Ok(false);
    }
    ensure_fonts()?;
    let t0 = series.t[0];
    let t1 = series.t[shape.len - 1];
    let frac = |i: usize| if t1 > t0 { (series.t[i] - t0) / (t1 - t0) } else { 1.0 };
    let title = info.display_title();
    let caption = if title.is_empty() {
        "Robot arm motion during simulation".to_string()
    } else {
        format!("Robot arm motion during simulation — {title}")
    };
    let mut entries: Vec<(String, RGBColor)> = Vec::new();
    if let (Some((first, _)), Some((last, _))) = (sticks.first(), sticks.last()) {
        entries.push((format!("arm, t = {:.0} s", series.t[*first]), snapshot_color(0.0)));
        if sticks.len() > 2 {
            let mid = sticks[sticks.len() / 2].0;
            entries.push((format!("arm, t = {:.0} s", series.t[mid]), snapshot_color(frac(mid))));
        }
        entries.push((format!("arm, t = {:.0} s", series.t[*last]), snapshot_color(1.0)));
    }
    if desired.len() >= 2 {
        entries.push(("desired path".to_string(), RGBColor(0, 90, 230)));
    }
    if trace.len() >= 2 {
        entries.push(("tool trace".to_string(), RGBColor(230, 90, 20)));
    }
    if !obstacles.is_empty() {
        entries.push(("obstacle".to_string(), OBSTACLE));
        if !obstacle_paths.is_empty() {
            entries.push(("(moving: at 5 times)".to_string(), WHITE));
        }
    }
    if segments_drawn(info) {
        entries.push(("link capsules (last)".to_string(), RGBColor(255, 185, 120)));
    }
    draw_sized(path, size, |root| {
        let (w, _) = root.dim_in_pixel();
        let root = draw_title(root, &caption, 30, w)?;
        let legend_w = legend_width(&root, entries.iter().map(|(l, _)| l.as_str()))?;
        let (views, legend) = root.split_horizontally(w - legend_w);
        let panels = views.split_evenly((1, 3));
        // One metric scale (px per m) shared by the three views.
        let (pw, ph) = panels[0].dim_in_pixel();
        let plot_w = pw as f64 - 2.0 * 12.0 - 80.0;
        let plot_h = ph as f64 - 2.0 * 12.0 - 60.0 - 34.0;
        let span = |a: usize| {
            let (lo, hi) = range(bounds.iter().map(|p| p[a])).unwrap_or((-1.0, 1.0));
            (lo, hi)
        };
        let spans = [span(0), span(1), span(2)];
        let scale = VIEWS
            .iter()
            .map(|&(_, h, v)| {
                let sw = spans[h].1 - spans[h].0;
                let sv = spans[v].1 - spans[v].0;
                (plot_w / sw).min(plot_h / sv)
            })
            .fold(f64::INFINITY, f64::min);
        for (panel, &(name, h, v)) in panels.iter().zip(VIEWS.iter()) {
            let centre = |a: usize, px: f64| {
                let c = 0.5 * (spans[a].0 + spans[a].1);
                let half = 0.5 * px / scale;
                (c - half, c + half)
            };
            let (x0, x1) = centre(h, plot_w);
            let (y0, y1) = centre(v, plot_h);
            let mut chart = ChartBuilder::on(panel)
                .caption(name, (FONT, 24))
                .margin(12)
                .x_label_area_size(60)
                .y_label_area_size(80)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            let x_fmt = tick_format(x1 - x0, x0.abs().max(x1.abs()));
            let y_fmt = tick_format(y1 - y0, y0.abs().max(y1.abs()));
            // Deliberate repetition: the snapshots' mesh style (sizes, greys) differs from the time plots'.
            chart
                .configure_mesh()
                .x_desc(AXES[h])
                .y_desc(AXES[v])
                .label_style((FONT, 17))
                .axis_desc_style((FONT, 20))
                .x_label_formatter(&x_fmt)
                .y_label_formatter(&y_fmt)
                .x_labels(7)
                .y_labels(8)
                .bold_line_style(RGBColor(220, 220, 220))
                .light_line_style(RGBColor(243, 243, 243))
                .draw()?;
            let project = |p: &[f64; 3]| (p[h], p[v]);
            for centres in &obstacle_paths {
                chart.draw_series(LineSeries::new(centres.iter().map(project), OBSTACLE.stroke_width(1)))?;
            }
            // Obstacles: circles of their radius (a marker for a point obstacle).
            for &(j, i, c) in &obstacles {
                let r = series.obstacle_radii[j];
                let col = if i == usize::MAX { OBSTACLE } else { snapshot_color(frac(i)) };
                let centre = project(&c);
                if r > 0.0 {
                    let ring: Vec<(f64, f64)> = (0..=72)
                        .map(|k| {
                            let a = k as f64 / 72.0 * std::f64::consts::TAU;
                            (centre.0 + r * a.cos(), centre.1 + r * a.sin())
                        })
                        .collect();
                    chart.draw_series(std::iter::once(Polygon::new(ring.clone(), OBSTACLE.mix(0.12))))?;
                    chart.draw_series(LineSeries::new(ring, col.stroke_width(2)))?;
                }
                chart.draw_series(std::iter::once(Cross::new(centre, 7, col.stroke_width(3))))?;
            }
            if desired.len() >= 2 {
                chart
                    .draw_series(LineSeries::new(desired.iter().map(project), RGBColor(0, 90, 230).stroke_width(3)))?;
            }
            if trace.len() >= 2 {
                chart.draw_series(LineSeries::new(
                    trace.iter().map(project),
                    RGBColor(230, 90, 20).mix(0.9).stroke_width(1),
                ))?;
            }
            for (i, s) in &sticks {
                let col = snapshot_color(frac(*i));
                if s.len() >= 2 {
                    chart.draw_series(LineSeries::new(s.iter().map(project), col.stroke_width(2)))?;
                }
                chart.draw_series(s.iter().map(|p| Circle::new(project(p), 3, col.filled())))?;
            }
            // Link capsules of the last snapshot, as thick translucent strokes.
            if let Some(&(i, _)) = sticks.last() {
                for seg in info.segments.iter().filter(|s| s.radius > 0.0) {
                    if let (Some(a), Some(b)) = (end_point(series, i, seg.from), end_point(series, i, seg.to)) {
                        let px = (2.0 * seg.radius * scale).round().max(1.0) as u32;
                        chart.draw_series(LineSeries::new(
                            [project(&a), project(&b)],
                            RGBColor(255, 140, 30).mix(0.35).stroke_width(px),
                        ))?;
                    }
                }
            }
        }
        draw_legend(&legend, entries.iter().map(|(l, c)| (l.as_str(), *c)), 80)?;
        Ok(())
    })?;
    Ok(true)
}

/// True when the snapshot figure draws link capsules (segments of positive radius).
fn segments_drawn(info: &RunInfo) -> bool {
    info.segments.iter().any(|s| s.radius > 0.0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn titles_are_cut_to_max_title_chars_with_an_ellipsis() {
        use super::{MAX_TITLE_CHARS, bounded_title};
        let short = "é".repeat(MAX_TITLE_CHARS);
        assert_eq!(bounded_title(&short), short.as_str());
        let long = "é".repeat(1_000_000);
        let cut = bounded_title(&long);
        assert_eq!(cut.chars().count(), MAX_TITLE_CHARS);
        assert!(cut.ends_with('…') && cut.starts_with("éé"));
    }

    use super::*;

    #[test]
    fn range_ignores_non_finite_and_widens_constants() {
        assert_eq!(range([f64::NAN, f64::INFINITY].into_iter()), None);
        let (a, b) = range([2.0, 2.0, f64::NAN].into_iter()).unwrap();
        assert!(a < 2.0 && b > 2.0);
        let (a, b) = range([0.0, 0.0].into_iter()).unwrap();
        assert_eq!((a, b), (-1.0, 1.0));
        let (a, b) = range([-1.0, 3.0, f64::NEG_INFINITY].into_iter()).unwrap();
        assert!((a + 1.2).abs() < 1e-12 && (b - 3.2).abs() < 1e-12);
        let (a, b) = range([-f64::MAX, f64::MAX].into_iter()).unwrap();
        assert!(a.is_finite() && b.is_finite() && a < b);
    }

    #[test]
    fn finite_runs_split_at_gaps_and_keep_extremes() {
        let t: Vec<f64> = (0..10).map(f64::from).collect();
        let mut y = vec![1.0; 10];
        y[4] = f64::NAN;
        let runs = finite_runs(&t, &y, (0.0, 9.0));
        assert_eq!(runs.iter().map(Vec::len).collect::<Vec<_>>(), vec![4, 5]);
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut y = vec![0.0; n];
        y[31_337] = 5.0;
        y[77_777] = -3.0;
        let runs = finite_runs(&t, &y, (0.0, (n - 1) as f64));
        assert!(runs[0].len() <= 2 * BUCKETS + 2);
        assert!(runs[0].contains(&(31_337.0, 5.0)) && runs[0].contains(&(77_777.0, -3.0)));
        assert!(runs[0].windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn snapshots_one_per_second_including_the_last() {
        let t: Vec<f64> = (0..=2000).map(|i| i as f64 * 0.01).collect();
        let idx = snapshot_indices(&t);
        assert_eq!(idx.len(), 21);
        assert_eq!(idx[1], 100);
        assert_eq!(*idx.last().unwrap(), 2000);
        assert_eq!(snapshot_indices(&[0.0]), vec![0]);
        assert!(snapshot_indices(&[]).is_empty());
    }
}
