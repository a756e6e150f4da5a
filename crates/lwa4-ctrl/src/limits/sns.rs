//! Saturation in the null space (SNS) at acceleration level for the thesis's controller,
//! over general constraint rows: the joint box and the torque limits.
//!
//! Flacco, De Luca & Khatib, "Control of redundant robots under hard joint constraints:
//! saturation in the null space", IEEE T-RO 31(3), 2015 (§V, Algorithm 1 at acceleration
//! level; the multi-task form in §VI). The command of eq. 5.9 is
//! `q̈₀ = J⁺ a + θ̈_N` (task `J q̈ = a`, `J` the 3×n position Jacobian, `θ̈_N` the subtask's
//! null-space acceleration, eq. 5.14). It must satisfy the constraint rows
//!
//! ```text
//! l ≤ C q̈ ≤ u,    C = [ I ; M ]                                                       (S0)
//! ```
//!
//! the box `q̈_min ≤ q̈ ≤ q̈_max` of [`super::bounds`] (B1–B3) and, when torque limits are
//! enforced, `τ = M q̈ + N_c ∈ [−τ̄, τ̄]` written as rows of `M` (B4, [`super::bounds::torque_bounds`]).
//! The paper saturates joints (rows of `I`); here a saturated row `c_kᵀ q̈ = v_k` is any row
//! of `C`, held as an equality constraint of higher priority than the task. With `C_S` the
//! saturated rows, `v_S` their values, `q̈_S = C_S⁺ v_S` and `P = I − C_S⁺ C_S` the projector
//! onto their null space (the paper's `W` when every saturated row is a joint):
//!
//! 1. If `q̈₀` satisfies every row it is returned **unchanged** (bitwise).
//! 2. **Subtask gives way** (task kept, `s = 1`):
//!
//!    ```text
//!    q̈ = q̈_S + (J P)⁺ (a − J q̈_S) + s_N (P − (J P)⁺ J P) θ̈_N                      (S1)
//!    ```
//!
//!    the paper's SNS solution `q̈ = (JW)⁺ s a + (I − (JW)⁺J) q̈_N` (its eq. for the
//!    acceleration level, §V) with the null-space preference `q̈_N = q̈_S + s_N θ̈_N`, scaled
//!    in the subtask instead of the task. At each iteration the largest feasible
//!    `s_N ∈ [0, 1]` is found (the paper's task scaling factor, applied to the subtask term);
//!    if it is below 1 the most critical row (the first to reach its bound as `s_N` grows)
//!    is saturated at that bound and the task re-solved in the null space of the saturated
//!    rows. The best `s_N` seen is kept; when `J P` loses rank (fewer than 3 directions
//!    left) or a row depends on the saturated ones, the best is used. `J q̈ = a` holds
//!    exactly in every iterate (`J (JP)⁺ = I` for full-rank `JP`), and every saturated row
//!    keeps its value (`C_S (JP)⁺ = 0`, `C_S P = 0`).
//! 3. **Task scaled** only if step 2 finds no feasible solution even with `s_N = 0`: the
//!    paper's Algorithm 1 with `θ̈_N` dropped,
//!    `q̈ = q̈_S + (J P)⁺ (s a − J q̈_S)`, `s ∈ [0, 1]` the largest feasible (S2),
//!    so `J q̈ = s a`: the task acceleration is shortened along its own direction.
//! 4. If that too fails (a state outside its limits, where even `q̈ = 0` is not in the
//!    box, or one the torque limits cannot brake in time), the command is infeasible
//!    (`s = s_N = 0`): `q̈₀` clipped to the box; if that breaks a torque row, `M q̈` is
//!    clamped into the torque rows and `q̈` solved from it (`M` positive definite: any
//!    torque is reachable) — torque first, since the drives saturate anyway; the box may
//!    then be left.
//!
//! Every feasible result is finally clipped to the box, which only removes rounding (the
//! property tests check the clip moves nothing beyond 1e-9 relative), so the command
//! satisfies every joint bound exactly; the torque rows hold to rounding, and the controller
//! aims the margin `ε` inside `τ̄` (B4), so the applied torque is inside the true limit.
//!
//! **Arithmetic.** The saturated rows are kept as an orthonormal basis `U` of their span
//! (classical Gram–Schmidt, twice: `C_S = L Uᵀ`), built one row at a time:
//! `P x = x − U (Uᵀ x)`, `q̈_S = Σ y_i u_i` with `y_k = (v_k − c_kᵀ q̈_S)/ρ_k`, `ρ_k` the
//! length of row `k` left after projection. A joint row meets unit vectors only, so every
//! product is exact and the iterates are bitwise the box-only SNS's (`P = W`).
//! `(JP)⁺ = P Jᵀ Ω`, `Ω` the weight of the controller's pseudo-inverse policy for
//! `(JP)(JP)ᵀ` ([`crate::pinv::weights`]). All buffers are allocated once ([`Sns::new`]);
//! a step with `k` saturations costs `O(k n²)` — dense 7×7 arithmetic, no solver.
//!
//! **Cost.** Nothing unchanged is recomputed, and every shortcut gives the plain
//! computation's numbers bitwise: `J P` is updated by one rank-one term per saturated row
//! (`J P ← J P − (J u) uᵀ`, for a joint row its column zeroed); while every saturated row is
//! a joint row, `P x` zeroes entries instead of projecting; the `Ω` of a set of saturated
//! rows is formed once per solve and reused by the second stage (S2) while it saturates the
//! first stage's (S1) rows in the same order; the rank test of `(JP)(JP)ᵀ` and `Ω` are read
//! off its determinant and 2×2 minors when those decide them, without its eigenvalues
//! (`rank_decided`); `M fixed`, `M dir` are formed only when the bound
//! `(Σ_c |M_rc|)(‖fixed‖_∞ + ‖dir‖_∞)` does not prove every torque row clear; and the scale
//! scan divides only for the quotients that can bind.
//!
//! **Why not a QP.** A dense QP (e.g. `clarabel`, interior point) would solve
//! `min ‖q̈ − q̈₀‖` under (S0) exactly as well, but iterates to a tolerance (its answer
//! moves with the solver's settings and is not bitwise `q̈₀` when `q̈₀` is feasible), costs
//! tens of µs per step, and has no notion of the priorities task > subtask that SNS keeps
//! by construction; SNS is a finite sequence of at most `n` projections, deterministic to
//! the bit. The price: its greedy saturation order can miss a feasible set a QP would find,
//! or scale more than needed — rarely, and measured against a QP by the property tests and
//! the Python check (docs/design.md §13).

