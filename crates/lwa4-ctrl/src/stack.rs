//! A stack of tasks with strict priorities at the acceleration level, and the thesis's
//! gradient subtask (eqs. 5.13–5.14) in the null space of the whole stack.
//!
//! # Formulation (strict mode)
//!
//! B. Siciliano, J.-J. Slotine, "A general framework for managing multiple tasks in highly
//! redundant robotic systems", ICAR 1991: the recursive null-space projection, here at the
//! acceleration level. Level `k` (1..L) has the stacked rows of its tasks: Jacobian `J_k`,
//! commanded acceleration `a_k = ẍ_{d,k} + K_v ė_k + K_p e_k − J̇_k q̇` (the `J̇` terms: the
//! second-order kinematics `ẍ_k = J_k q̈ + J̇_k q̇`, thesis eq. 5.3/5.5). With `q̈_0 = 0`,
//! `P_0 = I`:
//!
//! - (S1) `J̃_k = J_k P_{k−1}` — the level's Jacobian restricted to the null space of levels 1..k−1;
//! - (S2) `q̈_k = q̈_{k−1} + J̃_k^# (a_k − J_k q̈_{k−1})`;
//! - (S3) `P_k = P_{k−1} − J̃_k^# J̃_k`;
//!
//! (S1)–(S3) are the velocity-level recursion of Siciliano & Slotine (1991) written for `q̈`
//! with `a_k` in place of `ẋ_k`, as in Flacco & De Luca's acceleration-level form. Because
//! `J̃_k^#` maps into the range of `P_{k−1}` ⊂ null(`J_1`, …, `J_{k−1}`), a lower level never
//! changes the accelerations of the higher ones: `J_i q̈_L = a_i` for every level `i` that
//! is feasible (tested to 1e-10). With the exact policy, level `k`'s result is the
//! least-squares solution of `J_k q̈ = a_k` among the `q̈` that keep the higher levels, and
//! exact when compatible.
//!
//! **Damping per level.** `J̃_k^#` is the pseudo-inverse of the level's policy
//! ([`PinvPolicy`]): `exact` truncates only singular values `σ_i ≤ 10⁻⁷ ‖J_k‖_F` (numerical
//! rank, [`RANK_RCOND`]), `damped` is `J̃ᵀ(J̃J̃ᵀ + λ²I)⁻¹` with the C¹ schedule of [`crate::pinv`] on the level's
//! smallest singular value (against algorithmic singularities: a lower level whose projected
//! Jacobian loses rank as it conflicts with the higher ones keeps a bounded `J̃^#`, bound
//! [`PinvPolicy::pinv_norm_bound`]), `svd` truncates at its threshold.
//!
//! **Numerics.** Every level's rank, σ_min and damping come from the eigenvalues
//! `λ_i = σ_i²` of `G = J̃J̃ᵀ` ([`crate::linalg::sym_eigenvalues`]: closed forms up to 3×3,
//! else Householder tridiagonalisation and the symmetric QR algorithm, Golub & Van Loan,
//! *Matrix Computations*, 4th ed., §8.3; backward stable, `O(ε‖G‖)` like the Jacobi method
//! used before). When every weight is `1/σ_i²` — full row rank, no damping, nothing
//! truncated: the exact policy away from singularities, the damped one with `σ_min` at or
//! above its threshold — `J̃^#` is the pseudo-inverse `J̃ᵀ(J̃J̃ᵀ)⁻¹` and is applied through the
//! Householder QR `J̃ᵀ = Q R` (G&VL §5.2.2; `Q` n×m with orthonormal columns, `R` m×m upper
//! triangular): `J̃^# = Q R⁻ᵀ` and `J̃^# J̃ = Q Qᵀ` (G&VL §5.6.2, the minimum-norm solution of
//! an underdetermined system from the QR of its transpose), so (S2) is a triangular solve
//! and (S3) `P −= Q Qᵀ`. Otherwise (a rank drop, damping on, a truncated singular value)
//! `J̃^#` is formed, as before, from the eigen-decomposition `J̃J̃ᵀ = V Λ Vᵀ` (cyclic Jacobi,
//! [`crate::linalg::sym_eigen`]):
//! `J̃^# = J̃ᵀ V diag(w_i) Vᵀ`, so damped levels are damped exactly as before.
//!
//! # Weighted mode (for comparison)
//!
//! `q̈ = argmin Σ_k w_k ‖J_k q̈ − a_k‖²` (minimum norm): `q̈ = H^# b` with
//! `H = Σ w_k J_kᵀJ_k`, `b = Σ w_k J_kᵀ a_k`, `P = I − H^# H`. No level is protected: every
//! conflict is a compromise. `H^#` is one pseudo-inverse for all levels, so its policy is
//! the most protective one asked: damped if any level is (the largest `threshold` and
//! `max_damping` among the damped levels), else svd if any level is (the largest
//! threshold), else exact. The damping schedule runs on the smallest singular value of the
//! weighted stacked Jacobian `W^{1/2} J` (the `r`-th largest eigenvalue of `H`,
//! `r = min(n, Σ m_k)`), not on `H`'s zero eigenvalues: a stack of fewer rows than joints
//! is damped only near its own singularities. With an exact `H^#`, two levels that become
//! dependent (a conflict: the lower level's row tends to the higher ones' span) give an
//! unbounded `q̈`; `priorities_weighted` diverges that way with an exact level 2.
//!
//! # The gradient subtask at the bottom (thesis eqs. 5.13–5.14)
//!
//! With `J` the rows of all levels stacked and `P = P_L` its null-space projector:
//!
//! - `θ̇_N = P q̇`, `ė_N = P (g − q̇)` (eq. 5.13 in the form of eq. 5.22);
//! - (G) `θ̈_N = P (ġ − J̇ᵀ (J⁺)ᵀ g + K_N ė_N)`.
//!
//! (G) is eq. 5.14 with the feedback projected (docs/design.md §11) rewritten without `J̇⁺`:
//! for full-rank `J`, `P J̇⁺ J g = P J̇ᵀ W J g = P J̇ᵀ (J⁺)ᵀ g` (`W = (J Jᵀ)⁻¹`, `P J⁺ = 0`), and
//! `J⁺ J̇ J⁺ J g + J̇⁺ J g` differs from `−P Ṗ g` only by a vector in the row space of `J`
//! (`J⁺ d(JP)/dt g = 0`), so both give the same `θ̈_N`, `J θ̈_N = 0` (eqs. 5.15–5.17).
//! For one 3-D tool-position level it is today's [`crate::Controller`] to round-off (the
//! tests run both for 20 s and compare τ). Without an objective, `θ̈_N = 0` (§6.3.1).
//!
//! Finally `τ = M_c (q̈_L + θ̈_N) + N_c` (eq. 5.9).

