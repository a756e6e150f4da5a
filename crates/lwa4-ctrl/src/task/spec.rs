//! The task stack as data (serde: JSON, TOML), built into a [`TaskController`].
//!
//! ```json
//! { "mode": "strict",
//!   "levels": [
//!     { "tasks": [ { "type": "pose", "frame": "tool", "position": { "type": "reference" },
//!                    "orientation": { "type": "initial" } } ] },
//!     { "tasks": [ { "type": "position", "frame": "link_4", "axes": "z" } ],
//!       "pinv": { "type": "damped" } } ],
//!   "objective": { "type": "singularity", "k": 50 } }
//! ```
//!
//! Defaults: gains 100 (the thesis's, [`crate::THESIS_GAIN`]); `frame` the tool; `axes`
//! `"xyz"`; a position reference the thesis's path for the tool point and, for any other
//! frame, its point at `q0` held still (a `path` or `constant` reference without `origin`
//! / `point` starts at the task's point at `q0`, the tool point for the tool); orientation and posture references the start
//! (`"initial"`); `pinv` exact; `weight` 1; `mode` strict; `model` gravity; `kn` 100.

use std::sync::Arc;

use lwa4_kin::frame::{BodyFrame, frame_pose_from_state};
use lwa4_kin::math::{Iso3, Vec3, rpy_to_mat};
use lwa4_kin::{Robot, Workspace};
use nalgebra::{Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use super::{
    FrameTarget, JointReference, OrientationReference, OrientationTask, PoseTask, PositionTask, PostureTask, Task,
    quat_of,
};
use crate::controller::BiasModel;
use crate::error::{CtrlError, Result};
use crate::pinv::PinvPolicy;
use crate::spec::{GainValue, ObjectiveSpec, TrajectorySpec};
use crate::stack::{Level, PriorityMode, StackConfig, TaskController};
use crate::trajectory::{ConstantTarget, Trajectory};

fn hundred() -> GainValue {
    GainValue::Scalar(crate::THESIS_GAIN)
}
serde_defaults! {
    fn hundred_f() -> f64 = crate::THESIS_GAIN;
    fn one() -> f64 = 1.0;
    fn xyz() -> String = "xyz".to_string();
    fn tool() -> FrameSpec = FrameSpec::Named("tool".into());
}

/// A whole stack: levels in priority order, the objective at the bottom.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StackSpec {
    /// `strict` (default) or `weighted`.
    #[serde(default)]
    pub mode: PriorityMode,
    /// The levels, highest priority first.
    pub levels: Vec<LevelSpec>,
    /// The thesis's gradient subtask in the null space of the whole stack (None: θ̈_N = 0).
    #[serde(default)]
    pub objective: Option<ObjectiveSpec>,
    /// `N_c`: `gravity` (default) or `full`.
    #[serde(default)]
    pub model: BiasModel,
    /// `K_N` (a number or n values).
    #[serde(default = "hundred")]
    pub kn: GainValue,
    /// Joint limits: measured only (None or `measure`) or enforced under the stack
    /// ([`crate::limits::stack_sns`]; strict mode only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<crate::limits::LimitsSpec>,
}

/// One level: `{"tasks": [...], "pinv": {...}, "weight": 1}`, or — a level of one task
/// with the default policy (exact) and weight (1) — just that task (`{"type": "pose", …}`).
/// A level is read in either form (an object with a `"type"` is a task) and written in the
/// short one when it can be.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelSpec {
    /// Its tasks (rows stacked in order).
    pub tasks: Vec<TaskSpec>,
    /// Pseudo-inverse policy of its projected Jacobian.
    pub pinv: PinvPolicy,
    /// Weight in weighted mode.
    pub weight: f64,
}

impl LevelSpec {
    /// A level of one task, exact policy, weight 1 (the short form).
    pub fn single(task: TaskSpec) -> LevelSpec {
        LevelSpec::new(vec![task])
    }

    /// A level of `tasks` with the default policy (exact) and weight (1).
    pub fn new(tasks: Vec<TaskSpec>) -> LevelSpec {
        LevelSpec { tasks, pinv: PinvPolicy::default(), weight: 1.0 }
    }

