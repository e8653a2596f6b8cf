//! One function per `qpdw` subcommand: it runs the experiment (the compute layer, a
//! function from settings to a serializable result), writes the result's files (the
//! render layer, [`crate::render::figures`]) and returns the result for the binary to print.
//! The binary (`qpdw-cli`) parses arguments into the requests below and calls one of
//! these; `qpdw simulate` and `qpdw report` call [`crate::compute::simulate::simulate`] and
//! [`crate::report::run`].

use std::path::{Path, PathBuf};

use biped_dynamics::{Accuracy, ModelParams, Variant};
use qpdw_control::{ControlVector, WalkerEnvConfig};
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::analysis::{self, BasinReport, BasinRunSettings, ContinuationReport};
use crate::compute::learning::checkpoint;
use crate::compute::learning::{self, InitFrom, LearnerSpec, Preset, Schedule, TrainConfig};
use crate::compute::reward_landscape::RewardGrid;
use crate::compute::stability::TrainReport;
use crate::compute::stage1::{self, Stage1Config, Stage1Result};
use crate::compute::walks::{self, DisturbanceRun, Energy, RecordedWalk, SlopeStudy};
use crate::infra::{io, limits};
use crate::render::animate::{self, Animation, AnimationSpec, RenderOptions};
use crate::render::figures::reward::{self, Fig3Files};
use crate::render::figures::{self, Outputs};

/// Where the control vector of a walk comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TauChoice {
    /// Given on the command line.
    Given(ControlVector),
    /// Learned: the controller the `stable` learner returns after 500 episodes on this
    /// seed (see [`learned_tau`]).
    Learned {
        /// The learner's seed.
        seed: u64,
    },
}

/// The control vector a command walked, and the seed it was learned on (`None`: given).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChosenTau {
    /// The control vector.
    pub tau: ControlVector,
    /// The learner's seed, if it was learned.
    pub learned_seed: Option<u64>,
}

/// Episodes of the learner behind [`TauChoice::Learned`].
pub const LEARNED_TAU_EPISODES: usize = 500;

/// The controller the default learner ([`Preset::default`]) returns after [`LEARNED_TAU_EPISODES`] episodes on
/// `seed` (no checkpoints): the default τ of the walking subcommands.
pub fn learned_tau(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    seed: u64,
) -> Result<ControlVector, ExperimentError> {
    let model = learning::knee_free(params)?;
    let tc = TrainConfig {
        preset: Preset::default(),
        episodes: LEARNED_TAU_EPISODES,
        env: *env,
        checkpoint_every: 0,
        ..TrainConfig::default()
    };
    let run = learning::train_seed(&model, &tc, seed, None, &|| {})?;
    Ok(ControlVector::from_array(run.returned)?)
}

/// The control vector of `choice` (learning it from (θˢ, ωˢ) of `env` if asked).
pub fn choose_tau(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    choice: TauChoice,
) -> Result<ChosenTau, ExperimentError> {
    Ok(match choice {
        TauChoice::Given(tau) => ChosenTau {
            tau,
            learned_seed: None,
        },
        TauChoice::Learned { seed } => ChosenTau {
            tau: learned_tau(params, env, seed)?,
            learned_seed: Some(seed),
        },
    })
}

/// `qpdw energy-front`: the energy front ([`crate::compute::energy_front::run`]) and
/// its files ([`figures::energy::write_energy_front`]).
pub fn energy_front(
    params: &ModelParams,
    config: &crate::compute::energy_front::FrontConfig,
    out: &Outputs,
) -> Result<crate::compute::energy_front::EnergyFront, ExperimentError> {
    let front = crate::compute::energy_front::run(params, config)?;
    figures::energy::write_energy_front(&front, out)?;
    Ok(front)
}

/// `qpdw adapt`: the adaptation experiment ([`crate::compute::adapt::run`]) and its
/// files ([`figures::adapt::write_adapt`]: `adapt.json`, `adapt.svg`).
pub fn adapt(
    params: &ModelParams,
    config: &crate::compute::adapt::AdaptConfig,
    out: &Outputs,
) -> Result<crate::compute::adapt::AdaptStudy, ExperimentError> {
    let study = crate::compute::adapt::run(params, config)?;
    figures::adapt::write_adapt(&study, out)?;
    Ok(study)
}

