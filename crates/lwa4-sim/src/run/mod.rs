//! The closed-loop run: plant, controller, integrator, recorder.
//!
//! The state is `y = (q, q̇)` and its derivative `ẏ = (q̇, q̈)` with `q̈` from the plant
//! (thesis eq. 5.8) under the controller's torque (eq. 5.9 with the subtask of eq. 5.14).
//! Every integration step runs named stages, as MuJoCo's `mj_step` does:
//!
//! 1. **control** — with a zero-order hold, at the start of each control period:
//!    `τ = controller.step(t, q, q̇)`, held over the period; in continuous mode inside
//!    every right-hand-side evaluation instead;
//! 2. **kinematics** and **dynamics** — inside every right-hand-side evaluation: plant
//!    forward kinematics at `q`, then `q̈ = M⁻¹(τ − C q̇ − G − F − ξ_d)`;
//! 3. **record** — after the step's first stage (which is at the step's start state, so
//!    nothing is recomputed): the tool point and `J` of the plant (taken, like `x_d`, from
//!    the controller when it has just evaluated at this `(t, q)`), `e = x_d − x`,
//!    manipulability, `uᵀ J Jᵀ u`, clearances; then the full-rate metrics and, every
//!    record interval, one sample of the [`Series`] (τ, `ė_N` and the objective value are
//!    those of the controller's last evaluation: at the step's start in continuous mode,
//!    at the last update under a hold);
//! 4. **integrate** — the remaining Runge–Kutta stages and the update of `y`.
//!
//! Nothing allocates after [`Simulation::new`]: stage buffers live in the
//! [`RkStepper`], the series is allocated for every sample up front, and the controller and
//! plant own their workspaces (the crate's `alloc` test counts allocations to prove it).

use std::sync::Arc;
use std::time::Instant;

use lwa4_ctrl::{Controller, CtrlError, ObstacleScene, Trajectory};
use lwa4_kin::math::Vec3;
use lwa4_kin::math::{Mat3, iso_rot};
use lwa4_kin::{KinError, tool_jacobian_from_state};
use nalgebra::{Rotation3, UnitQuaternion};

use crate::error::{Result, SimError};
use crate::integrator::{BOGACKI_SHAMPINE_3, OdeSystem, RK4, RkStepper, Tolerance, next_step_size};
use crate::metrics::{Metrics, MetricsAccumulator, Sample, StageTimes};
use crate::plant::Plant;
use crate::record::{LinkSegment, RunInfo, SegmentEnd};
use crate::scenario::{ControlMode, IntegratorKind, Scenario};
use crate::series::Series;

/// What a run returns: the recorded series, the metrics and the description outputs read.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Recorded samples (every `sim.record_interval`).
    pub series: Series,
    /// Full-rate metrics (`metrics.json`).
    pub metrics: Metrics,
    /// Names, segments and labels for the MCAP writer and the plots.
    pub info: RunInfo,
}

/// Runs `scenario` to its end.
///
/// ```
/// let mut s = lwa4_sim::Scenario::builtin("joint_motion_min")?;
/// s.sim.duration = 0.5;
/// let r = lwa4_sim::run(&s)?;
/// assert!(r.metrics.max_abs_error_m.norm < 1e-3);
/// assert_eq!(r.series.len(), 51); // t = 0, 0.01, …, 0.5
/// # Ok::<(), lwa4_sim::SimError>(())
/// ```
pub fn run(scenario: &Scenario) -> Result<RunResult> {
    Simulation::new(scenario)?.run_to_end(&mut |_| {})
}

/// [`run()`], calling `progress(t / duration)` about a hundred times.
pub fn run_with_progress(scenario: &Scenario, progress: &mut dyn FnMut(f64)) -> Result<RunResult> {
    Simulation::new(scenario)?.run_to_end(progress)
}

