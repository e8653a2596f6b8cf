//! The loop's environment schedule: an [`EnvSchedule`] is called with the environment and
//! the episode's index before every episode, and may change the environment (its
//! parameters, its physics) from that episode on.
//!
//! It is keyed by the episode index only, so a resumed run, which calls it with the same
//! indices, sees the same environments as the uninterrupted run: resume stays bit for bit
//! without the schedule holding any state of its own in a checkpoint.

use std::convert::Infallible;

/// Changes the environment `E` by episode: called with the environment and the episode's
/// index before every episode of a [`Trainer`](super::Trainer) run. It is keyed by the
/// index only, so a resumed run, which calls it with the same indices, sees the same
/// environments as the uninterrupted run. `()` changes nothing.
pub trait EnvSchedule<E> {
    /// The schedule's own error ([`TrainError::Schedule`](super::TrainError::Schedule)).
    type Error;

    /// Before the episode of index `episode` (0-based: the number of episodes completed
    /// before it, counting those of a restored checkpoint), sets `env` up for it.
    ///
    /// # Errors
    /// The schedule's own; the run stops with it before the episode starts.
    fn before_episode(&mut self, env: &mut E, episode: u64) -> Result<(), Self::Error>;
}

/// No schedule: the environment stays as it was built.
impl<E> EnvSchedule<E> for () {
    type Error = Infallible;
    fn before_episode(&mut self, _: &mut E, _: u64) -> Result<(), Infallible> {
        Ok(())
    }
}

/// An optional schedule: `None` changes nothing.
impl<E, S: EnvSchedule<E>> EnvSchedule<E> for Option<S> {
    type Error = S::Error;
    fn before_episode(&mut self, env: &mut E, episode: u64) -> Result<(), S::Error> {
        match self {
            Some(s) => s.before_episode(env, episode),
            None => Ok(()),
        }
    }
}

/// A closure `FnMut(&mut env, episode) -> Result<(), H>` is a schedule.
impl<E, H, F> EnvSchedule<E> for F
where
    F: FnMut(&mut E, u64) -> Result<(), H>,
{
    type Error = H;
    fn before_episode(&mut self, env: &mut E, episode: u64) -> Result<(), H> {
        self(env, episode)
    }
}
