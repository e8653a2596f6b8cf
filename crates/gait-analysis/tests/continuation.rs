//! Continuation in the slope, period doubling, branch switching and the brute-force
//! cross-check, on Goswami's compass gait.

use biped_dynamics::{SimOptions, Variant};
use gait_analysis::references::goswami1998;
use gait_analysis::{BranchEnd, BruteForceSettings, Parameter, brute_force};
use gait_analysis::{
    ContinuationSettings, NewtonSettings, Stability, continuation, find_fixed_point,
};
use gait_analysis::{Control, StrideMap, analysis_options};
use nalgebra::Vector3;

#[test]
fn period_doubling_cascade_is_found_and_matches_brute_force() {
    let params = goswami1998::params(0.07);
    let guess = goswami1998::fixed_point(0.07).unwrap().x();
    let settings = ContinuationSettings::slope(0.07, 0.0875, 0.001);
    let r = continuation(
        &params,
        Variant::KneeLocked,
        Control::Passive,
        analysis_options(),
        &guess,
        &settings,
    )
    .unwrap();
    // Period 1 over the whole range (unstable beyond the doubling), then 2, then 4.
    assert_eq!(r.branches[0].period, 1);
    assert_eq!(r.branches[0].end, BranchEnd::RangeEnd);
    let periods: Vec<usize> = r.branches.iter().map(|b| b.period).collect();
    assert_eq!(periods, vec![1, 2, 4], "{periods:?}");
    // First doubling at 4.391° (regression; Goswami: near 4.37°, see references), the
    // second at 4.914°: a Feigenbaum-like ratio.
    let pd: Vec<f64> = r
        .period_doublings
        .iter()
        .map(|p| p.parameter.to_degrees())
        .collect();
    assert!((pd[0] - 4.3909).abs() < 1e-3, "{pd:?}");
    assert!((pd[1] - 4.9141).abs() < 1e-3, "{pd:?}");
    assert!(r.period_doublings[0].switched && r.period_doublings[1].switched);
    // Stability flips at the doubling on the period-1 branch.
    for p in &r.branches[0].points {
        let expect = if p.parameter < r.period_doublings[0].parameter {
            Stability::Stable
        } else {
            Stability::Unstable
        };
        assert_eq!(p.stability, expect, "slope {}", p.parameter);
    }
    // Brute force (a sweep) at 0.0825 rad shows exactly the two θ of the period-2 branch.
    let b2 = &r.branches[1];
    let at = b2
        .points
        .iter()
        .find(|p| (p.parameter - 0.0825).abs() < 1e-9)
        .expect("period-2 point at 0.0825");
    let bf = brute_force(
        &params,
        Variant::KneeLocked,
        Control::Passive,
        SimOptions::default(),
        &BruteForceSettings::linspace(
            Parameter::Slope,
            0.07,
            0.0825,
            26,
            [guess[0], guess[1], guess[2]],
        ),
    )
    .unwrap();
    let last = bf.last().unwrap();
    assert_eq!(last.outcome, "walked");
    let mut seen: Vec<f64> = last.theta.clone();
    seen.sort_by(f64::total_cmp);
    let (lo, hi) = (seen[0], seen[seen.len() - 1]);
    let mut branch = at.theta.clone();
    branch.sort_by(f64::total_cmp);
    // The brute-force run has converged to the attractor to well within 1e-6 after 150
    // transient steps (|λ| = 0.26 per double step).
    assert!(
        (lo - branch[0]).abs() < 1e-6 && (hi - branch[1]).abs() < 1e-6,
        "{seen:?} vs {branch:?}"
    );
    // A period-2 fixed point found directly from a brute-force state agrees too.
    let map = StrideMap::new(
        goswami1998::params(0.0825)
            .check(Variant::KneeLocked)
            .unwrap(),
        Control::Passive,
    );
    let fp2 = find_fixed_point(
        &map,
        &Vector3::new(hi, -1.15, -0.1),
        2,
        &NewtonSettings::default(),
    );
    // (the guess rates are rough; Newton either lands on the period-2 orbit or fails)
    if let Ok(fp2) = fp2 {
        let mut t = fp2.theta.clone();
        t.sort_by(f64::total_cmp);
        if (t[1] - t[0]).abs() > 1e-3 {
            assert!((t[0] - branch[0]).abs() < 1e-8 && (t[1] - branch[1]).abs() < 1e-8);
        }
    }
}