/// The right-hand side `ẏ = f(t, y)` of the closed loop.
struct ClosedLoop {
    n: usize,
    plant: Plant,
    controller: Controller,
    continuous: bool,
    /// The applied torque τ (held between updates with a zero-order hold), n.
    tau: Vec<f64>,
    control_evaluations: u64,
    timers: Option<StageTimes>,
    /// Reuse the controller's forward kinematics when it has just run at the same `q`.
    share_kinematics: bool,
    /// The `q` of the controller's last evaluation (to know when sharing is valid).
    control_q: Vec<f64>,
}

/// A controller error during the run: a non-finite state means divergence.
fn control_error(t: f64, e: CtrlError) -> SimError {
    match e {
        CtrlError::NonFinite { .. } | CtrlError::Kin(KinError::NonFinite { .. }) => {
            SimError::Diverged { t, what: e.to_string() }
        }
        source => SimError::Control { t, source },
    }
}

#[inline]
fn lap(timer: &mut Option<Instant>) -> f64 {
    match timer {
        Some(start) => {
            let now = Instant::now();
            let dt = (now - *start).as_secs_f64();
            *start = now;
            dt
        }
        None => 0.0,
    }
}

impl ClosedLoop {
    /// The **control** stage: `τ = controller(t, q, q̇)` (thesis eq. 5.9).
    fn control(&mut self, t: f64, q: &[f64], qd: &[f64]) -> Result<()> {
        let mut clock = self.timers.is_some().then(Instant::now);
        let out = self.controller.step(t, q, qd).map_err(|e| control_error(t, e))?;
        self.tau.copy_from_slice(out.tau.as_slice());
        self.control_q.copy_from_slice(q);
        self.control_evaluations += 1;
        if let Some(tm) = self.timers.as_mut() {
            tm.control += lap(&mut clock);
        }
        Ok(())
    }
}

impl OdeSystem for ClosedLoop {
    type Error = SimError;

    fn dim(&self) -> usize {
        2 * self.n
    }

    fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
        let n = self.n;
        let (q, qd) = y.split_at(n);
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            let what = if i < n { format!("q[{i}]") } else { format!("qd[{}]", i - n) };
            return Err(SimError::Diverged { t, what });
        }
        if self.continuous {
            self.control(t, q, qd)?;
        }
        let mut clock = self.timers.is_some().then(Instant::now);
        // Kinematics: plant forward kinematics at q — or the controller's, when it has just
        // computed them at this very q (same kinematic model, bitwise the same numbers).
        if self.share_kinematics && self.control_q.as_slice() == q {
            self.plant.kinematics_from(self.controller.workspace());
        } else {
            self.plant.kinematics(q)?;
        }
        let tk = lap(&mut clock);
        // Dynamics: q̈ = M⁻¹ (τ − C q̇ − G − F(q̇) − ξ_d) (eq. 5.8).
        let (dq, dqd) = dy.split_at_mut(n);
        self.plant.dynamics(t, qd, &self.tau, dqd)?;
        dq.copy_from_slice(qd);
        if let Some(tm) = self.timers.as_mut() {
            tm.kinematics += tk;
            tm.dynamics += lap(&mut clock);
        }
        Ok(())
    }
}

/// A run in progress. [`Simulation::new`] allocates everything; [`Simulation::step`]
/// advances one integration step; [`Simulation::finish`] returns the result.
pub struct Simulation {
    name: String,
    sys: ClosedLoop,
    stepper: RkStepper,
    kind: IntegratorKind,
    y: Vec<f64>,
    t: f64,
    steps: usize,
    dt: f64,
    duration: f64,
    /// Adaptive: the next trial step.
    h: f64,
    tolerance: Tolerance,
    max_step: f64,
    zoh_period: Option<f64>,
    control_updates: usize,
    next_control: f64,
    record_interval: f64,
    records: usize,
    last_record_t: f64,
    series: Series,
    acc: MetricsAccumulator,
    scene: Option<ObstacleScene>,
    trajectory: Arc<dyn Trajectory>,
    u: Vec3,
    clearance: Vec<f64>,
    frame_row: Vec<f64>,
    /// Rotation and origin of every link frame `L_k` in its body frame `B_k`.
    link_frames: Vec<(Mat3, Vec3)>,
    obstacle_row: Vec<f64>,
    record_time: f64,
    integrate_time: f64,
    info: RunInfo,
    joint_names: Vec<String>,
    pair_labels: Vec<String>,
    done: bool,
    started: Instant,
}

