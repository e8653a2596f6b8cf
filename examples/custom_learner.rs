//! The worked path "change the learner" of docs/architecture.md, on the walker: a (1+1)
//! hill climber written as a `pg_rl::training::Learner` and trained through pg-rl's
//! training loop on the knee-free walker's environment (eq. 8 reward, 20-step episodes
//! from (θˢ, ωˢ)), beside pg-rl's own random search on the same budget. Prints each
//! learner's best return, its τ and the steps that τ walks deterministically (cap 50).
//!
//! ```sh
//! cargo run --release --example custom_learner [-- EPISODES [SEED]]
//! ```

use qpdw::biped_dynamics::{ModelParams, Variant};
use qpdw::pg_rl::training::{Learner, RandomSearch, Trainer};
use qpdw::pg_rl::{Bounds, LearnError, PolicyError, StateVector, Transition};
use qpdw::qpdw_control::{ControlVector, WalkerEnv, WalkerEnvConfig};
use qpdw::qpdw_experiments::evaluation::polish::SEARCH_BOX;
use qpdw::qpdw_experiments::evaluation::{EVALUATION_CAP, evaluate};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

/// (1+1) hill climbing: each episode tries the best τ so far plus a uniform step of
/// ±10 % of the box per component (clamped into the box), and keeps it if its return is
/// higher.
struct HillClimber {
    rng: Xoshiro256PlusPlus,
    best: [f64; 4],
    best_return: f64,
    candidate: [f64; 4],
    episode_return: f64,
}

impl Learner<4> for HillClimber {
    fn begin_episode(&mut self) -> Result<(), LearnError> {
        let rng = &mut self.rng;
        let best = self.best;
        self.candidate = std::array::from_fn(|i| {
            let [lo, hi] = SEARCH_BOX[i];
            let step = 0.1 * (hi - lo) * (2.0 * rng.random::<f64>() - 1.0);
            (best[i] + step).clamp(lo, hi)
        });
        self.episode_return = 0.0;
        Ok(())
    }
    fn act(&mut self) -> Result<[f64; 4], PolicyError> {
        Ok(self.candidate)
    }
    fn learn<S: StateVector + ?Sized>(
        &mut self,
        t: &Transition<'_, S, 4>,
    ) -> Result<(), LearnError> {
        self.episode_return += t.reward;
        Ok(())
    }
    fn end_episode(&mut self) -> Result<(), LearnError> {
        if self.episode_return > self.best_return {
            self.best_return = self.episode_return;
            self.best = self.candidate;
        }
        Ok(())
    }
    fn mean_action(&self) -> [f64; 4] {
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
        candidate: [0.0; 4],
        episode_return: 0.0,
    };
    let climbed = Trainer::new(climber, env()?)
        .episodes(episodes)
        .max_steps(Some(config.max_steps))
        .run::<std::convert::Infallible>()?
        .learner;
    let search = RandomSearch::new(SEARCH_BOX.map(|[lo, hi]| Bounds::new(lo, hi)), seed)?;
    let searched = Trainer::new(search, env()?)
        .episodes(episodes)
        .max_steps(Some(config.max_steps))
        .run::<std::convert::Infallible>()?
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
