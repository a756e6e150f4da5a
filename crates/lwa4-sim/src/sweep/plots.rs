//! Summary figures of a sweep table: a metric over one grid axis (a line, the mean over the
//! random draws at each grid point when there are any), over two grid axes (a heat map of
//! that mean), and its histogram over the runs of a Monte Carlo sweep. Drawn like the run
//! plots ([`crate::record`]): plotters' bitmap backend, the embedded font, PNG.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use serde_json::Value;

use super::{Row, Sweep};
use crate::error::Result;
use crate::record::font::ensure_fonts;
use crate::record::plots::{DrawResult, draw_sized, draw_title, range, tick_format};

const FONT: &str = "sans-serif";
const SIZE: (u32, u32) = (1100, 700);
const BLUE: RGBColor = RGBColor(0, 114, 189);

/// A grid value as a short label.
fn label(v: &Value) -> String {
    let text = match v {
        Value::String(s) => s.clone(),
        Value::Object(m) => match (m.get("type").and_then(Value::as_str), m.get("path").and_then(Value::as_str)) {
            (Some(_), Some(p)) => Path::new(p).file_stem().map_or(p.to_string(), |s| s.to_string_lossy().into()),
            (Some(t), None) => t.to_string(),
            _ => v.to_string(),
        },
        other => other.to_string(),
    };
    if text.chars().count() > 18 { format!("{}…", text.chars().take(17).collect::<String>()) } else { text }
}

/// The file-name form of a metric name.
fn slug(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect()
}

/// The mean of the finite values of `metric` over the rows at each grid point of the axes
/// `axes` (positions into the sweep's axes), indexed row-major over those axes' values.
fn means(sweep: &Sweep, rows: &[Row], metric: usize, axes: &[usize]) -> Vec<f64> {
    let sizes: Vec<usize> = axes.iter().map(|&k| sweep.grid()[k]).collect();
    let cells: usize = sizes.iter().product();
    let (mut sum, mut n) = (vec![0.0; cells], vec![0usize; cells]);
    for r in rows {
        let x = r.metrics[metric];
        if !x.is_finite() {
            continue;
        }
        let mut cell = 0;
        for (&k, &size) in axes.iter().zip(&sizes) {
            let values = sweep.spec().axes[k].values.as_ref().expect("a grid axis");
            let Some(pos) = values.iter().position(|v| *v == r.inputs[k]) else { return vec![f64::NAN; cells] };
            cell = cell * size + pos;
        }
        sum[cell] += x;
        n[cell] += 1;
    }
    sum.iter().zip(&n).map(|(s, &c)| if c > 0 { s / c as f64 } else { f64::NAN }).collect()
}

