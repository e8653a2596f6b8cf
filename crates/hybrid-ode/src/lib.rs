//! # hybrid-ode
//!
//! ```
//! use hybrid_ode::{Direction, Dop853, GuardSpec, HybridOde, StageSampled, StopCause, Tolerances};
//!
//! /// A ball falling under gravity; the guard is its height.
//! struct Ball;
//! impl HybridOde<2> for Ball {
//!     fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) { dy[0] = y[1]; dy[1] = -9.81; }
//!     fn num_guards(&self) -> usize { 1 }
//!     fn guard_spec(&self, _i: usize) -> GuardSpec { GuardSpec::new(Direction::Falling) }
//!     fn guards(&self, _t: f64, y: &[f64; 2], out: &mut [f64]) { out[0] = y[0]; }
//! }
//! impl StageSampled<2> for Ball {}
//!
//! let mut ig = Dop853::<2>::new(Tolerances::default()).unwrap();
//! let end = ig.advance(&Ball, 0.0, &[1.0, 0.0], 10.0).unwrap();
//! assert_eq!(end.cause, StopCause::Guard(0));
//! assert!((end.t - (2.0f64 / 9.81).sqrt()).abs() < 1e-12);
//! ```
//!
//! Generic event-locating ODE integration (DOP853 with dense output) for hybrid
//! systems: flows interrupted by guard crossings that a caller's mode machine handles.
//!
//! This crate knows nothing about bipeds (the `biped-dynamics` crate builds its walker
//! on it and re-exports it as `biped_dynamics::integrate`). It integrates an ODE `y' = f(t, y)` of fixed
//! dimension `N` ([`HybridOde`]) from `(t0, y0)` until the first located crossing of one
//! of the system's guard (event) functions, or until `t_end`, and says why it stopped
//! ([`SegmentEnd`], [`StopCause`]). The simulator owns the mode machine: it applies the
//! impact or reset map for the guard that fired and calls [`Dop853::advance`] again.
//!
//! # Algorithm
//!
//! * **Stepper**: DOP853 of Hairer, Nørsett & Wanner, *Solving Ordinary Differential
//!   Equations I* (2nd ed., Springer 1993), §II.5 and §II.10: the explicit 12-stage
//!   Runge–Kutta method of order 8 by Dormand & Prince, with FSAL, the combined 5th/3rd
//!   order error estimator `err = |h|·err5² / sqrt(N·(err5² + 0.01·err3²))`, and
//!   Hairer's step-size controller (safety 0.9, `0.333 ≤ h_new/h ≤ 6`, `β = 0`, no
//!   growth right after a rejection), as in Hairer's `dop853.f`. The coefficients were
//!   copied from SciPy's `scipy/integrate/_ivp/dop853_coefficients.py` (itself from
//!   `dop853.f`) and are checked by unit tests against the Runge–Kutta order
//!   conditions. The first step comes from Hairer's `HINIT` heuristic unless a previous
//!   call left a step size (warm start, see [`Dop853::reset_step_size`]).
//! * **Dense output**: the 7th-order continuous extension of `dop853.f` (`CONTD8`,
//!   SciPy's `Dop853DenseOutput`), which costs three extra right-hand-side evaluations.
//!   It is computed only when needed: when a guard may have crossed, when a grazing
//!   guard shows an interior extremum, or when an observer is attached
//!   ([`Dop853::advance_observed`]).
//! * **Event detection**: after every accepted step `[ta, tb]` each guard is evaluated
//!   once at `tb` and compared with its value at `ta` according to its [`Direction`]
//!   (see [`GuardSpec`] for the exact sign rules: a guard that is exactly zero, or
//!   already on the far side, at the segment start does not fire until it has come back
//!   to the near side). Guards flagged `grazing` are also sampled inside the step (first
//!   on the free cubic Hermite interpolant as a cheap filter, then on the 7th-order
//!   dense output); an interior extremum of the right kind is refined with Brent's
//!   minimiser, so a dip across zero that starts and ends within one step is caught.
//!   A guard whose end values and rate bound ([`HybridOde::guard_rate_bounds`], over the
//!   Hermite interpolant's box) prove it stays on one side through the step is not
//!   sampled at all, a stage-sampled guard ([`StageSampled`]) included.
//! * **Location**: Brent's root finder on the dense output, to a time tolerance of
//!   `4·ε·max(1, |t|)`. The earliest crossing wins (ties to the lowest index); guards
//!   crossing within [`SIMULTANEOUS_EVENT_WINDOW`] of it are reported in
//!   [`SegmentEnd::fired`]. The returned state is then produced as
//!   [`Dop853::with_event_state`] says: by default ([`EventState::Restep`]) an actual
//!   DOP853 step of length `t* − ta` from the start of the accepted step (the method's
//!   8th order rather than the interpolant's 7th), or the dense output itself
//!   ([`EventState::Interpolant`]: no extra evaluations; the guards were located on
//!   that interpolant, so they are as exact at the returned state). Then `t*` is nudged
//!   forward, using a bounded number of secant steps, until the fired guards are on
//!   their far side at the returned state, so that restarting from it does not fire
//!   them again.
//!
//! # Why hand-written
//!
//! No Rust crate (as of 2026) locates several directed events with dense output
//! reliably: `differential-equations`
//! locates one scalar event per solve without an index, diffsol has indexed roots but no
//! direction filter, and `ode_solvers`, `russell_ode` and `peroxide` have no root
//! finding. The simulator's correctness depends on exactly the sign rules documented
//! here, so they are owned and tested here.
//!
//! # Performance
//!
//! Everything lives in fixed-size arrays on the stack: [`Dop853::advance`] does not
//! allocate. An accepted step costs 12 right-hand-side evaluations and one guard
//! evaluation (plus ten guard evaluations on the Hermite interpolant if any guard is
//! grazing); event location adds 3 evaluations for the dense output, tens of guard
//! evaluations on the interpolant and, with [`EventState::Restep`], one or two real
//! steps (11 evaluations each).
//!
//! # Limitations
//!
//! * Integration runs forward only (`t_end ≥ t0`).
//! * A guard that is exactly zero at `t0`, leaves to the near side and crosses back
//!   within the *first* step is not seen by the endpoint rule (its start value is not
//!   strictly on the near side); a `grazing` guard sees it in its samples.
//! * For a non-grazing guard, several crossings inside one accepted step that leave the
//!   endpoint signs unchanged are not seen; with an odd number of them, Brent finds one
//!   of them, not necessarily the first. Grazing guards resolve this down to the
//!   sampling grid (interior extrema must lie at least about `h/64` from the step ends).
//! * If a crossing is shallower than the interpolation error, the real step may fail to
//!   reach the far side; the event is then returned with the guard within that error of
//!   zero on the near side (documented at [`SegmentEnd`]).

