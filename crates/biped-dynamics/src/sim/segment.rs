//! One continuous segment as a hybrid ODE: the guards of the current mode (kinematic
//! and force guards, controller switches, joint-power kinks), their rate bounds for the
//! grazing screen's proofs, and the stage-sampled force guards.

use super::*;

/// What a guard in the current mode watches, in priority order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum GuardKind {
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
    pub(super) fn is_force(self) -> bool {
        matches!(self, GuardKind::StanceLiftOff | GuardKind::Unlock(_))
    }
}

/// The most guards one mode of the walker declares (the hybrid ODE's own bound,
/// `hybrid_ode::MAX_GUARDS`, is larger).
pub(super) const MAX_MODE_GUARDS: usize = 48;

/// Shortest integrator step \[s\] whose force guards get a rate bound. The bound costs
/// about nine stage-gap samples (11 k instructions against 1.2 k a sample, measured on
/// the default walk; interval arithmetic, `Model::force_rate_bounds`); a proof saves
/// the force guards' stage-gap samples, about 0.6 per millisecond of the step (its
/// stage gaps wider than the 1 ms resolution), and not every bound proves, so shorter
/// steps would pay more for the bound than it saves (10 ms and 20 ms measured the
/// same). Leaving a bound out is always sound (the guard is sampled).
const FORCE_BOUND_MIN_STEP: f64 = 0.02;

/// The ODE of one continuous segment (fixed knee locks and controller phase).
pub(super) struct Segment<'a, A: Actuation> {
    pub(super) model: &'a Model,
    pub(super) act: &'a A,
    pub(super) locks: Locks,
    pub(super) knees: Knees,
    pub(super) step_start: f64,
    pub(super) fall_height: f64,
    pub(super) arming_height: f64,
    pub(super) contact_tolerance: f64,
    /// c₀ − δ: the Scuff level of this step.
    pub(super) scuff_level: f64,
    /// Whether the force guards (lift-off, unlock) take part in grazing detection.
    pub(super) graze_forces: bool,
    pub(super) kinds: [GuardKind; MAX_MODE_GUARDS],
    pub(super) n_guards: usize,
    pub(super) n_switch: usize,
    /// The guards (bit i for guard i) that need the geometry (sines and cosines), a
    /// dynamics solve, the torques (joint powers), the switch functions.
    pub(super) needs: GuardNeeds,
}

/// Guard masks by the shared pieces their values need (see [`Segment::evaluate_masked`]).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct GuardNeeds {
    pub(super) geometry: u64,
    pub(super) force: u64,
    pub(super) power: u64,
    pub(super) switch: u64,
}

impl GuardNeeds {
    fn of(kinds: &[GuardKind], locked: bool) -> GuardNeeds {
        let mut n = GuardNeeds::default();
        for (i, k) in kinds.iter().enumerate() {
            let bit = 1u64 << i;
            match k {
                GuardKind::Fall | GuardKind::Scuff | GuardKind::Arm => n.geometry |= bit,
                GuardKind::HeelStrike if !locked => n.geometry |= bit,
                GuardKind::StanceLiftOff | GuardKind::Unlock(_) => n.force |= bit,
                GuardKind::Power { .. } => n.power |= bit,
                GuardKind::Switch(_) => n.switch |= bit,
                _ => {}
            }
        }
        n
    }
}

impl<'a, A: Actuation> Segment<'a, A> {
    pub(super) fn new(
        model: &'a Model,
        options: &SimOptions,
        act: &'a A,
        knees: Knees,
        touchdown: Touchdown,
        step_start: f64,
    ) -> Self {
        let mut kinds = [GuardKind::Fall; MAX_MODE_GUARDS];
        let mut n = 0;
        let mut push = |k: GuardKind| {
            if n < MAX_MODE_GUARDS {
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
            needs: GuardNeeds::of(&kinds[..n], model.variant() == Variant::KneeLocked),
        }
    }

    pub(super) fn observation<'o>(
        &'o self,
        t: f64,
        q: &'o [f64; 4],
        qd: &'o [f64; 4],
    ) -> Observation<'o> {
        Observation {
            model: self.model,
            t,
            step_start: self.step_start,
            q,
            qd,
        }
    }
}

