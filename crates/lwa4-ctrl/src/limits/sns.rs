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
//! **Why not a QP.** A dense QP (e.g. `clarabel`, interior point) would solve
//! `min ‖q̈ − q̈₀‖` under (S0) exactly as well, but iterates to a tolerance (its answer
//! moves with the solver's settings and is not bitwise `q̈₀` when `q̈₀` is feasible), costs
//! tens of µs per step, and has no notion of the priorities task > subtask that SNS keeps
//! by construction; SNS is a finite sequence of at most `n` projections, deterministic to
//! the bit. The price: its greedy saturation order can miss a feasible set a QP would find,
//! or scale more than needed — rarely, and measured against a QP by the property tests and
//! the Python check (docs/design.md §13).

use lwa4_kin::math::{Jacobian, Mat3, Vec3};
use nalgebra::{DMatrix, DVector, Matrix3xX};

use super::bounds::{AccelerationBounds, TorqueBounds};
use crate::pinv::{PinvPolicy, symmetric_eigenvalues3, weights};

/// Below this `λ_min/λ_max` of `(JP)(JP)ᵀ` (`σ_min/σ_max < 10⁻⁴`), `J P` is taken as
/// rank-deficient: saturating on towards a singular `J P` would ask huge accelerations of
/// the directions left, so SNS stops there and uses the best scaling found.
const RANK_RCOND: f64 = 1e-8;

/// A row whose length left after projection on the saturated rows' null space is below
/// this fraction of its own depends on them (its value is already fixed, and the new basis
/// vector's rounding would grow like the inverse of that fraction): SNS stops there.
pub(super) const ROW_RCOND: f64 = 1e-3;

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

/// The rows (S0) of one solve: the box, and the mass matrix with the torque bounds.
#[derive(Clone, Copy)]
struct Rows<'a> {
    bounds: &'a AccelerationBounds,
    torque: Option<(&'a DMatrix<f64>, &'a TorqueBounds)>,
}

