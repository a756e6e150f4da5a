//! From the URDF tree to the serial chain: which links ride on which chain body, which
//! joints are locked, and the chain body inertias (the reduced model).
//!
//! Every link below the base is assigned to one body of the chain (0 = the base, which is
//! the world; k = the body moved by chain joint k) with its pose in that body's frame:
//!
//! - across a moving joint of the path from base to tip, the child starts a new body;
//! - across a fixed joint, or a joint the user locks ([`UrdfOptions::locked`]), the child
//!   rides on its parent's body;
//! - across a moving joint off the path, the child subtree is **locked** at the joint's
//!   position (the user's, else 0; floating, planar and spherical joints at their origin)
//!   and rides on the body it hangs from — Pinocchio's `buildReducedModel` does the same
//!   with its reference configuration. With [`UrdfOptions::drop_locked`] such subtrees
//!   hanging off a moving body are left out instead (and reported with their mass).
//!
//! The inertia of each moving body is the sum (parallel-axis theorem) of the inertias of
//! the links riding on it. Only those links are checked ([`link_inertia`]): links that
//! ride on the base or lie outside the base's subtree do not enter the dynamics and are
//! reported, not checked (TIAGo's base antenna, say, carries a slightly indefinite tensor).

use std::collections::{HashMap, HashSet};

use crate::error::{KinError, Result};
use crate::inertia::Inertia;
use crate::math::{Iso3, Vec3, axis_angle, iso_from};
use crate::robot::{Joint, JointKind, JointLimits, Link, Robot};

use super::UrdfOptions;
use super::collision::{self, ClearanceGeometry, CollisionGeometry, CollisionShape};
use super::report::{ChainJoint, ChainLink, ClearanceBody, DroppedSubtree, LockedJoint, MergedLink, UrdfReport};

pub(super) fn pose_to_iso(p: &urdf_rs::Pose) -> Iso3 {
    let r = crate::math::rpy_to_mat(p.rpy[0], p.rpy[1], p.rpy[2]);
    iso_from(&r, &Vec3::new(p.xyz[0], p.xyz[1], p.xyz[2]))
}

/// The inertia of one URDF link in its link frame, checked: finite, mass ≥ 0, symmetric
/// and positive semi-definite within [`Inertia::tolerance`]. A point mass (zero tensor) is
/// accepted. A link of mass 0 with a non-zero tensor (Bolt's feet: the foot's mass lumped
/// into the leg, its tensor left) is no rigid body on its own but harmless merged into a
/// body with mass: it is kept, with the warning returned, and the body it is merged into
/// is checked ([`Inertia::validate`]: positive mass, positive semi-definite, triangle
/// inequality). The triangle inequality is checked on the chain body the link is merged
/// into (what the dynamics uses); a link that violates it on its own is a warning of the
/// report.
pub(super) fn link_inertia(l: &urdf_rs::Link) -> Result<(Inertia, Option<String>)> {
    let i = &l.inertial;
    let err = |reason: String| KinError::InvalidInertia { link: l.name.clone(), reason };
    let vals = [i.mass.value, i.inertia.ixx, i.inertia.ixy, i.inertia.ixz, i.inertia.iyy, i.inertia.iyz, i.inertia.izz];
    if vals.iter().chain(i.origin.xyz.iter()).chain(i.origin.rpy.iter()).any(|v| !v.is_finite()) {
        return Err(err("inertial values must be finite".into()));
    }
    let t = &i.inertia;
    let m = nalgebra::Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    let local = Inertia { mass: i.mass.value, com: Vec3::zeros(), inertia: m };
    let mut warning = None;
    if !local.is_zero() {
        if local.mass < 0.0 {
            return Err(err(format!("mass must not be negative, got {}", local.mass)));
        }
        let [l1, ..] = local.principal_moments();
        let tol = local.tolerance();
        if l1 < -tol {
            return Err(err(format!(
                "inertia tensor is not positive semi-definite (smallest principal moment {l1:e} kg·m², tolerance {tol:e})"
            )));
        }
        if local.mass == 0.0 {
            warning = Some(format!(
                "link '{}' has mass 0 and a non-zero inertia tensor (trace {:e} kg·m²): no rigid body on its own; \
                 its tensor is kept and the body it is merged into is checked",
                l.name,
                local.inertia.trace()
            ));
        }
    }
    // Inertial frame → link frame.
    Ok((local.transformed(&pose_to_iso(&i.origin)), warning))
}

