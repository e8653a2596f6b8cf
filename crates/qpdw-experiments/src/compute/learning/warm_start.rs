//! Warm starts: a new run whose learner starts from another run's checkpoint
//! ([`InitFrom`]), under the new run's parameters, preset and seed.
//!
//! What is carried is the learner's own ([`Checkpointable::warm_start`]; for the
//! actor-critic: τ̄, the critic's V table, the episode-length average and σ within the
//! new σ schedule's range). What is not: the source's history, its selection state, its
//! episode count and its steering (a settled learner starts unsettled), and its
//! generator, which is seeded from the new run's seed (a new seed draws its own
//! numbers). The source is recorded ([`InitFrom`]) in the run's [`TrainConfig`](super::TrainConfig)
//! (so in its checkpoints' identity and in `train --json`): its path, its checksum and
//! the episodes it had. Every seed of the run reads the source again and holds it to the
//! recorded checksum, so a resumed run needs the same file.

use std::path::Path;

use pg_rl::training::Checkpointable;

use super::checkpoint::{Checkpoint, CheckpointError};
use super::run::InitFrom;
use crate::ExperimentError;

impl InitFrom {
    /// Reads the checkpoint at `path` as a warm start of the learner `L` (all of a
    /// checkpoint's checks, held to its own run: [`Checkpoint::load_any`]; then its kind)
    /// and records it.
    pub fn read<L: Checkpointable<4>>(path: &Path) -> Result<InitFrom, CheckpointError> {
        let cp = Checkpoint::<L>::load_any(path)?;
        Ok(InitFrom {
            checkpoint: path.to_path_buf(),
            checksum: cp.checksum,
            episodes: cp.history_len,
        })
    }

    /// The new learner of `config` and `seed`, warm-started from the recorded checkpoint
    /// (read again and held to the recorded checksum).
    pub(super) fn learner<L: Checkpointable<4>>(
        &self,
        config: &L::Config,
        seed: u64,
    ) -> Result<L, ExperimentError> {
        let path = &self.checkpoint;
        let cp = Checkpoint::<L>::load_any(path)?;
        if cp.checksum != self.checksum {
            return Err(CheckpointError::SourceChanged {
                path: path.clone(),
                found: cp.checksum,
                recorded: self.checksum.clone(),
            }
            .into());
        }
        L::warm_start(config, seed, &cp.learner.state)
            .map_err(|e| ExperimentError::Learner(e.into()))?
            .ok_or_else(|| {
                CheckpointError::NoWarmStart {
                    path: path.clone(),
                    kind: L::KIND,
                }
                .into()
            })
    }
}
