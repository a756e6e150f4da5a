//! Saturation in the null space for a stack of tasks: hard joint limits enforced under
//! strict priorities ([`crate::stack`], docs/design.md §12–§13).
//!
//! Flacco, De Luca & Khatib, "Control of redundant robots under hard joint constraints:
//! saturation in the null space", IEEE T-RO 31(3), 2015, §VI (SNS for multiple tasks, its
//! Algorithm 3), at acceleration level and over general constraint rows as in [`super::sns`]
//! (the saturated set holds rows of `C = [I; M]`, (S0) there; Fiore et al., "A general
//! framework for hierarchical redundancy resolution under arbitrary constraints",
//! arXiv:2204.03974, 2022, generalise SNS the same way). The constraint rows are
//!
//! ```text
//! l ≤ C q̈ ≤ u,    C = [ I ; M ]                                                       (M0)
//! ```
//!
//! the box of [`super::bounds`] (B1–B3) and the torque rows (B4). Levels `1..L` have
//! Jacobians `J_k` and commanded accelerations `a_k` ([`crate::stack`]); the gradient
//! subtask `θ̈_N` sits below level `L`.
//!
//! # The saturated recursion
//!
//! A saturated set `S` is a set of rows of `C` held at values `v_S` (at one of their
//! bounds), of higher priority than every level: with `U` an orthonormal basis of the rows
//! (classical Gram–Schmidt, twice), `q̈_S = C_S⁺ v_S`, `P_S = I − U Uᵀ`, and scales
//! `s_1 … s_{k−1}` of the levels above, the strict recursion of [`crate::stack`] (S1)–(S3)
//! is run from `q̈_0 = q̈_S`, `P_0 = P_S`:
//!
//! ```text
//! J̃_i = J_i P_{i−1},   q̈_i = q̈_{i−1} + J̃_i^# (s_i a_i − J_i q̈_{i−1}),   P_i = P_{i−1} − J̃_i^# J̃_i    (M1)
//! ```
//!
//! (the paper's `q̈_k = q̈_{k−1} + (J_k P̄_{k−1})^# (s_k ẍ_k − J_k q̈_{k−1})` with the
//! saturated joints' contribution `q̈_S` taken out of the projector, here for any row). Level
//! `k`'s command is affine in its scale:
//!
//! ```text
//! q̈_k(s_k) = f_k + s_k d_k,   f_k = q̈_{k−1} − J̃_k^# J_k q̈_{k−1},   d_k = J̃_k^# a_k         (M2)
//! ```
//!
//! and for the subtask (level `L + 1`) `f = q̈_L`, `d = P_L θ̈_N`. Because `J̃_k^#` maps into
//! the range of `P_{k−1}` ⊂ null(`C_S`, `J_1 … J_{k−1}`), every saturated row keeps its value
//! and every level above keeps `J_i q̈ = s_i a_i` whatever happens below (exactly, for a
//! full-rank undamped level).
//!
//! # The algorithm (levels from the top)
//!
//! 0. If the unconstrained stack's `q̈_ref` satisfies every row of (M0) it is returned
//!    **unchanged** (bitwise); every `s_k = 1`.
//! 1. For `k = 1, …, L, L+1` (the subtask last), starting from the saturated set the levels
//!    above left (kept: the paper's `W_k = W_{k−1}`, `q̈_{N,k} = q̈_{N,k−1}`): evaluate (M2)
//!    and the largest feasible `s_k ∈ [0, 1]` over the unsaturated rows (the paper's task
//!    scaling factor). If `s_k = 1` the level is met; else the best `s_k` so far is kept, the
//!    most critical row (the first to reach its bound as `s_k` grows) is saturated at that
//!    bound and (M1)–(M2) re-evaluated. A saturation is refused (the best is used) when the
//!    row depends on the saturated ones ([`super::sns`]'s test), or when it would take a
//!    direction from a level: a level `i ≤ k` whose `J̃_i` has lower numerical rank than
//!    under the set level `i` started from, or whose smallest kept singular value falls below
//!    [`SIGMA_RCOND`]`·‖J_i‖_F` (a pinv that would ask huge accelerations).
//!    Before the inherited set, the empty set is tried (the levels above at their scales):
//!    a level that fits without any saturated row releases the rows saturated for the
//!    levels above (their `s_i` and `J_i q̈ = s_i a_i` are unaffected, (M1) holds for any
//!    set) — a departure from the paper, whose set only grows: without it a level could be
//!    scaled because of rows saturated for a level above that the two together do not
//!    need, and the stack truncated to levels `1..k` would scale level `k` less than the
//!    full stack does (the property tests compare every level's scale with the truncated
//!    stack's).
//! 2. Lower levels give way first: level `k` is solved with nothing below it (the levels
//!    below and the subtask are absent while it is), so a level is scaled only when the
//!    levels below have no room left, and level 1 only if it alone cannot be kept. The
//!    subtask is the last to be added and so the first to give way (`s_N`).
//! 3. If no `s_k ≥ 0` is feasible for level `k > 1` (even holding `J_k q̈ = 0`), level `k`
//!    and everything below it are **dropped** (`s = 0`, not met): the command is level
//!    `k − 1`'s, with its saturated set. For level 1 the command is infeasible and handled as
//!    [`super::sns`]'s step 4 (the box, then the torque rows).
//!
//! Every feasible result is finally clipped to the box (rounding only), as in
//! [`super::sns`]. A level is reported **met** when `J_k q̈ = s_k a_k` holds by construction:
//! it was not dropped, and its `J̃_k` under the final saturated set has full row rank with no
//! damping or truncation.
//!
//! **Cost.** Each evaluation re-runs (M1) for the levels down to `k` (`O(L m n²)` with a
//! Jacobi eigen-decomposition per level, [`crate::linalg`]); at most `2n` saturations in
//! all. Every buffer is allocated once ([`StackSns::new`]).