mod dop853;
mod locate;

pub use dop853::{DenseStep, Dop853, EventState};

/// Largest number of guard functions a system may declare (the width of
/// [`SegmentEnd::fired`]).
pub const MAX_GUARDS: usize = 64;

/// Two guard crossings closer than this (seconds, absolute) count as simultaneous: both
/// appear in [`SegmentEnd::fired`].
pub const SIMULTANEOUS_EVENT_WINDOW: f64 = 1e-12;

/// An ODE `y' = f(t, y)` of fixed dimension `N`, with guard (event) functions.
///
/// Guards are scalar functions `g_i(t, y)`; a crossing of zero in the direction given by
/// [`HybridOde::guard_spec`] stops the integration (see [`GuardSpec`]).
pub trait HybridOde<const N: usize> {
    /// Evaluate the right-hand side `f(t, y)` into `dy`.
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]);
    /// Number of guard functions (≤ [`MAX_GUARDS`] = 64).
    fn num_guards(&self) -> usize;
    /// Specification of guard `i` (direction, grazing detection).
    fn guard_spec(&self, i: usize) -> GuardSpec;
    /// Evaluate all guards at `(t, y)` into `out[..num_guards()]`.
    fn guards(&self, t: f64, y: &[f64; N], out: &mut [f64]);

    /// Evaluate guard `i` alone (root location calls this at every iteration). Default:
    /// all guards, keeping component `i`; override it when single guards are cheaper.
    fn guard(&self, i: usize, t: f64, y: &[f64; N]) -> f64 {
        let mut buf = [0.0; MAX_GUARDS];
        let n = self.num_guards().min(MAX_GUARDS);
        self.guards(t, y, &mut buf[..n]);
        buf[i]
    }

    /// Evaluate at least the guards flagged `grazing` into `out` (the others may be
    /// left untouched). The grazing pre-screen calls this at ten interior points of
    /// every accepted step, so a system whose full guard vector is costly should
    /// override it with a cheap version. Default: [`HybridOde::guards`].
    fn grazing_guards(&self, t: f64, y: &[f64; N], out: &mut [f64]) {
        self.guards(t, y, out);
    }

    /// Evaluate at least the guards in `mask` (grazing guards the pre-screen still
    /// samples inside the step: those not proven one-sided by
    /// [`HybridOde::guard_rate_bounds`]) into `out` (the others may be left untouched).
    /// The screen calls this at every interior sample, so a system whose guards share
    /// costly pieces should compute only those the mask needs. Default:
    /// [`HybridOde::grazing_guards`].
    fn screened_guards(&self, t: f64, y: &[f64; N], mask: u64, out: &mut [f64]) {
        let _ = mask;
        self.grazing_guards(t, y, out);
    }

    /// Bounds on the rate of change of the guards along a step's path, for the grazing
    /// screen's proofs: `out[i]` (for every guard `i < num_guards()`) must bound
    /// `|d/dt g_i(t, y(t))|` for every differentiable path `y` on `[region.t_a,
    /// region.t_b]` that stays in the box `region.y_lo ≤ y ≤ region.y_hi` with `|y_k'| ≤
    /// region.rate[k]` and moves the components of [`StepRegion::tied`] as one, or be
    /// `f64::INFINITY` (no bound). A grazing guard whose values at
    /// the step's ends and bound prove it stays strictly on one side (`L·h < |g_a| +
    /// |g_b|`, both on the near side, or the far-side mirror) is not sampled inside the
    /// step (a stage-sampled one is neither screened on its stage samples nor sampled in
    /// its stage gaps); a step whose screened guards are all proven costs no screen
    /// evaluation at all. The box and the rates are those of the step's free cubic Hermite
    /// interpolant, on which the screen samples. Default: no bound (every step sampled).
    fn guard_rate_bounds(&self, region: &StepRegion<N>, out: &mut [f64]) {
        let _ = region;
        out.fill(f64::INFINITY);
    }

    /// Number of leading state components that enter the local error norm (default
    /// all `N`). Trailing components that are pure quadratures of the others (work
    /// integrals, say) can be left out: their accuracy follows the step, and their
    /// integrands may have kinks (|u·rate|) that would otherwise force step rejections.
    fn error_components(&self) -> usize {
        N
    }

    /// The rates of the quadrature components (those past
    /// [`HybridOde::error_components`]) at `(t, y)` into `out` (other entries may be
    /// left untouched). With [`EventState::Interpolant`] an event state's quadratures
    /// are integrated from the step's start by Gauss–Legendre on the dense output
    /// with these rates (12 calls per event), because their interpolant may span a
    /// kink of their integrand after the event. Override it when the quadrature rates
    /// are cheaper than the whole right-hand side. Default: [`HybridOde::rhs`].
    fn quadrature_rates(&self, t: f64, y: &[f64; N], out: &mut [f64; N]) {
        self.rhs(t, y, out);
    }
}

