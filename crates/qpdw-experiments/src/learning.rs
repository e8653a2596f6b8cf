//! Learning (paper §4.2, card §8): the actor-critic learns τ̄ online from τ̄ = 0, episodes
//! from (θˢ, ωˢ) to 20 steps or a failure, over many seeds in parallel; checkpoints with
//! atomic writes and bit-identical resume.
//!
//! Presets ([`Preset`]) name the learner variants compared in docs/results.md: the
//! paper-faithful learner and the options that make it learn on the card's walker.

use std::path::{Path, PathBuf};

use biped_dynamics::{Model, ModelParams, Variant};
use pg_rl::{ActorCritic, Bounds, LearnerConfig, Score, SigmaSchedule};
use qpdw_control::{ControlVector, DisturbanceSchedule, WalkerEnv, WalkerEnvConfig, walk};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;

/// The learner variants compared by the learning experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// The paper's learner exactly (card §8): untruncated score, α_p = 0.01, constant σ.
    Paper,
    /// The paper's learner with the exact score of the redrawn (truncated) Gaussian.
    Truncated,
    /// Natural-gradient scaling (update × Σ, units-independent), α_p = 0.1.
    Natural,
    /// Natural gradient + truncated score + τ̄_HipDur ≤ 0.3 s (a pulse no longer than
    /// about half a step), constant σ.
    NaturalBounded,
    /// The recommended learner: `natural-bounded` with α_p = 0.15, plus
    /// performance-adaptive exploration (σ shrinks from the paper's value towards 0.15 σ
    /// as the moving-average episode length grows from 4 towards 12 steps) and knee
    /// learning rates × 0.3.
    Recommended,
}

impl Preset {
    /// Every preset, in report order.
    pub const ALL: [Preset; 5] = [
        Preset::Paper,
        Preset::Truncated,
        Preset::Natural,
        Preset::NaturalBounded,
        Preset::Recommended,
    ];

    /// The preset's kebab-case name (as on the command line).
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Truncated => "truncated",
            Preset::Natural => "natural",
            Preset::NaturalBounded => "natural-bounded",
            Preset::Recommended => "recommended",
        }
    }

    /// Parses a preset name.
    pub fn from_name(name: &str) -> Option<Preset> {
        Preset::ALL.into_iter().find(|p| p.name() == name)
    }

    /// One-line description for reports.
    pub fn description(self) -> &'static str {
        match self {
            Preset::Paper => "paper-faithful: untruncated score, α_p = 0.01, constant σ",
            Preset::Truncated => "paper + exact score of the redrawn Gaussian",
            Preset::Natural => "natural gradient (update × Σ), α_p = 0.1",
            Preset::NaturalBounded => "natural + truncated score + τ̄_HipDur ≤ 0.3 s",
            Preset::Recommended => {
                "natural-bounded, α_p = 0.15, adaptive σ (episode-length driven), knee rates × 0.3"
            }
        }
    }

    /// The learner configuration.
    pub fn config(self) -> LearnerConfig<4> {
        let mut c = LearnerConfig::<4>::default();
        let sigma = c.policy.sigma;
        match self {
            Preset::Paper => {}
            Preset::Truncated => c.policy.score = Score::Truncated,
            Preset::Natural => {
                c.natural_gradient = true;
                c.alpha_p = 0.1;
            }
            Preset::NaturalBounded | Preset::Recommended => {
                c.natural_gradient = true;
                c.alpha_p = 0.1;
                c.policy.score = Score::Truncated;
                c.policy.mean_bounds[1] = Bounds::new(0.0, 0.3);
                if self == Preset::Recommended {
                    c.alpha_p = 0.15;
                    c.lr_scale = [1.0, 1.0, 0.3, 0.3];
                    c.sigma_schedule = SigmaSchedule::Adaptive {
                        horizon: 12.0,
                        onset: 4.0,
                        smoothing: 0.05,
                        floor: sigma.map(|s| 0.15 * s),
                    };
                }
            }
        }
        c
    }
}

/// Settings of a training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// The learner variant.
    pub preset: Preset,
    /// Episodes per seed.
    pub episodes: usize,
    /// The environment (θˢ, ωˢ, step cap 20).
    pub env: WalkerEnvConfig,
    /// Write a checkpoint every this many episodes (0: never).
    pub checkpoint_every: usize,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            preset: Preset::Recommended,
            episodes: 1000,
            env: WalkerEnvConfig::default(),
            checkpoint_every: 0,
        }
    }
}

