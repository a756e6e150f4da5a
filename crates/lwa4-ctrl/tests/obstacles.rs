//! Obstacles: the LWA4's link segments and their attribution, distances against parry's
//! shape queries, the thesis's eqs. 5.41–5.48 transcribed directly, and the bounded escape
//! when an obstacle touches or intersects a link.

mod common;

use common::{Rng, assert_close_vec, lwa4_setup};
use lwa4_ctrl::obstacle::{fallback_direction, pair_geometry};
use lwa4_ctrl::{EscapeLaw, Objective, ObstacleScene, Obstacles, Sphere, evaluate_at, link_segments};
use lwa4_kin::math::Vec3;
use lwa4_kin::{Robot, Workspace};
use nalgebra::DVector;
use parry3d_f64::math::{Pose, Vector as PVec};
use parry3d_f64::shape::{Ball, Capsule};

fn p(v: &Vec3) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

#[test]
fn lwa4_segments_are_the_design_links() {
    let robot = Robot::lwa4();
    let segs = link_segments(&robot).unwrap();
    let got: Vec<(usize, usize, Option<usize>)> = segs.iter().map(|s| (s.link, s.from_frame, s.to_frame)).collect();
    // O0→O1 on link 1, O2→O3 on link 3, O4→O5 on link 5, O7 (= O6)→tool on link 7.
    assert_eq!(got, vec![(1, 0, Some(1)), (3, 2, Some(3)), (5, 4, Some(5)), (7, 7, None)]);
    let lengths: Vec<f64> = segs.iter().map(|s| s.length).collect();
    for (l, e) in lengths.iter().zip([0.3, 0.328, 0.317248, 0.0757]) {
        assert!((l - e).abs() < 1e-12);
    }
    // World endpoints at q0 are the DH origins and the tool point.
    let mut ws = Workspace::new(&robot);
    let poses = lwa4_kin::link_poses(&robot, &mut ws, &lwa4_kin::LWA4_Q0).unwrap().to_vec();
    let tool = ws.tool;
    let o = |k: usize| poses[k].translation.vector;
    let expect = [(o(0), o(1)), (o(2), o(3)), (o(4), o(5)), (o(6), tool)];
    for (s, (a, b)) in segs.iter().zip(expect) {
        let (wa, wb) = s.world_endpoints(&ws);
        assert!((wa - a).norm() < 1e-12 && (wb - b).norm() < 1e-12, "{}", s.label());
    }
}

#[test]
fn a_point_on_the_upper_arm_has_the_same_jacobian_on_link_2_and_3() {
    let (robot, mut ws, mut rng) = lwa4_setup(30);
    for _ in 0..20 {
        let q = rng.config(7);
        let poses = lwa4_kin::link_poses(&robot, &mut ws, &q).unwrap().to_vec();
        for (a, b, link_a, link_b) in [(2usize, 3usize, 2usize, 3usize), (0, 1, 0, 1), (4, 5, 4, 5)] {
            let (pa, pb) = (poses[a].translation.vector, poses[b].translation.vector);
            let x = pa + (pb - pa) * 0.37;
            // The Jacobian of the world point x, as a point of `link`.
            let mut jac_on = |link: usize| {
                let local = poses[link].inverse_transform_point(&x.into()).coords;
                lwa4_kin::point_jacobian(&robot, &mut ws, &q, link, &local).unwrap().clone()
            };
            let (ja, jb) = (jac_on(link_a), jac_on(link_b));
            // Linear rows agree: the proximal joint's axis runs along the segment.
            assert!((ja.rows(0, 3) - jb.rows(0, 3)).amax() < 1e-12, "O{a}→O{b}");
        }
    }
}

