//! Criterion benches of the walking episode (issue 6):
//! - a 20-step controlled knee-free episode with τ = (1.0, 0.2, 0.9, 0.5) from
//!   (π/6, 65π/180) (target ≤ 1 ms), without and with 1 ms trajectory recording;
//! - the same episode at the training accuracy (`Accuracy::Training`, rtol 1e-7);
//! - one uncontrolled knee-locked step (the stage-1 scan's unit of work).
//!
//! Episode construction is in the `iter_batched` setup, so only the walking is timed.

use std::f64::consts::{FRAC_PI_6, PI};
use std::hint::black_box;

use biped_dynamics::{
    Accuracy, ModelParams, Passive, SimOptions, StepOutcome, Variant, WalkProgress, Walker,
};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use qpdw_control::{ControlVector, WalkOutcome, WalkingEpisode};

const THETA0: f64 = FRAC_PI_6;
const OMEGA0: f64 = 65.0 * PI / 180.0;

fn episode(c: &mut Criterion) {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let tau = ControlVector::new(1.0, 0.2, 0.9, 0.5).unwrap();
    // The benchmarked walk must really walk 20 steps.
    let check = WalkingEpisode::new(model.clone(), THETA0, OMEGA0)
        .unwrap()
        .walk(tau, 20)
        .unwrap();
    assert_eq!(check.outcome, WalkOutcome::MaxSteps);

    c.bench_function("episode/knee_free_20_steps", |b| {
        b.iter_batched(
            || WalkingEpisode::new(model.clone(), THETA0, OMEGA0).unwrap(),
            |mut ep| {
                let s = ep.walk(black_box(tau), 20).unwrap();
                black_box(s.steps_walked)
            },
            BatchSize::SmallInput,
        )
    });

    let training = SimOptions::with_accuracy(Accuracy::Training);
    let check = WalkingEpisode::with_options(model.clone(), training, THETA0, OMEGA0)
        .unwrap()
        .walk(tau, 20)
        .unwrap();
    assert_eq!(check.outcome, WalkOutcome::MaxSteps);
    c.bench_function("episode/knee_free_20_steps_training_accuracy", |b| {
        b.iter_batched(
            || WalkingEpisode::with_options(model.clone(), training, THETA0, OMEGA0).unwrap(),
            |mut ep| {
                let s = ep.walk(black_box(tau), 20).unwrap();
                black_box(s.steps_walked)
            },
            BatchSize::SmallInput,
        )
    });

    c.bench_function("episode/knee_free_20_steps_traj_1ms", |b| {
        b.iter_batched(
            || {
                WalkingEpisode::new(model.clone(), THETA0, OMEGA0)
                    .unwrap()
                    .with_trajectory(1e-3)
                    .unwrap()
            },
            |mut ep| {
                let s = ep.walk(black_box(tau), 20).unwrap();
                black_box((s.steps_walked, ep.trajectory().len()))
            },
            BatchSize::SmallInput,
        )
    });

    let locked = ModelParams::default().check(Variant::KneeLocked).unwrap();
    c.bench_function("episode/knee_locked_passive_step", |b| {
        b.iter_batched(
            || {
                (
                    Walker::new(locked.clone()),
                    WalkProgress::from_initial(&locked, THETA0, OMEGA0).unwrap(),
                )
            },
            |(mut walker, mut run)| {
                let out = walker
                    .step(black_box(&mut run), &mut Passive, &mut ())
                    .unwrap();
                black_box(matches!(out, StepOutcome::HeelStrike(_)))
            },
            BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, episode);
criterion_main!(benches);
