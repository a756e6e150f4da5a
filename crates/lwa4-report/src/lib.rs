//! # lwa4-report: `lwa4 reproduce`, every experiment of thesis §6.3 next to what the thesis reports
//!
//! | concern | where |
//! |---|---|
//! | the runs: the eight experiments, their baselines, the free-motion study | this module: [`run_all`] |
//! | the thesis's claims and when each holds, as data | `claims.toml`, read by [`claims`] |
//! | why our free motion leaves the thesis's figures (prose over the study's numbers) | this module |
//! | the task-stack experiments, their baselines and their section | [`stacks`] |
//! | the thesis's runs on the real arm's limits (`NAME_limited`) and their section | this module: `limits_section` |
//! | the Markdown report and its figures | this module: [`write_report`] |
//!
//! [`run_all`] runs the eight built-in scenarios and the baselines the thesis compares
//! against, in parallel (rayon):
//!
//! - `free_motion_full` — free motion with `N_c = C q̇ + G` instead of the thesis's gravity
//!   only, to separate what the neglected Coriolis/centrifugal terms do;
//! - `<obstacle run>_free` — free self-motion measured against the same obstacles;
//! - `obstacle_moving_calm` — joint-motion minimisation (a calm arm that does not avoid)
//!   against the moving sphere;
//! - `NAME_limited` — each of the eight with the LWA4D's limits enforced;
//! - the task-stack experiments, their baselines and their `NAME_limited` runs
//!   ([`stacks::stack_scenarios`]);
//!
//! and the [`free_motion_study`]: free motion with every mass of controller and plant
//! scaled together, and along the reference slowed down ([`slowed_reference`]), which the
//! report's free-motion section reads to explain why our free self-motion leaves the
//! thesis's figures (where, how fast, how close to the singular stretch).
//!
//! [`write_report`] saves every run (metrics, scenario, plots, MCAP) under an output
//! directory (`out/`, not committed) and writes a Markdown report: per experiment a table
//! of the thesis's statements (docs/design.md §6, thesis §6.3 with figure numbers) and our figures,
//! each marked *holds* or *differs* — the rows are [`claims`]' table, evaluated against the
//! runs — and a few figures — the run's own and the thesis's
//! comparison figures (Figs. 6.10, 6.15, 6.20/6.26, clearances) — drawn smaller into a
//! directory beside the report (`docs/reproduction/`) and linked relative to it, so the
//! report and its figures are committed together and read on a fresh clone. It writes
//! files only; committing is left to the user.

#![warn(missing_docs)]

use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use rayon::prelude::*;

use lwa4_sim::impact::{IMPACT_BUILTIN, ImpactResult, ImpactSpec, plot_forces, run_impact, save_impact};
use lwa4_sim::record::{PlotOptions, Quantity, RunInfo, plot_comparison_with, write_plots_with};
use lwa4_sim::series::Series;
use lwa4_sim::{BUILTIN, Overrides, RunResult, SaveOptions, Scenario, SimError, Simulation, run, save};

pub mod claims;
pub mod error;
pub mod impact;
pub mod stacks;

pub use claims::Claims;
pub use error::{ReportError, Result};

/// One run of the reproduction.
#[derive(Debug, Clone)]
// Deliberate repetition: documented data fields; alike other structs in shape only, no shared logic.
pub struct Experiment {
    /// What ran.
    pub scenario: Scenario,
    /// What came out.
    pub result: RunResult,
}

/// All runs of the reproduction, by name.
#[derive(Debug, Clone)]
// Deliberate repetition: documented data fields; alike other structs in shape only, no shared logic.
pub struct Reproduction {
    /// The eight experiments, then the baselines.
    pub runs: Vec<Experiment>,
    /// The free-motion study ([`free_motion_study`]): why free self-motion diverges.
    pub study: Vec<StudyRun>,
    /// The impact experiments ([`lwa4_sim::impact`]: `impact_push`, `impact_strike`).
    pub impacts: Vec<ImpactResult>,
    /// Task-stack runs that failed (name, error): a stack or its free-motion baseline may
    /// diverge (at a coarse `--dt`, say), which the report states instead of failing.
    pub failed: Vec<(String, String)>,
}

/// One run of the free-motion study: the thesis's free-motion set-up with one thing changed.
#[derive(Debug, Clone)]
pub struct StudyRun {
    /// What changed, for the report.
    pub label: String,
    /// Every segment of the reference trajectory lasts this many times longer (1: the
    /// thesis's speed); the run lasts `20 λ` s.
    pub slowdown: f64,
    /// Every link mass and inertia of the controller's model and of the plant alike is
    /// scaled by this (1: the built-in arm's).
    pub mass_scale: f64,
    /// The scenario (for a mass scale ≠ 1 the robot is the built-in arm scaled, which the
    /// scenario's `robot` field cannot say).
    pub scenario: Scenario,
    /// What came out.
    pub result: RunResult,
}

/// The docs/design.md §5 reference trajectory with every segment `slowdown` times longer: the same
/// path, `slowdown` times slower (velocities ÷ λ, accelerations and the Coriolis and
/// centrifugal torques ÷ λ²).
pub fn slowed_reference(slowdown: f64) -> lwa4_ctrl::TrajectorySpec {
    use lwa4_ctrl::PathSegment;
    use lwa4_kin::math::Vec3;
    let d = |t: f64| t * slowdown;
    lwa4_ctrl::TrajectorySpec::Path {
        origin: None,
        segments: vec![
            PathSegment::Line { to: Vec3::new(0.0, 0.15, 0.0), duration: d(4.0) },
            PathSegment::Line { to: Vec3::new(0.0, 0.15, -0.15), duration: d(4.0) },
            PathSegment::Arc {
                center: Vec3::new(0.0, 0.0, -0.15),
                axis: Vec3::z(),
                angle: std::f64::consts::PI,
                duration: d(6.0),
            },
            PathSegment::Line { to: Vec3::new(0.0, -0.15, 0.0), duration: d(3.0) },
            PathSegment::Line { to: Vec3::new(0.0, 0.0, 0.0), duration: d(3.0) },
        ],
    }
}

