//! The command line's argument types (clap) and their conversions to the library's
//! values: the global options, one struct or variant per subcommand, and the `--tau`,
//! `--variant`, `--accuracy` and start arguments read as the library's types.

use std::path::PathBuf;

use anyhow::{Result, bail};
use biped_dynamics::{Accuracy, FullState, Variant};
use clap::{Parser, Subcommand, ValueEnum};
use qpdw_control::ControlVector;
use qpdw_experiments::commands::TauChoice;
use qpdw_experiments::limits;
use qpdw_experiments::simulate::Start;

#[derive(Parser, Debug)]
#[command(
    name = "qpdw",
    version,
    about = "Quasi-passive dynamic walking: the experiments of Shibata et al. (2007) on the exact hybrid walker of the model specification (docs/model.md)"
)]
pub(crate) struct Cli {
    /// Physical parameters (model specification §10 JSON); missing fields keep the defaults.
    #[arg(long, global = true, value_name = "FILE.json")]
    pub(crate) params: Option<PathBuf>,
    /// Seed (the first seed of multi-seed runs).
    #[arg(long, global = true, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Output directory for JSON, CSV and SVG results.
    #[arg(long, global = true, default_value = "out")]
    pub(crate) out: PathBuf,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    pub(crate) threads: Option<usize>,
    /// No progress bars.
    #[arg(long, global = true)]
    pub(crate) quiet: bool,
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum VariantArg {
    /// Knee-locked (stage 1).
    Locked,
    /// Knee-free (stage 2).
    Free,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum AccuracyArg {
    /// The model's accuracy (every observable to 1e-6, events to 1e-12).
    Default,
    /// Faster, for learning: rtol 1e-7, not held to the model's event accuracy.
    Training,
}

impl VariantArg {
    pub(crate) fn variant(self) -> Variant {
        match self {
            VariantArg::Locked => Variant::KneeLocked,
            VariantArg::Free => Variant::KneeFree,
        }
    }
}

impl AccuracyArg {
    pub(crate) fn accuracy(self) -> Accuracy {
        match self {
            AccuracyArg::Default => Accuracy::Default,
            AccuracyArg::Training => Accuracy::Training,
        }
    }
}

#[derive(clap::Args, Debug, Clone)]
pub(crate) struct GaitArgs {
    /// Control vector τ = amp,dur,flex,ext (default: train the stable learner for
    /// 500 episodes with --seed and use the controller it returns).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub(crate) tau: Option<Vec<f64>>,
}

/// `qpdw animate`: what to walk and how to play it.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct AnimateArgs {
    /// Control vector amp,dur,flex,ext (knee-free default: the learned τ̄ as for `gait`;
    /// knee-locked default: 0).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub(crate) tau: Option<Vec<f64>>,
    /// Model variant.
    #[arg(long, value_enum, default_value = "free")]
    pub(crate) variant: VariantArg,
    /// Initial inter-thigh angle θ \[rad\] (default: stage 1's θ = π/6).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) theta: Option<f64>,
    /// Initial angular velocity ω \[rad/s\] (default: stage 1's ωˢ).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: Option<f64>,
    /// Steps pushed by the paper's disturbance.
    #[arg(long, value_delimiter = ',')]
    pub(crate) disturb_steps: Vec<usize>,
    /// Step cap.
    #[arg(long, default_value_t = 50)]
    pub(crate) max_steps: usize,
    /// Playback speed, 0.1 to 2 (1 = real time).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub(crate) speed: f64,
    /// Frames per second sampled from the integrator's dense output (1 to 1000; at most
    /// 500 000 frames for the longest walk of the step cap, 3 s a step).
    #[arg(long, default_value_t = 60.0, allow_hyphen_values = true)]
    pub(crate) fps: f64,
    /// Caption (default: names the variant).
    #[arg(long)]
    pub(crate) title: Option<String>,
}

/// `qpdw energy-front`: slopes, energy weights, seeds, episodes.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct EnergyFrontArgs {
    /// Slopes ε \[rad\] (default 0.03,0; level ground takes the start rule of
    /// docs/model.md §8).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub(crate) slopes: Option<Vec<f64>>,
    /// Energy weights of the evaluation (0: the stable preset; default 0 and the
    /// efficient preset's).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub(crate) weights: Option<Vec<f64>>,
    /// Number of seeds (seeds are --seed, --seed + 1, ...).
    #[arg(long, default_value_t = 16)]
    pub(crate) seeds: usize,
    /// Episodes per seed.
    #[arg(long, default_value_t = 500)]
    pub(crate) episodes: usize,
    /// Nelder–Mead iterations per start of the constrained optimum.
    #[arg(long, default_value_t = 60)]
    pub(crate) optimum_iterations: usize,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub(crate) json: bool,
}

