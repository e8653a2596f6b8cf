//! Regenerates the issue-10 tuning table: for each learner variant, trained on the tuning
//! seeds 0..15 and the held-out seeds 100..115, the returned controller's walking rate
//! (50-step cap), median spectral radius, mean recovery after the card's pushes (steps 10,
//! 20, 30, 40), median basin fraction, and the single-thread training time with its ratio
//! to the `recommended` preset (the cost criterion: ≤ 1.5×).
//!
//! ```sh
//! cargo run --release --example tune_learner [-- [--episodes N] [--basin N] [--variants A,B,..] [--detail]]
//! ```
//!
//! `--basin 0` skips the basin scans (the slow part: N × N starts per seed; the report's
//! grid is 60). Variants: `recommended`, `stable` (the preset), `stable-r1` (the first
//! round's), `polish` (stable + a Nelder–Mead polish on ρ), and `x:KEY=V/KEY=V..`, the
//! stable preset with changed settings (see `custom`). `--detail` prints every seed. Training runs on one thread (timed); the
//! judging runs on all threads. Results are deterministic by seed; the times are not.

use std::time::Instant;

use qpdw::biped_dynamics::ModelParams;
use qpdw::pg_rl::RestartPoint;
use qpdw::qpdw_experiments::evaluation::EvaluationConfig;
use qpdw::qpdw_experiments::learning::{self, LearnerSpec, Preset, TrainConfig};
use qpdw::qpdw_experiments::stability::{self, PresetStudy};
use qpdw::qpdw_experiments::stage1;

/// A variant of the stable preset from `key=value` pairs separated by `/` (after `x:`):
/// `alpha` (α_p), `amp`, `dur`, `knee` (learning-rate multipliers), `push`, `rec`, `rad`
/// (score weights), `sat` (ρ_s), `polish` (iterations), `pushes` (count), `every`, `patience`, `from_best` (1: restarts
/// from the best τ̄) (evaluation period).
fn custom(text: &str) -> Option<(Preset, LearnerSpec)> {
    let mut s = Preset::Stable.spec();
    for pair in text.split('/') {
        let (k, v) = pair.split_once('=')?;
        let v: f64 = v.parse().ok()?;
        let e = &mut s.evaluation;
        match k {
            "alpha" => s.learner.alpha_p = v,
            "amp" => s.learner.lr_scale[0] = v,
            "dur" => s.learner.lr_scale[1] = v,
            "knee" => {
                s.learner.lr_scale[2] = v;
                s.learner.lr_scale[3] = v;
            }
            "push" => e.pushed_weight = v,
            "rec" => e.recovery_weight = v,
            "rad" => e.radius_weight = v,
            "sat" => e.saturating_radius = v,
            "polish" => e.polish_iterations = v as usize,
            "pushes" => e.push_count = v as usize,
            "every" => s.selection.as_mut()?.every = v as u64,
            "patience" => s.selection.as_mut()?.patience = Some(v as u64),
            "from_best" => {
                s.selection.as_mut()?.restart = if v > 0.0 {
                    RestartPoint::Best
                } else {
                    RestartPoint::Initial
                }
            }
            _ => return None,
        }
    }
    Some((Preset::Stable, s))
}

/// The named variants: the presets, the first round's stable preset and the polish.
fn variant(name: &str) -> Option<(Preset, LearnerSpec)> {
    if let Some(text) = name.strip_prefix("x:") {
        return custom(text);
    }
    let stable = Preset::Stable.spec();
    Some(match name {
        "recommended" => (Preset::Recommended, Preset::Recommended.spec()),
        "stable" => (Preset::Stable, stable),
        // The first round's stable preset (measured on revision 3): α_p = 0.15, rates
        // (1, 3, 0.3, 0.3), evaluation every 20 episodes, weights 0.2 / 0.5 / 0.29 with
        // ρ_s = 0.5 and two pushes.
        "stable-r1" => custom("alpha=0.15/amp=1/knee=0.3/every=20").map(|(p, mut s)| {
            s.evaluation = EvaluationConfig::default();
            (p, s)
        })?,
        // The stable preset, then a model-based polish of the selected τ̄ (20 Nelder–Mead
        // iterations on ρ).
        "polish" => custom("polish=20")?,
        _ => return None,
    })
}

const VARIANTS: [&str; 4] = ["recommended", "stable", "stable-r1", "polish"];

fn cell(x: Option<f64>, digits: usize) -> String {
    x.map_or("—".into(), |v| format!("{v:.digits$}"))
}

