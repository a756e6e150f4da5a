//! The robot model: an immutable description of a serial chain.
//!
//! Like Pinocchio's `Model`, a [`Robot`] holds only constants; every result and every
//! scratch buffer lives in a [`crate::Workspace`] built from it.
//!
//! # Frames
//!
//! Frame `0` is the base (the chain's base link, which is the world). Link `k` (1 ≤ k ≤ n)
//! is the body moved by joint `k`. Each link has two frames:
//!
//! - the **body frame** `B_k`: `B_k = B_{k−1} · placement_k · motion_k(q_k)`, where
//!   `placement_k` is the joint's pose in the parent body frame at `q_k = 0` and
//!   `motion_k` rotates about (revolute) or slides along (prismatic) the unit `axis_k`
//!   through the body origin. For a URDF this is the child link's frame.
//! - the **link frame** `L_k = B_k · frame_k`, the frame a user reads off
//!   ([`crate::link_poses`]) and in which inertias and the tool offset are given. For a
//!   URDF `frame_k` is the identity. For a DH table `L_k` is DH frame `k` (origin `O_k`),
//!   with `frame_k = Tx(a_k)`.
//!
//! The **tool point** is fixed on link `n`: `P = B_n · tool_frame · tool_offset`. For a
//! URDF `tool_frame` is the tip link's pose in `B_n` (fixed joints merged), for a DH table
//! it is `frame_n` (DH frame `n`); `tool_offset` is given in that frame.

use crate::aba::AbaLink;
use crate::bounds::{MAX_GRAVITY, MAX_INERTIA, MAX_LENGTH, MAX_MASS, first_beyond};
use crate::error::{KinError, Result, check_finite};
use crate::inertia::Inertia;
use crate::math::{Iso3, Mat3, Real, Vec3, iso_rot};

/// The kind of a moving joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation about the axis, `q` in rad (URDF `revolute` and `continuous`).
    Revolute,
    /// Translation along the axis, `q` in m.
    Prismatic,
}

/// Joint limits. Unbounded limits are infinite.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: Real,
    /// Upper position limit (rad or m).
    pub upper: Real,
    /// Speed limit |q̇| (rad/s or m/s).
    pub velocity: Real,
    /// Acceleration limit |q̈| (rad/s² or m/s²). URDF has no such attribute, so a loaded
    /// URDF gives `∞`; the built-in LWA4's are [`crate::lwa4::LWA4_ACCELERATION_LIMITS`].
    /// Only enforced limits use it (`lwa4_ctrl::limits`).
    #[serde(default = "unbounded")]
    pub acceleration: Real,
    /// Effort limit |τ| (N·m or N).
    pub effort: Real,
}

fn unbounded() -> Real {
    Real::INFINITY
}

impl Default for JointLimits {
    fn default() -> Self {
        Self::UNLIMITED
    }
}

impl JointLimits {
    /// No limit at all.
    pub const UNLIMITED: JointLimits = JointLimits {
        lower: Real::NEG_INFINITY,
        upper: Real::INFINITY,
        velocity: Real::INFINITY,
        acceleration: Real::INFINITY,
        effort: Real::INFINITY,
    };

    /// True when both position limits are finite.
    pub fn has_position_limits(&self) -> bool {
        self.lower.is_finite() && self.upper.is_finite()
    }

    fn validate(&self, joint: &str) -> Result<()> {
        let bad = |reason: String| KinError::InvalidParameter {
            what: "joint limits",
            reason: format!("joint '{joint}': {reason}"),
        };
        if [self.lower, self.upper, self.velocity, self.acceleration, self.effort].iter().any(|x| x.is_nan()) {
            return Err(bad("limits must not be NaN".into()));
        }
        if self.lower > self.upper {
            return Err(bad(format!("lower {} > upper {}", self.lower, self.upper)));
        }
        if self.velocity < 0.0 || self.effort < 0.0 || self.acceleration < 0.0 {
            return Err(bad("velocity, acceleration and effort limits must be non-negative".into()));
        }
        Ok(())
    }
}

/// A moving joint of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name (URDF name, or `joint_k` for DH tables).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Pose of the joint frame in the parent body frame at `q = 0`.
    pub placement: Iso3,
    /// Unit joint axis in the joint (= body) frame.
    pub axis: Vec3,
    /// Position, velocity and effort limits.
    pub limits: JointLimits,
}

