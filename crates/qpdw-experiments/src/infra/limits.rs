//! The input contract of the experiments: a documented upper bound on every size, and
//! the admissible range of every number given on the command line, checked **before**
//! anything is allocated, computed or written (docs/reliability.md).
//!
//! Each bound keeps the worst accepted request within hours of CPU time and a few
//! hundred MB of memory on a two-core machine (about 4000 simulated steps/s per core,
//! 2–4 ms per learning episode, about 100 bytes of history per episode). A value out of
//! range is a [`LimitError`] naming the setting, the value and the allowed range.
//!
//! The Python binding uses these bounds as the command line does, and keeps its own
//! (vector environments, trajectory samples, action boxes, initial-state noise) in
//! `qpdw-py`'s `bounds` module.

use std::fmt::Display;

/// Most seeds of one `train` or `report` run.
pub const MAX_SEEDS: usize = 1024;
/// Most learning episodes per seed.
pub const MAX_EPISODES: usize = 100_000;
/// Most learning episodes of one run in total (seeds × episodes × presets): about an
/// hour on two cores and ~100 MB of history.
pub const MAX_TOTAL_EPISODES: usize = 1_000_000;
/// Most phases of a training run's walker schedule, ramps expanded (each phase holds one
/// checked walker, well under a kilobyte; and a ramp changing every episode of a long
/// run is already more than any experiment needs).
pub const MAX_SCHEDULE_PHASES: usize = 10_000;
/// Most heel strikes of one `simulate` run (a few seconds; about 130 bytes of JSON per
/// step: 257 kB measured for 2000 steps of the card's closed loop).
pub const MAX_SIM_STEPS: usize = 10_000;
/// Most pushed steps of one run.
pub const MAX_PUSHES: usize = 1_000;
/// Largest |ω| of an initial condition \[rad/s\] (the card's ωˢ is about 1).
pub const MAX_ABS_OMEGA: f64 = 100.0;
/// Most grid points per axis of `basin`.
pub const MAX_BASIN_N: usize = 500;
/// Largest step cap per start of `basin`.
pub const MAX_BASIN_STEPS: usize = 1_000;
/// Most simulated steps of one basin scan (n² × step cap): about 40 CPU-minutes.
pub const MAX_BASIN_WORK: usize = 10_000_000;
/// Highest slope an upward continuation may reach \[rad\] (17°; a few hundred points at
/// the default step of 0.001 rad).
pub const MAX_CONTINUATION_SLOPE: f64 = 0.3;
/// Largest torque of a control vector \[N·m\] (τ_HipAmp, τ_KneFlx, τ_KneExt; the
/// learned ones are about 1 N·m on a 6 kg walker).
pub const MAX_TORQUE: f64 = 100.0;
/// Longest hip pulse τ_HipDur \[s\] (a step lasts well under a second).
pub const MAX_PULSE_DURATION: f64 = 10.0;

/// Most frames of one `animate` run, counted for the longest walk the step cap allows
/// (fps × [`MAX_STEP_DURATION`] × max-steps): about 500 bytes of memory each while
/// recording and rendering (measured: 35 700 frames, 18 MB peak resident memory, for
/// `qpdw animate --tau 1,0.2,0.9,0.5 --fps 1000`), so at most ~250 MB.
pub const MAX_ANIMATION_FRAMES: f64 = 500_000.0;
/// The longest step a walk can take \[s\]: the simulator ends a longer one as stalled
/// (`SimOptions::stall_time`, model: 3 s).
pub const MAX_STEP_DURATION: f64 = 3.0;
/// Lowest and highest frame rates of `animate --fps` \[1/s\].
pub const ANIMATION_FPS: (f64, f64) = (1.0, 1000.0);
/// Slowest and fastest playback of `animate --speed` (1 = real time).
pub const ANIMATION_SPEED: (f64, f64) = (0.1, 2.0);
/// Longest `animate --title` \[characters\].
pub const MAX_TITLE_CHARS: usize = 200;

/// A setting outside its documented range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LimitError {
    /// The value is outside the allowed range.
    #[error("`{field}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Setting name (as on the command line, without the dashes).
        field: &'static str,
        /// The value given.
        value: String,
        /// The allowed range, in words.
        allowed: String,
    },
}

/// A float as typed, short (`1e300`, not 301 digits): the value of a [`LimitError`].
pub fn real(x: f64) -> String {
    format!("{x:?}")
}

