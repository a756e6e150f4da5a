//! A synthetic run for the output tests: the built-in LWA4 moving along
//! q(t) = q0 + a·sin(ω t) (frames and tool from `lwa4-kin`'s forward kinematics), with made-up
//! but smooth torques, errors and measures, one static and one moving obstacle. It does not
//! depend on the run loop, only on what a `Series` is.

#![allow(dead_code)]

use lwa4_kin::{LWA4_Q0, Robot, Workspace, link_poses, manipulability};
use lwa4_sim::record::{LinkSegment, RunInfo, SegmentEnd};
use lwa4_sim::series::{Series, Trace};

/// `samples` samples at 100 Hz.
pub fn synthetic(samples: usize) -> (Series, RunInfo) {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let n = robot.dof();
    let mut s = Series {
        q: Trace::with_capacity(n, samples),
        qd: Trace::with_capacity(n, samples),
        tau: Trace::with_capacity(n, samples),
        x: Trace::with_capacity(3, samples),
        x_d: Trace::with_capacity(3, samples),
        e: Trace::with_capacity(3, samples),
        e_n: Trace::with_capacity(n, samples),
        clearance: Trace::with_capacity(2, samples),
        clearance_labels: vec!["O4-O5/obstacle1".into(), "O6-tool/mover".into()],
        frames: Trace::with_capacity(7 * (n + 1), samples),
        obstacles: Trace::with_capacity(6, samples),
        obstacle_radii: vec![0.05, 0.0],
        ..Series::default()
    };
    let (mut q, mut qd, mut row) = (vec![0.0; n], vec![0.0; n], Vec::new());
    for i in 0..samples {
        let t = i as f64 * 0.01;
        for k in 0..n {
            let (a, w) = (0.3 / (k + 1) as f64, 0.5 + 0.1 * k as f64);
            q[k] = LWA4_Q0[k] + a * (w * t).sin();
            qd[k] = a * w * (w * t).cos();
        }
        s.t.push(t);
        s.q.push(&q);
        s.qd.push(&qd);
        s.tau.push(&(0..n).map(|k| 10.0 / (k + 1) as f64 * (0.3 * t + k as f64).cos()).collect::<Vec<_>>());
        row.clear();
        for pose in link_poses(&robot, &mut ws, &q).unwrap() {
            let (p, r) = (pose.translation.vector, pose.rotation);
            row.extend_from_slice(&[p.x, p.y, p.z, r.i, r.j, r.k, r.w]);
        }
        s.frames.push(&row);
        let x = ws.tool;
        let e = [2e-4 * (t).sin(), -3e-4 * (2.0 * t).cos(), 1e-4];
        s.x.push(&[x.x, x.y, x.z]);
        s.x_d.push(&[x.x + e[0], x.y + e[1], x.z + e[2]]);
        s.e.push(&e);
        s.e_n.push(&(0..n).map(|k| 0.01 * (t + k as f64).sin() * (-0.2 * t).exp()).collect::<Vec<_>>());
        let m = manipulability(&robot, &mut ws, &q).unwrap();
        s.manipulability.push(m);
        s.impact_index.push(0.05 + 0.01 * (0.5 * t).sin());
        s.objective.push(30.0 * (0.05 + 0.01 * (0.5 * t).sin()));
        s.obstacles.push(&[0.3, -0.1, 0.6, 0.2 + 0.02 * t, 0.2, 0.5]);
        s.clearance.push(&[0.1 + 0.02 * (t).sin(), 0.05 + 0.01 * t]);
    }
    let segments = vec![
        LinkSegment { label: "O0-O1".into(), from: SegmentEnd::Frame(0), to: SegmentEnd::Frame(1), radius: 0.06 },
        LinkSegment { label: "O2-O3".into(), from: SegmentEnd::Frame(2), to: SegmentEnd::Frame(3), radius: 0.06 },
        LinkSegment { label: "O4-O5".into(), from: SegmentEnd::Frame(4), to: SegmentEnd::Frame(5), radius: 0.05 },
        LinkSegment { label: "O6-tool".into(), from: SegmentEnd::Frame(6), to: SegmentEnd::Tool, radius: 0.0 },
    ];
    let info = RunInfo {
        name: "synthetic".into(),
        title: "Synthetic motion".into(),
        joint_names: (1..=n).map(|k| format!("joint{k}")).collect(),
        dt_record: 0.01,
        segments,
        obstacle_names: vec!["obstacle1".into(), "mover".into()],
        objective_label: "k·uᵀJJᵀu".into(),
        objective_unit: "m²".into(),
        impact_direction: Some([1.0, 0.0, 0.0]),
        ..RunInfo::default()
    };
    (s, info)
}
