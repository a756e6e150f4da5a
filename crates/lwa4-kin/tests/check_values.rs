//! docs/design.md §3 check values of the built-in LWA4.

use lwa4_kin::*;
use nalgebra::Vector3;

#[test]
fn tool_point_at_zero_is_straight_up() {
    let r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let p = tool_position(&r, &mut ws, &[0.0; 7]).unwrap();
    assert!((p - Vector3::new(0.0, 0.0, 1.020948)).norm() < 1e-12, "{p}");
}

#[test]
fn tool_point_and_manipulability_at_q0() {
    let r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let p = tool_position(&r, &mut ws, &LWA4_Q0).unwrap();
    println!("p(q0) = {p:.9}");
    assert!((p - Vector3::new(0.478922, 0.0, 0.793743)).norm() < 1e-6, "{p}");
    let w = manipulability(&r, &mut ws, &LWA4_Q0).unwrap();
    println!("w(q0) = {w:.9}");
    assert!((w - 0.039849).abs() < 1e-6, "{w}");
}

#[test]
fn gravity_torques_at_q0_have_the_documented_scale() {
    let r = Robot::lwa4();
    let mut ws = Workspace::new(&r);
    let g = gravity(&r, &mut ws, &LWA4_Q0).unwrap().clone();
    println!("G(q0) = {g:.6}");
    assert!((g[1].abs() - 14.2).abs() < 0.1, "{g}");
    assert!((g[3].abs() - 6.9).abs() < 0.1, "{g}");
    let tau = rnea(&r, &mut ws, &LWA4_Q0, &[0.0; 7], &[0.0; 7]).unwrap();
    assert!((tau - &g).norm() < 1e-12);
}
