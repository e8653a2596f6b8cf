//! What the energy section of the report costs, part by part (issue 33): the constrained
//! optimum's objective as the full judgement gave it and as the shortened stable-gait
//! test gives it (the same values, bit for bit), the optimum itself, and a level-ground
//! front run.
//!
//! ```sh
//! # The objective on 100 τ around two learned stable gaits, from the judgement (`judge`)
//! # or the shortened test (`test`): the same costs (sum and bit hash), and their cost.
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/energy_cost objective judge 100
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/energy_cost objective test 100
//! # The energy descent's objective on the same τ, from the score without its radius
//! # (`score`, as the descent scored before) or the descent's probe (`probe`):
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/energy_cost descent score 100
//! # The optimum from both gaits (ITERATIONS per start):
//! target/release/examples/energy_cost optimum 60
//! # One level-ground front run (weight W, N seeds from 0, 500 episodes):
//! RAYON_NUM_THREADS=1 target/release/examples/energy_cost level 0.45 16
//! ```
//!
//! Each prints what it found and (on stderr) its wall-clock seconds.

use std::time::Instant;

use qpdw::biped_dynamics::ModelParams;
use qpdw::qpdw_control::ControlVector;
use qpdw::qpdw_experiments::energy_front::{self, REFERENCE_SPEED_FLOOR};
use qpdw::qpdw_experiments::evaluation::polish::{box_step, clamp_box};
use qpdw::qpdw_experiments::evaluation::{EvaluationConfig, descent, score_controller_with};
use qpdw::qpdw_experiments::{stability, stage1};

/// Two stable gaits the `efficient` preset learned (seeds 0 and 1, 500 episodes).
const STARTS: [[f64; 4]; 2] = [
    [
        1.1033648265409175,
        0.17148993905821552,
        0.05053137619578002,
        0.04067300848423211,
    ],
    [
        1.085425021668105,
        0.16325624591566423,
        0.0,
        0.26191531778851096,
    ],
];

/// `count` τ around the starts (a SplitMix64 cloud, ±3 % of the search box per
/// component): the kind of points the optimum's simplex visits.
fn cloud(count: usize) -> Vec<[f64; 4]> {
    let mut state = 0x5eed_u64;
    let mut uniform = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let step = box_step(0.03);
    (0..count)
        .map(|i| {
            let start = STARTS[i % STARTS.len()];
            clamp_box(std::array::from_fn(|j| {
                start[j] + step[j] * (2.0 * uniform() - 1.0)
            }))
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let params = ModelParams::default();
    let env = stage1::learning_env(&params)?;
    let clock = Instant::now();
    match args.first().map(String::as_str) {
        Some("objective") => {
            let count: usize = args.get(2).map_or(Ok(100), |s| s.parse())?;
            let judge = args.get(1).is_some_and(|a| a == "judge");
            let (mut sum, mut bits) = (0.0, 0u64);
            for tau in cloud(count) {
                let tau = ControlVector::from_array(tau)?;
                let cost = if judge {
                    let judged = stability::judge(&params, &env, tau, None, None)?;
                    energy_front::constrained_cost(&judged, REFERENCE_SPEED_FLOOR)
                } else {
                    let test = stability::stable_gait_test(&params, &env, tau)?;
                    energy_front::constrained_cost_of(&test, REFERENCE_SPEED_FLOOR)
                };
                sum += cost;
                bits = bits.rotate_left(7) ^ cost.to_bits();
            }
            println!("{count} costs: sum {sum:e}, bits {bits:016x}");
        }
        Some("descent") => {
            let count: usize = args.get(2).map_or(Ok(100), |s| s.parse())?;
            let full = args.get(1).is_some_and(|a| a == "score");
            let model = params.check(qpdw::biped_dynamics::Variant::KneeFree)?;
            let weights = EvaluationConfig::efficient();
            let term = weights
                .energy
                .ok_or("the efficient preset has an energy term")?;
            let no_radius = EvaluationConfig {
                radius_weight: 0.0,
                ..weights
            };
            let (mut sum, mut bits, mut steps) = (0.0, 0u64, 0u64);
            for tau in cloud(count) {
                let tau = ControlVector::from_array(tau)?;
                let score = if full {
                    score_controller_with(&model, &env, &no_radius, tau, None)?
                } else {
                    descent::descent_probe(&model, &env, &weights, &term, tau)?
                };
                let cost = descent::descent_cost(&score, &term);
                steps += score.simulated_steps;
                sum += cost;
                bits = bits.rotate_left(7) ^ cost.to_bits();
            }
            println!("{count} costs: sum {sum:e}, bits {bits:016x}, {steps} steps");
        }
        Some("optimum") => {
            let iterations: usize = args.get(1).map_or(Ok(20), |s| s.parse())?;
            let o = energy_front::constrained_optimum(
                &params,
                &env,
                &STARTS,
                iterations,
                REFERENCE_SPEED_FLOOR,
            )?;
            println!("tau {:?}, {} evaluations", o.tau, o.evaluations);
        }
        Some("level") => {
            let weight: f64 = args.get(1).map_or(Ok(0.45), |s| s.parse())?;
            let seeds: u64 = args.get(2).map_or(Ok(16), |s| s.parse())?;
            let level = ModelParams {
                slope: 0.0,
                ..params
            };
            let seeds: Vec<u64> = (0..seeds).collect();
            let run = energy_front::front_run(&level, weight, &seeds, 500)?;
            let rows = &run.study.rows;
            let stable = rows.iter().filter(|r| r.is_stable_gait()).count();
            println!("weight {weight}: {stable} of {} stable gaits", rows.len());
        }
        _ => {
            return Err(
                "usage: energy_cost objective judge|test [COUNT] | descent score|probe [COUNT] | optimum [ITERATIONS] | level W N"
                    .into(),
            );
        }
    }
    eprintln!("{:.2} s", clock.elapsed().as_secs_f64());
    Ok(())
}
