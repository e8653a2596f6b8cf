//! The torque-law interface a controller implements to drive the walker, and the
//! passive law (no torques at all).
//!
//! A torque law must be smooth in (t, state) between its own switches: every
//! discontinuity (a pulse ending, a phase change) must be a switching function that the
//! simulator locates exactly and reports through [`Actuation::on_switch`]. Time
//! thresholds are switching functions of the form t − t_switch (rising).

use crate::dynamics::JointTorques;
use crate::integrate::GuardSpec;
use crate::model::Model;

/// Torques split by their origin, so that actuator work and disturbance work are
/// accounted separately (model §6: W_act excludes a disturbance's work).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ActuatorTorques {
    /// The controller's torques (their absolute work is W_act).
    pub control: JointTorques,
    /// External disturbance torques (their absolute work is W_dist).
    pub disturbance: JointTorques,
}

impl ActuatorTorques {
    /// No torque at all.
    pub const ZERO: ActuatorTorques = ActuatorTorques {
        control: JointTorques::ZERO,
        disturbance: JointTorques::ZERO,
    };

    /// Control plus disturbance.
    pub fn total(&self) -> JointTorques {
        self.control.plus(self.disturbance)
    }
}

/// What a torque law may observe at one instant.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    /// The model.
    pub model: &'a Model,
    /// Time \[s\].
    pub t: f64,
    /// Time at which the current step started \[s\].
    pub step_start: f64,
    /// Segment angles.
    pub q: &'a [f64; 4],
    /// Segment rates.
    pub qd: &'a [f64; 4],
}

impl Observation<'_> {
    /// Time since the step started \[s\].
    pub fn step_time(&self) -> f64 {
        self.t - self.step_start
    }

    /// Swing foot lead x(C_sw) − x(C_st) \[m\].
    pub fn swing_lead(&self) -> f64 {
        self.model.swing_lead(self.q)
    }

    /// Swing thigh angular velocity φ̇_thigh,swing \[rad/s\].
    pub fn swing_thigh_rate(&self) -> f64 {
        self.qd[crate::model::SWING_THIGH]
    }
}

/// How a step started, told to the torque law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepStart {
    /// Index of the step (0 at the initial condition).
    pub index: usize,
    /// Start time \[s\].
    pub t: f64,
    /// Whether the heel strike that started it was a stumble (model §4).
    pub stumble: bool,
}

/// A torque law (a controller) the simulator drives.
pub trait Actuation {
    /// Called at the start of every step, after the impact that starts it (and at the
    /// initial condition for step 0), before any torque is read.
    fn begin_step(&mut self, start: &StepStart, obs: &Observation<'_>);

    /// Torques in the current phase. Must be smooth in (t, state) between switches.
    fn torques(&self, obs: &Observation<'_>) -> ActuatorTorques;

    /// Number of switching functions (≤ 32).
    fn num_switches(&self) -> usize {
        0
    }

    /// Direction (and grazing detection) of switching function `i`.
    fn switch_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec {
            direction: crate::integrate::Direction::Either,
            grazing: false,
        }
    }

    /// Evaluates the switching functions into `out[..num_switches()]`. A function that
    /// is inactive in the current phase should return a constant nonzero value.
    fn switch_functions(&self, _obs: &Observation<'_>, _out: &mut [f64]) {}

    /// Switching function `i` crossed zero at `obs.t`: update the phase.
    fn on_switch(&mut self, _i: usize, _obs: &Observation<'_>) {}
}

/// The passive walker: no torque at all.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Passive;

impl Actuation for Passive {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}

    fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
        ActuatorTorques::ZERO
    }
}

impl<A: Actuation + ?Sized> Actuation for &mut A {
    fn begin_step(&mut self, start: &StepStart, obs: &Observation<'_>) {
        (**self).begin_step(start, obs)
    }
    fn torques(&self, obs: &Observation<'_>) -> ActuatorTorques {
        (**self).torques(obs)
    }
    fn num_switches(&self) -> usize {
        (**self).num_switches()
    }
    fn switch_spec(&self, i: usize) -> GuardSpec {
        (**self).switch_spec(i)
    }
    fn switch_functions(&self, obs: &Observation<'_>, out: &mut [f64]) {
        (**self).switch_functions(obs, out)
    }
    fn on_switch(&mut self, i: usize, obs: &Observation<'_>) {
        (**self).on_switch(i, obs)
    }
}
