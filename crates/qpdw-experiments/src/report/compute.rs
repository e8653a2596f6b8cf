//! The report's compute pass: every experiment, in one pass, into [`ReportResults`]
//! (nothing is written here).

use std::time::Instant;

use biped_dynamics::ModelParams;
use qpdw_control::{ControlVector, WalkerEnvConfig};

use super::{
    CycleRow, EnergyReport, GaitChoice, ReportConfig, ReportResults, ReturnedStudy, Table3Row,
    Timings,
};
use crate::ExperimentError;
use crate::compute::analysis::{BasinReport, ContinuationReport};
use crate::compute::energy_front::{self, EnergyFront, FrontConfig, FrontRun};
use crate::compute::evaluation::{EVALUATION_CAP, EnergyTerm};
use crate::compute::learning::{self, Preset, SeedRun, TrainConfig};
use crate::compute::reward_landscape::{Axis, RewardGrid};
use crate::compute::stability::{PresetStudy, ReturnedController};
use crate::compute::walks;
use crate::render::animate::{self, Animation, AnimationSpec};

mod adaptation;
mod phases;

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
    let stage1 =
        crate::compute::stage1::run(params, &crate::compute::stage1::Stage1Config::default())?;
    laps.lap("stage 1 scan");
    let env = stage1.learning_env();
    let passive = walks::passive_walk(params, &env)?;
    laps.lap("passive knee walker");
    let reward = fig3_grid();
    let model = learning::knee_free(params)?;
    let seeds: Vec<u64> = (config.base_seed..config.base_seed + config.seeds as u64).collect();
    // Phase 1: every independent run at once (issue 33: the two cores were idle in the
    // tails of the parts run one after another); phase 2: what the runs feed.
    let mut first = phases::run_phase_one(
        params,
        &model,
        &env,
        &seeds,
        config,
        phases::MOST_STABLE_ITERATIONS,
        adaptation::learning_branch(config),
    )?;
    laps.lap("learning, held-out training, black boxes and the most stable gait (concurrently)");
    for (name, secs) in first.job_seconds() {
        laps.timings.parts.push((name, secs));
    }
    let judged = phases::judge_phase_two(params, &model, &env, &mut first, config)?;
    laps.lap("learning summaries and returned controllers judged (concurrently)");
    let (learning, summaries, studies) = judged;
    let black_box = first.black_box_report(config)?;
    let energy = energy_section(params, &env, config, &studies)?;
    laps.lap("energy-efficient walking (level ground trained, constrained optima)");
    let branches = first.take_branches(seeds.len());
    let adaptation = adaptation::adaptation_section(params, config, branches)?;
    if adaptation.is_some() {
        laps.lap("adaptation: changed walkers and other slopes (issue 31)");
    }
    let choice = choose_gait(&learning, &studies, seeds.len())?;
    let run = chosen_run(&learning, &choice)?;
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
    laps.lap(&format!(
        "one seed, {SINGLE_SEED_EPISODES} episodes (single thread)"
    ));
    let results = ReportResults {
        stage1,
        env,
        passive,
        reward,
        learning,
        summaries,
        studies,
        black_box,
        energy,
        adaptation,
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

/// The energy section ([`EnergyReport`]): the card's slope read off the study of the
/// `stable` and `efficient` presets, level ground trained here on both seed sets, and
/// each walker's constrained optimum from its cheapest learned stable gaits (`None`
/// without both presets).
fn energy_section(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    config: &ReportConfig,
    studies: &[ReturnedStudy],
) -> Result<Option<EnergyReport>, ExperimentError> {
    let study = |p: Preset| studies.iter().find(|(q, _, _)| *q == p);
    let (Some(stable), Some(efficient)) = (study(Preset::Stable), study(Preset::Efficient)) else {
        return Ok(None);
    };
    let weight = EnergyTerm::default().weight;
    let from_study = |weight: f64, study: &PresetStudy| FrontRun {
        slope: params.slope,
        weight,
        start: [env.theta0, env.omega0],
        study: study.clone(),
    };
    let seeds: Vec<u64> = (config.base_seed..config.base_seed + config.seeds as u64).collect();
    let held: Vec<u64> =
        (config.held_out_base..config.held_out_base + config.seeds as u64).collect();
    let front_config = FrontConfig {
        slopes: vec![params.slope, 0.0],
        weights: vec![0.0, weight],
        seeds: seeds.clone(),
        episodes: config.study_episodes,
        ..FrontConfig::default()
    };
    let level = ModelParams {
        slope: 0.0,
        ..*params
    };
    let slope_runs = vec![from_study(0.0, &stable.1), from_study(weight, &efficient.1)];
    // The level-ground runs in one parallel loop, beside the card slope's optimum (it
    // needs only the studies above): no core waits for another's last seeds.
    let plan = [
        (level, 0.0, seeds.clone()),
        (level, weight, seeds),
        (level, weight, held),
    ];
    let (slope_optimum, level_runs) = rayon::join(
        || energy_front::optimum_of(params, &slope_runs, &front_config),
        || energy_front::front_runs(&plan, config.study_episodes),
    );
    let mut level_runs = level_runs?;
    let held_level = level_runs.pop().ok_or(ExperimentError::Config {
        field: "runs",
        reason: "three level-ground runs were planned".into(),
    })?;
    let held_out = vec![from_study(weight, &efficient.2), held_level];
    let optima = vec![
        slope_optimum?,
        energy_front::optimum_of(&level, &level_runs, &front_config)?,
    ];
    let runs = slope_runs.into_iter().chain(level_runs).collect();
    Ok(Some(EnergyReport {
        front: EnergyFront {
            config: front_config,
            runs,
            optima,
        },
        held_out,
    }))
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

/// The learned gait: the controller the default preset (else the last) returns after the
/// study's 500 episodes, for the first tuning seed whose returned controller is a stable
/// gait, else the first whose returned controller walks the cap (the first seed if none
/// does; without a study row, τ̄ after 500 episodes of the report's run).
fn choose_gait(
    all: &[(Preset, Vec<SeedRun>)],
    studies: &[ReturnedStudy],
    seeds: usize,
) -> Result<GaitChoice, ExperimentError> {
    // The default learner's gait when the report trains it; else the last preset's.
    let (preset, runs) = all
        .iter()
        .find(|(p, _)| *p == Preset::default())
        .or(all.last())
        .ok_or(ExperimentError::Config {
            field: "presets",
            reason: "at least one preset is needed".into(),
        })?;
    let last_study = studies
        .iter()
        .rev()
        .find(|(p, _, _)| p == preset)
        .map(|(_, tuning, _)| tuning);
    let chosen = last_study
        .and_then(|st| {
            let rows = &st.rows;
            rows.iter()
                .position(ReturnedController::is_stable_gait)
                .or_else(|| rows.iter().position(|r| r.steps >= EVALUATION_CAP))
        })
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

/// The learning run of the learned gait's preset and seed (Table 3 follows it).
fn chosen_run<'a>(
    learning: &'a [(Preset, Vec<SeedRun>)],
    choice: &GaitChoice,
) -> Result<&'a SeedRun, ExperimentError> {
    learning
        .iter()
        .find(|(p, _)| *p == choice.preset)
        .and_then(|(_, runs)| runs.get(choice.index))
        .ok_or(ExperimentError::Config {
            field: "presets",
            reason: "the learned gait's preset was not trained".into(),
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

/// Episodes of the single-seed training-speed measurement (the timings' last line).
pub const SINGLE_SEED_EPISODES: usize = 500;

/// The single-seed training speed: [`SINGLE_SEED_EPISODES`] episodes of the learned gait's preset on its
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
        episodes: SINGLE_SEED_EPISODES,
        env: *env,
        checkpoint_every: 0,
        ..TrainConfig::default()
    };
    let _ = learning::train_seed(model, &tc, choice.seed, None, &|| {})?;
    Ok(single.elapsed().as_secs_f64())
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
    let cont = crate::compute::analysis::run_continuation(
        params,
        &crate::compute::analysis::ContinuationRunSettings {
            brute_force_count: 80,
            ..crate::compute::analysis::ContinuationRunSettings::default()
        },
    )?;
    let mut basin_settings = crate::compute::analysis::BasinRunSettings {
        gait: crate::compute::analysis::GaitSpec::card_closed_loop(
            "closed loop, learned τ̄",
            tau.to_array(),
        ),
        ..crate::compute::analysis::BasinRunSettings::default()
    };
    basin_settings.grid.theta.count = 60;
    basin_settings.grid.omega.count = 60;
    let basin = crate::compute::analysis::run_basin(params, &basin_settings)?;
    Ok((cont, basin))
}

fn limit_cycles(
    params: &ModelParams,
    table3: &[Table3Row],
    returned: [f64; 4],
) -> Result<Vec<CycleRow>, ExperimentError> {
    use rayon::prelude::*;
    let mut jobs = vec![crate::compute::analysis::GaitSpec::card_passive()];
    jobs.push(crate::compute::analysis::GaitSpec::card_closed_loop(
        "knee-free, τ = 0 (before learning)",
        [0.0; 4],
    ));
    jobs.push(crate::compute::analysis::GaitSpec::card_closed_loop(
        "knee-free, returned controller (section 4)",
        returned,
    ));
    for r in table3 {
        jobs.push(crate::compute::analysis::GaitSpec::card_closed_loop(
            format!("knee-free, τ̄ after {} episodes", r.episodes),
            r.tau,
        ));
    }
    let guess = gait_analysis::GuessSettings::default();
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
