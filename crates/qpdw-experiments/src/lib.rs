//! # qpdw-experiments
//!
//! Every experiment of Shibata et al. (2007) on the exact hybrid walker of the model
//! (docs/model.md), composed from [`biped_dynamics`], [`qpdw_control`], [`pg_rl`] and
//! [`gait_analysis`], in three layers:
//!
//! - **compute**: each experiment is a function from settings to a serializable result
//!   ([`stage1::run`], [`walks`], [`learning`], [`learning_summary`], [`stability`],
//!   [`baselines`], [`analysis`], [`animate::record`], [`simulate`]);
//! - **render**: figures (SVG) and data files (JSON, CSV) drawn from result values
//!   ([`figures`], [`animate::render`]);
//! - **report**: [`report`] computes every result in one pass
//!   ([`report::ReportResults`]) and assembles docs/results.md from it.
//!
//! [`commands`] composes compute and render, one function per subcommand of the `qpdw`
//! command-line tool (crate `qpdw-cli`), which only parses arguments and prints.
//!
//! Dependencies beyond the workspace's core (and why): `qpdw-plot` over `plotters` (SVG figures without
//! a system font stack or a Python toolchain), `indicatif` (progress bars that hide
//! themselves when stderr is not a terminal, so CI logs stay quiet), `rayon` (parallel
//! seeds and scans; results are collected in order and reduced serially, so they are
//! identical for any thread count), `csv` (series for other tools).
#![warn(missing_docs)]

pub mod commands;
/// The plotting primitives (crate [`qpdw_plot`]: drawing only, no files, no experiments).
pub use qpdw_plot as plot;

mod compute;
mod infra;
mod render;
// The layers are folders (docs/architecture.md); their modules keep one public path each,
// at the root.
pub use compute::{
    adapt, analysis, baselines, cost, energy_front, evaluation, learning, learning_summary,
    reward_landscape, simulate, stability, stage1, walks,
};
pub use infra::{io, limits, message, progress, stats};
pub use render::{animate, figures};
pub mod report;

use biped_dynamics::{ParamsError, SimError};
use qpdw_control::ControlError;