/// `qpdw adapt --slopes`: the learner from scratch on other slopes
/// ([`crate::compute::adapt::slopes::from_scratch`]) and `adapt_slopes.json`.
pub fn adapt_slopes(
    params: &ModelParams,
    config: &crate::compute::adapt::slopes::SlopesConfig,
    out: &Outputs,
) -> Result<crate::compute::adapt::slopes::SlopeTable, ExperimentError> {
    let table = crate::compute::adapt::slopes::from_scratch(params, config)?;
    figures::adapt::write_slopes(&table, out)?;
    Ok(table)
}

/// `qpdw stage1`: the scan, [`figures::write_stage1`].
pub fn stage1(params: &ModelParams, out: &Outputs) -> Result<Stage1Result, ExperimentError> {
    let r = stage1::run(params, &Stage1Config::default())?;
    figures::write_stage1(&r, out)?;
    Ok(r)
}

/// `qpdw passive`: the passive knee walker from stage 1's (θˢ, ωˢ),
/// [`figures::write_passive`].
pub fn passive(params: &ModelParams, out: &Outputs) -> Result<RecordedWalk, ExperimentError> {
    let env = stage1::learning_env(params)?;
    let w = walks::passive_walk(params, &env)?;
    figures::write_passive(&w, params, out)?;
    Ok(w)
}

/// What `qpdw gait` and `qpdw energy` computed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitRun {
    /// The controller walked.
    pub tau: ChosenTau,
    /// The recorded walk.
    pub walk: RecordedWalk,
    /// Its cost of transport.
    pub energy: Energy,
}

/// `qpdw gait` and `qpdw energy`: 50 steps of τ from stage 1's (θˢ, ωˢ),
/// [`figures::write_gait`] and `energy.json`.
pub fn gait(
    params: &ModelParams,
    tau: TauChoice,
    out: &Outputs,
) -> Result<GaitRun, ExperimentError> {
    let env = stage1::learning_env(params)?;
    let tau = choose_tau(params, &env, tau)?;
    let walk = walks::learned_gait(params, &env, tau.tau)?;
    figures::write_gait(&walk, params, out)?;
    let energy = walks::energy(params, &walk.summary);
    io::write_json_atomic(out.data.join("energy.json"), &energy)?;
    Ok(GaitRun { tau, walk, energy })
}

/// `qpdw slopes`: τ on the paper's slopes and a sweep, [`figures::write_slopes`].
pub fn slopes(
    params: &ModelParams,
    tau: TauChoice,
    out: &Outputs,
) -> Result<(ChosenTau, SlopeStudy), ExperimentError> {
    let env = stage1::learning_env(params)?;
    let tau = choose_tau(params, &env, tau)?;
    let study = walks::slope_study(params, &env, tau.tau)?;
    figures::write_slopes(&study, out)?;
    Ok((tau, study))
}

/// `qpdw disturbance`: τ undisturbed and pushed on `push_steps` (50 steps),
/// [`figures::write_disturbance`].
pub fn disturbance(
    params: &ModelParams,
    tau: TauChoice,
    push_steps: &[usize],
    out: &Outputs,
) -> Result<(ChosenTau, DisturbanceRun), ExperimentError> {
    let env = stage1::learning_env(params)?;
    let tau = choose_tau(params, &env, tau)?;
    let r = walks::disturbance(
        params,
        env.theta0,
        env.omega0,
        tau.tau,
        push_steps,
        walks::FIGURE_STEPS,
    )?;
    figures::write_disturbance(&r, out)?;
    Ok((tau, r))
}

/// `qpdw reward`: Fig. 3 on the default grid ([`reward::write_fig3_with`]).
pub fn reward(out: &Outputs) -> Result<Fig3Files, ExperimentError> {
    let grid = RewardGrid::default();
    Ok(reward::write_fig3_with(&out.figures, &grid)?)
}

/// What `qpdw limit-cycle` computed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LimitCycleRun {
    /// The controller (knee-free only).
    pub tau: Option<ChosenTau>,
    /// What the walk settled on, the periodic orbit solved exactly (periodic walks) or
    /// the unstable orbit nearby ([`analysis::GaitSpec::gait`]).
    pub gait: gait_analysis::AttractorGait,
}

