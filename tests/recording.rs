//! What the simulator records agrees with independent computations from the recorded `q`:
//! `lwa4-kin`'s forward kinematics and measures, the controller's trajectory, and a
//! point–segment distance written out here (not parry's).

use lwa4::ctrl::ControllerSpec;
use lwa4::kin::{LWA4_Q0, Robot, Workspace, compatibility, link_poses, manipulability, tool_position};
use lwa4::sim::{ControlMode, IntegratorKind, Scenario, run};
use nalgebra::{UnitQuaternion, Vector3};

fn short(name: &str, seconds: f64) -> Scenario {
    let mut s = Scenario::builtin(name).unwrap();
    s.sim.duration = seconds;
    s
}

/// Distance from `p` to the segment `a`–`b`, clamped to the segment.
fn point_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let d = b - a;
    let s = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
    (p - (a + d * s)).norm()
}

#[test]
fn recorded_signals_match_forward_kinematics() {
    let r = run(&short("obstacle_two", 3.0)).unwrap();
    let s = &r.series;
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    let traj = ControllerSpec::default().trajectory.build(&robot, &LWA4_Q0).unwrap();
    let centres = [Vector3::new(0.15, 0.15, 0.55), Vector3::new(-0.05, -0.15, 0.65)];
    for i in (0..s.len()).step_by(37) {
        let q = s.q.row(i);
        let x = tool_position(&robot, &mut ws, q).unwrap();
        let xr = Vector3::from_column_slice(s.x.row(i));
        assert!((x - xr).norm() < 1e-12, "x at sample {i}");
        let xd = traj.sample(s.t[i]).x;
        assert!((Vector3::from_column_slice(s.x_d.row(i)) - xd).norm() < 1e-15);
        assert!((Vector3::from_column_slice(s.e.row(i)) - (xd - x)).norm() < 1e-12);
        assert!((manipulability(&robot, &mut ws, q).unwrap() - s.manipulability[i]).abs() < 1e-12);
        assert!((compatibility(&robot, &mut ws, q, &Vector3::x()).unwrap() - s.impact_index[i]).abs() < 1e-12);
        // Frames: origin and rotation of every link frame (quaternion sign is free).
        let poses = link_poses(&robot, &mut ws, q).unwrap().to_vec();
        let f = s.frames.row(i);
        for (k, pose) in poses.iter().enumerate() {
            let p = Vector3::new(f[7 * k], f[7 * k + 1], f[7 * k + 2]);
            assert!((p - pose.translation.vector).norm() < 1e-12, "frame {k} origin");
            let rq = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                f[7 * k + 6],
                f[7 * k + 3],
                f[7 * k + 4],
                f[7 * k + 5],
            ));
            assert!(rq.angle_to(&pose.rotation) < 1e-9, "frame {k} rotation");
        }
        // Clearance of every (segment, obstacle) pair: point obstacles, line links (radii 0).
        let o = |k: usize| poses[k].translation.vector;
        let segments = [(o(0), o(1)), (o(2), o(3)), (o(4), o(5)), (o(6), x)];
        assert_eq!(s.clearance.width, 8);
        for (si, (a, b)) in segments.iter().enumerate() {
            for (oi, c) in centres.iter().enumerate() {
                let d = point_segment(c, a, b);
                let rec = s.clearance.row(i)[si * 2 + oi];
                assert!((d - rec).abs() < 1e-9, "sample {i}, segment {si}, obstacle {oi}: {d} vs {rec}");
            }
        }
        assert_eq!(s.obstacles.row(i), &[0.15, 0.15, 0.55, -0.05, -0.15, 0.65]);
    }
    assert_eq!(s.clearance_labels[0], "O0-O1/obstacle1");
    // The wrist segment starts at O7 (= O6 for the LWA4: lwa4-ctrl keeps the later frame).
    assert_eq!(s.clearance_labels[7], "O7-tool/obstacle2");
}

/// Metrics are taken at every step, not only at the recorded samples: the full-rate
/// extrema bound the recorded ones.
#[test]
fn metrics_cover_every_step() {
    let r = run(&short("impact_max", 4.0)).unwrap();
    let s = &r.series;
    let m = &r.metrics;
    let rec_max_qd = s.qd.row_norms().into_iter().fold(0.0, f64::max);
    let rec_min_w = s.manipulability.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(m.max_joint_speed.overall >= rec_max_qd && m.max_joint_speed.overall < 1.01 * rec_max_qd);
    assert!(m.manipulability_min <= rec_min_w && m.manipulability_min > 0.99 * rec_min_w);
    assert_eq!(m.steps, 4000);
    assert_eq!(s.len(), 401);
}

