//! Does a walker have a stable gait at all? A global search over τ for one (issue 31:
//! the learner's targets on a changed walker presume that it does).
//!
//! Per seed, sep-CMA-ES (pg-rl's [`SepCmaEs`], λ = 8, μ = 4) maximises the evaluation
//! score of the `adaptive` preset ([`EvaluationConfig::adaptive`]: walks, push survival,
//! recovery, spectral radius, plus the credit of a stable gait) over the box below, from
//! the box point `--from` (box-normalised), with `--budget` evaluations; the best τ is
//! then judged as the report judges a returned controller ([`stability::judge`]: 50-step
//! walk, attractor, recovery from the card's four pushes). A stable gait is the report's:
//! the cap walked on a periodic gait, mean recovery ≤ 2.5 steps.
//!
//! ```sh
//! cargo run --release --example stable_gait_search -- [--slope 0.06] [--params FILE] \
//!     [--omega0 RAD_PER_S] [--budget 400] [--seeds 0..8] [--from 0.3,0.5,0.3,0.3]
//! ```
//!
//! `--omega0` replaces the walker's own learning start ωˢ (e.g. the card slope's
//! 1.1345 rad/s, the start an adapting learner keeps after a change). Results are
//! deterministic by seed, whatever the thread count; the time is not.

use std::time::Instant;

use qpdw::biped_dynamics::{ModelParams, Variant};
use qpdw::pg_rl::Bounds;
use qpdw::pg_rl::training::{AskTell, SepCmaEs};
use qpdw::qpdw_control::ControlVector;
use qpdw::qpdw_experiments::evaluation::stability_descent::is_stable_score;
use qpdw::qpdw_experiments::evaluation::{self, EvaluationConfig};
use qpdw::qpdw_experiments::{stability, stage1};
use rayon::prelude::*;

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

/// The searched box: the stability descent's (τ̄ ≥ 0, HipDur ≤ 0.3 s) with the
/// amplitudes capped past the largest the learners reach (HipAmp 9 N·m, knees 4 N·m).
const BOX: [[f64; 2]; 4] = [[0.0, 9.0], [0.0, 0.3], [0.0, 4.0], [0.0, 4.0]];

struct Args {
    params: ModelParams,
    omega0: Option<f64>,
    budget: u64,
    seeds: Vec<u64>,
    from: [f64; 4],
}

fn parse_args() -> AnyResult<Args> {
    let mut a = Args {
        params: ModelParams::default(),
        omega0: None,
        budget: 400,
        seeds: (0..8).collect(),
        from: [0.3, 0.5, 0.3, 0.3],
    };
    let mut slope = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--slope" => slope = Some(value()?.parse()?),
            "--params" => a.params = ModelParams::from_json_file(value()?)?,
            "--omega0" => a.omega0 = Some(value()?.parse()?),
            "--budget" => a.budget = value()?.parse()?,
            "--seeds" => {
                let v = value()?;
                let (lo, hi) = v.split_once("..").ok_or("--seeds takes a..b")?;
                a.seeds = (lo.parse()?..hi.parse()?).collect();
            }
            "--from" => {
                let v: Vec<f64> = value()?
                    .split(',')
                    .map(str::parse)
                    .collect::<Result<_, _>>()?;
                a.from = v.try_into().map_err(|_| "--from takes four numbers")?;
            }
            _ => return Err(format!("unknown argument {arg}").into()),
        }
    }
    if let Some(s) = slope {
        a.params.slope = s;
    }
    Ok(a)
}

/// One seed's search: the best τ, its score, the evaluation (0-based) of the first
/// stable score, and the best τ's judgement.
struct Found {
    seed: u64,
    tau: [f64; 4],
    score: f64,
    first_stable: Option<u64>,
    judged: stability::ReturnedController,
}

fn search(args: &Args, env: &qpdw::qpdw_control::WalkerEnvConfig, seed: u64) -> AnyResult<Found> {
    let model = args.params.check(Variant::KneeFree)?;
    let weights = EvaluationConfig::adaptive();
    let bounds = BOX.map(|b| Bounds::new(b[0], b[1]));
    let mut cma = SepCmaEs::new(bounds, args.from, 8, 4, args.budget, seed)?;
    let (mut tau, mut score, mut first_stable) = ([0.0; 4], f64::NEG_INFINITY, None);
    for i in 0..args.budget {
        let t = cma.ask()?;
        let s = evaluation::score_controller_with(
            &model,
            env,
            &weights,
            ControlVector::from_array(t)?,
            None,
        )?;
        if s.score > score {
            (tau, score) = (t, s.score);
        }
        if first_stable.is_none() && is_stable_score(&s) {
            first_stable = Some(i);
        }
        cma.tell(t, s.score)?;
    }
    let judged = stability::judge(
        &args.params,
        env,
        ControlVector::from_array(tau)?,
        None,
        None,
    )?;
    Ok(Found {
        seed,
        tau,
        score,
        first_stable,
        judged,
    })
}

fn main() -> AnyResult<()> {
    let args = parse_args()?;
    let mut env = stage1::learning_env(&args.params)?;
    if let Some(w) = args.omega0 {
        env.omega0 = w;
    }
    println!(
        "slope {} rad, start (θ, ω) = ({:.4}, {:.4}), {} evaluations per seed",
        args.params.slope, env.theta0, env.omega0, args.budget
    );
    let clock = Instant::now();
    let found = args
        .seeds
        .par_iter()
        .map(|&s| search(&args, &env, s).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let cell = |x: Option<f64>| x.map_or("—".into(), |v| format!("{v:.2}"));
    for f in &found {
        println!(
            "seed {:3}: best τ [{:.3}, {:.3}, {:.3}, {:.3}] score {:.3} | steps {} rec {} ρ {} \
             stable gait {} | first stable score at evaluation {}",
            f.seed,
            f.tau[0],
            f.tau[1],
            f.tau[2],
            f.tau[3],
            f.score,
            f.judged.steps,
            cell(f.judged.mean_recovery),
            cell(f.judged.spectral_radius),
            f.judged.is_stable_gait(),
            f.first_stable.map_or("—".into(), |i| i.to_string()),
        );
    }
    let stable = found.iter().filter(|f| f.judged.is_stable_gait()).count();
    let best_rec = found
        .iter()
        .filter_map(|f| f.judged.mean_recovery)
        .fold(f64::INFINITY, f64::min);
    println!(
        "{stable}/{} searches end on a stable gait; lowest mean recovery {best_rec:.2} steps; {:.1} s",
        found.len(),
        clock.elapsed().as_secs_f64()
    );
    Ok(())
}