/// Writes the summary figures of `rows` (the sweep's table) into `dir` and returns their
/// paths: for every metric of the spec's `plots` (default the tracking error), a line over
/// the one grid axis with more than one value, or a heat map over the two such axes, and a
/// histogram when the sweep has random axes. A figure with no finite value is not drawn.
pub fn write_summary(sweep: &Sweep, rows: &[Row], dir: &Path) -> Result<Vec<PathBuf>> {
    let default = ["max_abs_error_m.norm".to_string()];
    let metrics = if sweep.spec().plots.is_empty() { &default[..] } else { &sweep.spec().plots[..] };
    let varying: Vec<usize> = (0..sweep.grid().len()).filter(|&k| sweep.grid()[k] > 1).collect();
    let random = sweep.grid().contains(&0);
    ensure_fonts()?;
    let mut out = Vec::new();
    for name in metrics {
        let Some(m) = super::METRICS.iter().position(|(n, _)| n == name) else { continue };
        let mean = if sweep.samples() > 1 { "mean " } else { "" };
        if varying.len() == 1 {
            let k = varying[0];
            let values = sweep.spec().axes[k].values.as_ref().expect("a grid axis");
            let y = means(sweep, rows, m, &varying);
            if y.iter().any(|v| v.is_finite()) {
                let path = dir.join(format!("{}_over_{}.png", slug(name), slug(sweep.spec().axes[k].column())));
                let title = format!("{}: {mean}{name} over {}", sweep.spec().name, sweep.spec().axes[k].column());
                draw_sized(&path, SIZE, |root| line(root, &title, sweep.spec().axes[k].column(), name, values, &y))?;
                out.push(path);
            }
        } else if varying.len() == 2 {
            let (a, b) = (varying[0], varying[1]);
            let z = means(sweep, rows, m, &varying);
            if z.iter().any(|v| v.is_finite()) {
                let axes = &sweep.spec().axes;
                let path =
                    dir.join(format!("{}_over_{}_{}.png", slug(name), slug(axes[a].column()), slug(axes[b].column())));
                let title = format!("{}: {mean}{name}", sweep.spec().name);
                let (va, vb) = (axes[a].values.as_ref().expect("grid"), axes[b].values.as_ref().expect("grid"));
                draw_sized(&path, SIZE, |root| heat(root, &title, (axes[a].column(), va), (axes[b].column(), vb), &z))?;
                out.push(path);
            }
        }
        if random {
            let xs: Vec<f64> = rows.iter().map(|r| r.metrics[m]).filter(|x| x.is_finite()).collect();
            if !xs.is_empty() {
                let path = dir.join(format!("{}_histogram.png", slug(name)));
                let title = format!("{}: {name} over {} runs", sweep.spec().name, xs.len());
                draw_sized(&path, SIZE, |root| histogram(root, &title, name, &xs))?;
                out.push(path);
            }
        }
    }
    Ok(out)
}

/// All values numbers? Then their positions on a numeric axis; else the values' indices.
fn positions(values: &[Value]) -> (Vec<f64>, bool) {
    let nums: Option<Vec<f64>> = values.iter().map(Value::as_f64).collect();
    match nums {
        Some(v) => (v, true),
        None => ((0..values.len()).map(|i| i as f64).collect(), false),
    }
}

fn line(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    values: &[Value],
    y: &[f64],
) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let root = &draw_title(root, title, 26, w)?;
    let (x, numeric) = positions(values);
    let (x0, x1) = range(x.iter().copied()).unwrap_or((0.0, 1.0));
    let (y0, y1) = range(y.iter().copied()).unwrap_or((0.0, 1.0));
    let y_fmt = tick_format(y1 - y0, y0.abs().max(y1.abs()));
    let x_fmt = tick_format(x1 - x0, x0.abs().max(x1.abs()));
    let labels: Vec<String> = values.iter().map(label).collect();
    let cat_fmt = |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 {
            labels.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    let mut chart = ChartBuilder::on(root)
        .margin(18)
        .margin_right(28)
        .x_label_area_size(64)
        .y_label_area_size(110)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 18))
        .axis_desc_style((FONT, 21))
        .y_label_formatter(&y_fmt)
        .y_labels(9)
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(240, 240, 240));
    if numeric {
        mesh.x_label_formatter(&x_fmt).x_labels(10);
    } else {
        mesh.x_label_formatter(&cat_fmt).x_labels(values.len().max(2) * 4 + 1);
    }
    mesh.draw()?;
    let pts: Vec<(f64, f64)> = x.iter().zip(y).filter(|(_, y)| y.is_finite()).map(|(x, y)| (*x, *y)).collect();
    chart.draw_series(LineSeries::new(pts.clone(), BLUE.stroke_width(2)))?;
    chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 4, BLUE.filled())))?;
    Ok(())
}

/// A colour on a blue–yellow ramp (viridis-like), `f` in [0, 1].
fn ramp(f: f64) -> RGBColor {
    let stops =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let f = f.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let i = (f.floor() as usize).min(stops.len() - 2);
    let t = f - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    let c = |x: f64, y: f64| (x + (y - x) * t).round() as u8;
    RGBColor(c(a.0, b.0), c(a.1, b.1), c(a.2, b.2))
}