/// Statistics of one learning episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStat {
    /// Episode index (0-based).
    pub episode: usize,
    /// Steps walked (heel strikes).
    pub steps: usize,
    /// Undiscounted return.
    pub total_reward: f64,
    /// Distance walked [m].
    pub distance: f64,
    /// Stumbles.
    pub stumbles: usize,
    /// Whether it ended in a failure (else it reached the step cap).
    pub failed: bool,
    /// τ̄ after the episode.
    pub mean: [f64; 4],
    /// σ during the episode.
    pub sigma: [f64; 4],
}

/// One seed's training history.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedRun {
    /// The seed.
    pub seed: u64,
    /// The preset.
    pub preset: Preset,
    /// Every episode, in order.
    pub episodes: Vec<EpisodeStat>,
    /// Episodes that hit a numerical breakdown treated as a failure.
    pub numerical_failures: usize,
}

impl SeedRun {
    /// First episode (0-based) that walked the step cap.
    pub fn first_success(&self, cap: usize) -> Option<usize> {
        self.episodes.iter().position(|e| e.steps >= cap)
    }

    /// τ̄ after `n` episodes (n ≥ 1), or the initial τ̄ = 0 for n = 0.
    pub fn mean_after(&self, n: usize) -> Option<[f64; 4]> {
        if n == 0 {
            return Some([0.0; 4]);
        }
        self.episodes.get(n - 1).map(|e| e.mean)
    }
}

pub use crate::checkpoint::Checkpoint;

/// Where a seed's checkpoint lives (see [`crate::checkpoint`]).
pub fn checkpoint_path(dir: &Path, preset: Preset, seed: u64) -> PathBuf {
    crate::checkpoint::path(dir, preset, seed)
}

fn learner_err(e: impl std::fmt::Display) -> ExperimentError {
    ExperimentError::Learner(e.to_string())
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
    let mut env = WalkerEnv::new(model.clone(), config.env)?;
    let path = checkpoint_dir.map(|d| checkpoint_path(d, config.preset, seed));
    let identity = crate::checkpoint::RunIdentity::new(model, config, seed);
    let (mut learner, mut run) = match path.as_deref().filter(|p| p.exists()) {
        Some(p) => {
            let cp = Checkpoint::load(p, &identity)?;
            let learner = ActorCritic::<4>::from_json(&cp.learner).map_err(learner_err)?;
            (learner, cp.run)
        }
        None => (
            ActorCritic::from_config(config.preset.config(), seed).map_err(learner_err)?,
            SeedRun {
                seed,
                preset: config.preset,
                episodes: Vec::with_capacity(config.episodes),
                numerical_failures: 0,
            },
        ),
    };
    // The environment counts its own numerical failures from zero: add those of the
    // episodes before a resume, so the total is that of an uninterrupted run.
    let failures_before = run.numerical_failures;
    while run.episodes.len() < config.episodes {
        let stat = run_one_episode(&mut learner, &mut env, run.episodes.len())?;
        run.episodes.push(stat);
        run.numerical_failures = failures_before + env.numerical_failures();
        on_episode();
        let n = run.episodes.len();
        if let Some(p) = &path
            && config.checkpoint_every > 0
            && (n % config.checkpoint_every == 0 || n == config.episodes)
        {
            let state = learner.to_json().map_err(learner_err)?;
            Checkpoint::new(identity.clone(), state, run.clone())?.save(p)?;
        }
    }
    Ok(run)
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
        .ok_or_else(|| learner_err("no episode was run"))?;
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

/// The knee-free model of the learning experiments.
pub fn knee_free(params: &ModelParams) -> Result<Model, ExperimentError> {
    Ok(params.check(Variant::KneeFree)?)
}

/// Deterministic evaluation of a τ̄: steps walked (cap `max_steps`) from the
/// environment's initial condition.
pub fn evaluate(
    model: &Model,
    env: &WalkerEnvConfig,
    mean: [f64; 4],
    max_steps: usize,
) -> Result<qpdw_control::WalkSummary, ExperimentError> {
    let tau = ControlVector::from_array(mean)?;
    Ok(walk(
        model.clone(),
        env.theta0,
        env.omega0,
        tau,
        max_steps,
        DisturbanceSchedule::none(),
    )?)
}
