//! The hybrid simulator: runs the walker from one heel strike to the next (one *step*),
//! locating every guard exactly on the integrator's dense output and applying the
//! discrete transitions of model §4 (heel strike, knee-stop impacts, knee unlock,
//! controller switches, failures).
//!
//! # Simultaneous events
//! Guards are ordered by priority and events that fire at the same instant are handled
//! in this order: Fall, StanceLiftOff, Scuff, heel strike (touchdown), arming, knee
//! reaching a stop, knee unlock, controller switches (in the controller's own order),
//! joint-power kinks.
//!
//! # Work (model §6, revision 5)
//! W_act and W_dist are quadratures of |u·rate| in the integrated state, outside the
//! error norm. Their integrand has a kink wherever a joint's rate crosses zero while its
//! torque is on; each moving joint's power u·rate (controller's and disturbance's) is a
//! grazing guard, so every such crossing ends a segment and the integrator's steps only
//! integrate smooth pieces (an event state's works are integrated afresh up to the
//! event, [`crate::integrate::HybridOde::quadrature_rates`]). Torque switches are events
//! already. W_act is held to 1e-8 relative at the default accuracy.
//!
//! # Touchdown (model §4, revision 4)
//! A knee-free step starts unarmed (its swing sole at c = 0 at the (θ, ω) start, −δ after
//! a touchdown); the touchdown arms when the clearance c rises through h_arm
//! ([`SimOptions::arming_height`], 1 mm), or from the start if c ≥ h_arm there. Armed, a
//! touchdown is c falling through δ ([`SimOptions::contact_tolerance`], 1e-9 m); unarmed, c
//! falling through c₀ − δ is [`Failure::Scuff`]. Every guard is grazing (model §4, event
//! accuracy), so a dip through its level inside one integrator step is found.
//!
//! # Resolving the knees
//! After every discrete change the simulator *resolves* the knees (`resolve_knees`) at that same instant: a locked
//! knee whose stop would have to pull unlocks, a free knee at a stop that moves or
//! accelerates into it locks (with an impact if it moves). This is how the model's
//! "unlocks the instant that torque crosses zero, including at a torque switch" is
//! realised: a switch that flips the sign of a stop torque unlocks the knee at the
//! switch itself, and a step that starts with the swing knee flexing unlocks it at the
//! heel strike that starts the step.

mod options;
mod records;
mod segment;
mod walker;

pub use options::{Accuracy, SimOptions, StanceLock};
pub use records::{
    Failure, FailureRecord, Leg, SimEvent, SimObserver, StepOutcome, StepRecord, StepStats,
    WalkProgress, Work,
};
pub use walker::Walker;

use segment::*;
use walker::*;

use crate::actuation::{Actuation, ActuatorTorques, MotionRegion, Observation, StepStart};
use crate::dynamics::{Accelerations, JointTorques, Locks};
use crate::error::SimError;
use crate::impact::swap_legs;
use crate::integrate::{
    DenseStep, Direction, Dop853, EventState, GuardSpec, HybridOde, SegmentEnd, StageSampled,
    StepRegion, StopCause, Tolerances,
};
use crate::model::Model;
use crate::params::Variant;
use crate::state::{FullState, KneeState, Knees, WalkerState};
use serde::{Deserialize, Serialize};

/// Dimension of the integrated state: q (4), q̇ (4), W_act, W_dist, signed joint work.
pub const STATE_DIM: usize = 11;
