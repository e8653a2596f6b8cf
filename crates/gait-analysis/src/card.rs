//! The model walker's gaits (documented in the crate docs, section "The model walker's gaits").

use biped_dynamics::{Model, StepOutcome, Variant, WalkProgress};
use qpdw_control::ControlVector;
use serde::{Deserialize, Serialize};

use crate::attractor::{self, Attractor, AttractorSettings};
use crate::error::AnalysisError;
use crate::fixed_point::{FixedPoint, NewtonSettings, find_fixed_point};
use crate::map::{Control, StrideMap};
use crate::section;

/// θˢ = π/6 of stage 1 (**paper**).
pub const CARD_THETA: f64 = std::f64::consts::FRAC_PI_6;

/// How the initial guess is obtained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuessSettings {
    /// Card-§5 starts (θ, ω) [rad, rad/s], tried in order.
    pub starts: Vec<(f64, f64)>,
    /// Steps walked before the state is used as the guess.
    pub warmup: usize,
}

impl Default for GuessSettings {
    /// θˢ = π/6 with ω = 63, 58, 61, 66, 54, 70, 50, 75 degrees per second (stage 1's
    /// walking range first, then wider).
    fn default() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        GuessSettings {
            starts: [63.0, 58.0, 61.0, 66.0, 54.0, 70.0, 50.0, 75.0]
                .iter()
                .map(|w| (CARD_THETA, w * deg))
                .collect(),
            warmup: 30,
        }
    }
}

/// Walks `map` from the model-§5 start (θ, ω) for `warmup` steps and returns the last
/// post-impact section state.
pub fn settled_guess(
    map: &StrideMap,
    theta: f64,
    omega: f64,
    warmup: usize,
) -> Result<section::SectionState, AnalysisError> {
    let model = map.model();
    let mut run = WalkProgress::from_initial(model, theta, omega)?;
    let mut walker = map.walker();
    let mut act = map.actuation();
    let mut last = run.state;
    for n in 0..warmup {
        match map.step_run(&mut walker, &mut run, act.as_mut())? {
            StepOutcome::HeelStrike(r) => last = r.state,
            StepOutcome::Failed(f) => {
                return Err(AnalysisError::NoGait {
                    reason: format!(
                        "from (θ, ω) = ({theta}, {omega}) the walker ends in {:?} at step {n}",
                        f.failure
                    ),
                });
            }
        }
    }
    section::encode(model, &last)
}

/// The period-1 fixed point of `map`, from the first of `guess.starts` that walks the
/// warm-up and converges (see the module docs).
pub fn fixed_point_from_starts(
    map: &StrideMap,
    guess: &GuessSettings,
    newton: &NewtonSettings,
) -> Result<FixedPoint, AnalysisError> {
    from_first_start(map, guess, |theta, omega, x| {
        Ok(find_fixed_point(map, &x, 1, newton)
            .map_err(|e| format!("from (θ, ω) = ({theta}, {omega}): {e}")))
    })
}

/// Tries `attempt` from the settled guess ([`settled_guess`]) of each of `guess.starts`
/// in order: the first success wins. A start that does not walk the warm-up, or whose
/// attempt fails with a reason, is passed over; [`AnalysisError::NoGait`] with every
/// start's reason when none succeeds. An error of `attempt` itself stops the search.
fn from_first_start<T>(
    map: &StrideMap,
    guess: &GuessSettings,
    mut attempt: impl FnMut(f64, f64, section::SectionState) -> Result<Result<T, String>, AnalysisError>,
) -> Result<T, AnalysisError> {
    let mut reasons = Vec::new();
    for &(theta, omega) in &guess.starts {
        let x = match settled_guess(map, theta, omega, guess.warmup) {
            Ok(x) => x,
            Err(AnalysisError::NoGait { reason }) => {
                reasons.push(reason);
                continue;
            }
            Err(e) => {
                reasons.push(e.to_string());
                continue;
            }
        };
        match attempt(theta, omega, x)? {
            Ok(found) => return Ok(found),
            Err(reason) => reasons.push(reason),
        }
    }
    Err(AnalysisError::NoGait {
        reason: if reasons.is_empty() {
            "no starts given".into()
        } else {
            reasons.join("; ")
        },
    })
}

