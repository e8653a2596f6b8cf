//! The worked path "change the learner" of docs/architecture.md, on the walker: a (1+1)
//! hill climber written as a `pg_rl::training::AskTell` search and trained through pg-rl's
//! training loop on the knee-free walker's environment (eq. 8 reward, 20-step episodes
//! from (θˢ, ωˢ)), beside pg-rl's own random search on the same budget. Prints each
//! learner's best return, its τ and the steps that τ walks deterministically (cap 50).
//!
//! ```sh
//! cargo run --release --example custom_learner [-- EPISODES [SEED]]
//! ```

use qpdw::biped_dynamics::{ModelParams, Variant};
use qpdw::pg_rl::training::{AskTell, AskTellLearner, BestReturn, RandomSearch, Trainer};
use qpdw::pg_rl::{Bounds, LearnError};
use qpdw::qpdw_control::{ControlVector, WalkerEnv, WalkerEnvConfig};
use qpdw::qpdw_experiments::evaluation::polish::SEARCH_BOX;
use qpdw::qpdw_experiments::evaluation::{EVALUATION_CAP, evaluate};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

/// (1+1) hill climbing: each episode tries the best τ so far plus a uniform step of
/// ±10 % of the box per component (clamped into the box), and keeps it if its return is
/// higher. A black-box search, so it only asks and is told: pg-rl's `AskTellLearner`
/// makes it a learner of the training loop (the episode's return, the best candidate).
struct HillClimber {
    rng: Xoshiro256PlusPlus,
    best: [f64; 4],
    best_return: f64,
}

impl AskTell<4> for HillClimber {
    fn ask(&mut self) -> Result<[f64; 4], LearnError> {
        let rng = &mut self.rng;
        let best = self.best;
        Ok(std::array::from_fn(|i| {
            let [lo, hi] = SEARCH_BOX[i];
            let step = 0.1 * (hi - lo) * (2.0 * rng.random::<f64>() - 1.0);
            (best[i] + step).clamp(lo, hi)
        }))
    }
    fn tell(&mut self, candidate: [f64; 4], total_reward: f64) -> Result<(), LearnError> {
        if total_reward > self.best_return {
            self.best_return = total_reward;
            self.best = candidate;
        }
        Ok(())
    }
    fn mean_action(&self, _: Option<&BestReturn<4>>) -> [f64; 4] {
        self.best
    }
    fn sigma(&self) -> [f64; 4] {
        SEARCH_BOX.map(|[lo, hi]| 0.1 * (hi - lo) / 3f64.sqrt())
    }
    fn rng_mut(&mut self) -> &mut dyn rand::Rng {
        &mut self.rng
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let episodes: u64 = args.next().map_or(Ok(200), |a| a.parse())?;
    let seed: u64 = args.next().map_or(Ok(0), |a| a.parse())?;
    let model = ModelParams::default().check(Variant::KneeFree)?;
    let config = WalkerEnvConfig::default();
    let env = || WalkerEnv::new(model.clone(), config);
    let climber = HillClimber {
        rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        best: SEARCH_BOX.map(|[lo, hi]| 0.5 * (lo + hi)),
        best_return: f64::NEG_INFINITY,
    };
    let climbed = Trainer::new(AskTellLearner::new(climber), env()?)
        .episodes(episodes)
        .max_steps(Some(config.max_steps))
        .run()?
        .learner
        .into_search();
    let search = RandomSearch::new(SEARCH_BOX.map(|[lo, hi]| Bounds::new(lo, hi)), seed)?;
    let searched = Trainer::new(AskTellLearner::new(search), env()?)
        .episodes(episodes)
        .max_steps(Some(config.max_steps))
        .run()?
        .learner;
    let walked = |tau: [f64; 4]| -> Result<usize, Box<dyn std::error::Error>> {
        let tau = ControlVector::from_array(tau)?;
        Ok(evaluate(&model, &config, tau, EVALUATION_CAP)?.steps_walked)
    };
    println!("{episodes} episodes, seed {seed}");
    let tau = climbed.best;
    println!(
        "hill climber:  best return {:.4}, τ = {tau:.4?}, walks {} of {EVALUATION_CAP} steps",
        climbed.best_return,
        walked(tau)?
    );
    if let Some(best) = searched.best() {
        let tau = best.action;
        println!(
            "random search: best return {:.4}, τ = {tau:.4?}, walks {} of {EVALUATION_CAP} steps",
            best.total_reward,
            walked(tau)?
        );
    }
    Ok(())
}
