//! The actor-critic's own episodes: options, the per-step and per-episode records, and
//! the runner that tells an [`EpisodeObserver`] each step's TD error.

use serde::{Deserialize, Serialize};

use std::convert::Infallible;

use crate::actor_critic::{ActorCritic, Transition, Update};
use crate::env::{Environment, StateVector};
use crate::error::{EpisodeError, LearnError};
use crate::training::episode::{DriveError, StepHooks, drive};
use crate::training::{EpisodeObserver, EpisodeOutcome, LearningStep};
// The records live with the one episode runner that fills them; re-exported here, where
// the actor-critic's own episodes return them.
pub use crate::training::episode::{EpisodeEnd, EpisodeRecord};

/// Options for [`ActorCritic::run_episode_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EpisodeOptions {
    /// Stop after this many steps (the last one then bootstraps, like a truncation). `None`:
    /// run until the environment ends the episode (an environment that never does would
    /// loop forever).
    pub max_steps: Option<usize>,
    /// Keep every step's TD error in [`EpisodeRecord::td_errors`].
    pub record_td_errors: bool,
}

impl<const N: usize> ActorCritic<N> {
    /// Runs one episode: D ← 0, `env.reset` (with the learner's generator), then act → step
    /// → learn until the environment ends the episode or `max_steps` steps were taken, then
    /// [`end_episode`](Self::end_episode).
    ///
    /// # Errors
    /// See [`run_episode_with`](Self::run_episode_with).
    pub fn run_episode<E: Environment<N>>(
        &mut self,
        env: &mut E,
        max_steps: Option<usize>,
    ) -> Result<EpisodeRecord<N>, EpisodeError<E::Error>> {
        let options = EpisodeOptions {
            max_steps,
            record_td_errors: false,
        };
        self.run_episode_with(env, &options, &mut ())
    }

    /// [`run_episode`](Self::run_episode) with options and an observer. The episode runs
    /// through the same runner as the training loop's ([`training`](crate::training)),
    /// with the actor-critic's own update so that the observer sees each step's TD error
    /// and critic cell ([`LearningStep`]); then its
    /// [`on_episode`](EpisodeObserver::on_episode) with the record (no evaluation).
    ///
    /// # Errors
    /// [`EpisodeError`] if the environment, the policy or an update fails. The updates of
    /// the steps before the failure are kept; the episode is not counted.
    pub fn run_episode_with<E, O>(
        &mut self,
        env: &mut E,
        options: &EpisodeOptions,
        observer: &mut O,
    ) -> Result<EpisodeRecord<N>, EpisodeError<E::Error>>
    where
        E: Environment<N>,
        O: EpisodeObserver<ActorCritic<N>, E, (), N, Error = Infallible> + ?Sized,
    {
        let episode = self.episodes();
        let mut hooks = ActorCriticSteps {
            observer: &mut *observer,
            record_td_errors: options.record_td_errors,
            td_errors: Vec::new(),
        };
        let mut record =
            drive(self, env, episode, options.max_steps, &mut hooks).map_err(|e| match e {
                DriveError::Episode(e) => e,
                DriveError::Hook(never) => match never {},
            })?;
        record.td_errors = hooks.td_errors;
        let outcome = EpisodeOutcome {
            record,
            evaluation: None,
            improved: false,
            restarted: false,
            refined: None,
            extra_evaluations: Vec::new(),
        };
        let Ok(()) = observer.on_episode(&outcome, self, env);
        Ok(outcome.record)
    }
}

/// The actor-critic's per-step hooks: its own update (with the TD error and critic
/// cell), told to the observer.
struct ActorCriticSteps<'a, O: ?Sized> {
    observer: &'a mut O,
    record_td_errors: bool,
    td_errors: Vec<f64>,
}

impl<const N: usize, E, O> StepHooks<ActorCritic<N>, E, Infallible, N> for ActorCriticSteps<'_, O>
where
    O: EpisodeObserver<ActorCritic<N>, E, (), N, Error = Infallible> + ?Sized,
{
    type Update = Update<N>;
    fn learn<S: StateVector + ?Sized>(
        &mut self,
        learner: &mut ActorCritic<N>,
        t: &Transition<'_, S, N>,
    ) -> Result<Update<N>, LearnError> {
        learner.learn(t)
    }
    fn step(
        &mut self,
        _: &ActorCritic<N>,
        step: &LearningStep<N>,
        update: &Update<N>,
    ) -> Result<(), Infallible> {
        if self.record_td_errors {
            self.td_errors.push(update.td_error);
        }
        self.observer.on_step(&LearningStep {
            td_error: Some(update.td_error),
            cell: Some(update.cell),
            ..*step
        })
    }
}