#[test]
fn distances_agree_with_parry_shape_queries() {
    let mut rng = Rng::new(31);
    let id = Pose::IDENTITY;
    for _ in 0..500 {
        let a = rng.vec3(-0.5, 0.5);
        let b = a + rng.vec3(-0.4, 0.4);
        let c = rng.vec3(-0.7, 0.7);
        let (rl, ro) = (rng.uniform(0.0, 0.08), rng.uniform(0.0, 0.1));
        let z = Vec3::zeros();
        let pg = pair_geometry(&a, &b, &z, &z, &c, &z, rl, ro);
        let capsule = Capsule::new(p(&a), p(&b), rl);
        let ball = Ball::new(ro);
        let pc = Pose::from_translation(p(&c));
        if pg.distance > 1e-9 {
            let d = parry3d_f64::query::distance(&id, &capsule, &pc, &ball).unwrap().distance;
            assert!((pg.distance - d).abs() < 1e-9, "distance {} vs parry {}", pg.distance, d);
        } else if pg.distance < -1e-9 {
            let ct = parry3d_f64::query::contact(&id, &capsule, &pc, &ball, 0.0).unwrap().unwrap();
            assert!((pg.distance - ct.dist).abs() < 1e-9, "penetration {} vs parry {}", pg.distance, ct.dist);
        }
        // The critical point is on the segment and is the nearest one.
        let beta = pg.beta;
        let l = (b - a).norm();
        assert!((0.0..=l).contains(&beta));
        for k in 0..=20 {
            let x = a + (b - a) * (k as f64 / 20.0);
            assert!((x - c).norm() >= pg.center_distance - 1e-12);
        }
        // u points from the obstacle to the link (eq. 5.46) and is a unit vector.
        assert!((pg.u.norm() - 1.0).abs() < 1e-12);
        assert!((pg.critical - c - pg.u * pg.center_distance).norm() < 1e-12);
    }
}

#[test]
fn clamped_critical_point_deviates_from_eq_5_43_only_beyond_the_ends() {
    let (a, b) = (Vec3::zeros(), Vec3::new(0.0, 0.0, 0.3));
    let z = Vec3::zeros();
    // Obstacle beside the middle: eqs. 5.43–5.45 exactly.
    let c = Vec3::new(0.1, 0.0, 0.2);
    let pg = pair_geometry(&a, &b, &z, &z, &c, &z, 0.0, 0.0);
    assert!((pg.critical - Vec3::new(0.0, 0.0, 0.2)).norm() < 1e-15 && (pg.distance - 0.1).abs() < 1e-15);
    // Beyond the end: eq. 5.43 would put X_c at (0, 0, 0.5) on the extension; clamped: B.
    let c = Vec3::new(0.1, 0.0, 0.5);
    let pg = pair_geometry(&a, &b, &z, &z, &c, &z, 0.0, 0.0);
    assert_eq!(pg.critical, b);
    assert!((pg.distance - (0.01f64 + 0.04).sqrt()).abs() < 1e-15);
}

/// Thesis eqs. 5.41–5.48 transcribed literally (no clamping, point obstacles, lines).
/// With `clamp`, β is clamped to [0, l_i] (our deviation) instead of returning None.
fn thesis_gradient(robot: &Robot, q: &[f64], obstacles: &[Vec3], vm: f64, clamp: bool) -> Option<DVector<f64>> {
    let mut ws = Workspace::new(robot);
    let poses = lwa4_kin::link_poses(robot, &mut ws, q).unwrap().to_vec();
    let tool = ws.tool;
    let x = |k: usize| poses[k].translation.vector;
    // Link i from X_i to X_{i+1}, and the link whose Jacobian it uses.
    let links = [(x(0), x(1), 1usize), (x(2), x(3), 3), (x(4), x(5), 5), (x(6), tool, 7)];
    let mut g = DVector::zeros(7);
    for (xi, xi1, link) in links {
        let li = (xi1 - xi).norm();
        let e = (xi1 - xi) / li; // eq. 5.42
        for xo in obstacles {
            let mut beta = e.dot(&(xo - xi)); // eq. 5.43
            if !(0.0..=li).contains(&beta) {
                if !clamp {
                    return None; // outside the link: the unclamped eq. 5.43 leaves the body
                }
                beta = beta.clamp(0.0, li);
            }
            let xc = xi + e * beta; // eq. 5.44
            let d = (xc - xo).norm(); // eq. 5.45
            let u = (xc - xo) / d; // eq. 5.46
            let v = u * (vm * (-d).exp()); // eq. 5.41
            let local = poses[link].inverse_transform_point(&xc.into()).coords;
            let jc = lwa4_kin::point_jacobian(robot, &mut ws, q, link, &local).unwrap();
            g += jc.rows(0, 3).transpose() * v; // eq. 5.47–5.48
        }
    }
    Some(g)
}

