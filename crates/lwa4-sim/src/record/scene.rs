//! The Foxglove topics of a run and the messages of one sample, shared by the MCAP writer
//! and the live view: both log through a [`foxglove::Context`], the first to an MCAP sink,
//! the second to a websocket server.
//!
//! Frames: `world` is the root; `base` (recorded frame 0) hangs on it, `link{k}` on
//! `link{k-1}` (a chain, so Foxglove's transform tree mirrors the arm), `tool` on the last
//! link. Every scene entity is expressed in `world`, stamped with its sample time, and lives
//! until replaced (same id, no lifetime), so scrubbing and seeking show the right state.

use std::sync::Arc;

use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, Duration, FrameTransform, FrameTransforms, LinePrimitive, Point3, Pose,
    Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector3, line_primitive,
};
use foxglove::{Channel, Context, PartialMetadata, RawChannel, Schema};
use serde::Serialize;

use super::Shape;
use super::geometry::{
    end_point, frame_pose, norm, obstacle_centre, quat_conj, quat_mul, quat_rotate, quat_z_to, row3, stick, sub, tool,
};
use super::info::{LinkPrimitive, RunInfo};
use crate::error::SimError;
use crate::series::Series;
use lwa4_kin::Primitive;

/// Topic of the link-frame transforms.
pub const TOPIC_TF: &str = "/tf";
/// Topic of the per-sample scene (arm, obstacles).
pub const TOPIC_SCENE: &str = "/scene";
/// Topic of the static scene (desired path, obstacle paths), logged once.
pub const TOPIC_PATH: &str = "/scene/path";
/// Topic of the tool trace.
pub const TOPIC_TRACE: &str = "/scene/trace";
/// Topic of the per-sample signals (JSON).
pub const TOPIC_SIGNALS: &str = "/signals";
/// Schema name of the signals topic.
pub const SIGNALS_SCHEMA: &str = "lwa4.Signals";
/// Root frame of the scene.
pub const WORLD: &str = "world";

/// At most this many tool-trace messages per recorded run.
pub(crate) const TRACE_MESSAGES: usize = 100;
/// At most about this many points in one line strip of the static scene.
const MAX_LINE_POINTS: usize = 1000;
/// At most about this many points in one tool-trace message (it is sent up to 100 times).
const MAX_TRACE_POINTS: usize = 500;

/// The channels of one recording, on one context.
pub(crate) struct Topics {
    tf: Channel<FrameTransforms>,
    scene: Channel<SceneUpdate>,
    path: Channel<SceneUpdate>,
    trace: Channel<SceneUpdate>,
    signals: Arc<RawChannel>,
}

impl Topics {
    /// Creates the channels on `ctx` (sinks must be registered first for MCAP, so that no
    /// message is dropped; channels only advertise).
    pub(crate) fn new(ctx: &Arc<Context>, series: &Series, info: &RunInfo, shape: &Shape) -> Result<Topics, String> {
        let schema = Schema::new(SIGNALS_SCHEMA, "jsonschema", signals_schema(series, info, shape).into_bytes());
        let signals = ctx
            .channel_builder(TOPIC_SIGNALS)
            .message_encoding("json")
            .schema(schema)
            .build_raw()
            .map_err(|e| e.to_string())?;
        Ok(Topics {
            tf: ctx.channel_builder(TOPIC_TF).build(),
            scene: ctx.channel_builder(TOPIC_SCENE).build(),
            path: ctx.channel_builder(TOPIC_PATH).build(),
            trace: ctx.channel_builder(TOPIC_TRACE).build(),
            signals,
        })
    }
}

/// Writes the messages of a run sample by sample. The series may grow between calls (the
/// live view) as long as its widths stay those of `shape`.
pub(crate) struct SceneLogger {
    shape: Shape,
    topics: Topics,
    frame_names: Vec<String>,
    /// Samples between two tool-trace messages.
    trace_stride: usize,
    json: Vec<u8>,
    points: Vec<[f64; 3]>,
    /// Messages written per topic: tf, scene, path, trace, signals.
    pub(crate) counts: [usize; 5],
}

