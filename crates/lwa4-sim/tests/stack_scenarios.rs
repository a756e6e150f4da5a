//! Task stacks in scenarios: the file format (`controller.tasks`, strictly checked), the
//! closed-loop run with per-level diagnostics in the series and the metrics, and that a
//! one-task scenario is untouched by it.

use lwa4_ctrl::task::{LevelSpec, TaskSpec};
use lwa4_sim::{Overrides, STACK_SCENARIOS, Scenario, SimError};

fn short(mut s: Scenario, duration: f64) -> Scenario {
    s.sim.duration = duration;
    s
}

#[test]
fn every_stack_scenario_round_trips_through_json_and_toml() {
    for name in STACK_SCENARIOS {
        let s = Scenario::builtin(name).unwrap();
        s.validate().unwrap();
        assert!(s.controller.tasks.is_some(), "{name}");
        let j = s.to_json().unwrap();
        assert_eq!(Scenario::from_json(&j).unwrap(), s, "{name} JSON:\n{j}");
        let t = s.to_toml().unwrap();
        assert_eq!(Scenario::from_toml(&t).unwrap(), s, "{name} TOML:\n{t}");
        assert_eq!(Scenario::resolve(name).unwrap(), s);
    }
}

#[test]
fn a_one_task_scenario_writes_no_stack_field() {
    let j = Scenario::builtin("singularity").unwrap().to_json().unwrap();
    assert!(!j.contains("\"tasks\"") && !j.contains("\"mode\""), "{j}");
}

#[test]
fn levels_read_in_short_and_long_form() {
    let text = r#"{ "name": "x", "controller": { "tasks": [
        { "type": "pose" },
        { "tasks": [ { "type": "position", "frame": "link_4", "axes": "z" } ], "pinv": { "type": "damped" }, "weight": 2 },
        { "tasks": [ { "type": "posture" } ] } ],
      "objective": { "type": "singularity" } } }"#;
    let s = Scenario::from_json(text).unwrap();
    let tasks = s.controller.tasks.as_ref().unwrap();
    assert_eq!(tasks.len(), 3);
    assert_eq!(tasks[0].tasks.len(), 1);
    assert!(matches!(tasks[0].tasks[0], TaskSpec::Pose { .. }));
    assert_eq!(tasks[1].weight, 2.0);
    assert_eq!(
        tasks[2],
        LevelSpec::single(TaskSpec::Posture {
            reference: Default::default(),
            kp: lwa4_ctrl::GainValue::Scalar(100.0),
            kv: lwa4_ctrl::GainValue::Scalar(100.0)
        })
    );
    // Written back: the short form where it applies, the long one elsewhere.
    let j = s.to_json().unwrap();
    let v: serde_json::Value = serde_json::from_str(&j).unwrap();
    let t = &v["controller"]["tasks"];
    assert_eq!(t[0]["type"], "pose");
    assert_eq!(t[1]["tasks"][0]["frame"], "link_4");
    assert_eq!(t[2]["type"], "posture");
    assert_eq!(Scenario::from_json(&j).unwrap(), s);
}