/// The gait of `map`: its period-1 fixed point (from `guess`'s starts, Newton with
/// `newton`), or, past a flip (a multiplier below −1), the period-2 gait born there (when
/// one is found next to it; otherwise the flip-unstable period-1 point). The gait a walk
/// *settles on*, of any period, is [`attractor_gait`]'s (behind every basin and
/// limit-cycle figure); this finder gives the orbit it lists as unstable next to a walk
/// that is not periodic.
///
/// # Errors
/// [`AnalysisError::NoGait`] (with every start's reason) when no start walks the warm-up
/// or Newton converges from none; other [`AnalysisError`]s (invalid settings, a state off
/// the section).
pub fn find_gait(
    map: &StrideMap,
    guess: &GuessSettings,
    newton: &NewtonSettings,
) -> Result<FixedPoint, AnalysisError> {
    let fp = fixed_point_from_starts(map, guess, newton)?;
    if fp.multipliers.first().is_some_and(|m| m.re < -1.0) {
        return Ok(period_two(map, &fp, newton).unwrap_or(fp));
    }
    Ok(fp)
}

/// A walk's attractor with its exact orbit ([`attractor_gait`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttractorGait {
    /// What the walk settled on.
    pub attractor: Attractor,
    /// The periodic orbit, solved by Newton on P^p with its multipliers (periodic
    /// attractors only). Flattened in JSON: a periodic walk's object carries the fixed
    /// point's fields (`period`, `orbit`, `theta`, `multipliers`, `spectral_radius`, …)
    /// beside `attractor`; a walk that is not periodic carries none of them.
    #[serde(flatten)]
    pub gait: Option<FixedPoint>,
    /// For a walk that is not periodic: the periodic orbit nearby that [`find_gait`]
    /// solves (period 1, or 2 past a flip), which the walk does not settle on: unstable,
    /// or with a basin the walk misses. `None` for a periodic walk, or when there is none.
    pub unstable_orbit: Option<FixedPoint>,
}

/// Map steps of the walk [`attractor_gait`] classifies (after the guess's warm-up):
/// enough to test every period up to 16 (48 strikes) four times over.
pub const ATTRACTOR_STEPS: usize = 200;

/// The gait a walk of `map` settles on: from the first of `guess.starts` that walks the
/// warm-up, the map is iterated `steps` more times and the orbit classified
/// ([`attractor::classify_orbit`]); a periodic orbit is then solved exactly
/// ([`attractor::periodic_orbit`], any period up to 16), and for a walk that is not
/// periodic, the nearby orbit [`find_gait`] solves is listed as the unstable orbit.
///
/// # Errors
/// [`AnalysisError::NoGait`] when no start walks the warm-up and the `steps` after it;
/// invalid settings; the map's other errors.
pub fn attractor_gait(
    map: &StrideMap,
    guess: &GuessSettings,
    newton: &NewtonSettings,
    settings: &AttractorSettings,
    steps: usize,
) -> Result<AttractorGait, AnalysisError> {
    settings.validate()?;
    from_first_start(map, guess, |theta, omega, x| {
        let (orbit, err) = map.orbit(&x, steps);
        if let Some(e) = err {
            return Ok(Err(format!("from (θ, ω) = ({theta}, {omega}): {e}")));
        }
        let attractor = attractor::classify_orbit(map, &orbit, settings)?;
        let last = *orbit.last().expect("an orbit starts with its start");
        let gait = attractor::periodic_orbit(map, &attractor, &last, newton)?;
        let unstable_orbit = match gait {
            Some(_) => None,
            None => find_gait(map, guess, newton).ok(),
        };
        Ok(Ok(AttractorGait {
            attractor,
            gait,
            unstable_orbit,
        }))
    })
}

