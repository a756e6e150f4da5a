//! The controller described by data: a serde value a scenario file carries.
//!
//! [`ControllerSpec`] names every choice of the controller — gains, pseudo-inverse policy,
//! `N_c` model, objective (weighted sums included), obstacles and their motion, the
//! trajectory — and [`ControllerSpec::build`] turns it into a [`Controller`] for a robot
//! and start configuration. Every field has the thesis's default, so `{}` is the thesis's
//! free-motion controller on the reference trajectory. In JSON:
//!
//! ```json
//! {
//!   "gains": { "kp": 100, "kv": 100, "kn": 100 },
//!   "pinv": { "type": "damped", "threshold": 0.04, "max_damping": 0.04 },
//!   "model": "gravity",
//!   "objective": { "type": "sum", "terms": [
//!     { "weight": 1.0, "objective": { "type": "singularity", "k": 50 } },
//!     { "weight": 1.0, "objective": { "type": "obstacles", "vm": 30,
//!        "spheres": [ { "motion": { "type": "static", "position": [0.15, 0.15, 0.55] } } ] } }
//!   ] },
//!   "trajectory": { "type": "reference" }
//! }
//! ```
//!
//! Vectors are JSON arrays `[x, y, z]`; a gain is a number (all axes/joints alike) or an
//! array (one per axis/joint).
//!
//! Every tagged enum is tagged by `"type"`, whose values are the variants' snake_case names
//! — the names the CLI and Python use too ([`crate::names`]). Every type rejects a field it
//! does not know (field-less variants too, through [`no_fields`]), so a misspelt key is an
//! error, never silently ignored. Defaults are named constants: [`crate::THESIS_GAIN`],
//! [`THESIS_OBJECTIVE_GAIN`], [`THESIS_ESCAPE_SPEED`], [`DEFAULT_OBJECTIVE_GAIN`],
//! [`default_direction`], and the policy defaults of [`crate::pinv`].

use std::sync::Arc;

use lwa4_kin::Robot;
use lwa4_kin::math::Vec3;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::controller::{BiasModel, Controller, ControllerConfig, Gains, THESIS_GAIN, check_gain};
use crate::error::{CtrlError, Result};
use crate::objective::{
    EscapeLaw, ImpactForce, ImpactMode, JointLimits, JointMotion, Objective, Obstacles, PotentialEnergy, Singularity,
    Sum,
};
use crate::obstacle::{ObstacleMotion, Sphere};
use crate::pinv::PinvPolicy;
use crate::stack::{PriorityMode, TaskController};
use crate::task::{LevelSpec, StackSpec};
use crate::trajectory::{
    ConstantTarget, CubicSpline3, Path, PathSegment, ReferenceTrajectory, SampledTrajectory, Trajectory,
};

/// Reads the fields of a field-less variant of a tagged enum: none, so any field is an
/// error (`unknown field `bogus`, there are no fields`). serde ignores extra fields of a
/// *unit* variant of an internally tagged enum even under `deny_unknown_fields`; every
/// such variant of a spec type (`{"type": "exact"}`, `{"type": "reference"}`, ...) carries
/// `#[serde(deserialize_with = "lwa4_ctrl::spec::no_fields")]` so that it is as strict as
/// the others.
pub fn no_fields<'de, D: serde::Deserializer<'de>>(deserializer: D) -> std::result::Result<(), D::Error> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct NoFields {}
    NoFields::deserialize(deserializer).map(|_| ())
}

/// A gain: one number for every axis/joint, or one per axis/joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum GainValue {
    /// The same gain everywhere.
    Scalar(f64),
    /// One gain per axis (3) or joint (n).
    Vector(Vec<f64>),
}

impl GainValue {
    pub(crate) fn expand(&self, what: &'static str, len: usize) -> Result<Vec<f64>> {
        match self {
            GainValue::Scalar(x) => Ok(vec![*x; len]),
            GainValue::Vector(v) if v.len() == len => Ok(v.clone()),
            GainValue::Vector(v) => Err(CtrlError::DimensionMismatch { what, expected: len, got: v.len() }),
        }
    }

