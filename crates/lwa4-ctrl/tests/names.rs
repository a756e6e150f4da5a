//! One vocabulary: `lwa4_ctrl::names` reads and writes every enum by its serde name.

use lwa4_ctrl::{BiasModel, CtrlError, EscapeLaw, ImpactMode, ObjectiveSpec, PathSegment, PinvPolicy, names};
use lwa4_kin::math::Vec3;

#[test]
fn unit_enums_parse_and_print_their_serde_names() {
    for m in [BiasModel::Gravity, BiasModel::Full] {
        let n = names::name(&m);
        assert_eq!(serde_json::to_value(m).unwrap(), serde_json::Value::String(n.clone()));
        assert_eq!(names::parse::<BiasModel>("model", &n).unwrap(), m);
    }
    assert_eq!(names::variants::<BiasModel>(), ["gravity", "full"]);
    assert_eq!(names::variants::<ImpactMode>(), ["maximize", "minimize"]);
    assert_eq!(names::parse::<ImpactMode>("mode", "minimize").unwrap(), ImpactMode::Minimize);
}

#[test]
fn an_unknown_name_lists_the_valid_ones() {
    let e = names::parse::<BiasModel>("--model", "Gravity").unwrap_err();
    match &e {
        CtrlError::UnknownName { what, got, expected } => {
            assert_eq!((what.as_str(), got.as_str()), ("--model", "Gravity"));
            assert_eq!(expected, &["gravity", "full"]);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(e.to_string(), "--model: unknown name 'Gravity'; expected one of 'gravity', 'full'");
    assert!(names::parse::<BiasModel>("model", "").is_err());
}

#[test]
fn tagged_enums_are_named_by_their_type_tag() {
    assert_eq!(names::name(&PinvPolicy::Exact), "exact");
    assert_eq!(names::name(&PinvPolicy::damped()), "damped");
    assert_eq!(names::name(&PinvPolicy::svd()), "svd");
    assert_eq!(names::name(&EscapeLaw::Thesis), "thesis");
    assert_eq!(names::name(&EscapeLaw::Soi { influence: 0.2, safety: 0.02 }), "soi");
    assert_eq!(names::name(&PathSegment::Hold { duration: 1.0 }), "hold");
    assert_eq!(names::name(&ObjectiveSpec::Singularity { k: 50.0 }), "singularity");
    assert_eq!(names::name(&ObjectiveSpec::ImpactForce { k: 1.0, u: Vec3::x(), maximize: true }), "impact_force");
    // Not an enum: no name, and no variants.
    assert_eq!(names::name(&1.0), "");
    assert!(names::variants::<f64>().is_empty());
}

/// The objectives' `name()` (used in messages) is their scenario name.
#[test]
fn objective_names_are_their_spec_types() {
    let specs = [
        r#"{"type": "joint_motion"}"#,
        r#"{"type": "singularity"}"#,
        r#"{"type": "impact_force", "k": 1}"#,
        r#"{"type": "obstacles", "spheres": []}"#,
        r#"{"type": "joint_limits"}"#,
        r#"{"type": "potential_energy"}"#,
        r#"{"type": "sum", "terms": [{"objective": {"type": "joint_limits"}}]}"#,
    ];
    for json in specs {
        let spec: ObjectiveSpec = serde_json::from_str(json).unwrap();
        assert_eq!(spec.build().unwrap().name(), names::name(&spec), "{json}");
    }
}
