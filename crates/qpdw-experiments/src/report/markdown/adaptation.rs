//! The adaptation section of results.md (issue 31, items 4–5), from its results.

use std::fmt::Write as _;

use crate::compute::adapt::curves::STEPS_SMOOTHING;
use crate::compute::adapt::outcome::WALKS_AT;
use crate::compute::adapt::{AdaptStudy, LearnerOutcome};
use crate::compute::stability::{STABLE_RECOVERY, WALKING_RATE_WINDOW};
use crate::report::{AdaptationReport, AdaptationSet};

fn opt1(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.1}"))
}

fn cells(l: &LearnerOutcome) -> String {
    let n = l.seeds.len();
    format!(
        "{}/{n} | {}/{n} | {}/{n} | {}",
        l.adapted,
        l.policy_walks,
        l.stable_gaits,
        opt1(l.median_episodes_to_walk)
    )
}

fn seeds_of(s: &AdaptationSet) -> String {
    let seeds = &s.study.config.seeds;
    match (seeds.first(), seeds.last()) {
        (Some(a), Some(b)) => format!("{} {a}..{b}", s.label),
        _ => s.label.clone(),
    }
}

fn rules(md: &mut String, study: &AdaptStudy) {
    let c = &study.config;
    let _ = writeln!(
        md,
        "## 5c. Adaptation: the walker changes (issue 31)\n\n\
         The paper learns online so that the controller adapts when the walker or its\n\
         environment changes. Here the `{preset}` learner learns on the card's walker, the walker\n\
         changes at episode {change} (0-based; a ramp: ε falls linearly over {ramp} episodes from\n\
         there, a new walker every {every} episodes), and the run goes on for {after} episodes on\n\
         the new walker (after the ramp's end). The scenarios share each seed's first\n\
         episodes bit for bit: they are trained once and branched in memory\n\
         (`learning::branch`, tested equal to the scheduled run from scratch). The *fresh*\n\
         learner is the same learner from τ̄ = 0 on the new walker for {after} episodes, from\n\
         that walker's learning start; its runs on ε = 0 and ε = 0.06 are the first {after}\n\
         episodes of the from-scratch runs below (nothing in a run depends on its length).\n\n\
         Per seed, on the new walker: *policy walks*: at least {walks} of the last\n\
         {window} episodes reach the training step cap (`walking_rate_end`, as `train --json`);\n\
         *stable gait*: the final τ̄ walks the {cap}-step cap on a periodic gait and recovers\n\
         from the card's four pushes in ≤ {rec} steps on average (as section 3 judges it);\n\
         *adapts*: both. *Episodes to walk again*: the fewest episodes k on the new walker\n\
         (≥ {window}) after which at least {walks} of the trailing {window} episodes, all on the\n\
         new walker, reach the training step cap: the run stopped there would have a walking\n\
         policy; the median is over the seeds, a seed that never walks again counting as +∞ (–: the median is +∞). The\n\
         adapting learner keeps the run's learning start and is judged from it.\n\n\
         The `adaptive` preset (the default) is `stable` whose evaluations notice a changed\n\
         walker (the best re-measured when the mean scores below what it claims) and search\n\
         for a stable gait of the new one (a model-based stability descent on the evaluation\n\
         score), and whose score credits a stable gait so that it anneals exactly on one;\n\
         the `stable` learner (the default of issue 20) on the same scenarios is in\n\
         docs/results-notes.md (\"Adaptation\").\n\n\
         Command: `qpdw adapt` (`--seed 100` for the held-out set; `--set key=value` lays a\n\
         learner option over the preset, `--scenarios steeper,level,heavy-shanks,ramp-to-level`).\n\n\
         ![adaptation](figures/adapt.svg)\n\n\
         The figure: steps per episode (moving average ±{smooth}, mean and 25–75 % band over the\n\
         seeds) of the adapting learner and of the fresh learner placed from the new walker on;\n\
         beneath, the evaluated recovery cost of τ̄ (median and band; 10: τ̄ does not walk the\n\
         cap, or a push is not recovered).\n\n\
         | scenario | seeds | adapting: adapts | policy walks | stable gait | median episodes to walk again | fresh: adapts | policy walks | stable gait | median episodes to walk |\n\
         |---|---|---|---|---|---|---|---|---|---|",
        preset = c.preset.name(),
        change = c.change_episode,
        ramp = c.ramp_episodes,
        every = crate::compute::adapt::scenario::RAMP_EVERY,
        after = c.after,
        walks = WALKS_AT,
        window = WALKING_RATE_WINDOW,
        cap = crate::compute::evaluation::EVALUATION_CAP,
        rec = STABLE_RECOVERY,
        smooth = STEPS_SMOOTHING,
    );
}