/// A study run before it runs: label, slowdown, mass scale, scenario.
type StudyPlan = Vec<(String, f64, f64, Scenario)>;

fn study_plan(overrides: &Overrides) -> Result<StudyPlan> {
    let base = Scenario::builtin("free_motion")?;
    let mut plan = vec![];
    for mass_scale in [0.5, 3.7] {
        let mut s = base.clone();
        s.name = format!("free_motion_masses_{mass_scale}");
        s.description = format!("free self-motion, every mass of controller and plant × {mass_scale}");
        plan.push((format!("masses × {mass_scale} (controller and plant)"), 1.0, mass_scale, s));
    }
    for slowdown in [2.0, 4.0] {
        let mut s = base.clone();
        s.name = format!("free_motion_slow_{slowdown}");
        s.description = format!("free self-motion along the reference {slowdown} times slower");
        s.controller.trajectory = slowed_reference(slowdown);
        s.sim.duration = 20.0 * slowdown;
        plan.push((format!("reference {slowdown} × slower"), slowdown, 1.0, s));
    }
    for (_, _, _, s) in &mut plan {
        overrides.apply(s)?;
    }
    Ok(plan)
}

fn run_study(plan: StudyPlan) -> Result<Vec<StudyRun>> {
    plan.into_par_iter()
        .map(|(label, slowdown, mass_scale, scenario)| {
            let robot = scenario.robot.build()?;
            let robot = if mass_scale == 1.0 { robot } else { robot.with_scaled_masses(mass_scale)? };
            let result = Simulation::with_robot(&scenario, robot)?.run_to_end(&mut |_| {})?;
            Ok(StudyRun { label, slowdown, mass_scale, scenario, result })
        })
        .collect()
}

/// The free-motion study: the thesis's free-motion run (`N_c = G`) with every mass of
/// controller and plant scaled together by 0.5 and 3.7 (the neglected term enters the
/// closed loop as `M⁻¹ C q̇`, which a common mass scale leaves alone), and with the
/// reference 2 and 4 times slower (the Coriolis and centrifugal torques ¼ and 1/16 as large).
/// `overrides` are applied to each, as to [`scenarios`].
pub fn free_motion_study(overrides: &Overrides) -> Result<Vec<StudyRun>> {
    run_study(study_plan(overrides)?)
}

impl Reproduction {
    /// The run called `name`.
    pub fn get(&self, name: &str) -> Option<&Experiment> {
        self.runs.iter().find(|e| e.scenario.name == name)
    }

    /// The run called `name`, or [`ReportError::MissingRun`].
    pub fn run(&self, name: &str) -> Result<&Experiment> {
        self.get(name).ok_or_else(|| ReportError::MissingRun { name: name.to_string() })
    }

    /// The impact experiment called `name`, or [`ReportError::MissingRun`].
    pub fn impact(&self, name: &str) -> Result<&ImpactResult> {
        self.impacts
            .iter()
            .find(|i| i.spec.name == name)
            .ok_or_else(|| ReportError::MissingRun { name: name.to_string() })
    }
}

/// The scenarios [`run_all`] runs: the built-ins, then the baselines (module docs).
/// `overrides` are applied to each (e.g. a step from the command line, `lwa4 reproduce --dt`).
pub fn scenarios(overrides: &Overrides) -> Result<Vec<Scenario>> {
    let mut list = BUILTIN.iter().map(|n| Scenario::builtin(n)).collect::<Result<Vec<_>, SimError>>()?;
    let mut full = Scenario::builtin("free_motion")?;
    full.name = "free_motion_full".into();
    full.description = "free self-motion with N_c = C q̇ + G (the full bias, not the thesis's gravity only)".into();
    full.controller.model = lwa4_ctrl::BiasModel::Full;
    list.push(full);
    for name in ["obstacle_one", "obstacle_two", "obstacle_moving"] {
        list.push(Scenario::builtin(name)?.free_motion_baseline());
    }
    let moving = Scenario::builtin("obstacle_moving")?;
    let mut calm = Scenario::builtin("joint_motion_min")?;
    calm.name = "obstacle_moving_calm".into();
    calm.description = "joint-motion minimisation (no avoidance) with the moving sphere of obstacle_moving".into();
    calm.controller.clearance = moving.obstacle_scene();
    list.push(calm);
    // Every thesis experiment again on the real LWA4D's limits, enforced (issue 12).
    for name in BUILTIN {
        list.push(Scenario::builtin(name)?.limited());
    }
    for s in &mut list {
        overrides.apply(s)?;
    }
    Ok(list)
}

/// The task-stack experiments and their baselines ([`stacks::stack_scenarios`]) with
/// `overrides` applied; [`run_all`] runs them beside [`scenarios`], and a failure is
/// reported, not fatal.
pub fn stack_scenarios(overrides: &Overrides) -> Result<Vec<Scenario>> {
    let mut list = stacks::stack_scenarios()?;
    for s in &mut list {
        overrides.apply(s)?;
    }
    Ok(list)
}

/// Runs every scenario of [`scenarios`] and the [`free_motion_study`] in parallel.
///
/// The claims table is read first, so a bad row fails before anything runs.
pub fn run_all(overrides: &Overrides) -> Result<Reproduction> {
    Claims::builtin()?;
    let list = scenarios(overrides)?;
    let stack_list = stack_scenarios(overrides)?;
    let plan = study_plan(overrides)?;
    let impacts: Vec<ImpactSpec> =
        IMPACT_BUILTIN.iter().map(|n| ImpactSpec::builtin(n)).collect::<std::result::Result<_, SimError>>()?;
    let ((runs, study), impacts) = rayon::join(
        || {
            rayon::join(
                || {
                    list.into_par_iter()
                        .map(|scenario| run(&scenario).map(|result| Experiment { scenario, result }))
                        .collect::<std::result::Result<Vec<_>, SimError>>()
                },
                || run_study(plan),
            )
        },
        || impacts.par_iter().map(|s| run_impact(s, overrides)).collect::<std::result::Result<Vec<_>, SimError>>(),
    );
    let mut runs = runs?;
    let mut failed = Vec::new();
    let stacks: Vec<_> = stack_list.into_par_iter().map(|scenario| (run(&scenario), scenario)).collect();
    for (result, scenario) in stacks {
        match result {
            Ok(result) => runs.push(Experiment { scenario, result }),
            Err(e) => failed.push((scenario.name, e.to_string())),
        }
    }
    Ok(Reproduction { runs, study: study?, impacts: impacts?, failed })
}

