//! Metrics of a run (docs/design.md §6), written as `metrics.json`.
//!
//! The run loop feeds a [`MetricsAccumulator`] at **every integration step** (the state at
//! the step's start, after the first stage: the same point the recorder samples), not
//! only at the recorded samples, so maxima and minima are those of the simulation itself.
//! Means and RMS values are time averages: each sample is weighted by the step that
//! follows it (equal weights with a fixed step; the final point at `t = duration` counts
//! for extrema only).
//!
//! Joint-limit violations are counted against the robot's limits (for the built-in arm,
//! the real LWA4D's, docs/design.md §3); the thesis's simulations ignore limits, so these are
//! reported, never enforced.

use lwa4_kin::JointLimits;
use serde::{Deserialize, Serialize};

/// Per-axis values and one overall value, m.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AxisStats {
    /// x axis.
    pub x: f64,
    /// y axis.
    pub y: f64,
    /// z axis.
    pub z: f64,
    /// Of the error vector's norm `‖e‖`.
    pub norm: f64,
}

impl AxisStats {
    /// The largest of the three axes.
    pub fn max_axis(&self) -> f64 {
        self.x.max(self.y).max(self.z)
    }
}

/// A maximum overall and per joint.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointMax {
    /// Over all joints: for speeds the maximum of `‖q̇‖`, for torques of `max_i |τ_i|`.
    pub overall: f64,
    /// Per joint, `max |·|`.
    pub per_joint: Vec<f64>,
}

/// Violations of one kind of joint limit.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
// Deliberate repetition: documented data fields; alike other structs in shape only, no shared logic.
pub struct LimitReport {
    /// Steps at which any joint exceeded the limit.
    pub steps: usize,
    /// Simulated time spent beyond the limit (any joint), s.
    pub duration_s: f64,
    /// First time any joint exceeded it, s (None: never).
    pub first_time_s: Option<f64>,
    /// Worst excess beyond the limit per joint (0: never exceeded), rad, rad/s or N·m.
    pub worst_excess: Vec<f64>,
    /// Names of the joints that exceeded it.
    pub joints: Vec<String>,
}

/// Position, velocity and effort limit violations.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LimitViolations {
    /// `q` outside `[lower, upper]`.
    pub position: LimitReport,
    /// `|q̇|` above the velocity limit.
    pub velocity: LimitReport,
    /// `|τ|` above the effort limit.
    pub effort: LimitReport,
}

/// Minimum clearance of one link/obstacle pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairClearance {
    /// `"<segment>/<obstacle>"`, as `Series::clearance_labels`.
    pub pair: String,
    /// Smallest signed distance over the run, m (negative: they intersected).
    pub min_m: f64,
    /// When, s.
    pub time_s: f64,
}

/// Wall time of the named stages of every step, s (with `sim.stage_timers`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StageTimes {
    /// Plant forward kinematics.
    pub kinematics: f64,
    /// Plant forward dynamics (RNEA, CRBA, Cholesky).
    pub dynamics: f64,
    /// Controller steps.
    pub control: f64,
    /// Runge–Kutta arithmetic (the step minus the three stages above).
    pub integrate: f64,
    /// Measures, metrics and recording.
    pub record: f64,
}

