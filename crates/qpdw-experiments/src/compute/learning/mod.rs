//! Learning (paper §4.2, card §8): the actor-critic learns τ̄ online from τ̄ = 0, episodes
//! from (θˢ, ωˢ) to 20 steps or a failure, over many seeds in parallel; checkpoints with
//! atomic writes and bit-identical resume.
//!
//! A seed runs through pg-rl's training loop ([`pg_rl::training::Trainer`]); this module
//! supplies the walker's parts: the environment, the score of a τ̄
//! ([`score_controller_with`](crate::compute::evaluation::score_controller_with)) for the loop's evaluation, the observer that keeps the
//! [`SeedRun`] history, and the checkpointer that writes a [`checkpoint::Checkpoint`] and restores
//! it when a run resumes (the loop asks it before the first episode).
//!
//! Any learner runs so: [`train_learner`] trains a [`WalkerLearner`] (pg-rl's
//! [`Steerable`] and [`Checkpointable`]) with the walker's evaluation, steering,
//! checkpoints and resume, without this module knowing it (docs/architecture.md, "Add
//! a learner"). The presets ([`Preset`], [`PRESETS`]) name the actor-critic variants
//! compared in docs/results.md: the paper-faithful learner and the options that make it
//! learn on the card's walker. [`crate::compute::evaluation`] scores a deterministic τ̄ (the
//! evaluations that select and steer).

pub mod branch;
pub mod checkpoint;
mod hooks;
pub mod overrides;
mod presets;
mod run;
pub mod schedule;
mod scorer;
pub mod spec_limits;
mod warm_start;
pub use presets::{
    EFFICIENT_SETTLE_SCORE, LearnerSpec, PRESETS, Preset, PresetEntry, STABLE_SETTLE_SCORE,
};
pub use run::{EpisodeStat, InitFrom, SeedRun, SimulatedSteps, TrainConfig};
pub use schedule::{Schedule, WalkerPhases};

use std::path::{Path, PathBuf};

use biped_dynamics::{Model, ModelParams, Variant};
use pg_rl::training::{Checkpointable, Learner, Steerable, Steering, Trainer};
use pg_rl::{ActorCritic, Selector};
use qpdw_control::{WalkerEnv, WalkerEnvConfig};
use rayon::prelude::*;

use crate::ExperimentError;
use crate::compute::evaluation::EvaluationConfig;

use hooks::{CheckpointFile, Hooks, SeedRecorder};
use scorer::WalkerScorer;

/// A learner the walker's training runs can steer (selection, trust region, restarts),
/// record, checkpoint and resume: pg-rl's [`Steerable`] and [`Checkpointable`] on the
/// walker's four-component τ. Implemented for every such learner (the actor-critic is
/// one).
pub trait WalkerLearner: Steerable<4> + Checkpointable<4> {}

impl<L: Steerable<4> + Checkpointable<4>> WalkerLearner for L {}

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
    crate::infra::limits::train(1, config.episodes, config.checkpoint_every, 1)?;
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
    let spec = config.preset.spec();
    spec.validate()?;
    let hooks = Hooks::uninterrupted(on_episode);
    train::<ActorCritic<4>>(model, &spec, config, seed, checkpoint_dir, hooks)
}

/// Trains one seed of any [`WalkerLearner`] `L` of the configuration `spec.learner`,
/// with the spec's evaluation, steering and reward; with `checkpoint_dir`, checkpoints
/// every `config.checkpoint_every` episodes and resumes from a checkpoint of this run
/// there (the file is named by `config.preset`, the run's label; a checkpoint of
/// another learner kind is refused). The learner checks its own configuration
/// ([`Checkpointable::from_config`]); the spec's other options are checked as a
/// preset's are ([`LearnerSpec::validate_steering`]). `on_episode` is called after each
/// episode (progress bars).
pub fn train_learner<L: WalkerLearner>(
    model: &Model,
    spec: &LearnerSpec<L::Config>,
    config: &TrainConfig,
    seed: u64,
    checkpoint_dir: Option<&Path>,
    on_episode: &(dyn Fn() + Sync),
) -> Result<SeedRun, ExperimentError> {
    crate::infra::limits::train(1, config.episodes, config.checkpoint_every, 1)?;
    let hooks = Hooks::uninterrupted(on_episode);
    train::<L>(model, spec, config, seed, checkpoint_dir, hooks)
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
    crate::infra::limits::train(1, config.episodes, 0, 1)?;
    let hooks = Hooks::uninterrupted(&|| {});
    spec.validate()?;
    train::<ActorCritic<4>>(model, spec, config, seed, None, hooks)
}

