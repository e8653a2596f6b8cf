//! Integration tests: integrator.
//!
//! The hand-written DOP853 of `hybrid-ode`, on problems with exact
//! answers: order and accuracy, dense output, directed event location, grazing, error
//! paths, warm start. Tolerances are justified next to each assertion.

use approx::{assert_abs_diff_eq, assert_relative_eq};
use hybrid_ode::*;
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

/// An ODE built from closures: `f` is the right-hand side, `g` the guard vector.
struct Ode<F, G> {
    f: F,
    g: G,
    specs: Vec<GuardSpec>,
}

impl<const N: usize, F, G> HybridOde<N> for Ode<F, G>
where
    F: Fn(f64, &[f64; N], &mut [f64; N]),
    G: Fn(f64, &[f64; N], &mut [f64]),
{
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        (self.f)(t, y, dy)
    }
    fn num_guards(&self) -> usize {
        self.specs.len()
    }
    fn guard_spec(&self, i: usize) -> GuardSpec {
        self.specs[i]
    }
    fn guards(&self, t: f64, y: &[f64; N], out: &mut [f64]) {
        (self.g)(t, y, out)
    }
}

impl<const N: usize, F, G> StageSampled<N> for Ode<F, G>
where
    F: Fn(f64, &[f64; N], &mut [f64; N]),
    G: Fn(f64, &[f64; N], &mut [f64]),
{
}

fn no_guards<const N: usize>(_: f64, _: &[f64; N], _: &mut [f64]) {}

/// Harmonic oscillator x'' = -x; with x(0) = 1, v(0) = 0: x = cos t, v = -sin t.
fn oscillator(dy: &mut [f64; 2], y: &[f64; 2]) {
    dy[0] = y[1];
    dy[1] = -y[0];
}

fn integrator<const N: usize>() -> Dop853<N> {
    Dop853::new(Tolerances::default()).unwrap()
}

fn tol_with(f: impl FnOnce(&mut Tolerances)) -> Tolerances {
    let mut t = Tolerances::default();
    f(&mut t);
    t
}

// ---------------------------------------------------------------- order / accuracy

#[test]
fn exponential_growth_matches_exp() {
    let sys = Ode {
        f: |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = y[0],
        g: no_guards::<1>,
        specs: vec![],
    };
    let mut ig = integrator::<1>();
    let end = ig.advance(&sys, 0.0, &[1.0], 1.0).unwrap();
    assert_eq!(end.cause, StopCause::EndTime);
    assert_eq!(end.t, 1.0, "must stop exactly at t_end");
    let rel = (end.y[0] - 1f64.exp()).abs() / 1f64.exp();
    println!("exp: relative error {rel:.3e}, stats {:?}", ig.stats());
    // rtol 1e-10 per step, ~20 steps (h_max = 0.05): global error well below 1e-8.
    assert_relative_eq!(end.y[0], 1f64.exp(), max_relative = 1e-8);
}

#[test]
fn harmonic_oscillator_ten_periods() {
    let sys = Ode {
        f: |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| oscillator(dy, y),
        g: no_guards::<2>,
        specs: vec![],
    };
    let mut ig = integrator::<2>();
    let t_end = 20.0 * PI;
    let end = ig.advance(&sys, 0.0, &[1.0, 0.0], t_end).unwrap();
    let err = (end.y[0] - t_end.cos()).hypot(end.y[1] + t_end.sin());
    println!(
        "oscillator 10 periods: error {err:.3e}, stats {:?}",
        ig.stats()
    );
    // Amplitude 1, rtol 1e-10 on ~1260 steps: the error stays ≤ 1e-8.
    assert_abs_diff_eq!(end.y[0], t_end.cos(), epsilon = 1e-8);
    assert_abs_diff_eq!(end.y[1], -t_end.sin(), epsilon = 1e-8);
}

#[test]
fn harmonic_oscillator_one_period_cost() {
    let sys = Ode {
        f: |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| oscillator(dy, y),
        g: no_guards::<2>,
        specs: vec![],
    };
    let mut ig = integrator::<2>();
    let end = ig.advance(&sys, 0.0, &[1.0, 0.0], 2.0 * PI).unwrap();
    let s = ig.stats();
    println!("oscillator one period, default tolerances: {s:?}");
    // h_max = 0.05 caps the step: 2π/0.05 ≈ 126 steps of 12 evaluations, plus the
    // start-up (HINIT and a few growing steps). No rejections expected.
    assert!(s.accepted_steps >= 126 && s.accepted_steps <= 140, "{s:?}");
    assert_eq!(
        s.rhs_evals,
        12 * s.accepted_steps + 12 * s.rejected_steps + 2
    );
    assert_abs_diff_eq!(end.y[0], 1.0, epsilon = 1e-9);

    // Without the h_max cap the step size is set by the tolerance alone.
    let mut ig = Dop853::new(tol_with(|t| t.h_max = f64::INFINITY)).unwrap();
    let end = ig.advance(&sys, 0.0, &[1.0, 0.0], 2.0 * PI).unwrap();
    println!("oscillator one period, h_max = inf: {:?}", ig.stats());
    assert!(ig.stats().accepted_steps < 40, "{:?}", ig.stats());
    assert_abs_diff_eq!(end.y[0], 1.0, epsilon = 1e-9);
}

