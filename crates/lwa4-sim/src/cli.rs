//! The `lwa4` command line (feature `cli`, on by default): run the thesis's experiments.
//!
//! ```text
//! lwa4 list                         the built-in scenarios
//! lwa4 run impact_max               run one, print its metrics, write out/impact_max/
//! lwa4 run my.json --dt 0.01        a scenario file, with overrides
//! lwa4 show impact_max > my.json    a scenario as JSON, to copy and edit
//! lwa4 reproduce                    all eight, and docs/reproduction.md with its figures
//! lwa4 urdf > lwa4.urdf             the built-in arm as URDF
//! ```
//!
//! The binary itself lives in the root package `lwa4` (`src/bin/lwa4.rs`, one line calling
//! [`main`]), so from the repository root `cargo run --release -- list` and
//! `cargo install --path .` work; this crate only holds the implementation, behind the
//! `cli` feature, so that library users (the Python module) can turn clap and indicatif
//! off. With the `live` feature as well, `lwa4 run NAME --live` streams the run to the
//! Foxglove app.
//!
//! Errors are one line on stderr and exit code 2, never a backtrace.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use lwa4_ctrl::BiasModel;

use crate::{IntegratorKind, SaveOptions, Scenario, SimError, reproduce};

#[derive(Parser)]
#[command(
    name = "lwa4",
    version,
    about = "Self-motion control of redundant arms: the thesis's experiments on the SCHUNK LWA4"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Model {
    /// N_c = G(q), the thesis's (§6.1).
    Gravity,
    /// N_c = C(q, q̇) q̇ + G(q).
    Full,
}

#[derive(Clone, Copy, ValueEnum)]
enum Integrator {
    /// Bogacki–Shampine RK3, fixed step (the thesis's).
    Rk3,
    /// Classic RK4, fixed step.
    Rk4,
    /// Adaptive Bogacki–Shampine 3(2).
    Bs23,
}

#[derive(Subcommand)]
enum Command {
    /// List the built-in scenarios.
    List,
    /// Run a built-in scenario or a scenario file (.json or .toml).
    #[command(allow_negative_numbers = true)]
    Run {
        /// A name from `lwa4 list`, or a scenario file.
        scenario: String,
        /// Integration step, s (default 0.001; the thesis's is 0.01).
        #[arg(long, value_name = "S")]
        dt: Option<f64>,
        /// Simulated time, s.
        #[arg(long, value_name = "S")]
        duration: Option<f64>,
        /// The controller's model of the nonlinear terms N_c.
        #[arg(long, value_enum)]
        model: Option<Model>,
        /// Integration method.
        #[arg(long, value_enum)]
        integrator: Option<Integrator>,
        /// Output directory (default `out/<name>`).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Do not write run.mcap.
        #[arg(long)]
        no_mcap: bool,
        /// Do not write the PNG plots.
        #[arg(long)]
        no_plots: bool,
        /// Print the metrics as JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Stream the run to the Foxglove app (websocket, ws://127.0.0.1:PORT) at real-time
        /// speed while it runs (built with the `live` feature).
        #[cfg(feature = "live")]
        #[arg(long)]
        live: bool,
        /// Port of the live view.
        #[cfg(feature = "live")]
        #[arg(long, default_value_t = 8765)]
        port: u16,
    },
    /// Print a scenario as JSON (or TOML), to copy and edit.
    Show {
        /// A name from `lwa4 list`, or a scenario file.
        scenario: String,
        /// TOML instead of JSON.
        #[arg(long)]
        toml: bool,
    },
    /// Run every experiment and write the reproduction report (its figures beside it, in
    /// the directory named like the report without `.md`; every run's files under --out).
    #[command(allow_negative_numbers = true)]
    Reproduce {
        /// Where the runs' files go.
        #[arg(long, value_name = "DIR", default_value = "out")]
        out: PathBuf,
        /// The Markdown report.
        #[arg(long, value_name = "FILE", default_value = "docs/reproduction.md")]
        report: PathBuf,
        /// Integration step for every run, s.
        #[arg(long, value_name = "S")]
        dt: Option<f64>,
        /// Do not write the MCAP recordings.
        #[arg(long)]
        no_mcap: bool,
        /// Do not draw plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Print the built-in LWA4 as URDF.
    Urdf,
}

/// A progress bar on stderr that appears only after a second and only on a terminal.
struct Progress {
    bar: ProgressBar,
    started: Instant,
    shown: bool,
    terminal: bool,
}

impl Progress {
    fn new(label: &str) -> Progress {
        let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed}") {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(label.to_string());
        Progress { bar, started: Instant::now(), shown: false, terminal: std::io::stderr().is_terminal() }
    }

    fn update(&mut self, fraction: f64) {
        if !self.shown && self.terminal && self.started.elapsed() > Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        self.bar.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
    }

    fn finish(self) {
        self.bar.finish_and_clear();
    }
}

/// Runs `s` with a progress bar.
fn run_with_bar(s: &Scenario) -> Result<crate::RunResult, SimError> {
    let mut progress = Progress::new(&s.name);
    let result = crate::run_with_progress(s, &mut |f| progress.update(f));
    progress.finish();
    result
}

/// Runs `s` at real-time speed, publishing every recorded sample to the Foxglove app.
#[cfg(feature = "live")]
fn run_live(s: &Scenario, port: u16) -> Result<crate::RunResult, SimError> {
    let mut sim = crate::Simulation::new(s)?;
    let mut view = crate::record::live::LiveView::start("127.0.0.1", port, sim.info())?;
    eprintln!("live view: connect the Foxglove app to ws://127.0.0.1:{} (Ctrl-C stops)", view.port());
    let started = Instant::now();
    let mut published = 0;
    loop {
        let more = sim.step()?;
        while published < sim.series().len() {
            // Real time: wait until the wall clock reaches the sample's time.
            let t = sim.series().t[published];
            let wait = Duration::from_secs_f64(t).saturating_sub(started.elapsed());
            std::thread::sleep(wait);
            view.publish(sim.series(), published)?;
            published += 1;
        }
        if !more {
            break;
        }
    }
    view.stop();
    Ok(sim.finish())
}

