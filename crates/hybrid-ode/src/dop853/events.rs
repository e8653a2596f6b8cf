//! The event loop of one call: step attempts, endpoint crossings, the earliest
//! crossing located on the dense output, and the event state pushed onto the far
//! side of the fired guards.

use super::*;

/// Iteration bound of the root finder (Brent needs ~10–60 in practice).
pub(super) const ROOT_MAX_ITER: usize = 200;
/// Bound on real steps used to move an event onto the far side.
pub(super) const MAX_PUSH: usize = 16;
/// The 6-point Gauss–Legendre rule on [−1, 1] (exact for polynomials of degree 11):
/// nodes ±x with weight w.
pub(super) const GAUSS_LEGENDRE_6: [(f64, f64); 3] = [
    (0.238_619_186_083_196_9, 0.467_913_934_572_691_05),
    (0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (0.932_469_514_203_152, 0.171_324_492_379_170_35),
];

/// Evaluates single normalised guards `s·g_i(t, y_dense(t))` on a dense step.
pub(super) struct Probe<'a, S, const N: usize> {
    pub(super) sys: &'a S,
    pub(super) dense: &'a DenseStep<N>,
    pub(super) ng: usize,
    pub(super) buf: [f64; MAX_GUARDS],
    pub(super) evals: u64,
}

impl<'a, S: HybridOde<N>, const N: usize> Probe<'a, S, N> {
    pub(super) fn new(sys: &'a S, dense: &'a DenseStep<N>, ng: usize) -> Self {
        Self {
            sys,
            dense,
            ng,
            buf: [0.0; MAX_GUARDS],
            evals: 0,
        }
    }

    /// All guards at `t` on the interpolant (into `self.buf`).
    pub(super) fn all(&mut self, t: f64) -> &[f64; MAX_GUARDS] {
        let y = self.dense.eval(t);
        self.sys.guards(t, &y, &mut self.buf[..self.ng]);
        self.evals += 1;
        &self.buf
    }

    pub(super) fn phi(&mut self, i: usize, s: f64, t: f64) -> f64 {
        let y = self.dense.eval(t);
        self.evals += 1;
        s * self.sys.guard(i, t, &y)
    }
}

/// Crossing of a guard between two consecutive values, in normalised form.
/// Returns the sign `s` (`+1` falling, `-1` rising) if the pair shows one.
pub(super) fn pair_crossing(dir: Direction, ga: f64, gb: f64) -> Option<f64> {
    if dir.allows_falling() && ga > 0.0 && gb <= 0.0 {
        Some(1.0)
    } else if dir.allows_rising() && ga < 0.0 && gb >= 0.0 {
        Some(-1.0)
    } else {
        None
    }
}

/// Senses to examine for a direction: `+1` (falling) and/or `-1` (rising).
pub(super) fn senses(dir: Direction) -> impl Iterator<Item = f64> {
    let f = dir.allows_falling().then_some(1.0);
    let r = dir.allows_rising().then_some(-1.0);
    f.into_iter().chain(r)
}

/// The set bits of `mask`, lowest first.
pub(super) fn bits(mask: u64) -> impl Iterator<Item = usize> {
    let mut rest = mask;
    std::iter::from_fn(move || {
        (rest != 0).then(|| {
            let i = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            i
        })
    })
}

pub(super) fn check_guards(ng: usize, t: f64, g: &[f64; MAX_GUARDS]) -> Result<(), IntegrateError> {
    match g[..ng].iter().position(|v| !v.is_finite()) {
        Some(index) => Err(IntegrateError::NonFiniteGuard { t, index }),
        None => Ok(()),
    }
}
/// An accepted step `[t, t_new]` (`t_new` is `t + h`, or `t_end` for a clipped last
/// step).
pub(super) struct AcceptedStep<'a, const N: usize> {
    pub(super) t: f64,
    pub(super) y: &'a [f64; N],
    pub(super) t_new: f64,
    pub(super) y_new: &'a [f64; N],
    pub(super) h: f64,
}

/// The earliest located crossing of an accepted step.
pub(super) struct LocatedEvent {
    /// Its time t*.
    pub(super) t_star: f64,
    /// The guard that causes the event.
    pub(super) cause: usize,
    /// Guards crossing within [`SIMULTANEOUS_EVENT_WINDOW`] of t*.
    pub(super) fired: u64,
    /// The event state may be pushed forward up to here (the fired guards' bracket
    /// ends).
    pub(super) cap: f64,
}

