//! The animated SVG and the single-file HTML viewer (issue 15): the SVG is XML with one
//! animated group per body, its key times span the walk, and its first and last frames
//! are the simulated start and end postures; the viewer embeds the library's trajectory,
//! sampled from the integrator's dense output.

use biped_dynamics::{Model, ModelParams, Pose, WalkerState};
use qpdw_control::{ControlVector, DisturbanceSchedule, StepResult, WalkingEpisode};
use qpdw_experiments::animate::{self, Animation, AnimationSpec, RenderOptions, html, svg};

/// Stage 1's ωˢ on the card's parameters (docs/results.md); any start works here.
const OMEGA: f64 = 1.1345;
const THETA: f64 = std::f64::consts::FRAC_PI_6;
/// A learned τ̄ of the report (it walks; the tests hold for any outcome).
const LEARNED: [f64; 4] = [2.1681, 0.1262, 0.9002, 0.1583];

fn spec(tau: [f64; 4], max_steps: usize, pushes: &[usize]) -> AnimationSpec {
    AnimationSpec {
        disturb_steps: pushes.to_vec(),
        title: "test <walk> & \"quotes\"".into(),
        ..AnimationSpec::new(
            THETA,
            OMEGA,
            ControlVector::from_array(tau).unwrap(),
            max_steps,
        )
    }
}

/// The walk simulated independently of the animation module: the model, the start and
/// end states, and the heel strikes before the end.
fn simulate(p: &ModelParams, s: &AnimationSpec) -> (Model, WalkerState, WalkerState, usize) {
    let model = p.check(s.variant).unwrap();
    let mut ep = WalkingEpisode::new(model.clone(), s.theta, s.omega)
        .unwrap()
        .with_disturbances(DisturbanceSchedule::on_steps(s.disturb_steps.clone()))
        .unwrap();
    let start = ep.run().state;
    let (mut end, mut strikes) = (start, 0);
    while strikes < s.max_steps {
        match ep.step(s.tau).unwrap() {
            StepResult::Walked(c) => {
                end = c.record.state;
                strikes += 1;
            }
            StepResult::Failed(f) => {
                end = f.state;
                break;
            }
        }
    }
    (model, start, end, strikes)
}

/// Hip, knees and ankles of physical legs A (the initial stance leg) and B of `state`
/// in step `step` (labels swap at every heel strike).
fn posture(model: &Model, state: &WalkerState, step: usize) -> [[f64; 2]; 5] {
    let p: Pose = model.pose(&state.q, state.stance_centre_x(model));
    let stance = [p.stance_knee, p.stance_ankle];
    let swing = [p.swing_knee, p.swing_ankle];
    let (a, b) = if step.is_multiple_of(2) {
        (stance, swing)
    } else {
        (swing, stance)
    };
    [p.hip, a[0], a[1], b[0], b[1]]
}

fn floats(s: &str) -> Vec<f64> {
    s.split(|c: char| c == ';' || c.is_whitespace())
        .filter(|x| !x.is_empty())
        .map(|x| x.parse().unwrap())
        .collect()
}

/// The one `animateTransform` of a body group: (values per key, keyTimes, dur).
fn animation_of(group: roxmltree::Node) -> (Vec<Vec<f64>>, Vec<f64>, f64) {
    let anims: Vec<_> = group
        .children()
        .filter(|n| n.has_tag_name("animateTransform"))
        .collect();
    assert_eq!(anims.len(), 1, "one animation per body group");
    let a = anims[0];
    assert_eq!(a.attribute("repeatCount"), Some("indefinite"), "it loops");
    let values: Vec<Vec<f64>> = a
        .attribute("values")
        .unwrap()
        .split(';')
        .map(floats)
        .collect();
    let keys = floats(a.attribute("keyTimes").unwrap());
    let dur: f64 = a
        .attribute("dur")
        .unwrap()
        .trim_end_matches('s')
        .parse()
        .unwrap();
    assert_eq!(values.len(), keys.len());
    (values, keys, dur)
}

