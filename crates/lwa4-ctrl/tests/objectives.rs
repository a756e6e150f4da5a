//! Objectives: every gradient against central differences of its f, every ġ against
//! central differences of g along (q̇, 1) in (q, t), and the values of each f.

mod common;

use common::{H, Rng, assert_close_vec, axpy, lwa4_setup};
use lwa4_ctrl::{
    CtrlError, EscapeLaw, ImpactForce, ImpactMode, JointLimits, JointMotion, Objective, ObstacleMotion, Obstacles,
    PotentialEnergy, Singularity, Sphere, Sum, evaluate_at,
};
use lwa4_kin::math::Vec3;
use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;

struct Eval {
    f: f64,
    g: DVector<f64>,
    gd: DVector<f64>,
}

fn eval(o: &mut dyn Objective, robot: &Robot, t: f64, q: &[f64], qd: &[f64]) -> Eval {
    let mut ws = Workspace::new(robot);
    let (mut g, mut gd) = (DVector::zeros(7), DVector::zeros(7));
    let f = evaluate_at(o, robot, &mut ws, t, q, qd, &mut g, &mut gd).unwrap();
    Eval { f, g, gd }
}

/// ∇f by central differences, one joint at a time.
fn grad_fd(o: &mut dyn Objective, robot: &Robot, t: f64, q: &[f64]) -> DVector<f64> {
    let z = [0.0; 7];
    DVector::from_fn(7, |k, _| {
        let mut e = [0.0; 7];
        e[k] = 1.0;
        (eval(o, robot, t, &axpy(q, H, &e), &z).f - eval(o, robot, t, &axpy(q, -H, &e), &z).f) / (2.0 * H)
    })
}

/// ġ by central differences of g along (q̇, 1).
fn gdot_fd(o: &mut dyn Objective, robot: &Robot, t: f64, q: &[f64], qd: &[f64]) -> DVector<f64> {
    let p = eval(o, robot, t + H, &axpy(q, H, qd), qd).g;
    let m = eval(o, robot, t - H, &axpy(q, -H, qd), qd).g;
    (p - m) / (2.0 * H)
}

fn objectives_with_f() -> Vec<(Box<dyn Objective>, f64)> {
    // (objective, sign of g relative to ∇f)
    vec![
        (Box::new(Singularity::new(50.0).unwrap()), 1.0),
        (Box::new(ImpactForce::new(30.0, Vec3::new(1.0, 0.0, 0.0), ImpactMode::Maximize).unwrap()), -1.0),
        (Box::new(ImpactForce::new(100.0, Vec3::new(0.3, -1.0, 0.5), ImpactMode::Minimize).unwrap()), 1.0),
        (Box::new(JointLimits::new(2.0).unwrap()), 1.0),
        (Box::new(PotentialEnergy::new(0.5).unwrap()), 1.0),
        (Box::new(JointMotion::new(50.0).unwrap()), 1.0),
    ]
}

#[test]
fn gradients_match_finite_differences_of_f() {
    let robot = Robot::lwa4();
    let mut rng = Rng::new(20);
    for (mut o, sign) in objectives_with_f() {
        for _ in 0..15 {
            let q = rng.config(7);
            let e = eval(o.as_mut(), &robot, 0.0, &q, &[0.0; 7]);
            let fd = grad_fd(o.as_mut(), &robot, 0.0, &q) * sign;
            assert_close_vec(&e.g, &fd, 1e-7, &format!("{} gradient", o.name()));
        }
    }
    // The weighted sum: f and g are the weighted sums.
    let mut s = Sum::new(vec![
        (2.0, Box::new(Singularity::new(50.0).unwrap()) as Box<dyn Objective>),
        (-0.5, Box::new(PotentialEnergy::new(1.0).unwrap())),
        (1.5, Box::new(ImpactForce::new(10.0, Vec3::z(), ImpactMode::Minimize).unwrap())),
    ])
    .unwrap();
    for _ in 0..10 {
        let q = rng.config(7);
        let e = eval(&mut s, &robot, 0.0, &q, &[0.0; 7]);
        assert_close_vec(&e.g, &grad_fd(&mut s, &robot, 0.0, &q), 1e-7, "sum gradient");
    }
}