fn segment_end(frame: Option<usize>) -> (SegmentEnd, String) {
    match frame {
        Some(k) => (SegmentEnd::Frame(k), format!("O{k}")),
        None => (SegmentEnd::Tool, "tool".into()),
    }
}

impl Simulation {
    /// Validates `scenario`, builds the robot, plant, controller and integrator, and
    /// allocates the recording.
    pub fn new(scenario: &Scenario) -> Result<Simulation> {
        scenario.validate()?;
        Simulation::with_robot(scenario, scenario.robot.build()?)
    }

    /// [`Simulation::new`] with a robot model given directly instead of built from
    /// `scenario.robot` (which then only chooses the default start configuration): e.g. the
    /// built-in arm with every mass scaled for controller and plant alike
    /// ([`lwa4_kin::Robot::with_scaled_masses`]), as `lwa4 reproduce`'s free-motion study
    /// runs it.
    pub fn with_robot(scenario: &Scenario, robot: lwa4_kin::Robot) -> Result<Simulation> {
        let started = Instant::now();
        scenario.validate()?;
        let n = robot.dof();
        let q0 = scenario.start_configuration(&robot);
        if q0.len() != n {
            return Err(SimError::invalid("q0", format!("needs {n} values (one per joint), got {}", q0.len())));
        }
        let qd0 = scenario.qd0.clone().unwrap_or_else(|| vec![0.0; n]);
        if qd0.len() != n {
            return Err(SimError::invalid("qd0", format!("needs {n} values (one per joint), got {}", qd0.len())));
        }
        // The controller computes clearances only for its objective; the simulator
        // measures them once per step against the scenario's obstacle scene.
        let mut cspec = scenario.controller.clone();
        cspec.clearance = None;
        let controller = cspec.build(&robot, &q0)?;
        let plant_robot = if scenario.plant.mass_scale == 1.0 {
            robot.clone()
        } else {
            robot.with_scaled_masses(scenario.plant.mass_scale)?
        };
        let plant = Plant::with_method(
            plant_robot,
            scenario.plant.friction.clone(),
            scenario.plant.disturbance.clone(),
            scenario.plant.dynamics,
        )?;

        let scene_spec = scenario.obstacle_scene();
        let scene = match &scene_spec {
            Some(s) => Some(ObstacleScene::new(&robot, s.build_spheres()?, s.link_radius)?),
            None => None,
        };
        let link_radius = scene_spec.as_ref().map_or(0.0, |s| s.link_radius);
        let segs = lwa4_ctrl::link_segments(&robot)?;
        let segments: Vec<LinkSegment> = segs
            .iter()
            .map(|s| {
                let (from, a) = segment_end(Some(s.from_frame));
                let (to, b) = segment_end(s.to_frame);
                LinkSegment { label: format!("{a}-{b}"), from, to, radius: link_radius }
            })
            .collect();
        let spheres = scene.as_ref().map_or(0, |s| s.spheres().len());
        let obstacle_names: Vec<String> = (1..=spheres).map(|j| format!("obstacle{j}")).collect();
        let pair_labels: Vec<String> = scene
            .as_ref()
            .map(|s| {
                s.pairs()
                    .iter()
                    .map(|p| format!("{}/{}", segments[p.segment].label, obstacle_names[p.sphere]))
                    .collect()
            })
            .unwrap_or_default();

        let sim = &scenario.sim;
        let capacity = (sim.duration / sim.record_interval + 1e-9).floor() as usize + 2;
        let mut series = Series::with_capacity(n, spheres, pair_labels.clone(), capacity);
        series.obstacle_radii =
            scene.as_ref().map_or_else(Vec::new, |s| s.spheres().iter().map(|s| s.radius()).collect());

        let tableau = match sim.integrator {
            IntegratorKind::Rk3 | IntegratorKind::Bs23 => BOGACKI_SHAMPINE_3,
            IntegratorKind::Rk4 => RK4,
        };
        let (continuous, zoh_period) = match sim.control {
            ControlMode::Continuous => (true, None),
            ControlMode::Zoh { period } => (false, Some(period)),
        };
        let joint_names = robot.joint_names();
        let u = controller.config().compatibility_direction;
        let (objective_label, objective_unit) = objective_label(scenario);
        let info = RunInfo {
            name: scenario.name.clone(),
            title: if scenario.description.is_empty() { scenario.name.clone() } else { scenario.description.clone() },
            joint_names: joint_names.clone(),
            dt_record: sim.record_interval,
            segments,
            desired_path: Vec::new(),
            obstacle_names,
            objective_label,
            objective_unit,
            impact_direction: Some([u.x, u.y, u.z]),
        };
        let trajectory = controller.trajectory().clone();
        let mut y = q0;
        y.extend_from_slice(&qd0);
        let acc = MetricsAccumulator::new(robot.limits(), pair_labels.len());
        Ok(Simulation {
            name: scenario.name.clone(),
            sys: ClosedLoop {
                n,
                plant,
                controller,
                continuous,
                tau: vec![0.0; n],
                control_evaluations: 0,
                timers: sim.stage_timers.then(StageTimes::default),
                share_kinematics: sim.share_kinematics,
                control_q: vec![f64::NAN; n],
            },
            stepper: RkStepper::new(tableau, 2 * n),
            kind: sim.integrator,
            y,
            t: 0.0,
            steps: 0,
            dt: sim.dt,
            duration: sim.duration,
            h: sim.dt,
            tolerance: sim.tolerance,
            max_step: sim.max_step.unwrap_or(sim.record_interval),
            zoh_period,
            control_updates: 0,
            next_control: 0.0,
            record_interval: sim.record_interval,
            records: 0,
            last_record_t: f64::NEG_INFINITY,
            clearance: vec![0.0; pair_labels.len()],
            frame_row: vec![0.0; 7 * (n + 1)],
            link_frames: robot.links().iter().map(|l| (iso_rot(&l.frame), l.frame.translation.vector)).collect(),
            obstacle_row: vec![0.0; 3 * spheres],
            series,
            acc,
            scene,
            trajectory,
            u,
            record_time: 0.0,
            integrate_time: 0.0,
            info,
            joint_names,
            pair_labels,
            done: false,
            started,
        })
    }

