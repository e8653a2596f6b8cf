//! `qpdw report`: runs every experiment and writes `docs/results.md`, the figures under
//! `docs/figures/` and the machine-readable results under `docs/data/`. No number in the
//! report is typed by hand: every one comes from the runs below.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use biped_dynamics::ModelParams;
use qpdw_control::{ControlVector, WalkerEnvConfig};
use serde::{Deserialize, Serialize};

use crate::commands;
use crate::figures::{self, Outputs};
use crate::learning::{self, Preset, SeedRun, TrainConfig};
use crate::learning_summary::{self, LearningSummary};
use crate::walks;
use crate::{ExperimentError, io, stats};

/// Settings of the report.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReportConfig {
    /// Output root (`docs`): `results.md`, `figures/`, `data/`.
    pub dir: PathBuf,
    /// Seeds per preset.
    pub seeds: usize,
    /// First seed (seeds are `base_seed..base_seed + seeds`).
    pub base_seed: u64,
    /// Episodes per seed.
    pub episodes: usize,
    /// Presets compared (the last one provides the learned gait).
    pub presets: Vec<Preset>,
    /// Pushed steps of the disturbance experiment.
    pub push_steps: Vec<usize>,
    /// Episode counts of Table 3.
    pub table3_episodes: Vec<usize>,
    /// Show progress bars (they hide themselves when stderr is not a terminal).
    pub progress: bool,
    /// First seed of the held-out set of the returned-controller study (issue 10; the
    /// tuning set is `base_seed..`).
    pub held_out_base: u64,
    /// Episodes of the returned-controller study (the budget: 500).
    pub study_episodes: usize,
    /// Basin grid points per axis of the study (presets with selection only; 0: none).
    pub study_basin: usize,
}

impl Default for ReportConfig {
    fn default() -> Self {
        ReportConfig {
            dir: PathBuf::from("docs"),
            seeds: 16,
            base_seed: 0,
            episodes: 1000,
            presets: Preset::ALL.to_vec(),
            push_steps: vec![10, 20, 30, 40],
            table3_episodes: vec![440, 480, 500, 700, 900],
            progress: true,
            held_out_base: 100,
            study_episodes: 500,
            study_basin: 60,
        }
    }
}

/// One row of Table 3.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Table3Row {
    /// Episodes of training.
    pub episodes: usize,
    /// τ̄ at that point.
    pub tau: [f64; 4],
    /// Deterministic steps walked (50-step cap, undisturbed).
    pub steps: usize,
    /// ⟨θ_n⟩ of the undisturbed walk.
    pub mean_theta: Option<f64>,
    /// Mean recovery steps after the pushes.
    pub mean_recovery: Option<f64>,
    /// Pushes recovered / pushes.
    pub recovered: (usize, usize),
}

/// Wall-clock timings of the report's parts \[s\].
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Timings {
    /// Parts in order.
    pub parts: Vec<(String, f64)>,
    /// Worker threads.
    pub threads: usize,
}

/// Runs everything and writes the report. Returns the path of `results.md`.
///
/// The configuration is checked against [`crate::limits`] before anything runs; the
/// report is written to a staging directory beside `config.dir` and moved into place
/// only when every part succeeded ([`io::StagedDir`]), so a failed report leaves the old
/// one intact and no partial files.
pub fn run(params: &ModelParams, config: &ReportConfig) -> Result<PathBuf, ExperimentError> {
    crate::limits::seed_range(config.base_seed, config.seeds)?;
    crate::limits::train(config.seeds, config.episodes, 0, config.presets.len())?;
    crate::limits::pushes_within(&config.push_steps, 50)?;
    let staged = io::StagedDir::new(&config.dir)?;
    let mut staged_config = config.clone();
    staged_config.dir = staged.path().to_path_buf();
    build(params, &staged_config)?;
    staged.commit()?;
    Ok(config.dir.join("results.md"))
}

