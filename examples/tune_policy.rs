//! Tunes the learner whose own policy converges (issue 20): for a variant of a preset,
//! trains every seed of a set and judges the **final τ̄** (the policy mean after the last
//! episode, no selection): deterministic walk (50-step cap), spectral radius, recovery
//! from the card's four pushes, optionally the basin; plus the stochastic walking rate
//! (share of the last 40 episodes that reach the 20-step cap), the mean steps of the last
//! 40 episodes, and the evaluations' share of the simulated steps.
//!
//! ```sh
//! cargo run --release --example tune_policy -- [--preset stable] [--episodes 500] \
//!     [--seeds 0..16] [--basin 0] [--detail] [--set key=value ...]
//! ```
//!
//! `--set` takes any field of the preset's `LearnerSpec` as a dotted JSON path
//! (`learner.alpha_p=0.2`, `selection.every=20`, `trust_region.rate=0.1`,
//! `trust_region.radius=[0.1,0.02,0.1,0.1]`); a value that does not parse as JSON is
//! taken as a string. Results are deterministic by seed; the time is not.

use std::time::Instant;

use qpdw::biped_dynamics::ModelParams;
use qpdw::qpdw_experiments::learning::{self, LearnerSpec, Preset, SeedRun, TrainConfig};
use qpdw::qpdw_experiments::{stability, stage1};
use serde_json::Value;

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

/// Episodes at the end of training whose walking rate is reported.
const TAIL: usize = 40;

struct Args {
    preset: Preset,
    episodes: usize,
    seeds: Vec<u64>,
    basin: usize,
    detail: bool,
    sets: Vec<(String, Value)>,
}

fn parse_args() -> AnyResult<Args> {
    let mut a = Args {
        preset: Preset::Stable,
        episodes: 500,
        seeds: (0..16).collect(),
        basin: 0,
        detail: false,
        sets: Vec::new(),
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
            "--seeds" => {
                let v = value()?;
                let (lo, hi) = v.split_once("..").ok_or("--seeds takes a..b")?;
                a.seeds = (lo.parse()?..hi.parse()?).collect();
            }
            "--set" => {
                let v = value()?;
                let (k, x) = v.split_once('=').ok_or("--set takes key=value")?;
                let x = serde_json::from_str(x).unwrap_or(Value::String(x.into()));
                a.sets.push((k.to_string(), x));
            }
            _ => return Err(format!("unknown argument {arg}").into()),
        }
    }
    Ok(a)
}

/// The preset's spec with the `--set` overrides applied through its JSON form.
fn spec_of(preset: Preset, sets: &[(String, Value)]) -> AnyResult<LearnerSpec> {
    let mut v = serde_json::to_value(preset.spec())?;
    for (path, x) in sets {
        let mut at = &mut v;
        for key in path.split('.') {
            if at.is_null() {
                *at = Value::Object(Default::default());
            }
            at = at
                .as_object_mut()
                .ok_or(format!("{path}: not an object at {key}"))?
                .entry(key)
                .or_insert(Value::Null);
        }
        *at = x.clone();
    }
    Ok(serde_json::from_value(v)?)
}

/// Share of the last `TAIL` episodes that reached `cap`, and their mean steps.
fn tail_stats(run: &SeedRun, cap: usize) -> (f64, f64) {
    let tail = &run.episodes[run.episodes.len().saturating_sub(TAIL)..];
    let n = tail.len().max(1) as f64;
    let walked = tail.iter().filter(|e| e.steps >= cap).count() as f64;
    let steps = tail.iter().map(|e| e.steps as f64).sum::<f64>();
    (walked / n, steps / n)
}

fn cell(x: Option<f64>, digits: usize) -> String {
    x.map_or("—".into(), |v| format!("{v:.digits$}"))
}

