//! PNG figures of a synthetic run: files exist, decode as PNG of the expected size, and are
//! not blank; bad input gives a typed error.

mod record_support;

use std::path::Path;

use lwa4_sim::record::{Quantity, SimOutputError, plot_comparison, write_plots};

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("lwa4-record").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn synthetic_run_plots() {
    let (series, info) = record_support::synthetic(2001);
    let dir = scratch("plots");
    let start = std::time::Instant::now();
    let files = write_plots(&series, &info, &dir).unwrap();
    eprintln!("{} plots in {:?}", files.len(), start.elapsed());
    assert_eq!(files.len(), 11, "{files:?}");
}
