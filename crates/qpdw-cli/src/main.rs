//! `qpdw`: every experiment of Shibata et al. (2007) on the model's walker, from the
//! command line. `qpdw report` runs them all and writes docs/results.md.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use biped_dynamics::{Accuracy, FullState, ModelParams, Variant};
use clap::{Parser, Subcommand, ValueEnum};
use qpdw_control::ControlVector;
use qpdw_experiments::analysis::{BasinRunSettings, ContinuationRunSettings, GaitSpec};
use qpdw_experiments::commands::{self, ChosenTau, TauChoice};
use qpdw_experiments::figures::Outputs;
use qpdw_experiments::learning::Preset;
use qpdw_experiments::report::{self, ReportConfig};
use qpdw_experiments::simulate::{self, Start};
use qpdw_experiments::{io, limits, message, walks};

#[derive(Parser, Debug)]
#[command(
    name = "qpdw",
    version,
    about = "Quasi-passive dynamic walking: the experiments of Shibata et al. (2007) on the exact hybrid walker of the model specification (docs/model.md)"
)]
struct Cli {
    /// Physical parameters (model specification §10 JSON); missing fields keep the defaults.
    #[arg(long, global = true, value_name = "FILE.json")]
    params: Option<PathBuf>,
    /// Seed (the first seed of multi-seed runs).
    #[arg(long, global = true, default_value_t = 0)]
    seed: u64,
    /// Output directory for JSON, CSV and SVG results.
    #[arg(long, global = true, default_value = "out")]
    out: PathBuf,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// No progress bars.
    #[arg(long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum VariantArg {
    /// Knee-locked (stage 1).
    Locked,
    /// Knee-free (stage 2).
    Free,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum AccuracyArg {
    /// The model's accuracy (every observable to 1e-6, events to 1e-12).
    Default,
    /// Faster, for learning: rtol 1e-7, not held to the model's event accuracy.
    Training,
}

impl VariantArg {
    fn variant(self) -> Variant {
        match self {
            VariantArg::Locked => Variant::KneeLocked,
            VariantArg::Free => Variant::KneeFree,
        }
    }
}

impl AccuracyArg {
    fn accuracy(self) -> Accuracy {
        match self {
            AccuracyArg::Default => Accuracy::Default,
            AccuracyArg::Training => Accuracy::Training,
        }
    }
}

#[derive(clap::Args, Debug, Clone)]
struct GaitArgs {
    /// Control vector τ = amp,dur,flex,ext (default: train the stable learner for
    /// 500 episodes with --seed and use the controller it returns).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    tau: Option<Vec<f64>>,
}

/// `qpdw animate`: what to walk and how to play it.
#[derive(clap::Args, Debug, Clone)]
struct AnimateArgs {
    /// Control vector amp,dur,flex,ext (knee-free default: the learned τ̄ as for `gait`;
    /// knee-locked default: 0).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    tau: Option<Vec<f64>>,
    /// Model variant.
    #[arg(long, value_enum, default_value = "free")]
    variant: VariantArg,
    /// Initial inter-thigh angle θ \[rad\] (default: stage 1's θ = π/6).
    #[arg(long, allow_hyphen_values = true)]
    theta: Option<f64>,
    /// Initial angular velocity ω \[rad/s\] (default: stage 1's ωˢ).
    #[arg(long, allow_hyphen_values = true)]
    omega: Option<f64>,
    /// Steps pushed by the paper's disturbance.
    #[arg(long, value_delimiter = ',')]
    disturb_steps: Vec<usize>,
    /// Step cap.
    #[arg(long, default_value_t = 50)]
    max_steps: usize,
    /// Playback speed, 0.1 to 2 (1 = real time).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    speed: f64,
    /// Frames per second sampled from the integrator's dense output (1 to 1000; at most
    /// 500 000 frames for the longest walk of the step cap, 3 s a step).
    #[arg(long, default_value_t = 60.0, allow_hyphen_values = true)]
    fps: f64,
    /// Caption (default: names the variant).
    #[arg(long)]
    title: Option<String>,
}

/// `qpdw train`: which learner, how many seeds and episodes, checkpoints, output.
#[derive(clap::Args, Debug, Clone)]
struct TrainArgs {
    /// Learner preset.
    #[arg(long, default_value = "stable")]
    preset: String,
    /// Number of seeds (seeds are --seed, --seed + 1, ...).
    #[arg(long, default_value_t = 16)]
    seeds: usize,
    /// Episodes per seed.
    #[arg(long, default_value_t = 1000)]
    episodes: usize,
    /// Checkpoint every N episodes (atomic writes under OUT/checkpoints).
    #[arg(long, default_value_t = 50)]
    checkpoint_every: usize,
    /// Continue from existing checkpoints (results identical to an uninterrupted run).
    #[arg(long)]
    resume: bool,
    /// Discard existing checkpoints of this preset and these seeds and start afresh.
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// Print one JSON object on stdout: preset, episodes and per seed the returned
    /// τ, first 20-step episode, deterministic steps (cap 50) and spectral radius.
    #[arg(long)]
    json: bool,
    /// Simulator accuracy of the learning episodes (evaluations of τ̄ keep the default).
    #[arg(long, value_enum, default_value = "default")]
    accuracy: AccuracyArg,
}

#[derive(Subcommand, Debug)]
enum Command {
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
        /// Presets to compare (comma-separated; the last gives the learned gait).
        #[arg(long, value_delimiter = ',')]
        presets: Option<Vec<String>>,
    },
}

