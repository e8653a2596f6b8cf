//! Criterion benches for `pg-rl`: one policy sample plus one learner update (eqs. 1–5) for
//! the paper's 4-D action. Target ≤ 200 ns.
//!
//! One learner per case persists across iterations. Each iteration samples τ with
//! whole-vector redraw and learns from a fixed transition between two θ cells of the model's
//! grid, with a reward alternating ±0.5 so that δ stays of order 1 (a constant reward would
//! drive δ geometrically to 0 and then through subnormals); τ̄ is put back to the case's
//! value after the update (`set_mean`, a few ns, included) so the acceptance rate stays put.
//! Inputs and outputs are black-boxed.
//!
//! * `paper_mean`: τ̄ = (0.70, 0.17, 0.93, 0.51), the paper's learned mean: a try is
//!   accepted with probability ≈ 0.95, so ≈ 4.2 normal draws.
//! * `zero_mean`: τ̄ = 0, the paper's starting point and the worst case of learning: each
//!   component is accepted with probability ½, 16 tries on average, ≈ 30 normal draws.
//! * `paper_mean_truncated`: the exact truncated score (4 erfcx evaluations).
//!
//! Results (`cargo bench --bench rl -- --warm-up-time 1 --measurement-time 3`, median):
//!
//! | date | machine | paper_mean | zero_mean | paper_mean_truncated |
//! |---|---|---|---|---|
//! | 2026-12 | 2-core AMD EPYC VM, load 1.8–3 from concurrent builds (4 runs) | 92–149 ns | 524–796 ns | 239–374 ns |
//!
//! (callgrind on the same build: ≈ 850, 2550 and 1550 instructions per iteration.)

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pg_rl::{ActorCritic, ActorCriticConfig, Score, Status, Transition};

fn learner(mean: [f64; 4], score: Score) -> ActorCritic<4> {
    let mut config = ActorCriticConfig::default();
    config.policy.score = score;
    let mut l = ActorCritic::from_config(config, 2007).expect("valid config");
    l.set_mean(mean).expect("finite mean");
    let mut v = 0.0;
    for cell in 0..10 {
        l.critic_mut().set_value(cell, v).expect("valid cell");
        v += 0.1;
    }
    l
}

fn sample_and_update(c: &mut Criterion) {
    let paper = [0.70, 0.17, 0.93, 0.51];
    let cases = [
        ("paper_mean", paper, Score::Untruncated),
        ("zero_mean", [0.0; 4], Score::Untruncated),
        ("paper_mean_truncated", paper, Score::Truncated),
    ];
    let mut group = c.benchmark_group("rl/sample+update 4-D");
    for (name, mean, score) in cases {
        let mut l = learner(mean, score);
        let (s, s2) = ([0.52, 1.0], [0.61, 1.1]);
        let mut reward = 0.5;
        group.bench_function(name, |b| {
            b.iter(|| {
                reward = -reward;
                let tau = l.act().expect("admissible action");
                let u = l
                    .learn(&Transition {
                        state: black_box(&s),
                        action: &tau,
                        reward: black_box(reward),
                        next_state: black_box(&s2),
                        status: Status::Continue,
                    })
                    .expect("finite update");
                l.set_mean(black_box(mean)).expect("finite mean");
                black_box(u)
            });
        });
    }
    group.finish();
}

criterion_group!(benches, sample_and_update);
criterion_main!(benches);
