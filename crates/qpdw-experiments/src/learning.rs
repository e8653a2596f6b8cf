//! Learning (paper §4.2, card §8): the actor-critic learns τ̄ online from τ̄ = 0, episodes
//! from (θˢ, ωˢ) to 20 steps or a failure, over many seeds in parallel; checkpoints with
//! atomic writes and bit-identical resume.
//!
//! Presets ([`Preset`]) name the learner variants compared in docs/results.md: the
//! paper-faithful learner and the options that make it learn on the card's walker.

use std::path::{Path, PathBuf};

use biped_dynamics::{Model, ModelParams, Variant};
use gait_analysis::StepCounter;
use pg_rl::{
    ActorCritic, Bounds, Candidate, LearnerConfig, RestartPoint, Score, SelectionConfig, Selector,
    SigmaSchedule, TrustRegion,
};
use qpdw_control::{
    ControlVector, DisturbanceSchedule, WalkOutcome, WalkSummary, WalkerEnv, WalkerEnvConfig,
    WalkingEpisode, walk,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::walks;

/// The learner variants compared by the learning experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// The paper's learner exactly (card §8): untruncated score, α_p = 0.01, constant σ.
    Paper,
    /// The paper's learner with the exact score of the redrawn (truncated) Gaussian.
    Truncated,
    /// Natural-gradient scaling (update × Σ, units-independent), α_p = 0.1.
    Natural,
    /// Natural gradient + truncated score + τ̄_HipDur ≤ 0.3 s (a pulse no longer than
    /// about half a step), constant σ.
    NaturalBounded,
    /// The recommended learner: `natural-bounded` with α_p = 0.15, plus
    /// performance-adaptive exploration (σ shrinks from the paper's value towards 0.15 σ
    /// as the moving-average episode length grows from 4 towards 12 steps) and knee
    /// learning rates × 0.3.
    Recommended,
    /// The stable learner (issue 10; the default): `recommended` with α_p =
    /// [`STABLE_ALPHA_P`], the hip learning rates × [`STABLE_HIP_AMPLITUDE_RATE`] and
    /// × [`STABLE_HIP_DURATION_RATE`] and the knee rates × [`STABLE_KNEE_RATE`] (which
    /// leave the stumbling optimum of a weak, short hip pulse), and a deterministic
    /// evaluation of τ̄ every [`STABLE_EVALUATE_EVERY`] episodes that keeps the best
    /// controller, scored by [`score_controller_with`] with [`EvaluationConfig::stable`]:
    /// steps walked (cap 50), then recovery from the card's four pushes, the gait's
    /// spectral radius and survival of the pushes. Reward weight κ = [`STABLE_REGULARITY`]
    /// (the paper's) and no restarts ([`STABLE_PATIENCE`]): both were measured and did
    /// not help (docs/results-notes.md). The returned controller is the learner's own (no
    /// model-based polish).
    Stable,
}

/// The stable preset's regularity weight κ of the reward (the paper's is 1).
pub const STABLE_REGULARITY: f64 = 1.0;
/// The stable preset evaluates τ̄ after every this many episodes (20 walked 14–15 of 16
/// seeds, 10 walks 15–16: a walking τ̄ the learner passes through is caught more often).
pub const STABLE_EVALUATE_EVERY: u64 = 10;
/// The stable preset's policy learning rate α_p (the recommended one's is 0.15).
pub const STABLE_ALPHA_P: f64 = 0.3;
/// The stable preset's learning-rate multiplier of τ̄_HipAmp (the recommended one's is 1).
pub const STABLE_HIP_AMPLITUDE_RATE: f64 = 3.0;
/// The stable preset's learning-rate multiplier of both knee torques (the recommended
/// one's is 0.3).
pub const STABLE_KNEE_RATE: f64 = 1.0;
/// The stable preset restarts after this many episodes without a better evaluation.
pub const STABLE_PATIENCE: Option<u64> = None;
/// The stable preset's learning-rate multiplier of τ̄_HipDur (the recommended one's is 1).
pub const STABLE_HIP_DURATION_RATE: f64 = 3.0;

/// Step cap of the deterministic evaluations (the "walks 50 steps").
pub const EVALUATION_CAP: usize = 50;

impl Preset {
    /// Every preset, in report order.
    pub const ALL: [Preset; 6] = [
        Preset::Paper,
        Preset::Truncated,
        Preset::Natural,
        Preset::NaturalBounded,
        Preset::Recommended,
        Preset::Stable,
    ];