/// `qpdw limit-cycle`: the attractor and gait ([`analysis::GaitSpec::gait`], the gait
/// finder of `qpdw basin`) of the passive knee-locked walker (`Variant::KneeLocked`, τ
/// ignored) or of the knee-free closed loop under τ; `limit_cycle.json` (the
/// [`AttractorGait`](gait_analysis::AttractorGait): `attractor` beside the periodic
/// orbit's fields, or `unstable_orbit`).
pub fn limit_cycle(
    params: &ModelParams,
    variant: Variant,
    tau: TauChoice,
    out: &Outputs,
) -> Result<LimitCycleRun, ExperimentError> {
    let (spec, tau) = match variant {
        Variant::KneeLocked => (analysis::GaitSpec::card_passive(), None),
        _ => {
            let env = stage1::learning_env(params)?;
            let tau = choose_tau(params, &env, tau)?;
            let spec = analysis::GaitSpec::card_closed_loop("closed loop", tau.tau.to_array());
            (spec, Some(tau))
        }
    };
    let settings = analysis::LimitCycleSettings::default();
    let gait = spec.gait(params, &settings.guess, &settings.newton)??;
    let run = LimitCycleRun { tau, gait };
    io::write_json_atomic(out.data.join("limit_cycle.json"), &run.gait)?;
    Ok(run)
}

/// `qpdw continuation`: [`analysis::run_continuation`],
/// [`figures::analysis::write_continuation`].
pub fn continuation(
    params: &ModelParams,
    settings: &analysis::ContinuationRunSettings,
    out: &Outputs,
) -> Result<ContinuationReport, ExperimentError> {
    let r = analysis::run_continuation(params, settings)?;
    figures::analysis::write_continuation(&r, out)?;
    Ok(r)
}

/// `qpdw basin`: [`analysis::run_basin`], [`figures::analysis::write_basin`].
pub fn basin(
    params: &ModelParams,
    settings: &BasinRunSettings,
    out: &Outputs,
) -> Result<BasinReport, ExperimentError> {
    let r = analysis::run_basin(params, settings)?;
    figures::analysis::write_basin(&r, out)?;
    Ok(r)
}

/// What `qpdw train` was asked.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainRequest {
    /// Learner preset.
    pub preset: Preset,
    /// First seed.
    pub seed: u64,
    /// Number of seeds (`seed..seed + seeds`).
    pub seeds: usize,
    /// Episodes per seed.
    pub episodes: usize,
    /// Checkpoint every N episodes (0: never).
    pub checkpoint_every: usize,
    /// Continue from existing checkpoints.
    pub resume: bool,
    /// Discard existing checkpoints first.
    pub force: bool,
    /// Simulator accuracy of the learning episodes.
    pub accuracy: Accuracy,
    /// Show a progress bar.
    pub progress: bool,
    /// The walker by episode (`--schedule FILE`), laid over the parameters.
    pub schedule: Option<Schedule>,
    /// Start every seed's learner from this checkpoint (`--init-from FILE`).
    pub init_from: Option<PathBuf>,
}

/// `qpdw train`: trains the seeds in parallel with checkpoints under `checkpoints`,
/// writes every run, the summary and the steps band ([`figures::write_learning`]) and
/// Fig. 8, and returns what each seed's learner returns, judged.
pub fn train(
    params: &ModelParams,
    request: &TrainRequest,
    out: &Outputs,
    checkpoints: &Path,
) -> Result<TrainReport, ExperimentError> {
    let preset = request.preset;
    let seed_list = limits::seed_range(request.seed, request.seeds)?;
    // The schedule and the warm start's source are checked before any checkpoint is
    // touched (`--force` deletes).
    let settings = RunSettings {
        episodes: request.episodes,
        accuracy: request.accuracy,
        schedule: request.schedule.clone(),
        init_from: request.init_from.clone(),
    };
    let (tc, judged) = train_config(params, preset, &settings, request.checkpoint_every)?;
    checkpoint::prepare(
        checkpoints,
        preset,
        &seed_list,
        request.resume,
        request.force,
    )?;
    let model = learning::knee_free(params)?;
    // No `ensure_dir(checkpoints)`: the first checkpoint written creates the directory,
    // so a run refused or failed before it leaves no empty `checkpoints/` behind.
    let bar = crate::infra::progress::bar(
        (request.seeds * request.episodes) as u64,
        preset.name(),
        request.progress,
    );
    let runs = learning::train_many(&model, &tc, &seed_list, Some(checkpoints), &|| bar.inc(1))?;
    bar.finish_and_clear();
    let summary = crate::compute::learning_summary::summarize_learning(&judged, &tc, &runs)?;
    figures::write_learning(preset, &runs, &summary, out, true)?;
    figures::write_fig8(&[(preset, runs.clone())], out)?;
    crate::compute::stability::train_report(&judged, &tc, &runs)
}

