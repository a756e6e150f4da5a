//! The `lwa4` binary (src/bin/lwa4.rs, crate `lwa4-cli`): every subcommand, and bad input
//! gives one line on stderr and exit 2.

use std::path::PathBuf;
use std::process::{Command, Output};

use lwa4::sim::{Metrics, Scenario};

fn lwa4(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lwa4")).args(args).output().expect("the lwa4 binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh directory under cargo's per-target temporary directory.
fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lwa4-cli").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Exit code 2 and exactly one line on stderr, starting with "error:", no panic.
#[track_caller]
fn assert_one_line_error(o: &Output, contains: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err:?}");
    assert!(err.starts_with("error:"), "{err}");
    assert!(err.contains(contains), "expected '{contains}' in: {err}");
    assert!(!err.contains("panicked") && !err.contains("backtrace"), "{err}");
    assert!(o.stdout.is_empty(), "stdout on error: {}", stdout(o));
}

#[test]
fn list_names_every_experiment() {
    let o = lwa4(&["list"]);
    assert!(o.status.success());
    let text = stdout(&o);
    for name in lwa4::sim::BUILTIN {
        assert!(text.lines().any(|l| l.starts_with(name)), "{name} missing from:\n{text}");
    }
    for name in lwa4::sim::impact::IMPACT_BUILTIN {
        assert!(text.lines().any(|l| l.starts_with(name)), "{name} missing from:\n{text}");
    }
    for name in lwa4::sim::STACK_SCENARIOS {
        assert!(text.lines().any(|l| l.starts_with(name)), "{name} missing from:\n{text}");
    }
    let listed = lwa4::sim::BUILTIN.len() + lwa4::sim::impact::IMPACT_BUILTIN.len() + lwa4::sim::STACK_SCENARIOS.len();
    assert_eq!(text.lines().count(), listed, "{text}");
}

#[test]
fn show_prints_the_scenario_as_json_and_toml() {
    let o = lwa4(&["show", "impact_max"]);
    assert!(o.status.success());
    let s = Scenario::from_json(&stdout(&o)).unwrap();
    assert_eq!(s, Scenario::builtin("impact_max").unwrap());
    let o = lwa4(&["show", "obstacle_two", "--toml"]);
    assert!(o.status.success());
    assert_eq!(Scenario::from_toml(&stdout(&o)).unwrap(), Scenario::builtin("obstacle_two").unwrap());
}