#[test]
fn values_are_the_thesis_functions() {
    let (robot, mut ws, mut rng) = lwa4_setup(21);
    let q = rng.config(7);
    let det = lwa4_kin::det_jjt(&robot, &mut ws, &q).unwrap();
    let u = Vec3::new(1.0, 2.0, 2.0);
    let c = lwa4_kin::compatibility(&robot, &mut ws, &q, &u).unwrap();
    let p = lwa4_kin::potential_energy(&robot, &mut ws, &q).unwrap();
    let z = [0.0; 7];
    assert!((eval(&mut Singularity::new(50.0).unwrap(), &robot, 0.0, &q, &z).f - 50.0 * det).abs() < 1e-15);
    let mut imp = ImpactForce::new(30.0, u, ImpactMode::Maximize).unwrap();
    assert!((eval(&mut imp, &robot, 0.0, &q, &z).f - 30.0 * c).abs() < 1e-13);
    assert!((imp.direction().norm() - 1.0).abs() < 1e-15);
    assert!((eval(&mut PotentialEnergy::new(2.0).unwrap(), &robot, 0.0, &q, &z).f + 2.0 * p).abs() < 1e-12);
    let e = eval(&mut PotentialEnergy::new(2.0).unwrap(), &robot, 0.0, &q, &z);
    let gr = lwa4_kin::gravity(&robot, &mut ws, &q).unwrap().clone();
    assert_close_vec(&e.g, &(-gr * 2.0), 1e-14, "g = −k G");
    // Joint limits: −k Σ((q − q̄)/Δ)², the LWA4D limits are symmetric, so q̄ = 0.
    let lim = lwa4_kin::lwa4::LWA4_POSITION_LIMITS;
    let expect: f64 = -3.0 * q.iter().zip(lim).map(|(qi, l)| (qi / (2.0 * l)).powi(2)).sum::<f64>();
    assert!((eval(&mut JointLimits::new(3.0).unwrap(), &robot, 0.0, &q, &z).f - expect).abs() < 1e-14);
    let jm = eval(&mut JointMotion::new(50.0).unwrap(), &robot, 0.0, &q, &rng.vec(7, -1.0, 1.0));
    assert_eq!((jm.f, jm.g.amax(), jm.gd.amax()), (0.0, 0.0, 0.0));
}

// Deliberate repetition: the loop of the gradient test above, here for ġ (one property per test).
#[test]
fn gradient_derivatives_match_finite_differences() {
    let robot = Robot::lwa4();
    let mut rng = Rng::new(22);
    for (mut o, _) in objectives_with_f() {
        for _ in 0..15 {
            let q = rng.config(7);
            let qd = rng.vec(7, -1.0, 1.0);
            let e = eval(o.as_mut(), &robot, 0.3, &q, &qd);
            let fd = gdot_fd(o.as_mut(), &robot, 0.3, &q, &qd);
            assert_close_vec(&e.gd, &fd, 1e-6, &format!("{} ġ", o.name()));
        }
    }
}

fn obstacle_cases() -> Vec<(String, Obstacles)> {
    let s = |c: [f64; 3], r: f64| Sphere::fixed(Vec3::from(c), r).unwrap();
    let moving = vec![
        Sphere::new(
            0.05,
            ObstacleMotion::Linear { start: Vec3::new(0.3, -0.2, 0.5), velocity: Vec3::new(-0.1, 0.2, 0.05) },
        )
        .unwrap(),
        Sphere::new(
            0.02,
            ObstacleMotion::Circular {
                center: Vec3::new(0.2, 0.0, 0.6),
                axis: Vec3::new(0.0, 0.3, 1.0),
                start: Vec3::new(0.4, 0.1, 0.55),
                angular_velocity: 1.3,
            },
        )
        .unwrap(),
        Sphere::new(
            0.0,
            ObstacleMotion::Samples(
                lwa4_ctrl::CubicSpline3::new(
                    &[0.0, 0.5, 1.0, 2.0],
                    &[
                        Vec3::new(0.1, 0.3, 0.4),
                        Vec3::new(0.2, 0.1, 0.5),
                        Vec3::new(0.0, -0.1, 0.7),
                        Vec3::new(0.1, 0.0, 0.6),
                    ],
                )
                .unwrap(),
            ),
        )
        .unwrap(),
    ];
    vec![
        ("thesis one".into(), Obstacles::new(vec![s([0.0, -0.05, 0.6], 0.0)], 0.0, 50.0, EscapeLaw::Thesis).unwrap()),
        (
            "thesis two".into(),
            Obstacles::new(
                vec![s([0.15, 0.15, 0.55], 0.0), s([-0.05, -0.15, 0.65], 0.0)],
                0.0,
                30.0,
                EscapeLaw::Thesis,
            )
            .unwrap(),
        ),
        (
            "soi radii".into(),
            Obstacles::new(
                vec![s([0.15, 0.15, 0.55], 0.05), s([-0.05, -0.15, 0.65], 0.03)],
                0.04,
                30.0,
                EscapeLaw::Soi { influence: 0.6, safety: 0.02 },
            )
            .unwrap(),
        ),
        ("thesis moving".into(), Obstacles::new(moving.clone(), 0.03, 20.0, EscapeLaw::Thesis).unwrap()),
        (
            "soi moving".into(),
            Obstacles::new(moving, 0.03, 20.0, EscapeLaw::Soi { influence: 0.8, safety: 0.0 }).unwrap(),
        ),
    ]
}

