//! The grazing resolution (model §4, revision 5): every excursion of a guard beyond its
//! level that lasts [`Tolerances::graze_resolution`] (1 ms) or longer is found, however
//! the integrator's steps fall, for guards screened on the Hermite interpolant
//! (kinematic ones) and for guards screened on the stage samples (forces) alike.
//!
//! The system is a clock, x' = 1, which DOP853 integrates exactly, so its steps grow to
//! h_max (here 100 ms, a hundred times the excursion) and the excursion's phase inside
//! a step is whatever the test places. The guard 1 − 2·exp(−((x − t_c)/w)²) with
//! w = r/√ln 2, r = 0.5 ms, is below zero for exactly 1 ms around t_c and flat (1 to
//! 1e-11) a few milliseconds away, so samples outside the excursion show nothing of it;
//! the test slides t_c over 400 phases of the long steps and requires the crossing
//! t_c − r every time (and shows that the ten fixed samples per step, an infinite
//! resolution, miss most of them). With a rate bound (`HybridOde::guard_rate_bounds`)
//! the steps far from the excursion are proven free and not sampled; the excursions are
//! still all found, at the same times, and a bound that lies (zero) loses them, so the
//! proof is what skips the samples.

use hybrid_ode::{
    Direction, Dop853, GuardSpec, HybridOde, StageSampled, StepRegion, StopCause, Tolerances,
};

/// Half the excursion's length \[s\].
const R: f64 = 0.5e-3;

struct ClockWithDip {
    /// The excursion's centre \[s\].
    centre: f64,
    /// Whether the guard is stage-sampled (a force) rather than interpolant-sampled.
    stage_sampled: bool,
    /// The rate bound the system declares.
    bound: Bound,
}

#[derive(Clone, Copy, PartialEq)]
enum Bound {
    /// None (the default: every step sampled).
    None,
    /// The true bound over the step's box.
    Exact,
    /// Zero, a lie: every step looks free.
    Zero,
}

fn width() -> f64 {
    R / std::f64::consts::LN_2.sqrt()
}

impl ClockWithDip {
    fn value(&self, x: f64) -> f64 {
        1.0 - 2.0 * (-((x - self.centre) / width()).powi(2)).exp()
    }

    /// max |g'(x)| over `[lo, hi]` per unit rate of x: g' = (4/w)·u·exp(−u²) with
    /// u = (x − t_c)/w; |u|·exp(−u²) peaks at |u| = 1/√2 and is monotone on either side.
    fn slope_bound(&self, lo: f64, hi: f64) -> f64 {
        let w = width();
        let (u_lo, u_hi) = ((lo - self.centre) / w, (hi - self.centre) / w);
        let phi = |u: f64| u.abs() * (-u * u).exp();
        let peak = std::f64::consts::FRAC_1_SQRT_2;
        let holds_peak = (u_lo <= peak && peak <= u_hi) || (u_lo <= -peak && -peak <= u_hi);
        let m = if holds_peak {
            phi(peak)
        } else {
            phi(u_lo).max(phi(u_hi))
        };
        4.0 / w * m
    }
}

impl HybridOde<1> for ClockWithDip {
    fn rhs(&self, _t: f64, _y: &[f64; 1], dy: &mut [f64; 1]) {
        dy[0] = 1.0;
    }
    fn num_guards(&self) -> usize {
        1
    }
    fn guard_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::grazing(Direction::Falling)
    }
    fn guards(&self, _t: f64, y: &[f64; 1], out: &mut [f64]) {
        out[0] = self.value(y[0]);
    }
    fn grazing_guards(&self, t: f64, y: &[f64; 1], out: &mut [f64]) {
        // A stage-sampled guard is one the cheap screen cannot give (it would need the
        // right-hand side's solve).
        if !self.stage_sampled {
            self.guards(t, y, out);
        }
    }
    fn guard_rate_bounds(&self, region: &StepRegion<1>, out: &mut [f64]) {
        out[0] = match self.bound {
            Bound::None => f64::INFINITY,
            Bound::Exact => self.slope_bound(region.y_lo[0], region.y_hi[0]) * region.rate[0],
            Bound::Zero => 0.0,
        };
    }
}

impl StageSampled<1> for ClockWithDip {
    fn stage_sampled_guards(&self) -> u64 {
        u64::from(self.stage_sampled)
    }
    fn rhs_sampled(&self, t: f64, y: &[f64; 1], dy: &mut [f64; 1], samples: &mut [f64]) {
        self.rhs(t, y, dy);
        self.guards(t, y, samples);
    }
}

/// Over 400 centres in [0.3, 0.7]: how many excursions are found at t_c − r (to 1e-9 s),
/// and the widest step taken.
fn found(stage_sampled: bool, graze_resolution: f64) -> (usize, f64) {
    let run = found_with(stage_sampled, graze_resolution, Bound::None);
    (run.hits, run.widest)
}

