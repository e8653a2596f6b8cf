//! States (documented in the crate docs, section "States").

use serde::{Deserialize, Serialize};

use crate::dynamics::Locks;
use crate::error::SimError;
use crate::model::Model;
use crate::params::Variant;

/// Discrete state of one knee.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KneeState {
    /// Moving freely between its stops.
    Free,
    /// Held at the extension stop κ = κ_min.
    AtExtensionStop,
    /// Held at the flexion stop κ = κ_max.
    AtFlexionStop,
}

impl KneeState {
    /// Whether the knee is held at a stop.
    pub fn is_locked(self) -> bool {
        self != KneeState::Free
    }
}

/// Discrete state of both knees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Knees {
    /// Stance-leg knee.
    pub stance: KneeState,
    /// Swing-leg knee.
    pub swing: KneeState,
}

impl Knees {
    /// Both knees at their extension stops (straight legs).
    pub const STRAIGHT: Knees = Knees {
        stance: KneeState::AtExtensionStop,
        swing: KneeState::AtExtensionStop,
    };

    /// The knees held rigid in the dynamics.
    pub fn locks(self) -> Locks {
        Locks {
            stance: self.stance.is_locked(),
            swing: self.swing.is_locked(),
        }
    }
}

/// How far (rad for knees, m for the swing sole) a full state may lie outside the
/// knee stops or below the ground before it is refused (model §5: 1e-12).
pub const FULL_STATE_TOLERANCE: f64 = 1e-12;

/// A full state in the convention of model §3, whatever the simulator uses inside:
/// absolute segment angles φ (e(φ) = (sin φ, −cos φ) from the proximal to the distal
/// end, φ = 0 along the slope normal, φ > 0 puts the distal end downhill) and their rates.
/// Leg 1 is the stance leg.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FullState {
    /// (φ_thigh,st, φ_shank,st, φ_thigh,sw, φ_shank,sw) \[rad\].
    pub angles: [f64; 4],
    /// (φ̇_thigh,st, φ̇_shank,st, φ̇_thigh,sw, φ̇_shank,sw) \[rad/s\].
    pub rates: [f64; 4],
}

impl FullState {
    /// Names of the eight components, in order (used in error messages).
    pub const FIELD_NAMES: [&'static str; 8] = [
        "phi_thigh_stance",
        "phi_shank_stance",
        "phi_thigh_swing",
        "phi_shank_swing",
        "rate_thigh_stance",
        "rate_shank_stance",
        "rate_thigh_swing",
        "rate_shank_swing",
    ];

    /// From (φ1, φ2, φ3, φ4, φ̇1, φ̇2, φ̇3, φ̇4) in the order of [`FullState::FIELD_NAMES`].
    pub fn from_array(v: [f64; 8]) -> FullState {
        FullState {
            angles: [v[0], v[1], v[2], v[3]],
            rates: [v[4], v[5], v[6], v[7]],
        }
    }

    /// The eight components in the order of [`FullState::FIELD_NAMES`].
    pub fn to_array(&self) -> [f64; 8] {
        let (a, r) = (self.angles, self.rates);
        [a[0], a[1], a[2], a[3], r[0], r[1], r[2], r[3]]
    }

    /// The full state of a simulator state (its configuration and rates; the rolling
    /// origin, time and knee locks are not part of it).
    pub fn of(state: &WalkerState) -> FullState {
        let (q, qd) = (state.q, state.qd);
        FullState {
            angles: [q[1], q[0], q[2], q[3]],
            rates: [qd[1], qd[0], qd[2], qd[3]],
        }
    }

    /// The model-§5 (θ, ω) posture written as a full state (straight legs at ±θ/2,
    /// every segment turning at −ω); valid for κ_min = 0.
    pub fn straight(theta: f64, omega: f64) -> FullState {
        let h = 0.5 * theta;
        FullState {
            angles: [h, h, -h, -h],
            rates: [-omega; 4],
        }
    }
}