use lwa4_kin::math::{Jacobian, Mat3, Vec3};
use nalgebra::{DMatrix, DVector};

use super::bounds::{AccelerationBounds, TorqueBounds};
use crate::pinv::{PinvPolicy, inverse_spd, symmetric_eigenvalues3, weights_given};

/// Below this `λ_min/λ_max` of `(JP)(JP)ᵀ` (`σ_min/σ_max < 10⁻⁴`), `J P` is taken as
/// rank-deficient: saturating on towards a singular `J P` would ask huge accelerations of
/// the directions left, so SNS stops there and uses the best scaling found.
const RANK_RCOND: f64 = 1e-8;

/// A row whose length left after projection on the saturated rows' null space is below
/// this fraction of its own depends on them (its value is already fixed, and the new basis
/// vector's rounding would grow like the inverse of that fraction): SNS stops there.
pub(super) const ROW_RCOND: f64 = 1e-3;

/// The rank test of `A = (JP)(JP)ᵀ` is decided without its eigenvalues when
/// `det A / c₂` (`c₂` the sum of the principal 2×2 minors) is clearly above
/// `DECIDED_ABOVE · tr A` or, times 3, clearly below `DECIDED_BELOW · tr A / 3` (see
/// [`rank_decided`]); in between (and when `c₂` is at rounding level) they are computed.
const DECIDED_ABOVE: f64 = 2.0 * RANK_RCOND;
const DECIDED_BELOW: f64 = 0.5 * RANK_RCOND;

/// What the last [`Sns::solve`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnsReport {
    /// Task scaling `s ∈ [0, 1]` (1: the task is met in full).
    pub task_scale: f64,
    /// Subtask scaling `s_N ∈ [0, 1]` (1: the subtask is met in full on the free joints).
    pub subtask_scale: f64,
    /// Constraint rows saturated at a bound (joints and torques).
    pub saturated: usize,
    /// Of those, torque rows.
    pub saturated_torques: usize,
    /// False when no command keeping even a scaled task exists (step 4).
    pub feasible: bool,
}

impl SnsReport {
    /// The report of an unconstrained command: nothing scaled or saturated.
    pub const UNCONSTRAINED: SnsReport =
        SnsReport { task_scale: 1.0, subtask_scale: 1.0, saturated: 0, saturated_torques: 0, feasible: true };

    /// The report of step 4: no command keeps even a scaled task.
    pub const INFEASIBLE: SnsReport =
        SnsReport { task_scale: 0.0, subtask_scale: 0.0, saturated: 0, saturated_torques: 0, feasible: false };
}

/// Which term of (S1)/(S2) is scaled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scaled {
    Subtask,
    Task,
}

/// The rows (S0) of one solve: the box, and the mass matrix with the torque bounds (also
/// the rows (M0) of the multi-task form, `stack_sns.rs`).
#[derive(Clone, Copy)]
pub(super) struct Rows<'a> {
    pub(super) bounds: &'a AccelerationBounds,
    pub(super) torque: Option<(&'a DMatrix<f64>, &'a TorqueBounds)>,
}

impl Rows<'_> {
    /// `n` box rows, and `n` torque rows if there are torque bounds.
    pub(super) fn count(&self, n: usize) -> usize {
        if self.torque.is_some() { 2 * n } else { n }
    }

    /// `(l_r, u_r)` of row `r`.
    pub(super) fn limits(&self, r: usize, n: usize) -> (f64, f64) {
        match self.torque {
            Some((_, t)) if r >= n => (t.lower[r - n], t.upper[r - n]),
            _ => (self.bounds.lower[r], self.bounds.upper[r]),
        }
    }
}

