//! Trajectories: the docs/design.md §5 waypoints, and every derivative against central differences.

mod common;

use common::{H, assert_close3};
use lwa4_ctrl::trajectory::{REFERENCE_CORNERS, quintic_scaling};
use lwa4_ctrl::{
    ConstantTarget, CtrlError, CubicSpline3, Path, PathSegment, ReferenceTrajectory, SampledTrajectory, Trajectory,
};
use lwa4_kin::math::Vec3;
use lwa4_kin::{LWA4_Q0, Robot};

/// ẋ and ẍ against central differences of x and ẋ at `t` (inside a smooth piece).
fn check_derivatives(tr: &dyn Trajectory, t: f64, tol: f64) {
    let (p, m, s) = (tr.sample(t + H), tr.sample(t - H), tr.sample(t));
    let v_fd = (p.x - m.x) / (2.0 * H);
    let a_fd = (p.x_dot - m.x_dot) / (2.0 * H);
    assert_close3(&s.x_dot, &v_fd, tol, &format!("ẋ at t = {t}"));
    assert_close3(&s.x_ddot, &a_fd, tol, &format!("ẍ at t = {t}"));
}

#[test]
fn quintic_scaling_ends_and_derivatives() {
    assert_eq!(quintic_scaling(0.0), (0.0, 0.0, 0.0));
    assert_eq!(quintic_scaling(1.0), (1.0, 0.0, 0.0));
    assert_eq!(quintic_scaling(0.5).0, 0.5);
    for i in 1..20 {
        let tau = i as f64 / 20.0;
        let (_, ds, dds) = quintic_scaling(tau);
        let ds_fd = (quintic_scaling(tau + H).0 - quintic_scaling(tau - H).0) / (2.0 * H);
        let dds_fd = (quintic_scaling(tau + H).1 - quintic_scaling(tau - H).1) / (2.0 * H);
        assert!((ds - ds_fd).abs() < 1e-8 && (dds - dds_fd).abs() < 1e-7);
    }
}

#[test]
fn reference_starts_at_the_tool_point_of_q0() {
    let robot = Robot::lwa4();
    let r = ReferenceTrajectory::from_robot(&robot, &LWA4_Q0).unwrap();
    // docs/design.md §3 check value of the tool point at q0.
    assert!((r.start_point() - Vec3::new(0.478922, 0.0, 0.793743)).norm() < 1e-6);
    assert_eq!(r.sample(0.0).x, r.start_point());
}

#[test]
fn reference_waypoints_and_corners_at_rest() {
    let p0 = Vec3::new(0.4, -0.1, 0.8);
    let r = ReferenceTrajectory::new(p0).unwrap();
    let o = |x: f64, y: f64, z: f64| p0 + Vec3::new(x, y, z);
    let expect =
        [o(0., 0., 0.), o(0., 0.15, 0.), o(0., 0.15, -0.15), o(0., -0.15, -0.15), o(0., -0.15, 0.), o(0., 0., 0.)];
    assert_eq!(REFERENCE_CORNERS, [0.0, 4.0, 8.0, 14.0, 17.0, 20.0]);
    for (t, x) in REFERENCE_CORNERS.iter().zip(expect) {
        let s = r.sample(*t);
        assert!((s.x - x).norm() < 1e-15, "corner t = {t}: {:?} vs {:?}", s.x, x);
        assert!(s.x_dot.norm() < 1e-15 && s.x_ddot.norm() < 1e-15, "at rest at t = {t}");
        // and just around the corner it is continuous
        let (b, a) = (r.sample(t - 1e-9), r.sample(t + 1e-9));
        assert!((b.x - a.x).norm() < 1e-12 && (b.x_dot - a.x_dot).norm() < 1e-9);
    }
    // Holds outside [0, 20].
    assert_eq!(r.sample(-1.0).x, p0);
    assert!((r.sample(25.0).x - p0).norm() < 1e-15);
    // Mid-segment values of the table.
    assert!((r.sample(2.0).x - o(0.0, 0.075, 0.0)).norm() < 1e-15);
    // The half circle: (−0.15 sin φ, 0.15 cos φ, −0.15), φ = π s; at t = 11 s = ½, φ = π/2.
    assert!((r.sample(11.0).x - o(-0.15, 0.0, -0.15)).norm() < 1e-15);
    for &t in &[8.7, 9.9, 12.3, 13.5] {
        let s = lwa4_ctrl::trajectory::quintic_scaling((t - 8.0) / 6.0).0;
        let phi = std::f64::consts::PI * s;
        let x = o(-0.15 * phi.sin(), 0.15 * phi.cos(), -0.15);
        assert!((r.sample(t).x - x).norm() < 1e-15, "arc at t = {t}");
    }
}