    pub(crate) fn values(&self) -> &[f64] {
        match self {
            GainValue::Scalar(x) => std::slice::from_ref(x),
            GainValue::Vector(v) => v,
        }
    }
}

fn hundred() -> GainValue {
    GainValue::Scalar(THESIS_GAIN)
}

/// Gains of eq. 5.9 and 5.14 (default: the thesis's 100, [`THESIS_GAIN`], §6.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsSpec {
    /// `K_p` (3 or scalar).
    #[serde(default = "hundred")]
    pub kp: GainValue,
    /// `K_v` (3 or scalar).
    #[serde(default = "hundred")]
    pub kv: GainValue,
    /// `K_N` (n or scalar).
    #[serde(default = "hundred")]
    pub kn: GainValue,
}

impl Default for GainsSpec {
    fn default() -> Self {
        GainsSpec { kp: hundred(), kv: hundred(), kn: hundred() }
    }
}

impl GainsSpec {
    /// Checks what can be checked without the robot: every value finite and `≥ 0`
    /// ([`crate::controller::check_gain`]); [`GainsSpec::build`] checks the lengths too.
    pub fn check_values(&self) -> Result<()> {
        for (what, v) in [("kp", &self.kp), ("kv", &self.kv), ("kn", &self.kn)] {
            check_gain(what, v.values())?;
        }
        Ok(())
    }

    /// The gains for an `n`-joint robot (validated).
    pub fn build(&self, n: usize) -> Result<Gains> {
        let kp = self.kp.expand("kp", 3)?;
        let kv = self.kv.expand("kv", 3)?;
        let kn = self.kn.expand("kn", n)?;
        let g = Gains { kp: Vec3::from_column_slice(&kp), kv: Vec3::from_column_slice(&kv), kn: DVector::from_vec(kn) };
        g.validate(n)?;
        Ok(g)
    }
}

// Deliberate repetition: the file-format mirror of `ObstacleMotion` (tagged, strict serde;
// samples as lists), which `build` validates into the runtime motion.
/// How an obstacle moves (see [`ObstacleMotion`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSpec {
    /// At rest.
    Static {
        /// Centre, m.
        position: Vec3,
    },
    /// `p = start + velocity · t`.
    Linear {
        /// Centre at t = 0, m.
        start: Vec3,
        /// m/s.
        velocity: Vec3,
    },
    /// `start` rotated about the axis through `center` at `angular_velocity`.
    Circular {
        /// A point on the axis, m.
        center: Vec3,
        /// Axis direction.
        axis: Vec3,
        /// Centre at t = 0, m.
        start: Vec3,
        /// rad/s.
        angular_velocity: f64,
    },
    /// Through samples (clamped cubic spline).
    Samples {
        /// Sample times, s (strictly increasing).
        times: Vec<f64>,
        /// Centres, m.
        points: Vec<Vec3>,
    },
}

impl MotionSpec {
    /// The motion.
    pub fn build(&self) -> Result<ObstacleMotion> {
        let m = match self {
            MotionSpec::Static { position } => ObstacleMotion::Static { position: *position },
            MotionSpec::Linear { start, velocity } => ObstacleMotion::Linear { start: *start, velocity: *velocity },
            MotionSpec::Circular { center, axis, start, angular_velocity } => ObstacleMotion::Circular {
                center: *center,
                axis: *axis,
                start: *start,
                angular_velocity: *angular_velocity,
            },
            MotionSpec::Samples { times, points } => ObstacleMotion::Samples(CubicSpline3::new(times, points)?),
        };
        m.validated()
    }
}

/// A spherical obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    /// Radius, m (default 0: the thesis's point obstacle).
    #[serde(default)]
    pub radius: f64,
    /// Its motion.
    pub motion: MotionSpec,
}

impl SphereSpec {
    /// A static sphere.
    pub fn fixed(position: Vec3, radius: f64) -> SphereSpec {
        SphereSpec { radius, motion: MotionSpec::Static { position } }
    }

