//! Test 2: energy balance over whole controlled steps,
//! E_after − E_before = W_signed − impact_loss (E = T + V, V with the rolling origin).
//!
//! Why the knee-stop impact approximation does not break this balance. Card §4 keeps the
//! stance foot in rolling contact through a knee-stop impact even where the ground would
//! have to pull; such an impact is unphysical for a unilateral contact, but it is still an
//! impulsive constraint problem in which (a) positions do not change, so V is continuous,
//! (b) the ground impulse acts on the contact material point, whose velocity is zero
//! before and after the impact (rolling without slip holds on both sides), so that
//! impulse does no work, whatever its sign, and (c) the energy the impact dissipates is
//! exactly T⁻ − T⁺ of the impact map itself, which is what `stats.impact_loss` records.
//! The approximation changes *which* post-impact velocity the walker gets (the physics),
//! not the accounting: the balance must hold to integration accuracy for pulling and
//! pushing impacts alike. (The same holds for the heel strike, whose old stance foot gets
//! no impulse and whose new contact point ends at rest.) The test therefore also checks
//! that pulling knee impacts do occur in the steps it balances, and that no impact gains
//! energy (perfectly inelastic impacts cannot).
//!
//! Tolerance: 1e-8 relative to the energy moved in the step, scale = T_before +
//! |W_signed| plus the impact loss (V itself depends on the arbitrary origin and is no scale). The
//! integrator holds rtol = 1e-10 per step on q, q̇; the work quadrature rides on the same
//! 8th-order steps (no kinks: torques are constant between located switches, so u·rate is
//! smooth), and a step has ~30–100 integrator steps.

use biped_dynamics::Model;
use proptest::prelude::*;
use qpdw_control::{ControlVector, DisturbanceSchedule, StepResult, WalkingEpisode};

use super::common::{OMEGA0, THETA0, knee_free, walking_tau};

/// Balance residuals of every step of a walk, failed last step included.
/// Returns (worst relative residual, pulling knee impacts, steps checked, smallest
/// |W_signed|/scale, smallest impact_loss/scale).
fn balance(
    model: &Model,
    tau: ControlVector,
    steps: usize,
    disturbed: bool,
) -> (f64, usize, usize, f64, f64) {
    let sched = if disturbed {
        DisturbanceSchedule::on_steps([1])
    } else {
        DisturbanceSchedule::none()
    };
    let mut ep = WalkingEpisode::new(model.clone(), THETA0, OMEGA0)
        .unwrap()
        .with_disturbances(sched)
        .unwrap();
    let (mut worst, mut pulling, mut checked) = (0.0_f64, 0, 0);
    let (mut min_w, mut min_loss) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..steps {
        let before = ep.run().state;
        let e0 = before.energy(model);
        let t0 = model.kinetic_energy(&before.q, &before.qd);
        let (after, work, stats, failed) = match ep.step(tau).unwrap() {
            StepResult::Walked(s) => (s.record.state, s.record.work, s.record.stats, false),
            StepResult::Failed(f) => (f.state, f.work, f.stats, true),
        };
        let e1 = after.energy(model);
        assert!(
            stats.impact_loss >= 0.0,
            "an impact gained energy: {}",
            stats.impact_loss
        );
        let scale = t0 + work.joints_signed.abs() + stats.impact_loss;
        let residual = (e1 - e0) - (work.joints_signed - stats.impact_loss);
        worst = worst.max(residual.abs() / scale);
        min_w = min_w.min(work.joints_signed.abs() / scale);
        min_loss = min_loss.min(stats.impact_loss / scale);
        pulling += stats.pulling_knee_impacts;
        checked += 1;
        if failed {
            break;
        }
    }
    (worst, pulling, checked, min_w, min_loss)
}

#[test]
fn energy_balance_of_the_walking_controller() {
    let model = knee_free();
    let (worst, pulling, checked, min_w, min_loss) = balance(&model, walking_tau(), 20, true);
    assert_eq!(checked, 20);
    assert!(worst < 1e-8, "worst relative residual {worst:e}"); // observed: 2e-11
    // Both terms are large on every step (≥ 10 % of the scale), so a mis-accounted work
    // or impact loss could not hide under the tolerance.
    assert!(min_w > 0.1 && min_loss > 0.1, "{min_w} {min_loss}");
    // The balance covers impacts whose ground impulse would have had to pull.
    assert!(pulling >= 10, "only {pulling} pulling knee impacts");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Random τ in a range that walks at least one step.
    #[test]
    fn energy_balance_for_random_tau(
        amp in 0.4..1.5_f64,
        dur in 0.1..0.3_f64,
        flex in 0.0..2.0_f64,
        ext in 0.0..2.0_f64,
        disturbed in any::<bool>(),
    ) {
        let model = knee_free();
        let tau = ControlVector::new(amp, dur, flex, ext).unwrap();
        let (worst, _, checked, _, _) = balance(&model, tau, 6, disturbed);
        prop_assert!(checked >= 1);
        prop_assert!(worst < 1e-8, "worst relative residual {:e} over {} steps", worst, checked);
    }
}