struct Run {
    hits: usize,
    widest: f64,
    /// The end time of every run.
    ends: Vec<f64>,
    guard_evals: u64,
}

fn found_with(stage_sampled: bool, graze_resolution: f64, bound: Bound) -> Run {
    let tol = Tolerances {
        h_max: 0.1,
        graze_resolution,
        ..Tolerances::default()
    };
    let (mut hits, mut widest, mut ends, mut guard_evals) = (0, 0.0f64, Vec::new(), 0);
    for k in 0..400 {
        let centre = 0.3 + 0.4 * (k as f64 + 0.5) / 400.0;
        let sys = ClockWithDip {
            centre,
            stage_sampled,
            bound,
        };
        let mut ig = Dop853::<1>::new(tol).unwrap();
        let end = ig
            .advance_observed(&sys, 0.0, &[0.0], 1.0, |d| {
                widest = widest.max(d.step_size())
            })
            .unwrap();
        if end.cause == StopCause::Guard(0) && (end.t - (centre - R)).abs() < 1e-9 {
            hits += 1;
        }
        ends.push(end.t);
        guard_evals += ig.stats().guard_evals;
    }
    Run {
        hits,
        widest,
        ends,
        guard_evals,
    }
}

#[test]
fn a_rate_bound_skips_free_steps_and_still_finds_every_excursion() {
    let sampled = found_with(false, 1e-3, Bound::None);
    let proven = found_with(false, 1e-3, Bound::Exact);
    assert!(
        proven.widest >= 0.099,
        "the steps must be long: {}",
        proven.widest
    );
    assert_eq!(proven.hits, 400);
    // The same crossings, bit for bit: a skipped step is one whose samples show nothing.
    assert_eq!(proven.ends, sampled.ends);
    // The steps far from the excursion (most of them) are not sampled.
    assert!(
        2 * proven.guard_evals < sampled.guard_evals,
        "{} guard evaluations with the bound, {} without",
        proven.guard_evals,
        sampled.guard_evals
    );
    // A false bound skips the steps that hold the excursions too.
    let lied = found_with(false, 1e-3, Bound::Zero);
    assert!(
        lied.hits < 100,
        "{} of 400 found with a zero bound",
        lied.hits
    );
}

/// The same for a stage-sampled guard (a force: its stage samples and the samples that
/// fill stage gaps wider than the resolution cost a dynamics solve each): a step its
/// rate bound proves one-sided is neither stage-screened nor gap-sampled, and every
/// 1 ms excursion is still found at the same times. After a proven step the next
/// attempt leaves its stage samples out and takes them afterwards only if its screen
/// needs them (the step that holds the excursion), so the equal end times also hold
/// those late samples to the stages' own (the unproven run takes every one inline).
#[test]
fn a_rate_bound_skips_the_gap_samples_of_a_stage_sampled_guard_and_still_finds_every_excursion() {
    let sampled = found_with(true, 1e-3, Bound::None);
    let proven = found_with(true, 1e-3, Bound::Exact);
    assert!(
        proven.widest >= 0.099,
        "the steps must be long: {}",
        proven.widest
    );
    assert_eq!(sampled.hits, 400);
    assert_eq!(proven.hits, 400);
    assert_eq!(proven.ends, sampled.ends);
    assert!(
        2 * proven.guard_evals < sampled.guard_evals,
        "{} guard evaluations with the bound, {} without",
        proven.guard_evals,
        sampled.guard_evals
    );
    let lied = found_with(true, 1e-3, Bound::Zero);
    assert!(
        lied.hits < 100,
        "{} of 400 found with a zero bound",
        lied.hits
    );
}

#[test]
fn every_1_ms_excursion_of_an_interpolant_sampled_guard_is_found() {
    let (hits, widest) = found(false, 1e-3);
    assert!(widest >= 0.099, "the steps must be long: widest {widest}");
    assert_eq!(hits, 400);
    // Ten samples per 100 ms step (gaps of 11 ms) miss many 1 ms excursions (272 of
    // 400 found when measured; a sample within a few ms still shows a local minimum).
    let (coarse, _) = found(false, f64::INFINITY);
    assert!(coarse < 350, "{coarse} of 400 found without the resolution");
}

#[test]
fn every_1_ms_excursion_of_a_stage_sampled_guard_is_found() {
    let (hits, widest) = found(true, 1e-3);
    assert!(widest >= 0.099, "the steps must be long: widest {widest}");
    assert_eq!(hits, 400);
    // The twelve stage samples (gaps up to 27 ms) miss many of them.
    let (coarse, _) = found(true, f64::INFINITY);
    assert!(coarse < 350, "{coarse} of 400 found without the resolution");
}

#[test]
fn a_bad_graze_resolution_is_a_named_error() {
    for bad in [0.0, -1e-3, f64::NAN] {
        let tol = Tolerances {
            graze_resolution: bad,
            ..Tolerances::default()
        };
        let err = tol.validate().unwrap_err();
        assert!(err.to_string().contains("graze_resolution"), "{err}");
    }
}
