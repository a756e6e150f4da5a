//! Dynamics (`rnea.rs`, `crba.rs`, `dynamics.rs`) on the whole zoo of robots (`aba.rs` has
//! its own file).
//!
//! Cross-checks between algorithms (to 1e-12 relative): RNEA = M q̈ + bias;
//! bias(q, 0) = gravity = RNEA(q, 0, 0); coriolis + G = bias; forward dynamics by the mass
//! matrix inverts RNEA; K = ½ q̇ᵀ M q̇. Against the reference models (independent, `common`):
//! `M = Σ m J_vᵀJ_v + J_ωᵀ I J_ω` (1e-12 relative), potential and kinetic energy. Against
//! central differences (step `H` = 1e-6, tolerance 1e-7 relative + 1e-9 · (1 + |f|)
//! absolute, f the differenced quantity, whose round-off ε|f|/H the quotient carries):
//! `∂P/∂q = G`, `Ġ`, the power balance `dK/dt + dP/dt = q̇ᵀ τ` along a trajectory, and
//! Lagrange's equations for the velocity terms, `C q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q`, with `M` the
//! reference mass matrix.

mod common;

use common::*;
use lwa4_kin::math::{Mat3, Vec3};
use lwa4_kin::*;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn dv(v: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(v)
}

// Deliberate repetition: each property opens with the same `zoo_cases` loop (set-up in common), as proptest! wants
// one test function per property.
proptest! {
    #![proptest_config(cases(12))]

    /// `τ = RNEA(q, q̇, q̈) = M(q) q̈ + C(q, q̇) q̇ + G(q)`, with the pieces from their own
    /// functions, and the special cases `RNEA(q, 0, 0) = G`, `bias(q, 0) = G`.
    #[test]
    fn rnea_is_mass_matrix_times_acceleration_plus_bias(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, mut ws, n, .. } in cases {
            for _ in 0..3 {
                let (q, qd, qdd) = state(&mut rng, &robot);
                let tau = dm_vec(rnea(&robot, &mut ws, &q, &qd, &qdd).unwrap());
                let m = crba(&robot, &mut ws, &q).unwrap().clone();
                let b = dm_vec(bias(&robot, &mut ws, &q, &qd).unwrap());
                let g = dm_vec(gravity(&robot, &mut ws, &q).unwrap());
                let c = dm_vec(coriolis(&robot, &mut ws, &q, &qd).unwrap());
                let mq = &m * dm_slice(&qdd);
                assert_close(&tau, &(&mq + &b), 1e-12, 1e-12, &format!("{name}: RNEA = M q̈ + bias"));
                assert_close(&b, &(&c + &g), 1e-12, 1e-12, &format!("{name}: bias = C q̇ + G"));
                let zero = vec![0.0; n];
                let g2 = dm_vec(rnea(&robot, &mut ws, &q, &zero, &zero).unwrap());
                assert_close(&g2, &g, 1e-12, 1e-12, &format!("{name}: RNEA(q, 0, 0) = G"));
                let g3 = dm_vec(bias(&robot, &mut ws, &q, &zero).unwrap());
                assert_close(&g3, &g, 1e-12, 1e-12, &format!("{name}: bias(q, 0) = G"));
                // Staged forms give the same numbers.
                forward_kinematics(&robot, &mut ws, &q).unwrap();
                prop_assert_eq!(&dm_vec(gravity_from_state(&robot, &mut ws)), &g);
                prop_assert_eq!(crba_from_state(&robot, &mut ws), &m);
                prop_assert_eq!(&dm_vec(bias_from_state(&robot, &mut ws, &qd)), &b);
            }
        }
    }

    /// `M(q)` from CRBA equals the textbook sum over bodies `Σ m J_vᵀ J_v + J_ωᵀ I J_ω`
    /// computed by the reference models (URDF side links merged or not), and is symmetric
    /// positive definite.
    #[test]
    fn mass_matrix_is_the_jacobian_sum_and_spd(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, reference, mut ws, .. } in cases {
            for _ in 0..3 {
                let q = rng.q(&robot);
                let m = crba(&robot, &mut ws, &q).unwrap().clone();
                assert_close(&m, &reference.mass_matrix(&q), 1e-12, 1e-14, &format!("{name}: M vs Σ JᵀIJ"));
                prop_assert_eq!(&m, &m.transpose(), "{}: M symmetric", name);
                let eig = m.clone().symmetric_eigenvalues();
                prop_assert!(eig.min() > 0.0, "{name}: eigenvalues {eig}");
                let mut l = DMatrix::zeros(robot.dof(), robot.dof());
                lwa4_kin::dynamics::cholesky_in_place(&m, &mut l).unwrap();
                assert_close(&(&l * l.transpose()), &m, 1e-13, 1e-15, "L Lᵀ = M");
                prop_assert!((0..robot.dof()).all(|i| (i + 1..robot.dof()).all(|j| l[(i, j)] == 0.0)), "L lower");
            }
        }
    }

    /// Forward dynamics by the mass matrix inverts RNEA: `RNEA(q, q̇, FD(q, q̇, τ)) = τ`, and
    /// leaves `M`, its factor and the bias in the workspace. (The articulated-body algorithm's
    /// own checks are in `aba.rs`.)
    #[test]
    fn forward_dynamics_crba_inverts_rnea(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, mut ws, n, .. } in cases {
            for _ in 0..3 {
                let (q, qd, qdd) = state(&mut rng, &robot);
                let tau = rng.vec(n, -20.0, 20.0);
                let a = forward_dynamics_crba(&robot, &mut ws, &q, &qd, &tau).unwrap().clone();
                let m = ws.mass.clone();
                let l = ws.chol.clone();
                let b = ws.tau.clone();
                assert_close(&(&l * l.transpose()), &m, 1e-13, 1e-15, &format!("{name}: ws.chol"));
                assert_close(&dm_vec(&(&m * &a + &b)), &dm_slice(&tau), 1e-11, 1e-11, &format!("{name}: M q̈ + b = τ"));
                let back = dm_vec(rnea(&robot, &mut ws, &q, &qd, a.as_slice()).unwrap());
                assert_close(&back, &dm_slice(&tau), 1e-10, 1e-10, &format!("{name}: RNEA(FD(τ)) = τ"));
                // And the other way round.
                let tau2 = rnea(&robot, &mut ws, &q, &qd, &qdd).unwrap().clone();
                let a2 = dm_vec(forward_dynamics_crba(&robot, &mut ws, &q, &qd, tau2.as_slice()).unwrap());
                let scale = 1.0 + max_abs(&dm_slice(&qdd));
                assert_close(&a2, &dm_slice(&qdd), 1e-9, 1e-9 * scale, &format!("{name}: FD(RNEA(q̈)) = q̈"));
            }
        }
    }

    /// Energies: `K = ½ q̇ᵀ M q̇` and the reference `Σ ½ m|ċ|² + ½ ωᵀIω`; `P` equals the
    /// reference; `∂P/∂q = G` (central differences).
    #[test]
    fn energies_and_gravity_as_potential_gradient(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, reference, mut ws, n, .. } in cases {
            let (q, qd, _) = state(&mut rng, &robot);
            let k = kinetic_energy(&robot, &mut ws, &q, &qd).unwrap();
            let m = crba(&robot, &mut ws, &q).unwrap().clone();
            let kq = 0.5 * dv(&qd).dot(&(&m * dv(&qd)));
            prop_assert!((k - kq).abs() <= 1e-12 * kq.abs() + 1e-14, "{name}: K {k} vs ½q̇ᵀMq̇ {kq}");
            let kr = reference.kinetic(&q, &qd);
            prop_assert!((k - kr).abs() <= 1e-12 * kr.abs() + 1e-14, "{name}: K {k} vs reference {kr}");
            let p = potential_energy(&robot, &mut ws, &q).unwrap();
            let pr = reference.potential(&q);
            prop_assert!((p - pr).abs() <= 1e-12 * (1.0 + pr.abs()), "{name}: P {p} vs reference {pr}");
            forward_kinematics(&robot, &mut ws, &q).unwrap();
            prop_assert_eq!(potential_energy_from_state(&robot, &ws), p);

            let g = dm_vec(gravity(&robot, &mut ws, &q).unwrap());
            let mut w2 = Workspace::new(&robot);
            let fd = DMatrix::from_fn(n, 1, |c, _| {
                let pp = potential_energy(&robot, &mut w2, &bump(&q, c, H)).unwrap();
                let pm = potential_energy(&robot, &mut w2, &bump(&q, c, -H)).unwrap();
                (pp - pm) / (2.0 * H)
            });
            // Round-off of the difference quotient: ε |P| / H.
            assert_close(&g, &fd, 1e-7, 1e-9 * (1.0 + p.abs()), &format!("{name}: G = ∂P/∂q"));
        }
    }

    /// `Ġ = (∂G/∂q) q̇` against central differences of `G` along `q̇`.
    #[test]
    fn gravity_dot_is_the_time_derivative_of_gravity(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, mut ws, mut w2, .. } in cases {
            let (q, qd, _) = state(&mut rng, &robot);
            let gd = dm_vec(gravity_dot(&robot, &mut ws, &q, &qd).unwrap());
            let fd = central(H, |t| dm_vec(gravity(&robot, &mut w2, &along(&q, &qd, t)).unwrap()));
            let g = dm_vec(gravity(&robot, &mut w2, &q).unwrap());
            // Round-off of the difference quotient is ε S / H, S the size of the terms that
            // make up G (of order m_total·|g|·reach), not |G| itself: they cancel at some q.
            let terms = max_abs(&g) + robot.total_mass() * 9.81;
            assert_close(&gd, &fd, 1e-7, 1e-9 * (1.0 + terms), &format!("{name}: Ġ"));
            forward_kinematics(&robot, &mut ws, &q).unwrap();
            forward_velocity(&robot, &mut ws, &qd).unwrap();
            prop_assert_eq!(&dm_vec(gravity_dot_from_state(&robot, &mut ws)), &gd);
        }
    }

    /// Power balance along `q(t) = q + t q̇ + ½ t² q̈` with `τ = RNEA(q, q̇, q̈)`:
    /// `d/dt (K + P) = q̇ᵀ τ` (no friction), central differences of the energies.
    #[test]
    fn power_balance(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, mut ws, n, .. } in cases {
            let (q, qd, qdd) = state(&mut rng, &robot);
            let tau = dv(rnea(&robot, &mut ws, &q, &qd, &qdd).unwrap().as_slice());
            let power = dv(&qd).dot(&tau);
            let energy = |t: f64, ws: &mut Workspace| {
                let qt: Vec<f64> = (0..n).map(|i| q[i] + t * qd[i] + 0.5 * t * t * qdd[i]).collect();
                let qdt: Vec<f64> = (0..n).map(|i| qd[i] + t * qdd[i]).collect();
                kinetic_energy(&robot, ws, &qt, &qdt).unwrap() + potential_energy(&robot, ws, &qt).unwrap()
            };
            let de = (energy(H, &mut ws) - energy(-H, &mut ws)) / (2.0 * H);
            let scale = power.abs().max(max_abs(&dm_vec(&tau)) * max_abs(&dm_slice(&qd)));
            let e0 = energy(0.0, &mut ws).abs();
            prop_assert!((de - power).abs() <= 1e-7 * scale + 1e-9 * (1.0 + e0), "{name}: dE/dt {de} vs q̇ᵀτ {power}");
        }
    }

    /// Lagrange's equations for the velocity terms, from the reference mass matrix alone:
    /// `C(q, q̇) q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q`, both derivatives by central differences.
    #[test]
    fn coriolis_follows_from_lagrange(seed in any::<u64>()) {
        let (mut rng, cases) = zoo_cases(seed);
        for ZooCase { name, robot, reference, mut ws, n, .. } in cases {
            let (q, qd, _) = state(&mut rng, &robot);
            let c = dm_vec(coriolis(&robot, &mut ws, &q, &qd).unwrap());
            let qdv = dm_slice(&qd);
            let mdot = central(H, |t| reference.mass_matrix(&along(&q, &qd, t)));
            let dk = DMatrix::from_fn(n, 1, |k, _| {
                let kp = (qdv.transpose() * reference.mass_matrix(&bump(&q, k, H)) * &qdv)[0];
                let km = (qdv.transpose() * reference.mass_matrix(&bump(&q, k, -H)) * &qdv)[0];
                (kp - km) / (2.0 * H)
            });
            let lagrange = &mdot * &qdv - dk * 0.5;
            let k2 = (qdv.transpose() * reference.mass_matrix(&q) * &qdv)[0];
            assert_close(&c, &lagrange, 1e-7, 1e-9 * (1.0 + k2), &format!("{name}: C q̇ vs Lagrange"));
        }
    }
}