/// `qpdw adapt`: the walker changes during learning (issue 31); or, with --slopes, the
/// learner from scratch on other slopes.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct AdaptArgs {
    /// Scenarios (default all: steeper, level, heavy-shanks, ramp-to-level).
    #[arg(long, value_delimiter = ',')]
    pub(crate) scenarios: Option<Vec<String>>,
    /// Number of seeds (seeds are --seed, --seed + 1, ...).
    #[arg(long, default_value_t = 16)]
    pub(crate) seeds: usize,
    /// First episode (0-based) on the changed walker.
    #[arg(long, default_value_t = 500)]
    pub(crate) change_episode: usize,
    /// Episodes on the new walker (after a ramp's end), and the fresh learner's budget.
    #[arg(long, default_value_t = 300)]
    pub(crate) after: usize,
    /// Episodes of the ramp-to-level scenario's ramp.
    #[arg(long, default_value_t = 500)]
    pub(crate) ramp_episodes: usize,
    /// Learner preset (default: the one that notices a changed walker).
    #[arg(long, default_value = "adaptive")]
    pub(crate) preset: String,
    /// A learner option laid over the preset's spec, `key=value` with a dotted path
    /// (`learner.alpha_p=0.2`, `trust_region.reopen=true`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(crate) sets: Vec<String>,
    /// Instead of the scenarios: the learner from scratch on these slopes \[rad\]
    /// (item 5: e.g. 0,0.015,0.045,0.06), --episodes each.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub(crate) slopes: Option<Vec<f64>>,
    /// Episodes per seed of --slopes.
    #[arg(long, default_value_t = 500)]
    pub(crate) episodes: usize,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub(crate) json: bool,
}