// The algorithms index several arrays with one row/column index, as the equations do.
#![allow(clippy::needless_range_loop)]

use lwa4_kin::{Robot, Workspace};
use nalgebra::{DMatrix, DVector};

use crate::controller::{BiasModel, check_gain};
use crate::error::{CtrlError, Result, check_finite, check_result, check_vec};
use crate::limits::{
    AccelerationBounds, EnforcedLimits, SnsLevel, SnsReport, StackSns, TorqueBounds, acceleration_bounds,
    has_torque_limits, torque_bounds,
};
use crate::linalg::{householder_q, householder_qr, sym_eigen, sym_eigenvalues};
use crate::objective::{Objective, ObjectiveState};
use crate::pinv::PinvPolicy;
use crate::task::{Task, TaskRows};

/// Numerical rank: singular values of `J̃_k` with `σ_i ≤ RANK_RCOND · ‖J_k‖_F` count as
/// zero (and those `≤ RANK_ATOL`).
pub const RANK_RCOND: f64 = 1e-7;
/// Absolute floor of the numerical rank, in the task's units per rad.
pub const RANK_ATOL: f64 = 1e-12;

/// How levels are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PriorityMode {
    /// Strict priorities by recursive null-space projection (S1)–(S3).
    #[default]
    Strict,
    /// Levels summed with weights (least squares), for comparison.
    Weighted,
}

/// One level: one or more tasks stacked, its pseudo-inverse policy and (weighted mode) weight.
#[derive(Debug, Clone)]
pub struct Level {
    /// Tasks, rows stacked in this order.
    pub tasks: Vec<Task>,
    /// Pseudo-inverse policy of the projected Jacobian `J̃_k` (damping against
    /// algorithmic singularities).
    pub pinv: PinvPolicy,
    /// Weight `w_k` in weighted mode (ignored when strict).
    pub weight: f64,
}

impl Level {
    /// A level of `tasks` with the exact policy and weight 1.
    pub fn new(tasks: Vec<Task>) -> Level {
        Level { tasks, pinv: PinvPolicy::Exact, weight: 1.0 }
    }
}

/// Per-level diagnostics of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelOutput {
    /// Rows of the level.
    pub dim: usize,
    /// Task error `e` (rows).
    pub e: DVector<f64>,
    /// Error rate `ė`.
    pub e_dot: DVector<f64>,
    /// Commanded `J_k q̈`: `a_k = ẍ_d + K_v ė + K_p e − J̇_k q̇`.
    pub commanded: DVector<f64>,
    /// Achieved `J_k q̈` with the final `q̈ = q̈_L + θ̈_N`.
    pub achieved: DVector<f64>,
    /// Numerical rank of the projected Jacobian `J̃_k` (of `J_k` in weighted mode).
    pub rank: usize,
    /// Its smallest singular value (of `min(rows, n)`).
    pub sigma_min: f64,
    /// Damping `λ²` used.
    pub damping: f64,
    /// Scale `s_k ∈ [0, 1]` of the level's commanded acceleration under enforced limits
    /// ([`crate::limits::stack_sns`]; 1 when limits are not enforced or the command was
    /// inside them, 0 for a level dropped).
    pub scale: f64,
    /// `J_k q̈ = s_k a_k` holds by construction: the level is kept and its projected
    /// Jacobian has full row rank, undamped and untruncated (strict mode; false in weighted).
    pub exact: bool,
}