impl SceneLogger {
    /// A logger on `topics` for series of `shape`, writing the tool trace every
    /// `trace_stride` samples.
    pub(crate) fn new(shape: Shape, topics: Topics, trace_stride: usize) -> SceneLogger {
        let mut frame_names: Vec<String> =
            (0..shape.frames).map(|k| if k == 0 { "base".to_string() } else { format!("link{k}") }).collect();
        frame_names.push("tool".to_string());
        SceneLogger {
            shape,
            topics,
            frame_names,
            trace_stride: trace_stride.max(1),
            json: Vec::with_capacity(4096),
            points: Vec::with_capacity(shape.frames + 1),
            counts: [0; 5],
        }
    }

    /// Logs the static scene (desired path, obstacle paths) at time `t` (ns).
    pub(crate) fn log_static(&mut self, series: &Series, info: &RunInfo, time_ns: u64) {
        let ts = timestamp(time_ns);
        let mut entities = Vec::new();
        let desired: Vec<[f64; 3]> = if info.desired_path.is_empty() {
            (0..series.x_d.len()).filter_map(|i| row3(&series.x_d, i)).collect()
        } else {
            info.desired_path.iter().copied().filter(|p| p.iter().all(|v| v.is_finite())).collect()
        };
        if desired.len() >= 2 {
            entities.push(line_entity("desired_path", ts, decimate(&desired, MAX_LINE_POINTS), 0.004, DESIRED));
        }
        for j in 0..self.shape.obstacles {
            let centres: Vec<[f64; 3]> = (0..series.len()).filter_map(|i| obstacle_centre(series, i, j)).collect();
            let moves = centres.windows(2).any(|w| norm(sub(w[1], w[0])) > 1e-12);
            if moves {
                let id = format!("obstacle_path/{}", info.obstacle_name(j));
                entities.push(line_entity(&id, ts, decimate(&centres, MAX_LINE_POINTS), 0.002, OBSTACLE_PATH));
            }
        }
        self.topics.path.log_with_time(&SceneUpdate { deletions: vec![], entities }, time_ns);
        self.counts[2] += 1;
    }

    /// Logs sample `i` on `/tf`, `/scene`, `/signals` (and `/scene/trace` every few samples
    /// and at the last one), stamped `time_ns`.
    pub(crate) fn log_sample(
        &mut self,
        series: &Series,
        info: &RunInfo,
        i: usize,
        time_ns: u64,
    ) -> Result<(), SimError> {
        let ts = timestamp(time_ns);
        if self.shape.frames > 0 {
            let tf = self.transforms(series, i, ts);
            self.topics.tf.log_with_time(&tf, time_ns);
            self.counts[0] += 1;
        }
        let scene = self.scene(series, info, i, ts);
        self.topics.scene.log_with_time(&scene, time_ns);
        self.counts[1] += 1;
        if !series.x.is_empty() && (i % self.trace_stride == 0 || i + 1 == series.len()) {
            let trace: Vec<[f64; 3]> = (0..=i).filter_map(|k| tool(series, k)).collect();
            let entities = if trace.len() >= 2 {
                vec![line_entity("tool_trace", ts, decimate(&trace, MAX_TRACE_POINTS), 0.003, TRACE)]
            } else {
                vec![]
            };
            self.topics.trace.log_with_time(&SceneUpdate { deletions: vec![], entities }, time_ns);
            self.counts[3] += 1;
        }
        self.json.clear();
        serde_json::to_writer(&mut self.json, &Signals::at(series, i))
            .map_err(|e| SimError::SeriesShape(format!("signals of sample {i} do not serialise: {e}")))?;
        self.topics.signals.log_with_meta(&self.json, PartialMetadata::with_log_time(time_ns));
        self.counts[4] += 1;
        Ok(())
    }

