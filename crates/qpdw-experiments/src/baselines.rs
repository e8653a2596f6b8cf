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
//! All deterministic by seed (one `Xoshiro256PlusPlus` per seed).

use biped_dynamics::{Model, ModelParams, Variant};
use qpdw_control::{ControlVector, DisturbanceSchedule, WalkerEnvConfig, regular_reward, walk};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{Rng, RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cost::CostStudy;
use crate::evaluation::gait::{FirstStable, is_stable_walker};
use crate::evaluation::polish::{SEARCH_BOX, SearchCost, clamp_box, nelder_mead, radius_objective};
use crate::evaluation::{EVALUATION_CAP, evaluate, steps_simulated};
use crate::stability::{self, ReturnedController};
use crate::{ExperimentError, stats};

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
    /// The first candidate that was a stable walker ([`crate::cost`]).
    #[serde(default)]
    pub first_stable: Option<FirstStable>,
}

/// One episode: τ from (θˢ, ωˢ) for ≤ `env.max_steps` steps; (return, steps walked,
/// steps simulated).
fn episode(
    model: &Model,
    env: &WalkerEnvConfig,
    tau: [f64; 4],
) -> Result<(f64, usize, u64), ExperimentError> {
    let s = walk(
        model.clone(),
        env.theta0,
        env.omega0,
        ControlVector::from_array(tau)?,
        env.max_steps,
        DisturbanceSchedule::none(),
    )?;
    let r = s
        .steps
        .windows(2)
        .map(|w| regular_reward(w[0].theta, w[1].theta, 1.0))
        .sum();
    Ok((r, s.steps_walked, steps_simulated(&s)))
}

/// Bookkeeping shared by both learners: best return and the first 50-step walker.
struct Tracker<'a> {
    model: &'a Model,
    env: &'a WalkerEnvConfig,
    episodes: usize,
    best: Option<(f64, [f64; 4])>,
    first_walk: Option<usize>,
    simulated: u64,
    first_stable: Option<FirstStable>,
}

impl Tracker<'_> {
    fn evaluate(&mut self, tau: [f64; 4]) -> Result<f64, ExperimentError> {
        let (ret, steps, simulated) = episode(self.model, self.env, tau)?;
        let control = ControlVector::from_array(tau)?;
        self.episodes += 1;
        self.simulated += simulated;
        if self.first_stable.is_none()
            && steps >= self.env.max_steps
            && is_stable_walker(self.model, self.env, control)?
        {
            self.first_stable = Some(FirstStable {
                simulated_steps: self.simulated,
                episodes: self.episodes,
            });
        }
        if self.first_walk.is_none()
            && steps >= self.env.max_steps
            && evaluate(self.model, self.env, control, EVALUATION_CAP)?.steps_walked
                >= EVALUATION_CAP
        {
            self.first_walk = Some(self.episodes);
        }
        if self.best.is_none_or(|(b, _)| ret > b) {
            self.best = Some((ret, tau));
        }
        Ok(ret)
    }
}

/// Runs `learner` on one seed with `budget` episodes and judges the τ it returns.
pub fn run_black_box(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    learner: BlackBox,
    seed: u64,
    budget: usize,
) -> Result<BlackBoxRun, ExperimentError> {
    let model = params.check(Variant::KneeFree)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut t = Tracker {
        model: &model,
        env,
        episodes: 0,
        best: None,
        first_walk: None,
        simulated: 0,
        first_stable: None,
    };
    match learner {
        BlackBox::RandomSearch => {
            while t.episodes < budget {
                let tau = SEARCH_BOX.map(|b| b[0] + (b[1] - b[0]) * rng.random::<f64>());
                t.evaluate(tau)?;
            }
        }
        BlackBox::CmaEs => sep_cma_es(&mut t, &mut rng, budget, [0.5; 4])?,
        BlackBox::CmaEsFromZero => sep_cma_es(&mut t, &mut rng, budget, [0.0; 4])?,
    }
    let (best_return, tau) = t.best.unwrap_or((0.0, [0.0; 4]));
    Ok(BlackBoxRun {
        seed,
        best_return,
        first_walk: t.first_walk,
        returned: stability::judge(params, env, ControlVector::from_array(tau)?, None, None)?,
        simulated_steps: t.simulated,
        first_stable: t.first_stable,
    })
}