/// Restricted three-body problem (Hairer–Nørsett–Wanner I, §II.0, eq. (0.1)).
const ARENSTORF_MU: f64 = 0.012277471;
#[allow(clippy::excessive_precision)] // value as published (HNW I, §II.0)
const ARENSTORF_PERIOD: f64 = 17.0652165601579625588917206249;
#[allow(clippy::excessive_precision)] // value as published (HNW I, §II.0)
const ARENSTORF_Y0: [f64; 4] = [0.994, 0.0, 0.0, -2.00158510637908252240537862224];

fn arenstorf(y: &[f64; 4], dy: &mut [f64; 4]) {
    let mu = ARENSTORF_MU;
    let mp = 1.0 - mu;
    let d1 = ((y[0] + mu).powi(2) + y[1].powi(2)).powf(1.5);
    let d2 = ((y[0] - mp).powi(2) + y[1].powi(2)).powf(1.5);
    dy[0] = y[2];
    dy[1] = y[3];
    dy[2] = y[0] + 2.0 * y[3] - mp * (y[0] + mu) / d1 - mu * (y[0] - mp) / d2;
    dy[3] = y[1] - 2.0 * y[2] - mp * y[1] / d1 - mu * y[1] / d2;
}

#[test]
fn arenstorf_orbit_closes() {
    let sys = Ode {
        f: |_t: f64, y: &[f64; 4], dy: &mut [f64; 4]| arenstorf(y, dy),
        g: no_guards::<4>,
        specs: vec![],
    };
    let tol = tol_with(|t| {
        t.rtol = 1e-12;
        t.atol = 1e-12;
        t.h_max = f64::INFINITY;
    });
    let mut ig = Dop853::new(tol).unwrap();
    let end = ig
        .advance(&sys, 0.0, &ARENSTORF_Y0, ARENSTORF_PERIOD)
        .unwrap();
    let dpos = (end.y[0] - ARENSTORF_Y0[0]).hypot(end.y[1] - ARENSTORF_Y0[1]);
    let dvel = (end.y[2] - ARENSTORF_Y0[2]).hypot(end.y[3] - ARENSTORF_Y0[3]);
    println!(
        "Arenstorf: |Δpos| {dpos:.3e}, |Δvel| {dvel:.3e}, stats {:?}",
        ig.stats()
    );
    // The orbit passes close to the Moon; at rtol 1e-12 DOP853 closes it to ~1e-7
    // (Hairer's table: ~1e-6 or better at this tolerance).
    assert!(dpos <= 1e-6, "position error {dpos}");
    assert!(dvel <= 1e-5, "velocity error {dvel}");
}

#[test]
fn fixed_step_convergence_is_eighth_order() {
    // y = cos t over [0, 10] with 8, 16, 32, 64 equal steps: the global error of an
    // order-8 method falls by 2^8 = 256 per halving (asserted ≥ 2^7, the brief's
    // margin for pre-asymptotic effects).
    let sys = Ode {
        f: |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| oscillator(dy, y),
        g: no_guards::<2>,
        specs: vec![],
    };
    let mut ig = integrator::<2>();
    let t_end = 10.0;
    let errs: Vec<f64> = [8usize, 16, 32, 64]
        .iter()
        .map(|&n| {
            let y = ig.advance_fixed(&sys, 0.0, &[1.0, 0.0], t_end, n).unwrap();
            (y[0] - t_end.cos()).hypot(y[1] + t_end.sin())
        })
        .collect();
    let ratios: Vec<f64> = errs.windows(2).map(|w| w[0] / w[1]).collect();
    println!("fixed-step errors {errs:?}, ratios {ratios:.1?}");
    for (i, r) in ratios.iter().enumerate() {
        assert!(
            *r >= 128.0,
            "halving #{i}: error ratio {r} < 2^7 (errors {errs:?})"
        );
    }
    assert!(
        errs[3] > 1e-15,
        "still above roundoff, so the ratio is meaningful"
    );
}

// ---------------------------------------------------------------- dense output

