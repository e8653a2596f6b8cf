//! The training loop: [`Trainer`], its result [`Trained`] and its error [`TrainError`].

use crate::env::{Environment, Status};
use crate::episode::{EpisodeEnd, EpisodeRecord};
use crate::error::{ConfigError, EpisodeError};
use crate::learner::Transition;

use super::Learner;
use super::hooks::{
    Checkpointer, EpisodeObserver, EpisodeOutcome, Evaluation, NoEvaluation, Snapshot, StepRecord,
};

/// Why a training run stopped: the environment's error type `X`, the hooks' `H`.
#[derive(Debug, thiserror::Error)]
pub enum TrainError<X, H> {
    /// An episode failed (environment, policy or update).
    #[error(transparent)]
    Episode(EpisodeError<X>),
    /// The evaluation's steering (trust region, restart) was refused.
    #[error("steering: {0}")]
    Steering(ConfigError),
    /// A hook (scorer, observer, checkpointer) failed with its own error.
    #[error("{0}")]
    Hook(H),
}

/// A finished run: the parts the loop was built from, as the run left them.
#[derive(Debug)]
pub struct Trained<L, E, V, C, O> {
    /// The learner.
    pub learner: L,
    /// The environment.
    pub env: E,
    /// The evaluation (e.g. [`Steering`](super::Steering), with the selection state).
    pub evaluation: V,
    /// The checkpointer.
    pub checkpointer: C,
    /// The observer (with what it recorded).
    pub observer: O,
    /// Episodes completed.
    pub episodes: u64,
}

/// The training loop (see the [module docs](super)): built with [`new`](Self::new) and
/// the builder methods, run with [`run`](Self::run).
#[derive(Debug)]
pub struct Trainer<const N: usize, L, E, V = NoEvaluation, C = (), O = ()> {
    learner: L,
    env: E,
    evaluation: V,
    checkpointer: C,
    observer: O,
    total: u64,
    completed: u64,
    max_steps: Option<usize>,
}

impl<const N: usize, L: Learner<N>, E: Environment<N>> Trainer<N, L, E> {
    /// A loop of no episodes yet, without evaluation, checkpoints or observer, and no
    /// step cap of its own (the environment ends its episodes).
    pub fn new(learner: L, env: E) -> Self {
        Trainer {
            learner,
            env,
            evaluation: NoEvaluation,
            checkpointer: (),
            observer: (),
            total: 0,
            completed: 0,
            max_steps: None,
        }
    }
}

impl<const N: usize, L, E, V, C, O> Trainer<N, L, E, V, C, O> {
    /// Run until `total` episodes are completed.
    #[must_use]
    pub fn episodes(mut self, total: u64) -> Self {
        self.total = total;
        self
    }

    /// `completed` episodes are already done (a loop resumed from a checkpoint).
    #[must_use]
    pub fn completed(mut self, completed: u64) -> Self {
        self.completed = completed;
        self
    }

    /// Stop each episode after this many steps (the last one then bootstraps, like a
    /// truncation); `None`: the environment ends every episode.
    #[must_use]
    pub fn max_steps(mut self, max_steps: Option<usize>) -> Self {
        self.max_steps = max_steps;
        self
    }

    /// With this evaluation (e.g. [`Steering`](super::Steering)).
    pub fn evaluation<W>(self, evaluation: W) -> Trainer<N, L, E, W, C, O> {
        Trainer {
            learner: self.learner,
            env: self.env,
            evaluation,
            checkpointer: self.checkpointer,
            observer: self.observer,
            total: self.total,
            completed: self.completed,
            max_steps: self.max_steps,
        }
    }

    /// With this checkpointer.
    pub fn checkpointer<D>(self, checkpointer: D) -> Trainer<N, L, E, V, D, O> {
        Trainer {
            learner: self.learner,
            env: self.env,
            evaluation: self.evaluation,
            checkpointer,
            observer: self.observer,
            total: self.total,
            completed: self.completed,
            max_steps: self.max_steps,
        }
    }

    /// With this observer.
    pub fn observer<P>(self, observer: P) -> Trainer<N, L, E, V, C, P> {
        Trainer {
            learner: self.learner,
            env: self.env,
            evaluation: self.evaluation,
            checkpointer: self.checkpointer,
            observer,
            total: self.total,
            completed: self.completed,
            max_steps: self.max_steps,
        }
    }
}

impl<const N: usize, L: Learner<N>, E: Environment<N>, V, C, O> Trainer<N, L, E, V, C, O> {
    /// Runs episodes until the total is completed: per episode the episode itself (the
    /// observer sees every step), the evaluation if due, the observer, a checkpoint if
    /// due.
    ///
    /// # Errors
    /// [`TrainError`]: an episode that failed, a steering that was refused, or a hook's
    /// own error. The parts are dropped then (a checkpoint holds what was saved).
    // The type names the five parts the run hands back and both error types.
    #[allow(clippy::type_complexity)]
    pub fn run<H>(mut self) -> Result<Trained<L, E, V, C, O>, TrainError<E::Error, H>>
    where
        V: Evaluation<L, H, N>,
        C: Checkpointer<L, O, H, N>,
        O: EpisodeObserver<L, E, V::Report, H, N>,
    {
        while self.completed < self.total {
            let mut record = run_episode(
                &mut self.learner,
                &mut self.env,
                self.completed,
                self.max_steps,
                &mut self.observer,
            )?;
            self.completed += 1;
            let evaluated =
                self.evaluation
                    .after_episode(&mut self.learner, &mut record, self.completed)?;
            let outcome = EpisodeOutcome {
                record,
                evaluation: evaluated.report,
                improved: evaluated.improved,
                restarted: evaluated.restarted,
            };
            self.observer
                .on_episode(&outcome, &self.learner, &self.env)
                .map_err(TrainError::Hook)?;
            if self.checkpointer.due(self.completed, self.total) {
                let snapshot = Snapshot {
                    episodes: self.completed,
                    total: self.total,
                    learner: &self.learner,
                    selector: self.evaluation.selector(),
                    observer: &self.observer,
                };
                self.checkpointer
                    .save(&snapshot)
                    .map_err(TrainError::Hook)?;
            }
        }
        Ok(Trained {
            learner: self.learner,
            env: self.env,
            evaluation: self.evaluation,
            checkpointer: self.checkpointer,
            observer: self.observer,
            episodes: self.completed,
        })
    }
}

/// One episode of any learner: `begin_episode`, `env.reset` (with the learner's
/// generator), then act → step → learn until the environment ends the episode or
/// `max_steps` steps were taken, then `end_episode`.
fn run_episode<const N: usize, L, E, R, H, O>(
    learner: &mut L,
    env: &mut E,
    episode: u64,
    max_steps: Option<usize>,
    observer: &mut O,
) -> Result<EpisodeRecord<N>, TrainError<E::Error, H>>
where
    L: Learner<N>,
    E: Environment<N>,
    O: EpisodeObserver<L, E, R, H, N>,
{
    let failed = |e| TrainError::Episode(e);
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
        learner
            .learn(&Transition {
                state: &state,
                action: &action,
                reward: next.reward,
                next_state: &next.state,
                status: next.status,
            })
            .map_err(|source| {
                failed(EpisodeError::Learn {
                    step: steps,
                    source,
                })
            })?;
        total_reward += next.reward;
        observer
            .on_step(&StepRecord {
                episode,
                step: steps,
                action,
                reward: next.reward,
                status: next.status,
            })
            .map_err(TrainError::Hook)?;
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
