//! The controller a training run returns, judged as the issue-10 and issue-28 criteria
//! judge it: does it walk the 50-step cap deterministically from (θˢ, ωˢ), on which
//! attractor (model §6.2: only a periodic walk is a gait), how stable is that gait (its
//! period and the spectral radius of the step-to-step map), how fast does it recover from
//! the card's pushes, and how large is its basin over (θ, ω) starts.
//!
//! [`learn_tau`] is the one entry point the binary, the example and the report share:
//! train a seed and evaluate what it returns.

pub mod prefix;

use biped_dynamics::{ModelParams, Variant};
use gait_analysis::{BasinSampling, GridAxis};
use gait_analysis::{BasinSettings, StrideMap};
use qpdw_control::{ControlVector, WalkerEnvConfig};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::evaluation::EVALUATION_CAP;
use crate::compute::evaluation::gait::{WalkedGait, walked_gait};
use crate::compute::learning::{self, Preset, SeedRun, SimulatedSteps, TrainConfig};
use crate::compute::walks;
use crate::infra::stats;
use gait_analysis::AttractorSummary;

/// The card's pushed steps (§7; Table 3).
pub const PUSH_STEPS: [usize; 4] = [10, 20, 30, 40];

/// How a returned controller does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReturnedController {
    /// The seed that learned it.
    pub seed: u64,
    /// τ = (HipAmp, HipDur, KneFlx, KneExt).
    pub tau: [f64; 4],
    /// Episodes completed when it was selected (`None`: the final τ̄).
    pub selected_at: Option<usize>,
    /// First episode (1-based) that walked the training step cap.
    pub first_success: Option<usize>,
    /// First evaluation (episodes completed) whose τ̄ walked the 50-step cap.
    pub first_walking_evaluation: Option<usize>,
    /// Deterministic steps from (θˢ, ωˢ), cap 50.
    pub steps: usize,
    /// How that walk ended.
    pub outcome: String,
    /// What the 50-step walk settled on (periodic of period p, aperiodic, unsettled).
    pub attractor: AttractorSummary,
    /// Period of the gait (periodic walks whose orbit was solved).
    pub period: Option<usize>,
    /// Spectral radius of the gait's map (`None`: no periodic gait; counts as unstable).
    pub spectral_radius: Option<f64>,
    /// Mean recovery steps over the recovered pushes of [`PUSH_STEPS`] (`None`: none
    /// recovered, or the walk is not periodic).
    pub mean_recovery: Option<f64>,
    /// Mean recovery steps when every push of [`PUSH_STEPS`] recovers (`None`
    /// otherwise).
    #[serde(default)]
    pub recovery_all: Option<f64>,
    /// Pushes recovered.
    pub recovered: usize,
    /// Fraction of the basin grid's starts that reach the gait (if scanned; an estimate
    /// when the grid was sampled, [`BasinPlan::Sampled`]).
    pub basin: Option<f64>,
    /// Standard error of `basin` when it was estimated from a sample of the grid
    /// (`None`: every cell walked, exact on the grid, or no basin).
    #[serde(default)]
    pub basin_standard_error: Option<f64>,
    /// c_mt of the undisturbed walk.
    pub c_mt: Option<f64>,
    /// Its actuator part W_act/(m g d) (c_mt − sin ε).
    #[serde(default)]
    pub c_act: Option<f64>,
    /// Speed of the undisturbed walk: distance / time \[m/s\].
    #[serde(default)]
    pub speed: Option<f64>,
    /// Exploration restarts during training.
    pub restarts: usize,
    /// The evaluations' share of the steps the training run simulated (0 without a run).
    #[serde(default)]
    pub evaluation_share: f64,
}

pub use crate::compute::evaluation::stability_descent::STABLE_RECOVERY;