/// Why a run failed: its own error (exit status 2) or the standard output (status 1).
enum Failure {
    /// A refusal or an error of the command.
    Run(anyhow::Error),
    /// Writing the command's output to stdout failed (a closed pipe, a full disk).
    Stdout(std::io::Error),
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Failure {
        Failure::Run(e.into())
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // Usage errors on one line too (help and version still print in full).
        Err(e) if e.use_stderr() => {
            say(&format!("{} (see --help)", usage_line(&e.to_string())));
            return ExitCode::from(2);
        }
        // Help and version: printed as clap prints them, but a failed stdout (a full
        // disk, a closed pipe) is an error, not exit 0.
        Err(e) => {
            use std::io::Write;
            let printed = stdout_open()
                .and_then(|()| e.print())
                .and_then(|()| std::io::stdout().flush());
            return match printed {
                Ok(()) => ExitCode::SUCCESS,
                Err(err) => {
                    say(&format!("error: cannot write the output to stdout: {err}"));
                    ExitCode::from(1)
                }
            };
        }
    };
    // A closed stdout is refused before any work: the standard library drops writes to
    // a closed descriptor without an error, and a file opened later would take its
    // number.
    if let Err(e) = stdout_open() {
        say(&format!("error: cannot write the output to stdout: {e}"));
        return ExitCode::from(1);
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Run(e)) => {
            say(&format!(
                "error: {}",
                qpdw_experiments::error_chain(e.as_ref())
            ));
            ExitCode::from(2)
        }
        Err(Failure::Stdout(e)) => {
            say(&format!("error: cannot write the output to stdout: {e}"));
            ExitCode::from(1)
        }
    }
}