/// The knee state of one leg of a full state (see [`WalkerState::from_full_state`]);
/// puts a knee within the tolerance of a stop exactly on it.
fn knee_start(
    model: &Model,
    q: &mut [f64; 4],
    qd: &[f64; 4],
    stance: bool,
) -> Result<KneeState, SimError> {
    let knee = model.params().knee;
    // Internal order: (stance shank, stance thigh, swing thigh, swing shank).
    let (thigh, shank) = if stance { (1, 0) } else { (2, 3) };
    let kappa = q[thigh] - q[shank];
    let rate = qd[thigh] - qd[shank];
    let (field, rate_field) = if stance {
        ("knee_stance", "knee_rate_stance")
    } else {
        ("knee_swing", "knee_rate_swing")
    };
    let tol = FULL_STATE_TOLERANCE;
    if kappa < knee.min - tol || kappa > knee.max + tol {
        return Err(SimError::InvalidState {
            field,
            value: kappa,
            reason: "the knee angle is outside its stops",
        });
    }
    let at_min = kappa - knee.min <= tol;
    let at_max = knee.max - kappa <= tol;
    if model.variant() == Variant::KneeLocked && !(at_min && rate == 0.0) {
        return Err(SimError::InvalidState {
            field: if at_min { rate_field } else { field },
            value: if at_min { rate } else { kappa },
            reason: "knee-locked: the knees are rigid at their extension stop",
        });
    }
    if (at_min && rate < 0.0) || (at_max && rate > 0.0) {
        return Err(SimError::InvalidState {
            field: rate_field,
            value: rate,
            reason: "the knee is at a stop and closes into it",
        });
    }
    if !(at_min || at_max) {
        return Ok(KneeState::Free);
    }
    let stop = if at_min { knee.min } else { knee.max };
    q[shank] = q[thigh] - stop;
    Ok(match (rate == 0.0, at_min) {
        (false, _) => KneeState::Free,
        (true, true) => KneeState::AtExtensionStop,
        (true, false) => KneeState::AtFlexionStop,
    })
}

/// The walker's full hybrid state at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WalkerState {
    /// Time \[s\].
    pub t: f64,
    /// Link angles (stance shank, stance thigh, swing thigh, swing shank) \[rad\].
    pub q: [f64; 4],
    /// Link angular velocities \[rad/s\].
    pub qd: [f64; 4],
    /// Rolling origin: the stance foot's arc centre is at x = `roll_origin` − R q₀.
    pub roll_origin: f64,
    /// Discrete knee states.
    pub knees: Knees,
}

impl WalkerState {
    /// The initial condition (θ, ω) of model §5: straight legs at ±θ/2 about the slope
    /// normal through the hip, both feet on the ground, the front foot the stance foot,
    /// every body rotating rigidly about the stance contact with forward angular
    /// velocity ω. The stance contact is at x = 0.
    ///
    /// Defined for κ_min = 0 only (model §5): with a knee offset, straight legs at ±θ/2
    /// would put the rear foot below the ground, so a model with κ_min ≠ 0 is refused
    /// (field `knee.min`) and must start from [`WalkerState::from_full_state`].
    pub fn initial(model: &Model, theta: f64, omega: f64) -> Result<WalkerState, SimError> {
        if !theta.is_finite() || theta.abs() >= std::f64::consts::PI {
            return Err(SimError::InvalidState {
                field: "theta",
                value: theta,
                reason: "must be finite with |θ| < π",
            });
        }
        if !omega.is_finite() {
            return Err(SimError::InvalidState {
                field: "omega",
                value: omega,
                reason: "must be finite",
            });
        }
        let kmin = model.params().knee.min;
        if kmin != 0.0 {
            return Err(SimError::InvalidState {
                field: "knee.min",
                value: kmin,
                reason: "the (θ, ω) start is defined for κ_min = 0 only (a knee offset puts the rear foot below the ground); start from a full state",
            });
        }
        let h = 0.5 * theta;
        // Knees straight at their extension stops: shank = thigh.
        let q = [h, h, -h, -h];
        Ok(WalkerState {
            t: 0.0,
            q,
            qd: [-omega; 4],
            roll_origin: model.foot_radius() * q[0],
            knees: Knees::STRAIGHT,
        })
    }