/// Writes `text` to stdout; a closed pipe (`lwa4 urdf | head`) is not an error.
fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|_| out.flush());
}

macro_rules! say {
    ($($arg:tt)*) => { emit(&format!("{}\n", format_args!($($arg)*))) };
}

/// A built-in scenario or a file, with one `warning:` line on stderr per old spelling the
/// file used ([`Scenario::deprecations`]).
fn resolve(name_or_path: &str) -> Result<Scenario, SimError> {
    let s = Scenario::resolve(name_or_path)?;
    for note in s.deprecations() {
        eprintln!("warning: {note}");
    }
    Ok(s)
}

fn run(command: Command) -> Result<(), SimError> {
    match command {
        Command::List => {
            for name in crate::BUILTIN {
                let s = Scenario::builtin(name)?;
                say!("{name:<18} {}", s.description);
            }
        }
        #[cfg_attr(not(feature = "live"), allow(unused_variables))]
        Command::Run {
            scenario,
            dt,
            duration,
            model,
            integrator,
            out,
            no_mcap,
            no_plots,
            json,
            #[cfg(feature = "live")]
            live,
            #[cfg(feature = "live")]
            port,
        } => {
            let mut s = resolve(&scenario)?;
            if let Some(dt) = dt {
                s.sim.dt = dt;
                if dt.is_finite() && dt > 0.0 {
                    s.sim.record_interval = s.sim.record_interval.max(dt);
                }
            }
            if let Some(d) = duration {
                s.sim.duration = d;
            }
            if let Some(m) = model {
                s.controller.model = match m {
                    Model::Gravity => BiasModel::Gravity,
                    Model::Full => BiasModel::Full,
                };
            }
            if let Some(i) = integrator {
                s.sim.integrator = match i {
                    Integrator::Rk3 => IntegratorKind::Rk3,
                    Integrator::Rk4 => IntegratorKind::Rk4,
                    Integrator::Bs23 => IntegratorKind::Bs23,
                };
            }
            s.validate()?;
            #[cfg(feature = "live")]
            let result = if live { run_live(&s, port)? } else { run_with_bar(&s)? };
            #[cfg(not(feature = "live"))]
            let result = run_with_bar(&s)?;
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&s.name));
            let saved = crate::save(&result, &s, &dir, &SaveOptions { mcap: !no_mcap, plots: !no_plots })?;
            if json {
                let text = serde_json::to_string_pretty(&result.metrics)
                    .map_err(|e| SimError::Parse { what: "metrics (to JSON)".into(), reason: e.to_string() })?;
                say!("{text}");
            } else {
                emit(&result.metrics.table());
                say!(
                    "  wrote {} ({} plots{})",
                    saved.dir.display(),
                    saved.plots.len(),
                    if saved.mcap.is_some() { ", run.mcap" } else { "" }
                );
            }
        }
        Command::Show { scenario, toml } => {
            let s = resolve(&scenario)?;
            say!("{}", if toml { s.to_toml()? } else { s.to_json()? });
        }
        Command::Reproduce { out, report, dt, no_mcap, no_plots } => {
            let adjust = |s: &mut Scenario| {
                if let Some(dt) = dt {
                    s.sim.dt = dt;
                    if dt.is_finite() && dt > 0.0 {
                        s.sim.record_interval = s.sim.record_interval.max(dt);
                    }
                }
            };
            let started = Instant::now();
            let repro = reproduce::run_all(&adjust)?;
            reproduce::write_report(&repro, &out, &report, &SaveOptions { mcap: !no_mcap, plots: !no_plots })?;
            for e in &repro.runs {
                let m = &e.result.metrics;
                say!(
                    "{:<22} max |e| {:8.3} mm  max ‖q̇‖ {:6.3} rad/s  {:.3} s",
                    e.scenario.name,
                    m.max_abs_error_m.max_axis() * 1e3,
                    m.max_joint_speed.overall,
                    m.wall_time_s
                );
            }
            let figures = if no_plots {
                String::new()
            } else {
                format!(" (figures in {}/)", reproduce::figure_dir(&report).display())
            };
            say!(
                "wrote {}{figures} and {}/ in {:.1} s",
                report.display(),
                out.display(),
                started.elapsed().as_secs_f64()
            );
        }
        Command::Urdf => emit(&lwa4_kin::Robot::lwa4().to_urdf()),
    }
    Ok(())
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Parses the command line (`std::env::args`), runs the subcommand and returns the exit
/// code: success, or 2 after one line on stderr for bad arguments, bad input or a failed run.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                let _ = e.print();
                return ExitCode::from(2);
            }
            // One line: clap's first line ("error: …"), without the usage block.
            let text = e.render().to_string();
            let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("error: invalid arguments");
            eprintln!("{} (see lwa4 --help)", first.trim_end());
            return ExitCode::from(2);
        }
    };
    // A panic is a bug; still, the user sees one line and exit code 2, no backtrace.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        eprintln!("error: internal error (please report): {}", one_line(&msg));
    }));
    match std::panic::catch_unwind(|| run(cli.command)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("error: {}", one_line(&e.to_string()));
            ExitCode::from(2)
        }
        Err(_) => ExitCode::from(2),
    }
}
