//! Attractors (documented in the crate docs, section "Attractors").

use serde::{Deserialize, Serialize};

use crate::error::AnalysisError;
use crate::fixed_point::{FixedPoint, NewtonSettings, find_fixed_point};
use crate::map::StrideMap;
use crate::section::SectionState;

/// Largest period the classifier looks for.
pub const MAX_PERIOD: usize = 16;
/// Repeat tolerance of a periodic walk (max-norm, rad and rad/s alike).
pub const REPEAT_TOLERANCE: f64 = 1e-6;
/// Fewest consecutive pairs x_n, x_{n−p} that must repeat (m(p) = max(2p, this)).
pub const MIN_PAIRS: usize = 8;

/// What kind of attractor a walk settled on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttractorKind {
    /// A periodic orbit of period [`Attractor::period`].
    Periodic,
    /// No period up to the maximum, and not converging: chaotic or quasi-periodic.
    Aperiodic,
    /// Not (yet) on a periodic orbit within the steps simulated, but not shown
    /// aperiodic either: too short a walk, or still converging.
    Unsettled,
}

impl AttractorKind {
    /// `periodic`, `aperiodic` or `unsettled` (as in JSON).
    pub fn name(self) -> &'static str {
        match self {
            AttractorKind::Periodic => "periodic",
            AttractorKind::Aperiodic => "aperiodic",
            AttractorKind::Unsettled => "unsettled",
        }
    }
}

/// Which aperiodic attractor, when the step map could tell ([`classify_orbit`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Aperiodicity {
    /// Largest Lyapunov exponent above the threshold: nearby walks separate
    /// exponentially.
    Chaotic,
    /// Largest Lyapunov exponent within the threshold of 0: an invariant circle.
    QuasiPeriodic,
}

/// The classifier's tolerances (see the module docs for why these defaults).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AttractorSettings {
    /// Largest period looked for (1 to [`MAX_PERIOD`]).
    pub max_period: usize,
    /// Repeat tolerance of a periodic walk.
    pub tolerance: f64,
    /// A walk whose repeat residual is at most this and still shrinking is unsettled,
    /// not aperiodic.
    pub settle_tolerance: f64,
    /// Factor by which the residual must have shrunk over the last window to count as
    /// still converging.
    pub contraction: f64,
    /// Map steps of the Lyapunov estimate of an aperiodic walk.
    pub lyapunov_steps: usize,
    /// Separation of the nearby walk, renormalised to this every step.
    pub lyapunov_separation: f64,
    /// |λ| per step below which an aperiodic walk is quasi-periodic, above which chaotic.
    pub chaos_threshold: f64,
}

impl Default for AttractorSettings {
    /// Periods up to 16 to 1e-6; unsettled while the residual is ≤ 0.01 and halves over
    /// a window; Lyapunov estimate over 100 steps at a separation of 1e-7; λ threshold
    /// 0.02 per step.
    fn default() -> Self {
        AttractorSettings {
            max_period: MAX_PERIOD,
            tolerance: REPEAT_TOLERANCE,
            settle_tolerance: 1e-2,
            contraction: 0.5,
            lyapunov_steps: 100,
            lyapunov_separation: 1e-7,
            chaos_threshold: 0.02,
        }
    }
}

impl AttractorSettings {
    /// Validates every field (a typed error naming it).
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |field: &'static str, reason: String| {
            Err(AnalysisError::InvalidSetting { field, reason })
        };
        if !(1..=MAX_PERIOD).contains(&self.max_period) {
            return bad(
                "attractor.max_period",
                format!("{} is not in 1..={MAX_PERIOD}", self.max_period),
            );
        }
        let positive = [
            ("attractor.tolerance", self.tolerance),
            ("attractor.settle_tolerance", self.settle_tolerance),
            ("attractor.lyapunov_separation", self.lyapunov_separation),
            ("attractor.chaos_threshold", self.chaos_threshold),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("{v} is not a finite value > 0"));
            }
        }
        if !(self.contraction > 0.0 && self.contraction < 1.0) {
            return bad(
                "attractor.contraction",
                format!("{} is not in (0, 1)", self.contraction),
            );
        }
        if !(1..=100_000).contains(&self.lyapunov_steps) {
            return bad(
                "attractor.lyapunov_steps",
                format!("{} is not in 1..=100000", self.lyapunov_steps),
            );
        }
        Ok(())
    }
}

