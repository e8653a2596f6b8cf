//! Criterion benches of the integrator on systems without biped knowledge: a smooth
//! flow (ten periods of a harmonic oscillator) and a hybrid one (eight bounces of a
//! ball, advance → reset → advance, as a simulator drives it).
//!
//! Run: `cargo bench -p hybrid-ode`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hybrid_ode::{Direction, Dop853, GuardSpec, HybridOde, StageSampled, Tolerances};

struct Oscillator;

impl HybridOde<2> for Oscillator {
    fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
    fn num_guards(&self) -> usize {
        0
    }
    fn guard_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::new(Direction::Either)
    }
    fn guards(&self, _t: f64, _y: &[f64; 2], _out: &mut [f64]) {}
}

impl StageSampled<2> for Oscillator {}

struct Ball;

impl HybridOde<2> for Ball {
    fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = y[1];
        dy[1] = -9.81;
    }
    fn num_guards(&self) -> usize {
        1
    }
    fn guard_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::grazing(Direction::Falling)
    }
    fn guards(&self, _t: f64, y: &[f64; 2], out: &mut [f64]) {
        out[0] = y[0];
    }
}

impl StageSampled<2> for Ball {}

fn oscillator(c: &mut Criterion) {
    let mut ig = Dop853::<2>::new(Tolerances::default()).unwrap();
    c.bench_function("oscillator_10_periods_rtol1e-10", |b| {
        b.iter(|| {
            ig.reset_step_size();
            let end = ig
                .advance(
                    &Oscillator,
                    0.0,
                    black_box(&[1.0, 0.0]),
                    20.0 * std::f64::consts::PI,
                )
                .unwrap();
            black_box(end.y)
        })
    });
}

fn bouncing_ball(c: &mut Criterion) {
    let mut ig = Dop853::<2>::new(Tolerances::default()).unwrap();
    c.bench_function("bouncing_ball_8_bounces_grazing", |b| {
        b.iter(|| {
            ig.reset_step_size();
            let (mut t, mut y) = (0.0, black_box([1.0, 0.0]));
            for _ in 0..8 {
                let end = ig.advance(&Ball, t, &y, 100.0).unwrap();
                (t, y) = (end.t, [end.y[0], -0.8 * end.y[1]]);
            }
            black_box(t)
        })
    });
}

criterion_group!(benches, oscillator, bouncing_ball);
criterion_main!(benches);
