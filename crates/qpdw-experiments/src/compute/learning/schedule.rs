//! Walker schedules: the walker a training run learns on, by episode ([`Schedule`]).
//!
//! A schedule is a list of phases, each from a 0-based episode on, whose `params` are a
//! partial card-§10 parameter object (the shape of `qpdw train --params FILE`) laid over
//! the run's base parameters: phases do not accumulate, each is the base with its own
//! fields changed. A ramp (`{"ramp": {…}}`) stands for many phases: every `every`
//! episodes from `from_episode` to `to_episode`, each numeric parameter interpolated
//! linearly between the base with `params_from` and the base with `params_to` laid over
//! it. Before the first phase the run's walker is the base.
//!
//! [`Schedule::walkers`] checks a schedule against the run and builds every phase's
//! walker once ([`WalkerPhases`]); `WalkerSchedule` is pg-rl's
//! [`EnvSchedule`](pg_rl::training::EnvSchedule) that puts the walker of each episode
//! into the environment. The start (θˢ, ωˢ) and everything else of the environment stay
//! the run's. The schedule is part of the run's [`TrainConfig`](super::TrainConfig), so
//! of its checkpoint's identity.

use biped_dynamics::{Model, ModelParams, Variant};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::ExperimentError;
use crate::infra::limits::MAX_SCHEDULE_PHASES;
use qpdw_control::WalkerEnv;

/// Most bytes of a schedule file (a schedule of [`MAX_SCHEDULE_PHASES`] written out
/// phase by phase is well under this).
pub const MAX_SCHEDULE_FILE_BYTES: u64 = 1 << 20;

/// A schedule of walker parameters by episode (see the [module docs](self)).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// The phases, in episode order.
    pub phases: Vec<PhaseSpec>,
}

/// One entry of a [`Schedule`]: a phase, or a ramp of phases.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PhaseSpec {
    /// A ramp: many phases.
    Ramp {
        /// The ramp.
        ramp: Ramp,
    },
    /// One phase.
    Phase(Phase),
}

/// The walker from one episode on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phase {
    /// The first episode of the phase (0-based).
    pub from_episode: usize,
    /// Card-§10 parameters laid over the run's base parameters.
    pub params: Map<String, Value>,
}

/// A linear change of the walker over episodes, as phases every `every` episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ramp {
    /// The first episode of the ramp (0-based): the walker of `params_from`.
    pub from_episode: usize,
    /// The last change (0-based, after `from_episode`): the walker of `params_to`, kept
    /// until the next phase.
    pub to_episode: usize,
    /// Episodes between changes (≥ 1); the ramp also changes at `to_episode`.
    pub every: usize,
    /// Card-§10 parameters at `from_episode`, laid over the base.
    pub params_from: Map<String, Value>,
    /// Card-§10 parameters at `to_episode`, laid over the base.
    pub params_to: Map<String, Value>,
}

/// Why a schedule is refused: the field (a path such as `schedule.phases[1].from_episode`),
/// its value and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid schedule: `{field}` = {value}: {reason}")]
pub struct ScheduleError {
    /// The field, as a path into the schedule.
    pub field: String,
    /// Its value, as written.
    pub value: String,
    /// Why.
    pub reason: String,
}

fn refuse(field: String, value: impl ToString, reason: impl ToString) -> ExperimentError {
    ExperimentError::Schedule(ScheduleError {
        field,
        value: value.to_string(),
        reason: reason.to_string(),
    })
}

