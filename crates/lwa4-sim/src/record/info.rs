//! What an output needs to know about a run that the [`Series`](crate::series::Series) does not
//! carry: names, the link capsules, the desired path, labels.
//!
//! [`RunInfo`] is plain serde data, filled once by the run loop (or by hand for a synthetic
//! series) and read by [`write_mcap`](super::write_mcap) and [`write_plots`](super::write_plots).
//! Everything here describes the run; nothing is recomputed from a robot model, so an output
//! never needs `lwa4-kin`.

use serde::{Deserialize, Serialize};

/// One end of a link segment: the origin of a recorded link frame, or the tool point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentEnd {
    /// Origin of frame `k` of [`Series::frames`](crate::series::Series::frames) (0 = base,
    /// k = link frame L_k; for DH robots the origin O_k of DH frame k).
    Frame(usize),
    /// The tool point, [`Series::x`](crate::series::Series::x).
    Tool,
}

/// A link as the obstacle-avoidance subtask sees it: the segment `from → to`, swept by a
/// sphere of `radius` (a capsule; radius 0 is the thesis's line link).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkSegment {
    /// Short name, used in entity ids and legends, e.g. `"O0-O1"`.
    pub label: String,
    /// Start of the segment.
    pub from: SegmentEnd,
    /// End of the segment.
    pub to: SegmentEnd,
    /// Capsule radius, m (0: a line).
    pub radius: f64,
}

/// A URDF collision primitive the obstacle subtask measures clearances from, fixed in a
/// recorded frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkPrimitive {
    /// Short name, used in entity ids and legends, e.g. `"cylinder of panda_link3 (link 3)"`.
    pub label: String,
    /// The recorded frame it is fixed in (index into `Series::frames`: 0 = base, k = link
    /// frame L_k).
    pub frame: usize,
    /// Origin of the shape frame in that frame, m.
    pub position: [f64; 3],
    /// Orientation of the shape frame in that frame, unit quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
    /// The shape and its size (URDF conventions: a cylinder's and a capsule's axis is the
    /// shape frame's z, a capsule's length its cylindrical part).
    pub shape: lwa4_kin::Primitive,
}

/// Description of one run for the outputs. `Default` gives an unnamed run with no link
/// capsules (the arm is then drawn as a stick figure through all frame origins only).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// Machine name of the run (the scenario name, e.g. `"impact_max"`): MCAP metadata.
    pub name: String,
    /// Human title used in plot titles, e.g. `"Static impact force maximisation"`.
    /// Empty: `name` is used.
    pub title: String,
    /// Joint names, one per joint (MCAP metadata and signal descriptions). Empty:
    /// `"joint1"`, `"joint2"`, ….
    pub joint_names: Vec<String>,
    /// Recording period, s (informational; the plots and the MCAP read `Series::t`).
    pub dt_record: f64,
    /// The link segments (capsules) of the obstacle subtask; drawn as cylinders with
    /// spherical caps in the 3D scene. The full stick figure through every frame origin
    /// and the tool is drawn in any case.
    pub segments: Vec<LinkSegment>,
    /// The URDF collision primitives of the obstacle subtask (bodies on primitives; the
    /// others are in `segments`); drawn as themselves in the 3D scene.
    #[serde(default)]
    pub shapes: Vec<LinkPrimitive>,
    /// Samples of the desired tool path (world, m) to draw as a line. Empty: the recorded
    /// desired positions `Series::x_d` are drawn.
    pub desired_path: Vec<[f64; 3]>,
    /// Names of the obstacles, one per obstacle of `Series::obstacles`. Empty:
    /// `"obstacle1"`, `"obstacle2"`, ….
    pub obstacle_names: Vec<String>,
    /// What the objective f(q, t) is, for the objective plot's title and axis, e.g.
    /// `"k·uᵀJJᵀu"`. Empty: the objective plot is titled generically.
    pub objective_label: String,
    /// Unit of the objective (e.g. `"m²"`), shown on the axis; may be empty.
    pub objective_unit: String,
    /// Direction u of the task-compatibility index uᵀJJᵀu (thesis eq. 5.34), if the run
    /// defines one; shown in the impact-index plot title.
    pub impact_direction: Option<[f64; 3]>,
    /// The joint limits the controller enforces, drawn on the joint position, velocity and
    /// torque plots (None: limits are only measured, and nothing is drawn).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub enforced_limits: Option<DrawnLimits>,
}

/// Per-joint limits as the plots draw them (`±∞`: no line).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DrawnLimits {
    /// Lower position limits, rad or m.
    pub lower: Vec<f64>,
    /// Upper position limits.
    pub upper: Vec<f64>,
    /// Speed limits `|q̇|`.
    pub velocity: Vec<f64>,
    /// Effort limits `|τ|`.
    pub effort: Vec<f64>,
}

impl DrawnLimits {
    /// The limits of every joint.
    pub fn of(limits: &[lwa4_kin::JointLimits]) -> DrawnLimits {
        DrawnLimits {
            lower: limits.iter().map(|l| l.lower).collect(),
            upper: limits.iter().map(|l| l.upper).collect(),
            velocity: limits.iter().map(|l| l.velocity).collect(),
            effort: limits.iter().map(|l| l.effort).collect(),
        }
    }
}

impl RunInfo {
    /// The title to print: `title`, or `name` when the title is empty.
    pub fn display_title(&self) -> &str {
        if self.title.is_empty() { &self.name } else { &self.title }
    }

    /// Name of joint `i` (0-based): `joint_names[i]` or `"joint{i+1}"`.
    pub fn joint_name(&self, i: usize) -> String {
        self.joint_names.get(i).cloned().unwrap_or_else(|| format!("joint{}", i + 1))
    }

    /// Name of obstacle `i` (0-based): `obstacle_names[i]` or `"obstacle{i+1}"`.
    pub fn obstacle_name(&self, i: usize) -> String {
        self.obstacle_names.get(i).cloned().unwrap_or_else(|| format!("obstacle{}", i + 1))
    }
}