/// sep-CMA-ES maximising the return, standard weights and learning rates (Hansen's
/// tutorial, with c_μ scaled by (n + 2)/3 for the diagonal variant), from the mean
/// `start` in box-normalised coordinates (0.5: the centre, 0: τ = 0).
fn sep_cma_es<R: Rng>(
    t: &mut Tracker<'_>,
    rng: &mut R,
    budget: usize,
    start: [f64; 4],
) -> Result<(), ExperimentError> {
    const N: usize = 4;
    let (lambda, mu) = (8usize, 4usize);
    let raw: Vec<f64> = (0..mu)
        .map(|i| (mu as f64 + 0.5).ln() - ((i + 1) as f64).ln())
        .collect();
    let sum: f64 = raw.iter().sum();
    let w: Vec<f64> = raw.iter().map(|x| x / sum).collect();
    let mueff = 1.0 / w.iter().map(|x| x * x).sum::<f64>();
    let n = N as f64;
    let cs = (mueff + 2.0) / (n + mueff + 5.0);
    let ds = 1.0 + 2.0 * (((mueff - 1.0) / (n + 1.0)).sqrt() - 1.0).max(0.0) + cs;
    let cc = (4.0 + mueff / n) / (n + 4.0 + 2.0 * mueff / n);
    let c1 = 2.0 / ((n + 1.3).powi(2) + mueff);
    let cmu = ((2.0 * (mueff - 2.0 + 1.0 / mueff) / ((n + 2.0).powi(2) + mueff)) * (n + 2.0) / 3.0)
        .min(1.0 - c1);
    let chi = n.sqrt() * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n));
    // Work in box-normalised coordinates (each axis scaled to [0, 1]).
    let scale = SEARCH_BOX.map(|b| b[1] - b[0]);
    let mut m = start;
    let mut sigma = 0.25_f64;
    let mut diag = [1.0_f64; N];
    let (mut ps, mut pc) = ([0.0; N], [0.0; N]);
    let mut generation = 0usize;
    while t.episodes + lambda <= budget {
        let mut pop: Vec<([f64; N], [f64; N], f64)> = Vec::with_capacity(lambda);
        for _ in 0..lambda {
            let z: [f64; N] = std::array::from_fn(|_| rng.sample(StandardNormal));
            let y: [f64; N] = std::array::from_fn(|i| diag[i].sqrt() * z[i]);
            let x: [f64; N] = std::array::from_fn(|i| (m[i] + sigma * y[i]).clamp(0.0, 1.0));
            let tau = clamp_box(std::array::from_fn(|i| SEARCH_BOX[i][0] + scale[i] * x[i]));
            let f = t.evaluate(tau)?;
            pop.push((z, y, f));
        }
        // Best return first; the sort is stable, so ties keep sampling order.
        pop.sort_by(|a, b| b.2.total_cmp(&a.2));
        let zw: [f64; N] = std::array::from_fn(|i| (0..mu).map(|k| w[k] * pop[k].0[i]).sum());
        let yw: [f64; N] = std::array::from_fn(|i| (0..mu).map(|k| w[k] * pop[k].1[i]).sum());
        for i in 0..N {
            m[i] = (m[i] + sigma * yw[i]).clamp(0.0, 1.0);
            ps[i] = (1.0 - cs) * ps[i] + (cs * (2.0 - cs) * mueff).sqrt() * zw[i];
        }
        generation += 1;
        let ps_norm = ps.iter().map(|x| x * x).sum::<f64>().sqrt();
        let hs = ps_norm / (1.0 - (1.0 - cs).powi(2 * generation as i32)).sqrt() / chi
            < 1.4 + 2.0 / (n + 1.0);
        for i in 0..N {
            pc[i] = (1.0 - cc) * pc[i]
                + if hs {
                    (cc * (2.0 - cc) * mueff).sqrt() * yw[i]
                } else {
                    0.0
                };
            let rank_mu: f64 = (0..mu).map(|k| w[k] * pop[k].1[i] * pop[k].1[i]).sum();
            diag[i] = ((1.0 - c1 - cmu) * diag[i] + c1 * pc[i] * pc[i] + cmu * rank_mu).max(1e-12);
        }
        sigma = (sigma * ((cs / ds) * (ps_norm / chi - 1.0)).exp()).min(1.0);
    }
    // Spend what is left of the budget on the mean.
    while t.episodes < budget {
        let tau = clamp_box(std::array::from_fn(|i| SEARCH_BOX[i][0] + scale[i] * m[i]));
        t.evaluate(tau)?;
    }
    Ok(())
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
    let runs: Vec<BlackBoxRun> = seeds
        .par_iter()
        .map(|&s| run_black_box(params, env, learner, s, budget))
        .collect::<Result<_, _>>()?;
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
    Ok(BlackBoxStudy {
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
    })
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
    /// Its first stable walker ([`crate::cost`]; `episodes` counts objective evaluations).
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
    let model = params.check(Variant::KneeFree)?;
    let mut cost = SearchCost::default();
    let mut best: Option<(f64, [f64; 4])> = None;
    let step: [f64; 4] = std::array::from_fn(|i| 0.1 * (SEARCH_BOX[i][1] - SEARCH_BOX[i][0]));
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
