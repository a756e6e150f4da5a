//! The controller: eq. 5.9's closed loop against the analytic solution of eq. 5.12, the
//! null-space property of θ̈_N through the whole step, diagnostics, bounded torque under
//! the damped policy at the straight arm, and every error path.

mod common;

use std::sync::Arc;

use common::{Rng, assert_close_vec, lwa4_setup};
use lwa4_ctrl::{
    BiasModel, ConstantTarget, Controller, ControllerConfig, CtrlError, EscapeLaw, Gains, ImpactForce, ImpactMode,
    JointLimits, JointMotion, Objective, Obstacles, PinvPolicy, PotentialEnergy, ReferenceTrajectory, Singularity,
    Sphere, StepOutput, Sum,
};
use lwa4_kin::math::Vec3;
use lwa4_kin::{LWA4_Q0, Robot, Workspace};
use nalgebra::{DMatrix, DVector};

fn reference(robot: &Robot) -> Arc<ReferenceTrajectory> {
    Arc::new(ReferenceTrajectory::from_robot(robot, &LWA4_Q0).unwrap())
}

// Deliberate repetition: every objective spelled out with its thesis parameters, like the
// cases in objectives.rs; each test file states its own cases.
fn all_objectives() -> Vec<Option<Box<dyn Objective>>> {
    let sp = |c: [f64; 3], r: f64| Sphere::fixed(Vec3::from(c), r).unwrap();
    vec![
        None,
        Some(Box::new(JointMotion::new(50.0).unwrap())),
        Some(Box::new(Singularity::new(50.0).unwrap())),
        Some(Box::new(ImpactForce::new(30.0, Vec3::x(), ImpactMode::Maximize).unwrap())),
        Some(Box::new(ImpactForce::new(100.0, Vec3::x(), ImpactMode::Minimize).unwrap())),
        Some(Box::new(Obstacles::new(vec![sp([0.0, -0.05, 0.6], 0.0)], 0.0, 50.0, EscapeLaw::Thesis).unwrap())),
        Some(Box::new(
            Obstacles::new(
                vec![sp([0.15, 0.15, 0.55], 0.05), sp([-0.05, -0.15, 0.65], 0.05)],
                0.04,
                30.0,
                EscapeLaw::Soi { influence: 0.3, safety: 0.02 },
            )
            .unwrap(),
        )),
        Some(Box::new(JointLimits::new(1.0).unwrap())),
        Some(Box::new(PotentialEnergy::new(1.0).unwrap())),
        Some(Box::new(
            Sum::new(vec![
                (1.0, Box::new(Singularity::new(50.0).unwrap()) as Box<dyn Objective>),
                (0.5, Box::new(JointLimits::new(1.0).unwrap())),
            ])
            .unwrap(),
        )),
    ]
}

fn pos_rows(j: &lwa4_kin::math::Jacobian) -> DMatrix<f64> {
    DMatrix::from_fn(3, j.ncols(), |r, c| j[(r, c)])
}

#[test]
fn controller_is_send_and_clone() {
    fn send<T: Send>() {}
    send::<Controller>();
    let robot = Robot::lwa4();
    let mut a = Controller::new(
        &robot,
        reference(&robot),
        Some(Box::new(Singularity::new(50.0).unwrap())),
        ControllerConfig::thesis(7),
    )
    .unwrap();
    let mut b = a.clone();
    let qd = [0.1, -0.2, 0.05, 0.3, 0.0, -0.1, 0.2];
    let ta = a.step(1.3, &LWA4_Q0, &qd).unwrap().tau.clone();
    let tb = b.step(1.3, &LWA4_Q0, &qd).unwrap().tau.clone();
    assert_eq!(ta, tb);
}

