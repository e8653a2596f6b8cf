//! Test 5: the control vector: negative or non-finite components are errors that name the
//! component; serde round-trips exactly; a deserialized bad vector fails `check()` and is
//! refused by the episode and the environment.

use pg_rl::Environment;
use proptest::prelude::*;
use qpdw_control::{
    COMPONENT_NAMES, ControlError, ControlVector, WalkerEnv, WalkerEnvConfig, WalkingEpisode,
};

use super::common::{OMEGA0, THETA0, knee_free};

#[test]
fn bad_components_are_named_errors() {
    let good = [1.0, 0.2, 0.9, 0.5];
    for (i, name) in COMPONENT_NAMES.iter().enumerate() {
        for bad in [
            -1.0,
            -f64::MIN_POSITIVE,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            let mut v = good;
            v[i] = bad;
            let err = ControlVector::from_array(v).unwrap_err();
            match &err {
                ControlError::InvalidComponent { component, value } => {
                    assert_eq!(component, name);
                    assert_eq!(value.to_bits(), bad.to_bits());
                }
                other => panic!("wrong error {other:?}"),
            }
            assert!(
                err.to_string().contains(name),
                "message does not name it: {err}"
            );
            let e2 = ControlVector::new(v[0], v[1], v[2], v[3]).unwrap_err();
            assert_eq!(e2.to_string(), err.to_string());
        }
    }
    // The first bad component is the one named.
    let err = ControlVector::from_array([1.0, -1.0, f64::NAN, -2.0]).unwrap_err();
    assert!(matches!(
        err,
        ControlError::InvalidComponent {
            component: "hip_duration",
            ..
        }
    ));
    // Zero is allowed (−0.0 too: it is not < 0), as are large finite values.
    assert!(ControlVector::from_array([0.0, -0.0, 0.0, 1e300]).is_ok());
    assert_eq!(
        ControlVector::from_array([0.0; 4]).unwrap(),
        ControlVector::ZERO
    );
    assert_eq!(
        COMPONENT_NAMES,
        ["hip_amplitude", "hip_duration", "knee_flex", "knee_extend"]
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Valid vectors round-trip through JSON bit for bit, and through the array form.
    #[test]
    fn serde_round_trip(v in prop::array::uniform4(0.0..10.0_f64)) {
        let tau = ControlVector::from_array(v).unwrap();
        prop_assert_eq!(tau.to_array(), v);
        let json = serde_json::to_string(&tau).unwrap();
        let back: ControlVector = serde_json::from_str(&json).unwrap();
        prop_assert_eq!(back.to_array().map(f64::to_bits), v.map(f64::to_bits));
        prop_assert_eq!(back.check().unwrap(), tau);
    }
}

#[test]
fn field_names_and_bad_json() {
    let tau = ControlVector::new(0.7, 0.17, 0.93, 0.51).unwrap();
    let v: serde_json::Value = serde_json::to_value(tau).unwrap();
    for name in COMPONENT_NAMES {
        assert!(v.get(name).is_some(), "field {name} missing in {v}");
    }
    // Serde bypasses the constructor; check() catches it and names the component.
    let bad: ControlVector = serde_json::from_str(
        r#"{"hip_amplitude": 0.7, "hip_duration": 0.17, "knee_flex": -0.5, "knee_extend": 0.5}"#,
    )
    .unwrap();
    let err = bad.check().unwrap_err();
    assert!(
        matches!(err, ControlError::InvalidComponent { component: "knee_flex", value }
        if value == -0.5)
    );
    // The episode and the environment refuse it.
    let mut ep = WalkingEpisode::new(knee_free(), THETA0, OMEGA0).unwrap();
    assert!(matches!(
        ep.step(bad),
        Err(ControlError::InvalidComponent {
            component: "knee_flex",
            ..
        })
    ));
    assert_eq!(ep.points().len(), 1, "a refused step must not run");
    let mut env = WalkerEnv::new(knee_free(), WalkerEnvConfig::default()).unwrap();
    let mut rng = <rand::rngs::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(1);
    env.reset(&mut rng).unwrap();
    let err = env.step(&[0.7, f64::NAN, 0.9, 0.5]).unwrap_err();
    assert!(matches!(
        err,
        ControlError::InvalidComponent {
            component: "hip_duration",
            ..
        }
    ));
}
