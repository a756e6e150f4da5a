//! The **record** stage: measures at the step's start, full-rate metrics, the series.
//!
//! [`Recorder::record`] runs once per step, after the first Runge–Kutta stage, at the
//! step's start `(t, q, q̇)`; it reads the plant's workspace (left at that state by the
//! first stage), the applied `τ` and the controller's last output, and writes the
//! [`MetricsAccumulator`] (every step) and the [`Series`] (every record interval, and the
//! final point):
//!
//! | measure | from |
//! |---|---|
//! | tool point `x` | the plant's position stage |
//! | manipulability `√det(J Jᵀ)` (eq. 5.27), `uᵀ J Jᵀ u` (eq. 5.34) | the controller's output when it has just evaluated at this `(t, q)` ([`ClosedLoop::evaluated_at`]; the same `J Jᵀ` of the same `J`), else `J` of the plant's state |
//! | `x_d`, `e = x_d − x` | the controller's output when it has just evaluated here, else the trajectory |
//! | clearance of every (link segment, obstacle) pair | see below |
//! | `τ`, `ė_N`, objective `f` | the controller's last evaluation (at the step's start in continuous mode, at the last update under a hold) |
//! | link frames, obstacle centres (series only) | the plant's position stage, the obstacles' motion at `t` |
//!
//! **Clearances.** The scene measured is the scenario's [`Scenario::obstacle_scene`]: the
//! controller's `clearance` scene, else the objective's obstacles. When the obstacle
//! objective's scene is that very scene (same spheres, same link radius) and the
//! controller has just evaluated at this `(t, q)`, its [`StepOutput::clearance`] holds
//! the distances the record stage needs (same positions, same code: bitwise the same), and
//! they are read from there; otherwise — between updates of a zero-order hold, or in a
//! free-motion baseline whose controller has no obstacle objective — the recorder updates
//! its own [`ObstacleScene`] from the plant's workspace. Both scenes share one set of
//! link segments (computed once per run, [`ObstacleScene::with_spheres`]), as do the
//! capsules of the [`RunInfo`].
//!
//! Everything is allocated in [`Recorder::new`]: the series for every sample it will hold,
//! the rows it copies into it, the scene.
//!
//! [`StepOutput::clearance`]: lwa4_ctrl::StepOutput::clearance
//! [`Scenario::obstacle_scene`]: crate::Scenario::obstacle_scene

use std::sync::Arc;
use std::time::Instant;

use lwa4_ctrl::{ObstacleScene, Trajectory};
use lwa4_kin::math::jjt;
use lwa4_kin::math::{Mat3, Vec3, iso_rot};
use lwa4_kin::{Robot, tool_jacobian_from_state};
use nalgebra::{Rotation3, UnitQuaternion};

use super::closed_loop::ClosedLoop;
use super::control::LoopController;
use super::lap;
use super::levels::StackRecorder;
use crate::error::Result;
use crate::metrics::{EnforcedLimitsAccumulator, EnforcedSample, Metrics, MetricsAccumulator, Sample};
use crate::record::{DrawnLimits, LinkPrimitive, LinkSegment, RunInfo, SegmentEnd};
use crate::scenario::Scenario;
use crate::series::Series;

/// Measures, metrics and the series of a run. See the [module docs](self).
pub(super) struct Recorder {
    /// Scenario name (of the metrics).
    name: String,
    /// The recorded samples.
    pub(super) series: Series,
    acc: MetricsAccumulator,
    /// The obstacles clearances are measured against, with the link segments (None: no
    /// obstacles).
    scene: Option<ObstacleScene>,
    /// True when the controller's obstacle scene is `scene` (same spheres and radius): its
    /// clearances are then read whenever it has just evaluated at the recorded `(t, q)`.
    controller_clearances: bool,
    /// The tool point's reference (None: a stack with no task on the tool point; `x_d = x`).
    trajectory: Option<Arc<dyn Trajectory>>,
    /// A task stack's levels and task frames (None: the thesis's controller).
    stack: Option<StackRecorder>,
    /// What enforcing the limits cost (None: the controller does not enforce them).
    enforced: Option<EnforcedLimitsAccumulator>,
    /// Direction `u` of `uᵀ J Jᵀ u`.
    u: Vec3,
    /// The recorder's own clearances (when not read from the controller), one per pair.
    clearance: Vec<f64>,
    /// One row of `Series::frames`, 7(n + 1).
    frame_row: Vec<f64>,
    /// Rotation and origin of every link frame `L_k` in its body frame `B_k`.
    link_frames: Vec<(Mat3, Vec3)>,
    /// One row of `Series::obstacles`, 3 per sphere.
    obstacle_row: Vec<f64>,
    record_interval: f64,
    /// `1e-9 · dt`: the tolerance of the time comparisons.
    eps: f64,
    duration: f64,
    /// Series samples so far: the next is due at `records · record_interval`.
    records: usize,
    last_record_t: f64,
    /// What the outputs read.
    pub(super) info: RunInfo,
    joint_names: Vec<String>,
    pair_labels: Vec<String>,
    /// Wall time of the record stage, s.
    pub(super) record_time: f64,
}