/// Everything `metrics.json` holds. See the [module docs](self).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
// Deliberate repetition: documented data fields; alike other structs in shape only, no shared logic.
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// `max |e_i|` per axis and `max ‖e‖`, m.
    pub max_abs_error_m: AxisStats,
    /// RMS of `e_i` per axis and of `‖e‖`, m.
    pub rms_error_m: AxisStats,
    /// `max ‖q̇‖` and `max |q̇_i|` per joint, rad/s.
    pub max_joint_speed: JointMax,
    /// `max |τ_i|` per joint and over all joints, N·m.
    pub max_abs_torque: JointMax,
    /// Smallest manipulability `√det(J Jᵀ)` (eq. 5.27).
    pub manipulability_min: f64,
    /// When it occurred, s.
    pub manipulability_min_time_s: f64,
    /// Time-averaged manipulability.
    pub manipulability_mean: f64,
    /// Time-averaged task-compatibility index `uᵀ J Jᵀ u` (eq. 5.34), m².
    pub impact_index_mean: f64,
    /// Smallest `uᵀ J Jᵀ u`, m².
    pub impact_index_min: f64,
    /// Largest `uᵀ J Jᵀ u`, m².
    pub impact_index_max: f64,
    /// Time-averaged objective `f(q, t)` (None where the objective defines no value).
    pub objective_mean: Option<f64>,
    /// Largest subtask error `‖ė_N‖` (eq. 5.13), rad/s.
    pub subtask_error_max: f64,
    /// Time-averaged `‖ė_N‖`, rad/s.
    pub subtask_error_mean: f64,
    /// Null-space drift `‖q(T) − q(0)‖` from the first to the last sample, rad (m for a
    /// prismatic joint). On a closed tool path (the reference trajectory ends where it
    /// starts, docs/design.md §5) the tool comes back, so whatever is left is self-motion
    /// the controller did not undo: zero for a cyclic (repeatable) resolution.
    #[serde(default)]
    pub joint_drift: f64,
    /// Smallest link–obstacle clearance, m (None without obstacles; negative: collision).
    pub min_clearance_m: Option<f64>,
    /// When, s.
    pub min_clearance_time_s: Option<f64>,
    /// Per pair.
    pub clearance: Vec<PairClearance>,
    /// Joint-limit violations against the robot's limits.
    pub limit_violations: LimitViolations,
    /// Integration steps taken.
    pub steps: usize,
    /// Evaluations of the closed-loop right-hand side.
    pub evaluations: u64,
    /// Controller evaluations.
    pub control_evaluations: u64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall-clock time of the run (set-up excluded), s.
    pub wall_time_s: f64,
    /// `sim_time_s / wall_time_s`.
    pub real_time_factor: f64,
    /// Stage wall times, when `sim.stage_timers` is on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage_times_s: Option<StageTimes>,
    /// A task stack's levels, highest priority first (absent for the thesis's controller).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub levels: Vec<LevelMetrics>,
    /// What enforcing the limits cost (absent unless the controller enforces them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub enforced_limits: Option<EnforcedLimitsMetrics>,
}

/// What saturation in the null space did over a run with enforced limits (every step; the
/// controller's last evaluation, as for `ė_N`): how far the task and the subtask were
/// scaled, how long, and how long each joint's command sat at a bound of its box.
///
/// A task scale `s < 1` slows the task along its path: the commanded task acceleration
/// is `s·a` (`lwa4_ctrl::limits::sns`), so the tool falls behind the reference and the
/// tracking error grows while it lasts; `task_scaled_time_s` says for how long.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EnforcedLimitsMetrics {
    /// Smallest task scale `s ∈ [0, 1]`.
    pub task_scale_min: f64,
    /// Time-averaged `s`.
    pub task_scale_mean: f64,
    /// Simulated time with `s < 1`, s.
    pub task_scaled_time_s: f64,
    /// Smallest subtask scale `s_N ∈ [0, 1]`.
    pub subtask_scale_min: f64,
    /// Time-averaged `s_N`.
    pub subtask_scale_mean: f64,
    /// Simulated time with `s_N < 1`, s.
    pub subtask_scaled_time_s: f64,
    /// Steps at which no command kept even a scaled task inside the box (the controller
    /// then commands the box's nearest point).
    pub infeasible_steps: usize,
    /// Per joint: simulated time its commanded `q̈_i` sat at a bound of its box, s.
    pub at_bound_time_s: Vec<f64>,
}

/// One step of the controller's limit enforcement, as [`EnforcedLimitsAccumulator`] reads it.
#[derive(Debug, Clone, Copy)]
pub struct EnforcedSample<'a> {
    /// Task scale `s`.
    pub task_scale: f64,
    /// Subtask scale `s_N`.
    pub subtask_scale: f64,
    /// False when no feasible scale existed.
    pub feasible: bool,
    /// The commanded `q̈`.
    pub qdd: &'a [f64],
    /// The box's lower bounds.
    pub lower: &'a [f64],
    /// The box's upper bounds.
    pub upper: &'a [f64],
}

/// Running statistics of [`EnforcedLimitsMetrics`] (allocation-free per sample).
#[derive(Debug, Clone)]
pub struct EnforcedLimitsAccumulator {
    m: EnforcedLimitsMetrics,
    sum_s: f64,
    sum_sn: f64,
    weight: f64,
    // The last sample, waiting for its weight: s, s_N and which joints sat at a bound.
    last: (f64, f64),
    at_bound: Vec<bool>,
}

impl EnforcedLimitsAccumulator {
    /// For `n` joints.
    pub fn new(n: usize) -> EnforcedLimitsAccumulator {
        EnforcedLimitsAccumulator {
            m: EnforcedLimitsMetrics {
                task_scale_min: 1.0,
                subtask_scale_min: 1.0,
                at_bound_time_s: vec![0.0; n],
                ..EnforcedLimitsMetrics::default()
            },
            sum_s: 0.0,
            sum_sn: 0.0,
            weight: 0.0,
            last: (1.0, 1.0),
            at_bound: vec![false; n],
        }
    }

