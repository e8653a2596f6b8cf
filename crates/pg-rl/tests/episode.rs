//! The episode runner: records, ends, observers, error propagation, σ schedule.

use std::convert::Infallible;

use pg_rl::toy::{DelayedChain, QuadraticBandit};
use pg_rl::training::{EpisodeObserver, EpisodeOutcome, LearningStep};
use pg_rl::{
    ActorCritic, ActorCriticConfig, Bounds, Environment, EpisodeEnd, EpisodeError, EpisodeOptions,
    EpisodeRecord, SigmaSchedule, Status, Step,
};
use rand::{Rng, RngExt};

fn chain_learner(length: usize) -> (DelayedChain<1>, ActorCritic<1>) {
    let chain = DelayedChain::new([1.0], length);
    let c = ActorCriticConfig::new([0.3], chain.discretizer(-2.0, 10).unwrap());
    (chain, ActorCritic::from_config(c, 9).unwrap())
}

#[derive(Default)]
struct Count {
    steps: Vec<LearningStep<1>>,
    ends: Vec<EpisodeRecord<1>>,
}

impl<E> EpisodeObserver<ActorCritic<1>, E, (), 1> for Count {
    type Error = Infallible;
    fn on_step(&mut self, r: &LearningStep<1>) -> Result<(), Infallible> {
        self.steps.push(*r);
        Ok(())
    }
    fn on_episode(
        &mut self,
        o: &EpisodeOutcome<1, ()>,
        _: &ActorCritic<1>,
        _: &E,
    ) -> Result<(), Infallible> {
        self.ends.push(o.record.clone());
        Ok(())
    }
}

#[test]
fn records_and_observer() {
    let (mut env, mut l) = chain_learner(3);
    let mut pair = (Count::default(), Count::default());
    let opts = EpisodeOptions {
        max_steps: None,
        record_td_errors: true,
    };
    for _ in 0..2 {
        let rec = l.run_episode_with(&mut env, &opts, &mut pair).unwrap();
        assert_eq!(rec.steps, 3);
        assert_eq!(rec.end, EpisodeEnd::Terminated);
        assert_eq!(rec.td_errors.len(), 3);
        assert_eq!(rec.mean, l.mean_action());
        assert_eq!(rec.sigma, [0.3]);
    }
    let (obs, other) = pair;
    let episodes: Vec<u64> = obs.steps.iter().map(|s| s.episode).collect();
    assert_eq!(episodes, [0, 0, 0, 1, 1, 1]);
    assert_eq!(obs.ends.len(), 2);
    assert_eq!(other.steps, obs.steps, "both halves of the pair observe");
    let last = &obs.ends[1];
    let steps: Vec<_> = obs.steps.iter().filter(|s| s.episode == 1).collect();
    assert_eq!(steps.iter().map(|s| s.step).collect::<Vec<_>>(), [0, 1, 2]);
    assert_eq!(
        steps.iter().map(|s| s.td_error).collect::<Vec<_>>(),
        last.td_errors.iter().map(|&d| Some(d)).collect::<Vec<_>>()
    );
    assert_eq!(
        steps.iter().map(|s| s.reward).sum::<f64>(),
        last.total_reward
    );
    assert_eq!(steps[2].mean, last.mean);
    assert_eq!(steps[2].status, Status::Terminated);
    // The only reward is the last step's, q = −(τ₀ − 1)² ≤ 0.
    assert_eq!(steps[0].reward, 0.0);
    assert!(last.total_reward <= 0.0);
    assert_eq!(l.episodes(), 2);
    assert_eq!(l.total_steps(), 6);
}

#[test]
fn step_cap_and_truncation() {
    let (mut env, mut l) = chain_learner(10);
    let rec = l.run_episode(&mut env, Some(4)).unwrap();
    assert_eq!((rec.steps, rec.end), (4, EpisodeEnd::StepCap));
    assert!(rec.td_errors.is_empty(), "not recorded unless asked");
    let rec = l.run_episode(&mut env, Some(0)).unwrap();
    assert_eq!((rec.steps, rec.end), (0, EpisodeEnd::StepCap));

    let mut bandit = QuadraticBandit::new([1.0]);
    bandit.end = Status::Truncated;
    let mut l = ActorCritic::from_config(
        ActorCriticConfig::new([0.3], QuadraticBandit::<1>::discretizer().unwrap()),
        0,
    )
    .unwrap();
    let rec = l.run_episode(&mut bandit, None).unwrap();
    assert_eq!((rec.steps, rec.end), (1, EpisodeEnd::Truncated));
}

/// An environment that fails at a given step, and draws its initial state from the rng.
struct Flaky {
    fail_at: usize,
    k: usize,
}