#[test]
fn obstacle_gradient_derivative_matches_finite_differences_in_q_and_t() {
    let robot = Robot::lwa4();
    let mut rng = Rng::new(23);
    for (name, mut o) in obstacle_cases() {
        let mut checked = 0;
        for _ in 0..40 {
            let q = rng.config(7);
            let qd = rng.vec(7, -1.0, 1.0);
            let t = rng.uniform(0.0, 1.8);
            // Central differences need the critical points to stay inside one Voronoi region
            // (interior or an end) over ±H: skip states within 1e-4 of a switch.
            o.prepare(&robot).unwrap();
            let mut ws = Workspace::new(&robot);
            let (mut g, mut gd) = (DVector::zeros(7), DVector::zeros(7));
            evaluate_at(&mut o, &robot, &mut ws, t, &q, &qd, &mut g, &mut gd).unwrap();
            let scene = o.clearance_scene().unwrap();
            let near_switch = scene.pairs().iter().any(|p| {
                let l = scene.segments()[p.segment].length;
                (p.beta > 0.0 && p.beta < 1e-4) || (p.beta < l && p.beta > l - 1e-4) || p.center_distance < 1e-3
            });
            if near_switch {
                continue;
            }
            let fd = gdot_fd(&mut o, &robot, t, &q, &qd);
            assert_close_vec(&gd, &fd, 1e-6, &format!("{name}: ġ"));
            checked += 1;
        }
        assert!(checked >= 30, "{name}: only {checked} states checked");
    }
}

#[test]
fn obstacle_objective_has_no_f() {
    let robot = Robot::lwa4();
    let (_, mut o) = obstacle_cases().remove(0);
    assert!(eval(&mut o, &robot, 0.0, &lwa4_kin::LWA4_Q0, &[0.0; 7]).f.is_nan());
}

#[test]
fn soi_law_is_zero_outside_and_vm_inside_and_c2() {
    let law = EscapeLaw::Soi { influence: 0.3, safety: 0.1 };
    assert_eq!(law.speed(20.0, 0.3), (0.0, 0.0));
    assert_eq!(law.speed(20.0, 5.0), (0.0, 0.0));
    assert_eq!(law.speed(20.0, 0.1), (20.0, 0.0));
    assert_eq!(law.speed(20.0, -0.5), (20.0, 0.0));
    // ds/dd against differences, and continuity of value and slope at both ends.
    for &d in &[0.1001, 0.15, 0.2, 0.25, 0.2999] {
        let fd = (law.speed(20.0, d + 1e-7).0 - law.speed(20.0, d - 1e-7).0) / 2e-7;
        assert!((law.speed(20.0, d).1 - fd).abs() < 1e-5);
    }
    assert!(law.speed(20.0, 0.3 - 1e-6).0 < 1e-12 && law.speed(20.0, 0.3 - 1e-6).1.abs() < 1e-6);
    assert!((law.speed(20.0, 0.1 + 1e-6).0 - 20.0).abs() < 1e-12 && law.speed(20.0, 0.1 + 1e-6).1.abs() < 1e-6);
    // Thesis law: v_m e^(−d), capped at v_m when penetrating.
    assert_eq!(EscapeLaw::Thesis.speed(50.0, 0.0), (50.0, 0.0));
    assert_eq!(EscapeLaw::Thesis.speed(50.0, -0.2), (50.0, 0.0));
    let (s, ds) = EscapeLaw::Thesis.speed(50.0, 0.3);
    assert!((s - 50.0 * (-0.3f64).exp()).abs() < 1e-14 && (ds + s).abs() < 1e-14);
}

