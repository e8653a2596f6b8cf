//! The training loop ([`pg_rl::training`]): the loop runs the actor-critic exactly as its
//! own episode runner does, resumes bit for bit from a snapshot, passes hook errors on
//! unchanged, and runs the black-box searches (box, budget, best candidate).

use std::convert::Infallible;

use pg_rl::toy::{DelayedChain, QuadraticBandit};
use pg_rl::training::{
    AskTellLearner, Checkpointer, EpisodeObserver, EpisodeOutcome, Learner, LearningStep,
    ObserverMode, RandomSearch, Restore, SepCmaEs, Snapshot, Steering, TrainError, Trainer,
};
use pg_rl::{
    ActorCritic, ActorCriticConfig, Bounds, Candidate, ConfigError, EpisodeRecord, RestartPoint,
    SelectionConfig, Selector, TrustRegion,
};
use proptest::prelude::*;

fn chain() -> DelayedChain<2> {
    DelayedChain::new([0.8, 0.3], 3)
}

fn chain_learner(seed: u64) -> ActorCritic<2> {
    let c = ActorCriticConfig::new([0.3, 0.05], chain().discretizer(-2.0, 8).unwrap());
    ActorCritic::from_config(c, seed).unwrap()
}

/// Keeps every episode record, the evaluations' reports and every step's action.
#[derive(Debug, Default, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Log<R> {
    records: Vec<EpisodeRecord<1>>,
    reports: Vec<Option<R>>,
    restarts: usize,
    #[serde(skip)]
    actions: Vec<[f64; 1]>,
}

impl<L, E, R: Clone> EpisodeObserver<L, E, R, 1> for Log<R> {
    type Error = Infallible;
    fn on_step(&mut self, step: &LearningStep<1>) -> Result<(), Infallible> {
        self.actions.push(step.action);
        Ok(())
    }
    fn on_episode(&mut self, o: &EpisodeOutcome<1, R>, _: &L, _: &E) -> Result<(), Infallible> {
        self.records.push(o.record.clone());
        self.reports.push(o.evaluation.clone());
        self.restarts += usize::from(o.restarted);
        Ok(())
    }
}

#[test]
fn the_loop_runs_the_actor_critic_as_its_own_episode_runner_does() {
    let mut own = chain_learner(11);
    let mut env = chain();
    let records: Vec<EpisodeRecord<2>> = (0..40)
        .map(|_| own.run_episode(&mut env, Some(10)).unwrap())
        .collect();
    let mut seen = Vec::new();
    let trained = Trainer::new(chain_learner(11), chain())
        .episodes(40)
        .max_steps(Some(10))
        .observer(
            |o: &EpisodeOutcome<2, ()>, _: &ActorCritic<2>, _: &DelayedChain<2>| {
                seen.push(o.record.clone());
                Ok::<(), Infallible>(())
            },
        )
        .run()
        .unwrap();
    assert_eq!(trained.episodes, 40);
    assert_eq!(trained.learner, own, "the same learner, bit for bit");
    assert_eq!(seen, records, "the same episodes");
}

fn bandit_learner(seed: u64) -> ActorCritic<1> {
    let c = ActorCriticConfig::new([0.3], QuadraticBandit::<1>::discretizer().unwrap());
    ActorCritic::from_config(c, seed).unwrap()
}

fn selector() -> Selector<1> {
    Selector::new(SelectionConfig {
        every: 3,
        patience: Some(9),
        target: -0.01,
        restart: RestartPoint::Initial,
    })
    .unwrap()
}

fn region() -> TrustRegion<1> {
    TrustRegion {
        threshold: -0.3,
        radius: [0.2],
        sigma: [0.1],
        rate: 0.5,
        pull: 0.5,
        deadline: None,
        rate_decay: 0.9,
        settled_every: Some(6),
        anneal_from: None,
        anneal_sigma: None,
        reopen: false,
    }
}

type Scorer = fn([f64; 1], Option<f64>, u64) -> Result<(f64, f64), Infallible>;

/// The score of τ̄ on the bandit, reporting τ̄ itself.
const SCORE: Scorer = |m, _, _| Ok((-(m[0] - 1.5) * (m[0] - 1.5), m[0]));

/// Saves (episodes, learner, selector, log) as JSON after episode `at`; restores the
/// `load`ed JSON before the first episode.
struct Saver {
    at: u64,
    saved: Option<String>,
    load: Option<String>,
}