// The algorithms index several arrays with one row/column index, as the equations do.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};

use super::bounds::{AccelerationBounds, TorqueBounds};
use super::sns::{ROW_RCOND, Rows, ScaleScan, SnsReport, cholesky_solve, clip};
use crate::linalg::sym_eigen;
use crate::pinv::PinvPolicy;
use crate::stack::{gram, policy_weights};

/// A saturation is refused when a level's smallest kept singular value under the new
/// saturated set would fall below this fraction of `‖J_k‖_F` (`σ_min/σ_max < 10⁻⁴`, as
/// [`super::sns`]'s rank test): the directions left could be reached only with huge
/// accelerations.
pub const SIGMA_RCOND: f64 = 1e-4;

/// One level as [`StackSns::solve`] reads it.
#[derive(Debug, Clone, Copy)]
pub struct SnsLevel<'a> {
    /// `J_k`, `m×n`.
    pub j: &'a DMatrix<f64>,
    /// `a_k`, length `m`.
    pub a: &'a DVector<f64>,
    /// The level's pseudo-inverse policy.
    pub pinv: &'a PinvPolicy,
    /// The unconstrained stack meets the level exactly (full row rank, undamped).
    pub exact: bool,
}

/// The rows saturated so far: an orthonormal basis of their span and `q̈_S`.
#[derive(Debug, Clone)]
struct SatSet {
    basis: DMatrix<f64>,
    k: usize,
    qs: DVector<f64>,
    flags: Vec<bool>,
    torques: usize,
}

impl SatSet {
    fn new(n: usize) -> SatSet {
        SatSet { basis: DMatrix::zeros(n, n), k: 0, qs: DVector::zeros(n), flags: vec![false; 2 * n], torques: 0 }
    }

    fn reset(&mut self) {
        self.k = 0;
        self.qs.fill(0.0);
        self.flags.fill(false);
        self.torques = 0;
    }

    fn copy_from(&mut self, o: &SatSet) {
        self.basis.copy_from(&o.basis);
        self.k = o.k;
        self.qs.copy_from(&o.qs);
        self.flags.copy_from_slice(&o.flags);
        self.torques = o.torques;
    }

    /// `out = x − U (Uᵀ x)`.
    fn project(&self, x: &DVector<f64>, out: &mut DVector<f64>) {
        out.copy_from(x);
        for i in 0..self.k {
            let u = self.basis.column(i);
            let c = u.dot(x);
            out.axpy(-c, &u, 1.0);
        }
    }