#[test]
fn dense_output_of_sine_is_accurate_inside_steps() {
    // y' = cos t, y(0) = 0: y = sin t. Large steps (h_max = ∞) stress the interpolant.
    let sys = Ode {
        f: |t: f64, _y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = t.cos(),
        g: no_guards::<1>,
        specs: vec![],
    };
    let mut ig = Dop853::new(tol_with(|t| t.h_max = f64::INFINITY)).unwrap();
    let mut max_err = 0.0f64;
    let mut steps = 0;
    let mut max_h = 0.0f64;
    let mut prev_end = 0.0;
    let end = ig
        .advance_observed(&sys, 0.0, &[0.0], 10.0, |d: &DenseStep<1>| {
            assert_eq!(d.t_start(), prev_end, "dense steps tile the interval");
            prev_end = d.t_end();
            steps += 1;
            max_h = max_h.max(d.t_end() - d.t_start());
            for j in 0..=50 {
                let t = d.t_start() + (d.t_end() - d.t_start()) * j as f64 / 50.0;
                max_err = max_err.max((d.eval(t)[0] - t.sin()).abs());
                assert_eq!(d.eval(t)[0], d.eval_component(0, t));
            }
        })
        .unwrap();
    assert_eq!(prev_end, 10.0);
    println!("dense sin: max error {max_err:.3e} over {steps} steps (largest h {max_h:.3})");
    assert_eq!(end.t, 10.0);
    assert!(
        max_h > 0.3,
        "steps must be large for the test to mean something"
    );
    // 7th-order interpolant at rtol 1e-10: ≤ 1e-10 everywhere inside the steps.
    assert!(max_err <= 1e-10, "dense error {max_err}");
}

// ---------------------------------------------------------------- events

const G: f64 = 9.81;

#[allow(clippy::type_complexity)] // closure-typed test helper
fn falling_ball() -> Ode<impl Fn(f64, &[f64; 2], &mut [f64; 2]), impl Fn(f64, &[f64; 2], &mut [f64])>
{
    Ode {
        f: |_t: f64, _y: &[f64; 2], dy: &mut [f64; 2]| {
            dy[0] = _y[1];
            dy[1] = -G;
        },
        g: |_t: f64, y: &[f64; 2], out: &mut [f64]| out[0] = y[0],
        specs: vec![GuardSpec::new(Direction::Falling)],
    }
}

#[test]
fn falling_ball_hits_ground_at_sqrt_2h_over_g() {
    let sys = falling_ball();
    let mut ig = integrator::<2>();
    let end = ig.advance(&sys, 0.0, &[1.0, 0.0], 10.0).unwrap();
    let t_exact = (2.0 / G).sqrt();
    println!(
        "ball: t error {:.3e}, z = {:.3e}",
        end.t - t_exact,
        end.y[0]
    );
    assert_eq!(end.cause, StopCause::Guard(0));
    assert_eq!(end.fired, 1);
    // The solution is a quadratic, integrated exactly; the root is located to
    // 4·ε·max(1, t) ≈ 1e-15, so 1e-12 leaves margin for rounding in z(t).
    assert_abs_diff_eq!(end.t, t_exact, epsilon = 1e-12);
    assert!(
        end.y[0] <= 0.0,
        "returned state must be on the far side: z = {}",
        end.y[0]
    );
    assert_abs_diff_eq!(end.y[0], 0.0, epsilon = 1e-13);
    assert_abs_diff_eq!(end.y[1], -G * t_exact, epsilon = 1e-11);
}

#[test]
fn restart_from_event_state_does_not_refire() {
    // Ball hits z = 0, no reset applied: restarting from (t*, y*) with z ≤ 0 must not
    // fire again (rule: a guard on the far side at the start waits to come back).
    let sys = falling_ball();
    let mut ig = integrator::<2>();
    let first = ig.advance(&sys, 0.0, &[1.0, 0.0], 10.0).unwrap();
    let again = ig.advance(&sys, first.t, &first.y, first.t + 1.0).unwrap();
    assert_eq!(again.cause, StopCause::EndTime);
    assert_eq!(again.fired, 0);
    // With an elastic bounce (v → -v) the ball comes back and hits again at 3·t*.
    let bounced = [first.y[0], -first.y[1]];
    let second = ig.advance(&sys, first.t, &bounced, 10.0).unwrap();
    assert_eq!(second.cause, StopCause::Guard(0));
    // The bounce starts at z ≈ -1e-16 (far side): the guard only fires after rising
    // through zero and falling again. Error budget: first event 1e-15 amplified by the
    // reflected motion, plus the second location; 1e-11.
    assert_abs_diff_eq!(second.t, 3.0 * (2.0 / G).sqrt(), epsilon = 1e-11);
}