impl ReturnedController {
    /// Walks the 50-step cap on a periodic gait and recovers from every push of
    /// [`PUSH_STEPS`] in at most [`STABLE_RECOVERY`] steps on average: a stable gait in
    /// the sense of the paper's Table 3.
    pub fn is_stable_gait(&self) -> bool {
        self.steps >= EVALUATION_CAP
            && self.attractor.kind == gait_analysis::AttractorKind::Periodic
            && self.recovery_all.is_some_and(|r| r <= STABLE_RECOVERY)
    }
}

/// What the stable-gait test ([`ReturnedController::is_stable_gait`]) and the energy
/// front's constrained optimum read of a judgement: the steps walked, whether the walk
/// is periodic, the mean recovery when every push recovers, c_act and speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StableGaitTest {
    /// Deterministic steps from (θˢ, ωˢ), cap 50.
    pub steps: usize,
    /// Whether the walk settled on a periodic orbit.
    pub periodic: bool,
    /// Mean recovery steps when every push of [`PUSH_STEPS`] recovers (`None`
    /// otherwise, and for a walk that is not periodic).
    pub recovery_all: Option<f64>,
    /// c_act of the undisturbed walk.
    pub c_act: Option<f64>,
    /// Its speed \[m/s\].
    pub speed: Option<f64>,
}

impl StableGaitTest {
    /// The test's fields of a full judgement.
    pub fn of(judged: &ReturnedController) -> StableGaitTest {
        StableGaitTest {
            steps: judged.steps,
            periodic: judged.attractor.kind == gait_analysis::AttractorKind::Periodic,
            recovery_all: judged.recovery_all,
            c_act: judged.c_act,
            speed: judged.speed,
        }
    }

    /// [`ReturnedController::is_stable_gait`].
    pub fn is_stable_gait(&self) -> bool {
        self.steps >= EVALUATION_CAP
            && self.periodic
            && self.recovery_all.is_some_and(|r| r <= STABLE_RECOVERY)
    }
}

/// [`StableGaitTest::of`] the judgement of `tau` ([`judge`]), bit for bit, walking only
/// what the test reads: no Newton solve of the orbit, no pushed walk for a walk short of
/// the cap or not periodic, and the pushed walk branched off the undisturbed one at the
/// first push and stopped at the first push that does not recover
/// ([`PushedStop::FirstUnrecovered`](crate::compute::evaluation::pushed::PushedStop)).
pub fn stable_gait_test(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
) -> Result<StableGaitTest, ExperimentError> {
    use crate::compute::evaluation::pushed::{PushedStop, walk_pushed};
    let model = params.check(Variant::KneeFree)?;
    let mut episode = qpdw_control::WalkingEpisode::new(model, env.theta0, env.omega0)?;
    episode.walk(tau, PUSH_STEPS[0])?;
    let branch = episode.clone();
    let walk = episode.walk(tau, EVALUATION_CAP)?;
    let energy = crate::compute::evaluation::energy::measure(params, &walk);
    let attractor = walks::attractor_of(&walk.steps)?;
    let periodic = attractor.is_periodic();
    let recovery_all = if walk.steps_walked < EVALUATION_CAP || !periodic {
        None
    } else {
        let orbit = attractor.orbit_theta();
        let stop = PushedStop::FirstUnrecovered;
        let pushed = walk_pushed(branch, tau, &PUSH_STEPS, EVALUATION_CAP, &orbit, stop)?;
        let all: Option<Vec<usize>> = pushed.recoveries(&PUSH_STEPS, &orbit).into_iter().collect();
        all.map(|a| a.iter().sum::<usize>() as f64 / a.len().max(1) as f64)
    };
    Ok(StableGaitTest {
        steps: walk.steps_walked,
        periodic,
        recovery_all,
        c_act: energy.map(|e| e.c_act),
        speed: energy.map(|e| e.speed),
    })
}

