//! The accuracy of learning episodes (issue 33): a study of the training accuracy
//! (`--accuracy training`) against the model's, from two `qpdw train --json` outputs of
//! the same preset, seeds and episodes, and the black-box learners at either accuracy.
//!
//! ```sh
//! # Two runs of the same seeds, one per accuracy:
//! qpdw --threads 2 train --preset stable --seed 0 --seeds 16 --episodes 1000 \
//!     --checkpoint-every 0 --json --accuracy default > model.json
//! qpdw --threads 2 train --preset stable --seed 0 --seeds 16 --episodes 1000 \
//!     --checkpoint-every 0 --json --accuracy training > training.json
//! # Per seed and summed up: the policy's walking, the returned controller's and the final
//! # τ̄'s judgement (the final τ̄ judged here, at the model's accuracy), the distance of
//! # the two runs' τ, the steps simulated:
//! target/release/examples/accuracy_study compare model.json training.json
//! # (optionally two labels for the rows after the files, default `model training`)
//! # The report's three black-box learners on N seeds from SEED, EPISODES episodes each,
//! # at ACCURACY (default: the model's, or training), as JSON (one study per learner):
//! target/release/examples/accuracy_study black-box SEED N EPISODES ACCURACY > bb.json
//! target/release/examples/accuracy_study compare-black-box bb-model.json bb-training.json
//! # Where the accuracies part: M fixed τ per seed drawn uniformly within ±H of the box
//! # width around each run's final τ̄, each walked 20 steps (an episode's cap) from the
//! # learning start at both accuracies; counts the τ whose step counts or outcomes differ
//! # and the largest |Δθ_n| of those that agree:
//! target/release/examples/accuracy_study diagnose training.json 200 0.05
//! ```
//!
//! Judgements are at the model's accuracy whatever the episodes' accuracy, as in
//! `qpdw train --json` and the report.

use std::error::Error;

use qpdw::biped_dynamics::{Accuracy, ModelParams, SimOptions, Variant};
use qpdw::qpdw_control::{ControlVector, WalkerEnvConfig, WalkingEpisode};
use qpdw::qpdw_experiments::baselines::{self, BlackBox, BlackBoxStudy};
use qpdw::qpdw_experiments::evaluation::EVALUATION_CAP;
use qpdw::qpdw_experiments::evaluation::polish::{SEARCH_BOX, clamp_box};
use qpdw::qpdw_experiments::stability::{self, STABLE_RECOVERY, TrainReport, TrainSeed};
use qpdw::qpdw_experiments::{stage1, stats};

type Res<T> = Result<T, Box<dyn Error>>;

/// What the study reads of one seed's run: the policy, both τ's judgements, the steps.
#[derive(Clone, Copy, Debug)]
struct Seed {
    policy_walks: bool,
    walking_rate_end: f64,
    returned_stable: bool,
    returned_rho: Option<f64>,
    returned_recovery: Option<f64>,
    final_stable: bool,
    final_walks: bool,
    final_rho: Option<f64>,
    final_recovery: Option<f64>,
    steps: u64,
    evaluation_steps: u64,
}

fn read_report(path: &str) -> Res<TrainReport> {
    Ok(serde_json::from_str(&std::fs::read_to_string(path)?)?)
}

/// One seed of a `train --json` output, its final τ̄ judged at the model's accuracy.
fn seed(params: &ModelParams, env: &WalkerEnvConfig, s: &TrainSeed) -> Res<Seed> {
    let final_tau = ControlVector::from_array(s.final_tau)?;
    let judged = stability::judge(params, env, final_tau, None, None)?;
    let periodic = s.attractor.kind == qpdw::gait_analysis::AttractorKind::Periodic;
    Ok(Seed {
        policy_walks: s.walking_rate_end >= 0.5,
        walking_rate_end: s.walking_rate_end,
        returned_stable: s.steps >= EVALUATION_CAP
            && periodic
            && s.recovery.is_some_and(|r| r <= STABLE_RECOVERY),
        returned_rho: s.spectral_radius,
        returned_recovery: s.recovery,
        final_stable: judged.is_stable_gait(),
        final_walks: judged.steps >= EVALUATION_CAP,
        final_rho: judged.spectral_radius,
        final_recovery: judged.recovery_all,
        steps: s.simulated_steps.total(),
        evaluation_steps: s.simulated_steps.evaluation,
    })
}