/// Scratch buffers of the event loop, kept in the integrator so that a call does not
/// zero kilobytes of arrays (that was 5 % of a walking episode's instructions). Only
/// the entries a call writes are read back.
#[derive(Clone, Debug)]
pub(super) struct Scratch<const N: usize> {
    /// Stages of the current step (see [`rk_step`]; `k[0]` = f at the step start).
    pub(super) k: [[f64; N]; 16],
    /// Guards at the start and the end of the current step.
    pub(super) g_a: [f64; MAX_GUARDS],
    pub(super) g_b: [f64; MAX_GUARDS],
    pub(super) specs: [GuardSpec; MAX_GUARDS],
    /// Sample times and guard values of the grazing search.
    pub(super) ts: [f64; NS_MAX],
    pub(super) samples: [[f64; MAX_GUARDS]; NS_MAX],
    /// Whether grid sample `j` evaluated every guard (the stage-sampled ones too).
    pub(super) full: [bool; NS_MAX],
    /// Crossing brackets and senses, valid for the guards of the candidate mask.
    pub(super) brackets: [Bracket; MAX_GUARDS],
    pub(super) sense: [f64; MAX_GUARDS],
    /// Stage samples of the stage-sampled grazing guards, of the current attempt.
    pub(super) stage: StageSamples,
    /// Whether the next attempt leaves the stage samples out (plain right-hand sides),
    /// to be taken afterwards only if its screen needs them: the last accepted step's
    /// did not (its stage-sampled guards were proven or crossed at the ends).
    pub(super) defer_stages: bool,
    /// Whether the current attempt took its stage samples.
    pub(super) stages_taken: bool,
    /// Whether the current step's screen needed stage samples.
    pub(super) stages_needed: bool,
}

impl<const N: usize> Scratch<N> {
    pub(super) fn new() -> Box<Self> {
        Box::new(Self {
            k: [[0.0; N]; 16],
            g_a: [0.0; MAX_GUARDS],
            g_b: [0.0; MAX_GUARDS],
            specs: [GuardSpec::new(Direction::Either); MAX_GUARDS],
            ts: [0.0; NS_MAX],
            samples: [[0.0; MAX_GUARDS]; NS_MAX],
            full: [false; NS_MAX],
            brackets: [Bracket {
                lo: 0.0,
                phi_lo: 0.0,
                hi: 0.0,
                phi_hi: 0.0,
            }; MAX_GUARDS],
            sense: [0.0; MAX_GUARDS],
            stage: [[0.0; MAX_GUARDS]; 13],
            defer_stages: false,
            stages_taken: false,
            stages_needed: false,
        })
    }
}

/// One call of the event loop: the system, its guard layout, the integrator's
/// settings, statistics and scratch space.
pub(super) struct Pass<'a, S, const N: usize> {
    pub(super) sys: &'a S,
    pub(super) ng: usize,
    /// Bit `i` set if guard `i` is grazing.
    pub(super) graze_mask: u64,
    /// The grazing guards screened on stage samples ([`StageSampled::rhs_sampled`]).
    pub(super) stage_mask: u64,
    /// Samples in the current step's grid, both ends included.
    pub(super) ns: usize,
    pub(super) tol: Tolerances,
    pub(super) mode: EventState,
    pub(super) stats: &'a mut Stats,
    pub(super) w: &'a mut Scratch<N>,
    /// The time at which the last accepted attempt's FSAL evaluation wrote the guards
    /// into `g_b` (taken by [`Pass::guards_at_end`]).
    pub(super) end_guards_at: Option<f64>,
}

impl<'a, S: StageSampled<N>, const N: usize> Pass<'a, S, N> {
    /// A pass over `sys` with `ng` guards; reads the guard layout.
    pub(super) fn new(
        sys: &'a S,
        ng: usize,
        tol: Tolerances,
        mode: EventState,
        stats: &'a mut Stats,
        w: &'a mut Scratch<N>,
    ) -> Self {
        let mut graze_mask = 0u64;
        for (i, s) in w.specs.iter_mut().enumerate().take(ng) {
            *s = sys.guard_spec(i);
            if s.grazing {
                graze_mask |= 1 << i;
            }
        }
        let stage_mask = graze_mask & sys.stage_sampled_guards();
        Self {
            sys,
            ng,
            graze_mask,
            stage_mask,
            ns: NS,
            tol,
            mode,
            stats,
            w,
            end_guards_at: None,
        }
    }

