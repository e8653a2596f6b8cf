//! Tunes the learner whose own policy converges (issue 20): for a variant of a preset,
//! trains every seed of a set and judges the **final τ̄** (the policy mean after the last
//! episode, no selection): deterministic walk (50-step cap), spectral radius, recovery
//! from the card's four pushes, optionally the basin; plus the stochastic walking rate
//! (share of the last 40 episodes that reach the 20-step cap), the mean steps of the last
//! 40 episodes, and the evaluations' share of the simulated steps. The judging is the
//! report's (`stability::study_runs` and its `final_policy`).
//!
//! ```sh
//! cargo run --release --example tune_policy -- [--preset adaptive] [--episodes 500] \
//!     [--seeds 0..16] [--slope 0.03] [--basin 0] [--detail] [--set key=value ...] \
//!     [--schedule FILE]
//! ```
//!
//! `--schedule FILE` trains on a walker schedule (the JSON of `qpdw train --schedule`)
//! and judges the τ̄ on the walker of its last phase.
//!
//! `--set` takes any field of the preset's `LearnerSpec` as a dotted JSON path
//! (`learner.alpha_p=0.2`, `selection.every=20`, `trust_region.rate=0.1`,
//! `trust_region.radius=[0.1,0.02,0.1,0.1]`); a value that does not parse as JSON is
//! taken as a string. Results are deterministic by seed; the time is not.

use std::time::Instant;

use qpdw::biped_dynamics::ModelParams;
use qpdw::qpdw_experiments::learning::overrides::{SpecOverride, with_overrides};
use qpdw::qpdw_experiments::learning::{self, Preset, SeedRun, TrainConfig};
use qpdw::qpdw_experiments::{evaluation, stability, stage1, stats};

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

struct Args {
    preset: Preset,
    episodes: usize,
    seeds: Vec<u64>,
    basin: usize,
    detail: bool,
    slope: Option<f64>,
    sets: Vec<SpecOverride>,
    schedule: Option<learning::Schedule>,
}

fn parse_args() -> AnyResult<Args> {
    let mut a = Args {
        preset: Preset::default(),
        episodes: 500,
        seeds: (0..16).collect(),
        basin: 0,
        detail: false,
        slope: None,
        sets: Vec::new(),
        schedule: None,
    };
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--preset" => {
                let v = value()?;
                a.preset = Preset::from_name(&v).ok_or(format!("unknown preset {v}"))?;
            }
            "--episodes" => a.episodes = value()?.parse()?,
            "--basin" => a.basin = value()?.parse()?,
            "--detail" => a.detail = true,
            "--slope" => a.slope = Some(value()?.parse()?),
            "--schedule" => {
                let text = std::fs::read_to_string(value()?)?;
                a.schedule = Some(learning::Schedule::from_json_str(&text)?);
            }
            "--seeds" => {
                let v = value()?;
                let (lo, hi) = v.split_once("..").ok_or("--seeds takes a..b")?;
                a.seeds = (lo.parse()?..hi.parse()?).collect();
            }
            "--set" => {
                a.sets.push(SpecOverride::parse(&value()?)?);
            }
            _ => return Err(format!("unknown argument {arg}").into()),
        }
    }
    Ok(a)
}

/// The evaluations' cost: how many, how many with a pushed walk and a spectral radius,
/// their mean steps, and the learning and evaluation totals.
fn print_costs(runs: &[SeedRun]) {
    let evals: Vec<_> = runs.iter().flat_map(|r| r.evaluations.iter()).collect();
    let mean_cost = |pick: &dyn Fn(&evaluation::ControllerScore) -> bool| {
        let v: Vec<f64> = evals
            .iter()
            .filter(|e| pick(e))
            .map(|e| e.simulated_steps as f64)
            .collect();
        // (+ 0.0: an empty sum is −0.)
        (v.len(), v.iter().sum::<f64>() / v.len().max(1) as f64 + 0.0)
    };
    let (pushed, pushed_cost) = mean_cost(&|e| e.pushed_steps.is_some());
    let (rho, rho_cost) = mean_cost(&|e| e.spectral_radius.is_some());
    let learning: u64 = runs.iter().map(|r| r.simulated_steps.learning).sum();
    let evaluation: u64 = runs.iter().map(|r| r.simulated_steps.evaluation).sum();
    println!(
        "evaluations: {} ({pushed} pushed, mean {pushed_cost:.0} steps; {rho} with ρ, mean \
         {rho_cost:.0} steps); learning steps {learning}, evaluation steps {evaluation} ({:.1} %)",
        evals.len(),
        100.0 * evaluation as f64 / (learning + evaluation).max(1) as f64,
    );
}

