//! The controller object: thesis eq. 5.9 with the subtask of eq. 5.14, one call per step.
//!
//! [`Controller::step`]`(t, q, q̇)` runs, in named stages and without allocating:
//!
//! 1. **kinematics** — one forward-kinematics and one velocity pass, then the tool `J`
//!    and `J̇` from that state (`lwa4_kin`'s staged API, no repeated FK);
//! 2. **task** — the setpoint `x_d, ẋ_d, ẍ_d`, `e = x_d − x`, `ė = ẋ_d − ẋ` and
//!    `a = ẍ_d + K_v ė + K_p e − J̇ q̇` ([`crate::main_task`]);
//! 3. **inverse** — `A = J Jᵀ`, its singular values and the weight `W` of the
//!    pseudo-inverse policy ([`crate::pinv`]);
//! 4. **objective** — `g`, `ġ`, `f` ([`crate::objective`]), then `ė_N`, `θ̇_N`, `θ̈_N`
//!    ([`crate::subtask`]; `θ̈_N = 0` without an objective, thesis §6.3.1);
//! 5. **dynamics** — `q̈_ref = J⁺ a + θ̈_N`, `τ = M q̈_ref + N_c` (eq. 5.9), with
//!    `N_c = G` ([`BiasModel::Gravity`], the thesis, §6.1) or `C q̇ + G`
//!    ([`BiasModel::Full`], RNEA at `q̈ = 0`);
//! 6. **diagnostics** — manipulability, `det J Jᵀ`, `uᵀ J Jᵀ u`, `σ_min`, clearances.
//!
//! # Torque bound under the damped policy
//!
//! With `‖J⁺‖ ≤ B_J`, `‖W‖ ≤ B_W` ([`PinvPolicy::pinv_norm_bound`],
//! [`PinvPolicy::weight_norm_bound`]) and `‖P‖ ≤ 1`:
//!
//! `‖τ‖ ≤ ‖M‖ (B_J ‖a‖ + ‖θ̈_N‖) + ‖N_c‖`,
//! `‖θ̈_N‖ ≤ ‖ġ‖ + (B_J² ‖J̇‖ + ‖J̇⁺‖) ‖J‖ ‖g‖ + max K_N ‖g − q̇‖`,
//! `‖J̇⁺‖ ≤ ‖J̇‖ B_W (1 + 2 B_J ‖J‖)`,
//!
//! every factor finite for bounded `q̇`, setpoints, gains and objective; so the torque stays
//! finite and bounded at and near singularities (`q = 0` included). The tests evaluate the
//! right-hand side and check it.

use std::sync::Arc;

use lwa4_kin::math::{Vec3, j_mul, jjt, jjt_dot};
use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::error::{CtrlError, Result, check_finite, check_result, check_vec};
use crate::limits::{
    AccelerationBounds, EnforcedLimits, Sns, SnsReport, TorqueBounds, acceleration_bounds, has_torque_limits,
    torque_bounds,
};
use crate::main_task::{task_acceleration, task_command};
use crate::objective::{Objective, ObjectiveState};
use crate::obstacle::{ObstacleScene, Sphere};
use crate::pinv::{PinvPolicy, weights};
use crate::subtask::{SubtaskOut, free_self_motion, subtask_acceleration};
use crate::trajectory::Trajectory;

/// The model of the nonlinear terms `N_c` of eq. 5.9.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BiasModel {
    /// `N_c = G(q)`: gravity only, as the thesis (§6.1; Coriolis and centrifugal terms
    /// neglected "since the robot moves in slow motion").
    #[default]
    Gravity,
    /// `N_c = C(q, q̇) q̇ + G(q)`: the full bias (RNEA with `q̈ = 0`). With an exact model
    /// the closed loop is then exactly eq. 5.12.
    Full,
}

/// The thesis's gain (§6.3): `k_p = k_v = 100` (eq. 5.9) and `K_N = 100 I` (eq. 5.14). The
/// one place this number is written: [`Gains::thesis`], [`crate::GainsSpec`]'s defaults and
/// the Python `Controller`'s all read it.
pub const THESIS_GAIN: f64 = 100.0;

