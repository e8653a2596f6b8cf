//! Stage 1 (paper §2.1, model §8): the knee-locked walker from θˢ = π/6, scanning the
//! initial angular velocity ω from 0 to π in steps of π/180; the ω that walks furthest
//! (50-step cap; exact ties go to the smaller ω) is ωˢ, the initial condition of stage 2.

use biped_dynamics::{ModelParams, Variant};
use qpdw_control::{ControlVector, DisturbanceSchedule, WalkerEnvConfig, walk};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;

/// Settings of the scan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stage1Config {
    /// θˢ \[rad\] (**paper**: π/6).
    pub theta: f64,
    /// Number of ω grid intervals over [0, π] (**paper**: 180, i.e. steps of π/180).
    pub divisions: usize,
    /// Step cap per run (**model**: 50).
    pub max_steps: usize,
}

impl Default for Stage1Config {
    fn default() -> Self {
        Stage1Config {
            theta: std::f64::consts::FRAC_PI_6,
            divisions: 180,
            max_steps: 50,
        }
    }
}

/// One run of the scan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stage1Row {
    /// Grid index k (ω = kπ/divisions).
    pub k: usize,
    /// ω \[rad/s\].
    pub omega: f64,
    /// Steps walked.
    pub steps: usize,
    /// Distance walked \[m\].
    pub distance: f64,
    /// How the run ended (`max_steps`, `fall`, ... or a numerical reason).
    pub outcome: String,
}

/// The whole scan and its choice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stage1Result {
    /// The settings.
    pub config: Stage1Config,
    /// One row per ω, in increasing ω.
    pub rows: Vec<Stage1Row>,
    /// The chosen row (ωˢ).
    pub best: Stage1Row,
}

/// Runs the scan in parallel over ω (results are identical for any thread count: each
/// run is independent and the rows are collected in grid order).
pub fn run(params: &ModelParams, config: &Stage1Config) -> Result<Stage1Result, ExperimentError> {
    let model = params.check(Variant::KneeLocked)?;
    if config.divisions == 0 {
        return Err(ExperimentError::Config {
            field: "divisions",
            reason: "must be ≥ 1".into(),
        });
    }
    let rows: Vec<Stage1Row> = (0..=config.divisions)
        .into_par_iter()
        .map(|k| {
            let omega = k as f64 * std::f64::consts::PI / config.divisions as f64;
            match walk(
                model.clone(),
                config.theta,
                omega,
                ControlVector::ZERO,
                config.max_steps,
                DisturbanceSchedule::none(),
            ) {
                Ok(s) => Stage1Row {
                    k,
                    omega,
                    steps: s.steps_walked,
                    distance: s.distance,
                    outcome: s.outcome.name().to_string(),
                },
                Err(e) => Stage1Row {
                    k,
                    omega,
                    steps: 0,
                    distance: 0.0,
                    outcome: crate::error_reason(&e),
                },
            }
        })
        .collect();
    let best = choose_best(&rows).clone();
    Ok(Stage1Result {
        config: *config,
        rows,
        best,
    })
}

/// Furthest distance; exact ties go to the smaller ω (the first in grid order).
pub fn choose_best(rows: &[Stage1Row]) -> &Stage1Row {
    let mut best = &rows[0];
    for r in &rows[1..] {
        if r.distance > best.distance {
            best = r;
        }
    }
    best
}
impl Stage1Result {
    /// The environment of the learning episodes (paper §4.2): start (θˢ, ωˢ) with the
    /// ωˢ stage 1 chose, every other setting the default. The one place where stage 1
    /// becomes the learner's start.
    pub fn learning_env(&self) -> WalkerEnvConfig {
        WalkerEnvConfig {
            omega0: self.best.omega,
            ..WalkerEnvConfig::default()
        }
    }
}

/// The slope stage 1 scans on when the walker's own slope has no passive gait
/// ([`start_params`]): the card's ε = 0.03 rad.
pub const PASSIVE_REFERENCE_SLOPE: f64 = 0.03;

/// The walker stage 1 scans to find the learning start (docs/model.md §8, "Level
/// ground"): `params` itself on a downhill slope; on level ground or uphill (ε ≤ 0),
/// where the knee-locked walker has no passive gait (every heel strike loses energy and
/// nothing restores it: on ε = 0 stage 1's "furthest" walk shuffles 50 shrinking steps,
/// θ_n from 0.52 to 0.10 rad, 5.4 m in 38 s), the same walker on
/// [`PASSIVE_REFERENCE_SLOPE`]. The learner then starts from the state in which that
/// walker would come off a gentle slope.
pub fn start_params(params: &ModelParams) -> ModelParams {
    if params.slope > 0.0 {
        *params
    } else {
        ModelParams {
            slope: PASSIVE_REFERENCE_SLOPE,
            ..*params
        }
    }
}

/// Stage 1 on [`start_params`]`(params)` with the default scan, turned into the learning
/// episodes' environment ([`Stage1Result::learning_env`]).
pub fn learning_env(params: &ModelParams) -> Result<WalkerEnvConfig, ExperimentError> {
    Ok(run(&start_params(params), &Stage1Config::default())?.learning_env())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A downhill walker scans on its own slope; level ground and uphill scan on the
    /// card's slope with their other parameters, so their learning start is the card
    /// slope's.
    #[test]
    fn level_ground_starts_from_the_card_slopes_scan() {
        let card = ModelParams::default();
        assert_eq!(start_params(&card), card);
        let steeper = ModelParams {
            slope: 0.05,
            ..card
        };
        assert_eq!(start_params(&steeper), steeper);
        for slope in [0.0, -0.01] {
            let p = ModelParams { slope, ..card };
            assert_eq!(start_params(&p).slope, PASSIVE_REFERENCE_SLOPE);
        }
        let level = ModelParams { slope: 0.0, ..card };
        assert_eq!(learning_env(&level).unwrap(), learning_env(&card).unwrap());
    }
}
