//! The animated SVG: one self-contained, looping file animated with SMIL, which plays in
//! a browser and inside Markdown (as an image).
//!
//! Structure (world units are **millimetres** in slope coordinates, so three decimals
//! keep positions to 1 µm): a static group flips y and rotates the slope; inside it a
//! camera group follows the hip (a moving average, so the walker visibly advances);
//! inside that the ground, the footprints (each appears at its heel strike) and the
//! walker. Each body has one group with one `animateTransform`: the hip (translate, the
//! hip mass drawn in it), each thigh (rotate about the hip, nested in the hip group) and
//! each shank with its round foot (rotate about the knee *relative to its thigh*, nested
//! in the thigh). All animations share one `dur` and one `keyTimes`: frame times over the
//! playback duration, then the final posture held for `hold` seconds.

use std::fmt::Write as _;

use super::options::RenderOptions;
use super::recording::{Animation, Frame};
use crate::ExperimentError;

/// Millimetres per metre.
const MM: f64 = 1000.0;
/// Leg colours (A, B): B is drawn behind A.
const LEG_COLOURS: [&str; 2] = ["#1f5fa8", "#e07b1a"];
/// The hip-torque push marker colour.
const PUSH_COLOUR: &str = "#c0182a";
/// Half a second of camera smoothing either side \[s\].
const CAMERA_WINDOW: f64 = 0.5;

/// Ids of the body groups, in the order they are written (leg B behind leg A).
pub const BODIES: [&str; 5] = ["hip", "thigh-b", "shank-b", "thigh-a", "shank-a"];

/// Frames at most `fps` per second (heel strikes, the first and the last always kept),
/// none closer than 2 µs of key time (`key_scale`: walk time → key time) to the next.
pub fn svg_frames(anim: &Animation, fps: f64, key_scale: f64) -> Vec<Frame> {
    let strikes: Vec<f64> = anim.steps.iter().map(|s| s.t).collect();
    let n = anim.frames.len();
    let is_event = |i: usize| i == 0 || i + 1 == n || strikes.contains(&anim.frames[i].t);
    let min_gap = 1.0 / fps;
    let mut out: Vec<Frame> = Vec::with_capacity(n);
    for (i, f) in anim.frames.iter().enumerate() {
        let keep = is_event(i) || {
            let last = out.last().map_or(f64::NEG_INFINITY, |p| p.t);
            let next_event = (i + 1..n)
                .find(|&j| is_event(j))
                .map_or(f64::INFINITY, |j| anim.frames[j].t);
            // Leave room before the next event so no two frames crowd together.
            f.t - last >= min_gap * 0.999 && next_event - f.t >= 0.5 * min_gap
        };
        if keep {
            out.push(*f);
        }
    }
    // Key times must increase strictly after rounding to 6 decimals: of two frames
    // closer than that, keep the later (the last frame is the end posture).
    let mut kept: Vec<Frame> = Vec::with_capacity(out.len());
    for f in out {
        if let Some(p) = kept.last()
            && (f.t - p.t) * key_scale < 2e-6
        {
            if kept.len() == 1 {
                continue;
            }
            kept.pop();
        }
        kept.push(f);
    }
    kept
}

/// The camera's x \[m\] at each frame: the hip's x averaged over ±[`CAMERA_WINDOW`].
fn camera(frames: &[Frame]) -> Vec<f64> {
    let (mut lo, mut hi, mut sum) = (0usize, 0usize, 0.0);
    frames
        .iter()
        .map(|f| {
            while hi < frames.len() && frames[hi].t <= f.t + CAMERA_WINDOW {
                sum += frames[hi].hip[0];
                hi += 1;
            }
            while frames[lo].t < f.t - CAMERA_WINDOW {
                sum -= frames[lo].hip[0];
                lo += 1;
            }
            sum / (hi - lo) as f64
        })
        .collect()
}

/// Timing shared by every animation of the file.
struct Clock {
    /// Playback duration of the whole loop \[s\].
    dur: f64,
    /// Walk time → key time in [0, 1].
    scale: f64,
    /// The key-time list (frames, then 1 for the held final posture if `hold` > 0).
    key_times: String,
    /// Whether the final frame's values are repeated at key time 1.
    held: bool,
}