/// The gait of `map`'s closed loop ([`find_gait`] with the default guess starts and
/// Newton settings). `Ok(None)` when there is no gait: no start walks the warm-up, or
/// Newton does not converge.
///
/// # Errors
/// Other [`AnalysisError`]s (invalid settings, a state off the section).
pub fn closed_loop_gait(map: &StrideMap) -> Result<Option<FixedPoint>, AnalysisError> {
    match find_gait(map, &GuessSettings::default(), &NewtonSettings::default()) {
        Ok(fp) => Ok(Some(fp)),
        Err(AnalysisError::NoGait { .. } | AnalysisError::NoConvergence { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}

/// [`closed_loop_gait`] from a known good guess: the post-impact section state of a walk
/// of this map's controller that has settled on its gait (e.g. its 50th step). Newton on
/// P starts there; past a flip, Newton on P² starts there too (a settled walk is on the
/// period-2 orbit already), before the perturbation search of [`closed_loop_gait`]. It
/// finds the same gait as [`closed_loop_gait`] (to Newton's tolerance) at a fraction of
/// the simulated steps: no warm-up walks and, for a period-2 gait, no 200-step settling.
///
/// # Errors
/// As [`closed_loop_gait`].
pub fn gait_from_guess(
    map: &StrideMap,
    guess: &section::SectionState,
) -> Result<Option<FixedPoint>, AnalysisError> {
    let newton = NewtonSettings::default();
    let fp = match find_fixed_point(map, guess, 1, &newton) {
        Ok(fp) => fp,
        Err(
            AnalysisError::NoConvergence { .. }
            | AnalysisError::StepFailed { .. }
            | AnalysisError::OffSection { .. },
        ) => return Ok(distinct(find_fixed_point(map, guess, 2, &newton).ok())),
        Err(e) => return Err(e),
    };
    if fp.multipliers.first().is_some_and(|m| m.re < -1.0) {
        let two = distinct(find_fixed_point(map, guess, 2, &newton).ok());
        return Ok(two.or_else(|| period_two(map, &fp, &newton)).or(Some(fp)));
    }
    Ok(Some(fp))
}

/// Steps iterated from next to a flip-unstable point before Newton on P² starts: enough
/// for the perturbation along the −1 direction to grow onto the period-2 orbit.
const FLIP_SETTLE_STEPS: usize = 200;

/// The period-2 gait next to a flip-unstable period-1 point: iterate the map from a
/// slightly perturbed x* (the perturbation grows along the −1 direction) and solve
/// P²(x) = x from there with `newton`. `None` if the iteration or Newton fails.
fn period_two(map: &StrideMap, fp: &FixedPoint, newton: &NewtonSettings) -> Option<FixedPoint> {
    let mut x = fp.x();
    x[0] += 1e-3;
    let (orbit, err) = map.orbit(&x, FLIP_SETTLE_STEPS);
    if err.is_some() {
        return None;
    }
    distinct(find_fixed_point(map, orbit.last()?, 2, newton).ok())
}

/// A period-2 solution only if its two points differ (Newton on P² also converges to
/// the period-1 point, which is not a period-2 gait).
fn distinct(fp: Option<FixedPoint>) -> Option<FixedPoint> {
    fp.filter(|fp| attractor::least_period(&fp.orbit, attractor::REPEAT_TOLERANCE) == fp.period)
}

/// The passive knee-locked period-1 limit cycle of the model walker (stage 1) at
/// `model`'s parameters (the model is re-validated knee-locked), with the default guess
/// starts. Past the slope's first period doubling this point is flip-unstable; the gait
/// the walker settles on is [`find_gait`]'s.
pub fn passive_limit_cycle(model: &Model) -> Result<FixedPoint, AnalysisError> {
    let model = model.with_variant(Variant::KneeLocked)?;
    let map = StrideMap::new(model, Control::Passive);
    fixed_point_from_starts(&map, &GuessSettings::default(), &NewtonSettings::default())
}

/// The closed-loop period-1 fixed point of the model's intermittent controller with the
/// same deterministic τ on every step (e.g. the learned τ̄ before and after learning),
/// for `model` in its own variant, with the default guess starts and Newton settings.
/// Past a flip this is the unstable point, not the gait; the gait the walk settles on
/// (any period up to 16, or none) is [`attractor_gait`]'s.
///
/// Fails with [`AnalysisError::NoGait`] if no start walks the warm-up (the passive
/// knee-free walker, τ = 0, falls: it has no gait to analyse).
pub fn closed_loop_fixed_point(
    model: &Model,
    tau: ControlVector,
) -> Result<FixedPoint, AnalysisError> {
    let map = StrideMap::new(model.clone(), Control::Intermittent(tau.check()?));
    fixed_point_from_starts(&map, &GuessSettings::default(), &NewtonSettings::default())
}
