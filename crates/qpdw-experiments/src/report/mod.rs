//! `qpdw report`: runs every experiment and writes `docs/results.md`, the figures under
//! `docs/figures/` and the machine-readable results under `docs/data/`. No number in the
//! report is typed by hand: every one comes from the runs below.
//!
//! Three steps, one per layer: [`compute`] runs every experiment in one pass and returns
//! the [`ReportResults`] (with the wall-clock [`Timings`]); [`write_files`] draws the
//! figures and writes the data files from those results ([`crate::render::figures`]);
//! [`markdown`] is a pure function of the results and timings that gives results.md.

mod compute;
mod markdown;

use std::path::PathBuf;

use biped_dynamics::ModelParams;
use qpdw_control::{ControlVector, WalkerEnvConfig};
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::analysis::{BasinReport, ContinuationReport};
use crate::compute::learning::{Preset, SeedRun};
use crate::compute::learning_summary::LearningSummary;
use crate::compute::reward_landscape::RewardGrid;
use crate::compute::stage1::Stage1Result;
use crate::compute::walks::{DisturbanceRun, RecordedWalk, SlopeStudy};
use crate::infra::io;
use crate::render::animate::{self, Animation, Format, RenderOptions};
use crate::render::figures::{self, Outputs, SaveSvg};

pub use compute::compute;
pub use markdown::markdown;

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
    /// The adaptation section (issue 31: the walker changes during learning; the learner
    /// from scratch on other slopes) on the tuning seeds.
    #[serde(default = "yes")]
    pub adaptation: bool,
    /// The adaptation section on the held-out seeds too (doubles its cost; on by default:
    /// learning claims are reported on both seed sets).
    #[serde(default = "yes")]
    pub adaptation_held_out: bool,
}

fn yes() -> bool {
    true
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
            adaptation: true,
            adaptation_held_out: true,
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
    /// What the undisturbed walk settled on (recovery is only counted when periodic).
    pub attractor: gait_analysis::AttractorSummary,
    /// Mean recovery steps after the pushes (`None`: none recovered, or not periodic).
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
    /// One seed, 500 episodes of the learned gait's preset, one thread \[s\] (in the
    /// report's text, not in `timings.json`).
    #[serde(skip)]
    pub single_seed: f64,
}

/// One analysed gait: what it is, and its fixed point (or why there is none).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CycleRow {
    /// Description (which gait).
    pub label: String,
    /// Control vector (None: passive).
    pub tau: Option<[f64; 4]>,
    /// What the walk settled on (`None`: no walk).
    pub attractor: Option<gait_analysis::Attractor>,
    /// The periodic gait's fixed point (periodic walks only).
    pub fixed_point: Option<gait_analysis::FixedPoint>,
    /// For a walk that is not periodic: the unstable orbit nearby.
    pub unstable_orbit: Option<gait_analysis::FixedPoint>,
    /// Why no walk was found.
    pub error: Option<String>,
}

/// One preset's returned-controller study on the tuning and the held-out seeds.
pub type ReturnedStudy = (
    Preset,
    crate::compute::stability::PresetStudy,
    crate::compute::stability::PresetStudy,
);

/// The black-box learners and the model-based reference.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BlackBoxReport {
    /// Random search and sep-CMA-ES (from the box centre and from τ = 0) over the tuning
    /// seeds.
    pub learners: Vec<crate::compute::baselines::BlackBoxStudy>,
    /// The same learners over the held-out seeds.
    pub held_out: Vec<crate::compute::baselines::BlackBoxStudy>,
    /// The most stable walking gait found by Nelder–Mead on the spectral radius.
    pub most_stable: crate::compute::baselines::MostStable,
}

/// Energy-efficient walking (issue 30, the paper's future work): the front on the tuning
/// seeds (the card's slope from the study's `stable` and `efficient` runs, level ground
/// trained for this section) with the constrained optima, and the `efficient` learner on
/// the held-out seeds of both walkers.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EnergyReport {
    /// The front on the tuning seeds.
    pub front: crate::compute::energy_front::EnergyFront,
    /// The `efficient` learner on the held-out seeds: the card's slope, then level
    /// ground.
    pub held_out: Vec<crate::compute::energy_front::FrontRun>,
}

/// The adaptation section (issue 31, items 4–5), one entry per seed set.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AdaptationReport {
    /// The tuning seeds, then (if asked) the held-out seeds.
    pub sets: Vec<AdaptationSet>,
}

/// The adaptation experiment and the slopes from scratch on one seed set.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AdaptationSet {
    /// `tuning` or `held-out`.
    pub label: String,
    /// The four scenarios ([`crate::compute::adapt::run_with`]).
    pub study: crate::compute::adapt::AdaptStudy,
    /// The learner from scratch on the item-5 slopes.
    pub slopes: crate::compute::adapt::slopes::SlopeTable,
}

/// The learned gait of sections 4–8: which preset and seed it comes from, and its τ̄.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitChoice {
    /// The default preset (`adaptive`) if the report trains it, else its last preset.
    pub preset: Preset,
    /// Index of the chosen seed in the seed list.
    pub index: usize,
    /// The chosen seed.
    pub seed: u64,
    /// The controller: what the preset returns after the study's episodes on that seed
    /// (or, without a study row, τ̄ after 500 episodes of the report's run).
    pub tau: ControlVector,
    /// Tuning seeds whose returned controller walks the 50-step cap.
    pub walking_returned: usize,
    /// Tuning seeds.
    pub seeds: usize,
}