/// SNS buffers for an `n`-joint robot. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct Sns {
    /// Which rows of (S0) are saturated (length 2n).
    saturated: Vec<bool>,
    /// Orthonormal basis of the saturated rows (columns `0..k`).
    basis: DMatrix<f64>,
    /// Its size `k`.
    k: usize,
    /// True while every saturated row is a joint row: the basis is then `k` unit vectors
    /// `e_r` (`r = joints[i]`), `P x` zeroes those entries of `x` and `J P` those columns of
    /// `J` — what the general products give, exactly, at a fraction of their cost.
    unit: bool,
    /// The joint of each unit basis vector (first `k` used while `unit`).
    joints: Vec<usize>,
    /// `q̈_S = C_S⁺ v_S`.
    qs: DVector<f64>,
    /// The position rows of `J` (3 per column, column-major), copied once per solve.
    jpos: Vec<f64>,
    /// `J P`, likewise: updated by one rank-one term per saturated row
    /// (`J P ← J P − (J u)(u)ᵀ`, `u` the new basis vector), not recomputed.
    jp: Vec<f64>,
    /// The rows saturated so far in this solve's first stage that reached them, in order
    /// (`seq[..seq_len]`), and `omegas[k]` the `Ω` (None: `J P` rank-deficient) of `J P`
    /// after the first `k` of them (`k < omega_len`). `J P`, hence `Ω`, depends on the rows
    /// only, not on their values: the second stage (S2) reuses `Ω` while it saturates the
    /// same rows in the same order as the first (S1), instead of re-forming it.
    seq: Vec<usize>,
    seq_len: usize,
    omegas: Vec<Option<Mat3>>,
    omega_len: usize,
    /// This stage has saturated `seq[..k]` so far (it may read and extend the cache).
    on_prefix: bool,
    /// Scratch: a row of `C`, its projection, `P θ̈_N`.
    row: DVector<f64>,
    proj: DVector<f64>,
    pb: DVector<f64>,
    /// The iterate `fixed + s·dir` and `M fixed`, `M dir`.
    fixed: DVector<f64>,
    dir: DVector<f64>,
    m_fixed: DVector<f64>,
    m_dir: DVector<f64>,
    /// `Σ_c |M_rc|` of every torque row, once per solve: `|(M x)_r| ≤ (Σ_c |M_rc|) ‖x‖_∞`.
    m_abs: DVector<f64>,
    /// This iteration's torque rows are all strictly inside their bounds for every scale
    /// in `[0, 1]` by that bound, so `M fixed`, `M dir` were not formed (see [`Sns::scale`]).
    torque_clear: bool,
    /// The best iterate seen: fixed, dir, scale, saturated rows and torque rows.
    best_fixed: DVector<f64>,
    best_dir: DVector<f64>,
    best: Option<(f64, usize, usize)>,
    /// Step 4's Cholesky factor of `M`.
    chol: DMatrix<f64>,
}

impl Sns {
    /// Buffers for `n` joints.
    pub fn new(n: usize) -> Sns {
        let z = || DVector::zeros(n);
        Sns {
            saturated: vec![false; 2 * n],
            basis: DMatrix::zeros(n, n),
            k: 0,
            unit: true,
            joints: vec![0; n],
            qs: z(),
            jpos: vec![0.0; 3 * n],
            jp: vec![0.0; 3 * n],
            seq: vec![0; n],
            seq_len: 0,
            omegas: vec![None; n + 1],
            omega_len: 0,
            on_prefix: true,
            row: z(),
            proj: z(),
            pb: z(),
            fixed: z(),
            dir: z(),
            m_fixed: z(),
            m_dir: z(),
            m_abs: z(),
            torque_clear: false,
            best_fixed: z(),
            best_dir: z(),
            best: None,
            chol: DMatrix::zeros(n, n),
        }
    }

    /// Keeps `qdd` (on entry the unconstrained `q̈₀ = J⁺a + θ̈_N`) inside the joint box
    /// `bounds`: steps 1–4 of the [module docs](self) for the position rows of `j`, task
    /// acceleration `a`, subtask acceleration `b = θ̈_N` and the controller's pseudo-inverse
    /// `policy`. Allocation-free.
    pub fn solve(
        &mut self,
        j: &Jacobian,
        a: &Vec3,
        b: &DVector<f64>,
        bounds: &AccelerationBounds,
        policy: &PinvPolicy,
        qdd: &mut DVector<f64>,
    ) -> SnsReport {
        self.solve_rows(j, a, b, Rows { bounds, torque: None }, policy, qdd)
    }