/// A [`LimitError::OutOfRange`] for `field` = `value`, allowed `allowed` (also for the
/// Python binding's own bounds, which use this crate's error).
pub fn out_of_range(field: &'static str, value: impl Display, allowed: impl Display) -> LimitError {
    LimitError::OutOfRange {
        field,
        value: value.to_string(),
        allowed: allowed.to_string(),
    }
}

/// `lo ≤ value ≤ hi` for a count.
pub fn count(field: &'static str, value: usize, lo: usize, hi: usize) -> Result<(), LimitError> {
    if value < lo || value > hi {
        return Err(out_of_range(field, value, format!("{lo} ≤ {field} ≤ {hi}")));
    }
    Ok(())
}

/// The seeds `first, first + 1, …` (`n` of them), refusing a range that would wrap past
/// `u64::MAX` or hold more than [`MAX_SEEDS`].
pub fn seed_range(first: u64, n: usize) -> Result<Vec<u64>, LimitError> {
    count("seeds", n, 1, MAX_SEEDS)?;
    let last = first.checked_add(n as u64 - 1).ok_or_else(|| {
        out_of_range(
            "seed",
            first,
            format!(
                "seed + seeds − 1 ≤ {} (the seed range must not wrap)",
                u64::MAX
            ),
        )
    })?;
    Ok((first..=last).collect())
}

/// A learning run: seeds, episodes per seed, checkpoint interval, presets trained.
pub fn train(
    seeds: usize,
    episodes: usize,
    checkpoint_every: usize,
    presets: usize,
) -> Result<(), LimitError> {
    count("seeds", seeds, 1, MAX_SEEDS)?;
    count("episodes", episodes, 1, MAX_EPISODES)?;
    // An interval beyond the run is fine: the last episode always writes a checkpoint.
    count("checkpoint-every", checkpoint_every, 0, MAX_EPISODES)?;
    count("presets", presets, 1, 64)?;
    let total = seeds
        .checked_mul(episodes)
        .and_then(|x| x.checked_mul(presets));
    if total.is_none_or(|t| t > MAX_TOTAL_EPISODES) {
        return Err(out_of_range(
            "episodes",
            episodes,
            format!(
                "seeds × episodes × presets ≤ {MAX_TOTAL_EPISODES} (here {seeds} × {episodes} × {presets})"
            ),
        ));
    }
    Ok(())
}

/// An initial condition (θ, ω) of card §5.
pub fn initial_condition(theta: f64, omega: f64) -> Result<(), LimitError> {
    if !(theta.is_finite() && theta.abs() < std::f64::consts::PI) {
        return Err(out_of_range(
            "theta",
            real(theta),
            "a finite θ with |θ| < π rad",
        ));
    }
    if !(omega.is_finite() && omega.abs() <= MAX_ABS_OMEGA) {
        return Err(out_of_range(
            "omega",
            real(omega),
            format!("a finite ω with |ω| ≤ {MAX_ABS_OMEGA} rad/s"),
        ));
    }
    Ok(())
}

/// A full-state start φ1…φ4, φ̇1…φ̇4 (`simulate --state`): eight numbers, the angles
/// finite with |φ| < π rad and the rates finite with |φ̇| ≤ [`MAX_ABS_OMEGA`], the
/// bounds of `--theta` and `--omega`.
pub fn full_state(v: &[f64]) -> Result<(), LimitError> {
    if v.len() != 8 {
        return Err(out_of_range(
            "state",
            format!("{} numbers", v.len()),
            "8 comma-separated numbers (4 angles, 4 rates)",
        ));
    }
    for (i, &x) in v.iter().enumerate() {
        let (ok, allowed) = if i < 4 {
            (
                x.is_finite() && x.abs() < std::f64::consts::PI,
                format!("a finite angle with |φ{}| < π rad", i + 1),
            )
        } else {
            (
                x.is_finite() && x.abs() <= MAX_ABS_OMEGA,
                format!("a finite rate with |φ̇{}| ≤ {MAX_ABS_OMEGA} rad/s", i - 3),
            )
        };
        if !ok {
            return Err(out_of_range(
                "state",
                format!("{} (component {})", real(x), i + 1),
                allowed,
            ));
        }
    }
    Ok(())
}