    /// Adds `row` at value `v` (as [`super::sns`]: Gram–Schmidt twice,
    /// `q̈_S ← q̈_S + y u`, `y = (v − rowᵀ q̈_S)/ρ`). False when it depends on the saturated
    /// rows or no direction is left.
    fn saturate(&mut self, row: &DVector<f64>, v: f64, proj: &mut DVector<f64>, tmp: &mut DVector<f64>) -> bool {
        let n = row.len();
        if self.k >= n {
            return false;
        }
        let norm = row.norm();
        self.project(row, tmp);
        self.project(tmp, proj);
        let rho = proj.norm();
        if rho.partial_cmp(&(ROW_RCOND * norm)) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let y = (v - row.dot(&self.qs)) / rho;
        for c in 0..n {
            let u = proj[c] / rho;
            self.basis[(c, self.k)] = u;
            self.qs[c] += y * u;
        }
        self.k += 1;
        true
    }
}

/// A candidate of one level: the saturated set, (M2)'s `f` and `d`, its scale and the
/// exactness of every level under it.
#[derive(Debug, Clone)]
struct Candidate {
    sat: SatSet,
    fixed: DVector<f64>,
    dir: DVector<f64>,
    scale: f64,
    exact: Vec<bool>,
}

/// Saturation in the null space for a task stack; see the [module docs](self). All
/// buffers are allocated by [`StackSns::new`]; [`StackSns::solve`] allocates nothing.
#[derive(Debug, Clone)]
pub struct StackSns {
    n: usize,
    sat: SatSet,
    start: SatSet,
    best: Candidate,
    has_best: bool,
    // (M1) state and scratch.
    p: DMatrix<f64>,
    q: DVector<f64>,
    jt: DMatrix<f64>,
    g: DMatrix<f64>,
    v: DMatrix<f64>,
    bj: DMatrix<f64>,
    lam: DVector<f64>,
    raw: DVector<f64>,
    coef: DVector<f64>,
    pcoef: DVector<f64>,
    d: DVector<f64>,
    fixed: DVector<f64>,
    dir: DVector<f64>,
    exact: Vec<bool>,
    ranks: Vec<usize>,
    result: DVector<f64>,
    row: DVector<f64>,
    proj: DVector<f64>,
    tmp: DVector<f64>,
    m_fixed: DVector<f64>,
    m_dir: DVector<f64>,
    chol: DMatrix<f64>,
    scales: Vec<f64>,
    met: Vec<bool>,
    report: SnsReport,
}

impl StackSns {
    /// Buffers for `n` joints and levels of `dims` rows each.
    pub fn new(n: usize, dims: &[usize]) -> StackSns {
        let cap = dims.iter().copied().max().unwrap_or(0).max(n);
        let z = || DVector::zeros(n);
        let levels = dims.len();
        StackSns {
            n,
            sat: SatSet::new(n),
            start: SatSet::new(n),
            best: Candidate { sat: SatSet::new(n), fixed: z(), dir: z(), scale: 0.0, exact: vec![false; levels] },
            has_best: false,
            p: DMatrix::zeros(n, n),
            q: z(),
            jt: DMatrix::zeros(cap, n),
            g: DMatrix::zeros(cap, cap),
            v: DMatrix::zeros(cap, cap),
            bj: DMatrix::zeros(cap, n),
            lam: DVector::zeros(cap),
            raw: DVector::zeros(cap),
            coef: DVector::zeros(cap),
            pcoef: DVector::zeros(cap),
            d: DVector::zeros(cap),
            fixed: z(),
            dir: z(),
            exact: vec![false; levels],
            ranks: vec![0; levels],
            result: z(),
            row: z(),
            proj: z(),
            tmp: z(),
            m_fixed: z(),
            m_dir: z(),
            chol: DMatrix::zeros(n, n),
            scales: vec![1.0; levels],
            met: vec![false; levels],
            report: SnsReport::UNCONSTRAINED,
        }
    }

    /// The scale `s_k` of every level after the last solve (1: met in full).
    pub fn scales(&self) -> &[f64] {
        &self.scales
    }

