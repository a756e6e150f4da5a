//! Sweeps as data: the grid and the draws, reproducibility from (sweep, index) whatever the
//! worker count and order, errors that name their axis, failure as data, and the resumable
//! directory run.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use lwa4_ctrl::GainValue;
use lwa4_sim::SimError;
use lwa4_sim::sweep::exec::{ExecOptions, run_to_dir};
use lwa4_sim::sweep::{Row, Sweep};
use serde_json::json;

fn sweep(v: serde_json::Value) -> Result<Sweep, SimError> {
    Sweep::from_value(v, None)
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap()
}

fn same(a: &[Row], b: &[Row]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!(x.same_result(y), "{x:?}\n{y:?}");
    }
}

fn monte_carlo() -> serde_json::Value {
    json!({
        "name": "mc",
        "base": "obstacle_one",
        "seed": 42,
        "samples": 3,
        "axes": [
            { "path": "controller.model", "values": ["gravity", "full"] },
            { "path": "controller.objective.spheres.0.motion.position.0", "name": "x_obs",
              "dist": { "type": "uniform", "low": -0.1, "high": 0.1 } },
            { "path": "controller.objective.vm", "dist": { "type": "log_uniform", "low": 5, "high": 50 } },
            { "path": "sim.duration", "values": [0.03] }
        ]
    })
}

#[test]
fn the_grid_is_the_product_of_its_axes_last_fastest() {
    let s = sweep(json!({
        "base": "free_motion",
        "axes": [
            { "path": "controller.gains.kn", "values": [10, 20, 30] },
            { "path": "controller.model", "values": ["gravity", "full"] }
        ]
    }))
    .unwrap();
    assert_eq!((s.len(), s.samples(), s.grid()), (6, 1, &[3, 2][..]));
    assert_eq!(s.inputs(3).unwrap(), vec![json!(20), json!("full")]);
    let sc = s.scenario(3).unwrap();
    assert_eq!(sc.controller.gains.kn, GainValue::Scalar(20.0));
    assert_eq!(sc.controller.model, lwa4_ctrl::BiasModel::Full);
    assert_eq!(sc.name, "free_motion_3");
    assert!(s.inputs(6).unwrap_err().to_string().contains("out of range"));
    assert_eq!(s.columns(), ["controller.gains.kn", "controller.model"]);
}

#[test]
fn a_run_is_a_function_of_the_sweep_and_its_index() {
    let a = sweep(monte_carlo()).unwrap();
    let b = sweep(monte_carlo()).unwrap();
    assert_eq!(a.len(), 6);
    for i in 0..a.len() {
        assert_eq!(a.scenario(i).unwrap(), b.scenario(i).unwrap());
    }
    // Common random numbers: draw s is the same at every grid point ...
    assert_eq!(a.inputs(1).unwrap()[1..3], a.inputs(4).unwrap()[1..3]);
    // ... and different draws differ, within their bounds.
    let x: Vec<f64> = (0..3).map(|i| a.inputs(i).unwrap()[1].as_f64().unwrap()).collect();
    assert!(x[0] != x[1] && x[1] != x[2]);
    assert!(x.iter().all(|x| (-0.1..0.1).contains(x)));
    // Another seed draws other values.
    let mut other = monte_carlo();
    other["seed"] = json!(43);
    assert_ne!(sweep(other).unwrap().inputs(0).unwrap(), a.inputs(0).unwrap());
    // One worker in order, two workers, and reversed order: the same rows bit for bit.
    let serial: Vec<Row> = (0..a.len()).map(|i| a.run_one(i)).collect();
    assert!(serial.iter().all(|r| r.error.is_none()), "{serial:?}");
    let two = pool(2).install(|| a.run_all());
    same(&serial, &two);
    let rev: Vec<usize> = (0..a.len()).rev().collect();
    let mut back = pool(2).install(|| b.run_indices(&rev));
    back.reverse();
    same(&serial, &back);
    // The self-contained JSON form is the same sweep.
    let c = Sweep::from_json(&a.to_json().unwrap(), None).unwrap();
    assert_eq!(c.len(), a.len());
    for i in 0..a.len() {
        assert_eq!(c.scenario(i).unwrap(), a.scenario(i).unwrap());
    }
}

