//! Regenerates the issue-10 tuning table: for each learner variant, trained on the tuning
//! seeds 0..15 and the held-out seeds 100..115, the returned controller's walking rate
//! (50-step cap), median spectral radius, mean recovery after the card's pushes (steps 10,
//! 20, 30, 40), median basin fraction, and the single-thread training time with its ratio
//! to the `recommended` preset (the cost criterion: ≤ 1.5×).
//!
//! ```sh
//! cargo run --release --example tune_learner [-- [--episodes N] [--basin N] [--variants A,B,..]]
//! ```
//!
//! `--basin 0` skips the basin scans (the slow part: N × N starts per seed; the report's
//! grid is 60). Variants: `recommended`, `stable` (the preset), and the measured
//! alternatives listed by `--variants help`. Training runs on one thread (timed); the
//! judging runs on all threads. Results are deterministic by seed; the times are not.

use std::time::Instant;

use qpdw::biped_dynamics::ModelParams;
use qpdw::qpdw_control::WalkerEnvConfig;
use qpdw::qpdw_experiments::learning::{self, EvaluationConfig, LearnerSpec, Preset, TrainConfig};
use qpdw::qpdw_experiments::stability::{self, PresetStudy};

/// The named variants: the presets and the alternatives measured against them.
fn variant(name: &str) -> Option<(Preset, LearnerSpec)> {
    let stable = Preset::Stable.spec();
    let with = |evaluation: EvaluationConfig| LearnerSpec {
        evaluation,
        ..stable.clone()
    };
    let first = EvaluationConfig::default();
    Some(match name {
        "recommended" => (Preset::Recommended, Preset::Recommended.spec()),
        "stable" => (Preset::Stable, stable.clone()),
        // The first round's stable preset: weights 0.2 / 0.5 / 0.29, ρ_s = 0.5, no polish.
        "stable-r1" => (Preset::Stable, with(first)),
        // ρ weighted more strongly and not saturating at 0.5.
        "radius" => (
            Preset::Stable,
            with(EvaluationConfig {
                pushed_weight: 0.1,
                recovery_weight: 0.3,
                radius_weight: 0.59,
                saturating_radius: 0.0,
                ..first
            }),
        ),
        // The first round's selection, then a model-based polish.
        "polish" => (
            Preset::Stable,
            with(EvaluationConfig {
                polish_iterations: 20,
                ..first
            }),
        ),
        "radius-polish" => (
            Preset::Stable,
            with(EvaluationConfig {
                pushed_weight: 0.1,
                recovery_weight: 0.3,
                radius_weight: 0.59,
                saturating_radius: 0.0,
                polish_iterations: 20,
            }),
        ),
        "hip-amp3" => (Preset::Stable, {
            let mut s = stable.clone();
            s.learner.lr_scale[0] = 3.0;
            s
        }),
        "restart100" => (Preset::Stable, {
            let mut s = stable.clone();
            if let Some(sel) = s.selection.as_mut() {
                sel.patience = Some(100);
            }
            s
        }),
        "warm" => (Preset::Stable, {
            let mut s = stable.clone();
            s.learner.policy.initial_mean = [0.5, 0.1, 0.2, 0.1];
            s
        }),
        "warm-alpha3" => (Preset::Stable, {
            let mut s = stable.clone();
            s.learner.policy.initial_mean = [0.5, 0.1, 0.2, 0.1];
            s.learner.alpha_p = 0.3;
            s
        }),
        "warm-small" => (Preset::Stable, {
            let mut s = stable.clone();
            s.learner.policy.initial_mean = [0.3, 0.05, 0.15, 0.1];
            s
        }),
        "alpha3-hip3" => (Preset::Stable, {
            let mut s = stable.clone();
            s.learner.alpha_p = 0.3;
            s.learner.lr_scale[0] = 3.0;
            s
        }),
        "alpha3" => (Preset::Stable, {
            let mut s = stable.clone();
            s.learner.alpha_p = 0.3;
            s
        }),
        _ => return None,
    })
}

const VARIANTS: [&str; 13] = [
    "warm-alpha3",
    "warm-small",
    "alpha3-hip3",
    "hip-amp3",
    "restart100",
    "warm",
    "alpha3",
    "recommended",
    "stable",
    "stable-r1",
    "radius",
    "polish",
    "radius-polish",
];

fn cell(x: Option<f64>, digits: usize) -> String {
    x.map_or("—".into(), |v| format!("{v:.digits$}"))
}

fn row(name: &str, seeds: &str, s: &PresetStudy, seconds: f64, base: Option<f64>) -> String {
    format!(
        "| {name} | {seeds} | {}/{} | {} | {} | {} | {seconds:.1} | {} |",
        s.walking,
        s.rows.len(),
        cell(s.median_spectral_radius, 3),
        cell(s.mean_recovery, 2),
        cell(s.median_basin.map(|b| 100.0 * b), 1),
        cell(base.map(|b| seconds / b), 2),
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut episodes = 500usize;
    let mut basin = 60usize;
    let mut names: Vec<String> = vec!["recommended".into(), "stable".into()];
    let mut detail = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--episodes" => episodes = value()?.parse()?,
            "--basin" => basin = value()?.parse()?,
            "--detail" => detail = true,
            "--variants" => names = value()?.split(',').map(String::from).collect(),
            _ => return Err(format!("unknown argument {a}").into()),
        }
    }
    if names.iter().any(|n| variant(n).is_none()) {
        return Err(format!("variants: {}", VARIANTS.join(", ")).into());
    }
    let params = ModelParams::default();
    let model = learning::knee_free(&params)?;
    let env = WalkerEnvConfig::default();
    let grid = (basin > 0).then(|| stability::basin_grid(basin));
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let sets: [(&str, Vec<u64>); 2] = [
        ("0..15", (0..16).collect()),
        ("100..115", (100..116).collect()),
    ];
    println!(
        "{episodes} episodes, basin grid {basin}×{basin}; time = training on one thread\n\n\
         | variant | seeds | walks 50 | median ρ | mean recovery | median basin % | time s | × recommended |\n\
         |---|---|---|---|---|---|---|---|"
    );
    for (label, seeds) in &sets {
        let mut base = None;
        for name in &names {
            let (preset, spec) = variant(name).ok_or("unknown variant")?;
            let config = TrainConfig {
                preset,
                episodes,
                env,
                checkpoint_every: 0,
            };
            let start = Instant::now();
            let runs = one.install(|| learning::train_spec_many(&model, &spec, &config, seeds))?;
            let seconds = start.elapsed().as_secs_f64();
            if name == "recommended" {
                base = Some(seconds);
            }
            let study = stability::study_runs(&params, &config, &runs, grid.as_ref())?;
            println!("{}", row(name, label, &study, seconds, base));
            if detail {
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
            if runs.iter().any(|r| r.unpolished.is_some()) {
                let learned: Vec<_> = runs
                    .iter()
                    .map(|r| learning::SeedRun {
                        returned: r.unpolished.unwrap_or(r.returned),
                        ..r.clone()
                    })
                    .collect();
                let before = stability::study_runs(&params, &config, &learned, grid.as_ref())?;
                println!(
                    "{}",
                    row(
                        &format!("{name} (unpolished)"),
                        label,
                        &before,
                        seconds,
                        base
                    )
                );
            }
        }
    }
    Ok(())
}
