//! Pseudo-inverse policies: Moore–Penrose conditions, J̇⁺ against finite differences, and
//! boundedness of the damped and SVD policies at and near the singular straight arm.

mod common;

use common::{H, Rng, axpy, lwa4_setup};
use lwa4_ctrl::pinv::{pseudo_inverse, pseudo_inverse_dot, weights};
use lwa4_ctrl::{CtrlError, PinvPolicy};
use lwa4_kin::math::Jacobian;
use lwa4_kin::math::jjt;
use lwa4_kin::{Robot, Workspace};
use nalgebra::{DMatrix, Matrix3};

fn jac(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Jacobian {
    lwa4_kin::tool_jacobian(robot, ws, q).unwrap().clone()
}

fn jdot(robot: &Robot, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> Jacobian {
    lwa4_kin::tool_jacobian_dot(robot, ws, q, qd).unwrap().clone()
}

fn pos_rows(j: &Jacobian) -> DMatrix<f64> {
    DMatrix::from_fn(3, j.ncols(), |r, c| j[(r, c)])
}

#[test]
fn exact_policy_is_the_moore_penrose_inverse() {
    let (robot, mut ws, mut rng) = lwa4_setup(1);
    for _ in 0..50 {
        let q = rng.config(7);
        let j = jac(&robot, &mut ws, &q);
        let jp = pseudo_inverse(&PinvPolicy::Exact, &j).unwrap();
        let j3 = pos_rows(&j);
        // J J⁺ = I (eq. 5.7), and the four Penrose conditions (eq. 5.6).
        assert!((&j3 * &jp - DMatrix::<f64>::identity(3, 3)).amax() < 1e-10, "J J⁺ = I");
        assert!((&j3 * &jp * &j3 - &j3).amax() < 1e-10);
        assert!((&jp * &j3 * &jp - &jp).amax() < 1e-9);
        let p = &jp * &j3;
        assert!((p.transpose() - &p).amax() < 1e-10);
        // Against an independent inverse: nalgebra's SVD pseudo-inverse (allocating; test only).
        let reference = j3.clone().pseudo_inverse(1e-14).unwrap();
        assert!((&jp - reference).amax() < 1e-9 * jp.amax().max(1.0));
    }
}

#[test]
fn pinv_dot_matches_finite_differences() {
    let (robot, mut ws, mut rng) = lwa4_setup(2);
    // The damped policy with a threshold below σ_min is exact; the SVD policy with a tiny
    // cutoff drops nothing. The J̇⁺ formula is the true derivative for all three.
    let policies = [
        PinvPolicy::Exact,
        PinvPolicy::Damped { threshold: 1e-4, max_damping: 0.05 },
        PinvPolicy::Svd { threshold: 1e-6 },
    ];
    for _ in 0..30 {
        let q = rng.config(7);
        let qd = rng.vec(7, -1.0, 1.0);
        let j = jac(&robot, &mut ws, &q);
        let jd = jdot(&robot, &mut ws, &q, &qd);
        for pol in &policies {
            let analytic = pseudo_inverse_dot(pol, &j, &jd).unwrap();
            let jp = pseudo_inverse(pol, &jac(&robot, &mut ws, &axpy(&q, H, &qd))).unwrap();
            let jm = pseudo_inverse(pol, &jac(&robot, &mut ws, &axpy(&q, -H, &qd))).unwrap();
            let fd = (jp - jm) / (2.0 * H);
            let err = (&analytic - &fd).amax();
            assert!(err < 1e-6 * fd.amax().max(1.0), "{pol:?}: J̇⁺ error {err:e}");
        }
    }
}

#[test]
fn exact_policy_fails_at_the_straight_arm() {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let j = jac(&robot, &mut ws, &[0.0; 7]);
    match weights(&PinvPolicy::Exact, &jjt(&j)) {
        Err(CtrlError::Singular { sigma_min }) => assert!(sigma_min < 1e-7, "σ_min = {sigma_min}"),
        other => panic!("expected Singular, got {other:?}"),
    }
    assert!(matches!(pseudo_inverse(&PinvPolicy::Exact, &j), Err(CtrlError::Singular { .. })));
    // A non-finite A is singular too (no NaN leaks out).
    let nan = Matrix3::from_element(f64::NAN);
    assert!(matches!(weights(&PinvPolicy::Exact, &nan), Err(CtrlError::Singular { .. })));
}

#[test]
fn damped_policy_is_finite_and_bounded_at_and_near_singularity() {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let pol = PinvPolicy::damped();
    let bj = pol.pinv_norm_bound();
    let bw = pol.weight_norm_bound();
    let mut rng = Rng::new(3);
    let mut worst: f64 = 0.0;
    // q = 0 exactly, and ever closer to it along random directions.
    let mut qs = vec![vec![0.0; 7]];
    for k in 0..40 {
        let scale = 10f64.powf(-(k as f64) / 4.0);
        qs.push(rng.vec(7, -scale, scale));
    }
    for q in &qs {
        let j = jac(&robot, &mut ws, q);
        let pw = weights(&pol, &jjt(&j)).unwrap();
        let jp = pseudo_inverse(&pol, &j).unwrap();
        assert!(jp.iter().all(|x| x.is_finite()));
        let n_jp = jp.singular_values()[0];
        let n_w = pw.w.symmetric_eigenvalues().amax();
        assert!(n_jp <= bj * (1.0 + 1e-12), "‖J⁺‖ = {n_jp} > B_J = {bj}");
        assert!(n_w <= bw * (1.0 + 1e-12), "‖W‖ = {n_w} > B_W = {bw}");
        worst = worst.max(n_jp / bj);
        // Below the threshold the damping is on, and P = I − J⁺J stays a contraction.
        if pw.sigma[0] < 0.04 {
            assert!(pw.damping > 0.0);
        }
        let p = DMatrix::<f64>::identity(7, 7) - &jp * pos_rows(&j);
        assert!(p.symmetric_eigenvalues().iter().all(|&e| e > -1e-12 && e <= 1.0 + 1e-12));
    }
    // The bound is tight enough to mean something: some configuration comes within 40 %.
    assert!(worst > 0.6, "bound is loose: best ratio {worst}");
}

#[test]
fn damped_bound_holds_over_a_scan_of_sigma_min() {
    // ‖J⁺‖ for a diagonal "Jacobian" with one singular value swept through [0, 2ε]: the
    // documented bound must hold and be approached.
    for &(eps, lmax) in &[(0.04, 0.04), (0.05, 0.01), (0.02, 0.2)] {
        let pol = PinvPolicy::Damped { threshold: eps, max_damping: lmax };
        let bj = pol.pinv_norm_bound();
        let mut best: f64 = 0.0;
        for i in 0..=4000 {
            let s = 2.0 * eps * i as f64 / 4000.0;
            let a = Matrix3::from_diagonal(&nalgebra::Vector3::new(s * s, 0.25, 0.36));
            let pw = weights(&pol, &a).unwrap();
            let ns = s * pw.w[(0, 0)]; // σ/(σ² + λ²)
            assert!(ns <= bj * (1.0 + 1e-12), "ε = {eps}, λ = {lmax}, σ = {s}: {ns} > {bj}");
            best = best.max(ns);
        }
        assert!(best > 0.5 * bj, "ε = {eps}, λ = {lmax}: max {best} vs bound {bj}");
    }
}

#[test]
fn damping_is_c1_at_the_threshold() {
    let (eps, lmax) = (0.04, 0.04);
    let pol = PinvPolicy::Damped { threshold: eps, max_damping: lmax };
    let lam2 =
        |s: f64| weights(&pol, &Matrix3::from_diagonal(&nalgebra::Vector3::new(s * s, 1.0, 1.0))).unwrap().damping;
    assert_eq!(lam2(eps), 0.0);
    assert_eq!(lam2(eps * 1.01), 0.0);
    // One-sided slope from below → 0 at ε: the difference quotient λ²(ε − h)/h is O(h)
    // (≈ 4 λ_max² h/ε²), so it halves with h; the C⁰-only law 1 − (σ/ε)² would give the
    // constant 2 λ_max²/ε instead.
    for &h in &[1e-4, 1e-5, 1e-6] {
        let dq = lam2(eps - h) / h;
        let expect = 4.0 * lmax * lmax * h / (eps * eps);
        assert!((dq / expect - 1.0).abs() < 0.01, "h = {h}: {dq} vs {expect}");
    }
    assert!((lam2(0.0) - lmax * lmax).abs() < 1e-18);
}

#[test]
fn svd_policy_is_bounded_by_its_cutoff() {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let pol = PinvPolicy::svd();
    for q in [vec![0.0; 7], vec![1e-5, -2e-6, 3e-6, 1e-6, 0.0, 2e-5, 0.0]] {
        let j = jac(&robot, &mut ws, &q);
        let jp = pseudo_inverse(&pol, &j).unwrap();
        assert!(jp.iter().all(|x| x.is_finite()));
        assert!(jp.singular_values()[0] <= pol.pinv_norm_bound() * (1.0 + 1e-12));
    }
    // Away from singularities it equals the exact one.
    let q = [0.3, -0.5, 0.2, -1.0, 0.4, 0.6, -0.2];
    let j = jac(&robot, &mut ws, &q);
    let a = pseudo_inverse(&pol, &j).unwrap();
    let b = pseudo_inverse(&PinvPolicy::Exact, &j).unwrap();
    assert!((a - b).amax() < 1e-10);
}

#[test]
fn policy_validation() {
    for bad in [
        PinvPolicy::Damped { threshold: 0.0, max_damping: 0.1 },
        PinvPolicy::Damped { threshold: -1.0, max_damping: 0.1 },
        PinvPolicy::Damped { threshold: 0.1, max_damping: f64::NAN },
        PinvPolicy::Svd { threshold: -0.1 },
        PinvPolicy::Svd { threshold: f64::INFINITY },
    ] {
        assert!(matches!(bad.validate(), Err(CtrlError::InvalidParameter { .. })), "{bad:?}");
    }
    assert!(PinvPolicy::Exact.validate().is_ok());
    assert!(PinvPolicy::damped().validate().is_ok());
    assert_eq!(PinvPolicy::Exact.pinv_norm_bound(), f64::INFINITY);
}

#[test]
fn closed_form_eigenvalues_match_the_iterative_solver() {
    use lwa4_ctrl::pinv::symmetric_eigenvalues3;
    let mut rng = Rng::new(4);
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let mut cases: Vec<Matrix3<f64>> = Vec::new();
    for _ in 0..2000 {
        let m = Matrix3::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        cases.push(m * m.transpose());
        cases.push(jjt(&jac(&robot, &mut ws, &rng.config(7))));
    }
    // Nearly repeated and exactly repeated eigenvalues, rank deficiency, zero, diagonal.
    for (l0, l1, l2) in [(1.0, 1.0, 1.0), (1.0, 1.0 + 1e-9, 2.0), (1e-20, 1.0, 1.0), (0.0, 0.0, 3.0), (0.0, 0.0, 0.0)] {
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -1.1, 2.0);
        cases.push(r.matrix() * Matrix3::from_diagonal(&nalgebra::Vector3::new(l0, l1, l2)) * r.matrix().transpose());
    }
    cases.push(Matrix3::from_diagonal(&nalgebra::Vector3::new(3.0, 1.0, 2.0)));
    cases.push(jjt(&jac(&robot, &mut ws, &[0.0; 7])));
    for a in cases {
        let fast = symmetric_eigenvalues3(&a);
        let ev = a.symmetric_eigenvalues();
        let mut slow = [ev[0], ev[1], ev[2]];
        slow.sort_by(|x, y| x.total_cmp(y));
        let scale = a.norm().max(1e-300);
        for i in 0..3 {
            assert!((fast[i] - slow[i]).abs() <= 1e-14 * scale, "{a:?}: {fast:?} vs {slow:?}");
        }
        assert!(fast[0] <= fast[1] && fast[1] <= fast[2]);
    }
}
