//! Statistics of one preset's learning runs over many seeds (paper §4.2, Fig. 8): first
//! successes, stochastic and deterministic walking rates at 500 episodes and at the
//! end, τ̄ after 500 episodes, the final episode length. Computed here, drawn and
//! written by [`crate::render::figures`], tabled by [`crate::report`].

use biped_dynamics::ModelParams;
use qpdw_control::ControlVector;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::evaluation::EVALUATION_CAP;
use crate::compute::learning::{Preset, SeedRun, TrainConfig};
use crate::infra::stats;

/// The episode count at which the walking rates and τ̄ are read besides the end of
/// training: the paper's steps are nearly 20 after about 500 episodes (§4.2).
pub const MILESTONE: usize = 500;

/// Half-width of the episode window of the stochastic walking rate and of Fig. 8's
/// moving average: episodes e − 20 … e + 20.
pub const WINDOW: usize = 20;

/// Steps a deterministic τ̄ must walk to count as walking (the episodes' cap).
pub const DETERMINISTIC_WALK: usize = 20;

/// The last episodes whose mean steps is the final episode length.
pub const TAIL: usize = 50;

/// Learning results of one preset over many seeds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LearningSummary {
    /// Preset.
    pub preset: Preset,
    /// Seeds trained.
    pub seeds: Vec<u64>,
    /// Episodes per seed.
    pub episodes: usize,
    /// Per seed: first episode (1-based count) that walked the step cap.
    pub first_success: Vec<Option<usize>>,
    /// Fraction of seeds whose stochastic episodes walked the cap in ≥ half of the ±20
    /// episodes around episode 500 / the last 41 episodes.
    pub walking_rate_500: f64,
    /// Same at the end of training.
    pub walking_rate_end: f64,
    /// Fraction of seeds whose deterministic τ̄ after 500 episodes walks ≥ 20 steps.
    pub deterministic_rate_500: f64,
    /// Same for τ̄ at the end of training.
    pub deterministic_rate_end: f64,
    /// Per seed τ̄ after 500 episodes.
    pub mean_500: Vec<[f64; 4]>,
    /// Per seed deterministic steps of τ̄ after 500 episodes (50-step cap).
    pub deterministic_steps_500: Vec<usize>,
    /// Mean over seeds of the steps in the last 50 episodes.
    pub final_steps: f64,
    /// Episodes that hit a numerical breakdown (counted as failures).
    pub numerical_failures: usize,
}

/// Index of the episode after which τ̄ is read for "500 episodes" (clamped to the run).
fn at(n: usize, run: &SeedRun) -> usize {
    n.min(run.episodes.len())
}

/// Summarises one preset's runs (deterministic evaluations of τ̄ included).
pub fn summarize_learning(
    params: &ModelParams,
    config: &TrainConfig,
    runs: &[SeedRun],
) -> Result<LearningSummary, ExperimentError> {
    let model = crate::compute::learning::knee_free(params)?;
    let cap = config.env.max_steps;
    let walking_around = |run: &SeedRun, centre: usize| -> bool {
        let lo = centre.saturating_sub(WINDOW);
        let hi = (centre + WINDOW + 1).min(run.episodes.len());
        let window = &run.episodes[lo.min(hi)..hi];
        let ok = window.iter().filter(|e| e.steps >= cap).count();
        !window.is_empty() && 2 * ok >= window.len()
    };
    let n = runs.len().max(1) as f64;
    let mut det500 = 0usize;
    let mut det_end = 0usize;
    let mut mean_500 = Vec::new();
    let mut det_steps_500 = Vec::new();
    for run in runs {
        let m500 = run.mean_after(at(MILESTONE, run)).unwrap_or([0.0; 4]);
        let s500 = crate::compute::evaluation::evaluate(
            &model,
            &config.env,
            ControlVector::from_array(m500)?,
            EVALUATION_CAP,
        )?
        .steps_walked;
        let m_end = run.mean_after(run.episodes.len()).unwrap_or([0.0; 4]);
        let s_end = crate::compute::evaluation::evaluate(
            &model,
            &config.env,
            ControlVector::from_array(m_end)?,
            EVALUATION_CAP,
        )?
        .steps_walked;
        det500 += usize::from(s500 >= DETERMINISTIC_WALK);
        det_end += usize::from(s_end >= DETERMINISTIC_WALK);
        mean_500.push(m500);
        det_steps_500.push(s500);
    }
    let final_steps: Vec<f64> = runs
        .iter()
        .map(|r| {
            let tail = &r.episodes[r.episodes.len().saturating_sub(TAIL)..];
            stats::mean(&tail.iter().map(|e| e.steps as f64).collect::<Vec<_>>()).unwrap_or(0.0)
        })
        .collect();
    Ok(LearningSummary {
        preset: config.preset,
        seeds: runs.iter().map(|r| r.seed).collect(),
        episodes: config.episodes,
        first_success: runs
            .iter()
            .map(|r| r.first_success(cap).map(|i| i + 1))
            .collect(),
        walking_rate_500: runs
            .iter()
            .filter(|r| walking_around(r, at(MILESTONE, r).saturating_sub(1)))
            .count() as f64
            / n,
        walking_rate_end: runs
            .iter()
            .filter(|r| walking_around(r, r.episodes.len().saturating_sub(WINDOW + 1)))
            .count() as f64
            / n,
        deterministic_rate_500: det500 as f64 / n,
        deterministic_rate_end: det_end as f64 / n,
        mean_500,
        deterministic_steps_500: det_steps_500,
        final_steps: stats::mean(&final_steps).unwrap_or(0.0),
        numerical_failures: runs.iter().map(|r| r.numerical_failures).sum(),
    })
}

/// Moving average (±20 episodes) of a per-episode quantity, per seed, then aggregated
/// across seeds (mean, 25–75 % band): the curves of Fig. 8.
pub fn moving_band(
    runs: &[SeedRun],
    f: impl Fn(&crate::compute::learning::EpisodeStat) -> f64,
) -> Result<stats::SeriesBand, ExperimentError> {
    let series: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| {
            let xs: Vec<f64> = r.episodes.iter().map(&f).collect();
            stats::moving_average(&xs, WINDOW)
        })
        .collect();
    stats::aggregate(&series).map_err(|e| ExperimentError::Config {
        field: "runs",
        reason: e.to_string(),
    })
}