/// Torque and diagnostics of one step of a [`TaskController`].
#[derive(Debug, Clone, PartialEq)]
pub struct StackOutput {
    /// Time, s.
    pub t: f64,
    /// Torque `τ`, N·m.
    pub tau: DVector<f64>,
    /// `q̈_ref = q̈_L + θ̈_N`.
    pub qdd_ref: DVector<f64>,
    /// One entry per level.
    pub levels: Vec<LevelOutput>,
    /// Objective gradient `g` (zero without objective).
    pub g: DVector<f64>,
    /// `ġ`.
    pub g_dot: DVector<f64>,
    /// `ė_N = P(g − q̇)`.
    pub e_n_dot: DVector<f64>,
    /// `θ̇_N = P q̇`.
    pub theta_n_dot: DVector<f64>,
    /// `θ̈_N` (G).
    pub theta_n_ddot: DVector<f64>,
    /// Objective value (NaN without objective).
    pub objective: f64,
    /// Dimension of the null space left by the whole stack (numerical).
    pub null_dim: usize,
    /// The box on `q̈` of the enforced limits at this step ([`crate::limits::bounds`];
    /// `±∞` when limits are not enforced).
    pub qdd_bounds: AccelerationBounds,
    /// The bounds the enforced effort limits put on `M q̈_ref` (B4; `±∞` when limits, or
    /// effort limits, are not enforced).
    pub torque_bounds: TorqueBounds,
    /// What saturation in the null space did ([`crate::limits::stack_sns`]): `task_scale`
    /// is level 1's `s_1`, `subtask_scale` the gradient subtask's; every level's `s_k` is
    /// [`LevelOutput::scale`].
    pub limits: SnsReport,
}

#[derive(Debug, Clone)]
struct LevelBuf {
    m: usize,
    j: DMatrix<f64>,
    jd: DMatrix<f64>,
    a: DVector<f64>,
    e: DVector<f64>,
    e_dot: DVector<f64>,
    jt: DMatrix<f64>,
}

/// Preallocated scratch of the stack.
#[derive(Debug, Clone)]
struct Scratch {
    p: DMatrix<f64>,
    g: DMatrix<f64>,
    v: DMatrix<f64>,
    b: DMatrix<f64>,
    bj: DMatrix<f64>,
    lam: DVector<f64>,
    raw: DVector<f64>,
    y: DVector<f64>,
    d: DVector<f64>,
    qdd: DVector<f64>,
    tmp: DVector<f64>,
    /// `J̃ᵀ` (n×m, column-major) and then its Householder QR.
    qr: DMatrix<f64>,
    /// `Q` of that QR (n×m).
    q: DMatrix<f64>,
    beta: DVector<f64>,
}

/// Controller configuration besides the levels.
#[derive(Debug, Clone, PartialEq)]
pub struct StackConfig {
    /// Strict or weighted.
    pub mode: PriorityMode,
    /// Model of `N_c` (eq. 5.9).
    pub model: BiasModel,
    /// Diagonal of `K_N` (eq. 5.14), length n.
    pub kn: DVector<f64>,
}

impl StackConfig {
    /// Strict, gravity model, `K_N = 100 I` (the thesis's gains).
    pub fn thesis(n: usize) -> StackConfig {
        StackConfig {
            mode: PriorityMode::Strict,
            model: BiasModel::Gravity,
            kn: DVector::from_element(n, crate::THESIS_GAIN),
        }
    }
}

/// A level's weight in weighted mode: finite and `≥ 0` (the one check, used by
/// [`TaskController::new`] and [`crate::task::LevelSpec::check`]).
pub fn check_weight(weight: f64) -> Result<()> {
    if !weight.is_finite() || weight < 0.0 {
        return Err(CtrlError::InvalidParameter {
            what: "level weight",
            reason: format!("must be finite and ≥ 0, got {weight}"),
        });
    }
    Ok(())
}

/// A task-stack controller; see the [module docs](self). One allocation-free
/// [`TaskController::step`] per control instant.
#[derive(Debug, Clone)]
pub struct TaskController {
    robot: Robot,
    ws: Workspace,
    levels: Vec<Level>,
    bufs: Vec<LevelBuf>,
    all: LevelBuf,
    objective: Option<Box<dyn Objective>>,
    config: StackConfig,
    s: Scratch,
    limits: Option<StackLimitState>,
    out: StackOutput,
}

/// Enforced limits and the stack-SNS buffers.
#[derive(Debug, Clone)]
struct StackLimitState {
    limits: EnforcedLimits,
    /// Some effort limit is finite: SNS includes the torque rows (B4).
    torque: bool,
    sns: StackSns,
}

