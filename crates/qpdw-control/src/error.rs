//! Errors of the control crate: invalid control vectors and configurations.

/// An invalid controller input; names the field and the value.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A control-vector component is negative or not finite.
    #[error("control vector component `{component}` must be finite and ≥ 0, got {value}")]
    InvalidComponent {
        /// Component name (`hip_amplitude`, `hip_duration`, `knee_flex`, `knee_extend`).
        component: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A configuration value is out of range.
    #[error("invalid `{field}` = {value}: {reason}")]
    InvalidConfig {
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// What is expected.
        reason: &'static str,
    },
    /// The environment was stepped before it was reset (or after a reset failed).
    #[error("step() called before reset()")]
    NotReset,
    /// The walker could not be simulated.
    #[error(transparent)]
    Sim(#[from] biped_dynamics::SimError),
    /// Invalid physical parameters.
    #[error(transparent)]
    Params(#[from] biped_dynamics::ParamsError),
}
