//! The training loop: [`Trainer`] and its result [`Trained`] (its error is
//! [`TrainError`]).

use crate::actor_critic::Transition;
use crate::env::{Environment, StateVector};
use crate::error::LearnError;

use super::Learner;
use super::checkpointer::{Checkpointer, Restore, Snapshot};
use super::episode::{DriveError, LearningStep, StepHooks, drive};
use super::error::TrainError;
use super::evaluation::{Evaluation, EvaluationError, NoEvaluation};
use super::observer::{EpisodeObserver, EpisodeOutcome, ObserverMode};
use super::schedule::EnvSchedule;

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
pub struct Trainer<const N: usize, L, E, V = NoEvaluation, C = (), O = (), S = ()> {
    learner: L,
    env: E,
    evaluation: V,
    checkpointer: C,
    observer: O,
    schedule: S,
    mode: ObserverMode,
    total: u64,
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
            schedule: (),
            mode: ObserverMode::Always,
            total: 0,
            max_steps: None,
        }
    }
}

impl<const N: usize, L, E, V, C, O, S> Trainer<N, L, E, V, C, O, S> {
    /// Run until `total` episodes are completed (counting those a restored checkpoint
    /// had completed).
    #[must_use]
    pub fn episodes(mut self, total: u64) -> Self {
        self.total = total;
        self
    }

    /// Stop each episode after this many steps (the last one then bootstraps, like a
    /// truncation); `None`: the environment ends every episode.
    #[must_use]
    pub fn max_steps(mut self, max_steps: Option<usize>) -> Self {
        self.max_steps = max_steps;
        self
    }

    /// How often the observer sees an episode (default [`ObserverMode::Always`]).
    #[must_use]
    pub fn observer_mode(mut self, mode: ObserverMode) -> Self {
        self.mode = mode;
        self
    }

    /// With this evaluation (e.g. [`Steering`](super::Steering)).
    pub fn evaluation<W>(self, evaluation: W) -> Trainer<N, L, E, W, C, O, S> {
        Trainer {
            learner: self.learner,
            env: self.env,
            evaluation,
            checkpointer: self.checkpointer,
            observer: self.observer,
            schedule: self.schedule,
            mode: self.mode,
            total: self.total,
            max_steps: self.max_steps,
        }
    }

    /// With this checkpointer (which may also restore a saved run before the first
    /// episode: [`Checkpointer::restore`]).
    pub fn checkpointer<D>(self, checkpointer: D) -> Trainer<N, L, E, V, D, O, S> {
        Trainer {
            learner: self.learner,
            env: self.env,
            evaluation: self.evaluation,
            checkpointer,
            observer: self.observer,
            schedule: self.schedule,
            mode: self.mode,
            total: self.total,
            max_steps: self.max_steps,
        }
    }

    /// With this observer.
    pub fn observer<P>(self, observer: P) -> Trainer<N, L, E, V, C, P, S> {
        Trainer {
            learner: self.learner,
            env: self.env,
            evaluation: self.evaluation,
            checkpointer: self.checkpointer,
            observer,
            schedule: self.schedule,
            mode: self.mode,
            total: self.total,
            max_steps: self.max_steps,
        }
    }

    /// With this environment schedule ([`EnvSchedule`]: called with the environment and
    /// the episode's index before every episode).
    pub fn schedule<T>(self, schedule: T) -> Trainer<N, L, E, V, C, O, T> {
        Trainer {
            learner: self.learner,
            env: self.env,
            evaluation: self.evaluation,
            checkpointer: self.checkpointer,
            observer: self.observer,
            schedule,
            mode: self.mode,
            total: self.total,
            max_steps: self.max_steps,
        }
    }
}