    /// [`Sns::solve`] with the torque rows too: `torque.lower ≤ mass q̈ ≤ torque.upper`
    /// (B4, `mass` the controller's `M`), so `τ = M q̈ + N_c` stays within the effort
    /// limits. Allocation-free.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_with_torque(
        &mut self,
        j: &Jacobian,
        a: &Vec3,
        b: &DVector<f64>,
        bounds: &AccelerationBounds,
        mass: &DMatrix<f64>,
        torque: &TorqueBounds,
        policy: &PinvPolicy,
        qdd: &mut DVector<f64>,
    ) -> SnsReport {
        self.solve_rows(j, a, b, Rows { bounds, torque: Some((mass, torque)) }, policy, qdd)
    }

    fn solve_rows(
        &mut self,
        j: &Jacobian,
        a: &Vec3,
        b: &DVector<f64>,
        rows: Rows<'_>,
        policy: &PinvPolicy,
        qdd: &mut DVector<f64>,
    ) -> SnsReport {
        // Step 1: q̈₀ inside every row (S0) is the answer, bitwise.
        let inside_torque = match rows.torque {
            None => true,
            Some((m, t)) => {
                mat_vec(m, qdd.as_slice(), self.m_fixed.as_mut_slice());
                t.contains(self.m_fixed.as_slice())
            }
        };
        if inside_torque && rows.bounds.contains(qdd.as_slice()) {
            return SnsReport::UNCONSTRAINED;
        }
        let n = self.qs.len();
        for c in 0..n {
            for r in 0..3 {
                self.jpos[3 * c + r] = j[(r, c)];
            }
        }
        self.seq_len = 0;
        self.omega_len = 0;
        if let Some((m, _)) = rows.torque {
            for (r, s) in self.m_abs.as_mut_slice().iter_mut().enumerate() {
                *s = (0..n).map(|c| m[(r, c)].abs()).sum();
            }
        }
        // Steps 2 and 3.
        let report = if let Some(r) = self.iterate(Scaled::Subtask, a, b, rows, policy, qdd) {
            r
        } else if let Some(r) = self.iterate(Scaled::Task, a, b, rows, policy, qdd) {
            r
        } else {
            // Step 4: the box, then the torque rows first: M q̈ clamped into them and q̈
            // re-solved from it (Cholesky of M, in place), so the torque holds whatever the box.
            clip(rows.bounds, qdd);
            if let Some((m, t)) = rows.torque {
                mat_vec(m, qdd.as_slice(), self.m_fixed.as_mut_slice());
                if !t.contains(self.m_fixed.as_slice()) {
                    for c in 0..qdd.len() {
                        self.m_fixed[c] = self.m_fixed[c].clamp(t.lower[c], t.upper[c]);
                    }
                    self.chol.copy_from(m);
                    if cholesky_solve(&mut self.chol, &mut self.m_fixed) {
                        qdd.copy_from(&self.m_fixed);
                    }
                }
            }
            return SnsReport::INFEASIBLE;
        };
        clip(rows.bounds, qdd);
        report
    }

    /// One SNS run scaling `which`; writes the command into `qdd` and returns the report,
    /// or None when no feasible scale was found.
    fn iterate(
        &mut self,
        which: Scaled,
        a: &Vec3,
        b: &DVector<f64>,
        rows: Rows<'_>,
        policy: &PinvPolicy,
        qdd: &mut DVector<f64>,
    ) -> Option<SnsReport> {
        let n = self.qs.len();
        self.saturated.fill(false);
        self.k = 0;
        self.unit = true;
        self.qs.fill(0.0);
        self.jp.copy_from_slice(&self.jpos);
        self.best = None;
        self.on_prefix = true;
        let mut torques = 0;
        for _ in 0..=n {
            let Some(w) = self.null_space_weight(policy) else { break };
            self.terms(which, &w, a, b);
            let (scale, critical) = self.scale(rows);
            if let Some(s) = scale {
                if s >= 1.0 {
                    self.finish(1.0, qdd);
                    return Some(self.report(which, 1.0, self.k, torques));
                }
                if self.best.is_none_or(|(b, _, _)| s > b) {
                    self.best = Some((s, self.k, torques));
                    self.best_fixed.copy_from(&self.fixed);
                    self.best_dir.copy_from(&self.dir);
                }
            }
            // Saturate the most critical row at the bound it crosses at full scale.
            let Some(r) = critical.or_else(|| self.most_violating(rows)) else { break };
            let (l, u) = rows.limits(r, n);
            let k = self.k;
            if !self.saturate(r, l, u, rows) {
                break;
            }
            if self.on_prefix {
                if k < self.seq_len {
                    self.on_prefix = self.seq[k] == r;
                } else {
                    self.seq[k] = r;
                    self.seq_len = k + 1;
                }
            }
            self.saturated[r] = true;
            torques += usize::from(r >= n);
        }
        let (s, k, t) = self.best?;
        self.fixed.copy_from(&self.best_fixed);
        self.dir.copy_from(&self.best_dir);
        self.finish(s, qdd);
        Some(self.report(which, s, k, t))
    }

    /// `qdd = fixed + s·dir`.
    fn finish(&self, s: f64, qdd: &mut DVector<f64>) {
        for ((q, f), d) in qdd.as_mut_slice().iter_mut().zip(self.fixed.as_slice()).zip(self.dir.as_slice()) {
            *q = f + s * d;
        }
    }

    fn report(&self, which: Scaled, s: f64, saturated: usize, saturated_torques: usize) -> SnsReport {
        match which {
            Scaled::Subtask => {
                SnsReport { task_scale: 1.0, subtask_scale: s, saturated, saturated_torques, feasible: true }
            }
            Scaled::Task => {
                SnsReport { task_scale: s, subtask_scale: 0.0, saturated, saturated_torques, feasible: true }
            }
        }
    }

    /// Row `r` of `C` (S0) into `self.row`.
    fn load_row(&mut self, r: usize, rows: Rows<'_>) {
        let n = self.row.len();
        match rows.torque {
            Some((m, _)) if r >= n => {
                for c in 0..n {
                    self.row[c] = m[(r - n, c)];
                }
            }
            _ => {
                self.row.fill(0.0);
                self.row[r] = 1.0;
            }
        }
    }

    /// Saturates row `r` of (S0) at the bound it crosses at full scale (its value at
    /// `fixed + dir` clamped into `[l, u]`): a new basis vector `u`, `q̈_S ← q̈_S + y u` with
    /// `y = (v − rowᵀ q̈_S)/ρ`, and `J P ← J P − (J u) uᵀ`. False when the row depends on
    /// the saturated ones or no direction would be left for the task.
    fn saturate(&mut self, r: usize, l: f64, u: f64, rows: Rows<'_>) -> bool {
        let n = self.row.len();
        if self.k + 3 > n {
            return false;
        }
        let k = self.k;
        if self.unit && r < n {
            // A joint row on unit vectors: u = e_r, ρ = 1, J P loses column r (the numbers
            // of the general branch below for these vectors, without their products).
            let v = (self.fixed[r] + self.dir[r]).clamp(l, u);
            let y = v - self.qs[r];
            let col = &mut self.basis.as_mut_slice()[k * n..(k + 1) * n];
            col.fill(0.0);
            col[r] = 1.0;
            self.qs[r] += y;
            self.joints[k] = r;
            self.jp[3 * r..3 * r + 3].fill(0.0);
            self.k += 1;
            return true;
        }
        self.load_row(r, rows);
        let row = self.row.as_slice();
        let v = (dot(row, self.fixed.as_slice()) + dot(row, self.dir.as_slice())).clamp(l, u);
        let norm = dot(row, row).sqrt();
        let (basis, rest) = self.basis.as_mut_slice().split_at_mut(k * n);
        let proj = self.proj.as_mut_slice();
        let pb = self.pb.as_mut_slice();
        project_with(basis, k, self.unit.then_some(&self.joints[..k]), row, pb);
        // Second pass: the projection of the projection.
        project_with(basis, k, self.unit.then_some(&self.joints[..k]), pb, proj);
        let rho = dot(proj, proj).sqrt();
        if rho.partial_cmp(&(ROW_RCOND * norm)) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let y = (v - dot(row, self.qs.as_slice())) / rho;
        let col = &mut rest[..n];
        for c in 0..n {
            let u = proj[c] / rho;
            col[c] = u;
            self.qs[c] += y * u;
        }
        // J P ← J P − (J u) uᵀ: the terms of J P = J − (J U) Uᵀ, one basis vector at a time.
        let mut ju = [0.0; 3];
        for (v, u) in self.jpos.chunks_exact(3).zip(col.iter()) {
            for (x, j) in ju.iter_mut().zip(v) {
                *x += j * u;
            }
        }
        for (v, u) in self.jp.chunks_exact_mut(3).zip(col.iter()) {
            for (p, x) in v.iter_mut().zip(&ju) {
                *p -= x * u;
            }
        }
        self.unit = false;
        self.k += 1;
        true
    }

    /// `Ω` with `(JP)⁺ = (JP)ᵀ Ω` under `policy` for the current `J P`, or None when `J P`
    /// has rank < 3. The eigenvalues of `(JP)(JP)ᵀ` serve both the rank test and the
    /// policy; while the stage saturates the rows of the first, its `Ω` is reused.
    fn null_space_weight(&mut self, policy: &PinvPolicy) -> Option<Mat3> {
        let n = self.qs.len();
        if self.k + 3 > n {
            return None;
        }
        let k = self.k;
        if self.on_prefix && k < self.omega_len {
            return self.omegas[k];
        }
        let (mut a00, mut a01, mut a02, mut a11, mut a12, mut a22) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for v in self.jp.chunks_exact(3) {
            a00 += v[0] * v[0];
            a01 += v[0] * v[1];
            a02 += v[0] * v[2];
            a11 += v[1] * v[1];
            a12 += v[1] * v[2];
            a22 += v[2] * v[2];
        }
        let a = Mat3::new(a00, a01, a02, a01, a11, a12, a02, a12, a22);
        let w = match omega_decided(policy, &a) {
            Some(w) => w,
            None => {
                let lam = symmetric_eigenvalues3(&a);
                if lam[0].partial_cmp(&(RANK_RCOND * lam[2])) != Some(std::cmp::Ordering::Greater) {
                    None
                } else {
                    weights_given(policy, &a, &lam).ok().map(|pw| pw.w)
                }
            }
        };
        if self.on_prefix && k == self.omega_len {
            self.omegas[k] = w;
            self.omega_len = k + 1;
        }
        w
    }

    /// The fixed and scaled parts of (S1) or (S2) for the current saturated rows.
    fn terms(&mut self, which: Scaled, w: &Mat3, a: &Vec3, b: &DVector<f64>) {
        let n = self.qs.len();
        let mut j_qs = Vec3::zeros();
        for (v, q) in self.jpos.chunks_exact(3).zip(self.qs.as_slice()) {
            j_qs += Vec3::new(v[0], v[1], v[2]) * *q;
        }
        let joints = self.unit.then_some(&self.joints[..self.k]);
        let basis = &self.basis.as_slice()[..self.k * n];
        match which {
            Scaled::Subtask => {
                // fixed = q̈_S + (JP)⁺ (a − J q̈_S);  dir = P θ̈_N − (JP)⁺ (J P θ̈_N)   (S1)
                project_with(basis, self.k, joints, b.as_slice(), self.pb.as_mut_slice());
                let mut jp_b = Vec3::zeros();
                for (v, p) in self.jp.chunks_exact(3).zip(self.pb.as_slice()) {
                    jp_b += Vec3::new(v[0], v[1], v[2]) * *p;
                }
                let y = w * (a - j_qs);
                let z = w * jp_b;
                pinv_term(&self.jp, basis, self.k, joints, &y, self.row.as_mut_slice(), self.proj.as_mut_slice());
                for c in 0..n {
                    self.fixed[c] = self.qs[c] + self.proj[c];
                }
                pinv_term(&self.jp, basis, self.k, joints, &z, self.row.as_mut_slice(), self.proj.as_mut_slice());
                for c in 0..n {
                    self.dir[c] = self.pb[c] - self.proj[c];
                }
            }
            Scaled::Task => {
                // fixed = q̈_S − (JP)⁺ (J q̈_S);  dir = (JP)⁺ a                          (S2)
                let y = w * j_qs;
                let z = w * a;
                pinv_term(&self.jp, basis, self.k, joints, &y, self.row.as_mut_slice(), self.proj.as_mut_slice());
                for c in 0..n {
                    self.fixed[c] = self.qs[c] - self.proj[c];
                }
                pinv_term(&self.jp, basis, self.k, joints, &z, self.row.as_mut_slice(), self.dir.as_mut_slice());
            }
        }
    }

    /// The largest feasible scale over every unsaturated row of (S0), and the row that
    /// limits it.
    ///
    /// The torque rows are formed (`M fixed`, `M dir`: two `n×n` products) only when one of
    /// them may bind: with `X = ‖fixed‖_∞ + ‖dir‖_∞`, every `|(M (fixed + s·dir))_r| ≤
    /// (Σ_c |M_rc|) X` for `s ∈ [0, 1]`; if that is inside `(l_r, u_r)` (with a margin far
    /// above the products' rounding) for every unsaturated torque row, none of them can
    /// limit the scale or be the most violated, and the scan's answer is the same without
    /// them.
    fn scale(&mut self, rows: Rows<'_>) -> (Option<f64>, Option<usize>) {
        let n = self.qs.len();
        let mut scan = ScaleScan::new();
        scan.rows(&self.fixed, &self.dir, &rows.bounds.lower, &rows.bounds.upper, &self.saturated[..n], 0);
        self.torque_clear = false;
        if let Some((_, t)) = rows.torque {
            // ‖fixed‖_∞ + ‖dir‖_∞ (a NaN entry, which `f64::max` skips, rules the bound out).
            let inf = |x: &DVector<f64>| x.as_slice().iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let finite = self.fixed.iter().chain(self.dir.iter()).all(|v| v.is_finite());
            let x = (inf(&self.fixed) + inf(&self.dir)) * (1.0 + 1e-9);
            self.torque_clear = finite
                && (0..n).all(|r| {
                    self.saturated[n + r] || {
                        let reach = self.m_abs[r] * x;
                        reach < -t.lower[r] && reach < t.upper[r]
                    }
                });
        }
        if let Some((m, t)) = rows.torque
            && !self.torque_clear
        {
            mat_vec2(
                m,
                (self.fixed.as_slice(), self.dir.as_slice()),
                (self.m_fixed.as_mut_slice(), self.m_dir.as_mut_slice()),
            );
            scan.rows(&self.m_fixed, &self.m_dir, &t.lower, &t.upper, &self.saturated[n..], n);
        }
        scan.result()
    }

    /// The unsaturated row that `fixed + dir` exceeds the most, measured as the distance in
    /// `q̈` (the excess over the row's length), if any.
    fn most_violating(&mut self, rows: Rows<'_>) -> Option<usize> {
        let n = self.qs.len();
        let mut worst: Option<(usize, f64)> = None;
        let count = if self.torque_clear { n } else { rows.count(n) };
        for r in 0..count {
            if self.saturated[r] {
                continue;
            }
            let (l, u, x) = if r < n {
                (rows.bounds.lower[r], rows.bounds.upper[r], self.fixed[r] + self.dir[r])
            } else {
                let (_, t) = rows.torque?;
                (t.lower[r - n], t.upper[r - n], self.m_fixed[r - n] + self.m_dir[r - n])
            };
            let over = (x - u).max(l - x);
            // The row's length only for a row that is exceeded (M is positive definite: > 0).
            if over > 0.0 {
                let excess = match rows.torque {
                    Some((m, _)) if r >= n => over / m.row(r - n).norm(),
                    _ => over,
                };
                if excess > 0.0 && worst.is_none_or(|(_, e)| excess > e) {
                    worst = Some((r, excess));
                }
            }
        }
        worst.map(|(r, _)| r)
    }
}