    /// Simulation time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The state `(q, q̇)`.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// The recorded series so far.
    pub fn series(&self) -> &Series {
        &self.series
    }

    /// The description the outputs read.
    pub fn info(&self) -> &RunInfo {
        &self.info
    }

    /// True once the final point (`t = duration`) is recorded.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// One integration step with its stages (see the [module docs](self)); returns
    /// `false` once the run has reached its end (the final point is then recorded).
    pub fn step(&mut self) -> Result<bool> {
        if self.done {
            return Ok(false);
        }
        let n = self.sys.n;
        let t = self.t;
        let eps = 1e-9 * self.dt;
        // Control (zero-order hold): update τ at the start of each period.
        if let Some(period) = self.zoh_period
            && t >= self.next_control - eps
        {
            let (q, qd) = self.y.split_at(n);
            self.sys.control(t, q, qd)?;
            self.stepper.invalidate();
            self.control_updates += 1;
            self.next_control = self.control_updates as f64 * period;
        }
        // Stage 1 at (t, y): the record stage reads the state it leaves behind.
        self.stepper.prepare(&mut self.sys, t, &self.y)?;
        self.record()?;
        let remaining = self.duration - t;
        if remaining <= eps {
            self.done = true;
            return Ok(false);
        }
        let mut clock = self.sys.timers.is_some().then(Instant::now);
        let stage_before = self.sys.timers.map_or(0.0, |tm| tm.kinematics + tm.dynamics + tm.control);
        let h = match self.kind {
            IntegratorKind::Rk3 | IntegratorKind::Rk4 => {
                let h = self.dt.min(remaining);
                self.stepper.step_fixed(&mut self.sys, t, &mut self.y, h)?;
                self.steps += 1;
                self.t = if h == self.dt { (self.steps as f64 * self.dt).min(self.duration) } else { self.duration };
                if self.duration - self.t <= eps {
                    self.t = self.duration;
                }
                h
            }
            IntegratorKind::Bs23 => self.adaptive_step(t, remaining)?,
        };
        self.acc.weigh(h);
        if let Some(tm) = self.sys.timers {
            let total = lap(&mut clock);
            self.integrate_time += total - (tm.kinematics + tm.dynamics + tm.control - stage_before);
        }
        Ok(true)
    }