/// Diagonal gains of eq. 5.9 (`K_p`, `K_v`, 3 each) and eq. 5.14 (`K_N`, n).
#[derive(Debug, Clone, PartialEq)]
pub struct Gains {
    /// Diagonal of `K_p`, 1/s².
    pub kp: Vec3,
    /// Diagonal of `K_v`, 1/s.
    pub kv: Vec3,
    /// Diagonal of `K_N`, 1/s (length n).
    pub kn: DVector<f64>,
}

impl Gains {
    /// `K_p = kp I`, `K_v = kv I`, `K_N = kn I` for an `n`-joint robot.
    pub fn uniform(kp: f64, kv: f64, kn: f64, n: usize) -> Gains {
        Gains { kp: Vec3::repeat(kp), kv: Vec3::repeat(kv), kn: DVector::from_element(n, kn) }
    }

    /// The thesis's gains (§6.3): `k_p = k_v = 100`, `K_N = 100 I`.
    pub fn thesis(n: usize) -> Gains {
        Gains::uniform(THESIS_GAIN, THESIS_GAIN, THESIS_GAIN, n)
    }

    /// Checks lengths and that every gain is finite and `≥ 0`.
    pub fn validate(&self, n: usize) -> Result<()> {
        if self.kn.len() != n {
            return Err(CtrlError::DimensionMismatch { what: "kn", expected: n, got: self.kn.len() });
        }
        for (what, v) in [("kp", self.kp.as_slice()), ("kv", self.kv.as_slice()), ("kn", self.kn.as_slice())] {
            check_gain(what, v)?;
        }
        Ok(())
    }
}

/// The rule every gain obeys, wherever it comes from (a [`Gains`], a scenario's
/// [`crate::GainsSpec`], Python's `kp=`): each value finite and `≥ 0`. `what` names the gain
/// in the error (`"kp"`, `"kv"`, `"kn"`).
pub fn check_gain(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().find(|x| !x.is_finite() || **x < 0.0) {
        Some(&x) => {
            Err(CtrlError::InvalidParameter { what, reason: format!("gains must be finite and ≥ 0, got {x}") })
        }
        None => Ok(()),
    }
}

/// Everything about a controller except its trajectory and objective.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// The gains.
    pub gains: Gains,
    /// The pseudo-inverse policy.
    pub pinv: PinvPolicy,
    /// The model of `N_c`.
    pub model: BiasModel,
    /// The direction `u` of the task-compatibility diagnostic `uᵀ J Jᵀ u` (normalised;
    /// default `(1, 0, 0)`, the thesis's impact direction).
    pub compatibility_direction: Vec3,
}

impl ControllerConfig {
    /// The thesis's configuration for an `n`-joint robot: gains 100, exact `J⁺`, gravity
    /// model, `u = (1, 0, 0)`.
    pub fn thesis(n: usize) -> ControllerConfig {
        ControllerConfig {
            gains: Gains::thesis(n),
            pinv: PinvPolicy::Exact,
            model: BiasModel::Gravity,
            compatibility_direction: crate::spec::default_direction(),
        }
    }
}