    /// The preset's kebab-case name (as on the command line).
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Truncated => "truncated",
            Preset::Natural => "natural",
            Preset::NaturalBounded => "natural-bounded",
            Preset::Recommended => "recommended",
            Preset::Stable => "stable",
        }
    }

    /// Parses a preset name.
    pub fn from_name(name: &str) -> Option<Preset> {
        Preset::ALL.into_iter().find(|p| p.name() == name)
    }

    /// One-line description for reports.
    pub fn description(self) -> &'static str {
        match self {
            Preset::Paper => "paper-faithful: untruncated score, α_p = 0.01, constant σ",
            Preset::Truncated => "paper + exact score of the redrawn Gaussian",
            Preset::Natural => "natural gradient (update × Σ), α_p = 0.1",
            Preset::NaturalBounded => "natural + truncated score + τ̄_HipDur ≤ 0.3 s",
            Preset::Recommended => {
                "natural-bounded, α_p = 0.15, adaptive σ (episode-length driven), knee rates × 0.3"
            }
            Preset::Stable => {
                "recommended with α_p = 0.3, hip rates × 3, knee rates × 1 + evaluation every 10 \
                 episodes keeping the best τ̄ (steps, then recovery from 4 pushes, spectral \
                 radius, survival) (the default)"
            }
        }
    }

    /// The learner configuration.
    pub fn config(self) -> LearnerConfig<4> {
        let mut c = LearnerConfig::<4>::default();
        let sigma = c.policy.sigma;
        match self {
            Preset::Paper => {}
            Preset::Truncated => c.policy.score = Score::Truncated,
            Preset::Natural => {
                c.natural_gradient = true;
                c.alpha_p = 0.1;
            }
            Preset::NaturalBounded | Preset::Recommended | Preset::Stable => {
                c.natural_gradient = true;
                c.alpha_p = 0.1;
                c.policy.score = Score::Truncated;
                c.policy.mean_bounds[1] = Bounds::new(0.0, 0.3);
                if matches!(self, Preset::Recommended | Preset::Stable) {
                    c.alpha_p = 0.15;
                    c.lr_scale = [1.0, 1.0, 0.3, 0.3];
                    if self == Preset::Stable {
                        // On the revision-4 walker τ̄ = 0 scuffs after one step: with the
                        // recommended rates 7 of 16 seeds never leave τ̄ ≈ 0 (a weak, short
                        // hip pulse) in 500 episodes; faster hip rates and α_p leave it.
                        c.alpha_p = STABLE_ALPHA_P;
                        c.lr_scale = [
                            STABLE_HIP_AMPLITUDE_RATE,
                            STABLE_HIP_DURATION_RATE,
                            STABLE_KNEE_RATE,
                            STABLE_KNEE_RATE,
                        ];
                    }
                    c.sigma_schedule = SigmaSchedule::Adaptive {
                        horizon: 12.0,
                        onset: 4.0,
                        smoothing: 0.05,
                        floor: sigma.map(|s| 0.15 * s),
                    };
                }
            }
        }
        c
    }

    /// Everything that defines the preset's training: learner, reward weight, selection.
    pub fn spec(self) -> LearnerSpec {
        let (regularity, selection) = match self {
            Preset::Stable => (
                STABLE_REGULARITY,
                Some(SelectionConfig {
                    every: STABLE_EVALUATE_EVERY,
                    patience: STABLE_PATIENCE,
                    target: EVALUATION_CAP as f64,
                    restart: RestartPoint::Initial,
                }),
            ),
            _ => (1.0, None),
        };
        LearnerSpec {
            learner: self.config(),
            regularity,
            selection,
            evaluation: match self {
                Preset::Stable => EvaluationConfig::stable(),
                _ => EvaluationConfig::default(),
            },
            trust_region: None,
        }
    }
}

/// A learner variant in full: what [`train_spec`] trains (a [`Preset`] names one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerSpec {
    /// The actor-critic.
    pub learner: LearnerConfig<4>,
    /// Regularity weight κ of the reward ([`WalkerEnvConfig::regularity`]).
    pub regularity: f64,
    /// Periodic evaluation, best-controller selection and restarts (`None`: the learner
    /// returns its final τ̄).
    pub selection: Option<SelectionConfig>,
    /// How the selection scores a candidate τ̄ ([`score_controller`]) and whether the
    /// selected τ̄ is polished after training (only used with `selection`).
    #[serde(default)]
    pub evaluation: EvaluationConfig,
    /// Steering of τ̄ by the evaluations ([`TrustRegion`]; only used with `selection`):
    /// `None` leaves the learner alone.
    #[serde(default)]
    pub trust_region: Option<TrustRegion<4>>,
}

/// The weights of [`score_controller`] and the optional model-based polish of the selected
/// controller.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvaluationConfig {
    /// Score weight of surviving the pushes.
    pub pushed_weight: f64,
    /// Score weight of a fast recovery.
    pub recovery_weight: f64,
    /// Score weight of a small spectral radius.
    pub radius_weight: f64,
    /// Spectral radius at and below which the radius term is full (0: every decrease of
    /// ρ down to 0 still counts).
    pub saturating_radius: f64,
    /// Nelder–Mead iterations on the spectral radius from the selected τ̄ after training
    /// (0: none; the returned controller is then the learner's own).
    pub polish_iterations: usize,
    /// Pushes of the evaluation's pushed walk: on steps 10, 20, …, 10·count (1 to 4;
    /// 4 is the card's Table-3 test that the final judgement uses); the pushed walk
    /// ends 10 steps after the last one.
    pub push_count: usize,
    /// Score weight of a small deviation after the pushes
    /// ([`walks::recovery_deviation`], a continuous measure of recovery; 0: not scored).
    pub deviation_weight: f64,
}

