//! The attractor classifier on the model walker (issue 28): the passive knee-locked
//! walker's period-doubling cascade gives period 1, 2, 4 and 8 orbits and chaos past it;
//! learned controllers give period-2 gaits and chaotic walks.

use biped_dynamics::{ModelParams, Variant};
use gait_analysis::{ATTRACTOR_STEPS, GuessSettings, attractor_gait};
use gait_analysis::{Aperiodicity, AttractorKind, AttractorSettings, NewtonSettings};
use gait_analysis::{Control, StrideMap};
use gait_analysis::{
    REPEAT_TOLERANCE, classify_orbit, least_period, periodic_orbit, repeat_window,
};

fn passive(slope: f64) -> StrideMap {
    let params = ModelParams {
        slope,
        ..ModelParams::default()
    };
    StrideMap::new(params.check(Variant::KneeLocked).unwrap(), Control::Passive)
}

fn closed_loop(tau: [f64; 4]) -> StrideMap {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    StrideMap::new(model, Control::intermittent(tau).unwrap())
}

/// A start on the passive walker's attractor at `slope`: the limit cycle at 0.03,
/// walked 60 steps at each slope up to `slope` in steps of 0.001 rad (the brute-force
/// diagram's sweep).
fn swept_start(slope: f64) -> gait_analysis::SectionState {
    let mut x = gait_analysis::passive_limit_cycle(passive(0.03).model())
        .unwrap()
        .x();
    let mut s = 0.03;
    while s < slope {
        s = (s + 0.001).min(slope);
        x = passive(s).image(&x, 60).unwrap();
    }
    x
}

/// The walk of the passive knee-locked walker at `slope` (from [`swept_start`]): its
/// attractor and the exact orbit of a periodic one.
fn passive_attractor(slope: f64) -> (gait_analysis::Attractor, Option<gait_analysis::FixedPoint>) {
    let map = passive(slope);
    let (orbit, err) = map.orbit(&swept_start(slope), 400);
    assert!(err.is_none(), "{err:?}");
    let a = classify_orbit(&map, &orbit, &AttractorSettings::default()).unwrap();
    let fp = periodic_orbit(&map, &a, orbit.last().unwrap(), &NewtonSettings::default()).unwrap();
    (a, fp)
}

