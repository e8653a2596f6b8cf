//! What a learner did on the new walker ([`LearnerOutcome`]), seed by seed
//! ([`AdaptSeed`]): whether its policy walks again, whether its final τ̄ is a stable gait
//! of the new walker, and how many episodes it took to walk again
//! ([`episodes_to_walk`]).

use biped_dynamics::ModelParams;
use qpdw_control::{ControlVector, WalkerEnvConfig};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::learning::SeedRun;
use crate::compute::stability::{self, ReturnedController, WALKING_RATE_WINDOW};
use crate::infra::stats;

/// Walking rate of the trailing window at which a policy walks (train --json's
/// `walking_rate_end` ≥ this).
pub const WALKS_AT: f64 = 0.5;

/// One seed on the new walker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdaptSeed {
    /// The seed.
    pub seed: u64,
    /// Share of the run's last [`WALKING_RATE_WINDOW`] episodes that reached the step
    /// cap (train --json's `walking_rate_end`).
    pub walking_rate_end: f64,
    /// `walking_rate_end` ≥ [`WALKS_AT`].
    pub policy_walks: bool,
    /// Episodes on the new walker until the policy walked again ([`episodes_to_walk`];
    /// `None`: not within the run).
    pub episodes_to_walk: Option<usize>,
    /// The final τ̄ (the policy mean after the last episode) judged on the new walker as
    /// `qpdw train --json` and the stability study judge a controller (50-step walk,
    /// attractor, the card's four pushes); the τ̄ alone: the row's fields about the run
    /// that learned it (`selected_at`, `restarts`, …) are left empty.
    pub final_policy: ReturnedController,
    /// The final τ̄ is a stable gait ([`ReturnedController::is_stable_gait`]).
    pub stable_gait: bool,
    /// Both: the policy walks and its final τ̄ is a stable gait (the "adapts").
    pub adapted: bool,
}

/// One learner (adapting, or fresh) over every seed of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearnerOutcome {
    /// One row per seed, in seed order.
    pub seeds: Vec<AdaptSeed>,
    /// Seeds whose policy walks at the end.
    pub policy_walks: usize,
    /// Seeds whose final τ̄ is a stable gait of the new walker.
    pub stable_gaits: usize,
    /// Seeds with both.
    pub adapted: usize,
    /// Seeds whose policy walked again within the run ([`episodes_to_walk`] is some).
    pub walked_again: usize,
    /// Median over the seeds of the episodes to walk again (a seed that did not counts
    /// as +∞; `None` when the median is +∞).
    pub median_episodes_to_walk: Option<f64>,
}

/// The episodes on the new walker until the policy walks again: the fewest `k ≥`
/// [`WALKING_RATE_WINDOW`] such that of the episodes `from + k − W .. from + k` (the
/// trailing window of W episodes, all on the new walker) at least [`WALKS_AT`] reached
/// `cap` steps, i.e. a run stopped after `from + k` episodes would have `walking_rate_end`
/// ≥ 0.5. `None`: no such `k` within the run.
pub fn episodes_to_walk(run: &SeedRun, from: usize, cap: usize) -> Option<usize> {
    let w = WALKING_RATE_WINDOW;
    let walked: Vec<bool> = run
        .episodes
        .get(from..)?
        .iter()
        .map(|e| e.steps >= cap)
        .collect();
    let need = (WALKS_AT * w as f64).ceil() as usize;
    let mut count = walked.iter().take(w).filter(|&&b| b).count();
    if walked.len() < w {
        return None;
    }
    if count >= need {
        return Some(w);
    }
    for k in w..walked.len() {
        count += usize::from(walked[k]);
        count -= usize::from(walked[k - w]);
        if count >= need {
            return Some(k + 1);
        }
    }
    None
}