    /// The sphere.
    pub fn build(&self) -> Result<Sphere> {
        Sphere::new(self.radius, self.motion.build()?)
    }
}

/// A set of obstacles and the link capsule radius (for a clearance monitor).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// The obstacles.
    pub spheres: Vec<SphereSpec>,
    /// Link capsule radius, m (default 0: the thesis's lines).
    #[serde(default)]
    pub link_radius: f64,
}

impl SceneSpec {
    /// The spheres.
    pub fn build_spheres(&self) -> Result<Vec<Sphere>> {
        self.spheres.iter().map(SphereSpec::build).collect()
    }
}

/// The thesis's objective gain `k` = 50 (§6.3.2 joint motion, §6.3.3 singularity): the
/// default `k` of [`ObjectiveSpec::JointMotion`] and [`ObjectiveSpec::Singularity`].
pub const THESIS_OBJECTIVE_GAIN: f64 = 50.0;

/// The default maximum escape speed `v_m` = 50 of [`ObjectiveSpec::Obstacles`] (the
/// thesis's one-obstacle run, §6.3.5; its two-obstacle run uses 30).
pub const THESIS_ESCAPE_SPEED: f64 = 50.0;

/// The default gain `k` = 1 of [`ObjectiveSpec::JointLimits`] and
/// [`ObjectiveSpec::PotentialEnergy`] (objectives the thesis names in ch. 7 without values).
pub const DEFAULT_OBJECTIVE_GAIN: f64 = 1.0;

/// The default direction `u` = (1, 0, 0) of [`ObjectiveSpec::ImpactForce`] (the thesis's
/// impact direction, §6.3.4) and of [`ControllerSpec::compatibility_direction`].
pub fn default_direction() -> Vec3 {
    Vec3::x()
}

serde_defaults! {
    fn fifty() -> f64 = THESIS_OBJECTIVE_GAIN;
    fn escape_speed() -> f64 = THESIS_ESCAPE_SPEED;
    fn one() -> f64 = DEFAULT_OBJECTIVE_GAIN;
    fn unit_weight() -> f64 = 1.0;
    fn yes() -> bool = true;
}

/// A subtask objective (see [`crate::objective`]); defaults are the thesis's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectiveSpec {
    /// §5.5.1 (`k` is inert, see [`JointMotion`]; default 50 as §6.3.2).
    JointMotion {
        /// Recorded, no effect.
        #[serde(default = "fifty")]
        k: f64,
    },
    /// §5.5.2, `f = k det(J Jᵀ)` (default k = 50, §6.3.3).
    Singularity {
        /// Gain.
        #[serde(default = "fifty")]
        k: f64,
    },
    /// §5.5.3, `f = k uᵀ J Jᵀ u`, maximise (`g = −∇f`) or minimise the impact force.
    ImpactForce {
        /// Gain (the thesis: 30 to maximise, 100 to minimise).
        k: f64,
        /// Direction (default (1, 0, 0), §6.3.4).
        #[serde(default = "default_direction")]
        u: Vec3,
        /// True: maximise the impact force (§5.5.3.1); false: minimise (§5.5.3.2).
        #[serde(default = "yes")]
        maximize: bool,
    },
    /// §5.5.4, obstacle avoidance.
    Obstacles {
        /// The obstacles.
        spheres: Vec<SphereSpec>,
        /// Maximum escape speed `v_m` (default 50, [`THESIS_ESCAPE_SPEED`]).
        #[serde(default = "escape_speed")]
        vm: f64,
        /// Escape law (default: the thesis's eq. 5.41).
        #[serde(default)]
        law: EscapeLaw,
        /// Link capsule radius, m (default 0).
        #[serde(default)]
        link_radius: f64,
    },
    /// Joint-limit avoidance (default k = 1).
    JointLimits {
        /// Gain.
        #[serde(default = "one")]
        k: f64,
    },
    /// Potential-energy minimisation (default k = 1).
    PotentialEnergy {
        /// Gain.
        #[serde(default = "one")]
        k: f64,
    },
    /// A weighted sum.
    Sum {
        /// The terms.
        terms: Vec<WeightedObjectiveSpec>,
    },
}

