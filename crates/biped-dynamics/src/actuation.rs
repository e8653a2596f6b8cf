//! Actuation (documented in the crate docs, section "Actuation").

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
    /// Link angles.
    pub q: &'a [f64; 4],
    /// Link rates.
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

    /// A bound on |d/dt| of switching function `i` in the current phase along any path
    /// in `region` (the grazing screen skips a step when the bound proves the function
    /// cannot reach zero inside it); `f64::INFINITY` (the default) for none.
    fn switch_rate_bound(&self, _i: usize, _region: &MotionRegion<'_>) -> f64 {
        f64::INFINITY
    }

    /// Whether [`Actuation::torques`] stays constant until the law's next switch, begin
    /// of step or end of push (it reads no time or state): the joint powers' rates are
    /// then bounded by the torques times the joint accelerations. Default: false.
    fn torques_constant_between_switches(&self) -> bool {
        false
    }
}

/// Where the walker's state runs over one integrator step, for the rate bounds of
/// [`Actuation::switch_rate_bound`]: for t in `[t_a, t_b]`, the segment angles lie in
/// `[q_lo, q_hi]`, `|φ̇ᵢ| ≤ q_rate[i]` and `|φ̈ᵢ| ≤ qd_rate[i]` (the rates of the
/// path's angle and rate components).
#[derive(Clone, Copy, Debug)]
pub struct MotionRegion<'a> {
    /// The model.
    pub model: &'a Model,
    /// Start of the interval \[s\].
    pub t_a: f64,
    /// End of the interval \[s\].
    pub t_b: f64,
    /// Time at which the current step started \[s\].
    pub step_start: f64,
    /// Lowest segment angles.
    pub q_lo: [f64; 4],
    /// Highest segment angles.
    pub q_hi: [f64; 4],
    /// Bounds on the angles' rates of change.
    pub q_rate: [f64; 4],
    /// Bounds on the segment rates' rates of change.
    pub qd_rate: [f64; 4],
    /// A bound on |d/dt| of the swing foot lead ([`Observation::swing_lead`]), from
    /// [`Model::geometry_rate_bounds`].
    pub swing_lead_rate: f64,
}

/// The passive walker: no torque at all.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Passive;

impl Actuation for Passive {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}

    fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
        ActuatorTorques::ZERO
    }
    fn torques_constant_between_switches(&self) -> bool {
        true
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
    fn switch_rate_bound(&self, i: usize, region: &MotionRegion<'_>) -> f64 {
        (**self).switch_rate_bound(i, region)
    }
    fn torques_constant_between_switches(&self) -> bool {
        (**self).torques_constant_between_switches()
    }
}