type Saved = (u64, ActorCritic<1>, Option<Selector<1>>, Log<f64>);

impl Checkpointer<ActorCritic<1>, Log<f64>, 1> for Saver {
    type Error = Infallible;
    fn due(&self, episodes: u64, _: u64) -> bool {
        episodes == self.at
    }
    fn save(&mut self, s: &Snapshot<'_, ActorCritic<1>, Log<f64>, 1>) -> Result<(), Infallible> {
        let saved = (s.episodes, s.learner, s.selector, s.observer);
        self.saved = Some(serde_json::to_string(&saved).unwrap());
        Ok(())
    }
    fn restore(
        &mut self,
        into: Restore<'_, ActorCritic<1>, Log<f64>, 1>,
    ) -> Result<Option<u64>, Infallible> {
        let Some(json) = self.load.take() else {
            return Ok(None);
        };
        let (episodes, learner, selector, log): Saved = serde_json::from_str(&json).unwrap();
        *into.learner = learner;
        *into.selector.unwrap() = selector.unwrap();
        *into.observer = log;
        Ok(Some(episodes))
    }
}

type Parts = (ActorCritic<1>, Option<Selector<1>>, Log<f64>);

/// 90 episodes of the steered bandit from a fresh learner of `seed` (or from the
/// checkpoint `load`), saving after episode `at`.
fn steered(seed: u64, load: Option<String>, at: u64) -> (Parts, Option<String>) {
    let t = Trainer::new(bandit_learner(seed), QuadraticBandit::new([1.5]))
        .episodes(90)
        .max_steps(Some(1))
        .evaluation(Steering::new(selector(), Some(region()), SCORE))
        .checkpointer(Saver {
            at,
            saved: None,
            load,
        })
        .observer(Log::default())
        .run()
        .unwrap();
    let sel = t.evaluation.into_selector();
    ((t.learner, Some(sel), t.observer), t.checkpointer.saved)
}

#[test]
fn a_steered_run_resumes_bit_for_bit_from_its_snapshot() {
    let ((learner, sel, log), saved) = steered(5, None, 37);
    assert_eq!(log.records.len(), 90);
    assert!(
        log.reports.iter().flatten().count() >= 10,
        "{:?}",
        log.reports
    );
    assert!(
        learner.settled().is_some(),
        "the trust region acted on this run (so resuming it is a real test)"
    );
    let saved = saved.unwrap();
    let (episodes, _, _, saved_log): Saved = serde_json::from_str(&saved).unwrap();
    assert_eq!((episodes, saved_log.records.len()), (37, 37));
    // Another seed's fresh learner: everything the run continues from is restored.
    let ((l2, s2, log2), _) = steered(6, Some(saved), 0);
    assert_eq!(l2, learner);
    assert_eq!(s2, sel);
    assert_eq!(log2.records, log.records);
    assert_eq!(log2.reports, log.reports);
}

#[test]
fn evaluations_follow_the_schedule() {
    let ((_, _, log), _) = steered(8, None, 0);
    let at: Vec<u64> = (1..=90u64)
        .filter(|&done| log.reports[done as usize - 1].is_some())
        .collect();
    assert_eq!(at[0], 3, "the first evaluation after `every` episodes");
    assert!(at.iter().all(|d| d % 3 == 0), "{at:?}");
    assert!(
        at.windows(2).any(|w| w[1] - w[0] == 6),
        "once settled, every `settled_every` episodes: {at:?}"
    );
}

#[test]
fn a_hook_error_stops_the_run_and_is_passed_on() {
    let mut n = 0;
    let err = Trainer::new(bandit_learner(1), QuadraticBandit::new([1.5]))
        .episodes(10)
        .max_steps(Some(1))
        .observer(
            |_: &EpisodeOutcome<1, ()>, _: &ActorCritic<1>, _: &QuadraticBandit<1>| {
                n += 1;
                if n == 3 { Err("stop") } else { Ok(()) }
            },
        )
        .run()
        .err()
        .unwrap();
    assert!(matches!(err, TrainError::Observer("stop")), "{err:?}");
    assert_eq!(n, 3, "no episode after the failing hook");
}

fn unit_box() -> [Bounds; 2] {
    [Bounds::new(0.0, 3.0), Bounds::new(-1.0, 0.5)]
}

