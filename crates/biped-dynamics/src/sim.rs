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
//! # Settling
//! After every discrete change the simulator *settles* the knees at that same instant: a locked
//! knee whose stop would have to pull unlocks, a free knee at a stop that moves or
//! accelerates into it locks (with an impact if it moves). This is how the model's
//! "unlocks the instant that torque crosses zero, including at a torque switch" is
//! realised: a switch that flips the sign of a stop torque unlocks the knee at the
//! switch itself, and a step that starts with the swing knee flexing unlocks it at the
//! heel strike that starts the step.

use crate::actuation::{Actuation, ActuatorTorques, MotionRegion, Observation, StepStart};
use crate::dynamics::{Accelerations, JointTorques, Locks};
use crate::error::SimError;
use crate::impact::swap_legs;
use crate::integrate::{
    DenseStep, Direction, Dop853, EventState, GuardSpec, HybridOde, SegmentEnd, StepRegion,
    StopCause, Tolerances,
};
use crate::model::Model;
use crate::params::Variant;
use crate::state::{FullState, KneeState, Knees, WalkerState};
use serde::{Deserialize, Serialize};

/// Dimension of the integrated state: q (4), q̇ (4), W_act, W_dist, signed joint work.
pub const STATE_DIM: usize = 11;

/// How the stance knee is held when it is at its stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StanceLock {
    /// The model's unilateral stop: unlocks when its torque would have to pull.
    #[default]
    Unilateral,
    /// A latch: once at the stop the stance knee stays straight whatever the torque
    /// (some published kneed walkers assume it).
    Bilateral,
}

/// A named accuracy of the simulator (model §4, event accuracy).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Accuracy {
    /// The accuracy the model's observables are held to (rtol 1e-10, atol 1e-12, every
    /// guard grazing, the force guards included, at the 1 ms grazing resolution): every
    /// guard located to |g| ≤ 1e-12, every excursion of 1 ms or longer found,
    /// observables to 1e-6, W_act to 1e-8.
    #[default]
    Default,
    /// A faster accuracy for learning (rtol 1e-7, atol 1e-9; the force guards — stance
    /// lift-off, knee unlock — are located exactly but not screened for dips inside an
    /// integrator step, and the kinematic guards are screened at ten fixed samples per
    /// step, without the 1 ms resolution). **Not** held to the model's event accuracy: an episode's θ_n
    /// agree with the default accuracy to about 1e-5 over 50 steps, and near-flip gaits
    /// may end differently.
    Training,
}

impl Accuracy {
    /// Every accuracy, the default first.
    pub const ALL: [Accuracy; 2] = [Accuracy::Default, Accuracy::Training];

    /// The snake-case name (`default`, `training`).
    pub fn name(self) -> &'static str {
        match self {
            Accuracy::Default => "default",
            Accuracy::Training => "training",
        }
    }

    /// The accuracy with this name.
    pub fn from_name(name: &str) -> Option<Accuracy> {
        Accuracy::ALL.into_iter().find(|a| a.name() == name)
    }

    /// The integrator tolerances of this accuracy.
    pub fn tolerances(self) -> Tolerances {
        match self {
            Accuracy::Default => Tolerances::default(),
            Accuracy::Training => Tolerances {
                rtol: 1e-7,
                atol: 1e-9,
                // Not held to the 1 ms grazing resolution: ten fixed samples per step.
                graze_resolution: f64::INFINITY,
                ..Tolerances::default()
            },
        }
    }
}

/// Simulation options (numerics and failure thresholds). `Default` is the model's, at
/// [`Accuracy::Default`]; [`SimOptions::with_accuracy`] gives another named accuracy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Integrator tolerances.
    pub tolerances: Tolerances,
    /// Fall when the hip height drops below this fraction of the leg length (**paper**: 0.8).
    pub fall_fraction: f64,
    /// Stalled when a step lasts longer than this \[s\] (**model**: 3).
    pub stall_time: f64,
    /// Stance knee latch model.
    pub stance_lock: StanceLock,
    /// Touchdown arming height h_arm \[m\] (**model** §4, revision 4: 1 mm). A knee-free
    /// step's touchdown is armed once the swing sole's clearance c rises through it; a
    /// step that starts with c ≥ h_arm is armed from its start.
    pub arming_height: f64,
    /// Contact tolerance δ \[m\] (**model** §4: 1e-9). Once armed, the swing foot touches
    /// down where c falls through δ (so a tangential touch is a touchdown); an unarmed
    /// foot that falls through c₀ − δ scuffs (`Failure::Scuff`).
    pub contact_tolerance: f64,
    /// A touchdown with the swing foot at most this far ahead of the stance foot is a
    /// stumble \[m\] (**model** §4: 0.1 mm, which absorbs the δ-offset of a tangential
    /// touch at the pass).
    pub stumble_threshold: f64,
    /// Whether the force guards (stance lift-off, knee unlock) take part in grazing
    /// detection (model §4, event accuracy: `true`). They are screened at the stage
    /// states and, where a stage gap is wider than the tolerances' `graze_resolution`
    /// (1 ms), at extra samples that cost a dynamics solve each; the kinematic guards are
    /// always grazing.
    pub grazing_force_guards: bool,
    /// How the integrator produces the state at an event. The model's default is
    /// [`EventState::Interpolant`]: the guards are located on the step's 7th-order dense
    /// output, so |g| ≤ 1e-12 holds at the reported state as the model asks, and no
    /// extra step is taken (θ_n of 50-step walks within 1e-10 of
    /// [`EventState::Restep`], at 17 % fewer right-hand-side evaluations).
    pub event_state: EventState,
    /// A heel strike whose old stance contact moves into the ground faster than this is
    /// `NoLiftOff` \[m/s\] (a rounding guard around the model's zero).
    pub lift_off_tolerance: f64,
    /// Chattering: this many discrete events ...
    pub chatter_events: usize,
    /// ... within this window \[s\] end the run with [`SimError::Chattering`].
    pub chatter_window: f64,
    /// Hard cap on discrete events in one step.
    pub max_events_per_step: usize,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            tolerances: Tolerances::default(),
            fall_fraction: 0.8,
            stall_time: 3.0,
            stance_lock: StanceLock::Unilateral,
            arming_height: 1e-3,
            contact_tolerance: 1e-9,
            stumble_threshold: 1e-4,
            grazing_force_guards: true,
            event_state: EventState::Interpolant,
            lift_off_tolerance: 1e-12,
            chatter_events: 64,
            chatter_window: 1e-9,
            max_events_per_step: 10_000,
        }
    }
}

impl SimOptions {
    /// The model's options at a named accuracy (tolerances and grazing of the force
    /// guards; every threshold keeps the model's default).
    pub fn with_accuracy(accuracy: Accuracy) -> SimOptions {
        SimOptions {
            tolerances: accuracy.tolerances(),
            grazing_force_guards: accuracy == Accuracy::Default,
            ..SimOptions::default()
        }
    }