/// One line on stderr, made safe for a terminal ([`message::for_terminal`]: bounded,
/// control characters escaped). A failing stderr is ignored: there is nowhere left to
/// report it.
fn say(text: &str) {
    use std::io::Write;
    let line = message::for_terminal(text);
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// clap's usage error as one line: the message and what it lists (a missing required
/// argument is named), without the usage block and tips.
fn usage_line(text: &str) -> String {
    let mut parts = Vec::new();
    for line in text.lines().map(str::trim) {
        if line.starts_with("Usage:") || line.starts_with("For more information") {
            break;
        }
        if !line.is_empty() && !line.starts_with("tip:") {
            parts.push(line);
        }
    }
    if parts.is_empty() {
        "error: invalid arguments".to_string()
    } else {
        parts.join(" ")
    }
}

/// Whether file descriptor 1 was closed when the process started (set by
/// [`STDOUT_AT_START`] before `main`).
static STDOUT_CLOSED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Records whether stdout is open, before the standard library's start-up code runs:
/// that code opens `/dev/null` on a closed standard descriptor, after which every
/// write to stdout "succeeds" and `qpdw simulate --json >&-` would exit 0 with its
/// output lost. A constructor in `.init_array` runs before `main` (ELF: Linux).
#[cfg(target_os = "linux")]
#[used]
#[unsafe(link_section = ".init_array")]
static STDOUT_AT_START: extern "C" fn() = {
    extern "C" fn check() {
        // SAFETY: descriptor 1 is only borrowed for the duplicate, which fails with
        // EBADF when it is closed; nothing else runs yet.
        let fd = unsafe { std::os::fd::BorrowedFd::borrow_raw(1) };
        if fd.try_clone_to_owned().is_err() {
            STDOUT_CLOSED.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }
    check
};

/// Whether stdout can take the output: refused when descriptor 1 was closed at start
/// (`EBADF`; see [`STDOUT_AT_START`]) or is closed now.
fn stdout_open() -> std::io::Result<()> {
    if STDOUT_CLOSED.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(std::io::Error::from_raw_os_error(9));
    }
    #[cfg(unix)]
    {
        use std::os::fd::AsFd;
        std::io::stdout().as_fd().try_clone_to_owned().map(drop)
    }
    #[cfg(not(unix))]
    Ok(())
}

/// Writes the command's whole output to stdout and flushes it.
fn write_stdout(text: &str) -> Result<(), Failure> {
    use std::io::Write;
    stdout_open().map_err(Failure::Stdout)?;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(Failure::Stdout)
}

/// The parameter file (bounded read, no repeated key, errors naming the file), or the
/// card's parameters.
fn load_params(cli: &Cli) -> Result<ModelParams> {
    let p = match &cli.params {
        Some(path) => {
            let text = io::read_json_text(path, biped_dynamics::params::MAX_PARAMS_FILE_BYTES)?;
            ModelParams::from_json_str(&text)
                .with_context(|| format!("parameter file {}", path.display()))?
        }
        None => ModelParams::default(),
    };
    p.validate(Variant::KneeFree)
        .or_else(|_| p.validate(Variant::KneeLocked))
        .with_context(|| match &cli.params {
            Some(path) => format!("invalid parameters in {}", path.display()),
            None => "invalid parameters".to_string(),
        })?;
    Ok(p)
}

fn tau_of(v: &[f64]) -> Result<ControlVector> {
    Ok(ControlVector::from_array(limits::tau(v)?)?)
}

/// `--tau` if given, else the controller learned on `seed` (see
/// [`commands::learned_tau`]).
fn tau_choice(tau: Option<&[f64]>, seed: u64) -> Result<TauChoice> {
    Ok(match tau {
        Some(t) => TauChoice::Given(tau_of(t)?),
        None => TauChoice::Learned { seed },
    })
}

/// Says on stderr which controller was learned (the walk's τ was not given).
fn note_learned(tau: &ChosenTau) {
    if let Some(seed) = tau.learned_seed {
        let m = tau.tau.to_array();
        say(&format!(
            "learned τ (stable, seed {seed}, {} episodes, returned controller) = {m:?}",
            commands::LEARNED_TAU_EPISODES
        ));
    }
}

/// Every size and number of the command line against its documented bound
/// ([`limits`]), before anything is read, computed or written.
fn validate_limits(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Train(a) => {
            limits::seed_range(cli.seed, a.seeds)?;
            limits::train(a.seeds, a.episodes, a.checkpoint_every, 1)?;
        }
        Command::Report {
            seeds,
            episodes,
            presets,
            ..
        } => {
            limits::seed_range(cli.seed, *seeds)?;
            let n = presets.as_ref().map_or(Preset::ALL.len(), Vec::len);
            limits::train(*seeds, *episodes, 0, n)?;
        }
        Command::Simulate {
            theta,
            omega,
            state,
            slope,
            max_steps,
            disturb_steps,
            ..
        } => {
            limits::simulate(theta.zip(*omega), *max_steps, disturb_steps)?;
            state.as_deref().map(limits::full_state).transpose()?;
            slope.map(limits::slope).transpose()?;
        }
        Command::Basin { n, max_steps, .. } => limits::basin(*n, *max_steps)?,
        Command::Continuation { to, .. } => {
            let settings = qpdw_experiments::analysis::ContinuationRunSettings::default();
            limits::continuation_to(*to, settings.continuation.start)?;
        }
        Command::Disturbance { steps, .. } => limits::pushes_within(steps, 50)?,
        Command::Animate(a) => limits::animate(
            a.theta,
            a.omega,
            a.max_steps,
            &a.disturb_steps,
            a.fps,
            a.speed,
            a.title.as_deref(),
        )?,
        _ => {}
    }
    let tau = match &cli.command {
        Command::Gait(g) | Command::Energy(g) | Command::Slopes(g) => g.tau.as_ref(),
        Command::Disturbance { gait, .. } => gait.tau.as_ref(),
        Command::LimitCycle { tau, .. }
        | Command::Continuation { tau, .. }
        | Command::Basin { tau, .. }
        | Command::Simulate { tau, .. } => tau.as_ref(),
        Command::Animate(a) => a.tau.as_ref(),
        _ => None,
    };
    tau.map(|t| tau_of(t)).transpose()?;
    Ok(())
}