/// The outcome of `runs` on the new walker `params`: each run's final τ̄ judged from
/// `env`'s start, its tail and its episodes to walk again from episode `from` (in
/// parallel, seed order kept).
pub fn outcome(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    runs: &[SeedRun],
    from: usize,
) -> Result<LearnerOutcome, ExperimentError> {
    let cap = env.max_steps;
    let seeds = runs
        .par_iter()
        .map(|r| {
            let tau = r.mean_after(r.episodes.len()).unwrap_or([0.0; 4]);
            // The τ̄ alone (no run: the row's run fields, which a run cut to its first
            // episodes would not keep, stay empty), with the seed.
            let judged = ReturnedController {
                seed: r.seed,
                ..stability::judge(params, env, ControlVector::from_array(tau)?, None, None)?
            };
            let rate = stability::walking_rate_end(r, cap);
            let stable = judged.is_stable_gait();
            Ok(AdaptSeed {
                seed: r.seed,
                walking_rate_end: rate,
                policy_walks: rate >= WALKS_AT,
                episodes_to_walk: episodes_to_walk(r, from, cap),
                final_policy: judged,
                stable_gait: stable,
                adapted: rate >= WALKS_AT && stable,
            })
        })
        .collect::<Result<Vec<_>, ExperimentError>>()?;
    let to_walk: Vec<f64> = seeds
        .iter()
        .map(|s| s.episodes_to_walk.map_or(f64::INFINITY, |k| k as f64))
        .collect();
    Ok(LearnerOutcome {
        policy_walks: seeds.iter().filter(|s| s.policy_walks).count(),
        stable_gaits: seeds.iter().filter(|s| s.stable_gait).count(),
        adapted: seeds.iter().filter(|s| s.adapted).count(),
        walked_again: seeds
            .iter()
            .filter(|s| s.episodes_to_walk.is_some())
            .count(),
        median_episodes_to_walk: stats::median_with_infinity(&to_walk),
        seeds,
    })
}

/// `run` cut to its first `n` episodes (the history of a run of `n` episodes: nothing in
/// a run depends on its length, [`stability::prefix`]): its episodes and evaluations, all
/// that [`outcome`] and the curves read (its totals, such as the simulated steps, are
/// the longer run's).
pub fn first_episodes(run: &SeedRun, n: usize) -> SeedRun {
    let mut short = run.clone();
    short.episodes.truncate(n);
    short.evaluations.retain(|e| e.episode <= n);
    short
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::learning::{EpisodeStat, Preset};

    fn run_of(steps: &[usize]) -> SeedRun {
        SeedRun {
            episodes: steps
                .iter()
                .enumerate()
                .map(|(i, &s)| EpisodeStat {
                    episode: i,
                    steps: s,
                    total_reward: 0.0,
                    distance: 0.0,
                    stumbles: 0,
                    failed: s < 20,
                    mean: [0.0; 4],
                    sigma: [0.0; 4],
                })
                .collect(),
            ..SeedRun::fresh(0, Preset::Stable, steps.len())
        }
    }

    #[test]
    fn episodes_to_walk_is_the_first_trailing_window_at_half() {
        let w = WALKING_RATE_WINDOW;
        // 100 walking episodes before the change do not count; after it, 30 falls then
        // walks: the window ending at the k-th episode after the change holds k − 30
        // walks, which is w/2 at k = 30 + w/2.
        let mut steps = vec![20; 100];
        steps.extend(vec![3; 30]);
        steps.extend(vec![20; 100]);
        let r = run_of(&steps);
        assert_eq!(episodes_to_walk(&r, 100, 20), Some(30 + w / 2));
        // A policy that never stops walking needs one whole window.
        assert_eq!(episodes_to_walk(&r, 0, 20), Some(w));
        // Never, and too short a run.
        assert_eq!(episodes_to_walk(&run_of(&[5; 200]), 0, 20), None);
        assert_eq!(episodes_to_walk(&run_of(&[20; 10]), 0, 20), None);
        assert_eq!(episodes_to_walk(&r, 10_000, 20), None);
    }

    #[test]
    fn the_trailing_rule_agrees_with_walking_rate_end() {
        // Stopped at from + k, the run's walking_rate_end reaches 0.5 first at k.
        let steps: Vec<usize> = (0..300)
            .map(|i| if (i * 7) % 11 < 6 { 20 } else { 2 })
            .collect();
        let r = run_of(&steps);
        let k = episodes_to_walk(&r, 50, 20).unwrap();
        let cut = |n| stability::walking_rate_end(&first_episodes(&r, n), 20);
        assert!(cut(50 + k) >= WALKS_AT);
        assert!((WALKING_RATE_WINDOW + 50..50 + k).all(|n| cut(n) < WALKS_AT));
    }
}