/// `qpdw train`: which learner, how many seeds and episodes, checkpoints, output.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct TrainArgs {
    /// Learner preset (default: `adaptive`, the one that notices a changed walker).
    #[arg(long, default_value = "adaptive")]
    pub(crate) preset: String,
    /// Number of seeds (seeds are --seed, --seed + 1, ...).
    #[arg(long, default_value_t = 16)]
    pub(crate) seeds: usize,
    /// Episodes per seed.
    #[arg(long, default_value_t = 1000)]
    pub(crate) episodes: usize,
    /// Checkpoint every N episodes (atomic writes under OUT/checkpoints).
    #[arg(long, default_value_t = 50)]
    pub(crate) checkpoint_every: usize,
    /// Continue from existing checkpoints (results identical to an uninterrupted run).
    #[arg(long)]
    pub(crate) resume: bool,
    /// Discard existing checkpoints of this preset and these seeds and start afresh.
    #[arg(long, conflicts_with = "resume")]
    pub(crate) force: bool,
    /// Print one JSON object on stdout: preset, episodes and per seed the returned
    /// τ, first 20-step episode, deterministic steps (cap 50) and spectral radius.
    #[arg(long)]
    pub(crate) json: bool,
    /// Simulator accuracy of the learning episodes (evaluations of τ̄ keep the default).
    #[arg(long, value_enum, default_value = "default")]
    pub(crate) accuracy: AccuracyArg,
    /// The walker by episode: a JSON file `{"phases": [{"from_episode": 500, "params":
    /// {"slope": 0.06}}, ...]}` (0-based episodes; each phase's params, in the --params
    /// shape, laid over --params from that episode on; `{"ramp": {...}}` entries change
    /// it linearly). Part of the run's identity: --resume needs the same file.
    #[arg(long, value_name = "FILE")]
    pub(crate) schedule: Option<PathBuf>,
    /// Start every seed's learner from this checkpoint (τ̄, σ, critic; not its history,
    /// selection or episode count; the generator seeded from the new seed), under this
    /// run's parameters and preset. Recorded in the output and in the run's identity.
    #[arg(long, value_name = "CHECKPOINT")]
    pub(crate) init_from: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
    /// Stage 1 (§2.1): knee-locked scan of ω from 0 to π at θ = π/6.
    Stage1,
    /// The passive knee walker (§4.1): τ = 0 from (θˢ, ωˢ); Fig. 6 and 7.
    Passive,
    /// Learning (§4.2): train seeds in parallel; Fig. 8.
    Train(TrainArgs),
    /// The learned gait (§4.2): 50 deterministic steps; Fig. 9 and 10.
    Gait(GaitArgs),
    /// Energy (§4.3): c_mt of the learned gait.
    Energy(GaitArgs),
    /// Slopes (§4.4): the learned gait on ε = 0.02…0.05 and a sweep; Fig. 11.
    Slopes(GaitArgs),
    /// Disturbance (§4.4): hip pushes; Fig. 12 and 15.
    Disturbance {
        #[command(flatten)]
        gait: GaitArgs,
        /// Pushed steps.
        #[arg(long, value_delimiter = ',', default_value = "10,20,30,40")]
        steps: Vec<usize>,
        /// Print the run as one JSON object on stdout (the attractor of the undisturbed
        /// walk, the recovery per push: null when that walk is not periodic).
        #[arg(long)]
        json: bool,
    },
    /// Fig. 3: the reward landscape of eq. (8).
    Reward,
    /// Energy-efficient walking (the paper's future work): the `efficient` learner
    /// (and `stable`, weight 0) on each slope, c_mt against speed of the final τ̄, and
    /// the model-based constrained optimum; energy_front.svg.
    EnergyFront(EnergyFrontArgs),
    /// Adaptation (issue 31): the walker changes at an episode (steeper, level, heavier
    /// shanks, a ramp to level); per scenario the seeds whose policy walks again on a
    /// stable gait, and the episodes to walk again against a fresh learner; adapt.svg.
    /// With --slopes: the learner from scratch on each slope.
    Adapt(AdaptArgs),
    /// What the walk settles on (periodic of period p ≤ 16, aperiodic: chaotic or
    /// quasi-periodic, or unsettled) and, for a periodic walk, the period-p fixed point
    /// of the step-to-step map with its Floquet multipliers: the passive knee-locked
    /// walker (--variant locked) or the knee-free closed loop with a fixed τ.
    LimitCycle {
        /// Model variant.
        #[arg(long, value_enum, default_value = "free")]
        variant: VariantArg,
        /// Control vector amp,dur,flex,ext (knee-free; default: the learned τ̄ as for `gait`).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        tau: Option<Vec<f64>>,
        /// Print limit_cycle.json's object on stdout instead of the summary line.
        #[arg(long)]
        json: bool,
    },
    /// Continuation of the fixed point in the slope, period doublings and the
    /// bifurcation diagram (default: the passive knee-locked walker; with --tau the
    /// knee-free closed loop).
    Continuation {
        /// Control vector amp,dur,flex,ext for the knee-free closed loop.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        tau: Option<Vec<f64>>,
        /// Highest slope of the upward continuation \[rad\].
        #[arg(long, default_value_t = 0.08, allow_hyphen_values = true)]
        to: f64,
    },
    /// Basin of attraction of the closed-loop gait on a (θ, ω) grid of initial conditions.
    Basin {
        /// Control vector amp,dur,flex,ext (default 1.0,0.2,0.9,0.5).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        tau: Option<Vec<f64>>,
        /// Grid points per axis.
        #[arg(long, default_value_t = 100)]
        n: usize,
        /// Step cap per start.
        #[arg(long, default_value_t = 20)]
        max_steps: usize,
    },
    /// One run; with --json prints one JSON object (the scripting interface).
    Simulate {
        /// Model variant.
        #[arg(long, value_enum)]
        variant: VariantArg,
        /// Initial inter-thigh angle θ \[rad\] (the model §5 start, κ_min = 0).
        #[arg(
            long,
            allow_hyphen_values = true,
            required_unless_present = "state",
            requires = "omega",
            conflicts_with = "state"
        )]
        theta: Option<f64>,
        /// Initial angular velocity ω \[rad/s\].
        #[arg(
            long,
            allow_hyphen_values = true,
            requires = "theta",
            conflicts_with = "state"
        )]
        omega: Option<f64>,
        /// Full-state start instead of (θ, ω) (model §5; needed when κ_min ≠ 0):
        /// φ1,φ2,φ3,φ4,φ̇1,φ̇2,φ̇3,φ̇4 = stance thigh, stance shank, swing thigh, swing
        /// shank angles \[rad\] (model §3 convention) and their rates \[rad/s\].
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            value_name = "PHI1,..,PHI4,RATE1,..,RATE4"
        )]
        state: Option<Vec<f64>>,
        /// Slope ε \[rad\] (default: the parameter file's, else 0.03).
        #[arg(long, allow_hyphen_values = true)]
        slope: Option<f64>,
        /// Control vector amp,dur,flex,ext (default 0).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        tau: Option<Vec<f64>>,
        /// Step cap.
        #[arg(long, default_value_t = 50)]
        max_steps: usize,
        /// Steps pushed by the paper's disturbance.
        #[arg(long, value_delimiter = ',')]
        disturb_steps: Vec<usize>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Simulator accuracy.
        #[arg(long, value_enum, default_value = "default")]
        accuracy: AccuracyArg,
    },
    /// Animated SVG or single-file HTML viewer of one walk: --out FILE.svg|FILE.html
    /// (with a directory, both OUT/animation.svg and OUT/animation.html).
    Animate(AnimateArgs),
    /// Everything: writes DIR/results.md, DIR/figures, DIR/data (DIR = docs by default).
    Report {
        /// Output root.
        #[arg(long, default_value = "docs")]
        dir: PathBuf,
        /// Seeds per preset.
        #[arg(long, default_value_t = 16)]
        seeds: usize,
        /// Episodes per seed.
        #[arg(long, default_value_t = 1000)]
        episodes: usize,
        /// Presets to compare (comma-separated; the default preset `adaptive` gives the
        /// learned gait, else the last).
        #[arg(long, value_delimiter = ',')]
        presets: Option<Vec<String>>,
        /// Leave out the adaptation section (issue 31).
        #[arg(long)]
        no_adaptation: bool,
        /// Run the adaptation section on the tuning seeds only (by default it runs on the
        /// held-out seeds too, which doubles its cost).
        #[arg(long, conflicts_with = "no_adaptation")]
        no_adaptation_held_out: bool,
    },
}

