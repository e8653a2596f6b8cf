//! # pg-rl: the Kimura–Kobayashi stochastic policy-gradient actor-critic
//!
//! The learner of Shibata, Hitomoi, Nakamura & Ishii (2007), "Reinforcement Learning of
//! Stable Trajectory for Quasi-Passive Dynamic Walking of an Unstable Biped Robot", §3,
//! written for any episodic, step-wise problem with a continuous action `[f64; N]`
//! (the walker uses N = 4: hip amplitude and duration, knee flexion and extension torques).
//!
//! ## The algorithm
//! At step n the policy draws an action from a Gaussian around the learned mean τ̄ with a
//! fixed diagonal covariance Σ = diag(σ²) (eq. 6–7), redrawing the whole vector while any
//! component is outside its bounds (the paper: τ ≥ 0):
//!
//! τₙ ~ π(τ | τ̄) ∝ exp(−½ (τ − τ̄)ᵀ Σ⁻¹ (τ − τ̄)).
//!
//! The environment returns the reward rₙ and the next state sₙ₊₁; a tabular critic V over
//! a discretization of the state and the policy learn at once, after every step:
//!
//! | eq. | update |
//! |---|---|
//! | (1) | δ = rₙ + γ V(sₙ₊₁) − V(sₙ)  (V(sₙ₊₁) = 0 if the step terminated) |
//! | (2) | V(sₙ) ← V(sₙ) + α δ |
//! | (3) | eₙ = ∂/∂τ̄ ln π(τₙ | τ̄) = Σ⁻¹(τₙ − τ̄) (the paper's score) |
//! | (4) | D ← eₙ + β D  (D = 0 at the start of every episode) |
//! | (5) | τ̄ ← τ̄ + α_p δ D, then clamped into its bounds (τ̄ ≥ 0) |
//!
//! with the paper's α = 0.5, α_p = 0.01, β = γ = 0.95, σ = (0.3, 0.05, 0.3, 0.3), τ̄₀ = 0
//! ([`ActorCriticConfig::default`]). Named options beside this faithful default:
//! the exact score of the redrawn (truncated) Gaussian ([`Score::Truncated`]), the natural
//! gradient (update × Σ, [`ActorCriticConfig::natural_gradient`]), per-component learning-rate
//! multipliers ([`ActorCriticConfig::lr_scale`]) and a σ schedule ([`SigmaSchedule`]).
//!
//! ## Pieces
//! Every item has one path: the actor-critic's pieces at the root, the training loop
//! under [`training`], the normal-distribution helpers under [`normal`], the test
//! problems under [`toy`].
//!
//! * environments: the [`Environment`] trait (reset → state; step → state, reward,
//!   [`Status`] `Continue | Terminated | Truncated`) and [`StateVector`] for reading state
//!   components;
//! * the policy: [`GaussianPolicy`], [`Bounds`], [`Score`] (with the truncated score's
//!   derivation);
//! * the critic: [`Axis`], [`Discretizer`] (product grids with under/overflow cells; the
//!   model card's 10-cell θ grid is [`Discretizer::shibata_theta`]), [`TabularCritic`];
//! * configuration: [`ActorCriticConfig`] → [`ActorCriticConfig::check`] →
//!   [`ValidConfig`];
//! * the learner: [`ActorCritic`] with [`act`](ActorCritic::act) /
//!   [`learn`](ActorCritic::learn) for driving the loop yourself, and JSON persistence;
//!   its own episodes: [`ActorCritic::run_episode`], [`EpisodeRecord`];
//! * selection: [`Selector`], periodic deterministic evaluation that keeps the best
//!   controller, and exploration restarts ([`ActorCritic::restart`]) on stagnation;
//!   [`TrustRegion`], which steers the policy towards the best controller;
//! * [`training`]: one training loop for every learner. The
//!   [`Learner`](training::Learner) trait (act, learn from a transition, the mean action
//!   and the generator required; episode hooks and σ defaulted),
//!   [`Steerable`](training::Steerable) (set the mean, restart, settle) for learners the
//!   evaluation may steer and [`Checkpointable`](training::Checkpointable) for learners a
//!   checkpoint can hold; the [`Trainer`](training::Trainer) with its optional hooks: the
//!   evaluation ([`Steering`](training::Steering) around a caller's
//!   [`Scorer`](training::Scorer): selection, trust region, restarts), a
//!   [`Checkpointer`](training::Checkpointer) (given a [`Snapshot`](training::Snapshot)
//!   to save; it restores a saved run before the first episode, so resume is one call)
//!   and an [`EpisodeObserver`](training::EpisodeObserver) (per step and per episode, as
//!   often as its [`ObserverMode`](training::ObserverMode) says); each hook's own error
//!   comes back in its own variant of [`TrainError`](training::TrainError). The
//!   actor-critic is a learner; the black-box searches
//!   [`RandomSearch`](training::RandomSearch) and [`SepCmaEs`](training::SepCmaEs) are
//!   [`AskTell`](training::AskTell) searches, learners through the one adapter
//!   [`AskTellLearner`](training::AskTellLearner);
//! * [`normal`]: tail-accurate erf/erfc/erfcx and normal-distribution helpers;
//! * [`toy`]: problems with known answers.
//!
//! ## Reproducibility
//! All randomness (sampling, and the environment's reset) comes from one
//! `rand::rngs::Xoshiro256PlusPlus` seeded with `seed_from_u64`. The learner's whole state
//! serializes to JSON ([`ActorCritic::to_json`]; the learner is also a serde value, so a
//! containing document holds it as an object); a learner loaded with
//! [`ActorCritic::from_json`] (or deserialized) continues bit for bit as the saved one
//! would have.
//!
//! ## Example
//! Learn the peak of a 1-D quadratic bandit, r(τ) = −(τ − 1.5)²:
//!
//! ```
//! use pg_rl::toy::QuadraticBandit;
//! use pg_rl::{ActorCritic, ActorCriticConfig};
//!
//! let mut env = QuadraticBandit::new([1.5]);
//! let config = ActorCriticConfig::new([0.3], QuadraticBandit::<1>::discretizer()?);
//! let mut learner = ActorCritic::new(config.check()?, 7);
//! for _ in 0..2000 {
//!     learner.run_episode(&mut env, Some(1))?;
//! }
//! let [tau] = learner.mean_action();
//! assert!((tau - 1.5).abs() < 0.2, "τ̄ = {tau}");
//!
//! // Save, load, and both continue identically.
//! let mut copy = ActorCritic::<1>::from_json(&learner.to_json()?)?;
//! assert_eq!(copy, learner);
//! let a = learner.run_episode(&mut env, Some(1))?;
//! let b = copy.run_episode(&mut env, Some(1))?;
//! assert_eq!(a.mean[0].to_bits(), b.mean[0].to_bits());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]
#![doc(test(attr(deny(warnings))))]

mod actor_critic;
mod bounds;
mod config;
mod critic;
mod env;
mod episode;
mod error;
pub mod normal;
mod policy;
mod selection;
mod serde_util;
pub mod toy;
pub mod training;

pub use actor_critic::{ActorCritic, FORMAT_VERSION, Settled, Transition, Update};
pub use bounds::Bounds;
pub use config::{
    ActorCriticConfig, CriticConfig, PAPER_SIGMA, PAPER_THETA_S, SigmaSchedule, ValidConfig,
};
pub use critic::{Axis, Discretizer, MAX_CELLS, TabularCritic};
pub use env::{Environment, StateVector, Status, Step};
pub use episode::{EpisodeEnd, EpisodeOptions, EpisodeRecord};
pub use error::{ConfigError, EpisodeError, LearnError, PersistError, PolicyError, StateError};
pub use policy::{GaussianPolicy, PolicyConfig, Score};
pub use selection::{Candidate, RestartPoint, SelectionConfig, Selector, TrustRegion};