/// One term of [`ObjectiveSpec::Sum`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightedObjectiveSpec {
    /// Weight (default 1).
    #[serde(default = "unit_weight")]
    pub weight: f64,
    /// The objective.
    pub objective: ObjectiveSpec,
}

impl ObjectiveSpec {
    /// The objective (validated; [`Objective::prepare`] is left to the controller).
    pub fn build(&self) -> Result<Box<dyn Objective>> {
        Ok(match self {
            ObjectiveSpec::JointMotion { k } => Box::new(JointMotion::new(*k)?),
            ObjectiveSpec::Singularity { k } => Box::new(Singularity::new(*k)?),
            ObjectiveSpec::ImpactForce { k, u, maximize } => {
                Box::new(ImpactForce::new(*k, *u, if *maximize { ImpactMode::Maximize } else { ImpactMode::Minimize })?)
            }
            ObjectiveSpec::Obstacles { spheres, vm, law, link_radius } => {
                let spheres = spheres.iter().map(SphereSpec::build).collect::<Result<Vec<_>>>()?;
                Box::new(Obstacles::new(spheres, *link_radius, *vm, *law)?)
            }
            ObjectiveSpec::JointLimits { k } => Box::new(JointLimits::new(*k)?),
            ObjectiveSpec::PotentialEnergy { k } => Box::new(PotentialEnergy::new(*k)?),
            ObjectiveSpec::Sum { terms } => {
                let t = terms.iter().map(|w| Ok((w.weight, w.objective.build()?))).collect::<Result<Vec<_>>>()?;
                Box::new(Sum::new(t)?)
            }
        })
    }

    /// The obstacles of this objective (of the first obstacle term of a sum), if any.
    pub fn scene(&self) -> Option<SceneSpec> {
        match self {
            ObjectiveSpec::Obstacles { spheres, link_radius, .. } => {
                Some(SceneSpec { spheres: spheres.clone(), link_radius: *link_radius })
            }
            ObjectiveSpec::Sum { terms } => terms.iter().find_map(|t| t.objective.scene()),
            _ => None,
        }
    }
}

/// The desired tool trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectorySpec {
    /// docs/design.md §5, from the tool point at `q0`.
    #[default]
    #[serde(deserialize_with = "no_fields")]
    Reference,
    /// A fixed point (default: the tool point at `q0`).
    Constant {
        /// The point, m.
        #[serde(default)]
        point: Option<Vec3>,
    },
    /// A path of segments; every point (`to`, `center`) is an offset from `origin`
    /// (default: the tool point at `q0`), and the path starts at `origin` at `t = 0`.
    Path {
        /// Origin, m.
        #[serde(default)]
        origin: Option<Vec3>,
        /// The segments, points relative to `origin`.
        segments: Vec<PathSegment>,
    },
    /// Through samples (absolute points).
    Samples {
        /// Times, s (strictly increasing).
        times: Vec<f64>,
        /// Points, m.
        points: Vec<Vec3>,
    },
}

impl TrajectorySpec {
    /// The trajectory for `robot` starting at `q0`.
    pub fn build(&self, robot: &Robot, q0: &[f64]) -> Result<Arc<dyn Trajectory>> {
        let p0 = || -> Result<Vec3> {
            let mut ws = lwa4_kin::Workspace::new(robot);
            Ok(lwa4_kin::tool_position(robot, &mut ws, q0)?)
        };
        Ok(match self {
            TrajectorySpec::Reference => Arc::new(ReferenceTrajectory::new(p0()?)?),
            TrajectorySpec::Constant { point } => Arc::new(ConstantTarget::new(match point {
                Some(p) => *p,
                None => p0()?,
            })?),
            TrajectorySpec::Path { origin, segments } => {
                let o = match origin {
                    Some(o) => *o,
                    None => p0()?,
                };
                let abs: Vec<PathSegment> = segments
                    .iter()
                    .map(|s| match *s {
                        PathSegment::Line { to, duration } => PathSegment::Line { to: o + to, duration },
                        PathSegment::Arc { center, axis, angle, duration } => {
                            PathSegment::Arc { center: o + center, axis, angle, duration }
                        }
                        h @ PathSegment::Hold { .. } => h,
                    })
                    .collect();
                Arc::new(Path::new(o, 0.0, &abs)?)
            }
            TrajectorySpec::Samples { times, points } => Arc::new(SampledTrajectory::new(times, points)?),
        })
    }
}