/// The "hard limits" section: each thesis run beside its `_limited` variant — the limit
/// violations the plant measured, the tracking error, and how far and how long saturation
/// in the null space scaled the task and the subtask (`lwa4_sim::metrics::EnforcedLimitsMetrics`).
fn limits_section(r: &Reproduction) -> Result<String> {
    let mut md = String::new();
    let _ = writeln!(md, "## Hard limits: the thesis's experiments on the real LWA4D's limits\n");
    let _ = writeln!(
        md,
        "The thesis ignores joint limits, and most of its runs ask the LWA4D for joint speeds it does not have. \
         `NAME_limited` is the same run with the arm's position, velocity and acceleration limits enforced by \
         saturation in the null space (Flacco, De Luca & Khatib 2015; docs/design.md §13): the controller keeps \
         its commanded q̈ inside the box those limits leave for the next step, the subtask gives way first \
         (scale s_N) and the task is slowed (scale s) only when nothing else is left. A limited run uses the \
         full model N_c = C q̇ + G: the limits hold exactly only when the commanded q̈ is the plant's, which the \
         thesis's N_c = G (Coriolis terms neglected) is not — so its tracking error is also the full model's \
         (compare `free_motion_full` above). The plant clamps nothing; violations are counted at every \
         integration step against the same limits, with no tolerance (any excess counts). *steps over* is \
         position / velocity / effort steps; *s < 1* is the simulated time the task was slowed, i.e. the tool \
         fell behind its reference.\n"
    );
    let _ = writeln!(
        md,
        "| run | steps over, thesis | steps over, limited | max ‖e‖ (mm), thesis | max ‖e‖ (mm), limited | min s | mean s | s < 1 (s) | mean s_N | s_N < 1 (s) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    let over = |m: &lwa4_sim::Metrics| {
        let l = &m.limit_violations;
        format!("{} / {} / {}", l.position.steps, l.velocity.steps, l.effort.steps)
    };
    for name in BUILTIN {
        let free = &r.run(name)?.result.metrics;
        let limited = &r.run(&format!("{name}{}", lwa4_sim::LIMITED_SUFFIX))?.result.metrics;
        let Some(e) = &limited.enforced_limits else {
            return Err(ReportError::Claim {
                row: "hard limits".into(),
                reason: format!("{name}{} enforces no limits", lwa4_sim::LIMITED_SUFFIX),
            });
        };
        let _ = writeln!(
            md,
            "| `{name}` | {} | {} | {:.3} | {:.3} | {:.3} | {:.4} | {:.2} | {:.4} | {:.2} |",
            over(free),
            over(limited),
            free.max_abs_error_m.norm * 1e3,
            limited.max_abs_error_m.norm * 1e3,
            e.task_scale_min,
            e.task_scale_mean,
            e.task_scaled_time_s,
            e.subtask_scale_mean,
            e.subtask_scaled_time_s
        );
    }
    let _ = writeln!(
        md,
        "\nEach limited run's full output, with its joint plots showing the limits and `limits_scale.png` \
         (s and s_N over time), is in the run directory of `lwa4 reproduce`; `lwa4 run NAME_limited` runs one.\n"
    );
    Ok(md)
}

/// `path` relative to the directory `base` (both relative to the same working directory,
/// or both absolute), with `/` separators for Markdown links.
fn relative(path: &Path, base: &Path) -> String {
    let abs = |p: &Path| -> PathBuf {
        let p = if p.is_absolute() { p.to_path_buf() } else { std::env::current_dir().unwrap_or_default().join(p) };
        let mut out = PathBuf::new();
        for c in p.components() {
            match c {
                Component::ParentDir => {
                    out.pop();
                }
                Component::CurDir => {}
                other => out.push(other),
            }
        }
        out
    };
    let (p, b) = (abs(path), abs(base));
    let pc: Vec<_> = p.components().collect();
    let bc: Vec<_> = b.components().collect();
    let common = pc.iter().zip(&bc).take_while(|(a, b)| a == b).count();
    let mut parts: Vec<String> = std::iter::repeat_n("..".to_string(), bc.len() - common).collect();
    parts.extend(pc[common..].iter().map(|c| c.as_os_str().to_string_lossy().into_owned()));
    parts.join("/")
}

/// The thesis's error bound for free motion, m (Fig. 6.4; the bound of the table's
/// `free_motion / max tracking error per axis` row): where the error onset is.
const THESIS_ERROR_BOUND: f64 = 0.5e-3;
/// The thesis's largest free-motion joint speed, rad/s (Fig. 6.5; the bound of the table's
/// `free_motion / max joint speed` row, without its tolerance): where the speed onset is.
const THESIS_SPEED: f64 = 1.2;
/// Path time of the reference's first corner, s (docs/design.md §5).
const FIRST_CORNER: f64 = 4.0;
/// Two slowed-down runs leave the thesis's speed "at the same point of the path" when their
/// onsets (path time) are within this fraction of the thesis-speed run's (ours: the onsets
/// differ by far less, 10.03 s at every speed).
const SAME_PLACE: f64 = 0.05;
/// ... and have "the same null-space motion" when λ‖P q̇‖ at the first corner is within
/// this fraction of the thesis-speed run's (ours: 0.1115 vs 0.1116 rad/s).
const SAME_NULL_SPEED: f64 = 0.01;
/// Joint positions within this, rad, of the thesis's set-up are reported as "nothing"
/// changed by a common mass scale (round-off; otherwise "little").
const SAME_POSITION: f64 = 1e-9;

