//! The configuration: the paper's defaults, validation naming the field, JSON round trip.

use pg_rl::{ActorCriticConfig, Bounds, SigmaSchedule};

#[test]
fn defaults_are_the_papers() {
    let c = ActorCriticConfig::default();
    assert_eq!(
        (c.alpha, c.alpha_p, c.beta, c.gamma),
        (0.5, 0.01, 0.95, 0.95)
    );
    assert_eq!(c.policy.sigma, [0.3, 0.05, 0.3, 0.3]);
    assert_eq!(c.policy.initial_mean, [0.0; 4]);
    assert_eq!(c.policy.action_bounds, [Bounds::NON_NEGATIVE; 4]);
    assert_eq!(c.policy.mean_bounds, [Bounds::NON_NEGATIVE; 4]);
    assert_eq!(c.policy.score, pg_rl::Score::Untruncated);
    assert_eq!(c.lr_scale, [1.0; 4]);
    assert!(!c.natural_gradient);
    assert_eq!(c.sigma_schedule, SigmaSchedule::Constant);
    assert_eq!(c.critic.discretizer.cells(), 10);
    assert_eq!(c.critic.initial_value, 0.0);
    assert!(c.check().is_ok());
}

/// Each invalid value is reported with its field path and value.
#[test]
fn bad_values_name_the_field() {
    type Edit = fn(&mut ActorCriticConfig<4>);
    let cases: [(Edit, &str); 17] = [
        (|c| c.alpha = 0.0, "alpha"),
        (|c| c.alpha = 1.5, "alpha"),
        (|c| c.alpha = f64::NAN, "alpha"),
        (|c| c.alpha_p = -0.01, "alpha_p"),
        (|c| c.alpha_p = f64::INFINITY, "alpha_p"),
        (|c| c.beta = 1.01, "beta"),
        (|c| c.gamma = -0.1, "gamma"),
        (|c| c.policy.sigma[1] = 0.0, "policy.sigma[1]"),
        (|c| c.policy.sigma[3] = f64::INFINITY, "policy.sigma[3]"),
        (
            |c| c.policy.action_bounds[2] = Bounds::new(1.0, 0.0),
            "policy.action_bounds[2]",
        ),
        (
            |c| c.policy.mean_bounds[0] = Bounds::new(f64::NAN, 1.0),
            "policy.mean_bounds[0].lower",
        ),
        (
            |c| c.policy.initial_mean[1] = -1.0,
            "policy.initial_mean[1]",
        ),
        (|c| c.policy.max_redraws = 0, "policy.max_redraws"),
        (|c| c.lr_scale[2] = -1.0, "lr_scale[2]"),
        (
            |c| {
                c.sigma_schedule = SigmaSchedule::Geometric {
                    factor: 1.5,
                    floor: [0.01; 4],
                }
            },
            "sigma_schedule.factor",
        ),
        (
            |c| {
                c.sigma_schedule = SigmaSchedule::Geometric {
                    factor: 0.99,
                    floor: [0.01, 0.1, 0.01, 0.01],
                }
            },
            "sigma_schedule.floor[1]",
        ),
        (
            |c| c.critic.initial_value = f64::NAN,
            "critic.initial_value",
        ),
    ];
    for (edit, field) in cases {
        let mut c = ActorCriticConfig::default();
        edit(&mut c);
        let err = c.check().unwrap_err();
        assert_eq!(err.field(), field, "{err}");
        assert!(err.to_string().contains(field), "{err}");
    }
    let err = ActorCriticConfig {
        alpha: 2.0,
        ..ActorCriticConfig::default()
    }
    .check()
    .unwrap_err();
    assert!(
        err.to_string().contains('2'),
        "the message shows the value: {err}"
    );
}

#[test]
fn boundary_values_are_accepted() {
    let mut c = ActorCriticConfig {
        alpha: 1.0,
        beta: 0.0,
        gamma: 1.0,
        lr_scale: [0.0, 1.0, 2.0, 0.5],
        ..ActorCriticConfig::default()
    };
    c.policy.mean_bounds[1] = Bounds::new(0.17, 0.17);
    c.policy.initial_mean[1] = 0.17;
    c.sigma_schedule = SigmaSchedule::Geometric {
        factor: 1.0,
        floor: c.policy.sigma,
    };
    assert!(c.check().is_ok());
}

/// JSON round trip, infinite bounds included (JSON has no ∞: written as "inf").
#[test]
fn config_json_round_trip() {
    let mut c = ActorCriticConfig::default();
    c.policy.action_bounds[0] = Bounds::UNBOUNDED;
    c.sigma_schedule = SigmaSchedule::Geometric {
        factor: 0.995,
        floor: [0.1, 0.01, 0.1, 0.1],
    };
    let json = serde_json::to_string_pretty(&c).unwrap();
    assert!(
        json.contains("\"inf\"") && json.contains("\"-inf\""),
        "{json}"
    );
    let back: ActorCriticConfig<4> = serde_json::from_str(&json).unwrap();
    assert_eq!(back, c);
    // A checked config is checked again on load.
    let valid = c.clone().check().unwrap();
    let json = serde_json::to_string(&valid).unwrap();
    let bad = json.replace("\"alpha\":0.5", "\"alpha\":7.0");
    assert_ne!(bad, json);
    let err = serde_json::from_str::<pg_rl::ValidConfig<4>>(&bad).unwrap_err();
    assert!(err.to_string().contains("alpha"), "{err}");
    // Wrong array length.
    let short = serde_json::to_string(&c)
        .unwrap()
        .replace("[0.3,0.05,0.3,0.3]", "[0.3,0.05]");
    assert!(serde_json::from_str::<ActorCriticConfig<4>>(&short).is_err());
}
