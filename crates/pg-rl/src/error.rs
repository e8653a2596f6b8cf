//! Error types. An episode that ends in failure is not an error (it is
//! [`Status::Terminated`](crate::Status::Terminated)); these are for invalid parameters,
//! impossible sampling requests, malformed states and numerical breakdown.

use crate::bounds::Bounds;

/// A configuration value is out of its valid range. `field` names it as a path into
/// [`ActorCriticConfig`](crate::ActorCriticConfig), e.g. `"alpha"`, `"policy.sigma[1]"`,
/// `"critic.discretizer.axes[0].intervals"`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// A real-valued parameter is outside its range.
    #[error("`{field}` = {value} is invalid: it must be {expected}")]
    OutOfRange {
        /// Path of the offending field.
        field: String,
        /// The rejected value.
        value: f64,
        /// The valid range, in words.
        expected: &'static str,
    },
    /// A lower bound exceeds (or, where a non-empty interval is needed, equals) its upper bound.
    #[error("`{field}`: lower bound {lower} must be {expected} upper bound {upper}")]
    Unordered {
        /// Path of the offending field.
        field: String,
        /// The lower end.
        lower: f64,
        /// The upper end.
        upper: f64,
        /// `"below"` or `"at most"`.
        expected: &'static str,
    },
    /// An integer parameter (a count) is outside its range.
    #[error("`{field}` = {value} is invalid: it must be {expected}")]
    BadCount {
        /// Path of the offending field.
        field: String,
        /// The rejected value.
        value: u64,
        /// The valid range, in words.
        expected: &'static str,
    },
}

impl ConfigError {
    /// The path of the offending field.
    #[must_use]
    pub fn field(&self) -> &str {
        match self {
            Self::OutOfRange { field, .. }
            | Self::Unordered { field, .. }
            | Self::BadCount { field, .. } => field,
        }
    }

    /// The same error with `prefix.` put in front of the field path.
    #[must_use]
    pub(crate) fn within(mut self, prefix: &str) -> Self {
        let f = match &mut self {
            Self::OutOfRange { field, .. }
            | Self::Unordered { field, .. }
            | Self::BadCount { field, .. } => field,
        };
        *f = format!("{prefix}.{f}");
        self
    }
}

/// Sampling from the policy failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// `tries` whole-vector draws all had a component outside its bounds. `component` is the
    /// one least likely to fall inside (smallest acceptance probability), with its mean,
    /// standard deviation and bounds.
    #[error(
        "no admissible action after {tries} draws: component {component} has mean {mean}, \
         sigma {sigma} and bounds [{}, {}] (acceptance probability ≈ exp({ln_acceptance}))",
        bound.lower, bound.upper
    )]
    RedrawLimit {
        /// Number of whole-vector draws made.
        tries: u32,
        /// The component least likely to be inside its bounds.
        component: usize,
        /// Its mean τ̄ᵢ.
        mean: f64,
        /// Its standard deviation σᵢ.
        sigma: f64,
        /// Its action bounds.
        bound: Bounds,
        /// ln of its per-draw acceptance probability.
        ln_acceptance: f64,
    },
}

/// A state could not be mapped to a critic cell.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StateError {
    /// The discretizer reads a component the state does not have.
    #[error("the state has no component {component}")]
    MissingComponent {
        /// The requested component index.
        component: usize,
    },
    /// The component is NaN (±∞ are fine: they go to the underflow/overflow cells).
    #[error("state component {component} is NaN")]
    NotANumber {
        /// The component index.
        component: usize,
    },
}

/// A learner could not learn or take an episode ([`Learner`](crate::training::Learner)'s
/// error; the actor-critic's update errors leave it unchanged).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LearnError {
    /// The state or next state could not be discretized.
    #[error("{which} state: {source}")]
    State {
        /// `"current"` or `"next"`.
        which: &'static str,
        /// Why.
        source: StateError,
    },
    /// The reward is NaN or infinite.
    #[error("reward {0} is not finite")]
    NonFiniteReward(f64),
    /// An action component is NaN or infinite.
    #[error("action component {component} = {value} is not finite")]
    NonFiniteAction {
        /// The component index.
        component: usize,
        /// Its value.
        value: f64,
    },
    /// A learner's own failure, in its words: the open variant through which a learner
    /// other than the actor-critic reports why it cannot go on (the loop stops with it
    /// as an episode error).
    #[error("learner: {0}")]
    Other(String),
    /// The update overflowed: `quantity` (`"td_error"`, `"value"`, `"trace"`, `"mean"`) became
    /// non-finite.
    #[error("the update made `{quantity}` non-finite ({value})")]
    NonFiniteUpdate {
        /// Which quantity.
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
}

/// Running an episode failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EpisodeError<E> {
    /// The environment reported an error (numerical breakdown, invalid action, …).
    #[error("environment error at step {step}: {source}")]
    Env {
        /// The 0-based step at which it happened (0 for `reset`).
        step: usize,
        /// The environment's error.
        source: E,
    },
    /// The policy could not produce an action.
    #[error("policy error at step {step}: {source}")]
    Policy {
        /// The 0-based step.
        step: usize,
        /// Why.
        source: PolicyError,
    },
    /// The learning update failed.
    #[error("learning error at step {step}: {source}")]
    Learn {
        /// The 0-based step.
        step: usize,
        /// Why.
        source: LearnError,
    },
}

/// Saving or loading a learner failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PersistError {
    /// JSON (de)serialization failed, including validation of the loaded state (whose
    /// message names the offending field).
    #[error("learner JSON: {0}")]
    Json(#[from] serde_json::Error),
}