/// A training run's settings besides its preset and seeds: episodes, accuracy, the walker
/// schedule and the warm start (`qpdw train`'s and `qpdw.train`'s).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunSettings {
    /// Episodes per seed.
    pub episodes: usize,
    /// Simulator accuracy of the learning episodes.
    pub accuracy: Accuracy,
    /// The walker by episode, laid over the parameters (`None`: the parameters' walker).
    pub schedule: Option<Schedule>,
    /// The checkpoint every seed's learner starts from (`None`: a fresh learner).
    pub init_from: Option<PathBuf>,
}

/// The run's [`TrainConfig`] and the parameters its returned controllers are judged on
/// (the last phase's walker): the schedule checked against the run, the warm start's
/// source read and recorded ([`InitFrom::read`]).
fn train_config(
    params: &ModelParams,
    preset: Preset,
    settings: &RunSettings,
    checkpoint_every: usize,
) -> Result<(TrainConfig, ModelParams), ExperimentError> {
    let env = WalkerEnvConfig {
        accuracy: settings.accuracy,
        ..stage1::learning_env(params)?
    };
    let init_from = settings
        .init_from
        .as_deref()
        .map(InitFrom::read::<pg_rl::ActorCritic<4>>)
        .transpose()?;
    let tc = TrainConfig {
        preset,
        episodes: settings.episodes,
        env,
        checkpoint_every,
        schedule: settings.schedule.clone(),
        init_from,
    };
    let judged = *tc.walkers(&learning::knee_free(params)?)?.last().params();
    Ok((tc, judged))
}

/// What `qpdw train --json` prints, computed in memory: no checkpoints, no files, no
/// progress bar. Every seed of `seeds` (in that order) learns with `spec` on the
/// settings of [`train`], and the report is [`train`]'s: with `spec = preset.spec()`
/// and the seeds `seed..seed + seeds` it equals `qpdw train --json` bit for bit. The
/// entry point of the Python `qpdw.train` and `qpdw.sweep`; `preset` labels the report.
pub fn train_in_memory(
    params: &ModelParams,
    preset: Preset,
    spec: &LearnerSpec,
    seeds: &[u64],
    episodes: usize,
    accuracy: Accuracy,
) -> Result<TrainReport, ExperimentError> {
    let settings = RunSettings {
        episodes,
        accuracy,
        ..RunSettings::default()
    };
    train_in_memory_until(params, preset, spec, seeds, &settings, &|| false)
}

/// [`train_in_memory`] with every [`RunSettings`] (a schedule, a warm start), stopping
/// between episodes once `stop` returns true ([`learning::train_spec_many_until`]):
/// `qpdw.train` passes a flag its caller's Ctrl-C sets. The spec is checked
/// ([`learning::LearnerSpec::validate`]) before any episode, and so are the schedule
/// and the warm start's source.
pub fn train_in_memory_until(
    params: &ModelParams,
    preset: Preset,
    spec: &LearnerSpec,
    seeds: &[u64],
    settings: &RunSettings,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<TrainReport, ExperimentError> {
    spec.validate()?;
    let (tc, judged) = train_config(params, preset, settings, 0)?;
    let model = learning::knee_free(params)?;
    let runs = learning::train_spec_many_until(&model, spec, &tc, seeds, stop)?;
    crate::compute::stability::train_report(&judged, &tc, &runs)
}

/// What `qpdw animate` was asked.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimateRequest {
    /// Walker variant.
    pub variant: Variant,
    /// Initial θ (default: stage 1's θ = π/6).
    pub theta: Option<f64>,
    /// Initial ω (default: stage 1's ωˢ).
    pub omega: Option<f64>,
    /// Control vector (default: learned for the knee-free walker, 0 for knee-locked).
    pub tau: Option<ControlVector>,
    /// Seed of the learned τ.
    pub seed: u64,
    /// Steps pushed.
    pub disturb_steps: Vec<usize>,
    /// Step cap.
    pub max_steps: usize,
    /// Playback speed.
    pub speed: f64,
    /// Frames per second.
    pub fps: f64,
    /// Caption (default: names the variant).
    pub title: Option<String>,
}

