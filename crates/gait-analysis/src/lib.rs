//! # gait-analysis
//!
//! Quantitative gait analysis of the quasi-passive walker of the model
//! specification (docs/model.md), on top of [`biped_dynamics`] and [`qpdw_control`]:
//!
//! - [`attractor`]: what a walk settles on (periodic of period p ≤ 16, aperiodic:
//!   chaotic or quasi-periodic, or unsettled), the rule every judgement of a gait uses,
//!   and the exact period-p orbit of a periodic walk;
//! - [`section`]: the Poincaré section right after heel strike in minimal coordinates
//!   x = (θ, φ̇_st, φ̇_sw), with the completeness argument for both variants;
//! - [`map`]: the step-to-step map P for the passive walker or the closed loop with a
//!   fixed τ ([`map::StrideMap`]);
//! - [`fixed_point`]: period-k fixed points by damped Newton, Jacobians by central
//!   differences (with a Richardson check), Floquet multipliers and a stability verdict;
//! - [`continuation`](mod@continuation): natural-parameter continuation (slope first), period-doubling
//!   detection and branch switching, and the brute-force bifurcation diagram;
//! - [`basin`](mod@basin): basins of attraction over model-§5 initial conditions (θ, ω), in parallel;
//! - [`card`]: the model walker's passive limit cycle and the closed-loop fixed point of a
//!   control vector ([`card::closed_loop_fixed_point`]), and the one gait finder
//!   ([`card::find_gait`]: period 1, or period 2 past a flip);
//! - [`references`]: published walkers (Garcia 1998, Goswami 1998, Hsu Chen 2007,
//!   McGeer 1990) with citations, justified tolerances and the comparisons.
//!
//! ```
//! use biped_dynamics::{ModelParams, Variant};
//! use gait_analysis::card::passive_limit_cycle;
//! use gait_analysis::fixed_point::Stability;
//! let model = ModelParams::default().check(Variant::KneeLocked).unwrap();
//! let gait = passive_limit_cycle(&model).unwrap();
//! assert_eq!(gait.stability, Stability::Stable);
//! assert!((gait.theta[0] - 0.6405).abs() < 1e-3);
//! ```
#![warn(missing_docs)]

pub mod attractor;
pub mod basin;
pub mod card;
pub mod continuation;
pub mod error;
pub mod fixed_point;
pub mod map;
pub mod references;
pub mod section;

pub use attractor::{
    Aperiodicity, Attractor, AttractorKind, AttractorSettings, AttractorSummary, classify,
    classify_orbit, lyapunov_exponent, periodic_orbit,
};
pub use basin::{Basin, BasinCell, BasinOutcome, BasinSettings, GridAxis, basin};
pub use card::{
    AttractorGait, attractor_gait, closed_loop_fixed_point, closed_loop_gait, find_gait,
    gait_from_guess, passive_limit_cycle,
};
pub use continuation::{
    BruteForceColumn, BruteForceSettings, ContinuationResult, ContinuationSettings, Parameter,
    brute_force, continuation,
};
pub use error::AnalysisError;
pub use fixed_point::{
    FixedPoint, JacobianSettings, Multiplier, NewtonSettings, Stability, find_fixed_point,
};
pub use map::{Control, StepCounter, StrideMap};
pub use section::SectionState;
