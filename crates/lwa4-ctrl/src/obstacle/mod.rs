//! Obstacles, link segments and their distances (thesis §5.5.4).
//!
//! - `sphere.rs`: [`Sphere`] obstacles and their [`ObstacleMotion`] (static, linear,
//!   circular, samples);
//! - `segments.rs`: the links as [`LinkSegment`]s (docs/design.md §4: O0→O1, O2→O3, O4→O5,
//!   O6→tool for the LWA4), capsules of a radius;
//! - `distance.rs`: the critical point, distance, escape direction and their time
//!   derivatives for one pair ([`PairGeometry`]), via parry3d-f64.
//!
//! An [`ObstacleScene`] holds the segments of one robot and a list of spheres and updates
//! the geometry of every (segment, sphere) pair from the kinematic stages of a workspace,
//! without allocating. Pair `(i, j)` (segment i, sphere j) is at index `i · n_spheres + j`.
//!
//! The segments are computed once per robot ([`link_segments`] runs forward kinematics
//! at `q = 0`) and shared: [`ObstacleScene::with_spheres`] makes a scene of the same
//! segments with other obstacles without recomputing them (the controller's clearance
//! monitor and the simulator's recorder build theirs from the objective's scene that way),
//! and [`ObstacleScene::shared_segments`] hands them out.

mod distance;
mod segments;
mod sphere;

pub use distance::{DEGENERATE_DISTANCE, PairGeometry, fallback_direction, pair_geometry};
pub use segments::{COINCIDENT_TOLERANCE, LinkSegment, link_segments};
pub use sphere::{ObstacleMotion, Sphere};

use std::sync::Arc;

use lwa4_kin::{Robot, Workspace};

use crate::error::{Result, check_nonneg};

/// The link segments of a robot, a set of spheres and the geometry of every pair.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleScene {
    segments: Arc<[LinkSegment]>,
    spheres: Vec<Sphere>,
    link_radius: f64,
    pairs: Vec<PairGeometry>,
    dof: usize,
}

impl ObstacleScene {
    /// The scene of `robot`'s link segments (capsules of `link_radius` ≥ 0, m) and
    /// `spheres`.
    pub fn new(robot: &Robot, spheres: Vec<Sphere>, link_radius: f64) -> Result<ObstacleScene> {
        check_nonneg("link radius", link_radius)?;
        ObstacleScene::build(link_segments(robot)?.into(), robot.dof(), spheres, link_radius)
    }

    /// A scene of the same robot's link segments (shared, not recomputed) with other
    /// `spheres` and capsule radius `link_radius` (m, ≥ 0).
    pub fn with_spheres(&self, spheres: Vec<Sphere>, link_radius: f64) -> Result<ObstacleScene> {
        check_nonneg("link radius", link_radius)?;
        ObstacleScene::build(self.segments.clone(), self.dof, spheres, link_radius)
    }

    fn build(
        segments: Arc<[LinkSegment]>,
        dof: usize,
        spheres: Vec<Sphere>,
        link_radius: f64,
    ) -> Result<ObstacleScene> {
        let mut pairs = Vec::with_capacity(segments.len() * spheres.len());
        for (i, s) in segments.iter().enumerate() {
            for j in 0..spheres.len() {
                pairs.push(PairGeometry { segment: i, sphere: j, link: s.link, ..PairGeometry::default() });
            }
        }
        Ok(ObstacleScene { segments, spheres, link_radius, pairs, dof })
    }

    /// The link segments.
    pub fn segments(&self) -> &[LinkSegment] {
        &self.segments
    }

    /// The link segments as a shared handle (cloning it copies no segment).
    pub fn shared_segments(&self) -> &Arc<[LinkSegment]> {
        &self.segments
    }

    /// The obstacles.
    pub fn spheres(&self) -> &[Sphere] {
        &self.spheres
    }

    /// Capsule radius of every link, m.
    pub fn link_radius(&self) -> f64 {
        self.link_radius
    }

    /// Number of joints of the robot the scene was built for.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Geometry of every pair, from the last [`ObstacleScene::update`]; pair `(i, j)` at
    /// index `i · n_spheres + j`.
    pub fn pairs(&self) -> &[PairGeometry] {
        &self.pairs
    }

    /// `(link, sphere)` of every pair, in the order of [`ObstacleScene::pairs`].
    pub fn pair_labels(&self) -> Vec<(usize, usize)> {
        self.pairs.iter().map(|p| (p.link, p.sphere)).collect()
    }

    /// Smallest signed distance over all pairs (`+∞` without obstacles), m.
    pub fn min_clearance(&self) -> f64 {
        self.pairs.iter().map(|p| p.distance).fold(f64::INFINITY, f64::min)
    }

    /// Updates every pair from the position and velocity stages in `ws` at time `t`.
    pub fn update(&mut self, ws: &Workspace, t: f64) {
        let ns = self.spheres.len();
        for (i, seg) in self.segments.iter().enumerate() {
            let (a, b) = seg.world_endpoints(ws);
            let (ad, bd) = seg.world_velocities(ws, &a, &b);
            for (j, sph) in self.spheres.iter().enumerate() {
                let (c, cd) = sph.state(t);
                let mut p = pair_geometry(&a, &b, &ad, &bd, &c, &cd, self.link_radius, sph.radius());
                p.segment = i;
                p.sphere = j;
                p.link = seg.link;
                self.pairs[i * ns + j] = p;
            }
        }
    }
}