/// x = cos t with guards given by `g(x)`.
#[allow(clippy::type_complexity)] // closure-typed test helper
fn cosine_with(
    guards: Vec<GuardSpec>,
    g: impl Fn(f64, &[f64; 2], &mut [f64]),
) -> Ode<impl Fn(f64, &[f64; 2], &mut [f64; 2]), impl Fn(f64, &[f64; 2], &mut [f64])> {
    Ode {
        f: |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| oscillator(dy, y),
        g,
        specs: guards,
    }
}

#[test]
fn cosine_falling_zero_at_half_pi_and_rising_does_not_fire_there() {
    let x = |_t: f64, y: &[f64; 2], out: &mut [f64]| out[0] = y[0];
    let mut ig = integrator::<2>();

    let falling = cosine_with(vec![GuardSpec::new(Direction::Falling)], x);
    let end = ig.advance(&falling, 0.0, &[1.0, 0.0], 10.0).unwrap();
    println!(
        "cos falling: t - π/2 = {:.3e}, x = {:.3e}",
        end.t - FRAC_PI_2,
        end.y[0]
    );
    assert_eq!(end.cause, StopCause::Guard(0));
    // Event time error = solution error (≤ ~1e-10 at rtol 1e-10) / |slope| (= 1).
    assert_abs_diff_eq!(end.t, FRAC_PI_2, epsilon = 1e-10);
    assert!(end.y[0] <= 0.0, "far side: x = {}", end.y[0]);

    ig.reset_step_size();
    let rising = cosine_with(vec![GuardSpec::new(Direction::Rising)], x);
    let end = ig.advance(&rising, 0.0, &[1.0, 0.0], 10.0).unwrap();
    assert_eq!(end.cause, StopCause::Guard(0));
    // Not at π/2: the first rising zero of cos is 3π/2.
    assert_abs_diff_eq!(end.t, 3.0 * FRAC_PI_2, epsilon = 1e-9);
    assert!(end.y[0] >= 0.0, "far side for rising: x = {}", end.y[0]);

    // Restarting the falling guard from its event state: next crossing at 5π/2.
    let first = ig.advance(&falling, 0.0, &[1.0, 0.0], 10.0).unwrap();
    let next = ig.advance(&falling, first.t, &first.y, 10.0).unwrap();
    assert_eq!(next.cause, StopCause::Guard(0));
    assert_abs_diff_eq!(next.t, 5.0 * FRAC_PI_2, epsilon = 1e-9);
}

#[test]
fn either_guard_fires_both_ways_with_state_on_crossed_side() {
    let sys = cosine_with(vec![GuardSpec::new(Direction::Either)], |_t, y, out| {
        out[0] = y[0]
    });
    let mut ig = integrator::<2>();
    let mut t = 0.0;
    let mut y = [1.0, 0.0];
    for n in 0..4 {
        let end = ig.advance(&sys, t, &y, 100.0).unwrap();
        assert_eq!(end.cause, StopCause::Guard(0));
        let exact = FRAC_PI_2 + n as f64 * PI;
        // Error grows slowly with the number of restarts; 1e-9 covers four zeros.
        assert_abs_diff_eq!(end.t, exact, epsilon = 1e-9);
        if n % 2 == 0 {
            assert!(
                end.y[0] <= 0.0,
                "falling crossing → x ≤ 0, got {}",
                end.y[0]
            );
        } else {
            assert!(end.y[0] >= 0.0, "rising crossing → x ≥ 0, got {}", end.y[0]);
        }
        t = end.t;
        y = end.y;
    }
}

#[test]
fn simultaneous_identical_guards_both_fire_lowest_index_is_cause() {
    let specs = vec![
        GuardSpec::new(Direction::Rising), // never fires before 3π/2
        GuardSpec::new(Direction::Falling),
        GuardSpec::new(Direction::Falling),
    ];
    let sys = cosine_with(specs, |_t, y, out| {
        out[0] = y[0];
        out[1] = y[0];
        out[2] = y[0];
    });
    let mut ig = integrator::<2>();
    let end = ig.advance(&sys, 0.0, &[1.0, 0.0], 10.0).unwrap();
    assert_eq!(end.cause, StopCause::Guard(1));
    assert_eq!(end.fired, 0b110);
    assert!(end.has_fired(1) && end.has_fired(2) && !end.has_fired(0));
    assert!(end.y[0] <= 0.0);
}