impl Clock {
    fn scale(end_time: f64, options: &RenderOptions) -> (f64, f64) {
        let dur = (end_time / options.speed + options.hold).max(1e-3);
        (dur, 1.0 / (options.speed * dur))
    }

    fn new(frames: &[Frame], end_time: f64, options: &RenderOptions) -> Self {
        let (dur, scale) = Self::scale(end_time, options);
        // A single frame still needs two keys (0 and 1).
        let held = options.hold > 0.0 || frames.len() == 1;
        let mut keys: Vec<String> = frames.iter().map(|f| num(f.t * scale, 6)).collect();
        if held {
            keys.push("1".into());
        } else if let Some(k) = keys.last_mut() {
            *k = "1".into();
        }
        Clock {
            dur,
            scale,
            key_times: keys.join(";"),
            held,
        }
    }

    /// A looping animation of `attr`'s values on every frame.
    fn animate(&self, kind: &str, values: Vec<String>) -> String {
        let mut values = values;
        if self.held
            && let Some(last) = values.last().cloned()
        {
            values.push(last);
        }
        format!(
            "<animateTransform attributeName=\"transform\" type=\"{kind}\" dur=\"{}s\" \
             repeatCount=\"indefinite\" calcMode=\"linear\" keyTimes=\"{}\" values=\"{}\"/>",
            num(self.dur, 4),
            self.key_times,
            values.join(";")
        )
    }

    /// Opacity switching at walk times `switches` (0 at first, 1 after the first
    /// switch, 0 after the second, ...); the final value is held.
    fn blink(&self, switches: &[f64]) -> String {
        let mut keys = vec!["0".to_string()];
        let mut vals = vec!["0".to_string()];
        for (i, &t) in switches.iter().enumerate() {
            keys.push(num((t * self.scale).clamp(0.0, 1.0), 6));
            vals.push(if i % 2 == 0 { "1" } else { "0" }.into());
        }
        format!(
            "<animate attributeName=\"opacity\" dur=\"{}s\" repeatCount=\"indefinite\" \
             calcMode=\"discrete\" keyTimes=\"{}\" values=\"{}\"/>",
            num(self.dur, 4),
            keys.join(";"),
            vals.join(";")
        )
    }
}

fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// The shank and round foot of leg `leg`, in the shank's body frame (knee at the origin,
/// the shank along −y), nested in its thigh.
fn shank_group(anim: &Animation, frames: &[Frame], clock: &Clock, leg: usize) -> String {
    let g = &anim.geometry;
    let (ls, r) = (g.shank * MM, g.radius * MM);
    let colour = LEG_COLOURS[leg];
    let rel: Vec<String> = frames
        .iter()
        .map(|f| num(deg(f.shank[leg] - f.thigh[leg]), 5))
        .collect();
    // The sole: an arc of radius R about the centre R above the ankle, ±0.9 rad.
    let (c, a) = (-(ls - r), 0.9f64);
    let (x0, y0) = (r * a.sin(), c - r * a.cos());
    let id = if leg == 0 { "shank-a" } else { "shank-b" };
    format!(
        "<g transform=\"translate(0 {})\"><g id=\"{id}\" class=\"body\">{}\
         <line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"{}\" stroke=\"{colour}\" stroke-width=\"16\" \
         stroke-linecap=\"round\"/>\
         <path d=\"M{} {} A{} {} 0 0 1 {} {}\" fill=\"none\" stroke=\"{colour}\" \
         stroke-width=\"10\" stroke-linecap=\"round\"/>\
         <circle r=\"11\" fill=\"#fff\" stroke=\"{colour}\" stroke-width=\"5\"/></g></g>",
        num(-g.thigh * MM, 3),
        clock.animate("rotate", rel),
        num(-ls, 3),
        num(-x0, 3),
        num(y0, 3),
        num(r, 3),
        num(r, 3),
        num(x0, 3),
        num(y0, 3),
    )
}