/// What `qpdw animate` recorded and wrote.
#[derive(Clone, Debug)]
pub struct AnimateRun {
    /// The controller walked.
    pub tau: ChosenTau,
    /// The recording.
    pub animation: Animation,
    /// Files written with their sizes in bytes.
    pub files: Vec<(PathBuf, usize)>,
}

/// `qpdw animate`: records the walk and writes `out` ([`animate::save_all`]: one SVG or
/// HTML file, or both into a directory).
pub fn animate(
    params: &ModelParams,
    request: &AnimateRequest,
    out: &Path,
) -> Result<AnimateRun, ExperimentError> {
    limits::animate(
        request.theta,
        request.omega,
        request.max_steps,
        &request.disturb_steps,
        request.fps,
        request.speed,
        request.title.as_deref(),
    )?;
    let variant = request.variant;
    let env = match (request.theta, request.omega) {
        (Some(theta), Some(omega)) => WalkerEnvConfig {
            theta0: theta,
            omega0: omega,
            ..WalkerEnvConfig::default()
        },
        (theta, omega) => {
            let e = stage1::learning_env(params)?;
            WalkerEnvConfig {
                theta0: theta.unwrap_or(e.theta0),
                omega0: omega.unwrap_or(e.omega0),
                ..e
            }
        }
    };
    let choice = match (request.tau, variant) {
        (Some(tau), _) => TauChoice::Given(tau),
        (None, Variant::KneeLocked) => TauChoice::Given(ControlVector::ZERO),
        (None, _) => TauChoice::Learned { seed: request.seed },
    };
    let tau = choose_tau(params, &env, choice)?;
    let spec = AnimationSpec {
        variant,
        disturb_steps: request.disturb_steps.clone(),
        fps: request.fps,
        title: request
            .title
            .clone()
            .unwrap_or_else(|| format!("qpdw walk: {} walker", variant_name(variant))),
        ..AnimationSpec::new(env.theta0, env.omega0, tau.tau, request.max_steps)
    };
    let options = RenderOptions {
        speed: request.speed,
        ..RenderOptions::default()
    };
    let (animation, files) = animate::save_all(params, &spec, &options, out)?;
    Ok(AnimateRun {
        tau,
        animation,
        files,
    })
}

/// Where `qpdw animate --out OUT` writes: the directory the files go to, and the file
/// name when OUT names one `.svg` or `.html` file (`None`: OUT is a directory for both
/// formats). The command stages its files for that directory ([`io::StagedDir`]) and
/// passes [`AnimateLayout::staged`] to [`animate()`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AnimateLayout {
    /// The directory that receives the files.
    pub dir: PathBuf,
    /// The single file's name, if OUT names a file.
    pub file: Option<std::ffi::OsString>,
}

impl AnimateLayout {
    /// The layout of `out` (as [`animate::save_all`] decides: a `.svg` or `.html` name
    /// is a file, a path without an extension or an existing directory is a directory,
    /// another extension is an error).
    pub fn of(out: &Path) -> Result<AnimateLayout, ExperimentError> {
        match animate::Format::from_path(out) {
            Ok(_) if !out.is_dir() => Ok(AnimateLayout {
                dir: out
                    .parent()
                    .filter(|p| !p.as_os_str().is_empty())
                    .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
                file: out.file_name().map(|n| n.to_os_string()),
            }),
            Err(e) if out.extension().is_some() && !out.is_dir() => Err(e),
            _ => Ok(AnimateLayout {
                dir: out.to_path_buf(),
                file: None,
            }),
        }
    }

    /// The `out` to give [`animate()`] for files staged in `staging`.
    pub fn staged(&self, staging: &Path) -> PathBuf {
        match &self.file {
            Some(name) => staging.join(name),
            None => staging.to_path_buf(),
        }
    }
}

fn variant_name(v: Variant) -> &'static str {
    match v {
        Variant::KneeLocked => "knee-locked",
        _ => "knee-free",
    }
}