/// A `simulate` run: the (θ, ω) initial condition when the run starts from one (a
/// full-state start is checked by the simulator itself, model §5), step cap and pushed
/// steps.
pub fn simulate(
    theta_omega: Option<(f64, f64)>,
    max_steps: usize,
    pushes: &[usize],
) -> Result<(), LimitError> {
    if let Some((theta, omega)) = theta_omega {
        initial_condition(theta, omega)?;
    }
    count("max-steps", max_steps, 1, MAX_SIM_STEPS)?;
    pushes_within(pushes, max_steps)
}

/// Pushed steps: at most [`MAX_PUSHES`] of them, each within the step cap.
pub fn pushes_within(pushes: &[usize], max_steps: usize) -> Result<(), LimitError> {
    count("disturb-steps", pushes.len(), 0, MAX_PUSHES)?;
    if let Some(&bad) = pushes.iter().find(|&&s| s > max_steps) {
        return Err(out_of_range(
            "disturb-steps",
            bad,
            format!("a step ≤ the step cap {max_steps}"),
        ));
    }
    Ok(())
}

/// A control vector τ = amp,dur,flex,ext given on the command line: four finite,
/// non-negative numbers, torques ≤ [`MAX_TORQUE`], the pulse ≤ [`MAX_PULSE_DURATION`].
pub fn tau(v: &[f64]) -> Result<[f64; 4], LimitError> {
    let a: [f64; 4] = v.try_into().map_err(|_| {
        out_of_range(
            "tau",
            format!("{v:?}"),
            "4 comma-separated numbers amp,dur,flex,ext",
        )
    })?;
    const FIELDS: [(&str, f64, &str); 4] = [
        ("tau.hip_amplitude", MAX_TORQUE, "N·m"),
        ("tau.hip_duration", MAX_PULSE_DURATION, "s"),
        ("tau.knee_flex", MAX_TORQUE, "N·m"),
        ("tau.knee_extend", MAX_TORQUE, "N·m"),
    ];
    for (&x, (field, max, unit)) in a.iter().zip(FIELDS) {
        if !(x.is_finite() && (0.0..=max).contains(&x)) {
            return Err(out_of_range(
                field,
                real(x),
                format!("0 ≤ {field} ≤ {max} {unit}"),
            ));
        }
    }
    Ok(a)
}

/// A `slope` given on the command line (the parameter check gives the same range; this
/// names the flag).
pub fn slope(value: f64) -> Result<(), LimitError> {
    let max = biped_dynamics::MAX_ABS_SLOPE;
    if !(value.is_finite() && value.abs() < max) {
        return Err(out_of_range("slope", real(value), "|slope| < π/4 rad"));
    }
    Ok(())
}

/// An `animate` run, everything checked before the walk is recorded (or its τ
/// learned): the initial condition if given, the step cap (as `simulate`'s), the pushed
/// steps, the frame rate, the playback speed, the number of frames the longest walk of
/// that cap would give ([`MAX_ANIMATION_FRAMES`]) and the title ([`title`]).
pub fn animate(
    theta: Option<f64>,
    omega: Option<f64>,
    max_steps: usize,
    pushes: &[usize],
    fps: f64,
    speed: f64,
    title: Option<&str>,
) -> Result<(), LimitError> {
    // Each of θ and ω may be given alone (the other keeps stage 1's value).
    initial_condition(theta.unwrap_or(0.0), omega.unwrap_or(0.0))?;
    count("max-steps", max_steps, 1, MAX_SIM_STEPS)?;
    pushes_within(pushes, max_steps)?;
    let (lo, hi) = ANIMATION_FPS;
    if !(fps.is_finite() && (lo..=hi).contains(&fps)) {
        return Err(out_of_range("fps", real(fps), format!("{lo} ≤ fps ≤ {hi}")));
    }
    let (lo, hi) = ANIMATION_SPEED;
    if !(speed.is_finite() && (lo..=hi).contains(&speed)) {
        return Err(out_of_range(
            "speed",
            real(speed),
            format!("{lo} ≤ speed ≤ {hi}"),
        ));
    }
    let frames = fps * MAX_STEP_DURATION * max_steps as f64;
    if frames > MAX_ANIMATION_FRAMES {
        return Err(out_of_range(
            "max-steps",
            max_steps,
            format!(
                "fps × {MAX_STEP_DURATION} s × max-steps ≤ {MAX_ANIMATION_FRAMES} frames (here fps = {}: max-steps ≤ {})",
                real(fps),
                (MAX_ANIMATION_FRAMES / (fps * MAX_STEP_DURATION)).floor()
            ),
        ));
    }
    title.map(self::title).transpose()?;
    Ok(())
}

