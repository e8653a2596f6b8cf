//! Basins of attraction: classification and thread-count independence.

use biped_dynamics::{ModelParams, SimOptions, Variant};
use gait_analysis::{BasinOutcome, GridAxis, classify_start};
use gait_analysis::{BasinSettings, basin, passive_limit_cycle};
use gait_analysis::{Control, StrideMap};

fn settings(n: usize) -> BasinSettings {
    BasinSettings {
        theta: GridAxis {
            min: 0.3,
            max: 0.8,
            count: n,
        },
        omega: GridAxis {
            min: 0.6,
            max: 1.6,
            count: n,
        },
        max_steps: 20,
        tolerance: 1e-3,
    }
}

#[test]
fn basin_of_the_stage_one_gait() {
    let model = ModelParams::default().check(Variant::KneeLocked).unwrap();
    let gait = passive_limit_cycle(&model).unwrap();
    let map = StrideMap::with_options(model, Control::Passive, SimOptions::default()).unwrap();
    // Stage 1's start (π/6, 63°/s) walks into the gait: it is in the basin.
    let deg = std::f64::consts::PI / 180.0;
    let c = classify_start(
        &map,
        &gait,
        std::f64::consts::FRAC_PI_6,
        63.0 * deg,
        20,
        1e-3,
    );
    assert_eq!(c.outcome, BasinOutcome::Converged, "{c:?}");
    assert!(c.reached_at.unwrap() <= 20);
    // ω = 0: the walker falls back.
    let c = classify_start(&map, &gait, std::f64::consts::FRAC_PI_6, 0.0, 20, 1e-3);
    assert_eq!(c.outcome, BasinOutcome::Fell, "{c:?}");
    let s = settings(12);
    let b = basin(&map, &gait, &s).unwrap();
    assert_eq!(b.cells.len(), 144);
    assert_eq!(b.categories().len(), 144);
    let counts = b.counts;
    assert_eq!(
        counts.converged + counts.walked + counts.fell + counts.other_failure + counts.error,
        144
    );
    assert!(counts.converged > 0 && counts.fell > 0, "{counts:?}");
    // Row-major layout: cell (i, j) starts from (θ_i, ω_j).
    let (i, j) = (5, 7);
    let cell = &b.cells[j * 12 + i];
    assert_eq!(cell.theta, b.thetas[i]);
    assert_eq!(cell.omega, b.omegas[j]);
}

/// A period-2 gait (the closed loop past its flip): a start reaches it at whichever point
/// of the orbit it meets first, so the order of the orbit does not matter, and some starts
/// meet x*_1 before x*_0.
#[test]
fn a_period_two_gait_is_reached_at_either_point_of_its_orbit() {
    use gait_analysis::{FixedPoint, NewtonSettings};
    use gait_analysis::{GuessSettings, find_gait};
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let control = Control::intermittent([1.02, 0.227, 0.92, 0.48]).unwrap();
    let gait = find_gait(
        &StrideMap::new(model.clone(), control),
        &GuessSettings::default(),
        &NewtonSettings::default(),
    )
    .unwrap();
    assert_eq!((gait.period, gait.orbit.len()), (2, 2));
    assert!(gait.spectral_radius < 1.0, "{}", gait.spectral_radius);
    let map = StrideMap::with_options(model, control, SimOptions::default()).unwrap();
    let s = BasinSettings {
        theta: GridAxis {
            count: 12,
            ..BasinSettings::card_default().theta
        },
        omega: GridAxis {
            count: 12,
            ..BasinSettings::card_default().omega
        },
        ..BasinSettings::card_default()
    };
    let full = basin(&map, &gait, &s).unwrap();
    let swapped = FixedPoint {
        orbit: vec![gait.orbit[1], gait.orbit[0]],
        ..gait.clone()
    };
    assert_eq!(basin(&map, &swapped, &s).unwrap(), full);
    let first_only = FixedPoint {
        orbit: vec![gait.orbit[0]],
        ..gait.clone()
    };
    let first = basin(&map, &first_only, &s).unwrap();
    assert!(full.counts.converged > 0, "{:?}", full.counts);
    let mut earlier = 0;
    for (a, b) in full.cells.iter().zip(&first.cells) {
        if let (Some(x), Some(y)) = (a.reached_at, b.reached_at) {
            assert!(x <= y, "{a:?} {b:?}");
            earlier += usize::from(x < y);
        }
    }
    assert!(earlier > 0, "no start met x*_1 first");
}