impl TaskController {
    /// Builds the controller: prepares every task and the objective, allocates every buffer.
    pub fn new(
        robot: &Robot,
        levels: Vec<Level>,
        objective: Option<Box<dyn Objective>>,
        config: StackConfig,
    ) -> Result<TaskController> {
        let n = robot.dof();
        if levels.is_empty() || levels.iter().any(|l| l.tasks.is_empty()) {
            return Err(CtrlError::InvalidParameter {
                what: "tasks",
                reason: "a stack needs at least one level, each with at least one task".into(),
            });
        }
        if config.kn.len() != n {
            return Err(CtrlError::DimensionMismatch { what: "kn", expected: n, got: config.kn.len() });
        }
        check_gain("kn", config.kn.as_slice())?;
        let mut levels = levels;
        let mut bufs = Vec::with_capacity(levels.len());
        for l in &mut levels {
            l.pinv.validate()?;
            check_weight(l.weight)?;
            let mut m = 0;
            for t in &mut l.tasks {
                t.prepare(robot)?;
                m += t.dim(n);
            }
            bufs.push(LevelBuf::new(m, n));
        }
        let total: usize = bufs.iter().map(|b| b.m).sum();
        let cap = total.max(n);
        let mut objective = objective;
        if let Some(o) = objective.as_mut() {
            o.prepare(robot)?;
        }
        let z = || DVector::zeros(n);
        let out = StackOutput {
            t: 0.0,
            tau: z(),
            qdd_ref: z(),
            levels: bufs
                .iter()
                .map(|b| LevelOutput {
                    dim: b.m,
                    e: DVector::zeros(b.m),
                    e_dot: DVector::zeros(b.m),
                    commanded: DVector::zeros(b.m),
                    achieved: DVector::zeros(b.m),
                    rank: 0,
                    sigma_min: 0.0,
                    damping: 0.0,
                    scale: 1.0,
                    exact: false,
                })
                .collect(),
            g: z(),
            g_dot: z(),
            e_n_dot: z(),
            theta_n_dot: z(),
            theta_n_ddot: z(),
            objective: f64::NAN,
            null_dim: n,
            qdd_bounds: AccelerationBounds::new(n),
            torque_bounds: TorqueBounds::new(n),
            limits: SnsReport::UNCONSTRAINED,
        };
        let sq = || DMatrix::zeros(cap, cap);
        Ok(TaskController {
            robot: robot.clone(),
            ws: Workspace::new(robot),
            levels,
            bufs,
            all: LevelBuf::new(total, n),
            objective,
            config,
            s: Scratch {
                p: DMatrix::zeros(n, n),
                g: sq(),
                v: sq(),
                b: sq(),
                bj: DMatrix::zeros(cap, n),
                lam: DVector::zeros(cap),
                raw: DVector::zeros(cap),
                y: DVector::zeros(cap),
                d: DVector::zeros(cap),
                qdd: z(),
                tmp: DVector::zeros(cap),
                qr: DMatrix::zeros(n, cap),
                q: DMatrix::zeros(n, cap),
                beta: DVector::zeros(cap),
            },
            limits: None,
            out,
        })
    }

    /// Enforces `limits` from the next step on (None: ignore limits, the default): the
    /// command `q̈_ref` is kept inside the box of [`crate::limits::bounds`] and the torque
    /// rows by saturation in the null space for the stack ([`crate::limits::stack_sns`]),
    /// levels giving way from the bottom. Fails when `limits` is not one per joint, its
    /// horizon or margin is out of range, or the stack is weighted (no priorities to keep).
    pub fn set_limits(&mut self, limits: Option<EnforcedLimits>) -> Result<()> {
        let n = self.robot.dof();
        if let Some(l) = &limits {
            l.check(&self.robot)?;
            if self.config.mode == PriorityMode::Weighted {
                return Err(CtrlError::InvalidParameter {
                    what: "controller.limits",
                    reason: "limits are enforced under a strict stack only (saturation in the null space keeps priorities; a weighted stack has none): use \"mode\": \"strict\" or \"limits\": {\"mode\": \"measure\"}".into(),
                });
            }
        }
        let dims: Vec<usize> = self.bufs.iter().map(|b| b.m).collect();
        self.limits = limits.map(|limits| StackLimitState {
            torque: has_torque_limits(&limits.limits),
            limits,
            sns: StackSns::new(n, &dims),
        });
        self.out.qdd_bounds = AccelerationBounds::new(n);
        self.out.torque_bounds = TorqueBounds::new(n);
        self.out.limits = SnsReport::UNCONSTRAINED;
        for l in &mut self.out.levels {
            l.scale = 1.0;
        }
        Ok(())
    }

    /// The enforced limits (None: not enforced).
    pub fn limits(&self) -> Option<&EnforcedLimits> {
        self.limits.as_ref().map(|l| &l.limits)
    }

    /// The robot model.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The levels (tasks in priority order).
    pub fn levels(&self) -> &[Level] {
        &self.levels
    }

    /// The configuration.
    pub fn config(&self) -> &StackConfig {
        &self.config
    }

    /// The objective at the bottom, if any.
    pub fn objective(&self) -> Option<&dyn Objective> {
        self.objective.as_deref()
    }

    /// The output of the last step.
    pub fn output(&self) -> &StackOutput {
        &self.out
    }