fn heat(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    title: &str,
    (a_desc, a): (&str, &[Value]),
    (b_desc, b): (&str, &[Value]),
    z: &[f64],
) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let root = &draw_title(root, title, 26, w)?;
    let (plot, bar) = root.split_horizontally(w - 170);
    let (z0, z1) = range(z.iter().copied()).unwrap_or((0.0, 1.0));
    let (la, lb): (Vec<String>, Vec<String>) = (a.iter().map(label).collect(), b.iter().map(label).collect());
    let fmt_of = |labels: &[String], v: &f64| {
        let i = (v - 0.5).round();
        if (v - 0.5 - i).abs() < 1e-6 && i >= 0.0 {
            labels.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    let mut chart = ChartBuilder::on(&plot)
        .margin(18)
        .x_label_area_size(64)
        .y_label_area_size(110)
        .build_cartesian_2d(0.0..b.len() as f64, 0.0..a.len() as f64)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(b_desc)
        .y_desc(a_desc)
        .label_style((FONT, 18))
        .axis_desc_style((FONT, 21))
        .x_labels(b.len() * 2 + 1)
        .y_labels(a.len() * 2 + 1)
        .x_label_formatter(&|v| fmt_of(&lb, v))
        .y_label_formatter(&|v| fmt_of(&la, v))
        .draw()?;
    let span = (z1 - z0).max(f64::MIN_POSITIVE);
    chart.draw_series((0..a.len()).flat_map(|i| (0..b.len()).map(move |j| (i, j))).map(|(i, j)| {
        let v = z[i * b.len() + j];
        let color = if v.is_finite() { ramp((v - z0) / span).filled() } else { RGBColor(200, 200, 200).filled() };
        Rectangle::new([(j as f64, i as f64), (j as f64 + 1.0, i as f64 + 1.0)], color)
    }))?;
    // The colour bar.
    let fmt = tick_format(z1 - z0, z0.abs().max(z1.abs()));
    let mut cb = ChartBuilder::on(&bar)
        .margin(18)
        .margin_left(4)
        .y_label_area_size(0)
        .right_y_label_area_size(100)
        .x_label_area_size(64)
        .build_cartesian_2d(0.0..1.0, z0..z1)?;
    cb.configure_mesh().disable_mesh().disable_x_axis().label_style((FONT, 16)).y_label_formatter(&fmt).draw()?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let (lo, hi) = (z0 + (z1 - z0) * k as f64 / steps as f64, z0 + (z1 - z0) * (k + 1) as f64 / steps as f64);
        Rectangle::new([(0.0, lo), (1.0, hi)], ramp(k as f64 / (steps - 1) as f64).filled())
    }))?;
    Ok(())
}

fn histogram(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    title: &str,
    x_desc: &str,
    xs: &[f64],
) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let root = &draw_title(root, title, 26, w)?;
    let (x0, x1) = range(xs.iter().copied()).unwrap_or((0.0, 1.0));
    // Sturges's rule, at least 5 and at most 60 bins.
    let bins = ((xs.len() as f64).log2().ceil() as usize + 1).clamp(5, 60);
    let width = (x1 - x0) / bins as f64;
    let mut counts = vec![0usize; bins];
    for x in xs {
        counts[(((x - x0) / width) as usize).min(bins - 1)] += 1;
    }
    let top = *counts.iter().max().unwrap_or(&1) as f64 * 1.08;
    let x_fmt = tick_format(x1 - x0, x0.abs().max(x1.abs()));
    let mut chart = ChartBuilder::on(root)
        .margin(18)
        .margin_right(28)
        .x_label_area_size(64)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, 0.0..top.max(1.0))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("runs")
        .label_style((FONT, 18))
        .axis_desc_style((FONT, 21))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&|v| format!("{v:.0}"))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    chart.draw_series(counts.iter().enumerate().map(|(k, &c)| {
        let a = x0 + width * k as f64;
        Rectangle::new([(a, 0.0), (a + width, c as f64)], BLUE.mix(0.8).filled())
    }))?;
    Ok(())
}
