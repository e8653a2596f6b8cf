//! Learning (paper §4.2, card §8): the actor-critic learns τ̄ online from τ̄ = 0, episodes
//! from (θˢ, ωˢ) to 20 steps or a failure, over many seeds in parallel; checkpoints with
//! atomic writes and bit-identical resume.
//!
//! A seed runs through pg-rl's training loop ([`pg_rl::training::Trainer`]); this module
//! supplies the walker's parts: the environment, the score of a τ̄
//! ([`score_controller_with`]) for the loop's evaluation, the observer that keeps the
//! [`SeedRun`] history, and the checkpointer that writes a [`Checkpoint`] (resume is the
//! loop built again from a loaded checkpoint).
//!
//! Presets ([`Preset`], [`presets`]) name the learner variants compared in
//! docs/results.md: the paper-faithful learner and the options that make it learn on the
//! card's walker. [`crate::evaluation`] scores a deterministic τ̄ (the evaluations that
//! select and steer).

pub mod checkpoint;
pub mod presets;
pub mod run;
pub mod spec_limits;
pub use presets::{LearnerSpec, PRESETS, Preset, PresetEntry, STABLE_SETTLE_SCORE};
pub use run::{EpisodeStat, SeedRun, SimulatedSteps, TrainConfig};
pub use spec_limits::SpecError;

use std::path::{Path, PathBuf};

use biped_dynamics::{Model, ModelParams, Variant};
use pg_rl::training::{Checkpointer, EpisodeObserver, EpisodeOutcome, Snapshot, Steering, Trainer};
use pg_rl::{ActorCritic, Selector};
use qpdw_control::{ControlVector, WalkerEnv, WalkerEnvConfig};
use rayon::prelude::*;

use crate::ExperimentError;
use crate::evaluation::{ControllerScore, EvaluationConfig, score_controller_with};

pub use checkpoint::Checkpoint;

/// Where a seed's checkpoint lives (see [`checkpoint`]).
pub fn checkpoint_path(dir: &Path, preset: Preset, seed: u64) -> PathBuf {
    checkpoint::path(dir, preset, seed)
}

fn learner_err(e: impl Into<crate::LearnerError>) -> ExperimentError {
    ExperimentError::Learner(e.into())
}

/// Trains one seed (resuming from `checkpoint_dir` if a checkpoint for it exists).
/// `on_episode` is called after each episode (progress bars).
pub fn train_seed(
    model: &Model,
    config: &TrainConfig,
    seed: u64,
    checkpoint_dir: Option<&Path>,
    on_episode: &(dyn Fn() + Sync),
) -> Result<SeedRun, ExperimentError> {
    crate::limits::train(1, config.episodes, config.checkpoint_every, 1)?;
    train_checked_seed(model, config, seed, checkpoint_dir, on_episode)
}

/// [`train_seed`] once the run's limits are checked (by it, or by [`train_many`] for
/// all its seeds at once, so that they are checked once per run).
fn train_checked_seed(
    model: &Model,
    config: &TrainConfig,
    seed: u64,
    checkpoint_dir: Option<&Path>,
    on_episode: &(dyn Fn() + Sync),
) -> Result<SeedRun, ExperimentError> {
    let path = checkpoint_dir.map(|d| checkpoint_path(d, config.preset, seed));
    let spec = config.preset.spec();
    let identity = checkpoint::RunIdentity::new(model, config, seed);
    let resumed = match path.as_deref().filter(|p| checkpoint::present(p)) {
        Some(p) => {
            let cp = Checkpoint::load(p, &identity)?;
            Some((cp.learner, cp.run, cp.selector))
        }
        None => None,
    };
    let checkpointer = path.map(|path| CheckpointFile {
        path,
        identity,
        every: config.checkpoint_every,
    });
    train(
        model,
        &spec,
        config,
        seed,
        resumed,
        checkpointer,
        Hooks {
            on_episode,
            stop: &never,
        },
    )
}

/// The stop request of a run that is never interrupted.
fn never() -> bool {
    false
}

/// What the caller sees of a seed's run between episodes: `on_episode` after each one
/// (progress bars), then `stop`, which ends the run with
/// [`ExperimentError::Interrupted`] when it returns true (the episode is recorded, its
/// checkpoint not written: the last one written stays the run's).
#[derive(Clone, Copy)]
struct Hooks<'a> {
    on_episode: &'a (dyn Fn() + Sync),
    stop: &'a (dyn Fn() -> bool + Sync),
}