impl Default for EvaluationConfig {
    /// The first stable learner's weights (0.2, 0.5, 0.29, ρ_s = 0.5), no polish.
    fn default() -> Self {
        EvaluationConfig {
            pushed_weight: SCORE_PUSHED,
            recovery_weight: SCORE_RECOVERY,
            radius_weight: SCORE_RADIUS,
            saturating_radius: SATURATING_RADIUS,
            polish_iterations: 0,
            push_count: EVALUATION_PUSHES.len(),
            deviation_weight: 0.0,
        }
    }
}

impl EvaluationConfig {
    /// The stable preset's evaluation: recovery from the card's four pushes weighted most
    /// (0.65), the spectral radius 0.25 without saturation (ρ_s = 0: every decrease
    /// counts), push survival 0.09; no polish.
    pub fn stable() -> Self {
        EvaluationConfig {
            pushed_weight: 0.09,
            recovery_weight: 0.65,
            radius_weight: 0.25,
            saturating_radius: 0.0,
            polish_iterations: 0,
            push_count: 4,
            deviation_weight: 0.0,
        }
    }

    /// Validates the weights: each finite and ≥ 0, summing to less than 1 (so one more
    /// step walked always outranks them), and 0 ≤ ρ_s < 1.
    pub fn check(&self) -> Result<(), ExperimentError> {
        let weights = [
            ("evaluation.pushed_weight", self.pushed_weight),
            ("evaluation.recovery_weight", self.recovery_weight),
            ("evaluation.radius_weight", self.radius_weight),
            ("evaluation.deviation_weight", self.deviation_weight),
        ];
        for (field, w) in weights {
            if !(w.is_finite() && w >= 0.0) {
                return Err(ExperimentError::Config {
                    field,
                    reason: format!("{w} is not a finite weight ≥ 0"),
                });
            }
        }
        let sum: f64 = weights.iter().map(|w| w.1).sum();
        if sum >= 1.0 {
            return Err(ExperimentError::Config {
                field: "evaluation.radius_weight",
                reason: format!("the three weights sum to {sum}, not below 1"),
            });
        }
        if !(1..=4).contains(&self.push_count) {
            return Err(ExperimentError::Config {
                field: "evaluation.push_count",
                reason: format!("{} is not in 1..=4", self.push_count),
            });
        }
        if !(0.0..1.0).contains(&self.saturating_radius) {
            return Err(ExperimentError::Config {
                field: "evaluation.saturating_radius",
                reason: format!("{} is not in [0, 1)", self.saturating_radius),
            });
        }
        Ok(())
    }
}

/// Settings of a training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// The learner variant.
    pub preset: Preset,
    /// Episodes per seed.
    pub episodes: usize,
    /// The environment (θˢ, ωˢ, step cap 20).
    pub env: WalkerEnvConfig,
    /// Write a checkpoint every this many episodes (0: never).
    pub checkpoint_every: usize,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            preset: Preset::Stable,
            episodes: 1000,
            env: WalkerEnvConfig::default(),
            checkpoint_every: 0,
        }
    }
}

/// Statistics of one learning episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStat {
    /// Episode index (0-based).
    pub episode: usize,
    /// Steps walked (heel strikes).
    pub steps: usize,
    /// Undiscounted return.
    pub total_reward: f64,
    /// Distance walked \[m\].
    pub distance: f64,
    /// Stumbles.
    pub stumbles: usize,
    /// Whether it ended in a failure (else it reached the step cap).
    pub failed: bool,
    /// τ̄ after the episode.
    pub mean: [f64; 4],
    /// σ during the episode.
    pub sigma: [f64; 4],
}

/// One seed's training history.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedRun {
    /// The seed.
    pub seed: u64,
    /// The preset.
    pub preset: Preset,
    /// Every episode, in order.
    pub episodes: Vec<EpisodeStat>,
    /// Episodes that hit a numerical breakdown treated as a failure.
    pub numerical_failures: usize,
    /// The controller the learner returns: the best evaluated τ̄ with selection, else
    /// the final τ̄.
    #[serde(default)]
    pub returned: [f64; 4],
    /// Episodes completed when the returned controller was evaluated (`None`: the final
    /// τ̄, no selection).
    #[serde(default)]
    pub returned_episode: Option<usize>,
    /// Every deterministic evaluation during training, in order.
    #[serde(default)]
    pub evaluations: Vec<ControllerScore>,
    /// Exploration restarts.
    #[serde(default)]
    pub restarts: usize,
    /// The learner's own selected τ̄ when a model-based polish changed it
    /// ([`EvaluationConfig::polish_iterations`]; `returned` is then the polished one).
    #[serde(default)]
    pub unpolished: Option<[f64; 4]>,
    /// Every walker step simulated for this seed, by purpose.
    #[serde(default)]
    pub simulated_steps: SimulatedSteps,
}