fn finite_or_none(v: f64) -> Option<f64> {
    (v > 0.0 && v.is_finite()).then_some(v)
}

fn type_name(t: &urdf_rs::JointType) -> String {
    format!("{t:?}").to_lowercase()
}

/// The motion of a locked joint at position `q`: rotation about or translation along
/// its (normalised) axis; floating, planar and spherical joints only at their origin.
fn locked_motion(j: &urdf_rs::Joint, q: f64) -> Result<Iso3> {
    let bad = |reason: String| KinError::InvalidParameter { what: "locked joint", reason };
    if q == 0.0 {
        return Ok(Iso3::identity());
    }
    let a = Vec3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
    let n = a.norm();
    if n < 1e-12 {
        return Err(bad(format!("joint '{}' has a zero axis; it can be locked only at 0", j.name)));
    }
    let a = a / n;
    match j.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
            Ok(iso_from(&axis_angle(&a, q), &Vec3::zeros()))
        }
        urdf_rs::JointType::Prismatic => Ok(Iso3::translation(a.x * q, a.y * q, a.z * q)),
        urdf_rs::JointType::Fixed => Ok(Iso3::identity()),
        ref other => Err(bad(format!(
            "joint '{}' is {}: it is locked at its origin, a position cannot be given",
            j.name,
            type_name(other)
        ))),
    }
}

/// Where a link ended up.
#[derive(Clone)]
struct Placed {
    /// Chain body (0 = base).
    body: usize,
    /// Pose of the link frame in the body frame.
    pose: Iso3,
    /// How it got there: `"chain"`, `"fixed"` or `"locked joint 'x'"`.
    via: String,
}