/// Runs everything and writes the report into `config.dir` directly.
fn build(params: &ModelParams, config: &ReportConfig) -> Result<PathBuf, ExperimentError> {
    let out = Outputs::under(&config.dir);
    io::ensure_dir(&out.data)?;
    io::ensure_dir(&out.figures)?;
    let mut timings = Timings {
        threads: rayon::current_num_threads(),
        ..Timings::default()
    };
    let mut clock = Instant::now();
    let mut lap = |name: &str, timings: &mut Timings| {
        timings
            .parts
            .push((name.to_string(), clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    let mut md = String::new();
    header(&mut md, params, config);
    // The animations go here, at the top, once the learned gait is known.
    let animations_at = md.len();

    // Stage 1.
    let s1 = crate::stage1::run(params, &crate::stage1::Stage1Config::default())?;
    figures::write_stage1(&s1, &out)?;
    lap("stage 1 scan", &mut timings);
    let env = s1.learning_env();
    section_stage1(&mut md, &s1);

    // Passive knee walker.
    let passive = walks::passive_walk(params, &env)?;
    figures::write_passive(&passive, params, &out)?;
    lap("passive knee walker", &mut timings);
    section_passive(&mut md, &passive, &env);

    // Reward landscape.
    write_fig3(&out)?;

    // Learning.
    let model = learning::knee_free(params)?;
    let seeds: Vec<u64> = (config.base_seed..config.base_seed + config.seeds as u64).collect();
    let train_config = |preset: Preset| TrainConfig {
        preset,
        episodes: config.episodes,
        env,
        checkpoint_every: 0,
    };
    let (all, summaries) = learn_all(
        params,
        &model,
        &seeds,
        config,
        &out,
        &train_config,
        |name| lap(name, &mut timings),
    )?;
    lap(
        "learning summaries (deterministic evaluations)",
        &mut timings,
    );
    figures::write_fig8(&all, &out)?;
    section_learning(&mut md, &summaries, config);

    // The returned controllers (issue 10): every preset, 500 episodes, both seed sets.
    let studies = returned_studies(params, &env, &seeds, config)?;
    io::write_json_atomic(out.data.join("returned_controllers.json"), &studies)?;
    lap("returned controllers (both seed sets)", &mut timings);
    section_returned(&mut md, &studies, config);
    let black = black_boxes(params, &env, &seeds, config)?;
    io::write_json_atomic(out.data.join("black_box.json"), &black)?;
    lap("black-box learners and the most stable gait", &mut timings);
    section_black_box(&mut md, &black, &studies);

    // The learned gait: the last preset's first seed whose τ̄ after 500 episodes walks
    // the 50-step cap.
    let (preset, runs) = all.last().ok_or(ExperimentError::Config {
        field: "presets",
        reason: "at least one preset is needed".into(),
    })?;
    let summary = summaries.last().expect("one summary per preset");
    // The learned gait: the controller the last preset returns after the study's 500
    // episodes, for the first tuning seed whose returned controller walks the cap.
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
    let tau = ControlVector::from_array(tau_bar)?;
    let gait = walks::learned_gait(params, &env, tau)?;
    figures::write_gait(&gait, params, &out)?;
    lap("learned gait", &mut timings);
    let animations = section_animations(params, &env, tau, &out, *preset, run.seed)?;
    let walking_returned = last_study.map_or(0, |st| st.walking);
    section_gait(
        &mut md,
        *preset,
        run.seed,
        &tau,
        &gait,
        (walking_returned, seeds.len()),
    );
    let _ = summary;
    section_energy(&mut md, params, &gait);

    let slopes = walks::slope_study(params, &env, tau)?;
    figures::write_slopes(&slopes, &out)?;
    let (main, sweep) = (slopes.main, slopes.sweep);
    lap("slopes", &mut timings);
    section_slopes(&mut md, &main, &sweep);

    let dist = walks::disturbance(params, env.theta0, env.omega0, tau, &config.push_steps, 50)?;
    figures::write_disturbance(&dist, &out)?;
    let table3 = table3_rows(params, &env, run, config)?;
    io::write_json_atomic(out.data.join("table3.json"), &table3)?;
    lap("disturbance", &mut timings);
    section_disturbance(&mut md, &dist, &table3, *preset, run.seed);

    // Gait analysis: limit cycles and Floquet multipliers (the quantitative version of
    // the paper's return-map argument, Fig. 15 and Table 3).
    let cycles = limit_cycles(params, &table3, tau_bar)?;
    io::write_json_atomic(out.data.join("limit_cycles.json"), &cycles)?;
    lap("limit cycles and multipliers", &mut timings);
    section_cycles(&mut md, &cycles);
    let (cont, basin) = continuation_and_basin(params, &tau, &out)?;
    lap("continuation and basin", &mut timings);
    section_bifurcation(&mut md, &cont, &basin);

    // Timings and the single-seed training speed.
    let single = Instant::now();
    let tc = TrainConfig {
        preset: *preset,
        episodes: 500,
        env,
        checkpoint_every: 0,
    };
    // The seed of the learned gait (one that learns: a seed that falls early runs short
    // episodes and would flatter the timing).
    let _ = learning::train_seed(&model, &tc, run.seed, None, &|| {})?;
    let single = single.elapsed().as_secs_f64();
    lap("one seed, 500 episodes (single thread)", &mut timings);
    section_timings(&mut md, &timings, single, *preset, run.seed);
    io::write_json_atomic(out.data.join("timings.json"), &timings)?;

    name_tau_in_commands(&mut md, &tau);
    md.insert_str(animations_at, &animations);
    let path = config.dir.join("results.md");
    io::write_text_atomic(&path, &md)?;
    Ok(path)
}

/// Every preset's runs, in report order.
type PresetRuns = Vec<(Preset, Vec<SeedRun>)>;

/// Trains every preset on every seed (one flat parallel loop over (preset, seed) pairs
/// balances the cores better than preset after preset; results are collected in order),
/// writes each preset's learning data and returns the runs and their summaries.
fn learn_all(
    params: &ModelParams,
    model: &biped_dynamics::Model,
    seeds: &[u64],
    config: &ReportConfig,
    out: &Outputs,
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
        figures::write_learning(preset, &preset_runs, &summary, out, false)?;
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
            mean_recovery: r.mean_recovery,
            recovered: (
                r.recovery.iter().filter(|x| x.is_some()).count(),
                r.recovery.len(),
            ),
        });
    }
    Ok(table3)
}

/// The deterministic experiments all use the learned τ̄ of section 4: their commands
/// name it (without `--tau` they would learn their own).
fn name_tau_in_commands(md: &mut String, tau: &ControlVector) {
    // commands (without --tau they would learn their own).
    let tau_arg = {
        let t = tau.to_array();
        format!("--tau {:.4},{:.4},{:.4},{:.4}", t[0], t[1], t[2], t[3])
    };
    for cmd in [
        "energy",
        "slopes",
        "disturbance",
        "limit-cycle --tau a,b,c,d",
    ] {
        let name = cmd.split(' ').next().unwrap_or(cmd);
        *md = md.replace(
            &format!("`qpdw {cmd}`"),
            &format!("`qpdw {name} {tau_arg}`"),
        );
    }
}

/// Fig. 3: the reward landscape over θ_n, θ_{n+1} ∈ [−0.5, 1.5] (101 × 101).
fn write_fig3(out: &Outputs) -> Result<(), ExperimentError> {
    let axis = crate::reward_landscape::Axis {
        min: -0.5,
        max: 1.5,
        n: 101,
    };
    crate::reward_landscape::write_fig3_with(
        &out.figures,
        &crate::reward_landscape::RewardGrid::new(&axis, &axis),
    )?;
    Ok(())
}