#[test]
fn guards_within_window_fire_together_outside_do_not() {
    // g = x + c crosses at π/2 + c (slope −1): offsets are exact between guards because
    // they are evaluated on the same trajectory, whatever the solution error.
    let run = |offsets: [f64; 2]| {
        let specs = vec![GuardSpec::new(Direction::Falling); 2];
        let sys = cosine_with(specs, move |_t, y, out| {
            out[0] = y[0] + offsets[0];
            out[1] = y[0] + offsets[1];
        });
        let mut ig = integrator::<2>();
        let end = ig.advance(&sys, 0.0, &[1.0, 0.0], 10.0).unwrap();
        (end, [end.y[0] + offsets[0], end.y[0] + offsets[1]])
    };
    // Guard 1 crosses 1e-13 s after guard 0: inside the 1e-12 s window → both fire,
    // and both are on their far side at the returned state.
    let (end, g) = run([0.0, 1e-13]);
    assert_eq!(end.cause, StopCause::Guard(0));
    assert_eq!(end.fired, 0b11);
    assert!(g[0] <= 0.0 && g[1] <= 0.0, "{g:?}");
    // Same, index order reversed: the earliest (now index 1) is the cause.
    let (end, g) = run([1e-13, 0.0]);
    assert_eq!(end.cause, StopCause::Guard(1));
    assert_eq!(end.fired, 0b11);
    assert!(g[0] <= 0.0 && g[1] <= 0.0, "{g:?}");
    // 1e-11 s apart: outside the window → only the earlier one.
    let (end, g) = run([0.0, 1e-11]);
    assert_eq!(end.cause, StopCause::Guard(0));
    assert_eq!(end.fired, 0b01);
    assert!(g[0] <= 0.0 && g[1] > 0.0, "{g:?}");
    // Guard 1 1e-11 s *earlier*: it alone fires.
    let (end, _) = run([0.0, -1e-11]);
    assert_eq!((end.cause, end.fired), (StopCause::Guard(1), 0b10));
    // Different slopes, same zero: x and 1.001·x.
    let specs = vec![GuardSpec::new(Direction::Falling); 2];
    let sys = cosine_with(specs, |_t, y, out| {
        out[0] = y[0] * (1.0 + 1e-3);
        out[1] = y[0];
    });
    let end = integrator::<2>()
        .advance(&sys, 0.0, &[1.0, 0.0], 10.0)
        .unwrap();
    assert_eq!((end.cause, end.fired), (StopCause::Guard(0), 0b11));
}

#[test]
fn earliest_of_two_guards_wins() {
    // Guard 0: x + 0.5 falls through zero at 2π/3; guard 1: x − 0.5 at π/3.
    let specs = vec![
        GuardSpec::new(Direction::Falling),
        GuardSpec::new(Direction::Falling),
    ];
    let sys = cosine_with(specs, |_t, y, out| {
        out[0] = y[0] + 0.5;
        out[1] = y[0] - 0.5;
    });
    let mut ig = Dop853::new(tol_with(|t| t.h_max = f64::INFINITY)).unwrap();
    let end = ig.advance(&sys, 0.0, &[1.0, 0.0], 10.0).unwrap();
    assert_eq!(end.cause, StopCause::Guard(1));
    assert_eq!(end.fired, 0b10);
    // |slope| = sin(π/3) ≈ 0.87: time error ≈ solution error / 0.87.
    assert_abs_diff_eq!(end.t, PI / 3.0, epsilon = 1e-9);
    // Continue: guard 0 next (guard 1 is on its far side and must not re-fire).
    let next = ig.advance(&sys, end.t, &end.y, 10.0).unwrap();
    assert_eq!(next.cause, StopCause::Guard(0));
    assert_abs_diff_eq!(next.t, 2.0 * PI / 3.0, epsilon = 1e-9);
}

#[test]
fn guard_exactly_zero_at_start_does_not_fire_until_it_returns() {
    // g = x − 1 is 0 at t = 0 and then negative until t = 2π: never on the near side,
    // so a falling guard never fires; a rising one fires at... never either (it touches
    // 0 from below at 2π: g(2π) = 0 counts as a rising crossing onto the far side).
    let falling = cosine_with(vec![GuardSpec::new(Direction::Falling)], |_t, y, out| {
        out[0] = y[0] - 1.0
    });
    let mut ig = integrator::<2>();
    let end = ig.advance(&falling, 0.0, &[1.0, 0.0], 3.0).unwrap();
    assert_eq!(end.cause, StopCause::EndTime);
    // g = sin-like: v = -sin t is 0 at t = 0 and falls; Falling must not fire at t0.
    let v = cosine_with(vec![GuardSpec::new(Direction::Falling)], |_t, y, out| {
        out[0] = y[1]
    });
    let end = ig.advance(&v, 0.0, &[1.0, 0.0], 4.0).unwrap();
    assert_eq!(
        end.cause,
        StopCause::EndTime,
        "v starts at 0 and only returns at π (rising)"
    );
    let end = ig.advance(&v, 0.0, &[1.0, 0.0], 7.0).unwrap();
    assert_eq!(end.cause, StopCause::Guard(0));
    assert_abs_diff_eq!(end.t, 2.0 * PI, epsilon = 1e-9);
}