    /// Evaluates the guards and `f` at the start `(t0, y0)`.
    pub(super) fn start(&mut self, t0: f64, y0: &[f64; N]) -> Result<(), IntegrateError> {
        let (sys, ng, w) = (self.sys, self.ng, &mut *self.w);
        if ng > 0 {
            sys.guards(t0, y0, &mut w.g_a[..ng]);
            self.stats.guard_evals += 1;
            check_guards(ng, t0, &w.g_a)?;
        }
        sys.rhs(t0, y0, &mut w.k[0]);
        self.stats.rhs_evals += 1;
        if !all_finite(&w.k[0]) {
            return Err(IntegrateError::NonFinite { t: t0 });
        }
        Ok(())
    }

    /// One step attempt of size `h` from `(t, y)`.
    pub(super) fn attempt(
        &mut self,
        control: &mut StepControl,
        t: f64,
        y: &[f64; N],
        h: f64,
    ) -> Result<Attempt<N>, IntegrateError> {
        let (sys, w) = (self.sys, &mut *self.w);
        // The stage samples are a by-product of the stages; when the last step's screen
        // did not need them they are taken afterwards, if at all (`fill_stage_samples`:
        // the same values).
        w.stages_taken = self.stage_mask != 0 && !w.defer_stages;
        w.stages_needed = false;
        let (y_new, err) = if w.stages_taken {
            rk_step_sampled(sys, t, y, h, &mut w.k, &self.tol, self.stats, &mut w.stage)
        } else {
            rk_step(sys, t, y, h, &mut w.k, &self.tol, self.stats)
        };
        let mut finite = err.is_finite();
        let accept = finite && err <= 1.0;
        if accept {
            // FSAL evaluation at the new point, with the guards there: the step's end
            // guards when it ends at t + h (`guards_at_end`), the same bits as
            // evaluating them again.
            let t_b = t + h;
            if self.ng > 0 {
                sys.rhs_and_guards(t_b, &y_new, &mut w.k[12], &mut w.g_b[..self.ng]);
                self.end_guards_at = Some(t_b);
            } else {
                sys.rhs(t_b, &y_new, &mut w.k[12]);
            }
            self.stats.rhs_evals += 1;
            finite = all_finite(&w.k[12]);
        }
        if !finite {
            control.nonfinite += 1;
            self.stats.rejected_steps += 1;
            let h_retry = h * FAC_MIN;
            control.reject = true;
            if control.nonfinite >= MAX_NONFINITE || h_retry < self.tol.h_min {
                return Err(IntegrateError::NonFinite { t });
            }
            return Ok(Attempt::Rejected { h_retry });
        }
        if !accept {
            self.stats.rejected_steps += 1;
            control.reject = true;
            let h_retry = h / (1.0 / FAC_MIN).min(err.powf(EXPO) / SAFE);
            return Ok(Attempt::Rejected { h_retry });
        }
        Ok(Attempt::Accepted { y_new, err })
    }

    /// Evaluates the guards at the end of an accepted step (into `g_b`).
    pub(super) fn guards_at_end(
        &mut self,
        t_new: f64,
        y_new: &[f64; N],
    ) -> Result<(), IntegrateError> {
        if self.ng > 0 {
            // The attempt's FSAL evaluation already gave them when the step ends where
            // it evaluated (not a last step clipped onto another time).
            if self.end_guards_at.take().map(f64::to_bits) != Some(t_new.to_bits()) {
                self.sys.guards(t_new, y_new, &mut self.w.g_b[..self.ng]);
            }
            self.stats.guard_evals += 1;
            check_guards(self.ng, t_new, &self.w.g_b)?;
        }
        Ok(())
    }

    /// The end of the accepted step becomes the start of the next one.
    pub(super) fn advance_start(&mut self) {
        let w = &mut *self.w;
        w.k[0] = w.k[12];
        w.g_a[..self.ng].copy_from_slice(&w.g_b[..self.ng]);
    }