#[test]
fn at_rest_on_the_path_the_torque_is_gravity() {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let grav = lwa4_kin::gravity(&robot, &mut ws, &LWA4_Q0).unwrap().clone();
    for obj in [None, Some(Box::new(JointMotion::new(50.0).unwrap()) as Box<dyn Objective>)] {
        let mut c = Controller::new(&robot, reference(&robot), obj, ControllerConfig::thesis(7)).unwrap();
        let out = c.step(0.0, &LWA4_Q0, &[0.0; 7]).unwrap();
        assert!(out.e.norm() < 1e-15);
        assert_close_vec(&out.tau, &grav, 1e-12, "τ = G at rest");
    }
}

#[test]
fn diagnostics_are_the_kinematic_quantities() {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let u = Vec3::new(0.0, 1.0, 1.0);
    let cfg = ControllerConfig { compatibility_direction: u, ..ControllerConfig::thesis(7) };
    let obj = Box::new(Singularity::new(50.0).unwrap());
    let mut c = Controller::new(&robot, reference(&robot), Some(obj), cfg).unwrap();
    let mut rng = Rng::new(40);
    for _ in 0..20 {
        let q = rng.config(7);
        let qd = rng.vec(7, -1.0, 1.0);
        let t = rng.uniform(0.0, 20.0);
        let out = c.step(t, &q, &qd).unwrap().clone();
        let x = lwa4_kin::tool_position(&robot, &mut ws, &q).unwrap();
        let j = pos_rows(lwa4_kin::tool_jacobian(&robot, &mut ws, &q).unwrap());
        let sp = lwa4_ctrl::Trajectory::sample(&*reference(&robot), t);
        assert!((out.x - x).norm() < 1e-15 && (out.x_d - sp.x).norm() < 1e-15);
        assert!((out.e - (sp.x - x)).norm() < 1e-15);
        let xd = &j * DVector::from_column_slice(&qd);
        assert!((out.e_dot - (sp.x_dot - Vec3::new(xd[0], xd[1], xd[2]))).norm() < 1e-13);
        let det = lwa4_kin::det_jjt(&robot, &mut ws, &q).unwrap();
        assert!((out.det_jjt - det).abs() < 1e-15 && (out.manipulability - det.sqrt()).abs() < 1e-15);
        assert!((out.objective - 50.0 * det).abs() < 1e-13);
        let comp = lwa4_kin::compatibility(&robot, &mut ws, &q, &u).unwrap();
        assert!((out.compatibility - comp).abs() < 1e-14);
        let s = j.singular_values();
        assert!((out.sigma_min - s.min()).abs() < 1e-12, "σ_min {} vs SVD {}", out.sigma_min, s.min());
        assert!(out.objective.is_finite() && out.min_clearance == f64::INFINITY && out.clearance.is_empty());
    }
    // The default u = (1, 0, 0).
    let mut c = Controller::new(&robot, reference(&robot), None, ControllerConfig::thesis(7)).unwrap();
    let out = c.step(0.0, &LWA4_Q0, &[0.0; 7]).unwrap();
    let comp = lwa4_kin::compatibility(&robot, &mut ws, &LWA4_Q0, &Vec3::x()).unwrap();
    assert!((out.compatibility - comp).abs() < 1e-15);
    assert!(out.objective.is_nan(), "free motion has no f");
    assert!((out.manipulability - 0.039849).abs() < 1e-6, "docs/design.md §3 check value");
}

