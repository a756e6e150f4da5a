//! Hot calls allocate nothing once the `Workspace` is built.
//!
//! A counting `#[global_allocator]` (this test binary only) wraps the system allocator and
//! counts, per thread, every `alloc`, `alloc_zeroed` and `realloc`. Each hot call runs once
//! to warm up and then is measured on the same workspace; the count must stay 0.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use lwa4_kin::math::Vec3;
use lwa4_kin::*;

struct Counting;

thread_local! {
    // `const` initialisation: no lazy registration (which could itself allocate).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while running `f`.
fn allocations(mut f: impl FnMut()) -> usize {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

/// The counter works (so that the zeros below mean something).
#[test]
fn the_counter_counts() {
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 10]))) >= 1);
    assert_eq!(
        allocations(|| {
            std::hint::black_box([1u8; 10]);
        }),
        0
    );
}

type Hot = Box<dyn FnMut(&Robot, &mut Workspace)>;

fn hot_calls() -> Vec<(&'static str, Hot)> {
    let q = [0.3, -0.5, 0.7, -1.1, 0.4, 0.9, -0.2];
    let qd = [0.2, -0.1, 0.4, 0.3, -0.5, 0.2, 0.6];
    let qdd = [1.0, -2.0, 0.5, 0.3, -0.7, 2.0, 1.5];
    let tau = [5.0, -10.0, 3.0, 2.0, -1.0, 0.5, 0.1];
    let p = Vec3::new(0.01, 0.02, 0.03);
    let u = Vec3::new(0.6, 0.0, 0.8);
    macro_rules! hot {
        ($name:expr, |$r:ident, $w:ident| $body:expr) => {
            (
                $name,
                Box::new(move |$r: &Robot, $w: &mut Workspace| {
                    std::hint::black_box($body);
                }) as Hot,
            )
        };
    }
    vec![
        hot!("forward_kinematics", |r, w| forward_kinematics(r, w, &q).unwrap()),
        hot!("forward_velocity", |r, w| forward_velocity(r, w, &qd).unwrap()),
        hot!("tool_position", |r, w| tool_position(r, w, &q).unwrap()),
        hot!("link_poses", |r, w| link_poses(r, w, &q).unwrap().len()),
        hot!("link_poses_from_state", |r, w| link_poses_from_state(r, w).len()),
        hot!("link_origin_from_state", |r, w| link_origin_from_state(r, w, 4)),
        hot!("tool_jacobian", |r, w| tool_jacobian(r, w, &q).unwrap()[(0, 0)]),
        hot!("tool_jacobian_from_state", |r, w| tool_jacobian_from_state(r, w)[(0, 0)]),
        hot!("point_jacobian", |r, w| point_jacobian(r, w, &q, 5, &p).unwrap()[(0, 0)]),
        hot!("point_jacobian_from_state", |_r, w| point_jacobian_from_state(w, 5, &p)[(0, 0)]),
        hot!("point_jacobian_dot", |r, w| point_jacobian_dot(r, w, &q, &qd, 5, &p).unwrap()[(0, 0)]),
        hot!("point_jacobian_dot_from_state", |_r, w| point_jacobian_dot_from_state(w, 5, &p, &u)[(0, 0)]),
        hot!("tool_jacobian_dot", |r, w| tool_jacobian_dot(r, w, &q, &qd).unwrap()[(0, 0)]),
        hot!("tool_jacobian_dot_from_state", |r, w| tool_jacobian_dot_from_state(r, w)[(0, 0)]),
        hot!("tool_jdot_qd", |r, w| tool_jdot_qd(r, w, &q, &qd).unwrap()),
        hot!("tool_jdot_qd_from_state", |r, w| tool_jdot_qd_from_state(r, w, &qd)),
        hot!("rnea", |r, w| rnea(r, w, &q, &qd, &qdd).unwrap()[0]),
        hot!("bias", |r, w| bias(r, w, &q, &qd).unwrap()[0]),
        hot!("bias_from_state", |r, w| bias_from_state(r, w, &qd)[0]),
        hot!("coriolis", |r, w| coriolis(r, w, &q, &qd).unwrap()[0]),
        hot!("gravity", |r, w| gravity(r, w, &q).unwrap()[0]),
        hot!("gravity_from_state", |r, w| gravity_from_state(r, w)[0]),
        hot!("gravity_dot", |r, w| gravity_dot(r, w, &q, &qd).unwrap()[0]),
        hot!("gravity_dot_from_state", |r, w| gravity_dot_from_state(r, w)[0]),
        hot!("crba", |r, w| crba(r, w, &q).unwrap()[(0, 0)]),
        hot!("crba_from_state", |r, w| crba_from_state(r, w)[(0, 0)]),
        hot!("forward_dynamics", |r, w| forward_dynamics(r, w, &q, &qd, &tau).unwrap()[0]),
        hot!("forward_dynamics_from_state", |r, w| forward_dynamics_from_state(r, w, &qd, &tau).unwrap()[0]),
        hot!("aba_from_state", |r, w| aba_from_state(r, w, &qd, &tau).unwrap()[0]),
        hot!("forward_dynamics_crba", |r, w| forward_dynamics_crba(r, w, &q, &qd, &tau).unwrap()[0]),
        hot!("forward_dynamics_crba_from_state", |r, w| forward_dynamics_crba_from_state(r, w, &qd, &tau).unwrap()[0]),
        hot!("kinetic_energy", |r, w| kinetic_energy(r, w, &q, &qd).unwrap()),
        hot!("potential_energy", |r, w| potential_energy(r, w, &q).unwrap()),
        hot!("potential_energy_from_state", |r, w| potential_energy_from_state(r, w)),
        hot!("det_jjt", |r, w| det_jjt(r, w, &q).unwrap()),
        hot!("manipulability", |r, w| manipulability(r, w, &q).unwrap()),
        hot!("det_jjt_gradient", |r, w| det_jjt_gradient(r, w, &q).unwrap()[0]),
        hot!("det_jjt_gradient_dot", |r, w| det_jjt_gradient_dot(r, w, &q, &qd).unwrap()[0]),
        hot!("manipulability_gradient", |r, w| manipulability_gradient(r, w, &q).unwrap()[0]),
        hot!("manipulability_gradient_dot", |r, w| manipulability_gradient_dot(r, w, &q, &qd).unwrap()[0]),
        hot!("compatibility", |r, w| compatibility(r, w, &q, &u).unwrap()),
        hot!("compatibility_gradient", |r, w| compatibility_gradient(r, w, &q, &u).unwrap()[0]),
        hot!("compatibility_gradient_dot", |r, w| compatibility_gradient_dot(r, w, &q, &qd, &u).unwrap()[0]),
    ]
}

