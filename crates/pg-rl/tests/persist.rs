//! Reproducibility and persistence: same seed, same bits; save → load → continue equals an
//! uninterrupted run, bit for bit.

use pg_rl::toy::DelayedChain;
use pg_rl::{
    ActorCritic, ActorCriticConfig, EpisodeOptions, Score, SigmaSchedule, Status, Transition,
};
use proptest::prelude::*;

fn chain() -> DelayedChain<2> {
    DelayedChain::new([0.8, 0.3], 3)
}

fn config(variant: u8) -> ActorCriticConfig<2> {
    let mut c = ActorCriticConfig::new([0.3, 0.05], chain().discretizer(-2.0, 8).unwrap());
    c.policy.score = if variant & 1 == 1 {
        Score::Truncated
    } else {
        Score::Untruncated
    };
    c.natural_gradient = variant & 2 == 2;
    if variant & 4 == 4 {
        c.sigma_schedule = SigmaSchedule::Geometric {
            factor: 0.97,
            floor: [0.1, 0.02],
        };
        c.lr_scale = [2.0, 0.5];
    }
    c
}

/// Runs `episodes` episodes, returning every episode record as JSON (bits of every float).
fn run(l: &mut ActorCritic<2>, episodes: usize) -> Vec<String> {
    let mut env = chain();
    let opts = EpisodeOptions {
        max_steps: Some(10),
        record_td_errors: true,
    };
    (0..episodes)
        .map(|_| {
            serde_json::to_string(&l.run_episode_with(&mut env, &opts, &mut ()).unwrap()).unwrap()
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Save after `split` of `total` episodes, load, finish: the records of the resumed run
    /// and the final state equal the uninterrupted run's, as JSON text (float_roundtrip
    /// writes each f64 so that it reads back to the same bits).
    #[test]
    fn save_load_continue_is_bitwise(seed in any::<u64>(), variant in 0u8..8, total in 1usize..40, split_frac in 0.0f64..1.0) {
        let split = ((total as f64) * split_frac) as usize;
        let mut a = ActorCritic::from_config(config(variant), seed).unwrap();
        let all = run(&mut a, total);

        let mut b = ActorCritic::from_config(config(variant), seed).unwrap();
        let mut first = run(&mut b, split);
        let json = b.to_json().unwrap();
        let mut c = ActorCritic::<2>::from_json(&json).unwrap();
        prop_assert_eq!(&c, &b);
        prop_assert_eq!(c.to_json().unwrap(), json, "to_json ∘ from_json is the identity");
        first.extend(run(&mut c, total - split));
        prop_assert_eq!(first, all);
        prop_assert_eq!(c.to_json().unwrap(), a.to_json().unwrap());
        prop_assert_eq!(c.episodes(), total as u64);
    }
}

/// Saving in the middle of an episode (caller-driven loop): the trace D is part of the
/// state, so the rest of the episode continues identically (the environment, the caller's,
/// is cloned alongside).
#[test]
fn save_mid_episode() {
    let mut a = ActorCritic::from_config(config(7), 5).unwrap();
    for _ in 0..10 {
        run(&mut a, 1);
    }
    let mut env = chain();
    a.begin_episode();
    let mut state = pg_rl::Environment::<2>::reset(&mut env, a.rng_mut()).unwrap();
    let step = |l: &mut ActorCritic<2>, env: &mut DelayedChain<2>, s: &mut [f64; 2]| {
        let tau = l.act().unwrap();
        let next = pg_rl::Environment::step(env, &tau).unwrap();
        let u = l
            .learn(&Transition {
                state: &*s,
                action: &tau,
                reward: next.reward,
                next_state: &next.state,
                status: next.status,
            })
            .unwrap();
        *s = next.state;
        (u.td_error.to_bits(), next.status)
    };
    step(&mut a, &mut env, &mut state);
    assert_ne!(a.trace(), &[0.0, 0.0]);
    let mut b = ActorCritic::<2>::from_json(&a.to_json().unwrap()).unwrap();
    let (mut env_b, mut state_b) = (env.clone(), state);
    loop {
        let (ta, sa) = step(&mut a, &mut env, &mut state);
        let (tb, sb) = step(&mut b, &mut env_b, &mut state_b);
        assert_eq!((ta, sa), (tb, sb));
        if sa != Status::Continue {
            break;
        }
    }
    assert_eq!(a.to_json().unwrap(), b.to_json().unwrap());
}

#[test]
fn same_seed_same_bits_other_seed_other_bits() {
    let mut a = ActorCritic::from_config(config(1), 42).unwrap();
    let mut b = ActorCritic::from_config(config(1), 42).unwrap();
    let mut c = ActorCritic::from_config(config(1), 43).unwrap();
    assert_eq!(run(&mut a, 50), run(&mut b, 50));
    run(&mut c, 50);
    assert_eq!(a.to_json().unwrap(), b.to_json().unwrap());
    assert_ne!(a.to_json().unwrap(), c.to_json().unwrap());
}

/// A tampered file is rejected with a message naming what is wrong.
#[test]
fn invalid_saved_state_is_rejected() {
    let mut l = ActorCritic::from_config(config(0), 1).unwrap();
    run(&mut l, 3);
    let json = l.to_json().unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    type Edit = fn(&mut serde_json::Value);
    let edits: [(&str, Edit); 6] = [
        ("format_version", |v| v["format_version"] = 99.into()),
        ("values", |v| {
            v["values"].as_array_mut().unwrap().push(0.0.into())
        }),
        ("mean[0]", |v| v["mean"][0] = (-1.0).into()),
        ("sigma[1]", |v| v["sigma"][1] = 0.0.into()),
        ("alpha", |v| v["config"]["alpha"] = 3.0.into()),
        ("length", |v| v["trace"] = serde_json::json!([0.0])),
    ];
    for (what, edit) in edits {
        let mut t = v.clone();
        edit(&mut t);
        let err = ActorCritic::<2>::from_json(&t.to_string()).unwrap_err();
        assert!(err.to_string().contains(what), "{what}: {err}");
    }
    assert!(ActorCritic::<2>::from_json("{").is_err());
    assert!(ActorCritic::<3>::from_json(&json).is_err(), "wrong N");
}

/// The learner is a serde value: inside another document it is a JSON object (the same
/// state `to_json` writes), it reads back equal, and an invalid state is refused through
/// `Deserialize` as through `from_json`, naming the field.
#[test]
fn the_learner_is_a_serde_value() {
    #[derive(serde::Serialize, serde::Deserialize)]
    struct Doc {
        learner: ActorCritic<2>,
    }
    let mut l = ActorCritic::from_config(config(5), 9).unwrap();
    run(&mut l, 4);
    let doc = serde_json::to_value(Doc { learner: l.clone() }).unwrap();
    assert!(doc["learner"].is_object(), "an object, not a string");
    let state: serde_json::Value = serde_json::from_str(&l.to_json().unwrap()).unwrap();
    assert_eq!(doc["learner"], state);
    let back: Doc = serde_json::from_value(doc.clone()).unwrap();
    assert_eq!(back.learner, l);
    let mut bad = doc;
    bad["learner"]["mean"][0] = (-1.0).into();
    let err = serde_json::from_value::<Doc>(bad).err().unwrap();
    assert!(err.to_string().contains("mean[0]"), "{err}");
}
