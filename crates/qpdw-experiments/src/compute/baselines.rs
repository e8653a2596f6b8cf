//! Beyond the paper (issue 10): what a user would use instead of the actor-critic, on the
//! same budget. Each learner gets 500 episodes of ≤ 20 steps from (θˢ, ωˢ), one τ per
//! episode, return = Σ r (eq. 8, κ = 1), and returns the τ of its best return:
//!
//! * random search: τ uniform in [`SEARCH_BOX`];
//! * sep-CMA-ES (Ros & Hansen 2008: CMA-ES with a diagonal covariance, which needs no
//!   eigendecomposition in 4 dimensions), λ = 8, μ = 4, from the box centre with σ₀ = ¼
//!   of the box width, τ clamped into the box;
//!
//! and the model-based reference: the τ that minimises the spectral radius of the gait
//! among τ that walk the 50-step cap, by Nelder–Mead from a few starts ([`most_stable`]).
//! All deterministic by seed (one `Xoshiro256PlusPlus` per seed). The searches are pg-rl's
//! [`RandomSearch`] and [`SepCmaEs`], run through pg-rl's training loop
//! ([`pg_rl::training::Trainer`]) like the actor-critic; this module supplies the walker,
//! the box and the judging.

use biped_dynamics::{Accuracy, Model, ModelParams, Variant};
use pg_rl::Bounds;
use pg_rl::training::{
    AskTell, AskTellLearner, BestReturn, EpisodeObserver, EpisodeOutcome, LearningStep,
    RandomSearch, SepCmaEs, Trainer,
};
use qpdw_control::{ControlVector, WalkerEnv, WalkerEnvConfig};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::cost::CostStudy;
use crate::compute::evaluation::gait::{FirstStable, walked_gait};
use crate::compute::evaluation::polish::{
    SEARCH_BOX, SearchCost, box_step, clamp_box, nelder_mead, radius_objective,
};
use crate::compute::evaluation::{EVALUATION_CAP, steps_simulated};
use crate::compute::stability::{self, ReturnedController};
use crate::infra::stats;

/// The simulator accuracy of the black boxes' episodes in the report
/// ([`black_box_env`]): the training accuracy. Issue 33's study (docs/performance.md,
/// round 4): on 96 runs (the three learners, seeds 0–15 and 100–115, 500 episodes) every
/// returned τ, and so every judgement, first 50-step walker and first stable walker, is
/// the same at both accuracies (the best returns agree to 6e-5 relative; 6 runs simulate
/// up to 12 steps more or fewer), at a third of the CPU time. The returned τ is judged at
/// the model's accuracy, as everywhere.
pub const BLACK_BOX_ACCURACY: Accuracy = Accuracy::Training;

/// `env` with the black boxes' episode accuracy, [`BLACK_BOX_ACCURACY`]: the walker the
/// report's black-box runs learn on.
pub fn black_box_env(env: &WalkerEnvConfig) -> WalkerEnvConfig {
    WalkerEnvConfig {
        accuracy: BLACK_BOX_ACCURACY,
        ..*env
    }
}

/// sep-CMA-ES's population λ (candidates per generation).
pub const SEP_CMA_LAMBDA: usize = 8;
/// sep-CMA-ES's parents μ (the best of a generation recombined).
pub const SEP_CMA_MU: usize = 4;

/// A black-box learner of τ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BlackBox {
    /// Uniform random search in the box.
    RandomSearch,
    /// sep-CMA-ES from the box centre.
    CmaEs,
    /// sep-CMA-ES from τ = 0 (the box's lower corner: where the actor-critic starts).
    CmaEsFromZero,
}

impl BlackBox {
    /// Every black-box learner, in report order.
    pub const ALL: [BlackBox; 3] = [
        BlackBox::RandomSearch,
        BlackBox::CmaEs,
        BlackBox::CmaEsFromZero,
    ];

    /// Name for reports.
    pub fn name(self) -> &'static str {
        match self {
            BlackBox::RandomSearch => "random search",
            BlackBox::CmaEs => "sep-CMA-ES",
            BlackBox::CmaEsFromZero => "sep-CMA-ES from τ = 0",
        }
    }
}

/// One seed of a black-box learner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlackBoxRun {
    /// The seed.
    pub seed: u64,
    /// Best return over the episodes.
    pub best_return: f64,
    /// First episode (1-based) whose τ walks the 50-step cap deterministically.
    pub first_walk: Option<usize>,
    /// The returned τ (best return), judged.
    pub returned: ReturnedController,
    /// Walker steps simulated by the search's episodes.
    #[serde(default)]
    pub simulated_steps: u64,
    /// The first candidate that was a stable walker ([`crate::compute::cost`]).
    #[serde(default)]
    pub first_stable: Option<FirstStable>,
}

