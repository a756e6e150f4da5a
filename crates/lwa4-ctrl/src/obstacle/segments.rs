//! The links as line segments (capsules of a radius for distances).
//!
//! docs/design.md §4 models the LWA4's links as the segments O0→O1, O2→O3, O4→O5, O6→tool between
//! DH frame origins (thesis §5.5.4: "links are modeled by straight lines"). For any robot
//! the rule is: walk the link-frame origins `O_0 … O_n` and the tool point at `q = 0`,
//! merge consecutive coincident points (keeping the later frame), and make a segment of
//! every remaining consecutive pair. For the LWA4 (O1 = O2, O3 = O4, O5 = O6 = O7) this
//! gives exactly the four segments above (the last starts at O7 = O6).
//!
//! **Attribution.** A segment `O_a → O_b` must be fixed in one body for its point Jacobian
//! to exist. `O_b` is fixed in link `b` (the tool point in link n); `O_a` is fixed in link
//! `a` and also in link `b` when every joint `a+1 … b` turns about an axis through `O_a`
//! (a rotation leaves points on its axis in place). The segment is attributed to the
//! distal link `b` when that holds, else to link `a` when every joint `a+1 … b` passes
//! through `O_b`. Otherwise no single body carries the segment at every `q` (a segment
//! across a prismatic joint, as TIAGo's base → torso across its lift joint, or across
//! revolute joints whose axes miss both ends): it is taken rigid with the distal link `b`
//! in its `q = 0` shape, the body that carries the geometry beyond the joint, and marked
//! [`LinkSegment::rigid`]` = false` — its proximal end then moves with link `b` (slides
//! with the lift) instead of staying on `O_a`. For the LWA4 this gives links 1, 3, 5, 7
//! (e.g. O2 lies on the axis of joint 3, so a point of O2→O3 has the same Jacobian on
//! link 2 or 3; the tests check it), all rigid.

use lwa4_kin::math::Vec3;
use lwa4_kin::{Robot, Workspace};

use crate::error::{CtrlError, Result};

/// Points closer than this (m) at `q = 0` are merged.
pub const COINCIDENT_TOLERANCE: f64 = 1e-9;

/// One link segment, fixed in the body of `link`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkSegment {
    /// The link (1..=n; 0 = base) whose body the segment is fixed in.
    pub link: usize,
    /// Index of the proximal link frame `O_a`.
    pub from_frame: usize,
    /// Index of the distal link frame `O_b`, or `None` for the tool point.
    pub to_frame: Option<usize>,
    /// Proximal end in the body frame `B_link` (world frame for the base), m.
    pub a_body: Vec3,
    /// Distal end in the body frame `B_link`, m.
    pub b_body: Vec3,
    /// Length, m.
    pub length: f64,
    /// True when both ends stay on their link frame origins at every `q` (the segment
    /// `O_a → O_b` is fixed in one body); false for a segment taken rigid with the distal
    /// link in its `q = 0` shape (see the module docs).
    pub rigid: bool,
}

impl LinkSegment {
    /// World endpoints from the position stage in `ws`.
    #[inline]
    pub fn world_endpoints(&self, ws: &Workspace) -> (Vec3, Vec3) {
        let (r, p) = (&ws.rot[self.link], &ws.pos[self.link]);
        (p + r * self.a_body, p + r * self.b_body)
    }

    /// World endpoint velocities from the velocity stage in `ws` (points fixed in `link`).
    #[inline]
    pub fn world_velocities(&self, ws: &Workspace, a: &Vec3, b: &Vec3) -> (Vec3, Vec3) {
        let v = &ws.vel[self.link];
        (v.point_velocity(a), v.point_velocity(b))
    }

    /// A label such as `"O2→O3 (link 3)"`.
    pub fn label(&self) -> String {
        let to = self.to_frame.map_or_else(|| "tool".to_string(), |k| format!("O{k}"));
        format!("O{}→{} (link {})", self.from_frame, to, self.link)
    }
}

/// True when every joint `a+1 ..= b` (1-based) turns about an axis through the world
/// point `p` (in the position stage of `ws`).
fn on_axes(robot: &Robot, ws: &Workspace, p: &Vec3, a: usize, b: usize) -> bool {
    (a + 1..=b).all(|j| {
        let c = j - 1;
        robot.is_revolute(c) && ws.axis[c].cross(&(p - ws.pos[j])).norm() <= COINCIDENT_TOLERANCE
    })
}

/// The link segments of `robot`, by the rule of the module docs.
pub fn link_segments(robot: &Robot) -> Result<Vec<LinkSegment>> {
    let n = robot.dof();
    let mut ws = Workspace::new(robot);
    let zero = vec![0.0; n];
    lwa4_kin::forward_kinematics(robot, &mut ws, &zero)?;
    let point = |k: usize| if k <= n { lwa4_kin::link_origin_from_state(robot, &ws, k) } else { ws.tool };
    let mut segs = Vec::new();
    let mut s = 0;
    for k in 1..=n + 1 {
        let (pa, pb) = (point(s), point(k));
        let length = (pb - pa).norm();
        if length <= COINCIDENT_TOLERANCE {
            s = k;
            continue;
        }
        let b_link = k.min(n);
        let (link, rigid) = if on_axes(robot, &ws, &pa, s, b_link) {
            (b_link, true)
        } else if on_axes(robot, &ws, &pb, s, b_link) {
            (s, true)
        } else {
            (b_link, false)
        };
        let (r, p) = (ws.rot[link], ws.pos[link]);
        let to_body = |x: &Vec3| r.transpose() * (x - p);
        segs.push(LinkSegment {
            link,
            from_frame: s,
            to_frame: (k <= n).then_some(k),
            a_body: to_body(&pa),
            b_body: to_body(&pb),
            length,
            rigid,
        });
        s = k;
    }
    if segs.is_empty() {
        return Err(CtrlError::Geometry("the robot has no link of non-zero length at q = 0".into()));
    }
    Ok(segs)
}