#[test]
fn thesis_law_reproduces_eqs_5_41_to_5_48() {
    let robot = Robot::lwa4();
    let mut rng = Rng::new(32);
    let mut checked = 0;
    let mut ws = Workspace::new(&robot);
    for _ in 0..400 {
        if checked >= 40 {
            break;
        }
        let q = rng.config(7);
        // Candidate point obstacles around the wrist whose projection falls inside every
        // link (so the unclamped eq. 5.43 stays on the body and the laws coincide).
        let poses = lwa4_kin::link_poses(&robot, &mut ws, &q).unwrap().to_vec();
        let tool = ws.tool;
        let x = |k: usize| poses[k].translation.vector;
        let links = [(x(0), x(1)), (x(2), x(3)), (x(4), x(5)), (x(6), tool)];
        let inside = |c: &Vec3| {
            links.iter().all(|(a, b)| {
                let l = (b - a).norm();
                let beta = ((b - a) / l).dot(&(c - a));
                beta > 1e-3 && beta < l - 1e-3
            })
        };
        let mut obstacles: Vec<Vec3> = Vec::new();
        let want = 1 + checked % 2;
        for _ in 0..20_000 {
            let c = x(5) + rng.vec3(-0.3, 0.3);
            if inside(&c) {
                obstacles.push(c);
                if obstacles.len() == want {
                    break;
                }
            }
        }
        if obstacles.len() < want {
            continue;
        }
        let g_ref = thesis_gradient(&robot, &q, &obstacles, 50.0, false).expect("interior by construction");
        let spheres = obstacles.iter().map(|c| Sphere::fixed(*c, 0.0).unwrap()).collect();
        let mut o = Obstacles::new(spheres, 0.0, 50.0, EscapeLaw::Thesis).unwrap();
        let (mut g, mut gd) = (DVector::zeros(7), DVector::zeros(7));
        evaluate_at(&mut o, &robot, &mut ws, 0.0, &q, &[0.0; 7], &mut g, &mut gd).unwrap();
        assert_close_vec(&g, &g_ref, 1e-12, "eq. 5.48");
        checked += 1;
    }
    assert!(checked >= 40, "only {checked} configurations with interior projections");
    // The thesis's own experiment (§6.3.5) at q0: the obstacle lies beyond an end of some
    // link, where the unclamped eq. 5.43 would leave the body; the clamped transcription
    // matches exactly, and the literal one differs.
    let xo = [Vec3::new(0.0, -0.05, 0.6)];
    let q0 = lwa4_kin::LWA4_Q0;
    assert!(thesis_gradient(&robot, &q0, &xo, 50.0, false).is_none());
    let g_ref = thesis_gradient(&robot, &q0, &xo, 50.0, true).unwrap();
    let mut o = Obstacles::new(vec![Sphere::fixed(xo[0], 0.0).unwrap()], 0.0, 50.0, EscapeLaw::Thesis).unwrap();
    let (mut g, mut gd) = (DVector::zeros(7), DVector::zeros(7));
    evaluate_at(&mut o, &robot, &mut ws, 0.0, &q0, &[0.0; 7], &mut g, &mut gd).unwrap();
    assert_close_vec(&g, &g_ref, 1e-12, "thesis obstacle at q0, clamped");
}

