//! Continuous motion, the initial condition and located events (tests 7–9), and the
//! energy bookkeeping of whole simulated steps.

use approx::assert_abs_diff_eq;
use biped_dynamics::integrate::{
    DenseStep, Dop853, GuardSpec, HybridOde, StageSampled, Tolerances,
};
use biped_dynamics::{
    JointTorques, Knees, Locks, Model, ModelParams, Passive, STATE_DIM, SimEvent, SimObserver,
    SimOptions, StepOutcome, StepRecord, Variant, WalkProgress, Walker,
};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_6;

use super::reference::{Reference, cross, pt};
use super::strategies::{config, lock_rates, rates};

/// The walker's unforced continuous dynamics with fixed knee locks and no guards:
/// y = (q, q̇).
struct Free<'a> {
    model: &'a Model,
    locks: Locks,
}

impl HybridOde<8> for Free<'_> {
    fn rhs(&self, _t: f64, y: &[f64; 8], dy: &mut [f64; 8]) {
        let q = [y[0], y[1], y[2], y[3]];
        let qd = [y[4], y[5], y[6], y[7]];
        let acc = self
            .model
            .accelerations(&q, &qd, &JointTorques::ZERO, self.locks)
            .unwrap();
        dy[..4].copy_from_slice(&qd);
        dy[4..].copy_from_slice(&acc.qdd);
    }
    fn num_guards(&self) -> usize {
        0
    }
    fn guard_spec(&self, _i: usize) -> GuardSpec {
        unreachable!("no guards")
    }
    fn guards(&self, _t: f64, _y: &[f64; 8], _out: &mut [f64]) {}
}

impl StageSampled<8> for Free<'_> {}

fn energy(model: &Model, q: &[f64; 4], qd: &[f64; 4], roll_origin: f64) -> f64 {
    model.kinetic_energy(q, qd)
        + model.potential_energy(q, roll_origin - model.foot_radius() * q[0])
}

/// Integrates 2 s with the simulator's default tolerances and returns the worst
/// |ΔE| / (T₀ + m g L) over 20 checkpoints (real integrator states, not interpolants).
fn energy_drift(model: &Model, locks: Locks, q: [f64; 4], qd: [f64; 4]) -> f64 {
    let roll = 0.3;
    let sys = Free { model, locks };
    let mut dop = Dop853::<8>::new(Tolerances::default()).unwrap();
    let mut y = [0.0; 8];
    y[..4].copy_from_slice(&q);
    y[4..].copy_from_slice(&qd);
    let e0 = energy(model, &q, &qd, roll);
    // Energy scale: the initial kinetic energy plus the potential-energy scale m g L
    // (V itself depends on the arbitrary rolling origin, so |E| is no scale).
    let scale = model.kinetic_energy(&q, &qd)
        + model.total_mass() * model.params().gravity * model.leg_length();
    let mut worst = 0.0f64;
    let mut t = 0.0;
    for k in 1..=20 {
        let t_end = 0.1 * k as f64;
        let end = dop.advance(&sys, t, &y, t_end).unwrap();
        t = end.t;
        y = end.y;
        let (qe, qde) = ([y[0], y[1], y[2], y[3]], [y[4], y[5], y[6], y[7]]);
        worst = worst.max((energy(model, &qe, &qde, roll) - e0).abs() / scale);
    }
    assert_abs_diff_eq!(t, 2.0, epsilon = 1e-12);
    worst
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Test 7: with no torques and no impacts, T + V (with the rolling x_C = x₀ − Rq₀)
    /// is conserved over 2 s from random states, knee-free (4 DOF) and knee-locked
    /// (2 DOF), to 1e-9 of the energy scale, integrated with the simulator's default
    /// DOP853 tolerances (rtol 1e-10, atol 1e-12). Guards are left out on purpose:
    /// the motion may go through the ground, which changes nothing in the ODE.
    #[test]
    fn unforced_motion_conserves_energy(q in config(), qd in rates(), locked in any::<bool>()) {
        let p = ModelParams::default();
        let (variant, locks) = if locked {
            (Variant::KneeLocked, Locks::BOTH)
        } else {
            (Variant::KneeFree, Locks::NONE)
        };
        let model = p.check(variant).unwrap();
        let mut qd = qd;
        lock_rates(&mut qd, locks);
        let drift = energy_drift(&model, locks, q, qd);
        prop_assert!(drift < 1e-9, "relative energy drift {drift:.3e}");
    }
}

