//! # biped-dynamics
//!
//! Exact hybrid dynamics of the planar 5-link kneed walker with rolling round feet of
//! the model specification (docs/model.md, revision [`MODEL_REVISION`], with the
//! derivation):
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
//!
//! Every item has one path, at the root; the integrator is the crate `hybrid_ode`,
//! re-exported as [`integrate`].
//!
//! ## Actuation
//! The torque-law interface a controller implements to drive the walker, and the
//! passive law (no torques at all).
//!
//! A torque law must be smooth in (t, state) between its own switches: every
//! discontinuity (a pulse ending, a phase change) must be a switching function that the
//! simulator locates exactly and reports through [`Actuation::on_switch`]. Time
//! thresholds are switching functions of the form t − t_switch (rising).
//!
//! ## Equations of motion
//! Hand-written Lagrangian dynamics of the rolling-foot chain: mass matrix M(q),
//! Coriolis/centrifugal terms h(q, q̇), gravity G(q), generalized joint forces, the
//! knee-stop constraints, the stance foot's ground force, and the energies.
//!
//! Equations of motion (docs/model.md §3): M q̈ + h + G = Q(u) + Aᵀλ, A q̈ = 0, where the
//! rows of A are the knee angles' gradients of the knees that are locked at a stop and λ
//! are the torques the stops supply. They are solved in reduced coordinates: a locked
//! knee makes its thigh and shank move as one, so q̇ = S q̇ᵣ with a 0/1 matrix S, and
//! (SᵀMS) q̈ᵣ = Sᵀ(Q − h − G). The stop torques follow from the residual of the full
//! equations.
//!
//! ## Errors
//! Errors: invalid parameters or states, and numerical breakdown of a simulation.
//!
//! A walker that falls is *not* an error: see [`crate::Failure`]. These errors are for
//! inputs that cannot be simulated and for simulations that cannot continue.
//!
//! ## Impact maps
//! Impact maps: heel strike and knee-stop impacts (model §4), both perfectly inelastic.
//!
//! Both are solved the same way, in *free* coordinates u = (ẋ_C, ẏ_C, φ̇₁…φ̇₄) where the
//! stance foot's arc centre C is released from the ground: the extended mass matrix Mₑ
//! and the impulse balance Mₑ(u⁺ − u⁻) = CᵀΛ with the velocity constraints C u⁺ = 0
//! of the contacts and knees that are rigid through the impact. This is the
//! Mₑ-orthogonal projection of u⁻ onto the constraint set, so kinetic energy never
//! increases (docs/model.md §5). The linear system is the KKT matrix
//! [[Mₑ, −Cᵀ], [C, 0]], solved by LU, which also works when Mₑ alone is singular (the
//! massless shanks of the point-foot compass gait, whose knees are rigid).
//!
//! ## Kinematics
//! Kinematics: positions and velocities of the named points (hip H, knees K, ankles A,
//! foot arc centres C, stance contact P) and the observables of model §6 that depend on
//! the configuration alone (θ, ω, hip height, foot clearance and lead).
//!
//! Every point is p = C_stance + Σᵢ cᵢ e(φᵢ), with C_stance = (x_C, R) and
//! e(φ) = (sin φ, −cos φ); its velocity is (−R φ̇₁, 0) + Σᵢ cᵢ e′(φᵢ) φ̇ᵢ with
//! e′(φ) = (cos φ, sin φ).
//!
//! ## The model
//! The validated model: the rigid-body chain of the rolling-foot walker written as point
//! masses and link inertias, with the constants of its Lagrangian precomputed.
//!
//! Generalized coordinates (absolute segment angles, model §3 convention, e(φ) =
//! (sin φ, −cos φ) from proximal to distal end):
//!
//! | index | angle |
//! |---|---|
//! | 0 | stance shank φ₁ |
//! | 1 | stance thigh φ₂ |
//! | 2 | swing thigh φ₃ |
//! | 3 | swing shank φ₄ |
//!
//! The stance foot's arc centre C sits at height R and rolls without slipping, so its
//! position is x_C = x₀ − R φ₁ (x₀ a constant per step). Every material point j of the
//! walker is then p_j = C + Σᵢ c_{ji} e(φᵢ) with constant coefficients c_{ji}: the whole
//! Lagrangian is built from the constants A_{ik} = Σ_j m_j c_{ji} c_{jk} and
//! b_i = Σ_j m_j c_{ji} (docs/model.md derives it).
//!
//! ## Physical parameters
//! Physical parameters (model specification §2 and §10): the unchecked, serde-loadable
//! [`ModelParams`], and [`ModelParams::check`], which turns them into a validated
//! [`Model`] that can simulate.
//!
//! Defaults are the model's Table 1. A JSON file in the model's §10 shape overrides any
//! subset of fields; missing fields keep their defaults.
//!
//! ## The hybrid simulator
//! The hybrid simulator: runs the walker from one heel strike to the next (one *step*),
//! locating every guard exactly on the integrator's dense output and applying the
//! discrete transitions of model §4 (heel strike, knee-stop impacts, knee unlock,
//! controller switches, failures).
//!
//! ### Simultaneous events
//! Guards are ordered by priority and events that fire at the same instant are handled
//! in this order: Fall, StanceLiftOff, Scuff, heel strike (touchdown), arming, knee
//! reaching a stop, knee unlock, controller switches (in the controller's own order),
//! joint-power kinks.
//!
//! ### Work (model §6, revision 5)
//! W_act and W_dist are quadratures of |u·rate| in the integrated state, outside the
//! error norm. Their integrand has a kink wherever a joint's rate crosses zero while its
//! torque is on; each moving joint's power u·rate (controller's and disturbance's) is a
//! grazing guard, so every such crossing ends a segment and the integrator's steps only
//! integrate smooth pieces (an event state's works are integrated afresh up to the
//! event, [`crate::integrate::HybridOde::quadrature_rates`]). Torque switches are events
//! already. W_act is held to 1e-8 relative at the default accuracy.
//!
//! ### Touchdown (model §4, revision 4)
//! A knee-free step starts unarmed (its swing sole at c = 0 at the (θ, ω) start, −δ after
//! a touchdown); the touchdown arms when the clearance c rises through h_arm
//! ([`SimOptions::arming_height`], 1 mm), or from the start if c ≥ h_arm there. Armed, a
//! touchdown is c falling through δ ([`SimOptions::contact_tolerance`], 1e-9 m); unarmed, c
//! falling through c₀ − δ is [`Failure::Scuff`]. Every guard is grazing (model §4, event
//! accuracy), so a dip through its level inside one integrator step is found.
//!
//! ### Resolving the knees
//! After every discrete change the simulator *resolves* the knees (`resolve_knees`) at that same instant: a locked
//! knee whose stop would have to pull unlocks, a free knee at a stop that moves or
//! accelerates into it locks (with an impact if it moves). This is how the model's
//! "unlocks the instant that torque crosses zero, including at a torque switch" is
//! realised: a switch that flips the sign of a stop torque unlocks the knee at the
//! switch itself, and a step that starts with the swing knee flexing unlocks it at the
//! heel strike that starts the step.
//!
//! ## States
//! The hybrid state of the walker: continuous configuration and rates, the stance foot's
//! rolling origin, and the discrete state of each knee.
//!
//! ## Trajectories
//! Dense trajectory recording: every link's position at a fixed sampling interval
//! (e.g. 50 ms for stick diagrams, 1 ms for plots). A [`SimObserver`]; when no
//! recorder is attached the simulator builds no interpolant at all.
#![warn(missing_docs)]
// Index loops mirror the component notation of the derivation (M_ik, A_ik c_k ...);
// iterator chains would hide the equations they implement.
#![allow(clippy::needless_range_loop)]