/// A `count × count` basin grid over the report's (θ, ω) window (θ ∈ [0.1, 1] rad,
/// ω ∈ [0, 3] rad/s, 20-step cap, tolerance 1e-3).
pub fn basin_grid(count: usize) -> BasinSettings {
    let mut g = BasinSettings::card_default();
    g.theta = GridAxis { count, ..g.theta };
    g.omega = GridAxis { count, ..g.omega };
    g
}

/// How a study measures a controller's basin fraction over a grid of starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BasinPlan {
    /// Every cell of the grid ([`gait_analysis::basin()`]): exact on the grid.
    Grid(BasinSettings),
    /// A stratified random sample of the grid's cells, with the estimate's standard error
    /// ([`gait_analysis::sampled_fraction`]).
    Sampled(BasinSettings, BasinSampling),
}

impl BasinPlan {
    /// The studies' plan: the `count × count` grid of [`basin_grid`] sampled with
    /// [`BasinSampling::DEFAULT`] (3 × 3 blocks, 3 cells each: a third of the cells;
    /// the same cells for every controller, so that controllers compare on one sample).
    pub fn sampled(count: usize) -> BasinPlan {
        BasinPlan::Sampled(basin_grid(count), BasinSampling::DEFAULT)
    }

    /// The basin fraction of `fp` under `map` and its standard error (`None` for the
    /// full grid).
    fn fraction(
        &self,
        map: &StrideMap,
        fp: &gait_analysis::FixedPoint,
    ) -> Result<(f64, Option<f64>), ExperimentError> {
        Ok(match self {
            BasinPlan::Grid(grid) => {
                let b = gait_analysis::basin(map, fp, grid)?;
                (
                    b.counts.converged as f64 / b.cells.len().max(1) as f64,
                    None,
                )
            }
            BasinPlan::Sampled(grid, sampling) => {
                let e = gait_analysis::sampled_fraction(map, fp, grid, sampling)?;
                (e.fraction, Some(e.standard_error))
            }
        })
    }
}

/// Judges a controller τ (learned by `run`, if given): walk, gait, pushes and, with
/// `basin`, the basin fraction over every cell of that grid.
pub fn judge(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    run: Option<&SeedRun>,
    basin: Option<&BasinSettings>,
) -> Result<ReturnedController, ExperimentError> {
    let plan = basin.map(|g| BasinPlan::Grid(*g));
    judge_with(params, env, tau, run, plan.as_ref())
}

/// [`judge`] with the basin measured as `basin` plans it (the whole grid or a sample).
pub fn judge_with(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    run: Option<&SeedRun>,
    basin: Option<&BasinPlan>,
) -> Result<ReturnedController, ExperimentError> {
    let model = params.check(Variant::KneeFree)?;
    let WalkedGait {
        summary: walk,
        attractor,
        gait,
    } = walked_gait(&model, env, tau, None)?;
    let dist = card_pushes(params, env, tau, walk.clone())?;
    let energy = crate::compute::evaluation::energy::measure(params, &walk);
    let (basin, basin_standard_error) = match (&gait, basin) {
        (Some(fp), Some(plan)) => {
            let map = StrideMap::new(model.clone(), gait_analysis::Control::Intermittent(tau));
            let (fraction, se) = plan.fraction(&map, fp)?;
            (Some(fraction), se)
        }
        _ => (None, None),
    };
    let cap = env.max_steps;
    Ok(ReturnedController {
        seed: run.map_or(0, |r| r.seed),
        tau: tau.to_array(),
        selected_at: run.and_then(|r| r.returned_episode),
        first_success: run.and_then(|r| r.first_success(cap).map(|i| i + 1)),
        first_walking_evaluation: run.and_then(|r| {
            r.evaluations
                .iter()
                .find(|e| e.steps >= EVALUATION_CAP)
                .map(|e| e.episode)
        }),
        steps: walk.steps_walked,
        outcome: walk.outcome.name().to_string(),
        attractor: AttractorSummary::from(&attractor),
        period: gait.as_ref().map(|g| g.period),
        spectral_radius: gait.as_ref().map(|g| g.spectral_radius),
        mean_recovery: dist.mean_recovery,
        recovery_all: dist.recovery_of_all(),
        recovered: dist.recovered(),
        basin,
        basin_standard_error,
        c_mt: walk.c_mt,
        c_act: energy.map(|e| e.c_act),
        speed: energy.map(|e| e.speed),
        restarts: run.map_or(0, |r| r.restarts),
        evaluation_share: run.map_or(0.0, |r| r.simulated_steps.evaluation_share()),
    })
}

