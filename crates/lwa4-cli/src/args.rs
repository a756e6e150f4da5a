//! The command line's grammar (clap): subcommands, flags, and the scenario overrides that
//! `run` and `show` share.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use lwa4_ctrl::{BiasModel, LimitsMode};
use lwa4_sim::{IntegratorKind, Overrides, PlantEngine};

use crate::names;

/// `lwa4`.
#[derive(Parser)]
#[command(
    name = "lwa4",
    version,
    about = "Self-motion control of redundant arms: the thesis's experiments on the SCHUNK LWA4"
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Settings of a scenario to change before it runs or is shown ([`Overrides`]: a longer
/// step raises the record interval to one step, as everywhere).
#[derive(Args)]
pub struct OverrideArgs {
    /// Integration step, s (default 0.001; the thesis's is 0.01).
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    /// Simulated time, s.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// The controller's model of the nonlinear terms N_c: gravity = G(q), the thesis's
    /// (§6.1); full = C(q, q̇) q̇ + G(q).
    #[arg(long, value_parser = names::parser::<BiasModel>())]
    pub model: Option<BiasModel>,
    /// Integration method: rk3 = Bogacki–Shampine RK3, fixed step (the thesis's); rk4 =
    /// classic RK4, fixed step; bs23 = adaptive Bogacki–Shampine 3(2).
    #[arg(long, value_parser = names::parser::<IntegratorKind>())]
    pub integrator: Option<IntegratorKind>,
    /// The physics that simulates the arm: lwa4 = eq. 5.8 by lwa4's own dynamics (the
    /// default); rapier = the arm as a rapier3d multibody, stepped at --dt with the
    /// controller held over each step.
    #[arg(long, value_parser = names::parser::<PlantEngine>())]
    pub plant: Option<PlantEngine>,
    /// Joint limits: measure = count violations only (the thesis's controller, the
    /// default); enforce = the controller keeps q̈ inside the position, velocity and
    /// acceleration limits and τ inside the effort limits (saturation in the null space,
    /// docs/design.md §13).
    #[arg(long, value_parser = names::parser::<LimitsMode>())]
    pub limits: Option<LimitsMode>,
}

impl OverrideArgs {
    /// The overrides these flags set.
    pub fn overrides(&self) -> Overrides {
        Overrides {
            dt: self.dt,
            duration: self.duration,
            model: self.model,
            integrator: self.integrator,
            plant: self.plant,
            limits: self.limits,
            ..Overrides::default()
        }
    }
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// List the built-in scenarios.
    List,
    /// Run a built-in scenario or a scenario file (.json or .toml).
    #[command(allow_negative_numbers = true)]
    Run {
        /// A name from `lwa4 list`, or a scenario file.
        scenario: String,
        /// Settings to change.
        #[command(flatten)]
        overrides: OverrideArgs,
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
    /// Print a scenario as JSON (or TOML), to copy and edit, with any overrides applied.
    #[command(allow_negative_numbers = true)]
    Show {
        /// A name from `lwa4 list`, or a scenario file.
        scenario: String,
        /// Settings to change.
        #[command(flatten)]
        overrides: OverrideArgs,
        /// TOML instead of JSON.
        #[arg(long, conflicts_with = "json")]
        toml: bool,
        /// JSON (the default).
        #[arg(long)]
        json: bool,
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
    /// Run a sweep file (a base scenario and its axes, .json or .toml) on every core:
    /// DIR/runs.csv (inputs, metrics and error of every run) and summary plots.
    Sweep {
        /// The sweep file.
        file: PathBuf,
        /// Output directory.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Worker threads (default: every core).
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Complete the sweep an interrupted run left in DIR.
        #[arg(long)]
        resume: bool,
        /// Most runs per chunk written at once (what an interruption can lose per worker).
        #[arg(long, value_name = "N", default_value_t = 16)]
        chunk: usize,
        /// Do not draw the summary plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Print the built-in LWA4 as URDF.
    Urdf,
    /// Load a URDF file and say what the loader made of it: the chain found, its joints,
    /// limits and <dynamics>, the links merged into each body, the joints locked and the
    /// subtrees dropped (with their mass), warnings.
    UrdfInfo {
        /// The URDF file.
        file: PathBuf,
        /// Base link of the chain (default: the root link).
        #[arg(long)]
        base: Option<String>,
        /// Tip link of the chain (default: the only leaf below the base).
        #[arg(long)]
        tip: Option<String>,
        /// Lock a joint at a position (rad or m): NAME=VALUE, repeatable (default: every
        /// joint off the chain at 0; a chain joint listed becomes fixed).
        #[arg(long, value_name = "NAME=VALUE")]
        lock: Vec<String>,
        /// Leave out subtrees hanging off the chain through moving joints instead of
        /// locking and merging them.
        #[arg(long)]
        drop_locked: bool,
        /// The link geometry for clearances: the URDF's <collision> primitives where a
        /// body has them, or capsules everywhere (the scenario's robot.clearance_geometry).
        #[arg(long, value_parser = names::parser::<lwa4_kin::ClearanceGeometry>(), default_value = "primitives")]
        clearance_geometry: lwa4_kin::ClearanceGeometry,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
}
