//! The task stack (`lwa4_ctrl::stack`, `lwa4_ctrl::task`): task Jacobians and `J̇ q̇` against
//! central differences on the LWA4 and the Panda, references against central differences,
//! strict-priority properties at random states against an independent SVD solution, the
//! reduction to today's controller over a 20-s closed loop, closed-loop error dynamics with
//! an exact model, damping against an algorithmic singularity, allocation-free steps.

mod common;

use std::sync::Arc;

use common::Rng;
use lwa4_ctrl::stack::RANK_RCOND;
use lwa4_ctrl::task::orientation::{orientation_error, quat_of, rot_vector};
use lwa4_ctrl::{
    BiasModel, ConstantTarget, Controller, ControllerConfig, FrameTarget, JointMotion, JointReference, Level,
    Objective, OrientationReference, OrientationTask, PinvPolicy, PoseTask, PositionTask, PostureTask, PriorityMode,
    ReferenceTrajectory, Singularity, StackConfig, Task, TaskController, Trajectory,
};
use lwa4_kin::frame::{BodyFrame, frame_kinematics};
use lwa4_kin::math::{Iso3, Mat3, Vec3};
use lwa4_kin::{LWA4_Q0, Robot, UrdfOptions, Workspace};
use nalgebra::{DMatrix, DVector, UnitQuaternion};

fn panda() -> Robot {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/panda/panda.urdf");
    let opts = UrdfOptions { base: Some("panda_link0".into()), tip: Some("panda_link8".into()), ..Default::default() };
    Robot::from_urdf_file(path, &opts).expect("the Panda URDF loads")
}

/// The LWA4 on a prismatic linear axis (8 joints, `models/lwa4_linear_axis.urdf`).
fn linear_axis() -> Robot {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/lwa4_linear_axis.urdf");
    Robot::from_urdf_file(path, &UrdfOptions::default()).expect("the linear-axis URDF loads")
}

fn robots() -> Vec<(&'static str, Robot)> {
    vec![("lwa4", Robot::lwa4()), ("panda", panda()), ("lwa4_linear_axis", linear_axis())]
}

fn frames(robot: &Robot) -> Vec<BodyFrame> {
    let n = robot.dof();
    let off = Iso3::new(Vec3::new(0.03, -0.02, 0.05), Vec3::new(0.3, -0.2, 0.5));
    vec![
        BodyFrame::tool(robot),
        BodyFrame::on_link(robot, n / 2, &off).unwrap(),
        BodyFrame::on_link(robot, 2, &Iso3::identity()).unwrap(),
        BodyFrame::on_link(robot, n, &off).unwrap(),
    ]
}

fn world_rotvec(a: &Mat3, b: &Mat3) -> Vec3 {
    rot_vector(&quat_of(&(a * b.transpose())))
}

/// J (linear and angular rows), J̇ and J̇ q̇ of frames on any link, against central
/// differences, and J̇ q̇ = J̇ · q̇ (two independent computations).
#[test]
fn frame_jacobian_and_jdot_qd_match_central_differences() {
    let h = 1e-6;
    let mut rng = Rng::new(11);
    for (name, robot) in robots() {
        let n = robot.dof();
        let mut ws = Workspace::new(&robot);
        for f in frames(&robot) {
            for _ in 0..5 {
                let q = rng.config(n);
                let qd = rng.vec(n, -1.0, 1.0);
                let (_, _, j, jd, (acc_v, acc_w)) = frame_kinematics(&robot, &mut ws, &q, &qd, &f).unwrap();
                let plus: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
                let minus: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
                let (rp, pp, jp, ..) = frame_kinematics(&robot, &mut ws, &plus, &qd, &f).unwrap();
                let (rm, pm, jm, ..) = frame_kinematics(&robot, &mut ws, &minus, &qd, &f).unwrap();
                let jq = &j * DVector::from_column_slice(&qd);
                let v_fd = (pp - pm) / (2.0 * h);
                let w_fd = world_rotvec(&rp, &rm) / (2.0 * h);
                let v = Vec3::new(jq[0], jq[1], jq[2]);
                let w = Vec3::new(jq[3], jq[4], jq[5]);
                assert!((v - v_fd).norm() < 1e-8, "{name} link {}: J_v {v} vs {v_fd}", f.link);
                assert!((w - w_fd).norm() < 1e-8, "{name} link {}: J_ω {w} vs {w_fd}", f.link);
                let jd_fd = (jp - jm) / (2.0 * h);
                assert!((&jd - &jd_fd).norm() < 1e-7, "{name} link {}: J̇ off by {}", f.link, (&jd - jd_fd).norm());
                let jdqd = &jd * DVector::from_column_slice(&qd);
                let pa = Vec3::new(jdqd[0], jdqd[1], jdqd[2]);
                let pw = Vec3::new(jdqd[3], jdqd[4], jdqd[5]);
                assert!((pa - acc_v).norm() < 1e-12 * (1.0 + pa.norm()), "{name}: J̇q̇ two ways: {pa} vs {acc_v}");
                assert!((pw - acc_w).norm() < 1e-12 * (1.0 + pw.norm()));
            }
        }
    }
}

/// The key-frame orientation reference: ω_d and ω̇_d against central differences.
#[test]
fn orientation_keyframes_have_analytic_derivatives() {
    let q0 = UnitQuaternion::from_scaled_axis(Vec3::new(0.1, 0.2, -0.3));
    let q1 = UnitQuaternion::from_scaled_axis(Vec3::new(-0.5, 0.4, 0.9));
    let q2 = UnitQuaternion::from_scaled_axis(Vec3::new(1.2, -0.1, 0.2));
    let r = OrientationReference::keyframes(&[0.0, 2.0, 3.5], &[q0, q1, q2]).unwrap();
    let h = 1e-6;
    for &t in &[0.3, 1.0, 1.9, 2.1, 2.7, 3.4] {
        let s = r.sample(t);
        let (a, b) = (r.sample(t + h), r.sample(t - h));
        let w_fd = rot_vector(&(a.q * b.q.inverse())) / (2.0 * h);
        assert!((s.w - w_fd).norm() < 1e-8, "t = {t}: ω {} vs {}", s.w, w_fd);
        let wd_fd = (a.w - b.w) / (2.0 * h);
        assert!((s.w_dot - wd_fd).norm() < 1e-6, "t = {t}: ω̇ {} vs {}", s.w_dot, wd_fd);
    }
    assert_eq!(r.sample(-1.0).q, q0);
    assert_eq!(r.sample(9.0).q, q2);
    assert!((r.sample(2.0).q.angle_to(&q1)) < 1e-12);
    assert!(OrientationReference::keyframes(&[0.0, 0.0], &[q0, q1]).is_err());
    assert!(OrientationReference::keyframes(&[0.0], &[]).is_err());
}

