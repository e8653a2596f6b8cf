//! Learning (paper §4.2, card §8): the actor-critic learns τ̄ online from τ̄ = 0, episodes
//! from (θˢ, ωˢ) to 20 steps or a failure, over many seeds in parallel; checkpoints with
//! atomic writes and bit-identical resume.
//!
//! Presets ([`Preset`], [`presets`]) name the learner variants compared in
//! docs/results.md: the paper-faithful learner and the options that make it learn on the
//! card's walker. [`crate::evaluation`] scores a deterministic τ̄ (the evaluations that select
//! and steer).

pub mod checkpoint;
pub mod presets;
pub mod run;
pub use presets::{LearnerSpec, PRESETS, Preset, PresetEntry, STABLE_SETTLE_SCORE};
pub use run::{EpisodeStat, SeedRun, SimulatedSteps, TrainConfig};

use std::path::{Path, PathBuf};

use biped_dynamics::{Model, ModelParams, Variant};
use pg_rl::{ActorCritic, Candidate, Selector, TrustRegion};
use qpdw_control::{ControlVector, WalkerEnv, WalkerEnvConfig};
use rayon::prelude::*;

use crate::ExperimentError;
use crate::evaluation::{EvaluationConfig, score_controller_with};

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
    let path = checkpoint_dir.map(|d| checkpoint_path(d, config.preset, seed));
    let spec = config.preset.spec();
    let identity = checkpoint::RunIdentity::new(model, config, seed);
    let resumed = match path.as_deref().filter(|p| checkpoint::present(p)) {
        Some(p) => {
            let cp = Checkpoint::load(p, &identity)?;
            let learner = ActorCritic::<4>::from_json(&cp.learner).map_err(learner_err)?;
            Some((learner, cp.run, cp.selector))
        }
        None => None,
    };
    let mut state = TrainingState::new(model, &spec, config, seed, resumed)?;
    while state.run.episodes.len() < config.episodes {
        state.episode(model, config)?;
        on_episode();
        let n = state.run.episodes.len();
        if let Some(p) = &path
            && config.checkpoint_every > 0
            && (n % config.checkpoint_every == 0 || n == config.episodes)
        {
            let learner = state.learner.to_json().map_err(learner_err)?;
            Checkpoint::new(
                identity.clone(),
                learner,
                state.run.clone(),
                state.selector.clone(),
            )?
            .save(p)?;
        }
    }
    state.finish(model, &config.env)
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
    let mut state = TrainingState::new(model, spec, config, seed, None)?;
    while state.run.episodes.len() < config.episodes {
        state.episode(model, config)?;
    }
    state.finish(model, &config.env)
}

/// A training run in progress: learner, environment, history and selection.
struct TrainingState {
    learner: ActorCritic<4>,
    env: WalkerEnv,
    run: SeedRun,
    selector: Option<Selector<4>>,
    failures_before: usize,
    evaluation: EvaluationConfig,
    trust_region: Option<TrustRegion<4>>,
}

impl TrainingState {
    fn new(
        model: &Model,
        spec: &LearnerSpec,
        config: &TrainConfig,
        seed: u64,
        resumed: Option<(ActorCritic<4>, SeedRun, Option<Selector<4>>)>,
    ) -> Result<Self, ExperimentError> {
        let env_config = WalkerEnvConfig {
            regularity: spec.regularity,
            ..config.env
        };
        spec.evaluation.validate()?;
        let env = WalkerEnv::new(model.clone(), env_config)?;
        let fresh_selector = || {
            spec.selection
                .map(Selector::new)
                .transpose()
                .map_err(learner_err)
        };
        let (learner, run, selector) = match resumed {
            Some(r) => r,
            None => (
                ActorCritic::from_config(spec.learner.clone(), seed).map_err(learner_err)?,
                SeedRun {
                    seed,
                    preset: config.preset,
                    episodes: Vec::with_capacity(config.episodes),
                    numerical_failures: 0,
                    returned: [0.0; 4],
                    returned_episode: None,
                    evaluations: Vec::new(),
                    restarts: 0,
                    unpolished: None,
                    simulated_steps: SimulatedSteps::default(),
                },
                fresh_selector()?,
            ),
        };
        Ok(TrainingState {
            learner,
            env,
            // A resumed run counts its numerical failures on from the checkpoint's.
            failures_before: run.numerical_failures,
            run,
            selector,
            evaluation: spec.evaluation,
            trust_region: spec.trust_region,
        })
    }

