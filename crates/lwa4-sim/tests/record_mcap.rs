//! The MCAP recording of a synthetic run, read back with the `mcap` crate: schemas by name
//! and encoding, one message per sample on `/tf`, `/scene`, `/signals`, monotonic log times
//! equal to the simulation times, transforms that compose back to the recorded world
//! frames, signals that parse as JSON; bad input gives typed errors.
//!
//! Also leaves `target/tmp/lwa4-record/fixture.mcap` (+ `fixture.json`, the expected counts)
//! for the Python test `crates/lwa4-py/tests/test_mcap.py`.

mod record_support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use foxglove::Decode;
use foxglove::messages::{FrameTransforms, SceneUpdate};
use lwa4_sim::SimError;
use lwa4_sim::record::{McapSummary, SegmentEnd, write_mcap};
use lwa4_sim::series::Series;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("lwa4-record");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// One topic read back: (schema name, schema encoding, message encoding, messages).
type Topic = (String, String, String, Vec<mcap::Message<'static>>);

/// Messages per topic, and the file's bytes.
fn read_back(path: &Path) -> (BTreeMap<String, Topic>, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let mut topics: BTreeMap<String, Topic> = BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let schema = message.channel.schema.clone().expect("every channel has a schema");
        let entry = topics.entry(message.channel.topic.clone()).or_insert_with(|| {
            (schema.name.clone(), schema.encoding.clone(), message.channel.message_encoding.clone(), Vec::new())
        });
        entry.3.push(message);
    }
    (topics, bytes)
}

fn rotate(q: &foxglove::messages::Quaternion, v: [f64; 3]) -> [f64; 3] {
    let u = [q.x, q.y, q.z];
    let c =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let c1 = c(u, v);
    let c2 = c(u, c1);
    [0, 1, 2].map(|k| v[k] + 2.0 * (q.w * c1[k] + c2[k]))
}