/// A link (body) moved by one joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Link name.
    pub name: String,
    /// Pose of the link frame `L_k` in the body frame `B_k`.
    pub frame: Iso3,
    /// Inertia expressed in the body frame `B_k` (internal; see [`Robot::inertia`]).
    pub(crate) inertia_body: Inertia,
}

/// An immutable serial-chain robot model. See the [module docs](self) for frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    pub(crate) name: String,
    pub(crate) base_name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) links: Vec<Link>,
    pub(crate) tool_name: String,
    pub(crate) tool_frame: Iso3,
    pub(crate) tool_offset: Vec3,
    pub(crate) gravity: Vec3,
    // Caches derived from the fields above (kept in sync by `refresh`).
    pub(crate) cache: Vec<JointCache>,
    pub(crate) tool_point_body: Vec3,
    /// Per-link constants of the articulated-body algorithm, from the inertias (kept in
    /// sync by `refresh_inertias`).
    pub(crate) aba: Vec<AbaLink>,
    /// The URDF's collision primitives for clearances (empty: capsules everywhere).
    pub(crate) collision: crate::urdf::CollisionGeometry,
}

/// The fields [`Robot::assemble`] checks and assembles (everything but the caches).
pub(crate) struct Parts {
    pub(crate) name: String,
    pub(crate) base_name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) links: Vec<Link>,
    pub(crate) tool_name: String,
    pub(crate) tool_frame: Iso3,
    pub(crate) tool_offset: Vec3,
    pub(crate) gravity: Vec3,
}

/// What [`Robot::assemble`] does with a joint axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Axes {
    /// Divide it by its norm (the loaders: any non-zero axis).
    Normalise,
    /// Keep it bit for bit; it must be a unit vector within [`crate::state::UNIT_TOLERANCE`].
    Exact,
}

/// Per-joint constants of the forward-kinematics pass, precomputed from the placement
/// `(P, t)` and the unit axis `a` (with `K = [a]×`), so that Rodrigues' formula (thesis
/// eq. 3.6) folds into the placement:
/// `P · Rot(a, q) = P + sin q · (P K) + (1 − cos q) · (P K²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointCache {
    /// Placement rotation `P`.
    pub(crate) rot: Mat3,
    /// Placement translation `t`.
    pub(crate) trans: Vec3,
    /// The axis in the parent body frame, `P a`.
    pub(crate) axis: Vec3,
    /// `P K`.
    pub(crate) pk: Mat3,
    /// `P K²`.
    pub(crate) pk2: Mat3,
    /// Rotation of the link frame in the body frame (`frame_k`).
    pub(crate) frame_rot: Mat3,
    /// Translation of the link frame in the body frame.
    pub(crate) frame_trans: Vec3,
    /// The same constants, packed row by row for the forward-kinematics kernel.
    pub(crate) fk: crate::fk::FkJoint,
}

