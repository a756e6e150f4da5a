//! Hard joint limits under a task stack (`lwa4_ctrl::limits::stack_sns`): at random states,
//! random limits and random stacks of 2–3 levels (poses, full and partial positions,
//! postures, with and without a gradient subtask), on the LWA4 and the Panda.
//!
//! Oracles: the box recomputed from the limits ([`acceleration_bounds`]), the torque by the
//! recursive Newton–Euler algorithm (independent of the controller's `M q̈ + N_c`), the level
//! Jacobians from the frame kinematics (independent of the stack's row copying), the stack
//! without limits (the unconstrained command), and the stack truncated to its top levels
//! (the priorities: a lower level never takes scale from a higher one).

mod common;

use std::sync::Arc;

use common::Rng;
use lwa4_ctrl::limits::acceleration_bounds;
use lwa4_ctrl::{
    BiasModel, ConstantTarget, EnforcedLimits, FrameTarget, JointMotion, JointReference, Level, Objective,
    OrientationReference, PoseTask, PositionTask, PostureTask, PriorityMode, Singularity, StackConfig, Task,
    TaskController, Trajectory,
};
use lwa4_kin::frame::{BodyFrame, frame_kinematics};
use lwa4_kin::math::{Iso3, Mat3, Vec3};
use lwa4_kin::{JointLimits, Robot, UrdfOptions, Workspace};
use nalgebra::{DMatrix, DVector, UnitQuaternion};

fn panda() -> Robot {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/panda/panda.urdf");
    let opts = UrdfOptions { base: Some("panda_link0".into()), tip: Some("panda_link8".into()), ..Default::default() };
    Robot::from_urdf_file(path, &opts).expect("the Panda URDF loads")
}

/// A task of a random stack, as the test rebuilds its rows.
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// Tool pose (6 rows).
    Pose,
    /// Tool position, the selected axes.
    Position([bool; 3]),
    /// Position of the origin of link n/2, the selected axes.
    Elbow([bool; 3]),
    /// Every joint (n rows).
    Posture,
}

/// The stacks drawn from: 2–3 levels, pose and partial positions among them.
const STACKS: &[&[&[Kind]]] = &[
    &[&[Kind::Pose], &[Kind::Elbow([false, false, true])]],
    &[&[Kind::Position([true; 3])], &[Kind::Elbow([false, false, true])], &[Kind::Posture]],
    &[&[Kind::Position([true, false, true])], &[Kind::Pose]],
    &[&[Kind::Elbow([false, false, true]), Kind::Position([true; 3])], &[Kind::Posture]],
    &[&[Kind::Position([true; 3])], &[Kind::Elbow([true, true, false])], &[Kind::Position([false, false, true])]],
    &[&[Kind::Pose], &[Kind::Posture]],
];

fn frame(robot: &Robot, k: Kind) -> (FrameTarget, BodyFrame) {
    match k {
        Kind::Elbow(_) => {
            let l = robot.dof() / 2;
            (
                FrameTarget::Link { link: l, offset: Iso3::identity() },
                BodyFrame::on_link(robot, l, &Iso3::identity()).unwrap(),
            )
        }
        _ => (FrameTarget::Tool, BodyFrame::tool(robot)),
    }
}

/// The task `k` at `q`, asked to move by up to `reach` (m, rad) from where it is.
fn task(robot: &Robot, q: &[f64], k: Kind, reach: f64, rng: &mut Rng) -> Task {
    let n = robot.dof();
    let mut ws = Workspace::new(robot);
    let (target, f) = frame(robot, k);
    let (rot, pos, ..) = frame_kinematics(robot, &mut ws, q, &vec![0.0; n], &f).unwrap();
    let p: Arc<dyn Trajectory> = Arc::new(ConstantTarget::new(pos + rng.vec3(-reach, reach)).unwrap());
    let g = Vec3::repeat(100.0);
    let gv = Vec3::repeat(20.0);
    match k {
        Kind::Pose => {
            let r = UnitQuaternion::from_scaled_axis(rng.vec3(-reach, reach)) * UnitQuaternion::from_matrix(&rot);
            let r: Mat3 = r.to_rotation_matrix().into_inner();
            Task::Pose(PoseTask::new(target, p, OrientationReference::constant(&r), g, gv, 100.0, gv))
        }
        Kind::Position(axes) | Kind::Elbow(axes) => Task::Position(PositionTask::new(target, axes, p, g, gv)),
        Kind::Posture => {
            let q1: Vec<f64> = q.iter().map(|x| x + rng.uniform(-reach, reach)).collect();
            Task::Posture(PostureTask::new(JointReference::Constant(q1), vec![100.0; n], vec![20.0; n]))
        }
    }
}

