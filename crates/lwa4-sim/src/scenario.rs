//! Scenarios: one closed-loop experiment as plain data.
//!
//! A [`Scenario`] says everything a run needs — the robot, its start state, the
//! controller (gains, pseudo-inverse policy, `N_c` model, objective, trajectory: the
//! `lwa4-ctrl` [`ControllerSpec`]), the plant's differences from the controller's model,
//! and the integration settings — as a serde value, so a user can print one
//! (`lwa4 show impact_max`), edit it and run the file (`lwa4 run my.json`). Every field has
//! a default, the thesis's where it has one; JSON and TOML read and write the same value.
//!
//! The eight experiments of docs/design.md §6 (thesis §6.3, plus a moving obstacle) are built in
//! by name ([`Scenario::builtin`], [`BUILTIN`]). All use the thesis's set-up (§6.1, §6.3):
//! the built-in LWA4, `q0 = (0, −25, 0, −35, 0, 0, 0)°` at rest, the reference trajectory
//! of docs/design.md §5, `k_p = k_v = 100`, `K_N = 100 I`, `N_c = G(q)`, the exact pseudo-inverse
//! (eq. 5.7), 20 s. The integrator is the thesis's Bogacki–Shampine RK3 with a 1 ms step
//! (the thesis used 10 ms; [`SimSpec::thesis_step`] switches to it) and the controller is
//! evaluated at every stage, as Simulink's continuous-time blocks are.
//!
//! ```
//! use lwa4_sim::Scenario;
//! let s = Scenario::builtin("impact_max")?;
//! let json = s.to_json()?;
//! assert_eq!(Scenario::from_json(&json)?, s);
//! # Ok::<(), lwa4_sim::SimError>(())
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use lwa4_ctrl::{EscapeLaw, MotionSpec, ObjectiveSpec, SceneSpec, SphereSpec};
use lwa4_kin::math::Vec3;
use lwa4_kin::{ClearanceGeometry, LWA4_Q0, Robot, UrdfOptions, UrdfReport};
use serde::{Deserialize, Serialize};

pub use lwa4_ctrl::ControllerSpec;

use crate::error::{Result, SimError};
use crate::integrator::Tolerance;
use crate::plant::{Disturbance, ForwardDynamics, Friction};

/// Names of the built-in scenarios (docs/design.md §6), in the thesis's order.
pub const BUILTIN: [&str; 8] = [
    "free_motion",
    "joint_motion_min",
    "singularity",
    "impact_max",
    "impact_min",
    "obstacle_one",
    "obstacle_two",
    "obstacle_moving",
];

/// The suffix of a built-in scenario with the limits enforced ([`Scenario::limited`]):
/// `impact_max_limited` is `impact_max` on the real arm's limits, `pose_limited` the `pose`
/// stack (every built-in but a weighted stack: [`Scenario::limited_variants`]).
pub const LIMITED_SUFFIX: &str = "_limited";
/// Names of the task-stack experiments (docs/design.md §12, docs/reproduction.md): built in
/// like [`BUILTIN`], but not the thesis's (`lwa4 reproduce` runs the thesis's eight).
/// `priorities_weighted` is `priorities` with its levels summed (`"mode": "weighted"`), the
/// contrast of strict priorities.
pub const STACK_SCENARIOS: [&str; 5] = ["pose", "priorities", "priorities_weighted", "panda_pose", "linear_axis"];

/// `models/panda/panda.urdf` (Franka Emika, Apache-2.0, models/panda/README.md), shipped in
/// the binary for [`RobotSpec::Panda`].
const PANDA_URDF: &str = include_str!("../../../models/panda/panda.urdf");
/// `models/lwa4_linear_axis.urdf`, shipped in the binary for [`RobotSpec::Lwa4LinearAxis`].
const LINEAR_AXIS_URDF: &str = include_str!("../../../models/lwa4_linear_axis.urdf");

/// The robot of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum RobotSpec {
    /// The built-in SCHUNK LWA4 (docs/design.md §3).
    #[default]
    #[serde(deserialize_with = "lwa4_ctrl::spec::no_fields")]
    Lwa4,
    /// The Franka Emika Panda of `models/panda/panda.urdf` (shipped inside lwa4), chain
    /// `panda_link0` → `panda_link8` (the flange; the hand and fingers locked and merged).
    #[serde(deserialize_with = "lwa4_ctrl::spec::no_fields")]
    Panda,
    /// The built-in LWA4 on a prismatic linear axis along x, `models/lwa4_linear_axis.urdf`
    /// (shipped inside lwa4): 8 joints, `rail_joint` first.
    #[serde(deserialize_with = "lwa4_ctrl::spec::no_fields")]
    Lwa4LinearAxis,
    /// A serial chain read from a URDF file.
    Urdf {
        /// Path of the file; a relative path is relative to the scenario file's directory
        /// (or to the working directory for a scenario not read from a file).
        path: PathBuf,
        /// Base link (default: the URDF's root).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        base: Option<String>,
        /// Tip link (default: the only leaf).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tip: Option<String>,
        /// Tool point in the tip link's frame, m.
        #[serde(default)]
        tool_offset: [f64; 3],
        /// Joints locked at a position (rad or m), by name (default: every joint off the
        /// chain at 0; a chain joint listed here becomes fixed). See
        /// [`lwa4_kin::UrdfOptions::locked`].
        #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
        locked: BTreeMap<String, f64>,
        /// Leave out the subtrees hanging off the chain through moving joints instead of
        /// locking and merging them (default false).
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        drop_locked: bool,
        /// The link geometry for clearances: `"primitives"` (default: the URDF's
        /// `<collision>` primitives where a body has them) or `"capsules"`. See
        /// [`lwa4_kin::urdf::collision`].
        #[serde(default, skip_serializing_if = "is_default")]
        clearance_geometry: ClearanceGeometry,
    },
}

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

impl RobotSpec {
    /// Builds the robot model.
    pub fn build(&self) -> Result<Robot> {
        self.build_with_report().map(|(r, _)| r)
    }

