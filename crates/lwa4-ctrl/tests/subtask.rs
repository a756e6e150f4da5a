//! The subtask controller (eqs. 5.13, 5.14, 5.22): null-space properties (eqs. 5.15–5.17)
//! and agreement with a dense transcription using an independent pseudo-inverse.

mod common;

use common::{H, Rng, assert_close_vec, axpy, lwa4_setup};
use lwa4_ctrl::PinvPolicy;
use lwa4_ctrl::pinv::weights;
use lwa4_ctrl::subtask::{SubtaskOut, free_self_motion, project, subtask_acceleration};
use lwa4_kin::math::Jacobian;
use lwa4_kin::math::{jjt, jjt_dot};
use lwa4_kin::{Robot, Workspace};
use nalgebra::{DMatrix, DVector};

fn pos_rows(j: &Jacobian) -> DMatrix<f64> {
    DMatrix::from_fn(3, j.ncols(), |r, c| j[(r, c)])
}

/// nalgebra's SVD pseudo-inverse of the position rows at q (independent of lwa4-ctrl).
fn svd_pinv(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> DMatrix<f64> {
    pos_rows(lwa4_kin::tool_jacobian(robot, ws, q).unwrap()).pseudo_inverse(1e-14).unwrap()
}

struct Case {
    j: Jacobian,
    jd: Jacobian,
    q: Vec<f64>,
    qd: Vec<f64>,
    g: DVector<f64>,
    gd: DVector<f64>,
    kn: DVector<f64>,
}

fn case(rng: &mut Rng, robot: &Robot, ws: &mut Workspace) -> Case {
    let q = rng.config(7);
    let qd = rng.vec(7, -1.0, 1.0);
    let j = lwa4_kin::tool_jacobian(robot, ws, &q).unwrap().clone();
    let jd = lwa4_kin::tool_jacobian_dot(robot, ws, &q, &qd).unwrap().clone();
    Case {
        j,
        jd,
        q,
        qd,
        g: DVector::from_vec(rng.vec(7, -2.0, 2.0)),
        gd: DVector::from_vec(rng.vec(7, -2.0, 2.0)),
        kn: DVector::from_vec(rng.vec(7, 10.0, 200.0)),
    }
}

fn run(c: &Case) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let pw = weights(&PinvPolicy::Exact, &jjt(&c.j)).unwrap();
    let ad = jjt_dot(&c.j, &c.jd);
    let (mut en, mut tn, mut tnn) = (DVector::zeros(7), DVector::zeros(7), DVector::zeros(7));
    subtask_acceleration(
        &c.j,
        &c.jd,
        &pw.w,
        &ad,
        &c.g,
        &c.gd,
        &c.qd,
        &c.kn,
        SubtaskOut { e_n_dot: &mut en, theta_n_dot: &mut tn, theta_n_ddot: &mut tnn },
    );
    (en, tn, tnn)
}

#[test]
fn projector_annihilates_j() {
    // Eq. 5.15: J (I − J⁺J) = 0, column by column.
    let (robot, mut ws, mut rng) = lwa4_setup(10);
    for _ in 0..100 {
        let q = rng.config(7);
        let j = lwa4_kin::tool_jacobian(&robot, &mut ws, &q).unwrap().clone();
        let pw = weights(&PinvPolicy::Exact, &jjt(&j)).unwrap();
        let j3 = pos_rows(&j);
        let mut col = DVector::zeros(7);
        for k in 0..7 {
            let mut e = vec![0.0; 7];
            e[k] = 1.0;
            project(&j, &pw.w, &e, &mut col);
            assert!((&j3 * &col).amax() < 1e-10, "J P e_{k} = {:?}", &j3 * &col);
        }
    }
}

#[test]
fn theta_n_ddot_lies_in_the_null_space() {
    // Eqs. 5.15–5.17: J θ̈_N = 0 for any g, ġ (full-rank J, exact policy).
    let (robot, mut ws, mut rng) = lwa4_setup(11);
    for _ in 0..200 {
        let c = case(&mut rng, &robot, &mut ws);
        let (en, tn, tnn) = run(&c);
        let j3 = pos_rows(&c.j);
        let scale = tnn.amax().max(1.0);
        assert!((&j3 * &tnn).amax() < 1e-10 * scale, "J θ̈_N = {:?}", &j3 * &tnn);
        assert!((&j3 * &en).amax() < 1e-10, "J ė_N");
        assert!((&j3 * &tn).amax() < 1e-10, "J θ̇_N");
    }
}