/// The training loop's observer for the black boxes: the first 50-step walker and the
/// first stable walker among the episodes' candidates, and the steps simulated.
struct Tracker<'a> {
    model: &'a Model,
    env: &'a WalkerEnvConfig,
    episodes: usize,
    /// The candidate of the episode running (every step of an episode takes it).
    candidate: Option<[f64; 4]>,
    first_walk: Option<usize>,
    simulated: u64,
    first_stable: Option<FirstStable>,
}

impl<L> EpisodeObserver<L, WalkerEnv, (), 4> for Tracker<'_> {
    type Error = ExperimentError;

    fn on_step(&mut self, step: &LearningStep<4>) -> Result<(), ExperimentError> {
        self.candidate = Some(step.action);
        Ok(())
    }

    fn on_episode(
        &mut self,
        _: &EpisodeOutcome<4, ()>,
        _: &L,
        walker: &WalkerEnv,
    ) -> Result<(), ExperimentError> {
        let no_episode = || ExperimentError::Learner(crate::LearnerError::NoEpisode);
        let summary = walker.episode().ok_or_else(no_episode)?.summary();
        let tau = self.candidate.take().ok_or_else(no_episode)?;
        let steps = summary.steps_walked;
        let control = ControlVector::from_array(tau)?;
        self.episodes += 1;
        self.simulated += steps_simulated(&summary);
        let pending = self.first_stable.is_none() || self.first_walk.is_none();
        if !pending || steps < self.env.max_steps {
            return Ok(());
        }
        // One 50-step walk serves both tests: a stable walker must walk the cap too.
        let walked = walked_gait(self.model, self.env, control, None)?;
        if walked.summary.steps_walked < EVALUATION_CAP {
            return Ok(());
        }
        if self.first_stable.is_none() && walked.is_stable() {
            self.first_stable = Some(FirstStable {
                simulated_steps: self.simulated,
                episodes: self.episodes,
            });
        }
        self.first_walk.get_or_insert(self.episodes);
        Ok(())
    }
}

/// Runs `learner` on one seed with `budget` episodes and judges the τ it returns.
///
/// The episodes run through pg-rl's training loop on a [`WalkerEnv`] from (θˢ, ωˢ) with
/// reward regularity κ = 1 (eq. 8), at `env`'s accuracy (the report's runs pass
/// [`black_box_env`]), and a numerical breakdown of the simulator stops the run with an
/// error (the black boxes' episodes were measured so); the returned τ is judged at the
/// model's accuracy; the learners are pg-rl's [`RandomSearch`] and [`SepCmaEs`] (λ = [`SEP_CMA_LAMBDA`], μ = [`SEP_CMA_MU`]) over
/// [`SEARCH_BOX`].
pub fn run_black_box(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    learner: BlackBox,
    seed: u64,
    budget: usize,
) -> Result<BlackBoxRun, ExperimentError> {
    crate::infra::limits::train(1, budget, 0, 1)?;
    let model = params.check(Variant::KneeFree)?;
    let walker_config = WalkerEnvConfig {
        regularity: 1.0,
        numerical_failure_is_terminal: false,
        ..*env
    };
    let walker = WalkerEnv::new(model.clone(), walker_config)?;
    let tracker = Tracker {
        model: &model,
        env,
        episodes: 0,
        candidate: None,
        first_walk: None,
        simulated: 0,
        first_stable: None,
    };
    let bounds = SEARCH_BOX.map(|b| Bounds::new(b[0], b[1]));
    let learner_err = |e: pg_rl::ConfigError| ExperimentError::Learner(e.into());
    let cma = |start| {
        SepCmaEs::new(
            bounds,
            start,
            SEP_CMA_LAMBDA,
            SEP_CMA_MU,
            budget as u64,
            seed,
        )
        .map_err(learner_err)
    };
    let (best, t) = match learner {
        BlackBox::RandomSearch => search(
            RandomSearch::new(bounds, seed).map_err(learner_err)?,
            walker,
            tracker,
            budget,
        )?,
        BlackBox::CmaEs => search(cma([0.5; 4])?, walker, tracker, budget)?,
        BlackBox::CmaEsFromZero => search(cma([0.0; 4])?, walker, tracker, budget)?,
    };
    let (best_return, tau) = best.map_or((0.0, [0.0; 4]), |b| (b.total_reward, b.action));
    Ok(BlackBoxRun {
        seed,
        best_return,
        first_walk: t.first_walk,
        returned: stability::judge(params, env, ControlVector::from_array(tau)?, None, None)?,
        simulated_steps: t.simulated,
        first_stable: t.first_stable,
    })
}

/// `budget` episodes of the black-box `search` on the walker through the training loop
/// (as a learner by pg-rl's ask/tell adapter); its best candidate and the tracker.
fn search<'a, S: AskTell<4>>(
    search: S,
    walker: WalkerEnv,
    tracker: Tracker<'a>,
    budget: usize,
) -> Result<(Option<BestReturn<4>>, Tracker<'a>), ExperimentError> {
    let max_steps = walker.config().max_steps;
    let trained = Trainer::new(AskTellLearner::new(search), walker)
        .episodes(budget as u64)
        .max_steps(Some(max_steps))
        .observer(tracker)
        .run()?;
    Ok((trained.learner.best(), trained.observer))
}

