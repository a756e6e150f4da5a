//! Enforced limits in the closed loop (`lwa4_ctrl::limits`, docs/design.md §13): every
//! thesis experiment re-run on the real LWA4D's limits (`NAME_limited`) keeps the plant's
//! q, q̇ and τ inside them at every integration step, the report's scaling figures are
//! what the controller did, and a run that only measures its limits carries none of it.
//!
//! These are the claims of docs/reproduction.md's "hard limits" section; the numbers are
//! printed with `--nocapture`.

use lwa4_sim::{BUILTIN, RunResult, Scenario};

fn run(name: &str) -> RunResult {
    lwa4_sim::run(&Scenario::builtin(name).unwrap()).unwrap()
}

/// The eight limited thesis runs, two at a time (one per core), in BUILTIN's order.
fn limited_runs() -> Vec<(String, RunResult)> {
    let names: Vec<String> = BUILTIN.iter().map(|n| format!("{n}_limited")).collect();
    let mut out = Vec::new();
    for pair in names.chunks(2) {
        std::thread::scope(|s| {
            let handles: Vec<_> = pair.iter().map(|n| (n.clone(), s.spawn(move || run(n)))).collect();
            for (n, h) in handles {
                out.push((n, h.join().unwrap()));
            }
        });
    }
    out
}

#[test]
fn every_limited_thesis_run_stays_inside_the_limits_and_reports_its_scaling() {
    for (name, r) in limited_runs() {
        let m = &r.metrics;
        eprintln!("{}", m.table());
        let lv = &m.limit_violations;
        // The plant is measured at every step against the very limits enforced: a
        // violation is any excess > 0 (no tolerance at all).
        assert_eq!((lv.position.steps, lv.velocity.steps, lv.effort.steps), (0, 0, 0), "{name}: {lv:?}");
        let e = m.enforced_limits.as_ref().unwrap_or_else(|| panic!("{name}: no enforced_limits metrics"));
        for (what, min, mean) in
            [("task", e.task_scale_min, e.task_scale_mean), ("subtask", e.subtask_scale_min, e.subtask_scale_mean)]
        {
            assert!((0.0..=1.0).contains(&min) && min <= mean && mean <= 1.0, "{name}: {what} {min} {mean}");
        }
        assert!(e.task_scaled_time_s <= e.subtask_scaled_time_s + 1e-9, "{name}: the subtask gives way first");
        assert!(e.at_bound_time_s.iter().all(|t| (0.0..=m.sim_time_s + 1e-9).contains(t)), "{name}");
        // The series holds the scales sample by sample, and they agree with the metrics.
        let s = &r.series;
        assert_eq!((s.task_scale.len(), s.subtask_scale.len()), (s.len(), s.len()), "{name}");
        assert!(s.task_scale.iter().all(|v| *v >= e.task_scale_min), "{name}");
        assert!(r.info.enforced_limits.is_some(), "{name}: the plots draw the limits");
        // A task never scaled is met exactly (J q̈ = a at every step, the path starts on
        // the reference): the tracking error stays at rounding level, as without limits.
        if e.task_scale_min == 1.0 {
            assert!(m.max_abs_error_m.norm < 1e-9, "{name}: {} m with s = 1 throughout", m.max_abs_error_m.norm);
        } else {
            assert!(e.task_scaled_time_s > 0.0, "{name}");
        }
    }
}

#[test]
fn where_the_limits_bind_the_task_is_slowed_and_the_thesis_run_breaks_them() {
    // impact_max: the thesis's run asks for joint speeds the LWA4D does not have; with its
    // limits the task is slowed for a while, and the tool falls behind its path.
    let free = run("impact_max");
    assert!(free.metrics.limit_violations.velocity.steps > 0);
    assert!(free.metrics.enforced_limits.is_none() && free.series.task_scale.is_empty());
    assert!(free.info.enforced_limits.is_none());
    let text = serde_json::to_string(&free.metrics).unwrap();
    assert!(!text.contains("enforced_limits"), "a measured run's metrics.json is unchanged");
    let limited = run("impact_max_limited");
    let e = limited.metrics.enforced_limits.unwrap();
    assert!(e.task_scale_min < 1.0 && e.task_scaled_time_s > 0.1, "{e:?}");
    let (a, b) = (limited.metrics.max_abs_error_m.norm, free.metrics.max_abs_error_m.norm);
    assert!(a > 10.0 * b, "limited {a} m, thesis {b} m");
}

/// A strict stack on a derated arm, by the scenario's override of the limits
/// (`controller.limits.velocity`): `linear_axis_limited` with the carriage allowed 1 cm/s
/// where its level 2 asks 2 cm/s (0.2 m in 10 s). The priorities hold under the limits:
/// level 2 (the carriage) gives way — scaled (measured: s_2 down to 0, < 1 for 0.24 s of
/// the 3, the carriage 12.3 mm behind its reference) and never faster than 1 cm/s — while
/// level 1 (the tool point, on the arm's joints) is kept at full scale, and no step
/// exceeds any limit (tolerance 0).
#[test]
fn a_limited_stack_on_a_derated_arm_lets_the_lower_level_give_way() {
    let mut s = Scenario::builtin("linear_axis_limited").unwrap();
    s.sim.duration = 3.0;
    let mut v: Vec<f64> = s.robot.build().unwrap().limits().iter().map(|l| l.velocity).collect();
    v[0] = 0.01;
    s.controller.limits.as_mut().unwrap().velocity = Some(lwa4_ctrl::spec::GainValue::Vector(v));
    let r = lwa4_sim::run(&s).unwrap();
    let m = &r.metrics;
    eprintln!("{}", m.table());
    let lv = &m.limit_violations;
    assert_eq!((lv.position.steps, lv.velocity.steps, lv.effort.steps), (0, 0, 0), "{lv:?}");
    let (s1, s2) = (m.levels[0].scale.as_ref().unwrap(), m.levels[1].scale.as_ref().unwrap());
    assert_eq!(s1.min, 1.0, "level 1 kept: {s1:?}");
    assert!(s2.min < 0.9 && s2.scaled_time_s > 0.1, "level 2 gives way: {s2:?}");
    assert!(m.levels[1].parts[0].max_error > 5e-3, "the carriage falls behind: {}", m.levels[1].parts[0].max_error);
    assert!(m.levels[0].residual_max < 1e-9, "level 1 met: {}", m.levels[0].residual_max);
    assert!(m.max_joint_speed.per_joint[0] <= 0.01, "carriage {} m/s", m.max_joint_speed.per_joint[0]);
    let e = m.enforced_limits.as_ref().unwrap();
    assert_eq!(e.task_scale_min, 1.0);
    assert!(e.at_bound_time_s[0] > 0.0, "the carriage's q̈ sat at its bound: {:?}", e.at_bound_time_s);
}