/// Walker steps simulated by a training run (one per heel strike, plus the step that
/// ends in a failure), split by purpose, so that learners are compared on the simulation
/// they spend and not only on episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SimulatedSteps {
    /// Steps of the learning episodes.
    pub learning: u64,
    /// Steps of the deterministic evaluations: undisturbed and pushed walks, fixed-point
    /// searches and finite-difference Jacobians.
    pub evaluation: u64,
}

impl SimulatedSteps {
    /// All steps.
    pub fn total(&self) -> u64 {
        self.learning + self.evaluation
    }

    /// The evaluations' share of all steps (0 when nothing was simulated).
    pub fn evaluation_share(&self) -> f64 {
        let total = self.total();
        if total == 0 {
            0.0
        } else {
            self.evaluation as f64 / total as f64
        }
    }
}

/// Walker steps a walk simulated: its heel strikes, plus the step that failed.
pub fn steps_simulated(summary: &WalkSummary) -> u64 {
    summary.steps_walked as u64 + u64::from(matches!(summary.outcome, WalkOutcome::Failed(_)))
}

impl SeedRun {
    /// First episode (0-based) that walked the step cap.
    pub fn first_success(&self, cap: usize) -> Option<usize> {
        self.episodes.iter().position(|e| e.steps >= cap)
    }

    /// τ̄ after `n` episodes (n ≥ 1), or the initial τ̄ = 0 for n = 0.
    pub fn mean_after(&self, n: usize) -> Option<[f64; 4]> {
        if n == 0 {
            return Some([0.0; 4]);
        }
        self.episodes.get(n - 1).map(|e| e.mean)
    }
}

pub use crate::checkpoint::Checkpoint;

/// Where a seed's checkpoint lives (see [`crate::checkpoint`]).
pub fn checkpoint_path(dir: &Path, preset: Preset, seed: u64) -> PathBuf {
    crate::checkpoint::path(dir, preset, seed)
}

fn learner_err(e: impl Into<crate::LearnerError>) -> ExperimentError {
    ExperimentError::Learner(e.into())
}

/// Trains one seed (resuming from `checkpoint_dir` if a checkpoint for it exists).
/// `on_episode` is called after each episode (progress bars).
pub fn train_seed(
    model: &Model,
    config: &TrainConfig,
    seed: u64,
    checkpoint_dir: Option<&Path>,
    on_episode: &(dyn Fn() + Sync),
) -> Result<SeedRun, ExperimentError> {
    crate::limits::train(1, config.episodes, config.checkpoint_every, 1)?;
    let path = checkpoint_dir.map(|d| checkpoint_path(d, config.preset, seed));
    let spec = config.preset.spec();
    let identity = crate::checkpoint::RunIdentity::new(model, config, seed);
    let resumed = match path.as_deref().filter(|p| p.exists()) {
        Some(p) => {
            let cp = Checkpoint::load(p, &identity)?;
            let learner = ActorCritic::<4>::from_json(&cp.learner).map_err(learner_err)?;
            Some((learner, cp.run, cp.selector))
        }
        None => None,
    };
    let mut state = TrainingState::new(model, &spec, config, seed, resumed)?;
    while state.run.episodes.len() < config.episodes {
        state.episode(model, config)?;
        on_episode();
        let n = state.run.episodes.len();
        if let Some(p) = &path
            && config.checkpoint_every > 0
            && (n % config.checkpoint_every == 0 || n == config.episodes)
        {
            let learner = state.learner.to_json().map_err(learner_err)?;
            Checkpoint::new(
                identity.clone(),
                learner,
                state.run.clone(),
                state.selector.clone(),
            )?
            .save(p)?;
        }
    }
    state.finish(model, &config.env)
}

/// Trains one seed with an explicit [`LearnerSpec`] (no checkpoints); `config.preset`
/// only labels the run. The tuning entry point: [`train_seed`] is this with the preset's
/// spec.
pub fn train_spec(
    model: &Model,
    spec: &LearnerSpec,
    config: &TrainConfig,
    seed: u64,
) -> Result<SeedRun, ExperimentError> {
    let mut state = TrainingState::new(model, spec, config, seed, None)?;
    while state.run.episodes.len() < config.episodes {
        state.episode(model, config)?;
    }
    state.finish(model, &config.env)
}

