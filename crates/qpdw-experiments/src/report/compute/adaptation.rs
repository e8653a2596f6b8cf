//! The report's adaptation section (issue 31, items 4–5): per seed set, the default
//! learner from scratch on the item-5 slopes (the study's episodes), then the four
//! scenarios, whose fresh learners on level ground and on the steeper slope are read off
//! those runs' first episodes ([`adapt::run_with`]) instead of trained again.

use biped_dynamics::ModelParams;

use super::super::{AdaptationReport, AdaptationSet, ReportConfig};
use crate::ExperimentError;
use crate::compute::adapt::slopes::{self, SlopesConfig};
use crate::compute::adapt::{self, AdaptConfig, KnownRuns};

/// The section (`None` when the config switches it off): the tuning seeds, and the
/// held-out seeds if asked.
pub(in crate::report) fn adaptation_section(
    params: &ModelParams,
    config: &ReportConfig,
) -> Result<Option<AdaptationReport>, ExperimentError> {
    if !config.adaptation {
        return Ok(None);
    }
    let mut firsts = vec![("tuning", config.base_seed)];
    if config.adaptation_held_out {
        firsts.push(("held-out", config.held_out_base));
    }
    let sets = firsts
        .into_iter()
        .map(|(label, first)| {
            let seeds: Vec<u64> = (first..first + config.seeds as u64).collect();
            adaptation_set(params, config, label, seeds)
        })
        .collect::<Result<_, _>>()?;
    Ok(Some(AdaptationReport { sets }))
}

fn adaptation_set(
    params: &ModelParams,
    config: &ReportConfig,
    label: &str,
    seeds: Vec<u64>,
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
    let study = adapt::run_with(params, &adapt_config, &known)?;
    Ok(AdaptationSet {
        label: label.to_string(),
        study,
        slopes: table,
    })
}
