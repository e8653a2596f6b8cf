//! The loop's checkpoints: a [`Checkpointer`] is asked after every episode whether a
//! checkpoint is due and given a [`Snapshot`] to save; before the first episode it may
//! [`restore`](Checkpointer::restore) a saved state into the loop's parts, which is how
//! a run resumes (argmin's executor loads its checkpoint the same way).

use std::convert::Infallible;
use std::fmt::Debug;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::ConfigError;
use crate::selection::{Selector, TrustRegion};

use super::Learner;

/// A learner whose whole state a checkpoint can hold and a resumed run continue bit for
/// bit: a serde value, built from a serde configuration, tagged by [`KIND`](Self::KIND)
/// in the checkpoint so that a state is never read as another learner's. A learner that
/// implements this and [`Steerable`](super::Steerable) gets evaluation, steering,
/// checkpoints and resume from the loop's callers without their code changing.
pub trait Checkpointable<const N: usize>:
    Learner<N> + Clone + Serialize + DeserializeOwned
{
    /// The learner's kind, as checkpoints tag its state (e.g. `"actor-critic"`).
    const KIND: &'static str;

    /// What a fresh learner is built from (part of a run's identity).
    type Config: Clone + Debug + PartialEq + Serialize + DeserializeOwned;

    /// A fresh learner of `config`, its generator seeded with `seed`.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field of an invalid configuration.
    fn from_config(config: &Self::Config, seed: u64) -> Result<Self, ConfigError>;

    /// The configuration the learner was built from (a resumed run holds the loaded
    /// state's against its own).
    fn config(&self) -> Self::Config;

    /// Episodes the learner has completed (a resumed run holds it against the history).
    fn episodes(&self) -> u64;

    /// Whether a loaded state is one a run of this configuration, steered by
    /// `trust_region`, can reach (a checkpoint's checksums do not protect against a
    /// deliberate edit). By default every deserialized state is.
    ///
    /// # Errors
    /// What is wrong, naming the field.
    fn check_resumed(&self, trust_region: Option<&TrustRegion<N>>) -> Result<(), String> {
        let _ = trust_region;
        Ok(())
    }

    /// A warm start: a fresh learner of `config`, its generator seeded with `seed`, that
    /// carries what `from` (another run's learner, e.g. a finished run's) has learned, and
    /// nothing of that run's course (its episode count, its steering). `Ok(None)`: this
    /// learner carries nothing across runs (the default).
    ///
    /// # Errors
    /// [`ConfigError`] naming the field of an invalid configuration, or of a learned part
    /// of `from` that `config` cannot hold.
    fn warm_start(
        config: &Self::Config,
        seed: u64,
        from: &Self,
    ) -> Result<Option<Self>, ConfigError> {
        let _ = (config, seed, from);
        Ok(None)
    }
}

/// What a [`Checkpointer`] saves: everything a resumed loop is built from.
#[derive(Debug)]
pub struct Snapshot<'a, L, O, const N: usize> {
    /// Episodes completed.
    pub episodes: u64,
    /// Episodes the run is to complete.
    pub total: u64,
    /// The learner (its state, e.g. through `Serialize`).
    pub learner: &'a L,
    /// The evaluation's selection state (`None` without evaluation).
    pub selector: Option<&'a Selector<N>>,
    /// The observer (what it recorded so far, e.g. the history).
    pub observer: &'a O,
}

/// The loop's parts a [`Checkpointer::restore`] writes a saved state into.
#[derive(Debug)]
pub struct Restore<'a, L, O, const N: usize> {
    /// The learner, as built for a fresh run.
    pub learner: &'a mut L,
    /// The evaluation's selection state (`None` without evaluation).
    pub selector: Option<&'a mut Selector<N>>,
    /// The observer, as built for a fresh run.
    pub observer: &'a mut O,
}

/// Saves the loop's state when due and restores it when a run resumes; implemented for
/// `()` (never) and `Option` (`None`: never).
pub trait Checkpointer<L, O, const N: usize> {
    /// The checkpointer's own error
    /// ([`TrainError::Checkpoint`](super::TrainError::Checkpoint)).
    type Error;

    /// Whether a checkpoint is due after `episodes` of `total` episodes.
    fn due(&self, episodes: u64, total: u64) -> bool;

    /// Saves the snapshot.
    ///
    /// # Errors
    /// The checkpointer's own; the run stops with it.
    fn save(&mut self, snapshot: &Snapshot<'_, L, O, N>) -> Result<(), Self::Error>;

    /// Called once, before the first episode: writes a saved state (if there is one)
    /// into the loop's parts and returns the episodes it had completed, from which the
    /// loop goes on. By default there is none: the run starts afresh.
    ///
    /// # Errors
    /// The checkpointer's own (a damaged checkpoint, one of another run); the run stops
    /// with it before any episode.
    fn restore(&mut self, into: Restore<'_, L, O, N>) -> Result<Option<u64>, Self::Error> {
        let _ = into;
        Ok(None)
    }
}

impl<L, O, const N: usize> Checkpointer<L, O, N> for () {
    type Error = Infallible;
    fn due(&self, _: u64, _: u64) -> bool {
        false
    }
    fn save(&mut self, _: &Snapshot<'_, L, O, N>) -> Result<(), Infallible> {
        Ok(())
    }
}

/// An optional checkpointer: `None` is never due and restores nothing.
impl<L, O, C: Checkpointer<L, O, N>, const N: usize> Checkpointer<L, O, N> for Option<C> {
    type Error = C::Error;
    fn due(&self, episodes: u64, total: u64) -> bool {
        self.as_ref().is_some_and(|c| c.due(episodes, total))
    }
    fn save(&mut self, snapshot: &Snapshot<'_, L, O, N>) -> Result<(), C::Error> {
        match self {
            Some(c) => c.save(snapshot),
            None => Ok(()),
        }
    }
    fn restore(&mut self, into: Restore<'_, L, O, N>) -> Result<Option<u64>, C::Error> {
        match self {
            Some(c) => c.restore(into),
            None => Ok(None),
        }
    }
}
