//! Small dense symmetric eigen-decomposition and pseudo-inverses on preallocated buffers
//! (the task stack's projected Jacobians have a row count known only at set-up, up to n).
//!
//! Cyclic Jacobi (Golub & Van Loan, *Matrix Computations*, 4th ed., §8.5.2, Alg. 8.5.3):
//! for the Gram matrix `G = J̃ J̃ᵀ` of a level it gives eigenvalues `λ_i = σ_i²` with high
//! relative accuracy and orthonormal eigenvectors, in place, without allocating.
//! [`sym_eigenvalues`] gives the eigenvalues alone (closed forms up to 3×3, else the
//! symmetric QR algorithm after Householder tridiagonalisation, §8.3), and
//! [`householder_qr`] / [`householder_q`] the QR factorisation (§5.2.2) the stack's
//! full-rank levels use (`J̃ᵀ = Q R`: `Q` orthonormal to round-off whatever the
//! conditioning).

// The algorithms index several arrays with one row/column index, as the equations do.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};

/// Eigen-decomposition of the symmetric top-left `m×m` block of `a` (destroyed: its diagonal
/// holds the eigenvalues on return, copied to `lam[..m]`); `v[..m, ..m]` the eigenvectors
/// (columns). Allocation-free.
pub fn sym_eigen(a: &mut DMatrix<f64>, v: &mut DMatrix<f64>, lam: &mut DVector<f64>, m: usize) {
    for i in 0..m {
        for j in 0..m {
            v[(i, j)] = if i == j { 1.0 } else { 0.0 };
        }
    }
    let mut fro = 0.0;
    for i in 0..m {
        for j in 0..m {
            fro += a[(i, j)] * a[(i, j)];
        }
    }
    let tol = 1e-32 * fro;
    for _sweep in 0..40 {
        let mut off = 0.0;
        for p in 0..m {
            for q in p + 1..m {
                off += a[(p, q)] * a[(p, q)];
            }
        }
        if off <= tol || off == 0.0 {
            break;
        }
        for p in 0..m {
            for q in p + 1..m {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..m {
                    let akp = a[(k, p)];
                    let akq = a[(k, q)];
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..m {
                    let apk = a[(p, k)];
                    let aqk = a[(q, k)];
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
                for k in 0..m {
                    let vkp = v[(k, p)];
                    let vkq = v[(k, q)];
                    v[(k, p)] = c * vkp - s * vkq;
                    v[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
    for i in 0..m {
        lam[i] = a[(i, i)];
    }
}

/// Eigenvalues only (no vectors) of the symmetric top-left `m×m` block of `a` (destroyed),
/// into `lam[..m]`, in no particular order; `work` (length `≥ m`) is scratch.
/// Allocation-free.
///
/// `m = 1, 2`: closed form; `m = 3`: Smith's closed form
/// ([`crate::pinv::symmetric_eigenvalues3`], the one today's thesis controller uses);
/// `m ≥ 4`: Householder tridiagonalisation (Golub & Van Loan, *Matrix Computations*, 4th ed.,
/// §8.3.1, Alg. 8.3.1) and the symmetric QR algorithm on the tridiagonal matrix (§8.3.5,
/// Alg. 8.3.2–8.3.3: implicit steps with the Wilkinson shift, deflation when
/// `|t_{i+1,i}| ≤ ε (|t_ii| + |t_{i+1,i+1}|)`), without accumulating the transformations.
/// Backward stable: absolute error `O(ε ‖A‖)`, as [`sym_eigen`]'s (§8.3.6).
pub fn sym_eigenvalues(a: &mut DMatrix<f64>, lam: &mut DVector<f64>, work: &mut DVector<f64>, m: usize) {
    match m {
        0 => {}
        1 => lam[0] = a[(0, 0)],
        2 => {
            let (x, y, b) = (a[(0, 0)], a[(1, 1)], a[(0, 1)]);
            let mean = 0.5 * (x + y);
            let h = 0.5 * (x - y);
            let r = h.hypot(b);
            lam[0] = mean - r;
            lam[1] = mean + r;
        }
        3 => {
            let e = crate::pinv::symmetric_eigenvalues3(&lwa4_kin::math::Mat3::from_fn(|i, j| a[(i, j)]));
            for i in 0..3 {
                lam[i] = e[i];
            }
        }
        _ => {
            tridiagonalize(a, lam.as_mut_slice(), work.as_mut_slice(), m);
            tridiagonal_qr(a, m);
            for i in 0..m {
                lam[i] = a[(i, i)];
            }
        }
    }
}

/// Householder tridiagonalisation `A ← Q₀ᵀ A Q₀` of the symmetric top-left `m×m` block of
/// `a` (G&VL Alg. 8.3.1; only the lower triangle is read and the tridiagonal band written,
/// symmetrically; `Q₀` not kept). `v`, `p`: scratch of length `≥ m`.
fn tridiagonalize(a: &mut DMatrix<f64>, v: &mut [f64], p: &mut [f64], m: usize) {
    for k in 0..m.saturating_sub(2) {
        // House(x), x = A[k+1.., k] (G&VL Alg. 5.1.1): H x = ‖x‖ e₁, H = I − β v vᵀ, v₀ = 1.
        let x0 = a[(k + 1, k)];
        let mut sigma = 0.0;
        for i in k + 2..m {
            sigma += a[(i, k)] * a[(i, k)];
        }
        if sigma == 0.0 {
            continue;
        }
        let mu = (x0 * x0 + sigma).sqrt();
        let v0 = if x0 <= 0.0 { x0 - mu } else { -sigma / (x0 + mu) };
        let beta = 2.0 * v0 * v0 / (sigma + v0 * v0);
        v[k + 1] = 1.0;
        for i in k + 2..m {
            v[i] = a[(i, k)] / v0;
        }
        // p = β A₂₂ v, w = p − (β pᵀv / 2) v, A₂₂ −= v wᵀ + w vᵀ.
        let mut pv = 0.0;
        for i in k + 1..m {
            let mut s = 0.0;
            for j in k + 1..m {
                s += a[(i, j)] * v[j];
            }
            p[i] = beta * s;
            pv += p[i] * v[i];
        }
        let h = 0.5 * beta * pv;
        for i in k + 1..m {
            p[i] -= h * v[i];
        }
        for j in k + 1..m {
            for i in j..m {
                let x = a[(i, j)] - v[i] * p[j] - p[i] * v[j];
                a[(i, j)] = x;
                a[(j, i)] = x;
            }
        }
        a[(k + 1, k)] = mu;
        a[(k, k + 1)] = mu;
        for i in k + 2..m {
            a[(i, k)] = 0.0;
            a[(k, i)] = 0.0;
        }
    }
}

/// The symmetric QR algorithm (G&VL Alg. 8.3.3) on the symmetric tridiagonal top-left `m×m`
/// block of `a`: on return its diagonal holds the eigenvalues. Each implicit step
/// (Alg. 8.3.2) chases the bulge of the Wilkinson-shifted first rotation down the unreduced
/// block `lo..=hi`, `T ← Gᵀ T G` on the rows and columns the rotation touches.
fn tridiagonal_qr(a: &mut DMatrix<f64>, m: usize) {
    let eps = f64::EPSILON;
    let negligible =
        |a: &DMatrix<f64>, i: usize| a[(i, i - 1)].abs() <= eps * (a[(i, i)].abs() + a[(i - 1, i - 1)].abs());
    let mut hi = m - 1;
    // At most 30 steps per eigenvalue (two or three are usual, convergence is cubic).
    let mut budget = 30 * m;
    while hi > 0 && budget > 0 {
        if negligible(a, hi) || !a[(hi, hi - 1)].is_finite() {
            a[(hi, hi - 1)] = 0.0;
            a[(hi - 1, hi)] = 0.0;
            hi -= 1;
            continue;
        }
        let mut lo = hi - 1;
        while lo > 0 && !negligible(a, lo) {
            lo -= 1;
        }
        if lo > 0 {
            a[(lo, lo - 1)] = 0.0;
            a[(lo - 1, lo)] = 0.0;
        }
        budget -= 1;
        // Wilkinson shift: the eigenvalue of the trailing 2×2 closer to t_hh.
        let d = 0.5 * (a[(hi - 1, hi - 1)] - a[(hi, hi)]);
        let b = a[(hi, hi - 1)];
        let mu = a[(hi, hi)] - b * b / (d + d.signum() * d.hypot(b));
        let mut x = a[(lo, lo)] - mu;
        let mut z = a[(lo + 1, lo)];
        for k in lo..hi {
            // Givens (G&VL Alg. 5.1.3): [c s; −s c]ᵀ [x; z] = [r; 0].
            let (c, s) = if z == 0.0 {
                (1.0, 0.0)
            } else if z.abs() > x.abs() {
                let tau = -x / z;
                let s = 1.0 / (1.0 + tau * tau).sqrt();
                (s * tau, s)
            } else {
                let tau = -z / x;
                let c = 1.0 / (1.0 + tau * tau).sqrt();
                (c, c * tau)
            };
            let j0 = if k > lo { k - 1 } else { lo };
            let j1 = (k + 2).min(hi);
            // Rows k, k+1 (Gᵀ T), then columns k, k+1 (T G).
            for j in j0..=j1 {
                let (u, w) = (a[(k, j)], a[(k + 1, j)]);
                a[(k, j)] = c * u - s * w;
                a[(k + 1, j)] = s * u + c * w;
            }
            for i in j0..=j1 {
                let (u, w) = (a[(i, k)], a[(i, k + 1)]);
                a[(i, k)] = c * u - s * w;
                a[(i, k + 1)] = s * u + c * w;
            }
            if k > lo {
                // The bulge at (k+1, k−1) is annihilated.
                a[(k + 1, k - 1)] = 0.0;
                a[(k - 1, k + 1)] = 0.0;
            }
            if k + 1 < hi {
                x = a[(k + 1, k)];
                z = a[(k + 2, k)];
            }
        }
    }
}

/// Householder QR (Golub & Van Loan §5.2.2) of the `n×m` matrix `A` (`m ≤ n`) held
/// column-major in `a[..n·m]` (column `j` at `a[j·n..]`), in place: on return the upper
/// triangle of the first `m` rows is `R` (`A = Q R`, `Q = H_0 ⋯ H_{m−1}`), below the
/// diagonal of column `j` the reflector `v_j` (`v_j[j] = 1` implied), and
/// `H_j = I − beta[j] v_j v_jᵀ`. `R`'s diagonal may be negative. Allocation-free.
pub fn householder_qr(a: &mut [f64], n: usize, m: usize, beta: &mut [f64]) {
    for j in 0..m {
        let cj = j * n;
        let x0 = a[cj + j];
        let mut sigma = 0.0;
        for i in j + 1..n {
            sigma += a[cj + i] * a[cj + i];
        }
        if sigma == 0.0 {
            beta[j] = 0.0;
            continue;
        }
        let norm = (x0 * x0 + sigma).sqrt();
        let alpha = if x0 <= 0.0 { norm } else { -norm };
        let v0 = x0 - alpha;
        for i in j + 1..n {
            a[cj + i] /= v0;
        }
        a[cj + j] = alpha;
        let tau = (alpha - x0) / alpha;
        beta[j] = tau;
        for c in j + 1..m {
            let cc = c * n;
            let mut w = a[cc + j];
            for i in j + 1..n {
                w += a[cj + i] * a[cc + i];
            }
            w *= tau;
            a[cc + j] -= w;
            for i in j + 1..n {
                a[cc + i] -= w * a[cj + i];
            }
        }
    }
}

/// The first `m` columns of `Q = H_0 ⋯ H_{m−1}` of a [`householder_qr`] (`qr`, `beta`)
/// into `q[..n·m]` (column-major, orthonormal columns spanning the range of `A`).
pub fn householder_q(qr: &[f64], n: usize, m: usize, beta: &[f64], q: &mut [f64]) {
    for c in 0..m {
        for i in 0..n {
            q[c * n + i] = if i == c { 1.0 } else { 0.0 };
        }
    }
    for j in (0..m).rev() {
        let tau = beta[j];
        if tau == 0.0 {
            continue;
        }
        let cj = j * n;
        for c in j..m {
            let cc = c * n;
            let mut w = q[cc + j];
            for i in j + 1..n {
                w += qr[cj + i] * q[cc + i];
            }
            w *= tau;
            q[cc + j] -= w;
            for i in j + 1..n {
                q[cc + i] -= w * qr[cj + i];
            }
        }
    }
}
