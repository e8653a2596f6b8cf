//! The loop's observer: [`EpisodeObserver`] (per step and per episode) and how often it
//! is called ([`ObserverMode`]).

use std::convert::Infallible;

use super::episode::{EpisodeRecord, LearningStep};

/// What the loop passes to [`EpisodeObserver::on_episode`] after an episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeOutcome<const N: usize, R> {
    /// The episode. Its `mean` is the mean action after the whole end-of-episode update:
    /// the learner's own and the evaluation's steering (trust region), before an
    /// exploration restart.
    pub record: EpisodeRecord<N>,
    /// The evaluation's report, if an evaluation was due after this episode.
    pub evaluation: Option<R>,
    /// Whether that evaluation improved on the best controller.
    pub improved: bool,
    /// Whether exploration restarted after this episode.
    pub restarted: bool,
    /// The report of the scorer's own search after an improvement, if it searched
    /// ([`Scorer::refine`](super::Scorer::refine)).
    pub refined: Option<R>,
    /// The reports of the evaluations besides `evaluation` that this episode's steering
    /// ran (a re-measurement of the best controller, [`TrustRegion::reopen`](crate::TrustRegion::reopen),
    /// and a superseded score of the mean): for the caller's accounting of what they
    /// cost. Empty for almost every episode.
    pub extra_evaluations: Vec<R>,
}

/// Receives every step and every episode of a training run, or of the actor-critic's
/// own episodes ([`ActorCritic::run_episode_with`](crate::ActorCritic::run_episode_with)):
/// progress, logging, the caller's own statistics. Implemented for `()` (nothing), for
/// closures `FnMut(&EpisodeOutcome, &L, &E) -> Result<(), H>` (per episode)
/// and for pairs `(A, B)` of observers with one error type (both, in order).
pub trait EpisodeObserver<L, E, R, const N: usize> {
    /// The observer's own error ([`TrainError::Observer`](super::TrainError::Observer)).
    type Error;

    /// Called after each step's [`learn`](super::Learner::learn) (unless the mode is
    /// [`ObserverMode::Never`]).
    ///
    /// # Errors
    /// The observer's own; the run stops with it.
    fn on_step(&mut self, step: &LearningStep<N>) -> Result<(), Self::Error> {
        let _ = step;
        Ok(())
    }

    /// Called after an episode and its evaluation (when the [`ObserverMode`] says so),
    /// with the learner and the environment as the episode left them.
    ///
    /// # Errors
    /// The observer's own; the run stops with it.
    fn on_episode(
        &mut self,
        outcome: &EpisodeOutcome<N, R>,
        learner: &L,
        env: &E,
    ) -> Result<(), Self::Error>;
}

impl<L, E, R, const N: usize> EpisodeObserver<L, E, R, N> for () {
    type Error = Infallible;
    fn on_episode(&mut self, _: &EpisodeOutcome<N, R>, _: &L, _: &E) -> Result<(), Infallible> {
        Ok(())
    }
}

impl<L, E, R, H, const N: usize, F> EpisodeObserver<L, E, R, N> for F
where
    F: FnMut(&EpisodeOutcome<N, R>, &L, &E) -> Result<(), H>,
{
    type Error = H;
    fn on_episode(
        &mut self,
        outcome: &EpisodeOutcome<N, R>,
        learner: &L,
        env: &E,
    ) -> Result<(), H> {
        self(outcome, learner, env)
    }
}

impl<L, E, R, const N: usize, A, B> EpisodeObserver<L, E, R, N> for (A, B)
where
    A: EpisodeObserver<L, E, R, N>,
    B: EpisodeObserver<L, E, R, N, Error = A::Error>,
{
    type Error = A::Error;
    fn on_step(&mut self, step: &LearningStep<N>) -> Result<(), A::Error> {
        self.0.on_step(step)?;
        self.1.on_step(step)
    }
    fn on_episode(
        &mut self,
        outcome: &EpisodeOutcome<N, R>,
        learner: &L,
        env: &E,
    ) -> Result<(), A::Error> {
        self.0.on_episode(outcome, learner, env)?;
        self.1.on_episode(outcome, learner, env)
    }
}

/// How often the loop calls the observer's [`on_episode`](EpisodeObserver::on_episode)
/// (argmin's `ObserverMode`). [`on_step`](EpisodeObserver::on_step) is called for every
/// step unless the mode is [`Never`](Self::Never).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ObserverMode {
    /// After every episode (the default).
    #[default]
    Always,
    /// After every n-th completed episode (n ≥ 1; 0 is taken as 1).
    Every(u64),
    /// After an episode whose evaluation improved on the best controller.
    NewBest,
    /// Never.
    Never,
}

impl ObserverMode {
    /// Whether the observer sees the episode that completed `episodes` episodes.
    pub fn episode_due<R, const N: usize>(
        self,
        episodes: u64,
        outcome: &EpisodeOutcome<N, R>,
    ) -> bool {
        match self {
            ObserverMode::Always => true,
            ObserverMode::Every(n) => episodes.is_multiple_of(n.max(1)),
            ObserverMode::NewBest => outcome.improved,
            ObserverMode::Never => false,
        }
    }

    /// Whether the observer sees steps.
    pub fn steps_due(self) -> bool {
        self != ObserverMode::Never
    }
}