#[test]
fn a_stack_is_strictly_checked() {
    let bad = |controller: &str| {
        let text = format!(r#"{{ "name": "x", "controller": {controller} }}"#);
        match Scenario::from_json(&text) {
            Err(e) => e.to_string(),
            Ok(s) => lwa4_sim::run(&short(s, 0.01)).map(|_| ()).unwrap_err().to_string(),
        }
    };
    let e = bad(r#"{ "tasks": [ { "type": "pose", "kpp": 1 } ] }"#);
    assert!(e.contains("unknown field `kpp`"), "{e}");
    let e = bad(r#"{ "tasks": [ { "type": "elbow" } ] }"#);
    assert!(e.contains("unknown variant `elbow`"), "{e}");
    let e = bad(r#"{ "tasks": [ { "tasks": [ { "type": "posture" } ], "bogus": 1 } ] }"#);
    assert!(e.contains("unknown field `bogus`"), "{e}");
    let e = bad(r#"{ "tasks": [ { "frame": "tool" } ] }"#);
    assert!(e.contains("a level is a task"), "{e}");
    let e = bad(r#"{ "tasks": [ { "type": "pose" } ], "gains": { "kp": 50 } }"#);
    assert!(e.contains("controller.gains.kp") && e.contains("every task has its own"), "{e}");
    let e = bad(r#"{ "tasks": [ { "type": "pose" } ], "trajectory": { "type": "constant" } }"#);
    assert!(e.contains("controller.trajectory"), "{e}");
    let e = bad(r#"{ "tasks": [ { "type": "pose" } ], "pinv": { "type": "damped" } }"#);
    assert!(e.contains("controller.pinv") && e.contains("per level"), "{e}");
    let e = bad(r#"{ "mode": "weighted" }"#);
    assert!(e.contains("controller.mode") && e.contains("controller.tasks"), "{e}");
    let e = bad(r#"{ "tasks": [ { "type": "position", "frame": "no_such_link" } ] }"#);
    assert!(e.contains("no_such_link"), "{e}");
    let e = bad(r#"{ "tasks": [ { "type": "position", "axes": "zx" } ] }"#);
    assert!(e.contains("axes"), "{e}");
    let e = bad(r#"{ "tasks": [] }"#);
    assert!(e.contains("at least one level"), "{e}");
    // Enforced limits under a weighted stack are refused (no priorities to keep), never
    // silently ignored; a strict stack enforces them (lwa4_ctrl::limits::stack_sns).
    let e = bad(r#"{ "tasks": [ { "type": "pose" } ], "mode": "weighted", "limits": { "mode": "enforce" } }"#);
    assert!(e.contains("controller.limits") && e.contains("strict stack only"), "{e}");
    // Bad stacks are typed errors of the run, never a panic.
    let s =
        Scenario::from_json(r#"{ "name": "x", "controller": { "tasks": [ { "type": "posture", "kp": [1, 2] } ] } }"#)
            .unwrap();
    assert!(matches!(lwa4_sim::run(&s), Err(SimError::Ctrl(_))), "{:?}", lwa4_sim::run(&s).err());
}

#[test]
fn a_pose_run_reports_every_level_in_the_series_and_the_metrics() {
    let s = short(Scenario::builtin("pose").unwrap(), 2.0);
    let r = lwa4_sim::run(&s).unwrap();
    let n = r.series.len();
    assert_eq!(n, 201);
    assert_eq!(r.series.levels.len(), 1);
    let l = &r.series.levels[0];
    assert_eq!(l.label, "1: pose tool");
    assert_eq!((l.e.width, l.e.len(), l.rank.len(), l.sigma_min.len(), l.residual.len()), (6, n, n, n, n));
    assert_eq!(l.parts.len(), 2);
    assert_eq!((l.parts[0].unit.as_str(), l.parts[1].unit.as_str()), ("m", "rad"));
    // 6-D on 7 joints: full rank, met (the residual is round-off); the errors are those of
    // the thesis's gravity-only N_c (its 3-D task stays within 0.5 mm).
    assert!(l.rank.iter().all(|&r| r == 6.0));
    assert!(l.residual.iter().all(|&x| x < 1e-8), "{:?}", l.residual.iter().fold(0.0f64, |a, &b| a.max(b)));
    let m = &r.metrics.levels[0];
    assert_eq!((m.rank_min, m.rank_max, m.dim), (6, 6, 6));
    assert!(m.parts[0].max_error < 0.5e-3, "position {}", m.parts[0].max_error);
    assert!(m.parts[1].max_error < 5e-3, "orientation {}", m.parts[1].max_error);
    eprintln!("pose 2 s: position {:.3e} m, orientation {:.3e} rad", m.parts[0].max_error, m.parts[1].max_error);
    assert!(m.sigma_min_min > 0.0);
    // The tool-point tracking error of the series is the pose task's position error.
    for i in 0..n {
        for k in 0..3 {
            assert!((r.series.e.row(i)[k] - l.e.row(i)[k]).abs() < 1e-12);
        }
    }
    // One frame triad pair: the tool's reference and actual pose, held orientation.
    assert_eq!(r.series.task_frames.len(), 1);
    let f = &r.series.task_frames[0];
    assert_eq!((f.reference.len(), f.actual.len()), (n, n));
    let (r0, r_end) = (f.reference.row(0), f.reference.row(n - 1));
    assert!((3..7).all(|k| (r0[k] - r_end[k]).abs() < 1e-12), "orientation reference held: {r0:?} {r_end:?}");
    assert!(r.metrics.table().contains("level 1: pose tool"));
    let j = serde_json::to_string(&r.metrics).unwrap();
    assert!(j.contains("\"levels\""));
}

#[test]
fn a_one_task_run_has_no_level_diagnostics() {
    let r = lwa4_sim::run(&short(Scenario::builtin("singularity").unwrap(), 0.1)).unwrap();
    assert!(r.series.levels.is_empty() && r.series.task_frames.is_empty() && r.metrics.levels.is_empty());
    assert!(!serde_json::to_string(&r.metrics).unwrap().contains("\"levels\""));
}

/// A stack of one 3-D tool-position level with the thesis's objective is the thesis's
/// controller (docs/design.md §12): the two closed loops agree in τ and q over 2 s.
#[test]
fn a_one_level_tool_stack_runs_as_the_thesis_controller() {
    let thesis = short(Scenario::builtin("singularity").unwrap(), 2.0);
    let mut stack = thesis.clone();
    stack.controller.tasks =
        Some(vec![LevelSpec::single(serde_json::from_str::<TaskSpec>(r#"{ "type": "position" }"#).unwrap())]);
    let (a, b) = (lwa4_sim::run(&thesis).unwrap(), lwa4_sim::run(&stack).unwrap());
    let max_diff = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(
        max_diff(&a.series.tau.data, &b.series.tau.data) < 1e-9,
        "{}",
        max_diff(&a.series.tau.data, &b.series.tau.data)
    );
    assert!(max_diff(&a.series.q.data, &b.series.q.data) < 1e-12);
    assert!(max_diff(&a.series.e.data, &b.series.e.data) < 1e-12);
    assert!((a.metrics.manipulability_min - b.metrics.manipulability_min).abs() < 1e-12);
    assert!(max_diff(&a.series.objective, &b.series.objective) < 1e-12);
}

#[test]
fn overrides_apply_to_a_stack_scenario() {
    let mut s = Scenario::builtin("pose").unwrap();
    let o = Overrides { dt: Some(0.01), duration: Some(0.5), ..Overrides::default() };
    o.apply(&mut s).unwrap();
    assert_eq!((s.sim.dt, s.sim.record_interval), (0.01, 0.01));
    let r = lwa4_sim::run(&s).unwrap();
    assert_eq!(r.series.len(), 51);
    assert_eq!(r.metrics.steps, 50);
    assert_eq!(r.series.levels[0].e.len(), 51);
}

#[test]
fn a_stack_runs_under_a_zero_order_hold_and_bs23() {
    let mut s = short(Scenario::builtin("priorities").unwrap(), 0.2);
    s.sim.control = lwa4_sim::ControlMode::Zoh { period: 0.002 };
    let r = lwa4_sim::run(&s).unwrap();
    assert_eq!(r.series.levels.len(), 2);
    let mut s = short(Scenario::builtin("priorities").unwrap(), 0.2);
    s.sim.integrator = lwa4_sim::IntegratorKind::Bs23;
    let r = lwa4_sim::run(&s).unwrap();
    assert_eq!(r.metrics.levels.len(), 2);
    assert_eq!(r.series.levels[1].e.width, 1);
}
