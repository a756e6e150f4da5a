//! The task stack's step (`TaskController::step`) on the built-in LWA4 against today's
//! thesis step (`Controller::step`), at the mid-trajectory state of `benches/control.rs`.
//!
//! - `today_thesis_3d_singularity`: `Controller`, 3-D tool position + singularity avoidance;
//! - `stack_thesis_3d_singularity`: the same as a one-level stack;
//! - `stack_pose6_elbow_singularity`: a 6-D tool pose (the reference path, the start
//!   orientation held) + an elbow-height level + the singularity objective at the bottom.
//!
//! Run: `cargo bench --bench stack -- --warm-up-time 1 --measurement-time 3`
//! (`LWA4_BENCH_CLOCK=thread` to measure thread CPU time instead of wall time.)
//!
//! Target (issue 11): ≤ 3 µs for the pose + level + objective step; today's thesis step no
//! slower than before (`Controller` is unchanged by the task stack).
//!
//! Measured (criterion median, `LWA4_BENCH_CLOCK=thread`, 2026-12-15, two interleaved runs,
//! the 2-core machine heavily loaded: load average 24):
//!
//! | case | µs | target |
//! |---|---|---|
//! | today_thesis_3d_singularity | 1.10–1.13 | no slower than before (benches/control.rs: 1.27 idle) |
//! | stack_thesis_3d_singularity | 2.09–2.18 | — |
//! | stack_pose6_elbow_singularity | 5.08–5.09 | ≤ 3: **not met** |
//!
//! The stack pays for an eigen-decomposition (cyclic Jacobi) of each level's Gram matrix
//! `J̃ J̃ᵀ` (6×6 for the pose), which gives the rank, σ_min and damping of every level, and
//! for the per-level `n×n` projector updates.

mod common;

use common::mid_trajectory_state;

use std::hint::black_box;
use std::sync::Arc;

use criterion::Criterion;
use criterion::measurement::Measurement;
use lwa4_ctrl::{
    Controller, ControllerConfig, FrameTarget, Level, Objective, OrientationReference, PoseTask, PositionTask,
    ReferenceTrajectory, Singularity, StackConfig, Task, TaskController, Trajectory,
};
use lwa4_kin::frame::{BodyFrame, frame_pose_from_state};
use lwa4_kin::math::{Iso3, Vec3};
use lwa4_kin::{LWA4_Q0, Robot, Workspace};

fn stack<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let robot = Robot::lwa4();
    let traj = Arc::new(ReferenceTrajectory::from_robot(&robot, &LWA4_Q0).unwrap());
    let t = 10.0;
    let (q, qd) = mid_trajectory_state(&robot, &traj, t);
    let sing = || -> Option<Box<dyn Objective>> { Some(Box::new(Singularity::new(50.0).unwrap())) };
    let g = Vec3::repeat(100.0);
    let mut ws = Workspace::new(&robot);
    lwa4_kin::forward_kinematics(&robot, &mut ws, &LWA4_Q0).unwrap();
    let (r0, _) = frame_pose_from_state(&ws, &BodyFrame::tool(&robot));
    let dyn_traj: Arc<dyn Trajectory> = traj.clone();
    let pos = Task::Position(PositionTask::new(FrameTarget::Tool, [true; 3], dyn_traj.clone(), g, g));
    let pose = Task::Pose(PoseTask::new(
        FrameTarget::Tool,
        dyn_traj.clone(),
        OrientationReference::constant(&r0),
        g,
        g,
        100.0,
        g,
    ));
    let elbow_ref: Arc<dyn Trajectory> = Arc::new(lwa4_ctrl::ConstantTarget::new(Vec3::new(0.0, 0.0, 0.6)).unwrap());
    let elbow = Task::Position(PositionTask::new(
        FrameTarget::Link { link: 4, offset: Iso3::identity() },
        [false, false, true],
        elbow_ref,
        g,
        g,
    ));
    let mut today = Controller::new(&robot, traj.clone(), sing(), ControllerConfig::thesis(7)).unwrap();
    let mut one = TaskController::new(&robot, vec![Level::new(vec![pos])], sing(), StackConfig::thesis(7)).unwrap();
    let mut two = TaskController::new(
        &robot,
        vec![Level::new(vec![pose]), Level::new(vec![elbow])],
        sing(),
        StackConfig::thesis(7),
    )
    .unwrap();
    let mut group = c.benchmark_group("stack_step");
    group.bench_function("today_thesis_3d_singularity", |b| {
        b.iter(|| black_box(today.step(black_box(t), black_box(&q), black_box(&qd)).unwrap().tau[0]))
    });
    group.bench_function("stack_thesis_3d_singularity", |b| {
        b.iter(|| black_box(one.step(black_box(t), black_box(&q), black_box(&qd)).unwrap().tau[0]))
    });
    group.bench_function("stack_pose6_elbow_singularity", |b| {
        b.iter(|| black_box(two.step(black_box(t), black_box(&q), black_box(&qd)).unwrap().tau[0]))
    });
    group.finish();
}

fn main() {
    common::run(stack, stack);
}
