//! # qpdw-control
//!
//! The intermittent controller of Shibata et al. (2007), §2.2, exactly as the model
//! model's §7 fixes it, on top of [`biped_dynamics`]:
//!
//! - [`ControlVector`] τ = (τ_HipAmp, τ_HipDur, τ_KneFlx, τ_KneExt), checked ≥ 0;
//! - [`IntermittentController`]: the per-step phase machine (hip pulse; swing knee
//!   Flex → Coast → Extend; stance knee hold), whose every switch is a located event;
//! - [`DisturbanceSchedule`]: the paper's −1 N·m hip push (§4.4);
//! - [`WalkingEpisode`]: step-by-step walking with the model's §6 observables, optional
//!   dense trajectory recording, and the summary (distance, W_act, W_grav, c_mt);
//! - [`WalkerEnv`]: the episode as a [`pg_rl::Environment`] (state (θ_n, ω_n), reward
//!   of eq. 8), with optional noisy starts and random pushes ([`Randomization`]).
//!
//! ```
//! use biped_dynamics::{ModelParams, Variant};
//! use qpdw_control::{walk, ControlVector, DisturbanceSchedule};
//! let model = ModelParams::default().check(Variant::KneeFree).unwrap();
//! let summary = walk(model, std::f64::consts::FRAC_PI_6, 1.0, ControlVector::ZERO, 5,
//!                    DisturbanceSchedule::none()).unwrap();
//! assert!(summary.steps_walked <= 5);
//! ```
//!
//! Every item has one path, at the root (the modules are private; the controller's
//! switch indices are the module [`switch`]).
#![warn(missing_docs)]

mod control_vector;
mod disturbance;
mod env;
mod episode;
mod error;
mod intermittent;
mod randomization;

pub use control_vector::{COMPONENT_NAMES, ControlVector};
pub use disturbance::{DisturbanceSchedule, HipPush};
pub use env::{
    STEP_COST_CAP, StepEnd, TransitionRules, WalkerEnv, WalkerEnvConfig, WalkerStep, energy_reward,
    regular_reward, reward,
};
pub use episode::{
    ControlledStep, StepPoint, StepResult, WalkOutcome, WalkSummary, WalkingEpisode, walk,
};
pub use error::ControlError;
pub use intermittent::{
    HipPhase, IntermittentController, PushPhase, STANCE_HOLD_TORQUE, SwingPhase, SwitchTimes,
    switch,
};
pub use randomization::{InitNoise, RandomStart, Randomization, unit_uniform};