/// Posture \[m\] at key `k` of the SVG's body animations (millimetres, degrees).
fn svg_posture(doc: &roxmltree::Document, anim: &Animation, k: usize) -> [[f64; 2]; 5] {
    let values = |id: &str| {
        let g = doc
            .descendants()
            .find(|n| n.attribute("id") == Some(id))
            .unwrap();
        animation_of(g).0[k].clone()
    };
    let g = anim.geometry;
    let hip = values("hip");
    let hip = [hip[0] / 1000.0, hip[1] / 1000.0];
    let along = |p: [f64; 2], l: f64, deg: f64| {
        let phi = deg.to_radians();
        [p[0] + l * phi.sin(), p[1] - l * phi.cos()]
    };
    let leg = |l: &str| {
        let thigh = values(&format!("thigh-{l}"))[0];
        let knee = along(hip, g.thigh, thigh);
        let shank = thigh + values(&format!("shank-{l}"))[0];
        [knee, along(knee, g.shank, shank)]
    };
    let (a, b) = (leg("a"), leg("b"));
    [hip, a[0], a[1], b[0], b[1]]
}

fn assert_posture(got: [[f64; 2]; 5], want: [[f64; 2]; 5], what: &str) {
    for (i, (g, w)) in got.iter().zip(want.iter()).enumerate() {
        for c in 0..2 {
            assert!(
                (g[c] - w[c]).abs() <= 1e-6,
                "{what}: point {i} coordinate {c}: {} vs {}",
                g[c],
                w[c]
            );
        }
    }
}

fn check_svg(s: AnimationSpec) -> Animation {
    let params = ModelParams::default();
    let anim = animate::record(&params, &s).unwrap();
    let options = RenderOptions::default();
    let text = svg::to_svg(&anim, &options).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("the SVG is well-formed XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");

    // One animated group per body: the hip and each leg's thigh and shank.
    let bodies: Vec<&str> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("body"))
        .map(|n| n.attribute("id").unwrap())
        .collect();
    assert_eq!(bodies, svg::BODIES);
    let mut count = None;
    for id in svg::BODIES {
        let g = doc
            .descendants()
            .find(|n| n.attribute("id") == Some(id))
            .unwrap();
        let (values, keys, dur) = animation_of(g);
        // Key times span the walk: 0 at t = 0, the last frame at the end of the walk
        // (played at `speed`), then the held end posture at 1.
        assert_eq!(keys[0], 0.0);
        assert_eq!(*keys.last().unwrap(), 1.0);
        assert!(
            keys.windows(2).all(|w| w[0] < w[1]),
            "{id}: keyTimes increase"
        );
        let end_key = keys[keys.len() - 2];
        approx::assert_abs_diff_eq!(end_key * dur * options.speed, anim.end_time, epsilon = 1e-4);
        approx::assert_abs_diff_eq!(
            dur,
            anim.end_time / options.speed + options.hold,
            epsilon = 1e-4
        );
        assert_eq!(values[values.len() - 1], values[values.len() - 2]);
        assert_eq!(*count.get_or_insert(keys.len()), keys.len());
    }

    let (model, start, end, strikes) = simulate(&params, &s);
    assert_posture(
        svg_posture(&doc, &anim, 0),
        posture(&model, &start, 0),
        "start",
    );
    let last = count.unwrap() - 1;
    assert_posture(
        svg_posture(&doc, &anim, last),
        posture(&model, &end, strikes),
        "end",
    );
    assert_eq!(anim.steps_walked, strikes);
    anim
}

#[test]
fn svg_of_the_learned_gait_starts_and_ends_in_the_simulated_postures() {
    let anim = check_svg(spec(LEARNED, 8, &[3]));
    assert_eq!(anim.pushes.len(), 1);
}

#[test]
fn svg_of_the_passive_walker_ends_in_its_failure_posture() {
    let anim = check_svg(spec([0.0; 4], 50, &[]));
    // The passive knee walker does not walk 50 steps (paper §4.1).
    assert_ne!(anim.outcome, "max_steps");
    assert!(anim.steps_walked < 50);
}

#[test]
fn svg_of_the_knee_locked_walker_keeps_its_knees_straight() {
    let anim = check_svg(AnimationSpec {
        variant: biped_dynamics::Variant::KneeLocked,
        ..spec([0.0; 4], 6, &[])
    });
    let kmin = ModelParams::default().knee.min;
    for f in &anim.frames {
        for l in 0..2 {
            approx::assert_abs_diff_eq!(f.thigh[l] - f.shank[l], kmin, epsilon = 1e-9);
        }
    }
}