/// Candidates of a search through a per-step observer.
fn candidates<L: Learner<2>>(learner: L, episodes: u64) -> (L, Vec<[f64; 2]>, Vec<f64>) {
    struct Seen(Vec<[f64; 2]>, Vec<f64>);
    impl<L, E> EpisodeObserver<L, E, (), 2> for Seen {
        type Error = Infallible;
        fn on_step(&mut self, s: &LearningStep<2>) -> Result<(), Infallible> {
            self.0.push(s.action);
            Ok(())
        }
        fn on_episode(
            &mut self,
            o: &EpisodeOutcome<2, ()>,
            _: &L,
            _: &E,
        ) -> Result<(), Infallible> {
            self.1.push(o.record.total_reward);
            Ok(())
        }
    }
    let t = Trainer::new(learner, QuadraticBandit::new([1.0, 0.2]))
        .episodes(episodes)
        .max_steps(Some(1))
        .observer(Seen(Vec::new(), Vec::new()))
        .run()
        .unwrap();
    (t.learner, t.observer.0, t.observer.1)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Random search: every candidate in the box, the same seed the same candidates, and
    /// the best is the first candidate of the largest return.
    #[test]
    fn random_search_stays_in_its_box_and_keeps_the_best(seed in any::<u64>()) {
        let (l, c, r) = candidates(AskTellLearner::new(RandomSearch::new(unit_box(), seed).unwrap()), 25);
        prop_assert_eq!(c.len(), 25);
        for x in &c {
            for (v, b) in x.iter().zip(unit_box()) {
                prop_assert!(b.contains(*v), "{:?}", x);
            }
        }
        let (_, c2, _) = candidates(AskTellLearner::new(RandomSearch::new(unit_box(), seed).unwrap()), 25);
        prop_assert_eq!(&c, &c2);
        let top = r.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let first = r.iter().position(|&x| x == top).unwrap();
        let best = l.best().unwrap();
        prop_assert_eq!(best.total_reward, top);
        prop_assert_eq!(best.action, c[first]);
    }

    /// sep-CMA-ES: candidates in the box; generations while a whole one fits into the
    /// budget, then the mean for the rest (20 = 2 × 8 + 4).
    #[test]
    fn sep_cma_es_spends_the_last_partial_generation_on_the_mean(seed in any::<u64>()) {
        let (l, c, _) = candidates(AskTellLearner::new(SepCmaEs::new(unit_box(), [0.5, 0.5], 8, 4, 20, seed).unwrap()), 20);
        for x in &c {
            for (v, b) in x.iter().zip(unit_box()) {
                prop_assert!(b.contains(*v), "{:?}", x);
            }
        }
        for x in &c[16..] {
            prop_assert_eq!(*x, l.mean_action(), "the mean after the last generation");
        }
        // Each generation samples: its candidates are not all one point. (Two of them
        // may coincide: a sample past the box is clamped onto its face or corner.)
        for generation in c[..16].chunks(8) {
            prop_assert!(
                generation.windows(2).any(|w| w[0] != w[1]),
                "a generation of one point: {:?}",
                generation
            );
        }
    }
}

#[test]
fn sep_cma_es_finds_the_bandits_peak() {
    let (l, _, r) = candidates(
        AskTellLearner::new(SepCmaEs::new(unit_box(), [0.0, 0.0], 8, 4, 400, 3).unwrap()),
        400,
    );
    let best = l.best().unwrap();
    assert!(best.total_reward > -1e-3, "{best:?}");
    assert!(r[..8].iter().all(|&x| x < best.total_reward));
    let m = l.mean_action();
    assert!(
        (m[0] - 1.0).abs() < 0.05 && (m[1] - 0.2).abs() < 0.05,
        "{m:?}"
    );
}