#[test]
fn synthetic_run_reads_back_with_the_expected_schemas_and_counts() {
    // Deliberate repetition: each recorder test times its own writer on the same synthetic run.
    let (series, info) = record_support::synthetic(2001);
    let path = scratch("synthetic.mcap");
    let start = std::time::Instant::now();
    let summary = write_mcap(&series, &info, &path).unwrap();
    eprintln!("2001 samples: {:?}, {} bytes, {:?}", start.elapsed(), std::fs::metadata(&path).unwrap().len(), summary);
    let (topics, bytes) = read_back(&path);
    let n = series.len();
    let expect = [
        ("/tf", "foxglove.FrameTransforms", "protobuf", "protobuf", n),
        ("/scene", "foxglove.SceneUpdate", "protobuf", "protobuf", n),
        ("/scene/path", "foxglove.SceneUpdate", "protobuf", "protobuf", 1),
        ("/scene/trace", "foxglove.SceneUpdate", "protobuf", "protobuf", summary.trace),
        ("/signals", "lwa4.Signals", "jsonschema", "json", n),
    ];
    assert_eq!(topics.len(), expect.len(), "{:?}", topics.keys().collect::<Vec<_>>());
    for (topic, schema, schema_encoding, encoding, count) in expect {
        let (s, se, e, messages) = &topics[topic];
        assert_eq!((s.as_str(), se.as_str(), e.as_str()), (schema, schema_encoding, encoding), "{topic}");
        assert_eq!(messages.len(), count, "{topic}");
        // Log times: non-decreasing, and for per-sample topics the sample times in ns.
        assert!(messages.windows(2).all(|w| w[0].log_time <= w[1].log_time), "{topic}");
        if count == n {
            for (m, t) in messages.iter().zip(&series.t) {
                assert_eq!(m.log_time, (t * 1e9).round() as u64, "{topic}");
                assert_eq!(m.publish_time, m.log_time);
            }
        }
    }
    assert_eq!(
        summary,
        McapSummary { tf: n, scene: n, path: 1, trace: summary.trace, signals: n },
        "the summary counts what was written"
    );
    assert!((20..=101).contains(&summary.trace), "{}", summary.trace);
    let stats = mcap::Summary::read(&bytes).unwrap().expect("indexed file").stats.unwrap();
    assert_eq!(stats.message_count as usize, 3 * n + 1 + summary.trace);

    // /tf: composing world → base → link1 → … gives back every recorded world frame, and
    // the tool frame lands on the recorded tool point.
    let frames = series.frames.width / 7;
    for (i, m) in topics["/tf"].3.iter().enumerate().step_by(97) {
        let tf = FrameTransforms::decode(&m.data[..]).unwrap();
        assert_eq!(tf.transforms.len(), frames + 1);
        let (mut p, mut q) = ([0.0; 3], foxglove::messages::Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 });
        for (k, t) in tf.transforms.iter().enumerate() {
            let parent = if k == 0 {
                "world".to_string()
            } else if k == 1 {
                "base".into()
            } else {
                format!("link{}", k - 1)
            };
            assert_eq!(t.parent_frame_id, parent);
            let child = if k == frames {
                "tool".to_string()
            } else if k == 0 {
                "base".into()
            } else {
                format!("link{k}")
            };
            assert_eq!(t.child_frame_id, child);
            let stamp = t.timestamp.unwrap();
            assert_eq!(stamp.sec() as u64 * 1_000_000_000 + stamp.nsec() as u64, m.log_time);
            let tr = t.translation.unwrap();
            let r = rotate(&q, [tr.x, tr.y, tr.z]);
            p = [p[0] + r[0], p[1] + r[1], p[2] + r[2]];
            let b = t.rotation.unwrap();
            q = foxglove::messages::Quaternion {
                x: q.w * b.x + q.x * b.w + q.y * b.z - q.z * b.y,
                y: q.w * b.y - q.x * b.z + q.y * b.w + q.z * b.x,
                z: q.w * b.z + q.x * b.y - q.y * b.x + q.z * b.w,
                w: q.w * b.w - q.x * b.x - q.y * b.y - q.z * b.z,
            };
            let expected: &[f64] = if k < frames { &series.frames.row(i)[7 * k..7 * k + 3] } else { series.x.row(i) };
            for a in 0..3 {
                assert!((p[a] - expected[a]).abs() < 1e-12, "sample {i} frame {k}: {p:?} vs {expected:?}");
            }
            if k < frames {
                let e = &series.frames.row(i)[7 * k + 3..7 * k + 7];
                let dot = q.x * e[0] + q.y * e[1] + q.z * e[2] + q.w * e[3];
                assert!((dot.abs() - 1.0).abs() < 1e-12, "sample {i} frame {k} orientation");
            }
        }
    }

    // /scene: the arm and both obstacles each sample, in `world`, stamped with the sample
    // time; the moving obstacle moves; capsules for the segments of positive radius.
    let first = SceneUpdate::decode(&topics["/scene"].3[0].data[..]).unwrap();
    let last = SceneUpdate::decode(&topics["/scene"].3[n - 1].data[..]).unwrap();
    let ids: Vec<&str> = first.entities.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["arm", "obstacle/obstacle1", "obstacle/mover"]);
    for e in first.entities.iter().chain(&last.entities) {
        assert_eq!(e.frame_id, "world");
        assert!(!e.frame_locked);
        assert_eq!(e.lifetime.map(|d| (d.sec(), d.nsec())), Some((0, 0)));
    }
    let capsules = info.segments.iter().filter(|s| s.radius > 0.0).count();
    assert_eq!(first.entities[0].cylinders.len(), capsules);
    assert_eq!(first.entities[0].spheres.len(), 1 + 2 * capsules, "tool marker and capsule caps");
    let stick = &first.entities[0].lines[0].points;
    assert_eq!(stick.len(), frames + 1);
    assert!((stick[frames].x - series.x.row(0)[0]).abs() < 1e-15);
    let cylinder = &first.entities[0].cylinders[1];
    let (a, b) = (&series.frames.row(0)[14..17], &series.frames.row(0)[21..24]);
    let length = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt();
    assert!((cylinder.size.unwrap().z - length).abs() < 1e-12);
    assert_eq!(info.segments[1].from, SegmentEnd::Frame(2));
    let mover = |u: &SceneUpdate| u.entities[2].spheres[0].pose.unwrap().position.unwrap().x;
    assert!((mover(&last) - mover(&first) - 0.02 * 20.0).abs() < 1e-9);
    assert_eq!(first.entities[1].spheres[0].size.unwrap().x, 2.0 * series.obstacle_radii[0]);

    // /scene/path: the desired path and the moving obstacle's path, once.
    let path_scene = SceneUpdate::decode(&topics["/scene/path"].3[0].data[..]).unwrap();
    let ids: Vec<&str> = path_scene.entities.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["desired_path", "obstacle_path/mover"]);
    assert!((600..=1001).contains(&path_scene.entities[0].lines[0].points.len()));
    // /scene/trace: the last trace ends at the last tool point.
    let trace = SceneUpdate::decode(&topics["/scene/trace"].3.last().unwrap().data[..]).unwrap();
    let end = trace.entities[0].lines[0].points.last().unwrap();
    assert!((end.z - series.x.row(n - 1)[2]).abs() < 1e-15);

    // /signals: JSON with every field; e_mm is e in mm.
    let signals: serde_json::Value = serde_json::from_slice(&topics["/signals"].3[1234].data).unwrap();
    for key in [
        "t",
        "q",
        "qd",
        "qd_norm",
        "tau",
        "x",
        "x_d",
        "e",
        "e_mm",
        "e_norm_mm",
        "e_n",
        "e_n_norm",
        "manipulability",
        "impact_index",
        "objective",
        "clearance",
        "clearance_min",
    ] {
        assert!(signals.get(key).is_some(), "{key} missing in {signals}");
    }
    assert_eq!(signals["t"].as_f64().unwrap(), series.t[1234]);
    assert_eq!(signals["q"].as_array().unwrap().len(), 7);
    assert!((signals["e_mm"][1].as_f64().unwrap() - 1e3 * series.e.row(1234)[1]).abs() < 1e-12);
    let schema_text = &topics["/signals"].3[0].channel.schema.as_ref().unwrap().data;
    let schema: serde_json::Value = serde_json::from_slice(schema_text).unwrap();
    assert_eq!(schema["type"], "object");
    // One type name per field (what Foxglove's JSON-schema reader maps to a datatype).
    // A field is a number, an array of numbers, or (a task stack's `levels`) an array of
    // objects whose fields are numbers or arrays of numbers (`/signals.levels[0].rank`).
    fn numeric(key: &str, field: &serde_json::Value) -> bool {
        let ty = field["type"].as_str().unwrap_or_else(|| panic!("{key}: type is not one name"));
        ty == "number" || (ty == "array" && field["items"]["type"] == "number")
    }
    for (key, field) in schema["properties"].as_object().unwrap() {
        if field["type"] == "array" && field["items"]["type"] == "object" {
            for (k, f) in field["items"]["properties"].as_object().unwrap() {
                assert!(numeric(k, f), "{key}.{k}: {f}");
            }
        } else {
            assert!(numeric(key, field), "{key}: {field}");
        }
    }
    assert!(schema["properties"]["clearance"]["description"].as_str().unwrap().contains("O6-tool/mover"));

    // The metadata record names the run.
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.metadata_indexes.len(), 1);
    let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(meta.name, "lwa4");
    assert_eq!(meta.metadata["name"], "synthetic");
    assert_eq!(meta.metadata["samples"], "2001");
}

