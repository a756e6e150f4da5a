//! `lwa4 sweep FILE --out DIR`: a sweep on this machine's cores (rayon), with a progress
//! bar (rate and ETA), resumable ([`lwa4_sim::sweep::exec`]).
//!
//! Ctrl-C stops the sweep after the chunks in flight (a second Ctrl-C exits at once; the
//! chunks already written stay whole either way): the directory then holds a consistent
//! partial table, and the same command with `--resume` runs what is missing. The exit code
//! of an interrupted sweep is 130, as a shell reports a process SIGINT ended.

use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use lwa4_sim::SimError;
use lwa4_sim::sweep::Sweep;
use lwa4_sim::sweep::exec::{ExecOptions, run_to_dir};

/// How the sweep ended.
pub enum SweepEnd {
    /// Every run is done; the message to print.
    Complete(String),
    /// Stopped by Ctrl-C; the message for stderr.
    Interrupted(String),
}

/// Runs the sweep `file` into `out` with `jobs` workers (None: all cores).
pub fn sweep(
    file: &Path,
    out: &Path,
    jobs: Option<usize>,
    resume: bool,
    chunk: usize,
    plots: bool,
) -> Result<SweepEnd, SimError> {
    let sweep = Sweep::load(file)?;
    let threads = jobs.unwrap_or(0);
    if jobs == Some(0) {
        return Err(SimError::Sweep { what: "--jobs".into(), reason: "must be at least 1".into() });
    }
    if chunk == 0 {
        return Err(SimError::Sweep { what: "--chunk".into(), reason: "must be at least 1".into() });
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimError::Sweep { what: "--jobs".into(), reason: e.to_string() })?;
    let bar = ProgressBar::with_draw_target(Some(sweep.len() as u64), ProgressDrawTarget::hidden());
    if std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::stderr());
    }
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} runs  {per_sec}  elapsed {elapsed}  eta {eta}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(sweep.spec().name.clone());
    // Without a handler SIGINT ends the process as usual, which still leaves only whole chunks.
    let stop = crate::interrupt_flag();
    let started = Instant::now();
    let options = ExecOptions { chunk, resume, plots };
    let outcome = pool.install(|| run_to_dir(&sweep, out, &options, &|done, _| bar.set_position(done as u64), &stop));
    bar.finish_and_clear();
    let outcome = outcome?;
    let failed = outcome.rows.iter().filter(|r| r.error.is_some()).count();
    let secs = started.elapsed().as_secs_f64();
    let rate = if secs > 0.0 { outcome.ran as f64 / secs } else { 0.0 };
    let summary = format!(
        "{} of {} runs done ({} now, {} resumed; {failed} failed) in {secs:.1} s, {rate:.1} runs/s on {} workers",
        outcome.rows.len(),
        sweep.len(),
        outcome.ran,
        outcome.resumed,
        pool.current_num_threads()
    );
    if outcome.complete {
        Ok(SweepEnd::Complete(format!(
            "{summary}\nwrote {} and {} plots in {}",
            outcome.table.display(),
            outcome.plots.len(),
            out.display()
        )))
    } else if stop.load(Ordering::Relaxed) {
        Ok(SweepEnd::Interrupted(format!(
            "interrupted: {summary}; the rows so far are in {}/chunks/; `lwa4 sweep {} --out {} --resume` completes it",
            out.display(),
            file.display(),
            out.display()
        )))
    } else {
        Err(SimError::Sweep { what: out.display().to_string(), reason: format!("incomplete: {summary}") })
    }
}
