//! Point Jacobians and their time derivatives (`jacobian.rs`), on the whole zoo of robots.
//!
//! - `J` (tool, and arbitrary points on arbitrary links): linear rows against central
//!   differences of the point's position, angular rows against central differences of the
//!   link rotation (`ω = log(R(q + h e_k) R(q − h e_k)ᵀ) / 2h`), and both against the reference
//!   models' analytic columns `z × (p − o)`, `z` (1e-12).
//! - `J̇` against central differences of `J` along `q̇`: `(J(q + h q̇) − J(q − h q̇)) / 2h`,
//!   including a point sliding over the link (`J(q(t), p(t))`).
//! - `J̇ q̇` (acceleration pass) against `J̇ · q̇` (1e-12) and the classical acceleration
//!   `p̈ = J q̈ + J̇ q̇` against a second central difference of the position.
//!
//! First differences: step `H` = 1e-6, tolerance 1e-7 relative to the largest entry +
//! 1e-9 absolute (truncation O(H²) ≈ 1e-12; round-off ε·|x|/H, a few 1e-10 for positions of
//! a few metres and for rotation entries). The second
//! difference uses step 1e-4 and tolerance 1e-5 relative (round-off O(ε/h²) ≈ 1e-8).

mod common;

use common::*;
use lwa4_kin::math::Vec3;
use lwa4_kin::*;
use nalgebra::DMatrix;
use proptest::prelude::*;

/// World position of `local` (in the link frame `L_k`) at `q`.
fn point_at(robot: &Robot, ws: &mut Workspace, q: &[f64], k: usize, local: &Vec3) -> Vec3 {
    link_poses(robot, ws, q).unwrap()[k].transform_point(&(*local).into()).coords
}

/// World rotation of link frame `L_k` at `q`.
fn rot_at(robot: &Robot, ws: &mut Workspace, q: &[f64], k: usize) -> lwa4_kin::math::Mat3 {
    link_poses(robot, ws, q).unwrap()[k].rotation.to_rotation_matrix().into_inner()
}

/// Central-difference Jacobian of the point `local` on link `k`: position and rotation.
fn fd_jacobian(robot: &Robot, q: &[f64], k: usize, local: &Vec3) -> DMatrix<f64> {
    let mut ws = Workspace::new(robot);
    let n = robot.dof();
    let mut j = DMatrix::zeros(6, n);
    for c in 0..n {
        let (qp, qm) = (bump(q, c, H), bump(q, c, -H));
        let v = (point_at(robot, &mut ws, &qp, k, local) - point_at(robot, &mut ws, &qm, k, local)) / (2.0 * H);
        let w = log3(&(rot_at(robot, &mut ws, &qp, k) * rot_at(robot, &mut ws, &qm, k).transpose())) / (2.0 * H);
        j.fixed_view_mut::<3, 1>(0, c).copy_from(&v);
        j.fixed_view_mut::<3, 1>(3, c).copy_from(&w);
    }
    j
}