#[test]
fn frames_follow_physical_legs_and_come_from_the_dense_output() {
    let params = ModelParams::default();
    let s = spec(LEARNED, 10, &[]);
    let anim = animate::record(&params, &s).unwrap();
    // Physical legs move continuously: a stance/swing mix-up at a heel strike would move
    // a knee or ankle by a step length (~0.4 m) between frames 1/60 s apart.
    for w in anim.frames.windows(2) {
        let (p, q) = (w[0].points(&anim.geometry), w[1].points(&anim.geometry));
        for l in 0..2 {
            for (a, b) in [(p.knee[l], q.knee[l]), (p.ankle[l], q.ankle[l])] {
                let d = (a[0] - b[0]).hypot(a[1] - b[1]);
                assert!(d < 0.1, "leg {l} jumps {d} m at t = {}", w[1].t);
            }
        }
        assert!(w[0].t < w[1].t && w[1].step >= w[0].step);
    }
    // The frames between events are the recorder's samples of the dense output.
    let model = params.check(s.variant).unwrap();
    let mut ep = WalkingEpisode::new(model, s.theta, s.omega)
        .unwrap()
        .with_trajectory(1.0 / s.fps)
        .unwrap();
    ep.walk(s.tau, s.max_steps).unwrap();
    let samples = ep.trajectory();
    let mut matched = 0;
    for f in &anim.frames {
        if let Some(x) = samples.iter().find(|x| x.t == f.t) {
            assert_eq!(f.hip, x.pose.hip);
            matched += 1;
        }
    }
    assert!(matched + anim.steps.len() + 1 >= anim.frames.len() && matched > 100);
    // Heel strikes are exact frames, each starting its step.
    for m in &anim.steps {
        let f = anim
            .frames
            .iter()
            .find(|f| f.t == m.t)
            .expect("frame at heel strike");
        assert_eq!(f.step, m.n);
    }
}

/// The text of the viewer's embedded JSON, found without the library's helper.
fn embedded_json(text: &str) -> serde_json::Value {
    let open = "id=\"walk-data\">";
    let start = text.find(open).expect("walk-data element") + open.len();
    let len = text[start..].find("</script>").unwrap();
    serde_json::from_str(&text[start..start + len]).expect("valid JSON")
}

#[test]
fn html_viewer_embeds_the_same_trajectory() {
    let params = ModelParams::default();
    let s = spec(LEARNED, 8, &[2, 5]);
    let anim = animate::record(&params, &s).unwrap();
    let options = RenderOptions {
        speed: 0.5,
        ..RenderOptions::default()
    };
    let text = html::to_html(&anim, &options).unwrap();
    // Self-contained: no network, no external script or style.
    for needle in ["http://", "https://", " src=", "<link", "@import"] {
        assert!(
            !text.contains(needle),
            "the viewer must not load `{needle}`"
        );
    }
    assert!(text.starts_with("<!DOCTYPE html>") && text.contains("<canvas id=\"return\""));
    let v = embedded_json(&text);
    let columns: Vec<&str> = v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(columns, html::COLUMNS);
    let rows = v["frames"].as_array().unwrap();
    assert_eq!(rows.len(), anim.frames.len());
    for (row, f) in rows.iter().zip(&anim.frames) {
        let r: Vec<f64> = row
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let want = [
            f.t,
            f.step as f64,
            f.hip[0],
            f.hip[1],
            f.thigh[0],
            f.shank[0],
            f.thigh[1],
            f.shank[1],
        ];
        for (g, w) in r.iter().zip(want) {
            // Rounded to 1 µs, 1 µm and 0.1 µrad.
            assert!((g - w).abs() <= 5.1e-7, "{g} vs {w} at t = {}", f.t);
        }
    }
    // Heel strikes, pushes and the speed are there too.
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), anim.steps.len());
    let pushed: Vec<u64> = steps
        .iter()
        .filter(|m| m["pushed"].as_bool().unwrap())
        .map(|m| m["n"].as_u64().unwrap())
        .collect();
    assert_eq!(pushed, [2, 5]);
    let push = &v["pushes"][0];
    approx::assert_abs_diff_eq!(
        push["start"].as_f64().unwrap() - anim.steps[2].t,
        qpdw_control::HipPush::default().delay,
        epsilon = 1e-9
    );
    assert_eq!(v["speed"].as_f64(), Some(0.5));
    // The title cannot close the data element early, and the library reads it back.
    assert_eq!(v["title"].as_str(), Some("test <walk> & \"quotes\""));
    assert_eq!(
        html::extract_data(&text).unwrap(),
        html::viewer_data(&anim, &options)
    );
}

