//! DOP853: the tableau, the adaptive stepper, the 7th-order dense output, the grazing
//! search and the event loop, one module each.

mod dense;
mod events;
mod grazing;
mod step;
mod tableau;

pub use dense::DenseStep;

use super::locate::{self, Bracket};
use super::{
    Direction, GuardSpec, HybridOde, IntegrateError, MAX_GUARDS, SIMULTANEOUS_EVENT_WINDOW,
    SegmentEnd, StageSampled, Stats, StepRegion, StopCause, Tolerances,
};
use events::*;
use grazing::*;
use step::*;
use tableau::*;

/// How the state at a located event is produced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EventState {
    /// A real DOP853 step from the start of the accepted step to the event time (and a
    /// few more, bounded, to push the fired guards onto their far side): the event state
    /// carries the method's 8th-order accuracy, at 11 right-hand-side evaluations per
    /// step taken.
    #[default]
    Restep,
    /// The dense output (7th order) at the event time, pushed along the interpolant:
    /// no extra right-hand-side evaluations. The guards are located on the same
    /// interpolant, so they are as exact at the event as with [`EventState::Restep`];
    /// the state itself carries the interpolation error (of the order of the
    /// tolerances).
    Interpolant,
}

/// Hand-written DOP853 (Dormand–Prince 8(5,3)) integrator with dense output and
/// directed event location. See the [module documentation](super) for the algorithm.
///
/// Holds the tolerances, the step size proposed after the last accepted step (reused by
/// the next call as a warm start) and cumulative [`Stats`].
#[derive(Clone, Debug)]
pub struct Dop853<const N: usize> {
    tol: Tolerances,
    h_next: Option<f64>,
    /// Error norm of the last accepted step (for the PI step-size controller).
    err_old: f64,
    stats: Stats,
    event_state: EventState,
    /// Buffers of the event loop (one allocation per integrator, none per call).
    scratch: Box<Scratch<N>>,
}

impl<const N: usize> Dop853<N> {
    /// A new integrator; fails if the tolerances do not pass [`Tolerances::validate`].
    pub fn new(tol: Tolerances) -> Result<Self, IntegrateError> {
        tol.validate()?;
        Ok(Self {
            tol,
            h_next: None,
            err_old: 1e-4,
            stats: Stats::default(),
            event_state: EventState::Restep,
            scratch: Scratch::new(),
        })
    }

    /// The same integrator producing event states as `event_state` says.
    pub fn with_event_state(mut self, event_state: EventState) -> Self {
        self.event_state = event_state;
        self
    }

    /// How event states are produced.
    pub fn event_state_mode(&self) -> EventState {
        self.event_state
    }

    /// The tolerances in use.
    pub fn tolerances(&self) -> &Tolerances {
        &self.tol
    }

    /// Cumulative statistics since construction or the last [`Dop853::reset_stats`].
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Zero the statistics.
    pub fn reset_stats(&mut self) {
        self.stats = Stats::default();
    }

    /// Forget the warm-start step size, so the next call estimates a fresh initial step
    /// with Hairer's heuristic (useful after a discontinuity such as an impact).
    pub fn reset_step_size(&mut self) {
        self.h_next = None;
    }

    /// The step size the next call will try first (`None`: it will estimate one).
    pub fn next_step_size(&self) -> Option<f64> {
        self.h_next
    }

    /// Integrate from `(t0, y0)` until the first located guard crossing or `t_end`.
    pub fn advance<S: StageSampled<N>>(
        &mut self,
        sys: &S,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
    ) -> Result<SegmentEnd<N>, IntegrateError> {
        self.run(sys, t0, y0, t_end, None::<&mut fn(&DenseStep<N>)>)
    }

    /// Same as [`Dop853::advance`], calling `observer` after every accepted step with the
    /// step's dense interpolant, which covers `[t_a, min(t_b, t_event)]` (so a recorder
    /// can sample the trajectory at fixed times). Costs three extra rhs evaluations per
    /// step.
    pub fn advance_observed<S: StageSampled<N>, O: FnMut(&DenseStep<N>)>(
        &mut self,
        sys: &S,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
        mut observer: O,
    ) -> Result<SegmentEnd<N>, IntegrateError> {
        self.run(sys, t0, y0, t_end, Some(&mut observer))
    }

