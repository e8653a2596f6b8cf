//! Why a training run stopped ([`TrainError`]), apart from the loop so that the hooks
//! that raise it and the loop that returns it both depend down on it.

use crate::error::{ConfigError, EpisodeError};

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