    /// Adds one step's enforcement. A joint is at a bound when its command equals the
    /// bound to 1e-12 relative (saturated joints are set to the bound itself).
    pub fn sample(&mut self, s: &EnforcedSample<'_>) {
        self.m.task_scale_min = self.m.task_scale_min.min(s.task_scale);
        self.m.subtask_scale_min = self.m.subtask_scale_min.min(s.subtask_scale);
        if !s.feasible {
            self.m.infeasible_steps += 1;
        }
        self.last = (s.task_scale, s.subtask_scale);
        let near = |a: f64, b: f64| b.is_finite() && (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        for (k, at) in self.at_bound.iter_mut().enumerate() {
            *at = near(s.qdd[k], s.lower[k]) || near(s.qdd[k], s.upper[k]);
        }
    }

    /// Gives the last sample its weight, the step `h` that follows it.
    pub fn weigh(&mut self, h: f64) {
        let (s, sn) = self.last;
        self.sum_s += h * s;
        self.sum_sn += h * sn;
        self.weight += h;
        if s < 1.0 {
            self.m.task_scaled_time_s += h;
        }
        if sn < 1.0 {
            self.m.subtask_scaled_time_s += h;
        }
        for (t, &at) in self.m.at_bound_time_s.iter_mut().zip(&self.at_bound) {
            if at {
                *t += h;
            }
        }
    }

    /// The statistics so far.
    pub fn finish(&self) -> EnforcedLimitsMetrics {
        let w = if self.weight > 0.0 { self.weight } else { f64::NAN };
        EnforcedLimitsMetrics { task_scale_mean: self.sum_s / w, subtask_scale_mean: self.sum_sn / w, ..self.m.clone() }
    }
}

/// Error statistics of one part of a level ([`crate::series::ErrorPart`]), over every step.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PartMetrics {
    /// As the part's label.
    pub label: String,
    /// `"m"` or `"rad"`.
    pub unit: String,
    /// `max ‖e_part‖`.
    pub max_error: f64,
    /// Time-averaged RMS of `‖e_part‖`.
    pub rms_error: f64,
    /// `‖e_part‖` at the last step.
    pub final_error: f64,
}

/// One level of a task stack over the run (every step): its error per part, the rank and
/// smallest singular value of its projected Jacobian, and the largest `‖J_k q̈ − a_k‖`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LevelMetrics {
    /// `"1: pose tool"`, …
    pub label: String,
    /// Rows.
    pub dim: usize,
    /// Per part.
    pub parts: Vec<PartMetrics>,
    /// Smallest numerical rank of `J̃_k`.
    pub rank_min: usize,
    /// Largest.
    pub rank_max: usize,
    /// Smallest `σ_min(J̃_k)`.
    pub sigma_min_min: f64,
    /// When, s.
    pub sigma_min_min_time_s: f64,
    /// Largest `‖J_k q̈ − a_k‖` (achieved vs commanded).
    pub residual_max: f64,
    /// Time-averaged `‖J_k q̈ − a_k‖`.
    pub residual_mean: f64,
    /// How far saturation in the null space scaled the level's commanded acceleration
    /// (`J_k q̈ = s_k a_k`, `lwa4_ctrl::limits::stack_sns`); absent unless the stack
    /// enforces limits. Level 1's is `EnforcedLimitsMetrics`' task scale.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<ScaleMetrics>,
}

/// A scale `s ∈ [0, 1]` over a run (every step): its minimum, time average and the
/// simulated time it was below 1.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ScaleMetrics {
    /// Smallest `s`.
    pub min: f64,
    /// Time-averaged `s`.
    pub mean: f64,
    /// Simulated time with `s < 1`, s.
    pub scaled_time_s: f64,
}

/// Running statistics of a stack's levels (allocation-free per sample).
#[derive(Debug, Clone)]
pub struct LevelAccumulator {
    levels: Vec<LevelAcc>,
    total_weight: f64,
}

#[derive(Debug, Clone)]
struct LevelAcc {
    label: String,
    dim: usize,
    /// (label, unit, start, len) of each part.
    parts: Vec<(String, String, usize, usize)>,
    max: Vec<f64>,
    sum2: Vec<f64>,
    last: Vec<f64>,
    rank_min: usize,
    rank_max: usize,
    sigma_min: f64,
    sigma_t: f64,
    res_max: f64,
    res_sum: f64,
    res_last: f64,
    /// The level's scale `s_k` (None: limits not enforced): min, `∫ s dt`, last, time < 1.
    scale: Option<[f64; 4]>,
}