fn segment_end(frame: Option<usize>) -> (SegmentEnd, String) {
    match frame {
        Some(k) => (SegmentEnd::Frame(k), format!("O{k}")),
        None => (SegmentEnd::Tool, "tool".into()),
    }
}

/// A collision primitive as the outputs draw it: in the recorded frame of its body (the
/// link frame `L_k = B_k · frame_k`; the base frame for body 0).
fn link_primitive(robot: &Robot, s: &lwa4_ctrl::LinkShape) -> LinkPrimitive {
    let (rot, trans) = match s.link {
        0 => (s.rot, s.trans),
        k => {
            let f = &robot.links()[k - 1].frame;
            let fr = iso_rot(f).transpose();
            (fr * s.rot, fr * (s.trans - f.translation.vector))
        }
    };
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rot));
    LinkPrimitive {
        label: s.label(),
        frame: s.link,
        position: [trans.x, trans.y, trans.z],
        orientation: [q.i, q.j, q.k, q.w],
        shape: s.primitive,
    }
}

impl Recorder {
    /// The recorder of `scenario` for `robot` (the controller's model) and the
    /// `controller` built from it.
    pub(super) fn new(scenario: &Scenario, robot: &Robot, loop_controller: &LoopController) -> Result<Recorder> {
        let n = robot.dof();
        let scene_spec = scenario.obstacle_scene();
        let thesis = loop_controller.thesis();
        let ctrl_scene = thesis.and_then(|c| c.clearance_scene());
        // One set of link segments per run: the controller's when it has a scene.
        let scene = match (&scene_spec, ctrl_scene) {
            (Some(s), Some(c)) => Some(c.with_spheres(s.build_spheres()?, s.link_radius)?),
            (Some(s), None) => Some(ObstacleScene::new(robot, s.build_spheres()?, s.link_radius)?),
            (None, _) => None,
        };
        let controller_clearances = match (&scene, ctrl_scene, thesis) {
            (Some(s), Some(c), Some(controller)) => {
                s.spheres() == c.spheres()
                    && s.link_radius() == c.link_radius()
                    && controller.output().clearance.len() == s.pairs().len()
            }
            _ => false,
        };
        let (segs, prims): (Arc<[lwa4_ctrl::LinkSegment]>, Arc<[lwa4_ctrl::LinkShape]>) = match &scene {
            Some(s) => (s.shared_segments().clone(), s.shared_shapes().clone()),
            None => {
                (lwa4_ctrl::obstacle::capsule_segments(robot)?.into(), lwa4_ctrl::obstacle::link_shapes(robot).into())
            }
        };
        let link_radius = scene_spec.as_ref().map_or(0.0, |s| s.link_radius);
        let segments: Vec<LinkSegment> = segs
            .iter()
            .map(|s| {
                let (from, a) = segment_end(Some(s.from_frame));
                let (to, b) = segment_end(s.to_frame);
                LinkSegment { label: format!("{a}-{b}"), from, to, radius: link_radius }
            })
            .collect();
        let shapes: Vec<LinkPrimitive> = prims.iter().map(|s| link_primitive(robot, s)).collect();
        let element_labels: Vec<&str> =
            segments.iter().map(|s| s.label.as_str()).chain(shapes.iter().map(|s| s.label.as_str())).collect();
        let spheres = scene.as_ref().map_or(0, |s| s.spheres().len());
        let obstacle_names: Vec<String> = (1..=spheres).map(|j| format!("obstacle{j}")).collect();
        let pair_labels: Vec<String> = scene
            .as_ref()
            .map(|s| {
                s.pairs()
                    .iter()
                    .map(|p| format!("{}/{}", element_labels[p.segment], obstacle_names[p.sphere]))
                    .collect()
            })
            .unwrap_or_default();

        // The limits violations are counted against: the robot's, with the scenario's
        // overrides (`controller.limits`) — the limits an enforcing controller keeps.
        let limits = match &scenario.controller.limits {
            Some(l) => l.joint_limits(robot)?,
            None => robot.limits(),
        };
        let sim = &scenario.sim;
        let capacity = (sim.duration / sim.record_interval + 1e-9).floor() as usize + 2;
        // Fallible: a run of 10⁷ samples asks ~10 GB, which a smaller machine or a memory
        // limit refuses with an error, not an abort.
        let mut series = Series::try_with_capacity(n, spheres, pair_labels.clone(), capacity)?;
        series.obstacle_radii =
            scene.as_ref().map_or_else(Vec::new, |s| s.spheres().iter().map(|s| s.radius()).collect());
        let stack = match loop_controller.stack() {
            Some(c) => Some(StackRecorder::new(robot, c, &mut series, capacity)?),
            None => None,
        };
        let enforced = loop_controller.enforces_limits().then(|| EnforcedLimitsAccumulator::new(n));
        if enforced.is_some() {
            for v in [&mut series.task_scale, &mut series.subtask_scale] {
                v.try_reserve_exact(capacity).map_err(|_| crate::error::SimError::OutOfMemory {
                    what: format!("the limits scales of {capacity} samples"),
                    bytes: 16 * capacity as u128,
                })?;
            }
        }
        let joint_names = robot.joint_names();
        let u = match thesis {
            Some(c) => c.config().compatibility_direction,
            None => scenario.controller.compatibility_direction,
        };
        let (objective_label, objective_unit) = objective_label(scenario);
        let info = RunInfo {
            name: scenario.name.clone(),
            title: if scenario.description.is_empty() { scenario.name.clone() } else { scenario.description.clone() },
            joint_names: joint_names.clone(),
            dt_record: sim.record_interval,
            segments,
            shapes,
            desired_path: Vec::new(),
            obstacle_names,
            objective_label,
            objective_unit,
            impact_direction: Some([u.x, u.y, u.z]),
            enforced_limits: enforced.as_ref().map(|_| DrawnLimits::of(&limits)),
        };
        Ok(Recorder {
            name: scenario.name.clone(),
            series,
            acc: MetricsAccumulator::new(limits, pair_labels.len()),
            scene,
            controller_clearances,
            trajectory: loop_controller.tool_reference(),
            stack,
            enforced,
            u,
            clearance: vec![0.0; pair_labels.len()],
            frame_row: vec![0.0; 7 * (n + 1)],
            link_frames: robot.links().iter().map(|l| (iso_rot(&l.frame), l.frame.translation.vector)).collect(),
            obstacle_row: vec![0.0; 3 * spheres],
            record_interval: sim.record_interval,
            eps: 1e-9 * sim.dt,
            duration: sim.duration,
            records: 0,
            last_record_t: f64::NEG_INFINITY,
            info,
            joint_names,
            pair_labels,
            record_time: 0.0,
        })
    }