/// An optional number for text output (`n/a` when undefined).
fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "n/a".to_string(), |v| format!("{v:.4}"))
}

/// Checks, runs and prints the command. Whatever writes into `--out` holds its lock
/// ([`io::OutLock`]) and stages its files ([`io::StagedDir`]). The staged files are
/// checked against the target before anything is printed (a blocked target prints
/// nothing), and the output is written to stdout before the files are moved in, so a
/// failed stdout leaves `--out` untouched.
fn run(cli: Cli) -> Result<(), Failure> {
    validate_limits(&cli)?;
    if let Some(n) = cli.threads {
        let threads = limits::threads(n, limits::available_cores())?;
        if let Some(w) = &threads.warning {
            say(&format!("warning: {w}"));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads.count)
            .build_global()
            .context("cannot set the thread count")?;
    }
    let params = load_params(&cli)?;
    let mut text = String::new();
    match &cli.command {
        // Writes nothing but stdout.
        Command::Simulate { .. } => {
            dispatch(&cli, &params, &Outputs::under(&cli.out), None, &mut text)?;
            return write_stdout(&text);
        }
        // `report::run` stages its `--dir` itself.
        Command::Report { dir, .. } => {
            let _lock = io::OutLock::acquire(dir)?;
            report_cmd(&cli, &params, &mut text)?;
            return write_stdout(&text);
        }
        _ => {}
    }
    // Declared before the staging directory, so the lock is released after it is gone;
    // taken after the staging directory is made (which refuses an unusable `--out`,
    // such as a file, before a lock file is put beside it).
    let _lock: io::OutLock;
    if let Command::Animate(args) = &cli.command {
        let layout = commands::AnimateLayout::of(&cli.out)?;
        let staged = io::StagedDir::new(&layout.dir)?;
        _lock = io::OutLock::acquire(&cli.out)?;
        animate(
            &params, args, cli.seed, &cli.out, &layout, &staged, &mut text,
        )?;
        staged.staged_files()?;
        write_stdout(&text)?;
        staged.commit()?;
        return Ok(());
    }
    // Results go to a staging directory, moved into --out only when the command
    // succeeded: a failed run leaves no result files (checkpoints are not staged).
    let staged = io::StagedDir::new(&cli.out)?;
    _lock = io::OutLock::acquire(&cli.out)?;
    let out = Outputs::under(staged.path());
    io::ensure_dir(&out.data)?;
    io::ensure_dir(&out.figures)?;
    dispatch(&cli, &params, &out, Some(&staged), &mut text)?;
    staged.staged_files()?;
    write_stdout(&text)?;
    staged.commit()?;
    Ok(())
}