#[derive(Debug, PartialEq)]
struct FlakyError;

impl std::fmt::Display for FlakyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("flaky")
    }
}

impl std::error::Error for FlakyError {}

impl Environment<1> for Flaky {
    type State = f64;
    type Error = FlakyError;
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<f64, FlakyError> {
        self.k = 0;
        Ok(rng.random::<f64>())
    }
    fn step(&mut self, _a: &[f64; 1]) -> Result<Step<f64>, FlakyError> {
        self.k += 1;
        if self.k > self.fail_at {
            return Err(FlakyError);
        }
        Ok(Step {
            state: 0.5,
            reward: 1.0,
            status: Status::Continue,
        })
    }
}

#[test]
fn errors_propagate_with_the_step() {
    let c = ActorCriticConfig::new([0.3], pg_rl::Discretizer::uniform(0, 0.0, 1.0, 4).unwrap());
    let mut l = ActorCritic::from_config(c.clone(), 0).unwrap();
    let err = l
        .run_episode(&mut Flaky { fail_at: 2, k: 0 }, Some(10))
        .unwrap_err();
    assert!(
        matches!(
            err,
            EpisodeError::Env {
                step: 2,
                source: FlakyError
            }
        ),
        "{err}"
    );
    assert_eq!(l.episodes(), 0, "a failed episode is not counted");
    assert_eq!(l.total_steps(), 2, "the updates before the failure stay");

    // Impossible sampling: τ̄ = −50σ below the bound 0.
    let mut c = c;
    c.policy.mean_bounds = [Bounds::UNBOUNDED];
    c.policy.initial_mean = [-15.0];
    let mut l = ActorCritic::from_config(c, 0).unwrap();
    let err = l
        .run_episode(&mut Flaky { fail_at: 99, k: 0 }, Some(10))
        .unwrap_err();
    assert!(matches!(err, EpisodeError::Policy { step: 0, .. }), "{err}");
    assert!(err.to_string().contains("component 0"), "{err}");

    // A NaN reward is a learning error, not a silent NaN in the table.
    struct NanReward;
    impl Environment<1> for NanReward {
        type State = f64;
        type Error = Infallible;
        fn reset<R: Rng + ?Sized>(&mut self, _: &mut R) -> Result<f64, Infallible> {
            Ok(0.0)
        }
        fn step(&mut self, _: &[f64; 1]) -> Result<Step<f64>, Infallible> {
            Ok(Step {
                state: 0.0,
                reward: f64::NAN,
                status: Status::Terminated,
            })
        }
    }
    let mut l = ActorCritic::from_config(
        ActorCriticConfig::new([0.3], QuadraticBandit::<1>::discretizer().unwrap()),
        0,
    )
    .unwrap();
    let err = l.run_episode(&mut NanReward, None).unwrap_err();
    assert!(matches!(err, EpisodeError::Learn { step: 0, .. }), "{err}");
    assert!(l.critic().values().iter().all(|v| *v == 0.0));
}

/// σ ← max(σ·factor, floor) after every episode.
#[test]
fn sigma_schedule() {
    let (mut env, _) = chain_learner(3);
    let mut c = ActorCriticConfig::new([0.3], env.discretizer(-2.0, 10).unwrap());
    c.sigma_schedule = SigmaSchedule::Geometric {
        factor: 0.9,
        floor: [0.2],
    };
    let mut l = ActorCritic::from_config(c, 0).unwrap();
    let mut want = 0.3;
    for _ in 0..10 {
        let rec = l.run_episode(&mut env, None).unwrap();
        assert_eq!(rec.sigma, [want], "σ during the episode");
        want = (want * 0.9f64).max(0.2);
        assert_eq!(l.sigma(), [want]);
    }
    assert_eq!(l.sigma(), [0.2]);
}

/// D is reset at the start of every episode: after a one-step episode the trace is exactly
/// that step's eligibility Σ⁻¹(τ − τ̄), τ̄ being the mean before the step.
#[test]
fn trace_is_reset_every_episode() {
    let mut env = QuadraticBandit::new([1.0]);
    let mut l = ActorCritic::from_config(
        ActorCriticConfig::new([0.3], QuadraticBandit::<1>::discretizer().unwrap()),
        4,
    )
    .unwrap();
    for _ in 0..20 {
        let before = l.mean_action()[0];
        let mut obs = Count::default();
        let opts = EpisodeOptions {
            max_steps: None,
            record_td_errors: false,
        };
        l.run_episode_with(&mut env, &opts, &mut obs).unwrap();
        let tau = obs.steps[0].action[0];
        assert_eq!(
            l.trace()[0].to_bits(),
            ((tau - before) / (0.3 * 0.3)).to_bits()
        );
    }
}