/// Continuation in the slope (passive walker) and the basin of the learned controller.
/// The report's grids are a little coarser than the subcommands' defaults to keep the
/// report short (`qpdw continuation` / `qpdw basin` run the full ones).
fn continuation_and_basin(
    params: &ModelParams,
    tau: &ControlVector,
    out: &Outputs,
) -> Result<
    (
        crate::analysis::ContinuationReport,
        crate::analysis::BasinReport,
    ),
    ExperimentError,
> {
    let cont = commands::continuation(
        params,
        &crate::analysis::ContinuationRunSettings {
            brute_force_count: 80,
            ..crate::analysis::ContinuationRunSettings::default()
        },
        out,
    )?;
    let mut basin_settings = crate::analysis::BasinRunSettings {
        gait: crate::analysis::GaitSpec::card_closed_loop("closed loop, learned τ̄", tau.to_array()),
        ..crate::analysis::BasinRunSettings::default()
    };
    basin_settings.grid.theta.count = 60;
    basin_settings.grid.omega.count = 60;
    let basin = commands::basin(params, &basin_settings, out)?;
    Ok((cont, basin))
}

/// One analysed gait: what it is, and its fixed point (or why there is none).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CycleRow {
    /// Description (which gait).
    pub label: String,
    /// Control vector (None: passive).
    pub tau: Option<[f64; 4]>,
    /// The fixed point, if found.
    pub fixed_point: Option<gait_analysis::FixedPoint>,
    /// Why no fixed point was found.
    pub error: Option<String>,
}

fn limit_cycles(
    params: &ModelParams,
    table3: &[Table3Row],
    returned: [f64; 4],
) -> Result<Vec<CycleRow>, ExperimentError> {
    use rayon::prelude::*;
    let locked = params.check(biped_dynamics::Variant::KneeLocked)?;
    let free = params.check(biped_dynamics::Variant::KneeFree)?;
    let mut jobs: Vec<(String, Option<[f64; 4]>)> =
        vec![("passive knee-locked walker (stage 1)".into(), None)];
    jobs.push(("knee-free, τ = 0 (before learning)".into(), Some([0.0; 4])));
    jobs.push((
        "knee-free, returned controller (section 4)".into(),
        Some(returned),
    ));
    for r in table3 {
        jobs.push((
            format!("knee-free, τ̄ after {} episodes", r.episodes),
            Some(r.tau),
        ));
    }
    Ok(jobs
        .par_iter()
        .map(|(label, tau)| {
            let result = match tau {
                None => gait_analysis::passive_limit_cycle(&locked),
                Some(t) => match ControlVector::from_array(*t) {
                    Ok(tau) => gait_analysis::closed_loop_fixed_point(&free, tau),
                    Err(e) => Err(gait_analysis::AnalysisError::from(e)),
                },
            };
            let result = match (result, tau) {
                // A period-1 point that lost stability through a multiplier below −1
                // (a flip): the walker settles on the period-2 gait born there.
                (Ok(fp), Some(t)) if fp.multipliers.first().is_some_and(|m| m.re < -1.0) => {
                    period_two(&free, *t, &fp).unwrap_or(Ok(fp))
                }
                (r, _) => r,
            };
            let (fixed_point, error) = match result {
                Ok(fp) => (Some(fp), None),
                Err(e) => {
                    // Keep the first reason only (the search reports every start).
                    let msg = e.to_string();
                    let short = msg.split("; ").next().unwrap_or(&msg).to_string();
                    (None, Some(short))
                }
            };
            CycleRow {
                label: label.clone(),
                tau: *tau,
                fixed_point,
                error,
            }
        })
        .collect())
}

/// The period-2 gait next to a flip-unstable period-1 point: iterate the map from a
/// slightly perturbed x* (the perturbation grows along the −1 direction) and solve
/// P²(x) = x from there. `None` if the iteration fails.
fn period_two(
    model: &biped_dynamics::Model,
    tau: [f64; 4],
    fp: &gait_analysis::FixedPoint,
) -> Option<Result<gait_analysis::FixedPoint, gait_analysis::AnalysisError>> {
    let control = gait_analysis::Control::intermittent(tau).ok()?;
    let map = gait_analysis::StrideMap::new(model.clone(), control);
    let mut x = fp.x();
    x[0] += 1e-3;
    let (orbit, err) = map.orbit(&x, 200);
    if err.is_some() {
        return None;
    }
    let guess = orbit.last()?;
    Some(gait_analysis::find_fixed_point(
        &map,
        guess,
        2,
        &gait_analysis::NewtonSettings::default(),
    ))
}