#[test]
fn task_and_null_space_split_for_every_objective() {
    // J q̈_ref = ẍ_d + K_v ė + K_p e − J̇ q̇ and J θ̈_N = 0 (eqs. 5.9, 5.15–5.17).
    let (robot, mut ws, mut rng) = lwa4_setup(41);
    let kn = DVector::from_vec(vec![100.0, 50.0, 80.0, 120.0, 60.0, 90.0, 70.0]);
    let gains = Gains { kp: Vec3::new(100.0, 64.0, 25.0), kv: Vec3::new(100.0, 20.0, 12.0), kn };
    for obj in all_objectives() {
        let name = obj.as_ref().map_or("free", |o| o.name());
        let cfg = ControllerConfig { gains: gains.clone(), ..ControllerConfig::thesis(7) };
        let mut c = Controller::new(&robot, reference(&robot), obj, cfg).unwrap();
        for _ in 0..25 {
            let q = rng.config(7);
            let qd = rng.vec(7, -1.0, 1.0);
            let t = rng.uniform(0.0, 20.0);
            let out: StepOutput = c.step(t, &q, &qd).unwrap().clone();
            let j = pos_rows(lwa4_kin::tool_jacobian(&robot, &mut ws, &q).unwrap());
            let jdqd = lwa4_kin::tool_jdot_qd(&robot, &mut ws, &q, &qd).unwrap();
            let a = out.x_d_ddot + gains.kv.component_mul(&out.e_dot) + gains.kp.component_mul(&out.e)
                - Vec3::new(jdqd[0], jdqd[1], jdqd[2]);
            let jq = &j * &out.qdd_ref;
            let scale = a.amax().max(1.0);
            assert!((Vec3::new(jq[0], jq[1], jq[2]) - a).amax() < 1e-9 * scale, "{name}: J q̈_ref = a");
            let jt = &j * &out.theta_n_ddot;
            assert!(jt.amax() < 1e-10 * out.theta_n_ddot.amax().max(1.0), "{name}: J θ̈_N = {jt:?}");
            assert!((&j * &out.e_n_dot).amax() < 1e-10 * out.e_n_dot.amax().max(1.0), "{name}: J ė_N");
            assert!(out.tau.iter().all(|x| x.is_finite()));
        }
    }
}

#[test]
fn full_model_adds_exactly_the_coriolis_torques() {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let q = [0.3, -0.6, 0.2, -1.1, 0.4, 0.7, -0.3];
    let qd = [0.4, -0.3, 0.5, 0.2, -0.6, 0.1, 0.3];
    let mk = |m| {
        let cfg = ControllerConfig { model: m, ..ControllerConfig::thesis(7) };
        let mut c = Controller::new(&robot, reference(&robot), None, cfg).unwrap();
        c.step(3.0, &q, &qd).unwrap().tau.clone()
    };
    let cq = lwa4_kin::coriolis(&robot, &mut ws, &q, &qd).unwrap().clone();
    assert_close_vec(&(mk(BiasModel::Full) - mk(BiasModel::Gravity)), &cq, 1e-12, "N_full − N_grav = C q̇");
}

/// e(t) of ë + k_v ė + k_p e = 0 (eq. 5.12) for one axis.
fn analytic_error(kp: f64, kv: f64, e0: f64, ed0: f64, t: f64) -> f64 {
    let disc = kv * kv - 4.0 * kp;
    if disc > 0.0 {
        let r = disc.sqrt();
        let (s1, s2) = ((-kv + r) / 2.0, (-kv - r) / 2.0);
        let c2 = (ed0 - s1 * e0) / (s2 - s1);
        let c1 = e0 - c2;
        c1 * (s1 * t).exp() + c2 * (s2 * t).exp()
    } else {
        let (sig, w) = (-kv / 2.0, (-disc).sqrt() / 2.0);
        let b = (ed0 - sig * e0) / w;
        (sig * t).exp() * (e0 * (w * t).cos() + b * (w * t).sin())
    }
}