    /// `/tf` at sample `i`: world → base → link1 → … → tool, each relative to its parent.
    fn transforms(&self, series: &Series, i: usize, ts: Timestamp) -> FrameTransforms {
        let mut transforms = Vec::with_capacity(self.shape.frames + 1);
        let mut parent: Option<([f64; 3], [f64; 4])> = Some(([0.0; 3], [0.0, 0.0, 0.0, 1.0]));
        let mut parent_name = WORLD;
        for k in 0..self.shape.frames {
            let pose = frame_pose(series, i, k);
            if let (Some((pp, pq)), Some((cp, cq))) = (parent, pose) {
                // T_rel = T_parent⁻¹ T_child: p = R_pᵀ (p_c − p_p), q = q_p* q_c.
                let inv = quat_conj(pq);
                transforms.push(transform(ts, parent_name, &self.frame_names[k], quat_rotate(inv, sub(cp, pp)), {
                    quat_mul(inv, cq)
                }));
            }
            parent = pose;
            parent_name = &self.frame_names[k];
        }
        if let (Some((pp, pq)), Some(x)) = (parent, tool(series, i)) {
            if self.shape.frames > 0 {
                let inv = quat_conj(pq);
                transforms.push(transform(ts, parent_name, "tool", quat_rotate(inv, sub(x, pp)), [0.0, 0.0, 0.0, 1.0]));
            }
        }
        FrameTransforms { transforms }
    }

    /// `/scene` at sample `i`: the arm and the obstacles.
    fn scene(&mut self, series: &Series, info: &RunInfo, i: usize, ts: Timestamp) -> SceneUpdate {
        let mut arm = entity("arm", ts);
        stick(series, self.shape.frames, i, &mut self.points);
        if self.points.len() >= 2 {
            arm.lines.push(line(&self.points, 0.008, STICK));
        }
        // The tool point; the joints show as the frames' axes of `/tf`.
        if let Some(x) = tool(series, i) {
            arm.spheres.push(sphere(x, 0.025, TOOL_MARK));
        }
        for segment in &info.segments {
            let (Some(a), Some(b)) = (end_point(series, i, segment.from), end_point(series, i, segment.to)) else {
                continue;
            };
            if segment.radius > 0.0 {
                let d = sub(b, a);
                let len = norm(d);
                if len > 1e-12 {
                    let dir = [d[0] / len, d[1] / len, d[2] / len];
                    let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0, (a[2] + b[2]) / 2.0];
                    arm.cylinders.push(CylinderPrimitive {
                        pose: Some(pose(mid, quat_z_to(dir))),
                        size: Some(Vector3 { x: 2.0 * segment.radius, y: 2.0 * segment.radius, z: len }),
                        bottom_scale: 1.0,
                        top_scale: 1.0,
                        color: Some(LINK),
                    });
                }
                arm.spheres.push(sphere(a, 2.0 * segment.radius, LINK));
                arm.spheres.push(sphere(b, 2.0 * segment.radius, LINK));
            } else {
                arm.lines.push(line(&[a, b], 0.015, LINK_LINE));
            }
        }
        for prim in &info.shapes {
            if let Some((p, q)) = frame_pose(series, i, prim.frame) {
                draw_primitive(&mut arm, prim, p, q);
            }
        }
        let mut entities = vec![arm];
        // A task stack's orientation and pose tasks: the reference frame as a full triad,
        // the actual frame as a thinner one (x red, y green, z blue, 10 cm).
        for f in &series.task_frames {
            for (which, trace, thickness, alpha) in
                [("reference", &f.reference, 0.008, 0.45), ("actual", &f.actual, 0.004, 1.0)]
            {
                if i < trace.len() {
                    let r = trace.row(i);
                    let mut e = entity(&format!("task_frame/{}/{which}", f.label), ts);
                    triad([r[0], r[1], r[2]], [r[3], r[4], r[5], r[6]], thickness, alpha, &mut e);
                    entities.push(e);
                }
            }
        }
        for j in 0..self.shape.obstacles {
            let mut obstacle = entity(&format!("obstacle/{}", info.obstacle_name(j)), ts);
            if let Some(c) = obstacle_centre(series, i, j) {
                let r = series.obstacle_radii[j];
                // A point obstacle (radius 0, as in the thesis) is shown as a 2 cm marker.
                let (diameter, color) = if r > 0.0 { (2.0 * r, OBSTACLE) } else { (0.02, OBSTACLE_POINT) };
                obstacle.spheres.push(sphere(c, diameter, color));
            }
            entities.push(obstacle);
        }
        SceneUpdate { deletions: vec![], entities }
    }
}