fn thigh_group(anim: &Animation, frames: &[Frame], clock: &Clock, leg: usize) -> String {
    let lt = anim.geometry.thigh * MM;
    let colour = LEG_COLOURS[leg];
    let angles: Vec<String> = frames.iter().map(|f| num(deg(f.thigh[leg]), 5)).collect();
    let id = if leg == 0 { "thigh-a" } else { "thigh-b" };
    format!(
        "<g id=\"{id}\" class=\"body\">{}<line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"{}\" \
         stroke=\"{colour}\" stroke-width=\"20\" stroke-linecap=\"round\"/>{}</g>",
        clock.animate("rotate", angles),
        num(-lt, 3),
        shank_group(anim, frames, clock, leg)
    )
}

fn walker(anim: &Animation, frames: &[Frame], clock: &Clock) -> String {
    let hip: Vec<String> = frames
        .iter()
        .map(|f| format!("{} {}", num(f.hip[0] * MM, 3), num(f.hip[1] * MM, 3)))
        .collect();
    let push_times: Vec<f64> = anim.pushes.iter().flat_map(|p| [p.start, p.end]).collect();
    let push = if push_times.is_empty() {
        String::new()
    } else {
        // A curved arrow about the hip: the push is a hip torque pulling the swing leg back.
        format!(
            "<g opacity=\"0\">{}<path d=\"M-60 40 A72 72 0 0 0 60 40\" fill=\"none\" \
             stroke=\"{PUSH_COLOUR}\" stroke-width=\"12\"/>\
             <path d=\"M60 40 l-34 -4 l22 -26 z\" fill=\"{PUSH_COLOUR}\"/></g>",
            clock.blink(&push_times)
        )
    };
    format!(
        "<g id=\"walker\"><g id=\"hip\" class=\"body\">{}{}{}\
         <circle r=\"34\" fill=\"#333\"/>{push}</g></g>",
        clock.animate("translate", hip),
        thigh_group(anim, frames, clock, 1),
        thigh_group(anim, frames, clock, 0),
    )
}

fn ground_and_footprints(anim: &Animation, clock: &Clock, x0: f64, x1: f64) -> String {
    let mut s = format!(
        "<path d=\"M{a} 0 L{b} 0 L{b} -400 L{a} -400 Z\" fill=\"#e6e1d3\"/>\
         <line x1=\"{a}\" y1=\"0\" x2=\"{b}\" y2=\"0\" stroke=\"#555\" stroke-width=\"8\"/>\
         <line x1=\"{a}\" y1=\"-40\" x2=\"{b}\" y2=\"-40\" stroke=\"#b9b09a\" \
         stroke-width=\"30\" stroke-dasharray=\"20 80\"/>",
        a = num(x0 * MM, 1),
        b = num(x1 * MM, 1),
    );
    s.push_str("<g id=\"footprints\">");
    for m in &anim.steps {
        let colour = if m.stumble { PUSH_COLOUR } else { "#7a6f55" };
        let mark = format!(
            "<path d=\"M{} 0 l-30 -22 l60 0 z\" fill=\"{colour}\"/>",
            num(m.contact_x * MM, 3)
        );
        if m.n == 0 {
            s.push_str(&mark);
        } else {
            let _ = write!(s, "<g opacity=\"0\">{}{mark}</g>", clock.blink(&[m.t]));
        }
    }
    s.push_str("</g>");
    s
}

fn caption(anim: &Animation) -> String {
    let t = &anim.tau;
    format!(
        "{} steps, {}, {:.2} m in {:.2} s · τ = ({:.2}, {:.3}, {:.2}, {:.2})",
        anim.steps_walked, anim.outcome, anim.distance, anim.end_time, t[0], t[1], t[2], t[3]
    )
}

/// XML-escapes text content and attribute values. Characters XML 1.0 cannot hold at
/// all (control characters other than tab, line feed and carriage return, even as
/// character references; U+FFFE, U+FFFF) become U+FFFD, so any caption gives a
/// well-formed document (the command line refuses them in `--title` first).
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if c < ' ' || c == '\u{fffe}' || c == '\u{ffff}' => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
}