impl Schedule {
    /// Reads a schedule from JSON text, naming the entry and field of any error (an entry
    /// with a `ramp` key is a ramp, any other a phase; unknown keys are refused).
    pub fn from_json_str(text: &str) -> Result<Schedule, ExperimentError> {
        let doc: Value = crate::io::validate_unique_keys(text)
            .and_then(|()| serde_json::from_str(text))
            .map_err(|e| refuse("schedule".into(), "(the document)", e))?;
        let Value::Object(mut map) = doc else {
            return Err(refuse(
                "schedule".into(),
                "(the document)",
                "must be an object {\"phases\": [...]}",
            ));
        };
        if let Some(k) = map.keys().find(|k| *k != "phases") {
            return Err(refuse(
                format!("schedule.{k}"),
                "",
                "unknown key: a schedule has `phases` only",
            ));
        }
        let Some(Value::Array(entries)) = map.remove("phases") else {
            return Err(refuse(
                "schedule.phases".into(),
                "",
                "must be an array of phases",
            ));
        };
        let phases = entries
            .into_iter()
            .enumerate()
            .map(|(i, entry)| {
                let field = format!("schedule.phases[{i}]");
                let ramp = entry.get("ramp").is_some();
                let bad = |e: serde_json::Error| refuse(field.clone(), "", e);
                if ramp {
                    serde_json::from_value::<RampEntry>(entry)
                        .map(|r| PhaseSpec::Ramp { ramp: r.ramp })
                        .map_err(bad)
                } else {
                    serde_json::from_value(entry)
                        .map(PhaseSpec::Phase)
                        .map_err(bad)
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(Schedule { phases })
    }

    /// Whether the schedule has no phase (the run's walker throughout).
    pub fn is_empty(&self) -> bool {
        self.phases.is_empty()
    }

    /// Checks the schedule against a run of `episodes` episodes on the base parameters
    /// `base` (of `variant`) and builds the walker of every phase: episodes in increasing
    /// order, none beyond the run, ramps with `from_episode < to_episode` and
    /// `every ≥ 1`, at most [`MAX_SCHEDULE_PHASES`] phases once ramps are expanded, every
    /// `params` a valid walker (no unknown key).
    pub fn walkers(
        &self,
        base: &ModelParams,
        variant: Variant,
        episodes: usize,
    ) -> Result<WalkerPhases, ExperimentError> {
        let mut changes: Vec<(usize, Model)> = Vec::new();
        let mut last: Option<usize> = None;
        for (i, entry) in self.phases.iter().enumerate() {
            let at = format!("schedule.phases[{i}]");
            let points = entry.points(&at, base, variant, episodes)?;
            if let (Some(prev), Some((first, _, field, _))) = (last, points.first())
                && *first <= prev
            {
                return Err(refuse(
                    field.clone(),
                    first,
                    format!("episodes must increase: the entry before changes at episode {prev}"),
                ));
            }
            if changes.len() + points.len() > MAX_SCHEDULE_PHASES {
                return Err(refuse(
                    "schedule.phases".into(),
                    changes.len() + points.len(),
                    format!("at most {MAX_SCHEDULE_PHASES} phases (ramps expanded)"),
                ));
            }
            for (episode, params, _, params_field) in points {
                let model = params.check(variant).map_err(|e| {
                    refuse(
                        params_field,
                        format!("(at episode {episode})"),
                        format!("not a valid walker: {e}"),
                    )
                })?;
                changes.push((episode, model));
                last = Some(episode);
            }
        }
        let base = base.check(variant)?;
        Ok(WalkerPhases { base, changes })
    }
}

/// One change of a schedule: (episode, parameters, the field naming the episode, the
/// field naming the parameters).
type Point = (usize, ModelParams, String, String);

/// The serde shape of a ramp entry (for its error messages).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RampEntry {
    ramp: Ramp,
}

impl PhaseSpec {
    /// The changes this entry stands for: (episode, parameters, the field naming the
    /// episode, the field naming the parameters), in order.
    fn points(
        &self,
        at: &str,
        base: &ModelParams,
        variant: Variant,
        episodes: usize,
    ) -> Result<Vec<Point>, ExperimentError> {
        let within = |field: String, e: usize| {
            if e >= episodes {
                Err(refuse(
                    field,
                    e,
                    format!("beyond the run: its episodes are 0..{episodes} (0-based)"),
                ))
            } else {
                Ok(())
            }
        };
        match self {
            PhaseSpec::Phase(p) => {
                let field = format!("{at}.from_episode");
                within(field.clone(), p.from_episode)?;
                let params = overlay(base, &p.params, &format!("{at}.params"))?;
                Ok(vec![(
                    p.from_episode,
                    params,
                    field,
                    format!("{at}.params"),
                )])
            }
            PhaseSpec::Ramp { ramp: r } => {
                let at = format!("{at}.ramp");
                within(format!("{at}.from_episode"), r.from_episode)?;
                within(format!("{at}.to_episode"), r.to_episode)?;
                if r.to_episode <= r.from_episode {
                    return Err(refuse(
                        format!("{at}.to_episode"),
                        r.to_episode,
                        format!("must be after from_episode ({})", r.from_episode),
                    ));
                }
                if r.every == 0 {
                    return Err(refuse(format!("{at}.every"), 0, "must be ≥ 1"));
                }
                let count = (r.to_episode - r.from_episode).div_ceil(r.every) + 1;
                if count > MAX_SCHEDULE_PHASES {
                    return Err(refuse(
                        format!("{at}.every"),
                        r.every,
                        format!("the ramp would be {count} phases, at most {MAX_SCHEDULE_PHASES}"),
                    ));
                }
                let from = overlay(base, &r.params_from, &format!("{at}.params_from"))?;
                let to = overlay(base, &r.params_to, &format!("{at}.params_to"))?;
                // The ends first, so that an invalid end is named as such rather than the
                // first interpolated walker it makes invalid.
                for (end, field) in [(&from, "params_from"), (&to, "params_to")] {
                    end.check(variant).map_err(|e| {
                        refuse(
                            format!("{at}.{field}"),
                            "",
                            format!("not a valid walker: {e}"),
                        )
                    })?;
                }
                let (a, b) = (to_value(&from), to_value(&to));
                let span = (r.to_episode - r.from_episode) as f64;
                (r.from_episode..r.to_episode)
                    .step_by(r.every)
                    .chain(std::iter::once(r.to_episode))
                    .map(|e| {
                        let t = (e - r.from_episode) as f64 / span;
                        let params = serde_json::from_value(interpolate(&a, &b, t))
                            .map_err(|e| refuse(at.clone(), "", e))?;
                        let named = match e {
                            e if e == r.from_episode => format!("{at}.params_from"),
                            e if e == r.to_episode => format!("{at}.params_to"),
                            _ => at.clone(),
                        };
                        Ok((e, params, format!("{at}.from_episode"), named))
                    })
                    .collect()
            }
        }
    }
}

fn to_value(p: &ModelParams) -> Value {
    serde_json::to_value(p).expect("parameters serialize")
}

/// `params` laid over `base`: its groups key by key, through the parameter file's own
/// parser ([`ModelParams::from_json_str`]: named fields only, no unknown key).
fn overlay(
    base: &ModelParams,
    params: &Map<String, Value>,
    field: &str,
) -> Result<ModelParams, ExperimentError> {
    let mut merged = to_value(base);
    lay_over(&mut merged, &Value::Object(params.clone()));
    ModelParams::from_json_str(&merged.to_string())
        .map_err(|e| refuse(field.to_owned(), Value::Object(params.clone()), e))
}

/// An object over an object merges key by key; anything else replaces.
fn lay_over(slot: &mut Value, value: &Value) {
    match (slot, value) {
        (Value::Object(map), Value::Object(fields)) => {
            for (k, v) in fields {
                match map.get_mut(k) {
                    Some(s) => lay_over(s, v),
                    None => {
                        map.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (slot, value) => *slot = value.clone(),
    }
}

/// Every number of `a` (1 − t)·a + t·b against `b` of the same shape; a number equal in
/// both is kept exactly.
fn interpolate(a: &Value, b: &Value, t: f64) -> Value {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => Value::Object(
            x.iter()
                .map(|(k, v)| {
                    (
                        k.clone(),
                        y.get(k).map_or(v.clone(), |w| interpolate(v, w, t)),
                    )
                })
                .collect(),
        ),
        (Value::Number(p), Value::Number(q)) if p != q => {
            let (p, q) = (p.as_f64().unwrap_or(0.0), q.as_f64().unwrap_or(0.0));
            serde_json::Number::from_f64((1.0 - t) * p + t * q).map_or(a.clone(), Value::Number)
        }
        _ => a.clone(),
    }
}

/// Every walker of a scheduled run, checked: the base and each change by episode.
#[derive(Clone, Debug)]
pub struct WalkerPhases {
    base: Model,
    /// (first episode, walker), episodes increasing.
    changes: Vec<(usize, Model)>,
}

impl WalkerPhases {
    /// A run without a schedule: `base` throughout.
    pub fn constant(base: Model) -> WalkerPhases {
        WalkerPhases {
            base,
            changes: Vec::new(),
        }
    }

    /// The phase of episode `episode` (0-based): 0 for the base, k for the k-th change.
    pub fn phase_at(&self, episode: usize) -> usize {
        self.changes.partition_point(|(from, _)| *from <= episode)
    }

    /// The walker of phase `phase` ([`phase_at`](Self::phase_at)).
    pub fn model(&self, phase: usize) -> &Model {
        match phase {
            0 => &self.base,
            k => &self.changes[k - 1].1,
        }
    }

    /// The walker of episode `episode` (0-based; an index past the run is the last
    /// phase's).
    pub fn at(&self, episode: usize) -> &Model {
        self.model(self.phase_at(episode))
    }

    /// The walker of the last phase (the base without a schedule): the one a scheduled
    /// run's returned controller is judged on.
    pub fn last(&self) -> &Model {
        self.changes.last().map_or(&self.base, |(_, m)| m)
    }

    /// The changes: (first episode, walker), episodes increasing.
    pub fn changes(&self) -> &[(usize, Model)] {
        &self.changes
    }
}

/// pg-rl's environment schedule on the walker: before each episode, the walker of that
/// episode's phase goes into the environment (only when the phase changes; a run
/// without changes never touches the environment).
pub(super) struct WalkerSchedule<'a> {
    pub(super) phases: &'a WalkerPhases,
    /// The phase the environment holds (the base when built).
    pub(super) current: usize,
}

impl pg_rl::training::EnvSchedule<WalkerEnv> for WalkerSchedule<'_> {
    type Error = ExperimentError;

    fn before_episode(&mut self, env: &mut WalkerEnv, episode: u64) -> Result<(), ExperimentError> {
        let phase = self
            .phases
            .phase_at(usize::try_from(episode).unwrap_or(usize::MAX));
        if phase != self.current {
            env.set_model(self.phases.model(phase).clone())?;
            self.current = phase;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<WalkerPhases, ExperimentError> {
        Schedule::from_json_str(text)?.walkers(&ModelParams::default(), Variant::KneeFree, 1000)
    }

    fn field_of(text: &str) -> String {
        match parse(text) {
            Err(ExperimentError::Schedule(e)) => e.field,
            Err(other) => panic!("not a schedule error: {other}"),
            Ok(_) => panic!("accepted: {text}"),
        }
    }

    #[test]
    fn phases_lay_their_params_over_the_base_from_their_episode_on() {
        let w = parse(
            r#"{"phases": [{"from_episode": 500, "params": {"slope": 0.06}},
                           {"from_episode": 700, "params": {"shank": {"mass": 0.65}}}]}"#,
        )
        .unwrap();
        assert_eq!(w.at(499).params(), &ModelParams::default());
        assert_eq!(w.at(500).params().slope, 0.06);
        // Phases do not accumulate: the third is the base with heavier shanks.
        let third = w.at(999).params();
        assert_eq!((third.slope, third.shank.mass), (0.03, 0.65));
        assert_eq!(third.shank.length, ModelParams::default().shank.length);
        assert_eq!(w.last().params(), third);
        assert_eq!(
            (w.phase_at(0), w.phase_at(500), w.phase_at(10_000)),
            (0, 1, 2)
        );
    }

    #[test]
    fn a_ramp_interpolates_every_every_episodes_and_ends_on_its_target() {
        let w = parse(
            r#"{"phases": [{"ramp": {"from_episode": 500, "to_episode": 999, "every": 100,
                "params_from": {"slope": 0.03}, "params_to": {"slope": 0.0}}}]}"#,
        )
        .unwrap();
        let at: Vec<usize> = w.changes().iter().map(|c| c.0).collect();
        assert_eq!(at, [500, 600, 700, 800, 900, 999]);
        assert_eq!(w.at(500).params().slope, 0.03);
        assert_eq!(w.at(999).params().slope, 0.0);
        approx::assert_relative_eq!(
            w.at(700).params().slope,
            0.03 * (1.0 - 200.0 / 499.0),
            max_relative = 1e-12
        );
        // Numbers the ramp does not change are kept exactly.
        assert_eq!(w.at(700).params().thigh, ModelParams::default().thigh);
    }

    #[test]
    fn invalid_schedules_are_refused_naming_the_field() {
        let cases = [
            (
                r#"{"phases": [{"from_episode": 5, "params": {"slop": 0.06}}]}"#,
                "schedule.phases[0].params",
            ),
            (
                r#"{"phases": [{"from_episode": 5, "params": {}}, {"from_episode": 5, "params": {}}]}"#,
                "schedule.phases[1].from_episode",
            ),
            (
                r#"{"phases": [{"from_episode": 9, "params": {}}, {"from_episode": 5, "params": {}}]}"#,
                "schedule.phases[1].from_episode",
            ),
            (
                r#"{"phases": [{"from_episode": 1000, "params": {}}]}"#,
                "schedule.phases[0].from_episode",
            ),
            (
                r#"{"phases": [{"from_episode": 5, "params": {"hip_mass": -1.0}}]}"#,
                "schedule.phases[0].params",
            ),
            (
                r#"{"phases": [{"from_episode": 5, "params": {"thigh": [1, 2]}}]}"#,
                "schedule.phases[0].params",
            ),
            (r#"{"phases": [{"from_episode": 5}]}"#, "schedule.phases[0]"),
            (
                r#"{"phases": [{"from_episode": 5, "params": {}, "extra": 1}]}"#,
                "schedule.phases[0]",
            ),
            (r#"{"phase": []}"#, "schedule.phase"),
            (
                r#"{"phases": [{"ramp": {"from_episode": 5, "to_episode": 5, "every": 1, "params_from": {}, "params_to": {}}}]}"#,
                "schedule.phases[0].ramp.to_episode",
            ),
            (
                r#"{"phases": [{"ramp": {"from_episode": 5, "to_episode": 9, "every": 0, "params_from": {}, "params_to": {}}}]}"#,
                "schedule.phases[0].ramp.every",
            ),
            (
                r#"{"phases": [{"ramp": {"from_episode": 5, "to_episode": 1000, "every": 1, "params_from": {}, "params_to": {}}}]}"#,
                "schedule.phases[0].ramp.to_episode",
            ),
            (
                r#"{"phases": [{"ramp": {"from_episode": 0, "to_episode": 9, "every": 1, "params_from": {}, "params_to": {"slope": 2.0}}}]}"#,
                "schedule.phases[0].ramp.params_to",
            ),
            (
                r#"{"phases": [{"from_episode": 5, "params": {}}, {"ramp": {"from_episode": 2, "to_episode": 9, "every": 1, "params_from": {}, "params_to": {}}}]}"#,
                "schedule.phases[1].ramp.from_episode",
            ),
        ];
        for (text, field) in cases {
            assert_eq!(field_of(text), field, "{text}");
        }
        // A repeated key is refused too.
        assert_eq!(field_of(r#"{"phases": [], "phases": []}"#), "schedule");
    }

    #[test]
    fn too_many_phases_are_refused() {
        let w = Schedule::from_json_str(
            r#"{"phases": [{"ramp": {"from_episode": 0, "to_episode": 99999, "every": 1,
                "params_from": {}, "params_to": {}}}]}"#,
        )
        .unwrap()
        .walkers(&ModelParams::default(), Variant::KneeFree, 100_000);
        assert!(
            matches!(&w, Err(ExperimentError::Schedule(e)) if e.field == "schedule.phases[0].ramp.every"),
            "{w:?}"
        );
    }

    #[test]
    fn a_schedule_round_trips_through_its_serde_form() {
        let text = r#"{"phases": [{"from_episode": 3, "params": {"slope": 0.06}},
            {"ramp": {"from_episode": 5, "to_episode": 9, "every": 2, "params_from": {}, "params_to": {"slope": 0.0}}}]}"#;
        let s = Schedule::from_json_str(text).unwrap();
        let back: Schedule = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
        assert!(matches!(s.phases[1], PhaseSpec::Ramp { .. }));
    }
}