impl<const N: usize, L: Learner<N>, E: Environment<N>, V, C, O, S> Trainer<N, L, E, V, C, O, S> {
    /// Runs episodes until the total is completed: first the checkpointer may restore a
    /// saved run ([`Checkpointer::restore`]: the learner, the selection state, the
    /// observer and the episodes done), then per episode the schedule
    /// ([`EnvSchedule::before_episode`] with the episode's index), the episode itself (the
    /// observer sees every step), the evaluation if due, the observer, a checkpoint if
    /// due. Every error type is inferred from the parts.
    ///
    /// # Errors
    /// [`TrainError`]: an episode that failed, a steering that was refused, or a hook's
    /// own error. The parts are dropped then (a checkpoint holds what was saved).
    // The type names the five parts the run hands back and all five error types.
    #[allow(clippy::type_complexity)]
    pub fn run(
        mut self,
    ) -> Result<Trained<L, E, V, C, O>, TrainError<E::Error, V::Error, C::Error, O::Error, S::Error>>
    where
        V: Evaluation<L, N>,
        C: Checkpointer<L, O, N>,
        O: EpisodeObserver<L, E, V::Report, N>,
        S: EnvSchedule<E>,
    {
        let mut completed = self
            .checkpointer
            .restore(Restore {
                learner: &mut self.learner,
                selector: self.evaluation.selector_mut(),
                observer: &mut self.observer,
            })
            .map_err(TrainError::Checkpoint)?
            .unwrap_or(0);
        while completed < self.total {
            self.schedule
                .before_episode(&mut self.env, completed)
                .map_err(TrainError::Schedule)?;
            let mut record = drive(
                &mut self.learner,
                &mut self.env,
                completed,
                self.max_steps,
                &mut LoopSteps {
                    observer: &mut self.observer,
                    observe: self.mode.steps_due(),
                    _report: std::marker::PhantomData,
                },
            )
            .map_err(|e| match e {
                DriveError::Episode(e) => TrainError::Episode(e),
                DriveError::Hook(e) => TrainError::Observer(e),
            })?;
            completed += 1;
            let evaluated = self
                .evaluation
                .after_episode(&mut self.learner, &mut record, completed)
                .map_err(|e| match e {
                    EvaluationError::Scorer(e) => TrainError::Evaluation(e),
                    EvaluationError::Steering(e) => TrainError::Steering(e),
                })?;
            let outcome = EpisodeOutcome {
                record,
                evaluation: evaluated.report,
                improved: evaluated.improved,
                restarted: evaluated.restarted,
                refined: evaluated.refined,
                extra_evaluations: evaluated.extra,
            };
            if self.mode.episode_due(completed, &outcome) {
                self.observer
                    .on_episode(&outcome, &self.learner, &self.env)
                    .map_err(TrainError::Observer)?;
            }
            if self.checkpointer.due(completed, self.total) {
                let snapshot = Snapshot {
                    episodes: completed,
                    total: self.total,
                    learner: &self.learner,
                    selector: self.evaluation.selector(),
                    observer: &self.observer,
                };
                self.checkpointer
                    .save(&snapshot)
                    .map_err(TrainError::Checkpoint)?;
            }
        }
        Ok(Trained {
            learner: self.learner,
            env: self.env,
            evaluation: self.evaluation,
            checkpointer: self.checkpointer,
            observer: self.observer,
            episodes: completed,
        })
    }
}

/// The loop's per-step hooks: the trait's `learn`, then the observer's `on_step` (unless
/// the observer mode is `Never`).
struct LoopSteps<'a, O, R> {
    observer: &'a mut O,
    observe: bool,
    _report: std::marker::PhantomData<R>,
}

impl<const N: usize, L, E, R, O> StepHooks<L, E, O::Error, N> for LoopSteps<'_, O, R>
where
    L: Learner<N>,
    O: EpisodeObserver<L, E, R, N>,
{
    type Update = ();
    fn learn<S: StateVector + ?Sized>(
        &mut self,
        learner: &mut L,
        t: &Transition<'_, S, N>,
    ) -> Result<(), LearnError> {
        learner.learn(t)
    }
    fn step(&mut self, _: &L, step: &LearningStep<N>, _: &()) -> Result<(), O::Error> {
        if self.observe {
            self.observer.on_step(step)
        } else {
            Ok(())
        }
    }
}
