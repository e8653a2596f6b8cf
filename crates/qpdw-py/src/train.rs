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
use qpdw_experiments::learning::{LearnerSpec, Preset};
use qpdw_experiments::limits;
use serde_json::{Map, Value};

use crate::core::BindError;

/// What `qpdw.train` was asked.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainArgs {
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

/// The learner options' own range checks, before any training, naming the option; and
/// the bounds on the work an option can ask for (`limits::MAX_POLISH_ITERATIONS`,
/// `limits::MAX_POLICY_REDRAWS`).
fn validate_spec(spec: &LearnerSpec) -> Result<(), BindError> {
    limits::count(
        "evaluation.polish_iterations",
        spec.evaluation.polish_iterations,
        0,
        limits::MAX_POLISH_ITERATIONS,
    )?;
    let redraws = spec.learner.policy.max_redraws;
    if u64::from(redraws) > limits::MAX_POLICY_REDRAWS {
        return Err(BindError::input(
            "learner.policy.max_redraws",
            redraws,
            format!(
                "out of range: allowed 0 ≤ learner.policy.max_redraws ≤ {}",
                limits::MAX_POLICY_REDRAWS
            ),
        ));
    }
    if let Err(e) = spec.learner.clone().check() {
        return Err(BindError::input(
            format!("learner.{}", e.field()),
            "",
            e.to_string(),
        ));
    }
    if let Some(sel) = spec.selection
        && let Err(e) = pg_rl::Selector::<4>::new(sel)
    {
        return Err(BindError::input(
            format!("selection.{}", e.field()),
            "",
            e.to_string(),
        ));
    }
    Ok(())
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
    let mut spec = preset.spec();
    for (key, v) in options {
        set_option(&mut value, key, v.clone())?;
        spec = serde_json::from_value(value.clone())
            .map_err(|e| BindError::input(key, v, format!("invalid learner option: {e}")))?;
    }
    validate_spec(&spec)?;
    Ok(spec)
}

/// Whether an experiment error is the caller's (invalid input) rather than a failure
/// of the run.
pub fn is_input_error(e: &ExperimentError) -> bool {
    use qpdw_control::ControlError;
    match e {
        ExperimentError::Params(_) | ExperimentError::Config { .. } => true,
        ExperimentError::Limit(_) => true,
        ExperimentError::Learner(qpdw_experiments::LearnerError::Config(_)) => true,
        ExperimentError::Sim(s) => !s.is_numerical(),
        ExperimentError::Control(ControlError::Sim(s)) => !s.is_numerical(),
        ExperimentError::Control(_) => true,
        _ => false,
    }
}

/// Runs `qpdw.train`: the JSON text `qpdw train --json` prints for these seeds (with
/// the preset's own spec and no options, byte for byte).
pub fn train_json(args: &TrainArgs) -> Result<String, BindError> {
    let preset = preset_of(&args.preset)?;
    let accuracy = accuracy_of(&args.accuracy)?;
    let spec = spec_with_options(preset, &args.options)?;
    let report = commands::train_in_memory(
        &args.params,
        preset,
        &spec,
        &args.seeds,
        args.episodes,
        accuracy,
    )
    .map_err(|e| BindError::Train {
        input: is_input_error(&e),
        message: e.to_string(),
    })?;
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
        let args = TrainArgs {
            params: ModelParams::default(),
            preset: "paper".into(),
            seeds: vec![3, 1],
            episodes: 5,
            accuracy: "default".into(),
            options: Map::new(),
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
        let e = train_json(&TrainArgs {
            episodes: 0,
            ..args
        })
        .unwrap_err();
        assert!(e.to_string().contains("episodes"), "{e}");
    }
}