#[test]
fn black_box_settings_are_checked_naming_the_field() {
    let bad_box = [Bounds::new(0.0, 3.0), Bounds::new(1.0, 1.0)];
    let e = RandomSearch::new(bad_box, 0).unwrap_err();
    assert_eq!(e.field(), "search_box[1]");
    let e = RandomSearch::new([Bounds::NON_NEGATIVE, Bounds::new(0.0, 1.0)], 0).unwrap_err();
    assert_eq!(e.field(), "search_box[0]");
    let cma = |start, lambda, mu| SepCmaEs::new(unit_box(), start, lambda, mu, 10, 0);
    assert_eq!(cma([0.5, 1.5], 8, 4).unwrap_err().field(), "start[1]");
    assert_eq!(cma([0.5, 0.5], 1, 1).unwrap_err().field(), "lambda");
    assert_eq!(cma([0.5, 0.5], 8, 0).unwrap_err().field(), "mu");
    assert_eq!(cma([0.5, 0.5], 8, 9).unwrap_err().field(), "mu");
    assert!(cma([0.5, 0.5], 8, 8).is_ok());
    assert!(matches!(
        RandomSearch::new(bad_box, 0),
        Err(ConfigError::Unordered { .. })
    ));
}

/// The episodes (0-based) an observer in `mode` sees, with whether they improved, over
/// 12 evaluated bandit episodes.
fn observed(mode: ObserverMode) -> Vec<(u64, bool)> {
    let mut seen = Vec::new();
    let t = Trainer::new(bandit_learner(2), QuadraticBandit::new([1.5]))
        .episodes(12)
        .max_steps(Some(1))
        .evaluation(Steering::new(selector(), None, SCORE))
        .observer_mode(mode)
        .observer(
            |o: &EpisodeOutcome<1, f64>, _: &ActorCritic<1>, _: &QuadraticBandit<1>| {
                seen.push((o.record.episode, o.improved));
                Ok::<(), Infallible>(())
            },
        )
        .run()
        .unwrap();
    assert_eq!(
        t.episodes, 12,
        "the mode changes what is seen, not what runs"
    );
    drop(t);
    seen
}

#[test]
fn the_observer_mode_sets_which_episodes_are_seen() {
    let all = observed(ObserverMode::Always);
    assert_eq!(
        all.iter().map(|e| e.0).collect::<Vec<_>>(),
        (0..12).collect::<Vec<_>>()
    );
    let every: Vec<u64> = observed(ObserverMode::Every(5))
        .iter()
        .map(|e| e.0)
        .collect();
    assert_eq!(
        every,
        vec![4, 9],
        "after the 5th and the 10th completed episode"
    );
    let best = observed(ObserverMode::NewBest);
    let improved: Vec<(u64, bool)> = all.into_iter().filter(|e| e.1).collect();
    assert!(!improved.is_empty(), "the first evaluation always improves");
    assert_eq!(best, improved);
    assert!(observed(ObserverMode::Never).is_empty());
}

/// A search that only asks and tells (the adapter does the rest): it proposes 0, 1, 2, …
/// and keeps what it was told.
struct Counting {
    next: f64,
    told: Vec<([f64; 1], f64)>,
    rng: rand::rngs::Xoshiro256PlusPlus,
}

impl pg_rl::training::AskTell<1> for Counting {
    fn ask(&mut self) -> Result<[f64; 1], pg_rl::LearnError> {
        self.next += 1.0;
        Ok([self.next - 1.0])
    }
    fn tell(&mut self, candidate: [f64; 1], r: f64) -> Result<(), pg_rl::LearnError> {
        self.told.push((candidate, r));
        Ok(())
    }
    fn mean_action(&self, best: Option<&pg_rl::training::BestReturn<1>>) -> [f64; 1] {
        best.map_or([0.0], |b| b.action)
    }
    fn rng_mut(&mut self) -> &mut dyn rand::Rng {
        &mut self.rng
    }
}

#[test]
fn the_ask_tell_adapter_tells_each_candidate_its_return_and_keeps_the_best() {
    use rand::SeedableRng;
    let search = Counting {
        next: 0.0,
        told: Vec::new(),
        rng: rand::rngs::Xoshiro256PlusPlus::seed_from_u64(0),
    };
    // The bandit's episodes are one step of r = −(τ − 1.5)².
    let t = Trainer::new(AskTellLearner::new(search), QuadraticBandit::new([1.5]))
        .episodes(4)
        .run()
        .unwrap();
    let told = &t.learner.search().told;
    let expected: Vec<([f64; 1], f64)> = (0..4)
        .map(|k| {
            let x = f64::from(k);
            ([x], -(x - 1.5) * (x - 1.5))
        })
        .collect();
    assert_eq!(told, &expected);
    let best = t.learner.best().unwrap();
    assert_eq!(
        (best.action, best.total_reward),
        ([1.0], -0.25),
        "a tie keeps the earlier"
    );
    assert_eq!(t.learner.mean_action(), [1.0]);
}

