//! Hybrid systems with closed-form answers, driven the way a simulator drives the
//! integrator: advance to a guard, apply a reset map, advance again.
//!
//! - a bouncing ball with restitution e: bounce times form a geometric series;
//! - a pendulum released against a wall at the vertical: each swing to the wall takes a
//!   quarter of the nonlinear period, 4·K(k)·√(l/g) / 4, with K the complete elliptic
//!   integral (computed independently here by the arithmetic-geometric mean).

use approx::assert_abs_diff_eq;
use hybrid_ode::{
    Direction, Dop853, EventState, GuardSpec, HybridOde, StageSampled, StopCause, Tolerances,
};

const G: f64 = 9.81;

/// Ball of height z and velocity v falling under gravity; the guard is the height.
struct BouncingBall;

impl HybridOde<2> for BouncingBall {
    fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = y[1];
        dy[1] = -G;
    }
    fn num_guards(&self) -> usize {
        1
    }
    fn guard_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::new(Direction::Falling)
    }
    fn guards(&self, _t: f64, y: &[f64; 2], out: &mut [f64]) {
        out[0] = y[0];
    }
}

impl StageSampled<2> for BouncingBall {}

/// Bounce times of a ball dropped from rest at height h with restitution e:
/// t_1 = √(2h/g), then each flight lasts 2·e^k·v_1/g with v_1 = g·t_1.
fn bounce_times(h: f64, e: f64, n: usize) -> Vec<f64> {
    let t1 = (2.0 * h / G).sqrt();
    let v1 = G * t1;
    let mut out = vec![t1];
    for k in 1..n {
        let last = out[k - 1];
        out.push(last + 2.0 * e.powi(k as i32) * v1 / G);
    }
    out
}

#[test]
fn bouncing_ball_bounces_at_the_geometric_series() {
    let (h, e) = (1.0, 0.8);
    let expected = bounce_times(h, e, 8);
    let mut ig = Dop853::<2>::new(Tolerances::default()).unwrap();
    let (mut t, mut y) = (0.0, [h, 0.0]);
    for (k, t_exact) in expected.iter().enumerate() {
        let end = ig.advance(&BouncingBall, t, &y, 100.0).unwrap();
        assert_eq!(end.cause, StopCause::Guard(0), "bounce {k}");
        // Quadratic flights are integrated exactly; each location is good to ~1e-15 s
        // and the errors add (and are scaled by e < 1) over 8 bounces: 1e-12 s.
        assert_abs_diff_eq!(end.t, *t_exact, epsilon = 1e-12);
        // The returned state is on the far side (z ≤ 0), at the guard to 1e-12 m.
        assert!(end.y[0] <= 0.0 && end.y[0] > -1e-12, "z = {}", end.y[0]);
        // Reset map: the velocity reverses and shrinks by e.
        (t, y) = (end.t, [end.y[0], -e * end.y[1]]);
    }
}

#[test]
fn bouncing_ball_restarted_on_the_far_side_does_not_refire() {
    // Without a reset the ball is below ground at the restart: the guard must wait until
    // it has come back to the near side, which never happens, so the segment runs out.
    let mut ig = Dop853::<2>::new(Tolerances::default()).unwrap();
    let first = ig.advance(&BouncingBall, 0.0, &[1.0, 0.0], 10.0).unwrap();
    let again = ig.advance(&BouncingBall, first.t, &first.y, 2.0).unwrap();
    assert_eq!(again.cause, StopCause::EndTime);
    assert_eq!(again.t, 2.0);
}

/// Pendulum of length l: φ'' = −(g/l)·sin φ. The wall is at φ = 0 (the vertical),
/// reached from φ > 0; the guard is φ itself.
struct PendulumWithWall {
    length: f64,
}

