//! # gait-analysis
//!
//! Quantitative gait analysis of the quasi-passive walker of the model
//! specification (docs/model.md), on top of [`biped_dynamics`] and [`qpdw_control`]:
//!
//! - attractors: what a walk settles on ([`classify`], [`Attractor`]: periodic of period
//!   p ≤ 16, aperiodic: chaotic or quasi-periodic, or unsettled), the rule every
//!   judgement of a gait uses, and the exact period-p orbit of a periodic walk
//!   ([`periodic_orbit`]);
//! - the Poincaré section right after heel strike in minimal coordinates
//!   x = (θ, φ̇_st, φ̇_sw) ([`SectionState`]), with the completeness argument for both
//!   variants;
//! - the step-to-step map P for the passive walker or the closed loop with a fixed τ
//!   ([`StrideMap`]);
//! - fixed points: period-k fixed points by damped Newton ([`find_fixed_point`]),
//!   Jacobians by central differences (with a Richardson check), Floquet multipliers and
//!   a stability verdict ([`Stability`]);
//! - continuation: natural-parameter continuation (slope first, [`continuation()`]),
//!   period-doubling detection and branch switching, and the brute-force bifurcation
//!   diagram ([`brute_force`]);
//! - basins of attraction over model-§5 initial conditions (θ, ω), in parallel
//!   ([`basin()`]), or from a stratified sample with its standard error
//!   ([`sampled_fraction`]);
//! - the model walker's gaits: its passive limit cycle ([`passive_limit_cycle`]), the
//!   closed-loop fixed point of a control vector ([`closed_loop_fixed_point`]), the gait a
//!   walk settles on ([`attractor_gait`]) and the one gait finder ([`find_gait`]: period
//!   1, or period 2 past a flip);
//! - [`references`]: published walkers (Garcia 1998, Goswami 1998, Hsu Chen 2007,
//!   McGeer 1990) with citations, justified tolerances and the comparisons.
//!
//! ```
//! use biped_dynamics::{ModelParams, Variant};
//! use gait_analysis::{Stability, passive_limit_cycle};
//! let model = ModelParams::default().check(Variant::KneeLocked).unwrap();
//! let gait = passive_limit_cycle(&model).unwrap();
//! assert_eq!(gait.stability, Stability::Stable);
//! assert!((gait.theta[0] - 0.6405).abs() < 1e-3);
//! ```
//!
//! Every item has one path: at the root, except the published walkers under
//! [`references`].
//!
//! ## Attractors
//! What a walk settles on: a **periodic** orbit of period p ≤ [`MAX_PERIOD`], an
//! **aperiodic** attractor (chaotic or quasi-periodic), or nothing yet: **unsettled**
//! within the steps simulated. The one classifier behind every judgement of a gait
//! (the learner's evaluations, the returned-controller tables, Table 3, `qpdw
//! disturbance`, `qpdw basin`, `qpdw limit-cycle`): a recovery count or a spectral
//! radius only means something against a periodic attractor.
//!
//! ### The rule
//!
//! The input is the sequence x_0, …, x_{N−1} of a walk's post-heel-strike points (any
//! fixed set of coordinates: the section state (θ, φ̇_st, φ̇_sw), or (θ_n, ω_n) of an
//! episode). For a candidate period p the *repeat residual* over a window of m pairs is
//!
//! r_p = max over the last m(p) = max(2p, [`MIN_PAIRS`]) strikes n of ‖x_n − x_{n−p}‖∞.
//!
//! - **periodic, period p**: the smallest p ≤ [`AttractorSettings::max_period`] with
//!   r_p ≤ [`AttractorSettings::tolerance`] (1e-6, rad and rad/s alike). The last m(p) + p
//!   strikes repeat with period p and with no smaller period, so the p orbit points are
//!   distinct: a period-1 walk is never reported as period 2. A period is only tested
//!   when the walk has m(p) + p strikes; p = 16 needs 48.
//! - **unsettled**: not periodic, and either too short to test every period up to the
//!   maximum, or still contracting onto a period-p orbit: for some p, r_p is at most
//!   [`AttractorSettings::settle_tolerance`] and at most [`AttractorSettings::contraction`]
//!   times the residual of the m(p) pairs before (a slow transient, a gait of spectral
//!   radius near 1).
//! - **aperiodic**: otherwise. From the points alone a chaotic and a quasi-periodic
//!   attractor cannot be told apart; with the step map, [`classify_orbit`] estimates the
//!   largest Lyapunov exponent λ of the map on the attractor ([`lyapunov_exponent`]:
//!   the growth of the separation of a nearby walk, renormalised every step) and calls it
//!   **chaotic** when λ > [`AttractorSettings::chaos_threshold`] (per step) and
//!   **quasi-periodic** when |λ| is below it (nearby walks neither separate nor approach
//!   exponentially: an invariant circle); λ below −threshold with no period found makes
//!   the walk unsettled.
//!
//! Why these numbers: a stable gait of spectral radius ρ reaches the 1e-6 repeat
//! tolerance from a 0.1-rad transient in ln(1e-5)/ln ρ steps, 17 at ρ = 0.5 and 33 at
//! ρ = 0.7, within the 50-step walks the judgements use; the simulator's own noise
//! (tolerances 1e-10 and below, model §5) is four orders below it. Eight pairs at least
//! make a period-1 match of one near-return by chance negligible, and two full periods
//! make a period-p match cover every orbit point twice.
//!
//! ## Basins of attraction
//! Basin of attraction of a gait over a grid of model-§5 initial conditions (θ, ω).
//!
//! Every cell starts a run from `WalkProgress::from_initial(model, θ, ω)` and walks up to
//! [`BasinSettings::max_steps`] steps. It has **reached** the gait at the first heel strike
//! n (n = 0 is the initial condition itself, which is also a section state: both feet on
//! the ground, knees straight) whose section state x_n = (θ_n, φ̇_st, φ̇_sw) is within
//! [`BasinSettings::tolerance`] of a point of the target orbit in every coordinate
//! (max-norm, rad and rad/s; [`crate::fixed_point::FixedPoint::distance`]). The run stops
//! there. Each cell gets one [`BasinOutcome`]:
//!
//! | category | outcome |
//! |---|---|
//! | 0 | [`BasinOutcome::Converged`]: reached the gait within `max_steps` |
//! | 1 | [`BasinOutcome::Walked`]: walked `max_steps` steps without reaching it |
//! | 2 | [`BasinOutcome::Fell`]: the model's `Fall` |
//! | 3 | [`BasinOutcome::OtherFailure`]: `StanceLiftOff`, `NoLiftOff` or `Stalled` |
//! | 4 | [`BasinOutcome::Error`]: a numerical breakdown ([`biped_dynamics::SimError`]) |
//!
//! A study that needs only the fraction of cells that reach the gait can estimate it
//! from a stratified sample of the cells, with its standard error
//! ([`sampled_fraction`]).
//!
//! The grid runs in parallel with rayon; cells are collected in grid order (row-major,
//! ω rows, θ columns, as [`Basin::cells`] documents), so the result is identical for any
//! thread count.
//!
//! ## The model walker's gaits
//! The model walker's gaits: the passive knee-locked limit cycle of stage 1 and the
//! closed-loop knee-free fixed point of a deterministic control vector τ (the quantitative
//! version of the paper's return-map argument, Fig. 15 and Table 3). [`find_gait`] is the
//! one gait finder (period 1, or the period-2 gait past a flip) behind every basin,
//! limit-cycle and stability figure.
//!
//! Both start Newton from a *settled* state: the walker is run from model-§5 starts
//! (θ, ω) for [`GuessSettings::warmup`] steps, and the last post-impact state is the
//! guess. The first start that walks the warm-up and converges wins; the starts are tried
//! in the given order, so the result is deterministic.
//!
//! ## Continuation and bifurcations
//! Natural-parameter continuation of fixed points, period-doubling detection and branch
//! switching, and the brute-force bifurcation diagram that cross-checks it.
//!
//! ### Continuation
//!
//! The parameter μ (the slope first, [`Parameter`]) is stepped from
//! [`ContinuationSettings::start`] towards [`ContinuationSettings::end`]; at every value
//! Newton's method ([`crate::fixed_point::find_fixed_point`]) starts from a secant
//! predictor through the two previous fixed points (the previous one alone at the second
//! point). Where Newton fails, or a period-2k solution collapses onto the period-k orbit
//! (which is also a fixed point of P^{2k}), the step is halved, down to
//! [`ContinuationSettings::min_step_fraction`] of the nominal step, and grows back after
//! every success. A branch ends at the parameter range's end, at
//! [`ContinuationSettings::max_points`], or where Newton fails at the smallest step
//! (typically a fold, where a multiplier reaches +1, or a gait that starts to fall).
//!
//! ### Period doubling
//!
//! Between two consecutive points of a period-k branch, a real multiplier crossing −1
//! (the most negative real multiplier going from > −1 to < −1, or back) is a period
//! doubling. Its parameter is located by the Illinois variant of regula falsi on
//! μ ↦ λ_min(μ) + 1 to [`ContinuationSettings::locate_tolerance`]. Beyond it (at the first
//! continuation point past it) the period-2k orbit is sought by Newton on P^{2k} from
//! x* ± a v, with v the real eigenvector of DP^k for that multiplier and a from
//! [`ContinuationSettings::switch_amplitudes`]; a solution counts as period 2k when
//! ‖P^k(x) − x‖∞ exceeds 100 × the Newton tolerance. The new branch is then continued in
//! turn, up to [`ContinuationSettings::max_period`].
//!
//! ### Brute force
//!
//! [`brute_force`] simulates, at each parameter value, a run of
//! [`BruteForceSettings::transient`] + [`BruteForceSettings::keep`] steps and keeps the
//! last θ_n: the classic "last 50 of 200 steps" diagram, which shows the attractor whatever
//! its period (and chaos), and must agree with the stable parts of the continued branches.
//! By default the values are swept in order, each run starting where the previous one
//! ended ([`BruteForceSettings::sweep`]), so the diagram follows the attractor; a fixed
//! start far from it (e.g. the gait of a much smaller slope) can fall instead.
//! Period doublings only: a complex pair leaving the unit circle (Neimark–Sacker) or a
//! multiplier reaching +1 (fold) is not located; the latter ends the branch.
//!
//! ## Errors
//! Errors of the analysis: invalid inputs, simulations that cannot go on, and solvers that
//! do not converge.
//!
//! A walker that falls while the map is evaluated is reported as
//! [`AnalysisError::StepFailed`]: for a *map* this is an error (the map is undefined there),
//! whereas for a basin scan it is a normal outcome ([`crate::basin::BasinOutcome`]).
//!
//! ## Fixed points and Floquet multipliers
//! Fixed points of period k of the step-to-step map, their Jacobians, Floquet multipliers
//! and stability.
//!
//! ### Method
//!
//! * **Jacobian** of P^k by central differences, column j =
//!   (P^k(x + h e_j) − P^k(x − h e_j)) / 2h, with one absolute step h for all three
//!   coordinates (they are all O(0.1…1) in rad and rad/s). The error has two parts: the
//!   truncation h²/6·P‴ and the noise ε_P/h of the map itself (the integrator's adaptive
//!   step sequence changes with x, so P is smooth only to about its rounding). Measured on
//!   the model walker's two gaits and on Goswami's compass gait (against a Richardson
//!   reference at h = 2e-4; crate tests): the truncation error is 2–3e-6 at h = 1e-4 and
//!   falls as h² to ~1e-9 at h = 3e-6, where the noise takes over (ε_P ≈ 1e-15…2e-13 with
//!   [`crate::map::analysis_tolerances`]). Newton uses h = 1e-4 (2e-6 is ample for the
//!   iteration). The multipliers at the solution use [`JacobianSettings::richardson`]: the
//!   Jacobian is also computed with h/2 and the two are combined as (4 D(h/2) − D(h))/3,
//!   which cancels the h² term; at h = 1e-4 this agrees with the reference to 1e-10.
//!   |D(h) − D(h/2)|/3, the error of the plain D(h/2), is reported as a conservative
//!   estimate ([`FixedPoint::jacobian_error`], ~5e-7 on these gaits). Strongly curved maps
//!   need a smaller h: the simplest walker with β = 1e-6 uses h = 1e-5
//!   ([`crate::references::garcia1998`]). The six (or twelve) evaluations run in parallel
//!   with rayon; each is a pure function, so the result does not depend on the thread
//!   count.
//! * **Newton** on F(x) = P^k(x) − x with the Jacobian DP^k − I, damped by backtracking:
//!   the full step is halved until ‖F‖∞ decreases by the Armijo factor (1 − 10⁻⁴ α) and
//!   the map is defined there, down to [`NewtonSettings::min_damping`]; otherwise, or
//!   after [`NewtonSettings::max_iterations`], [`AnalysisError::NoConvergence`]. A line
//!   search that fails with a Newton correction ‖Δx‖∞ ≤ 10·tolerance is accepted as
//!   converged: the residual is then at the map's own noise floor (this happens for
//!   near-singular models such as the simplest walker with a foot mass of 1e-7).
//! * **Multipliers**: the eigenvalues of DP^k at the converged x* (nalgebra's Schur
//!   decomposition), sorted by decreasing modulus; the fixed point is [`Stability::Stable`]
//!   when the spectral radius is below 1 − [`NewtonSettings::marginal_band`],
//!   [`Stability::Unstable`] above 1 + band, otherwise [`Stability::Marginal`].
//!
//! ## The step-to-step map
//! The step-to-step (Poincaré) map P: x_n ↦ x_{n+1} between successive heel strikes, for
//! the passive walker or the closed loop with a fixed deterministic control vector τ.
//!
//! Every evaluation decodes x into a full state ([`crate::section::decode`]), runs one
//! step of a freshly built [`Walker`](biped_dynamics::Walker) (so the integrator's warm start and counters carry
//! nothing over: P is a pure function of x, bit for bit), and encodes the post-impact
//! state. A step that fails (fall, lift-off, stall) leaves P undefined there:
//! [`AnalysisError::StepFailed`].
//!
//! Compared with a simulated walk, P differs by the δ offset of model §5 (about 1e-8 in
//! the knee-free variant: the decode starts the swing sole at c = 0, a simulated step at
//! c = −δ; see the section [`SectionState`]).
//!
//! ## The Poincaré section
//! The Poincaré section: the walker's state right after a heel strike, in minimal
//! coordinates.
//!
//! ### Coordinates
//!
//! For both variants the section state is
//!
//! x = (θ, φ̇_st, φ̇_sw) = (inter-thigh angle, stance-thigh rate, swing-thigh rate),
//!
//! read right after the impact and the leg swap (model §6: θ = φ_thigh,st − φ_thigh,sw).
//!
//! ### Why three coordinates are complete
//!
//! The full hybrid state after a heel strike is (q ∈ ℝ⁴, q̇ ∈ ℝ⁴, the rolling origin, the
//! two knee lock states, time, the controller phase). Of these:
//!
//! * **time** does not enter: the passive walker is autonomous and the intermittent
//!   controller (model §7) measures every time from the step start t_n;
//! * **the rolling origin** only translates the walker along the slope, and nothing in the
//!   dynamics, the guards or the controller depends on x;
//! * **the controller phase** is reset by `begin_step` from the state itself (Flex, or
//!   Coast/Extend after a stumble; the hip pulse from τ);
//! * **the knees** are both at their extension stops: in the knee-locked variant by
//!   definition; in the knee-free variant because the new stance knee is the old swing knee,
//!   which extends and locks before touchdown on every gait this crate analyses, and the new
//!   swing knee is the old stance knee, held at its stop (model §4: a knee at a stop is latched
//!   through the impact, so its rate is the thigh's afterwards). [`encode`] checks this and
//!   returns [`AnalysisError::OffSection`] when it does not hold: a gait whose swing knee is
//!   still free at touchdown lives on a different (7-dimensional) chart, outside this crate;
//! * with both knees locked, φ_shank = φ_thigh − κ_min and φ̇_shank = φ̇_thigh: the
//!   configuration is (φ_st, φ_sw) and the rates are (φ̇_st, φ̇_sw);
//! * **the contact constraint** removes one configuration coordinate: both feet are on the
//!   ground. In the knee-locked variant the section is the simulator's guard
//!   φ_st + φ_sw = 0 (model §4), so φ_st = θ/2 and φ_sw = −θ/2 exactly. In the knee-free
//!   variant the section is the swing foot's contact y(C_sw) = R; with straight legs
//!   (κ_min = 0) that is again φ_st = −φ_sw = θ/2, and for a bent stop (κ_min ≠ 0) the
//!   stance-thigh angle solving the contact condition is found by Newton's method from θ/2
//!   ([`decode`]).
//!
//! So the step-to-step map acts on x ∈ ℝ³ for both variants; for the point-foot compass
//! gait this is the classic (θ, θ̇_st, θ̇_sw) section. The integration test
//! `tests/gait` checks completeness numerically: mapping a simulated post-impact state
//! through `decode(encode(·))` reproduces the simulator's next heel strike.
//!
//! ### The δ offset (model §5, revision 5)
//!
//! A simulated knee-free step ends with the new swing sole at c = −δ (the walker drops by
//! the located contact tolerance δ = 1e-9 m at the touchdown, model §4), while [`decode`]
//! puts it on the ground, c = 0. So the map [`StrideMap`] and a simulated walk from
//! the same section state differ by about 1e-8 (θ_n, ω_n): a fixed point of the map is a
//! gait of the simulator to that accuracy, and a comparison of a map with a walk is
//! held to it, not to the map's own 1e-11.
#![warn(missing_docs)]

