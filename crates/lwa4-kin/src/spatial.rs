//! Spatial (6-D) vectors in world coordinates, taken about the world origin.
//!
//! The dynamics algorithms follow Featherstone, *Rigid Body Dynamics Algorithms*
//! (Springer 2008), ch. 2–3, written in world ("base") coordinates: every motion vector
//! `(ω, v)` gives the angular velocity and the velocity of the body point that is momentarily
//! at the world origin; every force vector `(n, f)` gives the moment about the world origin
//! and the force. A joint's motion subspace `S` is then a constant of the body it moves,
//! and its time derivative is simply `Ṡ = v × S` (Featherstone eq. 2.45), which keeps the
//! forward passes short and free of frame changes.

use crate::math::{Mat3, Real, Vec3};

/// A spatial motion vector (velocity, acceleration or joint axis) about the world origin.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Motion {
    /// Angular part ω.
    pub w: Vec3,
    /// Linear part: velocity of the body point at the world origin.
    pub v: Vec3,
}

/// A spatial force vector about the world origin.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Force {
    /// Moment about the world origin.
    pub n: Vec3,
    /// Linear force.
    pub f: Vec3,
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Motion = Motion { w: Vec3::new(0.0, 0.0, 0.0), v: Vec3::new(0.0, 0.0, 0.0) };

    /// `self · s`, scaled.
    #[inline]
    pub fn scaled(&self, s: Real) -> Motion {
        Motion { w: self.w * s, v: self.v * s }
    }

    /// Sum of two motions.
    #[inline]
    pub fn add(&self, o: &Motion) -> Motion {
        Motion { w: self.w + o.w, v: self.v + o.v }
    }

    /// Motion cross product `self ×ₘ m = (ω × m_ω, ω × m_v + v × m_ω)`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion { w: self.w.cross(&m.w), v: self.w.cross(&m.v) + self.v.cross(&m.w) }
    }

    /// Force cross product `self ×* f = (ω × n + v × f, ω × f)`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force { n: self.w.cross(&f.n) + self.v.cross(&f.f), f: self.w.cross(&f.f) }
    }

    /// Power pairing `m · f = ω·n + v·f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> Real {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }

    /// Classical velocity of the body point at world position `p`: `v + ω × p`.
    #[inline]
    pub fn point_velocity(&self, p: &Vec3) -> Vec3 {
        self.v + self.w.cross(p)
    }
}

impl Force {
    /// The zero force.
    pub const ZERO: Force = Force { n: Vec3::new(0.0, 0.0, 0.0), f: Vec3::new(0.0, 0.0, 0.0) };

    /// Accumulates `o` into `self`.
    #[inline]
    pub fn add_assign(&mut self, o: &Force) {
        self.n += o.n;
        self.f += o.f;
    }
}

/// A rigid body's spatial inertia about the world origin: mass `m`, first moment
/// `h = m c` and rotational inertia `I_O = I_c + m(|c|² 1 − c cᵀ)` about the origin.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SpatialInertia {
    /// Mass, kg.
    pub m: Real,
    /// First moment of mass `m c`, kg·m.
    pub h: Vec3,
    /// Rotational inertia about the world origin, kg·m².
    pub i: Mat3,
}

impl SpatialInertia {
    /// Spatial inertia of a body of mass `m` with centre of mass `c` (world) and
    /// rotational inertia `ic` about the centre of mass (world axes).
    #[inline]
    pub fn from_com(m: Real, c: &Vec3, ic: &Mat3) -> SpatialInertia {
        let i = ic + (Mat3::from_diagonal_element(c.norm_squared()) - c * c.transpose()) * m;
        SpatialInertia { m, h: c * m, i }
    }

    /// Momentum of a body moving with `v`: `(I_O ω + h × v, m v − h × ω)`.
    #[inline]
    pub fn apply(&self, v: &Motion) -> Force {
        Force { n: self.i * v.w + self.h.cross(&v.v), f: v.v * self.m - self.h.cross(&v.w) }
    }

    /// Sum of two inertias (both about the world origin).
    #[inline]
    pub fn add(&self, o: &SpatialInertia) -> SpatialInertia {
        SpatialInertia { m: self.m + o.m, h: self.h + o.h, i: self.i + o.i }
    }
}
