//! Criterion benches of the walker's dynamics (targets from issue 2: one dynamics
//! evaluation ≤ 150 ns, one whole uncontrolled knee-free step ≤ 50 µs).
//!
//! `cargo bench --bench dynamics -- --warm-up-time 1 --measurement-time 3`
//!
//! `trig/*` compares the sines and cosines of one evaluation (four segment angles) from
//! `libm::sincos`, which the dynamics uses, with the platform's `f64::sin_cos`.
use std::f64::consts::FRAC_PI_6;
use std::hint::black_box;

use biped_dynamics::{
    Actuation, ActuatorTorques, JointTorques, Locks, Model, ModelParams, Observation, Passive,
    StepOutcome, StepStart, Variant, WalkProgress, Walker,
};
use criterion::{Criterion, criterion_group, criterion_main};

/// A mid-swing state of the knee-free walker.
const Q: [f64; 4] = [0.12, 0.25, -0.31, -0.52];
const QD: [f64; 4] = [-1.1, -0.9, 1.7, 0.4];

fn model(variant: Variant) -> Model {
    ModelParams::default().check(variant).unwrap()
}

fn accelerations(c: &mut Criterion) {
    let m = model(Variant::KneeFree);
    let u = JointTorques {
        hip: 0.4,
        stance_knee: -1.0,
        swing_knee: 0.3,
    };
    let mut g = c.benchmark_group("accelerations");
    for (name, locks) in [
        ("free_knees", Locks::NONE),
        (
            "stance_locked",
            Locks {
                stance: true,
                swing: false,
            },
        ),
        ("both_locked", Locks::BOTH),
    ] {
        let mut qd = QD;
        if locks.stance {
            qd[0] = qd[1];
        }
        if locks.swing {
            qd[3] = qd[2];
        }
        g.bench_function(name, |b| {
            b.iter(|| m.accelerations(black_box(&Q), black_box(&qd), black_box(&u), locks))
        });
        // What the integrator's right-hand side calls (q̈ only, no stop torques or
        // ground force).
        g.bench_function(format!("{name}_qdd_only"), |b| {
            b.iter(|| m.segment_accelerations(black_box(&Q), black_box(&qd), black_box(&u), locks))
        });
    }
    g.finish();
}

fn impacts(c: &mut Criterion) {
    let m = model(Variant::KneeFree);
    // A touchdown-like posture: swing foot ahead, moving down.
    let q = [-0.35, -0.35, 0.35, 0.35];
    let qd = [-1.0, -1.0, -0.2, -0.2];
    let mut g = c.benchmark_group("impact");
    g.bench_function("heel_strike_free_knees", |b| {
        b.iter(|| m.heel_strike(black_box(&q), black_box(&qd), Locks::NONE))
    });
    g.bench_function("heel_strike_rigid_legs", |b| {
        b.iter(|| m.heel_strike(black_box(&q), black_box(&qd), Locks::BOTH))
    });
    g.bench_function("knee_stop_swing", |b| {
        let qd = [-1.0, -1.0, 0.5, 1.5];
        b.iter(|| {
            m.knee_stop_impact(
                black_box(&q),
                black_box(&qd),
                Locks {
                    stance: true,
                    swing: true,
                },
            )
        })
    });
    g.finish();
}

/// Constant torques (a stand-in controller without switches).
struct ConstantTorques(JointTorques);

impl Actuation for ConstantTorques {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
    fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
        ActuatorTorques {
            control: self.0,
            disturbance: JointTorques::ZERO,
        }
    }
}

fn bench_step<A: Actuation>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    variant: Variant,
    mut act: A,
) {
    let m = model(variant);
    let start = WalkProgress::from_initial(&m, FRAC_PI_6, 1.0).unwrap();
    let mut walker = Walker::new(m);
    // The bench must time a completed step, not a failure.
    let mut probe = start;
    assert!(matches!(
        walker.step(&mut probe, &mut act, &mut ()).unwrap(),
        StepOutcome::HeelStrike(_)
    ));
    g.bench_function(name, |b| {
        b.iter(|| {
            let mut run = start;
            walker.step(&mut run, &mut act, &mut ()).unwrap()
        })
    });
}

fn steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    // Stage 1: the knee-locked walker's first step from (π/6, 1 rad/s), 0.88 s.
    bench_step(&mut g, "knee_locked_passive", Variant::KneeLocked, Passive);
    // Knee-free, uncontrolled, from the same state: the first step (a stumble at
    // 0.11 s, with the swing knee unlocking at the start).
    bench_step(&mut g, "knee_free_passive", Variant::KneeFree, Passive);
    // Knee-free under constant torques (hip 0.5, stance knee −1, swing knee +0.3 N·m):
    // a 0.94 s step with two knee-stop impacts, closer to a controlled step.
    bench_step(
        &mut g,
        "knee_free_forced",
        Variant::KneeFree,
        ConstantTorques(JointTorques {
            hip: 0.5,
            stance_knee: -1.0,
            swing_knee: 0.3,
        }),
    );
    g.finish();
}

fn trig(c: &mut Criterion) {
    let mut g = c.benchmark_group("trig");
    g.bench_function("libm_sincos_4_angles", |b| {
        b.iter(|| black_box(Q).map(libm::sincos))
    });
    g.bench_function("std_sin_cos_4_angles", |b| {
        b.iter(|| black_box(Q).map(f64::sin_cos))
    });
    g.finish();
}

criterion_group!(benches, accelerations, impacts, steps, trig);
criterion_main!(benches);