/// A training run in progress: learner, environment, history and selection.
struct TrainingState {
    learner: ActorCritic<4>,
    env: WalkerEnv,
    run: SeedRun,
    selector: Option<Selector<4>>,
    failures_before: usize,
    evaluation: EvaluationConfig,
    trust_region: Option<TrustRegion<4>>,
}

impl TrainingState {
    fn new(
        model: &Model,
        spec: &LearnerSpec,
        config: &TrainConfig,
        seed: u64,
        resumed: Option<(ActorCritic<4>, SeedRun, Option<Selector<4>>)>,
    ) -> Result<Self, ExperimentError> {
        let env_config = WalkerEnvConfig {
            regularity: spec.regularity,
            ..config.env
        };
        spec.evaluation.check()?;
        let env = WalkerEnv::new(model.clone(), env_config)?;
        let fresh_selector = || {
            spec.selection
                .map(Selector::new)
                .transpose()
                .map_err(learner_err)
        };
        let (learner, run, selector) = match resumed {
            Some(r) => r,
            None => (
                ActorCritic::from_config(spec.learner.clone(), seed).map_err(learner_err)?,
                SeedRun {
                    seed,
                    preset: config.preset,
                    episodes: Vec::with_capacity(config.episodes),
                    numerical_failures: 0,
                    returned: [0.0; 4],
                    returned_episode: None,
                    evaluations: Vec::new(),
                    restarts: 0,
                    unpolished: None,
                    simulated_steps: SimulatedSteps::default(),
                },
                fresh_selector()?,
            ),
        };
        Ok(TrainingState {
            learner,
            env,
            // A resumed run counts its numerical failures on from the checkpoint's.
            failures_before: run.numerical_failures,
            run,
            selector,
            evaluation: spec.evaluation,
            trust_region: spec.trust_region,
        })
    }

    /// One learning episode, then the evaluation and restart if due.
    fn episode(&mut self, model: &Model, config: &TrainConfig) -> Result<(), ExperimentError> {
        let index = self.run.episodes.len();
        let stat = run_one_episode(&mut self.learner, &mut self.env, index)?;
        self.run.simulated_steps.learning += stat.steps as u64 + u64::from(stat.failed);
        self.run.episodes.push(stat);
        self.run.numerical_failures = self.failures_before + self.env.numerical_failures();
        let done = self.run.episodes.len() as u64;
        if let Some(sel) = self.selector.as_mut()
            && sel.due(done)
        {
            let mean = self.learner.mean_action();
            let best = sel.best().map(|b| b.score);
            let mut score =
                score_controller_with(model, &config.env, &self.evaluation, mean, best)?;
            score.episode = done as usize;
            self.run.simulated_steps.evaluation += score.simulated_steps;
            let improved = sel.offer(Candidate {
                episode: done,
                mean,
                score: score.score,
            });
            self.run.evaluations.push(score);
            if let Some(region) = &self.trust_region {
                region
                    .apply(&mut self.learner, sel.best(), improved, done)
                    .map_err(learner_err)?;
                // τ̄ after the episode is the mean after the whole end-of-episode update.
                if let Some(last) = self.run.episodes.last_mut() {
                    last.mean = self.learner.mean_action();
                }
            }
            if let Some(from) = sel.should_restart(done) {
                self.learner.restart();
                if let Some(mean) = from {
                    self.learner.set_mean(mean).map_err(learner_err)?;
                }
                sel.restarted(done);
                self.run.restarts += 1;
            }
        }
        Ok(())
    }

    /// The returned controller: the best evaluated τ̄ (polished if the spec says so), else
    /// the final τ̄.
    fn finish(mut self, model: &Model, env: &WalkerEnvConfig) -> Result<SeedRun, ExperimentError> {
        match self.selector.as_ref().and_then(|s| s.best()) {
            Some(best) => {
                self.run.returned = best.mean;
                self.run.returned_episode = Some(best.episode as usize);
                let iterations = self.evaluation.polish_iterations;
                if iterations > 0 {
                    let polished = crate::baselines::polish(model, env, best.mean, iterations)?;
                    if polished != best.mean {
                        self.run.unpolished = Some(best.mean);
                        self.run.returned = polished;
                    }
                }
            }
            None => {
                self.run.returned = self.learner.mean_action();
                self.run.returned_episode = None;
            }
        }
        Ok(self.run)
    }
}