fn section_cycles(md: &mut String, rows: &[CycleRow]) {
    let _ = writeln!(
        md,
        "## 8. Limit cycles and Floquet multipliers (beyond the paper)\n\n\
         Command: `qpdw limit-cycle --tau a,b,c,d`. The paper judges stability from return\n\
         maps (Fig. 15) and recovery counts (Table 3); here the step-to-step map P at the\n\
         post-heel-strike section x = (θ, φ̇_st, φ̇_sw) is solved for its fixed point by\n\
         Newton's method and linearised (central differences): the gait is stable when every\n\
         multiplier (eigenvalue of DP^k) lies inside the unit circle. A period-2 gait is a\n\
         fixed point of P² (θ alternates between two values).\n\n\
         | gait | period | θ* | multipliers (modulus) | spectral radius | verdict |\n|---|---|---|---|---|---|"
    );
    for r in rows {
        match &r.fixed_point {
            Some(fp) => {
                let th: Vec<String> = fp.theta.iter().map(|t| format!("{t:.4}")).collect();
                let mu: Vec<String> = fp
                    .multipliers
                    .iter()
                    .map(|m| {
                        if m.im.abs() > 1e-9 {
                            format!("{:.3}{:+.3}i", m.re, m.im)
                        } else {
                            format!("{:.3}", m.re)
                        }
                    })
                    .collect();
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {:.3} | {:?} |",
                    r.label,
                    fp.period,
                    th.join(", "),
                    mu.join(", "),
                    fp.spectral_radius,
                    fp.stability
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "| {} | – | – | – | – | no gait: {} |",
                    r.label,
                    r.error.as_deref().unwrap_or("not found").replace('|', "/")
                );
            }
        }
    }
    let _ = writeln!(
        md,
        "\nThe spectral radius is the per-step (per-k-steps) contraction of a perturbation:\n\
         a push that displaces the state by δ leaves about ρ^m·δ after m periods, which is what\n\
         the recovery counts of Table 3 measure from the outside. A multiplier near −1 is a\n\
         flip: θ_n alternates, and perturbations decay slowly (ρ^m); where the period-1 point\n\
         has crossed −1 the table shows the period-2 gait born there (found by iterating the\n\
         map from the period-1 point and solving P²(x) = x).\n"
    );
}

fn section_bifurcation(
    md: &mut String,
    cont: &crate::analysis::ContinuationReport,
    basin: &crate::analysis::BasinReport,
) {
    let pds: Vec<String> = cont
        .up
        .period_doublings
        .iter()
        .map(|p| format!("{} → {} at ε = {:.4}", p.period, 2 * p.period, p.parameter))
        .collect();
    let c = &basin.basin.counts;
    let total = basin.basin.cells.len().max(1);
    let _ = writeln!(
        md,
        "### Continuation in the slope and basin of attraction\n\n\
         Commands: `qpdw continuation`, `qpdw basin --tau …`. The passive knee-locked\n\
         walker's gait, followed in ε from 0.03 upward and downward: period doublings {}.\n\
         Basin of the learned closed-loop gait over a {}×{} grid of (θ, ω) starts (model §5),\n\
         θ ∈ [0.1, 1] rad, ω ∈ [0, 3] rad/s, 20-step cap,\n\
         converged = every section coordinate within 1e-3 of the fixed point: {} of {}\n\
         starts reach the gait ({:.0} %), {} fall, {} end in another failure\n\
         (NoLiftOff, StanceLiftOff or Stalled; per cell in `data/basin.json`).\n\n\
         ![bifurcation](figures/bifurcation.svg)\n\n![basin](figures/basin.svg)\n\n\
         Validation of the dynamics against published walkers (Garcia 1998, Goswami 1998,\n\
         Hsu Chen 2007, McGeer 1990) is in `tests/gait/references.rs` and the\n\
         `gait_analysis::references` module, with each value's source, tolerance and, where\n\
         a published value is not met, the cause.\n",
        if pds.is_empty() {
            "none".to_string()
        } else {
            pds.join(", ")
        },
        basin.basin.thetas.len(),
        basin.basin.omegas.len(),
        c.converged,
        total,
        100.0 * c.converged as f64 / total as f64,
        c.fell,
        c.other_failure
    );
}

fn f3(x: f64) -> String {
    format!("{x:.3}")
}

fn opt3(x: Option<f64>) -> String {
    x.map_or("–".to_string(), f3)
}

/// The learned gait and the passive knee walker's failure as animated SVGs (and the
/// learned gait's HTML viewer), with the Markdown that shows them.
fn section_animations(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    out: &Outputs,
    preset: Preset,
    seed: u64,
) -> Result<String, ExperimentError> {
    use crate::animate::{self, AnimationSpec, RenderOptions};
    let options = RenderOptions::default();
    let learned = AnimationSpec {
        title: format!(
            "Learned gait ({} learner, seed {seed}, τ̄ after 500 episodes)",
            preset.name()
        ),
        ..AnimationSpec::new(env.theta0, env.omega0, tau, 50)
    };
    let (gait, _) = animate::save_pair(params, &learned, &options, &out.figures, "learned_gait")?;
    let passive = AnimationSpec {
        title: "Passive knee walker (τ = 0)".into(),
        ..AnimationSpec::new(env.theta0, env.omega0, ControlVector::ZERO, 50)
    };
    let p = animate::record(params, &passive)?;
    let svg = animate::svg::to_svg(&p, &options)?;
    io::write_text_atomic(out.figures.join("passive_knee.svg"), &svg)?;
    let t = tau.to_array();
    Ok(format!(
        "![the learned gait, animated](figures/learned_gait.svg)\n\n\
         The learned gait in real time: {} steps ({}), {:.2} m in {:.1} s. Open \
         [`figures/learned_gait.html`](figures/learned_gait.html) in a browser for the \
         viewer (play/pause, time slider, speed, step-by-step, θ_n/ω_n return maps), or \
         write it with `qpdw animate --tau {:.4},{:.4},{:.4},{:.4} --out walk.html`.\n\n\
         ![the passive knee walker, animated](figures/passive_knee.svg)\n\n\
         The passive knee walker (τ = 0) from the same start: {} after {} steps.\n\n",
        gait.steps_walked,
        gait.outcome,
        gait.distance,
        gait.end_time,
        t[0],
        t[1],
        t[2],
        t[3],
        p.outcome.replace('_', " "),
        p.steps_walked,
    ))
}

fn opt0(x: Option<f64>) -> String {
    x.map_or("–".to_string(), |v| format!("{v:.0}"))
}

fn tau_str(t: &[f64; 4]) -> String {
    format!("({:.2}, {:.3}, {:.2}, {:.2})", t[0], t[1], t[2], t[3])
}

