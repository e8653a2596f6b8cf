//! The walker's mode machine: one step from heel strike to heel strike, the handling
//! of every located event (heel strike, knee stops and unlock, settling, failures).

use super::*;

/// The simulator: a validated model, options and a warm-started integrator.
#[derive(Clone, Debug)]
pub struct Walker {
    pub(super) model: Model,
    pub(super) options: SimOptions,
    pub(super) integrator: Dop853<STATE_DIM>,
}

/// The knee-free touchdown rule of one step (model §4, revision 4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Touchdown {
    /// Whether the clearance has risen through h_arm (or started above it).
    pub(super) armed: bool,
    /// c₀ − δ, c₀ = min(0, c at the step start): an unarmed foot below it has scuffed.
    pub(super) scuff_level: f64,
}

/// Internal per-step bookkeeping.
pub(super) struct StepContext {
    pub(super) start: f64,
    pub(super) touchdown: Touchdown,
    pub(super) work: Work,
    pub(super) stats: StepStats,
    pub(super) recent: [f64; 64],
    pub(super) n_recent: usize,
}

#[allow(clippy::large_enum_variant)] // short-lived, returned by value once per event
pub(super) enum Handled {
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
        self.resolve_knees(&mut run.state, act, &mut cx, observer)?;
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
            self.resolve_knees(&mut run.state, act, &mut cx, observer)?;
        }
    }

    /// Integrates the current mode from `state` to its first event (or the stall
    /// time); returns the segment's end and its guard layout.
    pub(super) fn advance_segment<A: Actuation, O: SimObserver>(
        &mut self,
        state: &WalkerState,
        act: &A,
        cx: &StepContext,
        observer: &mut O,
    ) -> Result<(SegmentEnd<STATE_DIM>, [GuardKind; MAX_MODE_GUARDS], usize), SimError> {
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
    pub(super) fn touchdown_rule(&self, s: &WalkerState) -> Touchdown {
        let c = self.model.swing_clearance(&s.q);
        Touchdown {
            armed: self.model.variant() == Variant::KneeFree && c >= self.options.arming_height,
            scuff_level: c.min(0.0) - self.options.contact_tolerance,
        }
    }

    pub(super) fn observe<'s>(&'s self, s: &'s WalkerState, step_start: f64) -> Observation<'s> {
        Observation {
            model: &self.model,
            t: s.t,
            step_start,
            q: &s.q,
            qd: &s.qd,
        }
    }

    pub(super) fn locks_of(&self, knees: Knees) -> Locks {
        match self.model.variant() {
            Variant::KneeLocked => Locks::BOTH,
            Variant::KneeFree => knees.locks(),
        }
    }

    /// Failures visible at a segment start (the guards only see crossings after it).
    pub(super) fn instant_failure<A: Actuation>(
        &self,
        s: &WalkerState,
        act: &A,
    ) -> Option<Failure> {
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

    pub(super) fn fail<O: SimObserver>(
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

    pub(super) fn count_event(&self, cx: &mut StepContext, t: f64) -> Result<(), SimError> {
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

    pub(super) fn handle<A: Actuation, O: SimObserver>(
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
            // Stop arrivals and unlocks are resolved by `resolve_knees`, which sees the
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

    pub(super) fn heel_strike<A: Actuation, O: SimObserver>(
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
    pub(super) fn resolve_knees<A: Actuation, O: SimObserver>(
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
    pub(super) fn knee_transition(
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
    pub(super) fn free_knee_transition(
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

    pub(super) fn apply_knee_change<O: SimObserver>(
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

pub(super) fn pack(s: &WalkerState) -> [f64; STATE_DIM] {
    let mut y = [0.0; STATE_DIM];
    y[..4].copy_from_slice(&s.q);
    y[4..8].copy_from_slice(&s.qd);
    y
}