#[test]
fn intersecting_and_centred_obstacles_give_a_bounded_escape() {
    let robot = Robot::lwa4();
    let q = lwa4_kin::LWA4_Q0;
    let mut ws = Workspace::new(&robot);
    let poses = lwa4_kin::link_poses(&robot, &mut ws, &q).unwrap().to_vec();
    let (o2, o3) = (poses[2].translation.vector, poses[3].translation.vector);
    // Centre exactly on the upper arm; deep inside a capsule; touching.
    let on_axis = o2 + (o3 - o2) * 0.5;
    let perp = fallback_direction(&(o3 - o2).normalize());
    for (centre, r_obs, r_link, law) in [
        (on_axis, 0.0, 0.0, EscapeLaw::Thesis),
        (on_axis, 0.1, 0.05, EscapeLaw::Thesis),
        (on_axis + perp * 0.02, 0.05, 0.05, EscapeLaw::Thesis),
        (on_axis + perp * 0.02, 0.05, 0.05, EscapeLaw::Soi { influence: 0.2, safety: 0.05 }),
        (o2, 0.0, 0.0, EscapeLaw::Soi { influence: 0.2, safety: 0.0 }),
    ] {
        let vm = 30.0;
        let sph =
            Sphere::new(r_obs, lwa4_ctrl::ObstacleMotion::Linear { start: centre, velocity: Vec3::new(0.1, 0.0, 0.0) })
                .unwrap();
        let mut o = Obstacles::new(vec![sph], r_link, vm, law).unwrap();
        let (mut g, mut gd) = (DVector::zeros(7), DVector::zeros(7));
        let qd = [0.1, -0.2, 0.3, 0.1, 0.0, 0.2, -0.1];
        evaluate_at(&mut o, &robot, &mut ws, 0.0, &q, &qd, &mut g, &mut gd).unwrap();
        assert!(g.iter().chain(gd.iter()).all(|x| x.is_finite()), "finite g, ġ");
        // Each pair contributes ‖J_cᵀ v‖ ≤ ‖J_c‖ v_m.
        let scene: &ObstacleScene = o.clearance_scene().unwrap();
        let mut bound = 0.0;
        for pr in scene.pairs() {
            let jc = lwa4_kin::point_jacobian(
                &robot,
                &mut ws,
                &q,
                pr.link,
                &poses[pr.link].inverse_transform_point(&pr.critical.into()).coords,
            )
            .unwrap();
            bound += jc.rows(0, 3).norm() * vm;
            assert!(pr.u.norm() > 0.999 && pr.u.iter().all(|x| x.is_finite()));
        }
        assert!(g.norm() <= bound * (1.0 + 1e-12), "‖g‖ = {} > {bound}", g.norm());
        assert!(scene.min_clearance() <= 1e-12, "intersecting: clearance {}", scene.min_clearance());
    }
}

#[test]
fn fallback_direction_is_perpendicular_and_unit() {
    for e in [Vec3::z(), Vec3::new(1.0, 2.0, 3.0).normalize(), Vec3::x(), Vec3::new(0.0, 0.0, -1.0)] {
        let u = fallback_direction(&e);
        assert!((u.norm() - 1.0).abs() < 1e-15 && u.dot(&e).abs() < 1e-15);
    }
}

#[test]
fn scene_pairs_are_ordered_segment_major() {
    let robot = Robot::lwa4();
    let spheres = vec![
        Sphere::fixed(Vec3::new(0.3, 0.0, 0.5), 0.0).unwrap(),
        Sphere::fixed(Vec3::new(-0.3, 0.2, 0.4), 0.05).unwrap(),
    ];
    let mut scene = ObstacleScene::new(&robot, spheres, 0.02).unwrap();
    let mut ws = Workspace::new(&robot);
    lwa4_kin::forward_kinematics(&robot, &mut ws, &lwa4_kin::LWA4_Q0).unwrap();
    lwa4_kin::forward_velocity(&robot, &mut ws, &[0.0; 7]).unwrap();
    scene.update(&ws, 0.0);
    assert_eq!(scene.pair_labels(), vec![(1, 0), (1, 1), (3, 0), (3, 1), (5, 0), (5, 1), (7, 0), (7, 1)]);
    let m = scene.pairs().iter().map(|p| p.distance).fold(f64::INFINITY, f64::min);
    assert_eq!(scene.min_clearance(), m);
    assert!(matches!(ObstacleScene::new(&robot, vec![], -1.0), Err(lwa4_ctrl::CtrlError::InvalidParameter { .. })));
}