impl LevelAccumulator {
    /// For levels `(label, parts, rows)`.
    pub fn new(levels: &[crate::series::LevelSeries]) -> LevelAccumulator {
        LevelAccumulator {
            levels: levels
                .iter()
                .map(|l| {
                    let k = l.parts.len();
                    LevelAcc {
                        label: l.label.clone(),
                        dim: l.e.width,
                        parts: l.parts.iter().map(|p| (p.label.clone(), p.unit.clone(), p.start, p.len)).collect(),
                        max: vec![0.0; k],
                        sum2: vec![0.0; k],
                        last: vec![0.0; k],
                        rank_min: usize::MAX,
                        rank_max: 0,
                        sigma_min: f64::INFINITY,
                        sigma_t: 0.0,
                        res_max: 0.0,
                        res_sum: 0.0,
                        res_last: 0.0,
                        scale: None,
                    }
                })
                .collect(),
            total_weight: 0.0,
        }
    }

    /// Tracks every level's scale `s_k` from now on ([`LevelAccumulator::sample_scale`],
    /// [`LevelMetrics::scale`]): a stack that enforces limits.
    pub fn track_scales(&mut self) {
        for l in &mut self.levels {
            l.scale = Some([1.0, 0.0, 1.0, 0.0]);
        }
    }

    /// Adds level `k`'s scale `s_k` at this sample (ignored unless
    /// [`LevelAccumulator::track_scales`] was called).
    pub fn sample_scale(&mut self, k: usize, s: f64) {
        if let Some(sc) = self.levels[k].scale.as_mut() {
            sc[0] = sc[0].min(s);
            sc[2] = s;
        }
    }

    /// Adds level `k`'s sample at `t`: error rows `e`, rank, `σ_min`, residual.
    pub fn sample(&mut self, k: usize, t: f64, e: &[f64], rank: usize, sigma_min: f64, residual: f64) {
        let l = &mut self.levels[k];
        for (i, &(_, _, start, len)) in l.parts.iter().enumerate() {
            let n2: f64 = e[start..start + len].iter().map(|x| x * x).sum();
            let n = n2.sqrt();
            l.max[i] = l.max[i].max(n);
            l.last[i] = n;
        }
        l.rank_min = l.rank_min.min(rank);
        l.rank_max = l.rank_max.max(rank);
        if sigma_min < l.sigma_min {
            l.sigma_min = sigma_min;
            l.sigma_t = t;
        }
        l.res_max = l.res_max.max(residual);
        l.res_last = residual;
    }

    /// Gives the last samples their weight, the step `h` that follows them.
    pub fn weigh(&mut self, h: f64) {
        for l in &mut self.levels {
            for (s, x) in l.sum2.iter_mut().zip(&l.last) {
                *s += h * x * x;
            }
            l.res_sum += h * l.res_last;
            if let Some(sc) = l.scale.as_mut() {
                sc[1] += h * sc[2];
                if sc[2] < 1.0 {
                    sc[3] += h;
                }
            }
        }
        self.total_weight += h;
    }

    /// The statistics so far.
    pub fn finish(&self) -> Vec<LevelMetrics> {
        let w = if self.total_weight > 0.0 { self.total_weight } else { f64::NAN };
        self.levels
            .iter()
            .map(|l| LevelMetrics {
                label: l.label.clone(),
                dim: l.dim,
                parts: l
                    .parts
                    .iter()
                    .enumerate()
                    .map(|(i, (label, unit, _, _))| PartMetrics {
                        label: label.clone(),
                        unit: unit.clone(),
                        max_error: l.max[i],
                        rms_error: (l.sum2[i] / w).sqrt(),
                        final_error: l.last[i],
                    })
                    .collect(),
                rank_min: if l.rank_min == usize::MAX { 0 } else { l.rank_min },
                rank_max: l.rank_max,
                sigma_min_min: l.sigma_min,
                sigma_min_min_time_s: l.sigma_t,
                residual_max: l.res_max,
                residual_mean: l.res_sum / w,
                scale: l.scale.map(|[min, sum, _, time]| ScaleMetrics { min, mean: sum / w, scaled_time_s: time }),
            })
            .collect()
    }
}