/// One seed through pg-rl's training loop: the learner (fresh, or warm-started from
/// `config.init_from`) on the walker of each episode's phase (`config.schedule`, through
/// a [`schedule::WalkerSchedule`]), steered by the walker's evaluation
/// ([`score_controller_with`](crate::compute::evaluation::score_controller_with), on the walker of the episodes that follow it) if the spec
/// selects, the history kept by a [`SeedRecorder`], checkpoints written (and a saved run
/// restored) by a [`CheckpointFile`]; then the returned controller ([`finish`], on the
/// walker of the last phase).
fn train<L: WalkerLearner>(
    model: &Model,
    spec: &LearnerSpec<L::Config>,
    config: &TrainConfig,
    seed: u64,
    checkpoint_dir: Option<&Path>,
    hooks: Hooks<'_>,
) -> Result<SeedRun, ExperimentError> {
    spec.validate_steering()?;
    let phases = config.walkers(model)?;
    let checkpointer = checkpoint_dir.map(|dir| CheckpointFile {
        path: checkpoint_path(dir, config.preset, seed),
        identity: checkpoint::RunIdentity::with_spec(model, config, spec.clone(), seed),
        every: config.checkpoint_every,
    });
    run_to_end::<L, _>(model, spec, config, seed, &phases, checkpointer, hooks)
}

/// [`run_loop`] to the run's last episode, then [`finish`] on the last phase's walker:
/// the seed's run with its returned controller (a trained run, and a branched one).
fn run_to_end<'h, L, C>(
    model: &Model,
    spec: &LearnerSpec<L::Config>,
    config: &TrainConfig,
    seed: u64,
    phases: &WalkerPhases,
    checkpointer: C,
    hooks: Hooks<'h>,
) -> Result<SeedRun, ExperimentError>
where
    L: WalkerLearner,
    C: pg_rl::training::Checkpointer<L, SeedRecorder<'h>, 4, Error = ExperimentError>,
{
    let looped = run_loop::<L, _>(model, spec, config, seed, phases, checkpointer, hooks)?;
    finish(
        phases.last(),
        &config.env,
        &spec.evaluation,
        looped.run,
        looped.selector.as_ref(),
        &looped.learner,
    )
}

/// What pg-rl's training loop left of a seed's run: the learner, the selection state
/// and the history (before [`finish`] picks the returned controller).
struct Looped<L> {
    learner: L,
    selector: Option<Selector<4>>,
    run: SeedRun,
}

/// The loop of [`train`] on the walkers `phases` (`config.walkers(model)`), with
/// `checkpointer` (which may restore a saved state before the first episode: a
/// checkpoint file, or a [`branch::Branch`] in memory).
fn run_loop<'h, L, C>(
    model: &Model,
    spec: &LearnerSpec<L::Config>,
    config: &TrainConfig,
    seed: u64,
    phases: &WalkerPhases,
    checkpointer: C,
    hooks: Hooks<'h>,
) -> Result<Looped<L>, ExperimentError>
where
    L: WalkerLearner,
    C: pg_rl::training::Checkpointer<L, SeedRecorder<'h>, 4, Error = ExperimentError>,
{
    let env_config = WalkerEnvConfig {
        regularity: spec.regularity,
        energy_cost: spec.energy_cost,
        ..config.env
    };
    let env = WalkerEnv::new(model.clone(), env_config)?;
    let learner = match &config.init_from {
        Some(init) => init.learner::<L>(&spec.learner, seed)?,
        None => L::from_config(&spec.learner, seed).map_err(learner_err)?,
    };
    let selector = spec
        .selection
        .map(Selector::new)
        .transpose()
        .map_err(learner_err)?;
    let scorer = WalkerScorer::new(phases, &config.env, spec.evaluation);
    let steering = selector.map(|sel| Steering::new(sel, spec.trust_region, scorer));
    let mut fresh = SeedRun::fresh(seed, config.preset, config.episodes);
    if config.init_from.is_some() {
        fresh.initial_mean = Some(Box::new(learner.mean_action()));
    }
    let recorder = SeedRecorder::new(fresh, hooks);
    let trained = Trainer::new(learner, env)
        .episodes(config.episodes as u64)
        .max_steps(Some(env_config.max_steps))
        .evaluation(steering)
        .checkpointer(checkpointer)
        .observer(recorder)
        .schedule(schedule::WalkerSchedule { phases, current: 0 })
        .run()?;
    Ok(Looped {
        learner: trained.learner,
        selector: trained.evaluation.map(Steering::into_selector),
        run: trained.observer.run,
    })
}

impl SeedRun {
    /// The empty history of a fresh run.
    pub(crate) fn fresh(seed: u64, preset: Preset, episodes: usize) -> SeedRun {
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
            initial_mean: None,
        }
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
    learner: &impl Learner<4>,
) -> Result<SeedRun, ExperimentError> {
    match selector.and_then(|s| s.best()) {
        Some(best) => {
            run.returned = best.mean;
            run.returned_episode = Some(best.episode as usize);
            let iterations = evaluation.polish_iterations;
            if iterations > 0 {
                let polished =
                    crate::compute::evaluation::polish::polish(model, env, best.mean, iterations)?;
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
    crate::infra::limits::train(seeds.len(), config.episodes, config.checkpoint_every, 1)?;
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
    train_spec_many_until(model, spec, config, seeds, &|| false)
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
    crate::infra::limits::train(seeds.len(), config.episodes, 0, 1)?;
    let hooks = Hooks {
        on_episode: &|| {},
        stop,
    };
    spec.validate()?;
    seeds
        .par_iter()
        .map(|&s| train::<ActorCritic<4>>(model, spec, config, s, None, hooks))
        .collect()
}

/// The knee-free model of the learning experiments.
pub fn knee_free(params: &ModelParams) -> Result<Model, ExperimentError> {
    Ok(params.check(Variant::KneeFree)?)
}