impl Rows<'_> {
    fn count(&self, n: usize) -> usize {
        if self.torque.is_some() { 2 * n } else { n }
    }

    /// `(l_r, u_r)` of row `r`.
    fn limits(&self, r: usize, n: usize) -> (f64, f64) {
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
    /// `q̈_S = C_S⁺ v_S`.
    qs: DVector<f64>,
    /// `J P`.
    jp: Matrix3xX<f64>,
    /// Scratch: a row of `C`, its projection, `P θ̈_N`.
    row: DVector<f64>,
    proj: DVector<f64>,
    pb: DVector<f64>,
    /// The iterate `fixed + s·dir` and `M fixed`, `M dir`.
    fixed: DVector<f64>,
    dir: DVector<f64>,
    m_fixed: DVector<f64>,
    m_dir: DVector<f64>,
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
            qs: z(),
            jp: Matrix3xX::zeros(n),
            row: z(),
            proj: z(),
            pb: z(),
            fixed: z(),
            dir: z(),
            m_fixed: z(),
            m_dir: z(),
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
                self.m_fixed.gemv(1.0, m, qdd, 0.0);
                t.contains(self.m_fixed.as_slice())
            }
        };
        if inside_torque && rows.bounds.contains(qdd.as_slice()) {
            return SnsReport::UNCONSTRAINED;
        }
        // Steps 2 and 3.
        let report = if let Some(r) = self.iterate(Scaled::Subtask, j, a, b, rows, policy, qdd) {
            r
        } else if let Some(r) = self.iterate(Scaled::Task, j, a, b, rows, policy, qdd) {
            r
        } else {
            // Step 4: the box, then the torque rows first: M q̈ clamped into them and q̈
            // re-solved from it (Cholesky of M, in place), so the torque holds whatever the box.
            clip(rows.bounds, qdd);
            if let Some((m, t)) = rows.torque {
                self.m_fixed.gemv(1.0, m, qdd, 0.0);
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
    #[allow(clippy::too_many_arguments)]
    fn iterate(
        &mut self,
        which: Scaled,
        j: &Jacobian,
        a: &Vec3,
        b: &DVector<f64>,
        rows: Rows<'_>,
        policy: &PinvPolicy,
        qdd: &mut DVector<f64>,
    ) -> Option<SnsReport> {
        let n = self.qs.len();
        self.saturated.fill(false);
        self.k = 0;
        self.qs.fill(0.0);
        self.best = None;
        let mut torques = 0;
        for _ in 0..=n {
            let Some(w) = self.null_space_weight(j, policy) else { break };
            self.terms(which, j, &w, a, b);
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
            self.load_row(r, rows);
            let v = (self.row.dot(&self.fixed) + self.row.dot(&self.dir)).clamp(l, u);
            if !self.saturate(v) {
                break;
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
        for c in 0..qdd.len() {
            qdd[c] = self.fixed[c] + s * self.dir[c];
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

    /// `self.proj = P x` for the current basis: `x − U (Uᵀ x)`, twice for a row that is
    /// to join the basis (classical Gram–Schmidt with re-orthogonalisation).
    fn project_into(basis: &DMatrix<f64>, k: usize, x: &DVector<f64>, out: &mut DVector<f64>) {
        out.copy_from(x);
        for i in 0..k {
            let u = basis.column(i);
            let c = u.dot(x);
            out.axpy(-c, &u, 1.0);
        }
    }

    /// Adds `self.row` at value `v` to the saturated rows: a new basis vector and
    /// `q̈_S ← q̈_S + y u` with `y = (v − rowᵀ q̈_S)/ρ`. False when the row depends on the
    /// saturated ones or no direction would be left for the task.
    fn saturate(&mut self, v: f64) -> bool {
        let n = self.row.len();
        if self.k + 3 > n {
            return false;
        }
        let norm = self.row.norm();
        Self::project_into(&self.basis, self.k, &self.row, &mut self.proj);
        // Second pass: the projection of the projection.
        self.pb.copy_from(&self.proj);
        Self::project_into(&self.basis, self.k, &self.pb, &mut self.proj);
        let rho = self.proj.norm();
        if rho.partial_cmp(&(ROW_RCOND * norm)) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let y = (v - self.row.dot(&self.qs)) / rho;
        for c in 0..n {
            let u = self.proj[c] / rho;
            self.basis[(c, self.k)] = u;
            self.qs[c] += y * u;
        }
        self.k += 1;
        true
    }

    /// `J P` into `self.jp` and `Ω` with `(JP)⁺ = (JP)ᵀ Ω` under `policy`, or None when
    /// `J P` has rank < 3.
    fn null_space_weight(&mut self, j: &Jacobian, policy: &PinvPolicy) -> Option<Mat3> {
        let n = self.qs.len();
        if self.k + 3 > n {
            return None;
        }
        for c in 0..n {
            for r in 0..3 {
                self.jp[(r, c)] = j[(r, c)];
            }
        }
        // J P = J − (J U) Uᵀ: for joint rows (unit u) it zeroes the saturated columns exactly.
        for i in 0..self.k {
            let u = self.basis.column(i);
            let mut ju = Vec3::zeros();
            for c in 0..n {
                ju += Vec3::new(j[(0, c)], j[(1, c)], j[(2, c)]) * u[c];
            }
            for c in 0..n {
                for r in 0..3 {
                    self.jp[(r, c)] -= ju[r] * u[c];
                }
            }
        }
        let mut a = Mat3::zeros();
        for c in 0..n {
            let v = Vec3::new(self.jp[(0, c)], self.jp[(1, c)], self.jp[(2, c)]);
            a += v * v.transpose();
        }
        let lam = symmetric_eigenvalues3(&a);
        if lam[0].partial_cmp(&(RANK_RCOND * lam[2])) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        weights(policy, &a).ok().map(|pw| pw.w)
    }

    /// The fixed and scaled parts of (S1) or (S2) for the current saturated rows.
    fn terms(&mut self, which: Scaled, j: &Jacobian, w: &Mat3, a: &Vec3, b: &DVector<f64>) {
        let n = self.qs.len();
        let mut j_qs = Vec3::zeros();
        for c in 0..n {
            j_qs += Vec3::new(j[(0, c)], j[(1, c)], j[(2, c)]) * self.qs[c];
        }
        match which {
            Scaled::Subtask => {
                // fixed = q̈_S + (JP)⁺ (a − J q̈_S);  dir = P θ̈_N − (JP)⁺ (J P θ̈_N)   (S1)
                Self::project_into(&self.basis, self.k, b, &mut self.pb);
                let mut jp_b = Vec3::zeros();
                for c in 0..n {
                    jp_b += self.jp_col(c) * self.pb[c];
                }
                let y = w * (a - j_qs);
                let z = w * jp_b;
                self.pinv_term(&y);
                for c in 0..n {
                    self.fixed[c] = self.qs[c] + self.proj[c];
                }
                self.pinv_term(&z);
                for c in 0..n {
                    self.dir[c] = self.pb[c] - self.proj[c];
                }
            }
            Scaled::Task => {
                // fixed = q̈_S − (JP)⁺ (J q̈_S);  dir = (JP)⁺ a                          (S2)
                let y = w * j_qs;
                let z = w * a;
                self.pinv_term(&y);
                for c in 0..n {
                    self.fixed[c] = self.qs[c] - self.proj[c];
                }
                self.pinv_term(&z);
                self.dir.copy_from(&self.proj);
            }
        }
    }

    /// `self.proj = P (JP)ᵀ y` (= `(JP)⁺ x` for `y = Ω x`). `P (JP)ᵀ = (JP)ᵀ` in exact
    /// arithmetic; projecting once more removes what rounding leaves in the saturated rows'
    /// span, which `Ω` amplifies (up to `1/RANK_RCOND`) near a rank loss of `J P`. For joint
    /// rows it changes nothing (those columns of `J P` are exactly zero).
    fn pinv_term(&mut self, y: &Vec3) {
        for c in 0..self.row.len() {
            self.row[c] = self.jp_col(c).dot(y);
        }
        Self::project_into(&self.basis, self.k, &self.row, &mut self.proj);
    }

    #[inline]
    fn jp_col(&self, c: usize) -> Vec3 {
        Vec3::new(self.jp[(0, c)], self.jp[(1, c)], self.jp[(2, c)])
    }

    /// The largest feasible scale over every unsaturated row of (S0), and the row that
    /// limits it.
    fn scale(&mut self, rows: Rows<'_>) -> (Option<f64>, Option<usize>) {
        let n = self.qs.len();
        let mut scan = ScaleScan::new();
        scan.rows(&self.fixed, &self.dir, &rows.bounds.lower, &rows.bounds.upper, &self.saturated[..n], 0);
        if let Some((m, t)) = rows.torque {
            self.m_fixed.gemv(1.0, m, &self.fixed, 0.0);
            self.m_dir.gemv(1.0, m, &self.dir, 0.0);
            scan.rows(&self.m_fixed, &self.m_dir, &t.lower, &t.upper, &self.saturated[n..], n);
        }
        scan.result()
    }

    /// The unsaturated row that `fixed + dir` exceeds the most, measured as the distance in
    /// `q̈` (the excess over the row's length), if any.
    fn most_violating(&mut self, rows: Rows<'_>) -> Option<usize> {
        let n = self.qs.len();
        let mut worst: Option<(usize, f64)> = None;
        for r in 0..rows.count(n) {
            if self.saturated[r] {
                continue;
            }
            let (l, u, x, len) = if r < n {
                (rows.bounds.lower[r], rows.bounds.upper[r], self.fixed[r] + self.dir[r], 1.0)
            } else {
                let (m, t) = rows.torque?;
                (t.lower[r - n], t.upper[r - n], self.m_fixed[r - n] + self.m_dir[r - n], m.row(r - n).norm())
            };
            let excess = (x - u).max(l - x) / len;
            if excess > 0.0 && worst.is_none_or(|(_, e)| excess > e) {
                worst = Some((r, excess));
            }
        }
        worst.map(|(r, _)| r)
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
    for ((x, l), u) in x.iter_mut().zip(bounds.lower.iter()).zip(bounds.upper.iter()) {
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
        for c in 0..fixed.len() {
            if skip[c] {
                continue;
            }
            let lo = lower[c] - fixed[c];
            let up = upper[c] - fixed[c];
            let d = dir[c];
            let (s_lo, s_hi) = if d > 0.0 {
                (lo / d, up / d)
            } else if d < 0.0 {
                (up / d, lo / d)
            } else if lo <= 0.0 && 0.0 <= up {
                continue;
            } else {
                self.empty = true;
                continue;
            };
            self.smin = self.smin.max(s_lo);
            if s_hi < self.smax {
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