/// One full-rate sample, as the run loop hands it over.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Time, s.
    pub t: f64,
    /// Joint positions.
    pub q: &'a [f64],
    /// Joint velocities.
    pub qd: &'a [f64],
    /// Applied torques.
    pub tau: &'a [f64],
    /// Tracking error `e = x_d − x`.
    pub e: [f64; 3],
    /// Subtask error `ė_N`.
    pub e_n: &'a [f64],
    /// Manipulability.
    pub manipulability: f64,
    /// `uᵀ J Jᵀ u`.
    pub impact_index: f64,
    /// Objective value (NaN: undefined).
    pub objective: f64,
    /// Clearance of every pair.
    pub clearance: &'a [f64],
}

#[derive(Debug, Clone, Default)]
struct LimitAcc {
    steps: usize,
    duration: f64,
    first: Option<f64>,
    worst: Vec<f64>,
    pending: bool,
}

impl LimitAcc {
    fn new(n: usize) -> Self {
        LimitAcc { worst: vec![0.0; n], ..Default::default() }
    }

    #[inline]
    fn update(&mut self, t: f64, excess: impl Iterator<Item = f64>) {
        let mut any = false;
        for (w, x) in self.worst.iter_mut().zip(excess) {
            if x > 0.0 {
                any = true;
                if x > *w {
                    *w = x;
                }
            }
        }
        if any {
            self.steps += 1;
            self.first.get_or_insert(t);
        }
        self.pending = any;
    }

    fn report(&self, names: &[String]) -> LimitReport {
        LimitReport {
            steps: self.steps,
            duration_s: self.duration,
            first_time_s: self.first,
            worst_excess: self.worst.clone(),
            joints: self.worst.iter().zip(names).filter(|(w, _)| **w > 0.0).map(|(_, n)| n.clone()).collect(),
        }
    }
}

/// Running extrema and time integrals of a run; allocation-free per sample.
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    limits: Vec<JointLimits>,
    max_e: [f64; 3],
    max_e_norm: f64,
    sum_e2: [f64; 3],
    sum_e_norm2: f64,
    max_qd_norm: f64,
    max_qd: Vec<f64>,
    max_tau: Vec<f64>,
    manip_min: f64,
    manip_min_t: f64,
    sum_manip: f64,
    sum_impact: f64,
    impact_min: f64,
    impact_max: f64,
    sum_objective: f64,
    objective_defined: bool,
    en_max: f64,
    sum_en: f64,
    clear_min: Vec<f64>,
    clear_t: Vec<f64>,
    total_weight: f64,
    pos: LimitAcc,
    vel: LimitAcc,
    eff: LimitAcc,
    // The last sample's values that enter time averages, waiting for their weight.
    pending: [f64; 8],
    samples: usize,
    // The first and the latest q (the null-space drift).
    q_first: Vec<f64>,
    q_last: Vec<f64>,
}

impl MetricsAccumulator {
    /// An accumulator for a robot with these joint limits and `pairs` clearance pairs.
    pub fn new(limits: Vec<JointLimits>, pairs: usize) -> MetricsAccumulator {
        let n = limits.len();
        MetricsAccumulator {
            limits,
            max_e: [0.0; 3],
            max_e_norm: 0.0,
            sum_e2: [0.0; 3],
            sum_e_norm2: 0.0,
            max_qd_norm: 0.0,
            max_qd: vec![0.0; n],
            max_tau: vec![0.0; n],
            manip_min: f64::INFINITY,
            manip_min_t: 0.0,
            sum_manip: 0.0,
            sum_impact: 0.0,
            impact_min: f64::INFINITY,
            impact_max: f64::NEG_INFINITY,
            sum_objective: 0.0,
            objective_defined: true,
            en_max: 0.0,
            sum_en: 0.0,
            clear_min: vec![f64::INFINITY; pairs],
            clear_t: vec![0.0; pairs],
            total_weight: 0.0,
            pos: LimitAcc::new(n),
            vel: LimitAcc::new(n),
            eff: LimitAcc::new(n),
            pending: [0.0; 8],
            samples: 0,
            q_first: vec![0.0; n],
            q_last: vec![0.0; n],
        }
    }