/// The card's pushes ([`PUSH_STEPS`]) against `steady`, the undisturbed 50-step walk
/// of `tau` from `env`'s start (walked once, shared with the gait's judgement).
fn card_pushes(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    steady: qpdw_control::WalkSummary,
) -> Result<walks::DisturbanceRun, ExperimentError> {
    walks::disturbance_of(
        params,
        env.theta0,
        env.omega0,
        tau,
        &PUSH_STEPS,
        EVALUATION_CAP,
        steady,
    )
}

/// Trains one seed (no checkpoints) and judges the controller it returns: the shared
/// entry point of `qpdw train`, the example and the report.
pub fn learn_tau(
    params: &ModelParams,
    config: &TrainConfig,
    seed: u64,
    basin: Option<&BasinSettings>,
    on_episode: &(dyn Fn() + Sync),
) -> Result<(SeedRun, ReturnedController), ExperimentError> {
    let model = params.check(Variant::KneeFree)?;
    let run = learning::train_seed(&model, config, seed, None, on_episode)?;
    let judged = judge(
        params,
        &config.env,
        ControlVector::from_array(run.returned)?,
        Some(&run),
        basin,
    )?;
    Ok((run, judged))
}

/// One preset over one seed set, judged by the issue-10 criteria.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PresetStudy {
    /// The preset.
    pub preset: Preset,
    /// Episodes per seed.
    pub episodes: usize,
    /// One row per seed, in seed order.
    pub rows: Vec<ReturnedController>,
    /// Seeds whose returned controller walks the 50-step cap.
    pub walking: usize,
    /// Seeds whose returned controller walks the cap on a periodic gait.
    #[serde(default)]
    pub periodic: usize,
    /// Seeds whose returned controller is a stable gait
    /// ([`ReturnedController::is_stable_gait`]: periodic, every push recovered in
    /// ≤ [`STABLE_RECOVERY`] steps on average).
    #[serde(default)]
    pub stable_gaits: usize,
    /// Median spectral radius over the seeds (no gait counts as unstable, +∞; `None`,
    /// null in JSON, when the median itself is unstable).
    pub median_spectral_radius: Option<f64>,
    /// Mean over the seeds with a recovered push of their mean recovery.
    pub mean_recovery: Option<f64>,
    /// Median basin fraction over the seeds (no gait counts as 0).
    pub median_basin: Option<f64>,
    /// Largest standard error of a seed's sampled basin fraction (`None`: no basin, or
    /// every grid walked in full). The median of the estimates is within the largest
    /// estimation error of the median of the grid fractions (the median moves by no
    /// more than its largest argument does).
    #[serde(default)]
    pub max_basin_standard_error: Option<f64>,
    /// Median c_mt over the seeds' undisturbed walks (those that went somewhere).
    #[serde(default)]
    pub median_c_mt: Option<f64>,
    /// Median speed over the seeds' undisturbed walks \[m/s\].
    #[serde(default)]
    pub median_speed: Option<f64>,
    /// Simulated steps to the first stable walker τ̄ held by the learner
    /// ([`crate::compute::cost::first_stable_of_run`]).
    pub cost: crate::compute::cost::CostStudy,
    /// The learner's own policy at the end: its final τ̄ judged like the returned
    /// controller, and how its stochastic episodes walk (empty without the runs).
    pub final_policy: Option<FinalPolicy>,
}