    /// A caller-given full state (model §5), for any knee offset: leg 1 is the stance
    /// leg, its foot rolling on the ground with the contact P at x = 0, time 0.
    ///
    /// Knees within [`FULL_STATE_TOLERANCE`] of a stop are put exactly on it; a knee at a
    /// stop with zero rate starts locked there (the simulator unlocks it at once if the
    /// stop would have to pull), one moving away from it starts free. Refused with
    /// [`SimError::InvalidState`] naming the field: a non-finite component, a knee outside
    /// its stops by more than the tolerance (`knee_stance`, `knee_swing`), a knee at a
    /// stop closing into it (`knee_rate_stance`, `knee_rate_swing`), the swing sole below
    /// the ground by more than the tolerance (`swing_clearance`), and, knee-locked, a knee
    /// not rigid at its extension stop. A swing sole below h_arm starts unarmed.
    pub fn from_full_state(model: &Model, full: &FullState) -> Result<WalkerState, SimError> {
        for (i, v) in full.angles.iter().chain(full.rates.iter()).enumerate() {
            if !v.is_finite() {
                return Err(SimError::InvalidState {
                    field: FullState::FIELD_NAMES[i],
                    value: *v,
                    reason: "must be finite",
                });
            }
        }
        let [thigh_st, shank_st, thigh_sw, shank_sw] = full.angles;
        let [rate_thigh_st, rate_shank_st, rate_thigh_sw, rate_shank_sw] = full.rates;
        let mut q = [shank_st, thigh_st, thigh_sw, shank_sw];
        let qd = [rate_shank_st, rate_thigh_st, rate_thigh_sw, rate_shank_sw];
        let stance = knee_start(model, &mut q, &qd, true)?;
        let swing = knee_start(model, &mut q, &qd, false)?;
        let clearance = model.swing_clearance(&q);
        if clearance < -FULL_STATE_TOLERANCE {
            return Err(SimError::InvalidState {
                field: "swing_clearance",
                value: clearance,
                reason: "the swing sole is below the ground",
            });
        }
        Ok(WalkerState {
            t: 0.0,
            q,
            qd,
            roll_origin: model.foot_radius() * q[0],
            knees: Knees { stance, swing },
        })
    }

    /// Global x of the stance foot's arc centre (and of the contact point P) \[m\].
    pub fn stance_centre_x(&self, model: &Model) -> f64 {
        self.roll_origin - model.foot_radius() * self.q[0]
    }

    /// Hip position (x, y) in slope coordinates \[m\].
    pub fn hip(&self, model: &Model) -> [f64; 2] {
        model.pose(&self.q, self.stance_centre_x(model)).hip
    }

    /// Inter-thigh angle θ \[rad\].
    pub fn theta(&self) -> f64 {
        Model::theta(&self.q)
    }

    /// Angular velocity about the stance contact ω \[rad/s\] (model §6).
    pub fn omega(&self, model: &Model) -> f64 {
        model.omega(&self.q, &self.qd)
    }

    /// Total mechanical energy T + V \[J\].
    pub fn energy(&self, model: &Model) -> f64 {
        model.kinetic_energy(&self.q, &self.qd)
            + model.potential_energy(&self.q, self.stance_centre_x(model))
    }

    /// Checks that every component is finite.
    pub fn check_finite(&self) -> Result<(), SimError> {
        let all = self.q.iter().chain(self.qd.iter());
        for (i, v) in all.enumerate() {
            if !v.is_finite() {
                return Err(SimError::InvalidState {
                    field: if i < 4 { "q" } else { "qd" },
                    value: *v,
                    reason: "must be finite",
                });
            }
        }
        if !self.t.is_finite() || !self.roll_origin.is_finite() {
            return Err(SimError::InvalidState {
                field: "t",
                value: self.t,
                reason: "time and rolling origin must be finite",
            });
        }
        Ok(())
    }
}
