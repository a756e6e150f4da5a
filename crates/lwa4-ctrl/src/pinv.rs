//! Pseudo-inverse policies for the 3×n position Jacobian, all through the 3×3 `A = J Jᵀ`.
//!
//! Every policy yields a symmetric 3×3 weight `W` with
//!
//! `J⁺ = Jᵀ W`,  `J̇⁺ = J̇ᵀ W − J⁺ (J̇ Jᵀ + J J̇ᵀ) W`,
//!
//! so the controller never forms an n×n or n×3 matrix: every product `J⁺ v`, `J⁺J x`,
//! `J̇⁺ y` is a few 3-vector operations ([`crate::main_task`], [`crate::subtask`]). Only
//! fixed-size (stack) nalgebra types are used: Cholesky and `SymmetricEigen` of a
//! `Matrix3`, never a heap SVD.
//!
//! | policy | `W` | `‖J⁺‖₂` bound |
//! |---|---|---|
//! | [`PinvPolicy::Exact`] | `A⁻¹` (thesis eq. 5.7: `J⁺ = Jᵀ(J Jᵀ)⁻¹`) | `1/σ_min` (unbounded) |
//! | [`PinvPolicy::Damped`] | `(A + λ² I)⁻¹`, λ² switched on below `ε` | [`PinvPolicy::pinv_norm_bound`] |
//! | [`PinvPolicy::Svd`] | `U diag(1/σ_i² if σ_i > σ_c, else 0) Uᵀ` | `1/σ_c` |
//!
//! where `A = U diag(σ_i²) Uᵀ` and `σ_i` are the singular values of `J`.
//!
//! # Exact (thesis eq. 5.7)
//!
//! `W = A⁻¹` by the Cholesky factorisation of `A`. At a singular configuration (the
//! straight arm `q = 0`, where no joint moves the tool along the arm) `A` is singular: the
//! policy returns [`CtrlError::Singular`] when the factorisation fails or when
//! `λ_min(A) ≤ 10⁻¹⁴ λ_max(A)` (below that `A⁻¹` is dominated by rounding).
//!
//! # Damped least squares
//!
//! Nakamura & Hanafusa (1986), Maciejewski & Klein (1988), and Chiaverini, *Singularity-
//! robust task-priority redundancy resolution* (IEEE TRA 1997): `J⁺ = Jᵀ(J Jᵀ + λ² I)⁻¹`
//! with the damping switched on only near a singularity, here
//!
//! `λ² = λ_max² (1 − (σ_min/ε)²)²` for `σ_min < ε`, `λ² = 0` otherwise.
//!
//! The square of the usual `1 − (σ_min/ε)²` makes `λ²` C¹ in `σ_min` at the threshold
//! (value and slope 0 at `σ_min = ε`), so the torque has no kink where damping starts.
//! Away from singularities (`σ_min ≥ ε`) the policy *is* the exact one.
//!
//! **Bound.** The singular values of `J⁺` are `σ_i/(σ_i² + λ²)`. For `σ_i ≥ ε` they are
//! `≤ 1/ε`; for `σ_min ≤ σ_i < ε`, since `λ` decreases with `σ_min`,
//! `σ_i/(σ_i² + λ²(σ_min)) ≤ σ_i/(σ_i² + λ²(σ_i)) ≤ min(1/σ_i, 1/(2λ(σ_i)))`, and the
//! minimum of a decreasing and an increasing function is largest where they cross,
//! `x = 2λ(x)`. Hence, with `λ(x) = λ_max(1 − x²/ε²)`,
//!
//! `‖J⁺‖₂ ≤ B_J = (1 + √(1 + 16 λ_max²/ε²)) / (4 λ_max)` (always `≥ 1/ε`),
//!
//! and in the same way `‖W‖₂ = 1/(σ_min² + λ²) ≤ B_W = ((1 + √(1 + 4 λ_max²/ε²)) / (2 λ_max))²`.
//! For bounded inputs the torque is then bounded (see [`crate::controller`] for the formula).
//!
//! **What changes under damping.** `J J⁺ = A W = I − λ² W ≠ I`: the task is tracked with a
//! residual of order `λ²`. The null-space projector is still `P = I − J⁺J` (used
//! consistently everywhere); it is symmetric with eigenvalues `λ²/(σ_i² + λ²)` and 1, so
//! `‖P‖ ≤ 1`, but `J P = λ² W J ≠ 0`: the subtask leaks into the task by `O(λ²)`.
//! `J̇⁺` is the formula above with the current `W` and `λ²` held constant (frozen damping):
//! it is the exact derivative wherever `σ_min ≥ ε`, and a bounded approximation
//! (`‖J̇⁺‖ ≤ ‖J̇‖ B_W (1 + 2 B_J ‖J‖)`) below it, where the true derivative would add the
//! term `−J⁺ (dλ²/dt) W`, which needs `dσ_min/dt` and is undefined where `σ_min` is a
//! repeated singular value.
//!
//! # SVD-truncated
//!
//! Singular values below the cutoff `σ_c` are dropped: `J⁺ = Jᵀ U diag(1/σ_i²) Uᵀ` over the
//! kept ones (Golub & Van Loan, *Matrix Computations*, 4th ed., §5.5.4). Bounded by `1/σ_c`
//! but discontinuous when a singular value crosses `σ_c`; prefer the damped policy for
//! control. `J̇⁺` is the formula above with the truncated `W` (exact while no singular value
//! is dropped).