/// The rank test `λ_min > RANK_RCOND · λ_max` of a symmetric 3×3 `A` when it can be read
/// off `det A` and `c₂ = Σ` principal 2×2 minors, without the eigenvalues: `Some(true)`
/// holds, `Some(false)` fails, None undecided.
///
/// For a positive semi-definite `A`, `c₂ = λ₀λ₁ + λ₀λ₂ + λ₁λ₂ ∈ [λ₁λ₂, 3λ₁λ₂]` and
/// `det A = λ₀λ₁λ₂`, so `det A/c₂ ≤ λ₀ ≤ 3 det A/c₂`, and `tr A/3 ≤ λ₂ ≤ tr A`. With the
/// rounding of `det` and `c₂` bounded (`ε_d = 10⁻¹³ m³`, `ε_c = 10⁻¹³ m²`, `m = max |a_ij|`;
/// the cofactor expansion's six triple products sum to at most `6m³`, its rounding to below
/// `40 ε m³ < 10⁻¹⁴ m³`, `ε` the unit roundoff: a factor 10 to spare):
/// `(det − ε_d)/(c₂ + ε_c) > 2 · RANK_RCOND · tr A` proves the test holds and
/// `3 (det + ε_d)/(c₂ − ε_c) < 0.5 · RANK_RCOND · tr A/3` that it fails, each by a factor 2
/// that the eigenvalues' own rounding (`≲ 10⁻¹³ tr A`, [`symmetric_eigenvalues3`]) cannot
/// bridge. So the answer is the one the eigenvalues give; also returns the lower bound on
/// `λ₀` for the policy.
fn rank_decided(a: &Mat3) -> Option<(bool, f64)> {
    let (a00, a11, a22) = (a[(0, 0)], a[(1, 1)], a[(2, 2)]);
    let (a01, a02, a12) = (a[(0, 1)], a[(0, 2)], a[(1, 2)]);
    let tr = a00 + a11 + a22;
    let m = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let det = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02);
    let c2 = (a00 * a11 - a01 * a01) + (a00 * a22 - a02 * a02) + (a11 * a22 - a12 * a12);
    let (e_d, e_c) = (1e-13 * m * m * m, 1e-13 * m * m);
    // NaN-safe: every comparison below is false for NaN, and then nothing is decided.
    if !(tr > 0.0 && c2 - e_c > 1e-6 * m * m) {
        return None;
    }
    let lower = (det - e_d) / (c2 + e_c);
    if lower > DECIDED_ABOVE * tr {
        Some((true, lower))
    } else if 3.0 * (det + e_d) / (c2 - e_c) < DECIDED_BELOW * tr / 3.0 {
        Some((false, 0.0))
    } else {
        None
    }
}