fn euclid(a: [f64; 4], b: [f64; 4]) -> f64 {
    a.iter()
        .zip(&b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("–".into(), |v| format!("{v:.digits$}"))
}

fn median_inf(xs: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Vec<f64> = xs.map(|x| x.unwrap_or(f64::INFINITY)).collect();
    stats::median_with_infinity(&v)
}

fn median_some(xs: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Vec<f64> = xs.flatten().collect();
    stats::median(&v)
}

fn summary_row(label: &str, rows: &[Seed]) -> String {
    let n = rows.len();
    let count = |f: fn(&Seed) -> bool| rows.iter().filter(|s| f(s)).count();
    let steps: Vec<f64> = rows.iter().map(|s| s.steps as f64).collect();
    let eval: Vec<f64> = rows.iter().map(|s| s.evaluation_steps as f64).collect();
    let rate: Vec<f64> = rows.iter().map(|s| s.walking_rate_end).collect();
    format!(
        "| {label} | {}/{n} | {:.3} | {}/{n} | {} | {} | {}/{n} | {}/{n} | {} | {} | {:.0} | {:.0} |",
        count(|s| s.policy_walks),
        stats::mean(&rate).unwrap_or(0.0),
        count(|s| s.returned_stable),
        opt(median_inf(rows.iter().map(|s| s.returned_rho)), 3),
        opt(median_some(rows.iter().map(|s| s.returned_recovery)), 2),
        count(|s| s.final_walks),
        count(|s| s.final_stable),
        opt(median_inf(rows.iter().map(|s| s.final_rho)), 3),
        opt(median_some(rows.iter().map(|s| s.final_recovery)), 2),
        stats::median(&steps).unwrap_or(0.0),
        stats::median(&eval).unwrap_or(0.0),
    )
}

fn compare(model_path: &str, training_path: &str, labels: [&str; 2]) -> Res<()> {
    let (a, b) = (read_report(model_path)?, read_report(training_path)?);
    if a.preset != b.preset || a.episodes != b.episodes || a.seeds.len() != b.seeds.len() {
        return Err("the two runs differ in preset, episodes or seeds".into());
    }
    let params = ModelParams::default();
    let env = stage1::learning_env(&params)?;
    let judge = |r: &TrainReport| -> Res<Vec<Seed>> {
        r.seeds.iter().map(|s| seed(&params, &env, s)).collect()
    };
    let (ja, jb) = (judge(&a)?, judge(&b)?);
    println!(
        "# `{}`, {} episodes, seeds {}..{} ({} / {})\n",
        a.preset,
        a.episodes,
        a.seeds[0].seed,
        a.seeds[a.seeds.len() - 1].seed,
        labels[0],
        labels[1],
    );
    println!(
        "| seed | walking_rate_end | returned stable | returned ρ | returned recovery | final τ̄ stable | final ρ | final recovery | ‖Δ final τ̄‖ | ‖Δ returned τ‖ | steps |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let yn = |x: bool| if x { "yes" } else { "no" };
    let mut final_dist = Vec::new();
    let mut returned_dist = Vec::new();
    for ((sa, sb), (x, y)) in a.seeds.iter().zip(&b.seeds).zip(ja.iter().zip(&jb)) {
        if sa.seed != sb.seed {
            return Err("the two runs' seeds differ".into());
        }
        let (df, dr) = (euclid(sa.final_tau, sb.final_tau), euclid(sa.tau, sb.tau));
        final_dist.push(df);
        returned_dist.push(dr);
        println!(
            "| {} | {:.3} / {:.3} | {} / {} | {} / {} | {} / {} | {} / {} | {} / {} | {} / {} | {df:.3} | {dr:.3} | {} / {} |",
            sa.seed,
            x.walking_rate_end,
            y.walking_rate_end,
            yn(x.returned_stable),
            yn(y.returned_stable),
            opt(x.returned_rho, 3),
            opt(y.returned_rho, 3),
            opt(x.returned_recovery, 2),
            opt(y.returned_recovery, 2),
            yn(x.final_stable),
            yn(y.final_stable),
            opt(x.final_rho, 3),
            opt(y.final_rho, 3),
            opt(x.final_recovery, 2),
            opt(y.final_recovery, 2),
            x.steps,
            y.steps,
        );
    }
    println!(
        "\n| accuracy | policy walks | mean walking_rate_end | returned stable gait | median returned ρ | median returned recovery | final τ̄ walks 50 | final τ̄ stable gait | median final ρ | median final recovery | median steps | median evaluation steps |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    println!("{}", summary_row(labels[0], &ja));
    println!("{}", summary_row(labels[1], &jb));
    let q = |v: &[f64]| {
        stats::quantiles(v, &[0.0, 0.25, 0.5, 0.75, 1.0])
            .map(|q| {
                format!(
                    "{:.3} / {:.3} / {:.3} / {:.3} / {:.3}",
                    q[0], q[1], q[2], q[3], q[4]
                )
            })
            .unwrap_or_default()
    };
    println!(
        "\n‖Δ final τ̄‖ (min / q1 / median / q3 / max): {}",
        q(&final_dist)
    );
    println!(
        "‖Δ returned τ‖ (min / q1 / median / q3 / max): {}",
        q(&returned_dist)
    );
    let total = |j: &[Seed]| j.iter().map(|s| s.steps).sum::<u64>();
    println!(
        "steps simulated, all seeds: {} / {} ({:+.1} %)",
        total(&ja),
        total(&jb),
        100.0 * (total(&jb) as f64 / total(&ja) as f64 - 1.0)
    );
    Ok(())
}

fn black_box(seed: u64, n: u64, episodes: usize, accuracy: &str) -> Res<()> {
    let accuracy = match accuracy {
        "model" | "default" => Accuracy::Default,
        "training" => Accuracy::Training,
        other => return Err(format!("accuracy {other:?}: model or training").into()),
    };
    let params = ModelParams::default();
    let env = WalkerEnvConfig {
        accuracy,
        ..stage1::learning_env(&params)?
    };
    let seeds: Vec<u64> = (seed..seed + n).collect();
    let studies = BlackBox::ALL
        .iter()
        .map(|&l| baselines::study_black_box(&params, &env, l, &seeds, episodes))
        .collect::<Result<Vec<_>, _>>()?;
    println!("{}", serde_json::to_string(&studies)?);
    Ok(())
}

fn compare_black_box(model_path: &str, training_path: &str) -> Res<()> {
    let read = |p: &str| -> Res<Vec<BlackBoxStudy>> {
        Ok(serde_json::from_str(&std::fs::read_to_string(p)?)?)
    };
    let (a, b) = (read(model_path)?, read(training_path)?);
    println!(
        "| learner | walks 50 | stable gait | median ρ | mean recovery | median first 50-step episode | same returned τ | median ‖Δ τ‖ | steps |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (x, y) in a.iter().zip(&b) {
        let n = x.runs.len();
        let stable = |s: &BlackBoxStudy| {
            s.runs
                .iter()
                .filter(|r| r.returned.is_stable_gait())
                .count()
        };
        let same = x
            .runs
            .iter()
            .zip(&y.runs)
            .filter(|(p, q)| p.returned.tau == q.returned.tau)
            .count();
        let d: Vec<f64> = x
            .runs
            .iter()
            .zip(&y.runs)
            .map(|(p, q)| euclid(p.returned.tau, q.returned.tau))
            .collect();
        let steps = |s: &BlackBoxStudy| s.runs.iter().map(|r| r.simulated_steps).sum::<u64>();
        println!(
            "| {} | {}/{n} / {}/{n} | {}/{n} / {}/{n} | {} / {} | {} / {} | {} / {} | {same}/{n} | {} | {} / {} |",
            x.learner.name(),
            x.walking,
            y.walking,
            stable(x),
            stable(y),
            opt(x.median_spectral_radius, 3),
            opt(y.median_spectral_radius, 3),
            opt(x.mean_recovery, 2),
            opt(y.mean_recovery, 2),
            opt(x.median_first_walk, 0),
            opt(y.median_first_walk, 0),
            opt(stats::median(&d), 3),
            steps(x),
            steps(y),
        );
    }
    Ok(())
}

/// SplitMix64 uniforms in [0, 1) from `seed`.
fn uniforms(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn diagnose(path: &str, count: usize, half_width: f64) -> Res<()> {
    let report = read_report(path)?;
    let params = ModelParams::default();
    let env = stage1::learning_env(&params)?;
    let model = params.check(Variant::KneeFree)?;
    let walk = |acc: Accuracy, tau: ControlVector| {
        let mut e = WalkingEpisode::with_options(
            model.clone(),
            SimOptions::with_accuracy(acc),
            env.theta0,
            env.omega0,
        )?;
        e.walk(tau, env.max_steps)
    };
    let (mut differ, mut total, mut longer, mut shorter) = (0usize, 0usize, 0usize, 0usize);
    let mut worst_per_tau: Vec<f64> = Vec::new();
    for s in &report.seeds {
        let mut u = uniforms(s.seed);
        for _ in 0..count {
            let mut t = s.final_tau;
            for (x, b) in t.iter_mut().zip(SEARCH_BOX) {
                *x += (2.0 * u() - 1.0) * half_width * (b[1] - b[0]);
            }
            let tau = ControlVector::from_array(clamp_box(t))?;
            let (m, tr) = (
                walk(Accuracy::Default, tau)?,
                walk(Accuracy::Training, tau)?,
            );
            total += 1;
            if m.steps_walked != tr.steps_walked || m.outcome != tr.outcome {
                differ += 1;
                if tr.steps_walked > m.steps_walked {
                    longer += 1;
                } else if tr.steps_walked < m.steps_walked {
                    shorter += 1;
                }
            } else {
                let w = m
                    .steps
                    .iter()
                    .zip(&tr.steps)
                    .map(|(a, b)| (a.theta - b.theta).abs())
                    .fold(0.0, f64::max);
                worst_per_tau.push(w);
            }
        }
    }
    let q = stats::quantiles(&worst_per_tau, &[0.5, 0.9, 0.99, 1.0]).unwrap_or_default();
    let above = |x: f64| worst_per_tau.iter().filter(|&&w| w > x).count();
    println!(
        "{path}: {differ} of {total} τ end differently ({:.2} %; the training accuracy walks longer in {longer}, shorter in {shorter}); where they agree, max_n |Δθ_n| per τ: median {:.1e}, 90 % {:.1e}, 99 % {:.1e}, max {:.1e} rad; above 1e-6: {}, 1e-5: {}, 1e-4: {}",
        100.0 * differ as f64 / total as f64,
        q[0],
        q[1],
        q[2],
        q[3],
        above(1e-6),
        above(1e-5),
        above(1e-4),
    );
    Ok(())
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    match a.as_slice() {
        ["compare", m, t] => compare(m, t, ["model", "training"]),
        ["compare", m, t, lm, lt] => compare(m, t, [lm, lt]),
        ["black-box", seed, n, episodes, accuracy] => {
            black_box(seed.parse()?, n.parse()?, episodes.parse()?, accuracy)
        }
        ["compare-black-box", m, t] => compare_black_box(m, t),
        ["diagnose", t, count, half_width] => diagnose(t, count.parse()?, half_width.parse()?),
        _ => Err("usage: accuracy_study compare M.json T.json [LABEL_M LABEL_T] | black-box SEED N EPISODES ACCURACY | compare-black-box M.json T.json | diagnose T.json COUNT HALF_WIDTH".into()),
    }
}
