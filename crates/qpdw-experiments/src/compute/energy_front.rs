//! Energy-efficient walking (issue 30, the paper's two named future directions): the
//! trade-off between the cost of transport and speed, learned on the card's slope and on
//! level ground, against the model-based constrained optimum.
//!
//! For every slope and every energy weight of the [`FrontConfig`], the `efficient`
//! learner (weight 0: the `stable` preset, which never looks at energy) trains every
//! seed; its final τ̄ (the learner's own policy) is judged as the stability study judges
//! it ([`stability::study_runs_with`]), so every point carries its c_mt, speed and
//! recovery. The reference is the model-based constrained optimum
//! ([`constrained_optimum`]): Nelder–Mead on c_act among τ whose gait is a stable gait
//! (periodic, every card push recovered, mean recovery ≤ 2.5 steps) at
//! [`REFERENCE_SPEED_FLOOR`], started from the cheapest learned stable gaits.

use biped_dynamics::{ModelParams, Variant};
use qpdw_control::{ControlVector, WalkerEnvConfig};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::evaluation::EnergyTerm;
use crate::compute::evaluation::polish::{box_step, clamp_box, nelder_mead};
use crate::compute::learning::{self, LearnerSpec, Preset, SeedRun, TrainConfig};
use crate::compute::stability::{self, PresetStudy, ReturnedController, StableGaitTest};
use crate::compute::stage1;

/// Settings of the energy front.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrontConfig {
    /// Slopes ε \[rad\] (the card's 0.03 and level ground).
    pub slopes: Vec<f64>,
    /// Energy weights of the evaluation ([`EnergyTerm::weight`]); 0 is the `stable`
    /// preset.
    pub weights: Vec<f64>,
    /// Seeds per (slope, weight).
    pub seeds: Vec<u64>,
    /// Episodes per seed.
    pub episodes: usize,
    /// Starts of the constrained optimum: the cheapest this many learned stable gaits
    /// of the slope.
    pub optimum_starts: usize,
    /// Nelder–Mead iterations per start.
    pub optimum_iterations: usize,
}

impl Default for FrontConfig {
    /// ε ∈ {0.03, 0}, weights {0, the efficient preset's}, seeds 0..16, 500 episodes,
    /// the optimum from the 4 cheapest learned gaits with 60 iterations each.
    fn default() -> Self {
        FrontConfig {
            slopes: vec![0.03, 0.0],
            weights: vec![0.0, EnergyTerm::default().weight],
            seeds: (0..16).collect(),
            episodes: 500,
            optimum_starts: 4,
            optimum_iterations: 60,
        }
    }
}

/// Speed floor \[m/s\] of the constrained optimum: the constrained search's
/// (the `efficient` learner's own floor, [`EnergyTerm::speed_floor`], is a little
/// higher, so that its final τ̄ stays above this one).
pub const REFERENCE_SPEED_FLOOR: f64 = 0.35;

/// At most this many slopes, and this many weights, in one front.
pub const MAX_FRONT_LIST: usize = 16;
/// At most this many starts of the constrained optimum.
pub const MAX_OPTIMUM_STARTS: usize = 64;

impl FrontConfig {
    /// Checks every setting before any work: 1 to [`MAX_FRONT_LIST`] slopes (each
    /// |ε| < π/4) and weights (each a valid efficient spec), the seeds and episodes as a
    /// training run's, at most [`MAX_OPTIMUM_STARTS`] starts and
    /// [`MAX_POLISH_ITERATIONS`](crate::infra::limits::MAX_POLISH_ITERATIONS) iterations.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        use crate::infra::limits;
        limits::count("slopes", self.slopes.len(), 1, MAX_FRONT_LIST)?;
        limits::count("weights", self.weights.len(), 1, MAX_FRONT_LIST)?;
        for &s in &self.slopes {
            limits::slope(s)?;
        }
        for &w in &self.weights {
            if !(w.is_finite() && w >= 0.0) {
                return Err(ExperimentError::Config {
                    field: "weights",
                    reason: format!("{w} is not a finite weight ≥ 0"),
                });
            }
            spec_of_weight(w).validate()?;
        }
        limits::train(
            self.seeds.len(),
            self.episodes,
            0,
            self.slopes.len() * self.weights.len(),
        )?;
        limits::count("optimum_starts", self.optimum_starts, 0, MAX_OPTIMUM_STARTS)?;
        limits::count(
            "optimum_iterations",
            self.optimum_iterations,
            0,
            limits::MAX_POLISH_ITERATIONS,
        )?;
        Ok(())
    }
}

