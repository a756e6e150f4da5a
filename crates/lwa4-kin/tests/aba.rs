//! The articulated-body algorithm (`aba.rs`): `Robot`'s forward dynamics.
//!
//! Checked against the mass-matrix route (`forward_dynamics_crba`: RNEA, CRBA, Cholesky;
//! both solve thesis eq. 5.8 for `q̈`) to 1e-10 relative, on the built-in arm, the
//! repository's URDF of it, the real SCHUNK LWA4D description (`models/lwa4d/lwa4d.urdf`,
//! inertias off the link frames), a heavier variant and the whole zoo of random DH and URDF
//! robots with prismatic joints; and against RNEA: `RNEA(q, q̇, ABA(q, q̇, τ)) = τ`. The
//! staged forms (`forward_dynamics_from_state`, `aba_from_state`) equal the full one bitwise,
//! and the body velocities it leaves are forward velocity's. (Errors: `errors.rs`.)

mod common;

use std::path::PathBuf;

use common::*;
use lwa4_kin::*;
use proptest::prelude::*;

/// A file of the repository, by its path from the repository root.
fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(path)
}

/// ABA and CRBA + Cholesky give the same q̈ (both solve eq. 5.8), for the built-in arm
/// and URDF robots with offset inertias, at random states.
#[test]
fn aba_matches_the_mass_matrix_solution() {
    let load = |path: &str| {
        let file = repo(path);
        Robot::from_urdf_file(&file, &Default::default())
            .unwrap_or_else(|e| panic!("{} is part of the repository and must load: {e}", file.display()))
    };
    let robots = [
        Robot::lwa4(),
        // The repository's URDF of the same arm, and the public LWA4D description, whose
        // inertias sit off the link frames.
        load("models/lwa4.urdf"),
        load("models/lwa4d/lwa4d.urdf"),
        // A heavier, lopsided variant: scaled masses.
        Robot::lwa4().with_scaled_masses(3.7).unwrap(),
    ];
    assert_eq!(robots[2].dof(), 7, "the LWA4D chain");
    let mut rng = Gen::new(7);
    for robot in &robots {
        let n = robot.dof();
        let mut ws = Workspace::new(robot);
        let mut ws2 = Workspace::new(robot);
        for trial in 0..200 {
            let q = if trial == 0 { LWA4_Q0.to_vec() } else { rng.vec(n, -3.0, 3.0) };
            let qd = rng.vec(n, -2.0, 2.0);
            let tau = rng.vec(n, -20.0, 20.0);
            forward_kinematics(robot, &mut ws, &q).unwrap();
            let qdd = forward_dynamics_from_state(robot, &mut ws, &qd, &tau).unwrap();
            let reference = forward_dynamics_crba(robot, &mut ws2, &q, &qd, &tau).unwrap();
            let scale = 1.0 + reference.amax();
            for i in 0..n {
                assert!(
                    (qdd[i] - reference[i]).abs() < 1e-10 * scale,
                    "{} trial {trial} joint {i}: {} vs {}",
                    robot.name(),
                    qdd[i],
                    reference[i]
                );
            }
        }
    }
}

/// An inertia changed after construction reaches the algorithm (the robot's per-link
/// constants follow `set_inertia`): ABA still equals the mass-matrix route, and differs
/// from the unchanged arm's.
#[test]
fn aba_follows_set_inertia() {
    let mut robot = Robot::lwa4();
    let heavy = Inertia::solid_sphere(4.0, 0.05, math::Vec3::new(0.02, -0.01, 0.03));
    robot.set_inertia(7, heavy).unwrap();
    let (q, qd, tau) = (LWA4_Q0, [0.3, -0.2, 0.5, 0.1, -0.4, 0.7, 0.2], [1.0, 12.0, -0.5, 5.0, 0.2, -0.3, 0.1]);
    let mut ws = Workspace::new(&robot);
    let a = dm_vec(forward_dynamics(&robot, &mut ws, &q, &qd, &tau).unwrap());
    let b = dm_vec(forward_dynamics_crba(&robot, &mut ws, &q, &qd, &tau).unwrap());
    assert_close(&a, &b, 1e-10, 1e-10, "ABA = CRBA after set_inertia");
    let before = dm_vec(forward_dynamics(&Robot::lwa4(), &mut ws, &q, &qd, &tau).unwrap());
    assert!(max_abs(&(&a - &before)) > 1e-3, "the new inertia changes q̈");
}

// Deliberate repetition: each property opens with the same `zoo_cases` loop (set-up in common), as proptest! wants
// one test function per property.
proptest! {
    #![proptest_config(cases(12))]

    /// On every robot of the zoo (revolute and prismatic joints, DH and URDF, 1 to 12
    /// joints): ABA equals the mass-matrix route, inverts RNEA, leaves forward velocity's body
    /// velocities in `ws.vel`, and its staged form gives the same numbers bitwise.
    #[test]
    fn aba_on_the_zoo(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, mut ws, n, .. } in cases {
            for _ in 0..3 {
                let (q, qd, _) = state(&mut rng, &robot);
                let tau = rng.vec(n, -20.0, 20.0);
                let a = forward_dynamics(&robot, &mut ws, &q, &qd, &tau).unwrap().clone();
                let vel = ws.vel.clone();
                let b = forward_dynamics_crba(&robot, &mut ws, &q, &qd, &tau).unwrap().clone();
                let scale = 1.0 + b.amax();
                assert_close(&dm_vec(&a), &dm_vec(&b), 1e-10, 1e-10 * scale, &format!("{name}: ABA = CRBA"));
                let back = dm_vec(rnea(&robot, &mut ws, &q, &qd, a.as_slice()).unwrap());
                assert_close(&back, &dm_slice(&tau), 1e-10, 1e-10, &format!("{name}: RNEA(ABA(τ)) = τ"));
                forward_kinematics(&robot, &mut ws, &q).unwrap();
                prop_assert_eq!(forward_dynamics_from_state(&robot, &mut ws, &qd, &tau).unwrap(), &a);
                prop_assert_eq!(aba_from_state(&robot, &mut ws, &qd, &tau).unwrap(), &a);
                forward_velocity(&robot, &mut ws, &qd).unwrap();
                prop_assert_eq!(&ws.vel, &vel, "{}: ws.vel", name);
            }
        }
    }
}