    /// Checks what can be checked without a robot: at least one task, each task's
    /// [`TaskSpec::check`], the policy ([`PinvPolicy::validate`]) and the weight
    /// ([`crate::stack::check_weight`]) — the checks [`TaskController::new`] makes, so a
    /// level that passes fails later only on the robot (link names, joint counts).
    pub fn check(&self) -> Result<()> {
        if self.tasks.is_empty() {
            return Err(CtrlError::InvalidParameter {
                what: "tasks",
                reason: "a stack needs at least one level, each with at least one task".into(),
            });
        }
        for t in &self.tasks {
            t.check()?;
        }
        self.pinv.validate()?;
        crate::stack::check_weight(self.weight)
    }

    fn is_short(&self) -> bool {
        self.tasks.len() == 1 && self.pinv == PinvPolicy::default() && self.weight == 1.0
    }
}

/// The long form of a level (the file format).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LevelForm {
    tasks: Vec<TaskSpec>,
    #[serde(default)]
    pinv: PinvPolicy,
    #[serde(default = "one")]
    weight: f64,
}

impl Serialize for LevelSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        if self.is_short() {
            self.tasks[0].serialize(s)
        } else {
            LevelForm { tasks: self.tasks.clone(), pinv: self.pinv, weight: self.weight }.serialize(s)
        }
    }
}

impl<'de> Deserialize<'de> for LevelSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<LevelSpec, D::Error> {
        use serde::de::Error;
        let v = serde_json::Value::deserialize(d)?;
        if v.get("type").is_some() {
            let t = TaskSpec::deserialize(v).map_err(|e| D::Error::custom(format!("task: {e}")))?;
            Ok(LevelSpec::single(t))
        } else if v.get("tasks").is_some() {
            let f = LevelForm::deserialize(v).map_err(|e| D::Error::custom(format!("level: {e}")))?;
            Ok(LevelSpec { tasks: f.tasks, pinv: f.pinv, weight: f.weight })
        } else {
            Err(D::Error::custom(
                "a level is a task ({\"type\": \"position\" | \"orientation\" | \"pose\" | \"posture\", …}) or {\"tasks\": [...], \"pinv\": …, \"weight\": …}",
            ))
        }
    }
}

/// Where a task's frame sits: `"tool"`, a link name (its link frame), or a link with an
/// offset (`offset` m and `rpy` rad in the link frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FrameSpec {
    /// `"tool"` or a link name.
    Named(String),
    /// A link and an offset.
    Link {
        /// Link name.
        link: String,
        /// Translation in the link frame, m.
        #[serde(default)]
        offset: Option<Vec3>,
        /// Roll, pitch, yaw in the link frame, rad.
        #[serde(default)]
        rpy: Option<[f64; 3]>,
    },
}

/// An orientation reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum OrientationSpec {
    /// The frame's orientation at `q0`, held.
    #[default]
    #[serde(deserialize_with = "crate::spec::no_fields")]
    Initial,
    /// A fixed orientation (world roll, pitch, yaw, rad).
    Constant {
        /// Roll, pitch, yaw.
        rpy: [f64; 3],
    },
    /// Key frames, slerp with quintic timing (at rest at every key frame).
    Keyframes {
        /// Times, s.
        times: Vec<f64>,
        /// Roll, pitch, yaw of each key frame.
        rpy: Vec<[f64; 3]>,
    },
    /// Samples passed through without stopping (a C² spline of the rotation vector,
    /// `OrientationReference::samples`).
    Samples {
        /// Times, s.
        times: Vec<f64>,
        /// Roll, pitch, yaw of each sample.
        rpy: Vec<[f64; 3]>,
    },
}

/// A posture reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum PostureSpec {
    /// `q0`, held.
    #[default]
    #[serde(deserialize_with = "crate::spec::no_fields")]
    Initial,
    /// A fixed posture.
    Constant {
        /// Joint positions.
        q: Vec<f64>,
    },
    /// Key postures with quintic timing.
    Keyframes {
        /// Times, s.
        times: Vec<f64>,
        /// Postures.
        postures: Vec<Vec<f64>>,
    },
}