/// A scorer whose own search jumps from each new best to the bandit's peak (1.5): the
/// bandit's score, and a refinement that reports the peak.
struct Refining {
    refined: usize,
}

impl pg_rl::training::Scorer<1> for Refining {
    type Report = f64;
    type Error = Infallible;
    fn score(&mut self, m: [f64; 1], _: Option<f64>, _: u64) -> Result<(f64, f64), Infallible> {
        SCORE(m, None, 0)
    }
    fn refine(
        &mut self,
        best: &pg_rl::Candidate<1>,
        episodes: u64,
    ) -> Result<Option<(pg_rl::Candidate<1>, f64)>, Infallible> {
        self.refined += 1;
        let peak = pg_rl::Candidate {
            episode: episodes,
            mean: [1.5],
            score: 0.0,
        };
        assert!(best.score <= peak.score);
        Ok(Some((peak, 1.5)))
    }
}

/// After the first evaluation that improves, the refinement's candidate becomes the best
/// and the learner's mean (recorded in the episode's record and reported); no later
/// evaluation beats the peak, so no later refinement is asked for.
#[test]
fn a_refining_scorer_moves_the_learner_to_its_candidate() {
    let mut seen: Vec<(Option<f64>, Option<f64>, [f64; 1])> = Vec::new();
    let t = Trainer::new(bandit_learner(3), QuadraticBandit::new([1.5]))
        .episodes(12)
        .max_steps(Some(1))
        .evaluation(Steering::new(selector(), None, Refining { refined: 0 }))
        .observer(
            |o: &EpisodeOutcome<1, f64>, _: &ActorCritic<1>, _: &QuadraticBandit<1>| {
                seen.push((o.evaluation, o.refined, o.record.mean));
                Ok::<(), Infallible>(())
            },
        )
        .run()
        .unwrap();
    let best = t.evaluation.selector().best().copied().unwrap();
    drop(t);
    let first = seen
        .iter()
        .position(|s| s.1.is_some())
        .expect("a refinement");
    assert_eq!(first, 2, "the first evaluation (after 3 episodes) improves");
    assert_eq!(seen[first].1, Some(1.5));
    assert_eq!(
        seen[first].2,
        [1.5],
        "the mean moved to the refined candidate"
    );
    assert_eq!(best.mean, [1.5]);
    assert_eq!(seen.iter().filter(|s| s.1.is_some()).count(), 1);
}

/// 90 steered bandit episodes whose optimum moves from 1.5 to −0.5 at episode `change`
/// (the schedule), saving after episode `at`, from the checkpoint `load` if given; the
/// episode indices the schedule was called with come back too.
fn scheduled(change: u64, load: Option<String>, at: u64) -> (Parts, Option<String>, Vec<u64>) {
    let mut calls = Vec::new();
    let schedule = |env: &mut QuadraticBandit<1>, episode: u64| {
        calls.push(episode);
        env.optimum = if episode >= change { [-0.5] } else { [1.5] };
        Ok::<(), Infallible>(())
    };
    let t = Trainer::new(bandit_learner(5), QuadraticBandit::new([1.5]))
        .episodes(90)
        .max_steps(Some(1))
        .evaluation(Steering::new(selector(), Some(region()), SCORE))
        .checkpointer(Saver {
            at,
            saved: None,
            load,
        })
        .observer(Log::default())
        .schedule(schedule)
        .run()
        .unwrap();
    let sel = t.evaluation.into_selector();
    let parts = (t.learner, Some(sel), t.observer);
    (parts, t.checkpointer.saved, calls)
}

#[test]
fn the_schedule_sees_every_episode_index_and_changes_the_episodes_from_its_change_on() {
    let ((_, _, plain), _) = steered(5, None, 0);
    let ((_, _, log), _, calls) = scheduled(40, None, 0);
    assert_eq!(calls, (0..90).collect::<Vec<_>>());
    assert_eq!(
        log.records[..40],
        plain.records[..40],
        "the same before the change"
    );
    let returns = |l: &Log<f64>| l.records.iter().map(|r| r.total_reward).collect::<Vec<_>>();
    assert_ne!(
        returns(&log)[40],
        returns(&plain)[40],
        "another bandit from episode 40"
    );
}

