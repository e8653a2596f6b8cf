//! The best-controller selection and exploration restarts ([`pg_rl::Selector`],
//! [`pg_rl::ActorCritic::restart`]).

use pg_rl::toy::QuadraticBandit;
use pg_rl::{
    ActorCritic, ActorCriticConfig, Candidate, ConfigError, RestartPoint, SelectionConfig, Selector,
};
use proptest::prelude::*;

fn config(patience: Option<u64>, restart: RestartPoint) -> SelectionConfig {
    SelectionConfig {
        every: 10,
        patience,
        target: 50.0,
        restart,
    }
}

fn cand(episode: u64, score: f64) -> Candidate<1> {
    Candidate {
        episode,
        mean: [episode as f64],
        score,
    }
}

#[test]
fn evaluations_are_due_every_n_episodes_but_not_at_zero() {
    let s = Selector::<1>::new(config(None, RestartPoint::Initial)).unwrap();
    let due: Vec<u64> = (0..=35).filter(|&e| s.due(e)).collect();
    assert_eq!(due, [10, 20, 30]);
}

#[test]
fn the_best_is_kept_ties_keep_the_earlier_and_nan_never_wins() {
    let mut s = Selector::<1>::new(config(None, RestartPoint::Initial)).unwrap();
    assert!(!s.offer(cand(10, f64::NAN)));
    assert!(s.best().is_none());
    assert!(s.offer(cand(20, 3.0)));
    assert!(!s.offer(cand(30, 3.0)), "a tie keeps the earlier candidate");
    assert!(!s.offer(cand(40, 2.0)));
    assert!(!s.offer(cand(50, f64::NAN)));
    assert_eq!(s.best().unwrap().episode, 20);
    assert!(s.offer(cand(60, 3.5)));
    assert_eq!(s.best().unwrap().mean, [60.0]);
}

#[test]
fn restarts_from_the_initial_mean_stop_at_the_target() {
    let mut s = Selector::<1>::new(config(Some(30), RestartPoint::Initial)).unwrap();
    s.offer(cand(10, 5.0));
    assert_eq!(
        s.should_restart(30),
        None,
        "only 20 episodes without progress"
    );
    assert_eq!(s.should_restart(40), Some(None));
    s.restarted(40);
    assert_eq!(s.restarts(), 1);
    assert_eq!(
        s.should_restart(60),
        None,
        "the patience counts anew after a restart"
    );
    assert_eq!(s.should_restart(70), Some(None));
    s.offer(cand(80, 50.0));
    assert_eq!(
        s.should_restart(200),
        None,
        "no restart once the target is reached"
    );
}

#[test]
fn restarts_to_the_best_only_after_the_target() {
    let mut s = Selector::<1>::new(config(Some(30), RestartPoint::Best)).unwrap();
    s.offer(cand(10, 5.0));
    assert_eq!(s.should_restart(100), None);
    s.offer(cand(110, 50.5));
    assert_eq!(s.should_restart(130), None);
    assert_eq!(s.should_restart(140), Some(Some([110.0])));
}

#[test]
fn invalid_selection_settings_are_named() {
    let bad = SelectionConfig {
        every: 0,
        ..config(None, RestartPoint::Initial)
    };
    assert!(matches!(
        Selector::<1>::new(bad),
        Err(ConfigError::BadCount { field, .. }) if field == "selection.every"
    ));
    let bad = config(Some(0), RestartPoint::Initial);
    assert!(matches!(
        Selector::<1>::new(bad),
        Err(ConfigError::BadCount { field, .. }) if field == "selection.patience"
    ));
    let bad = SelectionConfig {
        target: f64::NAN,
        ..config(None, RestartPoint::Initial)
    };
    assert!(matches!(
        Selector::<1>::new(bad),
        Err(ConfigError::OutOfRange { field, .. }) if field == "selection.target"
    ));
}

#[test]
fn restart_resets_mean_sigma_and_critic_but_continues_the_generator() {
    let mut env = QuadraticBandit::new([1.5]);
    let config = ActorCriticConfig::new([0.3], QuadraticBandit::<1>::discretizer().unwrap());
    let mut learner = ActorCritic::new(config.clone().check().unwrap(), 3);
    for _ in 0..50 {
        learner.run_episode(&mut env, Some(1)).unwrap();
    }
    assert_ne!(learner.mean_action(), [0.0]);
    let mut fresh = ActorCritic::new(config.check().unwrap(), 3);
    learner.restart();
    assert_eq!(learner.mean_action(), fresh.mean_action());
    assert_eq!(learner.sigma(), fresh.sigma());
    assert_eq!(learner.critic(), fresh.critic());
    assert_eq!(learner.episodes(), 50, "counters continue");
    // The generator continues: the restarted learner explores differently from a fresh one.
    let a = learner.act().unwrap();
    let b = fresh.act().unwrap();
    assert_ne!(a[0].to_bits(), b[0].to_bits());
}

proptest! {
    /// The selector's best is the first maximum of the offered scores, and it survives a
    /// JSON round trip bit for bit (checkpoints).
    #[test]
    fn best_is_the_first_maximum_and_round_trips(scores in prop::collection::vec(-1e6f64..1e6, 1..40)) {
        let mut s = Selector::<1>::new(config(Some(20), RestartPoint::Best)).unwrap();
        for (i, &x) in scores.iter().enumerate() {
            s.offer(cand(10 * (i as u64 + 1), x));
        }
        let max = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let first = scores.iter().position(|&x| x == max).unwrap();
        let best = s.best().unwrap();
        prop_assert_eq!(best.score.to_bits(), max.to_bits());
        prop_assert_eq!(best.episode, 10 * (first as u64 + 1));
        let back: Selector<1> = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        prop_assert_eq!(back, s);
    }
}