impl Robot {
    /// Assembles a robot from joints and links (one link per joint, link `k` moved by
    /// joint `k`). Checks axes, limits and inertias, and that every length, mass, inertia
    /// and the gravity are within [`crate::bounds`]. This is what the DH and URDF loaders
    /// call; most users want [`Robot::lwa4`], [`Robot::from_dh`] or [`Robot::from_urdf_str`].
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        name: impl Into<String>,
        base_name: impl Into<String>,
        joints: Vec<Joint>,
        links: Vec<Link>,
        tool_name: impl Into<String>,
        tool_frame: Iso3,
        tool_offset: Vec3,
        gravity: Vec3,
    ) -> Result<Robot> {
        let parts = Parts {
            name: name.into(),
            base_name: base_name.into(),
            joints,
            links,
            tool_name: tool_name.into(),
            tool_frame,
            tool_offset,
            gravity,
        };
        Robot::assemble(parts, Axes::Normalise)
    }

    /// [`Robot::from_parts`]'s checks and assembly. `axes` says whether a joint axis is
    /// normalised (a loader's) or must already be a unit vector and is kept bit for bit
    /// ([`Robot::from_state`]: dividing a unit vector by its computed norm can move it by
    /// an ulp, which would make a restored model differ from the one saved).
    pub(crate) fn assemble(parts: Parts, axes: Axes) -> Result<Robot> {
        let Parts { name, base_name, joints, links, tool_name, tool_frame, tool_offset, gravity } = parts;
        if joints.is_empty() {
            return Err(KinError::InvalidModel("the chain has no moving joint".into()));
        }
        if joints.len() != links.len() {
            return Err(KinError::InvalidModel(format!("{} joints but {} links", joints.len(), links.len())));
        }
        let mut joints = joints;
        for j in &mut joints {
            let n = j.axis.norm();
            if !n.is_finite() || n < 1e-12 {
                return Err(KinError::InvalidParameter {
                    what: "joint axis",
                    reason: format!("joint '{}' has a zero or non-finite axis", j.name),
                });
            }
            match axes {
                Axes::Normalise => j.axis /= n,
                Axes::Exact if (n - 1.0).abs() > crate::state::UNIT_TOLERANCE => {
                    return Err(KinError::InvalidParameter {
                        what: "joint axis",
                        reason: format!("joint '{}': a saved axis must be a unit vector, its norm is {n}", j.name),
                    });
                }
                Axes::Exact => {}
            }
            j.limits.validate(&j.name)?;
            check_iso("joint placement", &j.placement)?;
        }
        for l in &links {
            l.inertia_body.validate(&l.name)?;
            check_iso("link frame", &l.frame)?;
        }
        check_iso("tool frame", &tool_frame)?;
        check_finite("tool offset", tool_offset.as_slice())?;
        check_finite("gravity", gravity.as_slice())?;
        for j in &joints {
            check_length("joint placement", &j.name, j.placement.translation.vector.as_slice())?;
        }
        for l in &links {
            check_length("link frame", &l.name, l.frame.translation.vector.as_slice())?;
            check_inertia_bounds(&l.name, &l.inertia_body)?;
        }
        check_length("tool frame", "tool", tool_frame.translation.vector.as_slice())?;
        check_length("tool offset", "tool", tool_offset.as_slice())?;
        check_gravity(&gravity)?;
        let mut r = Robot {
            name,
            base_name,
            joints,
            links,
            tool_name,
            tool_frame,
            tool_offset,
            gravity,
            cache: vec![],
            tool_point_body: Vec3::zeros(),
            aba: vec![],
            collision: crate::urdf::CollisionGeometry::default(),
        };
        r.refresh();
        Ok(r)
    }

    fn refresh(&mut self) {
        self.cache = self
            .joints
            .iter()
            .zip(&self.links)
            .map(|(j, l)| {
                let rot = iso_rot(&j.placement);
                let k = j.axis.cross_matrix();
                let (trans, axis, pk, pk2) = (j.placement.translation.vector, rot * j.axis, rot * k, rot * k * k);
                JointCache {
                    rot,
                    trans,
                    axis,
                    pk,
                    pk2,
                    frame_rot: iso_rot(&l.frame),
                    frame_trans: l.frame.translation.vector,
                    fk: crate::fk::FkJoint::new(j.kind, &rot, &trans, &axis, &pk, &pk2),
                }
            })
            .collect();
        self.tool_point_body = self.tool_frame.transform_point(&self.tool_offset.into()).coords;
        self.refresh_inertias();
    }

    /// Recomputes the caches derived from the link inertias (after any of them changed).
    fn refresh_inertias(&mut self) {
        self.aba = self.links.iter().map(|l| AbaLink::new(&l.inertia_body)).collect();
    }

    /// Number of joints `n` (degrees of freedom).
    #[inline]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Robot name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The link geometry for clearances: the URDF's `<collision>` primitives per body
    /// (empty for a robot not read from a URDF, or read with
    /// [`ClearanceGeometry::Capsules`](crate::urdf::ClearanceGeometry): capsules everywhere).
    pub fn collision(&self) -> &crate::urdf::CollisionGeometry {
        &self.collision
    }

    /// Name of the base link (frame 0).
    pub fn base_name(&self) -> &str {
        &self.base_name
    }

    /// Name of the frame the tool point is attached to (the URDF tip link).
    pub fn tool_name(&self) -> &str {
        &self.tool_name
    }

    /// The joints, in chain order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The links, in chain order (`links()[k−1]` is link `k`).
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Joint names in chain order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Link names: the base first, then link 1..n.
    pub fn link_names(&self) -> Vec<String> {
        std::iter::once(self.base_name.clone()).chain(self.links.iter().map(|l| l.name.clone())).collect()
    }

    /// Gravity vector in the base frame, m/s² (default (0, 0, −9.81)).
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }

    /// Sets gravity (m/s², base frame).
    pub fn set_gravity(&mut self, g: Vec3) -> Result<()> {
        check_finite("gravity", g.as_slice())?;
        check_gravity(&g)?;
        self.gravity = g;
        Ok(())
    }

    /// True when joint `c` (0-based) is revolute.
    #[inline]
    pub fn is_revolute(&self, c: usize) -> bool {
        self.joints[c].kind == JointKind::Revolute
    }

    /// Limits of every joint.
    pub fn limits(&self) -> Vec<JointLimits> {
        self.joints.iter().map(|j| j.limits).collect()
    }

    /// Sets the limits of joint `c` (0-based), checked by [`Robot::check_limits`].
    pub fn set_limits(&mut self, c: usize, limits: JointLimits) -> Result<()> {
        self.check_limits(c, &limits)?;
        self.joints[c].limits = limits;
        Ok(())
    }

    /// Checks `limits` as [`Robot::set_limits`] would for joint `c` (0-based) without
    /// setting them: `c` a joint, no NaN, `lower ≤ upper`, magnitudes `≥ 0`.
    pub fn check_limits(&self, c: usize, limits: &JointLimits) -> Result<()> {
        self.check_joint(c)?;
        limits.validate(&self.joints[c].name)
    }

    /// Inertia of link `k` (1 ≤ k ≤ n), expressed in its link frame `L_k`.
    pub fn inertia(&self, k: usize) -> Result<Inertia> {
        self.check_link(k)?;
        let l = &self.links[k - 1];
        Ok(l.inertia_body.transformed(&l.frame.inverse()))
    }

    /// Sets the inertia of link `k` (1 ≤ k ≤ n), given in its link frame `L_k`.
    pub fn set_inertia(&mut self, k: usize, inertia: Inertia) -> Result<()> {
        self.check_link(k)?;
        let l = &mut self.links[k - 1];
        inertia.validate(&l.name)?;
        check_inertia_bounds(&l.name, &inertia)?;
        l.inertia_body = inertia.transformed(&l.frame);
        self.refresh_inertias();
        Ok(())
    }

    /// Total mass of the moving links, kg.
    pub fn total_mass(&self) -> Real {
        self.links.iter().map(|l| l.inertia_body.mass).sum()
    }

    /// Returns a copy with every link mass and inertia scaled by `factor` (robustness
    /// studies: a plant heavier or lighter than the controller's model).
    pub fn with_scaled_masses(&self, factor: Real) -> Result<Robot> {
        if !factor.is_finite() || factor <= 0.0 {
            return Err(KinError::InvalidParameter {
                what: "mass scale",
                reason: format!("must be positive and finite, got {factor}"),
            });
        }
        let mut r = self.clone();
        for l in &mut r.links {
            l.inertia_body.mass *= factor;
            l.inertia_body.inertia *= factor;
            check_inertia_bounds(&l.name, &l.inertia_body).map_err(|e| KinError::InvalidParameter {
                what: "mass scale",
                reason: format!("{factor} takes a link beyond the bounds of lwa4_kin::bounds: {e}"),
            })?;
        }
        r.refresh_inertias();
        Ok(r)
    }

    /// Tool offset, in the tool frame (the tip link, or DH frame n).
    pub fn tool_offset(&self) -> Vec3 {
        self.tool_offset
    }

    /// Sets the tool offset (m, in the tool frame).
    pub fn set_tool_offset(&mut self, offset: Vec3) -> Result<()> {
        check_finite("tool offset", offset.as_slice())?;
        check_length("tool offset", "tool", offset.as_slice())?;
        self.tool_offset = offset;
        self.refresh();
        Ok(())
    }

    /// Pose of the tool frame in the body frame of link n.
    pub fn tool_frame(&self) -> Iso3 {
        self.tool_frame
    }

    /// Tool point in the body frame `B_n` of the last link.
    pub fn tool_point_body(&self) -> Vec3 {
        self.tool_point_body
    }

    /// Checks a joint index: `0..n`, else [`KinError::InvalidModel`] ("joint index 7 out
    /// of range (0..7)"). Every call taking a joint index checks it with this.
    pub fn check_joint(&self, c: usize) -> Result<()> {
        if c >= self.dof() {
            return Err(KinError::InvalidModel(format!("joint index {c} out of range (0..{})", self.dof())));
        }
        Ok(())
    }

    pub(crate) fn check_link(&self, k: usize) -> Result<()> {
        if k == 0 || k > self.dof() {
            return Err(KinError::InvalidModel(format!("link index {k} out of range (1..={})", self.dof())));
        }
        Ok(())
    }

    /// Index (`0..n`) of the joint called `name`, else [`KinError::InvalidModel`] listing
    /// the known joints.
    pub fn joint_index(&self, name: &str) -> Result<usize> {
        self.joints.iter().position(|j| j.name == name).ok_or_else(|| {
            KinError::InvalidModel(format!("unknown joint '{name}'; known joints: {}", self.joint_names().join(", ")))
        })
    }

    /// Index (0 = base, k = link k) of the link called `name`.
    pub fn link_index(&self, name: &str) -> Result<usize> {
        if name == self.base_name {
            return Ok(0);
        }
        self.links
            .iter()
            .position(|l| l.name == name)
            .map(|i| i + 1)
            .ok_or_else(|| KinError::UnknownLink { name: name.into(), known: self.link_names().join(", ") })
    }
}