    /// The kinematics workspace of the last step.
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// One control step at `(t, q, q̇)`; allocation-free.
    pub fn step(&mut self, t: f64, q: &[f64], qd: &[f64]) -> Result<&StackOutput> {
        let n = self.robot.dof();
        check_finite("t", &[t])?;
        check_vec("q", q, n)?;
        check_vec("qd", qd, n)?;
        let robot = &self.robot;
        let ws = &mut self.ws;
        self.out.t = t;
        lwa4_kin::forward_kinematics(robot, ws, q)?;
        lwa4_kin::forward_velocity(robot, ws, qd)?;

        // Task rows, level by level, and the stacked rows of all levels.
        let mut row_all = 0;
        for (l, b) in self.levels.iter_mut().zip(self.bufs.iter_mut()) {
            let mut row = 0;
            for task in &mut l.tasks {
                let rows =
                    TaskRows { row, j: &mut b.j, j_dot: &mut b.jd, a: &mut b.a, e: &mut b.e, e_dot: &mut b.e_dot };
                task.evaluate(ws, t, q, qd, rows);
                row += task.dim(n);
            }
            for i in 0..b.m {
                for c in 0..n {
                    self.all.j[(row_all + i, c)] = b.j[(i, c)];
                    self.all.jd[(row_all + i, c)] = b.jd[(i, c)];
                }
            }
            row_all += b.m;
        }

        // Levels: (S1)–(S3), or the weighted sum.
        let s = &mut self.s;
        s.qdd.fill(0.0);
        s.p.fill_with_identity();
        match self.config.mode {
            PriorityMode::Strict => {
                for (k, (l, b)) in self.levels.iter().zip(self.bufs.iter_mut()).enumerate() {
                    let lo = &mut self.out.levels[k];
                    strict_level(b, &l.pinv, k == 0, s, lo);
                }
            }
            PriorityMode::Weighted => weighted(&self.levels, &self.bufs, s, &mut self.out.levels),
        }
        let null_dim = (0..n).map(|i| s.p[(i, i)]).sum::<f64>();
        self.out.null_dim = null_dim.round().max(0.0) as usize;

        // The gradient subtask in the null space of the whole stack (G).
        let out = &mut self.out;
        match self.objective.as_mut() {
            Some(obj) => {
                lwa4_kin::tool_jacobian_from_state(robot, ws);
                lwa4_kin::tool_jacobian_dot_from_state(robot, ws);
                let st = ObjectiveState { t, q, qd };
                out.objective = obj.evaluate(robot, ws, &st, &mut out.g, &mut out.g_dot)?;
                // ė_N = P (g − q̇), θ̇_N = P q̇
                for c in 0..n {
                    s.tmp[c] = out.g[c] - qd[c];
                }
                p_mul(&s.p, &s.tmp, &mut out.e_n_dot);
                p_mul_slice(&s.p, qd, &mut out.theta_n_dot);
                // y = (J Jᵀ)^# J g over all rows: Cholesky when every pivot clears the rank
                // floor (full row rank, the usual case), else the truncated eigen-inverse.
                let m = self.all.m;
                gram(&self.all.j, m, n, &mut s.g);
                let floor = (RANK_RCOND * self.all.j.norm()).max(RANK_ATOL).powi(2);
                for i in 0..m {
                    let mut v = 0.0;
                    for c in 0..n {
                        v += self.all.j[(i, c)] * out.g[c];
                    }
                    s.d[i] = v;
                }
                if cholesky_solve(&s.g, &mut s.b, m, floor, &s.d, &mut s.y) {
                    // done: s.y = G⁻¹ d
                } else {
                    sym_eigen(&mut s.g, &mut s.v, &mut s.lam, m);
                    // y = V diag(1/λ) Vᵀ d
                    for i in 0..m {
                        let mut v = 0.0;
                        for r in 0..m {
                            v += s.v[(r, i)] * s.d[r];
                        }
                        let li = s.lam[i];
                        s.lam[i] = if li > floor { v / li } else { 0.0 };
                    }
                    for r in 0..m {
                        let mut v = 0.0;
                        for i in 0..m {
                            v += s.v[(r, i)] * s.lam[i];
                        }
                        s.y[r] = v;
                    }
                }
                // v = ġ − J̇ᵀ y + K_N ė_N ; θ̈_N = P v
                for c in 0..n {
                    let mut jdy = 0.0;
                    for r in 0..m {
                        jdy += self.all.jd[(r, c)] * s.y[r];
                    }
                    s.tmp[c] = out.g_dot[c] - jdy + self.config.kn[c] * out.e_n_dot[c];
                }
                p_mul(&s.p, &s.tmp, &mut out.theta_n_ddot);
            }
            None => {
                out.objective = f64::NAN;
                out.g.fill(0.0);
                out.g_dot.fill(0.0);
                p_mul_slice(&s.p, qd, &mut out.theta_n_dot);
                out.e_n_dot.copy_from(&out.theta_n_dot);
                out.e_n_dot.neg_mut();
                out.theta_n_ddot.fill(0.0);
            }
        }
        out.qdd_ref.copy_from(&s.qdd);
        out.qdd_ref += &out.theta_n_ddot;

        // Dynamics: M and N_c (τ = M q̈_ref + N_c, eq. 5.9, once q̈_ref is final below).
        crate::controller::mass_and_bias(robot, ws, self.config.model, qd, &mut out.tau);

        // Limits (docs/design.md §13): the box (B1–B3) and torque rows (B4), then SNS for
        // the stack (M0–M2) keeps q̈_ref inside them; untouched when it already is.
        if let Some(ls) = self.limits.as_mut() {
            let l = &ls.limits;
            acceleration_bounds(&l.limits, l.horizon, l.margin, q, qd, &mut out.qdd_bounds);
            let torque = if ls.torque {
                torque_bounds(&l.limits, l.margin, out.tau.as_slice(), &mut out.torque_bounds);
                Some((&ws.mass, &out.torque_bounds))
            } else {
                None
            };
            let (bufs, levels, outs) = (&self.bufs, &self.levels, &out.levels);
            let level =
                |k: usize| SnsLevel { j: &bufs[k].j, a: &bufs[k].a, pinv: &levels[k].pinv, exact: outs[k].exact };
            out.limits = ls.sns.solve(bufs.len(), level, &out.theta_n_ddot, &out.qdd_bounds, torque, &mut out.qdd_ref);
            for (lo, s) in out.levels.iter_mut().zip(ls.sns.scales()) {
                lo.scale = *s;
            }
            for (lo, m) in out.levels.iter_mut().zip(ls.sns.met()) {
                lo.exact = *m;
            }
        }

        // Per-level achieved J_k q̈.
        for (b, lo) in self.bufs.iter().zip(out.levels.iter_mut()) {
            for i in 0..b.m {
                let mut v = 0.0;
                for c in 0..n {
                    v += b.j[(i, c)] * out.qdd_ref[c];
                }
                lo.achieved[i] = v;
                lo.commanded[i] = b.a[i];
                lo.e[i] = b.e[i];
                lo.e_dot[i] = b.e_dot[i];
            }
        }

        // τ = M q̈_ref + N_c (eq. 5.9).
        out.tau.gemv(1.0, &ws.mass, &out.qdd_ref, 1.0);
        // One pass over the result (the API boundary), as Controller::step: inputs so large
        // that a product overflowed give NonFiniteResult, not an inf torque.
        check_result("task stack torque", out.tau.as_slice())?;
        Ok(&self.out)
    }
}