pub(super) fn split(y: &[f64; STATE_DIM]) -> ([f64; 4], [f64; 4]) {
    ([y[0], y[1], y[2], y[3]], [y[4], y[5], y[6], y[7]])
}

pub(super) fn knee_angle(q: &[f64; 4], leg: Leg) -> f64 {
    match leg {
        Leg::Stance => q[1] - q[0],
        Leg::Swing => q[2] - q[3],
    }
}

pub(super) fn knee_rate(qd: &[f64; 4], leg: Leg) -> f64 {
    knee_angle(qd, leg)
}

impl<A: Actuation> Segment<'_, A> {
    /// The value of a guard that depends on the configuration, the rates and time only
    /// (no dynamics solve); `None` for the force guards.
    #[inline]
    pub(super) fn kinematic_guard(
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

    pub(super) fn switch_values(
        &self,
        t: f64,
        q: &[f64; 4],
        qd: &[f64; 4],
    ) -> [f64; MAX_MODE_GUARDS] {
        let mut switches = [0.0; MAX_MODE_GUARDS];
        if self.n_switch > 0 {
            self.act
                .switch_functions(&self.observation(t, q, qd), &mut switches[..self.n_switch]);
        }
        switches
    }

    /// The joint powers u·rate of the controller's torques (row 0) and of the
    /// disturbance's (row 1), joints in [`crate::dynamics::joint_rates`] order.
    pub(super) fn powers(u: &ActuatorTorques, qd: &[f64; 4]) -> [[f64; 3]; 2] {
        let r = crate::dynamics::joint_rates(qd);
        let row = |j: &JointTorques| [j.hip * r[0], j.stance_knee * r[1], j.swing_knee * r[2]];
        [row(&u.control), row(&u.disturbance)]
    }

    /// Rate bounds of the guards over a step's region (the grazing screen's proofs,
    /// [`HybridOde::guard_rate_bounds`]): the geometric guards from the angle ranges and
    /// rates, the knee stops from the angle rates, the switches from the torque law, the
    /// joint powers from constant torques times the joint accelerations; the force guards
    /// (when grazing) from constant torques by interval arithmetic over the box
    /// (`Model::force_rate_bounds`, steps of at least [`FORCE_BOUND_MIN_STEP`]).
    pub(super) fn rate_bounds(&self, r: &StepRegion<STATE_DIM>, out: &mut [f64]) {
        let four = |v: &[f64; STATE_DIM], o: usize| [v[o], v[o + 1], v[o + 2], v[o + 3]];
        let eight = |v: &[f64; STATE_DIM]| -> [f64; 8] { std::array::from_fn(|k| v[k]) };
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
        // The force guards: bounded over the box when the torques are constant.
        let long = r.t_b - r.t_a >= FORCE_BOUND_MIN_STEP;
        let kinds = &self.kinds[..self.n_guards];
        let stops = Locks {
            stance: kinds.contains(&GuardKind::Unlock(Leg::Stance)),
            swing: kinds.contains(&GuardKind::Unlock(Leg::Swing)),
        };
        // Both knees locked with each leg's thigh and shank moving as one (and no stop
        // torque asked for): the compass walker's cheaper bound over those paths.
        let compass = self.locks == Locks::BOTH
            && stops == Locks::NONE
            && [(1, 0), (3, 2), (5, 4), (7, 6)]
                .iter()
                .all(|&(k, j)| r.moves_as(k, j));
        let forces = torques.filter(|_| self.graze_forces && long).map(|u| {
            let (lo, hi, rate) = (eight(&r.y_lo), eight(&r.y_hi), eight(&r.rate));
            if compass {
                let normal_force = self
                    .model
                    .locked_normal_force_rate(&lo, &hi, &rate, &u.total());
                return crate::force_rates::ForceRates {
                    normal_force,
                    stance_stop_torque: f64::INFINITY,
                    swing_stop_torque: f64::INFINITY,
                };
            }
            self.model
                .force_rate_bounds(&lo, &hi, &rate, &u.total(), (self.locks, stops))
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
                GuardKind::StanceLiftOff => forces.map_or(f64::INFINITY, |f| f.normal_force),
                GuardKind::Unlock(Leg::Stance) => {
                    forces.map_or(f64::INFINITY, |f| f.stance_stop_torque)
                }
                GuardKind::Unlock(Leg::Swing) => {
                    forces.map_or(f64::INFINITY, |f| f.swing_stop_torque)
                }
            };
        }
    }

    /// Every guard at (t, y); the dynamics solve only if `forces`.
    pub(super) fn evaluate(&self, t: f64, y: &[f64; STATE_DIM], out: &mut [f64], forces: bool) {
        self.evaluate_masked(t, y, out, forces, u64::MAX);
    }

    /// The guards of `mask` at (t, y) into `out` (the others untouched); the dynamics
    /// solve only if `forces` and a force guard is asked for. Each shared piece (the
    /// sines and cosines, the torques, the switch functions) is computed only if a guard
    /// asked for needs it, by the same functions as for the whole vector, so every
    /// value is the same bits whatever the mask.
    pub(super) fn evaluate_masked(
        &self,
        t: f64,
        y: &[f64; STATE_DIM],
        out: &mut [f64],
        forces: bool,
        mask: u64,
    ) {
        let (q, qd) = split(y);
        let n = self.needs;
        let geometric = mask & n.geometry != 0;
        let force = forces && mask & n.force != 0;
        let powered = mask & n.power != 0;
        // One trigonometric evaluation serves the dynamics solve and the geometric guards.
        let trig = (geometric || force).then(|| crate::dynamics::Trig::new(&q));
        let u = (force || powered).then(|| self.act.torques(&self.observation(t, &q, &qd)));
        let acc = match (force, &trig, &u) {
            (true, Some(trig), Some(u)) => {
                Some(
                    self.model
                        .accelerations_trig(trig, &qd, &u.total(), self.locks),
                )
            }
            _ => None,
        };
        let pieces = Pieces { trig, u, acc };
        self.fill_guards(t, (&q, &qd), &pieces, mask, out);
    }

    /// The guards of `mask` into `out` from the shared pieces (each present if an
    /// asked guard needs it; see [`Segment::evaluate_masked`]).
    #[inline]
    fn fill_guards(
        &self,
        t: f64,
        (q, qd): (&[f64; 4], &[f64; 4]),
        pieces: &Pieces,
        mask: u64,
        out: &mut [f64],
    ) {
        let Pieces { trig, u, acc } = pieces;
        let (trig, u, acc) = (trig.as_ref(), u.as_ref(), *acc);
        let n = self.needs;
        let geometric = mask & n.geometry != 0;
        let powered = mask & n.power != 0;
        let (clearance, hip_height) = match trig {
            Some(trig) if geometric => {
                let (clearance, _, hip_height) = self.model.guard_geometry(trig);
                (clearance, hip_height)
            }
            _ => (0.0, 0.0),
        };
        // The switch functions only when asked for (no zeroed buffer otherwise).
        let switch_buf;
        let switches: &[f64] = if mask & n.switch != 0 {
            switch_buf = self.switch_values(t, q, qd);
            &switch_buf
        } else {
            &[]
        };
        let powers = match u {
            Some(u) if powered => Self::powers(u, qd),
            _ => [[0.0; 3]; 2],
        };
        let all = if self.n_guards >= 64 {
            u64::MAX
        } else {
            (1u64 << self.n_guards) - 1
        };
        let mut rest = mask & all;
        while rest != 0 {
            let i = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            let kind = self.kinds[i];
            let geometry = (clearance, hip_height);
            if let Some(v) = self.kinematic_guard(kind, q, geometry, switches, &powers) {
                out[i] = v;
                continue;
            }
            let Some(acc) = acc else { continue };
            out[i] = force_guard(kind, acc);
        }
    }
}