    /// Time of the next series sample, s.
    pub(super) fn next_record_time(&self) -> f64 {
        self.records as f64 * self.record_interval
    }

    /// Gives the last sample its time weight: the length `h` of the step that followed it.
    pub(super) fn weigh(&mut self, h: f64) {
        self.acc.weigh(h);
        if let Some(s) = self.stack.as_mut() {
            s.weigh(h);
        }
        if let Some(e) = self.enforced.as_mut() {
            e.weigh(h);
        }
    }

    /// The **record** stage at `(t, y)`, the state the first stage left in `sys`'s plant:
    /// measures, full-rate metrics, and a series sample when one is due.
    pub(super) fn record(&mut self, t: f64, y: &[f64], sys: &mut ClosedLoop) -> Result<()> {
        let mut clock = sys.timers.is_some().then(Instant::now);
        let n = sys.n;
        let (q, qd) = y.split_at(n);
        // The controller has just evaluated at this very (t, q) — every step in continuous
        // mode, at each update under a hold — so its J, x_d and clearances are the plant's
        // (same kinematic model, same code: bitwise the same numbers); else compute them.
        let shared = sys.evaluated_at(t, q);
        let ctrl = &sys.controller;
        // The thesis's controller's output when it has just evaluated here (a stack's
        // output has no J Jᵀ of the tool point, x_d or clearances: computed below).
        let out = if shared { ctrl.thesis().map(|c| c.output()) } else { None };
        let (robot, ws) = sys.plant.parts_mut();
        // A = J Jᵀ of the position rows: manipulability √det A (eq. 5.27), uᵀ A u (eq. 5.34)
        // — the controller's diagnostics of the same A, or from J of the plant (its position
        // stage is at q already).
        let (manipulability, impact_index) = match out {
            Some(out) => (out.manipulability, out.compatibility),
            None => {
                let a = jjt(tool_jacobian_from_state(robot, ws));
                (a.determinant().max(0.0).sqrt(), self.u.dot(&(a * self.u)))
            }
        };
        let x = ws.tool;
        let x_d = match (out, &self.trajectory) {
            (Some(out), _) => out.x_d,
            (None, Some(tr)) => tr.sample(t).x,
            (None, None) => x,
        };
        let e = x_d - x;
        // ė_N and f of the controller's last evaluation.
        let (e_n, objective) = match (ctrl.thesis(), ctrl.stack()) {
            (Some(c), _) => (c.output().e_n_dot.as_slice(), c.output().objective),
            (None, Some(c)) => (c.output().e_n_dot.as_slice(), c.output().objective),
            (None, None) => (&[][..], f64::NAN),
        };
        // Clearances: the controller's, just computed at this (t, q), or our own scene's.
        let clearance: &[f64] = match (self.scene.as_mut(), out) {
            (Some(_), Some(out)) if self.controller_clearances => &out.clearance,
            (Some(scene), _) => {
                scene.update(ws, t);
                for (c, p) in self.clearance.iter_mut().zip(scene.pairs()) {
                    *c = p.distance;
                }
                &self.clearance
            }
            (None, _) => &self.clearance,
        };
        self.acc.sample(&Sample {
            t,
            q,
            qd,
            tau: &sys.tau,
            e: [e.x, e.y, e.z],
            e_n,
            manipulability,
            impact_index,
            objective,
            clearance,
        });
        let stack = ctrl.stack();
        if let (Some(rec), Some(c)) = (self.stack.as_mut(), stack) {
            rec.sample(t, c.output());
        }
        // The limits' enforcement at the controller's last evaluation.
        let limits = self.enforced.is_some().then(|| ctrl.limits_output());
        if let (Some(acc), Some((report, qdd, bounds))) = (self.enforced.as_mut(), limits) {
            acc.sample(&EnforcedSample {
                task_scale: report.task_scale,
                subtask_scale: report.subtask_scale,
                feasible: report.feasible,
                qdd,
                lower: bounds.lower.as_slice(),
                upper: bounds.upper.as_slice(),
            });
        }
        let due = t >= self.records as f64 * self.record_interval - self.eps;
        let last = self.duration - t <= self.eps && t > self.last_record_t;
        if due || last {
            let s = &mut self.series;
            s.t.push(t);
            s.q.push(q);
            s.qd.push(qd);
            s.tau.push(&sys.tau);
            s.x.push(x.as_slice());
            s.x_d.push(x_d.as_slice());
            s.e.push(e.as_slice());
            s.e_n.push(e_n);
            s.manipulability.push(manipulability);
            s.impact_index.push(impact_index);
            s.objective.push(objective);
            if let Some((report, ..)) = limits {
                s.task_scale.push(report.task_scale);
                s.subtask_scale.push(report.subtask_scale);
            }
            if let (Some(rec), Some(c)) = (&self.stack, stack) {
                rec.push(t, c, ws, s);
            }
            s.clearance.push(clearance);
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
            while self.records as f64 * self.record_interval <= t + self.eps {
                self.records += 1;
            }
        }
        self.record_time += lap(&mut clock);
        Ok(())
    }

    /// The metrics of the samples so far (the caller adds the counts and times), the
    /// series and the run info.
    pub(super) fn finish(self) -> (Metrics, Series, RunInfo) {
        let mut metrics = self.acc.finish(&self.name, &self.joint_names, &self.pair_labels);
        if let Some(s) = &self.stack {
            metrics.levels = s.finish();
        }
        metrics.enforced_limits = self.enforced.as_ref().map(EnforcedLimitsAccumulator::finish);
        (metrics, self.series, self.info)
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
