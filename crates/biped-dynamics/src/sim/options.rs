//! The simulator's options: accuracy presets, tolerances, the touchdown and arming
//! levels, the stance-knee hold, and their validation.

use super::*;

/// How the stance knee is held when it is at its stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StanceLock {
    /// The model's unilateral stop: unlocks when its torque would have to pull.
    #[default]
    Unilateral,
    /// A latch: once at the stop the stance knee stays straight whatever the torque
    /// (some published kneed walkers assume it).
    Bilateral,
}

/// A named accuracy of the simulator (model §4, event accuracy).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Accuracy {
    /// The accuracy the model's observables are held to (rtol 1e-10, atol 1e-12, every
    /// guard grazing, the force guards included, at the 1 ms grazing resolution): every
    /// guard located to |g| ≤ 1e-12, every excursion of 1 ms or longer found,
    /// observables to 1e-6, W_act to 1e-8.
    #[default]
    Default,
    /// A faster accuracy for learning (rtol 1e-7, atol 1e-9; the force guards — stance
    /// lift-off, knee unlock — are located exactly but not screened for dips inside an
    /// integrator step, and the kinematic guards are screened at ten fixed samples per
    /// step, without the 1 ms resolution). **Not** held to the model's event accuracy: an
    /// episode's θ_n agree with the default accuracy to about 2e-8 in the median over 20
    /// steps, but by more than 1e-5 rad for about 1 τ in 130 near the learned gaits (an
    /// event resolved differently), and near-flip gaits may end differently.
    Training,
}

impl Accuracy {
    /// Every accuracy, the default first.
    pub const ALL: [Accuracy; 2] = [Accuracy::Default, Accuracy::Training];

    /// The snake-case name (`default`, `training`).
    pub fn name(self) -> &'static str {
        match self {
            Accuracy::Default => "default",
            Accuracy::Training => "training",
        }
    }

    /// The accuracy with this name.
    pub fn from_name(name: &str) -> Option<Accuracy> {
        Accuracy::ALL.into_iter().find(|a| a.name() == name)
    }

    /// The integrator tolerances of this accuracy.
    pub fn tolerances(self) -> Tolerances {
        match self {
            Accuracy::Default => Tolerances::default(),
            Accuracy::Training => Tolerances {
                rtol: 1e-7,
                atol: 1e-9,
                // Not held to the 1 ms grazing resolution: ten fixed samples per step.
                graze_resolution: f64::INFINITY,
                ..Tolerances::default()
            },
        }
    }
}