#[test]
fn reference_derivatives_match_finite_differences() {
    let r = ReferenceTrajectory::new(Vec3::new(0.478922, 0.0, 0.793743)).unwrap();
    let mut t = 0.05;
    while t < 20.0 {
        check_derivatives(&r, t, 1e-7);
        t += 0.37;
    }
}

#[test]
fn path_with_general_arc_and_hold() {
    let start = Vec3::new(0.1, 0.2, 0.3);
    let segs = [
        PathSegment::Arc {
            center: Vec3::new(0.0, 0.1, 0.2),
            axis: Vec3::new(1.0, 2.0, -0.5),
            angle: -4.0,
            duration: 2.5,
        },
        PathSegment::Hold { duration: 1.0 },
        PathSegment::Line { to: Vec3::new(-0.2, 0.0, 0.5), duration: 1.5 },
    ];
    let p = Path::new(start, 1.0, &segs).unwrap();
    assert_eq!(p.corner_times(), vec![1.0, 3.5, 4.5, 6.0]);
    assert_eq!(p.start_time(), 1.0);
    assert_eq!(p.end_time(), 6.0);
    for &t in &[1.3, 2.0, 2.9, 3.4, 4.0, 4.7, 5.5] {
        check_derivatives(&p, t, 1e-7);
    }
    // The arc keeps the distance to its axis.
    let axis = Vec3::new(1.0, 2.0, -0.5).normalize();
    let c = Vec3::new(0.0, 0.1, 0.2);
    let dist = |x: Vec3| (x - c - axis * axis.dot(&(x - c))).norm();
    for &t in &[1.2, 2.2, 3.2] {
        assert!((dist(p.sample(t).x) - dist(start)).abs() < 1e-15);
    }
    assert_eq!(p.sample(4.0).x, p.sample(3.6).x);
    assert!((p.end_point() - Vec3::new(-0.2, 0.0, 0.5)).norm() < 1e-15);
    assert_eq!(p.sample(100.0).x, p.end_point());
}

#[test]
fn path_errors() {
    let z = Vec3::zeros();
    let bad = |segs: &[PathSegment]| Path::new(z, 0.0, segs).unwrap_err();
    assert!(matches!(bad(&[PathSegment::Hold { duration: 0.0 }]), CtrlError::InvalidParameter { .. }));
    assert!(matches!(bad(&[PathSegment::Hold { duration: -1.0 }]), CtrlError::InvalidParameter { .. }));
    assert!(matches!(bad(&[PathSegment::Hold { duration: f64::NAN }]), CtrlError::InvalidParameter { .. }));
    assert!(matches!(
        bad(&[PathSegment::Line { to: Vec3::new(f64::NAN, 0.0, 0.0), duration: 1.0 }]),
        CtrlError::NonFinite { .. }
    ));
    assert!(matches!(
        bad(&[PathSegment::Arc { center: z, axis: z, angle: 1.0, duration: 1.0 }]),
        CtrlError::InvalidParameter { .. }
    ));
    assert!(matches!(Path::new(Vec3::new(0.0, f64::INFINITY, 0.0), 0.0, &[]), Err(CtrlError::NonFinite { .. })));
    assert!(matches!(ReferenceTrajectory::new(Vec3::new(f64::NAN, 0.0, 0.0)), Err(CtrlError::NonFinite { .. })));
    let robot = Robot::lwa4();
    assert!(matches!(ReferenceTrajectory::from_robot(&robot, &[0.0; 6]), Err(CtrlError::Kin(_))));
}

