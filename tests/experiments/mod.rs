//! Integration tests: the experiments crate (determinism across thread counts, resume
//! after a kill, stage-1 choice, the recovery definition).

use biped_dynamics::ModelParams;
use qpdw_control::{ControlVector, StepPoint, WalkerEnvConfig};
use qpdw_experiments::evaluation;
use qpdw_experiments::learning::{self, Preset, SeedRun, TrainConfig};
use qpdw_experiments::stage1::{Stage1Row, choose_best};
use qpdw_experiments::walks::{RECOVERY_TOLERANCE, recovery_steps};

mod adapt;
mod animate;
mod layers;
mod own_learner;

fn env() -> WalkerEnvConfig {
    WalkerEnvConfig {
        omega0: 65.0 * std::f64::consts::PI / 180.0,
        ..WalkerEnvConfig::default()
    }
}

fn config(episodes: usize, checkpoint_every: usize) -> TrainConfig {
    TrainConfig {
        preset: Preset::Stable,
        episodes,
        env: env(),
        checkpoint_every,
        ..TrainConfig::default()
    }
}

/// Every f64 of a run (episodes, evaluations, the returned controller), as bits, for
/// bitwise comparison.
fn bits(runs: &[SeedRun]) -> Vec<u64> {
    let selection = runs.iter().flat_map(|r| {
        let mut v: Vec<u64> = r.returned.iter().map(|x| x.to_bits()).collect();
        v.push(r.returned_episode.map_or(u64::MAX, |e| e as u64));
        v.extend(r.evaluations.iter().map(|e| e.score.to_bits()));
        v
    });
    let selection: Vec<u64> = selection.collect();
    runs.iter()
        .flat_map(|r| r.episodes.iter())
        .flat_map(|e| {
            let mut v = vec![
                e.steps as u64,
                e.total_reward.to_bits(),
                e.distance.to_bits(),
            ];
            v.extend(e.mean.iter().map(|x| x.to_bits()));
            v.extend(e.sigma.iter().map(|x| x.to_bits()));
            v
        })
        .chain(selection)
        .collect()
}

#[test]
fn training_is_identical_for_any_thread_count() {
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    // 21 episodes: the stable preset's first evaluations (after 10 and 20) are compared too.
    let cfg = config(21, 0);
    let seeds = [3, 4, 5];
    let run_with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| learning::train_many(&model, &cfg, &seeds, None, &|| {}).unwrap())
    };
    let one = run_with(1);
    let two = run_with(2);
    assert_eq!(one.len(), 3);
    assert_eq!(one.iter().map(|r| r.seed).collect::<Vec<_>>(), seeds);
    assert_eq!(bits(&one), bits(&two));
    // Different seeds really differ (the comparison above is not vacuous).
    assert_ne!(bits(&one[..1]), bits(&one[1..2]));
}