/// Runs the subcommand into the staged output directory `out` (`staged`: `None` for
/// `simulate`, which writes no file), its output appended to `o`.
fn dispatch(
    cli: &Cli,
    params: &ModelParams,
    out: &Outputs,
    staged: Option<&io::StagedDir>,
    o: &mut String,
) -> Result<()> {
    match &cli.command {
        Command::Stage1 => {
            let r = commands::stage1(params, out)?;
            writeln!(
                o,
                "ωˢ = {:.4} rad/s ({:.0}°/s): {} steps, {:.3} m",
                r.best.omega,
                r.best.omega.to_degrees(),
                r.best.steps,
                r.best.distance
            )?;
        }
        Command::Passive => {
            let w = commands::passive(params, out)?;
            writeln!(
                o,
                "passive knee walker: {} after {} steps, {:.3} m",
                w.summary.outcome.name(),
                w.summary.steps_walked,
                w.summary.distance
            )?;
        }
        Command::Train(a) => train(cli, params, out, a, o)?,
        Command::Gait(_)
        | Command::Energy(_)
        | Command::Slopes(_)
        | Command::Disturbance { .. } => walk_experiment(cli, params, out, o)?,
        Command::Reward => {
            let files = commands::reward(out)?;
            writeln!(o, "wrote {}", final_path(staged, &files.svg).display())?;
        }
        Command::LimitCycle { .. } | Command::Continuation { .. } | Command::Basin { .. } => {
            analysis(cli, params, out, staged, o)?
        }
        Command::Simulate {
            variant,
            theta,
            omega,
            state,
            slope,
            tau,
            max_steps,
            disturb_steps,
            json,
            accuracy,
        } => {
            let spec = simulate::SimulateSpec {
                variant: variant.variant(),
                accuracy: accuracy.accuracy(),
                start: start_of(*theta, *omega, state.as_deref())?,
                slope: *slope,
                tau: tau.as_deref().map_or(Ok(ControlVector::ZERO), tau_of)?,
                max_steps: *max_steps,
                disturb_steps: disturb_steps.clone(),
            };
            simulate_cmd(params, &spec, *json, o)?
        }
        // Run by `run` (their own output locations).
        Command::Animate(_) | Command::Report { .. } => {}
    }
    Ok(())
}

/// Where a staged file will be after the commit (for messages).
fn final_path(staged: Option<&io::StagedDir>, path: &std::path::Path) -> PathBuf {
    staged.map_or_else(|| path.to_path_buf(), |s| s.final_path(path))
}

/// `qpdw gait`, `energy`, `slopes` and `disturbance`: walks of the learned controller.
fn walk_experiment(cli: &Cli, params: &ModelParams, out: &Outputs, o: &mut String) -> Result<()> {
    match &cli.command {
        Command::Gait(args) | Command::Energy(args) => {
            let r = commands::gait(params, tau_choice(args.tau.as_deref(), cli.seed)?, out)?;
            note_learned(&r.tau);
            let (w, e) = (&r.walk, &r.energy);
            writeln!(
                o,
                "τ = {:?}: {} steps ({}), ⟨θ_n⟩ = {}, c_mt = {} (actuator {}, gravity {})",
                r.tau.tau.to_array(),
                w.summary.steps_walked,
                w.summary.outcome.name(),
                opt(walks::steady_theta(&w.summary.steps)),
                opt(e.c_mt),
                opt(e.c_act),
                opt(e.c_grav)
            )?;
        }
        Command::Slopes(args) => {
            let (tau, study) =
                commands::slopes(params, tau_choice(args.tau.as_deref(), cli.seed)?, out)?;
            note_learned(&tau);
            for r in study.main {
                writeln!(
                    o,
                    "ε = {:.2}: {} steps ({})",
                    r.slope,
                    r.summary.steps_walked,
                    r.summary.outcome.name()
                )?;
            }
        }
        Command::Disturbance { gait, steps, json } => {
            let choice = tau_choice(gait.tau.as_deref(), cli.seed)?;
            let (tau, r) = commands::disturbance(params, choice, steps, out)?;
            note_learned(&tau);
            if *json {
                writeln!(o, "{}", serde_json::to_string(&r)?)?;
                return Ok(());
            }
            let attractor = gait_analysis::AttractorSummary::from(&r.attractor);
            match &r.recovery {
                Some(per_push) => writeln!(
                    o,
                    "{}: θ* = {:?}; recovery steps per push {:?}; mean {}",
                    attractor.label(),
                    r.theta_star,
                    per_push,
                    r.mean_recovery.map_or("n/a".into(), |m| format!("{m:.2}"))
                )?,
                None => writeln!(
                    o,
                    "{}: no periodic gait, so no recovery is counted (⟨θ_n⟩ = {:?})",
                    attractor.label(),
                    r.theta_star
                )?,
            }
        }
        _ => {}
    }
    Ok(())
}

