//! A shorter run read off a longer one: the first `n` episodes of a training run are the
//! whole of a run of `n` episodes (same seed, preset and start), because nothing in a
//! run depends on its length: the episode count only ends the loop and times the
//! checkpoints; the learner, the walker and the evaluations' schedule never see it. So
//! the report's 500-episode study of the tuning seeds reads its runs off the learning
//! section's 1000-episode runs instead of training them again.
//!
//! What the history does not record is rebuilt from what it does:
//!
//! * the evaluations and the simulated steps: those of the first `n` episodes;
//! * the returned controller with selection: the selector keeps the first candidate of
//!   the highest score (a NaN never; an equal score keeps the earlier one), so it is the
//!   first evaluation of the highest score among the first `n`. Its τ̄ is the episode's
//!   recorded mean: the candidate is τ̄ after that episode's update, and at an
//!   evaluation that improves on the best the trust region (if any) leaves τ̄ where it
//!   is (it pulls τ̄ to within its radius of the best, which is τ̄ itself). The polish,
//!   if the preset asks for one, is run again;
//! * without selection (or with no candidate): the final τ̄, the last episode's mean.
//!
//! Restarts and numerical failures are only counted over the whole run, not per
//! episode: a run that has any gives `None` here (train the short run then).

use biped_dynamics::Model;

use crate::ExperimentError;
use crate::compute::learning::{SeedRun, SimulatedSteps, TrainConfig};

/// The run of `n` episodes that `run`'s first `n` episodes are (`config` is `run`'s
/// training settings; only its environment is read, for the polish). `None`: `run` is
/// shorter than `n`, `n` is 0, or the history does not determine the shorter run
/// (restarts or numerical failures; module docs).
pub fn first_episodes(
    model: &Model,
    config: &TrainConfig,
    run: &SeedRun,
    n: usize,
) -> Result<Option<SeedRun>, ExperimentError> {
    if n == 0 || n > run.episodes.len() || run.restarts > 0 || run.numerical_failures > 0 {
        return Ok(None);
    }
    let episodes = run.episodes[..n].to_vec();
    let evaluations: Vec<_> = run
        .evaluations
        .iter()
        .copied()
        .filter(|e| e.episode <= n)
        .collect();
    let simulated_steps = SimulatedSteps {
        learning: episodes
            .iter()
            .map(|e| e.steps as u64 + u64::from(e.failed))
            .sum(),
        evaluation: evaluations.iter().map(|e| e.simulated_steps).sum(),
    };
    let spec = run.preset.spec();
    let mut best: Option<(usize, f64)> = None;
    if spec.selection.is_some() {
        for e in &evaluations {
            let better = match best {
                None => !e.score.is_nan(),
                Some((_, b)) => e.score > b,
            };
            if better {
                best = Some((e.episode, e.score));
            }
        }
    }
    let mut short = SeedRun {
        episodes,
        evaluations,
        simulated_steps,
        returned: [0.0; 4],
        returned_episode: None,
        unpolished: None,
        ..run.clone()
    };
    match best {
        Some((episode, _)) => {
            let mean = short.episodes[episode - 1].mean;
            short.returned = mean;
            short.returned_episode = Some(episode);
            let iterations = spec.evaluation.polish_iterations;
            if iterations > 0 {
                let polished = crate::compute::evaluation::polish::polish(
                    model,
                    &config.env,
                    mean,
                    iterations,
                )?;
                if polished != mean {
                    short.unpolished = Some(mean);
                    short.returned = polished;
                }
            }
        }
        None => short.returned = short.episodes[n - 1].mean,
    }
    Ok(Some(short))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::learning::{self, Preset};
    use biped_dynamics::ModelParams;

    fn trained(preset: Preset, seed: u64, episodes: usize) -> (Model, TrainConfig, SeedRun) {
        let params = ModelParams::default();
        let model = learning::knee_free(&params).unwrap();
        let config = TrainConfig {
            preset,
            episodes,
            env: crate::compute::stage1::learning_env(&params).unwrap(),
            checkpoint_every: 0,
            ..TrainConfig::default()
        };
        let run = learning::train_seed(&model, &config, seed, None, &|| {}).unwrap();
        (model, config, run)
    }

    /// The first half of a run is, bit for bit, the run of half the episodes: for a
    /// preset without selection, and for both selecting presets on a seed whose best
    /// evaluation of the whole run comes after the half (so the best of the half is
    /// found again) and, for the steered preset, whose trust region is active by then
    /// (the best of the half walks the cap: score ≥ 50).
    #[test]
    fn the_first_episodes_are_the_shorter_run() {
        for (preset, seed, full) in [
            (Preset::Recommended, 3, 120),
            (Preset::Selecting, 1, 400),
            (Preset::Stable, 2, 400),
        ] {
            let (model, config, long) = trained(preset, seed, full);
            let (_, _, short) = trained(preset, seed, full / 2);
            let read = first_episodes(&model, &config, &long, full / 2).unwrap();
            assert_eq!(read.as_ref(), Some(&short), "{preset:?} seed {seed}");
            if preset.spec().selection.is_some() {
                let half = short.returned_episode.unwrap();
                assert!(half <= full / 2);
                assert!(
                    long.returned_episode.unwrap() > full / 2,
                    "{preset:?}: the whole run's best is in the first half"
                );
                let best = short
                    .evaluations
                    .iter()
                    .find(|e| e.episode == half)
                    .unwrap();
                if preset.spec().trust_region.is_some() {
                    assert!(best.score >= 50.0, "{}", best.score);
                }
            }
        }
    }

    #[test]
    fn a_longer_prefix_than_the_run_is_refused() {
        let (model, config, run) = trained(Preset::Paper, 1, 10);
        assert_eq!(first_episodes(&model, &config, &run, 11).unwrap(), None);
        assert_eq!(first_episodes(&model, &config, &run, 0).unwrap(), None);
        let whole = first_episodes(&model, &config, &run, 10).unwrap().unwrap();
        assert_eq!(whole, run);
    }
}
