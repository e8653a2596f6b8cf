//! The intermittent rectangular-torque controller (paper §2.2, model §7) and its
//! per-step phase machine. It implements [`biped_dynamics::Actuation`]: every phase
//! switch is a switching function that the simulator locates exactly.
//!
//! Per step (time s = t − t_n since the heel strike that started it):
//! - hip: +τ_HipAmp while s < τ_HipDur ([`HipPhase::Pulse`]), then 0;
//! - stance knee: −1 N·m for the whole step (holds it extended);
//! - swing knee: [`SwingPhase::Flex`] (+τ_KneFlx) while the swing foot is not ahead of
//!   the stance foot, then [`SwingPhase::Coast`] (0) until the swing thigh turns from
//!   swinging up to swinging down (φ̇_thigh,sw crosses from > 0 to ≤ 0; at once if it
//!   is ≤ 0 already), then [`SwingPhase::Extend`] (−τ_KneExt) until heel strike;
//! - on disturbed steps, an extra hip torque (−1 N·m) for 0.1 s from s = 0.4 s.
//!
//! The knee-locked variant applies the hip pulse only.

use biped_dynamics::integrate::{Direction, GuardSpec};
use biped_dynamics::{
    Actuation, ActuatorTorques, JointTorques, MotionRegion, Observation, StepStart, Variant,
};
use serde::{Deserialize, Serialize};

use crate::control_vector::ControlVector;
use crate::disturbance::DisturbanceSchedule;

/// Hip torque phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HipPhase {
    /// +τ_HipAmp.
    Pulse,
    /// No hip torque.
    Off,
}

/// Swing knee phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SwingPhase {
    /// +τ_KneFlx until the swing foot is ahead of the stance foot.
    Flex,
    /// No knee torque until the swing thigh starts swinging down.
    Coast,
    /// −τ_KneExt until heel strike.
    Extend,
}

/// Disturbance window phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PushPhase {
    /// Not (yet) pushing this step.
    Waiting,
    /// Pushing.
    Active,
    /// Done for this step (or the step is not disturbed).
    Done,
}

/// Switching function indices.
pub mod switch {
    /// End of the hip pulse (s − τ_HipDur, rising).
    pub const HIP_END: usize = 0;
    /// Swing foot passes the stance foot (x(C_sw) − x(C_st), rising).
    pub const FOOT_PASS: usize = 1;
    /// Swing thigh turns down (φ̇_thigh,sw, falling).
    pub const SWING_DOWN: usize = 2;
    /// Disturbance starts (s − delay, rising).
    pub const PUSH_START: usize = 3;
    /// Disturbance ends (s − delay − duration, rising).
    pub const PUSH_END: usize = 4;
    /// Number of switching functions.
    pub const COUNT: usize = 5;
}

/// Times of the phase switches of one step (absolute times \[s\]).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct SwitchTimes {
    /// Step start t_n.
    pub start: f64,
    /// Hip pulse end.
    pub hip_end: Option<f64>,
    /// Flex → Coast (swing foot passes the stance foot).
    pub flex_end: Option<f64>,
    /// Coast → Extend (swing thigh turns down).
    pub extend_start: Option<f64>,
    /// Disturbance start.
    pub push_start: Option<f64>,
    /// Disturbance end (None if a heel strike ended it).
    pub push_end: Option<f64>,
}

/// The intermittent controller of one walking run.
#[derive(Clone, Debug, PartialEq)]
pub struct IntermittentController {
    tau: ControlVector,
    variant: Variant,
    stance_hold: f64,
    schedule: DisturbanceSchedule,
    step_index: usize,
    hip: HipPhase,
    swing: SwingPhase,
    push: PushPhase,
    times: SwitchTimes,
}

/// Stance knee holding torque magnitude \[N·m\] (**paper**: 1).
pub const STANCE_HOLD_TORQUE: f64 = 1.0;

impl IntermittentController {
    /// A controller applying `tau` on every step of `variant`, without disturbances.
    pub fn new(tau: ControlVector, variant: Variant) -> Self {
        IntermittentController {
            tau,
            variant,
            stance_hold: STANCE_HOLD_TORQUE,
            schedule: DisturbanceSchedule::none(),
            step_index: 0,
            hip: HipPhase::Off,
            swing: SwingPhase::Flex,
            push: PushPhase::Done,
            times: SwitchTimes::default(),
        }
    }

    /// Adds a disturbance schedule.
    pub fn with_disturbances(mut self, schedule: DisturbanceSchedule) -> Self {
        self.schedule = schedule;
        self
    }

    /// Sets the control vector used from the next step on (the learner's per-step τ).
    pub fn set_tau(&mut self, tau: ControlVector) {
        self.tau = tau;
    }

    /// The current control vector.
    pub fn tau(&self) -> ControlVector {
        self.tau
    }

    /// The disturbance schedule.
    pub fn schedule(&self) -> &DisturbanceSchedule {
        &self.schedule
    }

    /// Current phases (hip, swing knee, disturbance).
    pub fn phases(&self) -> (HipPhase, SwingPhase, PushPhase) {
        (self.hip, self.swing, self.push)
    }

    /// Switch times of the current (or just finished) step.
    pub fn switch_times(&self) -> SwitchTimes {
        self.times
    }

    fn knees_actuated(&self) -> bool {
        self.variant == Variant::KneeFree
    }

    /// Leaves Flex for Coast, and Coast for Extend at once if the thigh already swings down.
    fn end_flex(&mut self, obs: &Observation<'_>) {
        self.swing = SwingPhase::Coast;
        self.times.flex_end = Some(obs.t);
        if obs.swing_thigh_rate() <= 0.0 {
            self.swing = SwingPhase::Extend;
            self.times.extend_start = Some(obs.t);
        }
    }
}

