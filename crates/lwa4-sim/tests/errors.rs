//! Every bad input of a run is a typed error, never a panic; hard but legal situations
//! (an obstacle already inside a link, a singular start with a damped inverse) run.

use lwa4_ctrl::{MotionSpec, ObjectiveSpec, PinvPolicy, SphereSpec};
use lwa4_kin::math::Vec3;
use lwa4_sim::plant::{Disturbance, Friction};
use lwa4_sim::{ControlMode, Scenario, SimError, Simulation, run};

fn short(name: &str) -> Scenario {
    let mut s = Scenario::builtin(name).unwrap();
    s.sim.duration = 0.2;
    s
}

fn err(s: &Scenario) -> SimError {
    match Simulation::new(s) {
        Ok(mut sim) => loop {
            match sim.step() {
                Ok(true) => {}
                Ok(false) => panic!("expected an error, the run finished"),
                Err(e) => break e,
            }
        },
        Err(e) => e,
    }
}

#[test]
fn wrong_lengths_are_invalid_scenarios() {
    let mut s = short("free_motion");
    s.q0 = Some(vec![0.0; 6]);
    assert!(matches!(err(&s), SimError::InvalidScenario { ref field, .. } if field == "q0"));
    let mut s = short("free_motion");
    s.qd0 = Some(vec![0.0; 8]);
    assert!(matches!(err(&s), SimError::InvalidScenario { ref field, .. } if field == "qd0"));
    let mut s = short("free_motion");
    s.plant.friction = Some(Friction { viscous: vec![0.1; 3], coulomb: vec![], smoothing: 0.05 });
    assert!(matches!(err(&s), SimError::InvalidScenario { .. }));
    let mut s = short("free_motion");
    s.plant.disturbance = Some(Disturbance::Constant { torque: vec![0.0; 2] });
    assert!(matches!(err(&s), SimError::InvalidScenario { .. }));
}

#[test]
fn non_finite_and_out_of_domain_values_are_rejected() {
    let mut s = short("free_motion");
    s.qd0 = Some(vec![f64::NAN; 7]);
    assert!(matches!(err(&s), SimError::InvalidScenario { .. }));
    let mut s = short("free_motion");
    s.plant.mass_scale = 0.0;
    assert!(matches!(err(&s), SimError::InvalidScenario { .. }));
    let mut s = short("free_motion");
    s.sim.control = ControlMode::Zoh { period: 1.5e-3 };
    assert!(matches!(err(&s), SimError::InvalidScenario { .. }));
    let mut s = short("free_motion");
    s.sim.record_interval = 1e-4;
    assert!(matches!(err(&s), SimError::InvalidScenario { .. }));
    let mut s = short("free_motion");
    s.sim.tolerance.rtol = -1.0;
    assert!(matches!(err(&s), SimError::InvalidScenario { .. }));
    // Controller parameters are checked by lwa4-ctrl and arrive typed.
    let mut s = short("singularity");
    s.controller.objective = Some(ObjectiveSpec::Singularity { k: f64::NAN });
    assert!(matches!(err(&s), SimError::Ctrl(_)));
    let mut s = short("impact_max");
    s.controller.objective = Some(ObjectiveSpec::ImpactForce { k: 30.0, u: Vec3::zeros(), maximize: true });
    assert!(matches!(err(&s), SimError::Ctrl(_)));
}

/// The exact pseudo-inverse (eq. 5.7) does not exist at the straight arm: a typed control
/// error at t = 0. The damped policy runs through the same start.
#[test]
fn singular_start_fails_exact_and_runs_damped() {
    let mut s = short("free_motion");
    s.q0 = Some(vec![0.0; 7]);
    match err(&s) {
        SimError::Control { t, source: lwa4_ctrl::CtrlError::Singular { .. } } => assert_eq!(t, 0.0),
        other => panic!("{other}"),
    }
    s.controller.pinv = PinvPolicy::damped();
    let r = run(&s).unwrap();
    assert!(r.series.tau.data.iter().all(|v| v.is_finite()));
}

/// A sphere that already intersects a link at t = 0: negative clearance is recorded, the
/// escape is bounded, every value stays finite.
#[test]
fn obstacle_inside_a_link_runs_with_negative_clearance() {
    let mut s = short("obstacle_one");
    // On the upper arm O2→O3 at q0: halfway between (0, 0, 0.3) and the elbow.
    let inside = Vec3::new(0.07, 0.0, 0.45);
    s.controller.objective = Some(ObjectiveSpec::Obstacles {
        spheres: vec![SphereSpec { radius: 0.03, motion: MotionSpec::Static { position: inside } }],
        vm: 1.0,
        law: lwa4_ctrl::EscapeLaw::Thesis,
        link_radius: 0.02,
    });
    let r = run(&s).unwrap();
    let c = r.metrics.min_clearance_m.unwrap();
    assert!(c < 0.0, "min clearance {c}");
    let at_start = r.series.clearance.row(0).iter().copied().fold(f64::INFINITY, f64::min);
    assert!(at_start < 0.0, "clearance at t = 0: {at_start}");
    for v in [&r.series.q.data, &r.series.tau.data, &r.series.clearance.data] {
        assert!(v.iter().all(|x| x.is_finite()));
    }
}