/// `Ω` of `policy` for `A = (JP)(JP)ᵀ` when [`rank_decided`] settles the rank test and
/// the policy's `W` needs no eigenvalue: None when undecided, `Some(None)` for a
/// rank-deficient `A`, `Some(Some(W))` with the very `W` of [`crate::pinv::weights`] —
/// the exact policy's `A⁻¹`, and the damped policy's when `λ₀ ≥ 2 threshold²` (plus the
/// eigenvalues' rounding) so that no damping applies.
fn omega_decided(policy: &PinvPolicy, a: &Mat3) -> Option<Option<Mat3>> {
    let (full, lower) = rank_decided(a)?;
    if !full {
        return Some(None);
    }
    match *policy {
        PinvPolicy::Exact => Some(inverse_spd(a, 0.0).ok()),
        PinvPolicy::Damped { threshold, .. } if lower >= 2.0 * threshold * threshold + 1e-12 * a.trace() => {
            Some(inverse_spd(&(a + Mat3::from_diagonal_element(0.0)), 0.0).ok())
        }
        _ => None,
    }
}

/// `out = P x` for the basis `basis` (`k` columns of length `x.len()`, column-major):
/// `x − U (Uᵀ x)`, classical Gram–Schmidt (every coefficient from `x`). With `joints`
/// (every basis vector `e_r`, `r` listed) the same numbers by zeroing those entries.
fn project_with(basis: &[f64], k: usize, joints: Option<&[usize]>, x: &[f64], out: &mut [f64]) {
    match joints {
        Some(joints) => {
            out.copy_from_slice(x);
            for &r in joints {
                out[r] = 0.0;
            }
        }
        None => project_slices(basis, k, x, out),
    }
}