/// Trains one seed with an explicit [`LearnerSpec`] (no checkpoints); `config.preset`
/// only labels the run. The tuning entry point: [`train_seed`] is this with the preset's
/// spec.
pub fn train_spec(
    model: &Model,
    spec: &LearnerSpec,
    config: &TrainConfig,
    seed: u64,
) -> Result<SeedRun, ExperimentError> {
    crate::limits::train(1, config.episodes, 0, 1)?;
    let hooks = Hooks {
        on_episode: &|| {},
        stop: &never,
    };
    train(model, spec, config, seed, None, None, hooks)
}

/// A learner, its history and its selection state, as a checkpoint restores them.
type Resumed = (ActorCritic<4>, SeedRun, Option<Selector<4>>);

/// One seed through pg-rl's training loop: the actor-critic on the walker, steered by the
/// walker's evaluation ([`score_controller_with`]) if the spec selects, the history kept
/// by a [`SeedRecorder`], checkpoints written by a [`CheckpointFile`]; then the returned
/// controller ([`finish`]).
fn train(
    model: &Model,
    spec: &LearnerSpec,
    config: &TrainConfig,
    seed: u64,
    resumed: Option<Resumed>,
    checkpointer: Option<CheckpointFile>,
    hooks: Hooks<'_>,
) -> Result<SeedRun, ExperimentError> {
    let env_config = WalkerEnvConfig {
        regularity: spec.regularity,
        ..config.env
    };
    spec.validate()?;
    let env = WalkerEnv::new(model.clone(), env_config)?;
    let (learner, run, selector) = match resumed {
        Some(r) => r,
        None => (
            ActorCritic::from_config(spec.learner.clone(), seed).map_err(learner_err)?,
            SeedRun::fresh(seed, config.preset, config.episodes),
            spec.selection
                .map(Selector::new)
                .transpose()
                .map_err(learner_err)?,
        ),
    };
    let evaluation = spec.evaluation;
    let scorer = |mean, best, done: u64| -> Result<_, ExperimentError> {
        let tau = ControlVector::from_array(mean)?;
        let mut score = score_controller_with(model, &config.env, &evaluation, tau, best)?;
        score.episode = done as usize;
        Ok((score.score, score))
    };
    let steering = selector.map(|sel| Steering::new(sel, spec.trust_region, scorer));
    let recorder = SeedRecorder {
        // A resumed run counts its numerical failures on from the checkpoint's.
        failures_before: run.numerical_failures,
        run,
        hooks,
    };
    let trained = Trainer::new(learner, env)
        .episodes(config.episodes as u64)
        .completed(recorder.run.episodes.len() as u64)
        .max_steps(Some(env_config.max_steps))
        .evaluation(steering)
        .checkpointer(checkpointer)
        .observer(recorder)
        .run()?;
    let selector = trained.evaluation.map(Steering::into_selector);
    finish(
        model,
        &config.env,
        &evaluation,
        trained.observer.run,
        selector.as_ref(),
        &trained.learner,
    )
}

impl SeedRun {
    /// The empty history of a fresh run.
    fn fresh(seed: u64, preset: Preset, episodes: usize) -> SeedRun {
        SeedRun {
            seed,
            preset,
            episodes: Vec::with_capacity(episodes),
            numerical_failures: 0,
            returned: [0.0; 4],
            returned_episode: None,
            evaluations: Vec::new(),
            restarts: 0,
            unpolished: None,
            simulated_steps: SimulatedSteps::default(),
        }
    }
}

/// The training loop's observer: a seed's history ([`SeedRun`]) from the walker's
/// episodes (steps, distance, stumbles, simulated steps, numerical failures) and the
/// evaluations, then the caller's progress callback.
struct SeedRecorder<'a> {
    run: SeedRun,
    failures_before: usize,
    hooks: Hooks<'a>,
}