impl HybridOde<2> for PendulumWithWall {
    fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = y[1];
        dy[1] = -(G / self.length) * y[0].sin();
    }
    fn num_guards(&self) -> usize {
        1
    }
    fn guard_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::new(Direction::Falling)
    }
    fn guards(&self, _t: f64, y: &[f64; 2], out: &mut [f64]) {
        out[0] = y[0];
    }
}

impl StageSampled<2> for PendulumWithWall {}

/// Complete elliptic integral of the first kind K(k) = π / (2·AGM(1, √(1 − k²))).
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0_f64, (1.0 - k * k).sqrt());
    for _ in 0..40 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        (a, b) = (an, bn);
    }
    std::f64::consts::PI / (2.0 * a)
}

/// Time for a pendulum released at rest from φ0 to reach the vertical: a quarter of
/// the nonlinear period, K(sin(φ0/2))·√(l/g).
fn quarter_period(length: f64, phi0: f64) -> f64 {
    elliptic_k((0.5 * phi0).sin()) * (length / G).sqrt()
}

#[test]
fn pendulum_reaches_the_wall_after_a_nonlinear_quarter_period() {
    let sys = PendulumWithWall { length: 0.7 };
    let mut ig = Dop853::<2>::new(Tolerances::default()).unwrap();
    for phi0 in [0.1, 0.8, 1.5, 2.5] {
        let end = ig.advance(&sys, 0.0, &[phi0, 0.0], 10.0).unwrap();
        assert_eq!(end.cause, StopCause::Guard(0));
        // rtol 1e-10 over about one time unit of smooth motion: the located time is good
        // to a few 1e-11 s; energy conservation fixes the speed at the wall.
        assert_abs_diff_eq!(end.t, quarter_period(sys.length, phi0), epsilon = 1e-9);
        let speed = (2.0 * G / sys.length * (1.0 - phi0.cos())).sqrt();
        assert_abs_diff_eq!(end.y[1], -speed, epsilon = 1e-8 * speed.max(1.0));
    }
}

#[test]
fn pendulum_bouncing_elastically_on_the_wall_keeps_its_period() {
    // Elastic wall (φ̇ → −φ̇): every flight wall → turning point → wall lasts two
    // quarter periods. Ten bounces accumulate ten location errors.
    let sys = PendulumWithWall { length: 0.5 };
    let phi0 = 1.0;
    let quarter = quarter_period(sys.length, phi0);
    let mut ig = Dop853::<2>::new(Tolerances::default()).unwrap();
    let (mut t, mut y) = (0.0, [phi0, 0.0]);
    for k in 0..10 {
        let end = ig.advance(&sys, t, &y, 100.0).unwrap();
        assert_eq!(end.cause, StopCause::Guard(0), "bounce {k}");
        let expected = quarter * (1.0 + 2.0 * k as f64);
        assert_abs_diff_eq!(end.t, expected, epsilon = 1e-8);
        (t, y) = (end.t, [end.y[0], -end.y[1]]);
    }
}

#[test]
fn interpolated_event_states_keep_the_event_accuracy_at_fewer_evaluations() {
    // The same ten elastic bounces with the event state taken from the dense output
    // instead of a re-step: the wall is still located to |φ| ≤ 1e-12 on its far side,
    // the times keep their closed form (same 1e-8 budget as above), the states agree
    // with the re-stepped ones to the tolerances' order (rtol 1e-10 over ten flights:
    // 1e-9), and no event re-step is taken.
    let sys = PendulumWithWall { length: 0.5 };
    let phi0 = 1.0;
    let quarter = quarter_period(sys.length, phi0);
    let run = |mode: EventState| {
        let mut ig = Dop853::<2>::new(Tolerances::default())
            .unwrap()
            .with_event_state(mode);
        assert_eq!(ig.event_state_mode(), mode);
        let (mut t, mut y) = (0.0, [phi0, 0.0]);
        let mut ends = Vec::new();
        for _ in 0..10 {
            let end = ig.advance(&sys, t, &y, 100.0).unwrap();
            assert_eq!(end.cause, StopCause::Guard(0));
            ends.push(end);
            (t, y) = (end.t, [end.y[0], -end.y[1]]);
        }
        (ends, ig.stats())
    };
    let (stepped, stepped_stats) = run(EventState::Restep);
    let (interpolated, stats) = run(EventState::Interpolant);
    for (k, (a, b)) in stepped.iter().zip(&interpolated).enumerate() {
        assert!(
            b.y[0] <= 0.0 && b.y[0] > -1e-12,
            "bounce {k}: φ = {}",
            b.y[0]
        );
        assert_abs_diff_eq!(b.t, quarter * (1.0 + 2.0 * k as f64), epsilon = 1e-8);
        assert_abs_diff_eq!(b.t, a.t, epsilon = 1e-9);
        assert_abs_diff_eq!(b.y[1], a.y[1], epsilon = 1e-9);
    }
    assert_eq!(stats.event_steps, 0);
    assert!(stepped_stats.event_steps >= 10);
    assert!(stats.rhs_evals < stepped_stats.rhs_evals);
}

