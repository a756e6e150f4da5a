//! The progress bar of a long run: on stderr, and only after a second and only on a
//! terminal, so quick runs and pipes see nothing.

use std::io::IsTerminal;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use lwa4_sim::{RunResult, Scenario, SimError};

/// A progress bar on stderr that appears only after a second and only on a terminal.
pub struct Progress {
    bar: ProgressBar,
    started: Instant,
    shown: bool,
    terminal: bool,
}

impl Progress {
    /// A hidden bar labelled `label`.
    pub fn new(label: &str) -> Progress {
        let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed}") {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(label.to_string());
        Progress { bar, started: Instant::now(), shown: false, terminal: std::io::stderr().is_terminal() }
    }

    /// Moves the bar to `fraction` (0–1) of the run, showing it once a second has passed.
    pub fn update(&mut self, fraction: f64) {
        if !self.shown && self.terminal && self.started.elapsed() > Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        self.bar.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
    }

    /// Removes the bar.
    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}

/// Runs `s` with a progress bar; stops with [`SimError::Interrupted`] once `stop` is set
/// (by the Ctrl-C handler).
pub fn run_with_bar(s: &Scenario, stop: &AtomicBool) -> Result<RunResult, SimError> {
    let mut progress = Progress::new(&s.name);
    let result = lwa4_sim::run_until(s, &mut |f| progress.update(f), stop);
    progress.finish();
    result
}