fn slopes_table(md: &mut String, a: &AdaptationReport) {
    let Some(first) = a.sets.first() else {
        return;
    };
    let _ = writeln!(
        md,
        "\n### Other slopes from scratch (issue 31, item 5)\n\n\
         The `{preset}` learner from τ̄ = 0 for {episodes} episodes on each slope, from the slope's\n\
         learning start (docs/model.md §8), judged as section 3 judges the final τ̄. Median\n\
         recovery: over the seeds, of the final τ̄'s mean recovery from the four pushes (a τ̄\n\
         that does not recover from all four counts as +∞).\n\n\
         Command: `qpdw adapt --slopes 0,0.015,0.045,0.06 --episodes {episodes}`.\n\n\
         | slope ε | seeds | start ωˢ [rad/s] | stable gaits | policy walks | median recovery [steps] |\n\
         |---|---|---|---|---|---|",
        preset = first.slopes.config.preset.name(),
        episodes = first.slopes.config.episodes,
    );
    for s in &a.sets {
        for r in &s.slopes.rows {
            let Some(p) = &r.study.final_policy else {
                continue;
            };
            let n = p.rows.len();
            let _ = writeln!(
                md,
                "| {} | {} | {:.3} | {}/{n} | {}/{n} | {} |",
                r.slope,
                seeds_of(s),
                r.start[1],
                p.stable_gaits,
                p.policy_walks,
                r.median_recovery.map_or("–".into(), |v| format!("{v:.2}")),
            );
        }
    }
}

/// The section: the rules, one row per (scenario, seed set), the figure, the slopes.
pub(super) fn section_adaptation(md: &mut String, a: &AdaptationReport) {
    let Some(first) = a.sets.first() else {
        return;
    };
    rules(md, &first.study);
    for (i, scenario) in first.study.scenarios.iter().enumerate() {
        for s in &a.sets {
            if let Some(r) = s.study.scenarios.get(i) {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} |",
                    scenario.description,
                    seeds_of(s),
                    cells(&r.adapting),
                    cells(&r.fresh),
                );
            }
        }
    }
    let _ = writeln!(
        md,
        "\nThe issue's targets (quoted): ≥ 15/16 seeds adapt after each change, with fewer\n\
         median episodes to walk again than the fresh learner; ≥ 15/16 stable gaits from\n\
         scratch on every slope below."
    );
    slopes_table(md, a);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::adapt::slopes::{SlopesConfig, from_scratch};
    use crate::compute::adapt::{AdaptConfig, run};
    use biped_dynamics::ModelParams;

    /// One row per (scenario, seed set) with both learners' counts, the figure, the
    /// commands and one row per (slope, seed set).
    #[test]
    fn the_section_has_a_row_per_scenario_and_seed_set() {
        let params = ModelParams::default();
        let set = |label: &str, first: u64| AdaptationSet {
            label: label.into(),
            study: run(
                &params,
                &AdaptConfig {
                    seeds: vec![first],
                    change_episode: 20,
                    after: WALKING_RATE_WINDOW,
                    ramp_episodes: 10,
                    ..AdaptConfig::default()
                },
            )
            .unwrap(),
            slopes: from_scratch(
                &params,
                &SlopesConfig {
                    slopes: vec![0.0, 0.06],
                    seeds: vec![first],
                    episodes: 10,
                    ..SlopesConfig::default()
                },
            )
            .unwrap(),
        };
        let report = AdaptationReport {
            sets: vec![set("tuning", 0), set("held-out", 100)],
        };
        let mut md = String::new();
        section_adaptation(&mut md, &report);
        assert!(md.contains("![adaptation](figures/adapt.svg)"));
        assert!(md.contains("`qpdw adapt`") && md.contains("`qpdw adapt --slopes"));
        let rows: Vec<&str> = md
            .lines()
            .filter(|l| l.starts_with("| ε 0.03 → 0 |"))
            .collect();
        assert_eq!(rows.len(), 2, "{md}");
        assert!(rows[1].contains("held-out 100..100"), "{}", rows[1]);
        assert_eq!(rows[0].matches("/1 |").count(), 6, "{}", rows[0]);
        let slope_rows = md.lines().filter(|l| l.starts_with("| 0.06 |")).count();
        assert_eq!(slope_rows, 2, "{md}");
    }
}