fn check_iso(what: &'static str, iso: &Iso3) -> Result<()> {
    check_finite(what, iso.translation.vector.as_slice())?;
    check_finite(what, iso.rotation.coords.as_slice())
}

/// A length of the model (`what` of `name`) within [`MAX_LENGTH`], else
/// [`KinError::InvalidParameter`].
fn check_length(what: &'static str, name: &str, v: &[f64]) -> Result<()> {
    match first_beyond(v, MAX_LENGTH) {
        Some((i, x)) => Err(KinError::InvalidParameter {
            what,
            reason: format!(
                "'{name}': component {i} is {x:e} m, beyond ±{MAX_LENGTH:e} m (lwa4_kin::bounds::MAX_LENGTH)"
            ),
        }),
        None => Ok(()),
    }
}

/// Gravity within [`MAX_GRAVITY`] per component.
fn check_gravity(g: &Vec3) -> Result<()> {
    match first_beyond(g.as_slice(), MAX_GRAVITY) {
        Some((i, x)) => Err(KinError::InvalidParameter {
            what: "gravity",
            reason: format!(
                "component {i} is {x:e} m/s², beyond ±{MAX_GRAVITY:e} m/s² (lwa4_kin::bounds::MAX_GRAVITY)"
            ),
        }),
        None => Ok(()),
    }
}

/// Mass, centre of mass and inertia of link `link` within [`crate::bounds`], else
/// [`KinError::InvalidInertia`].
fn check_inertia_bounds(link: &str, i: &Inertia) -> Result<()> {
    let err = |reason: String| KinError::InvalidInertia { link: link.to_string(), reason };
    if i.mass.is_nan() || i.mass.abs() > MAX_MASS {
        return Err(err(format!("mass {:e} kg is beyond {MAX_MASS:e} kg (lwa4_kin::bounds::MAX_MASS)", i.mass)));
    }
    if let Some((k, x)) = first_beyond(i.com.as_slice(), MAX_LENGTH) {
        return Err(err(format!(
            "centre of mass component {k} is {x:e} m, beyond ±{MAX_LENGTH:e} m (lwa4_kin::bounds::MAX_LENGTH)"
        )));
    }
    if let Some((_, x)) = first_beyond(i.inertia.as_slice(), MAX_INERTIA) {
        return Err(err(format!(
            "inertia entry {x:e} kg·m² is beyond ±{MAX_INERTIA:e} kg·m² (lwa4_kin::bounds::MAX_INERTIA)"
        )));
    }
    Ok(())
}