// Deliberate repetition: each property opens with the same `zoo_cases` loop (set-up in common), as proptest! wants
// one test function per property.
proptest! {
    #![proptest_config(cases(12))]

    /// The tool Jacobian: finite differences of the tool point and of link n's rotation, and
    /// the reference columns.
    #[test]
    fn tool_jacobian_is_the_derivative_of_the_tool_pose(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, reference, mut ws, n, .. } in cases {
            for _ in 0..3 {
                let q = rng.q(&robot);
                let j = dm_jac(tool_jacobian(&robot, &mut ws, &q).unwrap());
                // Tool point expressed in L_n, so that fd_jacobian can move it.
                let pose_n = link_poses(&robot, &mut ws, &q).unwrap()[n];
                let local = pose_n.inverse_transform_point(&ws.tool.into()).coords;
                assert_close(&j, &fd_jacobian(&robot, &q, n, &local), 1e-7, 1e-9, &format!("{name}: tool J vs FD"));
                let s = (reference.state)(&q);
                assert_close(&j, &reference.jacobian(&s, n, &s.tool), 1e-12, 1e-13, &format!("{name}: tool J vs reference"));
                // The from_state form reuses the position stage.
                forward_kinematics(&robot, &mut ws, &q).unwrap();
                prop_assert_eq!(dm_jac(tool_jacobian_from_state(&robot, &mut ws)), j);
            }
        }
    }

    /// Jacobians of arbitrary points on arbitrary links (and the base, which gives zeros).
    #[test]
    fn point_jacobian_is_the_derivative_of_the_point(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, reference, mut ws, n, .. } in cases {
            for _ in 0..3 {
                let q = rng.q(&robot);
                let k = rng.below(n + 1);
                let local = rng.vec3(-0.5, 0.5);
                let j = dm_jac(point_jacobian(&robot, &mut ws, &q, k, &local).unwrap());
                if k == 0 {
                    prop_assert!(j.iter().all(|v| *v == 0.0));
                    continue;
                }
                assert_close(&j, &fd_jacobian(&robot, &q, k, &local), 1e-7, 1e-9, &format!("{name}: J of a point on link {k}"));
                let s = (reference.state)(&q);
                let p = s.links[k].transform_point(&local.into()).coords;
                assert_close(&j, &reference.jacobian(&s, k, &p), 1e-12, 1e-13, &format!("{name}: point J vs reference"));
                // Columns of joints beyond the link are exactly zero.
                for c in k..n {
                    prop_assert!(j.column(c).iter().all(|v| *v == 0.0));
                }
                // The world-point form gives the same.
                forward_kinematics(&robot, &mut ws, &q).unwrap();
                let jw = dm_jac(point_jacobian_from_state(&mut ws, k, &p));
                assert_close(&jw, &j, 1e-13, 1e-14, "point_jacobian_from_state");
            }
        }
    }

    /// `J̇` of the tool and of fixed points on links is the time derivative of `J` along `q̇`.
    #[test]
    fn jacobian_dot_is_the_time_derivative_of_the_jacobian(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, mut ws, w2: mut ws2, n, .. } in cases {
            for _ in 0..3 {
                let (q, qd, _) = state(&mut rng, &robot);
                let jd = dm_jac(tool_jacobian_dot(&robot, &mut ws, &q, &qd).unwrap());
                let fd = central(H, |t| dm_jac(tool_jacobian(&robot, &mut ws2, &along(&q, &qd, t)).unwrap()));
                assert_close(&jd, &fd, 1e-7, 1e-9, &format!("{name}: tool J̇ vs FD"));

                let k = 1 + rng.below(n);
                let local = rng.vec3(-0.5, 0.5);
                let jd = dm_jac(point_jacobian_dot(&robot, &mut ws, &q, &qd, k, &local).unwrap());
                let fd = central(H, |t| dm_jac(point_jacobian(&robot, &mut ws2, &along(&q, &qd, t), k, &local).unwrap()));
                assert_close(&jd, &fd, 1e-7, 1e-9, &format!("{name}: J̇ of a point on link {k} vs FD"));
            }
        }
    }

    /// A point sliding over a link (the moving critical point of obstacle avoidance): with
    /// `p(t) = p + t ṗ` in world coordinates, `d/dt J(q(t), p(t))` is
    /// `point_jacobian_dot_from_state(link, p, ṗ)`.
    #[test]
    fn jacobian_dot_of_a_sliding_point(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, mut ws, w2: mut ws2, n, .. } in cases {
            let (q, qd, _) = state(&mut rng, &robot);
            let k = 1 + rng.below(n);
            let p = rng.vec3(-1.0, 1.0);
            let pd = rng.vec3(-1.0, 1.0);
            forward_kinematics(&robot, &mut ws, &q).unwrap();
            forward_velocity(&robot, &mut ws, &qd).unwrap();
            let jd = dm_jac(point_jacobian_dot_from_state(&mut ws, k, &p, &pd));
            let fd = central(H, |t| {
                forward_kinematics(&robot, &mut ws2, &along(&q, &qd, t)).unwrap();
                dm_jac(point_jacobian_from_state(&mut ws2, k, &(p + pd * t)))
            });
            assert_close(&jd, &fd, 1e-7, 1e-9, &format!("{name}: J̇ of a sliding point on link {k}"));
        }
    }

    /// `J̇ q̇` by the acceleration pass equals `J̇ · q̇`, and `J q̈ + J̇ q̇` is the classical
    /// acceleration of the tool point (second central difference along
    /// `q(t) = q + t q̇ + ½ t² q̈`) and the angular acceleration of link n.
    #[test]
    fn jdot_qd_is_the_classical_acceleration(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, mut ws, n, .. } in cases {
            let (q, qd, qdd) = state(&mut rng, &robot);
            let a = tool_jdot_qd(&robot, &mut ws, &q, &qd).unwrap();
            let a = DMatrix::from_column_slice(6, 1, a.as_slice());
            let jd = dm_jac(tool_jacobian_dot(&robot, &mut ws, &q, &qd).unwrap());
            let jd_qd = &jd * dm_slice(&qd);
            assert_close(&a, &jd_qd, 1e-12, 1e-13, &format!("{name}: J̇q̇ vs J̇·q̇"));
            // From the staged form too.
            forward_kinematics(&robot, &mut ws, &q).unwrap();
            forward_velocity(&robot, &mut ws, &qd).unwrap();
            let a2 = tool_jdot_qd_from_state(&robot, &mut ws, &qd);
            prop_assert_eq!(DMatrix::from_column_slice(6, 1, a2.as_slice()), a.clone());

            let path = |t: f64| -> Vec<f64> { (0..n).map(|i| q[i] + t * qd[i] + 0.5 * t * t * qdd[i]).collect() };
            let h2 = 1e-4;
            let p = |t: f64, ws: &mut Workspace| tool_position(&robot, ws, &path(t)).unwrap();
            let p_dd = (p(h2, &mut ws) - 2.0 * p(0.0, &mut ws) + p(-h2, &mut ws)) / (h2 * h2);
            let j = dm_jac(tool_jacobian(&robot, &mut ws, &q).unwrap());
            let acc = &j * dm_slice(&qdd) + &a;
            assert_close(&acc.rows(0, 3).into_owned(), &dm3(&p_dd), 1e-5, 1e-6, &format!("{name}: p̈ = J q̈ + J̇ q̇"));
            // Angular: ω̇ = d/dt(J_ω q̇(t)) with q̇(t) = q̇ + t q̈, first difference.
            let w = |t: f64, ws: &mut Workspace| {
                let jt = dm_jac(tool_jacobian(&robot, ws, &path(t)).unwrap());
                let qdt: Vec<f64> = (0..n).map(|i| qd[i] + t * qdd[i]).collect();
                (jt * dm_slice(&qdt)).rows(3, 3).into_owned()
            };
            let wd = (w(H, &mut ws) - w(-H, &mut ws)) / (2.0 * H);
            assert_close(&acc.rows(3, 3).into_owned(), &wd, 1e-7, 1e-9, &format!("{name}: ω̇ = J_ω q̈ + J̇_ω q̇"));
        }
    }
}

