//! The walker changes of the adaptation experiment ([`Scenario`]): each one a
//! [`Schedule`] laid over the run's base walker, from a change episode on.

use biped_dynamics::ModelParams;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};

use crate::compute::learning::Schedule;
use crate::compute::learning::schedule::{Phase, PhaseSpec, Ramp};

/// Factor on the shank's mass and inertia of [`Scenario::HeavyShanks`] (+30 %).
pub const HEAVY_SHANK_FACTOR: f64 = 1.3;
/// Slope of [`Scenario::Steeper`] \[rad\].
pub const STEEPER_SLOPE: f64 = 0.06;
/// Episodes between the walkers of [`Scenario::RampToLevel`]'s ramp.
pub const RAMP_EVERY: usize = 10;

/// A change of the walker (issue 31, item 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    /// (a) The slope becomes [`STEEPER_SLOPE`] at the change.
    Steeper,
    /// (b) The slope becomes 0 (level ground) at the change.
    Level,
    /// (c) Both shanks' mass and inertia × [`HEAVY_SHANK_FACTOR`] at the change (a
    /// heavier uniform rod of the same length: the card's I_s = m_s l_s²/12 scales with
    /// m_s).
    HeavyShanks,
    /// (d) The slope ramps linearly from the base's to 0 over the ramp's episodes from
    /// the change on, a new walker every [`RAMP_EVERY`] episodes.
    RampToLevel,
}

impl Scenario {
    /// The four scenarios of the issue, in its order (a)–(d).
    pub const ALL: [Scenario; 4] = [
        Scenario::Steeper,
        Scenario::Level,
        Scenario::HeavyShanks,
        Scenario::RampToLevel,
    ];

    /// Its name (kebab-case, as on the command line and in JSON).
    pub fn name(self) -> &'static str {
        match self {
            Scenario::Steeper => "steeper",
            Scenario::Level => "level",
            Scenario::HeavyShanks => "heavy-shanks",
            Scenario::RampToLevel => "ramp-to-level",
        }
    }

    /// The scenario named `name`.
    pub fn from_name(name: &str) -> Option<Scenario> {
        Scenario::ALL.into_iter().find(|s| s.name() == name)
    }

    /// One line for tables: what changes.
    pub fn description(self, base: &ModelParams, ramp: usize) -> String {
        match self {
            Scenario::Steeper => format!("ε {} → {STEEPER_SLOPE}", base.slope),
            Scenario::Level => format!("ε {} → 0", base.slope),
            Scenario::HeavyShanks => format!(
                "shank mass {} → {:.3} kg (inertia alike)",
                base.shank.mass,
                base.shank.mass * HEAVY_SHANK_FACTOR
            ),
            Scenario::RampToLevel => format!("ε {} → 0 over {ramp} episodes", base.slope),
        }
    }

    /// The walker after the change (after the ramp's end for a ramp).
    pub fn new_walker(self, base: &ModelParams) -> ModelParams {
        let mut p = *base;
        match self {
            Scenario::Steeper => p.slope = STEEPER_SLOPE,
            Scenario::Level | Scenario::RampToLevel => p.slope = 0.0,
            Scenario::HeavyShanks => {
                p.shank.mass *= HEAVY_SHANK_FACTOR;
                p.shank.inertia *= HEAVY_SHANK_FACTOR;
            }
        }
        p
    }

    /// The episode (0-based) from which the new walker holds: the change, or the ramp's
    /// end (`change + ramp`).
    pub fn settled_from(self, change: usize, ramp: usize) -> usize {
        match self {
            Scenario::RampToLevel => change + ramp,
            _ => change,
        }
    }

    /// The schedule of the scenario over `base`: the new walker from `change` on, or the
    /// ramp from `change` to `change + ramp`.
    pub fn schedule(self, base: &ModelParams, change: usize, ramp: usize) -> Schedule {
        let new = self.new_walker(base);
        let params: Map<String, Value> = match self {
            Scenario::HeavyShanks => {
                let shank = json!({"mass": new.shank.mass, "inertia": new.shank.inertia});
                Map::from_iter([("shank".to_string(), shank)])
            }
            _ => Map::from_iter([("slope".to_string(), json!(new.slope))]),
        };
        let entry = match self {
            Scenario::RampToLevel => PhaseSpec::Ramp {
                ramp: Ramp {
                    from_episode: change,
                    to_episode: change + ramp,
                    every: RAMP_EVERY,
                    params_from: Map::from_iter([("slope".to_string(), json!(base.slope))]),
                    params_to: params,
                },
            },
            _ => PhaseSpec::Phase(Phase {
                from_episode: change,
                params,
            }),
        };
        Schedule {
            phases: vec![entry],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use biped_dynamics::Variant;

    #[test]
    fn each_schedule_ends_on_its_new_walker_and_keeps_the_base_before_the_change() {
        let base = ModelParams::default();
        for s in Scenario::ALL {
            let w = s
                .schedule(&base, 500, 500)
                .walkers(&base, Variant::KneeFree, 1300)
                .unwrap();
            assert_eq!(w.at(499).params(), &base, "{s:?}");
            assert_eq!(w.at(500).params() == &base, s == Scenario::RampToLevel);
            assert_eq!(w.last().params(), &s.new_walker(&base), "{s:?}");
            assert_eq!(w.at(s.settled_from(500, 500)).params(), w.last().params());
            assert_eq!(Scenario::from_name(s.name()), Some(s));
        }
        let heavy = Scenario::HeavyShanks.new_walker(&base);
        approx::assert_relative_eq!(heavy.shank.mass, 0.65, max_relative = 1e-12);
        approx::assert_relative_eq!(
            heavy.shank.inertia,
            0.65 * 0.33 * 0.33 / 12.0,
            max_relative = 1e-12
        );
    }
}
