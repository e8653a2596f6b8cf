//! Steering the policy by evaluations ([`pg_rl::TrustRegion`]) and settled exploration
//! ([`pg_rl::ActorCritic::settle`]): hand-computed projections, pulls, rates and
//! thresholds, the field-naming checks, and persistence of the settled state.

use pg_rl::toy::QuadraticBandit;
use pg_rl::{
    ActorCritic, ActorCriticConfig, Candidate, ConfigError, Status, Transition, TrustRegion,
};

fn learner(mean: [f64; 2]) -> ActorCritic<2> {
    let mut c =
        ActorCriticConfig::<2>::new([0.3, 0.05], QuadraticBandit::<2>::discretizer().unwrap());
    c.policy.initial_mean = mean;
    ActorCritic::from_config(c, 7).unwrap()
}

fn region() -> TrustRegion<2> {
    TrustRegion {
        threshold: 50.0,
        radius: [0.1, 0.01],
        sigma: [0.03, 0.005],
        rate: 0.5,
        pull: 0.0,
        deadline: None,
        rate_decay: 1.0,
        settled_every: None,
        anneal_from: None,
        anneal_sigma: None,
        reopen: false,
    }
}

fn best(mean: [f64; 2], score: f64) -> Candidate<2> {
    Candidate {
        episode: 10,
        mean,
        score,
    }
}

#[test]
fn below_the_threshold_the_region_leaves_the_learner_alone() {
    let mut l = learner([1.0, 0.2]);
    let before = l.clone();
    assert!(!region().apply(&mut l, None, false, 10).unwrap());
    let b = best([0.0, 0.0], 49.9);
    assert!(!region().apply(&mut l, Some(&b), false, 10).unwrap());
    assert_eq!(l, before);
    assert!(l.settled().is_none());
}

#[test]
fn the_mean_is_projected_into_the_box_around_the_best() {
    let mut l = learner([1.0, 0.2]);
    let b = best([0.5, 0.195], 50.5);
    assert!(region().apply(&mut l, Some(&b), true, 10).unwrap());
    // 1.0 is 0.5 above 0.5 (radius 0.1): 0.6; 0.2 is 0.005 above 0.195 (radius 0.01): kept.
    let m = l.mean_action();
    approx::assert_abs_diff_eq!(m[0], 0.6, epsilon = 1e-15);
    approx::assert_abs_diff_eq!(m[1], 0.2, epsilon = 1e-15);
    assert_eq!(l.sigma(), [0.03, 0.005]);
    assert_eq!(l.settled().unwrap().rate, 0.5);
}