/// One task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum TaskSpec {
    /// Position of a point, a subset of axes.
    Position {
        /// The point's frame.
        #[serde(default = "tool")]
        frame: FrameSpec,
        /// Axes: any of `x`, `y`, `z` in order (`"xyz"`, `"z"`, `"xy"`, …).
        #[serde(default = "xyz")]
        axes: String,
        /// The reference (see the module docs for the default).
        #[serde(default)]
        reference: Option<TrajectorySpec>,
        /// `K_p`.
        #[serde(default = "hundred")]
        kp: GainValue,
        /// `K_v`.
        #[serde(default = "hundred")]
        kv: GainValue,
    },
    /// Orientation of a frame.
    Orientation {
        /// The frame.
        #[serde(default = "tool")]
        frame: FrameSpec,
        /// The reference.
        #[serde(default)]
        reference: OrientationSpec,
        /// Scalar `k_p`.
        #[serde(default = "hundred_f")]
        kp: f64,
        /// `K_v`.
        #[serde(default = "hundred")]
        kv: GainValue,
    },
    /// Position and orientation of a frame.
    Pose {
        /// The frame.
        #[serde(default = "tool")]
        frame: FrameSpec,
        /// Position reference.
        #[serde(default)]
        position: Option<TrajectorySpec>,
        /// Orientation reference.
        #[serde(default)]
        orientation: OrientationSpec,
        /// Position `K_p`.
        #[serde(default = "hundred")]
        kp: GainValue,
        /// Position `K_v`.
        #[serde(default = "hundred")]
        kv: GainValue,
        /// Orientation `k_p` (scalar).
        #[serde(default = "hundred_f")]
        kp_rot: f64,
        /// Orientation `K_v`.
        #[serde(default = "hundred")]
        kv_rot: GainValue,
    },
    /// Joint positions.
    Posture {
        /// The reference.
        #[serde(default)]
        reference: PostureSpec,
        /// `K_p` (a number or n values).
        #[serde(default = "hundred")]
        kp: GainValue,
        /// `K_v`.
        #[serde(default = "hundred")]
        kv: GainValue,
    },
}

fn v3(g: &GainValue, what: &'static str) -> Result<Vec3> {
    Ok(Vec3::from_column_slice(&g.expand(what, 3)?))
}

fn quat_rpy(r: &[f64; 3]) -> Result<UnitQuaternion<f64>> {
    crate::error::check_finite("rpy", r)?;
    Ok(quat_of(&rpy_to_mat(r[0], r[1], r[2])))
}

impl FrameSpec {
    fn target(&self, robot: &Robot) -> Result<FrameTarget> {
        Ok(match self {
            FrameSpec::Named(s) if s == "tool" => FrameTarget::Tool,
            FrameSpec::Named(s) => FrameTarget::Link { link: robot.link_index(s)?, offset: Iso3::identity() },
            FrameSpec::Link { link, offset, rpy } => {
                let t = offset.unwrap_or_else(Vec3::zeros);
                crate::error::check_finite("frame offset", t.as_slice())?;
                let r = match rpy {
                    Some(r) => quat_rpy(r)?,
                    None => UnitQuaternion::identity(),
                };
                FrameTarget::Link { link: robot.link_index(link)?, offset: Iso3::from_parts(Translation3::from(t), r) }
            }
        })
    }
}

/// World pose of `target` at `q0`.
fn pose_at(robot: &Robot, target: &FrameTarget, q0: &[f64]) -> Result<(lwa4_kin::math::Mat3, Vec3)> {
    let bf = match target {
        FrameTarget::Tool => BodyFrame::tool(robot),
        FrameTarget::Link { link, offset } => BodyFrame::on_link(robot, *link, offset)?,
    };
    let mut ws = Workspace::new(robot);
    lwa4_kin::forward_kinematics(robot, &mut ws, q0)?;
    Ok(frame_pose_from_state(&ws, &bf))
}