    /// Checks the options, naming a bad field.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |field, value, reason| {
            Err(SimError::InvalidOption {
                field,
                value,
                reason,
            })
        };
        if !(self.fall_fraction.is_finite() && self.fall_fraction < 1.0) {
            return bad(
                "fall_fraction",
                self.fall_fraction,
                "must be finite and < 1",
            );
        }
        if !(self.stall_time.is_finite() && self.stall_time > 0.0) {
            return bad("stall_time", self.stall_time, "must be positive");
        }
        if !(self.contact_tolerance.is_finite() && self.contact_tolerance >= 0.0) {
            return bad(
                "contact_tolerance",
                self.contact_tolerance,
                "must be finite and ≥ 0",
            );
        }
        if !(self.arming_height.is_finite() && self.arming_height > self.contact_tolerance) {
            return bad(
                "arming_height",
                self.arming_height,
                "must be finite and greater than contact_tolerance",
            );
        }
        if !(self.stumble_threshold.is_finite() && self.stumble_threshold >= 0.0) {
            return bad("stumble_threshold", self.stumble_threshold, "must be ≥ 0");
        }
        if !(self.lift_off_tolerance.is_finite() && self.lift_off_tolerance >= 0.0) {
            return bad(
                "lift_off_tolerance",
                self.lift_off_tolerance,
                "must be finite and ≥ 0",
            );
        }
        if !(self.chatter_window.is_finite() && self.chatter_window > 0.0) {
            return bad("chatter_window", self.chatter_window, "must be positive");
        }
        if self.chatter_events < 2 {
            return bad("chatter_events", self.chatter_events as f64, "must be ≥ 2");
        }
        self.tolerances
            .validate()
            .map_err(|source| SimError::Integration { t: 0.0, source })
    }
}

/// Why a walk ended (model §6). Not an error: a normal result of a simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// Hip height below 80 % of the leg length.
    Fall,
    /// The stance foot's normal force would become negative.
    StanceLiftOff,
    /// After a heel strike the old stance foot would move into the ground.
    NoLiftOff,
    /// A step lasted longer than the stall time (3 s).
    Stalled,
    /// Knee-free: the swing foot came back through c₀ − δ before its touchdown armed
    /// (it scuffed along the ground instead of stepping; model §4, revision 4).
    Scuff,
}

impl Failure {
    /// The model's name in snake case (`fall`, `stance_lift_off`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Failure::Fall => "fall",
            Failure::StanceLiftOff => "stance_lift_off",
            Failure::NoLiftOff => "no_lift_off",
            Failure::Stalled => "stalled",
            Failure::Scuff => "scuff",
        }
    }
}

/// Work done during one step \[J\].
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Work {
    /// ∫ Σ |u·rate| dt of the controller's torques (W_act).
    pub actuator: f64,
    /// ∫ Σ |u·rate| dt of disturbance torques (W_dist).
    pub disturbance: f64,
    /// ∫ Σ u·rate dt of all joint torques, signed (for energy balances).
    pub joints_signed: f64,
}

impl Work {
    /// Component-wise sum.
    pub fn plus(self, o: Work) -> Work {
        Work {
            actuator: self.actuator + o.actuator,
            disturbance: self.disturbance + o.disturbance,
            joints_signed: self.joints_signed + o.joints_signed,
        }
    }
}

/// Discrete events and impact bookkeeping within one step.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct StepStats {
    /// Kinetic energy lost in impacts (knee stops and the heel strike) \[J\].
    pub impact_loss: f64,
    /// Knee-stop impacts.
    pub knee_impacts: usize,
    /// Knee-stop impacts whose ground impulse would have had to pull (model §4).
    pub pulling_knee_impacts: usize,
    /// Discrete events handled.
    pub events: usize,
}

/// A completed step: the state right after the heel strike that ends it (model §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// n: the index of the heel strike (1 for the first).
    pub index: usize,
    /// t_n: time of the heel strike \[s\].
    pub t: f64,
    /// Duration of the step that ended here \[s\].
    pub duration: f64,
    /// θ_n right after the impact \[rad\].
    pub theta: f64,
    /// ω_n right after the impact \[rad/s\].
    pub omega: f64,
    /// x(H) right after the impact \[m\].
    pub x_hip: f64,
    /// Whether the touchdown was a stumble (swing foot not ahead).
    pub stumble: bool,
    /// Ground impulse on the new stance foot (along, normal) [N·s].
    pub contact_impulse: [f64; 2],
    /// Work during the step.
    pub work: Work,
    /// Impact bookkeeping during the step.
    pub stats: StepStats,
    /// Full post-impact state (new stance leg first).
    pub state: WalkerState,
}

/// A step that ended in a failure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailureRecord {
    /// Why.
    pub failure: Failure,
    /// The failure instant (model §6: the crossing, the impact, or t_n + 3 s) \[s\].
    pub t: f64,
    /// x(H) at that instant \[m\].
    pub x_hip: f64,
    /// Work during the failed step up to that instant.
    pub work: Work,
    /// Impact bookkeeping during the failed step.
    pub stats: StepStats,
    /// State at the failure instant (for NoLiftOff: just before the impact).
    pub state: WalkerState,
}

/// Outcome of one step: a heel strike or a failure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[allow(clippy::large_enum_variant)]
pub enum StepOutcome {
    /// The step ended in a heel strike; the walker goes on.
    HeelStrike(StepRecord),
    /// The step ended in a failure.
    Failed(FailureRecord),
}

/// The leg a knee belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Leg {
    /// Stance leg.
    Stance,
    /// Swing leg.
    Swing,
}

/// A discrete event, reported to observers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SimEvent {
    /// Heel strike (before the legs swap).
    HeelStrike {
        /// Time \[s\].
        t: f64,
        /// Stumble flag.
        stumble: bool,
    },
    /// Knee-free: the swing sole's clearance rose through h_arm (touchdown armed).
    Armed {
        /// Time \[s\].
        t: f64,
        /// The clearance c at that instant \[m\] (h_arm to the event accuracy, 1e-12 m).
        clearance: f64,
    },
    /// Knee-locked variant: a touchdown guard crossing that is not a heel strike.
    IgnoredTouchdown {
        /// Time \[s\].
        t: f64,
    },
    /// A knee locked at a stop.
    KneeLock {
        /// Time \[s\].
        t: f64,
        /// Which knee.
        leg: Leg,
        /// The stop.
        stop: KneeState,
        /// Whether it arrived with velocity (an impact).
        impact: bool,
    },
    /// A knee left its stop.
    KneeUnlock {
        /// Time \[s\].
        t: f64,
        /// Which knee.
        leg: Leg,
    },
    /// Controller switching function fired.
    Switch {
        /// Time \[s\].
        t: f64,
        /// Index of the switching function.
        index: usize,
    },
    /// The walk failed.
    Failed {
        /// Time \[s\].
        t: f64,
        /// Why.
        failure: Failure,
    },
}