/// Mean over the seeds of the steps of their last 50 training episodes (how well the
/// learner itself walks at the end, apart from the controller it returns).
fn last_steps(runs: &[learning::SeedRun]) -> f64 {
    let per: Vec<f64> = runs
        .iter()
        .map(|r| {
            let tail = &r.episodes[r.episodes.len().saturating_sub(50)..];
            tail.iter().map(|e| e.steps as f64).sum::<f64>() / tail.len().max(1) as f64
        })
        .collect();
    per.iter().sum::<f64>() / per.len().max(1) as f64
}

fn row(
    name: &str,
    seeds: &str,
    s: &PresetStudy,
    runs: &[learning::SeedRun],
    seconds: f64,
    base: Option<f64>,
) -> String {
    format!(
        "| {name} | {seeds} | {}/{} | {} | {} | {} | {:.1} | {seconds:.1} | {} |",
        s.walking,
        s.rows.len(),
        cell(s.median_spectral_radius, 3),
        cell(s.mean_recovery, 2),
        cell(s.median_basin.map(|b| 100.0 * b), 1),
        last_steps(runs),
        cell(base.map(|b| seconds / b), 2),
    )
}

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

/// The command line.
struct Args {
    episodes: usize,
    basin: usize,
    names: Vec<String>,
    detail: bool,
}

fn parse_args() -> AnyResult<Args> {
    let mut a = Args {
        episodes: 500,
        basin: 60,
        names: vec!["recommended".into(), "stable".into()],
        detail: false,
    };
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--episodes" => a.episodes = value()?.parse()?,
            "--basin" => a.basin = value()?.parse()?,
            "--detail" => a.detail = true,
            "--variants" => a.names = value()?.split(',').map(String::from).collect(),
            _ => return Err(format!("unknown argument {arg}").into()),
        }
    }
    if a.names.iter().any(|n| variant(n).is_none()) {
        return Err(format!("variants: {}", VARIANTS.join(", ")).into());
    }
    Ok(a)
}

fn main() -> AnyResult<()> {
    let args = parse_args()?;
    let (episodes, basin) = (args.episodes, args.basin);
    let params = ModelParams::default();
    let model = learning::knee_free(&params)?;
    // The start (θˢ, ωˢ) of `qpdw train` and the report: stage 1's ωˢ.
    let env = stage1::learning_env(&params)?;
    let grid = (basin > 0).then(|| stability::basin_grid(basin));
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let sets: [(&str, Vec<u64>); 2] = [
        ("0..15", (0..16).collect()),
        ("100..115", (100..116).collect()),
    ];
    println!(
        "{episodes} episodes, ωˢ = {:.1}°/s (stage 1), basin grid {basin}×{basin}; time = \
         training on one thread\n\n\
         | variant | seeds | walks 50 | median ρ | mean recovery | median basin % | training steps, last 50 | time s | × recommended |\n\
         |---|---|---|---|---|---|---|---|---|",
        env.omega0.to_degrees()
    );
    for (label, seeds) in &sets {
        let mut base = None;
        for name in &args.names {
            let (preset, spec) = variant(name).ok_or("unknown variant")?;
            let config = TrainConfig {
                preset,
                episodes,
                env,
                checkpoint_every: 0,
                ..TrainConfig::default()
            };
            let start = Instant::now();
            let runs = one.install(|| learning::train_spec_many(&model, &spec, &config, seeds))?;
            let seconds = start.elapsed().as_secs_f64();
            if name == "recommended" {
                base = Some(seconds);
            }
            let study = stability::study_runs(&params, &config, &runs, grid.as_ref())?;
            println!("{}", row(name, label, &study, &runs, seconds, base));
            if args.detail {
                print_detail(&runs, &study);
            }
            if runs.iter().any(|r| r.unpolished.is_some()) {
                let learned: Vec<_> = runs
                    .iter()
                    .map(|r| learning::SeedRun {
                        returned: r.unpolished.unwrap_or(r.returned),
                        ..r.clone()
                    })
                    .collect();
                let before = stability::study_runs(&params, &config, &learned, grid.as_ref())?;
                let name = format!("{name} (unpolished)");
                println!("{}", row(&name, label, &before, &runs, seconds, base));
            }
        }
    }
    Ok(())
}

/// One line per seed: the returned τ and how it was judged.
fn print_detail(runs: &[learning::SeedRun], study: &PresetStudy) {
    for (r, j) in runs.iter().zip(&study.rows) {
        let best = r.evaluations.iter().map(|e| e.steps).max().unwrap_or(0);
        println!(
            "    seed {}: τ = {:.3?} steps {} ρ {} recovery {} first 20-step episode {:?}, \
             best evaluation {best} steps, selected at {:?}",
            r.seed,
            r.returned,
            j.steps,
            cell(j.spectral_radius, 3),
            cell(j.mean_recovery, 2),
            j.first_success,
            j.selected_at,
        );
    }
}