/// The general branch of [`project_with`].
fn project_slices(basis: &[f64], k: usize, x: &[f64], out: &mut [f64]) {
    let n = x.len();
    out.copy_from_slice(x);
    for u in basis[..k * n].chunks_exact(n) {
        let c = dot(u, x);
        for (o, u) in out.iter_mut().zip(u) {
            *o -= c * u;
        }
    }
}

/// `out = P (JP)ᵀ y` (= `(JP)⁺ x` for `y = Ω x`), `row` scratch. `P (JP)ᵀ = (JP)ᵀ` in exact
/// arithmetic; projecting once more removes what rounding leaves in the saturated rows'
/// span, which `Ω` amplifies (up to `1/RANK_RCOND`) near a rank loss of `J P`. For joint
/// rows it changes nothing (those columns of `J P` are exactly zero).
fn pinv_term(
    jp: &[f64],
    basis: &[f64],
    k: usize,
    joints: Option<&[usize]>,
    y: &Vec3,
    row: &mut [f64],
    out: &mut [f64],
) {
    for (r, v) in row.iter_mut().zip(jp.chunks_exact(3)) {
        *r = v[0] * y[0] + v[1] * y[1] + v[2] * y[2];
    }
    project_with(basis, k, joints, row, out);
}

/// `x · y`, summed in nalgebra's order for a dynamic vector (8 partial sums over blocks of
/// 8, then the rest in turn), so the numbers are those of `DVector::dot`.
#[inline]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let mut acc = [0.0; 8];
    let mut i = 0;
    while n - i >= 8 {
        for (l, a) in acc.iter_mut().enumerate() {
            *a += x[i + l] * y[i + l];
        }
        i += 8;
    }
    let mut res = 0.0;
    res += acc[0] + acc[4];
    res += acc[1] + acc[5];
    res += acc[2] + acc[6];
    res += acc[3] + acc[7];
    for l in i..n {
        res += x[l] * y[l];
    }
    res
}