/// The rows of a level, from the frame kinematics.
fn rows(robot: &Robot, q: &[f64], kinds: &[Kind]) -> DMatrix<f64> {
    let n = robot.dof();
    let mut ws = Workspace::new(robot);
    let mut out: Vec<Vec<f64>> = Vec::new();
    for &k in kinds {
        let (_, f) = frame(robot, k);
        let (_, _, j, ..) = frame_kinematics(robot, &mut ws, q, &vec![0.0; n], &f).unwrap();
        match k {
            Kind::Pose => (0..6).for_each(|i| out.push((0..n).map(|c| j[(i, c)]).collect())),
            Kind::Position(a) | Kind::Elbow(a) => {
                (0..3).filter(|i| a[*i]).for_each(|i| out.push((0..n).map(|c| j[(i, c)]).collect()))
            }
            Kind::Posture => (0..n).for_each(|i| out.push((0..n).map(|c| f64::from(u8::from(c == i))).collect())),
        }
    }
    DMatrix::from_fn(out.len(), n, |r, c| out[r][c])
}

/// Random limits around `q` (inside them), with a speed limit above `|q̇|`, finite
/// accelerations, and (half the time) efforts of 1.2–4 times the torque at rest.
fn limits(robot: &Robot, q: &[f64], qd: &[f64], rng: &mut Rng) -> EnforcedLimits {
    let mut ws = Workspace::new(robot);
    let grav = lwa4_kin::gravity(robot, &mut ws, q).unwrap().clone();
    let torque = rng.uniform(0.0, 1.0) < 0.5;
    let lim = (0..robot.dof())
        .map(|i| JointLimits {
            lower: q[i] - rng.uniform(0.02, 1.0),
            upper: q[i] + rng.uniform(0.02, 1.0),
            velocity: qd[i].abs() * rng.uniform(1.05, 3.0) + 0.05,
            acceleration: 10f64.powf(rng.uniform(0.3, 2.5)),
            effort: if torque { grav[i].abs() * rng.uniform(1.2, 4.0) + rng.uniform(1.0, 10.0) } else { f64::INFINITY },
        })
        .collect();
    EnforcedLimits { limits: lim, horizon: rng.uniform(0.005, 0.05), margin: 1e-4 }
}

fn objective(which: usize) -> Option<Box<dyn Objective>> {
    match which {
        0 => None,
        1 => Some(Box::new(Singularity::new(50.0).unwrap())),
        _ => Some(Box::new(JointMotion::new(50.0).unwrap())),
    }
}

fn config(n: usize) -> StackConfig {
    StackConfig { mode: PriorityMode::Strict, model: BiasModel::Full, kn: DVector::from_element(n, 100.0) }
}

/// Within `tol` relative (to `max(1, |bound|)`) of `[lo, hi]`.
fn inside(x: f64, lo: f64, hi: f64, tol: f64) -> bool {
    x >= lo - tol * lo.abs().max(1.0) && x <= hi + tol * hi.abs().max(1.0)
}

struct Case {
    robot: Robot,
    q: Vec<f64>,
    qd: Vec<f64>,
    stack: &'static [&'static [Kind]],
    tasks: Vec<Vec<Task>>,
    obj: usize,
    lim: EnforcedLimits,
}