/// One (slope, weight) of the front: the study of its runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrontRun {
    /// Slope ε \[rad\].
    pub slope: f64,
    /// Energy weight (0: the stable preset).
    pub weight: f64,
    /// The start (θˢ, ωˢ) the learning episodes used ([`stage1::learning_env`]).
    pub start: [f64; 2],
    /// The runs judged (the final τ̄ in `final_policy`).
    pub study: PresetStudy,
}

/// The model-based constrained optimum of one slope.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConstrainedOptimum {
    /// Slope ε \[rad\].
    pub slope: f64,
    /// Speed floor \[m/s\].
    pub speed_floor: f64,
    /// The τ found.
    pub tau: [f64; 4],
    /// Its judgement (walk, gait, pushes, c_mt, speed).
    pub judged: ReturnedController,
    /// Objective evaluations.
    pub evaluations: usize,
}

/// The whole experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyFront {
    /// The settings.
    pub config: FrontConfig,
    /// One entry per (slope, weight), slopes outer.
    pub runs: Vec<FrontRun>,
    /// One optimum per slope (`None` where no learned stable gait could start it).
    pub optima: Vec<Option<ConstrainedOptimum>>,
}

/// The spec of weight `w`: the stable preset for 0, else the efficient preset with that
/// energy weight.
pub fn spec_of_weight(w: f64) -> LearnerSpec {
    if w == 0.0 {
        return Preset::Stable.spec();
    }
    let mut spec = Preset::Efficient.spec();
    if let Some(term) = &mut spec.evaluation.energy {
        term.weight = w;
    }
    spec
}

/// Runs the front: every (slope, weight, seed) one job of one parallel loop
/// ([`front_runs`]), then every slope's constrained optimum at once; identical for any
/// thread count.
pub fn run(params: &ModelParams, config: &FrontConfig) -> Result<EnergyFront, ExperimentError> {
    config.validate()?;
    let walkers: Vec<ModelParams> = config
        .slopes
        .iter()
        .map(|&slope| ModelParams { slope, ..*params })
        .collect();
    let plan: Vec<(ModelParams, f64, Vec<u64>)> = walkers
        .iter()
        .flat_map(|p| {
            config
                .weights
                .iter()
                .map(|&w| (*p, w, config.seeds.clone()))
        })
        .collect();
    let runs = front_runs(&plan, config.episodes)?;
    let per_slope = config.weights.len();
    let optima = walkers
        .par_iter()
        .zip(runs.par_chunks(per_slope))
        .map(|(p, slope_runs)| optimum_of(p, slope_runs, config))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(EnergyFront {
        config: config.clone(),
        runs,
        optima,
    })
}

/// The constrained optimum of the walker `params` started from the cheapest
/// `config.optimum_starts` stable gaits of `runs` (its runs; `None` if they have none).
pub fn optimum_of(
    params: &ModelParams,
    runs: &[FrontRun],
    config: &FrontConfig,
) -> Result<Option<ConstrainedOptimum>, ExperimentError> {
    let starts = cheapest_stable(runs.iter(), config.optimum_starts);
    if starts.is_empty() {
        return Ok(None);
    }
    let env = stage1::learning_env(params)?;
    Ok(Some(constrained_optimum(
        params,
        &env,
        &starts,
        config.optimum_iterations,
        REFERENCE_SPEED_FLOOR,
    )?))
}

/// One (slope, weight) of the front: the learner of `weight` ([`spec_of_weight`]) on
/// every seed of `seeds` on the walker `params`, from its learning start
/// ([`stage1::learning_env`]), judged.
pub fn front_run(
    params: &ModelParams,
    weight: f64,
    seeds: &[u64],
    episodes: usize,
) -> Result<FrontRun, ExperimentError> {
    let mut runs = front_runs(&[(*params, weight, seeds.to_vec())], episodes)?;
    runs.pop().ok_or(ExperimentError::Config {
        field: "runs",
        reason: "one run was planned".into(),
    })
}

/// The learner and its settings of one (walker, weight) of the front.
struct FrontSetup {
    model: biped_dynamics::Model,
    spec: LearnerSpec,
    config: TrainConfig,
}