/// One deterministic evaluation of a controller τ̄ (see [`score_controller`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerScore {
    /// Episodes completed when it was evaluated (0 outside training).
    pub episode: usize,
    /// Steps walked undisturbed from (θˢ, ωˢ), cap [`EVALUATION_CAP`].
    pub steps: usize,
    /// Steps walked with the card's pushes on steps 10, 20, … ([`EvaluationConfig::push_count`]
    /// of them; only evaluated when the undisturbed walk reaches the cap).
    pub pushed_steps: Option<usize>,
    /// Mean recovery cost over the pushes: the steps until θ_n is back on the undisturbed
    /// walk's attractor ([`walks::recovery_steps`]), [`RECOVERY_CAP`] for a push not
    /// recovered (only when the pushed walk was run).
    pub recovery_cost: Option<f64>,
    /// Spectral radius of the gait ([`crate::stability::gait_of`]; only when the pushed
    /// walk was run; `None` then means no gait was found).
    pub spectral_radius: Option<f64>,
    /// The score: steps, + w_push·pushed_steps/pushed_cap (pushed_cap = 10 + 10·pushes), +
    /// w_rec·(cap_r − cost)/(cap_r − 1) with cap_r = [`RECOVERY_CAP`], +
    /// w_ρ·clamp((1 − ρ)/(1 − ρ_s), 0, 1) (no gait, or not computed: 0), with the weights
    /// and ρ_s of the [`EvaluationConfig`] ([`score_controller`]: its default, the
    /// constants below). The three weights sum to less than 1, so walking one step further
    /// always outranks them.
    pub score: f64,
    /// Walker steps this evaluation simulated (walks, fixed-point search, Jacobians).
    #[serde(default)]
    pub simulated_steps: u64,
    /// Mean over the pushes of [`walks::recovery_deviation`] \[rad\] (only when the
    /// pushed walk was run and the score weighs it; a push the walk does not survive
    /// counts [`DEVIATION_CAP`]).
    #[serde(default)]
    pub recovery_deviation: Option<f64>,
}

/// Recovery deviation of a push the pushed walk does not survive \[rad\].
pub const DEVIATION_CAP: f64 = 1.0;
/// Deviation at which the deviation term of the score is half its weight \[rad\].
pub const DEVIATION_SCALE: f64 = 0.05;

/// Pushes of the default evaluation's disturbed walk (the card's push, §7, on these
/// steps; the stable preset uses four, [`EvaluationConfig::stable`]).
pub const EVALUATION_PUSHES: [usize; 2] = [10, 20];
/// Step cap of the default evaluation's pushed walk (10 steps after the last push: a push
/// not recovered by then costs [`RECOVERY_CAP`] anyway).
pub const PUSHED_CAP: usize = 30;
/// Spectral radius at and below which the score's stability term is full (smaller radii
/// are not preferred further: recovery then decides).
pub const SATURATING_RADIUS: f64 = 0.5;
/// Score weight of surviving the pushes.
pub const SCORE_PUSHED: f64 = 0.2;
/// Score weight of a fast recovery (the largest: it is the paper's measure of stability).
pub const SCORE_RECOVERY: f64 = 0.5;
/// Score weight of a small spectral radius.
pub const SCORE_RADIUS: f64 = 0.29;
/// Recovery cost of a push that is not recovered.
pub const RECOVERY_CAP: f64 = 10.0;

/// Scores τ̄ for the selection (higher is better): walking the cap first, then surviving
/// the card's pushes, then recovering from them quickly (what the paper's Table 3
/// measures) and a small spectral radius of the gait (period 1, or 2 past a flip). The
/// spectral radius guards against a gait whose θ_n wanders over a wide set (period 4,
/// chaotic): the recovery test counts it as back as soon as θ_n is near any value of
/// that set.
///
/// The spectral radius (the expensive part: a Newton solve) is only computed when the
/// candidate could still beat `best`, the best score so far; otherwise the score leaves
/// its term out (it stays below `best` either way, so the selection is the same).
pub fn score_controller(
    model: &Model,
    env: &WalkerEnvConfig,
    mean: [f64; 4],
    best: Option<f64>,
) -> Result<ControllerScore, ExperimentError> {
    score_controller_with(model, env, &EvaluationConfig::default(), mean, best)
}

