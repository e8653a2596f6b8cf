//! Basins of attraction: classification and thread-count independence.

use biped_dynamics::{ModelParams, SimOptions, Variant};
use gait_analysis::basin::{BasinOutcome, GridAxis, classify_start};
use gait_analysis::map::{Control, StrideMap};
use gait_analysis::{BasinSettings, basin, passive_limit_cycle};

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
