//! The worked path "add a learner" of docs/architecture.md: a learner of one's own — a
//! steerable (1+1) evolution strategy, written in this one file — gets the walker's
//! evaluation, steering, checkpoints and resume by implementing pg-rl's traits
//! (`Learner`, `Steerable`, `Checkpointable`), with no line of qpdw-experiments changed
//! and nothing registered: `learning::train_learner` takes it as it is.

use std::sync::atomic::{AtomicUsize, Ordering};

use biped_dynamics::ModelParams;
use pg_rl::training::{Checkpointable, Learner, Steerable};
use pg_rl::{
    ConfigError, LearnError, PolicyError, RestartPoint, SelectionConfig, Settled, StateVector,
    Transition, TrustRegion,
};
use qpdw_experiments::ExperimentError;
use qpdw_experiments::evaluation::EvaluationConfig;
use qpdw_experiments::evaluation::polish::SEARCH_BOX;
use qpdw_experiments::learning::checkpoint::CheckpointError;
use qpdw_experiments::learning::{self, LearnerSpec, Preset, SeedRun, TrainConfig};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

/// The (1+1)-ES's configuration: where it starts and its uniform step per component.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct EsConfig {
    start: [f64; 4],
    step: [f64; 4],
}

/// (1+1)-ES: each episode tries the mean plus a uniform step of ±`step` (clamped into
/// the search box) and moves the mean there when the episode's return beats the best.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct OnePlusOne {
    config: EsConfig,
    mean: [f64; 4],
    step: [f64; 4],
    best_return: Option<f64>,
    candidate: [f64; 4],
    episode_return: f64,
    episodes: u64,
    settled: Option<Settled<4>>,
    rng: Xoshiro256PlusPlus,
}

fn clamp_box(x: [f64; 4]) -> [f64; 4] {
    std::array::from_fn(|i| x[i].clamp(SEARCH_BOX[i][0], SEARCH_BOX[i][1]))
}

impl Learner<4> for OnePlusOne {
    fn begin_episode(&mut self) -> Result<(), LearnError> {
        let rng = &mut self.rng;
        let (mean, step) = (self.mean, self.step);
        self.candidate = clamp_box(std::array::from_fn(|i| {
            mean[i] + step[i] * (2.0 * rng.random::<f64>() - 1.0)
        }));
        self.episode_return = 0.0;
        Ok(())
    }
    fn act(&mut self) -> Result<[f64; 4], PolicyError> {
        Ok(self.candidate)
    }
    fn learn<S: StateVector + ?Sized>(
        &mut self,
        t: &Transition<'_, S, 4>,
    ) -> Result<(), LearnError> {
        self.episode_return += t.reward;
        Ok(())
    }
    fn end_episode(&mut self) -> Result<(), LearnError> {
        self.episodes += 1;
        if self.best_return.is_none_or(|b| self.episode_return > b) {
            self.best_return = Some(self.episode_return);
            self.mean = self.candidate;
        }
        Ok(())
    }
    fn mean_action(&self) -> [f64; 4] {
        self.mean
    }
    fn sigma(&self) -> [f64; 4] {
        self.step
    }
    fn rng_mut(&mut self) -> &mut dyn rand::Rng {
        &mut self.rng
    }
}

impl Steerable<4> for OnePlusOne {
    fn set_mean(&mut self, mean: [f64; 4]) -> Result<(), ConfigError> {
        if let Some(i) = mean.iter().position(|m| !m.is_finite()) {
            return Err(ConfigError::OutOfRange {
                field: format!("mean[{i}]"),
                value: mean[i],
                expected: "finite",
            });
        }
        self.mean = clamp_box(mean);
        Ok(())
    }
    fn restart(&mut self) {
        self.mean = self.config.start;
        self.step = self.config.step;
        self.best_return = None;
        self.settled = None;
    }
    fn settle(&mut self, sigma: [f64; 4], rate: f64) -> Result<(), ConfigError> {
        self.step = sigma;
        self.settled = Some(Settled { sigma, rate });
        Ok(())
    }
    fn settled(&self) -> Option<&Settled<4>> {
        self.settled.as_ref()
    }
}