/// Observer of a simulation: every method defaults to doing nothing.
pub trait SimObserver {
    /// Whether [`SimObserver::on_dense`] should be called (costs an interpolant per step).
    fn wants_dense(&self) -> bool {
        false
    }
    /// Called after every accepted integrator step with its dense interpolant; the
    /// state layout is q (0..4), q̇ (4..8), works (8..11). `roll_origin` locates the
    /// stance foot (constant within a step).
    fn on_dense(&mut self, _model: &Model, _dense: &DenseStep<STATE_DIM>, _roll_origin: f64) {}
    /// Called for every discrete event.
    fn on_event(&mut self, _event: &SimEvent) {}
}

impl SimObserver for () {}

impl<O: SimObserver + ?Sized> SimObserver for &mut O {
    fn wants_dense(&self) -> bool {
        (**self).wants_dense()
    }
    fn on_dense(&mut self, model: &Model, dense: &DenseStep<STATE_DIM>, roll_origin: f64) {
        (**self).on_dense(model, dense, roll_origin)
    }
    fn on_event(&mut self, event: &SimEvent) {
        (**self).on_event(event)
    }
}

/// How far a walk has come: the hybrid state at the start of the next step, that step's
/// index, and whether a stumble started it. [`Walker::step`] advances it by one step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WalkProgress {
    /// Current state (the start of the next step).
    pub state: WalkerState,
    /// Index of the step about to run (0 at the initial condition).
    pub step_index: usize,
    /// Whether the heel strike that started the current step was a stumble.
    pub started_by_stumble: bool,
}

impl WalkProgress {
    /// A run from the model-§5 initial condition (θ, ω).
    pub fn from_initial(model: &Model, theta: f64, omega: f64) -> Result<WalkProgress, SimError> {
        Ok(WalkProgress {
            state: WalkerState::initial(model, theta, omega)?,
            step_index: 0,
            started_by_stumble: false,
        })
    }

    /// A run from a caller-given full state (model §5; required when κ_min ≠ 0), checked
    /// by [`WalkerState::from_full_state`].
    pub fn from_full_state(model: &Model, full: &FullState) -> Result<WalkProgress, SimError> {
        Ok(WalkProgress {
            state: WalkerState::from_full_state(model, full)?,
            step_index: 0,
            started_by_stumble: false,
        })
    }
}

/// The simulator: a validated model, options and a warm-started integrator.
#[derive(Clone, Debug)]
pub struct Walker {
    model: Model,
    options: SimOptions,
    integrator: Dop853<STATE_DIM>,
}

/// What a guard in the current mode watches, in priority order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum GuardKind {
    Fall,
    StanceLiftOff,
    /// Knee-free, unarmed: c falls through c₀ − δ.
    Scuff,
    /// Knee-free, armed: c falls through δ; knee-locked: the compass-gait guard.
    HeelStrike,
    /// Knee-free, unarmed: c rises through h_arm.
    Arm,
    KneeExtensionStop(Leg),
    KneeFlexionStop(Leg),
    Unlock(Leg),
    Switch(usize),
    /// A joint's power u·rate (joint 0 hip, 1 stance knee, 2 swing knee) of the
    /// controller's torques (`disturbance: false`) or a disturbance's: its zero crossings
    /// are the kinks of |u·rate|, located so that the work quadratures integrate smooth
    /// pieces (model §6, revision 5: W_act to 1e-8).
    Power {
        joint: usize,
        disturbance: bool,
    },
}

impl GuardKind {
    /// Whether the guard is a force (normal force, stop torque): it needs the dynamics
    /// solve.
    fn is_force(self) -> bool {
        matches!(self, GuardKind::StanceLiftOff | GuardKind::Unlock(_))
    }
}

const MAX_GUARDS: usize = 48;

/// The ODE of one continuous segment (fixed knee locks and controller phase).
struct Segment<'a, A: Actuation> {
    model: &'a Model,
    act: &'a A,
    locks: Locks,
    knees: Knees,
    step_start: f64,
    fall_height: f64,
    arming_height: f64,
    contact_tolerance: f64,
    /// c₀ − δ: the Scuff level of this step.
    scuff_level: f64,
    /// Whether the force guards (lift-off, unlock) take part in grazing detection.
    graze_forces: bool,
    kinds: [GuardKind; MAX_GUARDS],
    n_guards: usize,
    n_switch: usize,
}

impl<'a, A: Actuation> Segment<'a, A> {
    fn new(
        model: &'a Model,
        options: &SimOptions,
        act: &'a A,
        knees: Knees,
        touchdown: Touchdown,
        step_start: f64,
    ) -> Self {
        let mut kinds = [GuardKind::Fall; MAX_GUARDS];
        let mut n = 0;
        let mut push = |k: GuardKind| {
            if n < MAX_GUARDS {
                kinds[n] = k;
                n += 1;
            }
        };
        push(GuardKind::Fall);
        push(GuardKind::StanceLiftOff);
        let free = model.variant() == Variant::KneeFree;
        if !free || touchdown.armed {
            push(GuardKind::HeelStrike);
        } else {
            push(GuardKind::Scuff);
            push(GuardKind::Arm);
        }
        if free {
            for (leg, state) in [(Leg::Stance, knees.stance), (Leg::Swing, knees.swing)] {
                match state {
                    KneeState::Free => {
                        push(GuardKind::KneeExtensionStop(leg));
                        push(GuardKind::KneeFlexionStop(leg));
                    }
                    _ => {
                        let latched =
                            leg == Leg::Stance && options.stance_lock == StanceLock::Bilateral;
                        if !latched {
                            push(GuardKind::Unlock(leg));
                        }
                    }
                }
            }
        }
        for i in 0..act.num_switches() {
            push(GuardKind::Switch(i));
        }
        // A locked knee does no work (its rate is held at zero): no kink to locate.
        let moving = [
            true,
            free && knees.stance == KneeState::Free,
            free && knees.swing == KneeState::Free,
        ];
        for (joint, _) in moving.iter().enumerate().filter(|(_, m)| **m) {
            for disturbance in [false, true] {
                push(GuardKind::Power { joint, disturbance });
            }
        }
        let n_switch = kinds[..n]
            .iter()
            .filter(|k| matches!(k, GuardKind::Switch(_)))
            .count();
        let locks = match model.variant() {
            Variant::KneeLocked => Locks::BOTH,
            Variant::KneeFree => knees.locks(),
        };
        Segment {
            model,
            act,
            locks,
            knees,
            step_start,
            fall_height: options.fall_fraction * model.leg_length(),
            arming_height: options.arming_height,
            contact_tolerance: options.contact_tolerance,
            scuff_level: touchdown.scuff_level,
            graze_forces: options.grazing_force_guards,
            kinds,
            n_guards: n,
            n_switch,
        }
    }

    fn observation<'o>(&'o self, t: f64, q: &'o [f64; 4], qd: &'o [f64; 4]) -> Observation<'o> {
        Observation {
            model: self.model,
            t,
            step_start: self.step_start,
            q,
            qd,
        }
    }
}

fn split(y: &[f64; STATE_DIM]) -> ([f64; 4], [f64; 4]) {
    ([y[0], y[1], y[2], y[3]], [y[4], y[5], y[6], y[7]])
}