#[test]
fn show_applies_the_overrides_as_run_does() {
    let o =
        lwa4(&["show", "free_motion", "--dt", "0.02", "--duration", "3", "--model", "full", "--integrator", "bs23"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = Scenario::from_json(&stdout(&o)).unwrap();
    let mut expected = Scenario::builtin("free_motion").unwrap();
    lwa4::sim::Overrides {
        dt: Some(0.02),
        duration: Some(3.0),
        model: Some(lwa4::ctrl::BiasModel::Full),
        integrator: Some(lwa4::sim::IntegratorKind::Bs23),
        ..Default::default()
    }
    .apply(&mut expected)
    .unwrap();
    assert_eq!(s, expected);
    // The step raised the record interval to one step.
    assert_eq!((s.sim.dt, s.sim.record_interval), (0.02, 0.02));
    assert_one_line_error(&lwa4(&["show", "free_motion", "--dt", "-1"]), "sim.dt");
    assert_one_line_error(&lwa4(&["show", "free_motion", "--model", "magic"]), "[possible values: gravity, full]");
}

#[test]
fn urdf_prints_the_built_in_arm() {
    let o = lwa4(&["urdf"]);
    assert!(o.status.success());
    let xml = stdout(&o);
    let robot = lwa4::kin::Robot::from_urdf_str(&xml, &Default::default()).unwrap();
    assert_eq!(robot.dof(), 7);
    let mut ws = lwa4::kin::Workspace::new(&robot);
    let p = lwa4::kin::tool_position(&robot, &mut ws, &lwa4::kin::LWA4_Q0).unwrap();
    assert!((p - nalgebra::Vector3::new(0.478922, 0.0, 0.793743)).norm() < 1e-6);
}

/// `urdf-info` on the shipped Panda: the chain, the locked fingers with their mass, the
/// collision primitives listed; `--json` is the report; a lock moves a joint into it; bad
/// input is one line and exit 2.
#[test]
fn urdf_info_reports_what_the_loader_made_of_a_file() {
    let panda = concat!(env!("CARGO_MANIFEST_DIR"), "/models/panda/panda_collision.urdf");
    let o = lwa4(&["urdf-info", panda, "--tip", "panda_hand_tcp"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.starts_with("robot panda: chain panda_link0 -> panda_hand_tcp, 7 joints"), "{text}");
    assert!(text.contains("locked: panda_finger_joint1 (prismatic) at 0 on panda_link7"), "{text}");
    assert!(text.contains("clearance geometry (primitives)"), "{text}");
    assert!(text.contains("panda_link1: primitives (panda_link1: cylinder r 0.09 l 0.283"), "{text}");
    let o = lwa4(&["urdf-info", panda, "--tip", "panda_hand_tcp", "--json", "--lock", "panda_joint7=0.5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["joints"].as_array().unwrap().len(), 6);
    let locked: Vec<&str> = v["locked"].as_array().unwrap().iter().map(|l| l["name"].as_str().unwrap()).collect();
    assert!(locked.contains(&"panda_joint7") && locked.contains(&"panda_finger_joint2"), "{locked:?}");
    assert_one_line_error(&lwa4(&["urdf-info", "/no/such.urdf"]), "cannot read /no/such.urdf");
    assert_one_line_error(&lwa4(&["urdf-info", panda]), "choose a tip");
    assert_one_line_error(&lwa4(&["urdf-info", panda, "--tip", "panda_hand", "--lock", "x"]), "NAME=VALUE");
    assert_one_line_error(
        &lwa4(&["urdf-info", panda, "--tip", "panda_hand", "--lock", "nope=1"]),
        "'nope' is not a joint",
    );
}

#[test]
fn run_writes_metrics_scenario_mcap_and_plots() {
    let dir = tmp("run");
    let out = dir.join("jm");
    let o = lwa4(&["run", "joint_motion_min", "--duration", "0.5", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("tracking error") && text.contains("max ‖q̇‖"), "{text}");
    let m: Metrics = serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m.scenario, "joint_motion_min");
    assert!((m.sim_time_s - 0.5).abs() < 1e-12);
    let s = Scenario::load(out.join("scenario.json")).unwrap();
    assert_eq!(s.sim.duration, 0.5);
    assert!(std::fs::metadata(out.join("run.mcap")).unwrap().len() > 1000);
    assert!(out.join("tracking_error.png").exists() && out.join("snapshots.png").exists());
}

#[test]
fn run_json_with_overrides_and_a_scenario_file() {
    let dir = tmp("json");
    // A user's file: `lwa4 show`, edited.
    let mut s = Scenario::builtin("singularity").unwrap();
    s.name = "mine".into();
    s.sim.duration = 0.3;
    let file = dir.join("mine.json");
    std::fs::write(&file, s.to_json().unwrap()).unwrap();
    let out = dir.join("out");
    let o = lwa4(&[
        "run",
        file.to_str().unwrap(),
        "--dt",
        "0.01",
        "--model",
        "full",
        "--integrator",
        "rk4",
        "--out",
        out.to_str().unwrap(),
        "--no-mcap",
        "--no-plots",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: Metrics = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(m.scenario, "mine");
    assert_eq!(m.steps, 30);
    // RK4: four evaluations per step plus the final point.
    assert_eq!(m.evaluations, 4 * 30 + 1);
    assert!(!out.join("run.mcap").exists());
    assert!(!out.join("tracking_error.png").exists());
    let ran = Scenario::load(out.join("scenario.json")).unwrap();
    assert_eq!(ran.sim.dt, 0.01);
    assert_eq!(ran.controller.model, lwa4::ctrl::BiasModel::Full);
    assert_eq!(ran.sim.integrator, lwa4::sim::IntegratorKind::Rk4);
}

/// Enforced limits under a task stack (docs/design.md §13): `--limits enforce` on a stack
/// scenario runs it on the arm's limits (per-level scales in the metrics, no violation),
/// `show` prints the limits of a stack, the `_limited` name is the same scenario, and a
/// weighted stack refuses them with one line.
#[test]
fn a_stack_runs_and_shows_with_its_limits_enforced() {
    let dir = tmp("stack_limits");
    let out = dir.join("pose");
    let o = lwa4(&[
        "run",
        "pose",
        "--limits",
        "enforce",
        "--duration",
        "0.3",
        "--out",
        out.to_str().unwrap(),
        "--no-mcap",
        "--no-plots",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: Metrics = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(m.enforced_limits.is_some(), "no enforced_limits");
    let scale = m.levels[0].scale.as_ref().expect("level 1's scale");
    assert!((0.0..=1.0).contains(&scale.min) && scale.min <= scale.mean, "{scale:?}");
    let lv = &m.limit_violations;
    assert_eq!((lv.position.steps, lv.velocity.steps, lv.effort.steps), (0, 0, 0), "{lv:?}");
    let ran = Scenario::load(out.join("scenario.json")).unwrap();
    assert_eq!(ran.controller.limits.as_ref().map(|l| l.mode), Some(lwa4::ctrl::LimitsMode::Enforce));
    // The table names the levels' scales.
    let o = lwa4(&[
        "run",
        "pose_limited",
        "--duration",
        "0.1",
        "--out",
        dir.join("t").to_str().unwrap(),
        "--no-mcap",
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("scale s_k min"), "{}", stdout(&o));
    // `show`: the stack with its limits; the `_limited` name adds the full model too.
    for args in [&["show", "priorities", "--limits", "enforce"][..], &["show", "priorities_limited"][..]] {
        let o = lwa4(args);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert_eq!(v["controller"]["limits"]["mode"], "enforce", "{args:?}");
        assert!(v["controller"]["tasks"].as_array().is_some_and(|t| t.len() == 2), "{args:?}");
    }
    let limited = Scenario::from_json(&stdout(&lwa4(&["show", "priorities_limited"]))).unwrap();
    assert_eq!(limited, Scenario::builtin("priorities").unwrap().limited());
    // A weighted stack has no priorities for saturation in the null space to keep.
    let mut w = Scenario::builtin("priorities").unwrap();
    w.controller.mode = lwa4::ctrl::PriorityMode::Weighted;
    w.sim.duration = 0.1;
    let file = dir.join("weighted.json");
    std::fs::write(&file, w.to_json().unwrap()).unwrap();
    let o = lwa4(&["run", file.to_str().unwrap(), "--limits", "enforce", "--no-mcap", "--no-plots"]);
    assert_one_line_error(&o, "strict stack only");
}

/// An impact experiment (docs/reproduction.md): `run` writes its metrics, plots and an MCAP
/// per posture (the overrides go to the postures' scenarios), `show` prints it as a file.
#[test]
fn run_an_impact_experiment() {
    let dir = tmp("impact");
    let out = dir.join("strike");
    let o = lwa4(&["run", "impact_strike", "--duration", "0.5", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("effective mass predicts"), "{}", stdout(&o));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["test"], "strike");
    assert!(m["by_posture"]["impact_min"]["strike"]["impulse_ns"].as_f64().unwrap() > 0.0);
    for f in ["experiment.json", "force.png", "force_impact_max.png", "impact_max.mcap", "free_motion.mcap"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let o = lwa4(&["show", "impact_push"]);
    assert!(o.status.success());
    let shown = lwa4::sim::impact::ImpactSpec::from_json(&stdout(&o)).unwrap();
    assert_eq!(shown, lwa4::sim::impact::ImpactSpec::builtin("impact_push").unwrap());
    // The file runs as the built-in did, and a bad one is one line.
    let file = dir.join("push.json");
    std::fs::write(&file, stdout(&o).replace("\"push\"", "\"hammer\"")).unwrap();
    assert_one_line_error(&lwa4(&["run", file.to_str().unwrap()]), "hammer");
    // `show` does not silently drop overrides it cannot apply to the experiment's file.
    assert_one_line_error(&lwa4(&["show", "impact_push", "--dt", "0.002"]), "impact experiment");
}

/// `--plant rapier` (docs/plants.md): the same outputs as any run, from the rapier plant.
#[test]
fn run_with_the_rapier_plant_writes_its_outputs() {
    let dir = tmp("rapier");
    let out = dir.join("jm");
    let o =
        lwa4(&["run", "joint_motion_min", "--plant", "rapier", "--duration", "0.3", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = Scenario::load(out.join("scenario.json")).unwrap();
    assert_eq!(s.plant.engine, lwa4::sim::PlantEngine::Rapier);
    let m: Metrics = serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m.steps, 300);
    assert!(m.max_abs_error_m.norm < 1e-3);
    assert!(std::fs::metadata(out.join("run.mcap")).unwrap().len() > 1000);
    assert!(out.join("tracking_error.png").exists());
    let o = lwa4(&["show", "free_motion", "--plant", "bullet"]);
    assert_one_line_error(&o, "[possible values: lwa4, rapier]");
    let o = lwa4(&["run", "free_motion", "--plant", "rapier", "--integrator", "bs23", "--out", out.to_str().unwrap()]);
    assert_one_line_error(&o, "bs23");
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    let dir = tmp("bad");
    assert_one_line_error(&lwa4(&["run", "no_such_experiment"]), "unknown scenario 'no_such_experiment'");
    assert_one_line_error(&lwa4(&["show", "no_such_experiment"]), "unknown scenario");
    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{ \"name\": \"x\", ").unwrap();
    assert_one_line_error(&lwa4(&["run", bad.to_str().unwrap()]), "cannot parse");
    let unknown_field = dir.join("field.json");
    std::fs::write(&unknown_field, r#"{"name": "x", "sim": {"dtt": 0.1}}"#).unwrap();
    assert_one_line_error(&lwa4(&["run", unknown_field.to_str().unwrap()]), "unknown field");
    let bad_toml = dir.join("bad.toml");
    std::fs::write(&bad_toml, "name = \n").unwrap();
    assert_one_line_error(&lwa4(&["run", bad_toml.to_str().unwrap()]), "cannot parse");
    let missing = dir.join("missing.json");
    assert_one_line_error(&lwa4(&["run", missing.to_str().unwrap()]), "cannot access");
    let out = dir.join("o");
    let o = out.to_str().unwrap();
    assert_one_line_error(&lwa4(&["run", "free_motion", "--dt", "-0.001", "--out", o]), "sim.dt");
    assert_one_line_error(&lwa4(&["run", "free_motion", "--dt", "NaN", "--out", o]), "sim.dt");
    assert_one_line_error(&lwa4(&["run", "free_motion", "--dt", "0", "--out", o]), "sim.dt");
    assert_one_line_error(&lwa4(&["run", "free_motion", "--duration", "-5", "--out", o]), "sim.duration");
    assert_one_line_error(&lwa4(&["run", "free_motion", "--dt", "abc"]), "invalid value 'abc'");
    assert_one_line_error(&lwa4(&["run", "free_motion", "--integrator", "euler"]), "invalid value 'euler'");
    assert_one_line_error(&lwa4(&["run", "free_motion", "--integrator", "euler"]), "[possible values: rk3, rk4, bs23]");
    assert_one_line_error(&lwa4(&["frobnicate"]), "unrecognized subcommand");
    assert!(!out.exists(), "nothing is written for a rejected run");
    // A URDF that does not exist, from a scenario file.
    let urdf = dir.join("urdf.json");
    std::fs::write(&urdf, r#"{"name": "u", "robot": {"type": "urdf", "path": "nowhere.urdf"}}"#).unwrap();
    assert_one_line_error(&lwa4(&["run", urdf.to_str().unwrap(), "--out", o]), "nowhere.urdf");
    // The exact pseudo-inverse fails at the straight arm: a typed error, not a panic.
    let sing = dir.join("singular.json");
    std::fs::write(&sing, r#"{"name": "s", "q0": [0, 0, 0, 0, 0, 0, 0], "sim": {"duration": 0.1}}"#).unwrap();
    assert_one_line_error(&lwa4(&["run", sing.to_str().unwrap(), "--out", o]), "singular");
}

#[test]
fn help_and_version_succeed() {
    let o = lwa4(&["--help"]);
    assert!(o.status.success());
    assert!(stdout(&o).contains("reproduce"));
    let o = lwa4(&["--version"]);
    assert!(o.status.success());
}

#[test]
fn reproduce_writes_the_report() {
    let dir = tmp("reproduce");
    let out = dir.join("out");
    let report = dir.join("docs").join("reproduction.md");
    // The thesis's 10 ms step keeps this test fast in the debug profile.
    let o = lwa4(&[
        "reproduce",
        "--out",
        out.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--dt",
        "0.01",
        "--no-mcap",
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(&report).unwrap();
    for name in lwa4::sim::BUILTIN {
        assert!(md.contains(&format!("## `{name}`")), "{name} section missing");
        assert!(out.join(name).join("metrics.json").exists());
    }
    assert!(md.contains("the thesis reports") && md.contains("holds"));
    assert!(out.join("obstacle_moving_free").join("metrics.json").exists());
}

#[test]
fn reproduce_puts_the_embedded_figures_beside_the_report() {
    let dir = tmp("reproduce_figures");
    let out = dir.join("out");
    let report = dir.join("docs").join("reproduction.md");
    // A stale figure of an earlier report is removed.
    let stale = dir.join("docs").join("reproduction").join("free_motion").join("old.png");
    std::fs::create_dir_all(stale.parent().unwrap()).unwrap();
    std::fs::write(&stale, b"old").unwrap();
    let o = lwa4(&[
        "reproduce",
        "--out",
        out.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--dt",
        "0.01",
        "--no-mcap",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stale.exists(), "a stale figure survived");
    let md = std::fs::read_to_string(&report).unwrap();
    let docs = report.parent().unwrap();
    let links: Vec<&str> =
        md.match_indices("](").map(|(i, _)| &md[i + 2..i + 2 + md[i + 2..].find(')').unwrap()]).collect();
    assert!(links.len() >= 20, "{} figures embedded", links.len());
    for link in &links {
        // Relative, inside the report's own figure directory, and present.
        assert!(link.starts_with("reproduction/") && !link.contains(".."), "{link}");
        let p = docs.join(link);
        let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{link}: {e}"));
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{link}");
    }
    for (section, figure) in [
        ("joint_motion_min", "joint_speed_norm.png"),
        ("singularity", "manipulability.png"),
        ("impact_max", "impact_index.png"),
        ("obstacle_moving", "obstacle_moving_clearance.png"),
        ("impact_min", "snapshots.png"),
    ] {
        assert!(links.contains(&format!("reproduction/{section}/{figure}").as_str()), "{section}/{figure}");
    }
    let total: u64 = links.iter().map(|l| std::fs::metadata(docs.join(l)).unwrap().len()).sum();
    assert!(total < 5_000_000, "the report's figures take {total} bytes");
    // The full plots of every run still go to --out.
    assert!(out.join("free_motion").join("joint_positions.png").exists());
}

/// A file with the old disturbance tag `"kind"` still runs and shows, with one `warning:`
/// line on stderr per old spelling; what `show` prints uses the new `"type"`.
#[test]
fn an_old_spelling_is_read_with_one_warning_line() {
    let dir = tmp("deprecated");
    let json = dir.join("old.json");
    std::fs::write(
        &json,
        r#"{ "name": "old", "plant": { "disturbance": { "kind": "constant", "torque": [0, 0, 0, 0, 0, 0, 0] } } }"#,
    )
    .unwrap();
    let toml = dir.join("old.toml");
    std::fs::write(&toml, "name = \"old\"\n[plant.disturbance]\nkind = \"constant\"\ntorque = [0, 0, 0, 0, 0, 0, 0]\n")
        .unwrap();
    for file in [&json, &toml] {
        let o = lwa4(&["show", file.to_str().unwrap()]);
        let err = stderr(&o);
        assert!(o.status.success(), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with("warning: plant.disturbance: the key \"kind\" is deprecated"), "{err}");
        let shown = stdout(&o);
        assert!(shown.contains(r#""type": "constant""#) && !shown.contains("kind"), "{shown}");
        assert!(Scenario::from_json(&shown).unwrap().deprecations().is_empty());
    }
    let out = dir.join("run");
    let o = lwa4(&[
        "run",
        json.to_str().unwrap(),
        "--duration",
        "0.02",
        "--no-mcap",
        "--no-plots",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).starts_with("warning: plant.disturbance"), "{}", stderr(&o));
    let written = std::fs::read_to_string(out.join("scenario.json")).unwrap();
    assert!(written.contains(r#""type": "constant""#) && !written.contains("kind"), "{written}");
}
