//! The cost driver of docs/performance.md: one 20-step controlled knee-free episode,
//! τ = (1.0, 0.2, 0.9, 0.5) from (π/6, 65π/180), at a named accuracy; prints the
//! integrator's counters (right-hand-side and guard evaluations, steps, events).
//!
//! A second argument `restep` takes the event states from a re-step instead of the
//! dense output (`EventState::Restep`, for the before/after of docs/performance.md).
//!
//! ```sh
//! cargo run --release --example episode_cost [-- default|training [restep]]
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/episode_cost training     # instruction count
//! ```

use biped_dynamics::{
    Accuracy, ModelParams, SimOptions, StepOutcome, Variant, WalkProgress, Walker,
};
use qpdw_control::{ControlVector, IntermittentController};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "default".to_string());
    let accuracy = Accuracy::from_name(&name)
        .ok_or_else(|| format!("unknown accuracy `{name}` (default or training)"))?;
    let model = ModelParams::default().check(Variant::KneeFree)?;
    let tau = ControlVector::new(1.0, 0.2, 0.9, 0.5)?;
    let mut run =
        WalkProgress::from_initial(&model, std::f64::consts::FRAC_PI_6, 65f64.to_radians())?;
    let mut options = SimOptions::with_accuracy(accuracy);
    if std::env::args().nth(2).as_deref() == Some("restep") {
        options.event_state = biped_dynamics::integrate::EventState::Restep;
    }
    let mut walker = Walker::with_options(model, options)?;
    let mut controller = IntermittentController::new(tau, Variant::KneeFree);
    let mut steps = 0;
    while steps < 20 {
        match walker.step(&mut run, &mut controller, &mut ())? {
            StepOutcome::HeelStrike(_) => steps += 1,
            StepOutcome::Failed(f) => return Err(format!("failed: {:?}", f.failure).into()),
        }
    }
    let s = walker.integrator_stats();
    println!(
        "accuracy {name}: {steps} steps; per step {:.0} rhs evaluations, {:.0} guard evaluations, \
         {:.1} accepted + {:.1} rejected integrator steps, {:.1} events, {:.1} dense outputs, \
         {:.1} event re-steps",
        s.rhs_evals as f64 / 20.0,
        s.guard_evals as f64 / 20.0,
        s.accepted_steps as f64 / 20.0,
        s.rejected_steps as f64 / 20.0,
        s.events as f64 / 20.0,
        s.dense_outputs as f64 / 20.0,
        s.event_steps as f64 / 20.0,
    );
    Ok(())
}
