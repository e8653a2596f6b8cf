//! `qpdw adapt`: adaptation to a changed walker (issue 31, item 4), or with `--slopes`
//! the learner from scratch on other slopes (item 5).

use std::fmt::Write as _;

use anyhow::Result;
use biped_dynamics::ModelParams;
use qpdw_experiments::adapt::slopes::SlopesConfig;
use qpdw_experiments::adapt::{AdaptConfig, LearnerOutcome, Scenario};
use qpdw_experiments::figures::Outputs;
use qpdw_experiments::learning::overrides::SpecOverride;
use qpdw_experiments::{ExperimentError, commands, limits};

use crate::args::{AdaptArgs, Cli};

fn scenario(name: &str) -> Result<Scenario> {
    Scenario::from_name(name).ok_or_else(|| {
        ExperimentError::Config {
            field: "scenarios",
            reason: format!(
                "unknown scenario `{name}` (one of: {})",
                Scenario::ALL.map(|s| s.name()).join(", ")
            ),
        }
        .into()
    })
}

fn opt(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.1}"))
}

fn line(who: &str, l: &LearnerOutcome) -> String {
    let n = l.seeds.len();
    format!(
        "{who}: adapts {}/{n} (policy walks {}/{n}, stable gait {}/{n}), walked again {}/{n}, \
         median episodes to walk {}",
        l.adapted,
        l.policy_walks,
        l.stable_gaits,
        l.walked_again,
        opt(l.median_episodes_to_walk),
    )
}

/// Runs the scenarios (or the slopes) and prints a line per learner, or one JSON object.
pub(crate) fn adapt(
    cli: &Cli,
    params: &ModelParams,
    out: &Outputs,
    a: &AdaptArgs,
    o: &mut String,
) -> Result<()> {
    let preset = super::preset(&a.preset)?;
    let overrides = a
        .sets
        .iter()
        .map(|s| SpecOverride::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    let seeds = limits::seed_range(cli.seed, a.seeds)?;
    if let Some(slopes) = &a.slopes {
        let config = SlopesConfig {
            slopes: slopes.clone(),
            seeds,
            episodes: a.episodes,
            preset,
            overrides,
        };
        let table = commands::adapt_slopes(params, &config, out)?;
        if a.json {
            writeln!(o, "{}", serde_json::to_string(&table)?)?;
            return Ok(());
        }
        for r in &table.rows {
            let Some(p) = &r.study.final_policy else {
                continue;
            };
            let n = p.rows.len();
            writeln!(
                o,
                "ε = {}: stable gaits {}/{n}, policy walks {}/{n}, median recovery {}",
                r.slope,
                p.stable_gaits,
                p.policy_walks,
                r.median_recovery
                    .map_or("–".into(), |v| format!("{v:.2} steps")),
            )?;
        }
        return Ok(());
    }
    let defaults = AdaptConfig::default();
    let config = AdaptConfig {
        scenarios: match &a.scenarios {
            Some(names) => names.iter().map(|n| scenario(n)).collect::<Result<_>>()?,
            None => defaults.scenarios,
        },
        seeds,
        change_episode: a.change_episode,
        after: a.after,
        ramp_episodes: a.ramp_episodes,
        preset,
        overrides,
    };
    let study = commands::adapt(params, &config, out)?;
    if a.json {
        writeln!(o, "{}", serde_json::to_string(&study)?)?;
        return Ok(());
    }
    for r in &study.scenarios {
        writeln!(o, "{} ({}):", r.description, r.scenario.name())?;
        writeln!(o, "  {}", line("adapting", &r.adapting))?;
        writeln!(o, "  {}", line("fresh", &r.fresh))?;
    }
    Ok(())
}