impl FrontSetup {
    fn new(params: &ModelParams, weight: f64, episodes: usize) -> Result<Self, ExperimentError> {
        let env = stage1::learning_env(params)?;
        let config = TrainConfig {
            preset: if weight == 0.0 {
                Preset::Stable
            } else {
                Preset::Efficient
            },
            episodes,
            env,
            ..TrainConfig::default()
        };
        let spec = spec_of_weight(weight);
        spec.validate()?;
        Ok(FrontSetup {
            model: params.check(Variant::KneeFree)?,
            spec,
            config,
        })
    }
}

/// [`front_run`] of each (walker, weight, seeds) of `plan`, with every (run, seed) one
/// job of one parallel loop (the energy-scored runs first: they take longest), then
/// every run's study at once: no core idles in one run's last seeds while another run
/// waits. The same runs as [`front_run`] of each, for any thread count.
pub fn front_runs(
    plan: &[(ModelParams, f64, Vec<u64>)],
    episodes: usize,
) -> Result<Vec<FrontRun>, ExperimentError> {
    let seeds = plan.iter().map(|r| r.2.len()).max().unwrap_or(1);
    crate::infra::limits::train(seeds, episodes, 0, plan.len().max(1))?;
    let setups = plan
        .iter()
        .map(|(p, w, _)| FrontSetup::new(p, *w, episodes))
        .collect::<Result<Vec<_>, _>>()?;
    let mut jobs: Vec<(usize, usize)> = plan
        .iter()
        .enumerate()
        .flat_map(|(r, run)| (0..run.2.len()).map(move |i| (r, i)))
        .collect();
    // A stable sort: the energy-scored runs first, each in seed order.
    jobs.sort_by_key(|&(r, _)| plan[r].1 == 0.0);
    let trained = jobs
        .par_iter()
        .with_max_len(1)
        .map(|&(r, i)| {
            let s = &setups[r];
            learning::train_spec_many(&s.model, &s.spec, &s.config, &plan[r].2[i..=i])
        })
        .collect::<Result<Vec<_>, ExperimentError>>()?;
    let mut by_run: Vec<Vec<Option<SeedRun>>> =
        plan.iter().map(|r| vec![None; r.2.len()]).collect();
    for (&(r, i), mut one) in jobs.iter().zip(trained) {
        by_run[r][i] = one.pop();
    }
    plan.par_iter()
        .zip(&setups)
        .zip(by_run)
        .map(|(((params, weight, _), setup), runs)| {
            let runs: Vec<SeedRun> = runs.into_iter().flatten().collect();
            Ok(FrontRun {
                slope: params.slope,
                weight: *weight,
                start: [setup.config.env.theta0, setup.config.env.omega0],
                study: stability::study_runs_with(params, &setup.config, &runs, None)?,
            })
        })
        .collect()
}

/// The final τ̄ of the cheapest `n` stable gaits among `runs` (by c_act).
fn cheapest_stable<'a>(runs: impl Iterator<Item = &'a FrontRun>, n: usize) -> Vec<[f64; 4]> {
    let mut gaits: Vec<(f64, [f64; 4])> = runs
        .filter_map(|r| r.study.final_policy.as_ref())
        .flat_map(|p| p.rows.iter())
        .filter(|r| r.is_stable_gait())
        .filter_map(|r| r.c_act.map(|c| (c, r.tau)))
        .collect();
    gaits.sort_by(|a, b| a.0.total_cmp(&b.0));
    gaits.dedup_by(|a, b| a.1 == b.1);
    gaits.into_iter().take(n).map(|g| g.1).collect()
}

/// Objective of [`constrained_optimum`] (lower is better): c_act of a stable gait at the
/// speed floor; otherwise a penalty above every such value, graded so that the search
/// climbs back: 10 + steps missing for a walk short of the cap, 2 + recovery/10 for a
/// walk that is not a stable gait, 1 + the speed shortfall for a slow one.
pub fn constrained_cost(judged: &ReturnedController, speed_floor: f64) -> f64 {
    constrained_cost_of(&StableGaitTest::of(judged), speed_floor)
}

