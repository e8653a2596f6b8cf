//! The report's adaptation section alone (issue 31, items 4–5), as `qpdw report`
//! computes it, on one seed set: the default learner from scratch on the item-5 slopes,
//! then the four scenarios with the fresh learners on ε = 0 and 0.06 read off those runs;
//! prints both tables and the wall time of each part (the section's cost in the report).
//!
//! ```sh
//! cargo run --release --example adaptation_section -- [FIRST_SEED] [> out.json]
//! ```
//!
//! Prints the lines on stderr and the section's results (`adaptation.json`'s entry for
//! this seed set) as one JSON object on stdout.

use std::time::Instant;

use qpdw::biped_dynamics::ModelParams;
use qpdw::qpdw_experiments::adapt::slopes::{self, SlopesConfig};
use qpdw::qpdw_experiments::adapt::{self, AdaptConfig, KnownRuns, LearnerOutcome};

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

fn cell(l: &LearnerOutcome) -> String {
    let n = l.seeds.len();
    let median = l
        .median_episodes_to_walk
        .map_or("–".into(), |m| format!("{m:.1}"));
    format!(
        "adapts {}/{n}, policy walks {}/{n}, stable gait {}/{n}, median episodes to walk {median}",
        l.adapted, l.policy_walks, l.stable_gaits
    )
}

fn main() -> AnyResult<()> {
    let first: u64 = std::env::args().nth(1).map_or(Ok(0), |s| s.parse())?;
    let seeds: Vec<u64> = (first..first + 16).collect();
    let params = ModelParams::default();
    let clock = Instant::now();
    let slopes_config = SlopesConfig {
        seeds: seeds.clone(),
        ..SlopesConfig::default()
    };
    let spec = slopes_config.validate()?;
    let (table, runs) = slopes::from_scratch_runs(&params, &slopes_config)?;
    let slopes_s = clock.elapsed().as_secs_f64();
    for r in &table.rows {
        if let Some(p) = &r.study.final_policy {
            eprintln!(
                "ε = {}: stable gaits {}/16, policy walks {}/16, median recovery {:?}",
                r.slope, p.stable_gaits, p.policy_walks, r.median_recovery
            );
        }
    }
    let known = KnownRuns::of_slopes(&runs, &spec);
    let clock = Instant::now();
    let config = AdaptConfig {
        seeds,
        ..AdaptConfig::default()
    };
    let study = adapt::run_with(&params, &config, &known)?;
    let adapt_s = clock.elapsed().as_secs_f64();
    for r in &study.scenarios {
        eprintln!("{}:", r.description);
        eprintln!("  adapting: {}", cell(&r.adapting));
        eprintln!("  fresh:    {}", cell(&r.fresh));
    }
    eprintln!(
        "wall clock on {} threads: slopes {slopes_s:.1} s, scenarios {adapt_s:.1} s",
        rayon::current_num_threads()
    );
    println!("{}", serde_json::to_string(&(&table, &study))?);
    Ok(())
}