/// The thesis's 10 ms step and our 1 ms step agree on the experiment's figures, and so do
/// RK4 and the adaptive pair: the results are converged in the step.
#[test]
fn results_are_converged_in_the_step() {
    let base = short("singularity", 6.0);
    let fine = run(&base).unwrap().metrics;
    let mut thesis = base.clone();
    thesis.sim.dt = 0.01;
    let mut rk4 = base.clone();
    rk4.sim.integrator = IntegratorKind::Rk4;
    let mut bs23 = base.clone();
    bs23.sim.integrator = IntegratorKind::Bs23;
    for (label, s) in [("10 ms", thesis), ("rk4", rk4), ("bs23", bs23)] {
        let m = run(&s).unwrap().metrics;
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        assert!(rel(m.max_abs_error_m.norm, fine.max_abs_error_m.norm) < 0.02, "{label}: error");
        assert!(rel(m.max_joint_speed.overall, fine.max_joint_speed.overall) < 1e-3, "{label}: speed");
        assert!(rel(m.manipulability_min, fine.manipulability_min) < 1e-4, "{label}: manipulability");
    }
}

/// A 1 kHz zero-order hold changes the closed loop only slightly from continuous control:
/// over the whole 20-s run the largest tracking error differs by under 5 % (measured 1.4 %).
#[test]
fn zero_order_hold_at_1_khz_is_close_to_continuous_control() {
    let base = short("joint_motion_min", 20.0);
    let cont = run(&base).unwrap().metrics;
    let mut zoh = base.clone();
    zoh.sim.control = ControlMode::Zoh { period: 1e-3 };
    let z = run(&zoh).unwrap().metrics;
    // One control evaluation per step (and one at the final point) instead of one per stage.
    assert_eq!(z.control_evaluations, 20_000 + 1);
    assert_eq!(cont.control_evaluations, 3 * 20_000 + 1);
    assert!((z.max_abs_error_m.norm - cont.max_abs_error_m.norm).abs() < 0.05 * cont.max_abs_error_m.norm);
    assert!((z.max_abs_torque.overall - cont.max_abs_torque.overall).abs() < 1e-2);
}

/// A plant heavier than the controller's model (thesis eq. 5.10: M⁻¹M_c ≠ I, N ≠ N_c)
/// degrades tracking in proportion to the mismatch: the error of a 10 % heavier plant is
/// about twice that of a 5 % heavier one. Friction and a disturbance the controller does not
/// know add to it, and the run still ends with finite values.
#[test]
fn model_mismatch_degrades_tracking_in_proportion() {
    let base = short("joint_motion_min", 6.0);
    let exact = run(&base).unwrap().metrics.max_abs_error_m.norm;
    let heavier = |scale: f64| {
        let mut s = base.clone();
        s.plant.mass_scale = scale;
        run(&s).unwrap().metrics.max_abs_error_m.norm
    };
    let (e5, e10) = (heavier(1.05), heavier(1.10));
    assert!(e5 > 5.0 * exact, "{e5} vs exact {exact}");
    assert!(e10 / e5 > 1.7 && e10 / e5 < 2.3, "5 %: {e5} m, 10 %: {e10} m");
    let mut rough = base.clone();
    rough.plant.mass_scale = 1.10;
    rough.plant.friction =
        Some(lwa4::sim::plant::Friction { viscous: vec![0.2; 7], coulomb: vec![0.1; 7], smoothing: 0.05 });
    rough.plant.disturbance =
        Some(lwa4::sim::plant::Disturbance::Sinusoid { amplitude: vec![0.2; 7], frequency_hz: 1.0, phase: 0.0 });
    let m = run(&rough).unwrap().metrics;
    assert!(m.max_abs_error_m.norm > e10 && m.max_abs_error_m.norm.is_finite());
}

/// Reusing the controller's forward kinematics in the plant (the default) changes no
/// number: the recorded series are bitwise equal with and without it, in both control
/// modes and for an objective that queries the kinematics further (obstacles).
#[test]
fn shared_kinematics_change_nothing() {
    for control in [ControlMode::Continuous, ControlMode::Zoh { period: 2e-3 }] {
        for name in ["impact_min", "obstacle_moving"] {
            let mut on = short(name, 2.0);
            on.sim.control = control;
            let mut off = on.clone();
            off.sim.share_kinematics = false;
            let (a, b) = (run(&on).unwrap(), run(&off).unwrap());
            // Compared through JSON: NaN objectives (obstacle avoidance defines none) are
            // equal there, and every float prints as its shortest round-trip form.
            let json = |s: &lwa4::sim::series::Series| serde_json::to_string(s).unwrap();
            assert!(json(&a.series) == json(&b.series), "{name}, {control:?}");
            assert_eq!(a.metrics.max_abs_error_m, b.metrics.max_abs_error_m);
        }
    }
}