// ---------------------------------------------------------------- grazing

/// z'' = 2 with z(0) = 0.25 + depth_offset, z'(0) = -1: z = (t − 0.5)² + offset,
/// integrated exactly (polynomial), so the step size is limited only by h_max.
#[allow(clippy::type_complexity)] // closure-typed test helper
fn parabola(
    offset: f64,
    grazing: bool,
) -> (
    Ode<impl Fn(f64, &[f64; 2], &mut [f64; 2]), impl Fn(f64, &[f64; 2], &mut [f64])>,
    [f64; 2],
) {
    let sys = Ode {
        f: |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| {
            dy[0] = y[1];
            dy[1] = 2.0;
        },
        g: |_t: f64, y: &[f64; 2], out: &mut [f64]| out[0] = y[0],
        specs: vec![GuardSpec {
            direction: Direction::Falling,
            grazing,
        }],
    };
    (sys, [0.25 + offset, -1.0])
}

#[test]
fn grazing_dip_within_one_step_is_caught() {
    // z dips to -1e-8 for 2e-4 s around t = 0.5; crossing at 0.5 − 1e-4.
    let (sys, y0) = parabola(-1e-8, true);
    let mut ig = Dop853::new(tol_with(|t| t.h_max = 10.0)).unwrap();
    let mut last_step = (0.0, 0.0);
    let mut last_end = 0.0;
    let end = ig
        .advance_observed(&sys, 0.0, &y0, 1.0, |d: &DenseStep<2>| {
            last_step = (d.t_start(), d.t_start() + d.step_size());
            last_end = d.t_end();
        })
        .unwrap();
    assert_eq!(last_end, end.t, "the last interpolant stops at the event");
    println!(
        "grazing: t error {:.3e}, step {last_step:?}",
        end.t - (0.5 - 1e-4)
    );
    assert_eq!(end.cause, StopCause::Guard(0));
    // The step that found it covers the whole dip: endpoint signs could not show it.
    assert!(
        last_step.0 < 0.5 - 1e-4 && last_step.1 > 0.5 + 1e-4,
        "{last_step:?}"
    );
    // Exact polynomial solution; root of (t-0.5)² = 1e-8 located to ~1e-15 in t, but
    // z is computed as a difference of O(0.25) terms (rounding 6e-17) over a slope of
    // 2e-4, so the time is good to ~1e-12.
    assert_abs_diff_eq!(end.t, 0.5 - 1e-4, epsilon = 1e-11);
    assert!(end.y[0] <= 0.0, "far side: z = {}", end.y[0]);
}

#[test]
fn guard_starting_at_zero_that_returns_within_first_step() {
    // z = 0.5 t − t²: z(0) = 0 exactly, positive until t = 0.5, then negative. A warm
    // start makes the very first step cover [0, 1]. The endpoint rule cannot fire (z(0) is
    // not > 0); grazing sampling sees the excursion to the near side and the crossing.
    let dynamics = |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| {
        dy[0] = y[1];
        dy[1] = -2.0;
    };
    let warm_up = Ode {
        f: dynamics,
        g: no_guards::<2>,
        specs: vec![],
    };
    for grazing in [true, false] {
        let sys = Ode {
            f: dynamics,
            g: |_t: f64, y: &[f64; 2], out: &mut [f64]| out[0] = y[0],
            specs: vec![GuardSpec {
                direction: Direction::Falling,
                grazing,
            }],
        };
        let mut ig = Dop853::new(tol_with(|t| t.h_max = 10.0)).unwrap();
        ig.advance(&warm_up, -100.0, &[0.0, 0.0], -50.0).unwrap();
        assert!(ig.next_step_size().unwrap() >= 1.0);
        let end = ig.advance(&sys, 0.0, &[0.0, 0.5], 1.0).unwrap();
        if grazing {
            assert_eq!(end.cause, StopCause::Guard(0));
            // Exact quadratic; slope −0.5 at the root: located to ~1e-15.
            assert_abs_diff_eq!(end.t, 0.5, epsilon = 1e-13);
            assert!(end.y[0] <= 0.0);
        } else {
            // Documented limitation of the endpoint rule for a guard starting at 0.
            assert_eq!(end.cause, StopCause::EndTime);
        }
    }
}

#[test]
fn grazing_dip_is_missed_without_grazing_flag() {
    // Documented limitation: endpoint signs alone cannot see a dip inside one step.
    let (sys, y0) = parabola(-1e-8, false);
    let mut ig = Dop853::new(tol_with(|t| t.h_max = 10.0)).unwrap();
    let end = ig.advance(&sys, 0.0, &y0, 1.0).unwrap();
    assert_eq!(end.cause, StopCause::EndTime);
}

