//! Manipulability and task-compatibility measures (`measures.rs`): values from the Jacobian,
//! analytic gradients against central differences of the values, and gradient time
//! derivatives against central differences of the gradients along `q̇`.
//!
//! Step `H` = 1e-6 throughout; tolerance 1e-6 relative to the largest entry + 1e-10 · scale
//! absolute for gradients, + 1e-8 · scale for gradient time derivatives (differences of an
//! analytic gradient whose own round-off is ~1e-15 · scale), where scale is the natural size of the measure, `(tr J Jᵀ)³` for the
//! determinant, `tr J Jᵀ` for the compatibility index, `(tr J Jᵀ)^{3/2}` for w
//! (central-difference round-off is ε·|f|/H; near a singularity det itself is round-off). The measures are products of up to six Jacobian entries, so their
//! third derivatives, which set the O(H²) truncation error, are larger than those of `J`.

mod common;

use common::*;
use lwa4_kin::math::{Mat3, Vec3};
use lwa4_kin::measures::{adjugate3, compatibility_terms, det_jjt_terms};
use lwa4_kin::*;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// `J_v J_vᵀ` computed here from the public Jacobian.
fn jjt(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Mat3 {
    let j = tool_jacobian(robot, ws, q).unwrap();
    let jv = j.fixed_rows::<3>(0).into_owned();
    let a = &jv * jv.transpose();
    Mat3::from_column_slice(a.as_slice())
}

/// Asserts an analytic gradient against central differences of a scalar function of `q`.
#[track_caller]
fn check_gradient(grad: &DVector<f64>, q: &[f64], scale: f64, mut f: impl FnMut(&[f64]) -> f64, what: &str) {
    let fd = DMatrix::from_fn(q.len(), 1, |k, _| (f(&bump(q, k, H)) - f(&bump(q, k, -H))) / (2.0 * H));
    assert_close(&dm_vec(grad), &fd, 1e-6, 1e-10 * scale, what);
}

/// Asserts an analytic gradient time derivative against central differences of the
/// gradient along `q̇`.
#[track_caller]
fn check_gradient_dot(
    grad_dot: &DVector<f64>,
    q: &[f64],
    qd: &[f64],
    scale: f64,
    mut g: impl FnMut(&[f64]) -> DVector<f64>,
    what: &str,
) {
    let fd = central(H, |t| dm_vec(&g(&along(q, qd, t))));
    assert_close(&dm_vec(grad_dot), &fd, 1e-6, 1e-8 * scale, what);
}

// Deliberate repetition: each property opens with the same `zoo_cases` loop (set-up in common), as proptest! wants
// one test function per property.
proptest! {
    #![proptest_config(cases(12))]

    /// Values: `det(J Jᵀ)`, `w = √det`, `uᵀ J Jᵀ u` agree with the Jacobian; gradients agree
    /// with finite differences of the values.
    #[test]
    fn gradients_are_derivatives_of_the_measures(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, mut ws, mut w2, .. } in cases {
            for _ in 0..3 {
                let q = rng.q(&robot);
                // A direction of any length: the functions normalise it.
                let u = rng.unit3() * rng.range(0.2, 5.0);
                let un = u.normalize();
                let a = jjt(&robot, &mut ws, &q);
                let tr = a.trace();
                let det = det_jjt(&robot, &mut ws, &q).unwrap();
                prop_assert!((det - a.determinant()).abs() <= 1e-13 * (1.0 + a.norm().powi(3)), "{name}: det");
                let w = manipulability(&robot, &mut ws, &q).unwrap();
                prop_assert!((w - det.max(0.0).sqrt()).abs() <= 1e-15 * (1.0 + w), "{name}: w");
                let c = compatibility(&robot, &mut ws, &q, &u).unwrap();
                prop_assert!((c - un.dot(&(a * un))).abs() <= 1e-13 * (1.0 + c), "{name}: compatibility");

                let g = det_jjt_gradient(&robot, &mut ws, &q).unwrap().clone();
                check_gradient(&g, &q, tr.powi(3), |q| det_jjt(&robot, &mut w2, q).unwrap(), &format!("{name}: ∂det/∂q"));
                let g = compatibility_gradient(&robot, &mut ws, &q, &u).unwrap().clone();
                check_gradient(&g, &q, tr, |q| compatibility(&robot, &mut w2, q, &u).unwrap(), &format!("{name}: ∂c/∂q"));
                // √det has a derivative only away from singularities; a 1-joint arm is
                // always singular (rank 1 < 3), and so are 2-joint arms.
                if robot.dof() >= 3 && det > 1e-8 {
                    let g = manipulability_gradient(&robot, &mut ws, &q).unwrap().clone();
                    check_gradient(&g, &q, tr.powf(1.5), |q| manipulability(&robot, &mut w2, q).unwrap(), &format!("{name}: ∂w/∂q"));
                }
            }
        }
    }

    /// Time derivatives of the gradients against central differences of the analytic
    /// gradients along `q̇`; each `*_gradient_dot` also leaves the gradient in `ws.grad`.
    #[test]
    fn gradient_dots_are_time_derivatives_of_the_gradients(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, mut ws, mut w2, .. } in cases {
            for _ in 0..3 {
                let (q, qd, _) = state(&mut rng, &robot);
                let u = rng.unit3() * rng.range(0.2, 5.0);
                let tr = jjt(&robot, &mut w2, &q).trace();

                let gd = det_jjt_gradient_dot(&robot, &mut ws, &q, &qd).unwrap().clone();
                let g = ws.grad.clone();
                prop_assert_eq!(&g, det_jjt_gradient(&robot, &mut w2, &q).unwrap());
                check_gradient_dot(&gd, &q, &qd, tr.powi(3), |q| det_jjt_gradient(&robot, &mut w2, q).unwrap().clone(), &format!("{name}: d/dt ∂det/∂q"));

                let gd = compatibility_gradient_dot(&robot, &mut ws, &q, &qd, &u).unwrap().clone();
                let g = ws.grad.clone();
                prop_assert_eq!(&g, compatibility_gradient(&robot, &mut w2, &q, &u).unwrap());
                check_gradient_dot(&gd, &q, &qd, tr, |q| compatibility_gradient(&robot, &mut w2, q, &u).unwrap().clone(), &format!("{name}: d/dt ∂c/∂q"));

                if robot.dof() >= 3 && det_jjt(&robot, &mut ws, &q).unwrap() > 1e-8 {
                    let gd = manipulability_gradient_dot(&robot, &mut ws, &q, &qd).unwrap().clone();
                    let g = ws.grad.clone();
                    let g2 = manipulability_gradient(&robot, &mut w2, &q).unwrap().clone();
                    assert_close(&dm_vec(&g), &dm_vec(&g2), 1e-14, 1e-16, "gradient left by manipulability_gradient_dot");
                    check_gradient_dot(&gd, &q, &qd, tr.powf(1.5), |q| manipulability_gradient(&robot, &mut w2, q).unwrap().clone(), &format!("{name}: d/dt ∂w/∂q"));
                }
            }
        }
    }

    /// The building blocks on their own: `det_jjt_terms` and `compatibility_terms` return the
    /// value and `d/dt det` (checked against FD of det along `q̇`), and `adjugate3` is
    /// `det(A) A⁻¹`.
    #[test]
    fn terms_and_adjugate(seed in any::<u64>()) {
        let mut rng = Gen::new(seed);
        let (robot, _) = lwa4_reference();
        let mut ws = Workspace::new(&robot);
        let mut w2 = Workspace::new(&robot);
        let (q, qd, _) = state(&mut rng, &robot);
        let mut grad = DVector::zeros(7);
        let mut grad_dot = DVector::zeros(7);
        tool_jacobian_dot(&robot, &mut ws, &q, &qd).unwrap();
        tool_jacobian_from_state(&robot, &mut ws);
        let (det, det_dot) = det_jjt_terms(&robot, &ws.jacobian, Some(&ws.jacobian_dot), &mut grad, Some(&mut grad_dot));
        prop_assert!((det - det_jjt(&robot, &mut w2, &q).unwrap()).abs() < 1e-15);
        let fd = (det_jjt(&robot, &mut w2, &along(&q, &qd, H)).unwrap() - det_jjt(&robot, &mut w2, &along(&q, &qd, -H)).unwrap()) / (2.0 * H);
        prop_assert!((det_dot - fd).abs() < 1e-6 * fd.abs() + 1e-12, "d det/dt {det_dot} vs {fd}");
        // Without J̇: the gradient only, and d det/dt reported as 0.
        let mut g2 = DVector::zeros(7);
        let (det2, dd2) = det_jjt_terms(&robot, &ws.jacobian, None, &mut g2, None);
        prop_assert_eq!((det2, dd2), (det, 0.0));
        prop_assert_eq!(&g2, &grad);
        let u = rng.unit3();
        let c = compatibility_terms(&robot, &ws.jacobian, None, &u, &mut g2, None);
        prop_assert!((c - compatibility(&robot, &mut w2, &q, &u).unwrap()).abs() < 1e-15);

        let m = Mat3::from_fn(|_, _| rng.range(-1.0, 1.0));
        let a = m * m.transpose() + Mat3::identity() * 0.1;
        let adj = adjugate3(&a);
        prop_assert!((adj - a.try_inverse().unwrap() * a.determinant()).norm() < 1e-13);
    }
}