/// `qpdw limit-cycle`'s summary: the attractor, then the periodic orbit or the unstable
/// orbit nearby.
fn write_limit_cycle(g: &gait_analysis::card::AttractorGait, o: &mut String) -> Result<()> {
    let a = &g.attractor;
    let orbit_line = |fp: &gait_analysis::FixedPoint| {
        format!(
            "period {}: θ* = {:?}, multipliers {:?}, spectral radius {:.4} ({:?})",
            fp.period,
            fp.theta,
            fp.multipliers
                .iter()
                .map(|m| (m.re, m.im))
                .collect::<Vec<_>>(),
            fp.spectral_radius,
            fp.stability
        )
    };
    match (&g.gait, &g.unstable_orbit) {
        (Some(fp), _) => writeln!(o, "periodic attractor, {}", orbit_line(fp))?,
        (None, unstable) => {
            let character = match (a.aperiodicity, a.lyapunov) {
                (Some(c), Some(l)) => {
                    format!(" ({c:?}, largest Lyapunov exponent {l:.3} per step)")
                }
                _ => String::new(),
            };
            writeln!(
                o,
                "{} attractor{character}: no periodic gait (no period up to {} repeats to {:e})",
                a.kind.name(),
                gait_analysis::attractor::MAX_PERIOD,
                gait_analysis::attractor::REPEAT_TOLERANCE
            )?;
            if let Some(fp) = unstable {
                writeln!(o, "unstable orbit nearby, {}", orbit_line(fp))?;
            }
        }
    }
    Ok(())
}

/// The continued or scanned gait of `--tau`: the closed loop, labelled with τ.
fn closed_loop_spec(tau: &[f64]) -> Result<GaitSpec> {
    let t = tau_of(tau)?.to_array();
    Ok(GaitSpec::card_closed_loop(
        format!("closed loop, τ = {t:?}"),
        t,
    ))
}

/// `qpdw limit-cycle`, `continuation` and `basin`: the gait-analysis experiments.
fn analysis(
    cli: &Cli,
    params: &ModelParams,
    out: &Outputs,
    staged: Option<&io::StagedDir>,
    o: &mut String,
) -> Result<()> {
    match &cli.command {
        Command::LimitCycle { variant, tau, json } => {
            let choice = tau_choice(tau.as_deref(), cli.seed)?;
            let r = commands::limit_cycle(params, variant.variant(), choice, out)?;
            if let Some(t) = &r.tau {
                note_learned(t);
            }
            if *json {
                writeln!(o, "{}", serde_json::to_string(&r.gait)?)?;
            } else {
                write_limit_cycle(&r.gait, o)?;
            }
        }
        Command::Continuation { tau, to } => {
            let mut settings = ContinuationRunSettings::default();
            if let Some(t) = tau {
                settings.gait = closed_loop_spec(t)?;
            }
            settings.continuation.end = *to;
            let r = commands::continuation(params, &settings, out)?;
            for pd in &r.up.period_doublings {
                writeln!(
                    o,
                    "period doubling to period {} at slope {:.5} rad",
                    2 * pd.period,
                    pd.parameter
                )?;
            }
            let svg = final_path(staged, &out.figures.join("bifurcation.svg"));
            writeln!(o, "wrote {}", svg.display())?;
        }
        Command::Basin { tau, n, max_steps } => {
            let mut settings = BasinRunSettings::default();
            if let Some(t) = tau {
                settings.gait = closed_loop_spec(t)?;
            }
            settings.grid.theta.count = *n;
            settings.grid.omega.count = *n;
            settings.grid.max_steps = *max_steps;
            let r = commands::basin(params, &settings, out)?;
            writeln!(o, "{:?}", r.basin.counts)?;
            let svg = final_path(staged, &out.figures.join("basin.svg"));
            writeln!(o, "wrote {}", svg.display())?;
        }
        _ => {}
    }
    Ok(())
}

/// `qpdw report`: every experiment, written to DIR/results.md with figures and data.
fn report_cmd(cli: &Cli, params: &ModelParams, o: &mut String) -> Result<()> {
    let Command::Report {
        dir,
        seeds,
        episodes,
        presets,
    } = &cli.command
    else {
        return Ok(());
    };
    let presets = match presets {
        None => Preset::ALL.to_vec(),
        Some(names) => names
            .iter()
            .map(|n| Preset::from_name(n).with_context(|| format!("unknown preset `{n}`")))
            .collect::<Result<Vec<_>>>()?,
    };
    let config = ReportConfig {
        dir: dir.clone(),
        seeds: *seeds,
        base_seed: cli.seed,
        episodes: *episodes,
        presets,
        progress: !cli.quiet,
        ..ReportConfig::default()
    };
    let path = report::run(params, &config)?;
    writeln!(o, "wrote {}", path.display())?;
    Ok(())
}