mod attractor;
mod basin;
mod card;
mod continuation;
mod error;
mod fixed_point;
mod map;
pub mod references;
mod section;

pub use attractor::{
    Aperiodicity, Attractor, AttractorKind, AttractorSettings, AttractorSummary, MAX_PERIOD,
    MIN_PAIRS, REPEAT_TOLERANCE, classify, classify_orbit, least_period, lyapunov_exponent,
    periodic_orbit, repeat_window,
};
pub use basin::{
    Basin, BasinCell, BasinCounts, BasinEstimate, BasinOutcome, BasinSampling, BasinSettings,
    GridAxis, basin, classify_start, sampled_fraction,
};
pub use card::{
    ATTRACTOR_STEPS, AttractorGait, CARD_THETA, GuessSettings, attractor_gait,
    closed_loop_fixed_point, closed_loop_gait, find_gait, fixed_point_from_starts, gait_from_guess,
    passive_limit_cycle, settled_guess,
};
pub use continuation::{
    Branch, BranchEnd, BranchPoint, BruteForceColumn, BruteForceSettings, ContinuationResult,
    ContinuationSettings, Parameter, PeriodDoubling, brute_force, continuation,
};
pub use error::AnalysisError;
pub use fixed_point::{
    FixedPoint, JacobianEstimate, JacobianSettings, Multiplier, NewtonSettings, Stability,
    find_fixed_point, jacobian, multipliers, real_eigenvector,
};
pub use map::{Control, MapStep, StepCounter, StrideMap, analysis_options, analysis_tolerances};
pub use section::{COORDINATE_NAMES, SectionState, decode, encode, thigh_angles};