/// DOP853's stage sampling, an extension of [`HybridOde`]: a system whose costly guards
/// (a force that needs the same dynamics solve as the right-hand side) are cheaper as a
/// by-product of the stage evaluations declares them here. [`Dop853::advance`] bounds on
/// this trait; a system without such guards implements it empty
/// (`impl StageSampled<N> for MySystem {}`), keeping the defaults.
pub trait StageSampled<const N: usize>: HybridOde<N> {
    /// Guards (bit `i` for guard `i`) that the system evaluates itself at the ten
    /// interior stage states of a step (nodes 0.05 … 0.86), as a by-product of the
    /// right-hand side, through [`StageSampled::rhs_sampled`]. A grazing guard in this mask
    /// is screened for dips on those samples and its exact values at the step's ends
    /// (twelve in all, the widest gap 0.27 of the step) instead of on the Hermite
    /// interpolant, so [`HybridOde::grazing_guards`]
    /// need not evaluate it. Worth it for guards that cost what the right-hand side
    /// costs (a force that needs the same dynamics solve). Default: none.
    fn stage_sampled_guards(&self) -> u64 {
        0
    }

    /// The right-hand side at a stage state, and the guards of
    /// [`StageSampled::stage_sampled_guards`] at that state into `samples` (entries of
    /// other guards may be left untouched). `dy` must equal what [`HybridOde::rhs`]
    /// gives. Default: [`HybridOde::rhs`], then [`HybridOde::guards`] into `samples`.
    fn rhs_sampled(&self, t: f64, y: &[f64; N], dy: &mut [f64; N], samples: &mut [f64]) {
        self.rhs(t, y, dy);
        let n = self.num_guards().min(samples.len());
        self.guards(t, y, &mut samples[..n]);
    }