fn cell(x: Option<f64>, digits: usize) -> String {
    x.map_or("—".into(), |v| format!("{v:.digits$}"))
}

fn main() -> AnyResult<()> {
    let args = parse_args()?;
    let params = ModelParams {
        slope: args.slope.unwrap_or(ModelParams::default().slope),
        ..ModelParams::default()
    };
    let model = learning::knee_free(&params)?;
    let env = stage1::learning_env(&params)?;
    let spec = with_overrides(&args.preset.spec(), &args.sets)?;
    let config = TrainConfig {
        preset: args.preset,
        episodes: args.episodes,
        env,
        checkpoint_every: 0,
        schedule: args.schedule.clone(),
        ..TrainConfig::default()
    };
    // A scheduled run is judged on the walker of its last phase.
    let params = *config.walkers(&model)?.last().params();
    let start = Instant::now();
    let runs = learning::train_spec_many(&model, &spec, &config, &args.seeds)?;
    let seconds = start.elapsed().as_secs_f64();
    let grid = (args.basin > 0).then(|| stability::basin_grid(args.basin));
    // The study judges the returned controller and, in `final_policy`, the final τ̄.
    let study = stability::study_runs(&params, &config, &runs, grid.as_ref())?;
    let policy = study
        .final_policy
        .as_ref()
        .ok_or("the study judged no final τ̄")?;
    print_costs(&runs);
    if args.detail {
        for ((r, j), (ret, rate)) in runs
            .iter()
            .zip(&policy.rows)
            .zip(study.rows.iter().zip(&policy.walking_rate_end))
        {
            println!(
                "seed {:>3}: final τ̄ {:.3?} steps {:>2} {} ρ {} rec {} ({}/4) c_mt {} v {} | walking \
                 rate {rate:.2} | eval share {:.2} | returned {:.3?} at {:?} walks {} ρ {}",
                r.seed,
                j.tau,
                j.steps,
                j.attractor.label(),
                cell(j.spectral_radius, 3),
                cell(j.mean_recovery, 2),
                j.recovered,
                cell(j.c_mt, 3),
                cell(j.speed, 2),
                r.simulated_steps.evaluation_share(),
                ret.tau,
                ret.selected_at,
                ret.steps,
                cell(ret.spectral_radius, 3),
            );
        }
    }
    // 95 % Wilson intervals of the two counts the issues' targets are stated in: a
    // count of 16 seeds carries about ±5 of trajectory noise (docs/results-notes.md).
    let interval = |k: usize| {
        stats::wilson_interval(k, runs.len(), stats::Z95).map_or("—".into(), |(lo, hi)| {
            format!("{:.0}–{:.0} %", 100.0 * lo, 100.0 * hi)
        })
    };
    println!(
        "95 % Wilson intervals: final τ̄ a stable gait {}/{} ({}), policy walks {}/{} ({})",
        policy.stable_gaits,
        runs.len(),
        interval(policy.stable_gaits),
        policy.policy_walks,
        runs.len(),
        interval(policy.policy_walks),
    );
    let max_share = runs
        .iter()
        .map(|r| r.simulated_steps.evaluation_share())
        .fold(0.0, f64::max);
    println!(
        "{} {} seeds × {} ep: final τ̄ walks {}/{} (periodic {}, stable gaits {}), median ρ {}, \
         mean rec {}, basin {}, c_mt {} at {} m/s | policy walks {}/{}, mean tail steps {:.1} | eval share max \
         {:.2} | returned walks {}/{} (stable gaits {}) ρ {} rec {} | {:.1} s",
        args.preset.name(),
        args.seeds.len(),
        args.episodes,
        policy.walking,
        policy.rows.len(),
        policy.periodic,
        policy.stable_gaits,
        cell(policy.median_spectral_radius, 3),
        cell(policy.mean_recovery, 2),
        cell(policy.median_basin.map(|b| 100.0 * b), 1),
        cell(policy.median_c_mt, 3),
        cell(policy.median_speed, 2),
        policy.policy_walks,
        runs.len(),
        policy.mean_tail_steps,
        max_share,
        study.walking,
        study.rows.len(),
        study.stable_gaits,
        cell(study.median_spectral_radius, 3),
        cell(study.mean_recovery, 2),
        seconds,
    );
    Ok(())
}
