//! What a learner spends to find a stable walker: the walker steps it simulated (its
//! learning episodes and its own evaluations, [`crate::compute::learning::SimulatedSteps`]) until
//! the first controller it holds walks the 50-step cap deterministically with a gait of
//! spectral radius ρ ≤ [`STABLE_RADIUS`](crate::compute::evaluation::gait::STABLE_RADIUS). Learners are compared on this (simulation is
//! what every learner pays for) and not only on episodes: a learner that scores its
//! candidates with model-based evaluations pays for them here.
//!
//! The check "is this controller a stable walker" is the experimenter's, not the
//! learner's: it is not charged. For the actor-critic the controller it holds is τ̄ after
//! every [`CHECK_EVERY`]-th episode; for the black-box learners every candidate that
//! reaches the training step cap; for the model-based search every objective evaluation.

use biped_dynamics::Model;
use qpdw_control::{ControlVector, WalkerEnvConfig};
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::evaluation::gait::{FirstStable, is_stable_walker};
use crate::compute::learning::SeedRun;

/// The actor-critic's τ̄ is checked after every this many episodes.
pub const CHECK_EVERY: usize = 10;

/// The first τ̄ of an actor-critic run (checked after every [`CHECK_EVERY`] episodes)
/// that is a stable walker, with the steps the run had simulated by then: its learning
/// episodes and the evaluations due by that episode.
pub fn first_stable_of_run(
    model: &Model,
    env: &WalkerEnvConfig,
    run: &SeedRun,
) -> Result<Option<FirstStable>, ExperimentError> {
    let mut learning = 0u64;
    for (i, e) in run.episodes.iter().enumerate() {
        learning += e.steps as u64 + u64::from(e.failed);
        let done = i + 1;
        if done % CHECK_EVERY != 0
            || !is_stable_walker(model, env, ControlVector::from_array(e.mean)?)?
        {
            continue;
        }
        let evaluation: u64 = run
            .evaluations
            .iter()
            .filter(|s| s.episode <= done)
            .map(|s| s.simulated_steps)
            .sum();
        return Ok(Some(FirstStable {
            simulated_steps: learning + evaluation,
            episodes: done,
        }));
    }
    Ok(None)
}

/// One learner over one seed set: the cost to a stable walker per seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CostStudy {
    /// The learner's name.
    pub learner: String,
    /// Per seed, in seed order (`None`: no stable walker within the budget).
    pub per_seed: Vec<Option<FirstStable>>,
    /// Seeds that found one.
    pub found: usize,
    /// Median simulated steps over all seeds (a seed without one counts +∞; `None` when
    /// the median itself is +∞).
    pub median_simulated_steps: Option<f64>,
    /// Median episodes, likewise.
    pub median_episodes: Option<f64>,
}

impl CostStudy {
    /// Aggregates per-seed results.
    pub fn new(learner: impl Into<String>, per_seed: Vec<Option<FirstStable>>) -> CostStudy {
        let med = |f: &dyn Fn(&FirstStable) -> f64| {
            let xs: Vec<f64> = per_seed
                .iter()
                .map(|p| p.as_ref().map_or(f64::INFINITY, f))
                .collect();
            crate::infra::stats::median_with_infinity(&xs)
        };
        CostStudy {
            learner: learner.into(),
            found: per_seed.iter().filter(|p| p.is_some()).count(),
            median_simulated_steps: med(&|p| p.simulated_steps as f64),
            median_episodes: med(&|p| p.episodes as f64),
            per_seed,
        }
    }
}
