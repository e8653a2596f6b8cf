//! Trains the knee walker with the default learner (`adaptive`) for 500 episodes (one
//! seed), then
//! evaluates the controller it returns (walk, spectral radius, push recovery, c_mt) and
//! writes its figures.
//!
//! ```sh
//! cargo run --release --example train_knee_walker [-- SEED [OUT_DIR]]
//! ```
//!
//! This example demonstrates: stage 1 (finding ωˢ with the knee-locked walker), online
//! learning of the intermittent controller's τ̄ with `pg-rl` on the knee-free walker
//! (evaluations of τ̄ steer the policy, which settles on a stable gait: its own
//! stochastic episodes walk at the end, and its final τ̄ is what it returns), and the
//! deterministic
//! evaluation of the returned gait (steps, ⟨θ_n⟩, c_mt, spectral radius of the
//! step-to-step map, recovery after the card's pushes) with the figures of Fig. 8–10, and the
//! returned gait animated (`figures/learned_gait.html`, a viewer to open in a browser,
//! and `learned_gait.svg`).

use std::path::PathBuf;
use std::time::Instant;

use qpdw::biped_dynamics::ModelParams;
use qpdw::qpdw_control::{ControlVector, WalkerEnvConfig};
use qpdw::qpdw_experiments::animate::{self, AnimationSpec, RenderOptions};
use qpdw::qpdw_experiments::figures::{self, Outputs};
use qpdw::qpdw_experiments::learning::{Preset, SeedRun, TrainConfig};
use qpdw::qpdw_experiments::stability::{self, ReturnedController};
use qpdw::qpdw_experiments::{learning_summary, progress, stage1, walks};

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

