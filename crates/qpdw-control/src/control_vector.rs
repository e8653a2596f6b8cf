//! The control vector τ of one step (paper §2.2, model §7).

use serde::{Deserialize, Serialize};

use crate::error::ControlError;

/// One step's rectangular torque pulses, τ = (τ_HipAmp, τ_HipDur, τ_KneFlx, τ_KneExt).
/// All components are ≥ 0; construct through [`ControlVector::new`] or
/// [`ControlVector::from_array`], which check it.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ControlVector {
    /// Hip torque amplitude τ_HipAmp \[N·m\] (pushes the swing thigh forward).
    pub hip_amplitude: f64,
    /// Hip pulse duration τ_HipDur \[s\] from the step start.
    pub hip_duration: f64,
    /// Swing knee flexion torque τ_KneFlx \[N·m\] (Flex phase).
    pub knee_flex: f64,
    /// Swing knee extension torque τ_KneExt \[N·m\] (Extend phase, applied as −τ_KneExt).
    pub knee_extend: f64,
}

/// Component names, in vector order.
pub const COMPONENT_NAMES: [&str; 4] =
    ["hip_amplitude", "hip_duration", "knee_flex", "knee_extend"];

impl ControlVector {
    /// The passive controller τ = 0.
    pub const ZERO: ControlVector = ControlVector {
        hip_amplitude: 0.0,
        hip_duration: 0.0,
        knee_flex: 0.0,
        knee_extend: 0.0,
    };

    /// A checked control vector: every component finite and ≥ 0.
    pub fn new(
        hip_amplitude: f64,
        hip_duration: f64,
        knee_flex: f64,
        knee_extend: f64,
    ) -> Result<ControlVector, ControlError> {
        Self::from_array([hip_amplitude, hip_duration, knee_flex, knee_extend])
    }

    /// A checked control vector from `[amp, dur, flex, ext]`.
    pub fn from_array(v: [f64; 4]) -> Result<ControlVector, ControlError> {
        for (i, &x) in v.iter().enumerate() {
            if !x.is_finite() || x < 0.0 {
                return Err(ControlError::InvalidComponent {
                    component: COMPONENT_NAMES[i],
                    value: x,
                });
            }
        }
        Ok(ControlVector {
            hip_amplitude: v[0],
            hip_duration: v[1],
            knee_flex: v[2],
            knee_extend: v[3],
        })
    }

    /// `[amp, dur, flex, ext]`.
    pub fn to_array(self) -> [f64; 4] {
        [
            self.hip_amplitude,
            self.hip_duration,
            self.knee_flex,
            self.knee_extend,
        ]
    }

    /// Checks a deserialized vector (serde bypasses [`ControlVector::new`]).
    pub fn check(self) -> Result<ControlVector, ControlError> {
        Self::from_array(self.to_array())
    }
}
