//! The energy term of the evaluation score (issue 30, the paper's first named future
//! direction): among stable gaits, the one that walks with less actuator work per metre
//! scores higher, provided it is not slower than a floor.
//!
//! Why this shape. Energy alone is not the objective: without a speed floor the cheapest
//! stable gait on level ground is a slow shuffle (0.26 m/s at c_mt 0.008), and a
//! learner rewarded for energy alone trades stability away for it. So the term is
//! credited only to a gait that is already a stable gait in the paper's sense (periodic,
//! every push recovered, mean recovery at most [`EnergyTerm::recovery_gate`] steps) and
//! that walks at least [`EnergyTerm::speed_floor`]; it then grows linearly as the
//! actuator part of the cost of transport, c_act = W_act/(m g d), falls from
//! [`EnergyTerm::scale`] to 0. The gravity part W_grav/(m g d) = sin ε is the same for
//! every gait on a slope, so c_act orders gaits exactly as c_mt does.

use serde::{Deserialize, Serialize};

use crate::ExperimentError;

/// The energy term's settings (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnergyTerm {
    /// Score weight of the term (it counts in the evaluation's weight sum, which stays
    /// below 1 so that one more step walked always outranks it).
    pub weight: f64,
    /// c_act at and above which the term is 0 (its full weight at c_act = 0).
    pub scale: f64,
    /// Speed \[m/s\] (distance / time of the undisturbed 50-step walk) below which the
    /// term is 0.
    pub speed_floor: f64,
    /// Mean recovery \[steps\] from the evaluation's pushes above which the term is 0
    /// (every push must also recover).
    pub recovery_gate: f64,
    /// Nelder–Mead iterations of the model-based descent from each new best that walks
    /// the cap ([`super::descent`]; 0: none, and then not written out).
    #[serde(skip_serializing_if = "is_zero")]
    pub descent_iterations: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl Default for EnergyTerm {
    /// The `efficient` preset's term: weight 0.45, scale c_act = 0.1 (about the stable
    /// preset's gaits on the card's slope), speed floor 0.38 m/s (on level ground the
    /// final τ̄ walks a little slower than the best the floor admits: with a floor of
    /// 0.35 the median speed was 0.35 m/s, at the target; 0.38 keeps it above),
    /// recovery gate 2.5 steps (the stable-gait test).
    fn default() -> Self {
        EnergyTerm {
            weight: 0.45,
            scale: 0.1,
            speed_floor: 0.38,
            recovery_gate: 2.5,
            descent_iterations: 0,
        }
    }
}

/// What the energy term measured of one walk.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyMeasure {
    /// Actuator part of the cost of transport, W_act/(m g d).
    pub c_act: f64,
    /// Speed: distance / time \[m/s\].
    pub speed: f64,
    /// Whether the term admitted the gait ([`EnergyTerm::admits`]; set by the score).
    #[serde(default)]
    pub admitted: bool,
}

impl EnergyTerm {
    /// Validates the settings: a finite weight ≥ 0, a finite scale > 0, a finite speed
    /// floor ≥ 0 and a finite recovery gate ≥ 0.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        let checks = [
            ("evaluation.energy.weight", self.weight, self.weight >= 0.0),
            ("evaluation.energy.scale", self.scale, self.scale > 0.0),
            (
                "evaluation.energy.speed_floor",
                self.speed_floor,
                self.speed_floor >= 0.0,
            ),
            (
                "evaluation.energy.recovery_gate",
                self.recovery_gate,
                self.recovery_gate >= 0.0,
            ),
        ];
        for (field, value, ok) in checks {
            if !(value.is_finite() && ok) {
                return Err(ExperimentError::Config {
                    field,
                    reason: format!("{value} is out of range (see EnergyTerm)"),
                });
            }
        }
        Ok(())
    }

    /// The term's credit: `weight · clamp(1 − c_act/scale, 0, 1)` for a gait that is
    /// stable (`every_push_recovered` and `recovery ≤ recovery_gate`) and at least as
    /// fast as the floor, else 0.
    pub fn credit(&self, measure: EnergyMeasure, every_push_recovered: bool, recovery: f64) -> f64 {
        if !self.admits(measure, every_push_recovered, recovery) {
            return 0.0;
        }
        self.weight * (1.0 - measure.c_act / self.scale).clamp(0.0, 1.0)
    }

    /// Whether a gait earns the term at all: stable (`every_push_recovered`, `recovery ≤
    /// recovery_gate`) and at least as fast as the floor.
    pub fn admits(
        &self,
        measure: EnergyMeasure,
        every_push_recovered: bool,
        recovery: f64,
    ) -> bool {
        every_push_recovered && recovery <= self.recovery_gate && measure.speed >= self.speed_floor
    }
}

/// c_act and speed of a walk (`None` if it went nowhere or took no time).
pub fn measure(
    params: &biped_dynamics::ModelParams,
    walk: &qpdw_control::WalkSummary,
) -> Option<EnergyMeasure> {
    let c_act = crate::compute::walks::energy(params, walk).c_act?;
    Some(EnergyMeasure {
        c_act,
        speed: crate::compute::walks::speed(walk)?,
        admitted: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const CHEAP: EnergyMeasure = EnergyMeasure {
        c_act: 0.02,
        speed: 0.5,
        admitted: false,
    };

    /// The credit is linear in c_act below the scale, and 0 for an unstable or slow
    /// gait, whatever its energy.
    #[test]
    fn credit_needs_a_stable_gait_at_the_speed_floor() {
        let t = EnergyTerm::default();
        assert_relative_eq!(t.credit(CHEAP, true, 2.0), 0.45 * 0.8, epsilon = 1e-15);
        let costly = EnergyMeasure {
            c_act: 0.2,
            ..CHEAP
        };
        assert_eq!(t.credit(costly, true, 2.0), 0.0);
        assert_eq!(t.credit(CHEAP, false, 2.0), 0.0);
        assert_eq!(t.credit(CHEAP, true, 2.6), 0.0);
        let slow = EnergyMeasure {
            speed: 0.3,
            ..CHEAP
        };
        assert_eq!(t.credit(slow, true, 2.0), 0.0);
    }

    /// Out-of-range settings are typed errors naming the field.
    #[test]
    fn settings_are_checked() {
        assert!(EnergyTerm::default().validate().is_ok());
        let bad = EnergyTerm {
            scale: 0.0,
            ..EnergyTerm::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(ExperimentError::Config {
                field: "evaluation.energy.scale",
                ..
            })
        ));
        let nan = EnergyTerm {
            speed_floor: f64::NAN,
            ..EnergyTerm::default()
        };
        assert!(matches!(
            nan.validate(),
            Err(ExperimentError::Config {
                field: "evaluation.energy.speed_floor",
                ..
            })
        ));
    }
}
