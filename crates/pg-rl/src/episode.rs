//! Running whole episodes: options, per-step and per-episode records, and observers.

use serde::{Deserialize, Serialize};

use std::convert::Infallible;

use crate::env::{Environment, StateVector, Status};
use crate::error::{EpisodeError, LearnError};
use crate::learner::{ActorCritic, Transition, Update};
use crate::serde_util::arr;
use crate::training::StepRecord;
use crate::training::episode::{DriveError, StepHooks, drive};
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

/// One step as the learner saw it (action, reward, TD error, critic cell, τ̄ after the
/// update), as passed to [`Observer::on_step`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearningStep<const N: usize> {
    /// Index of the episode (0-based: the number of episodes completed before it).
    pub episode: u64,
    /// Index of the step within the episode (0-based).
    pub step: usize,
    /// The action taken.
    #[serde(with = "arr")]
    pub action: [f64; N],
    /// The reward received.
    pub reward: f64,
    /// The environment's status for this step.
    pub status: Status,
    /// The TD error δ.
    pub td_error: f64,
    /// The critic cell of the state the action was taken in.
    pub cell: usize,
    /// τ̄ after this step's update.
    #[serde(with = "arr")]
    pub mean: [f64; N],
}

/// Receives per-step and per-episode statistics. Every method defaults to doing nothing.
///
/// Implemented for `()` (nothing), `&mut O` and pairs `(A, B)` (both, in order).
pub trait Observer<const N: usize> {
    /// Called after `reset`, before the first step of episode `episode`.
    fn on_episode_start(&mut self, episode: u64) {
        let _ = episode;
    }
    /// Called after each step's update.
    fn on_step(&mut self, record: &LearningStep<N>) {
        let _ = record;
    }
    /// Called once the episode has ended (after [`ActorCritic::end_episode`]).
    fn on_episode_end(&mut self, record: &EpisodeRecord<N>) {
        let _ = record;
    }
}

impl<const N: usize> Observer<N> for () {}

impl<const N: usize, O: Observer<N> + ?Sized> Observer<N> for &mut O {
    fn on_episode_start(&mut self, episode: u64) {
        (**self).on_episode_start(episode);
    }
    fn on_step(&mut self, record: &LearningStep<N>) {
        (**self).on_step(record);
    }
    fn on_episode_end(&mut self, record: &EpisodeRecord<N>) {
        (**self).on_episode_end(record);
    }
}

impl<const N: usize, A: Observer<N>, B: Observer<N>> Observer<N> for (A, B) {
    fn on_episode_start(&mut self, episode: u64) {
        self.0.on_episode_start(episode);
        self.1.on_episode_start(episode);
    }
    fn on_step(&mut self, record: &LearningStep<N>) {
        self.0.on_step(record);
        self.1.on_step(record);
    }
    fn on_episode_end(&mut self, record: &EpisodeRecord<N>) {
        self.0.on_episode_end(record);
        self.1.on_episode_end(record);
    }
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
    /// with the actor-critic's own update so that the observer sees each TD error.
    ///
    /// # Errors
    /// [`EpisodeError`] if the environment, the policy or an update fails. The updates of
    /// the steps before the failure are kept; the episode is not counted.
    pub fn run_episode_with<E: Environment<N>, O: Observer<N> + ?Sized>(
        &mut self,
        env: &mut E,
        options: &EpisodeOptions,
        observer: &mut O,
    ) -> Result<EpisodeRecord<N>, EpisodeError<E::Error>> {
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
        observer.on_episode_end(&record);
        Ok(record)
    }
}

/// The actor-critic's per-step hooks: its own update (with the TD error and critic
/// cell), told to the [`Observer`].
struct ActorCriticSteps<'a, O: ?Sized> {
    observer: &'a mut O,
    record_td_errors: bool,
    td_errors: Vec<f64>,
}

impl<const N: usize, E, O: Observer<N> + ?Sized> StepHooks<ActorCritic<N>, E, Infallible, N>
    for ActorCriticSteps<'_, O>
{
    type Update = Update<N>;
    fn learn<S: StateVector + ?Sized>(
        &mut self,
        learner: &mut ActorCritic<N>,
        t: &Transition<'_, S, N>,
    ) -> Result<Update<N>, LearnError> {
        learner.learn(t)
    }
    fn started(&mut self, episode: u64) {
        self.observer.on_episode_start(episode);
    }
    fn step(
        &mut self,
        learner: &ActorCritic<N>,
        step: &StepRecord<N>,
        update: &Update<N>,
    ) -> Result<(), Infallible> {
        if self.record_td_errors {
            self.td_errors.push(update.td_error);
        }
        self.observer.on_step(&LearningStep {
            episode: step.episode,
            step: step.step,
            action: step.action,
            reward: step.reward,
            status: step.status,
            td_error: update.td_error,
            cell: update.cell,
            mean: learner.mean_action(),
        });
        Ok(())
    }
}