impl LevelBuf {
    fn new(m: usize, n: usize) -> LevelBuf {
        LevelBuf {
            m,
            j: DMatrix::zeros(m, n),
            jd: DMatrix::zeros(m, n),
            a: DVector::zeros(m),
            e: DVector::zeros(m),
            e_dot: DVector::zeros(m),
            jt: DMatrix::zeros(m, n),
        }
    }
}

/// Solves `G y = d` (top-left `m×m` of the symmetric `g`) by Cholesky into `l` (lower
/// triangle used); returns false, leaving `y` unspecified, when a pivot is `≤ floor`.
fn cholesky_solve(
    g: &DMatrix<f64>,
    l: &mut DMatrix<f64>,
    m: usize,
    floor: f64,
    d: &DVector<f64>,
    y: &mut DVector<f64>,
) -> bool {
    for j in 0..m {
        let mut dj = g[(j, j)];
        for k in 0..j {
            dj -= l[(j, k)] * l[(j, k)];
        }
        if dj.is_nan() || dj <= floor {
            return false;
        }
        let ljj = dj.sqrt();
        l[(j, j)] = ljj;
        for i in j + 1..m {
            let mut v = g[(i, j)];
            for k in 0..j {
                v -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = v / ljj;
        }
    }
    for i in 0..m {
        let mut v = d[i];
        for k in 0..i {
            v -= l[(i, k)] * y[k];
        }
        y[i] = v / l[(i, i)];
    }
    for i in (0..m).rev() {
        let mut v = y[i];
        for k in i + 1..m {
            v -= l[(k, i)] * y[k];
        }
        y[i] = v / l[(i, i)];
    }
    true
}

/// `out = P x`.
fn p_mul(p: &DMatrix<f64>, x: &DVector<f64>, out: &mut DVector<f64>) {
    p_mul_slice(p, x.as_slice(), out)
}

fn p_mul_slice(p: &DMatrix<f64>, x: &[f64], out: &mut DVector<f64>) {
    let n = p.nrows();
    for i in 0..n {
        let mut v = 0.0;
        for c in 0..n {
            v += p[(i, c)] * x[c];
        }
        out[i] = v;
    }
}

/// `g[..m, ..m] = J Jᵀ` of the first `m` rows of `j`.
pub(crate) fn gram(j: &DMatrix<f64>, m: usize, n: usize, g: &mut DMatrix<f64>) {
    for r in 0..m {
        for s in 0..=r {
            let mut v = 0.0;
            for c in 0..n {
                v += j[(r, c)] * j[(s, c)];
            }
            g[(r, s)] = v;
            g[(s, r)] = v;
        }
    }
}

/// The weights `w_i` of the level's pseudo-inverse from the eigenvalues `λ_i = σ_i²`
/// (in `s.lam[..m]`), written back into `s.lam`; returns (rank, σ_min, λ²). A singular value
/// is zero when `σ_i ≤ max(RANK_RCOND · scale, RANK_ATOL)`, `scale` the Frobenius norm of
/// the level's *unprojected* `J_k`: the round-off left in `P_{k−1}` by the levels above is
/// relative to `‖J_k‖`, not to the (possibly vanishing) `σ_max(J̃_k)`.
pub(crate) fn policy_weights(pinv: &PinvPolicy, lam: &mut DVector<f64>, m: usize, scale: f64) -> (usize, f64, f64) {
    let lmin = (0..m).map(|i| lam[i]).fold(f64::INFINITY, f64::min).max(0.0);
    policy_weights_at(pinv, lam, m, scale, lmin.sqrt())
}

/// [`policy_weights`] with the damping schedule run on `sigma_min` (the weighted mode's:
/// the smallest singular value of the stacked rows, not of all of `H`).
fn policy_weights_at(
    pinv: &PinvPolicy,
    lam: &mut DVector<f64>,
    m: usize,
    scale: f64,
    sigma_min: f64,
) -> (usize, f64, f64) {
    let floor = (RANK_RCOND * scale).max(RANK_ATOL);
    let zero = |l: f64| l.is_nan() || l <= floor * floor;
    let rank = (0..m).filter(|&i| !zero(lam[i])).count();
    let damping = match *pinv {
        PinvPolicy::Damped { threshold, max_damping } if sigma_min < threshold => {
            let r = sigma_min / threshold;
            let f = 1.0 - r * r;
            max_damping * max_damping * f * f
        }
        _ => 0.0,
    };
    for i in 0..m {
        let l = lam[i];
        lam[i] = match *pinv {
            PinvPolicy::Svd { threshold } => {
                if l.max(0.0).sqrt() > threshold && !zero(l) {
                    1.0 / l
                } else {
                    0.0
                }
            }
            _ if damping > 0.0 => 1.0 / (l.max(0.0) + damping),
            _ => {
                if zero(l) {
                    0.0
                } else {
                    1.0 / l
                }
            }
        };
    }
    (rank, sigma_min, damping)
}

/// `B = V diag(w) Vᵀ` (m×m) from `s.v` and the weights in `s.lam`.
fn weighted_inverse(s: &mut Scratch, m: usize) {
    for r in 0..m {
        for c in 0..=r {
            let mut v = 0.0;
            for i in 0..m {
                v += s.v[(r, i)] * s.lam[i] * s.v[(c, i)];
            }
            s.b[(r, c)] = v;
            s.b[(c, r)] = v;
        }
    }
}

/// One strict level, (S1)–(S3): the QR path when every weight is `1/σ_i²`, else
/// [`strict_level_eigen`] (see the module docs, *Numerics*).
fn strict_level(b: &mut LevelBuf, pinv: &PinvPolicy, first: bool, s: &mut Scratch, lo: &mut LevelOutput) {
    let (m, n) = (b.m, b.j.ncols());
    // (S1) J̃ = J P_{k−1}
    if first {
        b.jt.copy_from(&b.j);
    } else {
        for i in 0..m {
            for c in 0..n {
                let mut v = 0.0;
                for r in 0..n {
                    v += b.j[(i, r)] * s.p[(r, c)];
                }
                b.jt[(i, c)] = v;
            }
        }
    }
    if m > n {
        // More rows than joints: never full row rank.
        strict_level_eigen(b, pinv, s, lo);
        return;
    }
    // The eigenvalues of J̃ J̃ᵀ decide: every weight 1/σ_i² (full rank, no damping, nothing
    // truncated), or the eigen path.
    let scale = b.j.norm();
    gram(&b.jt, m, n, &mut s.g);
    sym_eigenvalues(&mut s.g, &mut s.lam, &mut s.d, m);
    let (rank, sigma_min, damping) = policy_weights(pinv, &mut s.lam, m, scale);
    let truncated = matches!(*pinv, PinvPolicy::Svd { threshold } if sigma_min <= threshold);
    if rank < m || damping != 0.0 || truncated {
        strict_level_eigen(b, pinv, s, lo);
        return;
    }
    // J̃ᵀ = Q R
    {
        let a = s.qr.as_mut_slice();
        for i in 0..m {
            for c in 0..n {
                a[i * n + c] = b.jt[(i, c)];
            }
        }
    }
    householder_qr(s.qr.as_mut_slice(), n, m, s.beta.as_mut_slice());
    lo.rank = m;
    lo.sigma_min = sigma_min;
    lo.damping = 0.0;
    householder_q(s.qr.as_slice(), n, m, s.beta.as_slice(), s.q.as_mut_slice());
    let (r, q) = (s.qr.as_slice(), s.q.as_slice());
    // (S2) δ = a − J q̈_{k−1}; Rᵀ z = δ; q̈ += Q z = J̃^# δ
    for i in 0..m {
        let mut v = b.a[i];
        for c in 0..n {
            v -= b.j[(i, c)] * s.qdd[c];
        }
        for k in 0..i {
            v -= r[i * n + k] * s.y[k];
        }
        s.y[i] = v / r[i * n + i];
    }
    for i in 0..m {
        let zi = s.y[i];
        for c in 0..n {
            s.qdd[c] += q[i * n + c] * zi;
        }
    }
    // (S3) P −= J̃^# J̃ = Q Qᵀ
    for c in 0..n {
        for r in 0..=c {
            let mut v = 0.0;
            for i in 0..m {
                v += q[i * n + r] * q[i * n + c];
            }
            s.p[(r, c)] -= v;
            if r != c {
                s.p[(c, r)] -= v;
            }
        }
    }
}

/// One strict level, (S1)–(S3), through the eigen-decomposition `J̃ J̃ᵀ = V Λ Vᵀ`: any policy,
/// any rank (`J̃` already in `b.jt`).
fn strict_level_eigen(b: &mut LevelBuf, pinv: &PinvPolicy, s: &mut Scratch, lo: &mut LevelOutput) {
    let (m, n) = (b.m, b.j.ncols());
    gram(&b.jt, m, n, &mut s.g);
    sym_eigen(&mut s.g, &mut s.v, &mut s.lam, m);
    let scale = b.j.norm();
    for i in 0..m {
        s.raw[i] = s.lam[i];
    }
    let (rank, sigma_min, damping) = policy_weights(pinv, &mut s.lam, m, scale);
    lo.rank = rank;
    lo.sigma_min = sigma_min;
    lo.damping = damping;
    lo.exact = rank == m && damping == 0.0 && (0..m).all(|i| s.lam[i] > 0.0);
    // u_i = J̃ᵀ v_i / σ_i (orthonormal: J̃ = Σ σ_i v_i u_iᵀ), rows of s.bj; c_i = w_i λ_i.
    for i in 0..m {
        let l = s.raw[i];
        let sig = l.max(0.0).sqrt();
        let w = s.lam[i];
        let inv = if w > 0.0 && sig > 0.0 { 1.0 / sig } else { 0.0 };
        for c in 0..n {
            let mut v = 0.0;
            for r in 0..m {
                v += b.jt[(r, c)] * s.v[(r, i)];
            }
            s.bj[(i, c)] = v * inv;
        }
        // (S2) δ = a − J q̈_{k−1} (below), coefficient of u_i: w_i σ_i (v_iᵀ δ)
        s.y[i] = w * sig;
        s.tmp[i] = w * l.max(0.0);
    }
    // (S2) δ = a − J q̈_{k−1}; q̈ += Σ_i u_i w_i σ_i (v_iᵀ δ) = J̃^# δ
    for i in 0..m {
        let mut v = b.a[i];
        for c in 0..n {
            v -= b.j[(i, c)] * s.qdd[c];
        }
        s.d[i] = v;
    }
    for i in 0..m {
        let mut vd = 0.0;
        for r in 0..m {
            vd += s.v[(r, i)] * s.d[r];
        }
        let coef = s.y[i] * vd;
        if coef != 0.0 {
            for c in 0..n {
                s.qdd[c] += coef * s.bj[(i, c)];
            }
        }
    }
    // (S3) P −= J̃^# J̃ = Σ_i w_i λ_i u_i u_iᵀ
    for i in 0..m {
        let ci = s.tmp[i];
        if ci == 0.0 {
            continue;
        }
        for r in 0..n {
            let ur = ci * s.bj[(i, r)];
            for c in 0..n {
                s.p[(r, c)] -= ur * s.bj[(i, c)];
            }
        }
    }
}

/// The policy of the weighted mode's one `H^#` (module docs): damped if any level is, else
/// svd if any level is, else exact, with the largest parameters among those levels.
fn weighted_policy(levels: &[Level]) -> PinvPolicy {
    let mut damped: Option<(f64, f64)> = None;
    let mut svd: Option<f64> = None;
    for l in levels {
        match l.pinv {
            PinvPolicy::Damped { threshold, max_damping } => {
                let (t, d) = damped.unwrap_or((0.0, 0.0));
                damped = Some((t.max(threshold), d.max(max_damping)));
            }
            PinvPolicy::Svd { threshold } => svd = Some(svd.unwrap_or(0.0).max(threshold)),
            PinvPolicy::Exact => {}
        }
    }
    match (damped, svd) {
        (Some((threshold, max_damping)), _) => PinvPolicy::Damped { threshold, max_damping },
        (None, Some(threshold)) => PinvPolicy::Svd { threshold },
        (None, None) => PinvPolicy::Exact,
    }
}

/// Weighted mode: `q̈ = H^# b`, `P = I − H^# H`.
fn weighted(levels: &[Level], bufs: &[LevelBuf], s: &mut Scratch, outs: &mut [LevelOutput]) {
    let n = s.qdd.len();
    // H (n×n) into s.g, b into s.d; per-level rank and σ_min of J_k.
    for r in 0..n {
        s.d[r] = 0.0;
        for c in 0..n {
            s.g[(r, c)] = 0.0;
        }
    }
    for (k, (l, b)) in levels.iter().zip(bufs).enumerate() {
        let w = l.weight;
        for i in 0..b.m {
            for r in 0..n {
                s.d[r] += w * b.j[(i, r)] * b.a[i];
                for c in 0..n {
                    s.g[(r, c)] += w * b.j[(i, r)] * b.j[(i, c)];
                }
            }
        }
        // Diagnostics of J_k alone: eigenvalues of J_k J_kᵀ in s.b / s.bj scratch.
        let m = b.m;
        let mut gk = std::mem::take(&mut s.b);
        gram(&b.j, m, n, &mut gk);
        let mut vk = std::mem::take(&mut s.v);
        sym_eigen(&mut gk, &mut vk, &mut s.y, m);
        let (rank, sigma_min, _) = policy_weights(&PinvPolicy::Exact, &mut s.y, m, b.j.norm());
        outs[k].rank = rank;
        outs[k].sigma_min = sigma_min;
        outs[k].damping = 0.0;
        outs[k].exact = false;
        s.b = gk;
        s.v = vk;
    }
    let mut h_scale = 0.0;
    for r in 0..n {
        h_scale += s.g[(r, r)];
    }
    sym_eigen(&mut s.g, &mut s.v, &mut s.lam, n);
    for i in 0..n {
        s.tmp[i] = s.lam[i];
    }
    let floor = (RANK_RCOND * h_scale.max(0.0).sqrt()).max(RANK_ATOL).powi(2);
    // σ_min of W^{1/2} J: the r-th largest eigenvalue of H, r = min(n, Σ m_k) (ties by index).
    let r = bufs.iter().map(|b| b.m).sum::<usize>().min(n);
    let mut lr = 0.0;
    for i in 0..n {
        let above = (0..n).filter(|&j| s.lam[j] > s.lam[i] || (s.lam[j] == s.lam[i] && j < i)).count();
        if above + 1 == r {
            lr = s.lam[i];
        }
    }
    let policy = weighted_policy(levels);
    let (_, _, damping) = policy_weights_at(&policy, &mut s.lam, n, h_scale.max(0.0).sqrt(), lr.max(0.0).sqrt());
    for o in outs.iter_mut() {
        o.damping = damping;
    }
    weighted_inverse(s, n);
    // q̈ = B b
    for r in 0..n {
        let mut v = 0.0;
        for c in 0..n {
            v += s.b[(r, c)] * s.d[c];
        }
        s.qdd[r] = v;
    }
    // P = I − V diag(w λ) Vᵀ: the projector onto the kernel of H (w λ = 1 on kept directions).
    for r in 0..n {
        for c in 0..n {
            let mut v = 0.0;
            for i in 0..n {
                let keep = if s.tmp[i] > floor { 1.0 } else { 0.0 };
                v += s.v[(r, i)] * keep * s.v[(c, i)];
            }
            s.p[(r, c)] = if r == c { 1.0 } else { 0.0 } - v;
        }
    }
}