pub(super) fn build(urdf: &urdf_rs::Robot, opt: &UrdfOptions) -> Result<(Robot, UrdfReport)> {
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
    let mut joints_by_name: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for j in &urdf.joints {
        if joints_by_name.insert(j.name.as_str(), j).is_some() {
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
    // The user's locked positions: known joints, finite, each once.
    let mut locked_at: HashMap<&str, f64> = HashMap::new();
    for (name, q) in &opt.locked {
        let bad = |reason: String| KinError::InvalidParameter { what: "locked joint", reason };
        if !joints_by_name.contains_key(name.as_str()) {
            let mut known: Vec<&str> = joints_by_name.keys().copied().collect();
            known.sort();
            return Err(bad(format!("'{name}' is not a joint of the URDF; its joints: {}", known.join(", "))));
        }
        if !q.is_finite() {
            return Err(bad(format!("joint '{name}': position must be finite, got {q}")));
        }
        if locked_at.insert(name.as_str(), *q).is_some() {
            return Err(bad(format!("joint '{name}' is given twice")));
        }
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
    // The moving joints of the chain, in order: index + 1 is the body they move.
    let mut chain_index: HashMap<&str, usize> = HashMap::new();
    let mut mimic_warnings: Vec<String> = vec![];
    for j in &path {
        if locked_at.contains_key(j.name.as_str()) {
            continue;
        }
        let moving = match j.joint_type {
            urdf_rs::JointType::Fixed => false,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous | urdf_rs::JointType::Prismatic => true,
            ref other => {
                return Err(KinError::UnsupportedJoint { joint: j.name.clone(), kind: type_name(other) });
            }
        };
        if let (true, Some(m)) = (moving, j.mimic.as_ref()) {
            mimic_warnings.push(format!(
                "joint '{}' mimics joint '{}' (multiplier {}, offset {}); it is modelled as an independent joint, \
                 the relation not enforced (as Pinocchio's buildModelFromUrdf without mimic=True; MuJoCo couples \
                 the two by an equality constraint, which a serial chain here cannot express)",
                j.name,
                m.joint,
                m.multiplier.unwrap_or(1.0),
                m.offset.unwrap_or(0.0)
            ));
        }
        if moving {
            let k = chain_index.len() + 1;
            chain_index.insert(j.name.as_str(), k);
        }
    }
    let n = chain_index.len();
    if n == 0 {
        return Err(KinError::InvalidModel(format!(
            "the chain from '{base}' to '{tip}' has no revolute, continuous or prismatic joint"
        )));
    }
    let on_path: HashSet<&str> = path.iter().map(|j| j.name.as_str()).collect();

    // Walk the base's subtree, placing every link on a body.
    let mut report = UrdfReport {
        robot: if urdf.name.is_empty() { "urdf_robot".into() } else { urdf.name.clone() },
        base: base.to_string(),
        tip: tip.to_string(),
        clearance_geometry: opt.clearance_geometry,
        warnings: mimic_warnings,
        ..UrdfReport::default()
    };
    let mut placed: HashMap<&str, Placed> = HashMap::new();
    let mut placements: Vec<Iso3> = vec![Iso3::identity(); n];
    placed.insert(base, Placed { body: 0, pose: Iso3::identity(), via: "base".into() });
    let mut stack = vec![base];
    // Locked joints whose subtree mass is summed once the walk is done: (report index, link).
    let mut locked_roots: Vec<(usize, &str)> = vec![];
    while let Some(l) = stack.pop() {
        let here = placed[l].clone();
        for j in children.get(l).into_iter().flatten() {
            let child = j.child.link.as_str();
            let origin = here.pose * pose_to_iso(&j.origin);
            let next = if let Some(&k) = chain_index.get(j.name.as_str()) {
                placements[k - 1] = origin;
                Placed { body: k, pose: Iso3::identity(), via: "chain".into() }
            } else if j.joint_type == urdf_rs::JointType::Fixed {
                Placed { body: here.body, pose: origin, via: "fixed".into() }
            } else {
                // A joint locked: on the path by the user's choice, or any moving joint off it.
                let q = locked_at.get(j.name.as_str()).copied().unwrap_or(0.0);
                if here.body > 0 && opt.drop_locked && !on_path.contains(j.name.as_str()) {
                    report.dropped.push(DroppedSubtree {
                        joint: j.name.clone(),
                        link: child.to_string(),
                        from_link: chain_link_name(here.body, base, &chain_index, &path),
                        mass: subtree_mass(child, &links, &children),
                        reason: "hangs off the chain through a moving joint; drop_locked is set".into(),
                    });
                    continue;
                }
                let motion = locked_motion(j, q)?;
                if here.body > 0 || on_path.contains(j.name.as_str()) {
                    if j.mimic.is_some() {
                        report.warnings.push(format!(
                            "joint '{}' mimics another joint; it is locked at its own position {q}, not at the one the mimic relation gives",
                            j.name
                        ));
                    }
                    report.locked.push(LockedJoint {
                        name: j.name.clone(),
                        urdf_type: type_name(&j.joint_type),
                        position: q,
                        link: child.to_string(),
                        from_link: chain_link_name(here.body, base, &chain_index, &path),
                        on_chain: on_path.contains(j.name.as_str()),
                        mass: 0.0,
                    });
                    locked_roots.push((report.locked.len() - 1, child));
                }
                Placed { body: here.body, pose: origin * motion, via: format!("locked joint '{}'", j.name) }
            };
            placed.insert(child, next);
            stack.push(child);
        }
    }

    // Body inertias, from the links riding on each body, in URDF order.
    let mut bodies: Vec<Inertia> = vec![Inertia::zero(); n];
    let mut merged: Vec<Vec<MergedLink>> = vec![vec![]; n];
    // `<collision>` geometry of the base (0) and each body (k): primitives and meshes.
    let mut shapes: Vec<CollisionShape> = vec![];
    let mut prims: Vec<Vec<String>> = vec![vec![]; n + 1];
    let mut meshes: Vec<Vec<String>> = vec![vec![]; n + 1];
    for l in &urdf.links {
        let name = l.name.as_str();
        let Some(p) = placed.get(name) else {
            report.outside_links += 1;
            report.outside_mass += finite_mass(l);
            continue;
        };
        for (c, col) in l.collision.iter().enumerate() {
            let element = || format!("link '{name}' <collision> {}", c + 1);
            match collision::primitive(&col.geometry, element)? {
                Some(primitive) => {
                    prims[p.body].push(format!("{name}: {}", primitive.describe()));
                    shapes.push(CollisionShape {
                        body: p.body,
                        pose: p.pose * pose_to_iso(&col.origin),
                        primitive,
                        link: name.to_string(),
                    });
                }
                None => meshes[p.body].push(format!("{name}: mesh {}", mesh_file(&col.geometry))),
            }
        }
        if p.body == 0 {
            report.base_links += 1;
            report.base_mass += finite_mass(l);
            continue;
        }
        let (li, warning) = link_inertia(l)?;
        report.warnings.extend(warning);
        if let Err(why) = li.check_principal_moments() {
            report.warnings.push(format!("link '{name}': {why}; checked again on the chain body it is merged into"));
        }
        bodies[p.body - 1] = bodies[p.body - 1].combined(&li.transformed(&p.pose));
        merged[p.body - 1].push(MergedLink { name: name.to_string(), mass: li.mass, via: p.via.clone() });
    }
    for (i, link) in locked_roots {
        report.locked[i].mass = subtree_mass_placed(link, &links, &children, &placed);
    }

    let mut joints: Vec<Joint> = Vec::with_capacity(n);
    let mut chain_links: Vec<Link> = Vec::with_capacity(n);
    for j in &path {
        let Some(&k) = chain_index.get(j.name.as_str()) else { continue };
        let child = j.child.link.as_str();
        let a = &j.axis.xyz;
        let axis = Vec3::new(a[0], a[1], a[2]);
        if axis.norm() < 1e-12 {
            return Err(malformed(format!("joint '{}'", j.name), "axis is zero"));
        }
        let l = &j.limit;
        let continuous = j.joint_type == urdf_rs::JointType::Continuous;
        if !continuous && l.lower > l.upper {
            return Err(malformed(
                format!("joint '{}'", j.name),
                &format!("lower limit {} is above upper limit {}", l.lower, l.upper),
            ));
        }
        let (lower, upper) =
            if continuous || l.lower == l.upper { (f64::NEG_INFINITY, f64::INFINITY) } else { (l.lower, l.upper) };
        let kind =
            if j.joint_type == urdf_rs::JointType::Prismatic { JointKind::Prismatic } else { JointKind::Revolute };
        let limits = JointLimits {
            lower,
            upper,
            velocity: finite_or_none(l.velocity).unwrap_or(f64::INFINITY),
            acceleration: f64::INFINITY,
            effort: finite_or_none(l.effort).unwrap_or(f64::INFINITY),
        };
        let dynamics = j.dynamics.as_ref();
        let (damping, friction) = dynamics.map_or((0.0, 0.0), |d| (d.damping, d.friction));
        if !(damping.is_finite() && friction.is_finite() && damping >= 0.0 && friction >= 0.0) {
            return Err(malformed(
                format!("joint '{}'", j.name),
                &format!("<dynamics> damping {damping} and friction {friction} must be finite and non-negative"),
            ));
        }
        let body = &bodies[k - 1];
        if let Err(why) = body.validate(child) {
            let names: Vec<&str> = merged[k - 1].iter().map(|m| m.name.as_str()).collect();
            return Err(KinError::InvalidInertia {
                link: child.to_string(),
                reason: format!("{} (the chain body of links {})", inertia_reason(&why), names.join(", ")),
            });
        }
        report.joints.push(ChainJoint {
            name: j.name.clone(),
            urdf_type: type_name(&j.joint_type),
            link: child.to_string(),
            lower: lower.is_finite().then_some(lower),
            upper: upper.is_finite().then_some(upper),
            velocity: finite_or_none(l.velocity),
            effort: finite_or_none(l.effort),
            dynamics: dynamics.is_some(),
            damping,
            friction,
        });
        report.links.push(ChainLink {
            name: child.to_string(),
            mass: body.mass,
            merged: std::mem::take(&mut merged[k - 1]),
        });
        joints.push(Joint { name: j.name.clone(), kind, placement: placements[k - 1], axis, limits });
        chain_links.push(Link { name: child.to_string(), frame: Iso3::identity(), inertia_body: *body });
    }
    let tool_frame = placed[tip].pose;
    report.moving_mass = bodies.iter().map(|b| b.mass).sum();
    let mut robot = Robot::from_parts(
        report.robot.clone(),
        base,
        joints,
        chain_links,
        tip,
        tool_frame,
        opt.tool_offset,
        Vec3::new(0.0, 0.0, -9.81),
    )?;
    robot.name = report.robot.clone();
    // Clearance geometry per body (collision.rs has the rules).
    let capsules_only = opt.clearance_geometry == ClearanceGeometry::Capsules;
    let capsule_bodies: Vec<bool> =
        (0..=n).map(|b| capsules_only || prims[b].is_empty() || !meshes[b].is_empty()).collect();
    for b in 0..=n {
        if prims[b].is_empty() && meshes[b].is_empty() {
            continue;
        }
        let uses = match (capsule_bodies[b], prims[b].is_empty() || capsules_only) {
            (true, true) => "capsules",
            (true, false) => "primitives and capsules",
            (false, _) => "primitives",
        };
        report.clearance.push(ClearanceBody {
            link: if b == 0 { base.to_string() } else { report.links[b - 1].name.clone() },
            uses: uses.into(),
            primitives: std::mem::take(&mut prims[b]),
            meshes: std::mem::take(&mut meshes[b]),
        });
    }
    if !capsules_only {
        robot.collision = CollisionGeometry { shapes, capsule_bodies };
    }
    Ok((robot, report))
}

/// The file name (without its folders) of a `<mesh>` geometry, the only kind
/// [`collision::primitive`] leaves to the capsules.
fn mesh_file(g: &urdf_rs::Geometry) -> &str {
    match g {
        urdf_rs::Geometry::Mesh { filename, .. } => filename.rsplit('/').next().unwrap_or(filename),
        _ => "",
    }
}

fn inertia_reason(e: &KinError) -> String {
    match e {
        KinError::InvalidInertia { reason, .. } => reason.clone(),
        other => other.to_string(),
    }
}

fn finite_mass(l: &urdf_rs::Link) -> f64 {
    let m = l.inertial.mass.value;
    if m.is_finite() { m } else { 0.0 }
}

/// Mass of `link` and everything below it (finite masses only; nothing is checked).
fn subtree_mass(
    link: &str,
    links: &HashMap<&str, &urdf_rs::Link>,
    children: &HashMap<&str, Vec<&urdf_rs::Joint>>,
) -> f64 {
    let mut m = 0.0;
    let mut stack = vec![link];
    while let Some(l) = stack.pop() {
        m += finite_mass(links[l]);
        stack.extend(children.get(l).into_iter().flatten().map(|j| j.child.link.as_str()));
    }
    m
}

/// Mass of `link` and the links below it that were placed (a nested dropped subtree is
/// not counted twice).
fn subtree_mass_placed(
    link: &str,
    links: &HashMap<&str, &urdf_rs::Link>,
    children: &HashMap<&str, Vec<&urdf_rs::Joint>>,
    placed: &HashMap<&str, Placed>,
) -> f64 {
    let mut m = 0.0;
    let mut stack = vec![link];
    while let Some(l) = stack.pop() {
        if !placed.contains_key(l) {
            continue;
        }
        m += finite_mass(links[l]);
        stack.extend(children.get(l).into_iter().flatten().map(|j| j.child.link.as_str()));
    }
    m
}

/// The name of the chain link of `body` (the base link for body 0).
fn chain_link_name(body: usize, base: &str, chain_index: &HashMap<&str, usize>, path: &[&urdf_rs::Joint]) -> String {
    if body == 0 {
        return base.to_string();
    }
    path.iter()
        .find(|j| chain_index.get(j.name.as_str()) == Some(&body))
        .map_or_else(String::new, |j| j.child.link.clone())
}
