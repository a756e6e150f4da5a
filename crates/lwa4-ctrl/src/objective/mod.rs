//! Subtask objectives: the gradient `g(q, t)` the null-space controller tracks, with `ġ`.
//!
//! Thesis eq. 5.26: `g = ∇f = ∂f/∂q` (or its negative) of an objective function `f(q)`;
//! the subtask controller ([`crate::subtask`]) drives the null-space velocity to `P g`.
//! It also needs `ġ = (∂g/∂q) q̇ + ∂g/∂t`, which every objective here computes
//! analytically (tested against central differences along `(q̇, 1)` in `(q, t)`).
//!
//! | objective | file | `f(q)` | `g` |
//! |---|---|---|---|
//! | [`JointMotion`] (§5.5.1) | `joint_motion.rs` | 0 | 0 |
//! | [`Singularity`] (§5.5.2) | `singularity.rs` | `k det(J Jᵀ)` (eq. 5.29) | `+∇f` |
//! | [`ImpactForce`] maximise (§5.5.3.1) | `impact.rs` | `k uᵀ J Jᵀ u` (eq. 5.34) | `−∇f` |
//! | [`ImpactForce`] minimise (§5.5.3.2) | `impact.rs` | `k uᵀ J Jᵀ u` | `+∇f` |
//! | [`Obstacles`] (§5.5.4) | `obstacle.rs` | — (NaN) | `Σ J_cᵀ v_c` (eq. 5.41–5.48) |
//! | [`JointLimits`] (ch. 7) | `joint_limits.rs` | `−k Σ((q_i − q̄_i)/(q_max,i − q_min,i))²` | `+∇f` |
//! | [`PotentialEnergy`] (ch. 7) | `potential_energy.rs` | `−k P(q)` | `−k G(q)` |
//! | [`Sum`] | `mod.rs` | `Σ w_i f_i` | `Σ w_i g_i` |
//!
//! # Contract
//!
//! [`Objective::evaluate`] is called by the controller after the position and velocity
//! stages of the kinematics and the tool Jacobian and its derivative are in the workspace
//! (`ws.pos`, `ws.rot`, `ws.motion`, `ws.vel`, `ws.tool`, `ws.jacobian`,
//! `ws.jacobian_dot`, for the state passed). It must not change those fields (it may use
//! `ws.point_jacobian`, `ws.point_jacobian_dot`, `ws.gravity`, `ws.grad`, `ws.grad_dot`
//! as scratch) and must not allocate. [`evaluate_at`] runs the stages first, for one-off
//! use.
//!
//! An objective of your own implements [`Objective::name`] and [`Objective::evaluate`]
//! ([`Objective::prepare`] too if it needs robot-sized scratch) and derives `Clone`; the
//! boxed copy a cloned controller needs comes from [`ObjectiveClone`]. A posture objective
//! `f = −½ k ‖q − q_home‖²`, `g = ∇f = −k (q − q_home)`, `ġ = −k q̇`:
//!
//! ```
//! use std::sync::Arc;
//! use lwa4_ctrl::{Controller, ControllerConfig, Objective, ObjectiveState, ReferenceTrajectory, Result};
//! use lwa4_kin::{LWA4_Q0, Robot, Workspace, tool_position};
//! use nalgebra::DVector;
//!
//! #[derive(Debug, Clone)]
//! struct Posture { k: f64, home: Vec<f64> }
//!
//! impl Objective for Posture {
//!     fn name(&self) -> &'static str { "posture" }
//!     fn evaluate(&mut self, _: &Robot, _: &mut Workspace, s: &ObjectiveState<'_>,
//!                 g: &mut DVector<f64>, g_dot: &mut DVector<f64>) -> Result<f64> {
//!         let mut f = 0.0;
//!         for i in 0..s.q.len() {
//!             let d = s.q[i] - self.home[i];
//!             f -= 0.5 * self.k * d * d;
//!             g[i] = -self.k * d;
//!             g_dot[i] = -self.k * s.qd[i];
//!         }
//!         Ok(f)
//!     }
//! }
//!
//! let robot = Robot::lwa4();
//! let mut ws = Workspace::new(&robot);
//! let traj = Arc::new(ReferenceTrajectory::new(tool_position(&robot, &mut ws, &LWA4_Q0).unwrap()).unwrap());
//! let posture = Posture { k: 10.0, home: vec![0.0; 7] };
//! let mut ctrl = Controller::new(&robot, traj, Some(Box::new(posture)), ControllerConfig::thesis(7)).unwrap();
//! let mut copy = ctrl.clone(); // the objective is cloned through ObjectiveClone
//! let qd = [0.1; 7];
//! let a = ctrl.step(0.5, &LWA4_Q0, &qd).unwrap().tau.clone();
//! let b = copy.step(0.5, &LWA4_Q0, &qd).unwrap().tau.clone();
//! assert_eq!(a, b);
//! ```