#[test]
fn constant_target() {
    let c = ConstantTarget::new(Vec3::new(1.0, 2.0, 3.0)).unwrap();
    let s = c.sample(3.0);
    assert_eq!(s.x, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(s.x_dot, Vec3::zeros());
    assert_eq!(s.x_ddot, Vec3::zeros());
    assert!(ConstantTarget::new(Vec3::new(0.0, 0.0, f64::NAN)).is_err());
}

#[test]
fn spline_interpolates_is_c2_and_clamped() {
    let times = [0.0, 0.5, 1.7, 2.0, 3.5];
    let pts = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.1, -0.2, 0.05),
        Vec3::new(0.3, 0.1, -0.1),
        Vec3::new(0.25, 0.2, 0.0),
        Vec3::new(0.0, 0.0, 0.2),
    ];
    let s = SampledTrajectory::new(&times, &pts).unwrap();
    for (t, p) in times.iter().zip(&pts) {
        assert!((s.sample(*t).x - p).norm() < 1e-15, "passes through the sample at t = {t}");
    }
    // Zero end velocities (clamped), holding outside.
    assert!(s.sample(0.0).x_dot.norm() < 1e-15);
    assert!(s.sample(3.5 - 1e-12).x_dot.norm() < 1e-10);
    assert_eq!(s.sample(-1.0).x, pts[0]);
    assert_eq!(s.sample(9.0).x, pts[4]);
    // C²: position, velocity and acceleration continuous at the interior knots.
    for &t in &times[1..4] {
        let (a, b) = (s.sample(t - 1e-10), s.sample(t + 1e-10));
        assert!((a.x - b.x).norm() < 1e-9);
        assert!((a.x_dot - b.x_dot).norm() < 1e-8);
        assert!((a.x_ddot - b.x_ddot).norm() < 1e-7, "ẍ jump at {t}: {:?} {:?}", a.x_ddot, b.x_ddot);
    }
    for &t in &[0.1, 0.4, 0.9, 1.5, 1.8, 2.6, 3.4] {
        check_derivatives(&s, t, 1e-7);
    }
    // Two samples: the cubic with zero end slopes (x = x0 + Δ(3τ² − 2τ³)).
    let two = CubicSpline3::new(&[1.0, 3.0], &[Vec3::zeros(), Vec3::new(2.0, 0.0, 0.0)]).unwrap();
    let tau: f64 = 0.3;
    assert!((two.eval(1.0 + 2.0 * tau).x.x - 2.0 * (3.0 * tau * tau - 2.0 * tau.powi(3))).abs() < 1e-14);
}

#[test]
fn spline_errors() {
    let p = [Vec3::zeros(), Vec3::x()];
    assert!(matches!(CubicSpline3::new(&[0.0], &p[..1]), Err(CtrlError::InvalidParameter { .. })));
    assert!(matches!(CubicSpline3::new(&[0.0, 1.0, 2.0], &p), Err(CtrlError::DimensionMismatch { .. })));
    assert!(matches!(CubicSpline3::new(&[1.0, 1.0], &p), Err(CtrlError::InvalidParameter { .. })));
    assert!(matches!(CubicSpline3::new(&[1.0, 0.0], &p), Err(CtrlError::InvalidParameter { .. })));
    assert!(matches!(CubicSpline3::new(&[0.0, f64::NAN], &p), Err(CtrlError::NonFinite { .. })));
    assert!(matches!(
        CubicSpline3::new(&[0.0, 1.0], &[Vec3::zeros(), Vec3::new(f64::NAN, 0.0, 0.0)]),
        Err(CtrlError::NonFinite { .. })
    ));
}

/// Samples closer than MIN_SAMPLE_INTERVAL, times beyond MAX_TIME or points beyond
/// MAX_LENGTH would give an infinite velocity or acceleration: rejected at construction
/// (issue 10: samples 1e-300 s apart).
#[test]
fn samples_that_would_overflow_are_rejected() {
    let pts = [Vec3::zeros(), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
    let e = SampledTrajectory::new(&[0.0, 1e-300, 2e-300], &pts).unwrap_err();
    assert!(matches!(e, CtrlError::InvalidParameter { what: "sample times", .. }), "{e}");
    assert!(e.to_string().contains("MIN_SAMPLE_INTERVAL"), "{e}");
    assert!(SampledTrajectory::new(&[0.0, 1e300], &pts[..2]).is_err());
    assert!(SampledTrajectory::new(&[0.0, 1.0], &[Vec3::zeros(), Vec3::new(1e300, 0.0, 0.0)]).is_err());
    // At the shortest interval and the largest lengths the spline is finite everywhere.
    let step = lwa4_ctrl::trajectory::MIN_SAMPLE_INTERVAL;
    let far = lwa4_kin::bounds::MAX_LENGTH;
    let s = SampledTrajectory::new(&[0.0, step, 2.0 * step], &[Vec3::zeros(), Vec3::new(far, 0.0, 0.0), Vec3::zeros()])
        .unwrap();
    for k in 0..=20 {
        let sp = s.sample(k as f64 * step / 10.0);
        assert!(sp.x.iter().chain(&sp.x_dot).chain(&sp.x_ddot).all(|v| v.is_finite()), "{sp:?}");
    }
}