    /// Builds the robot model, with the URDF loader's report for a URDF robot.
    pub fn build_with_report(&self) -> Result<(Robot, Option<UrdfReport>)> {
        match self {
            RobotSpec::Lwa4 => Ok((Robot::lwa4(), None)),
            RobotSpec::Panda => {
                let opts = UrdfOptions {
                    base: Some("panda_link0".into()),
                    tip: Some("panda_link8".into()),
                    ..UrdfOptions::default()
                };
                let (robot, report) = Robot::from_urdf_str_with_report(PANDA_URDF, &opts)?;
                Ok((robot, Some(report)))
            }
            RobotSpec::Lwa4LinearAxis => {
                let (robot, report) = Robot::from_urdf_str_with_report(LINEAR_AXIS_URDF, &UrdfOptions::default())?;
                Ok((robot, Some(report)))
            }
            RobotSpec::Urdf { path, base, tip, tool_offset, locked, drop_locked, clearance_geometry } => {
                let opts = UrdfOptions {
                    base: base.clone(),
                    tip: tip.clone(),
                    tool_offset: Vec3::from(*tool_offset),
                    locked: locked.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                    drop_locked: *drop_locked,
                    clearance_geometry: *clearance_geometry,
                };
                let (robot, report) = Robot::from_urdf_file_with_report(path, &opts)?;
                Ok((robot, Some(report)))
            }
        }
    }
}

/// Which Runge–Kutta method integrates the closed loop (see [`crate::integrator`]). Its
/// names (`"rk3"`, `"rk4"`, `"bs23"`) are its serde names, read and written by
/// [`lwa4_ctrl::names`] in files, on the command line and in Python alike.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Bogacki–Shampine, third order, fixed step (the thesis's, §6.1).
    #[default]
    Rk3,
    /// Classic fourth-order Runge–Kutta, fixed step.
    Rk4,
    /// Bogacki–Shampine 3(2) with adaptive steps (MATLAB's `ode23`).
    Bs23,
}

/// When the controller is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControlMode {
    /// At every integrator stage: the torque is a continuous function of the state, as
    /// with Simulink's continuous-time blocks (the thesis's set-up).
    #[default]
    #[serde(deserialize_with = "lwa4_ctrl::spec::no_fields")]
    Continuous,
    /// Computed at the start of every control period and held (zero-order hold), as a
    /// digital controller running at `1/period` Hz. The period must be a whole number of
    /// integration steps.
    Zoh {
        /// Control period, s (e.g. 0.001 for 1 kHz).
        period: f64,
    },
}

/// Integration and recording settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    /// Integration method (default RK3).
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// Step, s (default 1 ms; the thesis's 10 ms is [`SimSpec::thesis_step`]). For `bs23`
    /// the first step.
    #[serde(default = "SimSpec::default_dt")]
    pub dt: f64,
    /// Simulated time, s (default 20, the thesis's runs).
    #[serde(default = "SimSpec::default_duration")]
    pub duration: f64,
    /// Controller evaluation (default: at every stage).
    #[serde(default)]
    pub control: ControlMode,
    /// Time between recorded samples, s (default 10 ms). Metrics use every step.
    #[serde(default = "SimSpec::default_record")]
    pub record_interval: f64,
    /// Error tolerances of `bs23`.
    #[serde(default)]
    pub tolerance: Tolerance,
    /// Largest `bs23` step, s (default: the record interval).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step: Option<f64>,
    /// Time the named stages of every step (kinematics, dynamics, control, integrate,
    /// record); reported in the metrics. Off by default (it costs a clock read per stage).
    #[serde(default)]
    pub stage_timers: bool,
    /// Let the plant reuse the controller's forward kinematics when the controller has just
    /// evaluated at the same `q` (every stage in continuous mode, the first stage after a
    /// hold update): the two share one kinematic model (the plant differs only in inertias,
    /// friction and disturbance), so the numbers are bitwise the same and a forward-
    /// kinematics pass per evaluation is saved. Default on; off recomputes them.
    #[serde(default = "SimSpec::yes")]
    pub share_kinematics: bool,
}

impl SimSpec {
    /// The thesis's step: 10 ms (§6.1, "fixed-step sample time of 0.1 kHz").
    pub const THESIS_DT: f64 = 0.01;

    /// The most integration steps, or control updates, one run may take: 10⁸ (an LWA4
    /// step costs ~30 µs, so a run at the cap takes about an hour; the thesis's runs take
    /// 2·10⁴). The one step-count rule: [`Scenario::validate`]
    /// rejects a `duration / dt`, a `bs23` `duration / max_step` and a zero-order hold's
    /// `duration / period` above it, and a run that still reaches it (an adaptive step
    /// shrunk by its error control) stops with [`SimError::TooManySteps`].
    pub const MAX_STEPS: f64 = 1e8;

    /// The most recorded samples one run may hold: 10⁷ (`duration / record_interval`). A
    /// sample of the LWA4 is 97 values (0.8 kB), so the cap is ~8 GB; the recording is
    /// reserved up front and fallibly ([`crate::series::Series::try_with_capacity`]): a
    /// machine or a memory limit that cannot give it gets [`SimError::OutOfMemory`], not
    /// an abort.
    pub const MAX_SAMPLES: f64 = 1e7;

    fn default_dt() -> f64 {
        1e-3
    }
    fn default_duration() -> f64 {
        20.0
    }
    fn default_record() -> f64 {
        0.01
    }
    fn yes() -> bool {
        true
    }

    /// Sets the step `dt`, s, and raises the record interval to one step if it is shorter
    /// (a fixed-step run records at most once per step). The rule of every path that
    /// changes the step alone — `lwa4 run --dt`, `lwa4 reproduce --dt`, Python's `dt=`
    /// ([`crate::Overrides`], which sets the interval as given instead when the same call
    /// sets it too). A `dt` that is not finite and positive changes nothing else; it is
    /// left for [`Scenario::validate`] to reject.
    pub fn set_dt(&mut self, dt: f64) {
        self.dt = dt;
        if dt.is_finite() && dt > 0.0 {
            self.record_interval = self.record_interval.max(dt);
        }
    }

    /// Switches to the thesis's 10 ms step ([`SimSpec::set_dt`]).
    pub fn thesis_step(&mut self) {
        self.set_dt(Self::THESIS_DT);
    }
}

impl Default for SimSpec {
    fn default() -> Self {
        SimSpec {
            integrator: IntegratorKind::Rk3,
            dt: Self::default_dt(),
            duration: Self::default_duration(),
            control: ControlMode::Continuous,
            record_interval: Self::default_record(),
            tolerance: Tolerance::default(),
            max_step: None,
            stage_timers: false,
            share_kinematics: true,
        }
    }
}