/// [`score_controller`] with explicit weights (the spec's [`EvaluationConfig`]).
pub fn score_controller_with(
    model: &Model,
    env: &WalkerEnvConfig,
    weights: &EvaluationConfig,
    mean: [f64; 4],
    best: Option<f64>,
) -> Result<ControllerScore, ExperimentError> {
    // The pushed walk is the undisturbed one up to the first push: it continues from a
    // copy of the undisturbed episode at that step instead of walking it twice.
    weights.check()?;
    let pushes: Vec<usize> = (1..=weights.push_count).map(|i| 10 * i).collect();
    let pushed_cap = 10 * weights.push_count + 10;
    let tau = ControlVector::from_array(mean)?;
    let mut undisturbed = WalkingEpisode::new(model.clone(), env.theta0, env.omega0)?;
    undisturbed.walk(tau, pushes[0])?;
    let branch = undisturbed.clone();
    let steady = undisturbed.walk(tau, EVALUATION_CAP)?;
    let steps = steady.steps_walked;
    let mut score = ControllerScore {
        episode: 0,
        steps,
        pushed_steps: None,
        recovery_cost: None,
        spectral_radius: None,
        score: steps as f64,
        simulated_steps: steps_simulated(&steady),
        recovery_deviation: None,
    };
    if steps < EVALUATION_CAP {
        return Ok(score);
    }
    let pushed = branch
        .with_disturbances(DisturbanceSchedule::on_steps(pushes.iter().copied()))?
        .walk(tau, pushed_cap)?;
    // The branch shares the undisturbed walk's first steps (counted above).
    score.simulated_steps += steps_simulated(&pushed) - pushes[0] as u64;
    let attractor: Vec<f64> = steady
        .steps
        .iter()
        .filter(|p| p.n >= walks::STEADY_FROM)
        .map(|p| p.theta)
        .collect();
    let costs: Vec<f64> = pushes
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let next = pushes.get(i + 1).copied().unwrap_or(usize::MAX);
            walks::recovery_steps(&pushed.steps, k, next, &attractor)
                .map_or(RECOVERY_CAP, |m| (m as f64).min(RECOVERY_CAP))
        })
        .collect();
    let cost = costs.iter().sum::<f64>() / costs.len() as f64;
    score.pushed_steps = Some(pushed.steps_walked);
    score.recovery_cost = Some(cost);
    if weights.deviation_weight > 0.0 {
        let deviation = mean_deviation(&pushed.steps, &pushes, pushed_cap, &attractor);
        score.recovery_deviation = Some(deviation);
        score.score += weights.deviation_weight * DEVIATION_SCALE / (DEVIATION_SCALE + deviation);
    }
    score.score += weights.pushed_weight * pushed.steps_walked as f64 / pushed_cap as f64
        + weights.recovery_weight * (RECOVERY_CAP - cost) / (RECOVERY_CAP - 1.0);
    // The spectral radius (a Newton solve: the expensive part) only when it can count.
    if weights.radius_weight == 0.0
        || best.is_some_and(|b| score.score + weights.radius_weight <= b)
    {
        return Ok(score);
    }
    // Newton starts from the undisturbed walk's last heel strike: it has settled on the
    // gait, so no warm-up walks are needed.
    let counter = StepCounter::new();
    let map =
        gait_analysis::StrideMap::new(model.clone(), gait_analysis::Control::Intermittent(tau))
            .counting(counter.clone());
    let guess = gait_analysis::section::encode(model, &undisturbed.run().state)
        .map_err(crate::analysis::analysis_error)?;
    let rho = gait_analysis::gait_from_guess(&map, &guess)
        .map_err(crate::analysis::analysis_error)?
        .map(|g| g.spectral_radius);
    score.simulated_steps += counter.get();
    score.spectral_radius = rho;
    score.score += weights.radius_weight
        * rho.map_or(0.0, |r| {
            ((1.0 - r) / (1.0 - weights.saturating_radius)).clamp(0.0, 1.0)
        });
    Ok(score)
}

/// Mean over `pushes` of the recovery deviation, [`DEVIATION_CAP`] for a push whose
/// window (to the next push, or to `cap`) the walk does not complete.
fn mean_deviation(
    steps: &[qpdw_control::StepPoint],
    pushes: &[usize],
    cap: usize,
    attractor: &[f64],
) -> f64 {
    let walked = steps.last().map_or(0, |p| p.n);
    let per: Vec<f64> = pushes
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let next = pushes.get(i + 1).copied().unwrap_or(cap);
            if walked < next {
                return DEVIATION_CAP;
            }
            walks::recovery_deviation(steps, k, next, attractor)
                .map_or(DEVIATION_CAP, |d| d.min(DEVIATION_CAP))
        })
        .collect();
    per.iter().sum::<f64>() / per.len().max(1) as f64
}

fn run_one_episode(
    learner: &mut ActorCritic<4>,
    env: &mut WalkerEnv,
    index: usize,
) -> Result<EpisodeStat, ExperimentError> {
    let record = learner
        .run_episode(env, Some(env.config().max_steps))
        .map_err(learner_err)?;
    let summary = env
        .episode()
        .map(|e| e.summary())
        .ok_or_else(|| learner_err(crate::LearnerError::NoEpisode))?;
    Ok(EpisodeStat {
        episode: index,
        steps: summary.steps_walked,
        total_reward: record.total_reward,
        distance: summary.distance,
        stumbles: summary.stumbles,
        failed: matches!(record.end, pg_rl::EpisodeEnd::Terminated),
        mean: record.mean,
        sigma: record.sigma,
    })
}

/// Trains every seed of `seeds` in parallel. Each seed is independent and the results
/// are collected in seed order, so they are identical for any thread count.
pub fn train_many(
    model: &Model,
    config: &TrainConfig,
    seeds: &[u64],
    checkpoint_dir: Option<&Path>,
    on_episode: &(dyn Fn() + Sync),
) -> Result<Vec<SeedRun>, ExperimentError> {
    crate::limits::train(seeds.len(), config.episodes, config.checkpoint_every, 1)?;
    seeds
        .par_iter()
        .map(|&s| train_seed(model, config, s, checkpoint_dir, on_episode))
        .collect()
}

