//! Test 4: the episode is deterministic: the same inputs give bit-identical records.

use qpdw_control::{ControlVector, DisturbanceSchedule, StepResult, WalkSummary, WalkingEpisode};

use super::common::{
    Bits, OMEGA0, THETA0, assert_same_bits, controlled_bits, failure_bits, knee_free, walking_tau,
};

fn summary_bits(out: &mut Bits, s: &WalkSummary) {
    let f = |out: &mut Bits, name: &str, x: f64| out.push((format!("summary.{name}"), x.to_bits()));
    out.push((format!("summary.outcome={}", s.outcome.name()), 0));
    out.push(("summary.steps_walked".into(), s.steps_walked as u64));
    out.push(("summary.stumbles".into(), s.stumbles as u64));
    out.push(("summary.pulling".into(), s.pulling_knee_impacts as u64));
    f(out, "distance", s.distance);
    f(out, "end_time", s.end_time);
    f(out, "w_act", s.w_act);
    f(out, "w_grav", s.w_grav);
    f(out, "w_dist", s.w_dist);
    f(out, "c_mt", s.c_mt.unwrap_or(f64::NAN));
    f(out, "impact_loss", s.impact_loss);
    for p in &s.steps {
        for (name, x) in [
            ("t", p.t),
            ("theta", p.theta),
            ("omega", p.omega),
            ("x_hip", p.x_hip),
        ] {
            f(out, &format!("steps[{}].{name}", p.n), x);
        }
        out.push((
            format!("summary.steps[{}].stumble", p.n),
            u64::from(p.stumble),
        ));
    }
}

/// Runs an episode with τ_n from `taus(n)` and flattens every step and the summary.
fn episode_bits(taus: impl Fn(usize) -> ControlVector, n: usize, disturbed: bool) -> Bits {
    let sched = if disturbed {
        DisturbanceSchedule::on_steps([2, 7, 11])
    } else {
        DisturbanceSchedule::none()
    };
    let mut ep = WalkingEpisode::new(knee_free(), THETA0, OMEGA0)
        .unwrap()
        .with_disturbances(sched)
        .unwrap();
    let mut bits = Bits::new();
    for k in 0..n {
        match ep.step(taus(k)).unwrap() {
            StepResult::Walked(s) => controlled_bits(&mut bits, &format!("step {k}: "), &s),
            StepResult::Failed(f) => {
                failure_bits(&mut bits, &format!("step {k}: "), &f);
                break;
            }
        }
    }
    summary_bits(&mut bits, &ep.summary());
    bits
}

/// A learner-like sequence: a different (deterministic) τ on every step.
fn wobbly(k: usize) -> ControlVector {
    let w = (k as f64 * 1.7).sin();
    ControlVector::new(1.0 + 0.1 * w, 0.2 + 0.01 * w, 0.9 - 0.1 * w, 0.5 + 0.1 * w).unwrap()
}

#[test]
fn same_inputs_give_bit_identical_records() {
    let a = episode_bits(|_| walking_tau(), 20, false);
    let b = episode_bits(|_| walking_tau(), 20, false);
    assert!(
        a.iter().any(|(n, _)| n == "summary.outcome=max_steps"),
        "did not walk 20 steps"
    );
    assert_same_bits(&a, &b, "20-step walk, run twice");

    let a = episode_bits(wobbly, 20, true);
    let b = episode_bits(wobbly, 20, true);
    assert_same_bits(&a, &b, "per-step τ with disturbances, run twice");
}

/// A cloned episode continues exactly as the original (the warm-started integrator is part
/// of the state), and `walk` equals stepping by hand.
#[test]
fn clone_and_walk_are_deterministic() {
    let mut ep = WalkingEpisode::new(knee_free(), THETA0, OMEGA0).unwrap();
    for _ in 0..5 {
        ep.step(walking_tau()).unwrap();
    }
    let mut twin = ep.clone();
    for k in 5..20 {
        let (StepResult::Walked(a), StepResult::Walked(b)) = (
            ep.step(walking_tau()).unwrap(),
            twin.step(walking_tau()).unwrap(),
        ) else {
            panic!("step {k} failed");
        };
        let (mut x, mut y) = (Bits::new(), Bits::new());
        controlled_bits(&mut x, "", &a);
        controlled_bits(&mut y, "", &b);
        assert_same_bits(&x, &y, &format!("clone, step {k}"));
    }
    let mut walked = WalkingEpisode::new(knee_free(), THETA0, OMEGA0).unwrap();
    let s = walked.walk(walking_tau(), 20).unwrap();
    let (mut x, mut y) = (Bits::new(), Bits::new());
    summary_bits(&mut x, &s);
    summary_bits(&mut y, &ep.summary());
    assert_same_bits(&x, &y, "walk() vs step()");
}