fn controller(c: &Case, levels: usize, obj: usize, limits: bool) -> TaskController {
    let lv = c.tasks[..levels].iter().map(|t| Level::new(t.clone())).collect();
    let mut ctrl = TaskController::new(&c.robot, lv, objective(obj), config(c.robot.dof())).unwrap();
    if limits {
        ctrl.set_limits(Some(c.lim.clone())).unwrap();
    }
    ctrl
}

fn draw(rng: &mut Rng, robot: &Robot, case: usize) -> Case {
    let n = robot.dof();
    let q = rng.config(n);
    let speed = rng.uniform(0.0, 1.0);
    let qd = rng.vec(n, -speed, speed);
    let stack = STACKS[case % STACKS.len()];
    // From barely moving to far away: log-uniform in [1 mm, 0.3 m].
    let reach = 10f64.powf(rng.uniform(-3.0, -0.5));
    let tasks = stack.iter().map(|l| l.iter().map(|k| task(robot, &q, *k, reach, rng)).collect()).collect();
    let lim = limits(robot, &q, &qd, rng);
    Case { robot: robot.clone(), q, qd, stack, tasks, obj: case % 3, lim }
}

/// The properties, at 300 random states per robot: every bound holds; the unconstrained
/// command is returned bitwise when it is inside; a level reported met has
/// `J_k q̈ = s_k a_k` (level 1 whenever `s_1 = 1`); a lower level never lowers a higher
/// level's scale (against the stack truncated above it). Also that the limits do bite (most cases saturate) and that most are
/// feasible, so the properties are not vacuous.
#[test]
fn stack_sns_properties_at_random_states() {
    let mut rng = Rng::new(1212);
    for robot in [Robot::lwa4(), panda()] {
        let n = robot.dof();
        let mut ws = Workspace::new(&robot);
        let (mut constrained, mut feasible, mut unchanged, mut met1, mut scaled) = (0, 0, 0, 0, 0);
        let trials = 300;
        for case in 0..trials {
            let c = draw(&mut rng, &robot, case);
            let mut lim_ctrl = controller(&c, c.tasks.len(), c.obj, true);
            let mut free = controller(&c, c.tasks.len(), c.obj, false);
            let o = lim_ctrl.step(0.0, &c.q, &c.qd).unwrap().clone();
            let u = free.step(0.0, &c.q, &c.qd).unwrap().clone();
            let what = format!("{} case {case} {:?}", robot.name(), c.stack);

            // The box, recomputed from the limits.
            let mut b = lwa4_ctrl::limits::AccelerationBounds::new(n);
            acceleration_bounds(&c.lim.limits, c.lim.horizon, c.lim.margin, &c.q, &c.qd, &mut b);
            assert_eq!(b, o.qdd_bounds, "{what}: the box");
            // The torque the controller applies, by RNEA from the command.
            let tau = lwa4_kin::rnea(&robot, &mut ws, &c.q, &c.qd, o.qdd_ref.as_slice()).unwrap().clone();
            for i in 0..n {
                assert!((tau[i] - o.tau[i]).abs() <= 1e-9 * tau[i].abs().max(1.0), "{what}: τ {i}");
            }
            // The unconstrained command inside every bound: returned bitwise.
            let tau_free = lwa4_kin::rnea(&robot, &mut ws, &c.q, &c.qd, u.qdd_ref.as_slice()).unwrap().clone();
            let effort = |i: usize| (1.0 - c.lim.margin) * c.lim.limits[i].effort;
            let free_inside = b.contains(u.qdd_ref.as_slice()) && (0..n).all(|i| tau_free[i].abs() <= effort(i));
            if free_inside {
                unchanged += 1;
                assert_eq!(o.qdd_ref, u.qdd_ref, "{what}: unchanged command");
                assert_eq!(o.tau, u.tau, "{what}: unchanged torque");
                assert!(o.levels.iter().all(|l| l.scale == 1.0), "{what}: scales");
            } else {
                constrained += 1;
            }
            if !o.limits.feasible {
                continue;
            }
            feasible += 1;
            // Every bound (a margin-tight torque limit, to 1e-9 relative).
            for i in 0..n {
                assert!(inside(o.qdd_ref[i], b.lower[i], b.upper[i], 1e-9), "{what}: q̈ {i}");
                let t = effort(i);
                assert!(inside(tau[i], -t, t, 1e-9), "{what}: τ {i} = {} beyond {t}", tau[i]);
            }
            // A met level: J_k q̈ = s_k a_k, J_k from the frame kinematics.
            for (k, (l, kinds)) in o.levels.iter().zip(c.stack).enumerate() {
                assert!((0.0..=1.0).contains(&l.scale), "{what}: s_{k} = {}", l.scale);
                if k == 0 && l.scale == 1.0 && l.exact {
                    met1 += 1;
                }
                if l.scale < 1.0 {
                    scaled += 1;
                }
                if !l.exact {
                    continue;
                }
                let jq = rows(&robot, &c.q, kinds) * &o.qdd_ref;
                let tol = 1e-8 * l.commanded.norm().max(1.0);
                let err = (&jq - &l.commanded * l.scale).norm();
                assert!(err <= tol, "{what}: level {} J q̈ − s a = {err:e} (s {})", k + 1, l.scale);
            }
            // Priorities: a lower level never takes scale from a higher one — the stack
            // truncated to levels 1..k (no subtask) scales them no more than the full stack
            // (it may scale them less: the full stack's unconstrained command can be inside
            // the bounds when the truncated one's is not).
            for k in 1..c.tasks.len() {
                let mut top = controller(&c, k, 0, true);
                let t = top.step(0.0, &c.q, &c.qd).unwrap();
                for i in 0..k {
                    let (s_top, s_all) = (t.levels[i].scale, o.levels[i].scale);
                    assert!(
                        s_all >= s_top - 1e-6,
                        "{what}: level {} scaled {s_all} under the full stack, {s_top} alone",
                        i + 1
                    );
                }
            }
        }
        eprintln!(
            "{}: {trials} cases, {constrained} constrained, {unchanged} unchanged, {feasible} feasible, level 1 met {met1}, {scaled} level scales < 1",
            robot.name()
        );
        assert!(constrained >= trials / 2, "the limits must bite: {constrained} of {trials}");
        assert!(feasible >= trials * 3 / 4, "{feasible} of {trials} feasible");
        assert!(unchanged >= 5, "some unconstrained commands inside: {unchanged}");
        assert!(met1 >= trials / 4 && scaled >= 10, "met {met1}, scaled {scaled}");
    }
}

