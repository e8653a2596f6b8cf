//! The report's compute pass: every experiment, in one pass, into [`ReportResults`]
//! (nothing is written here).

use std::time::Instant;

use biped_dynamics::ModelParams;
use qpdw_control::{ControlVector, WalkerEnvConfig};

use super::{
    BlackBoxReport, CycleRow, GaitChoice, ReportConfig, ReportResults, ReturnedStudy, Table3Row,
    Timings,
};
use crate::analysis::{BasinReport, ContinuationReport};
use crate::animate::{self, Animation, AnimationSpec};
use crate::learning::{self, Preset, SeedRun, TrainConfig};
use crate::learning_summary::{self, LearningSummary};
use crate::reward_landscape::{Axis, RewardGrid};
use crate::{ExperimentError, walks};

/// Wall-clock laps of the report's parts.
struct Laps {
    timings: Timings,
    clock: Instant,
}

impl Laps {
    fn start() -> Laps {
        Laps {
            timings: Timings {
                threads: rayon::current_num_threads(),
                ..Timings::default()
            },
            clock: Instant::now(),
        }
    }

    /// Ends the part `name` (started at the previous lap).
    fn lap(&mut self, name: &str) {
        self.timings
            .parts
            .push((name.to_string(), self.clock.elapsed().as_secs_f64()));
        self.clock = Instant::now();
    }
}

/// Every experiment of the report in one pass: the results, and how long each part took.
/// The parts run in the report's order; each later part uses the start (θˢ, ωˢ) of stage
/// 1 and, from section 4 on, the learned gait of the last preset.
pub fn compute(
    params: &ModelParams,
    config: &ReportConfig,
) -> Result<(ReportResults, Timings), ExperimentError> {
    let mut laps = Laps::start();
    let stage1 = crate::stage1::run(params, &crate::stage1::Stage1Config::default())?;
    laps.lap("stage 1 scan");
    let env = stage1.learning_env();
    let passive = walks::passive_walk(params, &env)?;
    laps.lap("passive knee walker");
    let reward = fig3_grid();
    let model = learning::knee_free(params)?;
    let seeds: Vec<u64> = (config.base_seed..config.base_seed + config.seeds as u64).collect();
    let train_config = |preset: Preset| TrainConfig {
        preset,
        episodes: config.episodes,
        env,
        checkpoint_every: 0,
    };
    let (learning, summaries) = learn_all(params, &model, &seeds, config, &train_config, |n| {
        laps.lap(n)
    })?;
    laps.lap("learning summaries (deterministic evaluations)");
    // The returned controllers (issue 10): every preset, 500 episodes, both seed sets.
    let studies = returned_studies(params, &env, &seeds, config)?;
    laps.lap("returned controllers (both seed sets)");
    let black_box = black_boxes(params, &env, &seeds, config)?;
    laps.lap("black-box learners and the most stable gait");
    let choice = choose_gait(&learning, &studies, seeds.len())?;
    let run = &learning[learning.len() - 1].1[choice.index];
    let gait = walks::learned_gait(params, &env, choice.tau)?;
    laps.lap("learned gait");
    let (learned_animation, passive_animation) = animations(params, &env, &choice)?;
    let slopes = walks::slope_study(params, &env, choice.tau)?;
    laps.lap("slopes");
    let disturbance = walks::disturbance(
        params,
        env.theta0,
        env.omega0,
        choice.tau,
        &config.push_steps,
        walks::FIGURE_STEPS,
    )?;
    let table3 = table3_rows(params, &env, run, config)?;
    laps.lap("disturbance");
    // Gait analysis: limit cycles and Floquet multipliers (the quantitative version of
    // the paper's return-map argument, Fig. 15 and Table 3).
    let cycles = limit_cycles(params, &table3, choice.tau.to_array())?;
    laps.lap("limit cycles and multipliers");
    let (continuation, basin) = continuation_and_basin(params, &choice.tau)?;
    laps.lap("continuation and basin");
    laps.timings.single_seed = single_seed_seconds(&model, &env, &choice)?;
    laps.lap("one seed, 500 episodes (single thread)");
    let results = ReportResults {
        stage1,
        env,
        passive,
        reward,
        learning,
        summaries,
        studies,
        black_box,
        choice,
        gait,
        learned_animation,
        passive_animation,
        slopes,
        disturbance,
        table3,
        cycles,
        continuation,
        basin,
    };
    Ok((results, laps.timings))
}

/// Fig. 3: the reward landscape over θ_n, θ_{n+1} ∈ [−0.5, 1.5] (101 × 101).
fn fig3_grid() -> RewardGrid {
    let axis = Axis {
        min: -0.5,
        max: 1.5,
        n: 101,
    };
    RewardGrid::new(&axis, &axis)
}