#[test]
fn closed_loop_error_obeys_eq_5_12() {
    // Plant = the controller's model, N_c = full, exact J⁺: ë + K_v ė + K_p e = 0 exactly.
    // A classic RK4 loop integrates the arm from an offset, moving start; the error must
    // follow the analytic solution per axis, whatever the subtask does.
    let robot = Robot::lwa4();
    let mut pws = Workspace::new(&robot);
    let kp = Vec3::new(100.0, 64.0, 100.0);
    let kv = Vec3::new(100.0, 20.0, 12.0); // overdamped, critically-near, underdamped
    let kn = DVector::from_vec(vec![100.0, 50.0, 80.0, 120.0, 60.0, 90.0, 70.0]);
    for obj in [None, Some(Box::new(Singularity::new(50.0).unwrap()) as Box<dyn Objective>)] {
        let cfg = ControllerConfig {
            gains: Gains { kp, kv, kn: kn.clone() },
            model: BiasModel::Full,
            ..ControllerConfig::thesis(7)
        };
        let mut c = Controller::new(&robot, reference(&robot), obj, cfg).unwrap();
        let mut q: Vec<f64> =
            LWA4_Q0.iter().zip([0.05, -0.04, 0.03, 0.06, -0.02, 0.04, 0.01]).map(|(a, b)| a + b).collect();
        let mut qd = vec![0.1, -0.05, 0.2, 0.0, 0.1, -0.1, 0.05];
        let out0 = c.step(0.0, &q, &qd).unwrap().clone();
        let (e0, ed0) = (out0.e, out0.e_dot);
        assert!(e0.norm() > 1e-2, "offset start");
        let dt = 5e-4;
        let f = |c: &mut Controller, pws: &mut Workspace, t: f64, q: &[f64], qd: &[f64]| -> Vec<f64> {
            let tau = c.step(t, q, qd).unwrap().tau.clone();
            lwa4_kin::forward_dynamics(&robot, pws, q, qd, tau.as_slice()).unwrap().as_slice().to_vec()
        };
        let steps = 2000; // 1 s
        let mut max_err: f64 = 0.0;
        for k in 0..steps {
            let t = k as f64 * dt;
            let s = |x: &[f64], d: &[f64], h: f64| -> Vec<f64> { x.iter().zip(d).map(|(a, b)| a + h * b).collect() };
            let a1 = f(&mut c, &mut pws, t, &q, &qd);
            let (q2, v2) = (s(&q, &qd, dt / 2.0), s(&qd, &a1, dt / 2.0));
            let a2 = f(&mut c, &mut pws, t + dt / 2.0, &q2, &v2);
            let (q3, v3) = (s(&q, &v2, dt / 2.0), s(&qd, &a2, dt / 2.0));
            let a3 = f(&mut c, &mut pws, t + dt / 2.0, &q3, &v3);
            let (q4, v4) = (s(&q, &v3, dt), s(&qd, &a3, dt));
            let a4 = f(&mut c, &mut pws, t + dt, &q4, &v4);
            for i in 0..7 {
                q[i] += dt / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                qd[i] += dt / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
            }
            let tn = (k + 1) as f64 * dt;
            let e = c.step(tn, &q, &qd).unwrap().e;
            for ax in 0..3 {
                let ea = analytic_error(kp[ax], kv[ax], e0[ax], ed0[ax], tn);
                max_err = max_err.max((e[ax] - ea).abs());
            }
        }
        let e_end = c.step(steps as f64 * dt, &q, &qd).unwrap().e;
        eprintln!("closed loop: max error {max_err:e}, e0 = {e0:?}, e(1 s) = {e_end:?}");
        assert!(max_err < 1e-10, "max |e − e_analytic| = {max_err:e} (e0 = {e0:?}, e(1 s) = {e_end:?})");
    }
}