/// Every hot call of the built-in arm: zero allocations after the first call.
#[test]
fn hot_calls_allocate_nothing() {
    let robot = Robot::lwa4();
    let mut ws = Workspace::new(&robot);
    // The staged (`*_from_state`) calls read the stages left by the call before them.
    let mut calls = hot_calls();
    let mut offenders = vec![];
    for (name, f) in calls.iter_mut() {
        forward_kinematics(&robot, &mut ws, &[0.1; 7]).unwrap();
        forward_velocity(&robot, &mut ws, &[0.2; 7]).unwrap();
        f(&robot, &mut ws);
        let n = allocations(|| {
            for _ in 0..3 {
                f(&robot, &mut ws);
            }
        });
        if n > 0 {
            offenders.push(format!("{name}: {n} allocations"));
        }
    }
    assert!(offenders.is_empty(), "{offenders:#?}");
}

/// The same on a URDF robot with prismatic and fixed joints (other code paths in FK and the
/// measures' Hessian), 12 joints.
#[test]
fn hot_calls_allocate_nothing_on_a_urdf_robot() {
    let mut xml = String::from("<robot name=\"r\"><link name=\"l0\"/>");
    for k in 1..=12 {
        let kind = if k % 4 == 0 { "prismatic" } else { "revolute" };
        xml += &format!(
            "<link name=\"l{k}\"><inertial><origin xyz=\"0.05 0 0.1\"/><mass value=\"1\"/>\
             <inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.02\" iyz=\"0\" izz=\"0.03\"/></inertial></link>\
             <link name=\"f{k}\"/><joint name=\"fj{k}\" type=\"fixed\"><parent link=\"l{}\"/><child link=\"f{k}\"/>\
             <origin xyz=\"0 0.1 0.2\" rpy=\"0.1 0.2 0.3\"/></joint>\
             <joint name=\"j{k}\" type=\"{kind}\"><parent link=\"f{k}\"/><child link=\"l{k}\"/>\
             <axis xyz=\"0.3 -0.2 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>",
            k - 1
        );
    }
    xml += "</robot>";
    let robot = Robot::from_urdf_str(&xml, &UrdfOptions::default()).unwrap();
    assert_eq!(robot.dof(), 12);
    let mut ws = Workspace::new(&robot);
    let q = [0.1; 12];
    let qd = [0.3; 12];
    let u = Vec3::new(0.0, 1.0, 0.0);
    let n = allocations(|| {
        for _ in 0..2 {
            rnea(&robot, &mut ws, &q, &qd, &qd).unwrap();
            crba(&robot, &mut ws, &q).unwrap();
            forward_dynamics(&robot, &mut ws, &q, &qd, &qd).unwrap();
            forward_dynamics_crba(&robot, &mut ws, &q, &qd, &qd).unwrap();
            tool_jacobian_dot(&robot, &mut ws, &q, &qd).unwrap();
            tool_jdot_qd(&robot, &mut ws, &q, &qd).unwrap();
            det_jjt_gradient_dot(&robot, &mut ws, &q, &qd).unwrap();
            manipulability_gradient_dot(&robot, &mut ws, &q, &qd).unwrap();
            compatibility_gradient_dot(&robot, &mut ws, &q, &qd, &u).unwrap();
            gravity_dot(&robot, &mut ws, &q, &qd).unwrap();
            link_poses(&robot, &mut ws, &q).unwrap();
        }
    });
    assert_eq!(n, 0);
}