    /// Adds one full-rate sample (extrema now; time averages when [`Self::weigh`] gives
    /// the step that follows it).
    pub fn sample(&mut self, s: &Sample<'_>) {
        self.samples += 1;
        for (k, (l, &q)) in self.q_last.iter_mut().zip(s.q).enumerate() {
            *l = q;
            if self.samples == 1 {
                self.q_first[k] = q;
            }
        }
        let mut en2 = 0.0;
        for &x in s.e_n {
            en2 += x * x;
        }
        let en = en2.sqrt();
        let e_norm2 = s.e[0] * s.e[0] + s.e[1] * s.e[1] + s.e[2] * s.e[2];
        for i in 0..3 {
            self.max_e[i] = self.max_e[i].max(s.e[i].abs());
        }
        self.max_e_norm = self.max_e_norm.max(e_norm2.sqrt());
        let mut qd2 = 0.0;
        for (m, &v) in self.max_qd.iter_mut().zip(s.qd) {
            qd2 += v * v;
            *m = m.max(v.abs());
        }
        self.max_qd_norm = self.max_qd_norm.max(qd2.sqrt());
        for (m, &v) in self.max_tau.iter_mut().zip(s.tau) {
            *m = m.max(v.abs());
        }
        if s.manipulability < self.manip_min {
            self.manip_min = s.manipulability;
            self.manip_min_t = s.t;
        }
        self.impact_min = self.impact_min.min(s.impact_index);
        self.impact_max = self.impact_max.max(s.impact_index);
        if s.objective.is_nan() {
            self.objective_defined = false;
        }
        self.en_max = self.en_max.max(en);
        for ((m, tm), &c) in self.clear_min.iter_mut().zip(self.clear_t.iter_mut()).zip(s.clearance) {
            if c < *m {
                *m = c;
                *tm = s.t;
            }
        }
        let lim = &self.limits;
        self.pos.update(s.t, lim.iter().zip(s.q).map(|(l, &q)| (q - l.upper).max(l.lower - q)));
        self.vel.update(s.t, lim.iter().zip(s.qd).map(|(l, &v)| v.abs() - l.velocity));
        self.eff.update(s.t, lim.iter().zip(s.tau).map(|(l, &v)| v.abs() - l.effort));
        self.pending = [
            s.e[0] * s.e[0],
            s.e[1] * s.e[1],
            s.e[2] * s.e[2],
            e_norm2,
            s.manipulability,
            s.impact_index,
            s.objective,
            en,
        ];
    }

    /// Gives the last sample its weight: the step `h` that follows it.
    pub fn weigh(&mut self, h: f64) {
        let p = &self.pending;
        for (acc, v) in self.sum_e2.iter_mut().zip(p) {
            *acc += h * v;
        }
        self.sum_e_norm2 += h * p[3];
        self.sum_manip += h * p[4];
        self.sum_impact += h * p[5];
        self.sum_objective += h * p[6];
        self.sum_en += h * p[7];
        self.total_weight += h;
        for l in [&mut self.pos, &mut self.vel, &mut self.eff] {
            if l.pending {
                l.duration += h;
            }
        }
    }

    /// The metrics so far. `joint_names` and `pair_labels` label the per-joint and
    /// per-pair entries.
    pub fn finish(&self, scenario: &str, joint_names: &[String], pair_labels: &[String]) -> Metrics {
        let w = if self.total_weight > 0.0 { self.total_weight } else { f64::NAN };
        let rms = |s: f64| (s / w).sqrt();
        let min_clear =
            self.clear_min.iter().zip(&self.clear_t).fold(None, |acc: Option<(f64, f64)>, (&m, &t)| match acc {
                Some((a, _)) if a <= m => acc,
                _ => Some((m, t)),
            });
        Metrics {
            scenario: scenario.to_string(),
            max_abs_error_m: AxisStats { x: self.max_e[0], y: self.max_e[1], z: self.max_e[2], norm: self.max_e_norm },
            rms_error_m: AxisStats {
                x: rms(self.sum_e2[0]),
                y: rms(self.sum_e2[1]),
                z: rms(self.sum_e2[2]),
                norm: rms(self.sum_e_norm2),
            },
            max_joint_speed: JointMax { overall: self.max_qd_norm, per_joint: self.max_qd.clone() },
            max_abs_torque: JointMax {
                overall: self.max_tau.iter().copied().fold(0.0, f64::max),
                per_joint: self.max_tau.clone(),
            },
            manipulability_min: self.manip_min,
            manipulability_min_time_s: self.manip_min_t,
            manipulability_mean: self.sum_manip / w,
            impact_index_mean: self.sum_impact / w,
            impact_index_min: self.impact_min,
            impact_index_max: self.impact_max,
            objective_mean: (self.objective_defined && self.samples > 0).then(|| self.sum_objective / w),
            subtask_error_max: self.en_max,
            subtask_error_mean: self.sum_en / w,
            joint_drift: self.q_last.iter().zip(&self.q_first).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt(),
            min_clearance_m: min_clear.map(|(m, _)| m),
            min_clearance_time_s: min_clear.map(|(_, t)| t),
            clearance: self
                .clear_min
                .iter()
                .zip(&self.clear_t)
                .zip(pair_labels)
                .map(|((&m, &t), l)| PairClearance { pair: l.clone(), min_m: m, time_s: t })
                .collect(),
            limit_violations: LimitViolations {
                position: self.pos.report(joint_names),
                velocity: self.vel.report(joint_names),
                effort: self.eff.report(joint_names),
            },
            ..Metrics::default()
        }
    }
}