use lwa4_kin::math::{Jacobian, Mat3, Vec3, jjt, jjt_dot, lin_col};
use nalgebra::{DMatrix, SymmetricEigen};
use serde::{Deserialize, Serialize};

use crate::error::{CtrlError, Result};

/// Relative eigenvalue threshold below which the exact policy reports a singularity.
pub const EXACT_SINGULAR_RCOND: f64 = 1e-14;
/// Default damping threshold `ε` on `σ_min` (m/rad) of [`PinvPolicy::damped`].
pub const DEFAULT_DAMPING_THRESHOLD: f64 = 0.04;
/// Default maximum damping `λ_max` (m/rad) of [`PinvPolicy::damped`].
pub const DEFAULT_MAX_DAMPING: f64 = 0.04;
/// Default cutoff `σ_c` (m/rad) of [`PinvPolicy::svd`].
pub const DEFAULT_SVD_CUTOFF: f64 = 0.01;

/// How `J⁺` is computed. See the [module docs](self).
///
/// As scenario data a tagged value whose omitted fields take the defaults above:
/// `{"type": "exact"}`, `{"type": "damped", "threshold": 0.04, "max_damping": 0.04}`,
/// `{"type": "svd", "threshold": 0.01}`; an unknown field is an error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum PinvPolicy {
    /// `J⁺ = Jᵀ(J Jᵀ)⁻¹` (thesis eq. 5.7); an error at a singularity.
    #[default]
    #[serde(deserialize_with = "crate::spec::no_fields")]
    Exact,
    /// Damped least squares, damping on below `threshold`.
    Damped {
        /// `ε`: the damping starts when `σ_min < ε`, m/rad (> 0; default
        /// [`DEFAULT_DAMPING_THRESHOLD`]).
        #[serde(default = "default_damping_threshold")]
        threshold: f64,
        /// `λ_max`: the damping at `σ_min = 0`, m/rad (> 0; default [`DEFAULT_MAX_DAMPING`]).
        #[serde(default = "default_max_damping")]
        max_damping: f64,
    },
    /// Truncated SVD: singular values `≤ threshold` are dropped.
    Svd {
        /// `σ_c`, m/rad (> 0; default [`DEFAULT_SVD_CUTOFF`]).
        #[serde(default = "default_svd_cutoff")]
        threshold: f64,
    },
}

serde_defaults! {
    fn default_damping_threshold() -> f64 = DEFAULT_DAMPING_THRESHOLD;
    fn default_max_damping() -> f64 = DEFAULT_MAX_DAMPING;
    fn default_svd_cutoff() -> f64 = DEFAULT_SVD_CUTOFF;
}

impl PinvPolicy {
    /// Damped least squares with the default `ε` and `λ_max`.
    pub fn damped() -> PinvPolicy {
        PinvPolicy::Damped { threshold: DEFAULT_DAMPING_THRESHOLD, max_damping: DEFAULT_MAX_DAMPING }
    }

    /// Truncated SVD with the default cutoff.
    pub fn svd() -> PinvPolicy {
        PinvPolicy::Svd { threshold: DEFAULT_SVD_CUTOFF }
    }