/// The built-in inertias are docs/design.md §3's table: masses, and uniform solids (cylinders along
/// O_{k−1}→O_k or O7→tool, spheres at O2, O4, O6) at q = 0, where the arm is straight up.
#[test]
fn lwa4_inertias_are_the_documented_solids() {
    let r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let poses = link_poses(&r, &mut ws, &[0.0; 7]).unwrap().to_vec();
    let masses = [3.6, 2.0, 2.0, 1.2, 1.2, 1.9, 0.05];
    // Centre of mass heights at q = 0 (segment midpoints or sphere centres).
    let com_z = [0.15, 0.3, 0.464, 0.628, 0.786624, 0.945248, 0.945248 + 0.0757 / 2.0];
    let cyl = |m: f64, len: f64| {
        let (rr, t) = (0.06f64 * 0.06, m * (3.0 * 0.06 * 0.06 + len * len) / 12.0);
        Mat3::from_diagonal(&Vec3::new(t, t, 0.5 * m * rr))
    };
    let sph = |m: f64| Mat3::from_diagonal_element(0.4 * m * 0.07 * 0.07);
    let world_i = [cyl(3.6, 0.3), sph(2.0), cyl(2.0, 0.328), sph(1.2), cyl(1.2, 0.317248), sph(1.9), cyl(0.05, 0.0757)];
    let mut total = 0.0;
    for k in 1..=7 {
        let i = r.inertia(k).unwrap();
        assert_eq!(i.mass, masses[k - 1], "mass of link {k}");
        total += i.mass;
        let c = poses[k].transform_point(&i.com.into()).coords;
        assert!((c - Vec3::new(0.0, 0.0, com_z[k - 1])).norm() < 1e-15, "com of link {k}: {c}");
        let rot = poses[k].rotation.to_rotation_matrix().into_inner();
        let iw = rot * i.inertia * rot.transpose();
        assert!((iw - world_i[k - 1]).norm() < 1e-15, "inertia of link {k}: {iw} vs {}", world_i[k - 1]);
    }
    assert!((r.total_mass() - total).abs() < 1e-15);
    assert_eq!(r.gravity(), Vec3::new(0.0, 0.0, -9.81));
}