mod actuation;
mod build;
mod dynamics;
mod error;
mod force_rates;
mod impact;
mod interval;
mod kinematics;
mod locked_force_rates;
mod model;
mod params;
mod sim;
mod state;
mod trajectory;

pub use actuation::{Actuation, ActuatorTorques, MotionRegion, Observation, Passive, StepStart};
pub use dynamics::{Accelerations, JointTorques, Locks, joint_rates};
pub use error::{ParamsError, SimError};
/// The event-locating integrator, re-exported from the `hybrid-ode` crate (it knows
/// nothing of bipeds; the simulator builds its hybrid system on it).
pub use hybrid_ode as integrate;

/// The revision of the model specification (docs/model.md) this simulator implements
/// (revision 5: joint-power kinks located as events, exact actuator work, the 1 ms
/// grazing resolution).
pub const MODEL_REVISION: u32 = 5;
pub use impact::{FreeVelocity, HeelStrikeImpact, KneeStopImpact, swap_legs};
pub use kinematics::{Point, Pose};
pub use model::{Model, STANCE_SHANK, STANCE_THIGH, SWING_SHANK, SWING_THIGH};
pub use params::{
    Foot, GRAVITY_RANGE, KneeLimits, LENGTH_RANGE, Link, MAX_ABS_KNEE, MAX_ABS_SLOPE, MAX_INERTIA,
    MAX_MASS, MAX_PARAMS_FILE_BYTES, ModelParams, PointFootCompass, Variant,
};
pub use sim::{
    Accuracy, Failure, FailureRecord, Leg, STATE_DIM, SimEvent, SimObserver, SimOptions,
    StanceLock, StepOutcome, StepRecord, StepStats, WalkProgress, Walker, Work,
};
pub use state::{FULL_STATE_TOLERANCE, FullState, KneeState, Knees, WalkerState};
pub use trajectory::{TrajectoryRecorder, TrajectorySample};