/// How the simulated arm differs from the controller's model (thesis eq. 5.8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Every link mass and inertia of the plant is the controller's times this (default 1:
    /// the controller knows the plant exactly).
    #[serde(default = "PlantSpec::one")]
    pub mass_scale: f64,
    /// Joint friction `F(q̇)` the controller does not model. Unset for a URDF robot
    /// whose joints declare `<dynamics damping friction>`: those, as viscous `b_i` and
    /// Coulomb `f_c,i` coefficients with the default smoothing ([`Friction::from_urdf`]);
    /// set (an empty `{}` for none), it replaces them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<Friction>,
    /// Disturbance torque `ξ_d(t)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<Disturbance>,
    /// Forward-dynamics algorithm (default: articulated-body).
    #[serde(default)]
    pub dynamics: ForwardDynamics,
    /// Which physics simulates the arm (default `"lwa4"`: eq. 5.8 by `lwa4-kin`;
    /// `"rapier"`: the arm as a rapier3d multibody, [`crate::rapier_plant`]). Written out
    /// only when it is not the default.
    #[serde(default, skip_serializing_if = "PlantEngine::is_default")]
    pub engine: PlantEngine,
    /// Capsule radius of the links in the rapier plant, m (default
    /// [`crate::rapier_plant::DEFAULT_LINK_RADIUS`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_radius: Option<f64>,
}

/// The physics that simulates the arm (`plant.engine`; `--plant` on the command line,
/// `plant=` in Python). Its names are its serde names ([`lwa4_ctrl::names`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PlantEngine {
    /// lwa4's own: thesis eq. 5.8 solved by `lwa4-kin` (ABA or CRBA), integrated by
    /// `sim.integrator`.
    #[default]
    Lwa4,
    /// rapier3d-f64's multibody in reduced coordinates, stepped by rapier at `sim.dt`
    /// (semi-implicit Euler) with the controller held over each step
    /// ([`crate::rapier_plant`]).
    Rapier,
}

impl PlantEngine {
    fn is_default(&self) -> bool {
        *self == PlantEngine::default()
    }
}

impl PlantSpec {
    fn one() -> f64 {
        1.0
    }
}

impl Default for PlantSpec {
    fn default() -> Self {
        PlantSpec {
            mass_scale: 1.0,
            friction: None,
            disturbance: None,
            dynamics: ForwardDynamics::Aba,
            engine: PlantEngine::Lwa4,
            link_radius: None,
        }
    }
}

/// One closed-loop experiment. See the [module docs](self).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (output directory, plot titles).
    pub name: String,
    /// One line on what the experiment shows.
    #[serde(default)]
    pub description: String,
    /// The robot (default the built-in LWA4).
    #[serde(default)]
    pub robot: RobotSpec,
    /// Start configuration, rad (default: the thesis's q0 for the LWA4, zeros otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q0: Option<Vec<f64>>,
    /// Start velocities, rad/s (default: at rest).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qd0: Option<Vec<f64>>,
    /// The controller (`lwa4-ctrl`'s spec; default: the thesis's free-motion controller on
    /// the reference trajectory). Its `clearance` scene, or else the objective's obstacles,
    /// is what the simulator measures clearances against.
    #[serde(default)]
    pub controller: ControllerSpec,
    /// Differences of the plant from the controller's model.
    #[serde(default)]
    pub plant: PlantSpec,
    /// Integration and recording.
    #[serde(default)]
    pub sim: SimSpec,
    /// Old spellings found in the text this scenario was read from (not part of its value).
    #[serde(skip)]
    deprecations: Deprecations,
}

/// The deprecation notes of a scenario read from text: one line per old spelling that is
/// still read for one release (see [`Scenario::deprecations`]). They describe the text,
/// not the scenario, so two scenarios compare equal whatever their notes.
#[derive(Debug, Clone, Default)]
struct Deprecations(Vec<String>);

impl PartialEq for Deprecations {
    fn eq(&self, _: &Deprecations) -> bool {
        true
    }
}

/// A file-format name renamed in this release, still read (with a note) until the next:
/// in the object at `path` (keys from the scenario's root; `*` for every element of an
/// array), the key `old` is read as `new`.
struct RenamedKey {
    path: &'static [&'static str],
    old: &'static str,
    new: &'static str,
}

/// Every old spelling still read. `Disturbance` used `"kind"` as its tag key; every other
/// tagged enum uses `"type"`.
const RENAMED_KEYS: [RenamedKey; 1] = [RenamedKey { path: &["plant", "disturbance"], old: "kind", new: "type" }];

/// Rewrites the old spellings of [`RENAMED_KEYS`] in `v` and returns one note per rewrite.
fn migrate(v: &mut serde_json::Value) -> Vec<String> {
    let mut notes = Vec::new();
    for r in &RENAMED_KEYS {
        let mut node = Some(&mut *v);
        for key in r.path {
            node = node.and_then(|n| n.get_mut(*key));
        }
        if let Some(serde_json::Value::Object(map)) = node
            && !map.contains_key(r.new)
            && let Some(x) = map.remove(r.old)
        {
            map.insert(r.new.to_string(), x);
            notes.push(format!(
                "{}: the key \"{}\" is deprecated and will not be read after this release; write \"{}\" (`lwa4 show FILE` prints the file with the new spelling)",
                r.path.join("."),
                r.old,
                r.new
            ));
        }
    }
    notes
}

impl Scenario {
    /// A scenario called `name` with every default: the thesis's free-motion experiment.
    pub fn new(name: impl Into<String>) -> Scenario {
        Scenario {
            name: name.into(),
            description: String::new(),
            robot: RobotSpec::Lwa4,
            q0: None,
            qd0: None,
            controller: ControllerSpec::default(),
            plant: PlantSpec::default(),
            sim: SimSpec::default(),
            deprecations: Deprecations::default(),
        }
    }

    /// The deprecation notes of the text this scenario was read from
    /// ([`Scenario::from_json`], [`Scenario::from_toml`], [`Scenario::from_value`],
    /// [`Scenario::load`], [`Scenario::resolve`]): one line per old spelling, e.g. a
    /// disturbance tagged `"kind"` instead of `"type"`. Empty for a scenario written with
    /// today's names or built in code. A program shows each to its user (the CLI prints
    /// `warning: NOTE` on stderr, Python raises a `DeprecationWarning`); writing the
    /// scenario out (`to_json`, `to_toml`, `lwa4 show`) uses the new spellings.
    pub fn deprecations(&self) -> &[String] {
        &self.deprecations.0
    }