/// The pieces the guards share (see [`Segment::evaluate_masked`]): the sines and
/// cosines, the torques, the dynamics solve (`Some(None)`: it failed).
struct Pieces {
    trig: Option<crate::dynamics::Trig>,
    u: Option<ActuatorTorques>,
    acc: Option<Option<crate::dynamics::Accelerations>>,
}

/// The value of a force guard from the dynamics solve (NaN if it failed).
pub(super) fn force_guard(kind: GuardKind, acc: Option<crate::dynamics::Accelerations>) -> f64 {
    acc.map_or(f64::NAN, |a| match kind {
        GuardKind::StanceLiftOff => a.normal_force,
        GuardKind::Unlock(Leg::Stance) => a.stance_stop_torque,
        _ => a.swing_stop_torque,
    })
}

impl<A: Actuation> Segment<'_, A> {
    /// The state's rate: q̇, q̈ (NaN if the solve failed) and the three work rates.
    pub(super) fn write_rates(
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

    fn screened_guards(&self, t: f64, y: &[f64; STATE_DIM], mask: u64, out: &mut [f64]) {
        // Only what the screened guards need (the knee-locked heel strike alone is a sum
        // of two angles: no sines, no torques).
        self.evaluate_masked(t, y, out, false, mask);
    }

    fn guard_rate_bounds(&self, region: &StepRegion<STATE_DIM>, out: &mut [f64]) {
        self.rate_bounds(region, out);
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
                _ => [0.0; MAX_MODE_GUARDS],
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
        let mut out = [0.0; MAX_MODE_GUARDS];
        self.evaluate(t, y, &mut out[..self.n_guards], true);
        out[i]
    }

    fn guards(&self, t: f64, y: &[f64; STATE_DIM], out: &mut [f64]) {
        self.evaluate(t, y, out, true);
    }
}