/// The geometric Jacobian of the built-in arm at q = 0 (straight up): joint k about its DH
/// `z_{k−1}`, the linear columns `z × (P − O)` with P = (0, 0, 1.020948).
#[test]
fn lwa4_jacobian_at_zero() {
    let r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let j = tool_jacobian(&r, &mut ws, &[0.0; 7]).unwrap().clone();
    // z_0 = +z, z_1 = −y, z_2 = +z, z_3 = −y, ... (α = ±π/2 alternating), heights of O_k.
    let lever = [1.020948, 1.020948 - 0.3, 0.0, 1.020948 - 0.628, 0.0, 1.020948 - 0.945248, 0.0];
    for c in 0..7 {
        let w = Vec3::new(j[(3, c)], j[(4, c)], j[(5, c)]);
        let v = Vec3::new(j[(0, c)], j[(1, c)], j[(2, c)]);
        if c % 2 == 0 {
            assert!((w - Vec3::z()).norm() < 1e-15, "z_{c} = {w}");
            assert!(v.norm() < 1e-15);
        } else {
            assert!((w + Vec3::y()).norm() < 1e-15, "z_{c} = {w}");
            // (−y) × (l z) = −l x
            assert!((v + Vec3::x() * lever[c]).norm() < 1e-15, "J_v[{c}] = {v}");
        }
    }
}
