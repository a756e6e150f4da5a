//! The thesis's experiments (chapter 6) on the built-in arm, and its claims as assertions.
//!
//! Every built-in scenario (20 s, RK3 at 1 ms, controller at every stage) and the baselines
//! of `lwa4_report` run once, in parallel, and each test checks one statement of
//! thesis §6.3 — against the free-motion run where the thesis compares. The thesis's
//! absolute figures (error bounds read off its plots, from its CAD model's inertias) are
//! compared in `docs/reproduction.md`, not asserted here: several differ, and the report
//! says by how much and why.

use std::sync::OnceLock;

use lwa4::sim::Metrics;
use lwa4_report::{Reproduction, run_all};

fn runs() -> &'static Reproduction {
    static RUNS: OnceLock<Reproduction> = OnceLock::new();
    RUNS.get_or_init(|| run_all(&lwa4::sim::Overrides::default()).expect("every experiment runs"))
}

fn m(name: &str) -> &'static Metrics {
    &runs().get(name).unwrap_or_else(|| panic!("run {name}")).result.metrics
}

#[test]
fn every_experiment_runs_to_the_end_with_finite_values() {
    for e in &runs().runs {
        let name = &e.scenario.name;
        let s = &e.result.series;
        let mm = &e.result.metrics;
        assert!((mm.sim_time_s - 20.0).abs() < 1e-9, "{name} stopped at {}", mm.sim_time_s);
        assert_eq!(mm.steps, 20_000, "{name}");
        assert_eq!(s.len(), 2001, "{name}: one sample per 10 ms");
        assert_eq!(*s.t.last().unwrap(), 20.0);
        for (what, v) in [
            ("q", &s.q.data),
            ("qd", &s.qd.data),
            ("tau", &s.tau.data),
            ("x", &s.x.data),
            ("e", &s.e.data),
            ("e_n", &s.e_n.data),
            ("frames", &s.frames.data),
            ("manipulability", &s.manipulability),
            ("impact_index", &s.impact_index),
            ("clearance", &s.clearance.data),
            ("obstacles", &s.obstacles.data),
        ] {
            assert!(v.iter().all(|x| x.is_finite()), "{name}: non-finite {what}");
        }
        for v in [mm.max_abs_error_m.norm, mm.max_joint_speed.overall, mm.max_abs_torque.overall, mm.subtask_error_max]
        {
            assert!(v.is_finite(), "{name}");
        }
    }
}

/// Thesis §6.3.2, Figs. 6.8 and 6.10: "the main-task is executed with less joint motion than
/// observed in the Free Self-Motion test".
#[test]
fn joint_motion_minimisation_lowers_joint_speed() {
    let (jm, free) = (m("joint_motion_min"), m("free_motion"));
    assert!(
        jm.max_joint_speed.overall < free.max_joint_speed.overall,
        "{} vs {}",
        jm.max_joint_speed.overall,
        free.max_joint_speed.overall
    );
    // Fig. 6.7 (error "less than" free motion) and Fig. 6.9 (torques "less than").
    assert!(jm.max_abs_error_m.norm < free.max_abs_error_m.norm);
    assert!(jm.max_abs_torque.overall < free.max_abs_torque.overall);
}

/// Thesis §6.3.3, Fig. 6.15: free motion's manipulability approaches zero after 12 s, while
/// singularity avoidance keeps it up.
#[test]
fn singularity_avoidance_keeps_manipulability_above_free_motion() {
    let (s, free) = (m("singularity"), m("free_motion"));
    assert!(s.manipulability_min > free.manipulability_min, "{} vs {}", s.manipulability_min, free.manipulability_min);
    assert!(s.manipulability_mean > free.manipulability_mean);
    // Figs. 6.13, 6.14: less joint motion and torque than free motion.
    assert!(s.max_joint_speed.overall < free.max_joint_speed.overall);
    assert!(s.max_abs_torque.overall < free.max_abs_torque.overall);
}

/// Thesis §6.3.4, Figs. 6.20 and 6.26: maximising the impact force lowers uᵀJJᵀu, minimising
/// it raises uᵀJJᵀu, above the maximisation run's.
#[test]
fn impact_objectives_move_the_compatibility_index_the_right_way() {
    let (max, min, free) = (m("impact_max"), m("impact_min"), m("free_motion"));
    assert!(max.impact_index_mean < free.impact_index_mean, "{} vs {}", max.impact_index_mean, free.impact_index_mean);
    assert!(min.impact_index_mean > free.impact_index_mean, "{} vs {}", min.impact_index_mean, free.impact_index_mean);
    assert!(min.impact_index_mean > max.impact_index_mean);
}

/// Thesis §6.3.4.1, Fig. 6.19: impact maximisation's torque is "smaller than the Free
/// Self-Motion simulation result, however, it is larger than the Joint Motion Minimization".
#[test]
fn impact_maximisation_torque_lies_between_free_motion_and_joint_motion_minimisation() {
    let (max, free, jm) = (m("impact_max"), m("free_motion"), m("joint_motion_min"));
    assert!(max.max_abs_torque.overall < free.max_abs_torque.overall);
    assert!(max.max_abs_torque.overall > jm.max_abs_torque.overall);
}