#[test]
fn fixture_for_the_python_test() {
    let (series, info) = record_support::synthetic(201);
    let path = scratch("fixture.mcap");
    let summary = write_mcap(&series, &info, &path).unwrap();
    let expected = serde_json::json!({
        "samples": series.len(),
        "joints": 7,
        "frames": series.frames.width / 7,
        "counts": {
            "/tf": summary.tf, "/scene": summary.scene, "/scene/path": summary.path,
            "/scene/trace": summary.trace, "/signals": summary.signals,
        },
    });
    std::fs::write(scratch("fixture.json"), expected.to_string()).unwrap();
    assert_eq!(summary.signals, 201);
}

#[test]
fn non_finite_values_stay_out_of_the_scene_and_are_null_in_signals() {
    let (mut series, info) = record_support::synthetic(50);
    let w = series.frames.width;
    series.frames.data[10 * w + 7 * 3] = f64::NAN; // frame 3 at sample 10
    series.x.data[20 * 3] = f64::INFINITY; // tool at sample 20
    series.manipulability[30] = f64::NAN;
    series.obstacles.data[40 * 6] = f64::NAN; // obstacle 1 at sample 40
    let path = scratch("nan.mcap");
    write_mcap(&series, &info, &path).unwrap();
    let (topics, _) = read_back(&path);
    let tf = FrameTransforms::decode(&topics["/tf"].3[10].data[..]).unwrap();
    // link3's transform is missing, and so is link4's (its parent pose is unknown): 9 − 2.
    assert_eq!(tf.transforms.len(), 7);
    assert!(tf.transforms.iter().all(|t| {
        let (p, q) = (t.translation.unwrap(), t.rotation.unwrap());
        [p.x, p.y, p.z, q.x, q.y, q.z, q.w].iter().all(|v| v.is_finite())
    }));
    let scene = SceneUpdate::decode(&topics["/scene"].3[20].data[..]).unwrap();
    assert_eq!(scene.entities[0].lines[0].points.len(), 8, "tool point left out");
    let scene = SceneUpdate::decode(&topics["/scene"].3[40].data[..]).unwrap();
    assert!(scene.entities[1].spheres.is_empty(), "obstacle without a finite centre");
    let signals: serde_json::Value = serde_json::from_slice(&topics["/signals"].3[30].data).unwrap();
    assert!(signals["manipulability"].is_null());
    let signals: serde_json::Value = serde_json::from_slice(&topics["/signals"].3[20].data).unwrap();
    assert!(signals["x"][0].is_null() && signals["e_norm_mm"].is_number());
}

