//! The walker's hooks of pg-rl's training loop: the observer that keeps a seed's
//! history ([`SeedRecorder`]) and the checkpointer that writes and restores a
//! [`Checkpoint`] file ([`CheckpointFile`]), for any learner.

use std::path::PathBuf;

use pg_rl::training::{
    Checkpointable, Checkpointer, EpisodeObserver, EpisodeOutcome, Restore, Snapshot,
};
use qpdw_control::WalkerEnv;

use super::checkpoint::{self, Checkpoint, RunIdentity};
use super::run::{EpisodeStat, SeedRun};
use crate::ExperimentError;
use crate::compute::evaluation::ControllerScore;

/// What the caller sees of a seed's run between episodes: `on_episode` after each one
/// (progress bars), then `stop`, which ends the run with
/// [`ExperimentError::Interrupted`] when it returns true (the episode is recorded, its
/// checkpoint not written: the last one written stays the run's).
#[derive(Clone, Copy)]
pub(super) struct Hooks<'a> {
    pub(super) on_episode: &'a (dyn Fn() + Sync),
    pub(super) stop: &'a (dyn Fn() -> bool + Sync),
}

impl<'a> Hooks<'a> {
    /// The hooks of a run that is never interrupted (progress callback only).
    pub(super) fn uninterrupted(on_episode: &'a (dyn Fn() + Sync)) -> Hooks<'a> {
        Hooks {
            on_episode,
            stop: &|| false,
        }
    }
}

/// The training loop's observer: a seed's history ([`SeedRun`]) from the walker's
/// episodes (steps, distance, stumbles, simulated steps, numerical failures) and the
/// evaluations, then the caller's progress callback.
pub(super) struct SeedRecorder<'a> {
    pub(super) run: SeedRun,
    /// Numerical failures before this process's episodes (a resumed run counts on from
    /// its checkpoint's).
    failures_before: usize,
    hooks: Hooks<'a>,
}

impl<'a> SeedRecorder<'a> {
    /// The recorder of a fresh `run`.
    pub(super) fn new(run: SeedRun, hooks: Hooks<'a>) -> Self {
        SeedRecorder {
            run,
            failures_before: 0,
            hooks,
        }
    }

    /// Goes on from a checkpoint's history.
    pub(super) fn resume(&mut self, run: SeedRun) {
        self.failures_before = run.numerical_failures;
        self.run = run;
    }
}

impl<L> EpisodeObserver<L, WalkerEnv, ControllerScore, 4> for SeedRecorder<'_> {
    type Error = ExperimentError;

    fn on_episode(
        &mut self,
        outcome: &EpisodeOutcome<4, ControllerScore>,
        _: &L,
        env: &WalkerEnv,
    ) -> Result<(), ExperimentError> {
        let summary = env
            .episode()
            .map(|e| e.summary())
            .ok_or(ExperimentError::Learner(crate::LearnerError::NoEpisode))?;
        let record = &outcome.record;
        let stat = EpisodeStat {
            episode: self.run.episodes.len(),
            steps: summary.steps_walked,
            total_reward: record.total_reward,
            distance: summary.distance,
            stumbles: summary.stumbles,
            failed: matches!(record.end, pg_rl::EpisodeEnd::Terminated),
            // The mean after the whole end-of-episode update (steering included).
            mean: record.mean,
            sigma: record.sigma,
        };
        let run = &mut self.run;
        run.simulated_steps.learning += stat.steps as u64 + u64::from(stat.failed);
        run.episodes.push(stat);
        run.numerical_failures = self.failures_before + env.numerical_failures();
        // An evaluation, then the scorer's own search from a new best (if it searched):
        // both are evaluations, and every step they simulated is counted.
        for score in outcome.evaluation.iter().chain(&outcome.refined) {
            run.simulated_steps.evaluation += score.simulated_steps;
            run.evaluations.push(*score);
        }
        // Re-measurements of the best (a re-opening trust region) cost steps too.
        for score in &outcome.extra_evaluations {
            run.simulated_steps.evaluation += score.simulated_steps;
        }
        if outcome.restarted {
            run.restarts += 1;
        }
        (self.hooks.on_episode)();
        if (self.hooks.stop)() {
            return Err(ExperimentError::Interrupted {
                episodes: run.episodes.len(),
            });
        }
        Ok(())
    }
}

/// The training loop's checkpointer: a [`Checkpoint`] file every `every` episodes and
/// after the last one; before the first episode, the run saved there (if any) restored
/// after its checks ([`Checkpoint::load`]).
pub(super) struct CheckpointFile<C> {
    pub(super) path: PathBuf,
    pub(super) identity: RunIdentity<C>,
    pub(super) every: usize,
}

impl<'a, L: Checkpointable<4>> Checkpointer<L, SeedRecorder<'a>, 4> for CheckpointFile<L::Config> {
    type Error = ExperimentError;

    fn due(&self, episodes: u64, total: u64) -> bool {
        self.every > 0 && (episodes.is_multiple_of(self.every as u64) || episodes == total)
    }

    fn save(&mut self, s: &Snapshot<'_, L, SeedRecorder<'a>, 4>) -> Result<(), ExperimentError> {
        Checkpoint::new(
            self.identity.clone(),
            s.learner.clone(),
            s.observer.run.clone(),
            s.selector.cloned(),
        )?
        .save(&self.path)?;
        Ok(())
    }

    fn restore(
        &mut self,
        into: Restore<'_, L, SeedRecorder<'a>, 4>,
    ) -> Result<Option<u64>, ExperimentError> {
        if !checkpoint::present(&self.path) {
            return Ok(None);
        }
        let cp = Checkpoint::<L>::load(&self.path, &self.identity)?;
        *into.learner = cp.learner.state;
        // The checkpoint's selection state is there exactly when the run's spec selects
        // (checked by `load`).
        if let (Some(slot), Some(selector)) = (into.selector, cp.selector) {
            *slot = selector;
        }
        into.observer.resume(cp.run);
        Ok(Some(cp.history_len as u64))
    }
}