/// Test 7 on a gentle, pendulum-like state (hanging legs, slow rates) as well.
#[test]
fn pendulum_like_motion_conserves_energy() {
    for (variant, locks) in [
        (Variant::KneeFree, Locks::NONE),
        (Variant::KneeLocked, Locks::BOTH),
    ] {
        let model = ModelParams::default().check(variant).unwrap();
        let q = [0.1, 0.1, -0.2, -0.2];
        let qd = [-0.5, -0.5, 0.8, 0.8];
        let drift = energy_drift(&model, locks, q, qd);
        assert!(
            drift < 1e-9,
            "{variant:?}: relative energy drift {drift:.3e}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Test 8: the model-§5 initial condition. θ and ω come back exactly (ω observable
    /// to 1e-14 relative: a few roundings), knees straight at their stops, stance
    /// contact at x = 0, both feet on the ground and the posture symmetric about the
    /// slope normal through the hip (closed-form positions: 1e-14 m), every body turning
    /// rigidly about P with angular velocity −ω (reference FD velocities: 1e-10 m/s),
    /// and the rear foot lifting.
    #[test]
    fn initial_condition_is_the_cards(theta in 0.02f64..0.8, omega in 0.05f64..3.0, locked in any::<bool>()) {
        let variant = if locked { Variant::KneeLocked } else { Variant::KneeFree };
        let p = ModelParams::default();
        let model = p.check(variant).unwrap();
        let r = Reference::new(p);
        let run = WalkProgress::from_initial(&model, theta, omega).unwrap();
        let s = run.state;
        prop_assert_eq!(run.step_index, 0);
        prop_assert_eq!(s.knees, Knees::STRAIGHT);
        prop_assert_eq!(s.t, 0.0);
        assert_abs_diff_eq!(s.theta(), theta, epsilon = 1e-15);
        assert_abs_diff_eq!(s.omega(&model), omega, epsilon = 1e-14 * omega);
        assert_abs_diff_eq!(s.q[1] - s.q[0], p.knee.min, epsilon = 1e-15);
        assert_abs_diff_eq!(s.q[2] - s.q[3], p.knee.min, epsilon = 1e-15);
        assert_abs_diff_eq!(s.stance_centre_x(&model), 0.0, epsilon = 1e-15);

        let z = r.rolling_z(&s.q, s.roll_origin);
        let pts = r.points(&z);
        let rad = model.foot_radius();
        assert_abs_diff_eq!(pts[pt::ST_CENTRE][1], rad, epsilon = 1e-15);
        assert_abs_diff_eq!(pts[pt::SW_CENTRE][1], rad, epsilon = 1e-14);
        assert_abs_diff_eq!(model.swing_clearance(&s.q), 0.0, epsilon = 1e-14);
        let hip = pts[pt::HIP];
        assert_abs_diff_eq!(hip[0] - pts[pt::ST_CENTRE][0], pts[pt::SW_CENTRE][0] - hip[0], epsilon = 1e-14);
        prop_assert!(pts[pt::SW_CENTRE][0] < pts[pt::ST_CENTRE][0], "front foot is the stance foot");
        assert_abs_diff_eq!(s.hip(&model)[0], hip[0], epsilon = 1e-14);

        // Rigid rotation about P = (x_C, 0) with rate −ω: v = −ω ẑ × (p − P).
        let v = r.velocities(&z, &r.rolling_u(&s.qd));
        let contact = [pts[pt::ST_CENTRE][0], 0.0];
        for i in 0..pt::COUNT {
            let d = [pts[i][0] - contact[0], pts[i][1] - contact[1]];
            assert_abs_diff_eq!(v[i][0], omega * d[1], epsilon = 1e-10);
            assert_abs_diff_eq!(v[i][1], -omega * d[0], epsilon = 1e-10);
        }
        // ω of model §6 from the reference's hip.
        let rr = [hip[0] - contact[0], hip[1]];
        let w = -cross(rr, v[pt::HIP]) / (rr[0] * rr[0] + rr[1] * rr[1]);
        assert_abs_diff_eq!(w, omega, epsilon = 1e-10);
        // The rear sole's contact point lifts: ẏ = ω (x_C − x_Csw) > 0.
        let lift = model.swing_contact_velocity(&s.q, &s.qd)[1];
        prop_assert!(lift > 0.0);
        assert_abs_diff_eq!(lift, omega * (contact[0] - pts[pt::SW_CENTRE][0]), epsilon = 1e-10);
    }
}

/// ω = 0: nothing moves and the rear foot does not lift.
#[test]
fn initial_condition_at_rest() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let run = WalkProgress::from_initial(&model, FRAC_PI_6, 0.0).unwrap();
    assert_eq!(run.state.qd, [0.0; 4]);
    assert_eq!(
        model.swing_contact_velocity(&run.state.q, &run.state.qd)[1],
        0.0
    );
}

/// Captures events and the start state of every dense step.
#[derive(Default)]
struct Recorder {
    events: Vec<SimEvent>,
    /// (t, state at t, rolling origin) at the start of every accepted step.
    starts: Vec<(f64, [f64; STATE_DIM], f64)>,
    last_end: f64,
}

impl SimObserver for Recorder {
    fn wants_dense(&self) -> bool {
        true
    }
    fn on_dense(&mut self, _model: &Model, dense: &DenseStep<STATE_DIM>, roll_origin: f64) {
        // At t_start the interpolant is the integrator's own state (x = 0).
        let t = dense.t_start();
        self.starts.push((t, dense.eval(t), roll_origin));
        self.last_end = dense.t_end();
    }
    fn on_event(&mut self, event: &SimEvent) {
        self.events.push(*event);
    }
}

/// Test 9 and bookkeeping checks for one completed step that started from `before`.
fn check_step(model: &Model, before: &WalkProgress, rec: &StepRecord, obs: &Recorder, e0: f64) {
    let s = rec.state;
    let rad = model.foot_radius();
    // The heel strike was located with the swing sole at the contact tolerance δ
    // (knee-free, model §4: c falls through δ; knee-locked: the compass guard, c = 0), to
    // the event accuracy |g| ≤ 1e-12: in the new labelling the old stance foot's
    // clearance is minus the pre-impact clearance (the walker dropped by it).
    let located = match model.variant() {
        Variant::KneeFree => SimOptions::default().contact_tolerance,
        Variant::KneeLocked => 0.0,
    };
    let clearance = model.swing_clearance(&s.q);
    assert!(
        (clearance + located).abs() <= 1e-12,
        "pre-impact clearance {:.3e}, expected {located:e}",
        -clearance
    );
    // Positions are unchanged by the impact but for the drop by the located clearance:
    // the whole pose in the old labelling (old rolling origin, q swapped back) equals
    // the pose in the new one raised by it.
    let q_old = [s.q[3], s.q[2], s.q[1], s.q[0]];
    let old = model.pose(&q_old, before.state.roll_origin - rad * q_old[0]);
    let new = model.pose(&s.q, s.stance_centre_x(model));
    let pairs = [
        (old.hip, new.hip),
        (old.stance_knee, new.swing_knee),
        (old.swing_knee, new.stance_knee),
        (old.stance_centre, new.swing_centre),
        (old.swing_centre, new.stance_centre),
    ];
    for (a, b) in pairs {
        assert_abs_diff_eq!(a[0], b[0], epsilon = 1e-10);
        assert_abs_diff_eq!(a[1], b[1] + located, epsilon = 1e-12);
    }
    assert_abs_diff_eq!(rec.x_hip, old.hip[0], epsilon = 1e-10);
    // Observables read right after the impact.
    assert_abs_diff_eq!(rec.theta, s.q[1] - s.q[2], epsilon = 1e-15);
    assert_abs_diff_eq!(rec.omega, model.omega(&s.q, &s.qd), epsilon = 1e-15);
    // The new stance contact is at rest (rolling state); the old stance foot lifts.
    assert!(model.swing_contact_velocity(&s.q, &s.qd)[1] >= -1e-12);
    // The observer saw the heel strike at the step's time, with the last dense step
    // ending there.
    let hs: Vec<f64> = obs
        .events
        .iter()
        .filter_map(|e| match e {
            SimEvent::HeelStrike { t, .. } => Some(*t),
            _ => None,
        })
        .collect();
    assert_eq!(hs.last().copied(), Some(rec.t));
    assert_abs_diff_eq!(obs.last_end, rec.t, epsilon = 1e-12);
    // Passive walker: no joint work, and T + V after the step equals T + V before
    // minus the impact losses it reports (heel strike and knee stops), to the
    // integrator's accuracy (1e-9 of m g L ≈ 39 J).
    assert_eq!(rec.work.joints_signed, 0.0);
    let scale = model.total_mass() * model.params().gravity * model.leg_length();
    let e1 = s.energy(model);
    assert_abs_diff_eq!(e1, e0 - rec.stats.impact_loss, epsilon = 1e-9 * scale);
    // Between events the energy is constant along the integration: every dense
    // step's start state of this step, against the step's initial energy, allowing
    // for the knee impacts (which only lower it).
    for (t, y, roll) in &obs.starts {
        let q = [y[0], y[1], y[2], y[3]];
        let qd = [y[4], y[5], y[6], y[7]];
        let e = energy(model, &q, &qd, *roll);
        assert!(
            e <= e0 + 1e-9 * scale,
            "energy rose to {e} from {e0} at t = {t}"
        );
        if rec.stats.knee_impacts == 0 {
            assert_abs_diff_eq!(e, e0, epsilon = 1e-9 * scale);
        }
    }
}

/// Runs passive steps from (θ, ω), checking every completed step; returns how many.
fn run_and_check(variant: Variant, theta: f64, omega: f64, steps: usize) -> usize {
    let model = ModelParams::default().check(variant).unwrap();
    let mut run = WalkProgress::from_initial(&model, theta, omega).unwrap();
    let mut walker = Walker::new(model.clone());
    let mut done = 0;
    for _ in 0..steps {
        let before = run;
        let e0 = before.state.energy(&model);
        let mut obs = Recorder::default();
        match walker.step(&mut run, &mut Passive, &mut obs).unwrap() {
            StepOutcome::HeelStrike(rec) => {
                check_step(&model, &before, &rec, &obs, e0);
                done += 1;
            }
            StepOutcome::Failed(_) => break,
        }
    }
    done
}

/// Test 9 (and whole-step energy bookkeeping), knee-locked: the compass guard
/// φ_sw + φ_st = 0 with straight identical legs puts the swing sole on the ground.
#[test]
fn knee_locked_heel_strikes_are_located_on_the_ground() {
    for (theta, omega) in [
        (FRAC_PI_6, 1.0),
        (FRAC_PI_6, 58f64.to_radians()),
        (0.4, 0.8),
    ] {
        let n = run_and_check(Variant::KneeLocked, theta, omega, 3);
        assert!(n >= 1, "({theta}, {omega}) should take a step");
    }
}

/// Test 9, knee-free: the clearance guard itself, for a stumble and a forward step.
#[test]
fn knee_free_heel_strikes_are_located_on_the_ground() {
    for (theta, omega) in [(FRAC_PI_6, 1.0), (0.4, 0.8)] {
        let n = run_and_check(Variant::KneeFree, theta, omega, 3);
        assert!(n >= 2, "({theta}, {omega}) should take two steps");
    }
}

/// Constant joint torques (smooth, so no switching functions are needed).
struct ConstantTorques(JointTorques);

impl biped_dynamics::Actuation for ConstantTorques {
    fn begin_step(
        &mut self,
        _start: &biped_dynamics::StepStart,
        _obs: &biped_dynamics::Observation<'_>,
    ) {
    }
    fn torques(&self, _obs: &biped_dynamics::Observation<'_>) -> biped_dynamics::ActuatorTorques {
        biped_dynamics::ActuatorTorques {
            control: self.0,
            disturbance: JointTorques::ZERO,
        }
    }
}

/// A forced knee-free step with knee-stop impacts: T + V after the step equals T + V
/// before plus the signed joint work minus the impact losses the step reports
/// (1e-9 of m g L), and the located heel strike is on the ground (test 9).
#[test]
fn forced_step_balances_work_and_impact_losses() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let u = JointTorques {
        hip: 0.5,
        stance_knee: -1.0,
        swing_knee: 0.3,
    };
    let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap();
    let mut walker = Walker::new(model.clone());
    let e0 = run.state.energy(&model);
    let before = run;
    let mut obs = Recorder::default();
    let rec = match walker
        .step(&mut run, &mut ConstantTorques(u), &mut obs)
        .unwrap()
    {
        StepOutcome::HeelStrike(rec) => rec,
        StepOutcome::Failed(f) => panic!("expected a step, got {:?}", f.failure),
    };
    assert!(
        rec.stats.knee_impacts >= 1,
        "the step should have a knee impact"
    );
    let scale = model.total_mass() * model.params().gravity * model.leg_length();
    let e1 = rec.state.energy(&model);
    assert_abs_diff_eq!(
        e1,
        e0 + rec.work.joints_signed - rec.stats.impact_loss,
        epsilon = 1e-9 * scale
    );
    // Located at c = δ to 1e-12 (model §4): the new swing foot starts at −δ.
    let delta = SimOptions::default().contact_tolerance;
    assert!((model.swing_clearance(&rec.state.q) + delta).abs() <= 1e-12);
    let q_old = [
        rec.state.q[3],
        rec.state.q[2],
        rec.state.q[1],
        rec.state.q[0],
    ];
    let old = model.pose(
        &q_old,
        before.state.roll_origin - model.foot_radius() * q_old[0],
    );
    assert_abs_diff_eq!(rec.x_hip, old.hip[0], epsilon = 1e-10);
}

