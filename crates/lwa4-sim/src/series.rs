//! Recorded time series of one closed-loop run.
//!
//! A [`Series`] is what the run loop records at every sample (never in inner integrator
//! stages) and what every output reads: metrics, MCAP recordings, plots, the Python `Run`.
//! Multi-column signals are [`Trace`]s: `len` rows of `width` values, row-major, so a
//! trace converts to an `(N, width)` numpy array without copying element by element.

use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// `len` samples of a `width`-wide signal, row-major.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Values per sample.
    pub width: usize,
    /// `len × width` values, sample after sample.
    pub data: Vec<f64>,
}

impl Trace {
    /// An empty trace of `width` columns with room for `capacity` samples.
    pub fn with_capacity(width: usize, capacity: usize) -> Trace {
        Trace { width, data: Vec::with_capacity(width * capacity) }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.width).unwrap_or(0)
    }

    /// True when no sample is recorded.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Appends one sample (`row.len()` must be `width`; extra values are ignored and
    /// missing ones padded with NaN so the trace stays rectangular).
    pub fn push(&mut self, row: &[f64]) {
        for i in 0..self.width {
            self.data.push(row.get(i).copied().unwrap_or(f64::NAN));
        }
    }

    /// Sample `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.width..(i + 1) * self.width]
    }

    /// Column `j` over all samples.
    pub fn column(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        self.data.iter().skip(j).step_by(self.width.max(1)).copied()
    }

    /// Euclidean norm of every sample.
    pub fn row_norms(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.row(i).iter().map(|v| v * v).sum::<f64>().sqrt()).collect()
    }
}

/// Time series of one run. All traces have one row per entry of `t`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
// Deliberate repetition: documented data fields; alike other structs in shape only, no shared logic.
pub struct Series {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Joint positions q, rad (width n).
    pub q: Trace,
    /// Joint velocities q̇, rad/s (width n).
    pub qd: Trace,
    /// Control torques τ, N·m (width n).
    pub tau: Trace,
    /// Tool position x, m (width 3).
    pub x: Trace,
    /// Desired tool position x_d, m (width 3).
    pub x_d: Trace,
    /// Tracking error e = x_d − x, m (width 3).
    pub e: Trace,
    /// Subtask error ė_N (thesis eq. 5.13), rad/s (width n).
    pub e_n: Trace,
    /// Manipulability √det(J Jᵀ) (thesis eq. 5.27).
    pub manipulability: Vec<f64>,
    /// Task-compatibility index uᵀ J Jᵀ u for the scenario's direction u (eq. 5.34).
    pub impact_index: Vec<f64>,
    /// Objective value f(q, t) (NaN where the objective defines none).
    pub objective: Vec<f64>,
    /// Signed clearance of every link/obstacle pair, m (width = pairs; empty without
    /// obstacles). Labels in `clearance_labels`.
    pub clearance: Trace,
    /// `"<segment>/<obstacle>"` label of each clearance column.
    pub clearance_labels: Vec<String>,
    /// World link frames, base first: per frame `x y z qx qy qz qw` (width 7(n+1)).
    pub frames: Trace,
    /// Obstacle centres, m: per obstacle `x y z` (width 3·obstacles).
    pub obstacles: Trace,
    /// Obstacle radii, m (constant over the run).
    pub obstacle_radii: Vec<f64>,
    /// A task stack's levels, highest priority first (empty for the thesis's controller).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub levels: Vec<LevelSeries>,
    /// The frames of a stack's orientation and pose tasks: reference and actual pose
    /// (empty without such tasks).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub task_frames: Vec<TaskFrameSeries>,
    /// Task scale `s ∈ [0, 1]` of saturation in the null space (`lwa4_ctrl::limits::sns`),
    /// one per sample (empty unless the controller enforces the limits).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub task_scale: Vec<f64>,
    /// Subtask scale `s_N ∈ [0, 1]`, one per sample (empty unless limits are enforced).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub subtask_scale: Vec<f64>,
}

/// Rows of a level's error that belong together (one task, or the position or the
/// orientation half of a pose task), with their unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErrorPart {
    /// E.g. `"pose tool: position"`, `"position link_4 (z)"`, `"posture"`.
    pub label: String,
    /// `"m"` (position rows) or `"rad"` (orientation: `2 sin(θ/2)`, and joint rows).
    pub unit: String,
    /// First row in the level.
    pub start: usize,
    /// Rows.
    pub len: usize,
}

/// One level of a task stack over a run (docs/design.md §12): its task error, the rank and
/// smallest singular value of its projected Jacobian `J̃_k`, and how far the achieved
/// `J_k q̈` is from the commanded `a_k`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LevelSeries {
    /// `"1: pose tool"`, …
    pub label: String,
    /// The parts of its rows.
    pub parts: Vec<ErrorPart>,
    /// Task error `e_k` (width: the level's rows).
    pub e: Trace,
    /// Numerical rank of `J̃_k` (of `J_k` in weighted mode).
    pub rank: Vec<f64>,
    /// Smallest singular value of `J̃_k`.
    pub sigma_min: Vec<f64>,
    /// `‖J_k q̈ − a_k‖`: achieved vs commanded task acceleration (0 when the level is met).
    pub residual: Vec<f64>,
}