    /// The guards that cross in an accepted step (endpoint sign changes and grazing
    /// dips; `brackets`/`sense` hold their brackets), and the step's dense output if a
    /// guard crossed, a grazing guard needed it or `observed`.
    pub(super) fn crossings(
        &mut self,
        step: &AcceptedStep<'_, N>,
        observed: bool,
    ) -> Result<(u64, Option<DenseStep<N>>), IntegrateError> {
        let mut cand = self.endpoint_crossings(step);
        let flagged = self.screen_grazing(step, cand);
        self.w.defer_stages = !self.w.stages_needed;
        let dense = if cand != 0 || flagged != 0 || observed {
            let w = &mut *self.w;
            let Some(mut d) = DenseStep::build(
                self.sys, step.t, step.y, step.y_new, step.h, &mut w.k, self.stats,
            ) else {
                return Err(IntegrateError::NonFinite { t: step.t });
            };
            d.t_b = step.t_new;
            Some(d)
        } else {
            None
        };
        if let (true, Some(dense)) = (flagged != 0, dense.as_ref()) {
            cand |= self.refine_grazing(flagged, dense);
        }
        Ok((cand, dense))
    }

    /// Phase A: guards whose values at the step's ends show a crossing.
    pub(super) fn endpoint_crossings(&mut self, step: &AcceptedStep<'_, N>) -> u64 {
        let w = &mut *self.w;
        let mut cand = 0u64;
        for i in 0..self.ng {
            if let Some(s) = pair_crossing(w.specs[i].direction, w.g_a[i], w.g_b[i]) {
                cand |= 1 << i;
                w.sense[i] = s;
                w.brackets[i] = Bracket {
                    lo: step.t,
                    phi_lo: s * w.g_a[i],
                    hi: step.t_new,
                    phi_hi: s * w.g_b[i],
                };
            }
        }
        cand
    }
    /// Phase D: the earliest crossing among the candidates, on the dense output, and
    /// the guards that fire with it.
    pub(super) fn locate_earliest(
        &mut self,
        cand: u64,
        dense: &DenseStep<N>,
        t_new: f64,
    ) -> LocatedEvent {
        let (ng, w) = (self.ng, &*self.w);
        let mut t_cross = [f64::INFINITY; MAX_GUARDS];
        let mut t_best = f64::INFINITY;
        let mut probe = Probe::new(self.sys, dense, ng);
        for i in bits(cand) {
            let (b, s) = (w.brackets[i], w.sense[i]);
            let limit = t_best + SIMULTANEOUS_EVENT_WINDOW;
            let (hi, phi_hi) = if limit < b.hi {
                // Only a crossing before `limit` can matter.
                if limit <= b.lo {
                    continue;
                }
                let v = probe.phi(i, s, limit);
                if v > 0.0 {
                    continue;
                }
                (limit, v)
            } else {
                (b.hi, b.phi_hi)
            };
            let phi = |tt| probe.phi(i, s, tt);
            let (tr, _) = locate::find_crossing(phi, b.lo, b.phi_lo, hi, phi_hi, ROOT_MAX_ITER);
            t_cross[i] = tr;
            t_best = t_best.min(tr);
        }
        self.stats.guard_evals += probe.evals;
        let t_star = t_best;
        let tie = 2.0 * locate::time_tolerance(t_star);
        let mut fired = 0u64;
        let mut cause = usize::MAX;
        let mut cap = t_new;
        for i in bits(cand) {
            if t_cross[i] <= t_star + SIMULTANEOUS_EVENT_WINDOW {
                fired |= 1 << i;
                cap = cap.min(w.brackets[i].hi);
                if cause == usize::MAX && t_cross[i] <= t_star + tie {
                    cause = i;
                }
            }
        }
        if cause >= ng {
            // Unreachable by construction (the earliest candidate satisfies the tie
            // test); kept so that no input can make the event path panic.
            cause = cand.trailing_zeros() as usize;
            fired |= 1 << cause;
        }
        LocatedEvent {
            t_star,
            cause,
            fired,
            cap: cap.max(t_star),
        }
    }