#[test]
fn touching_without_crossing_does_not_fire() {
    // Minimum +1e-9: no crossing, even with grazing detection.
    let (sys, y0) = parabola(1e-9, true);
    let mut ig = Dop853::new(tol_with(|t| t.h_max = 10.0)).unwrap();
    let end = ig.advance(&sys, 0.0, &y0, 1.0).unwrap();
    assert_eq!(end.cause, StopCause::EndTime);
    assert_eq!(end.fired, 0);
}

#[test]
fn grazing_on_nonpolynomial_dynamics() {
    // x = cos t; guard x + 1 − 1e-8 dips to −1e-8 around t = π for ≈ 2.8e-4 s.
    // Crossing where 1 − cos δ = 1e-8, δ = 2·asin(sqrt(5e-9)), at t = π − δ.
    let specs = vec![GuardSpec::grazing(Direction::Falling)];
    let sys = cosine_with(specs, |_t, y, out| out[0] = y[0] + 1.0 - 1e-8);
    let tol = tol_with(|t| {
        t.h_max = f64::INFINITY;
        t.rtol = 1e-12;
        t.atol = 1e-14;
    });
    let mut ig = Dop853::new(tol).unwrap();
    let end = ig.advance(&sys, 0.0, &[1.0, 0.0], 4.0).unwrap();
    let delta = 2.0 * (5e-9f64).sqrt().asin();
    println!(
        "grazing cos: t error {:.3e}, stats {:?}",
        end.t - (PI - delta),
        ig.stats()
    );
    assert_eq!(end.cause, StopCause::Guard(0));
    // Time error ≈ solution error (~1e-12) / slope (sin δ ≈ 1.4e-4) ≈ 1e-8.
    assert_abs_diff_eq!(end.t, PI - delta, epsilon = 1e-7);
    assert!(end.y[0] + 1.0 - 1e-8 <= 0.0);
}

// ---------------------------------------------------------------- errors