/// The learned gait: the controller the last preset returns after the study's 500
/// episodes, for the first tuning seed whose returned controller walks the cap (the
/// first seed if none does; without a study row, τ̄ after 500 episodes of the report's
/// run).
fn choose_gait(
    all: &[(Preset, Vec<SeedRun>)],
    studies: &[ReturnedStudy],
    seeds: usize,
) -> Result<GaitChoice, ExperimentError> {
    let (preset, runs) = all.last().ok_or(ExperimentError::Config {
        field: "presets",
        reason: "at least one preset is needed".into(),
    })?;
    let last_study = studies
        .iter()
        .rev()
        .find(|(p, _, _)| p == preset)
        .map(|(_, tuning, _)| tuning);
    let chosen = last_study
        .and_then(|st| st.rows.iter().position(|r| r.steps >= 50))
        .unwrap_or(0);
    let run = &runs[chosen];
    let tau_bar = match last_study.and_then(|st| st.rows.get(chosen)) {
        Some(row) => row.tau,
        None => run
            .mean_after(500.min(run.episodes.len()))
            .unwrap_or([0.0; 4]),
    };
    Ok(GaitChoice {
        preset: *preset,
        index: chosen,
        seed: run.seed,
        tau: ControlVector::from_array(tau_bar)?,
        walking_returned: last_study.map_or(0, |st| st.walking),
        seeds,
    })
}

/// The learned gait and the passive knee walker (τ = 0) from the same start, recorded
/// for the animations at the top of the report.
fn animations(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    choice: &GaitChoice,
) -> Result<(Animation, Animation), ExperimentError> {
    let learned = AnimationSpec {
        title: format!(
            "Learned gait ({} learner, seed {}, τ̄ after 500 episodes)",
            choice.preset.name(),
            choice.seed
        ),
        ..AnimationSpec::new(env.theta0, env.omega0, choice.tau, 50)
    };
    let passive = AnimationSpec {
        title: "Passive knee walker (τ = 0)".into(),
        ..AnimationSpec::new(env.theta0, env.omega0, ControlVector::ZERO, 50)
    };
    Ok((
        animate::record(params, &learned)?,
        animate::record(params, &passive)?,
    ))
}

/// The single-seed training speed: 500 episodes of the learned gait's preset on its
/// seed (one that learns: a seed that falls early runs short episodes and would flatter
/// the timing) \[s\].
fn single_seed_seconds(
    model: &biped_dynamics::Model,
    env: &WalkerEnvConfig,
    choice: &GaitChoice,
) -> Result<f64, ExperimentError> {
    let single = Instant::now();
    let tc = TrainConfig {
        preset: choice.preset,
        episodes: 500,
        env: *env,
        checkpoint_every: 0,
    };
    let _ = learning::train_seed(model, &tc, choice.seed, None, &|| {})?;
    Ok(single.elapsed().as_secs_f64())
}

/// Every preset's runs, in report order.
type PresetRuns = Vec<(Preset, Vec<SeedRun>)>;

/// Trains every preset on every seed (one flat parallel loop over (preset, seed) pairs
/// balances the cores better than preset after preset; results are collected in order)
/// and returns the runs and their summaries.
fn learn_all(
    params: &ModelParams,
    model: &biped_dynamics::Model,
    seeds: &[u64],
    config: &ReportConfig,
    train_config: &(dyn Fn(Preset) -> TrainConfig + Sync),
    mut lap: impl FnMut(&str),
) -> Result<(PresetRuns, Vec<LearningSummary>), ExperimentError> {
    // Every (preset, seed) pair is one independent job: one flat parallel loop balances
    // the two cores better than preset after preset. Results are collected in order.
    let jobs: Vec<(Preset, u64)> = config
        .presets
        .iter()
        .flat_map(|&p| seeds.iter().map(move |&s| (p, s)))
        .collect();
    let bar = crate::progress::bar(
        (jobs.len() * config.episodes) as u64,
        "training all presets",
        config.progress,
    );
    let runs: Vec<SeedRun> = {
        use rayon::prelude::*;
        jobs.par_iter()
            .map(|&(p, s)| learning::train_seed(model, &train_config(p), s, None, &|| bar.inc(1)))
            .collect::<Result<_, _>>()?
    };
    bar.finish_and_clear();
    lap("learning (all presets)");
    let mut all: Vec<(Preset, Vec<SeedRun>)> = Vec::new();
    let mut summaries: Vec<LearningSummary> = Vec::new();
    for (i, &preset) in config.presets.iter().enumerate() {
        let preset_runs = runs[i * seeds.len()..(i + 1) * seeds.len()].to_vec();
        let tc = train_config(preset);
        let summary = learning_summary::summarize_learning(params, &tc, &preset_runs)?;
        summaries.push(summary);
        all.push((preset, preset_runs));
    }
    Ok((all, summaries))
}

/// Table 3: τ̄ of `run` after each of the configured episode counts, walked with the
/// pushes.
fn table3_rows(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    run: &SeedRun,
    config: &ReportConfig,
) -> Result<Vec<Table3Row>, ExperimentError> {
    let mut table3 = Vec::new();
    for &n in &config.table3_episodes {
        let m = run
            .mean_after(n.min(run.episodes.len()))
            .unwrap_or([0.0; 4]);
        let t = ControlVector::from_array(m)?;
        let r = walks::disturbance(params, env.theta0, env.omega0, t, &config.push_steps, 50)?;
        table3.push(Table3Row {
            episodes: n,
            tau: m,
            steps: r.steady.steps_walked,
            mean_theta: r.theta_star,
            attractor: gait_analysis::AttractorSummary::from(&r.attractor),
            mean_recovery: r.mean_recovery,
            recovered: (r.recovered(), r.push_steps.len()),
        });
    }
    Ok(table3)
}

