//! Errors (documented in the crate docs, section "Errors").

use crate::integrate::IntegrateError;

/// An invalid physical parameter (model §10): names the field and the value.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamsError {
    /// A value is NaN or infinite.
    #[error("parameter `{field}` must be finite, got {value}")]
    NotFinite {
        /// Field path, as in the JSON file (e.g. `thigh.mass`).
        field: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A mass, inertia, radius or gravity is negative.
    #[error("parameter `{field}` must not be negative, got {value}")]
    Negative {
        /// Field path.
        field: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A length is zero or negative.
    #[error("parameter `{field}` must be positive, got {value}")]
    NonPositive {
        /// Field path.
        field: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A value outside its admissible range.
    #[error("parameter `{field}` = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// Field path.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// What would be admissible.
        expected: &'static str,
    },
    /// The mass matrix of the chosen variant is singular (a degree of freedom without
    /// inertia, e.g. a massless shank with free knees).
    #[error(
        "the mass matrix of variant {variant} is singular (smallest pivot {pivot:e}): give `{field}` mass or inertia, or lock the knees"
    )]
    SingularMassMatrix {
        /// The variant that was checked.
        variant: &'static str,
        /// The parameter group most likely responsible.
        field: &'static str,
        /// Smallest Cholesky pivot relative to the largest diagonal entry.
        pivot: f64,
    },
    /// A parameter file could not be read.
    #[error("cannot read parameter file {path}: {message}")]
    Io {
        /// File path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A parameter file is larger than the limit (it is not read to the end).
    #[error("parameter file {path} is larger than {limit} bytes")]
    TooLarge {
        /// File path.
        path: String,
        /// The limit \[bytes\].
        limit: u64,
    },
    /// The document or one of its groups is not a JSON object with named fields.
    #[error("parameter `{field}` must be a JSON object with named fields, got {found}")]
    NotAnObject {
        /// The group (`thigh`, ...), or "(the document)".
        field: &'static str,
        /// What was found instead ("an array", ...).
        found: &'static str,
    },
    /// A parameter file is not valid model-§10 JSON.
    #[error("invalid parameter JSON: {message}")]
    Parse {
        /// The parser's message (it names the line and the unknown or mistyped field).
        message: String,
    },
}

/// A simulation input or run that cannot go on. Walking failures (falls and the like)
/// are not errors: they are [`crate::Failure`] outcomes.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// An initial condition or state component is invalid (names it).
    #[error("invalid state: `{field}` = {value} ({reason})")]
    InvalidState {
        /// Component name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// The integrator could not continue.
    #[error("integration failed at t = {t}: {source}")]
    Integration {
        /// Simulation time at which it happened.
        t: f64,
        /// The integrator's reason.
        #[source]
        source: IntegrateError,
    },
    /// Discrete events keep firing without time advancing (impact chattering).
    #[error("{count} discrete events within {window:e} s at t = {t}: endless impact chattering")]
    Chattering {
        /// Time at which it was detected.
        t: f64,
        /// Events counted in the window.
        count: usize,
        /// Window length \[s\].
        window: f64,
    },
    /// An impact's linear system was singular.
    #[error("impact map is singular at t = {t}")]
    SingularImpact {
        /// Time of the impact.
        t: f64,
    },
    /// A simulation option is invalid (names it).
    #[error("invalid option `{field}` = {value}: {reason}")]
    InvalidOption {
        /// Option name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
}

impl SimError {
    /// Whether this is a numerical breakdown of a valid run (the integrator gave up,
    /// impact chattering, a singular impact map) rather than an invalid input (a bad
    /// state or option). Environments end an episode as a failure on a breakdown and
    /// report an invalid input as an error.
    pub fn is_numerical(&self) -> bool {
        !matches!(
            self,
            SimError::InvalidState { .. } | SimError::InvalidOption { .. }
        )
    }

    /// Short machine-readable name of the reason (used in JSON outcomes).
    pub fn reason_name(&self) -> &'static str {
        match self {
            SimError::InvalidState { .. } => "invalid_state",
            SimError::Integration { source, .. } => match source {
                IntegrateError::NonFinite { .. } => "non_finite_state",
                IntegrateError::StepSizeCollapse { .. } => "step_size_collapse",
                IntegrateError::TooManySteps { .. } => "too_many_steps",
                _ => "integration_error",
            },
            SimError::Chattering { .. } => "chattering",
            SimError::SingularImpact { .. } => "singular_impact",
            SimError::InvalidOption { .. } => "invalid_option",
        }
    }
}