impl EpisodeObserver<ActorCritic<4>, WalkerEnv, ControllerScore, ExperimentError, 4>
    for SeedRecorder<'_>
{
    fn on_episode(
        &mut self,
        outcome: &EpisodeOutcome<4, ControllerScore>,
        _: &ActorCritic<4>,
        env: &WalkerEnv,
    ) -> Result<(), ExperimentError> {
        let summary = env
            .episode()
            .map(|e| e.summary())
            .ok_or_else(|| learner_err(crate::LearnerError::NoEpisode))?;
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
        if let Some(score) = &outcome.evaluation {
            run.simulated_steps.evaluation += score.simulated_steps;
            run.evaluations.push(*score);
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
/// after the last one.
struct CheckpointFile {
    path: PathBuf,
    identity: checkpoint::RunIdentity,
    every: usize,
}

impl<'a> Checkpointer<ActorCritic<4>, SeedRecorder<'a>, ExperimentError, 4> for CheckpointFile {
    fn due(&self, episodes: u64, total: u64) -> bool {
        self.every > 0 && (episodes.is_multiple_of(self.every as u64) || episodes == total)
    }

    fn save(
        &mut self,
        s: &Snapshot<'_, ActorCritic<4>, SeedRecorder<'a>, 4>,
    ) -> Result<(), ExperimentError> {
        Checkpoint::new(
            self.identity.clone(),
            s.learner.clone(),
            s.observer.run.clone(),
            s.selector.cloned(),
        )?
        .save(&self.path)?;
        Ok(())
    }
}

/// The returned controller: the best evaluated τ̄ (polished if the spec says so), else
/// the final τ̄.
fn finish(
    model: &Model,
    env: &WalkerEnvConfig,
    evaluation: &EvaluationConfig,
    mut run: SeedRun,
    selector: Option<&Selector<4>>,
    learner: &ActorCritic<4>,
) -> Result<SeedRun, ExperimentError> {
    match selector.and_then(|s| s.best()) {
        Some(best) => {
            run.returned = best.mean;
            run.returned_episode = Some(best.episode as usize);
            let iterations = evaluation.polish_iterations;
            if iterations > 0 {
                let polished =
                    crate::evaluation::polish::polish(model, env, best.mean, iterations)?;
                if polished != best.mean {
                    run.unpolished = Some(best.mean);
                    run.returned = polished;
                }
            }
        }
        None => {
            run.returned = learner.mean_action();
            run.returned_episode = None;
        }
    }
    Ok(run)
}

/// Trains every seed of `seeds` in parallel. Each seed is independent and the results
/// are collected in seed order, so they are identical for any thread count.
pub fn train_many(
    model: &Model,
    config: &TrainConfig,
    seeds: &[u64],
    checkpoint_dir: Option<&Path>,
    on_episode: &(dyn Fn() + Sync),
) -> Result<Vec<SeedRun>, ExperimentError> {
    crate::limits::train(seeds.len(), config.episodes, config.checkpoint_every, 1)?;
    seeds
        .par_iter()
        .map(|&s| train_checked_seed(model, config, s, checkpoint_dir, on_episode))
        .collect()
}

/// Trains every seed with an explicit [`LearnerSpec`] ([`train_spec`]) in parallel, in
/// seed order (identical for any thread count): the tuning entry point.
pub fn train_spec_many(
    model: &Model,
    spec: &LearnerSpec,
    config: &TrainConfig,
    seeds: &[u64],
) -> Result<Vec<SeedRun>, ExperimentError> {
    train_spec_many_until(model, spec, config, seeds, &never)
}

/// [`train_spec_many`] that stops between episodes once `stop` returns true (it is
/// asked after every episode of every seed): then [`ExperimentError::Interrupted`]
/// and no result. `qpdw.train` stops on Ctrl-C so. A run that is not stopped is
/// [`train_spec_many`]'s, bit for bit.
pub fn train_spec_many_until(
    model: &Model,
    spec: &LearnerSpec,
    config: &TrainConfig,
    seeds: &[u64],
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<SeedRun>, ExperimentError> {
    crate::limits::train(seeds.len(), config.episodes, 0, 1)?;
    let hooks = Hooks {
        on_episode: &|| {},
        stop,
    };
    seeds
        .par_iter()
        .map(|&s| train(model, spec, config, s, None, None, hooks))
        .collect()
}

/// The knee-free model of the learning experiments.
pub fn knee_free(params: &ModelParams) -> Result<Model, ExperimentError> {
    Ok(params.check(Variant::KneeFree)?)
}