#[test]
fn a_bad_path_or_value_names_its_axis() {
    let base = |axis: serde_json::Value| json!({ "base": "obstacle_one", "axes": [ { "path": "sim.duration", "values": [1] }, axis ] });
    for (axis, expect) in [
        (json!({ "path": "controller.gains.kq", "values": [1] }), "unknown field `kq`"),
        (json!({ "path": "controller.model", "values": ["gravity", "fast"] }), "value 1"),
        (json!({ "path": "controller.model", "values": ["gravity", "fast"] }), "unknown variant `fast`"),
        (json!({ "path": "q0.3", "values": [1] }), "'q0' is not set in the base scenario"),
        (json!({ "path": "controller.objective.spheres.0.motion.position.3", "values": [1] }), "no index 3"),
        (json!({ "path": "sim.dt.x", "values": [1] }), "'sim.dt' is a number"),
        (json!({ "path": "sim.dt", "values": [] }), "at least one value"),
        (json!({ "path": "sim.dt", "values": [1], "dist": { "type": "uniform", "low": 0, "high": 1 } }), "either"),
        (json!({ "path": "sim.dt", "dist": { "type": "normal", "mean": 0, "std": -1 } }), "std"),
        (json!({ "path": "sim.duration", "values": [2] }), "named twice"),
    ] {
        let e = sweep(base(axis.clone())).unwrap_err();
        assert!(matches!(e, SimError::Sweep { .. }), "{e:?}");
        let text = e.to_string();
        assert!(text.contains("axes[1]") && text.contains(expect), "{axis}: {text}");
    }
    for (spec, expect) in [
        (json!({ "base": "free_motion", "axes": [], "bogus": 1 }), "unknown field `bogus`"),
        (
            json!({ "base": "free_motion", "axes": [ { "path": "sim.dt", "values": [1], "bogus": 2 } ] }),
            "unknown field `bogus`",
        ),
        (
            json!({ "base": "free_motion", "axes": [ { "path": "sim.dt", "dist": { "type": "cauchy" } } ], "samples": 2 }),
            "cauchy",
        ),
        (json!({ "base": "free_motion", "axes": [] }), "at least one axis"),
        (json!({ "base": "nope", "axes": [ { "path": "sim.dt", "values": [1] } ] }), "unknown scenario 'nope'"),
        (
            json!({ "base": { "name": "x", "bogus": 1 }, "axes": [ { "path": "sim.dt", "values": [1] } ] }),
            "unknown field `bogus`",
        ),
        (
            json!({ "base": "free_motion", "axes": [ { "path": "sim.dt", "dist": { "type": "uniform", "low": 0, "high": 1 } } ] }),
            "needs `samples`",
        ),
        (
            json!({ "base": "free_motion", "samples": 3, "axes": [ { "path": "sim.dt", "values": [1] } ] }),
            "only a sweep with a random axis",
        ),
        (
            json!({ "base": "free_motion", "plots": ["speed"], "axes": [ { "path": "sim.dt", "values": [1] } ] }),
            "unknown metric 'speed'",
        ),
    ] {
        let e = sweep(spec.clone()).unwrap_err().to_string();
        assert!(e.contains(expect), "{spec}: {e}");
    }
}

#[test]
fn a_failed_run_is_a_row_with_its_error() {
    let s = sweep(json!({
        "base": { "name": "tiny", "sim": { "duration": 0.02 } },
        "axes": [
            { "path": "sim.dt", "values": [0.001, -1] },
            { "path": "robot", "values": [ { "type": "lwa4" }, { "type": "urdf", "path": "/no/such/arm.urdf" } ] }
        ]
    }))
    .unwrap();
    let rows = s.run_all();
    assert!(rows[0].error.is_none() && rows[0].metric("steps") == Some(20.0), "{:?}", rows[0]);
    for r in &rows[1..] {
        assert!(r.error.is_some() && r.metrics.iter().all(|m| m.is_nan()), "{r:?}");
    }
    assert!(rows[1].error.as_deref().unwrap().contains("arm.urdf"), "{:?}", rows[1]);
    assert!(rows[2].error.as_deref().unwrap().contains("sim.dt"), "{:?}", rows[2]);
}

#[test]
fn a_longer_step_raises_the_record_interval_as_everywhere() {
    let s = sweep(json!({ "base": "free_motion", "axes": [ { "path": "sim.dt", "values": [0.02] } ] })).unwrap();
    assert_eq!(s.scenario(0).unwrap().sim.record_interval, 0.02);
    let s = sweep(json!({ "base": "free_motion", "axes": [
        { "path": "sim.dt", "values": [0.02] }, { "path": "sim.record_interval", "values": [0.01] } ] }))
    .unwrap();
    assert_eq!(s.scenario(0).unwrap().sim.record_interval, 0.01);
}

