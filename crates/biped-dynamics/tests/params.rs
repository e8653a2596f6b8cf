//! Parameters (model Table 1 and §10): defaults, the JSON file format, and validation
//! errors that name the field and the value.

use biped_dynamics::{
    ModelParams, ParamsError, Passive, PointFootCompass, SimError, StepOutcome, Variant,
    WalkProgress, Walker,
};

#[test]
fn defaults_are_the_cards_table_1() {
    let p = ModelParams::default();
    assert_eq!(p.gravity, 9.81);
    assert_eq!(p.slope, 0.03);
    assert_eq!(p.hip_mass, 4.0);
    for s in [p.thigh, p.shank] {
        assert_eq!((s.length, s.mass, s.com), (0.33, 0.5, 0.165));
        assert!((s.inertia - 0.0045375).abs() < 1e-15);
    }
    assert_eq!((p.foot.radius, p.foot.mass), (0.13, 0.02));
    assert_eq!(p.knee.min, 0.0);
    assert_eq!(p.knee.max, std::f64::consts::FRAC_PI_4);
    assert!((p.total_mass() - 6.04).abs() < 1e-12);
    assert!((p.leg_length() - 0.66).abs() < 1e-15);
}

#[test]
fn the_cards_json_example_is_the_default_and_missing_fields_keep_defaults() {
    let card = r#"{
      "gravity": 9.81, "slope": 0.03, "hip_mass": 4.0,
      "thigh": { "length": 0.33, "mass": 0.5, "com": 0.165, "inertia": 0.0045375 },
      "shank": { "length": 0.33, "mass": 0.5, "com": 0.165, "inertia": 0.0045375 },
      "foot":  { "radius": 0.13, "mass": 0.02 },
      "knee":  { "min": 0.0, "max": 0.7853981633974483 }
    }"#;
    let p = ModelParams::from_json_str(card).unwrap();
    let d = ModelParams::default();
    assert_eq!(p.slope, d.slope);
    assert_eq!(p.foot, d.foot);
    assert_eq!(p.knee, d.knee);
    assert!((p.thigh.inertia - d.thigh.inertia).abs() < 1e-15);
    let partial =
        ModelParams::from_json_str(r#"{ "slope": 0.05, "foot": { "radius": 0.1 } }"#).unwrap();
    assert_eq!(partial.slope, 0.05);
    assert_eq!(partial.foot.radius, 0.1);
    assert_eq!(
        partial.foot.mass, 0.02,
        "a missing nested field keeps its default"
    );
    assert_eq!(partial.hip_mass, 4.0);
    let unknown = ModelParams::from_json_str(r#"{ "slop": 0.05 }"#).unwrap_err();
    assert!(matches!(unknown, ParamsError::Parse { ref message } if message.contains("slop")));
}

fn rejected(edit: impl Fn(&mut ModelParams), variant: Variant) -> ParamsError {
    let mut p = ModelParams::default();
    edit(&mut p);
    p.check(variant)
        .expect_err("the parameters must be rejected")
}

/// An edit of the default parameters and the field it makes invalid.
type Case = (Box<dyn Fn(&mut ModelParams)>, &'static str);

#[test]
fn invalid_values_are_rejected_with_the_field_and_value() {
    let cases: Vec<Case> = vec![
        (Box::new(|p| p.thigh.mass = -0.1), "thigh.mass"),
        (Box::new(|p| p.shank.length = 0.0), "shank.length"),
        (Box::new(|p| p.thigh.inertia = -1e-3), "thigh.inertia"),
        (Box::new(|p| p.hip_mass = f64::NAN), "hip_mass"),
        (Box::new(|p| p.slope = f64::INFINITY), "slope"),
        (Box::new(|p| p.slope = 2.0), "slope"),
        (Box::new(|p| p.gravity = f64::NAN), "gravity"),
        (Box::new(|p| p.foot.radius = 0.33), "foot.radius"),
        (Box::new(|p| p.foot.mass = -0.02), "foot.mass"),
        (Box::new(|p| p.shank.com = 0.5), "shank.com"),
        (Box::new(|p| p.knee.max = -0.1), "knee.max"),
    ];
    for (edit, field) in cases {
        let err = rejected(edit, Variant::KneeFree);
        let text = err.to_string();
        assert!(text.contains(field), "`{text}` should name `{field}`");
        let named = match &err {
            ParamsError::NotFinite { field, .. }
            | ParamsError::Negative { field, .. }
            | ParamsError::NonPositive { field, .. }
            | ParamsError::OutOfRange { field, .. } => *field,
            other => panic!("unexpected error {other:?}"),
        };
        assert_eq!(named, field);
    }
}

#[test]
fn a_singular_mass_matrix_is_rejected_for_its_variant_only() {
    // The point-foot compass gait: massless shanks and feet. With free knees the shanks
    // have no inertia (singular); with locked knees the 2-DOF compass walker is fine.
    let p = ModelParams::point_foot_compass(&PointFootCompass {
        leg_length: 1.0,
        hip_mass: 10.0,
        leg_mass: 5.0,
        com_from_hip: 0.5,
        leg_inertia: 0.0,
        gravity: 9.81,
        slope: 0.0525,
    });
    let err = p.check(Variant::KneeFree).unwrap_err();
    assert!(
        matches!(err, ParamsError::SingularMassMatrix { field: "shank", .. }),
        "{err:?}"
    );
    let model = p
        .check(Variant::KneeLocked)
        .expect("the compass gait is regular");
    // ... and it runs: the compass gait takes a step from a reasonable start.
    let mut run = WalkProgress::from_initial(&model, 0.5, 1.2).unwrap();
    let outcome = Walker::new(model)
        .step(&mut run, &mut Passive, &mut ())
        .unwrap();
    assert!(matches!(outcome, StepOutcome::HeelStrike(_)), "{outcome:?}");
}

#[test]
fn invalid_initial_conditions_are_typed_errors() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let field_of = |theta: f64, omega: f64| match WalkProgress::from_initial(&model, theta, omega) {
        Err(SimError::InvalidState { field, .. }) => field,
        other => panic!("({theta}, {omega}) should be an invalid state, got {other:?}"),
    };
    assert_eq!(field_of(f64::NAN, 1.0), "theta");
    assert_eq!(field_of(0.5, f64::INFINITY), "omega");
    assert_eq!(field_of(4.0, 1.0), "theta");
}