impl Actuation for IntermittentController {
    fn begin_step(&mut self, start: &StepStart, obs: &Observation<'_>) {
        self.step_index = start.index;
        self.times = SwitchTimes {
            start: start.t,
            ..SwitchTimes::default()
        };
        self.hip = if self.tau.hip_duration > 0.0 && self.tau.hip_amplitude != 0.0 {
            HipPhase::Pulse
        } else {
            HipPhase::Off
        };
        self.push = if self.schedule.disturbs(start.index) {
            PushPhase::Waiting
        } else {
            PushPhase::Done
        };
        if self.push == PushPhase::Waiting && self.schedule.push.delay <= 0.0 {
            // A push from the step start: its start is not a crossing, so begin it here.
            self.push = PushPhase::Active;
            self.times.push_start = Some(start.t);
        }
        self.swing = SwingPhase::Flex;
        // After a stumble the swing foot is ahead already: Flex ends at once.
        if obs.swing_lead() > 0.0 {
            self.end_flex(obs);
        }
    }

    fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
        let hip = match self.hip {
            HipPhase::Pulse => self.tau.hip_amplitude,
            HipPhase::Off => 0.0,
        };
        let (stance_knee, swing_knee) = if self.knees_actuated() {
            let swing = match self.swing {
                SwingPhase::Flex => self.tau.knee_flex,
                SwingPhase::Coast => 0.0,
                SwingPhase::Extend => -self.tau.knee_extend,
            };
            (-self.stance_hold, swing)
        } else {
            (0.0, 0.0)
        };
        let push = match self.push {
            PushPhase::Active => self.schedule.push.amplitude,
            _ => 0.0,
        };
        ActuatorTorques {
            control: JointTorques {
                hip,
                stance_knee,
                swing_knee,
            },
            disturbance: JointTorques {
                hip: push,
                ..JointTorques::ZERO
            },
        }
    }

    fn num_switches(&self) -> usize {
        switch::COUNT
    }

    fn switch_spec(&self, i: usize) -> GuardSpec {
        let direction = if i == switch::SWING_DOWN {
            Direction::Falling
        } else {
            Direction::Rising
        };
        // Model §4 (event accuracy): a dip within one integrator step must not be
        // stepped over. The two state-dependent switches (the foot pass, the swing
        // thigh turning down) are sampled inside every step; the time switches are
        // monotone in time and cannot dip.
        GuardSpec {
            direction,
            grazing: matches!(i, switch::FOOT_PASS | switch::SWING_DOWN),
        }
    }

    fn switch_functions(&self, obs: &Observation<'_>, out: &mut [f64]) {
        // Inactive functions return a constant that cannot cross in their direction.
        let s = obs.step_time();
        out[switch::HIP_END] = match self.hip {
            HipPhase::Pulse => s - self.tau.hip_duration,
            HipPhase::Off => 1.0,
        };
        let knees = self.knees_actuated();
        out[switch::FOOT_PASS] = if knees && self.swing == SwingPhase::Flex {
            obs.swing_lead()
        } else {
            1.0
        };
        out[switch::SWING_DOWN] = if knees && self.swing == SwingPhase::Coast {
            obs.swing_thigh_rate()
        } else {
            -1.0
        };
        let push = self.schedule.push;
        out[switch::PUSH_START] = match self.push {
            PushPhase::Waiting => s - push.delay,
            _ => 1.0,
        };
        out[switch::PUSH_END] = match self.push {
            PushPhase::Active => s - push.delay - push.duration,
            _ => 1.0,
        };
    }

    fn switch_rate_bound(&self, i: usize, region: &MotionRegion<'_>) -> f64 {
        // The values of `switch_functions` in the current phase: constants do not move,
        // the time switches move at rate 1.
        let knees = self.knees_actuated();
        match i {
            switch::HIP_END if self.hip == HipPhase::Pulse => 1.0,
            switch::FOOT_PASS if knees && self.swing == SwingPhase::Flex => region.swing_lead_rate,
            switch::SWING_DOWN if knees && self.swing == SwingPhase::Coast => {
                region.qd_rate[biped_dynamics::SWING_THIGH]
            }
            switch::PUSH_START if self.push == PushPhase::Waiting => 1.0,
            switch::PUSH_END if self.push == PushPhase::Active => 1.0,
            switch::HIP_END
            | switch::FOOT_PASS
            | switch::SWING_DOWN
            | switch::PUSH_START
            | switch::PUSH_END => 0.0,
            _ => f64::INFINITY,
        }
    }

    fn torques_constant_between_switches(&self) -> bool {
        // `torques` reads the phases only.
        true
    }

    fn on_switch(&mut self, i: usize, obs: &Observation<'_>) {
        match i {
            switch::HIP_END if self.hip == HipPhase::Pulse => {
                self.hip = HipPhase::Off;
                self.times.hip_end = Some(obs.t);
            }
            switch::FOOT_PASS if self.swing == SwingPhase::Flex => self.end_flex(obs),
            switch::SWING_DOWN if self.swing == SwingPhase::Coast => {
                self.swing = SwingPhase::Extend;
                self.times.extend_start = Some(obs.t);
            }
            switch::PUSH_START if self.push == PushPhase::Waiting => {
                self.push = PushPhase::Active;
                self.times.push_start = Some(obs.t);
            }
            switch::PUSH_END if self.push == PushPhase::Active => {
                self.push = PushPhase::Done;
                self.times.push_end = Some(obs.t);
            }
            _ => {}
        }
    }
}
