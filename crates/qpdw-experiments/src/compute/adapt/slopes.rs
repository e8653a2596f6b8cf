//! Other slopes from scratch (issue 31, item 5): the learner (a preset's spec with
//! overrides) from τ̄ = 0 on each slope, every seed, judged by the stability study
//! ([`stability::study_runs_with`]: the returned controller and the final τ̄ with its
//! policy's walking rate); the table's rows are the final τ̄'s.

use biped_dynamics::ModelParams;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::learning::overrides::{SpecOverride, with_overrides};
use crate::compute::learning::{self, LearnerSpec, Preset, SeedRun, TrainConfig};
use crate::compute::stability::{self, PresetStudy};
use crate::compute::stage1;
use crate::infra::{limits, stats};

/// At most this many slopes in one table.
pub const MAX_SLOPES: usize = 16;

/// Settings of the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SlopesConfig {
    /// Slopes ε \[rad\].
    pub slopes: Vec<f64>,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Episodes per seed.
    pub episodes: usize,
    /// The learner's preset.
    pub preset: Preset,
    /// Overrides laid over the preset's spec, in order.
    pub overrides: Vec<SpecOverride>,
}

impl Default for SlopesConfig {
    /// The slopes {0, 0.015, 0.045, 0.06}, seeds 0..16, the study's 500
    /// episodes, the [`Preset::Adaptive`] learner (the scenarios' fresh learners are
    /// read off these runs, so they are the same learner).
    fn default() -> Self {
        SlopesConfig {
            slopes: vec![0.0, 0.015, 0.045, 0.06],
            seeds: (0..16).collect(),
            episodes: 500,
            preset: Preset::Adaptive,
            overrides: Vec::new(),
        }
    }
}

impl SlopesConfig {
    /// Checks every setting before any work and returns the spec: 1 to [`MAX_SLOPES`]
    /// slopes (|ε| < π/4 each, none twice), the seeds and episodes as a training run's
    /// for every slope, the overrides.
    pub fn validate(&self) -> Result<LearnerSpec, ExperimentError> {
        limits::count("slopes", self.slopes.len(), 1, MAX_SLOPES)?;
        for (i, &s) in self.slopes.iter().enumerate() {
            limits::slope(s)?;
            if self.slopes[..i].contains(&s) {
                return Err(ExperimentError::Config {
                    field: "slopes",
                    reason: format!("{s} is given twice"),
                });
            }
        }
        limits::train(self.seeds.len(), self.episodes, 0, self.slopes.len())?;
        with_overrides(&self.preset.spec(), &self.overrides)
    }
}

/// One slope of the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlopeRow {
    /// Slope ε \[rad\].
    pub slope: f64,
    /// The learning start (θˢ, ωˢ) of the walker ([`stage1::learning_env`]).
    pub start: [f64; 2],
    /// The runs judged.
    pub study: PresetStudy,
    /// Median over the seeds of the final τ̄'s mean recovery from the card's four pushes
    /// (a τ̄ that does not recover from all four counts as +∞; `None`: the median is +∞).
    pub median_recovery: Option<f64>,
}

/// The table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlopeTable {
    /// The settings.
    pub config: SlopesConfig,
    /// One row per slope, in the config's order.
    pub rows: Vec<SlopeRow>,
}

/// One slope's walker and its runs, in seed order.
pub type SlopeRuns = (ModelParams, Vec<SeedRun>);

/// The table ([`from_scratch_runs`] without the runs).
pub fn from_scratch(
    params: &ModelParams,
    config: &SlopesConfig,
) -> Result<SlopeTable, ExperimentError> {
    Ok(from_scratch_runs(params, config)?.0)
}

/// The table, and every slope's runs (in slope order; for [`super::KnownRuns`]): every
/// (slope, seed) in one parallel loop, collected in order (identical for any thread
/// count).
pub fn from_scratch_runs(
    params: &ModelParams,
    config: &SlopesConfig,
) -> Result<(SlopeTable, Vec<SlopeRuns>), ExperimentError> {
    let spec = config.validate()?;
    let walkers: Vec<ModelParams> = config
        .slopes
        .iter()
        .map(|&slope| ModelParams { slope, ..*params })
        .collect();
    let tcs = walkers
        .iter()
        .map(|p| {
            Ok(TrainConfig {
                preset: config.preset,
                episodes: config.episodes,
                env: stage1::learning_env(p)?,
                ..TrainConfig::default()
            })
        })
        .collect::<Result<Vec<_>, ExperimentError>>()?;
    let models = walkers
        .iter()
        .map(learning::knee_free)
        .collect::<Result<Vec<_>, _>>()?;
    let n = config.seeds.len();
    let runs = (0..walkers.len() * n)
        .into_par_iter()
        .map(|j| learning::train_spec(&models[j / n], &spec, &tcs[j / n], config.seeds[j % n]))
        .collect::<Result<Vec<_>, _>>()?;
    let mut rows = Vec::new();
    let mut all = Vec::new();
    for ((p, tc), runs) in walkers.iter().zip(&tcs).zip(runs.chunks(n)) {
        let study = stability::study_runs_with(p, tc, runs, None)?;
        let rec: Vec<f64> = study
            .final_policy
            .iter()
            .flat_map(|f| f.rows.iter())
            .map(|r| r.recovery_all.unwrap_or(f64::INFINITY))
            .collect();
        rows.push(SlopeRow {
            slope: p.slope,
            start: [tc.env.theta0, tc.env.omega0],
            median_recovery: stats::median_with_infinity(&rec),
            study,
        });
        all.push((*p, runs.to_vec()));
    }
    Ok((
        SlopeTable {
            config: config.clone(),
            rows,
        },
        all,
    ))
}