fn knee_angle(q: &[f64; 4], leg: Leg) -> f64 {
    match leg {
        Leg::Stance => q[1] - q[0],
        Leg::Swing => q[2] - q[3],
    }
}

fn knee_rate(qd: &[f64; 4], leg: Leg) -> f64 {
    knee_angle(qd, leg)
}

impl<A: Actuation> Segment<'_, A> {
    /// The value of a guard that depends on the configuration, the rates and time only
    /// (no dynamics solve); `None` for the force guards.
    fn kinematic_guard(
        &self,
        kind: GuardKind,
        q: &[f64; 4],
        geometry: (f64, f64),
        switches: &[f64],
        powers: &[[f64; 3]; 2],
    ) -> Option<f64> {
        let (clearance, hip_height) = geometry;
        let knee = self.model.params().knee;
        Some(match kind {
            GuardKind::Fall => hip_height - self.fall_height,
            GuardKind::HeelStrike => match self.model.variant() {
                // Compass-gait guard of model §4: g = φ_sw + φ_st (thighs).
                Variant::KneeLocked => q[1] + q[2],
                // Armed touchdown: c falls through δ (a tangential touch counts).
                Variant::KneeFree => clearance - self.contact_tolerance,
            },
            GuardKind::Scuff => clearance - self.scuff_level,
            GuardKind::Arm => clearance - self.arming_height,
            GuardKind::KneeExtensionStop(leg) => knee_angle(q, leg) - knee.min,
            GuardKind::KneeFlexionStop(leg) => knee_angle(q, leg) - knee.max,
            GuardKind::Switch(k) => switches[k],
            GuardKind::Power { joint, disturbance } => powers[usize::from(disturbance)][joint],
            GuardKind::StanceLiftOff | GuardKind::Unlock(_) => return None,
        })
    }

    fn switch_values(&self, t: f64, q: &[f64; 4], qd: &[f64; 4]) -> [f64; MAX_GUARDS] {
        let mut switches = [0.0; MAX_GUARDS];
        if self.n_switch > 0 {
            self.act
                .switch_functions(&self.observation(t, q, qd), &mut switches[..self.n_switch]);
        }
        switches
    }

    /// The joint powers u·rate of the controller's torques (row 0) and of the
    /// disturbance's (row 1), joints in [`crate::dynamics::joint_rates`] order.
    fn powers(u: &ActuatorTorques, qd: &[f64; 4]) -> [[f64; 3]; 2] {
        let r = crate::dynamics::joint_rates(qd);
        let row = |j: &JointTorques| [j.hip * r[0], j.stance_knee * r[1], j.swing_knee * r[2]];
        [row(&u.control), row(&u.disturbance)]
    }

    /// Rate bounds of the guards over a step's region (the grazing screen's proofs,
    /// [`HybridOde::guard_rate_bounds`]): the geometric guards from the angle ranges and
    /// rates, the knee stops from the angle rates, the switches from the torque law, the
    /// joint powers from constant torques times the joint accelerations; the force guards
    /// have none.
    fn rate_bounds(&self, r: &StepRegion<STATE_DIM>, out: &mut [f64]) {
        let four = |v: &[f64; STATE_DIM], o: usize| [v[o], v[o + 1], v[o + 2], v[o + 3]];
        let (q_lo, q_hi, qr) = (four(&r.y_lo, 0), four(&r.y_hi, 0), four(&r.rate, 0));
        let [clearance, lead, hip] = self.model.geometry_rate_bounds(&q_lo, &q_hi, &qr);
        let motion = MotionRegion {
            model: self.model,
            t_a: r.t_a,
            t_b: r.t_b,
            step_start: self.step_start,
            q_lo,
            q_hi,
            q_rate: qr,
            qd_rate: four(&r.rate, 4),
            swing_lead_rate: lead,
        };
        // |d/dt| of the joint rates (differences of segment rates).
        let a = motion.qd_rate;
        let joint_acc = [a[2] + a[1], a[1] + a[0], a[2] + a[3]];
        let torques = self.act.torques_constant_between_switches().then(|| {
            let qd = four(&r.y_lo, 4);
            self.act
                .torques(&self.observation(r.t_a, &motion.q_lo, &qd))
        });
        for (i, kind) in self.kinds[..self.n_guards].iter().enumerate() {
            out[i] = match *kind {
                GuardKind::Fall => hip,
                GuardKind::HeelStrike if self.model.variant() == Variant::KneeLocked => {
                    qr[1] + qr[2]
                }
                GuardKind::HeelStrike | GuardKind::Scuff | GuardKind::Arm => clearance,
                GuardKind::KneeExtensionStop(leg) | GuardKind::KneeFlexionStop(leg) => match leg {
                    Leg::Stance => qr[1] + qr[0],
                    Leg::Swing => qr[2] + qr[3],
                },
                GuardKind::Switch(k) => self.act.switch_rate_bound(k, &motion),
                GuardKind::Power { joint, disturbance } => torques.map_or(f64::INFINITY, |u| {
                    let j = if disturbance {
                        u.disturbance
                    } else {
                        u.control
                    };
                    [j.hip, j.stance_knee, j.swing_knee][joint].abs() * joint_acc[joint]
                }),
                GuardKind::StanceLiftOff | GuardKind::Unlock(_) => f64::INFINITY,
            };
        }
    }

    /// Every guard at (t, y); the dynamics solve only if `forces`.
    fn evaluate(&self, t: f64, y: &[f64; STATE_DIM], out: &mut [f64], forces: bool) {
        let (q, qd) = split(y);
        // One trigonometric evaluation serves the dynamics solve and the geometric guards.
        let trig = crate::dynamics::Trig::new(&q);
        let u = self.act.torques(&self.observation(t, &q, &qd));
        let acc = forces.then(|| {
            self.model
                .accelerations_trig(&trig, &qd, &u.total(), self.locks)
        });
        let (clearance, _, hip_height) = self.model.guard_geometry(&trig);
        let switches = self.switch_values(t, &q, &qd);
        let powers = Self::powers(&u, &qd);
        for (i, kind) in self.kinds[..self.n_guards].iter().enumerate() {
            let geometry = (clearance, hip_height);
            if let Some(v) = self.kinematic_guard(*kind, &q, geometry, &switches, &powers) {
                out[i] = v;
                continue;
            }
            let Some(acc) = acc else { continue };
            out[i] = force_guard(*kind, acc);
        }
    }
}

/// The value of a force guard from the dynamics solve (NaN if it failed).
fn force_guard(kind: GuardKind, acc: Option<crate::dynamics::Accelerations>) -> f64 {
    acc.map_or(f64::NAN, |a| match kind {
        GuardKind::StanceLiftOff => a.normal_force,
        GuardKind::Unlock(Leg::Stance) => a.stance_stop_torque,
        _ => a.swing_stop_torque,
    })
}

