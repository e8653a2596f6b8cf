//! `qpdw.train` and `qpdw.sweep` without Python: a preset's [`LearnerSpec`] with the
//! caller's options laid over it, trained by the very function behind
//! `qpdw train --json` ([`commands::train_in_memory`]).
//!
//! Options are applied to the spec's serde form, so every field of [`LearnerSpec`]
//! (today's and any added later) is settable without code here: a key is a field name
//! (`regularity`), a dotted path (`learner.alpha_p`, `selection.every`), or a group
//! given as an object (`learner = {"alpha_p": 0.2}`), whose keys are laid over the
//! preset's values one by one. A key the spec does not have is an error naming it; a
//! value of the wrong type, or out of its range, is an error naming the option.

use biped_dynamics::{Accuracy, ModelParams};
use qpdw_experiments::ExperimentError;
use qpdw_experiments::commands;
use qpdw_experiments::learning::overrides::show_unset_fields;
use qpdw_experiments::learning::{InitFrom, LearnerSpec, Preset, Schedule};
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};

use crate::core::BindError;
use qpdw_control::ControlError;

/// What `qpdw.train` was asked.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainRequest {
    /// Physical parameters.
    pub params: ModelParams,
    /// Preset name (as on the command line: `stable`, `paper`, …).
    pub preset: String,
    /// Seeds, in report order.
    pub seeds: Vec<u64>,
    /// Episodes per seed.
    pub episodes: usize,
    /// Accuracy name of the learning episodes (`default` or `training`).
    pub accuracy: String,
    /// Learner options laid over the preset's spec, in the order given.
    pub options: Map<String, Value>,
    /// The walker by episode (`schedule=`), laid over `params`.
    pub schedule: Option<Schedule>,
    /// The checkpoint every seed's learner starts from (`init_from=`).
    pub init_from: Option<PathBuf>,
}

/// The preset named `name`.
pub fn preset_of(name: &str) -> Result<Preset, BindError> {
    Preset::from_name(name).ok_or_else(|| {
        let names: Vec<_> = Preset::ALL.iter().map(|p| p.name()).collect();
        BindError::input(
            "preset",
            name,
            format!("unknown preset; expected one of {}", names.join(", ")),
        )
    })
}

/// The simulator accuracy named `name` (its serde name, as `qpdw train --accuracy`).
pub fn accuracy_of(name: &str) -> Result<Accuracy, BindError> {
    serde_json::from_value(Value::String(name.to_string()))
        .map_err(|_| BindError::input("accuracy", name, "expected \"default\" or \"training\""))
}

/// An unknown key `path` among the fields of `map`.
fn unknown(path: &str, map: &Map<String, Value>) -> BindError {
    let known: Vec<&str> = map.keys().map(String::as_str).collect();
    BindError::input(
        path,
        "",
        format!(
            "unknown learner option; expected one of {}",
            known.join(", ")
        ),
    )
}

/// The internally tagged enum variant (`{"kind": …}`) an object names, if any.
fn kind(v: &Value) -> Option<&Value> {
    v.as_object().and_then(|m| m.get("kind"))
}

/// Lays `value` over `slot` (at `path`): an object over an object merges key by key
/// (each key must exist), unless it names another enum variant (`kind`); anything else
/// replaces the slot.
fn merge(slot: &mut Value, value: Value, path: &str) -> Result<(), BindError> {
    let same_variant = kind(&value).is_none_or(|k| kind(slot) == Some(k));
    match (slot, value) {
        (Value::Object(map), Value::Object(fields)) if same_variant => {
            for (k, v) in fields {
                let sub = format!("{path}.{k}");
                if !map.contains_key(&k) {
                    return Err(unknown(&sub, map));
                }
                merge(map.get_mut(&k).expect("checked above"), v, &sub)?;
            }
            Ok(())
        }
        (slot, value) => {
            *slot = value;
            Ok(())
        }
    }
}

/// Sets the option `key` (a field or a dotted path) of the spec's serde form.
fn set_option(spec: &mut Value, key: &str, value: Value) -> Result<(), BindError> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(BindError::input(key, "", "not a field name or dotted path"));
    }
    let mut slot = spec;
    for (i, part) in parts.iter().enumerate() {
        let path = parts[..=i].join(".");
        slot = match slot {
            Value::Object(map) => {
                if !map.contains_key(*part) {
                    return Err(unknown(&path, map));
                }
                map.get_mut(*part).expect("checked above")
            }
            Value::Null => {
                return Err(BindError::input(
                    parts[..i].join("."),
                    "None",
                    format!(
                        "not set in this preset: give the whole group, {}={{...}}",
                        parts[..i].join(".")
                    ),
                ));
            }
            _ => {
                return Err(BindError::input(
                    parts[..i].join("."),
                    "",
                    format!("a single value, it has no field `{part}`"),
                ));
            }
        };
    }
    merge(slot, value, key)
}

