//! Property tests of the input contract (docs/reliability.md): no parameter file and no
//! command-line size makes anything panic. A parameter file either builds a model that
//! simulates or is refused with a typed [`ParamsError`]; a size either passes its
//! documented bound or is refused with a typed [`LimitError`].

use std::sync::atomic::{AtomicUsize, Ordering};

use biped_dynamics::{ModelParams, ParamsError, Variant};
use proptest::prelude::*;
use qpdw_control::{ControlVector, DisturbanceSchedule};
use qpdw_experiments::limits::{self, LimitError};
use serde_json::{Map, Value};

/// Valid models that were also simulated (capped: a simulation costs milliseconds, a
/// parse and check microseconds).
static SIMULATED: AtomicUsize = AtomicUsize::new(0);
const MAX_SIMULATED: usize = 400;
/// Generated files that gave a valid model (the property must not hold vacuously).
static VALID: AtomicUsize = AtomicUsize::new(0);

/// A number for a field whose card value is `typical`: anything finite, or within three
/// decades of the card's value (so that many generated files are valid).
fn number(typical: f64) -> BoxedStrategy<Value> {
    prop_oneof![
        3 => (-3.0f64..3.0).prop_map(move |e| Value::from(typical * 10f64.powf(e))),
        1 => any::<f64>().prop_filter("finite", |x| x.is_finite()).prop_map(Value::from),
        1 => prop_oneof![Just(0.0), Just(-1.0), Just(1e300), Just(-0.0), Just(5e-324)]
            .prop_map(Value::from),
    ]
    .boxed()
}

/// A JSON group of `fields` (each present or not), or now and then a wrong shape.
fn group(fields: &'static [(&'static str, f64)]) -> BoxedStrategy<Value> {
    let object = fields
        .iter()
        .map(|&(name, typical)| {
            proptest::option::weighted(0.7, number(typical)).prop_map(move |v| (name, v))
        })
        .collect::<Vec<_>>()
        .prop_map(|entries| {
            let map: Map<String, Value> = entries
                .into_iter()
                .filter_map(|(k, v)| v.map(|v| (k.to_string(), v)))
                .collect();
            Value::Object(map)
        });
    prop_oneof![
        12 => object,
        1 => prop::collection::vec(number(1.0), 0..5).prop_map(Value::Array),
        1 => Just(Value::from("0.33")),
    ]
    .boxed()
}

const SEGMENT: &[(&str, f64)] = &[
    ("length", 0.33),
    ("mass", 0.5),
    ("com", 0.165),
    ("inertia", 0.0045),
];

/// A whole parameter file as JSON text.
fn params_file() -> impl Strategy<Value = String> {
    let top = group(&[("gravity", 9.81), ("slope", 0.03), ("hip_mass", 4.0)]);
    let nested = (
        proptest::option::weighted(0.5, group(SEGMENT)),
        proptest::option::weighted(0.5, group(SEGMENT)),
        proptest::option::weighted(0.5, group(&[("radius", 0.13), ("mass", 0.02)])),
        proptest::option::weighted(0.5, group(&[("min", 0.1), ("max", 0.785)])),
    );
    (top, nested).prop_map(|(mut top, (thigh, shank, foot, knee))| {
        if let Value::Object(map) = &mut top {
            for (name, v) in [
                ("thigh", thigh),
                ("shank", shank),
                ("foot", foot),
                ("knee", knee),
            ] {
                if let Some(v) = v {
                    map.insert(name.into(), v);
                }
            }
        }
        top.to_string()
    })
}

