//! Shared fixtures of the control tests: the models, the initial condition, the walking
//! control vector, bit-level flattening of records, and a spying torque law that records
//! the exact state the simulator hands to every phase switch.

use biped_dynamics::integrate::{DenseStep, GuardSpec};
use biped_dynamics::{
    Actuation, ActuatorTorques, FailureRecord, KneeState, Model, ModelParams, Observation,
    STATE_DIM, SimEvent, SimObserver, StepRecord, StepStart, Variant, WalkerState, Work,
};
use qpdw_control::{
    ControlVector, ControlledStep, HipPhase, IntermittentController, SwingPhase, SwitchTimes,
};
use std::f64::consts::{FRAC_PI_6, PI};

/// θˢ = π/6.
pub const THETA0: f64 = FRAC_PI_6;
/// ωˢ = 65π/180 rad/s: the stage-1 result on this model.
pub const OMEGA0: f64 = 65.0 * PI / 180.0;

pub fn knee_free() -> Model {
    ModelParams::default().check(Variant::KneeFree).unwrap()
}

pub fn knee_locked() -> Model {
    ModelParams::default().check(Variant::KneeLocked).unwrap()
}

/// τ = (1.0, 0.2, 0.9, 0.5): walks stably (θ_n ≈ 0.66) for 50+ steps.
pub fn walking_tau() -> ControlVector {
    ControlVector::new(1.0, 0.2, 0.9, 0.5).unwrap()
}

pub fn tau(v: [f64; 4]) -> ControlVector {
    ControlVector::from_array(v).unwrap()
}

// ---------------------------------------------------------------------------------------
// Bit-level flattening: every field as (name, bits), so that a mismatch names the field.

pub type Bits = Vec<(String, u64)>;

fn push(out: &mut Bits, prefix: &str, name: &str, x: f64) {
    out.push((format!("{prefix}{name}"), x.to_bits()));
}

fn push_u(out: &mut Bits, prefix: &str, name: &str, x: u64) {
    out.push((format!("{prefix}{name}"), x));
}

fn knee_code(k: KneeState) -> u64 {
    match k {
        KneeState::Free => 0,
        KneeState::AtExtensionStop => 1,
        KneeState::AtFlexionStop => 2,
    }
}

pub fn state_bits(out: &mut Bits, p: &str, s: &WalkerState) {
    push(out, p, "state.t", s.t);
    for i in 0..4 {
        push(out, p, &format!("state.q[{i}]"), s.q[i]);
        push(out, p, &format!("state.qd[{i}]"), s.qd[i]);
    }
    push(out, p, "state.roll_origin", s.roll_origin);
    push_u(out, p, "state.knees.stance", knee_code(s.knees.stance));
    push_u(out, p, "state.knees.swing", knee_code(s.knees.swing));
}

fn work_bits(out: &mut Bits, p: &str, w: &Work) {
    push(out, p, "work.actuator", w.actuator);
    push(out, p, "work.disturbance", w.disturbance);
    push(out, p, "work.joints_signed", w.joints_signed);
}

pub fn record_bits(out: &mut Bits, p: &str, r: &StepRecord) {
    push_u(out, p, "index", r.index as u64);
    push(out, p, "t", r.t);
    push(out, p, "duration", r.duration);
    push(out, p, "theta", r.theta);
    push(out, p, "omega", r.omega);
    push(out, p, "x_hip", r.x_hip);
    push_u(out, p, "stumble", u64::from(r.stumble));
    push(out, p, "contact_impulse[0]", r.contact_impulse[0]);
    push(out, p, "contact_impulse[1]", r.contact_impulse[1]);
    work_bits(out, p, &r.work);
    push(out, p, "stats.impact_loss", r.stats.impact_loss);
    push_u(out, p, "stats.knee_impacts", r.stats.knee_impacts as u64);
    push_u(out, p, "stats.pulling", r.stats.pulling_knee_impacts as u64);
    push_u(out, p, "stats.events", r.stats.events as u64);
    state_bits(out, p, &r.state);
}

pub fn failure_bits(out: &mut Bits, p: &str, f: &FailureRecord) {
    out.push((format!("{p}failure={}", f.failure.name()), 0));
    push(out, p, "t", f.t);
    push(out, p, "x_hip", f.x_hip);
    work_bits(out, p, &f.work);
    push(out, p, "stats.impact_loss", f.stats.impact_loss);
    push_u(out, p, "stats.knee_impacts", f.stats.knee_impacts as u64);
    push_u(out, p, "stats.pulling", f.stats.pulling_knee_impacts as u64);
    push_u(out, p, "stats.events", f.stats.events as u64);
    state_bits(out, p, &f.state);
}

