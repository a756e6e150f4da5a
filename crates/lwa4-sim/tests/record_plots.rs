//! PNG figures of a synthetic run: the expected files, each a PNG of the expected size
//! that is not blank (decoded with the `png` crate); robust to NaN, ±∞, constant and
//! empty signals; bad input gives typed errors.

mod record_support;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use lwa4_sim::SimError;
use lwa4_sim::record::{
    PlotOptions, Quantity, RunInfo, plot_comparison, plot_comparison_with, write_plots, write_plots_with,
};
use lwa4_sim::series::{Series, Trace};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("lwa4-record").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Decodes a PNG: (width, height, share of non-white pixels, distinct colours).
fn inspect(path: &Path) -> (u32, u32, f64, usize) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{path:?} is not a PNG");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{path:?}");
    let pixels: Vec<[u8; 3]> = buf[..info.buffer_size()].chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let ink = pixels.iter().filter(|p| **p != [255, 255, 255]).count() as f64 / pixels.len() as f64;
    let colours: BTreeSet<[u8; 3]> = pixels.iter().copied().collect();
    (info.width, info.height, ink, colours.len())
}

/// True when the PNG has a pixel of exactly this colour.
fn has_colour(path: &Path, rgb: [u8; 3]) -> bool {
    let decoder = png::Decoder::new(std::io::Cursor::new(std::fs::read(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf[..info.buffer_size()].chunks(3).any(|c| c == rgb)
}

const NAMES: [&str; 11] = [
    "tracking_error",
    "joint_positions",
    "joint_velocities",
    "joint_speed_norm",
    "torques",
    "manipulability",
    "impact_index",
    "objective",
    "subtask_error",
    "clearance",
    "snapshots",
];

#[test]
fn synthetic_run_gives_every_figure_decodable_and_drawn() {
    // Deliberate repetition: each recorder test times its own writer on the same synthetic run.
    let (series, info) = record_support::synthetic(2001);
    let dir = scratch("plots");
    let start = std::time::Instant::now();
    let files = write_plots(&series, &info, &dir).unwrap();
    eprintln!("{} plots of 2001 samples in {:?}", files.len(), start.elapsed());
    let names: Vec<String> = files.iter().map(|p| p.file_stem().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, NAMES);
    for file in &files {
        assert!(file.starts_with(&dir));
        let (w, h, ink, colours) = inspect(file);
        let expected = if file.ends_with("snapshots.png") { (1950, 780) } else { (1200, 680) };
        assert_eq!((w, h), expected, "{file:?}");
        // Text, grid and lines: a few percent of the pixels, many shades (anti-aliased text).
        assert!(ink > 0.02 && ink < 0.6, "{file:?}: {ink}");
        assert!(colours > 20, "{file:?}: {colours} colours");
    }
    // The seven torque lines in MATLAB's seven line colours (T1…T7).
    let torques = dir.join("torques.png");
    for rgb in
        [[0, 114, 189], [217, 83, 25], [237, 177, 32], [126, 47, 142], [119, 172, 48], [77, 190, 238], [162, 20, 47]]
    {
        assert!(has_colour(&torques, rgb), "torques.png lacks {rgb:?}");
    }
}

#[test]
fn empty_series_writes_nothing() {
    let dir = scratch("empty");
    let files = write_plots(&Series::default(), &RunInfo::default(), &dir).unwrap();
    assert!(files.is_empty());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn nan_infinite_and_constant_signals_are_drawn_or_skipped_but_never_fail() {
    let (mut series, info) = record_support::synthetic(300);
    series.manipulability.iter_mut().for_each(|v| *v = f64::NAN); // nothing finite: skipped
    series.objective.iter_mut().for_each(|v| *v = 0.25); // constant
    series.impact_index.iter_mut().for_each(|v| *v = 0.0); // constant zero
    for k in 100..110 {
        series.tau.data[7 * k] = f64::NAN; // a gap in T1
    }
    series.tau.data[7 * 200 + 1] = f64::INFINITY;
    series.qd.data[7 * 150 + 2] = f64::NEG_INFINITY;
    series.e.data[3 * 50] = 1e300; // huge but finite: the range must stay finite
    series.frames.data[series.frames.width * 100 + 7 * 4] = f64::NAN;
    let dir = scratch("nan");
    let files = write_plots(&series, &info, &dir).unwrap();
    let names: BTreeSet<String> = files.iter().map(|p| p.file_stem().unwrap().to_string_lossy().into_owned()).collect();
    assert!(!names.contains("manipulability"));
    for name in ["objective", "impact_index", "torques", "joint_velocities", "tracking_error", "snapshots"] {
        assert!(names.contains(name), "{name} missing");
        let (_, _, ink, _) = inspect(&dir.join(format!("{name}.png")));
        assert!(ink > 0.02, "{name}: {ink}");
    }
}

#[test]
fn a_series_without_frames_still_draws_the_tool_path() {
    let (mut series, mut info) = record_support::synthetic(120);
    series.frames = Trace::default();
    series.obstacles = Trace::default();
    series.obstacle_radii.clear();
    series.clearance = Trace::default();
    series.clearance_labels.clear();
    info.segments.clear();
    let dir = scratch("no-frames");
    let files = write_plots(&series, &info, &dir).unwrap();
    assert!(files.iter().any(|f| f.ends_with("snapshots.png")));
    assert!(!files.iter().any(|f| f.ends_with("clearance.png")));
}

#[test]
fn comparison_of_two_runs_on_one_axis() {
    let (free, _) = record_support::synthetic(2001);
    let mut other = free.clone();
    other.manipulability.iter_mut().for_each(|m| *m *= 1.2);
    let path = scratch("compare").join("nested").join("manipulability.png");
    plot_comparison(
        &[("free self-motion", &free), ("singularity avoidance", &other)],
        Quantity::Manipulability,
        "Manipulability measure for free self-motion and singularity avoidance",
        &path,
    )
    .unwrap();
    let (w, h, ink, _) = inspect(&path);
    assert_eq!((w, h), (1200, 680));
    assert!(ink > 0.02);
    assert!(has_colour(&path, [0, 114, 189]) && has_colour(&path, [217, 83, 25]));

    let q = scratch("compare").join("speed.png");
    plot_comparison(&[("free", &free), ("min", &other)], Quantity::JointSpeedNorm, "‖q̇‖", &q).unwrap();
    assert!(matches!(plot_comparison(&[], Quantity::Manipulability, "nothing", &q), Err(SimError::SeriesShape(_))));
    let mut none = free.clone();
    none.clearance = Trace::default();
    none.clearance_labels.clear();
    assert!(matches!(
        plot_comparison(&[("no obstacles", &none)], Quantity::MinClearance, "clearance", &q),
        Err(SimError::SeriesShape(_))
    ));
}

#[test]
fn quantities_read_the_series() {
    let (s, _) = record_support::synthetic(10);
    let norm = Quantity::JointSpeedNorm.values(&s);
    let direct = s.qd.row(3).iter().map(|v| v * v).sum::<f64>().sqrt();
    assert_eq!(norm[3], direct);
    let e = Quantity::TrackingErrorNorm.values(&s);
    assert!((e[2] - 1e3 * s.e.row(2).iter().map(|v| v * v).sum::<f64>().sqrt()).abs() < 1e-12);
    let c = Quantity::MinClearance.values(&s);
    assert_eq!(c[4], s.clearance.row(4)[0].min(s.clearance.row(4)[1]));
    assert!(Quantity::Objective.axis_label().contains("objective"));
}

#[test]
fn bad_input_is_a_typed_error() {
    let (series, info) = record_support::synthetic(10);
    let dir = scratch("bad");
    let mut s = series.clone();
    s.e.data.truncate(27);
    assert!(matches!(write_plots(&s, &info, &dir), Err(SimError::SeriesLength { what: "e", .. })));
    let mut s = series.clone();
    s.x.width = 2;
    s.x.data.truncate(20);
    assert!(matches!(write_plots(&s, &info, &dir), Err(SimError::SeriesShape(_))));
    // The output directory is an existing file.
    let file = dir.join("file");
    std::fs::write(&file, b"x").unwrap();
    assert!(matches!(write_plots(&series, &info, &file), Err(SimError::Write { .. })));
}

#[test]
fn plot_options_choose_figures_and_sizes() {
    let (series, info) = record_support::synthetic(500);
    let dir = scratch("options");
    let options = PlotOptions {
        size: (1000, 560),
        snapshot_size: (1500, 600),
        only: vec!["torques".into(), "snapshots".into(), "no_such_figure".into()],
    };
    let files = write_plots_with(&series, &info, &dir, &options).unwrap();
    let names: Vec<String> = files.iter().map(|p| p.file_stem().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["torques", "snapshots"]);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
    let (w, h, _, _) = inspect(&dir.join("torques.png"));
    assert_eq!((w, h), (1000, 560));
    let (w, h, ink, _) = inspect(&dir.join("snapshots.png"));
    assert_eq!((w, h), (1500, 600));
    assert!(ink > 0.02);
    let path = dir.join("cmp.png");
    plot_comparison_with(&[("a", &series)], Quantity::MinClearance, "clearance", &path, &options).unwrap();
    assert_eq!(inspect(&path).0, 1000);
    // Too small to lay out, or absurdly large: a typed error, and nothing written.
    for size in [(100, 600), (1000, 50), (20_000, 600)] {
        let bad = PlotOptions { size, ..PlotOptions::default() };
        let d = scratch("options-bad");
        assert!(
            matches!(write_plots_with(&series, &info, &d, &bad), Err(SimError::SeriesShape(m)) if m.contains("px"))
        );
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
        let bad = PlotOptions { snapshot_size: size, ..PlotOptions::default() };
        assert!(
            plot_comparison_with(&[("a", &series)], Quantity::Manipulability, "m", &d.join("m.png"), &bad).is_err()
        );
    }
}