impl Checkpointable<4> for OnePlusOne {
    const KIND: &'static str = "one-plus-one-es";
    type Config = EsConfig;
    fn from_config(config: &EsConfig, seed: u64) -> Result<Self, ConfigError> {
        Ok(OnePlusOne {
            config: config.clone(),
            mean: config.start,
            step: config.step,
            best_return: None,
            candidate: config.start,
            episode_return: 0.0,
            episodes: 0,
            settled: None,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        })
    }
    fn config(&self) -> EsConfig {
        self.config.clone()
    }
    fn episodes(&self) -> u64 {
        self.episodes
    }
}

/// The spec: evaluations every 10 episodes select the best τ, and a trust region whose
/// threshold every score passes settles the learner at the first evaluation.
fn spec() -> LearnerSpec<EsConfig> {
    LearnerSpec {
        learner: EsConfig {
            start: [1.0, 0.2, 0.5, 0.5],
            step: [0.3, 0.03, 0.3, 0.3],
        },
        regularity: 1.0,
        energy_cost: 0.0,
        selection: Some(SelectionConfig {
            every: 10,
            patience: None,
            target: 50.0,
            restart: RestartPoint::Initial,
        }),
        evaluation: EvaluationConfig::default(),
        trust_region: Some(TrustRegion {
            threshold: -1e9,
            radius: [0.2, 0.02, 0.2, 0.2],
            sigma: [0.1, 0.01, 0.1, 0.1],
            rate: 1.0,
            pull: 1.0,
            deadline: None,
            rate_decay: 1.0,
            settled_every: None,
            anneal_from: None,
            anneal_sigma: None,
            reopen: false,
        }),
    }
}

fn config() -> TrainConfig {
    TrainConfig {
        preset: Preset::Stable,
        episodes: 40,
        checkpoint_every: 10,
        ..TrainConfig::default()
    }
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("qpdw-own-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn train(
    dir: Option<&std::path::Path>,
    on_episode: &(dyn Fn() + Sync),
) -> Result<SeedRun, ExperimentError> {
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    learning::train_learner::<OnePlusOne>(&model, &spec(), &config(), 4, dir, on_episode)
}

#[test]
fn an_own_learner_is_steered_checkpointed_and_resumed_bit_for_bit() {
    let fresh = train(None, &|| {}).unwrap();
    assert_eq!(fresh.episodes.len(), 40);
    assert_eq!(fresh.evaluations.len(), 4, "evaluated every 10 episodes");
    assert!(
        fresh.returned_episode.is_some(),
        "the selection returns the best evaluated τ"
    );
    // Steering acted: once settled, the trust region's σ is the learner's step.
    let last = fresh.episodes.last().unwrap();
    assert_eq!(last.sigma, [0.1, 0.01, 0.1, 0.1]);

    // Killed during episode 25 (its last checkpoint: episode 20), then resumed.
    let dir = scratch("resume");
    let count = AtomicUsize::new(0);
    let killed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        train(Some(&dir), &|| {
            if count.fetch_add(1, Ordering::SeqCst) + 1 == 25 {
                panic!("simulated kill");
            }
        })
    }));
    assert!(killed.is_err());
    let file = learning::checkpoint_path(&dir, Preset::Stable, 4);
    let saved: serde_json::Value = serde_json::from_slice(&std::fs::read(&file).unwrap()).unwrap();
    assert_eq!(
        saved["learner"]["kind"], "one-plus-one-es",
        "the state is tagged by kind"
    );
    assert_eq!(saved["history_len"], 20);
    assert!(saved["learner"]["state"]["settled"].is_object());
    let resumed = train(Some(&dir), &|| {}).unwrap();
    assert_eq!(resumed, fresh, "the resumed run is the uninterrupted one");

    // The actor-critic's run of the same label refuses the other learner's checkpoint.
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    let err = learning::train_seed(&model, &config(), 4, Some(&dir), &|| {}).unwrap_err();
    let ExperimentError::Checkpoint(CheckpointError::Learner {
        field, checkpoint, ..
    }) = &err
    else {
        panic!("{err}");
    };
    assert_eq!(
        (field.as_str(), checkpoint.as_str()),
        ("learner.kind", "\"one-plus-one-es\"")
    );
    let _ = std::fs::remove_dir_all(&dir);
}
