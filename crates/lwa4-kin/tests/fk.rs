//! Forward kinematics (`fk.rs`) against the reference models of `common`: plain DH matrix
//! products (thesis eq. 3.8, 4.3–4.7) and plain URDF transform chains, on the zoo of robots
//! (1, 6, 7 and 12 joints; revolute, continuous and prismatic; DH rows with a ≠ 0 and θ
//! offsets; random URDF axes and origins; fixed joints mid-chain and at the end).
//!
//! Tolerances: poses and points agree with the references to 1e-12 (round-off of two
//! different products). Velocities are checked against central differences of positions,
//! step `H` = 1e-6, tolerance 1e-7 relative + 1e-9 absolute (the truncation error is
//! O(H²) ≈ 1e-12; the round-off, ε·|x|/H for positions of a few metres and rotation entries,
//! reaches a few 1e-10).

mod common;

use common::*;
use lwa4_kin::math::Vec3;
use lwa4_kin::*;
use proptest::prelude::*;

// Deliberate repetition: each property opens with the same `zoo_cases` loop (set-up in common), as proptest! wants
// one test function per property.
proptest! {
    #![proptest_config(cases(16))]

    /// Link frames, tool point and joint axes equal the references' at random `q`.
    #[test]
    fn poses_and_tool_match_the_reference_models(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, reference, mut ws, .. } in cases {
            for _ in 0..4 {
                let q = rng.q(&robot);
                let s = (reference.state)(&q);
                let poses = link_poses(&robot, &mut ws, &q).unwrap().to_vec();
                prop_assert_eq!(poses.len(), robot.dof() + 1);
                for (k, (a, b)) in poses.iter().zip(&s.links).enumerate() {
                    let dp = (a.translation.vector - b.translation.vector).norm();
                    let dr = (a.rotation.to_rotation_matrix().into_inner() - b.rotation.to_rotation_matrix().into_inner()).norm();
                    prop_assert!(dp < 1e-12 && dr < 1e-12, "{name}: link {k}: position error {dp:e}, rotation error {dr:e}");
                }
                let p = tool_position(&robot, &mut ws, &q).unwrap();
                prop_assert!((p - s.tool).norm() < 1e-12, "{name}: tool {p} vs {}", s.tool);
                // The position stage: axes, origin of each link frame, the tool in ws.
                forward_kinematics(&robot, &mut ws, &q).unwrap();
                prop_assert!((ws.tool - s.tool).norm() < 1e-12);
                for c in 0..robot.dof() {
                    let (z, o) = s.axes[c];
                    prop_assert!((ws.axis[c] - z).norm() < 1e-12, "{name}: axis {c}");
                    // The motion subspace is the joint's screw: (z, o × z) or (0, z).
                    let m = ws.motion[c];
                    let (w, v) = if robot.is_revolute(c) { (z, o.cross(&z)) } else { (Vec3::zeros(), z) };
                    prop_assert!((m.w - w).norm() < 1e-12 && (m.v - v).norm() < 1e-12, "{name}: motion {c}");
                }
                for k in 0..=robot.dof() {
                    let o = link_origin_from_state(&robot, &ws, k);
                    prop_assert!((o - s.links[k].translation.vector).norm() < 1e-12, "{name}: origin {k}");
                }
            }
        }
    }

    /// The velocity stage: the body velocity gives the velocity of any body point and the
    /// body's angular velocity, checked against central differences of the reference poses
    /// along `q(t) = q + t q̇`.
    #[test]
    fn body_velocities_are_time_derivatives_of_poses(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, reference, mut ws, n, .. } in cases {
            let (q, qd, _) = state(&mut rng, &robot);
            forward_kinematics(&robot, &mut ws, &q).unwrap();
            forward_velocity(&robot, &mut ws, &qd).unwrap();
            prop_assert_eq!(ws.vel[0], lwa4_kin::spatial::Motion::ZERO);
            for k in 1..=n {
                let local = rng.vec3(-0.3, 0.3);
                let s0 = (reference.state)(&q);
                let p = s0.links[k].transform_point(&local.into()).coords;
                let v = ws.vel[k].point_velocity(&p);
                let fd = central(H, |t| {
                    let s = (reference.state)(&along(&q, &qd, t));
                    dm3(&s.links[k].transform_point(&local.into()).coords)
                });
                assert_close(&dm3(&v), &fd, 1e-7, 1e-9, &format!("{name}: velocity of a point on link {k}"));
                let w_fd = {
                    let rp = (reference.state)(&along(&q, &qd, H)).links[k].rotation.to_rotation_matrix().into_inner();
                    let rm = (reference.state)(&along(&q, &qd, -H)).links[k].rotation.to_rotation_matrix().into_inner();
                    log3(&(rp * rm.transpose())) / (2.0 * H)
                };
                assert_close(&dm3(&ws.vel[k].w), &dm3(&w_fd), 1e-7, 1e-9, &format!("{name}: angular velocity of link {k}"));
            }
        }
    }
}

/// The DH frames of the built-in arm at q = 0: every origin on the vertical axis, at the
/// heights of docs/design.md §3 (0.3, 0.628, 0.945248, tool 1.020948).
#[test]
fn lwa4_frames_at_zero() {
    let r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let poses = link_poses(&r, &mut ws, &[0.0; 7]).unwrap();
    let z = [0.0, 0.3, 0.3, 0.628, 0.628, 0.945248, 0.945248, 0.945248];
    for (k, p) in poses.iter().enumerate() {
        let t = p.translation.vector;
        assert!((t - Vec3::new(0.0, 0.0, z[k])).norm() < 1e-15, "O_{k} = {t}");
    }
    assert_eq!(r.dof(), 7);
    assert_eq!(r.link_names().len(), 8);
    assert_eq!(r.tool_name(), "tool");
}

/// A DH robot's link frames are DH frames (`L_k = B_k Tx(a_k)`), not body frames: with
/// a ≠ 0 the two differ, and `ws.pos` holds the body origins on the joint axes.
#[test]
fn dh_link_frames_are_offset_from_body_frames() {
    let rows = [DhRow { kind: JointKind::Revolute, d: 0.1, a: 0.5, alpha: 0.3, theta: 0.2 }; 2];
    let r = Robot::from_dh(&rows, Vec3::zeros()).unwrap();
    let mut ws = Workspace::new(&r);
    let q = [0.4, -0.7];
    let poses = link_poses(&r, &mut ws, &q).unwrap().to_vec();
    for (pose, body_origin) in poses.iter().zip(&ws.pos).skip(1) {
        let x = pose.rotation * Vec3::x();
        assert!((pose.translation.vector - (body_origin + x * 0.5)).norm() < 1e-14);
    }
    // The tool (offset 0) is at the last DH origin.
    assert!((ws.tool - poses[2].translation.vector).norm() < 1e-14);
}

#[test]
fn joints_are_found_by_name_and_checked_by_index() {
    let r = Robot::lwa4();
    let names = r.joint_names();
    assert_eq!(r.joint_index(&names[3]).unwrap(), 3);
    let e = r.joint_index("nope").unwrap_err().to_string();
    assert!(e.contains("unknown joint 'nope'") && e.contains(&names[0]), "{e}");
    r.check_joint(6).unwrap();
    assert!(r.check_joint(7).unwrap_err().to_string().contains("joint index 7 out of range (0..7)"));
}