#[test]
fn toml_reads_the_same_sweep() {
    let t = r#"
base = "singularity"
[[axes]]
path = "controller.objective.k"
values = [10.0, 50.0]
[[axes]]
path = "sim.duration"
values = [0.5]
"#;
    let a = Sweep::from_toml(t, None).unwrap();
    let b = sweep(json!({ "base": "singularity", "axes": [
        { "path": "controller.objective.k", "values": [10.0, 50.0] }, { "path": "sim.duration", "values": [0.5] } ] }))
    .unwrap();
    assert_eq!(a, b);
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("lwa4_sweep_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn a_stopped_sweep_resumes_to_the_uninterrupted_table() {
    let s = sweep(monte_carlo()).unwrap();
    let opts = ExecOptions { chunk: 1, resume: false, plots: true };
    let full_dir = tmp("full");
    let full = pool(2).install(|| run_to_dir(&s, &full_dir, &opts, &|_, _| {}, &AtomicBool::new(false))).unwrap();
    assert!(full.complete && full.ran == 6 && full.resumed == 0);
    let table = std::fs::read_to_string(&full.table).unwrap();
    assert_eq!(table.lines().count(), 7);
    // A histogram (random axes) and a line over the one grid axis with two values.
    let names: Vec<String> = full.plots.iter().map(|p| p.file_name().unwrap().to_string_lossy().into()).collect();
    assert_eq!(names, ["max_abs_error_m_norm_over_controller_model.png", "max_abs_error_m_norm_histogram.png"]);
    assert!(full.plots.iter().all(|p| std::fs::metadata(p).unwrap().len() > 5000));
    // The same directory again: refused without --resume; resumed, nothing to do.
    let e = run_to_dir(&s, &full_dir, &opts, &|_, _| {}, &AtomicBool::new(false)).unwrap_err().to_string();
    assert!(e.contains("--resume"), "{e}");

    // Stop after the second run (one worker: the chunks in flight finish, then nothing).
    let dir = tmp("stopped");
    let stop = AtomicBool::new(false);
    let seen = AtomicUsize::new(0);
    let partial = pool(1)
        .install(|| {
            run_to_dir(
                &s,
                &dir,
                &opts,
                &|done, _| {
                    seen.store(done, Ordering::SeqCst);
                    if done >= 2 {
                        stop.store(true, Ordering::SeqCst);
                    }
                },
                &stop,
            )
        })
        .unwrap();
    assert!(!partial.complete && partial.ran == 2 && !dir.join("runs.csv").exists());
    // A leftover temporary file of a killed writer is ignored (and removed).
    std::fs::write(dir.join("chunks/.rows_x.csv.1.tmp"), "index,partial").unwrap();
    let resume = ExecOptions { resume: true, ..opts };
    let done = pool(2).install(|| run_to_dir(&s, &dir, &resume, &|_, _| {}, &AtomicBool::new(false))).unwrap();
    assert!(done.complete && done.resumed == 2 && done.ran == 4);
    same(&full.rows, &done.rows);
    // Another sweep in the same directory is refused.
    let mut other = monte_carlo();
    other["seed"] = json!(1);
    let e = run_to_dir(&sweep(other).unwrap(), &dir, &resume, &|_, _| {}, &AtomicBool::new(false)).unwrap_err();
    assert!(e.to_string().contains("different sweep"), "{e}");
    for d in [full_dir, dir] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn two_grid_axes_draw_a_heat_map() {
    let s = sweep(json!({ "name": "gains", "base": { "name": "g", "sim": { "duration": 0.02 } }, "axes": [
        { "path": "controller.gains.kp", "values": [50, 100] }, { "path": "controller.gains.kv", "values": [50, 100, 150] } ],
        "plots": ["max_abs_error_m.norm", "max_abs_torque.overall"] }))
    .unwrap();
    let dir = tmp("heat");
    let out = run_to_dir(&s, &dir, &ExecOptions::default(), &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let names: Vec<String> = out.plots.iter().map(|p| p.file_name().unwrap().to_string_lossy().into()).collect();
    assert_eq!(
        names,
        [
            "max_abs_error_m_norm_over_controller_gains_kp_controller_gains_kv.png",
            "max_abs_torque_overall_over_controller_gains_kp_controller_gains_kv.png"
        ]
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn axes_named_alike_draw_alike_whatever_field_they_set() {
    let axis = |path: &str| {
        json!({ "base": "obstacle_one", "samples": 4, "axes": [
        { "path": path, "name": "u", "dist": { "type": "uniform", "low": 0.5, "high": 1.5 } } ] })
    };
    let a = sweep(axis("plant.mass_scale")).unwrap();
    let b = sweep(axis("controller.objective.spheres.0.motion.position.2")).unwrap();
    for i in 0..4 {
        assert_eq!(a.inputs(i).unwrap(), b.inputs(i).unwrap());
    }
    assert_eq!(b.scenario(2).unwrap().obstacle_scene().unwrap().spheres.len(), 1);
}