mod hessian;
mod impact;
mod joint_limits;
mod joint_motion;
mod obstacle;
mod potential_energy;
mod singularity;

pub use impact::{ImpactForce, ImpactMode};
pub use joint_limits::JointLimits;
pub use joint_motion::JointMotion;
pub use obstacle::{EscapeLaw, Obstacles};
pub use potential_energy::PotentialEnergy;
pub use singularity::Singularity;

/// The old name of [`Singularity`] (it maximises `k det(J Jᵀ)`, eq. 5.29).
#[deprecated(since = "0.2.0", note = "renamed `Singularity`, as its scenario name \"singularity\"")]
pub type SingularityAvoidance = Singularity;

/// The old name of [`Obstacles`].
#[deprecated(since = "0.2.0", note = "renamed `Obstacles`, as its scenario name \"obstacles\"")]
pub type ObstacleAvoidance = Obstacles;

use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;

use crate::error::{CtrlError, Result, check_vec};
use crate::obstacle::ObstacleScene;

/// The state an objective is evaluated at.
#[derive(Debug, Clone, Copy)]
pub struct ObjectiveState<'a> {
    /// Time, s (moving obstacles depend on it).
    pub t: f64,
    /// Joint positions, n.
    pub q: &'a [f64],
    /// Joint velocities, n.
    pub qd: &'a [f64],
}

/// A subtask objective (thesis §5.5). See the [module docs](self) for the contract.
pub trait Objective: ObjectiveClone + Send + std::fmt::Debug {
    /// A short snake_case name for messages: for the built-in objectives the `"type"` of
    /// their [`crate::ObjectiveSpec`] (`"singularity"`, `"impact_force"`, `"obstacles"`, ...).
    fn name(&self) -> &'static str;

    /// Binds the objective to a robot: validates it against the robot and allocates any
    /// scratch. Called once by [`crate::Controller::new`] (and by [`evaluate_at`] when
    /// needed); must be called before [`Objective::evaluate`]. The default does nothing
    /// (for objectives that need no robot-sized scratch).
    fn prepare(&mut self, robot: &Robot) -> Result<()> {
        let _ = robot;
        Ok(())
    }

    /// Writes `g` and `ġ` (length n) and returns `f` (`NaN` where the thesis defines no
    /// objective function, e.g. obstacle avoidance).
    fn evaluate(
        &mut self,
        robot: &Robot,
        ws: &mut Workspace,
        state: &ObjectiveState<'_>,
        g: &mut DVector<f64>,
        g_dot: &mut DVector<f64>,
    ) -> Result<f64>;

    /// The obstacle scene whose clearances this objective computes, if any (the
    /// controller reports them when no separate clearance monitor is set).
    fn clearance_scene(&self) -> Option<&ObstacleScene> {
        None
    }
}

/// A boxed copy of an objective, so controllers (which own `Box<dyn Objective>`) can be
/// cloned. Implemented for every `Clone` objective; nothing to write by hand.
pub trait ObjectiveClone {
    /// A boxed copy.
    fn boxed_clone(&self) -> Box<dyn Objective>;
}

impl<T: Objective + Clone + 'static> ObjectiveClone for T {
    fn boxed_clone(&self) -> Box<dyn Objective> {
        Box::new(self.clone())
    }
}

impl Clone for Box<dyn Objective> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}