/// Draws `prim` on `arm`, its frame at world pose `(p, q)`: a sphere, a cube, a cylinder,
/// or a capsule as a cylinder and its two end spheres.
fn draw_primitive(arm: &mut SceneEntity, prim: &LinkPrimitive, p: [f64; 3], q: [f64; 4]) {
    let r = quat_rotate(q, prim.position);
    let centre = [p[0] + r[0], p[1] + r[1], p[2] + r[2]];
    let orientation = quat_mul(q, prim.orientation);
    let along = |z: f64| {
        let a = quat_rotate(orientation, [0.0, 0.0, z]);
        [centre[0] + a[0], centre[1] + a[1], centre[2] + a[2]]
    };
    let cylinder = |radius: f64, length: f64| CylinderPrimitive {
        pose: Some(pose(centre, orientation)),
        size: Some(Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: length }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(LINK),
    };
    match prim.shape {
        Primitive::Sphere { radius } => arm.spheres.push(sphere(centre, 2.0 * radius, LINK)),
        Primitive::Box { size } => arm.cubes.push(CubePrimitive {
            pose: Some(pose(centre, orientation)),
            size: Some(Vector3 { x: size[0], y: size[1], z: size[2] }),
            color: Some(LINK),
        }),
        Primitive::Cylinder { radius, length } => arm.cylinders.push(cylinder(radius, length)),
        Primitive::Capsule { radius, length } => {
            if length > 0.0 {
                arm.cylinders.push(cylinder(radius, length));
            }
            arm.spheres.push(sphere(along(length / 2.0), 2.0 * radius, LINK));
            arm.spheres.push(sphere(along(-length / 2.0), 2.0 * radius, LINK));
        }
    }
}

/// The three axes of the frame at `p` with orientation `q` (x y z w) as lines of 10 cm.
fn triad(p: [f64; 3], q: [f64; 4], thickness: f64, alpha: f64, e: &mut SceneEntity) {
    const AXIS: f64 = 0.1;
    for (k, color) in
        [rgba(0.9, 0.1, 0.1, alpha), rgba(0.1, 0.75, 0.1, alpha), rgba(0.1, 0.2, 0.95, alpha)].into_iter().enumerate()
    {
        let mut u = [0.0; 3];
        u[k] = AXIS;
        let d = quat_rotate(q, u);
        e.lines.push(line(&[p, [p[0] + d[0], p[1] + d[1], p[2] + d[2]]], thickness, color));
    }
}

/// One task-stack level in a `/signals` message.
#[derive(Serialize)]
struct LevelSignals<'a> {
    e: &'a [f64],
    /// Norm of each part (m or rad).
    e_norm: Vec<f64>,
    rank: f64,
    sigma_min: f64,
    residual: f64,
}

/// One `/signals` message. Non-finite numbers serialise as JSON `null` (serde_json's rule).
#[derive(Serialize)]
struct Signals<'a> {
    #[serde(skip_serializing_if = "Vec::is_empty")]
    levels: Vec<LevelSignals<'a>>,
    t: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    q: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    qd: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    qd_norm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tau: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    x: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    x_d: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    e: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    e_mm: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    e_norm_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    e_n: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    e_n_norm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    manipulability: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    impact_index: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    objective: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    clearance: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    clearance_min: Option<f64>,
}

