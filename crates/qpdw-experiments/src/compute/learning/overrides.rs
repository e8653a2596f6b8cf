//! A learner spec with `key=value` overrides laid over it ([`SpecOverride`],
//! [`with_overrides`]): any field of a [`LearnerSpec`] named by its dotted path in the
//! spec's serde form (`learner.alpha_p=0.2`, `selection.every=20`,
//! `trust_region.radius=[0.1,0.02,0.1,0.1]`), as `examples/tune_policy.rs --set` and
//! `qpdw adapt --set` take them. A value that does not parse as JSON is taken as a
//! string. Fields a spec leaves out of its JSON while they are off ([`show_unset_fields`])
//! can be set; a group that is off in
//! the preset (`trust_region`: null) is set whole or field by field from nothing.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::LearnerSpec;
use super::spec_limits::SpecError;
use crate::ExperimentError;

/// One override: a dotted path into the spec's serde form and its value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecOverride {
    /// The field's path, e.g. `learner.alpha_p`.
    pub key: String,
    /// Its value.
    pub value: Value,
}

fn refuse(field: &str, value: impl ToString, allowed: impl Into<String>) -> ExperimentError {
    ExperimentError::Spec(SpecError {
        field: field.to_owned(),
        value: value.to_string(),
        allowed: allowed.into(),
    })
}

impl SpecOverride {
    /// Parses `key=value` (the value as JSON, else as a string).
    pub fn parse(text: &str) -> Result<SpecOverride, ExperimentError> {
        let (key, value) = text
            .split_once('=')
            .ok_or_else(|| refuse("set", text, "key=value"))?;
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(refuse(
                "set",
                text,
                "a field name or dotted path before `=`",
            ));
        }
        let value = serde_json::from_str(value).unwrap_or_else(|_| Value::String(value.into()));
        Ok(SpecOverride {
            key: key.to_owned(),
            value,
        })
    }
}

/// `spec` with `overrides` laid over it in order, then checked
/// ([`LearnerSpec::validate`]). An override naming no field of the spec, or leaving a
/// spec that does not deserialize (a wrong type), is refused naming its key and value.
pub fn with_overrides(
    spec: &LearnerSpec,
    overrides: &[SpecOverride],
) -> Result<LearnerSpec, ExperimentError> {
    let mut value = serde_json::to_value(spec).map_err(|e| refuse("spec", "", e.to_string()))?;
    show_unset_fields(&mut value);
    let mut out = spec.clone();
    for o in overrides {
        let slot = slot(&mut value, &o.key)?;
        *slot = o.value.clone();
        out = serde_json::from_value(value.clone())
            .map_err(|e| refuse(&o.key, &o.value, format!("a valid learner option ({e})")))?;
    }
    out.validate()?;
    Ok(out)
}

/// The fields a spec's JSON leaves out while they are off (so that every preset's JSON,
/// and its checkpoints, stay as they were before the fields existed), put back at their
/// off values so that an override can set them: the reward's `energy_cost` (0), the
/// evaluation's `energy` term (none), `stability_descent` (0) and `stable_weight` (0), and the trust region's
/// `reopen` (false). Python's options (`qpdw.train`) use it too.
pub fn show_unset_fields(spec: &mut Value) {
    let Value::Object(map) = spec else {
        return;
    };
    map.entry("energy_cost").or_insert(Value::from(0.0));
    if let Some(Value::Object(e)) = map.get_mut("evaluation") {
        e.entry("energy").or_insert(Value::Null);
        e.entry("stability_descent").or_insert(Value::from(0));
        e.entry("stable_weight").or_insert(Value::from(0.0));
    }
    if let Some(Value::Object(t)) = map.get_mut("trust_region") {
        t.entry("reopen").or_insert(Value::Bool(false));
    }
}

/// The slot of `key` in `spec`: every part must name an existing field, except below a
/// group that is null (off), which is built from nothing.
fn slot<'v>(spec: &'v mut Value, key: &str) -> Result<&'v mut Value, ExperimentError> {
    let mut at = spec;
    let mut fresh = false;
    for part in key.split('.') {
        if at.is_null() {
            *at = Value::Object(Default::default());
            fresh = true;
        }
        let Value::Object(map) = at else {
            return Err(refuse(
                key,
                "",
                format!("a path into groups: `{part}` is below a value"),
            ));
        };
        if !fresh && !map.contains_key(part) {
            let known: Vec<&str> = map.keys().map(String::as_str).collect();
            return Err(refuse(key, "", format!("one of the fields {known:?}")));
        }
        at = map.entry(part).or_insert(Value::Null);
    }
    Ok(at)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::learning::Preset;

    fn set(text: &str) -> Result<LearnerSpec, ExperimentError> {
        with_overrides(&Preset::Stable.spec(), &[SpecOverride::parse(text)?])
    }

    fn field_of(text: &str) -> String {
        match set(text) {
            Err(ExperimentError::Spec(e)) => e.field,
            other => panic!("{text}: {other:?}"),
        }
    }

    #[test]
    fn an_override_changes_that_field_only() {
        let base = Preset::Stable.spec();
        let spec = set("regularity=0.25").unwrap();
        assert_eq!(spec.regularity, 0.25);
        assert_eq!(
            LearnerSpec {
                regularity: base.regularity,
                ..spec
            },
            base
        );
        assert_eq!(set("energy_cost=0.5").unwrap().energy_cost, 0.5);
        let descent = set("evaluation.stability_descent=25").unwrap();
        assert_eq!(descent.evaluation.stability_descent, 25);
        assert!(with_overrides(&base, &[]).unwrap() == base);
    }

    #[test]
    fn bad_overrides_are_refused_naming_the_key() {
        assert_eq!(field_of("regularit=0.25"), "regularit");
        assert_eq!(field_of("regularity=\"x\""), "regularity");
        assert_eq!(field_of("regularity.x=1"), "regularity.x");
        assert_eq!(field_of("no_equals_sign"), "set");
        assert_eq!(field_of("a..b=1"), "set");
    }
}