/// The thesis's mode — a 10 ms step (thesis §6.1, "fixed-step sample time of 0.1 kHz") —
/// follows the 1 ms run closely over the whole 20 s where the dynamics are smooth: sample
/// by sample (every 10 ms), the joint positions, the tracking error and the torques agree
/// (the bounds are about three times what was measured, printed with `--nocapture`). The
/// difference is the 10 ms run's discretisation error: halving the step to 5 ms shrinks it
/// by at least RK3's 2³ = 8 — measured 9.6 to 12: at 10 ms the loop's time constant
/// 1/k_v = 10 ms is a single step, where the next-order terms still count.
#[test]
fn the_thesis_10_ms_step_follows_the_1_ms_run() {
    let worst = |x: &lwa4::sim::series::Trace, y: &lwa4::sim::series::Trace| {
        assert_eq!(x.data.len(), y.data.len());
        x.data.iter().zip(&y.data).map(|(u, v)| (u - v).abs()).fold(0.0, f64::max)
    };
    for (name, q_tol, e_tol, tau_tol) in [
        ("joint_motion_min", 5e-7, 1e-7, 1.5e-3),
        ("singularity", 2e-5, 1e-7, 1.5e-2),
        ("impact_max", 1.5e-4, 2e-6, 0.1),
    ] {
        let fine = run(&short(name, 20.0)).unwrap();
        let at = |dt: f64| {
            let mut s = short(name, 20.0);
            s.sim.dt = dt;
            run(&s).unwrap()
        };
        let (coarse, half) = (at(0.01), at(0.005));
        assert_eq!(coarse.metrics.steps, 2000);
        let (a, b, c) = (&fine.series, &coarse.series, &half.series);
        assert!(a.t.iter().zip(&b.t).all(|(u, v)| (u - v).abs() < 1e-9));
        let (dq, de, dtau) = (worst(&a.q, &b.q), worst(&a.e, &b.e), worst(&a.tau, &b.tau));
        let dq_half = worst(&a.q, &c.q);
        eprintln!(
            "{name}: 10 ms vs 1 ms: max |Δq| {dq:.3e} rad, max |Δe| {de:.3e} m, max |Δτ| {dtau:.3e} N·m; \
             5 ms: max |Δq| {dq_half:.3e} rad (ratio {:.2})",
            dq / dq_half
        );
        assert!(dq < q_tol && de < e_tol && dtau < tau_tol, "{name}");
        assert!(dq / dq_half > 6.0 && dq / dq_half < 16.0, "{name}: not third order: {}", dq / dq_half);
    }
}

/// Every experiment runs in the thesis's mode (10 ms, 20 s), and with RK4, the adaptive
/// pair and `N_c = C q̇ + G` (2 s each), to the end with finite values (what `lwa4 run NAME
/// --dt 0.01`, `--integrator rk4|bs23` and `--model full` run).
#[test]
fn every_experiment_runs_in_every_mode() {
    for name in lwa4::sim::BUILTIN {
        let mut thesis = short(name, 20.0);
        thesis.sim.thesis_step();
        let mut rk4 = short(name, 2.0);
        rk4.sim.integrator = IntegratorKind::Rk4;
        let mut bs23 = short(name, 2.0);
        bs23.sim.integrator = IntegratorKind::Bs23;
        let mut full = short(name, 2.0);
        full.controller.model = lwa4::ctrl::BiasModel::Full;
        for (mode, s) in [("10 ms", thesis), ("rk4", rk4), ("bs23", bs23), ("model full", full)] {
            let r = run(&s).unwrap_or_else(|e| panic!("{name}, {mode}: {e}"));
            assert_eq!(r.metrics.sim_time_s, s.sim.duration, "{name}, {mode}");
            assert_eq!(*r.series.t.last().unwrap(), s.sim.duration, "{name}, {mode}");
            let m = &r.metrics;
            for v in [m.max_abs_error_m.norm, m.max_joint_speed.overall, m.max_abs_torque.overall, m.manipulability_min]
            {
                assert!(v.is_finite(), "{name}, {mode}");
            }
            assert!(r.series.q.data.iter().chain(&r.series.tau.data).all(|v| v.is_finite()), "{name}, {mode}");
        }
    }
}
