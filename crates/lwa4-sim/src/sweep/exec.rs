//! Running a sweep into a directory, in chunks, resumably.
//!
//! ```text
//! DIR/sweep.json              the sweep, self-contained (Sweep::to_json): what a resume checks against
//! DIR/chunks/rows_F_N.csv     the rows of runs F .. F+N, each chunk written whole (temp + rename)
//! DIR/runs.csv                the whole table, in index order, once every run is done
//! DIR/*.png                   the summary figures (plots::write_summary)
//! ```
//!
//! The runs are split into chunks that rayon runs in parallel, each chunk's runs one after
//! another; a chunk's rows are written only when the chunk is done, atomically. A sweep
//! stopped at any point — the `stop` flag (a signal handler sets it; the chunks in
//! flight are finished), a kill, a crash — leaves only whole chunks: a consistent partial
//! table, which [`run_to_dir`] with `resume` completes by running the runs no chunk
//! holds. Chunking does not change any row (every run is a function of the sweep and its
//! index), so a resumed table is the uninterrupted one, bit for bit (the timing columns
//! aside).

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::table::{csv, parse, write_atomic};
use super::{Row, Sweep};
use crate::error::{Result, SimError};

/// How [`run_to_dir`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExecOptions {
    /// Most runs per chunk (default 16): the most a stop loses per worker.
    pub chunk: usize,
    /// Complete the sweep already in the directory instead of refusing to overwrite it.
    pub resume: bool,
    /// Draw the summary figures when the table is complete.
    pub plots: bool,
}

impl Default for ExecOptions {
    fn default() -> Self {
        ExecOptions { chunk: 16, resume: false, plots: true }
    }
}

/// What [`run_to_dir`] did.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Every row there is, in index order (all of them when `complete`).
    pub rows: Vec<Row>,
    /// Runs run now.
    pub ran: usize,
    /// Runs found done in the directory (resume).
    pub resumed: usize,
    /// Every run is done and `runs.csv` written.
    pub complete: bool,
    /// `DIR/runs.csv` (written only when complete).
    pub table: PathBuf,
    /// The summary figures.
    pub plots: Vec<PathBuf>,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> SimError + '_ {
    move |source| SimError::Write { path: path.to_path_buf(), source }
}

/// The chunk files in `chunks` (leftover temporary files of a killed writer are removed).
fn chunk_files(chunks: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    if !chunks.exists() {
        return Ok(out);
    }
    for entry in std::fs::read_dir(chunks).map_err(io(chunks))? {
        let p = entry.map_err(io(chunks))?.path();
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if name.starts_with('.') && name.ends_with(".tmp") {
            std::fs::remove_file(&p).map_err(io(&p))?;
        } else if name.starts_with("rows_") && name.ends_with(".csv") {
            out.push(p);
        }
    }
    out.sort();
    Ok(out)
}

/// Runs `sweep` into `dir` (layout in the [module docs](self)) on the current rayon pool,
/// calling `progress(done, total)` after every run (`done` counts resumed runs too) and
/// stopping, after the chunks in flight, once `stop` is set.
///
/// # Errors
/// [`SimError::Sweep`] when `dir` holds a sweep and `resume` is off, or holds another
/// sweep; [`SimError::Parse`] for a damaged chunk; write errors. A failed *run* is not an
/// error: it is its row's.
pub fn run_to_dir(
    sweep: &Sweep,
    dir: &Path,
    options: &ExecOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
    stop: &AtomicBool,
) -> Result<Outcome> {
    let chunks = dir.join("chunks");
    std::fs::create_dir_all(&chunks).map_err(io(&chunks))?;
    let spec_path = dir.join("sweep.json");
    let text = sweep.to_json()? + "\n";
    let err = |reason: String| SimError::Sweep { what: dir.display().to_string(), reason };
    if spec_path.exists() {
        if !options.resume {
            return Err(err("holds a sweep already: resume it (--resume) or choose another output directory".into()));
        }
        let old = std::fs::read_to_string(&spec_path).map_err(io(&spec_path))?;
        if old != text {
            return Err(
                err("holds a different sweep (its sweep.json differs): choose another output directory".into()),
            );
        }
    } else {
        write_atomic(&spec_path, text.as_bytes())?;
    }
    let columns = sweep.columns();
    let total = sweep.len();
    let mut done = vec![false; total];
    let mut rows: Vec<Row> = Vec::new();
    for file in chunk_files(&chunks)? {
        let body = std::fs::read_to_string(&file).map_err(io(&file))?;
        for r in parse(&body, &columns, &file.display().to_string())? {
            if r.index >= total || done[r.index] {
                return Err(err(format!("{}: run {} is out of range or in two chunks", file.display(), r.index)));
            }
            done[r.index] = true;
            rows.push(r);
        }
    }
    let resumed = rows.len();
    let todo: Vec<usize> = (0..total).filter(|&i| !done[i]).collect();
    // Enough chunks to keep every worker busy, none larger than asked.
    let per = todo.len().div_ceil(rayon::current_num_threads() * 4).clamp(1, options.chunk.max(1));
    let counter = std::sync::atomic::AtomicUsize::new(resumed);
    progress(resumed, total);
    let fresh = Mutex::new(Vec::with_capacity(todo.len()));
    todo.par_chunks(per).with_max_len(1).try_for_each(|chunk| -> Result<()> {
        if stop.load(Ordering::Relaxed) {
            return Ok(());
        }
        let out: Vec<Row> = chunk
            .iter()
            .map(|&i| {
                let r = sweep.run_one(i);
                progress(counter.fetch_add(1, Ordering::Relaxed) + 1, total);
                r
            })
            .collect();
        let path = chunks.join(format!("rows_{:012}_{}.csv", chunk[0], chunk.len()));
        write_atomic(&path, csv(&columns, &out).as_bytes())?;
        fresh.lock().map_err(|_| err("a worker panicked".into()))?.extend(out);
        Ok(())
    })?;
    let fresh = fresh.into_inner().map_err(|_| err("a worker panicked".into()))?;
    let ran = fresh.len();
    rows.extend(fresh);
    rows.sort_by_key(|r| r.index);
    let complete = rows.len() == total;
    let table = dir.join("runs.csv");
    let mut plots = Vec::new();
    if complete {
        write_atomic(&table, csv(&columns, &rows).as_bytes())?;
        if options.plots {
            plots = super::plots::write_summary(sweep, &rows, dir)?;
        }
    }
    Ok(Outcome { rows, ran, resumed, complete, table, plots })
}