/// A caption drawn into an SVG or HTML file: at most [`MAX_TITLE_CHARS`] characters
/// and no control characters (XML 1.0 has no way to write most of them, not even as
/// character references, so the file would not be well-formed).
pub fn title(text: &str) -> Result<(), LimitError> {
    let n = text.chars().count();
    if n > MAX_TITLE_CHARS {
        return Err(out_of_range(
            "title",
            format!("a text of {n} characters"),
            format!("at most {MAX_TITLE_CHARS} characters"),
        ));
    }
    if let Some(c) = text.chars().find(|c| c.is_control()) {
        return Err(out_of_range(
            "title",
            format!("{:?}", text),
            format!("text without control characters (found U+{:04X})", c as u32),
        ));
    }
    Ok(())
}

/// A basin scan of `n` × `n` starts with a step cap of `max_steps` each.
pub fn basin(n: usize, max_steps: usize) -> Result<(), LimitError> {
    count("n", n, 1, MAX_BASIN_N)?;
    count("max-steps", max_steps, 1, MAX_BASIN_STEPS)?;
    if n * n * max_steps > MAX_BASIN_WORK {
        return Err(out_of_range(
            "max-steps",
            max_steps,
            format!("n² × max-steps ≤ {MAX_BASIN_WORK} (here n = {n})"),
        ));
    }
    Ok(())
}

/// The end `to` of an upward slope continuation starting at `start`.
pub fn continuation_to(to: f64, start: f64) -> Result<(), LimitError> {
    if !(to.is_finite() && to > start && to <= MAX_CONTINUATION_SLOPE) {
        return Err(out_of_range(
            "to",
            real(to),
            format!(
                "{start} < to ≤ {MAX_CONTINUATION_SLOPE} rad (the upward continuation starts at {start})"
            ),
        ));
    }
    Ok(())
}

/// The worker threads to start for a request of `requested`, capped at the cores
/// available (`available`); a warning says so when the request was cut.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Threads {
    /// Threads to start.
    pub count: usize,
    /// Set when the request was more than the cores available.
    pub warning: Option<String>,
}

/// See [`Threads`]; zero threads is refused.
pub fn threads(requested: usize, available: usize) -> Result<Threads, LimitError> {
    let available = available.max(1);
    if requested == 0 {
        return Err(out_of_range(
            "threads",
            requested,
            format!("1 ≤ threads (at most {available} are used: the cores available)"),
        ));
    }
    if requested > available {
        return Ok(Threads {
            count: available,
            warning: Some(format!(
                "--threads {requested} is more than the {available} cores available: using {available}"
            )),
        });
    }
    Ok(Threads {
        count: requested,
        warning: None,
    })
}