/// A world orientation turning 4 rad about a tilted axis (past π from the start: the
/// sampled reference's branch choice) with a wobble, at time `t`.
fn turning(t: f64) -> UnitQuaternion<f64> {
    let base = UnitQuaternion::from_scaled_axis(Vec3::new(0.3, -0.2, 0.5));
    let spin = UnitQuaternion::from_scaled_axis(Vec3::new(0.2, 0.1, 1.0).normalize() * (4.0 * t / 3.0));
    let wobble = UnitQuaternion::from_scaled_axis(Vec3::new(0.3 * t.sin(), 0.0, 0.0));
    spin * wobble * base
}

/// The sampled orientation reference (orientation.rs (O1)–(O2)): through every sample, ω_d
/// and ω̇_d against central differences on both sides of θ = 1 (series and closed forms)
/// and past π from the first sample, continuous at the samples, at rest outside; bad
/// samples are typed errors.
#[test]
fn orientation_samples_pass_through_with_analytic_derivatives() {
    let times: Vec<f64> = (0..=12).map(|i| 0.25 * i as f64).collect();
    let frames: Vec<_> = times.iter().map(|&t| turning(t)).collect();
    let r = OrientationReference::samples(&times, &frames).unwrap();
    for (t, f) in times.iter().zip(&frames) {
        assert!(r.sample(*t).q.angle_to(f) < 1e-12, "t = {t}: {}", r.sample(*t).q.angle_to(f));
    }
    let h = 1e-5;
    let mut worst_w: f64 = 0.0;
    let mut worst_wd: f64 = 0.0;
    for k in 0..=290 {
        let t = 0.005 + 0.01 * k as f64 + 1e-4;
        let s = r.sample(t);
        let (a, b) = (r.sample(t + h), r.sample(t - h));
        let w_fd = rot_vector(&(a.q * b.q.inverse())) / (2.0 * h);
        worst_w = worst_w.max((s.w - w_fd).norm() / (1.0 + s.w.norm()));
        let wd_fd = (a.w - b.w) / (2.0 * h);
        worst_wd = worst_wd.max((s.w_dot - wd_fd).norm() / (1.0 + s.w_dot.norm()));
        // Inside, the spline follows the motion it was sampled from (the clamped ends start
        // and stop at rest where the motion does not).
        if (0.5..2.5).contains(&t) {
            assert!(s.q.angle_to(&turning(t)) < 5e-3, "t = {t}: {}", s.q.angle_to(&turning(t)));
        }
    }
    eprintln!("sampled orientation: ω vs central differences {worst_w:e}, ω̇ {worst_wd:e}");
    assert!(worst_w < 1e-8, "ω {worst_w:e}");
    assert!(worst_wd < 1e-6, "ω̇ {worst_wd:e}");
    // Past π from the first sample (the other branch of the rotation vector).
    let OrientationReference::Samples { spline, .. } = &r else { panic!("samples") };
    let turn = spline.eval(3.0).x.norm();
    assert!(turn > 3.5 && frames[12].angle_to(&frames[0]) < 2.5, "turned {turn} rad");
    // C²: ω and ω̇ continuous at the samples.
    for &t in &times[1..12] {
        let (a, b) = (r.sample(t - 1e-9), r.sample(t + 1e-9));
        assert!((a.w - b.w).norm() < 1e-7 && (a.w_dot - b.w_dot).norm() < 1e-6, "t = {t}");
    }
    // At rest outside the samples.
    for t in [-1.0, 0.0, 3.0, 7.0] {
        let s = r.sample(t);
        assert_eq!((s.w, s.w_dot), (Vec3::zeros(), Vec3::zeros()), "t = {t}");
    }
    assert!(r.sample(-1.0).q.angle_to(&frames[0]) < 1e-15 && r.sample(9.0).q.angle_to(&frames[12]) < 1e-12);
    // Bad samples.
    let msg = |e: lwa4_ctrl::CtrlError| e.to_string();
    assert!(msg(OrientationReference::samples(&[0.0], &frames[..1]).unwrap_err()).contains("at least 2"));
    assert!(OrientationReference::samples(&[0.0, 1.0], &frames[..3]).is_err());
    assert!(msg(OrientationReference::samples(&[0.0, 0.0], &frames[..2]).unwrap_err()).contains("increase"));
    let far: Vec<_> =
        (0..=8).map(|i| UnitQuaternion::from_scaled_axis(Vec3::z() * (0.8 * i as f64))).collect::<Vec<_>>();
    let ts: Vec<f64> = (0..=8).map(|i| i as f64).collect();
    let e = msg(OrientationReference::samples(&ts, &far).unwrap_err());
    assert!(e.contains("turns") && e.contains("342"), "{e}");
    // From the scenario data.
    let spec: lwa4_ctrl::task::OrientationSpec =
        serde_json::from_str(r#"{"type": "samples", "times": [0, 1, 2], "rpy": [[0, 0, 0], [0, 0, 1], [0, 0.5, 1]]}"#)
            .unwrap();
    assert!(matches!(spec, lwa4_ctrl::task::OrientationSpec::Samples { .. }));
}

/// A pose task on a sampled orientation reference, started on it (exact model, full N_c):
/// the feed-forward ω_d, ω̇_d keeps the error at the integrator's round-off; an error in
/// either would show at its size over k_p.
#[test]
fn a_sampled_orientation_is_tracked_in_closed_loop() {
    let robot = Robot::lwa4();
    let q0 = [0.2, -0.5, 0.3, -0.9, 0.2, 0.6, 0.1];
    let mut ws = Workspace::new(&robot);
    let (r0, p0, ..) = frame_kinematics(&robot, &mut ws, &q0, &[0.0; 7], &BodyFrame::tool(&robot)).unwrap();
    let start = quat_of(&r0);
    let times: Vec<f64> = (0..=8).map(|i| 0.25 * i as f64).collect();
    let frames: Vec<_> = times
        .iter()
        .map(|&t| UnitQuaternion::from_scaled_axis(Vec3::new(0.3 * t.sin(), 0.2 * t, -0.25 * t * t)) * start)
        .collect();
    let g = Vec3::repeat(25.0);
    let pose = Task::Pose(PoseTask::new(
        FrameTarget::Tool,
        Arc::new(ConstantTarget::new(p0).unwrap()),
        OrientationReference::samples(&times, &frames).unwrap(),
        g,
        Vec3::repeat(10.0),
        25.0,
        Vec3::repeat(10.0),
    ));
    let mut cfg = StackConfig::thesis(7);
    cfg.model = BiasModel::Full;
    let mut c = TaskController::new(&robot, vec![level(vec![pose])], None, cfg).unwrap();
    let (mut q, mut qd) = (q0.to_vec(), vec![0.0; 7]);
    let dt = 1e-3;
    let mut worst: f64 = 0.0;
    let mut turned: f64 = 0.0;
    for k in 0..2000 {
        let t = k as f64 * dt;
        let out = c.step(t, &q, &qd).unwrap().clone();
        worst = worst.max(out.levels[0].e.iter().fold(0.0, |m: f64, x| m.max(x.abs())));
        let (r, ..) = frame_kinematics(&robot, &mut ws, &q, &qd, &BodyFrame::tool(&robot)).unwrap();
        turned = turned.max(quat_of(&r).angle_to(&start));
        // ω̇_d jumps at the first sample (at rest before it, the spline's after: the clamped
        // spline's one discontinuity, as for sampled positions). Evaluating the controller
        // 1e-12 s late puts RK4's first stage on the spline's side, so the integrator sees one
        // smooth reference (at t = 0 it would add an O(dt) kick, ~5e-5 here).
        rk4(&robot, &mut q, &mut qd, t, dt, &mut ws, |t, q, qd| c.step(t + 1e-12, q, qd).unwrap().tau.clone());
    }
    eprintln!("sampled orientation in closed loop: max |e| {worst:e}, turned {turned} rad");
    assert!(turned > 0.8, "the reference turns the tool ({turned} rad)");
    assert!(worst < 1e-8, "max |e| {worst:e}");
}

#[test]
fn orientation_error_is_the_rotation_to_second_order() {
    let q = UnitQuaternion::from_scaled_axis(Vec3::new(0.3, -0.7, 0.2));
    for &th in &[1e-4, 0.01, 0.3, 3.0] {
        let axis = Vec3::new(1.0, 2.0, -1.0).normalize();
        let qd = UnitQuaternion::from_scaled_axis(axis * th) * q;
        let (e, eta) = orientation_error(&qd, &q);
        assert!((e - axis * (2.0 * (th / 2.0).sin())).norm() < 1e-12);
        assert!((eta - (th / 2.0).cos()).abs() < 1e-12);
    }
}

fn thesis_position_task(traj: Arc<dyn Trajectory>) -> Task {
    Task::Position(PositionTask::new(FrameTarget::Tool, [true; 3], traj, Vec3::repeat(100.0), Vec3::repeat(100.0)))
}

fn p0_target(robot: &Robot, q: &[f64]) -> Arc<dyn Trajectory> {
    let mut ws = Workspace::new(robot);
    Arc::new(ConstantTarget::new(lwa4_kin::tool_position(robot, &mut ws, q).unwrap()).unwrap())
}

fn elbow_z(robot: &Robot, z: f64) -> Task {
    let k = robot.dof() / 2;
    let target = FrameTarget::Link { link: k, offset: Iso3::identity() };
    let traj: Arc<dyn Trajectory> = Arc::new(ConstantTarget::new(Vec3::new(0.0, 0.0, z)).unwrap());
    Task::Position(PositionTask::new(target, [false, false, true], traj, Vec3::repeat(100.0), Vec3::repeat(100.0)))
}

fn tool_pose(robot: &Robot, q: &[f64], rot: &Mat3) -> Task {
    Task::Pose(PoseTask::new(
        FrameTarget::Tool,
        p0_target(robot, q),
        OrientationReference::constant(rot),
        Vec3::repeat(100.0),
        Vec3::repeat(100.0),
        100.0,
        Vec3::repeat(100.0),
    ))
}

fn posture(n: usize, q: Vec<f64>) -> Task {
    Task::Posture(PostureTask::new(JointReference::Constant(q), vec![100.0; n], vec![20.0; n]))
}

fn level(tasks: Vec<Task>) -> Level {
    Level::new(tasks)
}

/// An independent solution of the strict hierarchy by nalgebra's SVD: the least-squares,
/// minimum-norm solution of each level in the null space of the ones above.
fn svd_hierarchy(js: &[DMatrix<f64>], as_: &[DVector<f64>], n: usize) -> DVector<f64> {
    let mut qdd = DVector::zeros(n);
    let mut z = DMatrix::identity(n, n); // orthonormal basis of the current null space
    for (j, a) in js.iter().zip(as_) {
        if z.ncols() == 0 {
            break;
        }
        let jz = j * &z;
        let svd = jz.clone().svd(true, true);
        let tol = RANK_RCOND * j.norm();
        let pinv = svd.clone().pseudo_inverse(tol.max(1e-300)).unwrap();
        qdd += &z * (pinv * (a - j * &qdd));
        let rank = svd.singular_values.iter().filter(|s| **s > tol).count();
        // kernel of jz via SVD of jzᵀ jz (n_z × n_z)
        let m = jz.transpose() * &jz;
        let eig = m.symmetric_eigen();
        let mut cols = Vec::new();
        for i in 0..eig.eigenvalues.len() {
            if eig.eigenvalues[i] <= tol * tol {
                cols.push(eig.eigenvectors.column(i).into_owned());
            }
        }
        assert_eq!(cols.len(), z.ncols() - rank);
        z = if cols.is_empty() { DMatrix::zeros(n, 0) } else { &z * DMatrix::from_columns(&cols) };
    }
    qdd
}

/// Jacobian of a level's rows, read back column by column from the controller itself by
/// probing `achieved = J q̈` is not possible; so the tests build the same rows with the
/// kinematics functions (frame Jacobians), independently of the stack's row copying.
fn rows_of(robot: &Robot, q: &[f64], tasks: &[&str]) -> DMatrix<f64> {
    let n = robot.dof();
    let mut ws = Workspace::new(robot);
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for t in tasks {
        match *t {
            "tool_pos" | "tool_pose" | "tool_rot" => {
                let (_, _, j, ..) =
                    frame_kinematics(robot, &mut ws, q, &vec![0.0; n], &BodyFrame::tool(robot)).unwrap();
                let r: &[usize] = match *t {
                    "tool_pos" => &[0, 1, 2],
                    "tool_rot" => &[3, 4, 5],
                    _ => &[0, 1, 2, 3, 4, 5],
                };
                for &i in r {
                    rows.push((0..n).map(|c| j[(i, c)]).collect());
                }
            }
            "elbow_z" => {
                let f = BodyFrame::on_link(robot, n / 2, &Iso3::identity()).unwrap();
                let (_, _, j, ..) = frame_kinematics(robot, &mut ws, q, &vec![0.0; n], &f).unwrap();
                rows.push((0..n).map(|c| j[(2, c)]).collect());
            }
            "posture" => {
                for i in 0..n {
                    rows.push((0..n).map(|c| if c == i { 1.0 } else { 0.0 }).collect());
                }
            }
            _ => unreachable!(),
        }
    }
    DMatrix::from_fn(rows.len(), n, |r, c| rows[r][c])
}

/// Strict priorities at random states: level 1 met to 1e-10 whatever the lower levels ask;
/// a compatible lower level met exactly; an incompatible one the least-squares solution in
/// the higher levels' null space (against an independent SVD computation).
#[test]
fn strict_priorities_at_random_states() {
    let mut rng = Rng::new(5);
    for (name, robot) in robots() {
        let n = robot.dof();
        for trial in 0..12 {
            let q = rng.config(n);
            let qd = rng.vec(n, -0.8, 0.8);
            let qref = rng.config(n);
            let rot = Mat3::identity();
            // (stack, row names per level)
            let cases: Vec<(Vec<Level>, Vec<Vec<&str>>)> = vec![
                (
                    vec![
                        level(vec![tool_pose(&robot, &qref, &rot)]),
                        level(vec![elbow_z(&robot, 0.3)]),
                        level(vec![posture(n, qref.clone())]),
                    ],
                    vec![vec!["tool_pose"], vec!["elbow_z"], vec!["posture"]],
                ),
                (
                    vec![
                        level(vec![thesis_position_task(p0_target(&robot, &qref))]),
                        level(vec![elbow_z(&robot, 0.5)]),
                    ],
                    vec![vec!["tool_pos"], vec!["elbow_z"]],
                ),
                (
                    vec![
                        level(vec![thesis_position_task(p0_target(&robot, &qref))]),
                        level(vec![posture(n, qref.clone())]),
                    ],
                    vec![vec!["tool_pos"], vec!["posture"]],
                ),
            ];
            for (ci, (levels, names)) in cases.into_iter().enumerate() {
                let mut c = TaskController::new(&robot, levels, None, StackConfig::thesis(n)).unwrap();
                let out = c.step(0.1, &q, &qd).unwrap().clone();
                let js: Vec<DMatrix<f64>> = names.iter().map(|nm| rows_of(&robot, &q, nm)).collect();
                let as_: Vec<DVector<f64>> = out.levels.iter().map(|l| l.commanded.clone()).collect();
                // The stack's rows are the kinematics' rows.
                for (k, j) in js.iter().enumerate() {
                    let ach = j * &out.qdd_ref;
                    assert!((&ach - &out.levels[k].achieved).norm() < 1e-10 * (1.0 + ach.norm()));
                }
                // Level 1 exactly.
                let r1 = (&out.levels[0].achieved - &out.levels[0].commanded).norm();
                assert!(
                    r1 < 1e-10 * (1.0 + out.levels[0].commanded.norm()),
                    "{name} #{trial} case {ci}: level 1 residual {r1}, σ {:?} rank {:?} q̈ {}",
                    out.levels.iter().map(|l| l.sigma_min).collect::<Vec<_>>(),
                    out.levels.iter().map(|l| l.rank).collect::<Vec<_>>(),
                    out.qdd_ref
                );
                // Against the independent hierarchy.
                let want = svd_hierarchy(&js, &as_, n);
                let err = (&out.qdd_ref - &want).norm();
                assert!(
                    err < 1e-8 * (1.0 + want.norm()),
                    "{name} #{trial} case {ci}: q̈ off the SVD hierarchy by {err}"
                );
                match ci {
                    // 1-D elbow height under a 3-D tool position: compatible, met exactly.
                    1 => {
                        let r2 = (&out.levels[1].achieved - &out.levels[1].commanded).norm();
                        assert!(
                            r2 < 1e-9 * (1.0 + out.levels[1].commanded.norm()),
                            "{name}: compatible level 2 residual {r2}"
                        );
                        assert_eq!(out.levels[1].rank, 1);
                    }
                    // Posture under the tool position: incompatible, rank n − 3, residual > 0.
                    2 => {
                        assert_eq!(out.levels[1].rank, n - 3);
                        assert!((&out.levels[1].achieved - &out.levels[1].commanded).norm() > 1e-6);
                    }
                    _ => {}
                }
            }
        }
    }
}

/// A lower level whose projected Jacobian nearly loses rank (a point 1 µm from the tool as
/// level 2 under the tool position): exact blows up, damped stays within its bound.
#[test]
fn damping_bounds_an_algorithmic_singularity() {
    let robot = Robot::lwa4();
    let n = 7;
    let q = [0.3, -0.6, 0.4, -0.9, 0.2, 0.5, 0.1];
    let qd = [0.0; 7];
    let near = FrameTarget::Link { link: 7, offset: Iso3::translation(0.0, 1e-6, 0.0757) };
    let mk = |pinv: PinvPolicy| {
        let far: Arc<dyn Trajectory> = Arc::new(ConstantTarget::new(Vec3::new(0.2, 0.3, 0.4)).unwrap());
        let l2 = Task::Position(PositionTask::new(near, [true; 3], far, Vec3::repeat(100.0), Vec3::repeat(100.0)));
        let mut l2 = level(vec![l2]);
        l2.pinv = pinv;
        TaskController::new(
            &robot,
            vec![level(vec![thesis_position_task(p0_target(&robot, &q))]), l2],
            None,
            StackConfig::thesis(n),
        )
        .unwrap()
    };
    let mut exact = mk(PinvPolicy::Exact);
    let mut damped = mk(PinvPolicy::damped());
    let mut level1 = TaskController::new(
        &robot,
        vec![level(vec![thesis_position_task(p0_target(&robot, &q))])],
        None,
        StackConfig::thesis(n),
    )
    .unwrap();
    let base = level1.step(0.0, &q, &qd).unwrap().qdd_ref.clone();
    let e = exact.step(0.0, &q, &qd).unwrap().clone();
    let d = damped.step(0.0, &q, &qd).unwrap().clone();
    assert!(e.levels[1].sigma_min < 1e-5, "σ_min = {}", e.levels[1].sigma_min);
    let de = (&e.qdd_ref - &base).norm();
    let dd = (&d.qdd_ref - &base).norm();
    let delta = d.levels[1].commanded.norm() + 1e-9; // a_2 − J_2 q̈_1 ≈ a_2 − a_1-ish; bound with ‖δ‖ ≤ ‖a_2‖ + ‖J_2 q̈_1‖
    let j2q1 = {
        let j = rows_of(&robot, &q, &["tool_pos"]);
        (j * &base).norm()
    };
    let bound = PinvPolicy::damped().pinv_norm_bound() * (delta + j2q1);
    assert!(de > 1e3, "exact should blow up, got {de}");
    assert!(dd <= bound && d.tau.iter().all(|t| t.is_finite()), "damped: {dd} > bound {bound}");
    assert!(d.levels[1].damping > 0.0);
    // Level 1 untouched (the exact solution's q̈ of 1e6 loses digits to cancellation).
    assert!((&d.levels[0].achieved - &d.levels[0].commanded).norm() < 1e-8 * (1.0 + d.levels[0].commanded.norm()));
}

/// Fourth-order Runge–Kutta of the exact plant `M q̈ + C q̇ + G = τ(t, q, q̇)`.
fn rk4<F: FnMut(f64, &[f64], &[f64]) -> DVector<f64>>(
    robot: &Robot,
    q: &mut [f64],
    qd: &mut [f64],
    t: f64,
    dt: f64,
    ws: &mut Workspace,
    mut tau: F,
) {
    let n = q.len();
    let mut f = |q: &[f64], qd: &[f64], t: f64| -> (Vec<f64>, Vec<f64>) {
        let u = tau(t, q, qd);
        let a = lwa4_kin::forward_dynamics(robot, ws, q, qd, u.as_slice()).unwrap().clone();
        (qd.to_vec(), a.as_slice().to_vec())
    };
    let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> { x.iter().zip(k).map(|(a, b)| a + s * b).collect() };
    let (k1q, k1v) = f(q, qd, t);
    let (k2q, k2v) = f(&add(q, &k1q, dt / 2.0), &add(qd, &k1v, dt / 2.0), t + dt / 2.0);
    let (k3q, k3v) = f(&add(q, &k2q, dt / 2.0), &add(qd, &k2v, dt / 2.0), t + dt / 2.0);
    let (k4q, k4v) = f(&add(q, &k3q, dt), &add(qd, &k3v, dt), t + dt);
    for i in 0..n {
        q[i] += dt / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
        qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
    }
}

/// A stack of one 3-D tool-position task is today's controller: τ over a 20-s closed loop
/// of the thesis's reference (1 ms, RK4, exact plant), for free self-motion, joint-motion
/// minimisation and singularity avoidance: per step at the same state, and the two closed
/// loops run side by side.
#[test]
fn one_position_level_is_todays_controller_over_20_s() {
    let robot = Robot::lwa4();
    let n = 7;
    type MakeObjective = fn() -> Option<Box<dyn Objective>>;
    let objectives: Vec<(&str, MakeObjective)> = vec![
        ("free", || None),
        ("joint_motion", || Some(Box::new(JointMotion::new(50.0).unwrap()))),
        ("singularity", || Some(Box::new(Singularity::new(50.0).unwrap()))),
    ];
    let mut results = Vec::new();
    for (name, obj) in objectives {
        let traj: Arc<dyn Trajectory> = Arc::new(ReferenceTrajectory::from_robot(&robot, &LWA4_Q0).unwrap());
        let mut today = Controller::new(&robot, traj.clone(), obj(), ControllerConfig::thesis(n)).unwrap();
        let mut stack = TaskController::new(
            &robot,
            vec![level(vec![thesis_position_task(traj.clone())])],
            obj(),
            StackConfig::thesis(n),
        )
        .unwrap();
        let mut ws = Workspace::new(&robot);
        let (mut q, mut qd) = (LWA4_Q0.to_vec(), vec![0.0; n]);
        let (mut q2, mut qd2) = (LWA4_Q0.to_vec(), vec![0.0; n]);
        let mut worst_step: f64 = 0.0;
        let mut worst_loop: f64 = 0.0;
        let dt = 1e-3;
        for k in 0..20_000 {
            let t = k as f64 * dt;
            let a = today.step(t, &q, &qd).unwrap().tau.clone();
            let b = stack.step(t, &q, &qd).unwrap().tau.clone();
            worst_step = worst_step.max((&a - &b).amax());
            let b2 = stack.step(t, &q2, &qd2).unwrap().tau.clone();
            worst_loop = worst_loop.max((&a - &b2).amax());
            rk4(&robot, &mut q, &mut qd, t, dt, &mut ws, |t, q, qd| today.step(t, q, qd).unwrap().tau.clone());
            rk4(&robot, &mut q2, &mut qd2, t, dt, &mut ws, |t, q, qd| stack.step(t, q, qd).unwrap().tau.clone());
        }
        eprintln!("{name}: max |Δτ| per step {worst_step:e}, between the two 20-s loops {worst_loop:e}");
        results.push((name, worst_step, worst_loop));
    }
    for (name, worst_step, worst_loop) in results {
        assert!(worst_step <= 1e-12, "{name}: per-step |Δτ| = {worst_step:e}");
        // Free self-motion (θ̈_N = 0) is marginally stable in the null space: it integrates
        // the round-off difference of the two pseudo-inverses (~1e-13 per step) over 20 s.
        // With a subtask, K_N damps it and the two loops stay within 1e-12.
        let bound = if name == "free" { 1e-10 } else { 1e-12 };
        assert!(worst_loop <= bound, "{name}: closed-loop |Δτ| = {worst_loop:e}");
    }
}

/// Closed loop with the exact model and full N_c: a 6-D tool pose (started off its
/// reference) and an elbow height below it (one degree of self-motion left). The position
/// rows and the elbow height follow ë + K_v ė + K_p e = 0 (analytic solution); the
/// orientation follows Δω̇ + K_v Δω + k_p e_o = 0 (its reduced ODE integrated alongside),
/// with V = 4 k_p (1 − η̃) + ½|Δω|² non-increasing.
#[test]
fn closed_loop_errors_follow_their_dynamics() {
    let robot = Robot::lwa4();
    let n = 7;
    let q0 = [0.2, -0.5, 0.3, -0.9, 0.2, 0.6, 0.1];
    let mut ws = Workspace::new(&robot);
    let (kp, kv) = (25.0, 10.0); // critically damped: e = (e0 + (ė0 + 5 e0) t) e^{−5t}
    // References offset from the start: 5 mm per axis, 0.04 rad, the elbow 1 cm lower.
    let (r0, p0, ..) = frame_kinematics(&robot, &mut ws, &q0, &[0.0; 7], &BodyFrame::tool(&robot)).unwrap();
    let xd = p0 + Vec3::new(0.005, -0.005, 0.005);
    let rd = *UnitQuaternion::from_scaled_axis(Vec3::new(0.02, -0.03, 0.01)).to_rotation_matrix().matrix() * r0;
    let elbow = BodyFrame::on_link(&robot, 3, &Iso3::identity()).unwrap();
    let (_, pe, ..) = frame_kinematics(&robot, &mut ws, &q0, &[0.0; 7], &elbow).unwrap();
    let pose = Task::Pose(PoseTask::new(
        FrameTarget::Tool,
        Arc::new(ConstantTarget::new(xd).unwrap()),
        OrientationReference::constant(&rd),
        Vec3::repeat(kp),
        Vec3::repeat(kv),
        kp,
        Vec3::repeat(kv),
    ));
    let ez = Task::Position(PositionTask::new(
        FrameTarget::Link { link: 3, offset: Iso3::identity() },
        [false, false, true],
        Arc::new(ConstantTarget::new(Vec3::new(0.0, 0.0, pe.z - 0.01)).unwrap()),
        Vec3::repeat(kp),
        Vec3::repeat(kv),
    ));
    let mut cfg = StackConfig::thesis(n);
    cfg.model = BiasModel::Full;
    let mut c = TaskController::new(&robot, vec![level(vec![pose]), level(vec![ez])], None, cfg).unwrap();
    let (mut q, mut qd) = (q0.to_vec(), vec![0.0; n]);
    let out0 = c.step(0.0, &q, &qd).unwrap().clone();
    assert!(out0.tau.iter().all(|x| x.is_finite()), "{out0:?}");
    let e0 = out0.levels[0].e.clone();
    let e20 = out0.levels[1].e[0];
    // Reduced orientation ODE: Q̃̇ = ½ Q̃ ⊗ Δω (ω_d = 0), Δω̇ = −K_v Δω − k_p e_o.
    let mut qe = UnitQuaternion::from_scaled_axis(Vec3::new(0.02, -0.03, 0.01));
    let mut dw = Vec3::zeros();
    let reduced = |qe: &UnitQuaternion<f64>, dw: &Vec3| -> (nalgebra::Quaternion<f64>, Vec3) {
        let (eo, _) = orientation_error(qe, &UnitQuaternion::identity());
        let qdot = qe.as_ref() * nalgebra::Quaternion::from_parts(0.0, *dw) * 0.5;
        (qdot, -dw * kv - eo * kp)
    };
    let dt = 1e-3;
    let mut worst_pos: f64 = 0.0;
    let mut worst_rot: f64 = 0.0;
    let mut worst_elbow: f64 = 0.0;
    let mut v_prev = f64::INFINITY;
    for k in 0..2000 {
        let t = k as f64 * dt;
        let out = c.step(t, &q, &qd).unwrap().clone();
        assert!(out.tau.iter().all(|x| x.is_finite()), "t = {t}: q {q:?} qd {qd:?} {:?}", out.levels);
        let decay = |e0: f64| e0 * (1.0 + 5.0 * t) * (-5.0 * t).exp();
        for i in 0..3 {
            worst_pos = worst_pos.max((out.levels[0].e[i] - decay(e0[i])).abs());
        }
        worst_elbow = worst_elbow.max((out.levels[1].e[0] - decay(e20)).abs());
        let (eo, _) = orientation_error(&qe, &UnitQuaternion::identity());
        for i in 0..3 {
            worst_rot = worst_rot.max((out.levels[0].e[3 + i] - eo[i]).abs());
        }
        let eta = (qe.as_ref().w).abs();
        let v = 4.0 * kp * (1.0 - eta) + 0.5 * dw.norm_squared();
        assert!(v <= v_prev + 1e-12, "V increased at t = {t}");
        v_prev = v;
        rk4(&robot, &mut q, &mut qd, t, dt, &mut ws, |t, q, qd| {
            let o = c.step(t, q, qd).unwrap();
            assert!(o.tau.iter().all(|x| x.is_finite()), "t = {t}: q {q:?} qd {qd:?} {o:?}");
            o.tau.clone()
        });
        // RK4 of the reduced ODE.
        let step = |qe: &UnitQuaternion<f64>, dw: &Vec3, h: f64, kq: &nalgebra::Quaternion<f64>, kw: &Vec3| {
            (UnitQuaternion::new_unchecked(qe.as_ref() + kq * h), dw + kw * h)
        };
        let (a1, b1) = reduced(&qe, &dw);
        let (s1, w1) = step(&qe, &dw, dt / 2.0, &a1, &b1);
        let (a2, b2) = reduced(&s1, &w1);
        let (s2, w2) = step(&qe, &dw, dt / 2.0, &a2, &b2);
        let (a3, b3) = reduced(&s2, &w2);
        let (s3, w3) = step(&qe, &dw, dt, &a3, &b3);
        let (a4, b4) = reduced(&s3, &w3);
        let kq = (a1 + a2 * 2.0 + a3 * 2.0 + a4) / 6.0;
        let kw = (b1 + b2 * 2.0 + b3 * 2.0 + b4) / 6.0;
        qe = UnitQuaternion::new_normalize(qe.as_ref() + kq * dt);
        dw += kw * dt;
    }
    eprintln!("pose position {worst_pos:e} m, orientation {worst_rot:e}, elbow {worst_elbow:e} m");
    assert!(worst_pos < 1e-9, "position error off its analytic solution by {worst_pos:e}");
    assert!(worst_elbow < 1e-9, "elbow error off its analytic solution by {worst_elbow:e}");
    assert!(worst_rot < 1e-8, "orientation error off its reduced ODE by {worst_rot:e}");
}

/// Weighted mode: no level is protected; with one level it equals strict.
#[test]
fn weighted_mode_compromises_and_equals_strict_for_one_level() {
    let robot = Robot::lwa4();
    let n = 7;
    let q = [0.3, -0.6, 0.4, -0.9, 0.2, 0.5, 0.1];
    let qd = [0.1, -0.2, 0.05, 0.3, -0.1, 0.2, 0.0];
    let mk = |mode: PriorityMode, two: bool| {
        let mut levels = vec![level(vec![thesis_position_task(p0_target(&robot, &LWA4_Q0))])];
        if two {
            levels.push(level(vec![posture(n, vec![0.0; 7])]));
        }
        let mut cfg = StackConfig::thesis(n);
        cfg.mode = mode;
        TaskController::new(&robot, levels, None, cfg).unwrap()
    };
    let s1 = mk(PriorityMode::Strict, false).step(0.0, &q, &qd).unwrap().clone();
    let w1 = mk(PriorityMode::Weighted, false).step(0.0, &q, &qd).unwrap().clone();
    assert!((&s1.qdd_ref - &w1.qdd_ref).norm() < 1e-9 * (1.0 + s1.qdd_ref.norm()));
    let w2 = mk(PriorityMode::Weighted, true).step(0.0, &q, &qd).unwrap().clone();
    let s2 = mk(PriorityMode::Strict, true).step(0.0, &q, &qd).unwrap().clone();
    let r_w = (&w2.levels[0].achieved - &w2.levels[0].commanded).norm();
    let r_s = (&s2.levels[0].achieved - &s2.levels[0].commanded).norm();
    assert!(r_s < 1e-9 && r_w > 1e-3, "strict {r_s}, weighted {r_w}");
}

#[test]
fn bad_stacks_are_typed_errors() {
    let robot = Robot::lwa4();
    let n = 7;
    assert!(TaskController::new(&robot, vec![], None, StackConfig::thesis(n)).is_err());
    assert!(TaskController::new(&robot, vec![level(vec![])], None, StackConfig::thesis(n)).is_err());
    let bad_link = Task::Orientation(OrientationTask::new(
        FrameTarget::Link { link: 9, offset: Iso3::identity() },
        OrientationReference::constant(&Mat3::identity()),
        1.0,
        Vec3::repeat(1.0),
    ));
    assert!(TaskController::new(&robot, vec![level(vec![bad_link])], None, StackConfig::thesis(n)).is_err());
    let no_axes = Task::Position(PositionTask::new(
        FrameTarget::Tool,
        [false; 3],
        p0_target(&robot, &LWA4_Q0),
        Vec3::repeat(1.0),
        Vec3::repeat(1.0),
    ));
    assert!(TaskController::new(&robot, vec![level(vec![no_axes])], None, StackConfig::thesis(n)).is_err());
    let neg = Task::Posture(PostureTask::new(JointReference::Constant(vec![0.0; 7]), vec![-1.0; 7], vec![1.0; 7]));
    assert!(TaskController::new(&robot, vec![level(vec![neg])], None, StackConfig::thesis(n)).is_err());
    let short = Task::Posture(PostureTask::new(JointReference::Constant(vec![0.0; 6]), vec![1.0; 7], vec![1.0; 7]));
    assert!(TaskController::new(&robot, vec![level(vec![short])], None, StackConfig::thesis(n)).is_err());
    let mut c = TaskController::new(
        &robot,
        vec![level(vec![thesis_position_task(p0_target(&robot, &LWA4_Q0))])],
        None,
        StackConfig::thesis(n),
    )
    .unwrap();
    assert!(c.step(0.0, &[f64::NAN; 7], &[0.0; 7]).is_err());
    assert!(c.step(0.0, &[0.0; 6], &[0.0; 7]).is_err());
    assert!(c.step(f64::INFINITY, &[0.0; 7], &[0.0; 7]).is_err());
    // Finite but so large that the bias torque overflows (q̇² ≈ 1e400 in C q̇): a typed
    // error, not an inf torque.
    let cfg = StackConfig { model: lwa4_ctrl::BiasModel::Full, ..StackConfig::thesis(n) };
    let mut c =
        TaskController::new(&robot, vec![level(vec![thesis_position_task(p0_target(&robot, &LWA4_Q0))])], None, cfg)
            .unwrap();
    match c.step(0.0, &LWA4_Q0, &[1e200; 7]) {
        Err(lwa4_ctrl::CtrlError::NonFiniteResult { what, .. }) => assert_eq!(what, "task stack torque"),
        other => panic!("expected NonFiniteResult, got {:?}", other.map(|o| o.tau.clone())),
    }
}

/// The stack as data: JSON with defaults builds the same controller as the Rust API (same
/// τ bit for bit), round-trips, and bad input is a typed error.
#[test]
fn stack_spec_builds_and_round_trips() {
    use lwa4_ctrl::task::StackSpec;
    let robot = Robot::lwa4();
    let json = r#"{
        "levels": [
            { "tasks": [ { "type": "pose", "frame": "tool" } ] },
            { "tasks": [ { "type": "position", "frame": "link_4", "axes": "z" } ], "pinv": { "type": "damped" } }
        ],
        "objective": { "type": "singularity", "k": 50 }
    }"#;
    let spec: StackSpec = serde_json::from_str(json).unwrap();
    let back: StackSpec = serde_json::from_str(&serde_json::to_string(&spec).unwrap()).unwrap();
    assert_eq!(spec, back);
    let mut a = spec.build(&robot, &LWA4_Q0).unwrap();
    // The same by hand.
    let mut ws = Workspace::new(&robot);
    let (r0, ..) = frame_kinematics(&robot, &mut ws, &LWA4_Q0, &[0.0; 7], &BodyFrame::tool(&robot)).unwrap();
    let (_, pe, ..) = frame_kinematics(
        &robot,
        &mut ws,
        &LWA4_Q0,
        &[0.0; 7],
        &BodyFrame::on_link(&robot, 4, &Iso3::identity()).unwrap(),
    )
    .unwrap();
    let traj: Arc<dyn Trajectory> = Arc::new(ReferenceTrajectory::from_robot(&robot, &LWA4_Q0).unwrap());
    let g = Vec3::repeat(100.0);
    let pose = Task::Pose(PoseTask::new(FrameTarget::Tool, traj, OrientationReference::constant(&r0), g, g, 100.0, g));
    let elbow = Task::Position(PositionTask::new(
        FrameTarget::Link { link: 4, offset: Iso3::identity() },
        [false, false, true],
        Arc::new(ConstantTarget::new(pe).unwrap()),
        g,
        g,
    ));
    let mut l2 = level(vec![elbow]);
    l2.pinv = PinvPolicy::damped();
    let obj: Option<Box<dyn Objective>> = Some(Box::new(Singularity::new(50.0).unwrap()));
    let mut b = TaskController::new(&robot, vec![level(vec![pose]), l2], obj, StackConfig::thesis(7)).unwrap();
    let q = [0.1, -0.5, 0.2, -0.7, 0.1, 0.3, 0.2];
    let qd = [0.1, 0.0, -0.1, 0.2, 0.0, 0.1, 0.0];
    let ta = a.step(3.0, &q, &qd).unwrap().tau.clone();
    let tb = b.step(3.0, &q, &qd).unwrap().tau.clone();
    assert_eq!(ta, tb);
    // Every default of a task, spelled out by serialisation.
    let t: lwa4_ctrl::task::TaskSpec = serde_json::from_str(r#"{ "type": "posture" }"#).unwrap();
    let text = serde_json::to_string(&t).unwrap();
    assert!(text.contains("\"kp\":100.0") && text.contains("initial"), "{text}");
    // Bad input: typed errors, never a panic.
    for (bad, what) in [
        (r#"{"levels":[{"tasks":[{"type":"position","frame":"link_99"}]}]}"#, "unknown link"),
        (r#"{"levels":[{"tasks":[{"type":"position","axes":"zx"}]}]}"#, "axes"),
        (r#"{"levels":[{"tasks":[{"type":"position","axes":"w"}]}]}"#, "axes"),
        (r#"{"levels":[{"tasks":[{"type":"posture","kp":[1,2]}]}]}"#, "kp"),
        (r#"{"levels":[]}"#, "tasks"),
        (r#"{"levels":[{"tasks":[{"type":"orientation","kp":-1}]}]}"#, "kp"),
    ] {
        let spec: StackSpec = serde_json::from_str(bad).unwrap();
        let e = spec.build(&robot, &LWA4_Q0).err().unwrap_or_else(|| panic!("{bad} should fail"));
        assert!(e.to_string().contains(what) || format!("{e:?}").contains(what), "{bad}: {e}");
    }
    assert!(serde_json::from_str::<StackSpec>(r#"{"levels":[],"bogus":1}"#).is_err());
    assert!(serde_json::from_str::<StackSpec>(r#"{"levels":[{"tasks":[{"type":"nope"}]}]}"#).is_err());
}

/// A chain with more than 7 joints: the LWA4 on a linear axis (8 joints) with a two-level
/// stack — a 6-D tool pose along the thesis's path, an elbow height below it — and
/// joint-motion minimisation in the remaining null space. Exact model, full N_c: the pose
/// starts on its reference and stays on it to round-off while the elbow error (started
/// 2 cm off) follows ë + K_v ė + K_p e = 0.
#[test]
fn linear_axis_two_level_stack() {
    use lwa4_ctrl::task::StackSpec;
    let robot = linear_axis();
    assert_eq!(robot.dof(), 8);
    assert!(!robot.is_revolute(0));
    let q0 = [0.0, 0.0, -0.436, 0.0, -0.611, 0.0, 0.3, 0.0];
    let mut ws = Workspace::new(&robot);
    let elbow = BodyFrame::on_link(&robot, 4, &Iso3::identity()).unwrap();
    let (_, pe, ..) = frame_kinematics(&robot, &mut ws, &q0, &[0.0; 8], &elbow).unwrap();
    let json = format!(
        r#"{{ "model": "full",
             "levels": [
               {{ "tasks": [ {{ "type": "pose", "kp": 25, "kv": 10, "kp_rot": 25, "kv_rot": 10 }} ] }},
               {{ "tasks": [ {{ "type": "position", "frame": "{}", "axes": "z", "kp": 25, "kv": 10,
                              "reference": {{ "type": "constant", "point": [0, 0, {}] }} }} ] }} ],
             "objective": {{ "type": "joint_motion" }} }}"#,
        robot.link_names()[4],
        pe.z - 0.02
    );
    let spec: StackSpec = serde_json::from_str(&json).unwrap();
    let mut c = spec.build(&robot, &q0).unwrap();
    let (mut q, mut qd) = (q0.to_vec(), vec![0.0; 8]);
    let dt = 1e-3;
    let mut worst_pose: f64 = 0.0;
    let mut worst_elbow: f64 = 0.0;
    for k in 0..3000 {
        let t = k as f64 * dt;
        let out = c.step(t, &q, &qd).unwrap().clone();
        assert_eq!(out.null_dim, 1);
        worst_pose = worst_pose.max(out.levels[0].e.amax());
        let want = -0.02 * (1.0 + 5.0 * t) * (-5.0 * t).exp();
        worst_elbow = worst_elbow.max((out.levels[1].e[0] - want).abs());
        // ω̇_d jumps at the first sample (at rest before it, the spline's after: the clamped
        // spline's one discontinuity, as for sampled positions). Evaluating the controller
        // 1e-12 s late puts RK4's first stage on the spline's side, so the integrator sees one
        // smooth reference (at t = 0 it would add an O(dt) kick, ~5e-5 here).
        rk4(&robot, &mut q, &mut qd, t, dt, &mut ws, |t, q, qd| c.step(t + 1e-12, q, qd).unwrap().tau.clone());
    }
    eprintln!("linear axis: pose error ≤ {worst_pose:e}, elbow off its analytic solution by ≤ {worst_elbow:e}");
    assert!(worst_pose < 1e-9, "pose error {worst_pose:e}");
    assert!(worst_elbow < 1e-9, "elbow {worst_elbow:e}");
    assert!(q[0].abs() > 1e-4, "the rail moved: q_rail = {}", q[0]);
}