impl<A: Actuation> Segment<'_, A> {
    /// The state's rate: q̇, q̈ (NaN if the solve failed) and the three work rates.
    fn write_rates(
        &self,
        qd: &[f64; 4],
        qdd: Option<[f64; 4]>,
        u: &ActuatorTorques,
        total: &JointTorques,
        dy: &mut [f64; STATE_DIM],
    ) {
        match qdd {
            Some(qdd) => {
                dy[..4].copy_from_slice(qd);
                dy[4..8].copy_from_slice(&qdd);
            }
            None => dy[..8].fill(f64::NAN),
        }
        dy[8] = u.control.power(qd).1;
        dy[9] = u.disturbance.power(qd).1;
        dy[10] = total.power(qd).0;
    }
}

impl<A: Actuation> HybridOde<STATE_DIM> for Segment<'_, A> {
    fn rhs(&self, t: f64, y: &[f64; STATE_DIM], dy: &mut [f64; STATE_DIM]) {
        let (q, qd) = split(y);
        let u: ActuatorTorques = self.act.torques(&self.observation(t, &q, &qd));
        let total = u.total();
        let qdd = self
            .model
            .segment_accelerations(&q, &qd, &total, self.locks);
        self.write_rates(&qd, qdd, &u, &total, dy);
    }

    fn quadrature_rates(&self, t: f64, y: &[f64; STATE_DIM], out: &mut [f64; STATE_DIM]) {
        // The work rates need the torques and the joint rates only, no dynamics solve.
        let (q, qd) = split(y);
        let u = self.act.torques(&self.observation(t, &q, &qd));
        out[8] = u.control.power(&qd).1;
        out[9] = u.disturbance.power(&qd).1;
        out[10] = u.total().power(&qd).0;
    }

    fn num_guards(&self) -> usize {
        self.n_guards
    }

    fn guard_spec(&self, i: usize) -> GuardSpec {
        // Card §4 (event accuracy): a guard that crosses its level and comes back within
        // one integrator step counts, so every guard is grazing; the force guards only
        // when `graze_forces` (their samples cost a dynamics solve each).
        let spec = |direction| GuardSpec {
            direction,
            grazing: true,
        };
        match self.kinds[i] {
            GuardKind::Fall | GuardKind::Scuff | GuardKind::HeelStrike => spec(Direction::Falling),
            GuardKind::StanceLiftOff => GuardSpec {
                direction: Direction::Falling,
                grazing: self.graze_forces,
            },
            GuardKind::Arm => spec(Direction::Rising),
            GuardKind::KneeExtensionStop(_) => spec(Direction::Falling),
            GuardKind::KneeFlexionStop(_) => spec(Direction::Rising),
            GuardKind::Unlock(leg) => {
                let at_min = match leg {
                    Leg::Stance => self.knees.stance,
                    Leg::Swing => self.knees.swing,
                } == KneeState::AtExtensionStop;
                GuardSpec {
                    direction: if at_min {
                        Direction::Falling
                    } else {
                        Direction::Rising
                    },
                    grazing: self.graze_forces,
                }
            }
            GuardKind::Switch(k) => self.act.switch_spec(k),
            GuardKind::Power { .. } => spec(Direction::Either),
        }
    }

    fn error_components(&self) -> usize {
        // q and q̇; the work quadratures follow the step (their integrands are smooth
        // within a segment: the kinks of |u·rate| end segments, `GuardKind::Power`).
        8
    }

    fn grazing_guards(&self, t: f64, y: &[f64; STATE_DIM], out: &mut [f64]) {
        // The kinematic guards need no dynamics solve; the force guards, when grazing,
        // are sampled at the stages instead (`rhs_sampled`).
        self.evaluate(t, y, out, false);
    }

    fn guard_rate_bounds(&self, region: &StepRegion<STATE_DIM>, out: &mut [f64]) {
        self.rate_bounds(region, out);
    }

    fn stage_sampled_guards(&self) -> u64 {
        if !self.graze_forces {
            return 0;
        }
        self.kinds[..self.n_guards]
            .iter()
            .enumerate()
            .filter(|(_, k)| k.is_force())
            .fold(0, |m, (i, _)| m | (1 << i))
    }

    fn rhs_sampled(
        &self,
        t: f64,
        y: &[f64; STATE_DIM],
        dy: &mut [f64; STATE_DIM],
        out: &mut [f64],
    ) {
        // The stage's dynamics solve gives the force guards for the price of the stop
        // torques and the ground force (model §4: every guard grazing, the force guards
        // included); q̈ is the same as `rhs`'s, bit for bit.
        let (q, qd) = split(y);
        let u = self.act.torques(&self.observation(t, &q, &qd));
        let total = u.total();
        let trig = crate::dynamics::Trig::new(&q);
        let acc = self
            .model
            .accelerations_trig(&trig, &qd, &total, self.locks);
        self.write_rates(&qd, acc.map(|a| a.qdd), &u, &total, dy);
        for (i, kind) in self.kinds[..self.n_guards].iter().enumerate() {
            if kind.is_force() {
                out[i] = force_guard(*kind, acc);
            }
        }
    }

    fn guard(&self, i: usize, t: f64, y: &[f64; STATE_DIM]) -> f64 {
        let kind = self.kinds[i];
        if !kind.is_force() {
            let (q, qd) = split(y);
            let geometry = match kind {
                GuardKind::Fall => (0.0, self.model.hip_height(&q)),
                GuardKind::HeelStrike | GuardKind::Scuff | GuardKind::Arm => {
                    (self.model.swing_clearance(&q), 0.0)
                }
                _ => (0.0, 0.0),
            };
            let switches = match kind {
                GuardKind::Switch(_) => self.switch_values(t, &q, &qd),
                _ => [0.0; MAX_GUARDS],
            };
            let powers = match kind {
                GuardKind::Power { .. } => {
                    Self::powers(&self.act.torques(&self.observation(t, &q, &qd)), &qd)
                }
                _ => [[0.0; 3]; 2],
            };
            if let Some(v) = self.kinematic_guard(kind, &q, geometry, &switches, &powers) {
                return v;
            }
        }
        // The force guards need the dynamics solve: evaluate them all.
        let mut out = [0.0; MAX_GUARDS];
        self.evaluate(t, y, &mut out[..self.n_guards], true);
        out[i]
    }

    fn guards(&self, t: f64, y: &[f64; STATE_DIM], out: &mut [f64]) {
        self.evaluate(t, y, out, true);
    }
}

/// The knee-free touchdown rule of one step (model §4, revision 4).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Touchdown {
    /// Whether the clearance has risen through h_arm (or started above it).
    armed: bool,
    /// c₀ − δ, c₀ = min(0, c at the step start): an unarmed foot below it has scuffed.
    scuff_level: f64,
}

/// Internal per-step bookkeeping.
struct StepContext {
    start: f64,
    touchdown: Touchdown,
    work: Work,
    stats: StepStats,
    recent: [f64; 64],
    n_recent: usize,
}

#[allow(clippy::large_enum_variant)] // short-lived, returned by value once per event
enum Handled {
    Continue,
    Done(StepOutcome),
}

impl Walker {
    /// A simulator for `model` with default options.
    pub fn new(model: Model) -> Walker {
        Self::with_options(model, SimOptions::default()).expect("default options are valid")
    }