#[test]
fn exact_policy_errors_at_the_straight_arm_and_damped_stays_bounded() {
    let robot = Robot::lwa4();
    let traj = Arc::new(ConstantTarget::new(Vec3::new(0.1, 0.0, 0.95)).unwrap());
    let mut c = Controller::new(&robot, traj.clone(), None, ControllerConfig::thesis(7)).unwrap();
    assert!(matches!(c.step(0.0, &[0.0; 7], &[0.0; 7]), Err(CtrlError::Singular { .. })));
    assert!(c.output().sigma_min < 1e-7);

    let pol = PinvPolicy::damped();
    let (bj, bw) = (pol.pinv_norm_bound(), pol.weight_norm_bound());
    let mut ws = Workspace::new(&robot);
    let mut rng = Rng::new(42);
    for obj in all_objectives() {
        let name = obj.as_ref().map_or("free", |o| o.name());
        let cfg = ControllerConfig { pinv: pol, model: BiasModel::Full, ..ControllerConfig::thesis(7) };
        let mut c = Controller::new(&robot, traj.clone(), obj, cfg).unwrap();
        for k in 0..30 {
            let scale = if k == 0 { 0.0 } else { 10f64.powf(-(k as f64) / 5.0) };
            let q = rng.vec(7, -scale, scale);
            let qd = rng.vec(7, -1.0, 1.0);
            let out = c.step(0.5, &q, &qd).unwrap().clone();
            assert!(out.tau.iter().all(|x| x.is_finite()), "{name}: finite τ at q ≈ 0");
            // The documented bound (controller module docs), from this state's norms.
            let m = lwa4_kin::crba(&robot, &mut ws, &q).unwrap().clone();
            let nc = lwa4_kin::bias(&robot, &mut ws, &q, &qd).unwrap().clone();
            let j = pos_rows(lwa4_kin::tool_jacobian(&robot, &mut ws, &q).unwrap());
            let jd = pos_rows(lwa4_kin::tool_jacobian_dot(&robot, &mut ws, &q, &qd).unwrap());
            let n2 = |x: &DMatrix<f64>| x.singular_values().max();
            let (nj, njd, nm) = (n2(&j), n2(&jd), n2(&m));
            let jdqd = &jd * DVector::from_column_slice(&qd);
            let a = out.x_d_ddot + 100.0 * out.e_dot + 100.0 * out.e - Vec3::new(jdqd[0], jdqd[1], jdqd[2]);
            let njpd = njd * bw * (1.0 + 2.0 * bj * nj);
            let qdv = DVector::from_column_slice(&qd);
            let thn = out.g_dot.norm() + (bj * bj * njd + njpd) * nj * out.g.norm() + 100.0 * (&out.g - &qdv).norm();
            let bound = nm * (bj * a.norm() + thn) + nc.norm();
            assert!(out.theta_n_ddot.norm() <= thn * (1.0 + 1e-9), "{name}: ‖θ̈_N‖ bound");
            assert!(out.tau.norm() <= bound * (1.0 + 1e-9), "{name}: ‖τ‖ = {} > {bound}", out.tau.norm());
            if out.sigma_min < 0.04 {
                assert!(out.damping > 0.0);
            }
        }
    }
    // SVD policy at q = 0: finite too.
    let cfg = ControllerConfig { pinv: PinvPolicy::svd(), ..ControllerConfig::thesis(7) };
    let mut c = Controller::new(&robot, traj, None, cfg).unwrap();
    assert!(c.step(0.0, &[0.0; 7], &[0.1; 7]).unwrap().tau.iter().all(|x| x.is_finite()));
}

#[test]
fn clearances_from_the_objective_or_a_monitor() {
    let robot = Robot::lwa4();
    let sph = vec![Sphere::fixed(Vec3::new(0.0, -0.05, 0.6), 0.0).unwrap()];
    let obj = Box::new(Obstacles::new(sph.clone(), 0.0, 50.0, EscapeLaw::Thesis).unwrap());
    let mut c = Controller::new(&robot, reference(&robot), Some(obj), ControllerConfig::thesis(7)).unwrap();
    assert_eq!(c.clearance_pairs(), vec![(1, 0), (3, 0), (5, 0), (7, 0)]);
    let out = c.step(0.0, &LWA4_Q0, &[0.0; 7]).unwrap().clone();
    assert_eq!(out.clearance.len(), 4);
    assert_eq!(out.min_clearance, out.clearance.iter().cloned().fold(f64::INFINITY, f64::min));
    assert!(out.min_clearance > 0.0 && out.min_clearance < 0.5);
    // Free motion measured against the same obstacle: same clearances at the same state.
    let mut free = Controller::new(&robot, reference(&robot), None, ControllerConfig::thesis(7)).unwrap();
    assert!(free.step(0.0, &LWA4_Q0, &[0.0; 7]).unwrap().clearance.is_empty());
    free.set_clearance_monitor(sph, 0.0).unwrap();
    let fo = free.step(0.0, &LWA4_Q0, &[0.0; 7]).unwrap();
    assert_eq!(fo.clearance, out.clearance);
    assert!(matches!(free.set_clearance_monitor(vec![], -1.0), Err(CtrlError::InvalidParameter { .. })));
    // A monitor on the avoidance controller reuses the objective's link segments.
    let other = vec![Sphere::fixed(Vec3::new(0.2, 0.2, 0.5), 0.03).unwrap()];
    c.set_clearance_monitor(other, 0.01).unwrap();
    let objective_segments = c.objective().unwrap().clearance_scene().unwrap().shared_segments();
    assert!(std::sync::Arc::ptr_eq(c.clearance_scene().unwrap().shared_segments(), objective_segments));
    assert_eq!(c.clearance_scene().unwrap().link_radius(), 0.01);
}

