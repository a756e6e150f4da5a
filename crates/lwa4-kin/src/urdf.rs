//! Robots from URDF, and URDF from robots.
//!
//! # Loading
//!
//! [`Robot::from_urdf_str`] parses the XML with `urdf-rs`, picks the serial chain from the
//! base link (default: the root) to the tip link (default: the single leaf below the base;
//! a tree with several leaves needs a tip, and the error lists the candidates), and walks
//! it:
//!
//! - `revolute`, `continuous` and `prismatic` joints become joints; the child link's frame
//!   is the body frame, so link poses are the URDF link frames;
//! - `fixed` joints are merged: their transform is folded into the next joint's placement
//!   (or into the tool frame after the last joint) and the child's inertia into the body it
//!   hangs from; links hanging off the chain through fixed joints are merged the same way;
//!   subtrees hanging off through moving joints are left out;
//! - `floating`, `planar`, `spherical` or `mimic` joints on the chain are errors naming the
//!   joint.
//!
//! Every link's `<inertial>` is checked, on the chain or not (positive mass and
//! positive-definite inertia, or all zero for a massless link). A revolute joint whose
//! `lower == upper` (typically: no `<limit>` given) and a `continuous` joint have no position
//! limits; `lower > upper` is an error; zero velocity or effort limits mean none. Cycles,
//! several roots, duplicate names and joints between unknown links are errors. Everything is
//! expressed in the base link's frame. Xacro is not expanded.
//!
//! # Writing
//!
//! [`Robot::to_urdf`] writes one link per body (frame = body frame) plus a fixed `tool`
//! link whose origin is the tool point, with numbers printed to round-trip exactly. For a
//! DH robot with `a_k ≠ 0` the URDF link frames are the body frames, `Tx(−a_k)` from the DH
//! frames; kinematics and dynamics are the same.
//!
//! The output is plain URDF 1.0 that urdfdom (ROS, Pinocchio) also reads: every moving
//! joint has a `<limit>` with `effort` and `velocity` (`0` where the robot has none, the
//! URDF 1.0 convention, which the loader reads back as "no limit"). The tool link is named
//! after [`Robot::tool_name`], unless that is already a link of the chain (a URDF whose tip
//! is moved by the last joint): then it is `<tool_name>_tool`.

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;

use crate::error::{KinError, Result};
use crate::inertia::Inertia;
use crate::math::{Iso3, Vec3, iso_from, iso_rot, mat_to_rpy, rpy_to_mat};
use crate::robot::{Joint, JointKind, JointLimits, Link, Robot};

/// Options of the URDF loader.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UrdfOptions {
    /// Base link of the chain (default: the root link).
    pub base: Option<String>,
    /// Tip link of the chain (default: the only leaf below the base).
    pub tip: Option<String>,
    /// Tool point offset in the tip link frame, m (default 0).
    pub tool_offset: Vec3,
}

fn pose_to_iso(p: &urdf_rs::Pose) -> Iso3 {
    let r = rpy_to_mat(p.rpy[0], p.rpy[1], p.rpy[2]);
    iso_from(&r, &Vec3::new(p.xyz[0], p.xyz[1], p.xyz[2]))
}

fn link_inertia(l: &urdf_rs::Link) -> Result<Inertia> {
    let i = &l.inertial;
    let vals = [i.mass.value, i.inertia.ixx, i.inertia.ixy, i.inertia.ixz, i.inertia.iyy, i.inertia.iyz, i.inertia.izz];
    if vals.iter().chain(i.origin.xyz.iter()).chain(i.origin.rpy.iter()).any(|v| !v.is_finite()) {
        return Err(KinError::InvalidInertia { link: l.name.clone(), reason: "inertial values must be finite".into() });
    }
    let t = &i.inertia;
    let m = nalgebra::Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    let local = Inertia { mass: i.mass.value, com: Vec3::zeros(), inertia: m };
    local.validate(&l.name)?;
    // Inertial frame → link frame.
    Ok(local.transformed(&pose_to_iso(&i.origin)))
}

fn finite_or_inf(v: f64) -> f64 {
    if v > 0.0 && v.is_finite() { v } else { f64::INFINITY }
}