/// `qpdw train`: trains the seeds (checkpointed), writes the learning data and Fig. 8,
/// and prints what each seed's learner returns (text, or one JSON object).
fn train(
    cli: &Cli,
    params: &ModelParams,
    out: &Outputs,
    a: &TrainArgs,
    o: &mut String,
) -> Result<()> {
    let preset = Preset::from_name(&a.preset).with_context(|| {
        format!(
            "unknown preset `{}` (one of: {})",
            a.preset,
            Preset::ALL.map(|p| p.name()).join(", ")
        )
    })?;
    let request = commands::TrainRequest {
        preset,
        seed: cli.seed,
        seeds: a.seeds,
        episodes: a.episodes,
        checkpoint_every: a.checkpoint_every,
        resume: a.resume,
        force: a.force,
        accuracy: a.accuracy.accuracy(),
        progress: !cli.quiet && !a.json,
    };
    let report = commands::train(params, &request, out, &cli.out.join("checkpoints"))?;
    if a.json {
        writeln!(o, "{}", serde_json::to_string(&report)?)?;
    } else {
        for s in &report.seeds {
            writeln!(
                o,
                "seed {}: first 20-step episode {}, returned τ = {:?}: {} steps, spectral radius {}",
                s.seed,
                s.first_success.map_or("n/a".into(), |e| e.to_string()),
                s.tau,
                s.steps,
                s.spectral_radius
                    .map_or("– (no gait)".into(), |r| format!("{r:.3}"))
            )?;
        }
        writeln!(
            o,
            "returned controller walks 50 steps: {} of {} seeds",
            report.seeds.iter().filter(|s| s.steps >= 50).count(),
            report.seeds.len()
        )?;
    }
    Ok(())
}

/// The start `simulate` was given: `--state`, or `--theta` and `--omega`.
fn start_of(theta: Option<f64>, omega: Option<f64>, state: Option<&[f64]>) -> Result<Start> {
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

/// `qpdw animate`: one recorded walk as an animated SVG or HTML viewer (or both),
/// staged in `staged` for the directory of `layout`.
fn animate(
    params: &ModelParams,
    a: &AnimateArgs,
    seed: u64,
    out: &std::path::Path,
    layout: &commands::AnimateLayout,
    staged: &io::StagedDir,
    o: &mut String,
) -> Result<()> {
    let request = commands::AnimateRequest {
        variant: a.variant.variant(),
        theta: a.theta,
        omega: a.omega,
        tau: a.tau.as_deref().map(tau_of).transpose()?,
        seed,
        disturb_steps: a.disturb_steps.clone(),
        max_steps: a.max_steps,
        speed: a.speed,
        fps: a.fps,
        title: a.title.clone(),
    };
    let r = commands::animate(params, &request, &layout.staged(staged.path()))?;
    note_learned(&r.tau);
    let anim = &r.animation;
    writeln!(
        o,
        "{} steps ({}), {:.3} m in {:.2} s",
        anim.steps_walked, anim.outcome, anim.distance, anim.end_time
    )?;
    for (path, bytes) in &r.files {
        // The path as the user named it.
        let shown = match layout.file {
            Some(_) => out.to_path_buf(),
            None => staged.final_path(path),
        };
        writeln!(
            o,
            "wrote {} ({:.0} kB)",
            shown.display(),
            *bytes as f64 / 1000.0
        )?;
    }
    Ok(())
}

/// `qpdw simulate`: one walk with a fixed τ (the library's [`simulate::simulate`]),
/// printed as one line or as its JSON record.
fn simulate_cmd(
    params: &ModelParams,
    spec: &simulate::SimulateSpec,
    json_out: bool,
    o: &mut String,
) -> Result<()> {
    let r = simulate::simulate(params, spec)?;
    if json_out {
        writeln!(o, "{}", serde_json::to_string(&r)?)?;
    } else {
        writeln!(
            o,
            "{}: {} steps ({} stumbles), distance {:.4} m, W_act {:.4} J, c_mt {}",
            r.outcome,
            r.steps_walked,
            r.stumbles,
            r.distance,
            r.w_act,
            opt(r.c_mt)
        )?;
    }
    Ok(())
}