/// Gravity at the thesis start q0 (docs/design.md §3: ≈ 14.2 N·m on joint 2, 6.9 N·m on joint 4),
/// zero on the joints with vertical axes, and with the sign of the potential energy's
/// change, `G · δq = δP`.
#[test]
fn lwa4_gravity_at_q0() {
    let r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let g = gravity(&r, &mut ws, &LWA4_Q0).unwrap().clone();
    assert!((g[1].abs() - 14.2).abs() < 0.1 && (g[3].abs() - 6.9).abs() < 0.1, "{g}");
    // Joints 1, 3, 5, 7 rotate about vertical axes at q0: no gravity torque.
    for c in [0, 2, 4, 6] {
        assert!(g[c].abs() < 1e-12, "G[{c}] = {}", g[c]);
    }
    let dq = [0.0, -1e-7, 0.0, 0.0, 0.0, 0.0, 0.0];
    let p0 = potential_energy(&r, &mut ws, &LWA4_Q0).unwrap();
    let p1 = potential_energy(&r, &mut ws, &along(&LWA4_Q0, &dq, 1.0)).unwrap();
    assert!(((p1 - p0) - g[1] * dq[1]).abs() < 1e-12);
}

/// Scaling masses scales M, G and τ by the same factor (inertia is linear in the masses).
#[test]
fn scaled_masses_scale_the_dynamics() {
    let r = Robot::lwa4();
    let r2 = r.with_scaled_masses(1.7).unwrap();
    let mut ws = Workspace::new(&r);
    let mut rng = Gen::new(3);
    let (q, qd, qdd) = state(&mut rng, &r);
    let m = crba(&r, &mut ws, &q).unwrap().clone();
    let tau = rnea(&r, &mut ws, &q, &qd, &qdd).unwrap().clone();
    let m2 = crba(&r2, &mut ws, &q).unwrap().clone();
    let tau2 = rnea(&r2, &mut ws, &q, &qd, &qdd).unwrap().clone();
    assert_close(&m2, &(&m * 1.7), 1e-14, 1e-15, "M scaled");
    assert_close(&dm_vec(&tau2), &dm_vec(&(&tau * 1.7)), 1e-14, 1e-14, "τ scaled");
    assert!((r2.total_mass() - 1.7 * r.total_mass()).abs() < 1e-13);
}

