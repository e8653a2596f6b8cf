//! The W_act accuracy driver of docs/performance.md: one controlled walk at the default
//! and training accuracies and at rtol 1e-13 (the reference), with the actuator and
//! disturbance work of each and their relative errors.
//!
//! ```sh
//! cargo run --release --example work_accuracy -- THETA OMEGA AMP,DUR,FLEX,EXT MAX_STEPS [free|locked] [PUSHED,STEPS]
//! ```

use biped_dynamics::{Accuracy, ModelParams, SimOptions, Variant};
use qpdw_control::{ControlVector, DisturbanceSchedule, WalkingEpisode};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 5 {
        return Err("usage: work_accuracy THETA OMEGA AMP,DUR,FLEX,EXT MAX_STEPS [free|locked] [PUSHED,STEPS]".into());
    }
    let theta: f64 = args[1].parse()?;
    let omega: f64 = args[2].parse()?;
    let t: Vec<f64> = args[3]
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    if t.len() != 4 {
        return Err("τ needs four components".into());
    }
    let tau = ControlVector::new(t[0], t[1], t[2], t[3])?;
    let max_steps: usize = args[4].parse()?;
    let variant = match args.get(5).map(String::as_str) {
        None | Some("free") => Variant::KneeFree,
        Some("locked") => Variant::KneeLocked,
        Some(other) => return Err(format!("unknown variant `{other}`").into()),
    };
    let pushed: Vec<usize> = match args.get(6) {
        Some(s) if !s.is_empty() => s.split(',').map(str::parse).collect::<Result<_, _>>()?,
        _ => Vec::new(),
    };
    let run = |options: SimOptions| -> Result<_, Box<dyn std::error::Error>> {
        let model = ModelParams::default().check(variant)?;
        let mut ep = WalkingEpisode::with_options(model, options, theta, omega)?
            .with_disturbances(DisturbanceSchedule::on_steps(pushed.iter().copied()))?;
        let outcome = ep.walk_to_end(tau, max_steps)?;
        let s = ep.summary();
        Ok((
            outcome,
            s.steps_walked,
            s.stumbles,
            s.w_act,
            s.w_dist,
            s.c_mt,
            s.distance,
        ))
    };
    let restep = std::env::var_os("RESTEP").is_some();
    let run = |mut o: SimOptions| {
        if restep {
            o.event_state = biped_dynamics::integrate::EventState::Restep;
        }
        run(o)
    };
    let mut reference = SimOptions::default();
    reference.tolerances.rtol = 1e-13;
    reference.tolerances.atol = 1e-15;
    let r = run(reference)?;
    println!(
        "reference rtol 1e-13: {} after {} steps ({} stumbles), W_act {:.12} J, W_dist {:.12} J, c_mt {:?}, d {:.12} m",
        r.0, r.1, r.2, r.3, r.4, r.5, r.6
    );
    for accuracy in Accuracy::ALL {
        let a = run(SimOptions::with_accuracy(accuracy))?;
        let rel = |x: f64, y: f64| {
            if y == 0.0 {
                (x - y).abs()
            } else {
                ((x - y) / y).abs()
            }
        };
        println!(
            "{:>8}: {} after {} steps, W_act {:.12} J (rel. error {:.2e}), W_dist {:.12} J ({:.2e}), c_mt rel. error {:.2e}, d {:.2e} m",
            accuracy.name(),
            a.0,
            a.1,
            a.3,
            rel(a.3, r.3),
            a.4,
            rel(a.4, r.4),
            rel(a.5.unwrap_or(0.0), r.5.unwrap_or(0.0)),
            (a.6 - r.6).abs()
        );
    }
    Ok(())
}
