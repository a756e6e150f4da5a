//! The controller a run closes the loop with: the thesis's one-task [`Controller`] or a
//! task stack ([`TaskController`], docs/design.md §12).
//!
//! A scenario's `controller` with `tasks` builds a stack ([`ControllerSpec::stack`]), one
//! without the thesis's controller, exactly as before (the same value, the same code path:
//! its runs are bitwise today's). The closed loop, the integrator and the plant see only
//! what both have — a torque at `(t, q, q̇)` and the kinematics workspace of the last step
//! — and the recorder asks [`LoopController::thesis`] / [`LoopController::stack`] for the
//! diagnostics of each kind.

use std::sync::Arc;

use lwa4_ctrl::{Controller, ControllerSpec, CtrlError, FrameTarget, Task, TaskController, Trajectory};
use lwa4_kin::{Robot, Workspace};

/// The run's controller. See the [module docs](self).
// One per run, never moved in the loop: the thesis's controller stays inline (its hot path
// as before), the stack is boxed.
#[allow(clippy::large_enum_variant)]
pub(crate) enum LoopController {
    /// Thesis eq. 5.9 with the subtask of eq. 5.14.
    Thesis(Controller),
    /// A task stack with the gradient subtask at the bottom.
    Stack(Box<TaskController>),
}

impl LoopController {
    /// The controller `spec` describes, for `robot` starting at `q0`.
    pub(crate) fn build(spec: &ControllerSpec, robot: &Robot, q0: &[f64]) -> Result<LoopController, CtrlError> {
        Ok(match spec.stack()? {
            None => LoopController::Thesis(spec.build(robot, q0)?),
            Some(stack) => LoopController::Stack(Box::new(stack.build(robot, q0)?)),
        })
    }

    /// One control step; the torque `τ` (eq. 5.9).
    #[inline]
    pub(crate) fn step(&mut self, t: f64, q: &[f64], qd: &[f64]) -> Result<&[f64], CtrlError> {
        Ok(match self {
            LoopController::Thesis(c) => c.step(t, q, qd)?.tau.as_slice(),
            LoopController::Stack(c) => c.step(t, q, qd)?.tau.as_slice(),
        })
    }

    /// The kinematics workspace of the last step.
    #[inline]
    pub(crate) fn workspace(&self) -> &Workspace {
        match self {
            LoopController::Thesis(c) => c.workspace(),
            LoopController::Stack(c) => c.workspace(),
        }
    }

    /// The time of the last step.
    #[inline]
    pub(crate) fn last_time(&self) -> f64 {
        match self {
            LoopController::Thesis(c) => c.output().t,
            LoopController::Stack(c) => c.output().t,
        }
    }

    /// The controller's robot model.
    pub(crate) fn robot(&self) -> &Robot {
        match self {
            LoopController::Thesis(c) => c.robot(),
            LoopController::Stack(c) => c.robot(),
        }
    }

    /// The thesis's controller, if this is one.
    pub(crate) fn thesis(&self) -> Option<&Controller> {
        match self {
            LoopController::Thesis(c) => Some(c),
            LoopController::Stack(_) => None,
        }
    }

    /// True when the controller enforces joint limits (either kind).
    pub(crate) fn enforces_limits(&self) -> bool {
        match self {
            LoopController::Thesis(c) => c.limits().is_some(),
            LoopController::Stack(c) => c.limits().is_some(),
        }
    }

    /// The last step's enforcement of the limits: what SNS did, the command `q̈_ref` and
    /// the box on it (either kind; the stack's `task_scale` is level 1's).
    pub(crate) fn limits_output(&self) -> (lwa4_ctrl::SnsReport, &[f64], &lwa4_ctrl::limits::AccelerationBounds) {
        match self {
            LoopController::Thesis(c) => {
                let o = c.output();
                (o.limits, o.qdd_ref.as_slice(), &o.qdd_bounds)
            }
            LoopController::Stack(c) => {
                let o = c.output();
                (o.limits, o.qdd_ref.as_slice(), &o.qdd_bounds)
            }
        }
    }

    /// The task stack, if this is one.
    pub(crate) fn stack(&self) -> Option<&TaskController> {
        match self {
            LoopController::Thesis(_) => None,
            LoopController::Stack(c) => Some(c),
        }
    }

    /// The reference of the tool point `x_d(t)` the series' `x_d` and `e = x_d − x` (and
    /// the tracking-error metrics) follow: the thesis's trajectory, or in a stack the
    /// position reference of the highest task that places the tool point on all three
    /// axes (a `position` task on the tool with axes `xyz`, or a `pose` task on the tool);
    /// `None` when no task does (then `x_d = x`, `e = 0`).
    pub(crate) fn tool_reference(&self) -> Option<Arc<dyn Trajectory>> {
        match self {
            LoopController::Thesis(c) => Some(c.trajectory().clone()),
            LoopController::Stack(c) => c.levels().iter().flat_map(|l| &l.tasks).find_map(|t| match t {
                Task::Position(p) if p.target == FrameTarget::Tool && p.axes == [true; 3] => Some(p.reference.clone()),
                Task::Pose(p) if p.target == FrameTarget::Tool => Some(p.position.clone()),
                _ => None,
            }),
        }
    }
}