/// The learner's own policy after the last episode (issue 20): the final τ̄ (the policy
/// mean, no selection) judged as the returned controller is, and the stochastic policy's
/// walking rate over the last [`WALKING_RATE_WINDOW`] episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FinalPolicy {
    /// One row per seed: the final τ̄, judged.
    pub rows: Vec<ReturnedController>,
    /// Seeds whose final τ̄ walks the 50-step cap.
    pub walking: usize,
    /// Seeds whose final τ̄ walks the cap on a periodic gait.
    #[serde(default)]
    pub periodic: usize,
    /// Seeds whose final τ̄ is a stable gait ([`ReturnedController::is_stable_gait`]).
    #[serde(default)]
    pub stable_gaits: usize,
    /// Median spectral radius of the final τ̄'s gaits (no gait: +∞).
    pub median_spectral_radius: Option<f64>,
    /// Mean over the seeds with a recovered push of their mean recovery.
    pub mean_recovery: Option<f64>,
    /// Median basin fraction (if scanned).
    pub median_basin: Option<f64>,
    /// Largest standard error of a seed's sampled basin fraction (as in
    /// [`PresetStudy::max_basin_standard_error`]).
    #[serde(default)]
    pub max_basin_standard_error: Option<f64>,
    /// Median c_mt of the final τ̄'s undisturbed walks.
    #[serde(default)]
    pub median_c_mt: Option<f64>,
    /// Median speed of the final τ̄'s undisturbed walks \[m/s\].
    #[serde(default)]
    pub median_speed: Option<f64>,
    /// Seeds whose final τ̄ is the returned controller (so its row is that row).
    pub same_as_returned: usize,
    /// Per seed: share of the last [`WALKING_RATE_WINDOW`] episodes that reached the cap.
    pub walking_rate_end: Vec<f64>,
    /// Seeds where at least half of those episodes reached the cap.
    pub policy_walks: usize,
    /// Mean over the seeds of the steps of those episodes.
    pub mean_tail_steps: f64,
}

/// Judges the final τ̄ of every run (reusing the returned controller's row where they
/// are the same τ) and the stochastic policy's tail.
fn final_policy(
    params: &ModelParams,
    config: &TrainConfig,
    runs: &[SeedRun],
    returned: &[ReturnedController],
    basin: Option<&BasinPlan>,
) -> Result<FinalPolicy, ExperimentError> {
    let rows: Vec<ReturnedController> = runs
        .par_iter()
        .zip(returned)
        .map(|(r, ret)| {
            let tau = r.mean_after(r.episodes.len()).unwrap_or([0.0; 4]);
            if tau == ret.tau {
                Ok(ret.clone())
            } else {
                judge_with(
                    params,
                    &config.env,
                    ControlVector::from_array(tau)?,
                    Some(r),
                    basin,
                )
            }
        })
        .collect::<Result<_, ExperimentError>>()?;
    let same = rows
        .iter()
        .zip(returned)
        .filter(|(f, r)| f.tau == r.tau)
        .count();
    let cap = config.env.max_steps;
    let rates: Vec<f64> = runs.iter().map(|r| walking_rate_end(r, cap)).collect();
    let tails: Vec<f64> = runs
        .iter()
        .map(|r| {
            let tail = tail_of(r);
            tail.iter().map(|e| e.steps as f64).sum::<f64>() / tail.len().max(1) as f64
        })
        .collect();
    let agg = aggregate(config.preset, config.episodes, rows, basin.is_some());
    Ok(FinalPolicy {
        walking: agg.walking,
        periodic: agg.periodic,
        stable_gaits: agg.stable_gaits,
        median_spectral_radius: agg.median_spectral_radius,
        mean_recovery: agg.mean_recovery,
        median_basin: agg.median_basin,
        max_basin_standard_error: agg.max_basin_standard_error,
        median_c_mt: agg.median_c_mt,
        median_speed: agg.median_speed,
        same_as_returned: same,
        policy_walks: rates.iter().filter(|&&x| x >= 0.5).count(),
        walking_rate_end: rates,
        mean_tail_steps: stats::mean(&tails).unwrap_or(0.0),
        rows: agg.rows,
    })
}