    /// A simulator with explicit options (validated).
    pub fn with_options(model: Model, options: SimOptions) -> Result<Walker, SimError> {
        options.validate()?;
        let integrator = Dop853::new(options.tolerances)
            .map_err(|source| SimError::Integration { t: 0.0, source })?
            .with_event_state(options.event_state);
        Ok(Walker {
            model,
            options,
            integrator,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The options.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }

    /// Integrator statistics accumulated so far.
    pub fn integrator_stats(&self) -> crate::integrate::Stats {
        self.integrator.stats()
    }

    /// Runs one step of `run` under the torque law `act`: from the current state to the
    /// next heel strike or a failure. On a heel strike `run` advances to the new step.
    pub fn step<A: Actuation, O: SimObserver>(
        &mut self,
        run: &mut WalkProgress,
        act: &mut A,
        observer: &mut O,
    ) -> Result<StepOutcome, SimError> {
        run.state.check_finite()?;
        let start = StepStart {
            index: run.step_index,
            t: run.state.t,
            stumble: run.started_by_stumble,
        };
        {
            let s = run.state;
            act.begin_step(&start, &self.observe(&s, s.t));
        }
        let mut cx = StepContext {
            start: run.state.t,
            touchdown: Touchdown {
                armed: false,
                scuff_level: -self.options.contact_tolerance,
            },
            work: Work::default(),
            stats: StepStats::default(),
            recent: [f64::NEG_INFINITY; 64],
            n_recent: 0,
        };
        self.integrator.reset_step_size();
        self.settle(&mut run.state, act, &mut cx, observer)?;
        cx.touchdown = self.touchdown_rule(&run.state);
        loop {
            if let Some(failure) = self.instant_failure(&run.state, act) {
                return Ok(self.fail(run, failure, &cx, observer));
            }
            let (end, kinds, n_guards) = self.advance_segment(&run.state, act, &cx, observer)?;
            let (q, qd) = split(&end.y);
            run.state.t = end.t;
            run.state.q = q;
            run.state.qd = qd;
            cx.work = cx.work.plus(Work {
                actuator: end.y[8],
                disturbance: end.y[9],
                joints_signed: end.y[10],
            });
            let fired = match end.cause {
                StopCause::EndTime => {
                    return Ok(self.fail(run, Failure::Stalled, &cx, observer));
                }
                StopCause::Guard(i) => end.fired | (1u64 << i),
            };
            self.count_event(&mut cx, end.t)?;
            for (i, kind) in kinds.iter().enumerate().take(n_guards) {
                if fired & (1u64 << i) == 0 {
                    continue;
                }
                if let Handled::Done(outcome) = self.handle(*kind, run, act, &mut cx, observer)? {
                    return Ok(outcome);
                }
            }
            self.settle(&mut run.state, act, &mut cx, observer)?;
        }
    }

    /// Integrates the current mode from `state` to its first event (or the stall
    /// time); returns the segment's end and its guard layout.
    fn advance_segment<A: Actuation, O: SimObserver>(
        &mut self,
        state: &WalkerState,
        act: &A,
        cx: &StepContext,
        observer: &mut O,
    ) -> Result<(SegmentEnd<STATE_DIM>, [GuardKind; MAX_GUARDS], usize), SimError> {
        let y0 = pack(state);
        let t_stall = cx.start + self.options.stall_time;
        let seg = Segment::new(
            &self.model,
            &self.options,
            act,
            state.knees,
            cx.touchdown,
            cx.start,
        );
        let model = &self.model;
        let roll = state.roll_origin;
        let result = if observer.wants_dense() {
            self.integrator
                .advance_observed(&seg, state.t, &y0, t_stall, |d| {
                    observer.on_dense(model, d, roll)
                })
        } else {
            self.integrator.advance(&seg, state.t, &y0, t_stall)
        };
        let end = result.map_err(|source| SimError::Integration { t: state.t, source })?;
        Ok((end, seg.kinds, seg.n_guards))
    }

    /// The touchdown rule at the start of a step (model §4): knee-free, armed from the
    /// start if the swing sole is at least h_arm up, else unarmed with the Scuff level
    /// c₀ − δ, c₀ = min(0, c). (After a touchdown c = −δ: the walker dropped by δ.)
    fn touchdown_rule(&self, s: &WalkerState) -> Touchdown {
        let c = self.model.swing_clearance(&s.q);
        Touchdown {
            armed: self.model.variant() == Variant::KneeFree && c >= self.options.arming_height,
            scuff_level: c.min(0.0) - self.options.contact_tolerance,
        }
    }

    fn observe<'s>(&'s self, s: &'s WalkerState, step_start: f64) -> Observation<'s> {
        Observation {
            model: &self.model,
            t: s.t,
            step_start,
            q: &s.q,
            qd: &s.qd,
        }
    }

    fn locks_of(&self, knees: Knees) -> Locks {
        match self.model.variant() {
            Variant::KneeLocked => Locks::BOTH,
            Variant::KneeFree => knees.locks(),
        }
    }

    /// Failures visible at a segment start (the guards only see crossings after it).
    fn instant_failure<A: Actuation>(&self, s: &WalkerState, act: &A) -> Option<Failure> {
        let fall_height = self.options.fall_fraction * self.model.leg_length();
        if self.model.hip_height(&s.q) < fall_height {
            return Some(Failure::Fall);
        }
        let u = act.torques(&self.observe(s, s.t)).total();
        match self
            .model
            .accelerations(&s.q, &s.qd, &u, self.locks_of(s.knees))
        {
            Some(acc) if acc.normal_force < 0.0 => Some(Failure::StanceLiftOff),
            _ => None,
        }
    }

    fn fail<O: SimObserver>(
        &self,
        run: &WalkProgress,
        failure: Failure,
        cx: &StepContext,
        observer: &mut O,
    ) -> StepOutcome {
        observer.on_event(&SimEvent::Failed {
            t: run.state.t,
            failure,
        });
        StepOutcome::Failed(FailureRecord {
            failure,
            t: run.state.t,
            x_hip: run.state.hip(&self.model)[0],
            work: cx.work,
            stats: cx.stats,
            state: run.state,
        })
    }

    fn count_event(&self, cx: &mut StepContext, t: f64) -> Result<(), SimError> {
        cx.stats.events += 1;
        let cap = self.options.chatter_events.min(cx.recent.len());
        let slot = cx.n_recent % cap;
        let oldest = cx.recent[slot];
        cx.recent[slot] = t;
        cx.n_recent += 1;
        if cx.n_recent >= cap && t - oldest < self.options.chatter_window {
            return Err(SimError::Chattering {
                t,
                count: cap,
                window: self.options.chatter_window,
            });
        }
        if cx.stats.events > self.options.max_events_per_step {
            return Err(SimError::Chattering {
                t,
                count: cx.stats.events,
                window: t - cx.start,
            });
        }
        Ok(())
    }

    fn handle<A: Actuation, O: SimObserver>(
        &self,
        kind: GuardKind,
        run: &mut WalkProgress,
        act: &mut A,
        cx: &mut StepContext,
        observer: &mut O,
    ) -> Result<Handled, SimError> {
        let t = run.state.t;
        match kind {
            GuardKind::Fall => Ok(Handled::Done(self.fail(run, Failure::Fall, cx, observer))),
            GuardKind::StanceLiftOff => Ok(Handled::Done(self.fail(
                run,
                Failure::StanceLiftOff,
                cx,
                observer,
            ))),
            GuardKind::Scuff => Ok(Handled::Done(self.fail(run, Failure::Scuff, cx, observer))),
            GuardKind::HeelStrike => self.heel_strike(run, act, cx, observer),
            GuardKind::Arm => {
                cx.touchdown.armed = true;
                let clearance = self.model.swing_clearance(&run.state.q);
                observer.on_event(&SimEvent::Armed { t, clearance });
                Ok(Handled::Continue)
            }
            // Stop arrivals and unlocks are resolved by `settle`, which sees the
            // velocities and stop torques at this instant.
            GuardKind::KneeExtensionStop(_)
            | GuardKind::KneeFlexionStop(_)
            | GuardKind::Unlock(_) => Ok(Handled::Continue),
            // A kink of |u·rate|: the new segment's work quadratures start at it.
            GuardKind::Power { .. } => Ok(Handled::Continue),
            GuardKind::Switch(index) => {
                let s = run.state;
                act.on_switch(index, &self.observe(&s, cx.start));
                observer.on_event(&SimEvent::Switch { t, index });
                Ok(Handled::Continue)
            }
        }
    }

    fn heel_strike<A: Actuation, O: SimObserver>(
        &self,
        run: &mut WalkProgress,
        act: &mut A,
        cx: &mut StepContext,
        observer: &mut O,
    ) -> Result<Handled, SimError> {
        let s = run.state;
        let model = &self.model;
        let rigid = match model.variant() {
            Variant::KneeLocked => {
                // Compass gait: a crossing with the swing leg behind is the legs
                // passing (or the swing foot still below ground): not a heel strike.
                if s.q[2] <= s.q[1] {
                    observer.on_event(&SimEvent::IgnoredTouchdown { t: s.t });
                    return Ok(Handled::Continue);
                }
                Locks::BOTH
            }
            Variant::KneeFree => s.knees.locks(),
        };
        let stumble = model.swing_lead(&s.q) <= self.options.stumble_threshold;
        observer.on_event(&SimEvent::HeelStrike { t: s.t, stumble });
        let imp = model
            .heel_strike(&s.q, &s.qd, rigid)
            .ok_or(SimError::SingularImpact { t: s.t })?;
        if imp.old_contact_vertical_velocity < -self.options.lift_off_tolerance {
            return Ok(Handled::Done(self.fail(
                run,
                Failure::NoLiftOff,
                cx,
                observer,
            )));
        }
        let new_centre_x = model.pose(&s.q, s.stance_centre_x(model)).swing_centre[0];
        let q = swap_legs(&s.q);
        let qd = swap_legs(&imp.post.qd);
        let state = WalkerState {
            t: s.t,
            q,
            qd,
            roll_origin: new_centre_x + model.foot_radius() * q[0],
            knees: Knees {
                stance: s.knees.swing,
                swing: s.knees.stance,
            },
        };
        // Described about its new contact, the walker drops by the located clearance
        // (δ in the knee-free variant; model §4): that potential energy, ~6e-8 J, is part
        // of the impact's energy change.
        let drop = model.potential_energy(&s.q, s.stance_centre_x(model))
            - model.potential_energy(&state.q, state.stance_centre_x(model));
        cx.stats.impact_loss += imp.energy_loss + drop;
        let record = StepRecord {
            index: run.step_index + 1,
            t: s.t,
            duration: s.t - cx.start,
            theta: state.theta(),
            omega: state.omega(model),
            x_hip: state.hip(model)[0],
            stumble,
            contact_impulse: imp.contact_impulse,
            work: cx.work,
            stats: cx.stats,
            state,
        };
        run.state = state;
        run.step_index += 1;
        run.started_by_stumble = stumble;
        let _ = act;
        Ok(Handled::Done(StepOutcome::HeelStrike(record)))
    }

    /// Resolves the knees at one instant: unlock stops that would pull, lock free knees
    /// that reach or press into a stop (with an inelastic impact when they move).
    fn settle<A: Actuation, O: SimObserver>(
        &self,
        s: &mut WalkerState,
        act: &A,
        cx: &mut StepContext,
        observer: &mut O,
    ) -> Result<(), SimError> {
        if self.model.variant() == Variant::KneeLocked {
            return Ok(());
        }
        for _ in 0..8 {
            let u = act.torques(&self.observe(s, cx.start)).total();
            let acc = self
                .model
                .accelerations(&s.q, &s.qd, &u, s.knees.locks())
                .ok_or(SimError::SingularImpact { t: s.t })?;
            let mut changed = false;
            for leg in [Leg::Stance, Leg::Swing] {
                let new_state = self.knee_transition(s, leg, &u, &acc)?;
                if let Some(new_state) = new_state {
                    changed = true;
                    self.apply_knee_change(s, leg, new_state, cx, observer)?;
                    break; // re-evaluate with the new mode
                }
            }
            if !changed {
                return Ok(());
            }
            self.count_event(cx, s.t)?;
        }
        Err(SimError::Chattering {
            t: s.t,
            count: 8,
            window: 0.0,
        })
    }

    /// The new state of `leg`'s knee at this instant, if it changes: a locked knee
    /// whose stop would pull unlocks (unless latched); a free knee at a stop locks.
    fn knee_transition(
        &self,
        s: &WalkerState,
        leg: Leg,
        u: &JointTorques,
        acc: &Accelerations,
    ) -> Result<Option<KneeState>, SimError> {
        let state = match leg {
            Leg::Stance => s.knees.stance,
            Leg::Swing => s.knees.swing,
        };
        Ok(match state {
            KneeState::Free => self.free_knee_transition(s, leg, u)?,
            locked => {
                let latched =
                    leg == Leg::Stance && self.options.stance_lock == StanceLock::Bilateral;
                let torque = match leg {
                    Leg::Stance => acc.stance_stop_torque,
                    Leg::Swing => acc.swing_stop_torque,
                };
                let pulls = match locked {
                    KneeState::AtExtensionStop => torque <= 0.0,
                    _ => torque >= 0.0,
                };
                (pulls && !latched).then_some(KneeState::Free)
            }
        })
    }

    /// A free knee locks when it reaches a stop moving into it, or rests on one (rate
    /// exactly 0) that, once locked, would push into it.
    fn free_knee_transition(
        &self,
        s: &WalkerState,
        leg: Leg,
        u: &JointTorques,
    ) -> Result<Option<KneeState>, SimError> {
        let knee = self.model.params().knee;
        let at_stop_tol = 1e-12;
        let kappa = knee_angle(&s.q, leg);
        let rate = knee_rate(&s.qd, leg);
        let at_min = kappa - knee.min <= at_stop_tol;
        let at_max = knee.max - kappa <= at_stop_tol;
        if at_min && rate < 0.0 {
            return Ok(Some(KneeState::AtExtensionStop));
        }
        if at_max && rate > 0.0 {
            return Ok(Some(KneeState::AtFlexionStop));
        }
        if !((at_min || at_max) && rate == 0.0) {
            return Ok(None);
        }
        // Resting on a stop: lock only if the stop, once locked, would push into it.
        // Deciding lock and unlock from the same stop torque keeps a rounding-level
        // disagreement between the free acceleration and λ from toggling the lock
        // forever.
        let mut locks = s.knees.locks();
        match leg {
            Leg::Stance => locks.stance = true,
            Leg::Swing => locks.swing = true,
        }
        let held = self
            .model
            .accelerations(&s.q, &s.qd, u, locks)
            .ok_or(SimError::SingularImpact { t: s.t })?;
        let torque = match leg {
            Leg::Stance => held.stance_stop_torque,
            Leg::Swing => held.swing_stop_torque,
        };
        Ok(if at_min && torque > 0.0 {
            Some(KneeState::AtExtensionStop)
        } else if at_max && torque < 0.0 {
            Some(KneeState::AtFlexionStop)
        } else {
            None
        })
    }

    fn apply_knee_change<O: SimObserver>(
        &self,
        s: &mut WalkerState,
        leg: Leg,
        new_state: KneeState,
        cx: &mut StepContext,
        observer: &mut O,
    ) -> Result<(), SimError> {
        if new_state == KneeState::Free {
            match leg {
                Leg::Stance => s.knees.stance = KneeState::Free,
                Leg::Swing => s.knees.swing = KneeState::Free,
            }
            observer.on_event(&SimEvent::KneeUnlock { t: s.t, leg });
            return Ok(());
        }
        let rate = knee_rate(&s.qd, leg);
        let impact = rate != 0.0;
        if impact {
            let mut rigid = s.knees.locks();
            match leg {
                Leg::Stance => rigid.stance = true,
                Leg::Swing => rigid.swing = true,
            }
            let imp = self
                .model
                .knee_stop_impact(&s.q, &s.qd, rigid)
                .ok_or(SimError::SingularImpact { t: s.t })?;
            s.qd = imp.qd;
            cx.stats.knee_impacts += 1;
            cx.stats.impact_loss += imp.energy_loss;
            if imp.contact_impulse[1] < 0.0 {
                cx.stats.pulling_knee_impacts += 1;
            }
        }
        // Snap the shank exactly onto the stop so that κ and κ̇ carry no rounding drift.
        let knee = self.model.params().knee;
        let stop = if new_state == KneeState::AtExtensionStop {
            knee.min
        } else {
            knee.max
        };
        match leg {
            Leg::Stance => {
                let q0 = s.q[1] - stop;
                // Keep the stance foot where it is: x_C = roll_origin − R q₀.
                s.roll_origin += self.model.foot_radius() * (q0 - s.q[0]);
                s.q[0] = q0;
                s.qd[0] = s.qd[1];
                s.knees.stance = new_state;
            }
            Leg::Swing => {
                s.q[3] = s.q[2] - stop;
                s.qd[3] = s.qd[2];
                s.knees.swing = new_state;
            }
        }
        observer.on_event(&SimEvent::KneeLock {
            t: s.t,
            leg,
            stop: new_state,
            impact,
        });
        Ok(())
    }
}

fn pack(s: &WalkerState) -> [f64; STATE_DIM] {
    let mut y = [0.0; STATE_DIM];
    y[..4].copy_from_slice(&s.q);
    y[4..8].copy_from_slice(&s.qd);
    y
}

#[cfg(test)]
mod rate_bound_tests {
    use super::*;
    use crate::params::ModelParams;
    use proptest::prelude::*;

    /// Constant torques on every joint (the premise of the joint powers' bound).
    struct Held(JointTorques);

    impl Actuation for Held {
        fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
        fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
            ActuatorTorques {
                control: self.0,
                disturbance: JointTorques::ZERO,
            }
        }
        fn torques_constant_between_switches(&self) -> bool {
            true
        }
    }

    fn four(r: std::ops::Range<f64>) -> impl Strategy<Value = [f64; 4]> {
        proptest::array::uniform4(r)
    }

    proptest! {
        /// Along straight paths in (φ, φ̇) the guards change no faster than their
        /// bounds say (difference quotients over 400 pieces), for both variants, free
        /// and locked knees, armed and unarmed feet.
        #[test]
        fn guard_rates_hold_along_paths(
            q0 in four(-1.2..1.2), v in four(-4.0..4.0),
            qd0 in four(-4.0..4.0), a in four(-60.0..60.0),
            h in 1e-3f64..0.06, u in four(-3.0..3.0),
            free in any::<bool>(), armed in any::<bool>(), knees_free in any::<bool>(),
        ) {
            let variant = if free { Variant::KneeFree } else { Variant::KneeLocked };
            let model = ModelParams::default().check(variant).unwrap();
            let options = SimOptions::default();
            let act = Held(JointTorques { hip: u[0], stance_knee: u[1], swing_knee: u[2] });
            let knee = if knees_free { KneeState::Free } else { KneeState::AtExtensionStop };
            let knees = Knees { stance: knee, swing: knee };
            let touchdown = Touchdown { armed, scuff_level: -0.01 };
            let seg = Segment::new(&model, &options, &act, knees, touchdown, 0.0);
            let y_at = |s: f64| {
                let mut y = [0.0; STATE_DIM];
                for i in 0..4 {
                    y[i] = q0[i] + v[i] * s;
                    y[4 + i] = qd0[i] + a[i] * s;
                }
                y
            };
            let (ya, yb) = (y_at(0.0), y_at(h));
            let mut region = StepRegion {
                t_a: 0.0,
                t_b: h,
                y_lo: [0.0; STATE_DIM],
                y_hi: [0.0; STATE_DIM],
                rate: [0.0; STATE_DIM],
            };
            for k in 0..8 {
                region.y_lo[k] = ya[k].min(yb[k]);
                region.y_hi[k] = ya[k].max(yb[k]);
                region.rate[k] = if k < 4 { v[k].abs() } else { a[k - 4].abs() };
            }
            let ng = seg.num_guards();
            let mut bound = [0.0; MAX_GUARDS];
            seg.rate_bounds(&region, &mut bound[..ng]);
            let n = 400;
            let ds = h / f64::from(n);
            let mut prev = [0.0; MAX_GUARDS];
            seg.guards(0.0, &ya, &mut prev[..ng]);
            for k in 1..=n {
                let s = h * f64::from(k) / f64::from(n);
                let mut g = [0.0; MAX_GUARDS];
                seg.guards(s, &y_at(s), &mut g[..ng]);
                for i in 0..ng {
                    if bound[i].is_finite() {
                        let slope = (g[i] - prev[i]).abs() / ds;
                        prop_assert!(
                            slope <= bound[i] * (1.0 + 1e-9) + 1e-9,
                            "guard {:?}: slope {} > bound {}", seg.kinds[i], slope, bound[i]
                        );
                    }
                }
                prev = g;
            }
        }
    }
}