/// The animation as one self-contained animated SVG document.
pub fn to_svg(anim: &Animation, options: &RenderOptions) -> Result<String, ExperimentError> {
    options.validate()?;
    if anim.frames.is_empty() {
        return Err(ExperimentError::Config {
            field: "frames",
            reason: "the animation has no frames".into(),
        });
    }
    let (_, key_scale) = Clock::scale(anim.end_time, options);
    let frames = svg_frames(anim, options.svg_fps, key_scale);
    let clock = Clock::new(&frames, anim.end_time, options);
    let cam = camera(&frames);
    let (w, h) = (f64::from(options.width), f64::from(options.height));
    // 1.9 leg lengths fill the height: px per mm.
    let k = h / (1.9 * (anim.geometry.thigh + anim.geometry.shank) * MM);
    let xs = frames.iter().map(|f| f.hip[0]);
    let lo = xs.clone().fold(f64::INFINITY, f64::min) - w / (k * MM);
    let hi = xs.fold(f64::NEG_INFINITY, f64::max) + w / (k * MM);
    let cam_values: Vec<String> = cam.iter().map(|x| num(-x * MM, 2)).collect();
    let title = escape(&anim.title);
    let mut s = String::with_capacity(64 * 1024);
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" \
         height=\"{h}\" font-family=\"sans-serif\">\
         <title>{title}</title><desc>Animated walk ({}); generated by qpdw. Playback speed \
         {}x, looping.</desc><rect width=\"{w}\" height=\"{h}\" fill=\"#fbfaf6\"/>\
         <g transform=\"translate({} {}) scale({} {}) rotate({})\"><g id=\"camera\">{}",
        escape(&anim.outcome),
        num(options.speed, 3),
        num(0.5 * w, 1),
        num(0.78 * h, 1),
        num(k, 6),
        num(-k, 6),
        num(-deg(anim.geometry.slope), 5),
        clock.animate("translate", cam_values),
    );
    s.push_str(&ground_and_footprints(anim, &clock, lo, hi));
    s.push_str(&walker(anim, &frames, &clock));
    s.push_str("</g></g>");
    let _ = write!(
        s,
        "<text x=\"12\" y=\"24\" font-size=\"16\" fill=\"#222\">{title}</text>\
         <text x=\"12\" y=\"44\" font-size=\"13\" fill=\"#555\">{}</text>",
        escape(&caption(anim))
    );
    if anim.outcome != "max_steps" {
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"34\" font-size=\"26\" font-weight=\"bold\" \
             text-anchor=\"end\" fill=\"{PUSH_COLOUR}\" opacity=\"0\">{}{}</text>",
            num(w - 14.0, 1),
            clock.blink(&[anim.end_time]),
            escape(&anim.outcome.replace('_', " "))
        );
    }
    s.push_str("</svg>\n");
    Ok(s)
}

/// `x` with at most `decimals` decimals, without trailing zeros (`-0` written `0`).
fn num(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_rounded() {
        assert_eq!(num(1.2300, 4), "1.23");
        assert_eq!(num(-0.00001, 3), "0");
        assert_eq!(num(12.0, 3), "12");
        assert_eq!(num(-1.23456789, 5), "-1.23457");
    }

    #[test]
    fn captions_cannot_break_the_xml() {
        let e = escape("a<b>&\"c\u{1b}[31m\u{0}\u{7f}\u{fffe}\td");
        assert_eq!(
            e,
            "a&lt;b&gt;&amp;&quot;c\u{fffd}[31m\u{fffd}\u{7f}\u{fffd}\td"
        );
        // XML 1.0 Char: #x9 | #xA | #xD | [#x20-#xD7FF] | [#xE000-#xFFFD] | ...
        let allowed = |c: char| {
            matches!(c, '\t' | '\n' | '\r') || (' '..='\u{fffd}').contains(&c) || c > '\u{ffff}'
        };
        let all: String = (0u32..0x11_0000).filter_map(char::from_u32).collect();
        assert!(escape(&all).chars().all(allowed));
    }
}
