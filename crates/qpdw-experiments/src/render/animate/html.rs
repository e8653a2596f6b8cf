//! The single-file HTML viewer: the walk on a canvas with play/pause, a time slider,
//! playback speed 0.1×–2×, jumps from heel strike to heel strike, a timeline with the
//! pushes and stumbles, and the θ_n and ω_n return maps with the current step
//! highlighted. No network and no external script: the frames are embedded as JSON
//! ([`ViewerData`], in a `<script type="application/json" id="walk-data">` element) and
//! drawn by an inline script; nothing is simulated in JavaScript.
//!
//! The URL hash positions the viewer (for screenshots and links): `#t=1.5` shows the
//! walk paused at t = 1.5 s, `&speed=0.5` sets the speed, `&play` keeps it playing.

use serde::{Deserialize, Serialize};

use super::options::RenderOptions;
use super::recording::{Animation, Geometry, PushWindow, StepMark};
use super::svg::escape;
use crate::ExperimentError;

/// The viewer's script (inline in every file).
const VIEWER_JS: &str = include_str!("viewer.js");

/// Column names of [`ViewerData::frames`].
pub const COLUMNS: [&str; 8] = [
    "t", "step", "hip_x", "hip_y", "thigh_a", "shank_a", "thigh_b", "shank_b",
];

/// Decimals of the embedded numbers: 1 µs, 1 µm, 0.1 µrad.
const T_DECIMALS: i32 = 6;
const X_DECIMALS: i32 = 6;
const ANGLE_DECIMALS: i32 = 7;

/// What the viewer embeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViewerData {
    /// Caption.
    pub title: String,
    /// Control vector.
    pub tau: [f64; 4],
    /// Link lengths and slope.
    pub geometry: Geometry,
    /// Names of the frame columns ([`COLUMNS`]).
    pub columns: Vec<String>,
    /// One row per frame (rounded: t to 1 µs, positions to 1 µm, angles to 0.1 µrad).
    pub frames: Vec<[f64; 8]>,
    /// Heel strikes.
    pub steps: Vec<StepMark>,
    /// Pushes.
    pub pushes: Vec<PushWindow>,
    /// How the walk ended.
    pub outcome: String,
    /// Duration \[s\].
    pub end_time: f64,
    /// Successful heel strikes.
    pub steps_walked: usize,
    /// Distance \[m\].
    pub distance: f64,
    /// Initial playback speed.
    pub speed: f64,
}

fn round(x: f64, decimals: i32) -> f64 {
    let s = 10f64.powi(decimals);
    (x * s).round() / s
}

/// The data the viewer embeds for `anim`.
pub fn viewer_data(anim: &Animation, options: &RenderOptions) -> ViewerData {
    let frames = anim
        .frames
        .iter()
        .map(|f| {
            let a = |x: f64| round(x, ANGLE_DECIMALS);
            let p = |x: f64| round(x, X_DECIMALS);
            [
                round(f.t, T_DECIMALS),
                f.step as f64,
                p(f.hip[0]),
                p(f.hip[1]),
                a(f.thigh[0]),
                a(f.shank[0]),
                a(f.thigh[1]),
                a(f.shank[1]),
            ]
        })
        .collect();
    let steps = anim
        .steps
        .iter()
        .map(|m| StepMark {
            t: round(m.t, T_DECIMALS),
            theta: round(m.theta, ANGLE_DECIMALS),
            omega: round(m.omega, ANGLE_DECIMALS),
            contact_x: round(m.contact_x, X_DECIMALS),
            ..*m
        })
        .collect();
    ViewerData {
        title: anim.title.clone(),
        tau: anim.tau,
        geometry: anim.geometry,
        columns: COLUMNS.iter().map(|c| c.to_string()).collect(),
        frames,
        steps,
        pushes: anim.pushes.clone(),
        outcome: anim.outcome.clone(),
        end_time: anim.end_time,
        steps_walked: anim.steps_walked,
        distance: anim.distance,
        speed: options.speed,
    }
}

