//! One training loop for every learner of an N-dimensional action.
//!
//! A [`Learner`] is trained episode by episode: [`begin_episode`](Learner::begin_episode),
//! then per step [`act`](Learner::act) → [`Environment::step`](crate::Environment::step) →
//! [`learn`](Learner::learn), then [`end_episode`](Learner::end_episode). The
//! actor-critic ([`ActorCritic`](crate::ActorCritic)) learns from every transition; the
//! black-box searches ([`RandomSearch`], [`SepCmaEs`]) hold one candidate per episode and
//! are told its return at the episode's end (ask/tell).
//!
//! The [`Trainer`] runs the episodes, in the manner of argmin's `Executor`, with hooks:
//!
//! * an evaluation ([`Evaluation`]; [`Steering`]): every so often a [`Scorer`] scores the
//!   deterministic controller (the learner's [`mean_action`](Learner::mean_action)); the
//!   loop offers the score to a [`Selector`](crate::Selector), applies a
//!   [`TrustRegion`](crate::TrustRegion) and restarts exploration when the selector says
//!   so. Steering needs a [`Steerable`] learner; without it ([`NoEvaluation`]) any
//!   learner runs;
//! * a [`Checkpointer`]: asked after every episode whether a checkpoint is due and given
//!   a [`Snapshot`] of the loop (learner, selection, observer) to save; before the first
//!   episode it may [`restore`](Checkpointer::restore) a saved run into the loop's parts
//!   (the loop then goes on from the episodes it had done: resume is one call, and the
//!   episode count lives in the checkpoint only). A [`Checkpointable`] learner is one
//!   whose state a checkpoint can hold, tagged by its kind;
//! * an [`EpisodeObserver`]: per step and per episode, as often as its [`ObserverMode`]
//!   says, for progress, logging and whatever the caller keeps (e.g. a walker's episode
//!   statistics);
//! * an [`EnvSchedule`]: before every episode, with the environment and the episode's
//!   index, to change the environment from that episode on (a slope that steepens, a
//!   heavier leg); keyed by the index alone, so a resumed run sees the same
//!   environments.
//!
//! Every hook is optional (`()` and [`NoEvaluation`] do nothing) and has its own error
//! type, which [`TrainError`] carries in its own variant
//! ([`Evaluation`](TrainError::Evaluation), [`Checkpoint`](TrainError::Checkpoint),
//! [`Observer`](TrainError::Observer), [`Schedule`](TrainError::Schedule)), so every
//! type of a run is inferred.
//!
//! Black-box searches implement [`AskTell`] (ask for an episode's candidate, tell it its
//! return) and run as learners through the one adapter [`AskTellLearner`];
//! [`RandomSearch`] and [`SepCmaEs`] are two.
//!
//! ## Worked example: plug in a learner
//! A learner that always proposes the same action (and so learns nothing) is enough to
//! see the seam: implement the four required methods of [`Learner`], hand it to a
//! [`Trainer`].
//!
//! ```
//! use pg_rl::training::{Learner, Trainer};
//! use pg_rl::toy::QuadraticBandit;
//! use pg_rl::{LearnError, PolicyError, StateVector, Transition};
//!
//! /// Proposes `action` for ever; sums the rewards it sees.
//! struct Fixed { action: [f64; 1], rng: rand::rngs::Xoshiro256PlusPlus, sum: f64 }
//!
//! impl Learner<1> for Fixed {
//!     fn act(&mut self) -> Result<[f64; 1], PolicyError> { Ok(self.action) }
//!     fn learn<S: StateVector + ?Sized>(
//!         &mut self,
//!         t: &Transition<'_, S, 1>,
//!     ) -> Result<(), LearnError> {
//!         self.sum += t.reward;
//!         Ok(())
//!     }
//!     fn mean_action(&self) -> [f64; 1] { self.action }
//!     fn rng_mut(&mut self) -> &mut dyn rand::Rng { &mut self.rng }
//! }
//!
//! use rand::SeedableRng;
//! let learner = Fixed {
//!     action: [1.0],
//!     rng: rand::rngs::Xoshiro256PlusPlus::seed_from_u64(0),
//!     sum: 0.0,
//! };
//! let trained = Trainer::new(learner, QuadraticBandit::new([1.5]))
//!     .episodes(3)
//!     .max_steps(Some(1))
//!     .run()?;
//! assert_eq!(trained.episodes, 3);
//! assert_eq!(trained.learner.sum, -0.75); // r = −(1 − 1.5)², three times
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod actor_critic;
mod ask_tell;
mod black_box;
mod checkpointer;
pub(crate) mod episode;
mod error;
mod evaluation;
mod observer;
mod schedule;
mod trainer;