// Deliberate repetition: one documented field per signal, alike in shape to the
// `lwa4_kin::Workspace` buffers and the sim's series/metrics records, but different data.
/// The torque and diagnostics of one step (every buffer allocated once).
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutput {
    /// Time of the step, s.
    pub t: f64,
    /// Joint torques `τ` (eq. 5.9), N·m.
    pub tau: DVector<f64>,
    /// Tool position `x`, m.
    pub x: Vec3,
    /// Tool velocity `ẋ = J q̇`, m/s.
    pub x_dot: Vec3,
    /// Desired position `x_d`, m.
    pub x_d: Vec3,
    /// Desired velocity `ẋ_d`, m/s.
    pub x_d_dot: Vec3,
    /// Desired acceleration `ẍ_d`, m/s².
    pub x_d_ddot: Vec3,
    /// Tracking error `e = x_d − x`, m.
    pub e: Vec3,
    /// `ė = ẋ_d − ẋ`, m/s.
    pub e_dot: Vec3,
    /// Commanded joint acceleration `q̈_ref = J⁺(ẍ_d + K_v ė + K_p e − J̇q̇) + θ̈_N`, rad/s².
    pub qdd_ref: DVector<f64>,
    /// Objective gradient `g` (zero without an objective).
    pub g: DVector<f64>,
    /// Its time derivative `ġ`.
    pub g_dot: DVector<f64>,
    /// Subtask error `ė_N = P (g − q̇)` (eq. 5.13/5.22), rad/s.
    pub e_n_dot: DVector<f64>,
    /// Null-space velocity `θ̇_N = P q̇`, rad/s.
    pub theta_n_dot: DVector<f64>,
    /// Null-space acceleration `θ̈_N` (eq. 5.14), rad/s².
    pub theta_n_ddot: DVector<f64>,
    /// Objective value `f` (NaN where undefined: no objective, obstacle avoidance).
    pub objective: f64,
    /// Manipulability `w = √det(J Jᵀ)` (eq. 5.27).
    pub manipulability: f64,
    /// `det(J Jᵀ)` (eq. 5.29 without k).
    pub det_jjt: f64,
    /// Task compatibility `uᵀ J Jᵀ u` along the configured `u` (eq. 5.34 without k).
    pub compatibility: f64,
    /// Smallest singular value of the 3×n position Jacobian.
    pub sigma_min: f64,
    /// Damping `λ²` used by the pseudo-inverse (0 unless damped).
    pub damping: f64,
    /// Signed clearance of every (link segment, obstacle) pair, m (see
    /// [`Controller::clearance_pairs`] for the order).
    pub clearance: Vec<f64>,
    /// Smallest clearance, m (`+∞` without obstacles).
    pub min_clearance: f64,
    /// The box on `q̈` of the enforced limits at this step ([`crate::limits::bounds`];
    /// `±∞` when limits are not enforced).
    pub qdd_bounds: AccelerationBounds,
    /// The bounds the enforced effort limits put on `M q̈_ref` (B4 of
    /// [`crate::limits::bounds`]; `±∞` when limits, or effort limits, are not enforced).
    pub torque_bounds: TorqueBounds,
    /// What saturation in the null space did ([`crate::limits::sns`]; nothing scaled or
    /// saturated when limits are not enforced or the command was inside the box).
    pub limits: SnsReport,
}

impl StepOutput {
    fn new(n: usize, pairs: usize) -> StepOutput {
        let z = || DVector::zeros(n);
        StepOutput {
            t: 0.0,
            tau: z(),
            x: Vec3::zeros(),
            x_dot: Vec3::zeros(),
            x_d: Vec3::zeros(),
            x_d_dot: Vec3::zeros(),
            x_d_ddot: Vec3::zeros(),
            e: Vec3::zeros(),
            e_dot: Vec3::zeros(),
            qdd_ref: z(),
            g: z(),
            g_dot: z(),
            e_n_dot: z(),
            theta_n_dot: z(),
            theta_n_ddot: z(),
            objective: f64::NAN,
            manipulability: 0.0,
            det_jjt: 0.0,
            compatibility: 0.0,
            sigma_min: 0.0,
            damping: 0.0,
            clearance: vec![f64::INFINITY; pairs],
            min_clearance: f64::INFINITY,
            qdd_bounds: AccelerationBounds::new(n),
            torque_bounds: TorqueBounds::new(n),
            limits: SnsReport::UNCONSTRAINED,
        }
    }
}