/// Continuation in the slope (passive walker) and the basin of the learned controller.
/// The report's grids are a little coarser than the subcommands' defaults to keep the
/// report short (`qpdw continuation` / `qpdw basin` run the full ones).
fn continuation_and_basin(
    params: &ModelParams,
    tau: &ControlVector,
) -> Result<(ContinuationReport, BasinReport), ExperimentError> {
    let cont = crate::analysis::run_continuation(
        params,
        &crate::analysis::ContinuationRunSettings {
            brute_force_count: 80,
            ..crate::analysis::ContinuationRunSettings::default()
        },
    )?;
    let mut basin_settings = crate::analysis::BasinRunSettings {
        gait: crate::analysis::GaitSpec::card_closed_loop("closed loop, learned τ̄", tau.to_array()),
        ..crate::analysis::BasinRunSettings::default()
    };
    basin_settings.grid.theta.count = 60;
    basin_settings.grid.omega.count = 60;
    let basin = crate::analysis::run_basin(params, &basin_settings)?;
    Ok((cont, basin))
}

fn limit_cycles(
    params: &ModelParams,
    table3: &[Table3Row],
    returned: [f64; 4],
) -> Result<Vec<CycleRow>, ExperimentError> {
    use rayon::prelude::*;
    let mut jobs = vec![crate::analysis::GaitSpec::card_passive()];
    jobs.push(crate::analysis::GaitSpec::card_closed_loop(
        "knee-free, τ = 0 (before learning)",
        [0.0; 4],
    ));
    jobs.push(crate::analysis::GaitSpec::card_closed_loop(
        "knee-free, returned controller (section 4)",
        returned,
    ));
    for r in table3 {
        jobs.push(crate::analysis::GaitSpec::card_closed_loop(
            format!("knee-free, τ̄ after {} episodes", r.episodes),
            r.tau,
        ));
    }
    let guess = gait_analysis::card::GuessSettings::default();
    let newton = gait_analysis::NewtonSettings::default();
    jobs.par_iter()
        .map(|spec| {
            // Every gait through the one attractor finder, as `qpdw limit-cycle` finds it.
            let row = match spec.gait(params, &guess, &newton)? {
                Ok(g) => CycleRow {
                    label: spec.label.clone(),
                    tau: spec.tau,
                    attractor: Some(g.attractor),
                    fixed_point: g.gait,
                    unstable_orbit: g.unstable_orbit,
                    error: None,
                },
                Err(e) => {
                    // Keep the first reason only (the search reports every start).
                    let msg = e.to_string();
                    let short = msg.split("; ").next().unwrap_or(&msg).to_string();
                    CycleRow {
                        label: spec.label.clone(),
                        tau: spec.tau,
                        attractor: None,
                        fixed_point: None,
                        unstable_orbit: None,
                        error: Some(short),
                    }
                }
            };
            Ok(row)
        })
        .collect()
}

/// Every preset of the report, `study_episodes` episodes, on the tuning seeds and the
/// held-out seeds; basins only for presets with selection (the costly part).
fn returned_studies(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    seeds: &[u64],
    config: &ReportConfig,
) -> Result<Vec<ReturnedStudy>, ExperimentError> {
    let held: Vec<u64> = seeds
        .iter()
        .map(|s| s - config.base_seed + config.held_out_base)
        .collect();
    let mut out = Vec::new();
    for &preset in &config.presets {
        let tc = TrainConfig {
            preset,
            episodes: config.study_episodes,
            env: *env,
            checkpoint_every: 0,
        };
        let grid = (config.study_basin > 0 && preset.spec().selection.is_some())
            .then(|| crate::stability::BasinPlan::sampled(config.study_basin));
        let tuning = crate::stability::study(params, &tc, seeds, grid.as_ref())?;
        let held_out = crate::stability::study(params, &tc, &held, grid.as_ref())?;
        out.push((preset, tuning, held_out));
    }
    Ok(out)
}

fn black_boxes(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    seeds: &[u64],
    config: &ReportConfig,
) -> Result<BlackBoxReport, ExperimentError> {
    use crate::baselines::{BlackBox, most_stable, study_black_box};
    let held: Vec<u64> = seeds
        .iter()
        .map(|s| s - config.base_seed + config.held_out_base)
        .collect();
    let study = |set: &[u64]| {
        BlackBox::ALL
            .iter()
            .map(|&l| study_black_box(params, env, l, set, config.study_episodes))
            .collect::<Result<Vec<_>, _>>()
    };
    let starts = [
        crate::analysis::REFERENCE_TAU,
        [0.9, 0.2, 0.9, 0.5],
        [2.0, 0.1, 0.9, 0.1],
    ];
    Ok(BlackBoxReport {
        learners: study(seeds)?,
        held_out: study(&held)?,
        most_stable: most_stable(params, env, &starts, 60)?,
    })
}