fn position_reference(
    robot: &Robot,
    target: &FrameTarget,
    spec: &Option<TrajectorySpec>,
    q0: &[f64],
) -> Result<Arc<dyn Trajectory>> {
    match (spec, target) {
        // A path or constant without its own origin starts at the task's point at q0 (for
        // the tool the tool point, as for the one-task controller).
        (Some(TrajectorySpec::Path { origin: None, segments }), t @ FrameTarget::Link { .. }) => {
            let origin = Some(pose_at(robot, t, q0)?.1);
            TrajectorySpec::Path { origin, segments: segments.clone() }.build(robot, q0)
        }
        (Some(TrajectorySpec::Constant { point: None }), t @ FrameTarget::Link { .. }) => {
            Ok(Arc::new(ConstantTarget::new(pose_at(robot, t, q0)?.1)?))
        }
        (Some(s), _) => s.build(robot, q0),
        (None, FrameTarget::Tool) => TrajectorySpec::Reference.build(robot, q0),
        (None, t) => Ok(Arc::new(ConstantTarget::new(pose_at(robot, t, q0)?.1)?)),
    }
}

fn orientation_reference(
    robot: &Robot,
    target: &FrameTarget,
    spec: &OrientationSpec,
    q0: &[f64],
) -> Result<OrientationReference> {
    match spec {
        OrientationSpec::Initial => Ok(OrientationReference::constant(&pose_at(robot, target, q0)?.0)),
        OrientationSpec::Constant { rpy } => Ok(OrientationReference::Constant(quat_rpy(rpy)?)),
        OrientationSpec::Keyframes { times, rpy } => {
            let frames = rpy.iter().map(quat_rpy).collect::<Result<Vec<_>>>()?;
            OrientationReference::keyframes(times, &frames)
        }
        OrientationSpec::Samples { times, rpy } => {
            let frames = rpy.iter().map(quat_rpy).collect::<Result<Vec<_>>>()?;
            OrientationReference::samples(times, &frames)
        }
    }
}

/// The axes mask of `"xyz"`, `"z"`, `"xz"`, …: distinct axes out of x, y, z in that order.
pub fn parse_axes(axes: &str) -> Result<[bool; 3]> {
    let mut mask = [false; 3];
    let mut last = None;
    for ch in axes.chars() {
        let k = match ch {
            'x' => 0,
            'y' => 1,
            'z' => 2,
            _ => usize::MAX,
        };
        if k == usize::MAX || mask[k] || last.is_some_and(|l| l > k) {
            return Err(CtrlError::InvalidParameter {
                what: "axes",
                reason: format!("'{axes}': give distinct axes out of x, y, z in that order (e.g. \"xz\")"),
            });
        }
        mask[k] = true;
        last = Some(k);
    }
    if mask == [false; 3] {
        return Err(CtrlError::InvalidParameter { what: "axes", reason: "select at least one of x, y, z".into() });
    }
    Ok(mask)
}

fn check_gain_value(what: &'static str, g: &GainValue) -> Result<()> {
    match g {
        GainValue::Scalar(x) => crate::controller::check_gain(what, std::slice::from_ref(x)),
        GainValue::Vector(v) => crate::controller::check_gain(what, v),
    }
}

impl FrameSpec {
    fn check(&self) -> Result<()> {
        if let FrameSpec::Link { offset, rpy, .. } = self {
            if let Some(t) = offset {
                crate::error::check_finite("frame offset", t.as_slice())?;
            }
            if let Some(r) = rpy {
                quat_rpy(r)?;
            }
        }
        Ok(())
    }
}

impl OrientationSpec {
    fn check(&self) -> Result<()> {
        match self {
            OrientationSpec::Initial => Ok(()),
            OrientationSpec::Constant { rpy } => quat_rpy(rpy).map(|_| ()),
            OrientationSpec::Keyframes { times, rpy } => {
                let frames = rpy.iter().map(quat_rpy).collect::<Result<Vec<_>>>()?;
                OrientationReference::keyframes(times, &frames).map(|_| ())
            }
            OrientationSpec::Samples { times, rpy } => {
                let frames = rpy.iter().map(quat_rpy).collect::<Result<Vec<_>>>()?;
                OrientationReference::samples(times, &frames).map(|_| ())
            }
        }
    }
}

