//! # biped-dynamics
//!
//! Exact hybrid dynamics of the planar 5-link kneed walker with rolling round feet of
//! the model specification (docs/model.md, revision 4, with the derivation):
//!
//! - [`ModelParams`] (model Table 1 / §10 JSON) → [`ModelParams::check`] → [`Model`];
//! - hand-written Lagrangian terms ([`Model::mass_matrix`], [`Model::bias`],
//!   [`Model::gravity_terms`]) and the constrained solve with knee stops
//!   ([`Model::accelerations`]), the ground force, energies;
//! - impact maps ([`Model::heel_strike`], [`Model::knee_stop_impact`]);
//! - an event-locating DOP853 integrator ([`integrate`]) that knows nothing of bipeds;
//! - the hybrid simulator [`Walker`], which runs one step at a time under a torque
//!   law ([`Actuation`]) and reports a [`StepOutcome`]: a heel strike or a [`Failure`].
//!
//! ```
//! use biped_dynamics::{ModelParams, Passive, WalkProgress, StepOutcome, Variant, Walker};
//! let model = ModelParams::default().check(Variant::KneeLocked).unwrap();
//! let mut run = WalkProgress::from_initial(&model, std::f64::consts::FRAC_PI_6, 1.0).unwrap();
//! let mut walker = Walker::new(model);
//! match walker.step(&mut run, &mut Passive, &mut ()).unwrap() {
//!     StepOutcome::HeelStrike(step) => assert!(step.t > 0.0),
//!     StepOutcome::Failed(f) => println!("failed: {:?}", f.failure),
//! }
//! ```
#![warn(missing_docs)]
// Index loops mirror the component notation of the derivation (M_ik, A_ik c_k ...);
// iterator chains would hide the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod actuation;
mod build;
pub mod dynamics;
pub mod error;
mod force_rates;
pub mod impact;
mod interval;
pub mod kinematics;
mod locked_force_rates;
pub mod model;
pub mod params;
pub mod sim;
pub mod state;
pub mod trajectory;

/// The event-locating integrator, re-exported from the `hybrid-ode` crate (it knows
/// nothing of bipeds; the simulator builds its hybrid system on it).
pub use hybrid_ode as integrate;

pub use actuation::{Actuation, ActuatorTorques, MotionRegion, Observation, Passive, StepStart};
pub use dynamics::{Accelerations, JointTorques, Locks};
pub use error::{ParamsError, SimError};
pub use impact::{FreeVelocity, HeelStrikeImpact, KneeStopImpact};
pub use kinematics::{Point, Pose};
pub use model::Model;
pub use params::{Foot, KneeLimits, Link, ModelParams, PointFootCompass, Variant};
pub use sim::{
    Accuracy, Failure, FailureRecord, Leg, STATE_DIM, SimEvent, SimObserver, SimOptions,
    StanceLock, StepOutcome, StepRecord, StepStats, WalkProgress, Walker, Work,
};
pub use state::{FULL_STATE_TOLERANCE, FullState, KneeState, Knees, WalkerState};
pub use trajectory::{TrajectoryRecorder, TrajectorySample};