/// How and when one free-motion run leaves the thesis's figures. Times are path times
/// `t / λ` (the same point of the reference path whatever its speed).
#[derive(Debug, Clone, Copy)]
struct Divergence {
    /// First `‖e‖ > 0.5 mm`.
    onset_error: Option<f64>,
    /// First `λ ‖q̇‖ > 1.2 rad/s` (the thesis's peak speed, scaled with the path's speed).
    onset_speed: Option<f64>,
    /// Largest `‖e‖`, m, and `‖q̇‖`, rad/s.
    max_error: f64,
    max_speed: f64,
    /// Largest Coriolis and centrifugal torque `‖C(q, q̇) q̇‖`, N·m, up to the error onset
    /// (over the whole run without one).
    coriolis_before: f64,
    /// Smallest singular value of the position Jacobian at the error onset, m.
    sigma_at_onset: Option<f64>,
    /// Smallest singular value over the run, m, and when (path time).
    sigma_min: (f64, f64),
    /// Null-space speed in path-time units, `λ ‖P q̇‖ = λ ‖ė_N‖` (free self-motion has
    /// `ė_N = −P q̇`), at the first corner of the path (path time 4 s, where the task
    /// velocity is zero), rad/s.
    null_speed_corner: Option<f64>,
}

/// `σ_min` of the 3 × n position Jacobian: √ of the smallest eigenvalue of `J Jᵀ`.
fn sigma_min(robot: &lwa4_kin::Robot, ws: &mut lwa4_kin::Workspace, q: &[f64]) -> Result<f64> {
    let a = lwa4_kin::math::jjt(lwa4_kin::tool_jacobian(robot, ws, q)?);
    Ok(a.symmetric_eigenvalues().min().max(0.0).sqrt())
}

/// Reads the [`Divergence`] figures off a recorded run of `robot` (every recorded sample).
fn divergence(series: &Series, robot: &lwa4_kin::Robot, slowdown: f64) -> Result<Divergence> {
    let mut ws = lwa4_kin::Workspace::new(robot);
    let (mut onset_error, mut onset_speed, mut sigma_at_onset) = (None, None, None);
    let (mut max_error, mut max_speed, mut coriolis_before) = (0.0f64, 0.0f64, 0.0f64);
    let mut sigma_min_run = (f64::INFINITY, f64::NAN);
    let mut null_speed_corner = None;
    for i in 0..series.len() {
        let tp = series.t[i] / slowdown;
        if null_speed_corner.is_none() && tp >= FIRST_CORNER - 1e-9 && !series.e_n.is_empty() {
            null_speed_corner = Some(slowdown * series.e_n.row(i).iter().map(|v| v * v).sum::<f64>().sqrt());
        }
        let (q, qd) = (series.q.row(i), series.qd.row(i));
        let e = series.e.row(i).iter().map(|v| v * v).sum::<f64>().sqrt();
        let speed = qd.iter().map(|v| v * v).sum::<f64>().sqrt();
        max_error = max_error.max(e);
        max_speed = max_speed.max(speed);
        let sigma = sigma_min(robot, &mut ws, q)?;
        if sigma < sigma_min_run.0 {
            sigma_min_run = (sigma, tp);
        }
        if onset_error.is_none() {
            coriolis_before = coriolis_before.max(lwa4_kin::coriolis(robot, &mut ws, q, qd)?.norm());
            if e > THESIS_ERROR_BOUND {
                onset_error = Some(tp);
                sigma_at_onset = Some(sigma);
            }
        }
        if onset_speed.is_none() && speed * slowdown > THESIS_SPEED {
            onset_speed = Some(tp);
        }
    }
    Ok(Divergence {
        onset_error,
        onset_speed,
        max_error,
        max_speed,
        coriolis_before,
        sigma_at_onset,
        sigma_min: sigma_min_run,
        null_speed_corner,
    })
}

fn seconds(t: Option<f64>) -> String {
    t.map_or("—".to_string(), |t| format!("{t:.2} s"))
}

