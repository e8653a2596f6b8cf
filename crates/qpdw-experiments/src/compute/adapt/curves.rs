//! The curves of the adaptation figure, computed from the runs: steps per episode
//! (a moving average, then the mean and quartiles over seeds) and the evaluated
//! recovery cost of τ̄ by episode (median and quartiles over seeds).

use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::evaluation::RECOVERY_CAP;
use crate::compute::learning::SeedRun;
use crate::infra::stats;

/// Half-width of the moving average of steps per episode (±5 episodes: narrow enough to
/// show the fall at a change).
pub const STEPS_SMOOTHING: usize = 5;

/// A quantity by episode over the seeds: its mean (or median), lower and upper quartile.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// The 0-based episode of the first value (the curve's x is `first_episode + i`).
    pub first_episode: usize,
    /// The centre: the mean over seeds (steps) or the median (recovery).
    pub centre: Vec<f64>,
    /// The 25th percentile over seeds.
    pub lower: Vec<f64>,
    /// The 75th percentile over seeds.
    pub upper: Vec<f64>,
}

fn band(series: &[Vec<f64>], first_episode: usize, median: bool) -> Result<Band, ExperimentError> {
    let b = stats::aggregate(series).map_err(|e| ExperimentError::Config {
        field: "seeds",
        reason: e.to_string(),
    })?;
    Ok(Band {
        first_episode,
        centre: if median { b.median } else { b.mean },
        lower: b.lower,
        upper: b.upper,
    })
}

/// Steps per episode of every run (±[`STEPS_SMOOTHING`] moving average), mean and
/// quartiles over the runs; the runs' episode 0 at `first_episode`.
pub fn steps_band(runs: &[SeedRun], first_episode: usize) -> Result<Band, ExperimentError> {
    let series: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| {
            let xs: Vec<f64> = r.episodes.iter().map(|e| e.steps as f64).collect();
            stats::moving_average(&xs, STEPS_SMOOTHING)
        })
        .collect();
    band(&series, first_episode, false)
}

/// The recovery cost of the latest evaluation of τ̄ by episode (its mean recovery from
/// the evaluation's pushes, [`RECOVERY_CAP`] for a τ̄ that does not walk the cap or is not
/// evaluated yet), median and quartiles over the runs.
pub fn recovery_band(runs: &[SeedRun]) -> Result<Band, ExperimentError> {
    let series: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| {
            let mut latest = RECOVERY_CAP;
            let mut evals = r.evaluations.iter().peekable();
            (1..=r.episodes.len())
                .map(|done| {
                    while let Some(e) = evals.next_if(|e| e.episode <= done) {
                        latest = e.recovery_cost.unwrap_or(RECOVERY_CAP);
                    }
                    latest
                })
                .collect()
        })
        .collect();
    band(&series, 0, true)
}