    /// Locates the earliest crossing of the candidates `cand` of an accepted step,
    /// produces the event state and hands the dense output, cut at the event, to the
    /// observer.
    pub(super) fn finish_on_event<O: FnMut(&DenseStep<N>)>(
        &mut self,
        step: &AcceptedStep<'_, N>,
        mut dense: DenseStep<N>,
        cand: u64,
        observer: Option<&mut O>,
    ) -> SegmentEnd<N> {
        let event = self.locate_earliest(cand, &dense, step.t_new);
        let (t_ev, mut y_ev, fired) = self.event_state(step, &dense, &event);
        self.quadratures_to(step, &dense, t_ev, &mut y_ev);
        dense.t_b = t_ev;
        if let Some(obs) = observer {
            obs(&dense);
        }
        self.stats.events += 1;
        SegmentEnd {
            t: t_ev,
            y: y_ev,
            cause: StopCause::Guard(event.cause),
            fired,
        }
    }

    /// With [`EventState::Interpolant`], the quadrature components (those past
    /// [`HybridOde::error_components`]) of the event state at `t_ev`, integrated afresh
    /// over `[t, t_ev]` by 6-point Gauss–Legendre on the dense output
    /// ([`HybridOde::quadrature_rates`]). Their interpolant spans the whole accepted
    /// step, and a kink of their integrand after the event (the next event, which ends
    /// a segment so that the kink is not integrated over) would spoil it; the error
    /// controlled components are smooth there and keep the interpolated values.
    pub(super) fn quadratures_to(
        &mut self,
        step: &AcceptedStep<'_, N>,
        dense: &DenseStep<N>,
        t_ev: f64,
        y_ev: &mut [f64; N],
    ) {
        let n_err = self.sys.error_components().clamp(1, N);
        if self.mode != EventState::Interpolant || n_err == N || t_ev >= step.t_new {
            return;
        }
        let (half, mid) = (0.5 * (t_ev - step.t), 0.5 * (t_ev + step.t));
        let mut sum = [0.0; N];
        let mut rates = [0.0; N];
        for (x, w) in GAUSS_LEGENDRE_6 {
            for sign in [-1.0, 1.0] {
                let tt = mid + sign * x * half;
                self.sys.quadrature_rates(tt, &dense.eval(tt), &mut rates);
                for i in n_err..N {
                    sum[i] += w * rates[i];
                }
            }
        }
        self.stats.quadrature_evals += 12;
        for i in n_err..N {
            y_ev[i] = step.y[i] + half * sum[i];
        }
    }

    /// The state and guards at `tt` inside the accepted step: a real DOP853 step from
    /// its start ([`EventState::Restep`]; `k[0]` still holds f(t, y)) or the dense
    /// output ([`EventState::Interpolant`]); the step's end at or after `t_new`.
    pub(super) fn state_at(
        &mut self,
        step: &AcceptedStep<'_, N>,
        dense: &DenseStep<N>,
        tt: f64,
        g: &mut [f64; MAX_GUARDS],
    ) -> [f64; N] {
        let (sys, ng) = (self.sys, self.ng);
        if tt >= step.t_new {
            *g = self.w.g_b;
            return *step.y_new;
        }
        let y = match self.mode {
            EventState::Interpolant => dense.eval(tt),
            EventState::Restep => {
                let (ye, err) = rk_step(
                    sys,
                    step.t,
                    step.y,
                    tt - step.t,
                    &mut self.w.k,
                    &self.tol,
                    self.stats,
                );
                self.stats.event_steps += 1;
                // A non-finite sub-step of a finite accepted step needs a pathological
                // f; fall back to the interpolant.
                if err.is_finite() { ye } else { dense.eval(tt) }
            }
        };
        sys.guards(tt, &y, &mut g[..ng]);
        self.stats.guard_evals += 1;
        y
    }

    /// The fired guards still on their near side at guard values `g`.
    pub(super) fn near_side(&self, fired: u64, g: &[f64; MAX_GUARDS]) -> u64 {
        bits(fired)
            .filter(|&i| self.w.sense[i] * g[i] > 0.0 || !g[i].is_finite())
            .fold(0u64, |m, i| m | (1 << i))
    }