    /// The built-in scenario `name` (one of [`BUILTIN`] or [`STACK_SCENARIOS`]).
    pub fn builtin(name: &str) -> Result<Scenario> {
        if let Some(base) = name.strip_suffix(LIMITED_SUFFIX) {
            let s = Scenario::builtin(base)?;
            if !s.can_enforce_limits() {
                return Err(SimError::UnknownScenario { name: name.into(), known: known_names() });
            }
            return Ok(s.limited());
        }
        let mut s = Scenario::new(name);
        let obstacles = |spheres: Vec<SphereSpec>, vm: f64| ObjectiveSpec::Obstacles {
            spheres,
            vm,
            law: EscapeLaw::Thesis,
            link_radius: 0.0,
        };
        let point = |x: f64, y: f64, z: f64| SphereSpec::fixed(Vec3::new(x, y, z), 0.0);
        let (description, objective) = match name {
            "free_motion" => ("free self-motion, θ̈_N = 0 (thesis §6.3.1)", None),
            "joint_motion_min" => {
                ("joint-motion minimisation, k = 50 (thesis §6.3.2)", Some(ObjectiveSpec::JointMotion { k: 50.0 }))
            }
            "singularity" => {
                ("singularity avoidance, k = 50 (thesis §6.3.3)", Some(ObjectiveSpec::Singularity { k: 50.0 }))
            }
            "impact_max" => (
                "static impact force maximisation along x, k = 30 (thesis §6.3.4.1)",
                Some(ObjectiveSpec::ImpactForce { k: 30.0, u: Vec3::x(), maximize: true }),
            ),
            "impact_min" => (
                "static impact force minimisation along x, k = 100 (thesis §6.3.4.2)",
                Some(ObjectiveSpec::ImpactForce { k: 100.0, u: Vec3::x(), maximize: false }),
            ),
            "obstacle_one" => (
                "one static point obstacle, v_m = 50 (thesis §6.3.5)",
                Some(obstacles(vec![point(0.0, -0.05, 0.6)], 50.0)),
            ),
            "obstacle_two" => (
                "two static point obstacles, v_m = 30 (thesis §6.3.5)",
                Some(obstacles(vec![point(0.15, 0.15, 0.55), point(-0.05, -0.15, 0.65)], 30.0)),
            ),
            "obstacle_moving" => {
                let (description, objective) = moving_obstacle();
                (description, Some(objective))
            }
            _ if STACK_SCENARIOS.contains(&name) => return Ok(stack_scenario(name)),
            _ => return Err(SimError::UnknownScenario { name: name.into(), known: known_names() }),
        };
        s.description = description.into();
        s.controller.objective = objective;
        Ok(s)
    }

    /// The same scenario with the real arm's limits enforced (`NAME_limited`, issue 12,
    /// docs/design.md §13): `controller.limits` in enforce mode with the robot's limits, and
    /// the full `N_c = C q̇ + G` model — exact limits need the controller's `q̈` to be the
    /// plant's, which the thesis's gravity-only model (Coriolis terms neglected) is not.
    pub fn limited(&self) -> Scenario {
        let mut s = self.clone();
        s.name = format!("{}{LIMITED_SUFFIX}", self.name);
        s.description = format!("{}, LWA4D limits enforced", self.description);
        s.controller.model = lwa4_ctrl::BiasModel::Full;
        s.controller.limits = Some(lwa4_ctrl::LimitsSpec::enforce());
        s
    }

    /// True when [`Scenario::limited`] of this scenario runs: every scenario but a weighted
    /// task stack (saturation in the null space keeps priorities, and a weighted stack has
    /// none: `lwa4_ctrl::TaskController::set_limits` refuses it). The built-in `NAME_limited`
    /// exist exactly for the built-ins where this holds ([`Scenario::limited_variants`]).
    pub fn can_enforce_limits(&self) -> bool {
        self.controller.tasks.is_none() || self.controller.mode == lwa4_ctrl::PriorityMode::Strict
    }

    /// The names `NAME_limited` of the built-ins in `names` (e.g. [`BUILTIN`],
    /// [`STACK_SCENARIOS`]) that have a limited variant ([`Scenario::can_enforce_limits`]),
    /// in their order: the one rule, `NAME` + [`LIMITED_SUFFIX`], for every list.
    pub fn limited_variants(names: &[&str]) -> Result<Vec<String>> {
        let mut out = Vec::with_capacity(names.len());
        for name in names {
            if Scenario::builtin(name)?.can_enforce_limits() {
                out.push(format!("{name}{LIMITED_SUFFIX}"));
            }
        }
        Ok(out)
    }

    /// The same scenario with the subtask switched off (free self-motion, θ̈_N = 0), still
    /// measuring clearance against its obstacles: the baseline the thesis compares against.
    pub fn free_motion_baseline(&self) -> Scenario {
        let mut s = self.clone();
        s.name = format!("{}_free", self.name);
        s.description = format!("free self-motion with the obstacles of {}", self.name);
        s.controller.clearance = self.obstacle_scene();
        s.controller.objective = None;
        s
    }

    /// The obstacles the simulator measures clearance against: the controller's
    /// `clearance` scene, else the objective's obstacles, else none.
    pub fn obstacle_scene(&self) -> Option<SceneSpec> {
        self.controller.clearance.clone().or_else(|| self.controller.objective.as_ref().and_then(|o| o.scene()))
    }

    /// The start configuration: `q0`, or the thesis's for the LWA4 (zeros for others).
    pub fn start_configuration(&self, robot: &Robot) -> Vec<f64> {
        match (&self.q0, &self.robot) {
            (Some(q), _) => q.clone(),
            (None, RobotSpec::Lwa4) => LWA4_Q0.to_vec(),
            (None, RobotSpec::Lwa4LinearAxis) => std::iter::once(0.0).chain(LWA4_Q0).collect(),
            (None, RobotSpec::Panda) => PANDA_READY.to_vec(),
            (None, _) => vec![0.0; robot.dof()],
        }
    }