/// Off by default: a stack without limits is the stack of before, and `set_limits(None)`
/// restores it bitwise after limits were enforced.
#[test]
fn without_limits_the_stack_is_unchanged() {
    let mut rng = Rng::new(7);
    let robot = Robot::lwa4();
    for case in 0..20 {
        let c = draw(&mut rng, &robot, case);
        let mut a = controller(&c, c.tasks.len(), c.obj, false);
        let mut b = controller(&c, c.tasks.len(), c.obj, true);
        b.step(0.0, &c.q, &c.qd).unwrap();
        b.set_limits(None).unwrap();
        let (oa, ob) = (a.step(0.0, &c.q, &c.qd).unwrap(), b.step(0.0, &c.q, &c.qd).unwrap());
        assert_eq!(oa.tau, ob.tau);
        assert_eq!(oa.qdd_ref, ob.qdd_ref);
        assert!(oa.levels.iter().all(|l| l.scale == 1.0));
    }
}

/// A weighted stack refuses enforced limits (typed error): it has no priorities to keep.
#[test]
fn weighted_stacks_refuse_limits() {
    let mut rng = Rng::new(3);
    let robot = Robot::lwa4();
    let c = draw(&mut rng, &robot, 0);
    let lv = c.tasks.iter().map(|t| Level::new(t.clone())).collect();
    let cfg = StackConfig { mode: PriorityMode::Weighted, ..config(7) };
    let mut ctrl = TaskController::new(&robot, lv, None, cfg).unwrap();
    let e = ctrl.set_limits(Some(c.lim.clone())).unwrap_err().to_string();
    assert!(e.contains("strict stack only"), "{e}");
    assert!(ctrl.set_limits(None).is_ok());
}