impl Metrics {
    /// A plain-text summary table (what `lwa4 run` and the examples print).
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let mm = |v: f64| v * 1e3;
        let e = &self.max_abs_error_m;
        let r = &self.rms_error_m;
        let _ = writeln!(s, "{}", self.scenario);
        let _ = writeln!(
            s,
            "  tracking error, max |e| (mm)     x {:.4}  y {:.4}  z {:.4}  ‖e‖ {:.4}",
            mm(e.x),
            mm(e.y),
            mm(e.z),
            mm(e.norm)
        );
        let _ = writeln!(
            s,
            "  tracking error, RMS (mm)         x {:.4}  y {:.4}  z {:.4}  ‖e‖ {:.4}",
            mm(r.x),
            mm(r.y),
            mm(r.z),
            mm(r.norm)
        );
        let joints = |v: &[f64], p: usize| v.iter().map(|x| format!("{x:.p$}")).collect::<Vec<_>>().join(" ");
        let _ = writeln!(
            s,
            "  max ‖q̇‖ (rad/s)                  {:.3}   per joint [{}]",
            self.max_joint_speed.overall,
            joints(&self.max_joint_speed.per_joint, 3)
        );
        let _ = writeln!(
            s,
            "  max |τ| (N·m)                    {:.2}   per joint [{}]",
            self.max_abs_torque.overall,
            joints(&self.max_abs_torque.per_joint, 2)
        );
        let _ = writeln!(
            s,
            "  manipulability √det(JJᵀ)         min {:.5} (t = {:.2} s)  mean {:.5}",
            self.manipulability_min, self.manipulability_min_time_s, self.manipulability_mean
        );
        let _ = writeln!(
            s,
            "  impact index uᵀJJᵀu (m²)         mean {:.5}  min {:.5}  max {:.5}",
            self.impact_index_mean, self.impact_index_min, self.impact_index_max
        );
        let _ = writeln!(
            s,
            "  subtask error ‖ė_N‖ (rad/s)      max {:.4}  mean {:.4}",
            self.subtask_error_max, self.subtask_error_mean
        );
        if let (Some(c), Some(t)) = (self.min_clearance_m, self.min_clearance_time_s) {
            let _ = writeln!(
                s,
                "  min clearance (mm)               {:.2} (t = {:.2} s){}",
                mm(c),
                t,
                if c < 0.0 { "  COLLISION" } else { "" }
            );
        }
        let lv = &self.limit_violations;
        let _ = writeln!(
            s,
            "  limit violations (steps)         position {}  velocity {} [{}]  effort {}",
            lv.position.steps,
            lv.velocity.steps,
            lv.velocity.joints.join(", "),
            lv.effort.steps
        );
        if let Some(el) = &self.enforced_limits {
            let _ = writeln!(
                s,
                "  enforced limits                  task scale min {:.3} mean {:.4} (< 1 for {:.2} s)  subtask scale min {:.3} mean {:.4} (< 1 for {:.2} s){}",
                el.task_scale_min,
                el.task_scale_mean,
                el.task_scaled_time_s,
                el.subtask_scale_min,
                el.subtask_scale_mean,
                el.subtask_scaled_time_s,
                if el.infeasible_steps > 0 {
                    format!("  infeasible {} steps", el.infeasible_steps)
                } else {
                    String::new()
                }
            );
            let _ = writeln!(s, "  time at a q̈ bound (s)            per joint [{}]", joints(&el.at_bound_time_s, 2));
        }
        for l in &self.levels {
            let parts = l
                .parts
                .iter()
                .map(|p| {
                    let (f, u) = if p.unit == "m" { (1e3, "mm") } else { (1e3, "mrad") };
                    format!("{} max {:.4} RMS {:.4} {u}", p.label, f * p.max_error, f * p.rms_error)
                })
                .collect::<Vec<_>>()
                .join("; ");
            let _ = writeln!(s, "  level {}: {parts}", l.label);
            let _ = writeln!(
                s,
                "      rank {}..{}  min σ_min {:.3e} (t = {:.2} s)  ‖J q̈ − a‖ max {:.3e}  mean {:.3e}",
                l.rank_min, l.rank_max, l.sigma_min_min, l.sigma_min_min_time_s, l.residual_max, l.residual_mean
            );
            if let Some(sc) = &l.scale {
                let _ = writeln!(
                    s,
                    "      scale s_k min {:.3} mean {:.4} (< 1 for {:.2} s)",
                    sc.min, sc.mean, sc.scaled_time_s
                );
            }
        }
        let _ = writeln!(
            s,
            "  {} steps, {} evaluations, {:.1} s simulated in {:.3} s ({:.0}× real time)",
            self.steps, self.evaluations, self.sim_time_s, self.wall_time_s, self.real_time_factor
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample<'a>(t: f64, q: &'a [f64], qd: &'a [f64], tau: &'a [f64], e: [f64; 3]) -> Sample<'a> {
        Sample {
            t,
            q,
            qd,
            tau,
            e,
            e_n: qd,
            manipulability: 1.0 + t,
            impact_index: 2.0 * t,
            objective: t,
            clearance: &[],
        }
    }

    #[test]
    fn extrema_means_and_limits() {
        let lim = JointLimits { lower: -1.0, upper: 1.0, velocity: 0.5, effort: 10.0, ..JointLimits::UNLIMITED };
        let mut acc = MetricsAccumulator::new(vec![lim; 2], 0);
        // t = 0: inside all limits; t = 1: joint 2 too fast and beyond position; t = 2: end.
        acc.sample(&sample(0.0, &[0.0, 0.0], &[0.1, 0.0], &[1.0, -2.0], [0.001, -0.003, 0.0]));
        acc.weigh(1.0);
        acc.sample(&sample(1.0, &[0.0, 1.2], &[0.0, -0.7], &[0.0, 11.0], [0.0, 0.002, 0.0]));
        acc.weigh(1.0);
        acc.sample(&sample(2.0, &[0.0, 0.0], &[0.0, 0.0], &[0.0, 0.0], [0.0, 0.0, 0.0]));
        let names = vec!["a".to_string(), "b".to_string()];
        let m = acc.finish("t", &names, &[]);
        assert_eq!(m.max_abs_error_m.x, 0.001);
        assert_eq!(m.max_abs_error_m.y, 0.003);
        assert!((m.max_abs_error_m.norm - (1e-6f64 + 9e-6).sqrt()).abs() < 1e-15);
        // RMS over the two weighted samples: y = √((9e-6 + 4e-6)/2).
        assert!((m.rms_error_m.y - (6.5e-6f64).sqrt()).abs() < 1e-15);
        assert_eq!(m.max_joint_speed.per_joint, vec![0.1, 0.7]);
        assert_eq!(m.max_abs_torque.overall, 11.0);
        assert_eq!(m.manipulability_min, 1.0);
        assert_eq!(m.manipulability_mean, 1.5);
        assert_eq!(m.impact_index_mean, 1.0);
        assert_eq!(m.impact_index_max, 4.0);
        assert_eq!(m.objective_mean, Some(0.5));
        assert_eq!(m.min_clearance_m, None);
        let lv = &m.limit_violations;
        assert_eq!((lv.position.steps, lv.velocity.steps, lv.effort.steps), (1, 1, 1));
        assert!((lv.position.worst_excess[1] - 0.2).abs() < 1e-12);
        assert!((lv.velocity.worst_excess[1] - 0.2).abs() < 1e-12);
        assert_eq!(lv.effort.worst_excess, vec![0.0, 1.0]);
        assert_eq!(lv.velocity.first_time_s, Some(1.0));
        assert_eq!(lv.velocity.duration_s, 1.0);
        assert_eq!(lv.velocity.joints, vec!["b".to_string()]);
        let json = serde_json::to_string(&m).unwrap();
        let back: Metrics = serde_json::from_str(&json).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn clearance_minimum_and_undefined_objective() {
        let lim = JointLimits::UNLIMITED;
        let mut acc = MetricsAccumulator::new(vec![lim], 2);
        let mut s = sample(0.0, &[0.0], &[0.0], &[0.0], [0.0; 3]);
        s.clearance = &[0.3, 0.2];
        s.objective = f64::NAN;
        acc.sample(&s);
        acc.weigh(0.5);
        let mut s2 = sample(0.5, &[0.0], &[0.0], &[0.0], [0.0; 3]);
        s2.clearance = &[-0.01, 0.4];
        acc.sample(&s2);
        let m = acc.finish("c", &["j".into()], &["a".into(), "b".into()]);
        assert_eq!(m.min_clearance_m, Some(-0.01));
        assert_eq!(m.min_clearance_time_s, Some(0.5));
        assert_eq!(m.clearance[1].min_m, 0.2);
        assert_eq!(m.objective_mean, None);
        assert!(m.table().contains("COLLISION"));
    }
}