#[test]
fn empty_series_gives_a_valid_recording() {
    let path = scratch("empty.mcap");
    let summary = write_mcap(&Series::default(), &Default::default(), &path).unwrap();
    assert_eq!(summary, McapSummary { path: 1, ..McapSummary::default() });
    let (topics, _) = read_back(&path);
    assert_eq!(topics.len(), 1);
    assert!(topics["/scene/path"].3.len() == 1);
}

#[test]
fn inconsistent_input_is_a_typed_error() {
    let (series, info) = record_support::synthetic(10);
    let path = scratch("bad.mcap");

    let mut s = series.clone();
    s.manipulability.pop();
    assert!(matches!(
        write_mcap(&s, &info, &path),
        Err(SimError::SeriesLength { what: "manipulability", expected: 10, found: 9 })
    ));
    let mut s = series.clone();
    s.t[5] = 0.0;
    assert!(matches!(write_mcap(&s, &info, &path), Err(SimError::SeriesShape(m)) if m.contains("t[5]")));
    let mut s = series.clone();
    s.t[0] = f64::NAN;
    assert!(matches!(write_mcap(&s, &info, &path), Err(SimError::SeriesShape(_))));
    let mut s = series.clone();
    s.obstacle_radii.push(0.1);
    assert!(matches!(write_mcap(&s, &info, &path), Err(SimError::SeriesShape(m)) if m.contains("obstacle")));
    let mut s = series.clone();
    s.obstacle_radii[0] = -0.1;
    assert!(matches!(write_mcap(&s, &info, &path), Err(SimError::SeriesShape(_))));
    let mut s = series.clone();
    s.frames.width = 13;
    assert!(matches!(write_mcap(&s, &info, &path), Err(SimError::SeriesShape(_))));
    let mut s = series.clone();
    s.tau.width = 6;
    s.tau.data.truncate(60);
    assert!(matches!(write_mcap(&s, &info, &path), Err(SimError::SeriesShape(m)) if m.contains("tau")));
    let mut bad = info.clone();
    bad.segments[0].to = SegmentEnd::Frame(8);
    assert!(matches!(write_mcap(&series, &bad, &path), Err(SimError::SeriesShape(m)) if m.contains("frame 8")));
    let mut bad = info.clone();
    bad.segments[0].radius = f64::NAN;
    assert!(matches!(write_mcap(&series, &bad, &path), Err(SimError::SeriesShape(_))));
    let missing = scratch("no-such-dir").join("x").join("run.mcap");
    assert!(matches!(write_mcap(&series, &info, &missing), Err(SimError::Write { .. })));
}