impl<A: Actuation> Segment<'_, A> {
    /// A stage's torques, dynamics solve and rates `dy` (what `rhs` computes, bit for
    /// bit), with the pieces the force guards read.
    #[inline]
    fn stage_rates(
        &self,
        t: f64,
        (q, qd): (&[f64; 4], &[f64; 4]),
        dy: &mut [f64; STATE_DIM],
    ) -> (
        crate::dynamics::Trig,
        ActuatorTorques,
        Option<crate::dynamics::Accelerations>,
    ) {
        let u = self.act.torques(&self.observation(t, q, qd));
        let total = u.total();
        let trig = crate::dynamics::Trig::new(q);
        let acc = self.model.accelerations_trig(&trig, qd, &total, self.locks);
        self.write_rates(qd, acc.map(|a| a.qdd), &u, &total, dy);
        (trig, u, acc)
    }
}

impl<A: Actuation> StageSampled<STATE_DIM> for Segment<'_, A> {
    fn sampled_guards(&self, t: f64, y: &[f64; STATE_DIM], out: &mut [f64]) {
        // The force guards alone (a stage-gap sample when no kinematic guard is
        // screened): the same torques and dynamics solve as `evaluate`, bit for bit.
        let (q, qd) = split(y);
        let trig = crate::dynamics::Trig::new(&q);
        let u = self.act.torques(&self.observation(t, &q, &qd));
        let acc = self
            .model
            .accelerations_trig(&trig, &qd, &u.total(), self.locks);
        for (i, kind) in self.kinds[..self.n_guards].iter().enumerate() {
            if kind.is_force() {
                out[i] = force_guard(*kind, acc);
            }
        }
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

    fn rhs_and_guards(
        &self,
        t: f64,
        y: &[f64; STATE_DIM],
        dy: &mut [f64; STATE_DIM],
        out: &mut [f64],
    ) {
        // One dynamics solve for the right-hand side and the force guards (q̈ the same
        // as `rhs`'s, bit for bit, as in `rhs_sampled`); the guards from the same pieces
        // as `guards`.
        let (q, qd) = split(y);
        let (trig, u, acc) = self.stage_rates(t, (&q, &qd), dy);
        let pieces = Pieces {
            trig: Some(trig),
            u: Some(u),
            acc: Some(acc),
        };
        self.fill_guards(t, (&q, &qd), &pieces, u64::MAX, out);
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
        let (_, _, acc) = self.stage_rates(t, (&q, &qd), dy);
        for (i, kind) in self.kinds[..self.n_guards].iter().enumerate() {
            if kind.is_force() {
                out[i] = force_guard(*kind, acc);
            }
        }
    }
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
        /// A masked evaluation gives every asked guard the bits of the whole vector
        /// (forces included or not), both variants, free and locked knees.
        #[test]
        fn masked_guards_equal_the_whole_vector(
            q in four(-1.2..1.2), qd in four(-4.0..4.0), u in four(-3.0..3.0),
            mask in any::<u64>(), forces in any::<bool>(),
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
            let mut y = [0.0; STATE_DIM];
            y[..4].copy_from_slice(&q);
            y[4..8].copy_from_slice(&qd);
            let ng = seg.num_guards();
            let (mut whole, mut masked) = ([0.0; MAX_MODE_GUARDS], [f64::NAN; MAX_MODE_GUARDS]);
            seg.evaluate(0.1, &y, &mut whole[..ng], forces);
            seg.evaluate_masked(0.1, &y, &mut masked[..ng], forces, mask);
            for i in (0..ng).filter(|i| (mask >> i) & 1 == 1) {
                if forces || !seg.kinds[i].is_force() {
                    prop_assert_eq!(masked[i].to_bits(), whole[i].to_bits(), "guard {:?}", seg.kinds[i]);
                }
            }
        }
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
                tied: std::array::from_fn(|k| k),
            };
            for k in 0..8 {
                region.y_lo[k] = ya[k].min(yb[k]);
                region.y_hi[k] = ya[k].max(yb[k]);
                region.rate[k] = if k < 4 { v[k].abs() } else { a[k - 4].abs() };
            }
            let ng = seg.num_guards();
            let mut bound = [0.0; MAX_MODE_GUARDS];
            seg.rate_bounds(&region, &mut bound[..ng]);
            let n = 400;
            let ds = h / f64::from(n);
            let mut prev = [0.0; MAX_MODE_GUARDS];
            seg.guards(0.0, &ya, &mut prev[..ng]);
            for k in 1..=n {
                let s = h * f64::from(k) / f64::from(n);
                let mut g = [0.0; MAX_MODE_GUARDS];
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

    /// Constant controller and disturbance torques (a push held over the step).
    struct Pushed(ActuatorTorques);

    impl Actuation for Pushed {
        fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
        fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
            self.0
        }
        fn torques_constant_between_switches(&self) -> bool {
            true
        }
    }

    fn knee_state(k: u8) -> KneeState {
        match k % 3 {
            0 => KneeState::Free,
            1 => KneeState::AtExtensionStop,
            _ => KneeState::AtFlexionStop,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        /// The walker's proofs (`HybridOde::guard_rate_bounds`, the trait method the
        /// integrator calls) over random boxes: a curved path (each component a
        /// parabola in time) inside a box that contains it with random margins, rate
        /// bounds at or above the path's own, every knee state pattern, both stance
        /// locks, force guards screened or not, controller and disturbance torques. The
        /// bound is never below the rate sampled along the path (difference quotients
        /// over 300 pieces): a bound over a box holds for every path in it.
        #[test]
        fn guard_rate_bounds_hold_over_random_boxes(
            c in proptest::array::uniform8(-1.0f64..1.0), v in proptest::array::uniform8(-4.0f64..4.0),
            w in proptest::array::uniform8(-200.0f64..200.0), margin in proptest::array::uniform8(0.0f64..0.05),
            slack in proptest::array::uniform8(0.0f64..1.0),
            h in 1e-3f64..0.05, u in four(-3.0..3.0), d in four(-3.0..3.0),
            free in any::<bool>(), armed in any::<bool>(), stance in 0u8..3, swing in 0u8..3,
            bilateral in any::<bool>(), graze in any::<bool>(),
        ) {
            let variant = if free { Variant::KneeFree } else { Variant::KneeLocked };
            let model = ModelParams::default().check(variant).unwrap();
            let options = SimOptions {
                stance_lock: if bilateral { StanceLock::Bilateral } else { StanceLock::Unilateral },
                grazing_force_guards: graze,
                ..SimOptions::default()
            };
            let act = Pushed(ActuatorTorques {
                control: JointTorques { hip: u[0], stance_knee: u[1], swing_knee: u[2] },
                disturbance: JointTorques { hip: d[0], stance_knee: d[1], swing_knee: d[2] },
            });
            let knees = Knees { stance: knee_state(stance), swing: knee_state(swing) };
            let touchdown = Touchdown { armed, scuff_level: -0.01 * u[3].abs() };
            let seg = Segment::new(&model, &options, &act, knees, touchdown, -0.1);
            // The angles scaled into ±1.2 rad, the rates' accelerations up to 800 rad/s².
            let y_at = |s: f64| {
                let mut y = [0.0; STATE_DIM];
                for k in 0..8 {
                    let scale = if k < 4 { 1.2 } else { 4.0 };
                    y[k] = scale * c[k] + v[k] * s + (if k < 4 { 0.05 } else { 2.0 }) * w[k] * s * s;
                }
                y
            };
            let n = 300;
            let mut region = StepRegion {
                t_a: 0.2,
                t_b: 0.2 + h,
                y_lo: [f64::INFINITY; STATE_DIM],
                y_hi: [f64::NEG_INFINITY; STATE_DIM],
                rate: [0.0; STATE_DIM],
                // Independent random paths: no component moves as another.
                tied: std::array::from_fn(|k| k),
            };
            let path: Vec<[f64; STATE_DIM]> =
                (0..=n).map(|k| y_at(h * f64::from(k) / f64::from(n))).collect();
            for k in 0..8 {
                let quad = if k < 4 { 0.05 } else { 2.0 } * w[k];
                // The parabola's extremum, if inside the step, bounds the box too.
                let vertex = -v[k] / (2.0 * quad);
                let mut ends = vec![y_at(0.0)[k], y_at(h)[k]];
                if vertex > 0.0 && vertex < h {
                    ends.push(y_at(vertex)[k]);
                }
                let lo = ends.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = ends.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                region.y_lo[k] = lo - margin[k];
                region.y_hi[k] = hi + margin[k];
                let peak = v[k].abs().max((v[k] + 2.0 * quad * h).abs());
                region.rate[k] = peak * (1.0 + slack[k]);
            }
            for y in &path {
                for k in 0..8 {
                    prop_assume!(y[k] >= region.y_lo[k] - 1e-12 && y[k] <= region.y_hi[k] + 1e-12);
                }
            }
            let ng = seg.num_guards();
            let mut bound = [f64::NAN; MAX_MODE_GUARDS];
            HybridOde::guard_rate_bounds(&seg, &region, &mut bound[..ng]);
            for i in 0..ng {
                prop_assert!(bound[i] >= 0.0, "guard {:?}: bound {}", seg.kinds[i], bound[i]);
            }
            let ds = h / f64::from(n);
            let mut prev = [0.0; MAX_MODE_GUARDS];
            seg.guards(region.t_a, &path[0], &mut prev[..ng]);
            for (k, y) in path.iter().enumerate().skip(1) {
                let t = region.t_a + h * k as f64 / f64::from(n);
                let mut g = [0.0; MAX_MODE_GUARDS];
                seg.guards(t, y, &mut g[..ng]);
                for i in 0..ng {
                    let slope = (g[i] - prev[i]).abs() / ds;
                    prop_assert!(
                        slope <= bound[i] * (1.0 + 1e-9) + 1e-9,
                        "guard {:?}: slope {} > bound {}", seg.kinds[i], slope, bound[i]
                    );
                }
                prev = g;
            }
        }
    }
}