fn main() -> AnyResult<()> {
    let mut args = std::env::args().skip(1);
    let seed: u64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(0);
    let out_dir = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "out/train_knee_walker".into()),
    );
    let out = Outputs::under(&out_dir);
    let params = ModelParams::default();

    let start = Instant::now();
    let s1 = stage1::run(&params, &stage1::Stage1Config::default())?;
    println!(
        "stage 1: ωˢ = {:.0}°/s walks {} steps knee-locked",
        s1.best.omega.to_degrees(),
        s1.best.steps
    );
    let env = s1.learning_env();
    let config = TrainConfig {
        preset: Preset::default(),
        episodes: 500,
        env,
        checkpoint_every: 0,
        ..TrainConfig::default()
    };
    let (run, judged) = train(&params, &config, seed)?;
    write_outputs(&params, &config, &run, seed, &out)?;
    println!("{}", stability_line(&judged));
    println!(
        "figures in {} (total {:.2} s)",
        out.figures.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Trains one seed with a progress bar and prints what the learner returns.
fn train(
    params: &ModelParams,
    config: &TrainConfig,
    seed: u64,
) -> AnyResult<(SeedRun, ReturnedController)> {
    let label = format!("training ({})", config.preset.name());
    let bar = progress::bar(config.episodes as u64, &label, true);
    let t_train = Instant::now();
    let (run, judged) = stability::learn_tau(params, config, seed, None, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let train_time = t_train.elapsed();
    let tau_bar = run.returned;
    println!(
        "trained {} episodes (seed {seed}) in {:.2} s; first 20-step episode: {}",
        run.episodes.len(),
        train_time.as_secs_f64(),
        run.first_success(config.env.max_steps)
            .map_or("none".into(), |i| (i + 1).to_string())
    );
    println!(
        "returned τ̄ (best evaluation, after {} episodes) = (τ_HipAmp {:.3} N·m, τ_HipDur {:.3} s, τ_KneFlx {:.3} N·m, τ_KneExt {:.3} N·m)",
        run.returned_episode.map_or("all".into(), |e| e.to_string()),
        tau_bar[0],
        tau_bar[1],
        tau_bar[2],
        tau_bar[3]
    );
    let final_tau = run.mean_after(run.episodes.len()).unwrap_or([0.0; 4]);
    let steps = run.simulated_steps;
    println!(
        "the learner's own policy: final τ̄ = ({:.3}, {:.3}, {:.3}, {:.3}){}; {:.0} % of the last {} \
         episodes reach the {}-step cap; {} walker steps simulated ({} learning, {} evaluation: {:.0} %)",
        final_tau[0],
        final_tau[1],
        final_tau[2],
        final_tau[3],
        if final_tau == tau_bar {
            " (the returned one)"
        } else {
            ""
        },
        100.0 * stability::walking_rate_end(&run, config.env.max_steps),
        stability::WALKING_RATE_WINDOW,
        config.env.max_steps,
        steps.total(),
        steps.learning,
        steps.evaluation,
        100.0 * steps.evaluation_share()
    );
    Ok((run, judged))
}

/// The learning data, Fig. 8–10 and the animated gait, with the gait's summary printed.
fn write_outputs(
    params: &ModelParams,
    config: &TrainConfig,
    run: &SeedRun,
    seed: u64,
    out: &Outputs,
) -> AnyResult<()> {
    std::fs::create_dir_all(&out.data)?;
    std::fs::create_dir_all(&out.figures)?;
    let runs = std::slice::from_ref(run);
    let summary = learning_summary::summarize_learning(params, config, runs)?;
    figures::write_learning(config.preset, runs, &summary, out, true)?;
    figures::write_fig8(&[(config.preset, vec![run.clone()])], out)?;
    let tau = ControlVector::from_array(run.returned)?;
    let gait = walks::learned_gait(params, &config.env, tau)?;
    figures::write_gait(&gait, params, out)?;
    let energy = walks::energy(params, &gait.summary);
    println!(
        "deterministic gait: {} steps ({}), ⟨θ_n⟩ = {}, c_mt = {}",
        gait.summary.steps_walked,
        gait.summary.outcome.name(),
        walks::steady_theta(&gait.summary.steps).map_or("–".into(), |t| format!("{t:.3} rad")),
        energy.c_mt.map_or("–".into(), |c| format!("{c:.3}"))
    );
    animate_gait(params, &config.env, tau, seed, out)
}

/// The learned gait animated: open the HTML file in a browser to watch it.
fn animate_gait(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    seed: u64,
    out: &Outputs,
) -> AnyResult<()> {
    let spec = AnimationSpec {
        title: format!("Learned gait (stable learner, seed {seed}, 500 episodes)"),
        ..AnimationSpec::new(env.theta0, env.omega0, tau, 50)
    };
    let (_, files) = animate::save_pair(
        params,
        &spec,
        &RenderOptions::default(),
        &out.figures,
        "learned_gait",
    )?;
    for (path, bytes) in &files {
        println!("animation: {} ({} kB)", path.display(), bytes / 1000);
    }
    Ok(())
}

/// The returned controller's stability: the attractor of its walk, and for a periodic
/// gait the spectral radius and push recovery (a walk that is not periodic has neither).
fn stability_line(judged: &ReturnedController) -> String {
    let (Some(r), Some(p)) = (judged.spectral_radius, judged.period) else {
        return format!(
            "stability: the walk is {} (no period up to 16 repeats): not a stable gait, no \
             spectral radius and no recovery count",
            judged.attractor.label()
        );
    };
    format!(
        "stability: periodic gait, period {p}, spectral radius of the step-to-step map {r:.3}; \
         mean recovery after the pushes on steps {:?}: {} ({} of {} pushes recovered){}",
        stability::PUSH_STEPS,
        judged
            .mean_recovery
            .map_or("– (none recovered)".into(), |m| format!("{m:.2} steps")),
        judged.recovered,
        stability::PUSH_STEPS.len(),
        if judged.is_stable_gait() {
            ": a stable gait"
        } else {
            ""
        }
    )
}