#[test]
fn invalid_settings_name_the_field() {
    let params = ModelParams::default();
    let mut s = spec(LEARNED, 3, &[]);
    s.fps = 0.0;
    let e = animate::record(&params, &s).unwrap_err().to_string();
    assert!(e.contains("fps"), "{e}");
    s.fps = 60.0;
    let anim = animate::record(&params, &s).unwrap();
    let slow = RenderOptions {
        speed: 0.05,
        ..RenderOptions::default()
    };
    let e = svg::to_svg(&anim, &slow).unwrap_err().to_string();
    assert!(e.contains("speed") && e.contains("0.05"), "{e}");
    let e = animate::save(&params, &s, &RenderOptions::default(), "x.png".as_ref())
        .unwrap_err()
        .to_string();
    assert!(e.contains("out") && e.contains("x.png"), "{e}");
    let e = animate::save_all(&params, &s, &RenderOptions::default(), "x.png".as_ref())
        .unwrap_err()
        .to_string();
    assert!(e.contains("x.png"), "{e}");
    // A directory gets both files, from one recording.
    let dir = std::env::temp_dir().join(format!("qpdw-animate-{}", std::process::id()));
    let (_, files) = animate::save_all(&params, &s, &RenderOptions::default(), &dir).unwrap();
    let names: Vec<_> = files.iter().map(|(p, _)| p.file_name().unwrap()).collect();
    assert_eq!(names, ["animation.svg", "animation.html"]);
    for (path, bytes) in &files {
        assert_eq!(std::fs::metadata(path).unwrap().len() as usize, *bytes);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Key times of every SMIL animation in `text` (each list must be usable by a browser).
fn all_key_times(text: &str) -> Vec<(String, Vec<f64>, usize)> {
    let doc = roxmltree::Document::parse(text).expect("well-formed XML");
    doc.descendants()
        .filter(|n| n.has_tag_name("animate") || n.has_tag_name("animateTransform"))
        .map(|n| {
            let keys = floats(n.attribute("keyTimes").unwrap());
            let values = n.attribute("values").unwrap().split(';').count();
            (n.attribute("calcMode").unwrap().to_string(), keys, values)
        })
        .collect()
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(12))]

    /// Any walk, any playback settings: the SVG parses and every animation's key times
    /// start at 0 and never decrease (strictly increase for the linear body and camera
    /// animations, ending at 1), one value per key; the viewer's frames are in time order.
    #[test]
    fn every_walk_gives_valid_smil_and_ordered_frames(
        theta in 0.3f64..0.8,
        omega in 0.5f64..1.8,
        amp in 0.0f64..3.0,
        dur in 0.05f64..0.3,
        flex in 0.0f64..1.5,
        ext in 0.0f64..0.5,
        max_steps in 1usize..7,
        pushes in proptest::collection::vec(0usize..7, 0..3),
        fps in 10.0f64..120.0,
        svg_fps in 5.0f64..60.0,
        speed in 0.1f64..2.0,
        hold in 0.0f64..2.0,
    ) {
        let s = AnimationSpec {
            disturb_steps: pushes,
            fps,
            ..AnimationSpec::new(
                theta,
                omega,
                ControlVector::from_array([amp, dur, flex, ext]).unwrap(),
                max_steps,
            )
        };
        let anim = animate::record(&ModelParams::default(), &s).unwrap();
        let options = RenderOptions { speed, svg_fps, hold, ..RenderOptions::default() };
        let text = svg::to_svg(&anim, &options).unwrap();
        for (mode, keys, values) in all_key_times(&text) {
            proptest::prop_assert_eq!(keys[0], 0.0);
            proptest::prop_assert_eq!(keys.len(), values);
            proptest::prop_assert!(keys.iter().all(|k| (0.0..=1.0).contains(k)));
            if mode == "linear" {
                proptest::prop_assert!(keys.windows(2).all(|w| w[0] < w[1]), "{:?}", keys);
                proptest::prop_assert_eq!(*keys.last().unwrap(), 1.0);
            } else {
                proptest::prop_assert!(keys.windows(2).all(|w| w[0] <= w[1]), "{:?}", keys);
            }
        }
        proptest::prop_assert!(anim.frames.windows(2).all(|w| w[0].t < w[1].t));
        approx::assert_abs_diff_eq!(anim.frames.last().unwrap().t, anim.end_time);
        let data = html::extract_data(&html::to_html(&anim, &options).unwrap()).unwrap();
        proptest::prop_assert_eq!(data.frames.len(), anim.frames.len());
    }
}