/// The free-motion section's explanation: why our free self-motion leaves the thesis's
/// figures, from the free-motion, full-bias and [`free_motion_study`] runs.
fn free_motion_findings(r: &Reproduction) -> Result<String> {
    let free = r.run("free_motion")?;
    let full = r.run("free_motion_full")?;
    let robot = free.scenario.robot.build()?;
    let base = divergence(&free.result.series, &robot, 1.0)?;
    let calm = divergence(&full.result.series, &robot, 1.0)?;
    let mut rows = vec![("the thesis's set-up (N_c = G)".to_string(), base, None)];
    for st in &r.study {
        let robot = st.scenario.robot.build()?;
        let robot = if st.mass_scale == 1.0 { robot } else { robot.with_scaled_masses(st.mass_scale)? };
        let d = divergence(&st.result.series, &robot, st.slowdown)?;
        // Against the thesis's set-up, sample by sample (same times when the speed is).
        let dq = (st.slowdown == 1.0 && st.result.series.q.data.len() == free.result.series.q.data.len()).then(|| {
            st.result
                .series
                .q
                .data
                .iter()
                .zip(&free.result.series.q.data)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        });
        rows.push((st.label.clone(), d, dq));
    }
    rows.push(("N_c = C q̇ + G (ours)".to_string(), calm, None));

    let mut md = String::new();
    let _ = writeln!(md, "### Why our free motion leaves the thesis's figures\n");
    let _ = writeln!(
        md,
        "Times are path times t/λ (the same point of the reference path whatever its speed; λ is the \
         slowdown). λ‖P q̇‖ is the null-space speed in path-time units at the path's first corner, where the \
         task velocity is zero; the onsets are where the tracking error passes the thesis's 0.5 mm and the \
         joint speed the thesis's 1.2 rad/s scaled with the path's speed (1.2/λ). ‖C q̇‖ is the Coriolis and \
         centrifugal torque the controller neglects (N_c = G), up to the error onset; σ_min is the smallest \
         singular value of the 3 × 7 position Jacobian (0 at the stretched singularity).\n"
    );
    let _ = writeln!(
        md,
        "| free self-motion | λ‖P q̇‖ at 4 s | ‖e‖ > 0.5 mm at | ‖q̇‖ > 1.2/λ rad/s at | max ‖e‖ | max ‖q̇‖ | max ‖C q̇‖ before | σ_min at the onset | min σ_min (at) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for (label, d, dq) in &rows {
        let same = dq.map_or(String::new(), |dq| {
            if dq == 0.0 {
                " (q identical to the thesis's set-up)".to_string()
            } else {
                format!(" (q within {dq:.1e} rad of the thesis's set-up)")
            }
        });
        let _ = writeln!(
            md,
            "| {label}{same} | {} | {} | {} | {:.3} mm | {:.3} rad/s | {:.3} N·m | {} | {:.4} m ({:.2} s) |",
            d.null_speed_corner.map_or("—".to_string(), |v| format!("{v:.4} rad/s")),
            seconds(d.onset_error),
            seconds(d.onset_speed),
            d.max_error * 1e3,
            d.max_speed,
            d.coriolis_before,
            d.sigma_at_onset.map_or("—".to_string(), |s| format!("{s:.4} m")),
            d.sigma_min.0,
            d.sigma_min.1
        );
    }
    let _ = writeln!(md);

    // The findings, each stated only as far as the numbers above carry it.
    let mut text = vec![];
    let full_calm = calm.onset_error.is_none() && calm.onset_speed.is_none();
    let max_torque = free.result.metrics.max_abs_torque.overall;
    if full_calm && base.onset_error.is_some() {
        text.push(format!(
            "With N_c = C q̇ + G the same run stays within the thesis's figures (max ‖e‖ {:.3} mm, max ‖q̇‖ {:.3} rad/s): \
             the neglected Coriolis and centrifugal torques drive the divergence, although they are small — at most \
             {:.3} N·m before the onset, against torques up to {:.1} N·m — and they act from the start: at the first \
             corner the null-space speed is already {} instead of {}.",
            calm.max_error * 1e3,
            calm.max_speed,
            base.coriolis_before,
            max_torque,
            base.null_speed_corner.map_or("—".to_string(), |v| format!("{v:.4} rad/s")),
            calm.null_speed_corner.map_or("—".to_string(), |v| format!("{v:.4} rad/s"))
        ));
    }
    let mass_dq: Vec<f64> = rows.iter().filter_map(|(_, _, dq)| *dq).collect();
    if !mass_dq.is_empty() {
        let worst = mass_dq.iter().copied().fold(0.0, f64::max);
        text.push(format!(
            "Scaling every mass of controller and plant together changes {} (joint positions within {worst:.1e} rad) \
             while ‖C q̇‖ scales with the masses: the closed loop sees the neglected term as M⁻¹ C q̇, which a common \
             mass scale leaves alone, so its size in N·m is no measure of its effect.",
            if worst < SAME_POSITION { "nothing" } else { "little" }
        ));
    }
    // rows[1..] are the study runs, in order.
    let slowed: Vec<(f64, Divergence)> = r
        .study
        .iter()
        .zip(&rows[1..])
        .filter(|(s, _)| s.slowdown != 1.0)
        .map(|(s, (_, d, _))| (s.slowdown, *d))
        .collect();
    if let (Some(t0), false) = (base.onset_speed, slowed.is_empty()) {
        let at = |f: &dyn Fn(&Divergence) -> String| -> String {
            slowed.iter().map(|(l, d)| format!("{} at {l} × slower", f(d))).collect::<Vec<_>>().join(", ")
        };
        let same_place = slowed.iter().all(|(_, d)| d.onset_speed.is_some_and(|t| (t - t0).abs() < SAME_PLACE * t0));
        let rel = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => (a - b).abs() / b,
            _ => f64::INFINITY,
        };
        let same_null = slowed.iter().all(|(_, d)| rel(d.null_speed_corner, base.null_speed_corner) < SAME_NULL_SPEED);
        let corner = |d: &Divergence| d.null_speed_corner.map_or("—".to_string(), |v| format!("{v:.4} rad/s"));
        if same_place && same_null {
            text.push(format!(
                "Slowing the reference down does not cure it, as the thesis's reason for neglecting C q̇ (\"the robot \
                 moves in slow motion\", §6.1) would suggest. With C q̇ a quarter or less as large, the null-space \
                 motion is the same in path time: λ‖P q̇‖ = {} at the first corner at the thesis's speed, {} \
                 ({} with the full bias), and the joint speed leaves 1.2/λ rad/s at the same point of the path \
                 ({} at the thesis's speed, {}). Relative to the path's own accelerations the neglected term is the \
                 same at every speed (both scale with 1/λ²), and free self-motion (θ̈_N = 0) has no feedback on the \
                 null-space velocity it drives; only the task-space error, which k_p and k_v suppress the more the \
                 slower the path, shrinks (max ‖e‖ {}) and passes 0.5 mm later ({}).",
                corner(&base),
                at(&corner),
                corner(&calm),
                seconds(Some(t0)),
                at(&|d| seconds(d.onset_speed)),
                at(&|d| format!("{:.1} mm", d.max_error * 1e3)),
                at(&|d| seconds(d.onset_error)),
            ));
        } else {
            text.push(format!(
                "Slowing the reference down changes the divergence: the joint speed leaves 1.2/λ rad/s at path time \
                 {} at the thesis's speed, {}; λ‖P q̇‖ at the first corner is {}, {}.",
                seconds(Some(t0)),
                at(&|d| seconds(d.onset_speed)),
                corner(&base),
                at(&corner),
            ));
        }
    }
    if let (Some(s0), Some(t0)) = (base.sigma_at_onset, base.onset_error) {
        let near = s0 < calm.sigma_min.0;
        text.push(format!(
            "The arm is {} the stretched singularity when the error passes 0.5 mm: σ_min = {s0:.4} m then ({}), {} the \
             smallest the calm full-bias run reaches ({:.4} m at {:.2} s). The near-singular σ_min = {:.4} m at {:.2} s — \
             where the thesis's free-motion manipulability also falls (Fig. 6.15) — comes {}.",
            if near { "near" } else { "not near" },
            seconds(Some(t0)),
            if near { "below" } else { "above" },
            calm.sigma_min.0,
            calm.sigma_min.1,
            base.sigma_min.0,
            base.sigma_min.1,
            if base.sigma_min.1 > t0 { "after it, a consequence of the null-space drift rather than its cause" } else { "before it" }
        ));
    }
    text.push(
        "The thesis's free motion with the same N_c = G stays calm; what makes the difference there we cannot \
         check, as its inertias come from a CAD model we do not have (docs/design.md §3)."
            .to_string(),
    );
    let _ = writeln!(md, "{}\n", text.join(" "));
    Ok(md)
}