    /// One accepted `bs23` step from `t` (clipped to the next record time, control update
    /// and the end). Returns its length.
    fn adaptive_step(&mut self, t: f64, remaining: f64) -> Result<f64> {
        let next_record = self.records as f64 * self.record_interval;
        let mut limit = remaining.min(self.max_step);
        if next_record - t > 1e-12 {
            limit = limit.min(next_record - t);
        }
        if self.zoh_period.is_some() && self.next_control - t > 1e-12 {
            limit = limit.min(self.next_control - t);
        }
        let min_step = 1e-12 * self.duration.max(1.0);
        loop {
            let h = self.h.min(limit);
            let err = self
                .stepper
                .attempt(&mut self.sys, t, &self.y, h, &self.tolerance)?
                .expect("Bogacki–Shampine has an embedded pair");
            let next = next_step_size(h, err, BOGACKI_SHAMPINE_3.embedded_order);
            if err <= 1.0 {
                self.stepper.accept(&mut self.y);
                self.steps += 1;
                self.t = if h == limit && limit == remaining { self.duration } else { t + h };
                // A step clipped to an event says nothing about the error: keep the
                // larger of the trial and the proposal.
                self.h = if h < self.h { self.h.max(next) } else { next };
                return Ok(h);
            }
            self.h = next;
            if self.h < min_step {
                return Err(SimError::StepTooSmall { t, h: self.h });
            }
        }
    }