/// The thesis's controller (eq. 5.9 + eq. 5.14) for one robot. See the [module docs](self).
///
/// ```
/// use std::sync::Arc;
/// use lwa4_ctrl::{Controller, ControllerConfig, ReferenceTrajectory, Singularity};
/// use lwa4_kin::{Robot, LWA4_Q0};
/// let robot = Robot::lwa4();
/// let traj = Arc::new(ReferenceTrajectory::from_robot(&robot, &LWA4_Q0)?);
/// let obj = Box::new(Singularity::new(50.0)?);
/// let mut ctrl = Controller::new(&robot, traj, Some(obj), ControllerConfig::thesis(7))?;
/// let out = ctrl.step(0.0, &LWA4_Q0, &[0.0; 7])?;
/// assert!(out.e.norm() < 1e-12); // starts on the path
/// assert!((out.tau[1] - 14.2).abs() < 0.1); // at rest: gravity (docs/design.md §3)
/// # Ok::<(), lwa4_ctrl::CtrlError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Controller {
    robot: Robot,
    ws: Workspace,
    config: ControllerConfig,
    trajectory: Arc<dyn Trajectory>,
    objective: Option<Box<dyn Objective>>,
    monitor: Option<ObstacleScene>,
    limits: Option<LimitState>,
    out: StepOutput,
}

/// Enforced limits and the SNS buffers.
#[derive(Debug, Clone)]
struct LimitState {
    limits: EnforcedLimits,
    /// Some effort limit is finite: SNS includes the torque rows (B4).
    torque: bool,
    sns: Sns,
}

impl Controller {
    /// A controller for `robot` tracking `trajectory`, with an optional subtask
    /// `objective` (None: free self-motion, θ̈_N = 0, thesis §6.3.1). Validates the
    /// configuration and prepares the objective.
    pub fn new(
        robot: &Robot,
        trajectory: Arc<dyn Trajectory>,
        objective: Option<Box<dyn Objective>>,
        config: ControllerConfig,
    ) -> Result<Controller> {
        let n = robot.dof();
        config.gains.validate(n)?;
        config.pinv.validate()?;
        let u = crate::error::unit("compatibility direction u", &config.compatibility_direction)?;
        let config = ControllerConfig { compatibility_direction: u, ..config };
        let mut objective = objective;
        if let Some(o) = objective.as_mut() {
            o.prepare(robot)?;
        }
        let pairs = objective.as_ref().and_then(|o| o.clearance_scene()).map_or(0, |s| s.pairs().len());
        Ok(Controller {
            robot: robot.clone(),
            ws: Workspace::new(robot),
            config,
            trajectory,
            objective,
            monitor: None,
            limits: None,
            out: StepOutput::new(n, pairs),
        })
    }

    /// Reports clearances against `spheres` (with link capsules of `link_radius`) instead
    /// of the objective's obstacles — e.g. to measure a free-motion run against the
    /// obstacles of an avoidance run. Does not change the control law. The link segments
    /// are the objective's (shared) when it has obstacles, else computed here.
    pub fn set_clearance_monitor(&mut self, spheres: Vec<Sphere>, link_radius: f64) -> Result<()> {
        let scene = match self.clearance_scene() {
            Some(s) => s.with_spheres(spheres, link_radius)?,
            None => ObstacleScene::new(&self.robot, spheres, link_radius)?,
        };
        self.out.clearance = vec![f64::INFINITY; scene.pairs().len()];
        self.out.min_clearance = f64::INFINITY;
        self.monitor = Some(scene);
        Ok(())
    }

    /// Enforces `limits` from the next step on (None: ignore limits, the thesis's
    /// controller): the command `q̈_ref` is kept inside the box of
    /// [`crate::limits::bounds`] by saturation in the null space ([`crate::limits::sns`]).
    /// Fails when `limits` is not one per joint, or its horizon or margin is out of range.
    pub fn set_limits(&mut self, limits: Option<EnforcedLimits>) -> Result<()> {
        let n = self.robot.dof();
        if let Some(l) = &limits {
            l.check(&self.robot)?;
        }
        self.limits =
            limits.map(|limits| LimitState { torque: has_torque_limits(&limits.limits), limits, sns: Sns::new(n) });
        self.out.qdd_bounds = AccelerationBounds::new(n);
        self.out.torque_bounds = TorqueBounds::new(n);
        self.out.limits = SnsReport::UNCONSTRAINED;
        Ok(())
    }

    /// The enforced limits (None: not enforced).
    pub fn limits(&self) -> Option<&EnforcedLimits> {
        self.limits.as_ref().map(|l| &l.limits)
    }