/// The cores available to this process (1 if unknown).
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Most Nelder–Mead iterations of a learner option `evaluation.polish_iterations`
/// (each one walks the closed loop; the presets use 0).
pub const MAX_POLISH_ITERATIONS: usize = 10_000;
/// Most redraws of a learner option `learner.policy.max_redraws` (10 times the
/// presets' 10 000; each redraw is one Gaussian sample, drawn per episode).
pub const MAX_POLICY_REDRAWS: u64 = 100_000;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_ranges_refuse_zero_wrap_and_excess() {
        assert_eq!(seed_range(5, 3).unwrap(), vec![5, 6, 7]);
        assert_eq!(seed_range(u64::MAX, 1).unwrap(), vec![u64::MAX]);
        assert!(seed_range(0, 0).is_err());
        assert!(seed_range(u64::MAX, 2).is_err());
        assert!(seed_range(0, MAX_SEEDS + 1).is_err());
        assert!(seed_range(0, usize::MAX).is_err());
    }

    #[test]
    fn train_budget_names_the_setting() {
        assert!(train(16, 1000, 50, 1).is_ok());
        let e = train(16, 0, 0, 1).unwrap_err().to_string();
        assert!(e.contains("episodes") && e.contains("= 0"), "{e}");
        assert!(train(1024, 100_000, 0, 1).is_err(), "over the total budget");
        assert!(
            train(1, 10, 50, 1).is_ok(),
            "the default interval on a short run"
        );
        assert!(train(1, 10, MAX_EPISODES + 1, 1).is_err());
        assert!(train(usize::MAX, usize::MAX, 0, usize::MAX).is_err());
    }

    #[test]
    fn threads_are_capped_with_a_warning() {
        assert_eq!(threads(1, 2).unwrap().count, 1);
        let t = threads(10_000, 2).unwrap();
        assert_eq!(t.count, 2);
        assert!(t.warning.unwrap().contains("10000"));
        assert!(threads(0, 2).is_err());
    }

    #[test]
    fn animations_are_bounded_before_recording() {
        assert!(animate(None, None, 50, &[10], 60.0, 1.0, Some("walk")).is_ok());
        assert!(animate(Some(0.5), Some(1.0), 50, &[], 1000.0, 2.0, None).is_ok());
        let e = animate(None, None, 1_000_000_000, &[], 60.0, 1.0, None).unwrap_err();
        assert!(e.to_string().contains("max-steps"), "{e}");
        let e = animate(None, None, 100_000, &[], 1000.0, 1.0, None).unwrap_err();
        assert!(e.to_string().contains("max-steps"), "{e}");
        let e = animate(None, None, 200, &[], 1000.0, 1.0, None).unwrap_err();
        assert!(e.to_string().contains("max-steps ≤ 166"), "{e}");
        assert!(animate(None, None, 166, &[], 1000.0, 1.0, None).is_ok());
        let e = animate(None, Some(1e300), 50, &[], 60.0, 1.0, None).unwrap_err();
        assert!(
            e.to_string().contains("omega") && e.to_string().contains("1e300"),
            "{e}"
        );
        assert!(animate(Some(4.0), None, 50, &[], 60.0, 1.0, None).is_err());
        assert!(animate(None, None, 50, &[51], 60.0, 1.0, None).is_err());
        for fps in [0.0, 1001.0, f64::NAN] {
            assert!(
                animate(None, None, 50, &[], fps, 1.0, None).is_err(),
                "{fps}"
            );
        }
        assert!(animate(None, None, 50, &[], 60.0, 0.0, None).is_err());
        let e = animate(None, None, 50, &[], 60.0, 1.0, Some("a\u{1b}b")).unwrap_err();
        assert!(e.to_string().contains("U+001B"), "{e}");
        assert!(title(&"x".repeat(201)).is_err() && title(&"é".repeat(200)).is_ok());
        assert_eq!(
            MAX_STEP_DURATION,
            biped_dynamics::SimOptions::default().stall_time,
            "the frame bound counts the simulator's longest step"
        );
    }

    #[test]
    fn numbers_are_refused_outside_their_ranges() {
        assert!(simulate(Some((0.5, 1.0)), 50, &[10]).is_ok());
        assert!(simulate(Some((0.5, 1e300)), 50, &[]).is_err());
        assert!(simulate(Some((4.0, 1.0)), 50, &[]).is_err());
        assert!(simulate(Some((0.5, 1.0)), 1_000_000_000, &[]).is_err());
        assert!(simulate(Some((0.5, 1.0)), 50, &[51]).is_err());
        assert!(simulate(None, 50, &[]).is_ok());
        assert!(continuation_to(0.08, 0.03).is_ok());
        for bad in [-1.0, 0.03, 2.0, f64::NAN] {
            assert!(continuation_to(bad, 0.03).is_err(), "{bad}");
        }
        assert!(basin(100, 20).is_ok());
        assert!(basin(usize::MAX, 20).is_err());
        assert!(basin(500, 1000).is_err(), "over the work budget");
        assert!(slope(0.03).is_ok() && slope(1.0).is_err());
        assert_eq!(tau(&[1.0, 0.2, 0.9, 0.5]).unwrap(), [1.0, 0.2, 0.9, 0.5]);
        assert!(tau(&[1.0, 0.2]).is_err());
        let e = tau(&[1.0, 0.2, 1e300, 0.5]).unwrap_err().to_string();
        assert!(e.contains("tau.knee_flex") && e.contains("1e300"), "{e}");
        assert!(tau(&[-1.0, 0.0, 0.0, 0.0]).is_err());
        assert!(tau(&[1.0, 11.0, 0.0, 0.0]).is_err());
    }
}