/// Every learner option checked before any training ([`LearnerSpec::validate`]: pg-rl's
/// own checks, the trust region, the critic's axes, the τ range of `--tau`, the caps on
/// the rates and on the work an option can ask for), naming the option.
fn validate_spec(spec: &LearnerSpec) -> Result<(), BindError> {
    spec.validate().map_err(|e| {
        BindError::input(
            e.field,
            e.value,
            format!("out of range: allowed {}", e.allowed),
        )
    })
}

/// `preset`'s [`LearnerSpec`] with `options` laid over it, in order. Each option must
/// name an existing field and leave a spec that deserializes (so a wrong type is named
/// by the option that introduced it).
pub fn spec_with_options(
    preset: Preset,
    options: &Map<String, Value>,
) -> Result<LearnerSpec, BindError> {
    let json = |e: serde_json::Error| BindError::input("options", "", e.to_string());
    let mut value = serde_json::to_value(preset.spec()).map_err(json)?;
    show_unset_fields(&mut value);
    let mut spec = preset.spec();
    for (key, v) in options {
        set_option(&mut value, key, v.clone())?;
        spec = serde_json::from_value(value.clone())
            .map_err(|e| BindError::input(key, v, format!("invalid learner option: {e}")))?;
    }
    validate_spec(&spec)?;
    Ok(spec)
}

/// An error of a walk the experiments crate ran for the binding (`qpdw.simulate`): the
/// parameters', the controller's and the simulator's errors keep their own variants
/// (so a numerical breakdown stays a `RuntimeError`); any other is its message.
impl From<ExperimentError> for BindError {
    fn from(e: ExperimentError) -> Self {
        match e {
            ExperimentError::Params(p) => BindError::Params(p),
            ExperimentError::Control(c) => BindError::Control(c),
            ExperimentError::Sim(s) => BindError::Control(ControlError::Sim(s)),
            ExperimentError::Limit(l) => BindError::from(l),
            other => BindError::Train {
                input: is_input_error(&other),
                message: other.to_string(),
            },
        }
    }
}

/// Whether an experiment error is the caller's (invalid input) rather than a failure
/// of the run.
pub fn is_input_error(e: &ExperimentError) -> bool {
    match e {
        ExperimentError::Params(_) | ExperimentError::Config { .. } => true,
        ExperimentError::Limit(_) | ExperimentError::Spec(_) => true,
        ExperimentError::Schedule(_) | ExperimentError::Checkpoint(_) => true,
        ExperimentError::Learner(qpdw_experiments::LearnerError::Config(_)) => true,
        ExperimentError::Sim(s) => !s.is_numerical(),
        ExperimentError::Control(ControlError::Sim(s)) => !s.is_numerical(),
        ExperimentError::Control(_) => true,
        _ => false,
    }
}

/// Runs `qpdw.train`: the JSON text `qpdw train --json` prints for these seeds (with
/// the preset's own spec and no options, byte for byte).
pub fn train_json(args: &TrainRequest) -> Result<String, BindError> {
    train_json_until(args, &|| false)
}

/// What `qpdw.train` adapts to besides its preset and options: the walker schedule (as
/// JSON text) and the warm start's checkpoint.
#[derive(Clone, Copy, Debug, Default)]
pub struct Changes<'a> {
    /// The schedule, checked against a run of `episodes` episodes.
    pub schedule: Option<&'a Schedule>,
    /// Episodes per seed (for the schedule's check).
    pub episodes: usize,
    /// The warm start's checkpoint.
    pub init_from: Option<&'a Path>,
}

/// The schedule of the JSON text `text` (`schedule=` of `qpdw.train`), errors naming the
/// field.
pub fn schedule_of(text: &str) -> Result<Schedule, BindError> {
    Schedule::from_json_str(text).map_err(|e| train_error(&e))
}

fn train_error(e: &ExperimentError) -> BindError {
    BindError::Train {
        input: is_input_error(e),
        message: e.to_string(),
    }
}