    /// Per level, true when `J_k q̈ = s_k a_k` holds by construction after the last solve.
    pub fn met(&self) -> &[bool] {
        &self.met
    }

    /// The last solve's summary: `task_scale` is level 1's `s_1`, `subtask_scale` the
    /// subtask's `s_N`, the saturated rows, feasibility.
    pub fn report(&self) -> SnsReport {
        self.report
    }

    /// Keeps `qdd` (the unconstrained stack's `q̈_ref = q̈_L + θ̈_N`) inside the box
    /// `bounds` and, if given, the torque rows `l ≤ M q̈ ≤ u` ([`super::bounds::torque_bounds`]),
    /// by the algorithm of the [module docs](self). `level(k)` gives level `k` of
    /// `levels`; `theta_n` is the subtask's `θ̈_N`. Writes the command into `qdd`.
    #[allow(clippy::too_many_arguments)]
    pub fn solve<'a>(
        &mut self,
        levels: usize,
        level: impl Fn(usize) -> SnsLevel<'a>,
        theta_n: &DVector<f64>,
        bounds: &AccelerationBounds,
        torque: Option<(&DMatrix<f64>, &TorqueBounds)>,
        qdd: &mut DVector<f64>,
    ) -> SnsReport {
        let n = self.n;
        let rows = Rows { bounds, torque };
        // Step 0: the unconstrained command, bitwise, when it is inside (M0).
        let inside_torque = match torque {
            None => true,
            Some((m, t)) => {
                self.m_fixed.gemv(1.0, m, qdd, 0.0);
                t.contains(self.m_fixed.as_slice())
            }
        };
        if inside_torque && bounds.contains(qdd.as_slice()) {
            for k in 0..levels {
                self.scales[k] = 1.0;
                self.met[k] = level(k).exact;
            }
            self.report = SnsReport::UNCONSTRAINED;
            return self.report;
        }
        self.sat.reset();
        self.scales.fill(0.0);
        self.met.fill(false);
        let mut subtask_scale = 0.0;
        // Steps 1–3: levels from the top, the subtask (k = levels) last.
        for k in 0..=levels {
            self.start.copy_from(&self.sat);
            self.has_best = false;
            // Step 1, first candidate: no saturated row at all (the levels above at their
            // scales), so that a level which fits without the rows saturated for the levels
            // above releases them.
            if self.start.k > 0 {
                self.sat.reset();
                if self.evaluate(k, levels, &level, theta_n, true) {
                    let (scale, _) = self.scale(rows);
                    self.offer(scale);
                }
                self.sat.copy_from(&self.start);
            }
            let fits = self.has_best && self.best.scale >= 1.0;
            for it in 0..=rows.count(n) {
                if fits || !self.evaluate(k, levels, &level, theta_n, it == 0) {
                    break;
                }
                let (scale, critical) = self.scale(rows);
                if self.offer(scale) {
                    break;
                }
                // Saturate the most critical row at the bound it crosses at full scale.
                let Some(r) = critical.or_else(|| self.most_violating(rows)) else { break };
                let (l, u) = rows.limits(r, n);
                self.load_row(r, rows);
                let v = (self.row.dot(&self.fixed) + self.row.dot(&self.dir)).clamp(l, u);
                if !self.sat.saturate(&self.row, v, &mut self.proj, &mut self.tmp) {
                    break;
                }
                self.sat.flags[r] = true;
                self.sat.torques += usize::from(r >= n);
            }
            if !self.has_best {
                if k == 0 {
                    // Step 3 at level 1: infeasible, as sns.rs's step 4.
                    self.infeasible(rows, qdd);
                    self.report = SnsReport::INFEASIBLE;
                    return self.report;
                }
                // Level k and everything below it give way; level k − 1's command stands.
                self.sat.copy_from(&self.start);
                break;
            }
            self.sat.copy_from(&self.best.sat);
            let s = self.best.scale.min(1.0);
            for c in 0..n {
                self.result[c] = self.best.fixed[c] + s * self.best.dir[c];
            }
            for i in 0..(k + 1).min(levels) {
                self.met[i] = self.best.exact[i];
            }
            if k < levels {
                self.scales[k] = s;
            } else {
                subtask_scale = s;
            }
        }
        qdd.copy_from(&self.result);
        clip(bounds, qdd);
        self.report = SnsReport {
            task_scale: self.scales.first().copied().unwrap_or(1.0),
            subtask_scale,
            saturated: self.sat.k,
            saturated_torques: self.sat.torques,
            feasible: true,
        };
        self.report
    }

    /// Keeps the current candidate as the best when its feasible `scale` is the largest so
    /// far; true when it is 1 (the level is met in full).
    fn offer(&mut self, scale: Option<f64>) -> bool {
        let Some(s) = scale else { return false };
        if !self.has_best || s > self.best.scale {
            self.best.sat.copy_from(&self.sat);
            self.best.fixed.copy_from(&self.fixed);
            self.best.dir.copy_from(&self.dir);
            self.best.exact.copy_from_slice(&self.exact);
            self.best.scale = s;
            self.has_best = true;
        }
        s >= 1.0
    }

    /// (M1) for the levels above `k` from the saturated set, then (M2) for level `k` (the
    /// subtask when `k == levels`) into `fixed`, `dir`. False when a level loses a direction.
    /// `first`: the saturated set is the one the levels above left, and level `k`'s rank
    /// under it becomes the reference later saturations must keep.
    fn evaluate<'a>(
        &mut self,
        k: usize,
        levels: usize,
        level: &impl Fn(usize) -> SnsLevel<'a>,
        theta_n: &DVector<f64>,
        first: bool,
    ) -> bool {
        let n = self.n;
        self.p.fill_with_identity();
        for i in 0..self.sat.k {
            let u = self.sat.basis.column(i);
            for r in 0..n {
                for c in 0..n {
                    self.p[(r, c)] -= u[r] * u[c];
                }
            }
        }
        self.q.copy_from(&self.sat.qs);
        for i in 0..k.min(levels) {
            let lv = level(i);
            if !self.project_level(&lv, i, !first, false) {
                return false;
            }
            let m = lv.j.nrows();
            // d = s_i a_i − J_i q̈_{i−1}; q̈_i = q̈_{i−1} + J̃^# d; P_i = P_{i−1} − J̃^# J̃ (M1)
            for r in 0..m {
                let mut v = self.scales[i] * lv.a[r];
                for c in 0..n {
                    v -= lv.j[(r, c)] * self.q[c];
                }
                self.d[r] = v;
            }
            self.apply_pinv(m);
            for i2 in 0..m {
                let ci = self.pcoef[i2];
                if ci == 0.0 {
                    continue;
                }
                for r in 0..n {
                    let ur = ci * self.bj[(i2, r)];
                    for c in 0..n {
                        self.p[(r, c)] -= ur * self.bj[(i2, c)];
                    }
                }
            }
        }
        if k < levels {
            let lv = level(k);
            if !self.project_level(&lv, k, !first, first) {
                return false;
            }
            let m = lv.j.nrows();
            // f = q̈_{k−1} − J̃^# J_k q̈_{k−1};  d = J̃^# a_k                                  (M2)
            for r in 0..m {
                let mut v = 0.0;
                for c in 0..n {
                    v -= lv.j[(r, c)] * self.q[c];
                }
                self.d[r] = v;
            }
            self.fixed.copy_from(&self.q);
            self.q.fill(0.0);
            self.apply_pinv(m);
            for c in 0..n {
                self.fixed[c] += self.q[c];
            }
            for r in 0..m {
                self.d[r] = lv.a[r];
            }
            self.q.fill(0.0);
            self.apply_pinv(m);
            self.dir.copy_from(&self.q);
        } else {
            // The subtask: f = q̈_L, d = P_L θ̈_N.
            self.fixed.copy_from(&self.q);
            self.dir.gemv(1.0, &self.p, theta_n, 0.0);
        }
        true
    }

    /// `J̃ = J P` of level `i`, its eigen-decomposition and the policy's weights (into
    /// `bj` = rows `u_iᵀ`, `coef` = `w σ`, `pcoef` = `w λ`), and the rank test: false when
    /// the level has lost rank against its reference or its smallest kept singular value
    /// is below [`SIGMA_RCOND`]`·‖J_i‖_F` (only when `check`); `set_ref` makes its rank the
    /// reference.
    fn project_level(&mut self, lv: &SnsLevel<'_>, i: usize, check: bool, set_ref: bool) -> bool {
        let (m, n) = (lv.j.nrows(), self.n);
        for r in 0..m {
            for c in 0..n {
                let mut v = 0.0;
                for s in 0..n {
                    v += lv.j[(r, s)] * self.p[(s, c)];
                }
                self.jt[(r, c)] = v;
            }
        }
        gram(&self.jt, m, n, &mut self.g);
        sym_eigen(&mut self.g, &mut self.v, &mut self.lam, m);
        let scale = lv.j.norm();
        for r in 0..m {
            self.raw[r] = self.lam[r];
        }
        let (rank, _, damping) = policy_weights(lv.pinv, &mut self.lam, m, scale);
        if set_ref {
            self.ranks[i] = rank;
        } else if check && rank < self.ranks[i] {
            return false;
        }
        let mut kept_min = f64::INFINITY;
        let mut all = true;
        for r in 0..m {
            if self.lam[r] > 0.0 {
                kept_min = kept_min.min(self.raw[r].max(0.0).sqrt());
            } else {
                all = false;
            }
        }
        let damped = matches!(lv.pinv, PinvPolicy::Damped { .. });
        if check && self.sat.k > 0 && !damped && kept_min < SIGMA_RCOND * scale {
            return false;
        }
        self.exact[i] = all && rank == m && damping == 0.0;
        for r in 0..m {
            let l = self.raw[r];
            let sig = l.max(0.0).sqrt();
            let w = self.lam[r];
            let inv = if w > 0.0 && sig > 0.0 { 1.0 / sig } else { 0.0 };
            for c in 0..n {
                let mut v = 0.0;
                for s in 0..m {
                    v += self.jt[(s, c)] * self.v[(s, r)];
                }
                self.bj[(r, c)] = v * inv;
            }
            self.coef[r] = w * sig;
            self.pcoef[r] = w * l.max(0.0);
        }
        true
    }

    /// `q += J̃^# d` = `Σ_i u_i w_i σ_i (v_iᵀ d)`.
    fn apply_pinv(&mut self, m: usize) {
        let n = self.n;
        for i in 0..m {
            let mut vd = 0.0;
            for r in 0..m {
                vd += self.v[(r, i)] * self.d[r];
            }
            let c = self.coef[i] * vd;
            if c != 0.0 {
                for col in 0..n {
                    self.q[col] += c * self.bj[(i, col)];
                }
            }
        }
    }

    /// The largest feasible scale over every unsaturated row, and the row that limits it.
    fn scale(&mut self, rows: Rows<'_>) -> (Option<f64>, Option<usize>) {
        let n = self.n;
        let mut scan = ScaleScan::new();
        scan.rows(&self.fixed, &self.dir, &rows.bounds.lower, &rows.bounds.upper, &self.sat.flags[..n], 0);
        if let Some((m, t)) = rows.torque {
            self.m_fixed.gemv(1.0, m, &self.fixed, 0.0);
            self.m_dir.gemv(1.0, m, &self.dir, 0.0);
            scan.rows(&self.m_fixed, &self.m_dir, &t.lower, &t.upper, &self.sat.flags[n..], n);
        }
        scan.result()
    }

    /// The unsaturated row that `fixed + dir` exceeds the most (distance in `q̈`), if any.
    fn most_violating(&self, rows: Rows<'_>) -> Option<usize> {
        let n = self.n;
        let mut worst: Option<(usize, f64)> = None;
        for r in 0..rows.count(n) {
            if self.sat.flags[r] {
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

    /// Row `r` of `C` into `self.row`.
    fn load_row(&mut self, r: usize, rows: Rows<'_>) {
        let n = self.n;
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

    /// No command keeps level 1: the box, then the torque rows first ([`super::sns`] step 4).
    fn infeasible(&mut self, rows: Rows<'_>, qdd: &mut DVector<f64>) {
        self.scales.fill(0.0);
        self.met.fill(false);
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
    }
}
