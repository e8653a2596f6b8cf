//! The one episode runner: every learner's episodes, the loop's and
//! [`ActorCritic::run_episode_with`](crate::ActorCritic::run_episode_with)'s alike.

use serde::{Deserialize, Serialize};

use crate::actor_critic::Transition;
use crate::env::{Environment, StateVector, Status};
use crate::error::{EpisodeError, LearnError};
use crate::serde_util::arr;

use super::Learner;

/// One learning step as the learner saw it, as passed to
/// [`EpisodeObserver::on_step`](super::EpisodeObserver::on_step): the action, the
/// reward, the status, τ̄ after the step's update, and (from the actor-critic's own
/// episode runner, [`ActorCritic::run_episode_with`](crate::ActorCritic::run_episode_with))
/// its TD error and critic cell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
    /// How the step left the episode.
    pub status: Status,
    /// The mean action after this step's update.
    #[serde(with = "arr")]
    pub mean: [f64; N],
    /// The TD error δ of the update (the actor-critic's own runner; `None` in the loop,
    /// whose learners need not have one).
    pub td_error: Option<f64>,
    /// The critic cell of the state the action was taken in (as `td_error`).
    pub cell: Option<usize>,
}

/// Why an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EpisodeEnd {
    /// The environment reported [`Status::Terminated`] (a failure).
    Terminated,
    /// The environment reported [`Status::Truncated`].
    Truncated,
    /// The runner's `max_steps` was reached.
    StepCap,
}

/// The summary of one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord<const N: usize> {
    /// Index of the episode (0-based).
    pub episode: u64,
    /// Number of steps taken.
    pub steps: usize,
    /// Undiscounted sum of rewards.
    pub total_reward: f64,
    /// Why it ended.
    pub end: EpisodeEnd,
    /// Every step's TD error, if [`EpisodeOptions::record_td_errors`](crate::EpisodeOptions::record_td_errors) was set (else empty).
    pub td_errors: Vec<f64>,
    /// τ̄ after the episode.
    #[serde(with = "arr")]
    pub mean: [f64; N],
    /// σ during the episode (before the [`SigmaSchedule`](crate::SigmaSchedule) step).
    #[serde(with = "arr")]
    pub sigma: [f64; N],
}

/// Why an episode stopped: the episode itself, or a step hook.
pub(crate) enum DriveError<X, H> {
    Episode(EpisodeError<X>),
    Hook(H),
}

/// What a runner does per step beside acting and stepping: how the learner learns (the
/// actor-critic's own update, with its TD error, or the trait's) and what is told of it.
pub(crate) trait StepHooks<L, E, H, const N: usize> {
    /// What one update reports.
    type Update;
    /// Learns from one transition.
    fn learn<S: StateVector + ?Sized>(
        &mut self,
        learner: &mut L,
        t: &Transition<'_, S, N>,
    ) -> Result<Self::Update, LearnError>;
    /// After each step's update.
    fn step(&mut self, learner: &L, step: &LearningStep<N>, update: &Self::Update)
    -> Result<(), H>;
}

/// One episode: the σ of the episode read, `begin_episode`, `env.reset` (with the
/// learner's generator), then act → step → learn until the environment ends the episode
/// or `max_steps` steps were taken, then `end_episode`. The record's `td_errors` are
/// left empty (a hook keeps them).
pub(crate) fn drive<const N: usize, L, E, H, K>(
    learner: &mut L,
    env: &mut E,
    episode: u64,
    max_steps: Option<usize>,
    hooks: &mut K,
) -> Result<EpisodeRecord<N>, DriveError<E::Error, H>>
where
    L: Learner<N>,
    E: Environment<N>,
    K: StepHooks<L, E, H, N>,
{
    let failed = |e| DriveError::Episode(e);
    let sigma = learner.sigma();
    learner
        .begin_episode()
        .map_err(|source| failed(EpisodeError::Learn { step: 0, source }))?;
    let mut state = env
        .reset(learner.rng_mut())
        .map_err(|source| failed(EpisodeError::Env { step: 0, source }))?;
    let mut steps = 0;
    let mut total_reward = 0.0;
    let end = loop {
        if max_steps.is_some_and(|m| steps >= m) {
            break EpisodeEnd::StepCap;
        }
        let action = learner.act().map_err(|source| {
            failed(EpisodeError::Policy {
                step: steps,
                source,
            })
        })?;
        let next = env.step(&action).map_err(|source| {
            failed(EpisodeError::Env {
                step: steps,
                source,
            })
        })?;
        let transition = Transition {
            state: &state,
            action: &action,
            reward: next.reward,
            next_state: &next.state,
            status: next.status,
        };
        let update = hooks.learn(learner, &transition).map_err(|source| {
            failed(EpisodeError::Learn {
                step: steps,
                source,
            })
        })?;
        total_reward += next.reward;
        let record = LearningStep {
            episode,
            step: steps,
            action,
            reward: next.reward,
            status: next.status,
            mean: learner.mean_action(),
            td_error: None,
            cell: None,
        };
        hooks
            .step(learner, &record, &update)
            .map_err(DriveError::Hook)?;
        steps += 1;
        state = next.state;
        match next.status {
            Status::Continue => {}
            Status::Terminated => break EpisodeEnd::Terminated,
            Status::Truncated => break EpisodeEnd::Truncated,
        }
    };
    learner.end_episode().map_err(|source| {
        failed(EpisodeError::Learn {
            step: steps,
            source,
        })
    })?;
    Ok(EpisodeRecord {
        episode,
        steps,
        total_reward,
        end,
        td_errors: Vec::new(),
        mean: learner.mean_action(),
        sigma,
    })
}