    /// The robot model the controller uses (`M_c`, `N_c`, kinematics).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The trajectory.
    pub fn trajectory(&self) -> &Arc<dyn Trajectory> {
        &self.trajectory
    }

    /// The objective (None: free self-motion).
    pub fn objective(&self) -> Option<&dyn Objective> {
        self.objective.as_deref()
    }

    /// The scene whose clearances are reported: the monitor if set, else the objective's
    /// obstacles, else None.
    pub fn clearance_scene(&self) -> Option<&ObstacleScene> {
        self.monitor.as_ref().or_else(|| self.objective.as_ref().and_then(|o| o.clearance_scene()))
    }

    /// `(link, obstacle)` of every entry of [`StepOutput::clearance`].
    pub fn clearance_pairs(&self) -> Vec<(usize, usize)> {
        self.clearance_scene().map_or_else(Vec::new, |s| s.pair_labels())
    }

    /// The output of the last step.
    pub fn output(&self) -> &StepOutput {
        &self.out
    }

    /// The kinematics workspace, holding the state of the last step.
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// One control step at time `t` (s), positions `q` and velocities `qd` (length n,
    /// finite). Returns the torque and diagnostics; allocates nothing. Fails with
    /// [`CtrlError::Singular`] under the exact policy at a singular configuration; after an
    /// error [`Controller::output`] holds what the step had computed (e.g. `x`, `e`,
    /// `sigma_min`) and a stale torque, and the controller stays usable.
    pub fn step(&mut self, t: f64, q: &[f64], qd: &[f64]) -> Result<&StepOutput> {
        let n = self.robot.dof();
        check_finite("t", &[t])?;
        check_vec("q", q, n)?;
        check_vec("qd", qd, n)?;
        let robot = &self.robot;
        let ws = &mut self.ws;
        let out = &mut self.out;
        let cfg = &self.config;
        out.t = t;

        // Kinematics: one FK, one velocity pass, J and J̇ from the state.
        lwa4_kin::forward_kinematics(robot, ws, q)?;
        lwa4_kin::forward_velocity(robot, ws, qd)?;
        lwa4_kin::tool_jacobian_from_state(robot, ws);
        lwa4_kin::tool_jacobian_dot_from_state(robot, ws);

        // Task: e = x_d − x, ė = ẋ_d − ẋ, a = ẍ_d + K_v ė + K_p e − J̇ q̇ (eq. 5.9).
        let sp = self.trajectory.sample(t);
        let x = ws.tool;
        let x_dot = j_mul(&ws.jacobian, qd);
        let jd_qd = j_mul(&ws.jacobian_dot, qd);
        let cmd = task_command(&sp, &x, &x_dot, &jd_qd, &cfg.gains.kp, &cfg.gains.kv);
        out.x = x;
        out.x_dot = x_dot;
        out.x_d = sp.x;
        out.x_d_dot = sp.x_dot;
        out.x_d_ddot = sp.x_ddot;
        out.e = cmd.e;
        out.e_dot = cmd.e_dot;

        // Inverse: A = J Jᵀ, W of the policy (J⁺ = Jᵀ W).
        let a = jjt(&ws.jacobian);
        let det = a.determinant();
        out.det_jjt = det;
        out.manipulability = det.max(0.0).sqrt();
        let u = cfg.compatibility_direction;
        out.compatibility = u.dot(&(a * u));
        let pw = match weights(&cfg.pinv, &a) {
            Ok(pw) => pw,
            Err(e) => {
                out.sigma_min = match e {
                    CtrlError::Singular { sigma_min } => sigma_min,
                    _ => f64::NAN,
                };
                return Err(e);
            }
        };
        out.sigma_min = pw.sigma[0];
        out.damping = pw.damping;
        task_acceleration(&ws.jacobian, &pw.w, &cmd.accel, &mut out.qdd_ref);

        // Objective and subtask (eqs. 5.13, 5.14, 5.22).
        match self.objective.as_mut() {
            Some(obj) => {
                let st = ObjectiveState { t, q, qd };
                out.objective = obj.evaluate(robot, ws, &st, &mut out.g, &mut out.g_dot)?;
                let a_dot = jjt_dot(&ws.jacobian, &ws.jacobian_dot);
                subtask_acceleration(
                    &ws.jacobian,
                    &ws.jacobian_dot,
                    &pw.w,
                    &a_dot,
                    &out.g,
                    &out.g_dot,
                    qd,
                    &cfg.gains.kn,
                    SubtaskOut {
                        e_n_dot: &mut out.e_n_dot,
                        theta_n_dot: &mut out.theta_n_dot,
                        theta_n_ddot: &mut out.theta_n_ddot,
                    },
                );
            }
            None => {
                out.objective = f64::NAN;
                out.g.fill(0.0);
                out.g_dot.fill(0.0);
                free_self_motion(
                    &ws.jacobian,
                    &pw.w,
                    qd,
                    SubtaskOut {
                        e_n_dot: &mut out.e_n_dot,
                        theta_n_dot: &mut out.theta_n_dot,
                        theta_n_ddot: &mut out.theta_n_ddot,
                    },
                );
            }
        }
        out.qdd_ref += &out.theta_n_ddot;

        // Clearances (monitor, else the objective's scene, already updated).
        let scene = match self.monitor.as_mut() {
            Some(m) => {
                m.update(ws, t);
                Some(&*m)
            }
            None => self.objective.as_ref().and_then(|o| o.clearance_scene()),
        };
        if let Some(s) = scene {
            for (c, p) in out.clearance.iter_mut().zip(s.pairs()) {
                *c = p.distance;
            }
            out.min_clearance = s.min_clearance();
        }

        // Dynamics: M and N_c (τ = M q̈_ref + N_c, eq. 5.9, once q̈_ref is final below).
        mass_and_bias(robot, ws, cfg.model, qd, &mut out.tau);

        // Limits (docs/design.md §13): the box on q̈ (B1–B3) and the torque rows (B4), then
        // SNS (S0–S2) keeps q̈_ref inside them; q̈_ref is untouched when it already is.
        if let Some(ls) = self.limits.as_mut() {
            let l = &ls.limits;
            acceleration_bounds(&l.limits, l.horizon, l.margin, q, qd, &mut out.qdd_bounds);
            out.limits = if ls.torque {
                torque_bounds(&l.limits, l.margin, out.tau.as_slice(), &mut out.torque_bounds);
                ls.sns.solve_with_torque(
                    &ws.jacobian,
                    &cmd.accel,
                    &out.theta_n_ddot,
                    &out.qdd_bounds,
                    &ws.mass,
                    &out.torque_bounds,
                    &cfg.pinv,
                    &mut out.qdd_ref,
                )
            } else {
                ls.sns.solve(&ws.jacobian, &cmd.accel, &out.theta_n_ddot, &out.qdd_bounds, &cfg.pinv, &mut out.qdd_ref)
            };
        }

        out.tau.gemv(1.0, &ws.mass, &out.qdd_ref, 1.0);
        // One pass over the result (the API boundary): finite q, q̇ so large that a product
        // overflowed give NonFiniteResult, not an inf torque.
        check_result("controller torque", out.tau.as_slice())?;
        Ok(&self.out)
    }
}

/// `M` into `ws.mass` (CRBA) and `N_c` of `model` into `tau` (eq. 5.9's `τ = M q̈_ref + N_c`
/// before the `M q̈_ref` term): `G(q)` or the full `C(q, q̇) q̇ + G(q)`. From the kinematics
/// already in `ws`; the thesis's controller and the task stack share it.
pub(crate) fn mass_and_bias(robot: &Robot, ws: &mut Workspace, model: BiasModel, qd: &[f64], tau: &mut DVector<f64>) {
    lwa4_kin::crba_from_state(robot, ws);
    match model {
        BiasModel::Gravity => {
            lwa4_kin::gravity_from_state(robot, ws);
            tau.copy_from(&ws.gravity);
        }
        BiasModel::Full => {
            lwa4_kin::bias_from_state(robot, ws, qd);
            tau.copy_from(&ws.tau);
        }
    }
}