#[test]
fn objective_parameter_errors() {
    let bad = |r: Result<(), CtrlError>| assert!(matches!(r, Err(CtrlError::InvalidParameter { .. })), "{r:?}");
    bad(Singularity::new(-1.0).map(|_| ()));
    bad(Singularity::new(f64::NAN).map(|_| ()));
    bad(JointMotion::new(f64::INFINITY).map(|_| ()));
    bad(JointLimits::new(-2.0).map(|_| ()));
    bad(PotentialEnergy::new(f64::NAN).map(|_| ()));
    bad(ImpactForce::new(-1.0, Vec3::x(), ImpactMode::Maximize).map(|_| ()));
    bad(ImpactForce::new(1.0, Vec3::zeros(), ImpactMode::Maximize).map(|_| ()));
    assert!(matches!(
        ImpactForce::new(1.0, Vec3::new(f64::NAN, 0.0, 0.0), ImpactMode::Minimize),
        Err(CtrlError::NonFinite { .. })
    ));
    let sp = || vec![Sphere::fixed(Vec3::new(0.0, 0.0, 0.5), 0.0).unwrap()];
    bad(Obstacles::new(sp(), -0.1, 1.0, EscapeLaw::Thesis).map(|_| ()));
    bad(Obstacles::new(sp(), 0.0, -1.0, EscapeLaw::Thesis).map(|_| ()));
    bad(Obstacles::new(sp(), 0.0, f64::NAN, EscapeLaw::Thesis).map(|_| ()));
    bad(Obstacles::new(sp(), 0.0, 1.0, EscapeLaw::Soi { influence: 0.1, safety: 0.1 }).map(|_| ()));
    bad(Obstacles::new(sp(), 0.0, 1.0, EscapeLaw::Soi { influence: 0.05, safety: 0.1 }).map(|_| ()));
    bad(Obstacles::new(sp(), 0.0, 1.0, EscapeLaw::Soi { influence: 0.5, safety: -0.1 }).map(|_| ()));
    bad(Obstacles::new(sp(), 0.0, 1.0, EscapeLaw::Soi { influence: f64::NAN, safety: 0.0 }).map(|_| ()));
    bad(Sphere::fixed(Vec3::zeros(), -0.01).map(|_| ()));
    bad(Sphere::fixed(Vec3::zeros(), f64::NAN).map(|_| ()));
    assert!(matches!(Sphere::fixed(Vec3::new(f64::NAN, 0.0, 0.0), 0.1), Err(CtrlError::NonFinite { .. })));
    bad(Sphere::new(
        0.1,
        ObstacleMotion::Circular {
            center: Vec3::zeros(),
            axis: Vec3::zeros(),
            start: Vec3::x(),
            angular_velocity: 1.0,
        },
    )
    .map(|_| ()));
    bad(Sum::new(vec![]).map(|_| ()));
    bad(Sum::new(vec![(f64::NAN, Box::new(JointMotion::new(1.0).unwrap()) as Box<dyn Objective>)]).map(|_| ()));
}