    /// One learning episode, then the evaluation and restart if due.
    fn episode(&mut self, model: &Model, config: &TrainConfig) -> Result<(), ExperimentError> {
        let index = self.run.episodes.len();
        let stat = run_one_episode(&mut self.learner, &mut self.env, index)?;
        self.run.simulated_steps.learning += stat.steps as u64 + u64::from(stat.failed);
        self.run.episodes.push(stat);
        self.run.numerical_failures = self.failures_before + self.env.numerical_failures();
        let done = self.run.episodes.len() as u64;
        let due = match (&self.selector, &self.trust_region) {
            (Some(sel), Some(region)) => region.due(sel, &self.learner, done),
            (Some(sel), None) => sel.due(done),
            (None, _) => false,
        };
        if due && let Some(sel) = self.selector.as_mut() {
            let mean = self.learner.mean_action();
            let best = sel.best().map(|b| b.score);
            let tau = ControlVector::from_array(mean)?;
            let mut score = score_controller_with(model, &config.env, &self.evaluation, tau, best)?;
            score.episode = done as usize;
            self.run.simulated_steps.evaluation += score.simulated_steps;
            let improved = sel.offer(Candidate {
                episode: done,
                mean,
                score: score.score,
            });
            self.run.evaluations.push(score);
            if let Some(region) = &self.trust_region {
                region
                    .apply(&mut self.learner, sel.best(), improved, done)
                    .map_err(learner_err)?;
                // τ̄ after the episode is the mean after the whole end-of-episode update.
                if let Some(last) = self.run.episodes.last_mut() {
                    last.mean = self.learner.mean_action();
                }
            }
            if let Some(from) = sel.should_restart(done) {
                self.learner.restart();
                if let Some(mean) = from {
                    self.learner.set_mean(mean).map_err(learner_err)?;
                }
                sel.restarted(done);
                self.run.restarts += 1;
            }
        }
        Ok(())
    }

    /// The returned controller: the best evaluated τ̄ (polished if the spec says so), else
    /// the final τ̄.
    fn finish(mut self, model: &Model, env: &WalkerEnvConfig) -> Result<SeedRun, ExperimentError> {
        match self.selector.as_ref().and_then(|s| s.best()) {
            Some(best) => {
                self.run.returned = best.mean;
                self.run.returned_episode = Some(best.episode as usize);
                let iterations = self.evaluation.polish_iterations;
                if iterations > 0 {
                    let polished =
                        crate::evaluation::polish::polish(model, env, best.mean, iterations)?;
                    if polished != best.mean {
                        self.run.unpolished = Some(best.mean);
                        self.run.returned = polished;
                    }
                }
            }
            None => {
                self.run.returned = self.learner.mean_action();
                self.run.returned_episode = None;
            }
        }
        Ok(self.run)
    }
}

fn run_one_episode(
    learner: &mut ActorCritic<4>,
    env: &mut WalkerEnv,
    index: usize,
) -> Result<EpisodeStat, ExperimentError> {
    let record = learner
        .run_episode(env, Some(env.config().max_steps))
        .map_err(learner_err)?;
    let summary = env
        .episode()
        .map(|e| e.summary())
        .ok_or_else(|| learner_err(crate::LearnerError::NoEpisode))?;
    Ok(EpisodeStat {
        episode: index,
        steps: summary.steps_walked,
        total_reward: record.total_reward,
        distance: summary.distance,
        stumbles: summary.stumbles,
        failed: matches!(record.end, pg_rl::EpisodeEnd::Terminated),
        mean: record.mean,
        sigma: record.sigma,
    })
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
        .map(|&s| train_seed(model, config, s, checkpoint_dir, on_episode))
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
    crate::limits::train(seeds.len(), config.episodes, 0, 1)?;
    seeds
        .par_iter()
        .map(|&s| train_spec(model, spec, config, s))
        .collect()
}

/// The knee-free model of the learning experiments.
pub fn knee_free(params: &ModelParams) -> Result<Model, ExperimentError> {
    Ok(params.check(Variant::KneeFree)?)
}