/// The attractor of a walk ([`classify`], [`classify_orbit`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attractor {
    /// Periodic, aperiodic or unsettled.
    pub kind: AttractorKind,
    /// The period (periodic only).
    pub period: Option<usize>,
    /// The orbit's points in walk order: the walk's last `period` strikes (periodic
    /// only; empty otherwise). Coordinates as given to the classifier.
    pub orbit: Vec<Vec<f64>>,
    /// Repeat residual r_p at the period (periodic), or the smallest over the periods
    /// tested (otherwise; `None` if none could be tested).
    pub residual: Option<f64>,
    /// Strikes classified.
    pub strikes: usize,
    /// Chaotic or quasi-periodic (aperiodic walks classified with the map).
    pub aperiodicity: Option<Aperiodicity>,
    /// Largest Lyapunov exponent of the step map per step (aperiodic walks classified
    /// with the map).
    pub lyapunov: Option<f64>,
}

impl Attractor {
    /// Whether the walk settled on a periodic orbit.
    pub fn is_periodic(&self) -> bool {
        self.kind == AttractorKind::Periodic
    }

    /// The first coordinate (θ_n) of each orbit point, in walk order (empty unless
    /// periodic).
    pub fn orbit_theta(&self) -> Vec<f64> {
        self.orbit
            .iter()
            .filter_map(|p| p.first().copied())
            .collect()
    }
}

/// What a table or a JSON row says of a walk's attractor: `{"kind": …, "period": …}`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct AttractorSummary {
    /// Periodic, aperiodic or unsettled.
    pub kind: AttractorKind,
    /// The period (periodic only; null otherwise).
    pub period: Option<usize>,
}

impl From<&Attractor> for AttractorSummary {
    fn from(a: &Attractor) -> Self {
        AttractorSummary {
            kind: a.kind,
            period: a.period,
        }
    }
}

impl AttractorSummary {
    /// `periodic (p = 2)`, `aperiodic`, `unsettled`: for tables and messages.
    pub fn label(&self) -> String {
        match self.period {
            Some(p) => format!("periodic (p = {p})"),
            None => self.kind.name().to_string(),
        }
    }
}

/// Pairs m(p) compared for period p.
pub fn repeat_window(p: usize) -> usize {
    (2 * p).max(MIN_PAIRS)
}