/// A scene made from another with other spheres shares its link segments (no recomputation)
/// and is the scene `ObstacleScene::new` builds from the robot.
#[test]
fn with_spheres_shares_the_segments() {
    let robot = Robot::lwa4();
    let base = ObstacleScene::new(&robot, vec![Sphere::fixed(Vec3::new(0.3, 0.0, 0.5), 0.0).unwrap()], 0.0).unwrap();
    let spheres = vec![
        Sphere::fixed(Vec3::new(0.0, -0.05, 0.6), 0.01).unwrap(),
        Sphere::fixed(Vec3::new(-0.3, 0.2, 0.4), 0.05).unwrap(),
    ];
    let mut shared = base.with_spheres(spheres.clone(), 0.02).unwrap();
    assert!(std::sync::Arc::ptr_eq(shared.shared_segments(), base.shared_segments()));
    let mut fresh = ObstacleScene::new(&robot, spheres, 0.02).unwrap();
    assert!(!std::sync::Arc::ptr_eq(fresh.shared_segments(), base.shared_segments()));
    assert_eq!(shared, fresh);
    let mut ws = Workspace::new(&robot);
    lwa4_kin::forward_kinematics(&robot, &mut ws, &lwa4_kin::LWA4_Q0).unwrap();
    lwa4_kin::forward_velocity(&robot, &mut ws, &[0.1; 7]).unwrap();
    shared.update(&ws, 0.3);
    fresh.update(&ws, 0.3);
    assert_eq!(shared.pairs(), fresh.pairs());
    assert_eq!((shared.dof(), shared.link_radius(), shared.pairs().len()), (7, 0.02, 8));
    assert!(matches!(base.with_spheres(vec![], -1.0), Err(lwa4_ctrl::CtrlError::InvalidParameter { .. })));
    assert!(matches!(base.with_spheres(vec![], f64::NAN), Err(lwa4_ctrl::CtrlError::InvalidParameter { .. })));
}

#[test]
fn a_segment_across_a_prismatic_joint_rides_on_the_distal_link() {
    // O4→O5 of this arm has length a5 = 0.1 at q = 0 but joint 5 slides along z4: no single
    // body carries the segment at every q, so it is taken rigid with link 5 in its q = 0
    // shape (marked not rigid): its distal end stays on O5, its proximal end slides with
    // the joint, d5·z4 away from O4.
    use lwa4_kin::DhRow;
    use std::f64::consts::FRAC_PI_2;
    // Deliberate repetition: its own DH arm (one prismatic joint, 5), not the one in objectives.rs.
    let robot = Robot::from_dh(
        &[
            DhRow::revolute(0.3, 0.0, FRAC_PI_2),
            DhRow::revolute(0.0, 0.0, -FRAC_PI_2),
            DhRow::revolute(0.3, 0.0, FRAC_PI_2),
            DhRow::revolute(0.0, 0.0, -FRAC_PI_2),
            DhRow::prismatic(0.0, 0.1, FRAC_PI_2),
            DhRow::revolute(0.0, 0.0, -FRAC_PI_2),
            DhRow::revolute(0.0, 0.0, 0.0),
        ],
        Vec3::new(0.0, 0.0, 0.1),
    )
    .unwrap();
    let segs = link_segments(&robot).unwrap();
    let s = segs.iter().find(|s| s.from_frame == 4).unwrap();
    assert_eq!((s.link, s.to_frame, s.rigid), (5, Some(5), false), "{}", s.label());
    assert!(segs.iter().filter(|x| x.from_frame != 4).all(|x| x.rigid));
    let mut ws = Workspace::new(&robot);
    let q = [0.3, -0.5, 0.2, -0.8, 0.07, 0.4, 0.1];
    let poses = lwa4_kin::link_poses(&robot, &mut ws, &q).unwrap().to_vec();
    let (wa, wb) = s.world_endpoints(&ws);
    let o = |k: usize| poses[k].translation.vector;
    let z4 = poses[4].rotation * Vec3::z();
    assert!((wb - o(5)).norm() < 1e-12, "{wb} vs {}", o(5));
    assert!((wa - (o(4) + z4 * 0.07)).norm() < 1e-12, "{wa}");
    // The objective builds on it.
    let mut o =
        Obstacles::new(vec![Sphere::fixed(Vec3::new(0.2, 0.1, 0.5), 0.0).unwrap()], 0.0, 1.0, EscapeLaw::Thesis)
            .unwrap();
    o.prepare(&robot).unwrap();
}

