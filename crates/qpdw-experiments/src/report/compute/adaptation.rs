//! The report's adaptation section (issue 31, items 4–5): per seed set, the default
//! learner from scratch on the item-5 slopes (the study's episodes), then the four
//! scenarios, whose fresh learners on level ground and on the steeper slope are read off
//! those runs' first episodes ([`adapt::run_reusing`]) instead of trained again; on both
//! seed sets the runs before the change are the branches the learning section's runs of
//! the same learner kept ([`learning_branch`]).

use biped_dynamics::ModelParams;

use super::super::{AdaptationReport, AdaptationSet, ReportConfig};
use super::phases::LearningBranch;
use crate::ExperimentError;
use crate::compute::adapt::slopes::{self, SlopesConfig};
use crate::compute::adapt::{self, AdaptConfig, Branches, KnownRuns};

/// The branch the learning section's runs keep for the scenarios: the scenarios'
/// learner after the episodes they share (`None` without the section, without that
/// learner among the report's presets, or with nothing shared within the learning runs).
pub(super) fn learning_branch(config: &ReportConfig) -> Option<LearningBranch> {
    let scenarios = AdaptConfig::default();
    let episodes = scenarios.shared_episodes();
    (config.adaptation
        && config.presets.contains(&scenarios.preset)
        && scenarios.overrides.is_empty()
        && (1..=config.episodes).contains(&episodes))
    .then_some(LearningBranch {
        preset: scenarios.preset,
        episodes,
    })
}

/// The section (`None` when the config switches it off): the tuning seeds, and the
/// held-out seeds if asked, each from `branches` (the learning runs' [`learning_branch`]
/// of that set, if given).
pub(in crate::report) fn adaptation_section(
    params: &ModelParams,
    config: &ReportConfig,
    branches: [Option<Branches>; 2],
) -> Result<Option<AdaptationReport>, ExperimentError> {
    if !config.adaptation {
        return Ok(None);
    }
    let [tuning, held_out] = branches;
    let mut firsts = vec![("tuning", config.base_seed, tuning)];
    if config.adaptation_held_out {
        firsts.push(("held-out", config.held_out_base, held_out));
    }
    let sets = firsts
        .into_iter()
        .map(|(label, first, branches)| {
            let seeds: Vec<u64> = (first..first + config.seeds as u64).collect();
            adaptation_set(params, config, label, seeds, branches)
        })
        .collect::<Result<_, _>>()?;
    Ok(Some(AdaptationReport { sets }))
}

fn adaptation_set(
    params: &ModelParams,
    config: &ReportConfig,
    label: &str,
    seeds: Vec<u64>,
    branches: Option<Branches>,
) -> Result<AdaptationSet, ExperimentError> {
    let slopes_config = SlopesConfig {
        seeds: seeds.clone(),
        episodes: config.study_episodes,
        ..SlopesConfig::default()
    };
    let spec = slopes_config.validate()?;
    let (table, runs) = slopes::from_scratch_runs(params, &slopes_config)?;
    let known = KnownRuns::of_slopes(&runs, &spec);
    let adapt_config = AdaptConfig {
        seeds,
        ..AdaptConfig::default()
    };
    let study = adapt::run_reusing(params, &adapt_config, &known, branches)?;
    Ok(AdaptationSet {
        label: label.to_string(),
        study,
        slopes: table,
    })
}