// Deliberate repetition: each test draws its own cases and checks one property of them.
#[test]
fn matches_a_dense_transcription_with_an_independent_pinv() {
    // θ̈_N = (I − J⁺J) ġ − (J⁺ J̇ J⁺ + J̇⁺) J g + K_N (I − J⁺J)(g − q̇), with J⁺ from
    // nalgebra's SVD and J̇⁺ from central differences of it along q̇.
    let (robot, mut ws, mut rng) = lwa4_setup(12);
    for _ in 0..30 {
        let c = case(&mut rng, &robot, &mut ws);
        let (en, tn, tnn) = run(&c);
        let jp = svd_pinv(&robot, &mut ws, &c.q);
        let jp_dot = (svd_pinv(&robot, &mut ws, &axpy(&c.q, H, &c.qd))
            - svd_pinv(&robot, &mut ws, &axpy(&c.q, -H, &c.qd)))
            / (2.0 * H);
        let j3 = pos_rows(&c.j);
        let jd3 = pos_rows(&c.jd);
        let p = DMatrix::<f64>::identity(7, 7) - &jp * &j3;
        let qd = DVector::from_column_slice(&c.qd);
        let en_ref = &p * (&c.g - &qd); // eq. 5.22
        let tn_ref = &p * &qd;
        // The deviation of the module docs: P K_N ė_N (= K_N ė_N for K_N = k I, below).
        let tnn_ref = &p * &c.gd - (&jp * &jd3 * &jp + &jp_dot) * (&j3 * &c.g) + &p * c.kn.component_mul(&en_ref);
        assert_close_vec(&en, &en_ref, 1e-9, "ė_N");
        assert_close_vec(&tn, &tn_ref, 1e-9, "θ̇_N");
        assert_close_vec(&tnn, &tnn_ref, 1e-6, "θ̈_N");
        // eq. 5.13 form: ė_N = P g − θ̇_N
        assert_close_vec(&en, &(&p * &c.g - &tn), 1e-9, "ė_N = P g − θ̇_N");
    }
}

#[test]
fn uniform_kn_is_exactly_eq_5_14() {
    // With the thesis's K_N = k I, P K_N ė_N = K_N ė_N: eq. 5.14 unprojected.
    let (robot, mut ws, mut rng) = lwa4_setup(14);
    for _ in 0..30 {
        let mut c = case(&mut rng, &robot, &mut ws);
        c.kn = DVector::from_element(7, 100.0);
        let (en, _, tnn) = run(&c);
        let jp = svd_pinv(&robot, &mut ws, &c.q);
        let jp_dot = (svd_pinv(&robot, &mut ws, &axpy(&c.q, H, &c.qd))
            - svd_pinv(&robot, &mut ws, &axpy(&c.q, -H, &c.qd)))
            / (2.0 * H);
        let (j3, jd3) = (pos_rows(&c.j), pos_rows(&c.jd));
        let p = DMatrix::<f64>::identity(7, 7) - &jp * &j3;
        let tnn_514 = &p * &c.gd - (&jp * &jd3 * &jp + &jp_dot) * (&j3 * &c.g) + &en * 100.0;
        assert_close_vec(&tnn, &tnn_514, 1e-6, "θ̈_N (eq. 5.14 verbatim)");
    }
}

#[test]
fn unprojected_feedback_with_nonuniform_kn_would_leave_the_null_space() {
    // Why the deviation: J K_N ė_N ≠ 0 for a non-uniform diagonal K_N (eq. 5.17 fails).
    let (robot, mut ws, mut rng) = lwa4_setup(15);
    let c = case(&mut rng, &robot, &mut ws);
    let (en, _, _) = run(&c);
    let leak = pos_rows(&c.j) * c.kn.component_mul(&en);
    assert!(leak.amax() > 1e-3, "J K_N ė_N = {leak:?}");
}

#[test]
fn free_self_motion_sets_theta_n_ddot_to_zero() {
    let (robot, mut ws, mut rng) = lwa4_setup(13);
    let c = case(&mut rng, &robot, &mut ws);
    let pw = weights(&PinvPolicy::Exact, &jjt(&c.j)).unwrap();
    let (mut en, mut tn, mut tnn) = (DVector::zeros(7), DVector::from_element(7, 1.0), DVector::from_element(7, 1.0));
    free_self_motion(&c.j, &pw.w, &c.qd, SubtaskOut { e_n_dot: &mut en, theta_n_dot: &mut tn, theta_n_ddot: &mut tnn });
    assert_eq!(tnn, DVector::zeros(7));
    assert_close_vec(&en, &(-&tn), 0.0, "ė_N = −θ̇_N");
    let jp = svd_pinv(&robot, &mut ws, &c.q);
    let p = DMatrix::<f64>::identity(7, 7) - &jp * pos_rows(&c.j);
    assert_close_vec(&tn, &(&p * DVector::from_column_slice(&c.qd)), 1e-9, "θ̇_N = P q̇");
}