/// Trains every seed with an explicit [`LearnerSpec`] ([`train_spec`]) in parallel, in
/// seed order (identical for any thread count): the tuning entry point.
pub fn train_spec_many(
    model: &Model,
    spec: &LearnerSpec,
    config: &TrainConfig,
    seeds: &[u64],
) -> Result<Vec<SeedRun>, ExperimentError> {
    crate::limits::train(seeds.len(), config.episodes, 0, 1)?;
    seeds
        .par_iter()
        .map(|&s| train_spec(model, spec, config, s))
        .collect()
}

/// The knee-free model of the learning experiments.
pub fn knee_free(params: &ModelParams) -> Result<Model, ExperimentError> {
    Ok(params.check(Variant::KneeFree)?)
}

/// Deterministic evaluation of a τ̄: steps walked (cap `max_steps`) from the
/// environment's initial condition.
pub fn evaluate(
    model: &Model,
    env: &WalkerEnvConfig,
    mean: [f64; 4],
    max_steps: usize,
) -> Result<qpdw_control::WalkSummary, ExperimentError> {
    let tau = ControlVector::from_array(mean)?;
    Ok(walk(
        model.clone(),
        env.theta0,
        env.omega0,
        tau,
        max_steps,
        DisturbanceSchedule::none(),
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Invalid weights are typed errors naming the field; the presets' weights pass.
    #[test]
    fn evaluation_weights_are_checked() {
        assert!(EvaluationConfig::default().check().is_ok());
        assert!(EvaluationConfig::stable().check().is_ok());
        let too_heavy = EvaluationConfig {
            recovery_weight: 0.8,
            ..EvaluationConfig::default()
        };
        assert!(matches!(
            too_heavy.check(),
            Err(ExperimentError::Config {
                field: "evaluation.radius_weight",
                ..
            })
        ));
        let negative = EvaluationConfig {
            pushed_weight: -0.1,
            ..EvaluationConfig::default()
        };
        assert!(matches!(
            negative.check(),
            Err(ExperimentError::Config {
                field: "evaluation.pushed_weight",
                ..
            })
        ));
        let pushes = EvaluationConfig {
            push_count: 5,
            ..EvaluationConfig::default()
        };
        assert!(matches!(
            pushes.check(),
            Err(ExperimentError::Config {
                field: "evaluation.push_count",
                ..
            })
        ));
    }

    /// The stable preset's score of the card's stable example gait: walks the cap, so it
    /// scores in (50, 51), with a recovery cost and spectral radius computed; bitwise
    /// repeatable; a falling controller scores exactly its steps.
    #[test]
    fn stable_score_orders_walking_first_and_is_repeatable() {
        let model = knee_free(&ModelParams::default()).unwrap();
        let env = WalkerEnvConfig {
            omega0: 65f64.to_radians(),
            ..WalkerEnvConfig::default()
        };
        let w = EvaluationConfig::stable();
        let s = score_controller_with(&model, &env, &w, [0.9, 0.2, 0.9, 0.5], None).unwrap();
        assert_eq!(s.steps, EVALUATION_CAP);
        assert!(s.score > 50.0 && s.score < 51.0, "{s:?}");
        assert!(s.recovery_cost.is_some() && s.spectral_radius.is_some());
        let again = score_controller_with(&model, &env, &w, [0.9, 0.2, 0.9, 0.5], None).unwrap();
        assert_eq!(s.score.to_bits(), again.score.to_bits());
        let passive = score_controller_with(&model, &env, &w, [0.0; 4], None).unwrap();
        assert!(passive.steps < EVALUATION_CAP);
        assert_eq!(passive.score, passive.steps as f64);
    }

    /// The polish never returns a controller with a larger spectral radius, and it still
    /// walks the cap; a controller that does not walk is returned unchanged.
    #[test]
    fn polish_keeps_walking_and_does_not_raise_the_radius() {
        let model = knee_free(&ModelParams::default()).unwrap();
        let env = WalkerEnvConfig {
            omega0: 65f64.to_radians(),
            ..WalkerEnvConfig::default()
        };
        let start = [0.9, 0.2, 0.9, 0.5];
        let rho = |t: [f64; 4]| {
            crate::stability::gait_of(&model, t)
                .unwrap()
                .map(|g| g.spectral_radius)
        };
        let polished = crate::baselines::polish(&model, &env, start, 4).unwrap();
        assert_eq!(
            evaluate(&model, &env, polished, EVALUATION_CAP)
                .unwrap()
                .steps_walked,
            EVALUATION_CAP
        );
        if let (Some(after), Some(before)) = (rho(polished), rho(start)) {
            assert!(after <= before, "{after} > {before}");
        }
        assert_eq!(
            crate::baselines::polish(&model, &env, [0.0; 4], 4).unwrap(),
            [0.0; 4]
        );
    }
}
