//! What a step reports: outcomes, failures, step records and their work, the events
//! an observer sees, and the walk's progress between steps.

use super::*;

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
