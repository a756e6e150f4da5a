//! The record stage's part for a task stack: per-level diagnostics and task frames.
//!
//! For every level `k` of a [`TaskController`] the recorder keeps, at every step (metrics)
//! and every record interval (series): the task error `e_k` (split into parts of one unit:
//! a position task's rows in m, an orientation's `2 sin(θ/2)` and a posture's in rad, a
//! pose's two halves), the numerical rank and smallest singular value of the projected
//! Jacobian `J̃_k`, and the residual `‖J_k q̈ − a_k‖` of the achieved against the
//! commanded task acceleration (0 while the level is met; it grows where the level
//! conflicts with the levels above it), and under enforced limits the level's scale `s_k`
//! (`J_k q̈ = s_k a_k`, metrics only). They are the stack's output of its last
//! evaluation: at the recorded instant in continuous mode, at the last update under a hold.
//!
//! For every orientation and pose task it records the task frame's reference pose
//! (`x_d`, `Q_d`; an orientation task's reference placed at the frame's actual origin) and
//! its actual pose, which the MCAP writer draws as two triads in the 3-D scene.

use lwa4_ctrl::{FrameTarget, StackOutput, Task, TaskController};
use lwa4_kin::frame::{BodyFrame, frame_pose_from_state};
use lwa4_kin::math::{Mat3, Vec3};
use lwa4_kin::{Robot, Workspace};
use nalgebra::{Rotation3, UnitQuaternion};

use crate::error::Result;
use crate::metrics::{LevelAccumulator, LevelMetrics};
use crate::series::{ErrorPart, Series};

/// An orientation or pose task whose frame is recorded.
struct FrameTask {
    level: usize,
    task: usize,
    frame: BodyFrame,
}

/// Per-level diagnostics of a stack run. See the [module docs](self).
pub(super) struct StackRecorder {
    acc: LevelAccumulator,
    frames: Vec<FrameTask>,
}

/// `"tool"` or the link's name, with `+offset` when the frame is offset from its link.
fn frame_label(robot: &Robot, target: &FrameTarget) -> String {
    match target {
        FrameTarget::Tool => "tool".into(),
        FrameTarget::Link { link, offset } => {
            let name = robot.link_names().get(*link).cloned().unwrap_or_else(|| format!("link {link}"));
            if *offset == lwa4_kin::math::Iso3::identity() { name } else { format!("{name}+offset") }
        }
    }
}

/// The label of a task (`"pose tool"`, `"position link_4 (z)"`, `"posture"`).
pub(crate) fn task_label(robot: &Robot, task: &Task) -> String {
    match task {
        Task::Position(p) => {
            let axes: String = ['x', 'y', 'z'].iter().zip(p.axes).filter(|(_, a)| *a).map(|(c, _)| *c).collect();
            if axes == "xyz" {
                format!("position {}", frame_label(robot, &p.target))
            } else {
                format!("position {} ({axes})", frame_label(robot, &p.target))
            }
        }
        Task::Orientation(o) => format!("orientation {}", frame_label(robot, &o.target)),
        Task::Pose(p) => format!("pose {}", frame_label(robot, &p.target)),
        Task::Posture(_) => "posture".into(),
        other => other.kind().to_string(),
    }
}

/// The error parts of one task at row `start`.
fn task_parts(robot: &Robot, task: &Task, start: usize, out: &mut Vec<ErrorPart>) {
    let label = task_label(robot, task);
    let n = robot.dof();
    let part = |label: String, unit: &str, start: usize, len: usize| ErrorPart { label, unit: unit.into(), start, len };
    match task {
        Task::Position(p) => out.push(part(label, "m", start, p.dim())),
        Task::Pose(_) => {
            out.push(part(format!("{label}: position"), "m", start, 3));
            out.push(part(format!("{label}: orientation"), "rad", start + 3, 3));
        }
        other => out.push(part(label, "rad", start, other.dim(n))),
    }
}