/// [`constrained_cost`] of what it reads of a judgement.
pub fn constrained_cost_of(test: &StableGaitTest, speed_floor: f64) -> f64 {
    let cap = crate::compute::evaluation::EVALUATION_CAP;
    if test.steps < cap {
        return 10.0 + (cap - test.steps) as f64;
    }
    if !test.is_stable_gait() {
        return 2.0 + test.recovery_all.unwrap_or(10.0).min(10.0) / 10.0;
    }
    let speed = test.speed.unwrap_or(0.0);
    if speed < speed_floor {
        return 1.0 + (speed_floor - speed);
    }
    test.c_act.unwrap_or(1.0)
}

/// The model-based constrained optimum: Nelder–Mead (initial simplex 5 % of the
/// [`SEARCH_BOX`](crate::compute::evaluation::polish::SEARCH_BOX) width) on [`constrained_cost`] from each start, in parallel; the best
/// over the starts (ties to the earlier start).
pub fn constrained_optimum(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    starts: &[[f64; 4]],
    iterations: usize,
    speed_floor: f64,
) -> Result<ConstrainedOptimum, ExperimentError> {
    crate::infra::limits::count(
        "optimum_iterations",
        iterations,
        0,
        crate::infra::limits::MAX_POLISH_ITERATIONS,
    )?;
    let step = box_step(0.05);
    let results = starts
        .par_iter()
        .map(|&start| {
            let mut evaluations = 0usize;
            let mut f = |x: [f64; 4]| -> Result<f64, ExperimentError> {
                evaluations += 1;
                let tau = ControlVector::from_array(clamp_box(x))?;
                // What the cost reads of the judgement, without its orbit's Newton
                // solve (bit for bit the judgement's: `stable_gait_test`).
                let test = stability::stable_gait_test(params, env, tau)?;
                Ok(constrained_cost_of(&test, speed_floor))
            };
            let (x, v) = nelder_mead(&mut f, clamp_box(start), step, iterations)?;
            Ok((v, clamp_box(x), evaluations))
        })
        .collect::<Result<Vec<_>, ExperimentError>>()?;
    let evaluations = results.iter().map(|r| r.2).sum();
    let (_, tau, _) = results
        .into_iter()
        .reduce(|a, b| if b.0 < a.0 { b } else { a })
        .ok_or(ExperimentError::Config {
            field: "starts",
            reason: "at least one start is needed".into(),
        })?;
    let judged = stability::judge(params, env, ControlVector::from_array(tau)?, None, None)?;
    Ok(ConstrainedOptimum {
        slope: params.slope,
        speed_floor,
        tau,
        judged,
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The runs of a plan in one loop are each run's own (`front_run`), on one thread
    /// and on three.
    #[test]
    fn front_runs_are_each_runs_for_any_thread_count() {
        let card = ModelParams::default();
        let level = ModelParams { slope: 0.0, ..card };
        let plan = [
            (level, 0.0, vec![0, 1]),
            (card, EnergyTerm::default().weight, vec![2]),
            (level, EnergyTerm::default().weight, vec![3, 4]),
        ];
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| front_runs(&plan, 40).unwrap())
        };
        let one = on(1);
        assert_eq!(one, on(3));
        for (run, (p, w, seeds)) in one.iter().zip(&plan) {
            assert_eq!(run, &front_run(p, *w, seeds, 40).unwrap());
        }
    }

    /// The constrained optimum with the shortened test is the Nelder–Mead of the full
    /// judgement's cost: the same point, value and evaluations.
    #[test]
    fn the_optimum_is_the_judgements() {
        let params = ModelParams::default();
        let env = stage1::learning_env(&params).unwrap();
        let start = [
            1.085425021668105,
            0.16325624591566423,
            0.0,
            0.26191531778851096,
        ];
        let mut evaluations = 0;
        let mut f = |x: [f64; 4]| -> Result<f64, ExperimentError> {
            evaluations += 1;
            let tau = ControlVector::from_array(clamp_box(x))?;
            let judged = stability::judge(&params, &env, tau, None, None)?;
            Ok(constrained_cost(&judged, REFERENCE_SPEED_FLOOR))
        };
        let (x, v) = nelder_mead(&mut f, start, box_step(0.05), 6).unwrap();
        let o = constrained_optimum(&params, &env, &[start], 6, REFERENCE_SPEED_FLOOR).unwrap();
        assert_eq!(o.tau, clamp_box(x));
        assert_eq!(o.evaluations, evaluations);
        assert_eq!(
            constrained_cost(&o.judged, REFERENCE_SPEED_FLOOR).to_bits(),
            v.to_bits()
        );
    }
}