#[test]
fn bad_inputs_are_typed_errors() {
    let robot = Robot::lwa4();
    let mk = |cfg: ControllerConfig| Controller::new(&robot, reference(&robot), None, cfg);
    let th = || ControllerConfig::thesis(7);
    let bad_gain = |f: fn(&mut Gains)| {
        let mut cfg = th();
        f(&mut cfg.gains);
        mk(cfg).unwrap_err()
    };
    assert!(matches!(bad_gain(|g| g.kp[0] = -1.0), CtrlError::InvalidParameter { what: "kp", .. }));
    assert!(matches!(bad_gain(|g| g.kv[2] = f64::NAN), CtrlError::InvalidParameter { what: "kv", .. }));
    assert!(matches!(bad_gain(|g| g.kn[4] = -0.1), CtrlError::InvalidParameter { what: "kn", .. }));
    assert!(matches!(bad_gain(|g| g.kn = DVector::zeros(6)), CtrlError::DimensionMismatch { what: "kn", .. }));
    let mut cfg = th();
    cfg.compatibility_direction = Vec3::zeros();
    assert!(matches!(mk(cfg).unwrap_err(), CtrlError::InvalidParameter { .. }));
    let mut cfg = th();
    cfg.pinv = PinvPolicy::Damped { threshold: -0.1, max_damping: 0.1 };
    assert!(matches!(mk(cfg).unwrap_err(), CtrlError::InvalidParameter { .. }));
    // Objective preparation errors propagate.
    let mut unlimited = Robot::lwa4();
    for k in 0..7 {
        unlimited.set_limits(k, lwa4_kin::JointLimits::UNLIMITED).unwrap();
    }
    let e = Controller::new(&unlimited, reference(&robot), Some(Box::new(JointLimits::new(1.0).unwrap())), th());
    assert!(matches!(e, Err(CtrlError::InvalidParameter { .. })));
    // Step inputs.
    let mut c = mk(th()).unwrap();
    assert!(matches!(c.step(f64::NAN, &LWA4_Q0, &[0.0; 7]), Err(CtrlError::NonFinite { what: "t", .. })));
    assert!(matches!(c.step(0.0, &[0.0; 6], &[0.0; 7]), Err(CtrlError::DimensionMismatch { what: "q", .. })));
    assert!(matches!(c.step(0.0, &LWA4_Q0, &[0.0; 8]), Err(CtrlError::DimensionMismatch { what: "qd", .. })));
    let mut q = LWA4_Q0;
    q[3] = f64::NAN;
    assert!(matches!(c.step(0.0, &q, &[0.0; 7]), Err(CtrlError::NonFinite { what: "q", index: 3, .. })));
    assert!(matches!(c.step(0.0, &LWA4_Q0, &[f64::INFINITY; 7]), Err(CtrlError::NonFinite { what: "qd", .. })));
    // Still usable after errors.
    assert!(c.step(0.0, &LWA4_Q0, &[0.0; 7]).is_ok());
    // Error messages say how to recover.
    let msg = CtrlError::Singular { sigma_min: 0.0 }.to_string();
    assert!(msg.contains("damped"), "{msg}");
}
