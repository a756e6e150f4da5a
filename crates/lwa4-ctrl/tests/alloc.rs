//! `Controller::step` allocates nothing, for every objective, policy and model: a counting
//! global allocator (counting only on the thread that asks) watches hundreds of steps.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;

use lwa4_ctrl::{
    BiasModel, Controller, ControllerConfig, EscapeLaw, ImpactForce, ImpactMode, JointLimits, JointMotion, Objective,
    ObstacleMotion, Obstacles, PinvPolicy, PotentialEnergy, ReferenceTrajectory, Singularity, Sphere, Sum,
};
use lwa4_kin::math::Vec3;
use lwa4_kin::{LWA4_Q0, Robot};

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            COUNT.with(|n| n.set(n.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            COUNT.with(|n| n.set(n.get() + 1));
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations<F: FnMut()>(mut f: F) -> usize {
    COUNT.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    COUNT.with(|n| n.get())
}

fn objectives() -> Vec<(&'static str, Option<Box<dyn Objective>>)> {
    let sp = |c: [f64; 3], r: f64| Sphere::fixed(Vec3::from(c), r).unwrap();
    let moving = Sphere::new(
        0.05,
        ObstacleMotion::Samples(
            lwa4_ctrl::CubicSpline3::new(
                &[0.0, 1.0, 2.0],
                &[Vec3::new(0.3, 0.0, 0.5), Vec3::new(0.2, 0.1, 0.6), Vec3::new(0.1, 0.0, 0.5)],
            )
            .unwrap(),
        ),
    )
    .unwrap();
    vec![
        ("free", None),
        ("joint_motion", Some(Box::new(JointMotion::new(50.0).unwrap()))),
        ("singularity", Some(Box::new(Singularity::new(50.0).unwrap()))),
        ("impact_max", Some(Box::new(ImpactForce::new(30.0, Vec3::x(), ImpactMode::Maximize).unwrap()))),
        ("impact_min", Some(Box::new(ImpactForce::new(100.0, Vec3::x(), ImpactMode::Minimize).unwrap()))),
        (
            "obstacles thesis",
            Some(Box::new(
                Obstacles::new(
                    vec![sp([0.15, 0.15, 0.55], 0.0), sp([-0.05, -0.15, 0.65], 0.0)],
                    0.0,
                    30.0,
                    EscapeLaw::Thesis,
                )
                .unwrap(),
            )),
        ),
        (
            "obstacles soi moving",
            Some(Box::new(
                Obstacles::new(
                    vec![moving, sp([-0.05, -0.15, 0.65], 0.05)],
                    0.04,
                    30.0,
                    EscapeLaw::Soi { influence: 0.3, safety: 0.02 },
                )
                .unwrap(),
            )),
        ),
        ("joint_limits", Some(Box::new(JointLimits::new(1.0).unwrap()))),
        ("potential_energy", Some(Box::new(PotentialEnergy::new(1.0).unwrap()))),
        (
            "sum",
            Some(Box::new(
                Sum::new(vec![
                    (1.0, Box::new(Singularity::new(50.0).unwrap()) as Box<dyn Objective>),
                    (
                        1.0,
                        Box::new(
                            Obstacles::new(vec![sp([0.0, -0.05, 0.6], 0.0)], 0.0, 50.0, EscapeLaw::Thesis).unwrap(),
                        ),
                    ),
                ])
                .unwrap(),
            )),
        ),
    ]
}

#[test]
fn step_allocates_nothing() {
    let robot = Robot::lwa4();
    let traj = Arc::new(ReferenceTrajectory::from_robot(&robot, &LWA4_Q0).unwrap());
    let policies = [PinvPolicy::Exact, PinvPolicy::damped(), PinvPolicy::svd()];
    for (name, obj) in objectives() {
        for pol in policies {
            for model in [BiasModel::Gravity, BiasModel::Full] {
                let cfg = ControllerConfig { pinv: pol, model, ..ControllerConfig::thesis(7) };
                let mut c = Controller::new(&robot, traj.clone(), obj.clone(), cfg).unwrap();
                c.set_clearance_monitor(vec![Sphere::fixed(Vec3::new(0.2, 0.2, 0.5), 0.03).unwrap()], 0.02).unwrap();
                let mut q = LWA4_Q0;
                let mut qd = [0.0; 7];
                let n = allocations(|| {
                    for k in 0..200 {
                        let t = k as f64 * 0.1;
                        let out = c.step(t, &q, &qd).unwrap();
                        // Wander through configurations so every branch of the step runs.
                        for i in 0..7 {
                            qd[i] = 0.3 * ((k + i) as f64 * 0.37).sin();
                            q[i] += 0.01 * qd[i] + 1e-6 * out.tau[i];
                        }
                    }
                });
                assert_eq!(n, 0, "{name} / {pol:?} / {model:?}: {n} allocations in 200 steps");
            }
        }
    }
    // The counter does count: an allocation inside the window is seen.
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
}

/// `TaskController::step` allocates nothing: a pose level, an elbow-height level and a
/// posture level, strict and weighted, with and without an objective.
#[test]
fn task_stack_step_allocates_nothing() {
    use lwa4_ctrl::{
        FrameTarget, JointReference, Level, OrientationReference, PoseTask, PositionTask, PostureTask, PriorityMode,
        StackConfig, Task, TaskController, Trajectory,
    };
    use lwa4_kin::math::Iso3;
    let robot = Robot::lwa4();
    let traj: Arc<dyn Trajectory> = Arc::new(ReferenceTrajectory::from_robot(&robot, &LWA4_Q0).unwrap());
    let g = Vec3::repeat(100.0);
    let keys = OrientationReference::keyframes(
        &[0.0, 5.0],
        &[nalgebra::UnitQuaternion::identity(), nalgebra::UnitQuaternion::from_scaled_axis(Vec3::new(0.0, 0.3, 0.0))],
    )
    .unwrap();
    for mode in [PriorityMode::Strict, PriorityMode::Weighted] {
        for with_obj in [false, true] {
            let levels = vec![
                Level::new(vec![Task::Pose(PoseTask::new(
                    FrameTarget::Tool,
                    traj.clone(),
                    keys.clone(),
                    g,
                    g,
                    100.0,
                    g,
                ))]),
                Level::new(vec![Task::Position(PositionTask::new(
                    FrameTarget::Link { link: 4, offset: Iso3::identity() },
                    [false, false, true],
                    traj.clone(),
                    g,
                    g,
                ))]),
                Level::new(vec![Task::Posture(PostureTask::new(
                    JointReference::Keyframes { times: vec![0.0, 3.0], postures: vec![vec![0.0; 7], vec![0.1; 7]] },
                    vec![10.0; 7],
                    vec![5.0; 7],
                ))]),
            ];
            let obj: Option<Box<dyn Objective>> =
                if with_obj { Some(Box::new(Singularity::new(50.0).unwrap())) } else { None };
            let mut cfg = StackConfig::thesis(7);
            cfg.mode = mode;
            let mut c = TaskController::new(&robot, levels, obj, cfg).unwrap();
            let q = LWA4_Q0;
            let qd = [0.1, -0.2, 0.1, 0.2, -0.1, 0.3, 0.1];
            c.step(0.0, &q, &qd).unwrap();
            let n = allocations(|| {
                for k in 0..200 {
                    c.step(k as f64 * 0.01, &q, &qd).unwrap();
                }
            });
            assert_eq!(n, 0, "{mode:?}, objective {with_obj}: {n} allocations");
        }
    }
}

/// The step with limits enforced (box, SNS with saturation and both scalings) allocates
/// nothing either; derated limits make every branch of the SNS run.
#[test]
fn limited_step_allocates_nothing() {
    let robot = Robot::lwa4();
    let traj = Arc::new(ReferenceTrajectory::from_robot(&robot, &LWA4_Q0).unwrap());
    let mut limits = lwa4_ctrl::EnforcedLimits::of(&robot);
    // Derated efforts too (B4): joint 2 just above its gravity load, so torque rows saturate.
    for (l, e) in limits.limits.iter_mut().zip([20.0, 16.0, 6.0, 8.0, 2.0, 1.0, 0.5]) {
        l.velocity = 0.3;
        l.acceleration = 2.0;
        l.effort = e;
    }
    let (mut saturated, mut scaled_task, mut scaled_subtask, mut torques) = (0, 0, 0, 0);
    for (name, obj) in objectives() {
        for pol in [PinvPolicy::Exact, PinvPolicy::damped()] {
            let cfg = ControllerConfig { pinv: pol, model: BiasModel::Full, ..ControllerConfig::thesis(7) };
            let mut c = Controller::new(&robot, traj.clone(), obj.clone(), cfg).unwrap();
            c.set_limits(Some(limits.clone())).unwrap();
            let mut q = LWA4_Q0;
            let mut qd = [0.0; 7];
            let mut reports = Vec::with_capacity(200);
            let n = allocations(|| {
                for k in 0..200 {
                    let t = k as f64 * 0.1;
                    let out = c.step(t, &q, &qd).unwrap();
                    reports.push(out.limits);
                    for i in 0..7 {
                        qd[i] = 0.35 * ((k + i) as f64 * 0.37).sin();
                        q[i] += 0.01 * qd[i];
                    }
                }
            });
            assert_eq!(n, 0, "{name} / {pol:?}: {n} allocations in 200 limited steps");
            saturated += reports.iter().filter(|r| r.saturated > 0).count();
            scaled_task += reports.iter().filter(|r| r.task_scale < 1.0).count();
            scaled_subtask += reports.iter().filter(|r| r.subtask_scale < 1.0 && r.task_scale == 1.0).count();
            torques += reports.iter().filter(|r| r.saturated_torques > 0).count();
        }
    }
    assert!(torques > 0, "no torque row saturated");
    // Every constrained step runs the subtask stage first (S1), so a task-scaled step has run
    // both stages.
    assert!(saturated > 0 && scaled_task > 0 && scaled_task < 4000, "{saturated} {scaled_task} {scaled_subtask}");
}

/// A strict stack with limits enforced (multi-task SNS over the box and the torque rows,
/// saturations of joints and torques, level and subtask scaling) allocates nothing; derated
/// limits make every branch run.
#[test]
fn limited_stack_step_allocates_nothing() {
    use lwa4_ctrl::{
        FrameTarget, Level, OrientationReference, OrientationTask, PositionTask, StackConfig, Task, TaskController,
        Trajectory,
    };
    use lwa4_kin::math::Iso3;
    let robot = Robot::lwa4();
    let traj: Arc<dyn Trajectory> = Arc::new(ReferenceTrajectory::from_robot(&robot, &LWA4_Q0).unwrap());
    let g = Vec3::repeat(100.0);
    let keys = OrientationReference::keyframes(
        &[0.0, 5.0],
        &[nalgebra::UnitQuaternion::identity(), nalgebra::UnitQuaternion::from_scaled_axis(Vec3::new(0.0, 0.6, 0.0))],
    )
    .unwrap();
    let mut limits = lwa4_ctrl::EnforcedLimits::of(&robot);
    for (l, e) in limits.limits.iter_mut().zip([20.0, 15.0, 6.0, 8.0, 2.0, 1.0, 0.5]) {
        l.velocity = 0.5;
        l.acceleration = 5.0;
        l.effort = e;
    }
    let (mut saturated, mut scaled, mut torques, mut scaled_subtask, mut infeasible) = (0, 0, 0, 0, 0);
    for with_obj in [false, true] {
        let levels = vec![
            Level::new(vec![Task::Position(PositionTask::new(FrameTarget::Tool, [true; 3], traj.clone(), g, g))]),
            Level::new(vec![Task::Position(PositionTask::new(
                FrameTarget::Link { link: 4, offset: Iso3::identity() },
                [false, false, true],
                traj.clone(),
                g,
                g,
            ))]),
            Level::new(vec![Task::Orientation(OrientationTask::new(FrameTarget::Tool, keys.clone(), 100.0, g))]),
        ];
        let obj: Option<Box<dyn Objective>> =
            if with_obj { Some(Box::new(Singularity::new(50.0).unwrap())) } else { None };
        let cfg = StackConfig { model: BiasModel::Full, ..StackConfig::thesis(7) };
        let mut c = TaskController::new(&robot, levels, obj, cfg).unwrap();
        c.set_limits(Some(limits.clone())).unwrap();
        let mut q = LWA4_Q0;
        let mut qd = [0.0; 7];
        let mut reports = Vec::with_capacity(200);
        let mut level_scales = Vec::with_capacity(600);
        c.step(0.0, &q, &qd).unwrap();
        let n = allocations(|| {
            for k in 0..200 {
                let t = k as f64 * 0.1;
                let out = c.step(t, &q, &qd).unwrap();
                reports.push(out.limits);
                level_scales.push(out.levels[0].scale);
                level_scales.push(out.levels[1].scale);
                level_scales.push(out.levels[2].scale);
                for i in 0..7 {
                    qd[i] = 0.35 * ((k + i) as f64 * 0.37).sin();
                    q[i] += 0.01 * qd[i];
                }
            }
        });
        assert_eq!(n, 0, "objective {with_obj}: {n} allocations in 200 limited stack steps");
        saturated += reports.iter().filter(|r| r.saturated > 0).count();
        torques += reports.iter().filter(|r| r.saturated_torques > 0).count();
        scaled_subtask += reports.iter().filter(|r| r.subtask_scale < 1.0).count();
        scaled += level_scales.iter().filter(|s| **s < 1.0).count();
        infeasible += reports.iter().filter(|r| !r.feasible).count();
    }
    assert!(
        saturated > 0 && torques > 0 && scaled > 0 && scaled_subtask > 0 && infeasible < 400,
        "{saturated} {torques} {scaled} {scaled_subtask} {infeasible}"
    );
}