/// URDF collision primitives in `RunInfo::shapes` are drawn as themselves, at their body's
/// recorded frame composed with their own pose: a cube, a cylinder, a sphere, and a
/// capsule as a cylinder with two end spheres.
#[test]
fn collision_primitives_are_drawn_at_their_frames() {
    use lwa4_kin::Primitive;
    use lwa4_sim::record::LinkPrimitive;
    let (series, mut info) = record_support::synthetic(30);
    info.segments.clear();
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let shape = |frame: usize, shape: Primitive| LinkPrimitive {
        label: format!("shape on {frame}"),
        frame,
        position: [0.1, -0.02, 0.05],
        orientation: [s, 0.0, 0.0, s],
        shape,
    };
    info.shapes = vec![
        shape(3, Primitive::Box { size: [0.1, 0.2, 0.3] }),
        shape(5, Primitive::Cylinder { radius: 0.04, length: 0.2 }),
        shape(0, Primitive::Sphere { radius: 0.1 }),
        shape(2, Primitive::Capsule { radius: 0.03, length: 0.15 }),
    ];
    let path = scratch("primitives.mcap");
    write_mcap(&series, &info, &path).unwrap();
    let (topics, _) = read_back(&path);
    let scene = SceneUpdate::decode(&topics["/scene"].3[7].data[..]).unwrap();
    let arm = &scene.entities[0];
    assert_eq!((arm.cubes.len(), arm.cylinders.len(), arm.spheres.len()), (1, 2, 1 + 1 + 2));
    // The box: frame 3's pose at sample 7 applied to the shape's own pose.
    let f = &series.frames.row(7)[21..28];
    let q = foxglove::messages::Quaternion { x: f[3], y: f[4], z: f[5], w: f[6] };
    let r = rotate(&q, [0.1, -0.02, 0.05]);
    let cube = &arm.cubes[0];
    let p = cube.pose.unwrap().position.unwrap();
    for (got, want) in [p.x, p.y, p.z].iter().zip([f[0] + r[0], f[1] + r[1], f[2] + r[2]]) {
        assert!((got - want).abs() < 1e-12);
    }
    let size = cube.size.unwrap();
    assert_eq!([size.x, size.y, size.z], [0.1, 0.2, 0.3]);
    // Its local z (the shape frame is turned a quarter about x) is the frame's −y.
    let o = cube.pose.unwrap().orientation.unwrap();
    let z = rotate(&o, [0.0, 0.0, 1.0]);
    let want = rotate(&q, [0.0, -1.0, 0.0]);
    assert!((0..3).all(|k| (z[k] - want[k]).abs() < 1e-12), "{z:?} vs {want:?}");
    // The capsule's cylinder is its length; its caps 0.15 m apart.
    assert!((arm.cylinders[1].size.unwrap().z - 0.15).abs() < 1e-15);
    let c = |i: usize| arm.spheres[i].pose.unwrap().position.unwrap();
    let (a, b) = (c(2), c(3));
    let gap = ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt();
    assert!((gap - 0.15).abs() < 1e-12, "{gap}");
}