fn header(md: &mut String, params: &ModelParams, c: &ReportConfig) {
    let _ = writeln!(
        md,
        "# Results: the paper's experiments on the walker of docs/model.md\n\n\
         Generated by `qpdw report` (`cargo run --release -p qpdw-cli --bin qpdw -- report`)\n\
         with {} seeds × {} episodes per learner preset (seeds {} to {}). Every number below is\n\
         written by that command; the machine-readable results are in `docs/data/`, the\n\
         figures in `docs/figures/`. The model is docs/model.md's (revision 4),\n\
         slope ε = {}, not the paper's 9-link ODE model, so exact numbers differ from the\n\
         paper's; the *shape* of each result is what is compared.\n",
        c.seeds,
        c.episodes,
        c.base_seed,
        (c.base_seed + c.seeds as u64).saturating_sub(1),
        params.slope
    );
}

fn section_stage1(md: &mut String, s1: &crate::stage1::Stage1Result) {
    let walking: Vec<&crate::stage1::Stage1Row> = s1
        .rows
        .iter()
        .filter(|r| r.outcome == "max_steps")
        .collect();
    let _ = writeln!(
        md,
        "## 1. Stage 1: the knee-locked walker (paper §2.1)\n\n\
         Command: `qpdw stage1`. Figure: `figures/stage1_scan.svg`.\n\n\
         | quantity | this model | paper |\n|---|---|---|\n\
         | chosen ωˢ | {:.0}·π/180 = {:.4} rad/s | 58·π/180 |\n\
         | steps from (π/6, ωˢ) (cap 50) | {} | 7 |\n\
         | distance from (π/6, ωˢ) | {:.2} m | – |\n\
         | ω values that reach the 50-step cap | {} of {} |  – |\n\n\
         {}\n",
        s1.best.omega.to_degrees(),
        s1.best.omega,
        s1.best.steps,
        s1.best.distance,
        walking.len(),
        s1.rows.len(),
        stage1_verdict(s1)
    );
    let _ = writeln!(md, "![stage 1](figures/stage1_scan.svg)\n");
}

fn stage1_verdict(s1: &crate::stage1::Stage1Result) -> &'static str {
    if s1.best.steps < 2 {
        "**Shape does not reproduce**: no ω gives a multi-step knee-locked gait."
    } else if s1.best.steps >= s1.config.max_steps {
        "**Shape reproduces**: stage 1 finds a multi-step gait. On this model's walker the\n\
         knee-locked compass gait is a stable passive limit cycle for a band of ω (its\n\
         multipliers are in section 8), so the best ω walks the whole step cap, where the\n\
         paper's walked 7 steps: the model's exact round-foot compass model is more stable\n\
         than the paper's ODE walker with its swing-foot collisions ignored."
    } else {
        "**Shape reproduces**: stage 1 finds a multi-step gait that eventually falls, as in\n\
         the paper."
    }
}

fn section_passive(md: &mut String, w: &walks::RecordedWalk, env: &WalkerEnvConfig) {
    let s = &w.summary;
    let reproduces = !matches!(s.outcome, qpdw_control::WalkOutcome::MaxSteps);
    let _ = writeln!(
        md,
        "## 2. The passive knee walker (paper §4.1)\n\n\
         Command: `qpdw passive`. Knee-free, τ = 0 (stance knee held by −1 N·m, as §2.2),\n\
         from (θˢ, ωˢ) = ({:.4}, {:.4}).\n\n\
         | quantity | this model | paper |\n|---|---|---|\n\
         | outcome | {} after {} steps ({} stumbles) | falls |\n\
         | distance | {:.2} m | about 0.8 m |\n\n\
         **Shape {}**: the knee walker is not able to walk passively.\n\n\
         ![Fig. 6](figures/fig6_passive_stick.svg)\n\n![Fig. 7](figures/fig7_passive_hip.svg)\n",
        env.theta0,
        env.omega0,
        s.outcome.name(),
        s.steps_walked,
        s.stumbles,
        s.distance,
        if reproduces {
            "reproduces"
        } else {
            "does not reproduce"
        }
    );
}