/// Every result of the report, computed in one pass by [`compute`].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReportResults {
    /// Stage 1 (section 1); its (θˢ, ωˢ) start every later walk.
    pub stage1: Stage1Result,
    /// The start of stage 2 (from stage 1).
    pub env: WalkerEnvConfig,
    /// The passive knee walker (section 2).
    pub passive: RecordedWalk,
    /// The reward landscape of Fig. 3.
    pub reward: RewardGrid,
    /// Every preset's runs (section 3).
    pub learning: Vec<(Preset, Vec<SeedRun>)>,
    /// One summary per preset, in preset order.
    pub summaries: Vec<LearningSummary>,
    /// The returned-controller study of every preset.
    pub studies: Vec<ReturnedStudy>,
    /// The black-box learners and the most stable gait.
    pub black_box: BlackBoxReport,
    /// Energy-efficient walking (`None` when the report trains neither `stable` nor
    /// `efficient`).
    pub energy: Option<EnergyReport>,
    /// Adaptation (`None` when [`ReportConfig::adaptation`] is off).
    pub adaptation: Option<AdaptationReport>,
    /// The learned gait's origin and τ̄.
    pub choice: GaitChoice,
    /// The learned gait (section 4) walked for Fig. 9 and 10.
    pub gait: RecordedWalk,
    /// The learned gait animated.
    pub learned_animation: Animation,
    /// The passive knee walker animated.
    pub passive_animation: Animation,
    /// Slopes (section 6).
    pub slopes: SlopeStudy,
    /// Disturbance (section 7).
    pub disturbance: DisturbanceRun,
    /// Table 3.
    pub table3: Vec<Table3Row>,
    /// Limit cycles and multipliers (section 8).
    pub cycles: Vec<CycleRow>,
    /// Continuation in the slope.
    pub continuation: ContinuationReport,
    /// Basin of the learned closed-loop gait.
    pub basin: BasinReport,
}

/// Runs everything and writes the report. Returns the path of `results.md`.
///
/// The configuration is checked against [`crate::infra::limits`] before anything runs; every
/// result is computed before anything is written, and the report is written to a
/// staging directory beside `config.dir` and moved into place only when every part
/// succeeded ([`io::StagedDir`]), so a failed report leaves the old one intact and no
/// partial files.
pub fn run(params: &ModelParams, config: &ReportConfig) -> Result<PathBuf, ExperimentError> {
    crate::infra::limits::seed_range(config.base_seed, config.seeds)?;
    crate::infra::limits::train(config.seeds, config.episodes, 0, config.presets.len())?;
    crate::infra::limits::pushes_within(&config.push_steps, 50)?;
    let staged = io::StagedDir::new(&config.dir)?;
    let (results, timings) = compute(params, config)?;
    let out = Outputs::under(staged.path());
    write_files(params, &results, &timings, &out)?;
    let md = markdown(params, config, &results, &timings);
    io::write_text_atomic(staged.path().join("results.md"), &md)?;
    staged.commit()?;
    Ok(config.dir.join("results.md"))
}

/// The report's figures and data files, drawn from the results (everything but
/// results.md), into `out`.
pub fn write_files(
    params: &ModelParams,
    r: &ReportResults,
    timings: &Timings,
    out: &Outputs,
) -> Result<(), ExperimentError> {
    io::ensure_dir(&out.data)?;
    io::ensure_dir(&out.figures)?;
    figures::write_stage1(&r.stage1, out)?;
    figures::write_passive(&r.passive, params, out)?;
    crate::render::figures::reward::write_fig3_with(&out.figures, &r.reward)?;
    for ((preset, runs), summary) in r.learning.iter().zip(&r.summaries) {
        figures::write_learning(*preset, runs, summary, out, false)?;
    }
    figures::write_fig8(&r.learning, out)?;
    io::write_json_atomic(out.data.join("returned_controllers.json"), &r.studies)?;
    io::write_json_atomic(out.data.join("black_box.json"), &r.black_box)?;
    if let Some(e) = &r.energy {
        figures::energy::write_energy_front(&e.front, out)?;
        io::write_json_atomic(out.data.join("energy_held_out.json"), &e.held_out)?;
    }
    if let Some(a) = &r.adaptation {
        if let Some(first) = a.sets.first() {
            figures::adapt::adapt_figure(&first.study).save(out.figures.join("adapt.svg"))?;
        }
        io::write_json_atomic(out.data.join("adaptation.json"), a)?;
    }
    figures::write_gait(&r.gait, params, out)?;
    write_animations(r, out)?;
    figures::write_slopes(&r.slopes, out)?;
    figures::write_disturbance(&r.disturbance, out)?;
    io::write_json_atomic(out.data.join("table3.json"), &r.table3)?;
    io::write_json_atomic(out.data.join("limit_cycles.json"), &r.cycles)?;
    figures::analysis::write_continuation(&r.continuation, out)?;
    figures::analysis::write_basin(&r.basin, out)?;
    io::write_json_atomic(out.data.join("timings.json"), timings)?;
    Ok(())
}

/// The learned gait as an animated SVG and its HTML viewer, the passive knee walker as
/// an animated SVG.
fn write_animations(r: &ReportResults, out: &Outputs) -> Result<(), ExperimentError> {
    let options = RenderOptions::default();
    options.validate()?;
    for (format, name) in [
        (Format::Svg, "learned_gait.svg"),
        (Format::Html, "learned_gait.html"),
    ] {
        let text = animate::render(&r.learned_animation, format, &options)?;
        io::write_text_atomic(out.figures.join(name), &text)?;
    }
    let svg = animate::svg::to_svg(&r.passive_animation, &options)?;
    io::write_text_atomic(out.figures.join("passive_knee.svg"), &svg)?;
    Ok(())
}