    /// Checks every field the simulator itself owns (the controller and plant specs are
    /// checked when they are built).
    pub fn validate(&self) -> Result<()> {
        let sim = &self.sim;
        let pos = |field: &str, v: f64| -> Result<()> {
            if !v.is_finite() || v <= 0.0 {
                return Err(SimError::invalid(field, format!("must be positive and finite, got {v}")));
            }
            Ok(())
        };
        if self.name.trim().is_empty() {
            return Err(SimError::invalid("name", "must not be empty"));
        }
        if self.name.contains(['/', '\\']) || self.name == "." || self.name == ".." {
            return Err(SimError::invalid("name", "is used as a directory name: no '/', '\\', '.' or '..'"));
        }
        pos("sim.dt", sim.dt)?;
        pos("sim.duration", sim.duration)?;
        pos("sim.record_interval", sim.record_interval)?;
        // One step-count rule (SimSpec::MAX_STEPS) for every way of making a run long: the
        // fixed step, the adaptive step's bound and the control period.
        let steps = |field: &str, what: &str, h: f64| -> Result<()> {
            if sim.duration / h > SimSpec::MAX_STEPS {
                return Err(SimError::invalid(
                    field,
                    format!("{h} s over {} s is more than 10⁸ {what} (the limit of one run)", sim.duration),
                ));
            }
            Ok(())
        };
        steps("sim.dt", "steps", sim.dt)?;
        if sim.duration / sim.record_interval > SimSpec::MAX_SAMPLES {
            return Err(SimError::invalid("sim.record_interval", "more than 10⁷ recorded samples"));
        }
        if sim.integrator != IntegratorKind::Bs23 && sim.record_interval < sim.dt * (1.0 - 1e-9) {
            return Err(SimError::invalid(
                "sim.record_interval",
                format!("must be at least one step ({} s), got {}", sim.dt, sim.record_interval),
            ));
        }
        if let Some(m) = sim.max_step {
            pos("sim.max_step", m)?;
            if sim.integrator == IntegratorKind::Bs23 {
                steps("sim.max_step", "steps", m)?;
            }
        }
        pos("sim.tolerance.atol", sim.tolerance.atol)?;
        pos("sim.tolerance.rtol", sim.tolerance.rtol)?;
        if let ControlMode::Zoh { period } = sim.control {
            pos("sim.control.period", period)?;
            steps("sim.control.period", "control updates", period)?;
            if sim.integrator != IntegratorKind::Bs23 {
                let k = period / sim.dt;
                if k < 1.0 - 1e-9 || (k - k.round()).abs() > 1e-6 * k.max(1.0) {
                    return Err(SimError::invalid(
                        "sim.control.period",
                        format!("must be a whole number of steps of {} s, got {period}", sim.dt),
                    ));
                }
            }
        }
        let p = &self.plant;
        pos("plant.mass_scale", p.mass_scale)?;
        if let Some(r) = p.link_radius
            && (!r.is_finite() || r < 0.0)
        {
            return Err(SimError::invalid("plant.link_radius", format!("must be finite and ≥ 0, got {r}")));
        }
        if p.engine == PlantEngine::Rapier {
            if p.friction.is_some() || p.disturbance.is_some() {
                return Err(SimError::invalid(
                    "plant.engine",
                    "the rapier plant models neither friction nor a disturbance: remove plant.friction and plant.disturbance",
                ));
            }
            if sim.integrator == IntegratorKind::Bs23 {
                return Err(SimError::invalid(
                    "sim.integrator",
                    "the rapier plant steps at the fixed sim.dt: 'bs23' (adaptive) does not apply",
                ));
            }
        }
        for (field, v) in [("q0", &self.q0), ("qd0", &self.qd0)] {
            if let Some(v) = v
                && let Some(x) = v.iter().find(|x| !x.is_finite())
            {
                return Err(SimError::invalid(field, format!("must be finite, got {x}")));
            }
        }
        self.validate_extent()
    }

    /// The checks that keep every number a run produces finite: at least one step (a run
    /// of no step has no metrics), a duration within [`lwa4_kin::bounds::MAX_TIME`].
    /// Called by [`Scenario::validate`] after the per-field checks.
    fn validate_extent(&self) -> Result<()> {
        let sim = &self.sim;
        if sim.duration < sim.dt {
            return Err(SimError::invalid(
                "sim.duration",
                format!("must be at least one step (sim.dt = {} s), got {} s", sim.dt, sim.duration),
            ));
        }
        if sim.duration > lwa4_kin::bounds::MAX_TIME {
            return Err(SimError::invalid(
                "sim.duration",
                format!(
                    "must be at most {:e} s (lwa4_kin::bounds::MAX_TIME), got {}",
                    lwa4_kin::bounds::MAX_TIME,
                    sim.duration
                ),
            ));
        }
        Ok(())
    }

    /// Reads a scenario from JSON text (old spellings are read, with
    /// [`Scenario::deprecations`] notes).
    pub fn from_json(text: &str) -> Result<Scenario> {
        let parse_err = |e: serde_json::Error| SimError::Parse { what: "scenario JSON".into(), reason: e.to_string() };
        match serde_json::from_str(text) {
            Ok(s) => Ok(s),
            // Only a text that fails as written is searched for old spellings, so that the
            // errors of every other text keep their line and column.
            Err(e) => Scenario::migrated(serde_json::from_str(text).map_err(parse_err)?, "scenario JSON")
                .unwrap_or(Err(parse_err(e))),
        }
    }

    /// Reads a scenario from TOML text (old spellings are read, with
    /// [`Scenario::deprecations`] notes).
    pub fn from_toml(text: &str) -> Result<Scenario> {
        let parse_err = |e: toml::de::Error| SimError::Parse {
            what: "scenario TOML".into(),
            reason: e.to_string().lines().collect::<Vec<_>>().join(" "),
        };
        match toml::from_str(text) {
            Ok(s) => Ok(s),
            Err(e) => {
                let table: toml::Table = toml::from_str(text).map_err(parse_err)?;
                let value = serde_json::to_value(&table)
                    .map_err(|e| SimError::Parse { what: "scenario TOML".into(), reason: e.to_string() })?;
                Scenario::migrated(value, "scenario TOML").unwrap_or(Err(parse_err(e)))
            }
        }
    }

    /// Reads a scenario from JSON data (what Python's dicts become; old spellings are read,
    /// with [`Scenario::deprecations`] notes).
    pub fn from_value(value: serde_json::Value) -> Result<Scenario> {
        let parse_err = |e: serde_json::Error| SimError::Parse { what: "scenario".into(), reason: e.to_string() };
        match serde_json::from_value(value.clone()) {
            Ok(s) => Ok(s),
            Err(e) => Scenario::migrated(value, "scenario").unwrap_or(Err(parse_err(e))),
        }
    }

