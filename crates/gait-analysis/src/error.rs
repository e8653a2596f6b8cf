//! Errors (documented in the crate docs, section "Errors").

use biped_dynamics::{Failure, ParamsError, SimError};
use qpdw_control::ControlError;

/// Why an analysis could not produce its result.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// Invalid physical parameters.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The simulator hit a numerical breakdown (or rejected an option or state).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The controller rejected an input (e.g. a negative τ component).
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The step from section state `x` ended in a walking failure, so the map is undefined
    /// there.
    #[error("the step from section state {x:?} ended in {failure:?} after {steps} map step(s)")]
    StepFailed {
        /// Section state the failing step started from.
        x: [f64; 3],
        /// The model's failure kind.
        failure: Failure,
        /// Number of map steps completed before the failing one.
        steps: usize,
    },
    /// A state is not on the section chart of this variant (θ ≤ 0, a knee not locked at
    /// its extension stop after a knee-free heel strike, a posture with no foot contact
    /// solution, ...).
    #[error("state is off the Poincaré section: {reason}")]
    OffSection {
        /// What is wrong.
        reason: String,
    },
    /// Newton's method on P^k(x) − x did not converge.
    #[error(
        "Newton did not converge for period {period}: residual {residual:e} after {iterations} iterations ({reason})"
    )]
    NoConvergence {
        /// Period k of the fixed point sought.
        period: usize,
        /// Iterations done.
        iterations: usize,
        /// Max-norm of P^k(x) − x at the last iterate.
        residual: f64,
        /// Last iterate.
        x: [f64; 3],
        /// Why it stopped (iteration cap, line search failed, singular Jacobian, ...).
        reason: String,
    },
    /// No start tried led to a walking gait to use as an initial guess.
    #[error("no initial guess: {reason}")]
    NoGait {
        /// What was tried.
        reason: String,
    },
    /// An analysis setting is invalid.
    #[error("invalid setting `{field}`: {reason}")]
    InvalidSetting {
        /// Setting name.
        field: &'static str,
        /// Why.
        reason: String,
    },
}

impl AnalysisError {
    /// Short machine-readable name (`step_failed`, `no_convergence`, ...), for JSON outputs.
    pub fn reason_name(&self) -> String {
        match self {
            AnalysisError::Params(_) => "params".into(),
            AnalysisError::Sim(s) => s.reason_name().into(),
            AnalysisError::Control(_) => "control".into(),
            AnalysisError::StepFailed { failure, .. } => failure.name().into(),
            AnalysisError::OffSection { .. } => "off_section".into(),
            AnalysisError::NoConvergence { .. } => "no_convergence".into(),
            AnalysisError::NoGait { .. } => "no_gait".into(),
            AnalysisError::InvalidSetting { .. } => "invalid_setting".into(),
        }
    }
}