    /// The **record** stage at the current `(t, y)`: measures from the plant's state,
    /// full-rate metrics, and a series sample when one is due.
    fn record(&mut self) -> Result<()> {
        let mut clock = self.sys.timers.is_some().then(Instant::now);
        let n = self.sys.n;
        let t = self.t;
        // The controller has just evaluated at this very (t, q) — every step in continuous
        // mode, at each update under a hold — so its J and x_d are the plant's (same
        // kinematic model, same code: bitwise the same numbers); else compute them.
        let shared = self.sys.share_kinematics
            && self.sys.controller.output().t == t
            && self.sys.control_q.as_slice() == &self.y[..n];
        let (robot, ws) = self.sys.plant.parts_mut();
        // Tool point and J of the plant (its position stage is at q already).
        let j = if shared { &self.sys.controller.workspace().jacobian } else { tool_jacobian_from_state(robot, ws) };
        // A = J Jᵀ of the position rows: manipulability √det A (eq. 5.27), uᵀ A u (eq. 5.34).
        let mut a = nalgebra::Matrix3::<f64>::zeros();
        for c in 0..n {
            let col = Vec3::new(j[(0, c)], j[(1, c)], j[(2, c)]);
            a += col * col.transpose();
        }
        let manipulability = a.determinant().max(0.0).sqrt();
        let impact_index = self.u.dot(&(a * self.u));
        let x = ws.tool;
        let x_d = if shared { self.sys.controller.output().x_d } else { self.trajectory.sample(t).x };
        let e = x_d - x;
        if let Some(scene) = self.scene.as_mut() {
            scene.update(ws, t);
            for (c, p) in self.clearance.iter_mut().zip(scene.pairs()) {
                *c = p.distance;
            }
        }
        let out = self.sys.controller.output();
        let (q, qd) = self.y.split_at(n);
        self.acc.sample(&Sample {
            t,
            q,
            qd,
            tau: &self.sys.tau,
            e: [e.x, e.y, e.z],
            e_n: out.e_n_dot.as_slice(),
            manipulability,
            impact_index,
            objective: out.objective,
            clearance: &self.clearance,
        });
        let due = t >= self.records as f64 * self.record_interval - 1e-9 * self.dt;
        let last = self.duration - t <= 1e-9 * self.dt && t > self.last_record_t;
        if due || last {
            let s = &mut self.series;
            s.t.push(t);
            s.q.push(q);
            s.qd.push(qd);
            s.tau.push(&self.sys.tau);
            s.x.push(x.as_slice());
            s.x_d.push(x_d.as_slice());
            s.e.push(e.as_slice());
            s.e_n.push(out.e_n_dot.as_slice());
            s.manipulability.push(manipulability);
            s.impact_index.push(impact_index);
            s.objective.push(out.objective);
            s.clearance.push(&self.clearance);
            // World link frames L_k = B_k · frame_k: origin and unit quaternion (i, j, k, w).
            self.frame_row[..7].copy_from_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
            for (k, (fr, ft)) in self.link_frames.iter().enumerate() {
                let b = k + 1;
                let p = ws.pos[b] + ws.rot[b] * ft;
                let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(ws.rot[b] * fr));
                let c = r.coords;
                self.frame_row[7 * b..7 * b + 7].copy_from_slice(&[p.x, p.y, p.z, c.x, c.y, c.z, c.w]);
            }
            s.frames.push(&self.frame_row);
            if let Some(scene) = &self.scene {
                for (k, sph) in scene.spheres().iter().enumerate() {
                    let c = sph.position(t);
                    self.obstacle_row[3 * k..3 * k + 3].copy_from_slice(c.as_slice());
                }
                s.obstacles.push(&self.obstacle_row);
            }
            self.last_record_t = t;
            while self.records as f64 * self.record_interval <= t + 1e-9 * self.dt {
                self.records += 1;
            }
        }
        self.record_time += lap(&mut clock);
        Ok(())
    }

    /// Runs to the end, calling `progress(t / duration)` about a hundred times, and returns
    /// the result.
    pub fn run_to_end(mut self, progress: &mut dyn FnMut(f64)) -> Result<RunResult> {
        let mut next_report = 0.0;
        while self.step()? {
            let f = self.t / self.duration;
            if f >= next_report {
                progress(f);
                next_report = f + 0.01;
            }
        }
        progress(1.0);
        Ok(self.finish())
    }

    /// The result so far (the metrics cover the steps taken).
    pub fn finish(self) -> RunResult {
        let wall = self.started.elapsed().as_secs_f64();
        let mut metrics = self.acc.finish(&self.name, &self.joint_names, &self.pair_labels);
        metrics.steps = self.steps;
        metrics.evaluations = self.stepper.evaluations();
        metrics.control_evaluations = self.sys.control_evaluations;
        metrics.sim_time_s = self.t;
        metrics.wall_time_s = wall;
        metrics.real_time_factor = if wall > 0.0 { self.t / wall } else { f64::INFINITY };
        metrics.stage_times_s =
            self.sys.timers.map(|tm| StageTimes { integrate: self.integrate_time, record: self.record_time, ..tm });
        RunResult { series: self.series, metrics, info: self.info }
    }
}

/// Title and unit of the objective plot.
fn objective_label(s: &Scenario) -> (String, String) {
    use lwa4_ctrl::ObjectiveSpec as O;
    match &s.controller.objective {
        None => ("none (free self-motion)".into(), String::new()),
        Some(O::JointMotion { .. }) => ("f = 0 (joint-motion minimisation)".into(), String::new()),
        Some(O::Singularity { k }) => (format!("{k}·det(JJᵀ)"), "m⁶".into()),
        Some(O::ImpactForce { k, .. }) => (format!("{k}·uᵀJJᵀu"), "m²".into()),
        Some(O::Obstacles { .. }) => ("undefined (obstacle avoidance)".into(), String::new()),
        Some(O::JointLimits { k }) => (format!("{k}·joint-limit measure"), String::new()),
        Some(O::PotentialEnergy { k }) => (format!("{k}·(−P(q))"), "J".into()),
        Some(O::Sum { .. }) => ("weighted sum".into(), String::new()),
    }
}