/// A diverging closed loop is reported as such, with the time: a huge step on a stiff
/// friction model.
#[test]
fn divergence_is_an_error_not_a_nan_run() {
    let mut s = short("joint_motion_min");
    s.sim.dt = 0.02;
    s.sim.record_interval = 0.02;
    s.sim.duration = 2.0;
    s.plant.friction = Some(Friction { viscous: vec![50.0; 7], coulomb: vec![], smoothing: 0.05 });
    match err(&s) {
        SimError::Diverged { t, .. } => assert!(t > 0.0 && t <= 2.0),
        other => panic!("expected divergence, got {other}"),
    }
}

/// One step-count rule (SimSpec::MAX_STEPS = 10⁸) bounds every way of making a run
/// endless: a `bs23` max_step below one ulp of t, a max_step of 10⁻¹¹ s (2·10¹² steps), a
/// zero-order hold of 10⁻¹¹ s; each is rejected before the run, at once.
#[test]
fn runs_that_would_never_end_are_rejected_by_the_step_count_rule() {
    use lwa4_sim::{IntegratorKind, SimSpec};
    let started = std::time::Instant::now();
    let field = |s: &Scenario| match err(s) {
        SimError::InvalidScenario { field, reason } => {
            assert!(reason.contains("10⁸"), "{reason}");
            field
        }
        other => panic!("expected InvalidScenario, got {other}"),
    };
    for max_step in [1e-300, 1e-11] {
        let mut s = Scenario::builtin("free_motion").unwrap();
        s.sim.integrator = IntegratorKind::Bs23;
        s.sim.max_step = Some(max_step);
        assert_eq!(field(&s), "sim.max_step");
    }
    let mut s = Scenario::builtin("free_motion").unwrap();
    s.sim.integrator = IntegratorKind::Bs23;
    s.sim.control = ControlMode::Zoh { period: 1e-11 };
    assert_eq!(field(&s), "sim.control.period");
    let mut s = Scenario::builtin("free_motion").unwrap();
    s.sim.duration = 1e9;
    assert_eq!(field(&s), "sim.dt");
    assert!(started.elapsed().as_secs_f64() < 5.0);
    // At the limit itself the settings are valid (20 s / 2·10⁻⁷ s = 10⁸ steps).
    let mut s = Scenario::builtin("free_motion").unwrap();
    s.sim.integrator = IntegratorKind::Bs23;
    s.sim.max_step = Some(s.sim.duration / SimSpec::MAX_STEPS);
    s.sim.control = ControlMode::Zoh { period: s.sim.duration / SimSpec::MAX_STEPS };
    s.validate().unwrap();
}

/// The recording a run reserves up front is a fallible allocation: a size no machine has
/// is `OutOfMemory`, not an abort (a real memory limit: tests/cli_robust.rs).
#[test]
fn a_recording_too_large_to_allocate_is_an_out_of_memory_error() {
    use lwa4_sim::series::Series;
    for capacity in [usize::MAX / 8, 1 << 50] {
        match Series::try_with_capacity(7, 2, vec!["a".into(); 4], capacity) {
            Err(SimError::OutOfMemory { bytes, .. }) => assert!(bytes >= capacity as u128 * 8),
            other => panic!("expected OutOfMemory, got {:?}", other.map(|s| s.len())),
        }
    }
    let s = Series::try_with_capacity(7, 0, vec![], 100).unwrap();
    assert!(s.t.capacity() >= 100 && s.frames.data.capacity() >= 5600);
}

/// Scenario text nested far deeper than any scenario is a parse error, not a stack
/// overflow: serde_json stops at depth 128, the TOML parser at its own limit.
#[test]
fn deeply_nested_scenario_text_is_a_parse_error() {
    for depth in [200, 100_000] {
        let json = format!(r#"{{"name": "x", "description": {}1{}}}"#, "[".repeat(depth), "]".repeat(depth));
        let e = Scenario::from_json(&json).unwrap_err();
        assert!(matches!(e, SimError::Parse { .. }), "{e}");
        let toml = format!("name = \"x\"\ndescription = {}1{}\n", "[".repeat(depth), "]".repeat(depth));
        let e = Scenario::from_toml(&toml).unwrap_err();
        assert!(matches!(e, SimError::Parse { .. }), "{e}");
        let toml = format!("name = \"x\"\ndescription = {}1{}\n", "{a = ".repeat(depth), "}".repeat(depth));
        let e = Scenario::from_toml(&toml).unwrap_err();
        assert!(matches!(e, SimError::Parse { .. }), "{e}");
    }
}

/// A run must take at least one step (issue 10: `--duration 1e-13` ran no step and wrote
/// 13 null metrics); one step's metrics are all finite.
#[test]
fn a_run_takes_at_least_one_step() {
    let mut s = short("free_motion");
    s.sim.duration = 1e-13;
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("sim.duration") && e.contains("at least one step"), "{e}");
    s.sim.duration = 1e300;
    s.sim.set_dt(1e295);
    assert!(s.validate().unwrap_err().to_string().contains("MAX_TIME"));
    s.sim.set_dt(1e-3);
    s.sim.duration = 1e-3;
    let r = run(&s).unwrap();
    assert_eq!(r.metrics.steps, 1);
    let json = serde_json::to_value(&r.metrics).unwrap();
    for key in ["max_abs_error_m", "rms_error_m", "manipulability_min", "manipulability_mean", "subtask_error_max"] {
        assert!(!json[key].is_null() && !json[key].to_string().contains("null"), "{key}: {}", json[key]);
    }
}