#[test]
fn a_scheduled_run_resumes_bit_for_bit_on_either_side_of_the_change() {
    let ((learner, sel, log), _, _) = scheduled(40, None, 0);
    for at in [25, 55] {
        let (_, saved, _) = scheduled(40, None, at);
        let ((l2, s2, log2), _, calls) = scheduled(40, saved, 0);
        assert_eq!(calls, (at..90).collect::<Vec<_>>(), "resumed after {at}");
        assert_eq!(l2, learner, "resumed after {at}");
        assert_eq!(s2, sel);
        assert_eq!(log2.records, log.records);
    }
}

#[test]
fn a_schedule_error_stops_the_run_before_its_episode() {
    let mut seen = 0;
    let err = Trainer::new(bandit_learner(1), QuadraticBandit::new([1.5]))
        .episodes(10)
        .max_steps(Some(1))
        .observer(
            |_: &EpisodeOutcome<1, ()>, _: &ActorCritic<1>, _: &QuadraticBandit<1>| {
                seen += 1;
                Ok::<(), Infallible>(())
            },
        )
        .schedule(|_: &mut QuadraticBandit<1>, e: u64| if e == 4 { Err("phase") } else { Ok(()) })
        .run()
        .err()
        .unwrap();
    assert!(matches!(err, TrainError::Schedule("phase")), "{err:?}");
    assert_eq!(seen, 4, "episodes 0..4 ran, episode 4 did not");
}

#[test]
fn a_warm_start_carries_the_learned_state_and_draws_its_own_numbers() {
    let ((source, _, _), _) = steered(5, None, 0);
    let config = source.config().get().clone();
    let warm = ActorCritic::warm_start(config.clone(), 9, &source).unwrap();
    assert_eq!(warm.mean_action(), source.mean_action());
    assert_eq!(warm.critic(), source.critic());
    assert_eq!(warm.length_average(), source.length_average());
    assert_eq!((warm.episodes(), warm.total_steps()), (0, 0));
    assert!(
        warm.settled().is_none(),
        "the source settled; its steering is not carried"
    );
    assert!(source.settled().is_some());
    let fresh = ActorCritic::from_config(config.clone(), 9).unwrap();
    let mut a = warm.clone();
    let mut b = fresh.clone();
    use rand::RngExt;
    assert_eq!(
        a.rng_mut().random::<u64>(),
        b.rng_mut().random::<u64>(),
        "the generator is the new seed's"
    );
    // A critic of other axes is refused, naming it.
    let chain_source = chain_learner(1);
    let err = ActorCritic::<2>::warm_start(
        ActorCriticConfig::new([0.3, 0.05], chain().discretizer(-2.0, 4).unwrap()),
        1,
        &chain_source,
    )
    .unwrap_err();
    assert_eq!(err.field(), "critic.discretizer");
    // σ is clamped into the new schedule's range: a constant schedule gives σ₀.
    let mut wide = config;
    wide.policy.sigma = [0.7];
    let w = ActorCritic::warm_start(wide, 9, &source).unwrap();
    assert_eq!(w.sigma(), [0.7]);
}

/// 300 steered bandit episodes whose optimum moves from 1.5 to 0.5 at episode 100, the
/// scorer scoring on the current optimum, with the trust region re-opening or not: the
/// final learner, selector and log.
fn moved(reopen: bool) -> (ActorCritic<1>, Selector<1>, Log<f64>) {
    let (parts, _) = moved_saving(reopen, None, 0);
    parts
}

/// [`moved`] saving after episode `at`, from the checkpoint `load` if given.
fn moved_saving(
    reopen: bool,
    load: Option<String>,
    at: u64,
) -> ((ActorCritic<1>, Selector<1>, Log<f64>), Option<String>) {
    let optimum = std::cell::Cell::new(1.5);
    let schedule = |env: &mut QuadraticBandit<1>, episode: u64| {
        optimum.set(if episode >= 100 { 0.5 } else { 1.5 });
        env.optimum = [optimum.get()];
        Ok::<(), Infallible>(())
    };
    let score = |m: [f64; 1], _: Option<f64>, _: u64| {
        let d = m[0] - optimum.get();
        Ok::<_, Infallible>((-d * d, m[0]))
    };
    let region = TrustRegion { reopen, ..region() };
    let t = Trainer::new(bandit_learner(5), QuadraticBandit::new([1.5]))
        .episodes(300)
        .max_steps(Some(1))
        .evaluation(Steering::new(selector(), Some(region), score))
        .checkpointer(Saver {
            at,
            saved: None,
            load,
        })
        .observer(Log::default())
        .schedule(schedule)
        .run()
        .unwrap();
    let saved = t.checkpointer.saved;
    ((t.learner, t.evaluation.into_selector(), t.observer), saved)
}