fn section_learning(md: &mut String, sums: &[LearningSummary], c: &ReportConfig) {
    let _ = writeln!(
        md,
        "## 3. Learning (paper §4.2)\n\n\
         Command: `qpdw train --preset NAME --seeds {} --episodes {}`. Episodes start from\n\
         (θˢ, ωˢ), end at 20 steps or a failure; τ̄ starts at 0. Presets:\n",
        c.seeds, c.episodes
    );
    for s in sums {
        let _ = writeln!(md, "- `{}`: {}", s.preset.name(), s.preset.description());
    }
    let _ = writeln!(
        md,
        "\n| preset | seeds with a 20-step episode | median first 20-step episode | \
         stochastic walking at 500 | at {} | deterministic τ̄ walks ≥ 20 at 500 | at {} | \
         mean steps, last 50 episodes |\n|---|---|---|---|---|---|---|---|",
        c.episodes, c.episodes
    );
    for s in sums {
        let firsts: Vec<f64> = s
            .first_success
            .iter()
            .flatten()
            .map(|&x| x as f64)
            .collect();
        let _ = writeln!(
            md,
            "| `{}` | {}/{} | {} | {:.0} % | {:.0} % | {:.0} % | {:.0} % | {:.1} |",
            s.preset.name(),
            firsts.len(),
            s.seeds.len(),
            stats::median(&firsts).map_or("–".into(), |m| format!("{m:.0}")),
            100.0 * s.walking_rate_500,
            100.0 * s.walking_rate_end,
            100.0 * s.deterministic_rate_500,
            100.0 * s.deterministic_rate_end,
            s.final_steps
        );
    }
    let _ = writeln!(
        md,
        "\n*Stochastic walking* at episode e: at least half of the episodes e − 20 … e + 20\n\
         reach the 20-step cap. *Deterministic*: τ̄ at that episode, applied without noise,\n\
         walks ≥ 20 steps (50-step cap). Paper: steps rise after about 400 episodes and\n\
         are nearly 20 after about 500.\n"
    );
    let _ = writeln!(
        md,
        "Median τ̄ over seeds after 500 episodes (paper: (0.70, 0.17, 0.93, 0.51)):\n"
    );
    let _ = writeln!(
        md,
        "| preset | τ_HipAmp | τ_HipDur | τ_KneFlx | τ_KneExt |\n|---|---|---|---|---|"
    );
    for s in sums {
        let comp = |i: usize| {
            let v: Vec<f64> = s.mean_500.iter().map(|m| m[i]).collect();
            opt3(stats::median(&v))
        };
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | {} | {} |",
            s.preset.name(),
            comp(0),
            comp(1),
            comp(2),
            comp(3)
        );
    }
    let paper = sums.iter().find(|s| s.preset == Preset::Paper);
    if let Some(p) = paper {
        let verdict = if p.final_steps < 10.0 {
            "**The paper-faithful learner struggles, as predicted**"
        } else {
            "**The paper-faithful learner learns here, against the prediction**"
        };
        let _ = writeln!(
            md,
            "\n{verdict}: its mean steps over the\n\
             last 50 episodes is {:.1}; the duration's update is 36× the amplitude's (score ∝\n\
             1/σ², σ_HipDur = 0.05 vs 0.3), so τ̄_HipDur drifts beyond the step time, where it\n\
             has no effect, and the noise (σ) is wider than the walking region of τ. The\n\
             walking region is a narrow ridge of hip impulse τ_HipAmp·τ_HipDur.\n",
            p.final_steps
        );
    }
    let _ = writeln!(
        md,
        "**What makes it learn** (compare the rows): the natural gradient removes the 36×\n\
         imbalance; the truncated score removes the bias of redrawn samples near τ̄ = 0;\n\
         bounding τ̄_HipDur keeps the pulse inside the step; and exploration that shrinks as\n\
         the episodes get longer (`SigmaSchedule::Adaptive`) lets the stochastic policy stay\n\
         on the ridge once it has found it. `recommended` combines them. Seeds that do not\n\
         learn are caught in a stumbling local optimum (short episodes with small strides and\n\
         stumbles, the paper's \"walking stumbling with small strides\").\n\n\
         ![Fig. 8](figures/fig8_learning.svg)\n"
    );
}

fn section_gait(
    md: &mut String,
    preset: Preset,
    seed: u64,
    tau: &ControlVector,
    w: &walks::RecordedWalk,
    (reached, total): (usize, usize),
) {
    let _ = writeln!(
        md,
        "## 4. The learned gait (paper §4.2)\n\n\
         Command: `qpdw gait --tau {:.4},{:.4},{:.4},{:.4}`. τ̄ after 500 episodes of preset\n\
         `{}`, seed {} (the first seed, in seed order, whose τ̄ walks the 50-step cap;\n\
         {} of {} seeds do).\n\n\
         | quantity | this model | paper |\n|---|---|---|\n\
         | τ̄ | {} | (0.70, 0.17, 0.93, 0.51) |\n\
         | steps (cap 50) | {} ({}) | > 20 (50 shown) |\n\
         | ⟨θ_n⟩, steps ≥ {} | {} rad | ≈ 0.60 |\n\
         | steady-state θ_n spread (max − min; > 0 for a period-2 gait) | {} rad | – |\n\
         | stumbles; knee-stop impacts whose ground impulse would pull (model §4) | {}; {} | – |\n\n\
         ![Fig. 9](figures/fig9_learned_theta_omega.svg)\n\n![Fig. 10](figures/fig10_learned_stick.svg)\n",
        tau.hip_amplitude,
        tau.hip_duration,
        tau.knee_flex,
        tau.knee_extend,
        preset.name(),
        seed,
        reached,
        total,
        tau_str(&tau.to_array()),
        w.summary.steps_walked,
        w.summary.outcome.name(),
        walks::STEADY_FROM,
        opt3(walks::steady_theta(&w.summary.steps)),
        opt3(walks::steady_spread(&w.summary.steps)),
        w.summary.stumbles,
        w.summary.pulling_knee_impacts
    );
}

fn section_energy(md: &mut String, params: &ModelParams, w: &walks::RecordedWalk) {
    let e = walks::energy(params, &w.summary);
    let _ = writeln!(
        md,
        "## 5. Energy (paper §4.3, Table 2)\n\n\
         Command: `qpdw energy`. c_mt = (W_act + W_grav)/(m g d), gravity included (eq. 9).\n\n\
         | quantity | this model | paper |\n|---|---|---|\n\
         | c_mt | {} | 0.093 |\n\
         | actuator part W_act/(m g d) | {} | – |\n\
         | gravity part W_grav/(m g d) = sin ε | {} | – |\n\
         | W_act, W_grav over {:.2} m | {:.3} J, {:.3} J | – |\n\
         | human / Dynamite / ASIMO | – | 0.05 / 0.04 / 1.6 |\n",
        opt3(e.c_mt),
        opt3(e.c_act),
        opt3(e.c_grav),
        e.distance,
        e.w_act,
        e.w_grav
    );
}