pub(crate) fn tau_of(v: &[f64]) -> Result<ControlVector> {
    Ok(ControlVector::from_array(limits::tau(v)?)?)
}

/// `--tau` if given, else the controller learned on `seed` (see
/// [`qpdw_experiments::commands::learned_tau`]).
pub(crate) fn tau_choice(tau: Option<&[f64]>, seed: u64) -> Result<TauChoice> {
    Ok(match tau {
        Some(t) => TauChoice::Given(tau_of(t)?),
        None => TauChoice::Learned { seed },
    })
}

/// The start `simulate` was given: `--state`, or `--theta` and `--omega`.
pub(crate) fn start_of(
    theta: Option<f64>,
    omega: Option<f64>,
    state: Option<&[f64]>,
) -> Result<Start> {
    match (theta, omega, state) {
        (_, _, Some(v)) => {
            let a: [f64; 8] = v.try_into().map_err(|_| {
                anyhow::anyhow!("--state needs 8 comma-separated numbers (4 angles, 4 rates)")
            })?;
            Ok(Start::Full(FullState::from_array(a)))
        }
        (Some(theta), Some(omega), None) => {
            if !theta.is_finite() || !omega.is_finite() {
                bail!("--theta and --omega must be finite numbers");
            }
            Ok(Start::ThetaOmega { theta, omega })
        }
        _ => bail!("give either --theta and --omega, or --state"),
    }
}