#[test]
fn after_an_evaluation_without_improvement_the_mean_is_pulled_back() {
    let r = TrustRegion {
        pull: 0.75,
        ..region()
    };
    let b = best([0.5, 0.2], 50.5);
    let mut l = learner([0.54, 0.204]);
    r.apply(&mut l, Some(&b), false, 10).unwrap();
    // A quarter of the offset (0.04, 0.004) is kept.
    let m = l.mean_action();
    approx::assert_abs_diff_eq!(m[0], 0.51, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(m[1], 0.201, epsilon = 1e-12);
    // An evaluation that improved keeps the offset (the best is then the mean itself).
    let mut l = learner([0.54, 0.204]);
    r.apply(&mut l, Some(&b), true, 10).unwrap();
    approx::assert_abs_diff_eq!(l.mean_action()[0], 0.54, epsilon = 1e-12);
    // pull = 1: back to the best exactly.
    let mut l = learner([0.54, 0.204]);
    TrustRegion { pull: 1.0, ..r }
        .apply(&mut l, Some(&b), false, 10)
        .unwrap();
    assert_eq!(l.mean_action(), [0.5, 0.2]);
}

#[test]
fn the_deadline_lowers_the_threshold_from_its_episode_on() {
    let r = TrustRegion {
        threshold: 50.8,
        deadline: Some((300, 50.0)),
        ..region()
    };
    let b = best([0.5, 0.2], 50.2);
    let mut l = learner([0.5, 0.2]);
    assert!(!r.apply(&mut l, Some(&b), false, 299).unwrap());
    assert!(l.settled().is_none());
    assert!(r.apply(&mut l, Some(&b), false, 300).unwrap());
    assert!(l.settled().is_some());
}

#[test]
fn the_settled_rate_scales_the_policy_step_and_anneals() {
    let bandit = QuadraticBandit::new([0.0, 0.0]);
    let action = [1.2, 1.05];
    let step = |l: &mut ActorCritic<2>| {
        let before = l.mean_action();
        let t = Transition {
            state: &0.0,
            action: &action,
            reward: bandit.reward(&action),
            next_state: &0.0,
            status: Status::Terminated,
        };
        l.learn(&t).unwrap();
        let after = l.mean_action();
        [after[0] - before[0], after[1] - before[1]]
    };
    // Same σ in both, so the eligibility is the same: only the rate differs (τ̄ far from
    // its bound 0, so no clamping).
    let mut plain = learner([1.0, 1.0]);
    plain.settle([0.3, 0.05], 1.0).unwrap();
    let mut slow = learner([1.0, 1.0]);
    slow.settle([0.3, 0.05], 0.25).unwrap();
    let (a, b) = (step(&mut plain), step(&mut slow));
    for i in 0..2 {
        approx::assert_relative_eq!(b[i], 0.25 * a[i], max_relative = 1e-12);
    }
    // Annealing: each application after settling multiplies the rate by rate_decay.
    let r = TrustRegion {
        rate_decay: 0.5,
        ..region()
    };
    let bst = best([1.0, 0.2], 51.0);
    let mut l = learner([1.0, 0.2]);
    for expected in [0.5, 0.25, 0.125] {
        r.apply(&mut l, Some(&bst), false, 10).unwrap();
        approx::assert_abs_diff_eq!(l.settled().unwrap().rate, expected, epsilon = 1e-15);
    }
    // A restart undoes the settling.
    l.restart();
    assert!(l.settled().is_none());
    assert_eq!(l.sigma(), [0.3, 0.05]);
}

/// Below `anneal_from` the settled learner keeps searching: its rate stays at `rate`
/// (no annealing) with the search σ, and evaluations stay on the selection's schedule;
/// from it on the rate anneals, σ drops to `anneal_sigma` and evaluations thin out.
#[test]
fn annealing_starts_only_once_the_best_reaches_anneal_from() {
    let r = TrustRegion {
        rate_decay: 0.5,
        anneal_from: Some(50.7),
        anneal_sigma: Some([0.01, 0.001]),
        settled_every: Some(25),
        ..region()
    };
    let walking = best([1.0, 0.2], 50.3);
    let mut l = learner([1.0, 0.2]);
    for _ in 0..3 {
        assert!(r.apply(&mut l, Some(&walking), false, 10).unwrap());
        assert_eq!(l.settled().unwrap().rate, 0.5);
        assert_eq!(l.sigma(), [0.03, 0.005]);
    }
    let config = pg_rl::SelectionConfig {
        every: 10,
        patience: None,
        target: 50.0,
        restart: pg_rl::RestartPoint::Initial,
    };
    let mut selector = pg_rl::Selector::<2>::new(config).unwrap();
    selector.offer(walking);
    // Settled but not annealing: every 10, not every 25.
    assert!(r.due(&selector, &l, 30) && !r.due(&selector, &l, 25));
    let stable = best([1.0, 0.2], 50.8);
    selector.offer(stable);
    for expected in [0.25, 0.125] {
        r.apply(&mut l, Some(&stable), false, 10).unwrap();
        approx::assert_abs_diff_eq!(l.settled().unwrap().rate, expected, epsilon = 1e-15);
        assert_eq!(l.sigma(), [0.01, 0.001]);
    }
    assert!(r.due(&selector, &l, 25) && !r.due(&selector, &l, 30));
    // anneal_from below the threshold and a bad anneal σ are refused, naming the field.
    let low = TrustRegion {
        anneal_from: Some(49.0),
        ..region()
    };
    assert!(
        low.validate()
            .unwrap_err()
            .to_string()
            .contains("trust_region.anneal_from")
    );
    let bad = TrustRegion {
        anneal_sigma: Some([0.0, 0.1]),
        ..region()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("trust_region.anneal_sigma")
    );
}

#[test]
fn settled_sigma_survives_the_episode_schedule_and_persistence() {
    let mut l = learner([1.0, 0.2]);
    l.settle([0.03, 0.005], 0.5).unwrap();
    l.begin_episode();
    l.end_episode();
    assert_eq!(l.sigma(), [0.03, 0.005]);
    let back = ActorCritic::<2>::from_json(&l.to_json().unwrap()).unwrap();
    assert_eq!(back, l);
    // A forged settled state is refused, naming the field.
    let json = l.to_json().unwrap().replace("\"rate\":0.5", "\"rate\":2.0");
    let err = ActorCritic::<2>::from_json(&json).unwrap_err().to_string();
    assert!(err.contains("settled.rate"), "{err}");
}

#[test]
fn invalid_regions_are_refused_naming_the_field() {
    let cases: [(TrustRegion<2>, &str); 5] = [
        (
            TrustRegion {
                threshold: f64::NAN,
                ..region()
            },
            "trust_region.threshold",
        ),
        (
            TrustRegion {
                radius: [-0.1, 0.0],
                ..region()
            },
            "trust_region.radius[0]",
        ),
        (
            TrustRegion {
                rate: 1.5,
                ..region()
            },
            "trust_region.rate",
        ),
        (
            TrustRegion {
                pull: -0.1,
                ..region()
            },
            "trust_region.pull",
        ),
        (
            TrustRegion {
                rate_decay: 0.0,
                ..region()
            },
            "trust_region.rate_decay",
        ),
    ];
    for (r, field) in cases {
        match r.validate() {
            Err(ConfigError::OutOfRange { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    let zero_sigma = TrustRegion {
        sigma: [0.0, 0.1],
        ..region()
    };
    assert!(zero_sigma.validate().is_err());
    let high_deadline = TrustRegion {
        deadline: Some((10, 60.0)),
        ..region()
    };
    assert!(high_deadline.validate().is_err());
}

#[test]
fn a_reopening_region_doubts_the_best_below_what_it_claims() {
    let r = TrustRegion {
        anneal_from: Some(50.7),
        reopen: true,
        ..region()
    };
    // A best that reached anneal_from is doubted by an evaluation below it, one that
    // only walked the threshold by one below the threshold; a best below both never.
    assert!(r.doubts(&best([0.0; 2], 51.0), 50.5));
    assert!(!r.doubts(&best([0.0; 2], 51.0), 50.7));
    assert!(!r.doubts(&best([0.0; 2], 50.5), 50.1));
    assert!(r.doubts(&best([0.0; 2], 50.5), 49.0));
    assert!(!r.doubts(&best([0.0; 2], 40.0), 10.0));
    assert!(
        !region().doubts(&best([0.0; 2], 51.0), 10.0),
        "off by default"
    );
    // Off, it is not written out: specs and checkpoint identities stay as they were.
    let text = serde_json::to_string(&region()).unwrap();
    assert!(!text.contains("reopen"), "{text}");
    let back: TrustRegion<2> = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
    assert_eq!(back, r);
}

#[test]
fn unsettling_gives_back_the_configured_rate_and_a_sigma_of_the_schedule() {
    let mut l = learner([1.0, 0.2]);
    let sigma0 = l.sigma();
    let b = best([1.0, 0.2], 50.5);
    region().apply(&mut l, Some(&b), true, 10).unwrap();
    assert_eq!(l.sigma(), region().sigma);
    l.unsettle();
    assert!(l.settled().is_none());
    assert_eq!(l.sigma(), sigma0, "a constant schedule's σ");
    assert_eq!(l.mean_action(), [1.0, 0.2], "τ̄ kept");
}