/// The whole controller as data. See the [module docs](self).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Gains (default 100, 100, 100).
    #[serde(default)]
    pub gains: GainsSpec,
    /// Pseudo-inverse policy (default exact).
    #[serde(default)]
    pub pinv: PinvPolicy,
    /// `N_c` model (default gravity).
    #[serde(default)]
    pub model: BiasModel,
    /// Subtask objective (default none: free self-motion).
    #[serde(default)]
    pub objective: Option<ObjectiveSpec>,
    /// Trajectory (default the reference).
    #[serde(default)]
    pub trajectory: TrajectorySpec,
    /// Direction of the `uᵀ J Jᵀ u` diagnostic (default (1, 0, 0)).
    #[serde(default = "default_direction")]
    pub compatibility_direction: Vec3,
    /// Obstacles to report clearances against when the objective has none of its own (or
    /// others than its own); default: the objective's.
    #[serde(default)]
    pub clearance: Option<SceneSpec>,
    /// Joint limits: measured only (absent, the default: the thesis) or enforced, with
    /// overrides of the robot's ([`crate::limits`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<crate::limits::LimitsSpec>,
    /// A task stack in place of the thesis's one tool-position task (docs/design.md §12):
    /// its levels, highest priority first, each a task (`{"type": "pose", …}`) or
    /// `{"tasks": [...], "pinv": …, "weight": …}`. With `tasks`, `objective`, `model` and
    /// `gains.kn` are the stack's ([`crate::task::StackSpec`]'s `objective`, `model`,
    /// `kn`); `gains.kp`, `gains.kv`, `pinv` and `trajectory` belong to the one-task
    /// controller and must keep their defaults (each task has its own). Default: none, the
    /// thesis's controller. See [`ControllerSpec::stack`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tasks: Option<Vec<LevelSpec>>,
    /// How the levels of `tasks` combine: `strict` (default) or `weighted`.
    #[serde(default, skip_serializing_if = "is_strict")]
    pub mode: PriorityMode,
}

fn is_strict(m: &PriorityMode) -> bool {
    *m == PriorityMode::Strict
}

impl Default for ControllerSpec {
    fn default() -> Self {
        ControllerSpec {
            gains: GainsSpec::default(),
            pinv: PinvPolicy::Exact,
            model: BiasModel::Gravity,
            objective: None,
            trajectory: TrajectorySpec::Reference,
            compatibility_direction: default_direction(),
            clearance: None,
            limits: None,
            tasks: None,
            mode: PriorityMode::Strict,
        }
    }
}