    /// `value` with its old spellings rewritten, as a scenario carrying the notes; `None`
    /// when it has no old spelling (the caller's error stands).
    fn migrated(mut value: serde_json::Value, what: &str) -> Option<Result<Scenario>> {
        let notes = migrate(&mut value);
        if notes.is_empty() {
            return None;
        }
        Some(
            serde_json::from_value::<Scenario>(value)
                .map(|mut s| {
                    s.deprecations = Deprecations(notes);
                    s
                })
                .map_err(|e| SimError::Parse { what: what.into(), reason: e.to_string() }),
        )
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self)
            .map_err(|e| SimError::Parse { what: "scenario (to JSON)".into(), reason: e.to_string() })
    }

    /// TOML.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| SimError::Parse { what: "scenario (to TOML)".into(), reason: e.to_string() })
    }

    /// Reads a `.json` or `.toml` scenario file. A relative URDF path in it is taken
    /// relative to the file's directory.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| SimError::Io { path: path.display().to_string(), reason: e.to_string() })?;
        let parsed = match path.extension().and_then(|e| e.to_str()) {
            Some("toml") => Scenario::from_toml(&text),
            _ => Scenario::from_json(&text),
        };
        let mut s = parsed.map_err(|e| match e {
            SimError::Parse { reason, .. } => SimError::Parse { what: path.display().to_string(), reason },
            other => other,
        })?;
        if let RobotSpec::Urdf { path: urdf, .. } = &mut s.robot
            && urdf.is_relative()
            && let Some(dir) = path.parent()
        {
            *urdf = dir.join(&*urdf);
        }
        Ok(s)
    }

    /// A built-in name, or else a scenario file.
    pub fn resolve(name_or_path: &str) -> Result<Scenario> {
        let base = name_or_path.strip_suffix(LIMITED_SUFFIX).unwrap_or(name_or_path);
        if BUILTIN.contains(&base) || STACK_SCENARIOS.contains(&base) {
            return Scenario::builtin(name_or_path);
        }
        let p = Path::new(name_or_path);
        let looks_like_file = p.extension().is_some_and(|e| e == "json" || e == "toml")
            || name_or_path.contains(std::path::MAIN_SEPARATOR);
        if looks_like_file || p.is_file() {
            Scenario::load(p)
        } else {
            Err(SimError::UnknownScenario { name: name_or_path.into(), known: known_names() })
        }
    }
}

/// Every built-in name, for error messages.
fn known_names() -> String {
    BUILTIN.iter().chain(&STACK_SCENARIOS).copied().collect::<Vec<_>>().join(", ")
}

/// The Panda's "ready" posture (franka_ros's `panda_arm` default: elbow bent, wrist down),
/// the default start of [`RobotSpec::Panda`], rad.
pub const PANDA_READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

/// The task-stack experiments ([`STACK_SCENARIOS`]; docs/design.md §12). All run 20 s on the
/// thesis's reference path (docs/design.md §5) from the tool point at the start, with the
/// thesis's gains (100) on every task, `K_N = 100 I`, `N_c = G(q)`, RK3 at 1 ms.
///
/// - `pose`: the LWA4's tool pose — the reference path and the orientation it starts with —
///   as one 6-D level (one degree of self-motion left on 7 joints), singularity avoidance
///   (k = 50) underneath.
/// - `priorities`: from [`PRIORITIES_Q0`] (the tool near the thesis's start, the elbow swung
///   3.2 cm below the highest point the tool point leaves it), level 1 the tool point on the
///   path, level 2 the elbow's height (the origin of `link_4`, axis z, damped
///   pseudo-inverse) raised from its start by [`ELBOW_RISE`] between 3 and 5 s, held for
///   1 s and lowered back between 6 and 8 s; joint-motion minimisation underneath. While
///   the tool goes along +y (0–4 s) the highest elbow it leaves sinks to about 2 cm above
///   the start: the rise is feasible at first and then conflicts with level 1, which wins.
///   Near that highest point the elbow height is at an extremum of the self-motion
///   (`J̃_2 → 0`, an algorithmic singularity), which the damped level crosses with a
///   bounded `J̃_2^#`. The exact model (`"model": "full"`), so that level 1's error shows
///   the priorities alone. `priorities_weighted`: the same stack in weighted mode.
/// - `panda_pose`: the Panda's flange pose (path and start orientation) from
///   [`PANDA_READY`], joint-limit avoidance (k = 1) underneath.
/// - `linear_axis`: the LWA4 on its linear axis (8 joints): level 1 the tool point on the
///   path, level 2 the carriage's x driven 0.2 m along the rail and back (0–10 s, 10–20 s);
///   singularity avoidance underneath (the 2 degrees of self-motion left).
fn stack_scenario(name: &str) -> Scenario {
    use lwa4_ctrl::task::{FrameSpec, LevelSpec, OrientationSpec, TaskSpec};
    use lwa4_ctrl::{GainValue, PathSegment, PinvPolicy, TrajectorySpec};
    let g = || GainValue::Scalar(lwa4_ctrl::THESIS_GAIN);
    let pose = || {
        LevelSpec::single(TaskSpec::Pose {
            frame: FrameSpec::Named("tool".into()),
            position: None,
            orientation: OrientationSpec::Initial,
            kp: g(),
            kv: g(),
            kp_rot: lwa4_ctrl::THESIS_GAIN,
            kv_rot: g(),
        })
    };
    let position = |frame: &str, axes: &str, reference: Option<TrajectorySpec>| TaskSpec::Position {
        frame: FrameSpec::Named(frame.into()),
        axes: axes.into(),
        reference,
        kp: g(),
        kv: g(),
    };
    let mut s = Scenario::new(name);
    let c = &mut s.controller;
    match name {
        "pose" => {
            s.description =
                "tool pose (path + start orientation, 6-D on 7 joints), singularity avoidance k = 50 underneath".into();
            c.tasks = Some(vec![pose()]);
            c.objective = Some(ObjectiveSpec::Singularity { k: 50.0 });
        }
        "priorities" | "priorities_weighted" => {
            let line = |dz: f64, duration: f64| PathSegment::Line { to: Vec3::new(0.0, 0.0, dz), duration };
            let hold = |duration: f64| PathSegment::Hold { duration };
            let elbow = TrajectorySpec::Path {
                origin: None,
                segments: vec![hold(3.0), line(ELBOW_RISE, 2.0), hold(1.0), line(0.0, 2.0), hold(12.0)],
            };
            s.q0 = Some(PRIORITIES_Q0.iter().map(|d| d.to_radians()).collect());
            // The exact model: level 1's error then shows the priorities alone (under the
            // thesis's gravity-only N_c the elbow's unmodelled Coriolis torques move the tool
            // point by up to 1 mm, the model's effect, not the stack's).
            c.model = lwa4_ctrl::BiasModel::Full;
            let level2 = LevelSpec {
                tasks: vec![position("link_4", "z", Some(elbow))],
                pinv: PinvPolicy::Damped { threshold: 0.04, max_damping: 0.04 },
                weight: 1.0,
            };
            c.tasks = Some(vec![LevelSpec::single(position("tool", "xyz", None)), level2]);
            c.objective = Some(ObjectiveSpec::JointMotion { k: 50.0 });
            if name == "priorities" {
                s.description = "level 1 tool point on the path, level 2 elbow height raised beyond what level 1 leaves (damped), joint-motion minimisation underneath".into();
            } else {
                c.mode = lwa4_ctrl::PriorityMode::Weighted;
                s.description =
                    "the priorities stack with its levels summed with equal weights (no priority), for contrast".into();
            }
        }
        "panda_pose" => {
            s.description =
                "Franka Panda flange pose (path + start orientation), joint-limit avoidance k = 1 underneath".into();
            s.robot = RobotSpec::Panda;
            c.tasks = Some(vec![pose()]);
            c.objective = Some(ObjectiveSpec::JointLimits { k: 1.0 });
        }
        _ => {
            s.description = "LWA4 on a linear axis (8 joints): tool point on the path, carriage 0.2 m along the rail and back, singularity avoidance underneath".into();
            s.robot = RobotSpec::Lwa4LinearAxis;
            let rail = TrajectorySpec::Path {
                origin: None,
                segments: vec![
                    PathSegment::Line { to: Vec3::new(0.2, 0.0, 0.0), duration: 10.0 },
                    PathSegment::Line { to: Vec3::zeros(), duration: 10.0 },
                ],
            };
            c.tasks = Some(vec![
                LevelSpec::single(position("tool", "xyz", None)),
                LevelSpec::single(position("carriage", "x", Some(rail))),
            ]);
            c.objective = Some(ObjectiveSpec::Singularity { k: 50.0 });
        }
    }
    s
}

