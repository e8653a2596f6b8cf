//! A quadrature whose integrand has kinks: the absolute work ∫|u·ω| dt of a constant
//! torque u on a unit rotor held by a spring, θ̈ = u − k·θ, from rest at θ = 0. Then
//! θ(t) = (u/k)(1 − cos √k t) and the rate ω = θ̇ changes sign every half period, so
//! ∫|u·ω| dt = |u|·(the total variation of θ): by hand, with √k = 2π (period 1 s), over
//! [0, 1.25] θ rises by 2u/k, falls by 2u/k and rises by u/k, so the work is 5u²/k.
//!
//! The power u·ω is a guard (either direction, grazing), as the walker's are: each kink
//! ends a segment, so the 8th-order steps integrate smooth pieces only, and an event
//! state's quadrature is integrated afresh up to the event (the interpolant of the
//! accepted step spans the kink after it). Without the guard the kinks sit inside steps
//! and the error is orders of magnitude larger (checked, so the test can fail).

use hybrid_ode::{
    Direction, Dop853, EventState, GuardSpec, HybridOde, StageSampled, StopCause, Tolerances,
};
use std::f64::consts::PI;

const U: f64 = 1.0;
const K: f64 = 4.0 * PI * PI;

/// State (θ, ω, W); the work W is a quadrature outside the error norm.
struct SpringRotor {
    /// Whether the power u·ω is a guard.
    kink_guard: bool,
}

impl HybridOde<3> for SpringRotor {
    fn rhs(&self, _t: f64, y: &[f64; 3], dy: &mut [f64; 3]) {
        dy[0] = y[1];
        dy[1] = U - K * y[0];
        dy[2] = (U * y[1]).abs();
    }
    fn num_guards(&self) -> usize {
        usize::from(self.kink_guard)
    }
    fn guard_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::grazing(Direction::Either)
    }
    fn guards(&self, _t: f64, y: &[f64; 3], out: &mut [f64]) {
        if self.kink_guard {
            out[0] = U * y[1];
        }
    }
    fn error_components(&self) -> usize {
        2
    }
    fn quadrature_rates(&self, _t: f64, y: &[f64; 3], out: &mut [f64; 3]) {
        out[2] = (U * y[1]).abs();
    }
}

impl StageSampled<3> for SpringRotor {}

/// W at t = 1.25 and the number of kink events, segment after segment.
fn work(kink_guard: bool, mode: EventState) -> (f64, usize) {
    let tol = Tolerances::default();
    let mut ig = Dop853::<3>::new(tol).unwrap().with_event_state(mode);
    let sys = SpringRotor { kink_guard };
    let (mut t, mut y, mut events) = (0.0, [0.0; 3], 0);
    loop {
        let end = ig.advance(&sys, t, &y, 1.25).unwrap();
        (t, y) = (end.t, end.y);
        match end.cause {
            StopCause::EndTime => return (y[2], events),
            StopCause::Guard(_) => events += 1,
        }
    }
}

#[test]
fn absolute_work_over_rate_reversals_matches_the_closed_form() {
    let exact = 5.0 * U * U / K;
    for mode in [EventState::Interpolant, EventState::Restep] {
        let (w, events) = work(true, mode);
        // Two reversals (t = 0.5, 1); the start at ω = 0 is not one.
        assert_eq!(events, 2, "{mode:?}");
        // rtol 1e-10 per step on θ, ω (about 60 steps): W follows θ's global error,
        // 1e-9 relative; the bound is the walker's 1e-8 (model §6).
        assert!(
            ((w - exact) / exact).abs() < 1e-8,
            "{mode:?}: W = {w}, exact {exact}"
        );
    }
    // The kinks inside steps: the error the guard removes.
    let (w, _) = work(false, EventState::Interpolant);
    assert!(((w - exact) / exact).abs() > 1e-6, "W = {w}, exact {exact}");
}