impl<'a> Signals<'a> {
    fn at(s: &'a Series, i: usize) -> Signals<'a> {
        let row = |tr: &'a crate::series::Trace| (i < tr.len()).then(|| tr.row(i));
        let norm = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>().sqrt();
        let value = |v: &[f64]| v.get(i).copied();
        let e = row(&s.e);
        let clearance = row(&s.clearance);
        let levels = s
            .levels
            .iter()
            .filter(|l| i < l.e.len() && i < l.rank.len() && i < l.sigma_min.len() && i < l.residual.len())
            .map(|l| {
                let e = l.e.row(i);
                LevelSignals {
                    e,
                    e_norm: l.parts.iter().map(|p| norm(&e[p.start..(p.start + p.len).min(e.len())])).collect(),
                    rank: l.rank[i],
                    sigma_min: l.sigma_min[i],
                    residual: l.residual[i],
                }
            })
            .collect();
        Signals {
            levels,
            t: s.t[i],
            q: row(&s.q),
            qd: row(&s.qd),
            qd_norm: row(&s.qd).map(norm),
            tau: row(&s.tau),
            x: row(&s.x),
            x_d: row(&s.x_d),
            e,
            e_mm: e.map(|e| [1e3 * e[0], 1e3 * e[1], 1e3 * e[2]]),
            e_norm_mm: e.map(|e| 1e3 * norm(e)),
            e_n: row(&s.e_n),
            e_n_norm: row(&s.e_n).map(norm),
            manipulability: value(&s.manipulability),
            impact_index: value(&s.impact_index),
            objective: value(&s.objective),
            clearance,
            // NaN entries are skipped; all-NaN gives NaN (→ null).
            clearance_min: clearance.map(|c| c.iter().copied().filter(|v| !v.is_nan()).fold(f64::NAN, f64::min)),
        }
    }
}

/// The JSON schema of `/signals`: every field a number or an array of numbers (null where a
/// value is not finite), described with its unit and, for arrays, what each index is.
fn signals_schema(series: &Series, info: &RunInfo, shape: &Shape) -> String {
    let joints: Vec<String> = (0..shape.joints).map(|i| info.joint_name(i)).collect();
    // One plain type name per field, the form Foxglove's JSON-schema reader turns into a
    // plottable float64 (not a type list such as ["number", "null"], which it may reject);
    // a non-finite value is sent as null, a gap in the Plot panel.
    let number = |d: &str| serde_json::json!({ "type": "number", "description": d });
    let array = |d: String, n: usize| {
        serde_json::json!({
            "type": "array", "minItems": n, "maxItems": n,
            "items": { "type": "number" }, "description": d
        })
    };
    let jl = joints.join(", ");
    let clearance_labels = if series.clearance_labels.is_empty() {
        format!("{} link/obstacle pairs", series.clearance.width)
    } else {
        series.clearance_labels.join(", ")
    };
    let n = shape.joints;
    let schema = serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": SIGNALS_SCHEMA,
        "description": format!("Signals of the lwa4 run `{}`, one message per recorded sample", info.name),
        "type": "object",
        "properties": {
            "t": number("simulation time, s"),
            "q": array(format!("joint positions q, rad ({jl})"), n),
            "qd": array(format!("joint velocities q̇, rad/s ({jl})"), n),
            "qd_norm": number("joint velocity norm ‖q̇‖, rad/s"),
            "tau": array(format!("control torques τ, N·m ({jl})"), n),
            "x": array("tool position x, m (x, y, z)".into(), 3),
            "x_d": array("desired tool position x_d, m (x, y, z)".into(), 3),
            "e": array("tracking error e = x_d − x, m (x, y, z)".into(), 3),
            "e_mm": array("tracking error e = x_d − x, mm (x, y, z)".into(), 3),
            "e_norm_mm": number("tracking error norm ‖e‖, mm"),
            "e_n": array(format!("subtask error ė_N (thesis eq. 5.13), rad/s ({jl})"), n),
            "e_n_norm": number("subtask error norm ‖ė_N‖, rad/s"),
            "manipulability": number("manipulability √det(J Jᵀ) (thesis eq. 5.27)"),
            "impact_index": number("task-compatibility index uᵀ J Jᵀ u (thesis eq. 5.34)"),
            "objective": number(&format!("objective f(q, t) {}", info.objective_label)),
            "clearance": array(format!("signed link/obstacle clearance, m ({clearance_labels})"), series.clearance.width),
            "clearance_min": number("minimum link/obstacle clearance, m"),
            "levels": {
                "type": "array",
                "description": format!(
                    "task-stack levels, highest priority first ({}): e the level's task error (m for position rows, rad for orientation 2 sin(θ/2) and joint rows), e_norm the norm of each part ({}), rank and sigma_min of the projected Jacobian J̃_k, residual ‖J_k q̈ − a_k‖",
                    series.levels.iter().map(|l| l.label.as_str()).collect::<Vec<_>>().join("; "),
                    series.levels.iter().map(|l| l.parts.iter().map(|p| format!("{} ({})", p.label, p.unit)).collect::<Vec<_>>().join(", ")).collect::<Vec<_>>().join("; ")
                ),
                "items": {
                    "type": "object",
                    "properties": {
                        "e": { "type": "array", "items": { "type": "number" } },
                        "e_norm": { "type": "array", "items": { "type": "number" } },
                        "rank": { "type": "number" },
                        "sigma_min": { "type": "number" },
                        "residual": { "type": "number" },
                    },
                },
            },
        },
        "required": ["t"],
    });
    schema.to_string()
}

