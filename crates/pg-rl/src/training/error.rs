//! Why a training run stopped ([`TrainError`]), apart from the loop so that the hooks
//! that raise it and the loop that returns it both depend down on it.

use std::convert::Infallible;

use crate::error::{ConfigError, EpisodeError};

/// Why a training run stopped: the environment's error type `X` and each hook's own
/// (the evaluation's `V`, the checkpointer's `C`, the observer's `O`, the environment
/// schedule's `S`; `Infallible` for a hook that cannot fail), so every type is inferred
/// from the parts the loop was built with.
#[derive(Debug, thiserror::Error)]
pub enum TrainError<X, V = Infallible, C = Infallible, O = Infallible, S = Infallible> {
    /// An episode failed (environment, policy or update).
    #[error(transparent)]
    Episode(EpisodeError<X>),
    /// The evaluation's steering (trust region, restart) was refused.
    #[error("steering: {0}")]
    Steering(ConfigError),
    /// The evaluation's scorer failed with its own error.
    #[error("{0}")]
    Evaluation(V),
    /// The checkpointer failed (saving, or restoring before the first episode).
    #[error("{0}")]
    Checkpoint(C),
    /// The observer failed with its own error.
    #[error("{0}")]
    Observer(O),
    /// The environment schedule failed with its own error (before an episode).
    #[error("{0}")]
    Schedule(S),
}

impl<X, H, S> TrainError<X, H, H, H, S> {
    /// The hook's error when the three hooks share one error type (a caller whose
    /// hooks all report, say, its application error), else the error itself (a
    /// schedule's error included).
    ///
    /// # Errors
    /// `Err(self)` for an episode or steering failure.
    pub fn into_hook(self) -> Result<H, Self> {
        match self {
            TrainError::Evaluation(e) | TrainError::Checkpoint(e) | TrainError::Observer(e) => {
                Ok(e)
            }
            other => Err(other),
        }
    }
}