#[test]
fn nan_rhs_gives_non_finite_error() {
    let sys = Ode {
        f: |_t: f64, _y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = f64::NAN,
        g: no_guards::<1>,
        specs: vec![],
    };
    let mut ig = integrator::<1>();
    assert_eq!(
        ig.advance(&sys, 0.0, &[1.0], 1.0),
        Err(IntegrateError::NonFinite { t: 0.0 })
    );

    // NaN only beyond t = 0.5: the integrator shrinks the step towards 0.5 and gives up
    // there, without hanging.
    let sys = Ode {
        f: |t: f64, _y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = if t > 0.5 { f64::NAN } else { 1.0 },
        g: no_guards::<1>,
        specs: vec![],
    };
    match ig.advance(&sys, 0.0, &[0.0], 1.0) {
        Err(IntegrateError::NonFinite { t }) | Err(IntegrateError::StepSizeCollapse { t, .. }) => {
            assert!((0.49..=0.5).contains(&t), "stopped at {t}");
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }

    // Non-finite initial state.
    assert!(matches!(
        ig.advance(&sys, 0.0, &[f64::INFINITY], 1.0),
        Err(IntegrateError::NonFinite { .. })
    ));
}

#[test]
fn nan_guard_gives_error() {
    let sys = Ode {
        f: |_t: f64, _y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = 1.0,
        g: |_t: f64, y: &[f64; 1], out: &mut [f64]| {
            out[0] = 1.0;
            out[1] = if y[0] > 0.3 { f64::NAN } else { 1.0 };
        },
        specs: vec![GuardSpec::new(Direction::Falling); 2],
    };
    let mut ig = integrator::<1>();
    match ig.advance(&sys, 0.0, &[0.0], 1.0) {
        Err(IntegrateError::NonFiniteGuard { index: 1, t }) => assert!(t > 0.3 && t < 0.4),
        other => panic!("expected NonFiniteGuard, got {other:?}"),
    }
}

#[test]
fn invalid_tolerances_are_rejected_by_field() {
    let cases: [(Tolerances, &str); 9] = [
        (tol_with(|t| t.rtol = 0.0), "rtol"),
        (tol_with(|t| t.rtol = -1e-6), "rtol"),
        (tol_with(|t| t.rtol = f64::NAN), "rtol"),
        (tol_with(|t| t.atol = f64::NAN), "atol"),
        (tol_with(|t| t.atol = 0.0), "atol"),
        (tol_with(|t| t.h_max = 0.0), "h_max"),
        (tol_with(|t| t.h_max = f64::NAN), "h_max"),
        (tol_with(|t| t.h_min = 1.0), "h_min"),
        (tol_with(|t| t.max_steps = 0), "max_steps"),
    ];
    for (tol, name) in cases {
        match Dop853::<1>::new(tol) {
            Err(IntegrateError::InvalidTolerance { field, .. }) => assert_eq!(field, name),
            other => panic!("{name}: expected InvalidTolerance, got {other:?}"),
        }
        assert!(tol.validate().is_err());
    }
    assert!(Tolerances::default().validate().is_ok());
    assert!(tol_with(|t| t.h_max = f64::INFINITY).validate().is_ok());
}

#[test]
fn blow_up_ends_near_singularity_without_hanging() {
    // y' = y², y(0) = 1: y = 1/(1 − t) blows up at t = 1.
    let sys = Ode {
        f: |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = y[0] * y[0],
        g: no_guards::<1>,
        specs: vec![],
    };
    let mut ig = integrator::<1>();
    let r = ig.advance(&sys, 0.0, &[1.0], 2.0);
    println!("blow-up: {r:?}, stats {:?}", ig.stats());
    match r {
        Err(IntegrateError::StepSizeCollapse { t, .. }) | Err(IntegrateError::NonFinite { t }) => {
            assert_abs_diff_eq!(t, 1.0, epsilon = 1e-6);
        }
        other => panic!("expected StepSizeCollapse/NonFinite, got {other:?}"),
    }
    assert!(ig.stats().accepted_steps + ig.stats().rejected_steps < 10_000);
}

#[test]
fn too_many_steps_and_bad_time_span() {
    let sys = Ode {
        f: |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| oscillator(dy, y),
        g: no_guards::<2>,
        specs: vec![],
    };
    let mut ig = Dop853::new(tol_with(|t| t.max_steps = 10)).unwrap();
    assert!(matches!(
        ig.advance(&sys, 0.0, &[1.0, 0.0], 100.0),
        Err(IntegrateError::TooManySteps { steps: 10, .. })
    ));
    assert!(matches!(
        ig.advance(&sys, 1.0, &[1.0, 0.0], 0.0),
        Err(IntegrateError::InvalidTimeSpan { .. })
    ));
    assert!(matches!(
        ig.advance(&sys, 0.0, &[1.0, 0.0], f64::NAN),
        Err(IntegrateError::InvalidTimeSpan { .. })
    ));
    // Zero-length span: returns the initial state.
    let end = ig.advance(&sys, 2.0, &[1.0, 0.0], 2.0).unwrap();
    assert_eq!(
        (end.t, end.y, end.cause),
        (2.0, [1.0, 0.0], StopCause::EndTime)
    );
}

// ---------------------------------------------------------------- warm start

#[test]
fn warm_start_reuses_step_size() {
    let sys = Ode {
        f: |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| oscillator(dy, y),
        g: no_guards::<2>,
        specs: vec![],
    };
    let tol = tol_with(|t| t.h_max = f64::INFINITY);
    let mut warm = Dop853::new(tol).unwrap();
    let mid = warm.advance(&sys, 0.0, &[1.0, 0.0], 3.0).unwrap();
    assert!(warm.next_step_size().is_some());
    warm.reset_stats();
    let a = warm.advance(&sys, mid.t, &mid.y, 6.0).unwrap();
    let mut cold = Dop853::new(tol).unwrap();
    let b = cold.advance(&sys, mid.t, &mid.y, 6.0).unwrap();
    println!("warm {:?}\ncold {:?}", warm.stats(), cold.stats());
    assert!(warm.stats().rhs_evals < cold.stats().rhs_evals);
    assert!(warm.stats().accepted_steps < cold.stats().accepted_steps);
    assert_abs_diff_eq!(a.y[0], b.y[0], epsilon = 1e-9);
    warm.reset_step_size();
    assert!(warm.next_step_size().is_none());
}

// ---------------------------------------------------------------- properties

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Dropped from any height, the ball lands at sqrt(2h/g), on the far side, and a
    /// restart from the landing state never fires at once.
    #[test]
    fn ball_lands_at_exact_time(height in 1e-3f64..100.0, v0 in -5.0f64..5.0) {
        let sys = falling_ball();
        let mut ig = integrator::<2>();
        let end = ig.advance(&sys, 0.0, &[height, v0], 100.0).unwrap();
        // z = h + v0 t − g t²/2 = 0.
        let t_exact = (v0 + (v0 * v0 + 2.0 * G * height).sqrt()) / G;
        prop_assert_eq!(end.cause, StopCause::Guard(0));
        prop_assert!((end.t - t_exact).abs() <= 1e-12 * t_exact.max(1.0), "{} vs {}", end.t, t_exact);
        prop_assert!(end.y[0] <= 0.0);
        let again = ig.advance(&sys, end.t, &end.y, end.t + 0.5).unwrap();
        prop_assert_eq!(again.cause, StopCause::EndTime);
    }
}