#[test]
fn a_reopening_region_remeasures_a_stale_best_and_lets_the_learner_move_on() {
    let (_, stuck_sel, stuck_log) = moved(false);
    let (moved_on, sel, log) = moved(true);
    assert_eq!(
        stuck_log.records[..100],
        log.records[..100],
        "the same until the change"
    );
    // Without re-opening the best of the old bandit keeps its old score: nothing on the
    // new one beats it.
    assert!(
        stuck_sel.best().unwrap().episode < 100,
        "{:?}",
        stuck_sel.best()
    );
    // With it, the best was measured again, and the learner found the new optimum and
    // settled near it.
    let best = sel.best().unwrap();
    assert!(
        best.episode > 100 && (best.mean[0] - 0.5).abs() < 0.55,
        "{best:?}"
    );
    assert!(moved_on.settled().is_some());
    assert!(
        (moved_on.mean_action()[0] - 0.5).abs() < 0.4,
        "{:?}",
        moved_on.mean_action()
    ); // Resumed after the change (re-measured best, released learner): bit for bit.
    for at in [110, 150] {
        let (_, saved) = moved_saving(true, None, at);
        let ((l2, s2, log2), _) = moved_saving(true, saved, 0);
        assert_eq!(l2, moved_on, "resumed after {at}");
        assert_eq!(s2, sel, "resumed after {at}");
        assert_eq!(log2.records, log.records);
    }
}

/// A bandit scorer that, asked after a change ([`Scorer::relocate`]), reports the
/// current optimum itself: a model-based search that knows where it went.
struct Locating<'a> {
    optimum: &'a std::cell::Cell<f64>,
    relocations: Vec<u64>,
}

impl pg_rl::training::Scorer<1> for Locating<'_> {
    type Report = f64;
    type Error = Infallible;
    fn score(&mut self, m: [f64; 1], _: Option<f64>, _: u64) -> Result<(f64, f64), Infallible> {
        let d = m[0] - self.optimum.get();
        Ok((-d * d, m[0]))
    }
    fn relocate(
        &mut self,
        _: &Candidate<1>,
        episodes: u64,
    ) -> Result<Option<(Candidate<1>, f64)>, Infallible> {
        self.relocations.push(episodes);
        let mean = [self.optimum.get()];
        let candidate = Candidate {
            episode: episodes,
            mean,
            score: 0.0,
        };
        Ok(Some((candidate, mean[0])))
    }
}

#[test]
fn a_relocating_scorer_is_asked_once_after_the_change_and_moves_the_learner_there() {
    let optimum = std::cell::Cell::new(1.5);
    let schedule = |env: &mut QuadraticBandit<1>, episode: u64| {
        optimum.set(if episode >= 100 { 0.5 } else { 1.5 });
        env.optimum = [optimum.get()];
        Ok::<(), Infallible>(())
    };
    let scorer = Locating {
        optimum: &optimum,
        relocations: Vec::new(),
    };
    let region = TrustRegion {
        reopen: true,
        ..region()
    };
    let t = Trainer::new(bandit_learner(5), QuadraticBandit::new([1.5]))
        .episodes(300)
        .max_steps(Some(1))
        .evaluation(Steering::new(selector(), Some(region), scorer))
        .observer(Log::default())
        .schedule(schedule)
        .run()
        .unwrap();
    let scorer = t.evaluation.scorer();
    // Asked only after a re-measurement found the best worse: once the walker changed.
    assert_eq!(scorer.relocations.len(), 1, "{:?}", scorer.relocations);
    assert!(scorer.relocations[0] > 100, "{:?}", scorer.relocations);
    let best = t.evaluation.selector().best().unwrap();
    assert_eq!(best.mean, [0.5], "the relocated optimum is the best");
    assert!((t.learner.mean_action()[0] - 0.5).abs() < 0.25);
}