/// Max-norm distance of two points.
fn distance<P: AsRef<[f64]>>(a: &P, b: &P) -> f64 {
    a.as_ref()
        .iter()
        .zip(b.as_ref())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// max ‖x_n − x_{n−p}‖∞ over the `m` strikes n that end `end` strikes before the last.
fn repeat_residual<P: AsRef<[f64]>>(points: &[P], p: usize, m: usize, end: usize) -> f64 {
    let last = points.len() - end;
    (last - m..last)
        .map(|n| distance(&points[n], &points[n - p]))
        .fold(0.0, f64::max)
}

/// Classifies a walk's post-heel-strike points (see the module docs for the rule). A
/// non-finite coordinate makes the walk unsettled (nothing can be said of it).
///
/// # Errors
/// [`AnalysisError::InvalidSetting`] for invalid settings.
pub fn classify<P: AsRef<[f64]>>(
    points: &[P],
    settings: &AttractorSettings,
) -> Result<Attractor, AnalysisError> {
    settings.validate()?;
    let n = points.len();
    let mut out = Attractor {
        kind: AttractorKind::Unsettled,
        period: None,
        orbit: Vec::new(),
        residual: None,
        strikes: n,
        aperiodicity: None,
        lyapunov: None,
    };
    if points
        .iter()
        .any(|p| p.as_ref().iter().any(|v| !v.is_finite()))
    {
        return Ok(out);
    }
    let mut all_tested = true;
    let mut converging = false;
    for p in 1..=settings.max_period {
        let m = repeat_window(p);
        if m + p > n {
            all_tested = false;
            break;
        }
        let r = repeat_residual(points, p, m, 0);
        out.residual = Some(out.residual.map_or(r, |best: f64| best.min(r)));
        if r <= settings.tolerance {
            out.kind = AttractorKind::Periodic;
            out.period = Some(p);
            out.residual = Some(r);
            out.orbit = points[n - p..]
                .iter()
                .map(|x| x.as_ref().to_vec())
                .collect();
            return Ok(out);
        }
        if 2 * m + p <= n && r <= settings.settle_tolerance {
            converging |= r <= settings.contraction * repeat_residual(points, p, m, m);
        }
    }
    if all_tested && !converging {
        out.kind = AttractorKind::Aperiodic;
    }
    Ok(out)
}

/// The largest Lyapunov exponent of the step map P along the orbit from `x` (per step):
/// a nearby walk at separation `settings.lyapunov_separation` along a fixed start
/// direction is stepped beside it and pulled back to that separation after every step
/// (Benettin's method), and λ is the mean log growth over `settings.lyapunov_steps`
/// steps.
///
/// # Errors
/// [`AnalysisError::StepFailed`] when the walk or its neighbour falls (λ is then
/// undefined), and the map's other errors.
pub fn lyapunov_exponent(
    map: &StrideMap,
    x: &SectionState,
    settings: &AttractorSettings,
) -> Result<f64, AnalysisError> {
    settings.validate()?;
    let delta = settings.lyapunov_separation;
    // An oblique start direction: no component is zero, so no invariant coordinate
    // plane can hide the unstable direction.
    let mut direction = SectionState::new(1.0, 0.5, -0.25).normalize();
    let mut cur = *x;
    let mut sum = 0.0;
    for _ in 0..settings.lyapunov_steps {
        let next = map.apply(&cur)?.x;
        let near = map.apply(&(cur + direction * delta))?.x;
        let sep = near - next;
        let growth = sep.norm() / delta;
        if !(growth.is_finite() && growth > 0.0) {
            return Err(AnalysisError::OffSection {
                reason: format!("the nearby walk's separation is {growth:e} × the start's"),
            });
        }
        sum += growth.ln();
        direction = sep / sep.norm();
        cur = next;
    }
    Ok(sum / settings.lyapunov_steps as f64)
}

/// [`classify`] for an orbit of the map (section states), and, when it is aperiodic,
/// the Lyapunov estimate from its last point that says chaotic or quasi-periodic (or,
/// with a clearly negative exponent, unsettled). A neighbour walk that falls leaves
/// the aperiodic walk without a character (`aperiodicity` and `lyapunov` `None`).
///
/// # Errors
/// Invalid settings, and the map's errors other than a failed step.
pub fn classify_orbit(
    map: &StrideMap,
    orbit: &[SectionState],
    settings: &AttractorSettings,
) -> Result<Attractor, AnalysisError> {
    let points: Vec<[f64; 3]> = orbit.iter().map(|x| [x[0], x[1], x[2]]).collect();
    let mut attractor = classify(&points, settings)?;
    if attractor.kind != AttractorKind::Aperiodic {
        return Ok(attractor);
    }
    let Some(last) = orbit.last() else {
        return Ok(attractor);
    };
    match lyapunov_exponent(map, last, settings) {
        Ok(lambda) => {
            attractor.lyapunov = Some(lambda);
            if lambda > settings.chaos_threshold {
                attractor.aperiodicity = Some(Aperiodicity::Chaotic);
            } else if lambda >= -settings.chaos_threshold {
                attractor.aperiodicity = Some(Aperiodicity::QuasiPeriodic);
            } else {
                attractor.kind = AttractorKind::Unsettled;
            }
        }
        Err(AnalysisError::StepFailed { .. } | AnalysisError::OffSection { .. }) => {}
        Err(e) => return Err(e),
    }
    Ok(attractor)
}

/// The periodic orbit of a walk that settled on one, solved exactly: Newton on
/// P^p(x) = x from `last` (the section state of the walk's last heel strike, which is
/// on the orbit to the repeat tolerance), with its Floquet multipliers. When Newton
/// lands on an orbit of a smaller period (its points repeat within the repeat
/// tolerance), that orbit is solved at its own period instead, so the fixed point's
/// period is the orbit's least period. `None` for a walk that is not periodic, or when
/// Newton does not converge.
///
/// # Errors
/// Invalid settings, and the map's errors other than a failed step or a state off the
/// section.
pub fn periodic_orbit(
    map: &StrideMap,
    attractor: &Attractor,
    last: &SectionState,
    newton: &NewtonSettings,
) -> Result<Option<FixedPoint>, AnalysisError> {
    let Some(period) = attractor.period.filter(|_| attractor.is_periodic()) else {
        return Ok(None);
    };
    let fp = match find_fixed_point(map, last, period, newton) {
        Ok(fp) => fp,
        Err(
            AnalysisError::NoConvergence { .. }
            | AnalysisError::StepFailed { .. }
            | AnalysisError::OffSection { .. },
        ) => return Ok(None),
        Err(e) => return Err(e),
    };
    match least_period(&fp.orbit, REPEAT_TOLERANCE) {
        p if p < fp.period => Ok(find_fixed_point(map, &fp.x(), p, newton).ok()),
        _ => Ok(Some(fp)),
    }
}

/// The least period of a solved orbit x*_0 … x*_{k−1}: the smallest d dividing k with
/// x*_{i+d} = x*_i (to `tolerance`) for every i.
pub fn least_period(orbit: &[[f64; 3]], tolerance: f64) -> usize {
    let k = orbit.len();
    (1..k)
        .filter(|d| k.is_multiple_of(*d))
        .find(|&d| (0..k - d).all(|i| distance(&orbit[i + d], &orbit[i]) <= tolerance))
        .unwrap_or(k)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cycle(values: &[f64], n: usize) -> Vec<[f64; 1]> {
        (0..n).map(|i| [values[i % values.len()]]).collect()
    }

    #[test]
    fn a_cycle_is_periodic_with_its_least_period() {
        let s = AttractorSettings::default();
        let a = classify(&cycle(&[0.6], 20), &s).unwrap();
        assert_eq!((a.kind, a.period), (AttractorKind::Periodic, Some(1)));
        let a = classify(&cycle(&[0.6, 0.7, 0.65], 40), &s).unwrap();
        assert_eq!(a.period, Some(3));
        assert_eq!(a.orbit_theta().len(), 3);
        // A period-2 cycle whose points are one point is period 1.
        let a = classify(&cycle(&[0.6, 0.6], 40), &s).unwrap();
        assert_eq!(a.period, Some(1));
    }

    #[test]
    fn too_short_a_walk_is_unsettled() {
        let s = AttractorSettings::default();
        let a = classify(&cycle(&[0.6], 5), &s).unwrap();
        assert_eq!(a.kind, AttractorKind::Unsettled);
        // Period 16 needs 48 strikes: 47 strikes of a period-16 cycle are unsettled.
        let values: Vec<f64> = (0..16).map(|i| 0.5 + 0.01 * i as f64).collect();
        assert_eq!(
            classify(&cycle(&values, 47), &s).unwrap().kind,
            AttractorKind::Unsettled
        );
        assert_eq!(classify(&cycle(&values, 48), &s).unwrap().period, Some(16));
    }

    #[test]
    fn a_converging_walk_is_unsettled_and_a_wandering_one_aperiodic() {
        let s = AttractorSettings::default();
        // 60 strikes test every period; the residual (about 5e-5) is still above 1e-6 and
        // shrinks by 0.9 a step.
        let converging: Vec<[f64; 1]> = (0..60).map(|n| [0.6 + 0.1 * 0.9f64.powi(n)]).collect();
        assert_eq!(
            classify(&converging, &s).unwrap().kind,
            AttractorKind::Unsettled
        );
        // The logistic map at r = 4 (chaotic).
        let mut x = 0.3;
        let chaotic: Vec<[f64; 1]> = (0..60)
            .map(|_| {
                x = 4.0 * x * (1.0 - x);
                [x]
            })
            .collect();
        let a = classify(&chaotic, &s).unwrap();
        assert_eq!(a.kind, AttractorKind::Aperiodic);
        assert!(a.orbit.is_empty() && a.period.is_none());
    }

    #[test]
    fn least_period_of_a_doubled_orbit() {
        assert_eq!(least_period(&[[0.6, 1.0, 2.0], [0.6, 1.0, 2.0]], 1e-9), 1);
        assert_eq!(least_period(&[[0.6, 1.0, 2.0], [0.7, 1.0, 2.0]], 1e-9), 2);
        let four = [[0.1; 3], [0.2; 3], [0.1; 3], [0.2; 3]];
        assert_eq!(least_period(&four, 1e-9), 2);
    }

    #[test]
    fn settings_are_validated() {
        let bad = AttractorSettings {
            max_period: 17,
            ..AttractorSettings::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(AnalysisError::InvalidSetting {
                field: "attractor.max_period",
                ..
            })
        ));
        let bad = AttractorSettings {
            contraction: 1.0,
            ..AttractorSettings::default()
        };
        assert!(bad.validate().is_err());
    }
}