/// Thesis §6.3.4.2, Fig. 6.25: "The torque signal of joint 2 is higher than the others".
#[test]
fn impact_minimisation_loads_joint_2_most() {
    let t = &m("impact_min").max_abs_torque.per_joint;
    let worst = t.iter().copied().enumerate().fold((0, 0.0), |a, (i, v)| if v > a.1 { (i, v) } else { a }).0;
    assert_eq!(worst, 1, "{t:?}");
}

/// Thesis §6.3.5, Fig. 6.34: "no collision happens between the robot body and the
/// obstacles"; and the avoidance keeps the arm further away than free motion does.
#[test]
fn obstacle_runs_keep_positive_clearance_and_beat_free_motion() {
    for name in ["obstacle_one", "obstacle_two", "obstacle_moving"] {
        let c = m(name).min_clearance_m.expect("obstacles");
        let free = m(&format!("{name}_free")).min_clearance_m.expect("obstacles");
        assert!(c > 0.0, "{name}: min clearance {c}");
        assert!(c > free, "{name}: {c} vs free motion {free}");
    }
    // Fig. 6.31: "joint velocities are observed to be relatively larger than all of the
    // previous simulations" (the escape speed never vanishes under eq. 5.41).
    for name in ["obstacle_one", "obstacle_two"] {
        assert!(m(name).max_joint_speed.overall > m("joint_motion_min").max_joint_speed.overall);
    }
}

/// `obstacle_moving` (ours): without avoidance the arm collides with the moving sphere —
/// both free self-motion and the calm joint-motion minimisation — and with it, it does not.
#[test]
fn the_moving_obstacle_would_hit_the_arm_without_avoidance() {
    assert!(m("obstacle_moving_free").min_clearance_m.unwrap() < 0.0);
    assert!(m("obstacle_moving_calm").min_clearance_m.unwrap() < 0.0);
    assert!(m("obstacle_moving").min_clearance_m.unwrap() > 0.0);
}

/// With `N_c = C q̇ + G` (full bias) and an exact model the closed loop is eq. 5.12 exactly,
/// so from a start on the path the tracking error stays at integration round-off — far
/// below the gravity-only run's (the thesis's choice, §6.1).
#[test]
fn full_bias_model_tracks_far_better_than_gravity_only() {
    let (full, grav) = (m("free_motion_full"), m("free_motion"));
    assert!(
        full.max_abs_error_m.norm < 1e-3 * grav.max_abs_error_m.norm,
        "{} vs {}",
        full.max_abs_error_m.norm,
        grav.max_abs_error_m.norm
    );
    assert!(full.max_abs_error_m.norm < 1e-6, "{} m", full.max_abs_error_m.norm);
}

/// The subtask error stays bounded in every subtask run (Figs. 6.11, 6.16, 6.22, 6.28, 6.33).
#[test]
fn subtask_errors_are_bounded() {
    for name in [
        "joint_motion_min",
        "singularity",
        "impact_max",
        "impact_min",
        "obstacle_one",
        "obstacle_two",
        "obstacle_moving",
    ] {
        let e = m(name).subtask_error_max;
        assert!(e.is_finite() && e < 5.0, "{name}: max ‖ė_N‖ {e}");
    }
}

/// The free-motion study behind the report's explanation (`lwa4_report`): scaling
/// every mass of controller and plant together leaves the run as it is (the neglected term
/// enters as M⁻¹ C q̇), and slowing the reference down leaves the divergence where it is on
/// the path — in path time t/λ the joint speed, scaled by λ, passes 1.2 rad/s at the same
/// instant — while the full-bias run never gets there.
#[test]
fn free_motion_divergence_is_invariant_to_mass_scale_and_path_speed() {
    let free = &runs().get("free_motion").unwrap().result.series;
    let first_fast = |s: &lwa4::sim::series::Series, slowdown: f64| {
        let speed = s.qd.row_norms();
        s.t.iter().zip(&speed).find(|(_, v)| **v * slowdown > 1.2).map(|(t, _)| t / slowdown)
    };
    let t_free = first_fast(free, 1.0).expect("free motion passes 1.2 rad/s");
    assert!(first_fast(&runs().get("free_motion_full").unwrap().result.series, 1.0).is_none());
    let study = &runs().study;
    assert_eq!(study.len(), 4);
    for st in study {
        let s = &st.result.series;
        assert_eq!(*s.t.last().unwrap(), 20.0 * st.slowdown, "{}", st.label);
        if st.mass_scale != 1.0 {
            let dq = s.q.data.iter().zip(&free.q.data).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(dq < 1e-8, "{}: {dq} rad", st.label);
        } else {
            let t = first_fast(s, st.slowdown).expect("still passes 1.2/λ rad/s");
            assert!((t - t_free).abs() < 0.05, "{}: path time {t} vs {t_free}", st.label);
            // The task-space error does shrink with the speed.
            assert!(st.result.metrics.max_abs_error_m.norm < 0.7 * m("free_motion").max_abs_error_m.norm);
        }
    }
}
