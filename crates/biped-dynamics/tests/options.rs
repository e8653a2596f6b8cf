//! The simulator's options and small value types of `sim/`: every option check at its
//! boundary (the first bad field is named, the boundary value itself on the right side),
//! the named accuracies, the failure names and the component-wise work sum. Written to
//! kill mutants of `sim/` (docs/reliability.md, mutation testing).

use biped_dynamics::integrate::Tolerances;
use biped_dynamics::{Accuracy, Failure, ModelParams, SimError, SimOptions, Variant, Walker, Work};

/// The name of the field `options` is refused for, or `None` if accepted.
fn refused(options: SimOptions) -> Option<&'static str> {
    match options.validate() {
        Ok(()) => None,
        Err(SimError::InvalidOption { field, .. }) => Some(field),
        Err(SimError::Integration { .. }) => Some("tolerances"),
        Err(e) => panic!("unexpected error {e}"),
    }
}

#[test]
fn option_checks_at_their_boundaries() {
    let d = SimOptions::default;
    assert_eq!(refused(d()), None);
    let cases: Vec<(SimOptions, Option<&str>)> = vec![
        (
            SimOptions {
                fall_fraction: 0.999,
                ..d()
            },
            None,
        ),
        (
            SimOptions {
                fall_fraction: 1.0,
                ..d()
            },
            Some("fall_fraction"),
        ),
        (
            SimOptions {
                fall_fraction: f64::NAN,
                ..d()
            },
            Some("fall_fraction"),
        ),
        (
            SimOptions {
                stall_time: 1e-3,
                ..d()
            },
            None,
        ),
        (
            SimOptions {
                stall_time: 0.0,
                ..d()
            },
            Some("stall_time"),
        ),
        (
            SimOptions {
                stall_time: f64::INFINITY,
                ..d()
            },
            Some("stall_time"),
        ),
        (
            SimOptions {
                contact_tolerance: 0.0,
                ..d()
            },
            None,
        ),
        (
            SimOptions {
                contact_tolerance: -1e-12,
                ..d()
            },
            Some("contact_tolerance"),
        ),
        (
            SimOptions {
                contact_tolerance: f64::INFINITY,
                ..d()
            },
            Some("contact_tolerance"),
        ),
        (
            SimOptions {
                arming_height: 2e-9,
                ..d()
            },
            None,
        ),
        (
            SimOptions {
                arming_height: 1e-9,
                ..d()
            },
            Some("arming_height"),
        ),
        (
            SimOptions {
                arming_height: f64::INFINITY,
                ..d()
            },
            Some("arming_height"),
        ),
        (
            SimOptions {
                stumble_threshold: 0.0,
                ..d()
            },
            None,
        ),
        (
            SimOptions {
                stumble_threshold: -1e-9,
                ..d()
            },
            Some("stumble_threshold"),
        ),
        (
            SimOptions {
                stumble_threshold: f64::NAN,
                ..d()
            },
            Some("stumble_threshold"),
        ),
        (
            SimOptions {
                lift_off_tolerance: 0.0,
                ..d()
            },
            None,
        ),
        (
            SimOptions {
                lift_off_tolerance: -1e-15,
                ..d()
            },
            Some("lift_off_tolerance"),
        ),
        (
            SimOptions {
                lift_off_tolerance: f64::INFINITY,
                ..d()
            },
            Some("lift_off_tolerance"),
        ),
        (
            SimOptions {
                chatter_window: 1e-12,
                ..d()
            },
            None,
        ),
        (
            SimOptions {
                chatter_window: 0.0,
                ..d()
            },
            Some("chatter_window"),
        ),
        (
            SimOptions {
                chatter_window: f64::NAN,
                ..d()
            },
            Some("chatter_window"),
        ),
        (
            SimOptions {
                chatter_events: 2,
                ..d()
            },
            None,
        ),
        (
            SimOptions {
                chatter_events: 1,
                ..d()
            },
            Some("chatter_events"),
        ),
        (
            SimOptions {
                tolerances: Tolerances {
                    rtol: -1.0,
                    ..Tolerances::default()
                },
                ..d()
            },
            Some("tolerances"),
        ),
    ];
    for (options, expected) in cases {
        assert_eq!(refused(options), expected, "{options:?}");
    }
    // The walker refuses them too.
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let bad = SimOptions {
        stall_time: -1.0,
        ..d()
    };
    assert!(matches!(
        Walker::with_options(model.clone(), bad),
        Err(SimError::InvalidOption {
            field: "stall_time",
            ..
        })
    ));
    let walker =
        Walker::with_options(model, SimOptions::with_accuracy(Accuracy::Training)).unwrap();
    assert_eq!(
        walker.options(),
        &SimOptions::with_accuracy(Accuracy::Training)
    );
}

#[test]
fn named_accuracies() {
    assert_eq!(Accuracy::ALL.map(Accuracy::name), ["default", "training"]);
    for a in Accuracy::ALL {
        assert_eq!(Accuracy::from_name(a.name()), Some(a));
    }
    assert_eq!(Accuracy::from_name("fast"), None);
    assert_eq!(Accuracy::Default.tolerances(), Tolerances::default());
    let t = Accuracy::Training.tolerances();
    assert_eq!((t.rtol, t.atol), (1e-7, 1e-9));
    assert_eq!(
        (t.h_max, t.max_steps),
        (Tolerances::default().h_max, Tolerances::default().max_steps)
    );
    let (o, f) = (
        SimOptions::with_accuracy(Accuracy::Default),
        SimOptions::with_accuracy(Accuracy::Training),
    );
    assert_eq!(o, SimOptions::default());
    assert!(!f.grazing_force_guards);
    assert_eq!(f.tolerances, t);
}

#[test]
fn failure_names_and_work_sum() {
    let names = [
        Failure::Fall,
        Failure::StanceLiftOff,
        Failure::NoLiftOff,
        Failure::Stalled,
        Failure::Scuff,
    ]
    .map(Failure::name);
    assert_eq!(
        names,
        ["fall", "stance_lift_off", "no_lift_off", "stalled", "scuff"]
    );
    let a = Work {
        actuator: 1.5,
        disturbance: 0.25,
        joints_signed: -2.0,
    };
    let b = Work {
        actuator: 0.5,
        disturbance: 0.125,
        joints_signed: 3.0,
    };
    assert_eq!(
        a.plus(b),
        Work {
            actuator: 2.0,
            disturbance: 0.375,
            joints_signed: 1.0
        }
    );
}