pub use ask_tell::{AskTell, AskTellLearner, BestReturn};
pub use black_box::{RandomSearch, SepCmaEs};
pub use checkpointer::{Checkpointable, Checkpointer, Restore, Snapshot};
pub use episode::LearningStep;
pub use error::TrainError;
pub use evaluation::{Evaluated, Evaluation, EvaluationError, NoEvaluation, Scorer, Steering};
pub use observer::{EpisodeObserver, EpisodeOutcome, ObserverMode};
pub use schedule::EnvSchedule;
pub use trainer::{Trained, Trainer};

use crate::actor_critic::{Settled, Transition};
use crate::env::StateVector;
use crate::error::{ConfigError, LearnError, PolicyError};

/// A learner of an N-dimensional action, trained episode by episode (see the
/// [module docs](self)). Four methods are required (act, learn, the mean action and the
/// generator); the episode hooks and σ have defaults that do nothing.
pub trait Learner<const N: usize> {
    /// Starts an episode (the actor-critic: D ← 0; a black box: takes its next
    /// candidate). By default nothing.
    ///
    /// # Errors
    /// When the learner cannot start an episode.
    fn begin_episode(&mut self) -> Result<(), LearnError> {
        Ok(())
    }

    /// The action of the next step (the actor-critic: τ ~ π(· | τ̄); a black box: the
    /// episode's candidate).
    ///
    /// # Errors
    /// [`PolicyError`] when no admissible action can be drawn.
    fn act(&mut self) -> Result<[f64; N], PolicyError>;

    /// Learns from one transition (a black box adds its reward to the episode's return).
    ///
    /// # Errors
    /// [`LearnError`] for an invalid transition or an update that fails.
    fn learn<S: StateVector + ?Sized>(
        &mut self,
        t: &Transition<'_, S, N>,
    ) -> Result<(), LearnError>;

    /// Ends an episode (the actor-critic: the σ schedule's step; a black box: told the
    /// episode's return). By default nothing.
    ///
    /// # Errors
    /// When the learner cannot take the episode's result.
    fn end_episode(&mut self) -> Result<(), LearnError> {
        Ok(())
    }

    /// The deterministic controller the learner stands for now.
    fn mean_action(&self) -> [f64; N];

    /// The exploration scale reported per episode (the actor-critic: its current σ). By
    /// default zero (a learner that does not explore by a scale).
    fn sigma(&self) -> [f64; N] {
        [0.0; N]
    }

    /// The generator an environment's [`reset`](crate::Environment::reset) draws from
    /// (the learner's own, so that one seed fixes a whole run).
    fn rng_mut(&mut self) -> &mut dyn rand::Rng;
}

/// A learner whose policy the loop's evaluation may steer (selection, trust region and
/// exploration restarts; [`Steering`]). The actor-critic is one; the black boxes are not.
pub trait Steerable<const N: usize>: Learner<N> {
    /// Sets the mean action (clamped into its bounds).
    ///
    /// # Errors
    /// If a component is not finite; nothing changes then.
    fn set_mean(&mut self, mean: [f64; N]) -> Result<(), ConfigError>;

    /// Restarts exploration from the configured initial state.
    fn restart(&mut self);

    /// Fixes exploration at `sigma` and multiplies the learning rate by `rate` (the trust
    /// region's *settling*: exploration narrowed around the best controller).
    ///
    /// # Errors
    /// For an invalid σ or rate; nothing changes then.
    fn settle(&mut self, sigma: [f64; N], rate: f64) -> Result<(), ConfigError>;

    /// The settled exploration, if any.
    fn settled(&self) -> Option<&Settled<N>>;

    /// Undoes [`settle`](Self::settle): exploration and the learning rate as the
    /// learner's own configuration gives them, τ̄ and what was learned kept (a trust
    /// region that re-opens: [`TrustRegion::reopen`](crate::TrustRegion::reopen)). By
    /// default nothing (a learner whose settling cannot be undone stays settled).
    fn unsettle(&mut self) {}
}