fn section_slopes(md: &mut String, main: &[walks::SlopeRun], sweep: &[walks::SlopeRun]) {
    let _ = writeln!(
        md,
        "## 6. Slopes (paper §4.4, Fig. 11)\n\n\
         Command: `qpdw slopes`. The learned τ̄ (trained at ε = 0.03) on other slopes.\n\n\
         | ε [rad] | steps (cap 50) | outcome | ⟨θ_n⟩ | paper |\n|---|---|---|---|---|"
    );
    for r in main {
        let paper = if r.slope < 0.045 {
            "> 50 steps"
        } else {
            "22 steps"
        };
        let _ = writeln!(
            md,
            "| {:.2} | {} | {} | {} | {} |",
            r.slope,
            r.summary.steps_walked,
            r.summary.outcome.name(),
            opt3(r.mean_theta),
            paper
        );
    }
    let walking: Vec<String> = sweep
        .iter()
        .filter(|r| r.summary.steps_walked >= 50)
        .map(|r| format!("{:.3}", r.slope))
        .collect();
    let _ = writeln!(
        md,
        "\nFiner sweep (ε = 0 … 0.08 in steps of 0.005): the 50-step cap is reached at ε ∈ {{{}}}.\n\n\
         ![Fig. 11](figures/fig11_slopes.svg)\n\n![slope sweep](figures/slope_sweep.svg)\n",
        walking.join(", ")
    );
}

fn section_disturbance(
    md: &mut String,
    d: &walks::DisturbanceRun,
    table3: &[Table3Row],
    preset: Preset,
    seed: u64,
) {
    let _ = writeln!(
        md,
        "## 7. Disturbance (paper §4.4, Fig. 12, Fig. 15, Table 3)\n\n\
         Command: `qpdw disturbance`. A −1 N·m hip torque (pulling the swing leg back) for\n\
         0.1 s from 0.4 s after the step start, on steps {:?}. **Recovered** (used\n\
         everywhere): the attractor is the set of θ_n of the undisturbed walk over steps\n\
         n ≥ {} (one value for a period-1 gait, two for a period-2 gait); after a push in\n\
         step k the recovery takes m steps, where θ_{{k+m}} is the first θ_n within {} rad\n\
         of an attractor value (not recovered if the walk fails or is pushed again first).\n\n\
         Learned gait: {} of {} pushes recovered, mean recovery {} steps; the pushed walk\n\
         {} ({} steps).\n",
        d.push_steps,
        walks::STEADY_FROM,
        walks::RECOVERY_TOLERANCE,
        d.recovery.iter().filter(|x| x.is_some()).count(),
        d.recovery.len(),
        opt3(d.mean_recovery),
        d.pushed.outcome.name(),
        d.pushed.steps_walked
    );
    let _ = writeln!(
        md,
        "Table 3 (preset `{}`, seed {}; τ̄ after the given number of episodes):\n\n\
         | episodes | τ̄ | steps | ⟨θ_n⟩ | mean recovery steps | recovered | paper ⟨θ_n⟩ | paper recovery |\n\
         |---|---|---|---|---|---|---|---|",
        preset.name(),
        seed
    );
    let paper = [
        (440, 0.5960, 2.071),
        (480, 0.5957, 2.253),
        (500, 0.6043, 1.182),
        (700, 0.6100, 1.556),
        (900, 0.6120, 2.020),
    ];
    for r in table3 {
        let p = paper.iter().find(|p| p.0 == r.episodes);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {}/{} | {} | {} |",
            r.episodes,
            tau_str(&r.tau),
            r.steps,
            opt3(r.mean_theta),
            opt3(r.mean_recovery),
            r.recovered.0,
            r.recovered.1,
            p.map_or("–".into(), |p| format!("{:.4}", p.1)),
            p.map_or("–".into(), |p| format!("{:.3}", p.2))
        );
    }
    let _ = writeln!(
        md,
        "\n![Fig. 12](figures/fig12_disturbance.svg)\n\n![Fig. 15](figures/fig15_return_maps.svg)\n\n\
         Fig. 3 (the reward landscape of eq. 8): ![Fig. 3](figures/fig3_reward_landscape.svg)\n"
    );
}

fn section_timings(md: &mut String, t: &Timings, single: f64, preset: Preset, seed: u64) {
    let _ = writeln!(
        md,
        "## Timings of this report\n\nMeasured by `qpdw report` itself on {} worker threads \
         (wall clock):\n\n| part | seconds |\n|---|---|",
        t.threads
    );
    for (name, s) in &t.parts {
        let _ = writeln!(md, "| {name} | {s:.2} |");
    }
    let _ = writeln!(
        md,
        "\nOne seed (seed {}), 500 episodes of preset `{}`, one thread: {:.2} s.\n",
        seed,
        preset.name(),
        single
    );
}

/// One preset's returned-controller study on the tuning and the held-out seeds.
pub type ReturnedStudy = (
    Preset,
    crate::stability::PresetStudy,
    crate::stability::PresetStudy,
);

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
            .then(|| crate::stability::basin_grid(config.study_basin));
        let tuning = crate::stability::study(params, &tc, seeds, grid.as_ref())?;
        let held_out = crate::stability::study(params, &tc, &held, grid.as_ref())?;
        out.push((preset, tuning, held_out));
    }
    Ok(out)
}

fn radius_str(x: Option<f64>) -> String {
    x.map_or("unstable (no gait)".into(), f3)
}