/// Judges every seed's returned controller and aggregates; with `basin`, every cell of
/// that grid is walked.
pub fn study_runs(
    params: &ModelParams,
    config: &TrainConfig,
    runs: &[SeedRun],
    basin: Option<&BasinSettings>,
) -> Result<PresetStudy, ExperimentError> {
    let plan = basin.map(|g| BasinPlan::Grid(*g));
    study_runs_with(params, config, runs, plan.as_ref())
}

/// [`study_runs`] with the basins measured as `basin` plans them.
pub fn study_runs_with(
    params: &ModelParams,
    config: &TrainConfig,
    runs: &[SeedRun],
    basin: Option<&BasinPlan>,
) -> Result<PresetStudy, ExperimentError> {
    let rows: Vec<ReturnedController> = runs
        .par_iter()
        .map(|r| {
            judge_with(
                params,
                &config.env,
                ControlVector::from_array(r.returned)?,
                Some(r),
                basin,
            )
        })
        .collect::<Result<_, _>>()?;
    let model = params.check(Variant::KneeFree)?;
    let firsts = runs
        .par_iter()
        .map(|r| crate::compute::cost::first_stable_of_run(&model, &config.env, r))
        .collect::<Result<Vec<_>, _>>()?;
    // The final τ̄'s basin only where the learner's own policy is the point (a steered
    // learner); elsewhere the returned controller's basin is the costly part already.
    let final_basin = basin.filter(|_| config.preset.spec().trust_region.is_some());
    let policy = final_policy(params, config, runs, &rows, final_basin)?;
    let mut study = aggregate(config.preset, config.episodes, rows, basin.is_some());
    study.cost = crate::compute::cost::CostStudy::new(config.preset.name(), firsts);
    study.final_policy = Some(policy);
    Ok(study)
}

/// Aggregates judged rows (nulls count as unstable / empty basin).
pub fn aggregate(
    preset: Preset,
    episodes: usize,
    rows: Vec<ReturnedController>,
    with_basin: bool,
) -> PresetStudy {
    let rho: Vec<f64> = rows
        .iter()
        .map(|r| r.spectral_radius.unwrap_or(f64::INFINITY))
        .collect();
    let rec: Vec<f64> = rows.iter().filter_map(|r| r.mean_recovery).collect();
    let basin: Vec<f64> = rows.iter().map(|r| r.basin.unwrap_or(0.0)).collect();
    let c_mt: Vec<f64> = rows.iter().filter_map(|r| r.c_mt).collect();
    let speed: Vec<f64> = rows.iter().filter_map(|r| r.speed).collect();
    PresetStudy {
        preset,
        episodes,
        walking: rows.iter().filter(|r| r.steps >= EVALUATION_CAP).count(),
        periodic: rows
            .iter()
            .filter(|r| r.steps >= EVALUATION_CAP && r.attractor.period.is_some())
            .count(),
        stable_gaits: rows.iter().filter(|r| r.is_stable_gait()).count(),
        median_spectral_radius: stats::median_with_infinity(&rho),
        mean_recovery: stats::mean(&rec),
        median_basin: if with_basin {
            stats::median(&basin)
        } else {
            None
        },
        max_basin_standard_error: rows
            .iter()
            .filter_map(|r| r.basin_standard_error)
            .reduce(f64::max),
        median_c_mt: stats::median(&c_mt),
        median_speed: stats::median(&speed),
        cost: crate::compute::cost::CostStudy::new(preset.name(), Vec::new()),
        final_policy: None,
        rows,
    }
}