#[test]
fn unprepared_objectives_report_it() {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    lwa4_kin::forward_kinematics(&robot, &mut ws, &lwa4_kin::LWA4_Q0).unwrap();
    lwa4_kin::forward_velocity(&robot, &mut ws, &[0.0; 7]).unwrap();
    let st = lwa4_ctrl::ObjectiveState { t: 0.0, q: &lwa4_kin::LWA4_Q0, qd: &[0.0; 7] };
    let (mut g, mut gd) = (DVector::zeros(7), DVector::zeros(7));
    let mut jl = JointLimits::new(1.0).unwrap();
    assert!(matches!(jl.evaluate(&robot, &mut ws, &st, &mut g, &mut gd), Err(CtrlError::NotPrepared { .. })));
    let (_, mut ob) = obstacle_cases().remove(0);
    assert!(matches!(ob.evaluate(&robot, &mut ws, &st, &mut g, &mut gd), Err(CtrlError::NotPrepared { .. })));
    let mut s = Sum::new(vec![(1.0, Box::new(JointMotion::new(1.0).unwrap()) as Box<dyn Objective>)]).unwrap();
    assert!(matches!(s.evaluate(&robot, &mut ws, &st, &mut g, &mut gd), Err(CtrlError::NotPrepared { .. })));
}

#[test]
fn joint_limits_need_a_limited_joint() {
    let mut robot = Robot::lwa4();
    for c in 0..7 {
        robot.set_limits(c, lwa4_kin::JointLimits::UNLIMITED).unwrap();
    }
    assert!(matches!(JointLimits::new(1.0).unwrap().prepare(&robot), Err(CtrlError::InvalidParameter { .. })));
}

#[test]
fn gradients_agree_with_lwa4_kin_measures_including_prismatic_joints() {
    // The O(n) contraction against lwa4_kin's O(n²) double sums, on the LWA4 and on a
    // DH arm mixing prismatic and revolute joints.
    use lwa4_kin::DhRow;
    use std::f64::consts::FRAC_PI_2;
    // Deliberate repetition: its own DH arm (prismatic joints 2 and 5), not the one in obstacles.rs.
    let mixed = Robot::from_dh(
        &[
            DhRow::revolute(0.3, 0.05, FRAC_PI_2),
            DhRow::prismatic(0.2, 0.0, -FRAC_PI_2),
            DhRow::revolute(0.1, 0.2, FRAC_PI_2),
            DhRow::revolute(0.0, 0.15, -FRAC_PI_2),
            DhRow::prismatic(-0.4, 0.1, FRAC_PI_2),
            DhRow::revolute(0.05, 0.0, -FRAC_PI_2),
            DhRow::revolute(0.0, 0.0, 0.0),
        ],
        Vec3::new(0.0, 0.0, 0.1),
    )
    .unwrap();
    let mut rng = Rng::new(24);
    for robot in [Robot::lwa4(), mixed] {
        let mut ws = Workspace::new(&robot);
        for _ in 0..25 {
            let q = rng.config(7);
            let qd = rng.vec(7, -1.0, 1.0);
            let u = rng.vec3(-1.0, 1.0).normalize();
            lwa4_kin::tool_jacobian_dot(&robot, &mut ws, &q, &qd).unwrap();
            lwa4_kin::tool_jacobian_from_state(&robot, &mut ws);
            let (j, jd) = (ws.jacobian.clone(), ws.jacobian_dot.clone());
            let (mut g_ref, mut gd_ref) = (DVector::zeros(7), DVector::zeros(7));
            let (det, _) = lwa4_kin::measures::det_jjt_terms(&robot, &j, Some(&jd), &mut g_ref, Some(&mut gd_ref));
            let e = eval(&mut Singularity::new(3.0).unwrap(), &robot, 0.0, &q, &qd);
            assert!((e.f - 3.0 * det).abs() < 1e-14);
            assert_close_vec(&e.g, &(&g_ref * 3.0), 1e-12, "det gradient vs lwa4_kin");
            assert_close_vec(&e.gd, &(&gd_ref * 3.0), 1e-12, "det gradient dot vs lwa4_kin");
            let c = lwa4_kin::measures::compatibility_terms(&robot, &j, Some(&jd), &u, &mut g_ref, Some(&mut gd_ref));
            for (mode, s) in [(ImpactMode::Maximize, -2.0), (ImpactMode::Minimize, 2.0)] {
                let e = eval(&mut ImpactForce::new(2.0, u, mode).unwrap(), &robot, 0.0, &q, &qd);
                assert!((e.f - 2.0 * c).abs() < 1e-14);
                assert_close_vec(&e.g, &(&g_ref * s), 1e-12, "compatibility gradient vs lwa4_kin");
                assert_close_vec(&e.gd, &(&gd_ref * s), 1e-12, "compatibility gradient dot vs lwa4_kin");
            }
        }
    }
}