/// The continuation's cascade (period doublings at ε ≈ 0.0533, 0.0629, 0.0649,
/// docs/data/continuation.json): period 2 at 0.058, 4 at 0.06386 and 8 at 0.0651, each
/// solved by Newton on P^p with p distinct points and a stable spectral radius; chaos at
/// 0.067, with a positive Lyapunov exponent and no orbit reported.
#[test]
fn the_passive_cascade_gives_periods_2_4_8_then_chaos() {
    for (slope, period) in [(0.058, 2), (0.06386, 4), (0.0651, 8)] {
        let (a, fp) = passive_attractor(slope);
        assert_eq!(
            (a.kind, a.period),
            (AttractorKind::Periodic, Some(period)),
            "ε = {slope}"
        );
        let fp = fp.expect("Newton on P^p from the walk's last strike converges");
        assert_eq!(fp.period, period);
        assert_eq!(least_period(&fp.orbit, REPEAT_TOLERANCE), period);
        assert!(
            fp.spectral_radius < 1.0,
            "ε = {slope}: ρ = {}",
            fp.spectral_radius
        );
        // The solved orbit is the walk's orbit: each walk point is within the repeat
        // tolerance of an orbit point.
        let theta = a.orbit_theta();
        for t in theta {
            let near = fp
                .theta
                .iter()
                .map(|s| (s - t).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(near < 10.0 * REPEAT_TOLERANCE, "ε = {slope}: {near}");
        }
    }
    let (a, fp) = passive_attractor(0.067);
    assert_eq!(a.kind, AttractorKind::Aperiodic);
    assert_eq!(a.aperiodicity, Some(Aperiodicity::Chaotic));
    assert!(a.lyapunov.unwrap() > 0.05, "{:?}", a.lyapunov);
    assert!(fp.is_none() && a.period.is_none());
}

fn settled_walk(tau: [f64; 4]) -> gait_analysis::AttractorGait {
    attractor_gait(
        &closed_loop(tau),
        &GuessSettings::default(),
        &NewtonSettings::default(),
        &AttractorSettings::default(),
        ATTRACTOR_STEPS,
    )
    .unwrap()
}

/// Issue 28's three returned controllers (held-out seeds 104, 105 and tuning seed 8)
/// walk chaotically: no period up to 16, a positive Lyapunov exponent; the orbit the
/// period-1/2 finder solves next to them is listed as unstable (ρ > 1), never as the
/// gait.
#[test]
fn the_issue_controllers_walk_chaotically() {
    for tau in [
        [1.3848, 0.2106, 2.5935, 2.4014],
        [1.2388, 0.2366, 0.3271, 0.9324],
        [3.6083, 0.1082, 1.0912, 0.6156],
    ] {
        let g = settled_walk(tau);
        assert_eq!(g.attractor.kind, AttractorKind::Aperiodic, "{tau:?}");
        assert_eq!(
            g.attractor.aperiodicity,
            Some(Aperiodicity::Chaotic),
            "{tau:?}"
        );
        assert!(
            g.attractor.lyapunov.unwrap() > 0.05,
            "{tau:?}: {:?}",
            g.attractor.lyapunov
        );
        assert!(g.gait.is_none());
        let unstable = g.unstable_orbit.expect("the finder's orbit nearby");
        assert!(unstable.spectral_radius > 1.0);
        assert_eq!(
            least_period(&unstable.orbit, REPEAT_TOLERANCE),
            unstable.period,
            "{tau:?}: a period-{} orbit with repeated points",
            unstable.period
        );
    }
}

/// τ = (1.02, 0.227, 0.92, 0.48) walks a stable period-2 gait with two distinct points;
/// the card's reference τ = (1.0, 0.2, 0.9, 0.5) a period-1 gait, never reported as
/// period 2 (its multiplier −0.65 alternates the approach).
#[test]
fn learned_gaits_of_period_two_and_one() {
    let g = settled_walk([1.02, 0.227, 0.92, 0.48]);
    assert_eq!(
        (g.attractor.kind, g.attractor.period),
        (AttractorKind::Periodic, Some(2))
    );
    let fp = g.gait.unwrap();
    assert_eq!(fp.period, 2);
    assert!((fp.theta[0] - fp.theta[1]).abs() > 1e-3, "{:?}", fp.theta);
    assert!(fp.spectral_radius < 0.5);
    let g = settled_walk([1.0, 0.2, 0.9, 0.5]);
    assert_eq!(g.attractor.period, Some(1));
    assert_eq!(g.gait.unwrap().period, 1);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(12))]
    /// For walks of random controllers, a reported period p means the last m(p) heel
    /// strikes repeat with period p to the tolerance and with no smaller period; an
    /// aperiodic or unsettled walk has no period and no orbit.
    #[test]
    fn a_reported_period_repeats_and_is_least(
        amp in 0.5f64..2.5, dur in 0.1f64..0.3, flex in 0.0f64..2.0, ext in 0.0f64..2.0,
    ) {
        let map = closed_loop([amp, dur, flex, ext]);
        let start = GuessSettings::default().starts[0];
        let Ok(x) = gait_analysis::settled_guess(&map, start.0, start.1, 5) else {
            return Ok(());
        };
        let (orbit, err) = map.orbit(&x, 80);
        if err.is_some() {
            return Ok(());
        }
        let settings = AttractorSettings::default();
        let a = classify_orbit(&map, &orbit, &settings).unwrap();
        let repeats = |p: usize| {
            let n = orbit.len();
            (n - repeat_window(p)..n)
                .all(|i| (orbit[i] - orbit[i - p]).abs().max() <= settings.tolerance)
        };
        match a.period {
            Some(p) => {
                proptest::prop_assert_eq!(a.kind, AttractorKind::Periodic);
                proptest::prop_assert!(repeats(p));
                for d in 1..p {
                    proptest::prop_assert!(!repeats(d), "period {} also repeats at {}", p, d);
                }
                proptest::prop_assert_eq!(a.orbit.len(), p);
            }
            None => {
                proptest::prop_assert!(a.kind != AttractorKind::Periodic && a.orbit.is_empty());
            }
        }
    }
}