/// Trains `preset` on every seed (in parallel, seed order kept) and studies the result
/// ([`study_runs_with`]).
pub fn study(
    params: &ModelParams,
    config: &TrainConfig,
    seeds: &[u64],
    basin: Option<&BasinPlan>,
) -> Result<PresetStudy, ExperimentError> {
    let model = params.check(Variant::KneeFree)?;
    let runs = learning::train_many(&model, config, seeds, None, &|| {})?;
    study_runs_with(params, config, &runs, basin)
}

/// One seed of [`TrainReport`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainSeed {
    /// The seed.
    pub seed: u64,
    /// The controller the learner returns, (HipAmp, HipDur, KneFlx, KneExt): the best
    /// evaluated τ̄ with selection, else the final τ̄.
    pub tau: [f64; 4],
    /// Episodes completed when `tau` was evaluated (`None`: the final τ̄, no selection).
    pub returned_episode: Option<usize>,
    /// The policy mean τ̄ after the last episode (whatever the learner returns).
    pub final_tau: [f64; 4],
    /// First episode (1-based) that reached the training step cap (20).
    pub first_success: Option<usize>,
    /// Share of the last [`WALKING_RATE_WINDOW`] training episodes that reached the step
    /// cap (how well the stochastic policy itself walks at the end).
    pub walking_rate_end: f64,
    /// Deterministic steps of `tau` from (θˢ, ωˢ) under the 50-step cap.
    pub steps: usize,
    /// What `tau`'s 50-step walk settled on: `{"kind": "periodic" | "aperiodic" |
    /// "unsettled", "period": p or null}`.
    pub attractor: AttractorSummary,
    /// Spectral radius of `tau`'s periodic gait; `None` (null): no periodic gait, which
    /// counts as unstable.
    pub spectral_radius: Option<f64>,
    /// Mean recovery steps of `tau` over the card's four pushes ([`PUSH_STEPS`]); `None`
    /// (null) if a push is not recovered, the walk does not reach them, or the walk is
    /// not periodic (no recovery is defined then).
    pub recovery: Option<f64>,
    /// Walker steps simulated by the training run, by purpose.
    pub simulated_steps: SimulatedSteps,
    /// The start θˢ of the learning episodes and of this judgement \[rad\].
    pub theta0: f64,
    /// The start ωˢ \[rad/s\] (stage 1's; on level ground or uphill, stage 1's on
    /// the card's slope: docs/model.md §8).
    pub omega0: f64,
    /// c_mt of `tau`'s undisturbed walk (`None`: it went nowhere).
    pub c_mt: Option<f64>,
    /// Its speed, distance / time \[m/s\].
    pub speed: Option<f64>,
}

/// Episodes at the end of a training run whose walking rate is reported.
pub const WALKING_RATE_WINDOW: usize = 40;

/// The last [`WALKING_RATE_WINDOW`] episodes of `run` (all of them in a shorter run).
fn tail_of(run: &SeedRun) -> &[crate::compute::learning::EpisodeStat] {
    &run.episodes[run.episodes.len().saturating_sub(WALKING_RATE_WINDOW)..]
}

/// Share of the last [`WALKING_RATE_WINDOW`] episodes of `run` that reached `cap` steps
/// (0 for a run without episodes).
pub fn walking_rate_end(run: &SeedRun, cap: usize) -> f64 {
    let tail = tail_of(run);
    if tail.is_empty() {
        return 0.0;
    }
    tail.iter().filter(|e| e.steps >= cap).count() as f64 / tail.len() as f64
}

/// What `qpdw train --json` prints: one object per run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    /// Preset name.
    pub preset: String,
    /// Episodes per seed.
    pub episodes: usize,
    /// The checkpoint the learners were warm-started from (not written out when none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_from: Option<crate::compute::learning::InitFrom>,
    /// One entry per seed, in seed order.
    pub seeds: Vec<TrainSeed>,
}