/// Nanoseconds of a sample time (checked finite and non-negative beforehand); saturates
/// beyond year 2554.
pub(crate) fn time_ns(t: f64) -> u64 {
    let ns = (t * 1e9).round();
    if ns >= u64::MAX as f64 { u64::MAX } else { ns as u64 }
}

pub(crate) fn timestamp(ns: u64) -> Timestamp {
    let sec = (ns / 1_000_000_000).min(u32::MAX as u64) as u32;
    Timestamp::new(sec, (ns % 1_000_000_000) as u32)
}

fn transform(ts: Timestamp, parent: &str, child: &str, p: [f64; 3], q: [f64; 4]) -> FrameTransform {
    FrameTransform {
        timestamp: Some(ts),
        parent_frame_id: parent.to_string(),
        child_frame_id: child.to_string(),
        translation: Some(Vector3 { x: p[0], y: p[1], z: p[2] }),
        rotation: Some(Quaternion { x: q[0], y: q[1], z: q[2], w: q[3] }),
    }
}

pub(crate) fn entity(id: &str, ts: Timestamp) -> SceneEntity {
    SceneEntity {
        timestamp: Some(ts),
        frame_id: WORLD.to_string(),
        id: id.to_string(),
        // Zero lifetime: the entity stays until an update with the same id replaces it.
        lifetime: Some(Duration::new(0, 0)),
        frame_locked: false,
        ..Default::default()
    }
}

pub(crate) fn pose(p: [f64; 3], q: [f64; 4]) -> Pose {
    Pose {
        position: Some(Vector3 { x: p[0], y: p[1], z: p[2] }),
        orientation: Some(Quaternion { x: q[0], y: q[1], z: q[2], w: q[3] }),
    }
}

pub(crate) fn sphere(p: [f64; 3], diameter: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: Some(pose(p, [0.0, 0.0, 0.0, 1.0])),
        size: Some(Vector3 { x: diameter, y: diameter, z: diameter }),
        color: Some(color),
    }
}

/// A line strip of `thickness` metres.
pub(crate) fn line(points: &[[f64; 3]], thickness: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(pose([0.0; 3], [0.0, 0.0, 0.0, 1.0])),
        thickness,
        scale_invariant: false,
        points: points.iter().map(|p| Point3 { x: p[0], y: p[1], z: p[2] }).collect(),
        color: Some(color),
        colors: vec![],
        indices: vec![],
    }
}

fn line_entity(id: &str, ts: Timestamp, points: Vec<[f64; 3]>, thickness: f64, color: Color) -> SceneEntity {
    let mut e = entity(id, ts);
    e.lines.push(line(&points, thickness, color));
    e
}

/// At most about `max` points, evenly strided, always keeping the last one.
fn decimate(points: &[[f64; 3]], max: usize) -> Vec<[f64; 3]> {
    let stride = points.len().div_ceil(max.max(1)).max(1);
    let mut out: Vec<[f64; 3]> = points.iter().step_by(stride).copied().collect();
    if let Some(last) = points.last() {
        if out.last() != Some(last) {
            out.push(*last);
        }
    }
    out
}

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}
const STICK: Color = rgba(0.25, 0.25, 0.28, 1.0);
const TOOL_MARK: Color = rgba(0.1, 0.1, 0.12, 1.0);
const LINK: Color = rgba(1.0, 0.55, 0.1, 0.55);
const LINK_LINE: Color = rgba(1.0, 0.55, 0.1, 1.0);
const OBSTACLE: Color = rgba(0.85, 0.1, 0.1, 0.45);
const OBSTACLE_POINT: Color = rgba(0.85, 0.1, 0.1, 1.0);
const OBSTACLE_PATH: Color = rgba(0.85, 0.1, 0.1, 0.8);
const DESIRED: Color = rgba(0.1, 0.35, 0.9, 1.0);
const TRACE: Color = rgba(0.1, 0.65, 0.25, 1.0);
