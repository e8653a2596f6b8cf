//! Test 9: the actuator work W_act and the disturbance work W_dist to 1e-8 relative at
//! the default accuracy (model §6, revision 5).
//!
//! |u·rate| has a kink wherever a joint's rate crosses zero while its torque is on. The
//! simulator locates those crossings as events (the joint powers are guards), so every
//! integrator step integrates a smooth piece, and an event state's work is integrated
//! afresh up to the event rather than read off an interpolant that spans the next kink.
//! Before that, W_act was off by up to 1.9e-4 relative on such walks, at any tolerance.

use biped_dynamics::SimOptions;
use qpdw_control::{ControlVector, DisturbanceSchedule, WalkSummary, WalkingEpisode};

use super::common::{OMEGA0, THETA0, knee_free, tau, walking_tau};

/// The walk of issue 19: knee-free from (π/6, 65π/180), 5 steps with a stumble, knee
/// impacts at both stops, hip and stance-knee rates reversing under torque; ends in
/// `Scuff` after step 5.
fn issue_tau() -> ControlVector {
    tau([
        1.8232887409544207,
        0.08492230812812585,
        0.7097349084355113,
        0.6503285933674294,
    ])
}

fn walk(
    options: SimOptions,
    tau: ControlVector,
    max_steps: usize,
    pushes: &[usize],
) -> WalkSummary {
    let mut ep = WalkingEpisode::with_options(knee_free(), options, THETA0, OMEGA0)
        .unwrap()
        .with_disturbances(DisturbanceSchedule::on_steps(pushes.iter().copied()))
        .unwrap();
    ep.walk_to_end(tau, max_steps).unwrap();
    ep.summary()
}

/// Options at rtol 1e-13, atol 1e-15: the reference run.
fn tight() -> SimOptions {
    let mut o = SimOptions::default();
    o.tolerances.rtol = 1e-13;
    o.tolerances.atol = 1e-15;
    o
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn w_act_matches_the_independent_reference_of_issue_19() {
    // Independent reference implementation, quoted in issue 19 (W_act in J, 10
    // significant digits; it moves by < 1e-9 J between its rtol 1e-10 and 1e-13).
    // `qpdw simulate` gave 6.239324735, 7.513848962 and 7.513939422 for the last three
    // before the kinks were located.
    let reference = [
        (3, 4.678677101),
        (4, 6.240961485),
        (5, 7.515294781),
        (20, 7.515385242),
    ];
    for (max_steps, w_ref) in reference {
        let s = walk(SimOptions::default(), issue_tau(), max_steps, &[]);
        // 1e-8 relative is the card's bound; the quoted digits carry 1e-10.
        assert!(
            rel(s.w_act, w_ref) < 1e-8,
            "max steps {max_steps}: W_act {} vs the reference {w_ref}",
            s.w_act
        );
    }
    let end = walk(SimOptions::default(), issue_tau(), 20, &[]);
    assert_eq!((end.steps_walked, end.stumbles), (5, 1));
}

#[test]
fn default_accuracy_work_matches_a_run_at_rtol_1e_13() {
    // Walks with stumbles and knee impacts (issue 19's; two more whose W_act was off by
    // 1.5e-4 and 1.9e-4 before the kinks were located, one ending in `NoLiftOff`) and
    // pushed walks (W_dist).
    let cases: [(ControlVector, usize, &[usize]); 5] = [
        (issue_tau(), 20, &[]),
        (
            tau([
                0.9234966043407542,
                0.12285663493471796,
                0.9206123829876306,
                0.12479828715068733,
            ]),
            20,
            &[],
        ),
        (
            tau([
                1.7464962338651628,
                0.08135234817427572,
                0.3463542806668535,
                0.33352455669879166,
            ]),
            20,
            &[],
        ),
        (walking_tau(), 12, &[2, 5]),
        (tau([1.8, 0.15, 0.7, 0.6]), 12, &[1]),
    ];
    for (tau, max_steps, pushes) in cases {
        let a = walk(SimOptions::default(), tau, max_steps, pushes);
        let b = walk(tight(), tau, max_steps, pushes);
        assert_eq!(a.steps_walked, b.steps_walked, "{tau:?}");
        assert!(
            rel(a.w_act, b.w_act) < 1e-8,
            "{tau:?}: W_act {} vs {}",
            a.w_act,
            b.w_act
        );
        if !pushes.is_empty() {
            assert!(b.w_dist > 0.0);
            assert!(
                rel(a.w_dist, b.w_dist) < 1e-8,
                "{tau:?}: W_dist {} vs {}",
                a.w_dist,
                b.w_dist
            );
        }
        if let (Some(ca), Some(cb)) = (a.c_mt, b.c_mt) {
            assert!(rel(ca, cb) < 1e-8, "{tau:?}: c_mt {ca} vs {cb}");
        }
    }
}