/// The text before the impact sections.
const IMPACT_INTRO: &str = "## Impacts that are measured (rapier contact)\n\n\
The thesis chooses postures for a high or a low \"static impact force\" along u by the kinematic index uᵀJJᵀu \
(§5.5.3, eqs. 5.30–5.34; `impact_max` minimises it, `impact_min` maximises it) and never hits anything. Here the final \
postures (q at t = 20 s) of `impact_max`, `impact_min` and `free_motion` meet a rigid wall normal to u = x in rapier3d \
(the arm as a multibody, `docs/plants.md`): a static push at the torque limit and a strike at 0.1 m/s. \
`lwa4 run impact_push` and `lwa4 run impact_strike` run them (metrics, force plots, an MCAP per posture with the \
contact point and force); `lwa4 show impact_push` prints the experiment as a file to edit.\n\n";

/// A figure embedded in the report.
enum Figure {
    /// One of the run's own plots (a file stem of [`lwa4_sim::record::write_plots`]).
    Own(&'static str),
    /// One quantity of several runs on one axis: file stem, title, quantity, (legend, run).
    Compare(&'static str, &'static str, Quantity, &'static [(&'static str, &'static str)]),
}

/// The figures each section embeds: a few of the run's own plots (the thesis's figure types)
/// and the thesis's comparison figures.
fn figures(name: &str) -> Vec<Figure> {
    use Figure::{Compare, Own};
    const FREE: (&str, &str) = ("free self-motion", "free_motion");
    match name {
        "free_motion" => vec![
            Own("tracking_error"),
            Own("joint_velocities"),
            Own("torques"),
            Compare(
                "tracking_error_model",
                "Tracking error, free self-motion: N_c = G (thesis) vs N_c = C q̇ + G",
                Quantity::TrackingErrorNorm,
                &[("N_c = G (thesis)", "free_motion"), ("N_c = C q̇ + G", "free_motion_full")],
            ),
        ],
        "joint_motion_min" => vec![
            Own("tracking_error"),
            Own("joint_velocities"),
            Own("torques"),
            Compare(
                "joint_speed_norm",
                "Joint velocities vector norm (thesis Fig. 6.10)",
                Quantity::JointSpeedNorm,
                &[FREE, ("joint-motion minimisation", "joint_motion_min")],
            ),
        ],
        "singularity" => vec![
            Own("tracking_error"),
            Own("joint_velocities"),
            Compare(
                "manipulability",
                "Manipulability, free motion vs singularity avoidance (thesis Fig. 6.15)",
                Quantity::Manipulability,
                &[FREE, ("singularity avoidance", "singularity")],
            ),
        ],
        "impact_max" => vec![
            Own("tracking_error"),
            Own("joint_velocities"),
            Own("snapshots"),
            Compare(
                "impact_index",
                "uᵀJJᵀu, u = (1, 0, 0) (thesis Figs. 6.20, 6.26 without k)",
                Quantity::ImpactIndex,
                &[FREE, ("impact max", "impact_max"), ("impact min", "impact_min")],
            ),
        ],
        "impact_min" => vec![Own("tracking_error"), Own("joint_velocities"), Own("snapshots")],
        "obstacle_one" => vec![
            Own("tracking_error"),
            Own("joint_velocities"),
            Own("snapshots"),
            Compare(
                "obstacle_one_clearance",
                "Minimum link–obstacle clearance, obstacle_one",
                Quantity::MinClearance,
                &[("avoidance", "obstacle_one"), ("free self-motion", "obstacle_one_free")],
            ),
        ],
        "obstacle_two" => vec![
            Own("tracking_error"),
            Own("joint_velocities"),
            Own("snapshots"),
            Compare(
                "obstacle_two_clearance",
                "Minimum link–obstacle clearance, obstacle_two",
                Quantity::MinClearance,
                &[("avoidance", "obstacle_two"), ("free self-motion", "obstacle_two_free")],
            ),
        ],
        "obstacle_moving" => vec![
            Own("joint_velocities"),
            Own("snapshots"),
            Compare(
                "obstacle_moving_clearance",
                "Minimum link–obstacle clearance, obstacle_moving",
                Quantity::MinClearance,
                &[
                    ("avoidance", "obstacle_moving"),
                    ("free self-motion", "obstacle_moving_free"),
                    ("joint-motion min. (no avoidance)", "obstacle_moving_calm"),
                ],
            ),
        ],
        _ => vec![],
    }
}

/// Size of the time plots embedded in the report, px.
pub const REPORT_PLOT_SIZE: (u32, u32) = (1000, 560);
/// Size of the arm snapshots embedded in the report, px.
pub const REPORT_SNAPSHOT_SIZE: (u32, u32) = (1500, 600);

/// The directory of the report's figures: `docs/reproduction.md` → `docs/reproduction/`.
pub fn figure_dir(report: &Path) -> PathBuf {
    report.with_extension("")
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |e| ReportError::Io { path: path.display().to_string(), reason: e.to_string() }
}

/// Removes the `.png` files directly in `dir` (a figure directory this module manages), so a
/// figure dropped from the report does not linger beside it.
fn clear_pngs(dir: &Path) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    for entry in entries.flatten() {
        let p = entry.path();
        if p.extension().is_some_and(|e| e == "png") && p.is_file() {
            std::fs::remove_file(&p).map_err(io_error(&p))?;
        }
    }
    Ok(())
}

/// A section's embedded figures: (alt text, file).
type SectionFigures = (String, Vec<(String, PathBuf)>);

/// Draws the figures of every section into `fig_dir/<section>/` and returns, per section,
/// (alt text, path) of each.
fn draw_figures(r: &Reproduction, fig_dir: &Path) -> Result<Vec<SectionFigures>> {
    let sections: Vec<&str> = BUILTIN.to_vec();
    let options = PlotOptions { size: REPORT_PLOT_SIZE, snapshot_size: REPORT_SNAPSHOT_SIZE, only: Vec::new() };
    sections
        .par_iter()
        .map(|&name| {
            let dir = fig_dir.join(name);
            clear_pngs(&dir)?;
            std::fs::create_dir_all(&dir).map_err(io_error(&dir))?;
            let mut out = vec![];
            let figs = figures(name);
            let own: Vec<String> = figs
                .iter()
                .filter_map(|f| if let Figure::Own(stem) = f { Some(stem.to_string()) } else { None })
                .collect();
            if let Some(e) = r.get(name)
                && !own.is_empty()
            {
                // Titled by the run's name: the section heading gives the description.
                let info = RunInfo { title: name.to_string(), ..e.result.info.clone() };
                write_plots_with(&e.result.series, &info, &dir, &PlotOptions { only: own, ..options.clone() })?;
            }
            for f in &figs {
                match f {
                    Figure::Own(stem) => {
                        let p = dir.join(format!("{stem}.png"));
                        if p.exists() {
                            out.push((format!("{name}: {}", stem.replace('_', " ")), p));
                        }
                    }
                    Figure::Compare(stem, title, quantity, names) => {
                        let runs: Vec<(&str, &Series)> = names
                            .iter()
                            .filter_map(|(label, n)| r.get(n).map(|e| (*label, &e.result.series)))
                            .collect();
                        if runs.len() == names.len() {
                            let p = dir.join(format!("{stem}.png"));
                            plot_comparison_with(&runs, *quantity, title, &p, &options)?;
                            out.push((title.to_string(), p));
                        }
                    }
                }
            }
            Ok((name.to_string(), out))
        })
        .collect()
}

/// Saves every run under `out_dir/<name>/` (metrics, scenario, every plot, MCAP, as
/// `options` says) and writes the Markdown report to `report`, with the figures it embeds
/// (a few per experiment, smaller, and the thesis's comparison figures) in the directory
/// beside it ([`figure_dir`]: `docs/reproduction/<experiment>/*.png` for
/// `docs/reproduction.md`), linked relative to the report, so the report and its figures can
/// be committed together. Returns the report text.
pub fn write_report(r: &Reproduction, out_dir: &Path, report: &Path, options: &SaveOptions) -> Result<String> {
    // The table first: a bad row fails before anything is written.
    let claims = Claims::builtin()?;
    r.runs
        .par_iter()
        .try_for_each(|e| save(&e.result, &e.scenario, &out_dir.join(&e.scenario.name), options).map(|_| ()))?;
    for i in &r.impacts {
        save_impact(i, &out_dir.join(&i.spec.name), options)?;
    }
    let report_dir = report.parent().map(Path::to_path_buf).unwrap_or_default();
    let link = |p: &Path| relative(p, &report_dir);
    let fig_dir = figure_dir(report);
    let section_figures = if options.plots { draw_figures(r, &fig_dir)? } else { Vec::new() };

    let mut md = String::new();
    let _ = writeln!(md, "# Reproduction of the thesis's experiments (chapter 6)\n");
    let _ = writeln!(
        md,
        "Generated by `lwa4 reproduce` (do not edit by hand). Every run: the built-in LWA4 \
         (thesis Table 4.1 kinematics, our inertias, docs/design.md §3), q0 = (0, −25, 0, −35, 0, 0, 0)° at rest, \
         the reference trajectory of docs/design.md §5, k_p = k_v = 100, K_N = 100 I, N_c = G(q), the exact J⁺ (eq. 5.7), \
         Bogacki–Shampine RK3 with a fixed step of {} ms, the controller evaluated at every stage, 20 s. \
         Metrics are taken at every step; the plots and recordings sample every {} ms. \
         *holds* / *differs* compares our figure with the thesis's statement as written; the thesis gives \
         figures (plots) rather than numbers, and its arm is the CAD model's, whose inertias we do not have.\n",
        r.runs.first().map_or(1.0, |e| e.scenario.sim.dt * 1e3),
        r.runs.first().map_or(10.0, |e| e.scenario.sim.record_interval * 1e3),
    );
    let _ = writeln!(
        md,
        "The figures below are in `{}/`, next to this report. Every run's full output — `metrics.json`, \
         `scenario.json` (run it again with `lwa4 run <dir>/scenario.json`), all its plots and `run.mcap` \
         (open it in Foxglove) — goes to `{}/<run>/`, which is not part of the repository: \
         `cargo run --release -- reproduce` from the repository root writes both. \
         Where the thesis reads a bound off a plot (\"up to 1.2 rad/s\", \"up to 15 N·m\") our figure holds \
         within 10 %; its stated bounds (\"within 0.5 mm\") are taken as written.\n",
        link(&fig_dir),
        out_dir.display()
    );
    let _ = writeln!(
        md,
        "Our plant itself is checked against two physics engines that share no code with it, MuJoCo and \
         rapier3d (the arm as a multibody: `--plant rapier`), in `plants.md` next to this report.\n"
    );
    let _ = writeln!(md, "## Summary\n");
    let _ = writeln!(
        md,
        "| run | max abs error (mm) | max ‖q̇‖ (rad/s) | max abs τ (N·m) | min √det(JJᵀ) | mean uᵀJJᵀu (m²) | max ‖ė_N‖ (rad/s) | min clearance (mm) | wall time (s) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for e in &r.runs {
        let m = &e.result.metrics;
        let _ = writeln!(
            md,
            "| `{}` | {:.3} | {:.3} | {:.2} | {:.4} | {:.4} | {:.4} | {} | {:.3} |",
            e.scenario.name,
            m.max_abs_error_m.max_axis() * 1e3,
            m.max_joint_speed.overall,
            m.max_abs_torque.overall,
            m.manipulability_min,
            m.impact_index_mean,
            m.subtask_error_max,
            m.min_clearance_m.map_or("—".to_string(), |c| format!("{:.1}", c * 1e3)),
            m.wall_time_s
        );
    }
    let _ = writeln!(
        md,
        "\nWall time: each run's own, from `Simulation::new` to its end, with the runs sharing {} threads \
         (`lwa4 run NAME` runs one alone).\n",
        rayon::current_num_threads()
    );
    let mut runs =
        claims::Runs::new(r.runs.iter().map(|e| (e.scenario.name.as_str(), &e.result.metrics, &e.result.series)))?;
    for i in &r.impacts {
        runs.add_impact(&i.spec.name, &i.metrics)?;
    }
    let mut impact_intro = false;
    for section in &claims.sections {
        let name = &section.run;
        let description = if section.impact {
            if !impact_intro {
                impact_intro = true;
                md.push_str(IMPACT_INTRO);
            }
            r.impact(name)?.spec.description.clone()
        } else {
            r.run(name)?.scenario.description.clone()
        };
        let rows = section.claims.iter().map(|c| c.evaluate(&runs)).collect::<Result<Vec<_>>>()?;
        let _ = writeln!(md, "## `{name}` — {description}\n");
        let _ = writeln!(md, "Thesis: {}.\n", section.thesis);
        let _ = writeln!(md, "| | the thesis reports | ours | |");
        let _ = writeln!(md, "|---|---|---|---|");
        for r in rows {
            let verdict = match r.holds {
                Some(true) => "holds",
                Some(false) => "**differs**",
                None => "",
            };
            let cell = |t: &str| t.replace('|', "\\|");
            let _ = writeln!(md, "| {} | {} | {} | {} |", cell(&r.what), cell(&r.thesis), cell(&r.ours), verdict);
        }
        let _ = writeln!(md);
        if name == "free_motion" && !r.study.is_empty() {
            md.push_str(&free_motion_findings(r)?);
        }
        if section.impact {
            let i = r.impact(name)?;
            md.push_str(&impact::section_text(i));
            if options.plots {
                let dir = fig_dir.join(name);
                clear_pngs(&dir)?;
                let p = dir.join("force.png");
                plot_forces(i, &p, REPORT_PLOT_SIZE)?;
                let _ = writeln!(md, "![{name}: normal wall force per posture]({})\n", link(&p));
            }
        }
        if let Some((_, list)) = section_figures.iter().find(|(n, _)| n == name) {
            for (alt, p) in list {
                let _ = writeln!(md, "![{alt}]({})\n", link(p));
            }
        }
    }
    md.push_str(&stacks::section(r)?);
    md.push_str(&limits_section(r)?);
    if let Some(dir) = report.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
    }
    // Under a temporary name, then renamed: the report is never half written.
    lwa4_sim::atomic::write_file(report, md.as_bytes())?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_findings_use_the_tables_bounds() {
        let claims = Claims::builtin().unwrap();
        let bound = |claim: &str| {
            let c = claims.sections[0].claims.iter().find(|c| c.claim == claim).unwrap();
            match c.check[..] {
                [claims::Comparison { with: Some(claims::Bound::Value(b)), .. }] => b,
                _ => panic!("{claim}: one comparison with a bound"),
            }
        };
        assert_eq!(claims.sections[0].run, "free_motion");
        assert_eq!(bound("max tracking error per axis"), THESIS_ERROR_BOUND);
        assert_eq!(bound("max joint speed"), THESIS_SPEED);
    }