    /// Evaluate at least the guards of [`StageSampled::stage_sampled_guards`] at `(t, y)`
    /// into `out` (the others may be left untouched). The samples that fill stage gaps
    /// wider than [`Tolerances::graze_resolution`] call this when no other guard is
    /// screened in the step. Default: [`HybridOde::guards`].
    fn sampled_guards(&self, t: f64, y: &[f64; N], out: &mut [f64]) {
        self.guards(t, y, out);
    }

    /// The right-hand side and every guard at `(t, y)`: `dy` must equal what
    /// [`HybridOde::rhs`] gives and `out[..num_guards()]` what [`HybridOde::guards`]
    /// gives. An accepted step calls this at its end (the FSAL evaluation), whose guards
    /// the event loop needs too, so a system whose guards and right-hand side share a
    /// costly piece (a dynamics solve) computes it once. Default: [`HybridOde::rhs`],
    /// then [`HybridOde::guards`].
    fn rhs_and_guards(&self, t: f64, y: &[f64; N], dy: &mut [f64; N], out: &mut [f64]) {
        self.rhs(t, y, dy);
        self.guards(t, y, out);
    }
}

/// Where a step's path runs, for [`HybridOde::guard_rate_bounds`]: the path stays in the
/// box `y_lo ≤ y ≤ y_hi` over `[t_a, t_b]` with `|y_k'| ≤ rate[k]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRegion<const N: usize> {
    /// Start of the step \[s\].
    pub t_a: f64,
    /// End of the step \[s\].
    pub t_b: f64,
    /// Lower corner of the box.
    pub y_lo: [f64; N],
    /// Upper corner of the box.
    pub y_hi: [f64; N],
    /// Bounds on the components' rates of change along the path.
    pub rate: [f64; N],
    /// Components that move as one: `tied[k]` is the first of a run of neighbouring
    /// components whose paths are component `k`'s own (`k` itself if component `k − 1`'s
    /// differs), so the paths to cover have `y_k(t) = y_{tied[k]}(t)` throughout. On the
    /// step's Hermite interpolant these are neighbours with bitwise equal start values
    /// and interpolation coefficients (a locked knee's thigh and shank, which the
    /// walker's reduced solve keeps equal).
    pub tied: [usize; N],
}

impl<const N: usize> StepRegion<N> {
    /// Whether component `k` moves as component `j` (see [`StepRegion::tied`]).
    pub fn moves_as(&self, k: usize, j: usize) -> bool {
        self.tied[k] == self.tied[j]
    }
}

/// Which zero crossings of a guard fire.
///
/// "Near side" is where the guard starts from: positive for [`Direction::Falling`],
/// negative for [`Direction::Rising`]; "far side" is the closed other side
/// (`≤ 0` for falling, `≥ 0` for rising).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Fires on an accepted step `[ta, tb]` when `g(ta) < 0` and `g(tb) ≥ 0`.
    Rising,
    /// Fires on an accepted step `[ta, tb]` when `g(ta) > 0` and `g(tb) ≤ 0`.
    Falling,
    /// Fires on either of the two patterns above.
    Either,
}