fn section_returned(md: &mut String, studies: &[ReturnedStudy], c: &ReportConfig) {
    let _ = writeln!(
        md,
        "### The returned controller (issue 10)\n\n\
         Command: `qpdw train --preset NAME --seeds 16 --episodes {} --json` (add `--seed {}` for\n\
         the held-out set). What each preset *returns* after {} episodes — its final τ̄, or\n\
         with selection the best τ̄ of its periodic deterministic evaluations — judged from\n\
         (θˢ, ωˢ): walks the 50-step cap; spectral radius of the gait's step-to-step map\n\
         (period 1, or 2 past a flip; median over the seeds, a seed without a gait counting\n\
         as unstable); mean recovery after the card's pushes on steps 10, 20, 30, 40 (mean\n\
         over seeds of the mean over recovered pushes); median basin fraction over a\n\
         {}×{} grid of starts (θ ∈ [0.1, 1], ω ∈ [0, 3], presets with selection only).\n\
         Tuning seeds {}..{}, held-out seeds {}..{}.\n\n\
         | preset | walks 50 (tuning) | held out | median ρ (tuning) | held out | mean recovery (tuning) | held out | median basin (tuning) | held out |\n\
         |---|---|---|---|---|---|---|---|---|",
        c.study_episodes,
        c.held_out_base,
        c.study_episodes,
        c.study_basin,
        c.study_basin,
        c.base_seed,
        c.base_seed + c.seeds as u64 - 1,
        c.held_out_base,
        c.held_out_base + c.seeds as u64 - 1
    );
    let pct = |x: Option<f64>| x.map_or("–".to_string(), |v| format!("{:.0} %", 100.0 * v));
    for (p, a, b) in studies {
        let _ = writeln!(
            md,
            "| `{}` | {}/{} | {}/{} | {} | {} | {} | {} | {} | {} |",
            p.name(),
            a.walking,
            a.rows.len(),
            b.walking,
            b.rows.len(),
            radius_str(a.median_spectral_radius),
            radius_str(b.median_spectral_radius),
            opt3(a.mean_recovery),
            opt3(b.mean_recovery),
            pct(a.median_basin),
            pct(b.median_basin)
        );
    }
    let _ = writeln!(
        md,
        "\nIssue-10 targets: walks in ≥ 15 of 16 seeds, median ρ ≤ 0.5, mean recovery ≤ 2.5\n\
         steps, basin ≥ 10 %. Per-seed rows (τ, episode selected, first walking evaluation,\n\
         period, ρ, recovery, basin, c_mt) are in `data/returned_controllers.json`.\n"
    );
}

/// The black-box learners and the model-based reference.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BlackBoxReport {
    /// Random search and sep-CMA-ES over the tuning seeds.
    pub learners: Vec<crate::baselines::BlackBoxStudy>,
    /// The most stable walking gait found by Nelder–Mead on the spectral radius.
    pub most_stable: crate::baselines::MostStable,
}

fn black_boxes(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    seeds: &[u64],
    config: &ReportConfig,
) -> Result<BlackBoxReport, ExperimentError> {
    use crate::baselines::{BlackBox, most_stable, study_black_box};
    let learners = [BlackBox::RandomSearch, BlackBox::CmaEs]
        .iter()
        .map(|&l| study_black_box(params, env, l, seeds, config.study_episodes))
        .collect::<Result<Vec<_>, _>>()?;
    let starts = [
        crate::analysis::REFERENCE_TAU,
        [0.9, 0.2, 0.9, 0.5],
        [2.0, 0.1, 0.9, 0.1],
    ];
    Ok(BlackBoxReport {
        learners,
        most_stable: most_stable(params, env, &starts, 60)?,
    })
}

fn section_black_box(md: &mut String, b: &BlackBoxReport, studies: &[ReturnedStudy]) {
    let _ = writeln!(
        md,
        "### Beyond the paper: black-box learners and the most stable gait\n\n\
         The same budget — 500 episodes of ≤ 20 steps from (θˢ, ωˢ), one τ per episode,\n\
         return = Σ r (eq. 8) — given to random search (τ uniform in [0, 3] × [0, 0.3] ×\n\
         [0, 1.5] × [0, 1.5]) and to sep-CMA-ES (diagonal covariance, λ = 8, from the box\n\
         centre), each returning its best-return τ; tuning seeds. *First walk*: the first\n\
         episode whose τ walks the 50-step cap deterministically (for the actor-critic: the\n\
         first evaluation of τ̄ that does, every 10 episodes).\n\n\
         | learner | returned τ walks 50 | median first walk [episodes] | median ρ | mean recovery |\n|---|---|---|---|---|"
    );
    for (p, a, _) in studies {
        if p.spec().selection.is_none() {
            continue;
        }
        let firsts: Vec<f64> = a
            .rows
            .iter()
            .filter_map(|r| r.first_walking_evaluation.map(|e| e as f64))
            .collect();
        let _ = writeln!(
            md,
            "| actor-critic `{}` | {}/{} | {} | {} | {} |",
            p.name(),
            a.walking,
            a.rows.len(),
            opt0(stats::median(&firsts)),
            radius_str(a.median_spectral_radius),
            opt3(a.mean_recovery)
        );
    }
    for l in &b.learners {
        let _ = writeln!(
            md,
            "| {} | {}/{} | {} | {} | {} |",
            l.learner.name(),
            l.walking,
            l.runs.len(),
            opt0(l.median_first_walk),
            radius_str(l.median_spectral_radius),
            opt3(l.mean_recovery)
        );
    }
    let m = &b.most_stable;
    let _ = writeln!(
        md,
        "\n**Model-based reference**: Nelder–Mead on the spectral radius of the gait (gait\n\
         analysis; τ that does not walk the 50-step cap is penalised), from the card's\n\
         reference τ and two others, {} evaluations: τ = {} walks {} steps, period {}, ρ = {},\n\
         mean recovery {} steps, c_mt = {}: the most stable intermittent gait found for the\n\
         card's walker. The black-box searches sample the whole box from the first episode,\n\
         the actor-critic starts from the passive walker τ̄ = 0 and moves by small gradient\n\
         steps (compare the first-walk column); none of the return-maximising learners aims\n\
         at stability, which is why the actor-critic's selection of the returned controller\n\
         scores it.\n",
        m.evaluations,
        tau_str(&m.tau),
        m.judged.steps,
        m.judged.period.map_or("–".into(), |p| p.to_string()),
        radius_str(m.judged.spectral_radius),
        opt3(m.judged.mean_recovery),
        opt3(m.judged.c_mt)
    );
}