/// The [`TrainReport`] of finished runs (each returned controller walked and analysed; in
/// parallel, seed order kept).
pub fn train_report(
    params: &ModelParams,
    config: &TrainConfig,
    runs: &[SeedRun],
) -> Result<TrainReport, ExperimentError> {
    let model = params.check(Variant::KneeFree)?;
    let seeds = runs
        .par_iter()
        .map(|r| {
            let tau = ControlVector::from_array(r.returned)?;
            let walked = walked_gait(&model, &config.env, tau, None)?;
            let steps = walked.summary.steps_walked;
            let recovery = if steps >= EVALUATION_CAP && walked.attractor.is_periodic() {
                card_pushes(params, &config.env, tau, walked.summary.clone())?.recovery_of_all()
            } else {
                None
            };
            Ok(TrainSeed {
                seed: r.seed,
                tau: r.returned,
                returned_episode: r.returned_episode,
                final_tau: r.mean_after(r.episodes.len()).unwrap_or([0.0; 4]),
                first_success: r.first_success(config.env.max_steps).map(|i| i + 1),
                walking_rate_end: walking_rate_end(r, config.env.max_steps),
                steps,
                attractor: AttractorSummary::from(&walked.attractor),
                spectral_radius: walked.spectral_radius(),
                recovery,
                simulated_steps: r.simulated_steps,
                theta0: config.env.theta0,
                omega0: config.env.omega0,
                c_mt: walked.summary.c_mt,
                speed: walks::speed(&walked.summary),
            })
        })
        .collect::<Result<_, ExperimentError>>()?;
    Ok(TrainReport {
        preset: config.preset.name().to_string(),
        episodes: config.episodes,
        init_from: config.init_from.clone(),
        seeds,
    })
}

/// τ's across the search box for the tests of the shortened judgements: falls, walks
/// that are not periodic, periodic walks with an unrecovered push, stable gaits.
#[cfg(test)]
pub(crate) const PROBE_TAUS: [[f64; 4]; 14] = [
    [0.9, 0.2, 0.9, 0.5],
    [1.0, 0.2, 0.9, 0.5],
    [1.02, 0.227, 0.92, 0.48],
    [0.7, 0.17, 0.93, 0.51],
    [2.0, 0.1, 0.9, 0.1],
    [1.4, 0.15, 0.5, 0.9],
    [0.5, 0.3, 0.7, 0.3],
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
    [2.1681, 0.1262, 0.9002, 0.1583],
    [0.0, 0.0, 0.0, 0.0],
    [1.6, 0.25, 0.3, 0.6],
    [2.05488, 0.1353, 0.216, 0.3204],
    [1.21568, 0.21032, 0.2716, 0.8911],
];

#[cfg(test)]
mod tests {
    use super::*;

    /// The stable-gait test without the Newton solve and with the pushed walk stopped is
    /// the full judgement's, bit for bit, on every kind of walk.
    #[test]
    fn the_stable_gait_test_is_the_judgements() {
        let params = ModelParams::default();
        let env = crate::compute::stage1::learning_env(&params).unwrap();
        let mut kinds = [0usize; 4];
        for tau in PROBE_TAUS {
            let tau = ControlVector::from_array(tau).unwrap();
            let full = StableGaitTest::of(&judge(&params, &env, tau, None, None).unwrap());
            let fast = stable_gait_test(&params, &env, tau).unwrap();
            assert_eq!(fast, full, "{tau:?}");
            let kind = match (
                full.steps >= EVALUATION_CAP,
                full.periodic,
                full.recovery_all,
            ) {
                (false, ..) => 0,
                (true, false, _) => 1,
                (true, true, None) => 2,
                (true, true, Some(_)) => 3,
            };
            kinds[kind] += 1;
        }
        assert!(
            kinds.iter().all(|&k| k > 0),
            "not every kind of walk: {kinds:?}"
        );
    }
}