impl Direction {
    pub(crate) fn allows_falling(self) -> bool {
        matches!(self, Direction::Falling | Direction::Either)
    }

    pub(crate) fn allows_rising(self) -> bool {
        matches!(self, Direction::Rising | Direction::Either)
    }
}

/// Specification of one guard function.
///
/// Sign rules (the simulator relies on them): at the start of every call to
/// [`Dop853::advance`] all guards are evaluated at `(t0, y0)`. A guard fires on an
/// accepted step `[ta, tb]` if its value moves from the strict near side at `ta` to the
/// closed far side at `tb` (see [`Direction`]). Consequently a guard that is exactly
/// zero, or already on the far side, at the segment start does not fire until it has
/// come back to the near side and crosses again, and nothing ever fires at `t0` itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GuardSpec {
    /// Which crossings fire.
    pub direction: Direction,
    /// Also look for crossings that start and end inside one step (a dip across zero
    /// that the endpoint signs cannot show), by sampling the guard inside every step.
    /// Costs ten extra guard evaluations per step; without it such dips are missed.
    pub grazing: bool,
}

impl GuardSpec {
    /// A guard with the given direction, without grazing detection.
    pub const fn new(direction: Direction) -> Self {
        Self {
            direction,
            grazing: false,
        }
    }

    /// A guard with the given direction and grazing detection.
    pub const fn grazing(direction: Direction) -> Self {
        Self {
            direction,
            grazing: true,
        }
    }
}

/// Tolerances and limits of the integrator.
///
/// The local error of each step is kept below `atol + rtol·max(|y_i(ta)|, |y_i(tb)|)` in
/// the DOP853 norm.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tolerances {
    /// Relative tolerance, `10·ε < rtol < 1` (default `1e-10`).
    pub rtol: f64,
    /// Absolute tolerance, `> 0` and finite (default `1e-12`).
    pub atol: f64,
    /// Largest step size in seconds, `> 0`; `f64::INFINITY` allowed (default `0.05`).
    pub h_max: f64,
    /// Smallest step size before [`IntegrateError::StepSizeCollapse`], `≥ 0`, finite and
    /// `< h_max` (default `1e-14`). The last step clipped to `t_end` may be shorter.
    pub h_min: f64,
    /// Most step attempts (accepted and rejected) in one call, `≥ 1` (default `100_000`).
    pub max_steps: usize,
    /// Grazing resolution in seconds, `> 0`; `f64::INFINITY` allowed (default `1e-3`):
    /// grazing guards are sampled inside every step at most this far apart (on the
    /// Hermite interpolant; the stage-sampled ones at their stages and, in stage gaps
    /// wider than this, with [`HybridOde::guards`]), so every excursion beyond a level
    /// that lasts at least this long is found, however the steps fall. Infinite: the
    /// ten fixed samples per step only. The step size is capped at 127 times it.
    #[serde(default = "default_graze_resolution")]
    pub graze_resolution: f64,
}

fn default_graze_resolution() -> f64 {
    1e-3
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-12,
            h_max: 0.05,
            h_min: 1e-14,
            max_steps: 100_000,
            graze_resolution: default_graze_resolution(),
        }
    }
}

impl Tolerances {
    /// Check every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), IntegrateError> {
        let bad = |field: &'static str, value: f64| {
            Err(IntegrateError::InvalidTolerance { field, value })
        };
        if !(self.rtol.is_finite() && self.rtol > 10.0 * f64::EPSILON && self.rtol < 1.0) {
            return bad("rtol", self.rtol);
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return bad("atol", self.atol);
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return bad("h_max", self.h_max);
        }
        if !(self.h_min.is_finite() && self.h_min >= 0.0 && self.h_min < self.h_max) {
            return bad("h_min", self.h_min);
        }
        if self.graze_resolution.is_nan() || self.graze_resolution <= 0.0 {
            return bad("graze_resolution", self.graze_resolution);
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0);
        }
        Ok(())
    }
}