    /// Slopes of the fired guards (normalised) just before t*, from the interpolant.
    pub(super) fn slopes_near(
        &mut self,
        step: &AcceptedStep<'_, N>,
        dense: &DenseStep<N>,
        event: &LocatedEvent,
    ) -> [f64; MAX_GUARDS] {
        let t_star = event.t_star;
        let tol_t = locate::time_tolerance(t_star);
        let mut slope = [0.0f64; MAX_GUARDS];
        let mut probe = Probe::new(self.sys, dense, self.ng);
        let delta = (1e-6 * (step.t_new - step.t))
            .max(64.0 * tol_t)
            .min(t_star - step.t);
        if delta > 0.0 {
            let g1 = *probe.all(t_star);
            let g0 = *probe.all(t_star - delta);
            for i in bits(event.fired) {
                slope[i] = self.w.sense[i] * (g1[i] - g0[i]) / delta;
            }
        }
        self.stats.guard_evals += probe.evals;
        slope
    }

    /// Phase E: the state at the event, moved forward (bounded secant iterations, never
    /// past the cap) until the fired guards are on their far side. Returns the time,
    /// the state and the fired mask (fired guards other than the cause that could not
    /// be brought to the far side are dropped; they will fire in the next segment).
    pub(super) fn event_state(
        &mut self,
        step: &AcceptedStep<'_, N>,
        dense: &DenseStep<N>,
        event: &LocatedEvent,
    ) -> (f64, [f64; N], u64) {
        let (t_star, fired) = (event.t_star, event.fired);
        let mut g = [0.0; MAX_GUARDS];
        let y_ev = self.state_at(step, dense, t_star, &mut g);
        let near = self.near_side(fired, &g);
        if near == 0 {
            return (t_star, y_ev, fired);
        }
        let slope = self.slopes_near(step, dense, event);
        self.push_to_far_side(step, dense, event, (y_ev, g, near), slope)
    }

    /// The secant iterations of [`Pass::event_state`], from the state `at_star` (state,
    /// guards, near-side mask) at t*.
    pub(super) fn push_to_far_side(
        &mut self,
        step: &AcceptedStep<'_, N>,
        dense: &DenseStep<N>,
        event: &LocatedEvent,
        at_star: ([f64; N], [f64; MAX_GUARDS], u64),
        mut slope: [f64; MAX_GUARDS],
    ) -> (f64, [f64; N], u64) {
        let (t_star, fired, cap) = (event.t_star, event.fired, event.cap);
        let cause_bit = 1u64 << event.cause;
        let tol_t = locate::time_tolerance(t_star);
        let (mut y_ev, mut g, mut near) = at_star;
        let mut t_lo = t_star;
        let mut phi_lo = [0.0f64; MAX_GUARDS];
        for i in bits(fired) {
            phi_lo[i] = self.w.sense[i] * g[i];
        }
        let mut t_ev = t_star;
        let mut best: Option<(f64, [f64; N], u64)> = None;
        let mut dt_prev = 0.0f64;
        for _ in 0..MAX_PUSH {
            let mut dt = 0.0f64;
            for i in bits(near) {
                dt = dt.max(if slope[i] < 0.0 && phi_lo[i].is_finite() {
                    1.25 * phi_lo[i] / -slope[i]
                } else {
                    2.0 * dt_prev
                });
            }
            dt = dt.max(tol_t).max(2.0 * dt_prev);
            let t_try = (t_lo + dt).min(cap);
            if t_try <= t_lo {
                break;
            }
            let y_try = self.state_at(step, dense, t_try, &mut g);
            let near_try = self.near_side(fired, &g);
            t_ev = t_try;
            y_ev = y_try;
            near = near_try;
            if near_try & cause_bit == 0 {
                best = Some((t_try, y_try, near_try));
                if near_try == 0 {
                    break;
                }
            }
            // Secant update of the slopes from the two values.
            for i in bits(fired) {
                let phi = self.w.sense[i] * g[i];
                let s = (phi - phi_lo[i]) / (t_try - t_lo);
                if s < 0.0 && s.is_finite() {
                    slope[i] = s;
                }
                phi_lo[i] = phi;
            }
            t_lo = t_try;
            dt_prev = dt;
            if t_try >= cap {
                break;
            }
        }
        match best {
            Some((tb, yb, nb)) => (tb, yb, fired & !nb),
            // The cause guard never reached the far side (a crossing shallower than the
            // interpolation error): return the last attempt.
            None => (t_ev, y_ev, (fired & !near) | cause_bit),
        }
    }
}