    /// Checks the parameters (finite and positive).
    pub fn validate(&self) -> Result<()> {
        let pos = |what: &'static str, v: f64| crate::error::check_pos(what, v);
        match *self {
            PinvPolicy::Exact => Ok(()),
            PinvPolicy::Damped { threshold, max_damping } => {
                pos("damping threshold", threshold)?;
                pos("max damping", max_damping)
            }
            PinvPolicy::Svd { threshold } => pos("svd threshold", threshold),
        }
    }

    /// A configuration-independent bound on `‖J⁺‖₂` (`+∞` for the exact policy).
    pub fn pinv_norm_bound(&self) -> f64 {
        match *self {
            PinvPolicy::Exact => f64::INFINITY,
            PinvPolicy::Damped { threshold: e, max_damping: l } => {
                (1.0 + (1.0 + 16.0 * l * l / (e * e)).sqrt()) / (4.0 * l)
            }
            PinvPolicy::Svd { threshold } => 1.0 / threshold,
        }
    }

    /// A configuration-independent bound on `‖W‖₂` (`+∞` for the exact policy).
    pub fn weight_norm_bound(&self) -> f64 {
        match *self {
            PinvPolicy::Exact => f64::INFINITY,
            PinvPolicy::Damped { threshold: e, max_damping: l } => {
                let b = (1.0 + (1.0 + 4.0 * l * l / (e * e)).sqrt()) / (2.0 * l);
                b * b
            }
            PinvPolicy::Svd { threshold } => 1.0 / (threshold * threshold),
        }
    }
}

/// The result of a policy at one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinvWeights {
    /// `W` with `J⁺ = Jᵀ W` (symmetric 3×3).
    pub w: Mat3,
    /// Damping `λ²` used (0 unless damped near a singularity).
    pub damping: f64,
    /// Singular values of `J`, ascending (`√` of the eigenvalues of `A`, clamped at 0).
    pub sigma: Vec3,
}

/// Ascending eigenvalues of a symmetric 3×3 matrix.
///
/// The closed form of Smith, "Eigenvalues of a symmetric 3 × 3 matrix" (CACM 4(4), 1961):
/// with `q = tr A/3`, `p = √(‖A − qI‖_F²/6)`, `B = (A − qI)/p` and `r = det B/2 = cos 3φ`,
/// the eigenvalues are `q + 2p cos(φ + 2πk/3)`. Absolute error `O(ε‖A‖)`, like an
/// iterative solver, except when two eigenvalues nearly coincide (`|r| → 1`, where `acos`
/// amplifies rounding to `O(√ε)`): there (`|r| > 1 − 10⁻⁴`) it falls back to nalgebra's
/// iterative symmetric eigenvalue solver, which costs ~10× more.
#[inline]
pub fn symmetric_eigenvalues3(a: &Mat3) -> Vec3 {
    let (a00, a11, a22) = (a[(0, 0)], a[(1, 1)], a[(2, 2)]);
    let (a01, a02, a12) = (a[(0, 1)], a[(0, 2)], a[(1, 2)]);
    let p1 = a01 * a01 + a02 * a02 + a12 * a12;
    let q = (a00 + a11 + a22) / 3.0;
    let (d0, d1, d2) = (a00 - q, a11 - q, a22 - q);
    let p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p > 0.0 && p.is_finite() {
        let ip = 1.0 / p;
        let (b00, b11, b22, b01, b02, b12) = (d0 * ip, d1 * ip, d2 * ip, a01 * ip, a02 * ip, a12 * ip);
        let det_b = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02);
        let r = 0.5 * det_b;
        if r.abs() < 1.0 - 1e-4 {
            let phi = r.acos() / 3.0;
            let e_max = q + 2.0 * p * phi.cos();
            let e_min = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
            return Vec3::new(e_min, 3.0 * q - e_max - e_min, e_max);
        }
    }
    let ev = a.symmetric_eigenvalues();
    let mut e = [ev[0], ev[1], ev[2]];
    e.sort_by(|x, y| x.total_cmp(y));
    Vec3::new(e[0], e[1], e[2])
}

/// `A⁻¹` of a symmetric positive-definite `A` (Cholesky), or [`CtrlError::Singular`]
/// (reporting `sigma_min`) when the factorisation fails. The exact and damped policies'
/// `W`; saturation in the null space calls it directly when the rank test is already
/// decided.
pub(crate) fn inverse_spd(a: &Mat3, sigma_min: f64) -> Result<Mat3> {
    match a.cholesky() {
        Some(ch) => Ok(ch.inverse()),
        None => Err(CtrlError::Singular { sigma_min }),
    }
}