/// Simulation options (numerics and failure thresholds). `Default` is the model's, at
/// [`Accuracy::Default`]; [`SimOptions::with_accuracy`] gives another named accuracy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Integrator tolerances.
    pub tolerances: Tolerances,
    /// Fall when the hip height drops below this fraction of the leg length (**paper**: 0.8).
    pub fall_fraction: f64,
    /// Stalled when a step lasts longer than this \[s\] (**model**: 3).
    pub stall_time: f64,
    /// Stance knee latch model.
    pub stance_lock: StanceLock,
    /// Touchdown arming height h_arm \[m\] (**model** §4, revision 4: 1 mm). A knee-free
    /// step's touchdown is armed once the swing sole's clearance c rises through it; a
    /// step that starts with c ≥ h_arm is armed from its start.
    pub arming_height: f64,
    /// Contact tolerance δ \[m\] (**model** §4: 1e-9). Once armed, the swing foot touches
    /// down where c falls through δ (so a tangential touch is a touchdown); an unarmed
    /// foot that falls through c₀ − δ scuffs (`Failure::Scuff`).
    pub contact_tolerance: f64,
    /// A touchdown with the swing foot at most this far ahead of the stance foot is a
    /// stumble \[m\] (**model** §4: 0.1 mm, which absorbs the δ-offset of a tangential
    /// touch at the pass).
    pub stumble_threshold: f64,
    /// Whether the force guards (stance lift-off, knee unlock) take part in grazing
    /// detection (model §4, event accuracy: `true`). They are screened at the stage
    /// states and, where a stage gap is wider than the tolerances' `graze_resolution`
    /// (1 ms), at extra samples that cost a dynamics solve each; the kinematic guards are
    /// always grazing.
    pub grazing_force_guards: bool,
    /// How the integrator produces the state at an event. The model's default is
    /// [`EventState::Interpolant`]: the guards are located on the step's 7th-order dense
    /// output, so |g| ≤ 1e-12 holds at the reported state as the model asks, and no
    /// extra step is taken (θ_n of 50-step walks within 1e-10 of
    /// [`EventState::Restep`], at 17 % fewer right-hand-side evaluations).
    pub event_state: EventState,
    /// A heel strike whose old stance contact moves into the ground faster than this is
    /// `NoLiftOff` \[m/s\] (a rounding guard around the model's zero).
    pub lift_off_tolerance: f64,
    /// Chattering: this many discrete events ...
    pub chatter_events: usize,
    /// ... within this window \[s\] end the run with [`SimError::Chattering`].
    pub chatter_window: f64,
    /// Hard cap on discrete events in one step.
    pub max_events_per_step: usize,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            tolerances: Tolerances::default(),
            fall_fraction: 0.8,
            stall_time: 3.0,
            stance_lock: StanceLock::Unilateral,
            arming_height: 1e-3,
            contact_tolerance: 1e-9,
            stumble_threshold: 1e-4,
            grazing_force_guards: true,
            event_state: EventState::Interpolant,
            lift_off_tolerance: 1e-12,
            chatter_events: 64,
            chatter_window: 1e-9,
            max_events_per_step: 10_000,
        }
    }
}

impl SimOptions {
    /// The model's options at a named accuracy (tolerances and grazing of the force
    /// guards; every threshold keeps the model's default).
    pub fn with_accuracy(accuracy: Accuracy) -> SimOptions {
        SimOptions {
            tolerances: accuracy.tolerances(),
            grazing_force_guards: accuracy == Accuracy::Default,
            ..SimOptions::default()
        }
    }

    /// Checks the options, naming a bad field.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |field, value, reason| {
            Err(SimError::InvalidOption {
                field,
                value,
                reason,
            })
        };
        if !(self.fall_fraction.is_finite() && self.fall_fraction < 1.0) {
            return bad(
                "fall_fraction",
                self.fall_fraction,
                "must be finite and < 1",
            );
        }
        if !(self.stall_time.is_finite() && self.stall_time > 0.0) {
            return bad("stall_time", self.stall_time, "must be positive");
        }
        if !(self.contact_tolerance.is_finite() && self.contact_tolerance >= 0.0) {
            return bad(
                "contact_tolerance",
                self.contact_tolerance,
                "must be finite and ≥ 0",
            );
        }
        if !(self.arming_height.is_finite() && self.arming_height > self.contact_tolerance) {
            return bad(
                "arming_height",
                self.arming_height,
                "must be finite and greater than contact_tolerance",
            );
        }
        if !(self.stumble_threshold.is_finite() && self.stumble_threshold >= 0.0) {
            return bad("stumble_threshold", self.stumble_threshold, "must be ≥ 0");
        }
        if !(self.lift_off_tolerance.is_finite() && self.lift_off_tolerance >= 0.0) {
            return bad(
                "lift_off_tolerance",
                self.lift_off_tolerance,
                "must be finite and ≥ 0",
            );
        }
        if !(self.chatter_window.is_finite() && self.chatter_window > 0.0) {
            return bad("chatter_window", self.chatter_window, "must be positive");
        }
        if self.chatter_events < 2 {
            return bad("chatter_events", self.chatter_events as f64, "must be ≥ 2");
        }
        self.tolerances
            .validate()
            .map_err(|source| SimError::Integration { t: 0.0, source })
    }
}