pub fn switch_bits(out: &mut Bits, p: &str, s: &SwitchTimes) {
    push(out, p, "switches.start", s.start);
    for (name, v) in [
        ("hip_end", s.hip_end),
        ("flex_end", s.flex_end),
        ("extend_start", s.extend_start),
        ("push_start", s.push_start),
        ("push_end", s.push_end),
    ] {
        match v {
            Some(x) => push(out, p, &format!("switches.{name}"), x),
            None => out.push((format!("{p}switches.{name}=None"), 0)),
        }
    }
}

pub fn controlled_bits(out: &mut Bits, p: &str, s: &ControlledStep) {
    record_bits(out, p, &s.record);
    for (i, x) in s.tau.to_array().iter().enumerate() {
        push(out, p, &format!("tau[{i}]"), *x);
    }
    switch_bits(out, p, &s.switches);
}

/// Asserts bit-identical flattenings, naming the first differing field.
pub fn assert_same_bits(a: &Bits, b: &Bits, what: &str) {
    for (x, y) in a.iter().zip(b) {
        assert!(
            x == y,
            "{what}: first difference at {} ({:e}) vs {} ({:e})",
            x.0,
            f64::from_bits(x.1),
            y.0,
            f64::from_bits(y.1)
        );
    }
    assert_eq!(a.len(), b.len(), "{what}: different lengths");
}

// ---------------------------------------------------------------------------------------
// A spying torque law and an event log.

/// What the simulator handed to `on_switch`: the exact state it restarts from.
#[derive(Clone, Copy, Debug)]
pub struct SwitchSeen {
    pub index: usize,
    pub t: f64,
    pub step_start: f64,
    pub q: [f64; 4],
    pub qd: [f64; 4],
    /// Swing foot lead x(C_sw) − x(C_st) at the switch.
    pub lead: f64,
    /// Phases right after the controller handled it.
    pub hip: HipPhase,
    pub swing: SwingPhase,
}

/// Delegates everything to an [`IntermittentController`] and records every switch.
#[derive(Debug)]
pub struct Spy {
    pub inner: IntermittentController,
    pub seen: Vec<SwitchSeen>,
    pub starts: Vec<StepStart>,
}

impl Spy {
    pub fn new(inner: IntermittentController) -> Self {
        Spy {
            inner,
            seen: Vec::new(),
            starts: Vec::new(),
        }
    }
}

impl Actuation for Spy {
    fn begin_step(&mut self, start: &StepStart, obs: &Observation<'_>) {
        self.starts.push(*start);
        self.inner.begin_step(start, obs);
    }
    fn torques(&self, obs: &Observation<'_>) -> ActuatorTorques {
        self.inner.torques(obs)
    }
    fn num_switches(&self) -> usize {
        self.inner.num_switches()
    }
    fn switch_spec(&self, i: usize) -> GuardSpec {
        self.inner.switch_spec(i)
    }
    fn switch_functions(&self, obs: &Observation<'_>, out: &mut [f64]) {
        self.inner.switch_functions(obs, out)
    }
    fn on_switch(&mut self, i: usize, obs: &Observation<'_>) {
        self.inner.on_switch(i, obs);
        let (hip, swing, _) = self.inner.phases();
        self.seen.push(SwitchSeen {
            index: i,
            t: obs.t,
            step_start: obs.step_start,
            q: *obs.q,
            qd: *obs.qd,
            lead: obs.swing_lead(),
            hip,
            swing,
        });
    }
}

/// Records discrete events, and (optionally) samples the swing lead and the swing thigh
/// rate on every accepted integrator step's dense output.
#[derive(Debug, Default)]
pub struct EventLog {
    pub events: Vec<SimEvent>,
    pub dense: bool,
    /// (t, lead, φ̇_thigh,sw) at 9 points of every accepted step.
    pub samples: Vec<(f64, f64, f64)>,
}

impl SimObserver for EventLog {
    fn wants_dense(&self) -> bool {
        self.dense
    }
    fn on_dense(&mut self, model: &Model, dense: &DenseStep<STATE_DIM>, _roll_origin: f64) {
        let (a, b) = (dense.t_start(), dense.t_end());
        for k in 0..=8 {
            let t = a + (b - a) * f64::from(k) / 8.0;
            let y = dense.eval(t);
            let q = [y[0], y[1], y[2], y[3]];
            self.samples.push((t, model.swing_lead(&q), y[6]));
        }
    }
    fn on_event(&mut self, e: &SimEvent) {
        self.events.push(*e);
    }
}