/// Counters accumulated over all calls since construction (or [`Dop853::reset_stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right-hand-side evaluations (steps, initial-step heuristic, dense output).
    pub rhs_evals: u64,
    /// Guard-vector evaluations (one call of [`HybridOde::guards`] each).
    pub guard_evals: u64,
    /// Accepted steps (not counting the re-steps that produce an event state).
    pub accepted_steps: u64,
    /// Rejected step attempts (error too large or non-finite values).
    pub rejected_steps: u64,
    /// Dense-output interpolants built (three extra rhs evaluations each).
    pub dense_outputs: u64,
    /// Segments that ended on a guard crossing.
    pub events: u64,
    /// Quadrature-rate evaluations ([`HybridOde::quadrature_rates`]) integrating an
    /// event state's quadrature components.
    pub quadrature_evals: u64,
    /// Real DOP853 steps taken to produce event states (one per event, plus one per
    /// iteration needed to move the state onto the far side).
    pub event_steps: u64,
    /// Calls of [`HybridOde::guard_rate_bounds`] (one per accepted step with kinematic
    /// grazing guards to screen).
    pub rate_bounds: u64,
}

/// Why a segment ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopCause {
    /// The earliest located guard crossing, by guard index (ties go to the lowest index).
    Guard(usize),
    /// `t_end` was reached without a guard crossing.
    EndTime,
}

/// End of an integration segment.
///
/// For [`StopCause::Guard`], every guard in `fired` is on its far side at `(t, y)`
/// (so that restarting from there does not fire it again), except in the degenerate case
/// of a crossing shallower than the interpolation error that the real step could not
/// reproduce; then the cause guard is within that error of zero on its near side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentEnd<const N: usize> {
    /// Time at which the segment ended (exactly `t_end` for [`StopCause::EndTime`]).
    pub t: f64,
    /// State at `t`: from an actual DOP853 step with [`EventState::Restep`] (the
    /// default), from the dense output with [`EventState::Interpolant`].
    pub y: [f64; N],
    /// Why the segment ended.
    pub cause: StopCause,
    /// Bit `i` is set if guard `i` crossed at `t` (within [`SIMULTANEOUS_EVENT_WINDOW`]):
    /// simultaneous events. Zero for [`StopCause::EndTime`].
    pub fired: u64,
}

impl<const N: usize> SegmentEnd<N> {
    /// Whether guard `i` is among the fired guards.
    pub fn has_fired(&self, i: usize) -> bool {
        i < MAX_GUARDS && self.fired & (1u64 << i) != 0
    }
}

/// Errors of the integrator. None of them panics or hangs: every loop is bounded.
#[non_exhaustive]
#[derive(thiserror::Error, Debug, Clone, PartialEq)]
pub enum IntegrateError {
    /// The right-hand side (or the initial state) stayed non-finite although the step
    /// was shrunk.
    #[error("non-finite state or right-hand side at t = {t}")]
    NonFinite {
        /// Time of the last accepted state.
        t: f64,
    },
    /// A guard function returned a non-finite value.
    #[error("guard {index} returned a non-finite value at t = {t}")]
    NonFiniteGuard {
        /// Time of the evaluation.
        t: f64,
        /// Index of the guard.
        index: usize,
    },
    /// The step size fell below `h_min` (or below the time resolution at `t`).
    #[error("step size collapsed to h = {h} at t = {t}")]
    StepSizeCollapse {
        /// Time of the last accepted state.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
    /// `max_steps` step attempts in one call did not reach `t_end` or an event.
    #[error("more than {steps} step attempts; stopped at t = {t}")]
    TooManySteps {
        /// Time of the last accepted state.
        t: f64,
        /// Number of attempts made.
        steps: usize,
    },
    /// A tolerance field is out of range (see [`Tolerances`]).
    #[error("invalid tolerance: {field} = {value}")]
    InvalidTolerance {
        /// Name of the offending field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// `t0` or `t_end` is not finite, or `t_end < t0` (integration runs forward only).
    #[error("invalid time span: t0 = {t0}, t_end = {t_end}")]
    InvalidTimeSpan {
        /// Start time given.
        t0: f64,
        /// End time given.
        t_end: f64,
    },
    /// The system declares more than [`MAX_GUARDS`] guards.
    #[error("{count} guards declared, at most {MAX_GUARDS} supported")]
    TooManyGuards {
        /// Number of guards declared.
        count: usize,
    },
}