    #[test]
    fn a_missing_run_or_an_unwritable_figure_directory_is_a_typed_error() {
        let empty = Reproduction { runs: vec![], study: vec![], impacts: vec![], failed: vec![] };
        let dir = std::env::temp_dir().join(format!("lwa4-report-errors-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let no_plots = SaveOptions { mcap: false, plots: false };
        let e = write_report(&empty, &dir.join("out"), &dir.join("r.md"), &no_plots).unwrap_err();
        assert!(matches!(&e, ReportError::MissingRun { name } if name == "free_motion"), "{e:?}");
        assert!(!dir.join("r.md").exists(), "nothing is written without the runs");
        // The figures' directory would sit under a regular file.
        let file = dir.join("a-file");
        std::fs::write(&file, "").unwrap();
        let plots = SaveOptions { mcap: false, plots: true };
        let e = write_report(&empty, &dir.join("out"), &file.join("r.md"), &plots).unwrap_err();
        assert!(matches!(e, ReportError::Io { .. }), "{e:?}");
        assert!(e.to_string().starts_with("cannot access"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn relative_links() {
        assert_eq!(relative(Path::new("out/a/b.png"), Path::new("docs")), "../out/a/b.png");
        assert_eq!(relative(Path::new("docs/r/a.png"), Path::new("docs")), "r/a.png");
        assert_eq!(relative(Path::new("a.png"), Path::new("")), "a.png");
        assert_eq!(relative(Path::new("/x/y/a.png"), Path::new("/x/z")), "../y/a.png");
    }

    #[test]
    fn the_reproduction_runs_the_eight_and_their_baselines() {
        let list = scenarios(&Overrides::default()).unwrap();
        let names: Vec<_> = list.iter().map(|s| s.name.as_str()).collect();
        for b in BUILTIN {
            assert!(names.contains(&b));
        }
        for extra in [
            "free_motion_full",
            "obstacle_one_free",
            "obstacle_two_free",
            "obstacle_moving_free",
            "obstacle_moving_calm",
            "impact_max_limited",
            "obstacle_moving_limited",
        ] {
            assert!(names.contains(&extra), "{extra}");
        }
        assert!(list.iter().all(|s| s.validate().is_ok()));
        let stacks = stack_scenarios(&Overrides::default()).unwrap();
        let names: Vec<_> = stacks.iter().map(|s| s.name.as_str()).collect();
        let (runs, limited) = names.split_at(names.len() - 4);
        assert_eq!(
            runs,
            [
                "pose",
                "priorities",
                "priorities_weighted",
                "panda_pose",
                "linear_axis",
                "pose_free",
                "panda_pose_free",
                "priorities_level1"
            ]
        );
        // Every strict stack again on the arm's limits, by the rule of the thesis's runs.
        assert_eq!(limited, ["pose_limited", "priorities_limited", "panda_pose_limited", "linear_axis_limited"]);
        assert!(stacks.iter().all(|s| s.validate().is_ok()));
        assert!(stacks.iter().filter(|s| limited.contains(&s.name.as_str())).all(|s| s.controller.limits.is_some()));
    }
}