/// A black-box learner over many seeds, aggregated like [`stability::PresetStudy`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlackBoxStudy {
    /// The learner.
    pub learner: BlackBox,
    /// Episodes per seed.
    pub budget: usize,
    /// One run per seed.
    pub runs: Vec<BlackBoxRun>,
    /// Seeds whose returned τ walks the 50-step cap.
    pub walking: usize,
    /// Median first episode with a 50-step walker (seeds without one excluded).
    pub median_first_walk: Option<f64>,
    /// Median spectral radius of the returned gaits (no gait: unstable).
    pub median_spectral_radius: Option<f64>,
    /// Mean recovery over the seeds with a recovered push.
    pub mean_recovery: Option<f64>,
    /// Simulated steps to the first stable walker.
    pub cost: CostStudy,
}

/// Runs `learner` on every seed (in parallel, seed order kept).
pub fn study_black_box(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    learner: BlackBox,
    seeds: &[u64],
    budget: usize,
) -> Result<BlackBoxStudy, ExperimentError> {
    crate::infra::limits::train(seeds.len(), budget, 0, 1)?;
    let runs: Vec<BlackBoxRun> = seeds
        .par_iter()
        .map(|&s| run_black_box(params, env, learner, s, budget))
        .collect::<Result<_, _>>()?;
    Ok(aggregate_black_box(learner, budget, runs))
}

/// The study of `learner`'s runs (one per seed, in seed order, each of `budget`
/// episodes): what [`study_black_box`] returns, from runs already made (the report runs
/// every learner's seeds in one parallel loop with its other jobs).
pub fn aggregate_black_box(
    learner: BlackBox,
    budget: usize,
    runs: Vec<BlackBoxRun>,
) -> BlackBoxStudy {
    let firsts: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.first_walk.map(|f| f as f64))
        .collect();
    let rho: Vec<f64> = runs
        .iter()
        .map(|r| r.returned.spectral_radius.unwrap_or(f64::INFINITY))
        .collect();
    let rec: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.returned.mean_recovery)
        .collect();
    BlackBoxStudy {
        learner,
        budget,
        walking: runs
            .iter()
            .filter(|r| r.returned.steps >= EVALUATION_CAP)
            .count(),
        median_first_walk: stats::median(&firsts),
        median_spectral_radius: stats::median_with_infinity(&rho),
        mean_recovery: stats::mean(&rec),
        cost: CostStudy::new(
            learner.name(),
            runs.iter().map(|r| r.first_stable).collect(),
        ),
        runs,
    }
}

/// The model-based reference: the most stable walking gait found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MostStable {
    /// The τ.
    pub tau: [f64; 4],
    /// Its judgement (steps, spectral radius, recovery).
    pub judged: ReturnedController,
    /// Objective evaluations spent.
    pub evaluations: usize,
    /// Walker steps the search simulated (walks and gait searches).
    #[serde(default)]
    pub simulated_steps: u64,
    /// Its first stable walker ([`crate::compute::cost`]; `episodes` counts objective evaluations).
    #[serde(default)]
    pub first_stable: Option<FirstStable>,
}

/// Nelder–Mead (standard coefficients 1, 2, ½, ½) on the spectral radius from each start,
/// `iterations` iterations per start; the best result over the starts.
pub fn most_stable(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    starts: &[[f64; 4]],
    iterations: usize,
) -> Result<MostStable, ExperimentError> {
    crate::infra::limits::count(
        "iterations",
        iterations,
        0,
        crate::infra::limits::MAX_POLISH_ITERATIONS,
    )?;
    crate::infra::limits::count("starts", starts.len(), 0, crate::infra::limits::MAX_SEEDS)?;
    let model = params.check(Variant::KneeFree)?;
    let mut cost = SearchCost::default();
    let mut best: Option<(f64, [f64; 4])> = None;
    let step = box_step(0.1);
    for &start in starts {
        let mut f = |x: [f64; 4]| radius_objective(&model, env, x, &mut cost);
        let (x, v) = nelder_mead(&mut f, start, step, iterations)?;
        if best.is_none_or(|(b, _)| v < b) {
            best = Some((v, clamp_box(x)));
        }
    }
    let (_, tau) = best.ok_or(ExperimentError::Config {
        field: "starts",
        reason: "at least one start is needed".into(),
    })?;
    Ok(MostStable {
        tau,
        judged: stability::judge(params, env, ControlVector::from_array(tau)?, None, None)?,
        evaluations: cost.evaluations,
        simulated_steps: cost.simulated,
        first_stable: cost.first_stable,
    })
}