/// The reference and actual pose of one orientation or pose task's frame, world frame,
/// per sample `x y z qx qy qz qw` (for an orientation task the reference's origin is the
/// frame's own).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TaskFrameSeries {
    /// `"pose tool"`, …
    pub label: String,
    /// Reference pose (width 7).
    pub reference: Trace,
    /// Actual pose (width 7).
    pub actual: Trace,
}

impl Series {
    /// An empty series for `dof` joints, `obstacles` obstacles and the clearance columns
    /// `clearance_labels`, with room for `capacity` samples (recording then allocates nothing).
    pub fn with_capacity(dof: usize, obstacles: usize, clearance_labels: Vec<String>, capacity: usize) -> Series {
        let n = dof;
        Series {
            t: Vec::with_capacity(capacity),
            q: Trace::with_capacity(n, capacity),
            qd: Trace::with_capacity(n, capacity),
            tau: Trace::with_capacity(n, capacity),
            x: Trace::with_capacity(3, capacity),
            x_d: Trace::with_capacity(3, capacity),
            e: Trace::with_capacity(3, capacity),
            e_n: Trace::with_capacity(n, capacity),
            manipulability: Vec::with_capacity(capacity),
            impact_index: Vec::with_capacity(capacity),
            objective: Vec::with_capacity(capacity),
            clearance: Trace::with_capacity(clearance_labels.len(), capacity),
            clearance_labels,
            frames: Trace::with_capacity(7 * (n + 1), capacity),
            obstacles: Trace::with_capacity(3 * obstacles, capacity),
            obstacle_radii: Vec::new(),
            levels: Vec::new(),
            task_frames: Vec::new(),
            task_scale: Vec::new(),
            subtask_scale: Vec::new(),
        }
    }

    /// Adds the series of a stack's levels (`(label, parts, rows)` each) and task frames
    /// (labels), reserving room for `capacity` samples fallibly, as
    /// [`Series::try_with_capacity`].
    pub fn try_add_levels(
        &mut self,
        levels: Vec<(String, Vec<ErrorPart>, usize)>,
        frames: Vec<String>,
        capacity: usize,
    ) -> Result<(), SimError> {
        let per_sample: usize = levels.iter().map(|l| l.2 + 3).sum::<usize>() + 14 * frames.len();
        let bytes = per_sample as u128 * capacity as u128 * 8;
        let oom = || SimError::OutOfMemory { what: format!("the level recording of {capacity} samples"), bytes };
        for (label, parts, rows) in levels {
            let mut l = LevelSeries { label, parts, e: Trace { width: rows, data: Vec::new() }, ..Default::default() };
            let len = rows.checked_mul(capacity).ok_or_else(oom)?;
            l.e.data.try_reserve_exact(len).map_err(|_| oom())?;
            for v in [&mut l.rank, &mut l.sigma_min, &mut l.residual] {
                v.try_reserve_exact(capacity).map_err(|_| oom())?;
            }
            self.levels.push(l);
        }
        for label in frames {
            let mut f = TaskFrameSeries {
                label,
                reference: Trace { width: 7, data: Vec::new() },
                actual: Trace { width: 7, data: Vec::new() },
            };
            let len = 7usize.checked_mul(capacity).ok_or_else(oom)?;
            f.reference.data.try_reserve_exact(len).map_err(|_| oom())?;
            f.actual.data.try_reserve_exact(len).map_err(|_| oom())?;
            self.task_frames.push(f);
        }
        Ok(())
    }

    /// [`Series::with_capacity`] that fails with [`SimError::OutOfMemory`] instead of
    /// aborting the process when the memory for `capacity` samples cannot be had (a very
    /// long run, a memory limit): the one allocation of a run sized by its input.
    pub fn try_with_capacity(
        dof: usize,
        obstacles: usize,
        clearance_labels: Vec<String>,
        capacity: usize,
    ) -> Result<Series, SimError> {
        let mut s = Series::with_capacity(dof, obstacles, clearance_labels, 0);
        let widths = [1, dof, dof, dof, 3, 3, 3, dof, 1, 1, 1, s.clearance.width, s.frames.width, s.obstacles.width];
        let per_sample: usize = widths.iter().sum();
        let bytes = per_sample as u128 * capacity as u128 * 8;
        let oom = || SimError::OutOfMemory { what: format!("the recording of {capacity} samples"), bytes };
        let vecs: [&mut Vec<f64>; 14] = [
            &mut s.t,
            &mut s.q.data,
            &mut s.qd.data,
            &mut s.tau.data,
            &mut s.x.data,
            &mut s.x_d.data,
            &mut s.e.data,
            &mut s.e_n.data,
            &mut s.manipulability,
            &mut s.impact_index,
            &mut s.objective,
            &mut s.clearance.data,
            &mut s.frames.data,
            &mut s.obstacles.data,
        ];
        for (v, w) in vecs.into_iter().zip(widths) {
            let len = w.checked_mul(capacity).ok_or_else(oom)?;
            v.try_reserve_exact(len).map_err(|_| oom())?;
        }
        Ok(s)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}
