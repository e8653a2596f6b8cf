//! The training loop: [`Trainer`] and its result [`Trained`] (its error is
//! [`TrainError`]).

use crate::env::{Environment, StateVector};
use crate::error::LearnError;
use crate::learner::Transition;

use super::Learner;
use super::episode::{DriveError, StepHooks, StepRecord, drive};
use super::error::TrainError;
use super::hooks::{
    Checkpointer, EpisodeObserver, EpisodeOutcome, Evaluation, NoEvaluation, Snapshot,
};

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
            let mut record = drive(
                &mut self.learner,
                &mut self.env,
                self.completed,
                self.max_steps,
                &mut LoopSteps {
                    observer: &mut self.observer,
                    _report: std::marker::PhantomData,
                },
            )
            .map_err(|e| match e {
                DriveError::Episode(e) => TrainError::Episode(e),
                DriveError::Hook(e) => TrainError::Hook(e),
            })?;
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

/// The loop's per-step hooks: the trait's `learn`, then the observer's `on_step`.
struct LoopSteps<'a, O, R> {
    observer: &'a mut O,
    _report: std::marker::PhantomData<R>,
}

impl<const N: usize, L, E, R, H, O> StepHooks<L, E, H, N> for LoopSteps<'_, O, R>
where
    L: Learner<N>,
    O: EpisodeObserver<L, E, R, H, N>,
{
    type Update = ();
    fn learn<S: StateVector + ?Sized>(
        &mut self,
        learner: &mut L,
        t: &Transition<'_, S, N>,
    ) -> Result<(), LearnError> {
        learner.learn(t)
    }
    fn step(&mut self, _: &L, step: &StepRecord<N>, _: &()) -> Result<(), H> {
        self.observer.on_step(step)
    }
}