impl ControllerSpec {
    /// The task stack this spec describes, or `None` for the thesis's one-task controller.
    ///
    /// One vocabulary: `tasks` are the [`StackSpec`]'s `levels`, and `mode`, `objective`,
    /// `model` and `gains.kn` its fields of the same names. The fields only the one-task
    /// controller reads (`gains.kp`, `gains.kv`, `pinv`, `trajectory`) must be left at their
    /// defaults with `tasks`, and `mode` needs `tasks`: a value there would be ignored, so
    /// it is an error ([`CtrlError::InvalidParameter`] naming the field).
    pub fn stack(&self) -> Result<Option<StackSpec>> {
        let Some(levels) = &self.tasks else {
            if self.mode != PriorityMode::Strict {
                return Err(CtrlError::InvalidParameter {
                    what: "controller.mode",
                    reason: "applies to a task stack only: give controller.tasks too".into(),
                });
            }
            return Ok(None);
        };
        let thesis = ControllerSpec::default();
        let unused = |what: &'static str, field: &str| CtrlError::InvalidParameter {
            what,
            reason: format!(
                "a task stack (controller.tasks) takes no {field}: every task has its own (e.g. {{\"type\": \"position\", \"kp\": 100, \"reference\": {{…}}}})"
            ),
        };
        if self.gains.kp != thesis.gains.kp {
            return Err(unused("controller.gains.kp", "gains.kp"));
        }
        if self.gains.kv != thesis.gains.kv {
            return Err(unused("controller.gains.kv", "gains.kv"));
        }
        if self.pinv != thesis.pinv {
            return Err(CtrlError::InvalidParameter {
                what: "controller.pinv",
                reason: "a task stack (controller.tasks) takes its pseudo-inverse policy per level: {\"tasks\": [...], \"pinv\": {...}}".into(),
            });
        }
        if self.trajectory != thesis.trajectory {
            return Err(unused("controller.trajectory", "trajectory"));
        }
        Ok(Some(StackSpec {
            mode: self.mode,
            levels: levels.clone(),
            objective: self.objective.clone(),
            model: self.model,
            kn: self.gains.kn.clone(),
            limits: self.limits.clone(),
        }))
    }

    /// Builds the task-stack controller of a spec with `tasks` ([`ControllerSpec::stack`])
    /// for `robot` starting at `q0`; an error for a spec without.
    pub fn build_stack(&self, robot: &Robot, q0: &[f64]) -> Result<TaskController> {
        match self.stack()? {
            Some(s) => s.build(robot, q0),
            None => Err(CtrlError::InvalidParameter {
                what: "controller.tasks",
                reason: "not a task stack: this spec has no tasks (build it with ControllerSpec::build)".into(),
            }),
        }
    }

    /// The one-task builders refuse a spec with `tasks` (and a stray `mode`).
    fn not_a_stack(&self) -> Result<()> {
        if self.stack()?.is_some() {
            return Err(CtrlError::InvalidParameter {
                what: "controller.tasks",
                reason: "a task stack is built by ControllerSpec::build_stack, not as the one-task controller".into(),
            });
        }
        Ok(())
    }

    /// Builds the controller for `robot` starting at `q0` (the trajectory's start): builds
    /// [`ControllerSpec::trajectory`] there, then [`ControllerSpec::build_tracking`].
    pub fn build(&self, robot: &Robot, q0: &[f64]) -> Result<Controller> {
        crate::error::check_vec("q0", q0, robot.dof())?;
        self.not_a_stack()?;
        let trajectory = self.trajectory.build(robot, q0)?;
        self.build_tracking(robot, trajectory)
    }

    /// Builds the controller for `robot` tracking an already built `trajectory` (this
    /// spec's own [`ControllerSpec::trajectory`] is not used): gains, policy, model,
    /// objective and clearance monitor exactly as [`ControllerSpec::build`] builds them.
    /// The Python `lwa4.Controller(robot, trajectory, ...)` is this call.
    pub fn build_tracking(&self, robot: &Robot, trajectory: Arc<dyn Trajectory>) -> Result<Controller> {
        self.not_a_stack()?;
        let config = ControllerConfig {
            gains: self.gains.build(robot.dof())?,
            pinv: self.pinv,
            model: self.model,
            compatibility_direction: self.compatibility_direction,
        };
        let objective = self.objective.as_ref().map(ObjectiveSpec::build).transpose()?;
        let mut c = Controller::new(robot, trajectory, objective, config)?;
        if let Some(scene) = &self.clearance {
            c.set_clearance_monitor(scene.build_spheres()?, scene.link_radius)?;
        }
        if let Some(limits) = &self.limits {
            c.set_limits(limits.build(robot)?)?;
        }
        Ok(c)
    }
}