/// An experiment that could not run (bad configuration, files, numerics).
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// Invalid physical parameters.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The walker could not be simulated.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The controller or episode rejected an input.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// A learner configuration or run failed (pg-rl's typed error is the source).
    #[error("learner: {0}")]
    Learner(#[from] LearnerError),
    /// The reward landscape (Fig. 3) could not be computed or written.
    #[error("reward landscape (Fig. 3): {0}")]
    Landscape(#[from] figures::reward::LandscapeError),
    /// A gait analysis failed (no fixed point, no convergence, a failed map step, a state
    /// off the section), with its own message. `?` on an [`gait_analysis::AnalysisError`]
    /// gives this variant, except that invalid parameters, simulations, controls and
    /// settings keep their own variants (`Params`, `Sim`, `Control`, `Config`).
    #[error(transparent)]
    Analysis(gait_analysis::AnalysisError),
    /// Reading or writing a file failed.
    #[error(transparent)]
    Io(#[from] io::IoError),
    /// Drawing a figure failed.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// A size or number outside its documented range (see [`limits`]).
    #[error(transparent)]
    Limit(#[from] limits::LimitError),
    /// A checkpoint could not be used (missing, damaged, or of another run).
    #[error(transparent)]
    Checkpoint(#[from] learning::checkpoint::CheckpointError),
    /// A walker schedule is invalid ([`learning::schedule::Schedule::walkers`]).
    #[error(transparent)]
    Schedule(#[from] learning::schedule::ScheduleError),
    /// A learner option is out of its range ([`learning::LearnerSpec::validate`]).
    #[error(transparent)]
    Spec(#[from] learning::spec_limits::SpecError),
    /// A training run was asked to stop between episodes (Ctrl-C in Python,
    /// [`learning::train_spec_many_until`]); no result is returned.
    #[error("training interrupted after episode {episodes} of a seed: nothing returned")]
    Interrupted {
        /// Episodes the seed that saw the request had completed.
        episodes: usize,
    },
    /// An experiment setting is invalid.
    #[error("invalid setting `{field}`: {reason}")]
    Config {
        /// Setting name.
        field: &'static str,
        /// Why.
        reason: String,
    },
}

impl From<gait_analysis::AnalysisError> for ExperimentError {
    /// Keeps the error typed: the analysis's own failures as [`ExperimentError::Analysis`],
    /// the errors it passes on (parameters, simulation, control, settings) as the
    /// variants the rest of the crate uses for them, so a caller matches one variant for
    /// "invalid parameters" wherever they were found.
    fn from(e: gait_analysis::AnalysisError) -> ExperimentError {
        use gait_analysis::AnalysisError as A;
        match e {
            A::Params(p) => ExperimentError::Params(p),
            A::Sim(s) => ExperimentError::Sim(s),
            A::Control(c) => ExperimentError::Control(c),
            A::InvalidSetting { field, reason } => ExperimentError::Config { field, reason },
            other => ExperimentError::Analysis(other),
        }
    }
}

/// Why a learner's training failed (pg-rl's loop, any learner), with pg-rl's typed
/// errors kept as sources.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum LearnerError {
    /// The learner or selection configuration is invalid.
    #[error(transparent)]
    Config(#[from] pg_rl::ConfigError),
    /// A learner state could not be saved or restored.
    #[error(transparent)]
    Persist(#[from] pg_rl::PersistError),
    /// An episode failed (environment, policy or update).
    #[error(transparent)]
    Episode(#[from] pg_rl::EpisodeError<ControlError>),
    /// The environment reports no episode after one was run.
    #[error("the environment ran no episode")]
    NoEpisode,
}

/// pg-rl's training loop on the walker: the loop's own errors become [`LearnerError`]s,
/// a hook's error (the walker's scoring, a checkpoint, the history, the walker schedule)
/// is passed on as it is
/// (a hook that cannot fail has `Infallible`).
impl<V, C, O, S> From<pg_rl::training::TrainError<ControlError, V, C, O, S>> for ExperimentError
where
    V: Into<ExperimentError>,
    C: Into<ExperimentError>,
    O: Into<ExperimentError>,
    S: Into<ExperimentError>,
{
    fn from(e: pg_rl::training::TrainError<ControlError, V, C, O, S>) -> Self {
        use pg_rl::training::TrainError;
        match e {
            TrainError::Episode(e) => ExperimentError::Learner(LearnerError::Episode(e)),
            TrainError::Steering(e) => ExperimentError::Learner(LearnerError::Config(e)),
            TrainError::Evaluation(e) => e.into(),
            TrainError::Checkpoint(e) => e.into(),
            TrainError::Observer(e) => e.into(),
            TrainError::Schedule(e) => e.into(),
        }
    }
}

/// A hook that cannot fail (pg-rl's `()` hooks) has no error to convert.
impl From<std::convert::Infallible> for ExperimentError {
    fn from(never: std::convert::Infallible) -> Self {
        match never {}
    }
}

/// The machine-readable name of a run that ended in an error (`chattering`, ...).
pub fn error_reason(e: &ControlError) -> String {
    match e {
        ControlError::Sim(s) => s.reason_name().to_string(),
        other => format!("error: {other}"),
    }
}

/// An error and its chain of sources on one line (`outer: inner: innermost`), skipping a
/// source whose message the text already holds (errors that print their source in their
/// own message would otherwise repeat it, e.g. the OS message of an I/O error).
pub fn error_chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let msg = s.to_string();
        if !text.contains(&msg) {
            text.push_str(": ");
            text.push_str(&msg);
        }
        source = s.source();
    }
    text.replace('\n', " ")
}