/// The embedded [`ViewerData`] of a viewer file written by [`to_html`].
pub fn extract_data(html: &str) -> Result<ViewerData, ExperimentError> {
    let bad = |reason: &str| ExperimentError::Config {
        field: "html",
        reason: reason.into(),
    };
    let open = "<script type=\"application/json\" id=\"walk-data\">";
    let start = html.find(open).ok_or_else(|| bad("no walk-data element"))? + open.len();
    let len = html[start..]
        .find("</script>")
        .ok_or_else(|| bad("walk-data is not closed"))?;
    serde_json::from_str(&html[start..start + len]).map_err(|e| bad(&e.to_string()))
}

const STYLE: &str = "body{font-family:sans-serif;margin:16px;color:#222;background:#fff}\
h1{font-size:20px;margin:0 0 4px}#summary{margin:0 0 12px;color:#555}\
main{display:flex;flex-wrap:wrap;gap:20px;align-items:flex-start}\
canvas{display:block;border:1px solid #ddd}#time{width:800px;margin:8px 0 2px}\
#timeline{cursor:pointer;border:none}#controls{margin-top:8px;display:flex;gap:8px;align-items:center}\
button{font-size:14px;padding:4px 10px}#readout{margin:6px 0;font-family:monospace}\
.legend{font-size:12px;color:#555;max-width:360px}";

fn summary(anim: &Animation) -> String {
    let t = &anim.tau;
    format!(
        "{} steps walked, outcome {}, {:.3} m in {:.2} s; τ = ({:.3} N·m, {:.3} s, {:.3} N·m, \
         {:.3} N·m); {} push(es), {} stumble(s); slope ε = {} rad",
        anim.steps_walked,
        anim.outcome,
        anim.distance,
        anim.end_time,
        t[0],
        t[1],
        t[2],
        t[3],
        anim.pushes.len(),
        anim.steps.iter().filter(|m| m.stumble).count(),
        anim.geometry.slope
    )
}

/// The animation as one self-contained HTML viewer.
pub fn to_html(anim: &Animation, options: &RenderOptions) -> Result<String, ExperimentError> {
    options.validate()?;
    if anim.frames.is_empty() {
        return Err(ExperimentError::Config {
            field: "frames",
            reason: "the animation has no frames".into(),
        });
    }
    let data = viewer_data(anim, options);
    // `<` only occurs inside JSON strings, where \u003c is the same character: the
    // element cannot be closed early by a title.
    let json = serde_json::to_string(&data)
        .map_err(|e| ExperimentError::Config {
            field: "frames",
            reason: e.to_string(),
        })?
        .replace('<', "\\u003c");
    let title = escape(if anim.title.is_empty() {
        "qpdw walk"
    } else {
        &anim.title
    });
    let (w, h) = (options.width, options.height);
    Ok(format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
<title>{title}</title><style>{STYLE}</style></head><body>\n\
<h1>{title}</h1><p id=\"summary\">{}</p>\n<main><section>\
<canvas id=\"walker\" width=\"{w}\" height=\"{h}\"></canvas>\
<input id=\"time\" type=\"range\" min=\"0\" max=\"{}\" step=\"any\" value=\"0\" aria-label=\"time\">\
<canvas id=\"timeline\" width=\"{w}\" height=\"30\"></canvas>\
<div id=\"controls\"><button id=\"play\">Pause</button>\
<button id=\"prev\" title=\"previous heel strike (←)\">◀ step</button>\
<button id=\"next\" title=\"next heel strike (→)\">step ▶</button>\
<label>speed <input id=\"speed\" type=\"range\" min=\"0.1\" max=\"2\" step=\"0.1\" value=\"{}\"></label>\
<span id=\"speedval\"></span></div><p id=\"readout\"></p></section>\n\
<aside><canvas id=\"return\" width=\"360\" height=\"640\"></canvas>\
<p class=\"legend\">Return maps x<sub>n+1</sub> against x<sub>n</sub> at the heel strikes \
(blue; orange: pushed steps; red ×: stumbles; faded: still to come; ringed: the last heel \
strike). Timeline: grey ticks heel strikes, orange bands pushes, red ticks stumbles. Keys: \
space play/pause, ← → step.</p></aside></main>\n\
<script type=\"application/json\" id=\"walk-data\">{json}</script>\n\
<script>\n{VIEWER_JS}</script>\n</body></html>\n",
        escape(&summary(anim)),
        anim.end_time,
        options.speed,
    ))
}