impl Robot {
    /// Loads a robot from a URDF file (see the [module docs](crate::urdf)).
    pub fn from_urdf_file(path: impl AsRef<std::path::Path>, options: &UrdfOptions) -> Result<Robot> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| KinError::Io { path: path.display().to_string(), reason: e.to_string() })?;
        Robot::from_urdf_str(&text, options)
    }

    /// Loads a robot from URDF text (see the [module docs](crate::urdf)).
    pub fn from_urdf_str(xml: &str, options: &UrdfOptions) -> Result<Robot> {
        // The parser below recurses per element: bound the nesting first (xml_guard.rs).
        crate::xml_guard::check_depth(xml)?;
        let urdf = urdf_rs::read_from_string(xml).map_err(|e| KinError::UrdfParse(e.to_string()))?;
        crate::error::check_finite("tool offset", options.tool_offset.as_slice())?;
        build(&urdf, options)
    }

    /// Writes the robot as URDF text (see the [module docs](crate::urdf)).
    pub fn to_urdf(&self) -> String {
        // `{:?}` prints the shortest text that parses back to the same f64; `+ 0.0` turns
        // −0 into 0.
        let f = |v: f64| format!("{:?}", v + 0.0);
        let v3 = |v: &Vec3| format!("{} {} {}", f(v.x), f(v.y), f(v.z));
        let rpy = |iso: &Iso3| {
            let (r, p, y) = mat_to_rpy(&iso_rot(iso));
            format!("{} {} {}", f(r), f(p), f(y))
        };
        let mut s = String::new();
        let _ = writeln!(s, "<?xml version=\"1.0\"?>");
        let _ = writeln!(s, "<!-- Written by lwa4 (Robot::to_urdf). Units: m, kg, rad. -->");
        let _ = writeln!(s, "<robot name=\"{}\">", xml_escape(&self.name));
        let _ = writeln!(s, "  <link name=\"{}\"/>", xml_escape(&self.base_name));
        let mut parent = self.base_name.clone();
        for (j, l) in self.joints.iter().zip(&self.links) {
            let lim = &j.limits;
            let kind = match (j.kind, lim.has_position_limits()) {
                (JointKind::Revolute, true) => "revolute",
                (JointKind::Revolute, false) => "continuous",
                (JointKind::Prismatic, _) => "prismatic",
            };
            let _ = writeln!(s, "  <joint name=\"{}\" type=\"{kind}\">", xml_escape(&j.name));
            let _ = writeln!(s, "    <parent link=\"{}\"/>", xml_escape(&parent));
            let _ = writeln!(s, "    <child link=\"{}\"/>", xml_escape(&l.name));
            let _ = writeln!(
                s,
                "    <origin xyz=\"{}\" rpy=\"{}\"/>",
                v3(&j.placement.translation.vector),
                rpy(&j.placement)
            );
            let _ = writeln!(s, "    <axis xyz=\"{}\"/>", v3(&j.axis));
            // URDF 1.0 needs effort and velocity on every <limit> (urdf-rs and urdfdom reject
            // a limit without them); 0 stands for "none".
            let none_is_zero = |v: f64| if v.is_finite() { v } else { 0.0 };
            let mut attrs = String::new();
            if lim.has_position_limits() {
                let _ = write!(attrs, " lower=\"{}\" upper=\"{}\"", f(lim.lower), f(lim.upper));
            }
            let _ = write!(attrs, " effort=\"{}\"", f(none_is_zero(lim.effort)));
            let _ = write!(attrs, " velocity=\"{}\"", f(none_is_zero(lim.velocity)));
            let _ = writeln!(s, "    <limit{attrs}/>");
            let _ = writeln!(s, "  </joint>");
            let i = &l.inertia_body;
            let _ = writeln!(s, "  <link name=\"{}\">", xml_escape(&l.name));
            if !i.is_zero() {
                let t = &i.inertia;
                let _ = writeln!(s, "    <inertial>");
                let _ = writeln!(s, "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>", v3(&i.com));
                let _ = writeln!(s, "      <mass value=\"{}\"/>", f(i.mass));
                let _ = writeln!(
                    s,
                    "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
                    f(t[(0, 0)]),
                    f(t[(0, 1)]),
                    f(t[(0, 2)]),
                    f(t[(1, 1)]),
                    f(t[(1, 2)]),
                    f(t[(2, 2)])
                );
                let _ = writeln!(s, "    </inertial>");
            }
            let _ = writeln!(s, "  </link>");
            parent = l.name.clone();
        }
        let tool = iso_from(&iso_rot(&self.tool_frame), &self.tool_point_body);
        // Names of their own for the tool link and its joint (the tip of a URDF may be the
        // last moving link itself).
        let mut tool_link = self.tool_name.clone();
        while tool_link == self.base_name || self.links.iter().any(|l| l.name == tool_link) {
            tool_link.push_str("_tool");
        }
        let mut tool_joint = format!("{tool_link}_joint");
        while self.joints.iter().any(|j| j.name == tool_joint) {
            tool_joint.push_str("_fixed");
        }
        let _ = writeln!(s, "  <joint name=\"{}\" type=\"fixed\">", xml_escape(&tool_joint));
        let _ = writeln!(s, "    <parent link=\"{}\"/>", xml_escape(&parent));
        let _ = writeln!(s, "    <child link=\"{}\"/>", xml_escape(&tool_link));
        let _ = writeln!(s, "    <origin xyz=\"{}\" rpy=\"{}\"/>", v3(&tool.translation.vector), rpy(&tool));
        let _ = writeln!(s, "  </joint>");
        let _ = writeln!(s, "  <link name=\"{}\"/>", xml_escape(&tool_link));
        let _ = writeln!(s, "</robot>");
        s
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn build(urdf: &urdf_rs::Robot, opt: &UrdfOptions) -> Result<Robot> {
    let malformed = |element: String, reason: &str| KinError::MalformedUrdf { element, reason: reason.to_string() };
    let mut links: HashMap<&str, &urdf_rs::Link> = HashMap::new();
    for l in &urdf.links {
        if links.insert(l.name.as_str(), l).is_some() {
            return Err(malformed(format!("link '{}'", l.name), "defined twice"));
        }
    }
    if links.is_empty() {
        return Err(malformed("robot".into(), "no links"));
    }
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    let mut joint_names = HashSet::new();
    for j in &urdf.joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(malformed(format!("joint '{}'", j.name), "defined twice"));
        }
        for end in [&j.parent.link, &j.child.link] {
            if !links.contains_key(end.as_str()) {
                return Err(malformed(format!("joint '{}'", j.name), &format!("refers to unknown link '{end}'")));
            }
        }
        if parent_joint.insert(j.child.link.as_str(), j).is_some() {
            return Err(malformed(format!("link '{}'", j.child.link), "is the child of two joints"));
        }
        children.entry(j.parent.link.as_str()).or_default().push(j);
        let finite = j.origin.xyz.iter().chain(j.origin.rpy.iter()).chain(j.axis.xyz.iter()).all(|v| v.is_finite());
        if !finite {
            return Err(malformed(format!("joint '{}'", j.name), "origin or axis is not finite"));
        }
    }
    let roots: Vec<&str> =
        urdf.links.iter().map(|l| l.name.as_str()).filter(|n| !parent_joint.contains_key(n)).collect();
    if roots.len() != 1 {
        return Err(malformed(
            "robot".into(),
            &if roots.is_empty() {
                "the joints form a cycle (no root link)".to_string()
            } else {
                format!("several root links: {}", roots.join(", "))
            },
        ));
    }
    // With one root and at most one parent per link, a link the root does not reach lies
    // on a cycle; reject those here, so the walks below always terminate.
    let mut reached: HashSet<&str> = HashSet::from([roots[0]]);
    let mut stack = vec![roots[0]];
    while let Some(l) = stack.pop() {
        for j in children.get(l).into_iter().flatten() {
            if reached.insert(j.child.link.as_str()) {
                stack.push(j.child.link.as_str());
            }
        }
    }
    if reached.len() != links.len() {
        let mut cycle: Vec<&str> = links.keys().copied().filter(|l| !reached.contains(l)).collect();
        cycle.sort();
        return Err(malformed("robot".into(), &format!("the joints form a cycle through links {}", cycle.join(", "))));
    }
    // Every link's inertial is checked, on the chain or not.
    for l in &urdf.links {
        link_inertia(l)?;
    }
    let known = || {
        let mut v: Vec<&str> = urdf.links.iter().map(|l| l.name.as_str()).collect();
        v.sort();
        v.join(", ")
    };
    let unknown = |name: &str| KinError::UnknownLink { name: name.to_string(), known: known() };
    let base = match &opt.base {
        Some(b) if links.contains_key(b.as_str()) => b.as_str(),
        Some(b) => return Err(unknown(b)),
        None => roots[0],
    };
    let tip = match &opt.tip {
        Some(t) if links.contains_key(t.as_str()) => t.as_str(),
        Some(t) => return Err(unknown(t)),
        None => {
            let mut leaves = vec![];
            let mut stack = vec![base];
            while let Some(l) = stack.pop() {
                match children.get(l) {
                    Some(ch) if !ch.is_empty() => stack.extend(ch.iter().map(|j| j.child.link.as_str())),
                    _ => leaves.push(l),
                }
            }
            leaves.sort();
            if leaves.len() != 1 {
                return Err(KinError::AmbiguousTip { candidates: leaves.join(", ") });
            }
            leaves[0]
        }
    };
    // Path tip → base through parent joints.
    let mut path: Vec<&urdf_rs::Joint> = vec![];
    let mut cur = tip;
    while cur != base {
        match parent_joint.get(cur) {
            Some(j) => {
                path.push(j);
                cur = j.parent.link.as_str();
            }
            None => {
                return Err(KinError::InvalidModel(format!("tip link '{tip}' is not below base link '{base}'")));
            }
        }
    }
    path.reverse();
    let on_path: HashSet<&str> = path.iter().map(|j| j.name.as_str()).collect();

    // Inertia of `link` and of everything hanging off it through fixed joints not on the
    // path, expressed in `link`'s frame.
    fn rigid_subtree(
        link: &str,
        links: &HashMap<&str, &urdf_rs::Link>,
        children: &HashMap<&str, Vec<&urdf_rs::Joint>>,
        on_path: &HashSet<&str>,
    ) -> Result<Inertia> {
        let mut total = link_inertia(links[link])?;
        if let Some(ch) = children.get(link) {
            for j in ch {
                if on_path.contains(j.name.as_str()) || j.joint_type != urdf_rs::JointType::Fixed {
                    continue;
                }
                let sub = rigid_subtree(&j.child.link, links, children, on_path)?;
                total = total.combined(&sub.transformed(&pose_to_iso(&j.origin)));
            }
        }
        Ok(total)
    }

    let mut joints: Vec<Joint> = vec![];
    let mut bodies: Vec<Link> = vec![];
    // Pose of the current URDF link in the current body frame (or in the base frame
    // before the first moving joint).
    let mut acc = Iso3::identity();
    for j in &path {
        let origin = pose_to_iso(&j.origin);
        let child = j.child.link.as_str();
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => None,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Some(JointKind::Revolute),
            urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
            ref other => {
                return Err(KinError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        };
        if j.mimic.is_some() && kind.is_some() {
            return Err(KinError::UnsupportedJoint { joint: j.name.clone(), kind: "mimic".into() });
        }
        let sub = rigid_subtree(child, &links, &children, &on_path)?;
        match kind {
            None => {
                acc *= origin;
                if let Some(b) = bodies.last_mut() {
                    b.inertia_body = b.inertia_body.combined(&sub.transformed(&acc));
                }
            }
            Some(kind) => {
                let a = &j.axis.xyz;
                let axis = Vec3::new(a[0], a[1], a[2]);
                if axis.norm() < 1e-12 {
                    return Err(malformed(format!("joint '{}'", j.name), "axis is zero"));
                }
                let l = &j.limit;
                if j.joint_type != urdf_rs::JointType::Continuous && l.lower > l.upper {
                    return Err(malformed(
                        format!("joint '{}'", j.name),
                        &format!("lower limit {} is above upper limit {}", l.lower, l.upper),
                    ));
                }
                let (lower, upper) = if j.joint_type == urdf_rs::JointType::Continuous || l.lower == l.upper {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else {
                    (l.lower, l.upper)
                };
                joints.push(Joint {
                    name: j.name.clone(),
                    kind,
                    placement: acc * origin,
                    axis,
                    limits: JointLimits {
                        lower,
                        upper,
                        velocity: finite_or_inf(l.velocity),
                        effort: finite_or_inf(l.effort),
                    },
                });
                bodies.push(Link { name: child.to_string(), frame: Iso3::identity(), inertia_body: sub });
                acc = Iso3::identity();
            }
        }
    }
    if joints.is_empty() {
        return Err(KinError::InvalidModel(format!(
            "the chain from '{base}' to '{tip}' has no revolute, continuous or prismatic joint"
        )));
    }
    let mut robot = Robot::from_parts(
        urdf.name.clone(),
        base,
        joints,
        bodies,
        tip,
        acc,
        opt.tool_offset,
        Vec3::new(0.0, 0.0, -9.81),
    )?;
    robot.name = if urdf.name.is_empty() { "urdf_robot".into() } else { urdf.name.clone() };
    Ok(robot)
}