/// x = cos t (x'' = −x) with the guard x + 1 − 1e-8, which dips to −1e-8 around t = π
/// for about 2.8e-4 s. The guard is one the system can only give with its right-hand
/// side (as a biped's ground force needs the dynamics solve): `grazing_guards` leaves
/// it alone, and `rhs_sampled` writes it when `stage_sampled` is set.
struct CosineWithCostlyGuard {
    stage_sampled: bool,
}

impl HybridOde<2> for CosineWithCostlyGuard {
    fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
    fn num_guards(&self) -> usize {
        1
    }
    fn guard_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::grazing(Direction::Falling)
    }
    fn guards(&self, _t: f64, y: &[f64; 2], out: &mut [f64]) {
        out[0] = y[0] + 1.0 - 1e-8;
    }
    fn grazing_guards(&self, _t: f64, _y: &[f64; 2], _out: &mut [f64]) {}
}

impl StageSampled<2> for CosineWithCostlyGuard {
    fn stage_sampled_guards(&self) -> u64 {
        u64::from(self.stage_sampled)
    }
    fn rhs_sampled(&self, t: f64, y: &[f64; 2], dy: &mut [f64; 2], samples: &mut [f64]) {
        self.rhs(t, y, dy);
        self.guards(t, y, samples);
    }
}

#[test]
fn a_dip_of_a_stage_sampled_guard_within_one_step_is_caught() {
    let tol = Tolerances {
        h_max: f64::INFINITY,
        rtol: 1e-12,
        atol: 1e-14,
        ..Tolerances::default()
    };
    let run = |stage_sampled| {
        let mut ig = Dop853::<2>::new(tol).unwrap();
        let sys = CosineWithCostlyGuard { stage_sampled };
        let mut widest = 0.0f64;
        let end = ig
            .advance_observed(&sys, 0.0, &[1.0, 0.0], 4.0, |d| {
                widest = widest.max(d.step_size())
            })
            .unwrap();
        (end, widest)
    };
    // Without any sampling of the guard inside a step the dip is stepped over: the
    // steps are far wider than the dip.
    let (missed, widest) = run(false);
    assert_eq!(missed.cause, StopCause::EndTime);
    assert!(widest > 100.0 * 2.8e-4, "widest step {widest}");
    // Screened on the stage samples it is caught, at the closed-form crossing
    // 1 − cos δ = 1e-8 (time error ≈ solution error 1e-12 / slope 1.4e-4, as for the
    // Hermite-screened guard of the integrator tests).
    let (end, _) = run(true);
    assert_eq!(end.cause, StopCause::Guard(0));
    let delta = 2.0 * (5e-9f64).sqrt().asin();
    assert_abs_diff_eq!(end.t, std::f64::consts::PI - delta, epsilon = 1e-7);
    assert!(end.y[0] + 1.0 - 1e-8 <= 0.0, "far side");
}