#[test]
fn resume_after_a_kill_equals_an_uninterrupted_run() {
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("qpdw-resume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = config(25, 5);
    let path = learning::checkpoint_path(&dir, cfg.preset, 9);
    let _ = std::fs::remove_file(&path);

    // "Kill" the run after 22 episodes: the last checkpoint is at episode 20, right
    // after one of the stable preset's evaluations (its selector state is in it).
    let count = std::sync::atomic::AtomicUsize::new(0);
    let killed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        learning::train_seed(&model, &cfg, 9, Some(&dir), &|| {
            if count.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1 == 22 {
                panic!("simulated kill");
            }
        })
    }));
    assert!(killed.is_err(), "the run should have been killed");
    assert!(path.exists(), "a checkpoint was written before the kill");
    assert!(
        !qpdw_experiments::io::tmp_path(&path).exists(),
        "atomic writes leave no temporary file"
    );

    let resumed = learning::train_seed(&model, &cfg, 9, Some(&dir), &|| {}).unwrap();
    let fresh = learning::train_seed(&model, &cfg, 9, None, &|| {}).unwrap();
    assert_eq!(resumed.episodes.len(), 25);
    assert_eq!(
        resumed.evaluations.len(),
        25 / cfg.preset.spec().selection.map_or(1, |s| s.every) as usize
    );
    assert_eq!(bits(&[resumed]), bits(&[fresh]));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_refuses_a_checkpoint_with_other_settings() {
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("qpdw-resume-other-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    learning::train_seed(&model, &config(4, 2), 1, Some(&dir), &|| {}).unwrap();
    let err = learning::train_seed(&model, &config(6, 2), 1, Some(&dir), &|| {});
    assert!(
        err.is_err(),
        "a checkpoint of a 4-episode run must not resume a 6-episode run"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn row(k: usize, distance: f64) -> Stage1Row {
    Stage1Row {
        k,
        omega: k as f64,
        steps: 0,
        distance,
        outcome: "fall".into(),
    }
}

#[test]
fn stage1_picks_the_furthest_and_breaks_exact_ties_to_the_smaller_omega() {
    let rows = vec![row(0, 1.0), row(1, 3.0), row(2, 3.0), row(3, 2.0)];
    assert_eq!(choose_best(&rows).k, 1);
    let rows = vec![row(0, 1.0), row(1, 3.0), row(2, 3.0 + 1e-12)];
    assert_eq!(choose_best(&rows).k, 2);
}

#[test]
fn stage1_on_the_card_finds_a_multi_step_gait() {
    let r = qpdw_experiments::stage1::run(&ModelParams::default(), &Default::default()).unwrap();
    assert_eq!(r.rows.len(), 181);
    assert!(
        r.best.steps >= 7,
        "stage 1 should find a multi-step gait, got {:?}",
        r.best
    );
    assert!(r.rows.iter().all(|x| x.distance <= r.best.distance));
}

fn points(thetas: &[f64]) -> Vec<StepPoint> {
    thetas
        .iter()
        .enumerate()
        .map(|(n, &theta)| StepPoint {
            n,
            t: n as f64,
            theta,
            omega: 1.0,
            x_hip: 0.0,
            stumble: false,
        })
        .collect()
}

#[test]
fn recovery_counts_steps_until_theta_is_back_within_tolerance() {
    let star = 0.6;
    let near = star + 0.5 * RECOVERY_TOLERANCE;
    let far = star + 3.0 * RECOVERY_TOLERANCE;
    // Push in step 2: θ_3 and θ_4 are off, θ_5 is back → 3 steps.
    let steps = points(&[star, star, star, far, far, near, star]);
    assert_eq!(recovery_steps(&steps, 2, usize::MAX, &[star]), Some(3));
    // Back at once → 1 step.
    let steps = points(&[star, star, star, near]);
    assert_eq!(recovery_steps(&steps, 2, usize::MAX, &[star]), Some(1));
    // Pushed again (step 4) before recovering → not recovered.
    let steps = points(&[star, star, star, far, far, far, near]);
    assert_eq!(recovery_steps(&steps, 2, 4, &[star]), None);
    // A period-2 orbit: back when two strikes follow it in order, in either phase.
    let (a, b) = (0.66, 0.69);
    let steps = points(&[a, b, a, 0.56, 0.72, b, a]);
    assert_eq!(recovery_steps(&steps, 2, usize::MAX, &[a, b]), Some(3));
    assert_eq!(recovery_steps(&steps, 2, usize::MAX, &[b, a]), Some(3));
    // Phase-aware: θ_5 is near a, but θ_6 is near a again (not b), so the walk is not
    // back at 5; it is at 6 (a then b).
    let steps = points(&[a, b, a, 0.56, 0.72, a, a, b]);
    assert_eq!(recovery_steps(&steps, 2, usize::MAX, &[a, b]), Some(4));
    // No orbit (a walk that is not periodic): no recovery.
    assert_eq!(recovery_steps(&steps, 2, usize::MAX, &[]), None);
}

/// Issue 28: the three returned controllers that walk chaotically from (θˢ, ωˢ) have no
/// recovery count (null), whatever their pushed walks do, and are not stable gaits;
/// τ = (1.02, 0.227, 0.92, 0.48) walks a period-2 gait that recovers.
#[test]
fn a_chaotic_walk_has_no_recovery() {
    use qpdw_experiments::stability::{PUSH_STEPS, judge};
    use qpdw_experiments::walks::disturbance;
    let params = ModelParams::default();
    let env = qpdw_experiments::stage1::learning_env(&params).unwrap();
    for tau in [
        [1.3848, 0.2106, 2.5935, 2.4014],
        [1.2388, 0.2366, 0.3271, 0.9324],
        [3.6083, 0.1082, 1.0912, 0.6156],
    ] {
        let t = ControlVector::from_array(tau).unwrap();
        let d = disturbance(&params, env.theta0, env.omega0, t, &PUSH_STEPS, 50).unwrap();
        assert_eq!(d.steady.steps_walked, 50, "{tau:?} walks the cap");
        assert_eq!(
            d.attractor.kind,
            gait_analysis::AttractorKind::Aperiodic,
            "{tau:?}"
        );
        assert!(d.recovery.is_none() && d.mean_recovery.is_none() && d.recovered() == 0);
        let j = judge(&params, &env, t, None, None).unwrap();
        assert!(j.spectral_radius.is_none() && j.mean_recovery.is_none());
        assert!(!j.is_stable_gait());
    }
    let t = ControlVector::from_array([1.02, 0.227, 0.92, 0.48]).unwrap();
    let j = judge(&params, &env, t, None, None).unwrap();
    assert_eq!(j.attractor.period, Some(2));
    assert!(
        j.recovery_all.is_some() && j.spectral_radius.unwrap() < 0.5,
        "{j:?}"
    );
}

/// The recovery deviation sums the distance of θ_n to the nearest attractor value over the
/// steps after the push, up to the next push (hand values).
#[test]
fn recovery_deviation_sums_the_distance_to_the_attractor() {
    use qpdw_experiments::walks::recovery_deviation;
    let steps = points(&[0.5, 0.5, 0.6, 0.52, 0.505, 0.7]);
    // Push in step 1: steps 2, 3, 4 (the next push is at 4): 0.1 + 0.02 + 0.005.
    let d = recovery_deviation(&steps, 1, 4, &[0.5]).unwrap();
    approx::assert_abs_diff_eq!(d, 0.125, epsilon = 1e-12);
    // Two attractor values: the nearer counts (0.52 is 0.02 from 0.5, 0.08 from 0.6).
    let d = recovery_deviation(&steps, 2, 4, &[0.5, 0.6]).unwrap();
    approx::assert_abs_diff_eq!(d, 0.02 + 0.005, epsilon = 1e-12);
    assert_eq!(recovery_deviation(&steps, 1, 4, &[]), None);
}

/// The stable preset (issue 10): on four seeds, the controller it returns after 500
/// episodes walks the 50-step cap deterministically from (θˢ, ωˢ) and its gait is stable
/// (spectral radius below 1), and it was selected by an evaluation inside training.
#[test]
fn the_stable_preset_returns_a_walking_stable_controller() {
    let params = ModelParams::default();
    let cfg = TrainConfig {
        episodes: 500,
        ..config(500, 0)
    };
    let model = learning::knee_free(&params).unwrap();
    let runs = learning::train_many(&model, &cfg, &[0, 1, 2, 3], None, &|| {}).unwrap();
    for r in &runs {
        let judged =
            qpdw_experiments::stability::judge(&params, &cfg.env, cv(r.returned), Some(r), None)
                .unwrap();
        assert_eq!(judged.steps, 50, "seed {}: {judged:?}", r.seed);
        let rho = judged
            .spectral_radius
            .expect("a walking gait has a fixed point");
        assert!(rho < 1.0, "seed {}: spectral radius {rho}", r.seed);
        let at = r.returned_episode.expect("selected by an evaluation");
        let e = r.evaluations.iter().find(|e| e.episode == at).unwrap();
        assert!(
            r.evaluations.iter().all(|o| o.score <= e.score),
            "the returned controller has the best score"
        );
        assert_eq!(
            r.mean_after(at).unwrap(),
            r.returned,
            "τ̄ after that episode"
        );
    }
}

/// The selection score orders walking before stability: a controller that falls scores
/// its steps; one that walks the cap scores more than the cap, the more the more stable.
#[test]
fn the_selection_score_ranks_walking_first_then_stability() {
    let params = ModelParams::default();
    let model = learning::knee_free(&params).unwrap();
    let env = env();
    let passive = evaluation::score_controller(&model, &env, cv([0.0; 4]), None).unwrap();
    assert!(passive.steps < 50);
    assert_eq!(passive.score, passive.steps as f64);
    assert!(passive.pushed_steps.is_none());
    let stable =
        evaluation::score_controller(&model, &env, cv([0.9, 0.2, 0.9, 0.5]), None).unwrap();
    assert_eq!(stable.steps, 50);
    assert!(stable.score > 50.0 && stable.score < 51.0, "{stable:?}");
    let rho = stable.spectral_radius.unwrap();
    assert!(rho < 0.5, "the card's stable example gait: {rho}");
    // Deterministic to the bit; pruning the radius below a better best changes nothing
    // but the (then lower) score.
    let again = evaluation::score_controller(&model, &env, cv([0.9, 0.2, 0.9, 0.5]), None).unwrap();
    assert_eq!(again.score.to_bits(), stable.score.to_bits());
    let pruned =
        evaluation::score_controller(&model, &env, cv([0.9, 0.2, 0.9, 0.5]), Some(51.0)).unwrap();
    assert!(pruned.spectral_radius.is_none() && pruned.score < 51.0);
}

/// Counts the transitions an episode runner simulates (one per walker step).
struct StepCount(u64);

impl<E> pg_rl::training::EpisodeObserver<pg_rl::ActorCritic<4>, E, (), 4> for StepCount {
    type Error = std::convert::Infallible;
    fn on_step(&mut self, _: &pg_rl::training::LearningStep<4>) -> Result<(), Self::Error> {
        self.0 += 1;
        Ok(())
    }
    fn on_episode(
        &mut self,
        _: &pg_rl::training::EpisodeOutcome<4, ()>,
        _: &pg_rl::ActorCritic<4>,
        _: &E,
    ) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// `simulated_steps.learning` is what an instrumented loop over the same learner and
/// environment simulates; a preset without evaluations spends none on them.
#[test]
fn simulated_steps_count_every_step_of_the_learning_episodes() {
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    let spec = Preset::Recommended.spec();
    let cfg = TrainConfig {
        preset: Preset::Recommended,
        ..config(40, 0)
    };
    let run = learning::train_spec(&model, &spec, &cfg, 11).unwrap();
    let mut learner = pg_rl::ActorCritic::from_config(spec.learner.clone(), 11).unwrap();
    let env_cfg = WalkerEnvConfig {
        regularity: spec.regularity,
        ..cfg.env
    };
    let mut env = qpdw_control::WalkerEnv::new(model.clone(), env_cfg).unwrap();
    let mut count = StepCount(0);
    let options = pg_rl::EpisodeOptions {
        max_steps: Some(cfg.env.max_steps),
        ..pg_rl::EpisodeOptions::default()
    };
    for _ in 0..40 {
        learner
            .run_episode_with(&mut env, &options, &mut count)
            .unwrap();
    }
    assert_eq!(run.simulated_steps.learning, count.0);
    assert_eq!(run.simulated_steps.evaluation, 0);
    assert!(count.0 >= 40);
}

/// An evaluation's `simulated_steps` is the sum of what its parts simulate, each
/// instrumented on its own: the undisturbed walk, the pushed walk past the shared first
/// push, and the gait search (counted by a `StepCounter` on the map).
#[test]
fn an_evaluation_counts_its_walks_and_its_gait_search() {
    use qpdw_control::{ControlVector, DisturbanceSchedule, WalkingEpisode};
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    let env = env();
    let tau = [0.9, 0.2, 0.9, 0.5];
    let w = evaluation::EvaluationConfig::stable();
    let score = evaluation::score_controller_with(&model, &env, &w, cv(tau), None).unwrap();
    let control = ControlVector::from_array(tau).unwrap();
    let mut steady = WalkingEpisode::new(model.clone(), env.theta0, env.omega0).unwrap();
    let undisturbed = steady.walk(control, 50).unwrap();
    let pushed = WalkingEpisode::new(model.clone(), env.theta0, env.omega0)
        .unwrap()
        .with_disturbances(DisturbanceSchedule::on_steps([10, 20, 30, 40]))
        .unwrap()
        .walk(control, 50)
        .unwrap();
    let counter = gait_analysis::StepCounter::new();
    let map =
        gait_analysis::StrideMap::new(model.clone(), gait_analysis::Control::Intermittent(control))
            .counting(counter.clone());
    let guess = gait_analysis::encode(&model, &steady.run().state).unwrap();
    let gait = gait_analysis::gait_from_guess(&map, &guess)
        .unwrap()
        .unwrap();
    assert_eq!(score.spectral_radius, Some(gait.spectral_radius));
    assert!(counter.get() > 0);
    let expected = evaluation::steps_simulated(&undisturbed)
        + (evaluation::steps_simulated(&pushed) - 10)
        + counter.get();
    assert_eq!(score.simulated_steps, expected);
}

/// The stable preset's steering state (settled σ, annealed α_p, the region's pulls) is in
/// the checkpoint: a run killed after the learner settled resumes bit for bit.
#[test]
fn resume_after_settling_equals_an_uninterrupted_run() {
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("qpdw-resume-settled-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = config(330, 5);
    let count = std::sync::atomic::AtomicUsize::new(0);
    let killed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        learning::train_seed(&model, &cfg, 2, Some(&dir), &|| {
            if count.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1 == 322 {
                panic!("simulated kill");
            }
        })
    }));
    assert!(killed.is_err(), "the run should have been killed");
    let resumed = learning::train_seed(&model, &cfg, 2, Some(&dir), &|| {}).unwrap();
    let fresh = learning::train_seed(&model, &cfg, 2, None, &|| {}).unwrap();
    // The learner had settled before the kill (σ at the region's σ; from episode 300 on
    // a walking best suffices).
    let region = cfg.preset.spec().trust_region.unwrap();
    assert!(
        fresh.episodes[..320]
            .iter()
            .any(|e| e.sigma == region.sigma),
        "settled before the kill"
    );
    assert_eq!(
        bits(std::slice::from_ref(&resumed)),
        bits(std::slice::from_ref(&fresh))
    );
    assert_eq!(resumed.simulated_steps, fresh.simulated_steps);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A valid τ as the control vector the experiments take.
fn cv(tau: [f64; 4]) -> qpdw_control::ControlVector {
    qpdw_control::ControlVector::from_array(tau).unwrap()
}

/// The tuning entry point holds the same limits as `train`: an episode count past them is
/// a typed error naming the field, before anything is allocated or simulated.
#[test]
fn train_spec_refuses_an_episode_count_past_the_limit() {
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    let cfg = TrainConfig {
        episodes: usize::MAX,
        ..TrainConfig::default()
    };
    let spec = Preset::Stable.spec();
    let err = learning::train_spec(&model, &spec, &cfg, 0).unwrap_err();
    assert!(err.to_string().contains("episodes"), "{err}");
    let err = learning::train_spec_many(&model, &spec, &cfg, &[0, 1]).unwrap_err();
    assert!(err.to_string().contains("episodes"), "{err}");
}

/// The black boxes and the model-based search hold the limits too: a budget or an
/// iteration count past them is refused at once with the field's name (it would
/// otherwise run for ever).
#[test]
fn the_baselines_refuse_budgets_past_the_limits() {
    use qpdw_experiments::baselines::{BlackBox, most_stable, run_black_box, study_black_box};
    let params = ModelParams::default();
    let env = env();
    for learner in BlackBox::ALL {
        let err = run_black_box(&params, &env, learner, 0, usize::MAX).unwrap_err();
        assert!(err.to_string().contains("episodes"), "{err}");
        let err = study_black_box(&params, &env, learner, &[0, 1], 1 << 40).unwrap_err();
        assert!(err.to_string().contains("episodes"), "{err}");
    }
    let err = most_stable(&params, &env, &[[0.9, 0.2, 0.9, 0.5]], usize::MAX).unwrap_err();
    assert!(err.to_string().contains("iterations"), "{err}");
}