#[test]
fn evaluate_checks_its_buffers() {
    let robot = Robot::lwa4();
    let other = Robot::from_dh(&lwa4_kin::LWA4_DH[..6], Vec3::zeros()).unwrap();
    let mut o =
        Obstacles::new(vec![Sphere::fixed(Vec3::new(0.2, 0.0, 0.5), 0.0).unwrap()], 0.0, 1.0, EscapeLaw::Thesis)
            .unwrap();
    o.prepare(&robot).unwrap();
    let st = lwa4_ctrl::ObjectiveState { t: 0.0, q: &lwa4_kin::LWA4_Q0, qd: &[0.0; 7] };
    let mut ws6 = Workspace::new(&other);
    let (mut g, mut gd) = (DVector::zeros(7), DVector::zeros(7));
    assert!(matches!(
        o.evaluate(&robot, &mut ws6, &st, &mut g, &mut gd),
        Err(lwa4_ctrl::CtrlError::Kin(lwa4_kin::KinError::WorkspaceMismatch { .. }))
    ));
    let mut ws = Workspace::new(&robot);
    let mut g6 = DVector::zeros(6);
    assert!(matches!(
        o.evaluate(&robot, &mut ws, &st, &mut g6, &mut gd),
        Err(lwa4_ctrl::CtrlError::DimensionMismatch { what: "g", .. })
    ));
    // A scene prepared for another robot is "not prepared" for this one.
    let mut o6 = o.clone();
    o6.prepare(&other).unwrap();
    assert!(matches!(
        o6.evaluate(&robot, &mut ws, &st, &mut g, &mut gd),
        Err(lwa4_ctrl::CtrlError::NotPrepared { .. })
    ));
    // evaluate_at checks its inputs too.
    assert!(matches!(
        evaluate_at(&mut o, &robot, &mut ws, f64::NAN, &lwa4_kin::LWA4_Q0, &[0.0; 7], &mut g, &mut gd),
        Err(lwa4_ctrl::CtrlError::NonFinite { what: "t", .. })
    ));
    assert!(matches!(
        evaluate_at(&mut o, &robot, &mut ws, 0.0, &lwa4_kin::LWA4_Q0, &[0.0; 7], &mut g6, &mut gd),
        Err(lwa4_ctrl::CtrlError::DimensionMismatch { .. })
    ));
}

/// An obstacle speed or position beyond lwa4_kin::bounds is rejected (issue 10: a sphere
/// velocity or angular velocity of 1e308 gave inf positions).
#[test]
fn obstacle_motions_beyond_the_bounds_are_rejected() {
    use lwa4_ctrl::{CtrlError, ObstacleMotion};
    let c = Vec3::new(0.5, 0.0, 0.5);
    let linear = ObstacleMotion::Linear { start: c, velocity: Vec3::new(1e308, 0.0, 0.0) };
    let e = Sphere::new(0.05, linear).unwrap_err();
    assert!(matches!(e, CtrlError::InvalidParameter { what: "obstacle velocity", .. }), "{e}");
    assert!(e.to_string().contains("MAX_SPEED"), "{e}");
    let circular =
        ObstacleMotion::Circular { center: Vec3::zeros(), axis: Vec3::z(), start: c, angular_velocity: 1e308 };
    let e = Sphere::new(0.05, circular).unwrap_err();
    assert!(matches!(e, CtrlError::InvalidParameter { what: "obstacle angular velocity", .. }), "{e}");
    assert!(Sphere::fixed(Vec3::new(1e300, 0.0, 0.0), 0.1).is_err());
    // At the bounds the state is finite over any simulated time.
    let fast = ObstacleMotion::Circular {
        center: Vec3::zeros(),
        axis: Vec3::z(),
        start: Vec3::new(lwa4_kin::bounds::MAX_LENGTH, 0.0, 0.0),
        angular_velocity: lwa4_kin::bounds::MAX_SPEED,
    };
    let s = Sphere::new(0.0, fast).unwrap();
    let (p, v) = s.state(lwa4_kin::bounds::MAX_TIME);
    assert!(p.iter().chain(v.iter()).all(|x| x.is_finite()));
}
