//! The saved form of a model (`state.rs`): `Robot::from_state(&r.to_state())` is `r` to the
//! last bit — every field and every cache — for every kind of model, through a binary
//! encoding too (CBOR, what the Python module pickles with), and a state that was altered
//! is a typed error, never a wrong model or a panic.
//!
//! "To the last bit" is checked on the `Debug` text of the whole model: Rust prints every
//! `f64` in its shortest round-trip form, `-0.0` included, so two models print alike only
//! if every float of both is the same bits (`==` on floats would take `0.0 == -0.0`).

mod common;

use common::*;
use lwa4_kin::math::Vec3;
use lwa4_kin::*;

fn model(path: &str) -> String {
    std::fs::read_to_string(format!("{}/../../models/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// Every kind of model: built-in, DH, URDF (merged fixed links, locked and merged subtrees,
/// a dropped subtree, locked at given positions), mass-scaled, changed by every setter, and
/// the random zoo of the other tests.
fn robots() -> Vec<(String, Robot)> {
    let mut v: Vec<(String, Robot)> = vec![("lwa4".into(), Robot::lwa4())];
    let panda = model("panda/panda.urdf");
    let tcp = |locked: Vec<(String, f64)>, drop_locked| UrdfOptions {
        tip: Some("panda_hand_tcp".into()),
        locked,
        drop_locked,
        tool_offset: Vec3::new(0.0, 0.0, 1.0 / 3.0),
        ..Default::default()
    };
    v.push(("panda (fingers locked, merged)".into(), Robot::from_urdf_str(&panda, &tcp(vec![], false)).unwrap()));
    v.push((
        "panda (fingers at 0.02)".into(),
        Robot::from_urdf_str(&panda, &tcp(vec![("panda_finger_joint1".into(), 0.02)], false)).unwrap(),
    ));
    v.push(("panda (fingers dropped)".into(), Robot::from_urdf_str(&panda, &tcp(vec![], true)).unwrap()));
    v.push((
        "panda (joint 7 locked)".into(),
        Robot::from_urdf_str(&panda, &tcp(vec![("panda_joint7".into(), 0.3)], false)).unwrap(),
    ));
    let collision = Robot::from_urdf_str(&model("panda/panda_collision.urdf"), &tcp(vec![], false)).unwrap();
    assert!(!collision.collision().shapes.is_empty(), "panda_collision.urdf has <collision> primitives");
    v.push(("panda with collision primitives".into(), collision));
    v.push(("lwa4d".into(), Robot::from_urdf_str(&model("lwa4d/lwa4d.urdf"), &UrdfOptions::default()).unwrap()));
    v.push((
        "lwa4 on a linear axis".into(),
        Robot::from_urdf_str(&model("lwa4_linear_axis.urdf"), &UrdfOptions::default()).unwrap(),
    ));
    let scaled = Robot::lwa4().with_scaled_masses(1.0 / 3.0).unwrap();
    v.push(("lwa4 x 1/3".into(), scaled));
    let mut edited = Robot::from_urdf_str(&panda, &tcp(vec![], false)).unwrap().with_scaled_masses(1.1).unwrap();
    edited.set_gravity(Vec3::new(0.1, -0.2, -9.7)).unwrap();
    edited.set_tool_offset(Vec3::new(0.01, -0.02, 0.1 / 3.0)).unwrap();
    edited
        .set_limits(
            2,
            JointLimits {
                lower: -0.5,
                upper: f64::INFINITY,
                velocity: 1.0 / 7.0,
                effort: 0.0,
                acceleration: 3.0 / 7.0,
            },
        )
        .unwrap();
    let mut rng = Gen::new(11);
    edited.set_inertia(4, rng.inertia()).unwrap();
    v.push(("panda, every setter".into(), edited));
    for (name, r, _) in zoo(5) {
        v.push((format!("zoo {name}"), r));
    }
    v
}

fn same_bits(a: &Robot, b: &Robot) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

#[test]
fn every_kind_of_model_comes_back_to_the_last_bit() {
    for (name, r) in robots() {
        let state = r.to_state();
        let back = Robot::from_state(&state).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(same_bits(&r, &back), "{name}: the restored model differs");
        assert_eq!(back, r, "{name}");
        assert_eq!(back.to_state(), state, "{name}");
        // Through CBOR bytes (serde on `Robot` itself), as the Python module pickles.
        let mut bytes = Vec::new();
        ciborium::into_writer(&r, &mut bytes).unwrap();
        let decoded: Robot = ciborium::from_reader(bytes.as_slice()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(same_bits(&r, &decoded), "{name}: the CBOR round trip differs");
    }
}

#[test]
fn a_restored_model_computes_the_same_bits() {
    let mut rng = Gen::new(17);
    for (name, r) in robots() {
        let back = Robot::from_state(&r.to_state()).unwrap();
        let (mut w1, mut w2) = (Workspace::new(&r), Workspace::new(&back));
        for _ in 0..3 {
            let (q, qd, qdd) = state(&mut rng, &r);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            let a = rnea(&r, &mut w1, &q, &qd, &qdd).unwrap().as_slice().to_vec();
            let b = rnea(&back, &mut w2, &q, &qd, &qdd).unwrap().as_slice().to_vec();
            assert_eq!(bits(&a), bits(&b), "{name}: rnea");
            let a = tool_jacobian(&r, &mut w1, &q).unwrap().as_slice().to_vec();
            let b = tool_jacobian(&back, &mut w2, &q).unwrap().as_slice().to_vec();
            assert_eq!(bits(&a), bits(&b), "{name}: jacobian");
            let a = crba(&r, &mut w1, &q).unwrap().as_slice().to_vec();
            let b = crba(&back, &mut w2, &q).unwrap().as_slice().to_vec();
            assert_eq!(bits(&a), bits(&b), "{name}: crba");
        }
    }
}

/// Each alteration of a good state and the error kind it must give.
#[test]
fn an_altered_state_is_a_typed_error() {
    let good = Robot::lwa4().to_state();
    type Edit = fn(&mut RobotState);
    let cases: [(&str, Edit, &str); 10] = [
        ("a non-unit axis", |s| s.joints[2].axis = [0.0, 0.0, 2.0], "unit vector"),
        ("a zero axis", |s| s.joints[2].axis = [0.0; 3], "zero or non-finite axis"),
        ("a non-unit quaternion", |s| s.joints[1].placement.rotation = [0.5, 0.0, 0.0, 1.0], "unit quaternion"),
        ("a NaN translation", |s| s.links[0].frame.translation[1] = f64::NAN, "not finite"),
        ("a negative mass", |s| s.links[3].mass = -1.0, "mass"),
        ("an unphysical tensor", |s| s.links[3].inertia[0][0] = -1.0, "link"),
        ("lower > upper", |s| s.joints[0].limits.lower = 10.0, "lower"),
        ("one link too few", |s| drop(s.links.pop()), "joints but"),
        ("no joint", |s| (s.joints.clear(), s.links.clear()).1, "no moving joint"),
        ("gravity beyond the bounds", |s| s.gravity = [0.0, 0.0, 1e300], "gravity"),
    ];
    for (what, edit, says) in cases {
        let mut s = good.clone();
        edit(&mut s);
        let e = Robot::from_state(&s).expect_err(what);
        assert!(e.to_string().contains(says), "{what}: {e}");
    }
    // Bytes that are no state, or a state with a field it does not know, are a decoding
    // error (serde's), not a panic.
    let mut bytes = Vec::new();
    ciborium::into_writer(&good, &mut bytes).unwrap();
    for cut in [0, 1, bytes.len() / 2, bytes.len() - 1] {
        assert!(ciborium::from_reader::<Robot, _>(&bytes[..cut]).is_err(), "cut at {cut}");
    }
    let mut value: ciborium::Value = ciborium::from_reader(bytes.as_slice()).unwrap();
    if let ciborium::Value::Map(m) = &mut value {
        m.push((ciborium::Value::Text("extra".into()), ciborium::Value::Integer(1.into())));
    }
    let mut extra = Vec::new();
    ciborium::into_writer(&value, &mut extra).unwrap();
    let e = ciborium::from_reader::<Robot, _>(extra.as_slice()).unwrap_err();
    assert!(e.to_string().contains("extra"), "{e}");
}

/// The collision geometry of a state is checked on restore too: each alteration and the
/// words its error must say.
#[test]
fn an_altered_collision_geometry_is_a_typed_error() {
    let opts = UrdfOptions { tip: Some("panda_hand_tcp".into()), ..Default::default() };
    let good = Robot::from_urdf_str(&model("panda/panda_collision.urdf"), &opts).unwrap().to_state();
    assert!(!good.collision.shapes.is_empty() && !good.collision.capsule_bodies.is_empty());
    assert!(Robot::from_state(&good).is_ok());
    type Edit = fn(&mut RobotState);
    let cases: [(&str, Edit, &str); 5] = [
        ("a shape on a body past the last", |s| s.collision.shapes[0].body = 99, "bodies 0..="),
        ("one capsule flag for every body", |s| s.collision.capsule_bodies.truncate(1), "capsule_bodies has 1"),
        ("a negative radius", |s| s.collision.shapes[0].primitive = Primitive::Sphere { radius: -1.0 }, "radius"),
        ("a zero box side", |s| s.collision.shapes[0].primitive = Primitive::Box { size: [0.1, 0.0, 0.1] }, "size y"),
        (
            "a non-unit shape quaternion",
            |s| s.collision.shapes[0].pose.rotation = [0.5, 0.0, 0.0, 1.0],
            "unit quaternion",
        ),
    ];
    for (what, edit, says) in cases {
        let mut s = good.clone();
        edit(&mut s);
        let e = Robot::from_state(&s).expect_err(what);
        assert!(e.to_string().contains(says), "{what}: {e}");
    }
}