/// Thesis check value (docs/design.md §3): w(q0) = 0.039849, and its gradient is finite there.
#[test]
fn manipulability_at_q0() {
    let r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let w = manipulability(&r, &mut ws, &LWA4_Q0).unwrap();
    assert!((w - 0.039849).abs() < 5e-7, "{w}");
    let det = det_jjt(&r, &mut ws, &LWA4_Q0).unwrap();
    assert!((det - w * w).abs() < 1e-17);
    let g = manipulability_gradient(&r, &mut ws, &LWA4_Q0).unwrap();
    assert!(g.iter().all(|v| v.is_finite()));
}

/// At the straight arm q = 0 the position Jacobian has rank 2: det(J Jᵀ) = 0, but its
/// gradient is still defined (adjugate form) and matches finite differences; w's is not.
#[test]
fn det_gradient_is_defined_at_the_singular_straight_arm() {
    let r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let mut w2 = Workspace::new(&r);
    let q = [0.0; 7];
    assert_eq!(det_jjt(&r, &mut ws, &q).unwrap(), 0.0);
    let g = det_jjt_gradient(&r, &mut ws, &q).unwrap().clone();
    let tr = jjt(&r, &mut w2, &q).trace();
    check_gradient(&g, &q, tr.powi(3), |q| det_jjt(&r, &mut w2, q).unwrap(), "∂det/∂q at q = 0");
    // At a singularity the first-order change vanishes: det has a minimum there.
    assert!(g.norm() < 1e-12, "{g}");
    assert!(matches!(manipulability_gradient(&r, &mut ws, &q), Err(KinError::Singular(_))));
}

/// Compatibility of the straight arm: no velocity along z (uᵀJJᵀu = 0 for u = z), full in x.
#[test]
fn compatibility_of_the_straight_arm() {
    let r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let q = [0.0; 7];
    assert!(compatibility(&r, &mut ws, &q, &Vec3::z()).unwrap().abs() < 1e-30);
    let cx = compatibility(&r, &mut ws, &q, &Vec3::x()).unwrap();
    // Σ lever² over joints 2, 4, 6 (about −y) = 0.720948² + 0.392948² + 0.0757²
    let expect = 0.720948f64.powi(2) + 0.392948f64.powi(2) + 0.0757f64.powi(2);
    assert!((cx - expect).abs() < 1e-14, "{cx} vs {expect}");
}
