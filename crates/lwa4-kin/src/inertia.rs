//! Rigid-body inertial parameters: mass, centre of mass and the inertia tensor.
//!
//! An [`Inertia`] is expressed in some frame `F` (a link frame): `com` is the centre of
//! mass in `F` coordinates and `inertia` the rotational inertia about the centre of mass,
//! with axes parallel to `F`. The constructors build the uniform solids the built-in LWA4
//! uses (docs/design.md §3).

use crate::error::{KinError, Result};
use crate::math::{Iso3, Mat3, Real, Vec3, iso_rot};

/// Mass, centre of mass and inertia tensor (about the centre of mass) of one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass in kg.
    pub mass: Real,
    /// Centre of mass in the frame the inertia is expressed in, m.
    pub com: Vec3,
    /// Rotational inertia about the centre of mass, axes of that frame, kg·m².
    pub inertia: Mat3,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// A massless body (contributes nothing to the dynamics).
    pub const fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vec3::new(0.0, 0.0, 0.0),
            inertia: Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        }
    }

    /// Builds and validates an inertia (see [`Inertia::validate`]).
    pub fn new(mass: Real, com: Vec3, inertia: Mat3) -> Result<Self> {
        let i = Self { mass, com, inertia };
        i.validate("(inertia)")?;
        Ok(i)
    }

    /// A uniform solid sphere of radius `r` centred at `centre`: `I = 2/5 m r² · 1`.
    pub fn solid_sphere(mass: Real, radius: Real, centre: Vec3) -> Self {
        let i = 0.4 * mass * radius * radius;
        Self { mass, com: centre, inertia: Mat3::from_diagonal_element(i) }
    }

    /// A uniform solid cylinder of radius `r` whose axis runs from `a` to `b`:
    /// `I_axis = ½ m r²`, `I_transverse = m (3r² + L²)/12`, centre of mass at the midpoint.
    pub fn solid_cylinder(mass: Real, radius: Real, a: Vec3, b: Vec3) -> Self {
        let d = b - a;
        let len = d.norm();
        let axial = 0.5 * mass * radius * radius;
        let trans = mass * (3.0 * radius * radius + len * len) / 12.0;
        let inertia = if len > 0.0 {
            let u = d / len;
            // I = trans·(1 − uuᵀ) + axial·uuᵀ
            Mat3::identity() * trans + u * u.transpose() * (axial - trans)
        } else {
            Mat3::from_diagonal(&Vec3::new(trans, trans, axial))
        };
        Self { mass, com: (a + b) * 0.5, inertia }
    }

    /// True when the body has no mass and no rotational inertia.
    pub fn is_zero(&self) -> bool {
        self.mass == 0.0 && self.inertia.iter().all(|v| *v == 0.0)
    }

    /// Checks that the parameters are physical. A massless body with zero inertia is
    /// accepted (URDF links without `<inertial>`); otherwise the mass must be positive and
    /// finite, and the inertia tensor symmetric, positive semi-definite and its principal
    /// moments `λ₁ ≤ λ₂ ≤ λ₃` must satisfy the triangle inequality `λ₁ + λ₂ ≥ λ₃` (a real
    /// body's moments do: `λ₁ + λ₂ − λ₃ = 2 Σ m r_z² ≥ 0` about the third principal axis),
    /// both within round-off, [`Inertia::tolerance`]. A point mass (zero tensor) is physical
    /// and accepted. `link` names the body in the error.
    pub fn validate(&self, link: &str) -> Result<()> {
        let err = |reason: String| KinError::InvalidInertia { link: link.to_string(), reason };
        if !self.mass.is_finite() || self.com.iter().any(|v| !v.is_finite()) {
            return Err(err("mass and centre of mass must be finite".into()));
        }
        if self.inertia.iter().any(|v| !v.is_finite()) {
            return Err(err("inertia tensor must be finite".into()));
        }
        if self.is_zero() {
            return Ok(());
        }
        if self.mass <= 0.0 {
            return Err(err(format!("mass must be positive, got {}", self.mass)));
        }
        let asym = (self.inertia - self.inertia.transpose()).abs().max();
        if asym > 1e-9 * (1.0 + self.inertia.abs().max()) {
            return Err(err("inertia tensor is not symmetric".into()));
        }
        self.check_principal_moments().map_err(err)
    }

    /// The round-off tolerance of [`Inertia::validate`], kg·m²:
    /// `τ = ε (tr I + m ℓ²)` with `ε = 10⁻⁶` and `ℓ = 1 mm` — one part in a million of the
    /// tensor's trace, with a floor of a millionth of the inertia of the mass spread over
    /// a millimetre, so that a tensor which is zero up to noise (iCub's legs list moments
    /// of 10⁻¹⁸ kg·m² with 10⁻²¹ noise) counts as the point mass it is.
    pub fn tolerance(&self) -> Real {
        const EPS: Real = 1e-6;
        const L: Real = 1e-3;
        EPS * (self.inertia.trace().abs() + self.mass.abs() * L * L)
    }

    /// The principal moments `λ₁ ≤ λ₂ ≤ λ₃` (eigenvalues of the symmetric tensor).
    pub fn principal_moments(&self) -> [Real; 3] {
        let sym = (self.inertia + self.inertia.transpose()) * 0.5;
        let e = sym.symmetric_eigenvalues();
        let mut v = [e[0], e[1], e[2]];
        v.sort_by(|a, b| a.total_cmp(b));
        v
    }

    /// Positive semi-definite and the triangle inequality, within [`Inertia::tolerance`];
    /// the reason when not.
    pub(crate) fn check_principal_moments(&self) -> std::result::Result<(), String> {
        let [l1, l2, l3] = self.principal_moments();
        let tol = self.tolerance();
        if l1 < -tol {
            return Err(format!(
                "inertia tensor is not positive semi-definite (smallest principal moment {l1:e} kg·m², tolerance {tol:e})"
            ));
        }
        if l1 + l2 < l3 - tol {
            return Err(format!(
                "inertia tensor violates the triangle inequality: principal moments {l1:e} + {l2:e} < {l3:e} kg·m² \
                 (tolerance {tol:e}); no rigid body has these moments"
            ));
        }
        Ok(())
    }

    /// The same body expressed in frame `G`, given `g_from_f`, the pose of this inertia's
    /// frame `F` in `G`: `com_G = T com_F`, `I_G = R I_F Rᵀ`.
    pub fn transformed(&self, g_from_f: &Iso3) -> Self {
        let r = iso_rot(g_from_f);
        Self {
            mass: self.mass,
            com: g_from_f.transform_point(&self.com.into()).coords,
            inertia: r * self.inertia * r.transpose(),
        }
    }

    /// Combines two bodies expressed in the same frame (parallel-axis theorem).
    pub fn combined(&self, other: &Inertia) -> Inertia {
        let m = self.mass + other.mass;
        if m == 0.0 {
            return Inertia { mass: 0.0, com: Vec3::zeros(), inertia: self.inertia + other.inertia };
        }
        let c = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |b: &Inertia| {
            let d = b.com - c;
            b.inertia + (Mat3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        };
        Inertia { mass: m, com: c, inertia: shift(self) + shift(other) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{axis_angle, iso_from};

    #[test]
    fn cylinder_along_z_matches_textbook() {
        let c = Inertia::solid_cylinder(2.0, 0.1, Vec3::zeros(), Vec3::new(0.0, 0.0, 0.4));
        assert!((c.inertia[(2, 2)] - 0.5 * 2.0 * 0.01).abs() < 1e-15);
        assert!((c.inertia[(0, 0)] - 2.0 * (0.03 + 0.16) / 12.0).abs() < 1e-15);
        assert!((c.com.z - 0.2).abs() < 1e-15);
        c.validate("c").unwrap();
    }

    #[test]
    fn transform_then_back_is_identity() {
        let i = Inertia::solid_cylinder(1.3, 0.05, Vec3::new(0.1, 0.0, 0.0), Vec3::new(0.1, 0.3, 0.2));
        let t = iso_from(&axis_angle(&Vec3::new(1.0, 1.0, 0.0).normalize(), 0.8), &Vec3::new(0.2, -0.1, 0.5));
        let back = i.transformed(&t).transformed(&t.inverse());
        assert!((back.com - i.com).norm() < 1e-14);
        assert!((back.inertia - i.inertia).norm() < 1e-14);
        let moved = i.transformed(&t);
        assert!((moved.com - t.transform_point(&i.com.into()).coords).norm() < 1e-14);
    }

    #[test]
    fn combining_two_point_like_spheres() {
        let a = Inertia::solid_sphere(1.0, 0.01, Vec3::new(-1.0, 0.0, 0.0));
        let b = Inertia::solid_sphere(1.0, 0.01, Vec3::new(1.0, 0.0, 0.0));
        let c = a.combined(&b);
        assert_eq!(c.mass, 2.0);
        assert!(c.com.norm() < 1e-15);
        assert!((c.inertia[(1, 1)] - (2.0 + 2.0 * 0.4e-4)).abs() < 1e-12);
    }

    #[test]
    fn rejects_unphysical() {
        assert!(Inertia::new(-1.0, Vec3::zeros(), Mat3::identity()).is_err());
        assert!(Inertia::new(1.0, Vec3::zeros(), -Mat3::identity()).is_err());
        // A point mass is physical; a tensor off the triangle inequality is not.
        assert!(Inertia::new(1.0, Vec3::zeros(), Mat3::zeros()).is_ok());
        let e = Inertia::new(1.0, Vec3::zeros(), Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 2.1))).unwrap_err();
        assert!(e.to_string().contains("triangle inequality"), "{e}");
        assert!(Inertia::new(1.0, Vec3::zeros(), Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 2.0))).is_ok());
        // Within round-off of the limits: accepted; beyond: refused.
        let tiny = Mat3::from_diagonal(&Vec3::new(-1e-9, 1.0, 1.0));
        assert!(Inertia::new(1.0, Vec3::zeros(), tiny).is_ok());
        let neg = Mat3::from_diagonal(&Vec3::new(-1e-5, 1.0, 1.0));
        let e = Inertia::new(1.0, Vec3::zeros(), neg).unwrap_err();
        assert!(e.to_string().contains("positive semi-definite"), "{e}");
        assert!(Inertia::new(1.0, Vec3::zeros(), Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 2.0 + 1e-7))).is_ok());
        assert!(Inertia::new(f64::NAN, Vec3::zeros(), Mat3::identity()).is_err());
        let mut m = Mat3::identity();
        m[(0, 1)] = 0.5;
        assert!(Inertia::new(1.0, Vec3::zeros(), m).is_err());
        assert!(Inertia::new(0.0, Vec3::zeros(), Mat3::zeros()).is_ok());
    }
}
