//! The position-row products of `math.rs` against nalgebra's general matrix products of the
//! 3×n block `J = rows 0..3` (to 1e-13 relative), on random Jacobians of every shape in the
//! zoo, and `jjt_dot` against central differences of `jjt` along a trajectory (step 1e-6,
//! tolerance 1e-7 relative + 1e-9 absolute).

mod common;

use common::*;
use lwa4_kin::math::{Jacobian, Vec3, j_mul, jjt, jjt_dot, jt_mul, jt_mul_add, ut_jjt_u};
use lwa4_kin::*;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// The position rows as a general 3×n matrix.
fn rows(j: &Jacobian) -> DMatrix<f64> {
    DMatrix::from_fn(3, j.ncols(), |r, c| j[(r, c)])
}

fn random_jacobian(rng: &mut Gen, n: usize) -> Jacobian {
    let mut j = Jacobian::zeros(n);
    for x in j.iter_mut() {
        *x = rng.range(-2.0, 2.0);
    }
    j
}

proptest! {
    #![proptest_config(cases(24))]

    /// `jjt`, `jjt_dot`, `ut_jjt_u`, `j_mul`, `jt_mul` and `jt_mul_add` equal the products of
    /// the 3×n matrices they stand for.
    #[test]
    fn products_match_the_matrix_products(seed in any::<u64>()) {
        let mut rng = Gen::new(seed);
        for n in [1, 3, 6, 7, 12] {
            let (j, jd) = (random_jacobian(&mut rng, n), random_jacobian(&mut rng, n));
            let (jp, jdp) = (rows(&j), rows(&jd));
            let a = DMatrix::from_column_slice(3, 3, jjt(&j).as_slice());
            assert_close(&a, &(&jp * jp.transpose()), 1e-13, 1e-13, "J Jᵀ");
            let ad = DMatrix::from_column_slice(3, 3, jjt_dot(&j, &jd).as_slice());
            let want = &jdp * jp.transpose() + &jp * jdp.transpose();
            assert_close(&ad, &want, 1e-13, 1e-13, "J̇ Jᵀ + J J̇ᵀ");
            let u = rng.unit3();
            let ud = DMatrix::from_column_slice(3, 1, u.as_slice());
            let c = (ud.transpose() * &jp * jp.transpose() * &ud)[(0, 0)];
            assert_close(&dm_scalar(ut_jjt_u(&j, &u)), &dm_scalar(c), 1e-13, 1e-13, "uᵀ J Jᵀ u");
            let x = rng.vec(n, -1.0, 1.0);
            assert_close(&dm3(&j_mul(&j, &x)), &(&jp * dm_slice(&x)), 1e-13, 1e-13, "J x");
            let v = rng.vec3(-1.0, 1.0);
            let vd = DMatrix::from_column_slice(3, 1, v.as_slice());
            let mut out = DVector::from_element(n, f64::NAN);
            jt_mul(&j, &v, &mut out);
            assert_close(&dm_vec(&out), &(jp.transpose() * &vd), 1e-13, 1e-13, "Jᵀ v");
            let start = DVector::from_vec(rng.vec(n, -1.0, 1.0));
            let mut acc = start.clone();
            jt_mul_add(&j, &v, -0.7, &mut acc);
            let want = dm_vec(&start) + jp.transpose() * &vd * -0.7;
            assert_close(&dm_vec(&acc), &want, 1e-13, 1e-13, "out + s Jᵀ v");
        }
    }

    /// `jjt_dot(J, J̇)` is the time derivative of `jjt(J)` along a motion of every robot of
    /// the zoo (the tool Jacobian and its derivative at `(q, q̇)`, central differences of
    /// `jjt` along `q + t q̇`).
    #[test]
    fn jjt_dot_is_the_derivative_of_jjt(seed in any::<u64>()) {
        let mut rng = Gen::new(seed);
        for (name, robot, _) in zoo(seed) {
            let mut ws = Workspace::new(&robot);
            let (q, qd, _) = state(&mut rng, &robot);
            let j = tool_jacobian(&robot, &mut ws, &q).unwrap().clone();
            let jd = tool_jacobian_dot(&robot, &mut ws, &q, &qd).unwrap().clone();
            let got = DMatrix::from_column_slice(3, 3, jjt_dot(&j, &jd).as_slice());
            let fd = central(1e-6, |t| {
                let jt = tool_jacobian(&robot, &mut ws, &along(&q, &qd, t)).unwrap();
                DMatrix::from_column_slice(3, 3, jjt(jt).as_slice())
            });
            assert_close(&got, &fd, 1e-7, 1e-9, &format!("{name}: d/dt J Jᵀ"));
        }
    }
}

/// A zero direction gives zero compatibility; the sum runs over every column.
#[test]
fn ut_jjt_u_of_a_single_column() {
    let mut j = Jacobian::zeros(1);
    j[(0, 0)] = 3.0;
    j[(1, 0)] = 4.0;
    assert_eq!(ut_jjt_u(&j, &Vec3::new(0.6, 0.8, 0.0)), 25.0);
    assert_eq!(ut_jjt_u(&j, &Vec3::zeros()), 0.0);
    assert_eq!(jjt(&j)[(0, 1)], 12.0);
}
