//! The records of a training run: its settings ([`TrainConfig`]), one learning episode
//! ([`EpisodeStat`]), one seed's history ([`SeedRun`]) and the walker steps it simulated
//! ([`SimulatedSteps`]). Plain data: the training run writes them, checkpoints store
//! them, the studies read them.

use std::path::PathBuf;

use qpdw_control::WalkerEnvConfig;
use serde::{Deserialize, Serialize};

use super::presets::Preset;
use super::schedule::Schedule;
use crate::compute::evaluation::ControllerScore;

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
    /// The walker by episode ([`Schedule`], laid over the run's parameters); `None`: the
    /// run's walker throughout (and then not written out, so an unscheduled run's
    /// records and checkpoints are as before schedules existed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub schedule: Option<Schedule>,
    /// The checkpoint whose learner this run starts from ([`InitFrom`]); `None`: a fresh
    /// learner (and then not written out).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init_from: Option<InitFrom>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            preset: Preset::default(),
            episodes: 1000,
            env: WalkerEnvConfig::default(),
            checkpoint_every: 0,
            schedule: None,
            init_from: None,
        }
    }
}

impl TrainConfig {
    /// Every walker of the run on `model` (its parameters the base of the schedule),
    /// checked ([`Schedule::walkers`]); without a schedule, `model` throughout.
    pub fn walkers(
        &self,
        model: &biped_dynamics::Model,
    ) -> Result<super::WalkerPhases, crate::ExperimentError> {
        match &self.schedule {
            Some(s) => s.walkers(model.params(), model.variant(), self.episodes),
            None => Ok(super::WalkerPhases::constant(model.clone())),
        }
    }
}

/// The checkpoint a warm-started run's learner came from (read and applied by
/// [`InitFrom::read`] and the training run: `learning::warm_start`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitFrom {
    /// The checkpoint file, as given.
    pub checkpoint: PathBuf,
    /// Its checksum (the checkpoint's own `checksum` field, over its whole content).
    pub checksum: String,
    /// Episodes the source run had completed.
    pub episodes: usize,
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
    /// Distance walked \[m\].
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
    /// The controller the learner returns: the best evaluated τ̄ with selection, else
    /// the final τ̄.
    #[serde(default)]
    pub returned: [f64; 4],
    /// Episodes completed when the returned controller was evaluated (`None`: the final
    /// τ̄, no selection).
    #[serde(default)]
    pub returned_episode: Option<usize>,
    /// Every deterministic evaluation during training, in order.
    #[serde(default)]
    pub evaluations: Vec<ControllerScore>,
    /// Exploration restarts.
    #[serde(default)]
    pub restarts: usize,
    /// The learner's own selected τ̄ when a model-based polish changed it
    /// ([`EvaluationConfig::polish_iterations`](crate::compute::evaluation::EvaluationConfig::polish_iterations); `returned` is then the polished one).
    #[serde(default)]
    pub unpolished: Option<[f64; 4]>,
    /// Every walker step simulated for this seed, by purpose.
    #[serde(default)]
    pub simulated_steps: SimulatedSteps,
    /// τ̄ before the first episode when it is not τ̄ = 0: a warm start's (the source
    /// learner's τ̄ within the new mean bounds). Not written out when `None`. (Boxed:
    /// a run's records are moved by value through the report's job results.)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_mean: Option<Box<[f64; 4]>>,
}

/// Walker steps simulated by a training run (one per heel strike, plus the step that
/// ends in a failure), split by purpose, so that learners are compared on the simulation
/// they spend and not only on episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SimulatedSteps {
    /// Steps of the learning episodes.
    pub learning: u64,
    /// Steps of the deterministic evaluations: undisturbed and pushed walks, fixed-point
    /// searches and finite-difference Jacobians.
    pub evaluation: u64,
}

impl SimulatedSteps {
    /// All steps.
    pub fn total(&self) -> u64 {
        self.learning + self.evaluation
    }

    /// The evaluations' share of all steps (0 when nothing was simulated).
    pub fn evaluation_share(&self) -> f64 {
        let total = self.total();
        if total == 0 {
            0.0
        } else {
            self.evaluation as f64 / total as f64
        }
    }
}

impl SeedRun {
    /// First episode (0-based) that walked the step cap.
    pub fn first_success(&self, cap: usize) -> Option<usize> {
        self.episodes.iter().position(|e| e.steps >= cap)
    }

    /// τ̄ after `n` episodes (n ≥ 1), or the initial τ̄ for n = 0 (τ̄ = 0, or a warm
    /// start's [`initial_mean`](Self::initial_mean)).
    pub fn mean_after(&self, n: usize) -> Option<[f64; 4]> {
        if n == 0 {
            return Some(self.initial_mean.as_deref().copied().unwrap_or([0.0; 4]));
        }
        self.episodes.get(n - 1).map(|e| e.mean)
    }
}