/// Runs the kinematic stages for `(q, q̇)` (forward kinematics, velocities, tool `J`, `J̇`)
/// and evaluates `objective` (preparing it for `robot` first). Returns `f`; `g` and `ġ`
/// are written to `g`, `g_dot` (length n). Checks every input.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_at(
    objective: &mut dyn Objective,
    robot: &Robot,
    ws: &mut Workspace,
    t: f64,
    q: &[f64],
    qd: &[f64],
    g: &mut DVector<f64>,
    g_dot: &mut DVector<f64>,
) -> Result<f64> {
    let n = robot.dof();
    crate::error::check_finite("t", &[t])?;
    check_vec("q", q, n)?;
    check_vec("qd", qd, n)?;
    if g.len() != n || g_dot.len() != n {
        return Err(CtrlError::DimensionMismatch {
            what: "gradient buffer",
            expected: n,
            got: g.len().min(g_dot.len()),
        });
    }
    objective.prepare(robot)?;
    lwa4_kin::forward_kinematics(robot, ws, q)?;
    lwa4_kin::forward_velocity(robot, ws, qd)?;
    lwa4_kin::tool_jacobian_from_state(robot, ws);
    lwa4_kin::tool_jacobian_dot_from_state(robot, ws);
    objective.evaluate(robot, ws, &ObjectiveState { t, q, qd }, g, g_dot)
}

/// Checks the sizes an [`Objective::evaluate`] call relies on: a workspace for `robot` and
/// gradient buffers of length n. Every objective calls it first, so a wrong call is an
/// error, never a panic.
///
/// Deliberate repetition: every objective's `impl Objective` opens with the same
/// `evaluate` signature and this call (duplicates lists them as pairs). They stay written
/// out, not generated by a macro, because each is the pattern a user copies for an
/// objective of their own (module docs) and rustfmt and rustdoc read them as code.
pub(crate) fn check_buffers(
    robot: &Robot,
    ws: &Workspace,
    state: &ObjectiveState<'_>,
    g: &DVector<f64>,
    g_dot: &DVector<f64>,
) -> Result<()> {
    let n = robot.dof();
    if ws.dof() != n {
        return Err(lwa4_kin::KinError::WorkspaceMismatch { robot_dof: n, workspace_dof: ws.dof() }.into());
    }
    for (what, len) in [("g", g.len()), ("g_dot", g_dot.len()), ("q", state.q.len()), ("qd", state.qd.len())] {
        if len != n {
            return Err(CtrlError::DimensionMismatch { what, expected: n, got: len });
        }
    }
    Ok(())
}

/// A weighted sum of objectives: `f = Σ w_i f_i`, `g = Σ w_i g_i`, `ġ = Σ w_i ġ_i`
/// (docs/design.md §4, the `sum` objective). `f` is NaN when any term's is.
#[derive(Debug, Clone)]
pub struct Sum {
    terms: Vec<(f64, Box<dyn Objective>)>,
    g: DVector<f64>,
    g_dot: DVector<f64>,
}

impl Sum {
    /// The sum of `(weight, objective)` terms. Weights must be finite (any sign); the list
    /// must not be empty.
    pub fn new(terms: Vec<(f64, Box<dyn Objective>)>) -> Result<Sum> {
        if terms.is_empty() {
            return Err(CtrlError::InvalidParameter { what: "sum", reason: "needs at least one term".into() });
        }
        for (w, _) in &terms {
            crate::error::check_scalar("sum weight", *w)?;
        }
        Ok(Sum { terms, g: DVector::zeros(0), g_dot: DVector::zeros(0) })
    }

    /// The terms.
    pub fn terms(&self) -> &[(f64, Box<dyn Objective>)] {
        &self.terms
    }
}

impl Objective for Sum {
    fn name(&self) -> &'static str {
        "sum"
    }

    fn prepare(&mut self, robot: &Robot) -> Result<()> {
        for (_, o) in &mut self.terms {
            o.prepare(robot)?;
        }
        self.g = DVector::zeros(robot.dof());
        self.g_dot = DVector::zeros(robot.dof());
        Ok(())
    }

    fn evaluate(
        &mut self,
        robot: &Robot,
        ws: &mut Workspace,
        state: &ObjectiveState<'_>,
        g: &mut DVector<f64>,
        g_dot: &mut DVector<f64>,
    ) -> Result<f64> {
        check_buffers(robot, ws, state, g, g_dot)?;
        if self.g.len() != robot.dof() {
            return Err(CtrlError::NotPrepared { objective: "sum" });
        }
        g.fill(0.0);
        g_dot.fill(0.0);
        let mut f = 0.0;
        for (w, o) in &mut self.terms {
            f += *w * o.evaluate(robot, ws, state, &mut self.g, &mut self.g_dot)?;
            g.axpy(*w, &self.g, 1.0);
            g_dot.axpy(*w, &self.g_dot, 1.0);
        }
        Ok(f)
    }

    fn clearance_scene(&self) -> Option<&ObstacleScene> {
        self.terms.iter().find_map(|(_, o)| o.clearance_scene())
    }
}
