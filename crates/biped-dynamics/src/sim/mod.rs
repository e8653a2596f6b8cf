//! The hybrid simulator (documented in the crate docs, section "The hybrid simulator").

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