    /// Integrate with `steps` equal DOP853 steps and no error control, guards or dense
    /// output (for checking the order of the method). Does not touch the warm start.
    pub fn advance_fixed<S: HybridOde<N>>(
        &mut self,
        sys: &S,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
        steps: usize,
    ) -> Result<[f64; N], IntegrateError> {
        if !(t0.is_finite() && t_end.is_finite() && t_end >= t0) || steps == 0 {
            return Err(IntegrateError::InvalidTimeSpan { t0, t_end });
        }
        let h = (t_end - t0) / steps as f64;
        let mut k = [[0.0; N]; 16];
        let mut y = *y0;
        for n in 0..steps {
            let t = t0 + n as f64 * h;
            sys.rhs(t, &y, &mut k[0]);
            self.stats.rhs_evals += 1;
            let (y_new, err) = rk_step(sys, t, &y, h, &mut k, &self.tol, &mut self.stats);
            if !err.is_finite() || !all_finite(&k[0]) {
                return Err(IntegrateError::NonFinite { t });
            }
            y = y_new;
            self.stats.accepted_steps += 1;
        }
        Ok(y)
    }

    fn run<S: StageSampled<N>, O: FnMut(&DenseStep<N>)>(
        &mut self,
        sys: &S,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
        mut observer: Option<&mut O>,
    ) -> Result<SegmentEnd<N>, IntegrateError> {
        let ng = check_call(sys, t0, y0, t_end)?;
        if t_end == t0 {
            return Ok(reached_end(t0, *y0));
        }
        let tol = self.tol;
        let mut pass = Pass::new(
            sys,
            ng,
            tol,
            self.event_state,
            &mut self.stats,
            &mut self.scratch,
        );
        pass.start(t0, y0)?;
        let mut h = match self.h_next {
            Some(h) => h,
            None => {
                let f0 = pass.w.k[0];
                hinit(sys, &tol, pass.stats, t0, y0, &f0)
            }
        };
        let mut control = StepControl {
            err_old: self.err_old,
            reject: false,
            nonfinite: 0,
        };
        let (mut t, mut y) = (t0, *y0);
        for _ in 0..tol.max_steps {
            let mut h_proposed = h.min(tol.h_max);
            if pass.graze_mask != 0 && tol.graze_resolution.is_finite() {
                // The finest grazing grid has FINE_MAX interior samples.
                h_proposed = h_proposed.min((FINE_MAX + 1) as f64 * tol.graze_resolution);
            }
            let last = t + 1.01 * h_proposed >= t_end;
            h = clip_step(&tol, t, h_proposed, last.then_some(t_end))?;
            let (y_new, err) = match pass.attempt(&mut control, t, &y, h)? {
                Attempt::Accepted { y_new, err } => (y_new, err),
                Attempt::Rejected { h_retry } => {
                    h = h_retry;
                    continue;
                }
            };

            // ---- accepted step [t, t_new] ----
            pass.stats.accepted_steps += 1;
            let t_new = if last { t_end } else { t + h };
            let h_new = control.next_step_size(err, h, last.then_some(h_proposed), tol.h_max);
            self.h_next = Some(h_new);
            self.err_old = control.err_old;
            pass.guards_at_end(t_new, &y_new)?;
            let step = AcceptedStep {
                t,
                y: &y,
                t_new,
                y_new: &y_new,
                h,
            };
            let (cand, dense) = pass.crossings(&step, observer.is_some())?;
            if cand == 0 {
                // No crossing: hand the step to the observer and move on.
                if let (Some(obs), Some(d)) = (observer.as_mut(), dense.as_ref()) {
                    obs(d);
                }
                t = t_new;
                y = y_new;
                pass.advance_start();
                h = h_new;
                if last {
                    return Ok(reached_end(t_end, y));
                }
                continue;
            }
            // A crossing was found, so the dense output was built.
            let Some(dense) = dense else {
                return Err(IntegrateError::NonFinite { t });
            };
            return Ok(pass.finish_on_event(&step, dense, cand, observer));
        }
        Err(IntegrateError::TooManySteps {
            t,
            steps: tol.max_steps,
        })
    }
}

/// A segment that reached `t_end` without a crossing.
fn reached_end<const N: usize>(t_end: f64, y: [f64; N]) -> SegmentEnd<N> {
    SegmentEnd {
        t: t_end,
        y,
        cause: StopCause::EndTime,
        fired: 0,
    }
}

/// Checks the arguments of a call; returns the number of guards.
fn check_call<S: HybridOde<N>, const N: usize>(
    sys: &S,
    t0: f64,
    y0: &[f64; N],
    t_end: f64,
) -> Result<usize, IntegrateError> {
    if !(t0.is_finite() && t_end.is_finite() && t_end >= t0) {
        return Err(IntegrateError::InvalidTimeSpan { t0, t_end });
    }
    if !all_finite(y0) {
        return Err(IntegrateError::NonFinite { t: t0 });
    }
    let ng = sys.num_guards();
    if ng > MAX_GUARDS {
        return Err(IntegrateError::TooManyGuards { count: ng });
    }
    Ok(ng)
}