/// Regression for the knee-mode resolution cycling at a stop torque's zero crossing (fixed:
/// the lock decision now uses one formula for the sign). The swing knee at its flexion stop
/// unlocks when the stop torque crosses zero; at that state the torque is +1.1e-16
/// (≥ 0: unlock) while the free knee's acceleration is +2.7e-15 (into the stop: lock),
/// a rounding-level disagreement of two formulas for the same sign, and `resolve_knees`
/// toggles Free ↔ AtFlexionStop until it returns `SimError::Chattering { count: 8,
/// window: 0 }` at t = 0.13924 s.
#[test]
fn knee_unlock_at_zero_stop_torque_does_not_cycle() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let u = JointTorques {
        hip: 0.5,
        stance_knee: -1.0,
        swing_knee: 0.3,
    };
    let mut run = WalkProgress::from_initial(&model, 0.3, 0.5).unwrap();
    let mut walker = Walker::new(model);
    let out = walker.step(&mut run, &mut ConstantTorques(u), &mut ());
    assert!(out.is_ok(), "{out:?}");
}

/// The default tolerances give the model's accuracy: a passive knee-free step lands
/// where a run at rtol 1e-13 does, to 1e-9 in time and in every angle and rate (measured
/// 5e-11; the default rtol is 1e-10 over about 40 steps and the located events).
#[test]
fn default_tolerances_match_a_much_finer_run() {
    use biped_dynamics::integrate::Tolerances;
    use biped_dynamics::{Passive, SimOptions, StepOutcome, WalkProgress, Walker};
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let step = |options: SimOptions| {
        let mut run = WalkProgress::from_initial(&model, std::f64::consts::FRAC_PI_6, 1.0).unwrap();
        let mut walker = Walker::with_options(model.clone(), options).unwrap();
        match walker.step(&mut run, &mut Passive, &mut ()).unwrap() {
            StepOutcome::HeelStrike(r) => r,
            other => panic!("{other:?}"),
        }
    };
    let fine = SimOptions {
        tolerances: Tolerances {
            rtol: 1e-13,
            atol: 1e-15,
            ..Tolerances::default()
        },
        ..SimOptions::default()
    };
    let (a, b) = (step(SimOptions::default()), step(fine));
    assert!((a.t - b.t).abs() < 1e-9, "t {} vs {}", a.t, b.t);
    for i in 0..4 {
        assert!((a.state.q[i] - b.state.q[i]).abs() < 1e-9, "q[{i}]");
        assert!((a.state.qd[i] - b.state.qd[i]).abs() < 1e-9, "qd[{i}]");
    }
}
