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
//! Measured again (h11s, 2026-12-25 13:46 UTC, criterion median, `LWA4_BENCH_CLOCK=thread`,
//! main 4ccb1d6 and this change alternately in the same minutes, base/new/base/new, the
//! 2-core machine heavily loaded: load average 12.4–12.7):
//!
//! | case | main 4ccb1d6, µs | this change, µs | target |
//! |---|---|---|---|
//! | today_thesis_3d_singularity | 1.46, 1.39 | 1.24, 1.73 | no slower (code unchanged) |
//! | stack_thesis_3d_singularity | 2.50, 3.19 | 2.27, 2.17 | — |
//! | stack_pose6_elbow_singularity | 6.07, 7.76 | 5.24, 5.48 | ≤ 3: **not met** |
//!
//! Instruction counts (callgrind, robust to the load), pose6 + elbow + singularity: 66.4 k
//! per step on main, 61.0 k with this change. Of these, the level eigenvalues
//! (`sym_eigenvalues`, 6×6) take 14.2 k (the Jacobi eigen-decompositions 23.9 k before), the
//! QR path 8.9 k, the Gram matrices 4.1 k, the subtask's Cholesky 2.5 k, the objective
//! 11.8 k, CRBA 8.8 k, FK 7.2 k, gravity 2.4 k, the step's own code (task rows, the `n×n`
//! projector updates, the subtask products) 14.7 k.
//!
//! Full-rank levels now take the Householder QR of `J̃ᵀ` and their singular values come from
//! the eigenvalues of `J̃ J̃ᵀ` alone (symmetric QR algorithm); only rank-deficient, damped or
//! truncated levels still pay for the eigen-decomposition with vectors (stack.rs, *Numerics*).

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