/// Gravity is a setting: zero gravity gives G = 0 and RNEA = M q̈ + C q̇; a sideways gravity
/// gives the reference potential's gradient.
#[test]
fn gravity_is_settable() {
    let mut r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let mut rng = Gen::new(11);
    let (q, qd, qdd) = state(&mut rng, &r);
    r.set_gravity(Vec3::zeros()).unwrap();
    assert!(gravity(&r, &mut ws, &q).unwrap().iter().all(|v| *v == 0.0));
    let tau = rnea(&r, &mut ws, &q, &qd, &qdd).unwrap().clone();
    let m = crba(&r, &mut ws, &q).unwrap().clone();
    let c = coriolis(&r, &mut ws, &q, &qd).unwrap().clone();
    assert_close(&dm_vec(&tau), &dm_vec(&(&m * dv(&qdd) + c)), 1e-12, 1e-12, "zero gravity");
    r.set_gravity(Vec3::new(3.0, -4.0, 1.0)).unwrap();
    let g = dm_vec(gravity(&r, &mut ws, &q).unwrap());
    let fd = DMatrix::from_fn(7, 1, |k, _| {
        let pp = potential_energy(&r, &mut ws, &bump(&q, k, H)).unwrap();
        let pm = potential_energy(&r, &mut ws, &bump(&q, k, -H)).unwrap();
        (pp - pm) / (2.0 * H)
    });
    assert_close(&g, &fd, 1e-7, 1e-8, "sideways gravity");
}

/// The Cholesky helpers on their own: solve a random SPD system, reject an indefinite one.
#[test]
fn cholesky_helpers() {
    let mut rng = Gen::new(5);
    let a = DMatrix::from_fn(5, 5, |_, _| rng.range(-1.0, 1.0));
    let m = &a * a.transpose() + DMatrix::identity(5, 5) * 0.5;
    let mut l = DMatrix::zeros(5, 5);
    lwa4_kin::dynamics::cholesky_in_place(&m, &mut l).unwrap();
    let b = DVector::from_fn(5, |_, _| rng.range(-1.0, 1.0));
    let mut x = b.clone();
    lwa4_kin::dynamics::cholesky_solve_in_place(&l, &mut x);
    assert!((&m * &x - &b).norm() < 1e-13);
    let mut bad = m.clone();
    bad[(2, 2)] = -1.0;
    assert!(matches!(lwa4_kin::dynamics::cholesky_in_place(&bad, &mut l), Err(KinError::Singular(_))));
}