/// Computes `W` for `A = J Jᵀ` under `policy` (allocation-free).
pub fn weights(policy: &PinvPolicy, a: &Mat3) -> Result<PinvWeights> {
    match *policy {
        PinvPolicy::Svd { .. } => weights_given(policy, a, &Vec3::zeros()),
        _ => weights_given(policy, a, &symmetric_eigenvalues3(a)),
    }
}

/// [`weights`] when the ascending eigenvalues `lam` of `A` are already known
/// ([`symmetric_eigenvalues3`]`(a)`, bitwise; the SVD policy decomposes `A` itself and
/// ignores them): saturation in the null space checks the rank of `A` with them first, and
/// so computes them once per iteration, not twice.
pub(crate) fn weights_given(policy: &PinvPolicy, a: &Mat3, lam: &Vec3) -> Result<PinvWeights> {
    match *policy {
        PinvPolicy::Exact => {
            let lam = *lam;
            let sigma = lam.map(|l| l.max(0.0).sqrt());
            // NaN-safe: anything not clearly positive-definite is singular.
            if lam[0].partial_cmp(&(EXACT_SINGULAR_RCOND * lam[2])) != Some(std::cmp::Ordering::Greater) {
                return Err(CtrlError::Singular { sigma_min: sigma[0] });
            }
            Ok(PinvWeights { w: inverse_spd(a, sigma[0])?, damping: 0.0, sigma })
        }
        PinvPolicy::Damped { threshold, max_damping } => {
            let lam = *lam;
            let sigma = lam.map(|l| l.max(0.0).sqrt());
            let s = sigma[0];
            let damping = if s < threshold {
                let r = s / threshold;
                let f = 1.0 - r * r;
                max_damping * max_damping * f * f
            } else {
                0.0
            };
            let ad = a + Mat3::from_diagonal_element(damping);
            Ok(PinvWeights { w: inverse_spd(&ad, s)?, damping, sigma })
        }
        PinvPolicy::Svd { threshold } => {
            let eig = SymmetricEigen::new(*a);
            let mut w = Mat3::zeros();
            let mut lam = [0.0; 3];
            for (i, li) in lam.iter_mut().enumerate() {
                let l = eig.eigenvalues[i];
                *li = l;
                let s = l.max(0.0).sqrt();
                if s > threshold {
                    let u = eig.eigenvectors.column(i);
                    w += u * u.transpose() / l;
                }
            }
            lam.sort_by(|x, y| x.total_cmp(y));
            let sigma = Vec3::new(lam[0], lam[1], lam[2]).map(|l| l.max(0.0).sqrt());
            Ok(PinvWeights { w, damping: 0.0, sigma })
        }
    }
}

/// `J⁺` (n×3) of the position rows of `j` under `policy`. Allocates: for tests and
/// one-off use; the controller works with [`weights`] directly.
pub fn pseudo_inverse(policy: &PinvPolicy, j: &Jacobian) -> Result<DMatrix<f64>> {
    let pw = weights(policy, &jjt(j))?;
    let n = j.ncols();
    let mut out = DMatrix::zeros(n, 3);
    for c in 0..n {
        let v = lin_col(j, c);
        let row = pw.w * v; // W symmetric: (Jᵀ W)[c, :] = (W J_c)ᵀ
        for r in 0..3 {
            out[(c, r)] = row[r];
        }
    }
    Ok(out)
}

/// `J̇⁺ = J̇ᵀ W − J⁺ (J̇ Jᵀ + J J̇ᵀ) W` (n×3) under `policy` (see the module docs for its
/// meaning under damping or truncation). Allocates.
pub fn pseudo_inverse_dot(policy: &PinvPolicy, j: &Jacobian, jd: &Jacobian) -> Result<DMatrix<f64>> {
    let pw = weights(policy, &jjt(j))?;
    let ad = jjt_dot(j, jd);
    let m = ad * pw.w;
    let n = j.ncols();
    let mut out = DMatrix::zeros(n, 3);
    for c in 0..n {
        let (v, vd) = (lin_col(j, c), lin_col(jd, c));
        // Row c: (W J̇_c)ᵀ − (W J_c)ᵀ Ȧ W.
        let row = pw.w * vd - m.transpose() * (pw.w * v);
        for r in 0..3 {
            out[(c, r)] = row[r];
        }
    }
    Ok(out)
}
