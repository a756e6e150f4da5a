//! Small dense symmetric eigen-decomposition and pseudo-inverses on preallocated buffers
//! (the task stack's projected Jacobians have a row count known only at set-up, up to n).
//!
//! Cyclic Jacobi (Golub & Van Loan, *Matrix Computations*, 4th ed., §8.5.2, Alg. 8.5.3):
//! for the Gram matrix `G = J̃ J̃ᵀ` of a level it gives eigenvalues `λ_i = σ_i²` with high
//! relative accuracy and orthonormal eigenvectors, in place, without allocating.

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