impl TaskSpec {
    /// Checks what can be checked without a robot: gains finite and `≥ 0`, the axes, the
    /// frame offset, orientation references (finite angles, key-frame times); the robot's
    /// link names and joint counts are checked by [`TaskSpec::build`].
    pub fn check(&self) -> Result<()> {
        match self {
            TaskSpec::Position { frame, axes, kp, kv, .. } => {
                frame.check()?;
                parse_axes(axes)?;
                check_gain_value("kp", kp)?;
                check_gain_value("kv", kv)
            }
            TaskSpec::Orientation { frame, reference, kp, kv } => {
                frame.check()?;
                reference.check()?;
                crate::controller::check_gain("kp", &[*kp])?;
                check_gain_value("kv", kv)
            }
            TaskSpec::Pose { frame, orientation, kp, kv, kp_rot, kv_rot, .. } => {
                frame.check()?;
                orientation.check()?;
                check_gain_value("kp", kp)?;
                check_gain_value("kv", kv)?;
                crate::controller::check_gain("kp_rot", &[*kp_rot])?;
                check_gain_value("kv_rot", kv_rot)
            }
            TaskSpec::Posture { reference, kp, kv } => {
                if let PostureSpec::Constant { q } = reference {
                    crate::error::check_finite("posture", q)?;
                }
                check_gain_value("kp", kp)?;
                check_gain_value("kv", kv)
            }
        }
    }

    /// The task for `robot` starting at `q0`.
    pub fn build(&self, robot: &Robot, q0: &[f64]) -> Result<Task> {
        let n = robot.dof();
        Ok(match self {
            TaskSpec::Position { frame, axes, reference, kp, kv } => {
                let target = frame.target(robot)?;
                let mask = parse_axes(axes)?;
                let traj = position_reference(robot, &target, reference, q0)?;
                Task::Position(PositionTask::new(target, mask, traj, v3(kp, "kp")?, v3(kv, "kv")?))
            }
            TaskSpec::Orientation { frame, reference, kp, kv } => {
                let target = frame.target(robot)?;
                let r = orientation_reference(robot, &target, reference, q0)?;
                Task::Orientation(OrientationTask::new(target, r, *kp, v3(kv, "kv")?))
            }
            TaskSpec::Pose { frame, position, orientation, kp, kv, kp_rot, kv_rot } => {
                let target = frame.target(robot)?;
                let traj = position_reference(robot, &target, position, q0)?;
                let r = orientation_reference(robot, &target, orientation, q0)?;
                Task::Pose(PoseTask::new(target, traj, r, v3(kp, "kp")?, v3(kv, "kv")?, *kp_rot, v3(kv_rot, "kv_rot")?))
            }
            TaskSpec::Posture { reference, kp, kv } => {
                let r = match reference {
                    PostureSpec::Initial => JointReference::Constant(q0.to_vec()),
                    PostureSpec::Constant { q } => JointReference::Constant(q.clone()),
                    PostureSpec::Keyframes { times, postures } => {
                        JointReference::Keyframes { times: times.clone(), postures: postures.clone() }
                    }
                };
                Task::Posture(PostureTask::new(r, kp.expand("kp", n)?, kv.expand("kv", n)?))
            }
        })
    }
}

impl StackSpec {
    /// The controller for `robot` starting at `q0`.
    pub fn build(&self, robot: &Robot, q0: &[f64]) -> Result<TaskController> {
        let n = robot.dof();
        crate::error::check_vec("q0", q0, n)?;
        let levels = self
            .levels
            .iter()
            .map(|l| {
                Ok(Level {
                    tasks: l.tasks.iter().map(|t| t.build(robot, q0)).collect::<Result<Vec<_>>>()?,
                    pinv: l.pinv,
                    weight: l.weight,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let objective = self.objective.as_ref().map(|o| o.build()).transpose()?;
        let config = StackConfig {
            mode: self.mode,
            model: self.model,
            kn: nalgebra::DVector::from_vec(self.kn.expand("kn", n)?),
        };
        let mut c = TaskController::new(robot, levels, objective, config)?;
        if let Some(limits) = &self.limits {
            c.set_limits(limits.build(robot)?)?;
        }
        Ok(c)
    }
}