/// A refusal must name what is wrong: a field, or the file's shape.
/// One generated file: parse, check both variants, simulate (see the test below).
fn parse_check_simulate(file: &str) -> Result<(), TestCaseError> {
    let params = match ModelParams::from_json_str(file) {
        Ok(p) => p,
        Err(e) => {
            assert_typed(&e, file);
            return Ok(());
        }
    };
    for variant in [Variant::KneeLocked, Variant::KneeFree] {
        match params.check(variant) {
            Err(e) => assert_typed(&e, file),
            Ok(model) => {
                VALID.fetch_add(1, Ordering::Relaxed);
                prop_assert!(model.total_mass() > 0.0 && model.total_mass().is_finite());
                if SIMULATED.fetch_add(1, Ordering::Relaxed) < MAX_SIMULATED {
                    // Two steps from the card's initial condition: a fall, a walk or a
                    // typed numerical error are all fine; a panic is not.
                    let _ = qpdw_control::walk(
                        model,
                        std::f64::consts::FRAC_PI_6,
                        1.0,
                        ControlVector::ZERO,
                        2,
                        DisturbanceSchedule::none(),
                    );
                }
            }
        }
    }
    Ok(())
}

#[test]
fn any_parameter_file_simulates_or_is_refused_with_a_typed_error() {
    let config = ProptestConfig {
        cases: 10_000,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let mut runner = proptest::test_runner::TestRunner::new(config);
    if let Err(e) = runner.run(&params_file(), |file| parse_check_simulate(&file)) {
        panic!("{e}");
    }
    let valid = VALID.load(Ordering::Relaxed);
    assert!(valid >= 200, "only {valid} of 20 000 checks gave a model");
    assert!(SIMULATED.load(Ordering::Relaxed) >= MAX_SIMULATED.min(valid));
}

fn assert_typed(err: &ParamsError, file: &str) {
    let text = err.to_string();
    assert!(!text.is_empty(), "{file}");
    match err {
        ParamsError::NotFinite { field, .. }
        | ParamsError::Negative { field, .. }
        | ParamsError::NonPositive { field, .. }
        | ParamsError::OutOfRange { field, .. }
        | ParamsError::SingularMassMatrix { field, .. }
        | ParamsError::NotAnObject { field, .. } => {
            assert!(text.contains(field), "`{text}` names `{field}` ({file})");
        }
        ParamsError::Parse { .. } => {}
        other => panic!("unexpected error {other:?} for {file}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn any_command_line_size_passes_its_bound_or_is_refused(
        first in any::<u64>(),
        seeds in prop_oneof![0usize..2048, any::<usize>()],
        episodes in prop_oneof![0usize..200_000, any::<usize>()],
        every in prop_oneof![0usize..200_000, any::<usize>()],
        presets in 0usize..100,
        n in prop_oneof![0usize..1000, any::<usize>()],
        steps in prop_oneof![0usize..20_000, any::<usize>()],
        theta in prop_oneof![-4.0f64..4.0, any::<f64>()],
        omega in prop_oneof![-200.0f64..200.0, any::<f64>()],
        to in prop_oneof![-1.0f64..1.0, any::<f64>()],
        threads in prop_oneof![0usize..64, any::<usize>()],
        pushes in prop::collection::vec(prop_oneof![0usize..100, any::<usize>()], 0..8),
    ) {
        if let Ok(list) = limits::seed_range(first, seeds) {
            prop_assert_eq!(list.len(), seeds);
            prop_assert!(list.windows(2).all(|w| w[1] == w[0] + 1), "no wrap");
        }
        if limits::train(seeds, episodes, every, presets).is_ok() {
            prop_assert!((1..=limits::MAX_SEEDS).contains(&seeds));
            prop_assert!((1..=limits::MAX_EPISODES).contains(&episodes));
            prop_assert!(seeds * episodes * presets <= limits::MAX_TOTAL_EPISODES);
        }
        match limits::simulate(Some((theta, omega)), steps, &pushes) {
            Ok(()) => {
                prop_assert!(theta.abs() < std::f64::consts::PI);
                prop_assert!(omega.abs() <= limits::MAX_ABS_OMEGA);
                prop_assert!((1..=limits::MAX_SIM_STEPS).contains(&steps));
                prop_assert!(pushes.iter().all(|&p| p <= steps));
            }
            Err(LimitError::OutOfRange { field, allowed, .. }) => {
                prop_assert!(!field.is_empty() && !allowed.is_empty());
            }
            Err(other) => prop_assert!(false, "unexpected {other:?}"),
        }
        if limits::basin(n, steps).is_ok() {
            prop_assert!(n * n * steps <= limits::MAX_BASIN_WORK);
        }
        if limits::continuation_to(to, 0.03).is_ok() {
            prop_assert!(to > 0.03 && to <= limits::MAX_CONTINUATION_SLOPE);
        }
        if let Ok(t) = limits::threads(threads, 2) {
            prop_assert!((1..=2).contains(&t.count));
            prop_assert_eq!(t.warning.is_some(), threads > 2);
        }
    }
}

/// Random numbers as text, as a careless user or a script might pass them.
fn arg_number() -> impl Strategy<Value = String> {
    prop_oneof![
        (-4.0f64..4.0).prop_map(|x| format!("{x}")),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("1e300".to_string()),
        Just("".to_string()),
        Just("0x10".to_string()),
    ]
}

proptest! {
    // Each case starts the binary: a few dozen, not thousands (the library functions
    // above cover the bulk). Valid step caps are kept small so each run is short.
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn the_binary_never_panics_on_random_simulate_arguments(
        theta in arg_number(),
        omega in arg_number(),
        steps in prop_oneof![(0usize..40).prop_map(|n| n.to_string()), any::<u64>().prop_map(|n| n.to_string()), Just("-1".to_string())],
        tau in prop::collection::vec(arg_number(), 0..6),
        threads in prop_oneof![Just(None), (0usize..100_000).prop_map(Some)],
    ) {
        let mut args = vec![];
        if let Some(t) = threads {
            args.extend(["--threads".to_string(), t.to_string()]);
        }
        args.extend([
            "simulate".to_string(), "--variant".into(), "free".into(),
            format!("--theta={theta}"), format!("--omega={omega}"),
            format!("--max-steps={steps}"), "--json".into(),
        ]);
        if !tau.is_empty() {
            args.push(format!("--tau={}", tau.join(",")));
        }
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_qpdw"))
            .args(&args)
            .stdin(std::process::Stdio::null())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        prop_assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        match out.status.code() {
            Some(0) => {
                let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
                prop_assert!(v.get("outcome").is_some());
            }
            Some(2) => prop_assert!(out.stdout.is_empty(), "{args:?}"),
            other => prop_assert!(false, "{args:?}: status {other:?}, {stderr}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, failure_persistence: None, ..ProptestConfig::default() })]

    /// `animate` is held to `simulate`'s bounds plus its frame budget.
    #[test]
    fn any_animation_request_passes_its_bounds_or_is_refused(
        theta in proptest::option::of(prop_oneof![-4.0f64..4.0, any::<f64>()]),
        omega in proptest::option::of(prop_oneof![-200.0f64..200.0, any::<f64>()]),
        steps in prop_oneof![0usize..20_000, any::<usize>()],
        pushes in prop::collection::vec(prop_oneof![0usize..100, any::<usize>()], 0..4),
        fps in prop_oneof![0.0f64..1200.0, any::<f64>()],
        speed in prop_oneof![0.0f64..3.0, any::<f64>()],
        title in proptest::option::of(any::<String>()),
    ) {
        match limits::animate(theta, omega, steps, &pushes, fps, speed, title.as_deref()) {
            Ok(()) => {
                prop_assert!(theta.is_none_or(|t| t.abs() < std::f64::consts::PI));
                prop_assert!(omega.is_none_or(|w| w.abs() <= limits::MAX_ABS_OMEGA));
                prop_assert!((1..=limits::MAX_SIM_STEPS).contains(&steps));
                prop_assert!(pushes.iter().all(|&p| p <= steps));
                prop_assert!((1.0..=1000.0).contains(&fps) && (0.1..=2.0).contains(&speed));
                let frames = fps * limits::MAX_STEP_DURATION * steps as f64;
                prop_assert!(frames <= limits::MAX_ANIMATION_FRAMES);
                prop_assert!(title.is_none_or(|t| !t.chars().any(char::is_control)));
            }
            Err(LimitError::OutOfRange { field, allowed, .. }) => {
                prop_assert!(!field.is_empty() && !allowed.is_empty());
            }
            Err(other) => prop_assert!(false, "unexpected {other:?}"),
        }
    }

    /// Whatever a message quotes, it reaches the terminal as one bounded line without
    /// control characters.
    #[test]
    fn any_message_is_one_bounded_line(text in any::<String>(), repeat in 1usize..3000) {
        let m = qpdw_experiments::message::for_terminal(&text.repeat(repeat));
        prop_assert!(!m.chars().any(char::is_control), "{m:?}");
        prop_assert!(m.chars().count() <= qpdw_experiments::message::MAX_MESSAGE_CHARS + 40);
    }

    /// A JSON document is refused for a repeated key exactly when one of its objects
    /// has one.
    #[test]
    fn repeated_keys_are_found_at_any_depth(
        keys in prop::collection::vec(prop::collection::vec("[ab]{1,2}", 0..4), 1..4),
    ) {
        // Object i holds keys[i] and, under "z", object i + 1.
        let mut text = String::new();
        for (i, ks) in keys.iter().enumerate() {
            text.push('{');
            for k in ks {
                text.push_str(&format!("\"{k}\": {i}, "));
            }
            text.push_str("\"z\": ");
        }
        text.push_str("null");
        text.push_str(&"}".repeat(keys.len()));
        let repeated = keys.iter().any(|ks| {
            let set: std::collections::HashSet<_> = ks.iter().collect();
            set.len() < ks.len()
        });
        prop_assert!(serde_json::from_str::<Value>(&text).is_ok(), "{text}");
        let verdict = qpdw_experiments::io::validate_unique_keys(&text);
        prop_assert_eq!(verdict.is_err(), repeated, "{}", text);
    }
}

proptest! {
    // Each case starts the binary (and valid ones record a walk of a few steps).
    #![proptest_config(ProptestConfig { cases: 32, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn the_binary_never_panics_on_random_animate_arguments(
        theta in arg_number(),
        omega in arg_number(),
        steps in prop_oneof![(0usize..5).prop_map(|n| n.to_string()), any::<u64>().prop_map(|n| n.to_string())],
        fps in prop_oneof![(0.0f64..1200.0).prop_map(|x| format!("{x}")), arg_number()],
        title in any::<String>(),
        svg in any::<bool>(),
    ) {
        let dir = std::env::temp_dir().join(format!("qpdw-props-animate-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let out = dir.join(if svg { "walk.svg" } else { "walk" });
        let args = vec![
            "--quiet".to_string(), "--out".into(), out.display().to_string(), "animate".into(),
            format!("--theta={theta}"), format!("--omega={omega}"), format!("--max-steps={steps}"),
            format!("--fps={fps}"), "--tau=1,0.2,0.9,0.5".into(), "--title".into(), title.clone(),
        ];
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_qpdw"))
            .args(&args)
            .stdin(std::process::Stdio::null())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        prop_assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        let written: Vec<_> = std::fs::read_dir(&dir).map_or(vec![], |d| d.flatten().collect());
        match run.status.code() {
            Some(0) => {
                let file = if svg { out.clone() } else { out.join("animation.svg") };
                let text = std::fs::read_to_string(&file).unwrap();
                prop_assert!(text.chars().all(|c| matches!(c, '\t' | '\n' | '\r') || !c.is_control()));
            }
            Some(2) => {
                prop_assert!(run.stdout.is_empty(), "{args:?}");
                prop_assert_eq!(stderr.trim_end().lines().count(), 1, "{:?}", stderr);
                prop_assert!(written.is_empty(), "{args:?}: {written:?}");
            }
            other => prop_assert!(false, "{args:?}: status {other:?}, {stderr}"),
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