fn main() -> AnyResult<()> {
    let args = parse_args()?;
    let params = ModelParams::default();
    let model = learning::knee_free(&params)?;
    let env = stage1::learning_env(&params)?;
    let spec = spec_of(args.preset, &args.sets)?;
    let config = TrainConfig {
        preset: args.preset,
        episodes: args.episodes,
        env,
        checkpoint_every: 0,
    };
    let start = Instant::now();
    let runs = learning::train_spec_many(&model, &spec, &config, &args.seeds)?;
    let seconds = start.elapsed().as_secs_f64();
    // Judge the final τ̄, not the selected one.
    let finals: Vec<SeedRun> = runs
        .iter()
        .map(|r| SeedRun {
            returned: r.episodes.last().map_or([0.0; 4], |e| e.mean),
            returned_episode: None,
            ..r.clone()
        })
        .collect();
    let grid = (args.basin > 0).then(|| stability::basin_grid(args.basin));
    let study = stability::study_runs(&params, &config, &finals, grid.as_ref())?;
    let selected = stability::study_runs(&params, &config, &runs, None)?;
    let cap = env.max_steps;
    let tails: Vec<(f64, f64)> = runs.iter().map(|r| tail_stats(r, cap)).collect();
    let half = tails.iter().filter(|t| t.0 >= 0.5).count();
    let mean_tail = tails.iter().map(|t| t.1).sum::<f64>() / tails.len().max(1) as f64;
    let share: Vec<f64> = runs
        .iter()
        .map(|r| r.simulated_steps.evaluation_share())
        .collect();
    let max_share = share.iter().copied().fold(0.0, f64::max);
    let total: u64 = runs.iter().map(|r| r.simulated_steps.total()).sum();
    let evals: Vec<_> = runs.iter().flat_map(|r| r.evaluations.iter()).collect();
    let with_rho: Vec<_> = evals
        .iter()
        .filter(|e| e.spectral_radius.is_some())
        .collect();
    let pushed: Vec<_> = evals.iter().filter(|e| e.pushed_steps.is_some()).collect();
    let mean_cost = |v: &[&&learning::ControllerScore]| {
        v.iter().map(|e| e.simulated_steps as f64).sum::<f64>() / v.len().max(1) as f64
    };
    println!(
        "evaluations: {} ({} pushed, mean {:.0} steps; {} with ρ, mean {:.0} steps); learning steps {}, evaluation steps {}",
        evals.len(),
        pushed.len(),
        mean_cost(&pushed),
        with_rho.len(),
        mean_cost(&with_rho),
        runs.iter().map(|r| r.simulated_steps.learning).sum::<u64>(),
        runs.iter()
            .map(|r| r.simulated_steps.evaluation)
            .sum::<u64>(),
    );
    if args.detail {
        for ((r, j), t) in runs.iter().zip(&study.rows).zip(&tails) {
            println!(
                "seed {:>3}: final τ̄ {:.3?} steps {:>2} ρ {} rec {} ({}/4) | tail {:.2} ({:.1} steps) \
                 | eval share {:.2} | selected {:.3?} at {:?} walks {} ρ {}",
                r.seed,
                j.tau,
                j.steps,
                cell(j.spectral_radius, 3),
                cell(j.mean_recovery, 2),
                j.recovered,
                t.0,
                t.1,
                r.simulated_steps.evaluation_share(),
                r.returned,
                r.returned_episode,
                selected.rows[runs.iter().position(|x| x.seed == r.seed).unwrap_or(0)].steps,
                cell(
                    selected.rows[runs.iter().position(|x| x.seed == r.seed).unwrap_or(0)]
                        .spectral_radius,
                    3
                ),
            );
        }
    }
    println!(
        "{} {} seeds × {} ep: final τ̄ walks {}/{}, median ρ {}, mean rec {}, basin {} | \
         tail ≥ half: {}/{}, mean tail steps {:.1} | eval share max {:.2}, steps {} | \
         selected walks {}/{} ρ {} rec {} | {:.1} s",
        args.preset.name(),
        args.seeds.len(),
        args.episodes,
        study.walking,
        study.rows.len(),
        cell(study.median_spectral_radius, 3),
        cell(study.mean_recovery, 2),
        cell(study.median_basin.map(|b| 100.0 * b), 1),
        half,
        runs.len(),
        mean_tail,
        max_share,
        total,
        selected.walking,
        selected.rows.len(),
        cell(selected.median_spectral_radius, 3),
        cell(selected.mean_recovery, 2),
        seconds,
    );
    Ok(())
}