/// Everything `qpdw.train` checks before it trains, naming the argument: the preset,
/// the accuracy, the parameters (as the model that trains would be built from them),
/// the options laid over the preset's spec, the schedule against the run and the warm
/// start's checkpoint. `qpdw.sweep` asks it of every preset before any Ray task is
/// submitted.
pub fn check_train(
    params: &ModelParams,
    preset: &str,
    accuracy: &str,
    options: &Map<String, Value>,
    changes: Changes<'_>,
) -> Result<LearnerSpec, BindError> {
    let preset = preset_of(preset)?;
    accuracy_of(accuracy)?;
    let model = qpdw_experiments::learning::knee_free(params).map_err(|e| train_error(&e))?;
    if let Some(s) = changes.schedule {
        s.walkers(model.params(), model.variant(), changes.episodes)
            .map_err(|e| train_error(&e))?;
    }
    if let Some(path) = changes.init_from {
        InitFrom::read::<pg_rl::ActorCritic<4>>(path)
            .map_err(|e| train_error(&ExperimentError::from(e)))?;
    }
    spec_with_options(preset, options)
}

/// [`train_json`] that stops between episodes once `stop` returns true (`qpdw.train`
/// sets it on Ctrl-C): then `BindError::Train` with the interruption, no result.
pub fn train_json_until(
    args: &TrainRequest,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<String, BindError> {
    let preset = preset_of(&args.preset)?;
    let accuracy = accuracy_of(&args.accuracy)?;
    let spec = spec_with_options(preset, &args.options)?;
    let settings = commands::RunSettings {
        episodes: args.episodes,
        accuracy,
        schedule: args.schedule.clone(),
        init_from: args.init_from.clone(),
    };
    let report =
        commands::train_in_memory_until(&args.params, preset, &spec, &args.seeds, &settings, stop)
            .map_err(|e| train_error(&e))?;
    serde_json::to_string(&report).map_err(|e| BindError::Train {
        input: false,
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn options(v: Value) -> Map<String, Value> {
        v.as_object().unwrap().clone()
    }

    #[test]
    fn no_options_is_the_presets_spec() {
        for p in Preset::ALL {
            assert_eq!(spec_with_options(p, &Map::new()).unwrap(), p.spec());
        }
    }

    #[test]
    fn dotted_and_nested_forms_set_the_same_fields() {
        let dotted =
            options(json!({"learner.alpha_p": 0.2, "selection.every": 5, "regularity": 2}));
        let nested = options(json!({
            "learner": {"alpha_p": 0.2}, "selection": {"every": 5}, "regularity": 2.0
        }));
        let a = spec_with_options(Preset::Stable, &dotted).unwrap();
        let b = spec_with_options(Preset::Stable, &nested).unwrap();
        assert_eq!(a, b);
        let mut expected = Preset::Stable.spec();
        expected.learner.alpha_p = 0.2;
        expected.selection.as_mut().unwrap().every = 5;
        expected.regularity = 2.0;
        assert_eq!(a, expected);
    }

    #[test]
    fn a_group_can_be_set_whole_where_the_preset_has_none() {
        let sel = json!({"every": 10, "patience": null, "target": 50.0, "restart": "initial"});
        let spec = spec_with_options(Preset::Paper, &options(json!({ "selection": sel }))).unwrap();
        assert_eq!(spec.selection.unwrap().every, 10);
        let e =
            spec_with_options(Preset::Paper, &options(json!({"selection.every": 3}))).unwrap_err();
        assert!(e.to_string().contains("`selection`"), "{e}");
        let off = spec_with_options(Preset::Stable, &options(json!({ "selection": null })));
        assert_eq!(off.unwrap().selection, None);
    }

    #[test]
    fn another_enum_variant_replaces_the_group() {
        let constant = options(json!({"learner.sigma_schedule": {"kind": "constant"}}));
        let spec = spec_with_options(Preset::Stable, &constant).unwrap();
        assert_eq!(spec.learner.sigma_schedule, pg_rl::SigmaSchedule::Constant);
    }

    #[test]
    fn errors_name_the_option() {
        for (opts, name) in [
            (json!({"learner.alpah_p": 0.1}), "learner.alpah_p"),
            (json!({"learner": {"alpah_p": 0.1}}), "learner.alpah_p"),
            (json!({"regularty": 1.0}), "regularty"),
            (json!({"learner.alpha_p": "fast"}), "learner.alpha_p"),
            (json!({"learner.alpha_p": -1.0}), "learner.alpha_p"),
            (json!({"learner.alpha.x": 1.0}), "learner.alpha"),
            (json!({"selection.every": 0}), "selection.every"),
            (json!({"selection.every": 2.5}), "selection.every"),
            (json!({"learner..alpha": 1.0}), "learner..alpha"),
            (
                json!({"evaluation.polish_iterations": 1_000_000_000_000u64}),
                "evaluation.polish_iterations",
            ),
            (
                json!({"learner.policy.max_redraws": 4_000_000_000u64}),
                "learner.policy.max_redraws",
            ),
        ] {
            let e = spec_with_options(Preset::Stable, &options(opts.clone())).unwrap_err();
            assert!(e.to_string().contains(&format!("`{name}`")), "{opts}: {e}");
        }
    }

    #[test]
    fn the_selection_and_trust_region_are_named_once() {
        let e = spec_with_options(Preset::Stable, &options(json!({"selection": {"every": 0}})))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`selection.every`") && !e.contains("selection.selection"),
            "{e}"
        );
        for (opts, name) in [
            (json!({"trust_region": {"rate": 2.0}}), "trust_region.rate"),
            (
                json!({"trust_region.sigma": [1e300, 0.1, 0.1, 0.1]}),
                "trust_region.sigma[0]",
            ),
            (json!({"learner.alpha_p": 1e300}), "learner.alpha_p"),
            (
                json!({"learner.lr_scale": [1e308, 1.0, 1.0, 1.0]}),
                "learner.lr_scale[0]",
            ),
            (
                json!({"learner.policy.sigma": [1e300, 0.05, 0.3, 0.3]}),
                "learner.policy.sigma[0]",
            ),
            (
                json!({"learner.policy.action_bounds": [{"lower": 0.0, "upper": 1e6}, {"lower": 0.0, "upper": "inf"}, {"lower": 0.0, "upper": "inf"}, {"lower": 0.0, "upper": "inf"}]}),
                "learner.policy.action_bounds[0].upper",
            ),
            (
                json!({"learner.policy.action_bounds": [{"lower": "-inf", "upper": "inf"}, {"lower": 0.0, "upper": "inf"}, {"lower": 0.0, "upper": "inf"}, {"lower": 0.0, "upper": "inf"}]}),
                "learner.policy.action_bounds[0].lower",
            ),
            (
                json!({"learner.critic.discretizer": {"axes": [{"component": 7, "lower": 0.0, "upper": 1.0, "intervals": 4}]}}),
                "learner.critic.discretizer.axes[0].component",
            ),
        ] {
            let e = spec_with_options(Preset::Stable, &options(opts.clone())).unwrap_err();
            assert!(e.to_string().contains(&format!("`{name}`")), "{opts}: {e}");
        }
    }

    #[test]
    fn a_stop_request_ends_the_run_between_episodes() {
        let args = TrainRequest {
            params: ModelParams::default(),
            preset: "paper".into(),
            seeds: vec![1, 2],
            episodes: 50,
            accuracy: "default".into(),
            options: Map::new(),
            schedule: None,
            init_from: None,
        };
        let asked = std::sync::atomic::AtomicUsize::new(0);
        let stop = || asked.fetch_add(1, std::sync::atomic::Ordering::SeqCst) >= 3;
        let e = train_json_until(&args, &stop).unwrap_err();
        assert!(e.to_string().contains("interrupted"), "{e}");
        // Asked after each episode of each seed: the run stopped within a few episodes.
        let n = asked.load(std::sync::atomic::Ordering::SeqCst);
        assert!((4..=6).contains(&n), "asked {n} times");
        // Never asked to stop, it is the uninterrupted run.
        let short = TrainRequest {
            episodes: 5,
            ..args
        };
        assert_eq!(
            train_json_until(&short, &|| false).unwrap(),
            train_json(&short).unwrap()
        );
    }

    #[test]
    fn unknown_presets_and_accuracies_are_named() {
        assert!(
            preset_of("stabel")
                .unwrap_err()
                .to_string()
                .contains("stable")
        );
        assert_eq!(accuracy_of("training").unwrap(), Accuracy::Training);
        assert!(
            accuracy_of("fast")
                .unwrap_err()
                .to_string()
                .contains("accuracy")
        );
    }

    #[test]
    fn train_json_is_the_in_memory_report() {
        let args = TrainRequest {
            params: ModelParams::default(),
            preset: "paper".into(),
            seeds: vec![3, 1],
            episodes: 5,
            accuracy: "default".into(),
            options: Map::new(),
            schedule: None,
            init_from: None,
        };
        let text = train_json(&args).unwrap();
        let report = commands::train_in_memory(
            &args.params,
            Preset::Paper,
            &Preset::Paper.spec(),
            &[3, 1],
            5,
            Accuracy::Default,
        )
        .unwrap();
        assert_eq!(text, serde_json::to_string(&report).unwrap());
        let seeds: Vec<u64> = report.seeds.iter().map(|s| s.seed).collect();
        assert_eq!(seeds, [3, 1]);
        let e = train_json(&TrainRequest {
            episodes: 0,
            ..args
        })
        .unwrap_err();
        assert!(e.to_string().contains("episodes"), "{e}");
    }
}
