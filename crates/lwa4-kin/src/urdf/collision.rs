//! The URDF's `<collision>` primitives, as link geometry for clearances.
//!
//! Every `<collision>` of a link that rides on a chain body (or on the base) is read: the
//! primitives — `<sphere>`, `<box>`, `<cylinder>`, `<capsule>` — become
//! [`CollisionShape`]s fixed in that body, with their pose in the body frame; a `<mesh>` is
//! referenced, never opened. [`CollisionGeometry`] holds them with, per body, whether
//! the body also keeps its *capsules* (the link segments between link frames, of the
//! scene's link radius, `lwa4_ctrl::obstacle`):
//!
//! | the links merged into body k have | clearances of body k use |
//! |---|---|
//! | primitives only | the primitives |
//! | primitives and meshes | the primitives, and the capsules in place of the meshes |
//! | meshes only, or no `<collision>` | the capsules |
//!
//! The choice is one setting, [`ClearanceGeometry`] (`"primitives"`, the default, or
//! `"capsules"`: every body uses its capsules and no primitive is kept), written once as
//! [`UrdfOptions::clearance_geometry`](super::UrdfOptions::clearance_geometry) and read
//! by the scenario's robot, the CLI and Python alike. The loader's report says per body
//! what is used ([`ClearanceBody`](super::report::ClearanceBody)). A robot not read from a
//! URDF (the built-in LWA4, a DH table) has no primitives: capsules everywhere.
//!
//! Shape frames follow URDF: a cylinder's and a capsule's axis is the shape frame's `z`
//! (a capsule's `length` is its cylindrical part, the distance between the centres of its
//! end spheres, as SDFormat defines it), a box is centred on the frame origin.

use serde::{Deserialize, Serialize};

use crate::bounds::MAX_LENGTH;
use crate::error::{KinError, Result};
use crate::math::Iso3;

/// Which link geometry clearances use, for a robot read from a URDF (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ClearanceGeometry {
    /// The URDF's `<collision>` primitives where a body has them, capsules elsewhere.
    #[default]
    Primitives,
    /// The capsules of every body (the segments between link frames); primitives ignored.
    Capsules,
}

/// A convex primitive in its shape frame (URDF conventions, module docs), m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Primitive {
    /// A ball of `radius` centred on the origin.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// A box of side lengths `size` centred on the origin.
    Box {
        /// Side lengths along x, y, z, m.
        size: [f64; 3],
    },
    /// A cylinder of `radius` and `length` along z, centred on the origin.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Length along z, m.
        length: f64,
    },
    /// A capsule: the points within `radius` of the segment of `length` along z centred
    /// on the origin.
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Length of the cylindrical part (between the end spheres' centres), m.
        length: f64,
    },
}

impl Primitive {
    /// The kind's name as the URDF writes it: `"sphere"`, `"box"`, `"cylinder"`, `"capsule"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Primitive::Sphere { .. } => "sphere",
            Primitive::Box { .. } => "box",
            Primitive::Cylinder { .. } => "cylinder",
            Primitive::Capsule { .. } => "capsule",
        }
    }

    /// A short description, e.g. `"cylinder r 0.06 l 0.3"`.
    pub fn describe(&self) -> String {
        let kind = self.kind();
        match *self {
            Primitive::Sphere { radius } => format!("{kind} r {radius}"),
            Primitive::Box { size } => format!("{kind} {} {} {}", size[0], size[1], size[2]),
            Primitive::Cylinder { radius, length } | Primitive::Capsule { radius, length } => {
                format!("{kind} r {radius} l {length}")
            }
        }
    }

    /// Checks the dimensions: finite, positive (a capsule's length may be 0: a ball) and
    /// within [`MAX_LENGTH`]; the reason when not.
    pub fn check(&self) -> std::result::Result<(), String> {
        let (dims, zero_ok): (Vec<(&str, f64)>, &[&str]) = match *self {
            Primitive::Sphere { radius } => (vec![("radius", radius)], &[]),
            Primitive::Box { size } => (vec![("size x", size[0]), ("size y", size[1]), ("size z", size[2])], &[]),
            Primitive::Cylinder { radius, length } => (vec![("radius", radius), ("length", length)], &[]),
            Primitive::Capsule { radius, length } => (vec![("radius", radius), ("length", length)], &["length"]),
        };
        for (what, v) in dims {
            let ok = v.is_finite() && v <= MAX_LENGTH && (v > 0.0 || (v == 0.0 && zero_ok.contains(&what)));
            if !ok {
                return Err(format!(
                    "{} {what} must be finite, positive and at most {MAX_LENGTH} m, got {v}",
                    self.kind()
                ));
            }
        }
        Ok(())
    }
}

/// A collision primitive fixed in one chain body.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionShape {
    /// The body it is fixed in: 0 = the base, k = the body moved by joint k.
    pub body: usize,
    /// Pose of the shape frame in the body frame `B_body` (the base frame for body 0).
    pub pose: Iso3,
    /// The shape.
    pub primitive: Primitive,
    /// The URDF link whose `<collision>` it is.
    pub link: String,
}

/// The link geometry clearances use (module docs): the primitives, and per body whether
/// its capsules are used too. Empty (the default): capsules everywhere.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CollisionGeometry {
    /// Every primitive, in URDF order.
    pub shapes: Vec<CollisionShape>,
    /// Per body 0..=n: true when the body's capsules are used (no primitive, or a mesh
    /// beside them). Empty means true for every body.
    pub capsule_bodies: Vec<bool>,
}

impl CollisionGeometry {
    /// True when body `k` (0 = base) uses its capsules.
    pub fn uses_capsules(&self, body: usize) -> bool {
        self.capsule_bodies.get(body).copied().unwrap_or(true)
    }

    /// True when there are no primitives (capsules everywhere).
    pub fn is_capsules_only(&self) -> bool {
        self.shapes.is_empty()
    }
}

/// The primitive of a URDF geometry (`None` for a mesh), checked; `element` names the
/// `<collision>` in the error.
pub(super) fn primitive(g: &urdf_rs::Geometry, element: impl FnOnce() -> String) -> Result<Option<Primitive>> {
    let p = match g {
        urdf_rs::Geometry::Sphere { radius } => Primitive::Sphere { radius: *radius },
        urdf_rs::Geometry::Box { size } => Primitive::Box { size: [size[0], size[1], size[2]] },
        urdf_rs::Geometry::Cylinder { radius, length } => Primitive::Cylinder { radius: *radius, length: *length },
        urdf_rs::Geometry::Capsule { radius, length } => Primitive::Capsule { radius: *radius, length: *length },
        urdf_rs::Geometry::Mesh { .. } => return Ok(None),
    };
    p.check().map_err(|reason| KinError::MalformedUrdf { element: element(), reason })?;
    Ok(Some(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dimensions_are_checked() {
        assert!(Primitive::Sphere { radius: 0.1 }.check().is_ok());
        assert!(Primitive::Capsule { radius: 0.1, length: 0.0 }.check().is_ok());
        let e = Primitive::Cylinder { radius: 0.1, length: 0.0 }.check().unwrap_err();
        assert!(e.contains("cylinder length"), "{e}");
        let e = Primitive::Box { size: [0.1, f64::NAN, 0.1] }.check().unwrap_err();
        assert!(e.contains("box size y"), "{e}");
        assert!(Primitive::Sphere { radius: -1.0 }.check().is_err());
        assert!(Primitive::Sphere { radius: 2.0 * MAX_LENGTH }.check().is_err());
    }
}
