//! Disturbances (paper §4.4, model §7): an extra hip torque pulse on chosen steps.

use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

use crate::error::ControlError;

/// A rectangular hip-torque pulse relative to the step start.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HipPush {
    /// Hip torque \[N·m\] (**paper**: −1, pulling the swing leg backward).
    pub amplitude: f64,
    /// Start, after the step start \[s\] (**paper**: 0.4).
    pub delay: f64,
    /// Duration \[s\] (**paper**: 0.1). A heel strike inside the window ends it.
    pub duration: f64,
}

impl Default for HipPush {
    fn default() -> Self {
        HipPush {
            amplitude: -1.0,
            delay: 0.4,
            duration: 0.1,
        }
    }
}

impl HipPush {
    /// Checks the pulse, naming a bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        let bad = |field, value, reason| {
            Err(ControlError::InvalidConfig {
                field,
                value,
                reason,
            })
        };
        if !self.amplitude.is_finite() {
            return bad("amplitude", self.amplitude, "must be finite");
        }
        if !(self.delay.is_finite() && self.delay >= 0.0) {
            return bad("delay", self.delay, "must be finite and ≥ 0");
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad("duration", self.duration, "must be finite and > 0");
        }
        Ok(())
    }
}

/// The steps on which a [`HipPush`] acts (step indices: 0 is the first step, from the
/// initial condition; step n starts at heel strike n).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct DisturbanceSchedule {
    /// Disturbed step indices.
    pub steps: BTreeSet<usize>,
    /// The pulse applied on each of them.
    pub push: HipPush,
}

impl DisturbanceSchedule {
    /// No disturbance.
    pub fn none() -> Self {
        Self::default()
    }

    /// The paper's push on the given steps.
    pub fn on_steps(steps: impl IntoIterator<Item = usize>) -> Self {
        DisturbanceSchedule {
            steps: steps.into_iter().collect(),
            push: HipPush::default(),
        }
    }

    /// Whether step `n` is disturbed.
    pub fn disturbs(&self, n: usize) -> bool {
        self.steps.contains(&n)
    }
}