/// How far the `priorities` elbow reference rises above the elbow's height at `q0`, m.
pub const ELBOW_RISE: f64 = 0.05;

/// The start of `priorities`, degrees: the tool point 2.2 mm from the thesis's start
/// ([`lwa4_kin::LWA4_Q0`]'s) with the elbow swung along the self-motion: 3.2 cm below the
/// highest point the tool point leaves it (there the elbow height is at an extremum of the
/// self-motion and `J̃_2 = 0`, as at the thesis's own q0), `σ(J̃_2) ≈ 0.063`, above the
/// level's damping threshold.
pub const PRIORITIES_Q0: [f64; 7] = [-28.0, -38.0, 83.0, -35.0, 0.0, 0.0, 0.0];

/// `obstacle_moving` (ours; docs/design.md §6: the thesis's title promises moving obstacles, its
/// runs are static).
///
/// A sphere of radius 5 cm moves at 4 cm/s along −y on the line `x = 0.14 m, z = 0.62 m`,
/// from `y = 0.40 m` at `t = 0` to `y = −0.40 m` at 20 s. That line runs through the elbow
/// `O4` (at ≈ (0.14, 0, 0.60) m at q0, within a few cm of it for the whole reference motion)
/// and crosses the arm's plane at `t ≈ 10 s`. The links are capsules of radius 4 cm.
/// Without avoidance the arm collides — the free-motion run and the calm joint-motion-
/// minimisation run both pass 8–9 cm inside the sphere (see `docs/reproduction.md`) —
/// while the avoidance run swings the elbow out of the way.
///
/// The thesis's escape law `v_m e^(−d)` never switches off (§6.3.5: "the escape velocity is
/// minimized but does not go to zero"), so far from the sphere it would keep pushing; this
/// run uses the surface-of-influence law the thesis asks for (ch. 7): zero beyond 20 cm,
/// rising smoothly to `v_m = 5 m/s` at a 2 cm safety distance. Smaller `v_m` (2) or a
/// narrower influence zone lets the sphere catch the elbow; the choice is the smallest
/// round values that clear it with margin at this speed (and still at 6 cm/s).
fn moving_obstacle() -> (&'static str, ObjectiveSpec) {
    let sphere = SphereSpec {
        radius: 0.05,
        motion: MotionSpec::Linear { start: Vec3::new(0.14, 0.40, 0.62), velocity: Vec3::new(0.0, -0.04, 0.0) },
    };
    (
        "a sphere (r = 5 cm) moving at 4 cm/s along −y through the elbow; links as capsules (r = 4 cm), surface-of-influence law, v_m = 5 (ours)",
        ObjectiveSpec::Obstacles {
            spheres: vec![sphere],
            vm: 5.0,
            law: EscapeLaw::Soi { influence: 0.20, safety: 0.02 },
            link_radius: 0.04,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_round_trips_through_json_and_toml() {
        for name in BUILTIN {
            let s = Scenario::builtin(name).unwrap();
            s.validate().unwrap();
            let j = s.to_json().unwrap();
            assert_eq!(Scenario::from_json(&j).unwrap(), s, "{name} JSON:\n{j}");
            let t = s.to_toml().unwrap();
            assert_eq!(Scenario::from_toml(&t).unwrap(), s, "{name} TOML:\n{t}");
        }
    }

    #[test]
    fn minimal_file_is_the_thesis_free_motion() {
        let s = Scenario::from_json(r#"{"name": "x"}"#).unwrap();
        let mut f = Scenario::builtin("free_motion").unwrap();
        f.name = "x".into();
        f.description.clear();
        assert_eq!(s, f);
        assert_eq!(s.sim.dt, 1e-3);
        assert_eq!(s.sim.duration, 20.0);
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        assert!(matches!(Scenario::builtin("nope"), Err(SimError::UnknownScenario { .. })));
        assert!(matches!(Scenario::from_json("{"), Err(SimError::Parse { .. })));
        assert!(matches!(Scenario::from_json(r#"{"name":"x","bogus":1}"#), Err(SimError::Parse { .. })));
        let mut s = Scenario::builtin("free_motion").unwrap();
        s.sim.dt = -1e-3;
        assert!(matches!(s.validate(), Err(SimError::InvalidScenario { .. })));
        s.sim.dt = f64::NAN;
        assert!(s.validate().is_err());
        s.sim.dt = 1e-3;
        s.sim.control = ControlMode::Zoh { period: 1.5e-3 };
        assert!(s.validate().is_err());
        s.sim.control = ControlMode::Zoh { period: 2e-3 };
        s.validate().unwrap();
        s.q0 = Some(vec![f64::INFINITY; 7]);
        assert!(s.validate().is_err());
        s.q0 = None;
        s.name = "../x".into();
        assert!(s.validate().is_err());
    }

    const OLD_JSON: &str = r#"{ "name": "x", "plant": { "disturbance": { "kind": "sinusoid", "amplitude": [1, 0, 0, 0, 0, 0, 0], "frequency_hz": 2 } } }"#;
    const OLD_TOML: &str =
        "name = \"x\"\n[plant.disturbance]\nkind = \"sinusoid\"\namplitude = [1, 0, 0, 0, 0, 0, 0]\nfrequency_hz = 2\n";

    fn sinusoid() -> Scenario {
        let mut s = Scenario::new("x");
        s.plant.disturbance = Some(Disturbance::Sinusoid {
            amplitude: vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            frequency_hz: 2.0,
            phase: 0.0,
        });
        s
    }

    #[test]
    fn the_old_disturbance_tag_is_read_with_a_note() {
        let from_value = Scenario::from_value(serde_json::from_str(OLD_JSON).unwrap()).unwrap();
        for s in [Scenario::from_json(OLD_JSON).unwrap(), Scenario::from_toml(OLD_TOML).unwrap(), from_value] {
            assert_eq!(s, sinusoid());
            assert_eq!(s.deprecations().len(), 1, "{:?}", s.deprecations());
            let note = &s.deprecations()[0];
            assert!(note.starts_with("plant.disturbance: the key \"kind\" is deprecated"), "{note}");
            assert!(note.contains("write \"type\""), "{note}");
            // Written out: the new spelling, and no note when read back.
            let j = s.to_json().unwrap();
            assert!(j.contains(r#""type": "sinusoid""#) && !j.contains("kind"), "{j}");
            assert!(Scenario::from_json(&j).unwrap().deprecations().is_empty());
            let t = s.to_toml().unwrap();
            assert!(!t.contains("kind"), "{t}");
            assert!(Scenario::from_toml(&t).unwrap().deprecations().is_empty());
        }
        assert!(sinusoid().deprecations().is_empty());
    }

    #[test]
    fn an_old_spelling_with_another_error_reports_that_error() {
        let bad = OLD_JSON.replace("frequency_hz", "frequency");
        let e = Scenario::from_json(&bad).unwrap_err().to_string();
        assert!(e.contains("unknown field `frequency`"), "{e}");
        // Both keys: the new one wins and the old one is an unknown field.
        let both = OLD_JSON.replace(r#""kind": "sinusoid","#, r#""kind": "sinusoid", "type": "sinusoid","#);
        let e = Scenario::from_json(&both).unwrap_err().to_string();
        assert!(e.contains("unknown field `kind`"), "{e}");
        // A plain error keeps its line and column.
        let e = Scenario::from_json("{\n \"name\": \"x\",\n \"bogus\": 1 }").unwrap_err().to_string();
        assert!(e.contains("line 3"), "{e}");
    }

    #[test]
    fn every_scenario_type_rejects_unknown_fields() {
        for json in [
            r#"{ "name": "x", "robot": { "type": "lwa4", "bogus": 1 } }"#,
            r#"{ "name": "x", "sim": { "control": { "type": "continuous", "bogus": 1 } } }"#,
            r#"{ "name": "x", "sim": { "control": { "type": "zoh", "period": 0.001, "bogus": 1 } } }"#,
            r#"{ "name": "x", "sim": { "tolerance": { "atol": 1e-9, "bogus": 1 } } }"#,
            r#"{ "name": "x", "sim": { "bogus": 1 } }"#,
            r#"{ "name": "x", "plant": { "bogus": 1 } }"#,
            r#"{ "name": "x", "plant": { "friction": { "bogus": 1 } } }"#,
            r#"{ "name": "x", "plant": { "disturbance": { "type": "constant", "torque": [], "bogus": 1 } } }"#,
            r#"{ "name": "x", "controller": { "pinv": { "type": "svd", "bogus": 1 } } }"#,
        ] {
            let e = Scenario::from_json(json).unwrap_err().to_string();
            assert!(e.contains("unknown field `bogus`"), "{json}: {e}");
        }
        let s = Scenario::from_json(r#"{ "name": "x", "sim": { "tolerance": { "atol": 1e-9 } } }"#).unwrap();
        assert_eq!((s.sim.tolerance.atol, s.sim.tolerance.rtol), (1e-9, Tolerance::default().rtol));
    }

    #[test]
    fn integrator_names_are_the_serde_names() {
        for (name, kind) in [("rk3", IntegratorKind::Rk3), ("rk4", IntegratorKind::Rk4), ("bs23", IntegratorKind::Bs23)]
        {
            assert_eq!(lwa4_ctrl::names::name(&kind), name);
            assert_eq!(lwa4_ctrl::names::parse::<IntegratorKind>("integrator", name).unwrap(), kind);
        }
        let e = lwa4_ctrl::names::parse::<IntegratorKind>("integrator", "euler").unwrap_err().to_string();
        assert_eq!(e, "integrator: unknown name 'euler'; expected one of 'rk3', 'rk4', 'bs23'");
        assert_eq!(lwa4_ctrl::names::variants::<ForwardDynamics>(), ["aba", "crba"]);
    }

    #[test]
    fn baseline_keeps_the_obstacles_for_clearance() {
        let s = Scenario::builtin("obstacle_two").unwrap();
        let b = s.free_motion_baseline();
        assert!(b.controller.objective.is_none());
        assert_eq!(b.obstacle_scene().unwrap().spheres.len(), 2);
    }
}