/// `out = m x` (column by column, as nalgebra's `gemv`), `m` square of `x`'s size.
#[inline]
fn mat_vec(m: &DMatrix<f64>, x: &[f64], out: &mut [f64]) {
    let n = out.len();
    if n == 0 {
        return;
    }
    let data = m.as_slice();
    for (o, m) in out.iter_mut().zip(&data[..n]) {
        *o = m * x[0];
    }
    for (c, col) in data.chunks_exact(n).enumerate().skip(1) {
        let xc = x[c];
        for (o, m) in out.iter_mut().zip(col) {
            *o += m * xc;
        }
    }
}

/// [`mat_vec`] of two vectors in one pass over `m`: `(out.0, out.1) = (m x.0, m x.1)`.
#[inline]
fn mat_vec2(m: &DMatrix<f64>, x: (&[f64], &[f64]), out: (&mut [f64], &mut [f64])) {
    let n = out.0.len();
    let data = &m.as_slice()[..n * n];
    let (x0, x1) = (&x.0[..n], &x.1[..n]);
    let (o0, o1) = (&mut out.0[..n], &mut out.1[..n]);
    for (c, col) in data.chunks_exact(n.max(1)).enumerate() {
        let col = &col[..n];
        let (a, b) = (x0[c], x1[c]);
        if c == 0 {
            for i in 0..n {
                o0[i] = col[i] * a;
                o1[i] = col[i] * b;
            }
        } else {
            for i in 0..n {
                o0[i] += col[i] * a;
                o1[i] += col[i] * b;
            }
        }
    }
}

/// Solves `A x = b` in place for a symmetric positive-definite `A` (its lower triangle
/// becomes the Cholesky factor `L`, `b` becomes `x`); false (nothing usable) when `A` is
/// not positive definite. Allocation-free.
pub(super) fn cholesky_solve(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    let n = b.len();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut v = a[(i, j)];
            for k in 0..j {
                v -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = v / d;
        }
    }
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= a[(i, k)] * b[k];
        }
        b[i] = v / a[(i, i)];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= a[(k, i)] * b[k];
        }
        b[i] = v / a[(i, i)];
    }
    true
}

/// Clamps `x` into the box.
pub(super) fn clip(bounds: &AccelerationBounds, x: &mut DVector<f64>) {
    for ((x, l), u) in x.as_mut_slice().iter_mut().zip(bounds.lower.as_slice()).zip(bounds.upper.as_slice()) {
        *x = x.clamp(*l, *u);
    }
}

/// The paper's task scaling factor (T-RO 2015, §V): the largest `s ∈ [0, 1]` with
/// `lower ≤ fixed + s·dir ≤ upper` over every row scanned, and the row that limits it (the
/// first to reach a bound as `s` grows, when `s < 1`).
pub(super) struct ScaleScan {
    smin: f64,
    smax: f64,
    critical: Option<usize>,
    empty: bool,
}

impl ScaleScan {
    pub(super) fn new() -> ScaleScan {
        ScaleScan { smin: f64::NEG_INFINITY, smax: f64::INFINITY, critical: None, empty: false }
    }

    /// Scans the rows not `skip`ped (row `c` is reported as `offset + c`).
    pub(super) fn rows(
        &mut self,
        fixed: &DVector<f64>,
        dir: &DVector<f64>,
        lower: &DVector<f64>,
        upper: &DVector<f64>,
        skip: &[bool],
        offset: usize,
    ) {
        let n = fixed.len();
        let (fixed, dir) = (&fixed.as_slice()[..n], &dir.as_slice()[..n]);
        let (lower, upper, skip) = (&lower.as_slice()[..n], &upper.as_slice()[..n], &skip[..n]);
        for c in 0..n {
            if skip[c] {
                continue;
            }
            let (f, d, l, u) = (fixed[c], dir[c], lower[c], upper[c]);
            let lo = l - f;
            let up = u - f;
            // The row holds for `s ∈ [s_lo, s_hi]`. Only `s_lo > 0` can matter (the scale is
            // ≥ 0 anyway) and only `s_hi < 1` (it is ≤ 1, and a row is critical only below
            // 1). A correctly rounded `x/d` has the sign of `x/d`, and is ≥ 1 when
            // `x ≥ d > 0` or `x ≤ d < 0`: a quotient is formed only when it may be such a
            // bound, and `(s, critical)` is bitwise the full scan's, with fewer divisions.
            let (s_lo, s_hi) = if d > 0.0 {
                ((lo > 0.0).then(|| lo / d), (up < d).then(|| up / d))
            } else if d < 0.0 {
                ((up < 0.0).then(|| up / d), (lo > d).then(|| lo / d))
            } else if lo <= 0.0 && 0.0 <= up {
                continue;
            } else {
                self.empty = true;
                continue;
            };
            if let Some(s_lo) = s_lo {
                self.smin = self.smin.max(s_lo);
            }
            if let Some(s_hi) = s_hi
                && s_hi < self.smax
            {
                self.smax = s_hi;
                self.critical = Some(offset + c);
            }
        }
    }

    /// `(s, critical)`: None for `s` when no `s ∈ [0, 1]` is feasible; `critical` only when
    /// the bound is below 1 (and none when a row is infeasible at every `s`).
    pub(super) fn result(&self) -> (Option<f64>, Option<usize>) {
        if self.empty {
            return (None, None);
        }
        let s = self.smax.min(1.0);
        let ok = s >= 0.0 && s >= self.smin;
        (ok.then_some(s), if self.smax < 1.0 { self.critical } else { None })
    }
}