fn frame_of(robot: &Robot, target: &FrameTarget) -> Result<BodyFrame> {
    Ok(match target {
        FrameTarget::Tool => BodyFrame::tool(robot),
        FrameTarget::Link { link, offset } => BodyFrame::on_link(robot, *link, offset)?,
    })
}

fn pose_row(p: &Vec3, r: &UnitQuaternion<f64>, row: &mut [f64; 7]) {
    let c = r.coords;
    *row = [p.x, p.y, p.z, c.x, c.y, c.z, c.w];
}

fn quat(r: &Mat3) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r))
}

impl StackRecorder {
    /// Adds the level and frame series of `stack` to `series` (room for `capacity`
    /// samples) and prepares the accumulators.
    pub(super) fn new(robot: &Robot, stack: &TaskController, series: &mut Series, capacity: usize) -> Result<Self> {
        let n = robot.dof();
        let mut levels = Vec::new();
        let mut frame_labels = Vec::new();
        let mut frames = Vec::new();
        for (k, level) in stack.levels().iter().enumerate() {
            let mut parts = Vec::new();
            let mut row = 0;
            let mut names = Vec::new();
            for (i, task) in level.tasks.iter().enumerate() {
                task_parts(robot, task, row, &mut parts);
                row += task.dim(n);
                names.push(task_label(robot, task));
                let target = match task {
                    Task::Orientation(o) => Some(&o.target),
                    Task::Pose(p) => Some(&p.target),
                    _ => None,
                };
                if let Some(target) = target {
                    frames.push(FrameTask { level: k, task: i, frame: frame_of(robot, target)? });
                    frame_labels.push(task_label(robot, task));
                }
            }
            levels.push((format!("{}: {}", k + 1, names.join(" + ")), parts, row));
        }
        series.try_add_levels(levels, frame_labels, capacity)?;
        let mut acc = LevelAccumulator::new(&series.levels);
        if stack.limits().is_some() {
            acc.track_scales();
        }
        Ok(StackRecorder { acc, frames })
    }

    /// The full-rate sample at `t` (metrics) from the stack's last output.
    pub(super) fn sample(&mut self, t: f64, out: &StackOutput) {
        for (k, l) in out.levels.iter().enumerate() {
            self.acc.sample(k, t, l.e.as_slice(), l.rank, l.sigma_min, residual(l));
            self.acc.sample_scale(k, l.scale);
        }
    }

    /// A series sample at `t`: the levels, and the task frames from the plant's workspace.
    pub(super) fn push(&self, t: f64, stack: &TaskController, ws: &Workspace, series: &mut Series) {
        let out = stack.output();
        for (s, l) in series.levels.iter_mut().zip(&out.levels) {
            s.e.push(l.e.as_slice());
            s.rank.push(l.rank as f64);
            s.sigma_min.push(l.sigma_min);
            s.residual.push(residual(l));
        }
        let mut row = [0.0; 7];
        for (f, s) in self.frames.iter().zip(series.task_frames.iter_mut()) {
            let (r, p) = frame_pose_from_state(ws, &f.frame);
            pose_row(&p, &quat(&r), &mut row);
            s.actual.push(&row);
            match &stack.levels()[f.level].tasks[f.task] {
                Task::Pose(task) => pose_row(&task.position.sample(t).x, &task.orientation.sample(t).q, &mut row),
                Task::Orientation(task) => pose_row(&p, &task.reference.sample(t).q, &mut row),
                _ => {}
            }
            s.reference.push(&row);
        }
    }

    /// Gives the last sample its weight.
    pub(super) fn weigh(&mut self, h: f64) {
        self.acc.weigh(h);
    }

    /// The level metrics.
    pub(super) fn finish(&self) -> Vec<LevelMetrics> {
        self.acc.finish()
    }
}

/// `‖J_k q̈ − a_k‖` of one level.
fn residual(l: &lwa4_ctrl::LevelOutput) -> f64 {
    l.achieved.iter().zip(l.commanded.iter()).map(|(a, c)| (a - c) * (a - c)).sum::<f64>().sqrt()
}
