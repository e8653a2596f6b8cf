//! How an animation is played and drawn: the [`RenderOptions`] every format reads.

use serde::{Deserialize, Serialize};

use crate::ExperimentError;

/// How an animation is played and drawn.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenderOptions {
    /// Playback speed (1 = real time), 0.1 to 2.
    pub speed: f64,
    /// Frame rate of the SVG (at most the recorded one; heel strikes are always kept).
    pub svg_fps: f64,
    /// Seconds the final posture is held before the SVG loops.
    pub hold: f64,
    /// Drawing width \[px\].
    pub width: u32,
    /// Drawing height \[px\].
    pub height: u32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            speed: 1.0,
            svg_fps: 30.0,
            hold: 1.0,
            width: 800,
            height: 360,
        }
    }
}

impl RenderOptions {
    /// Checks every field, naming a bad one.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        let bad = |field: &'static str, v: f64, range: &str| ExperimentError::Config {
            field,
            reason: format!("{v} is not in {range}"),
        };
        if !(self.speed.is_finite() && (0.1..=2.0).contains(&self.speed)) {
            return Err(bad("speed", self.speed, "[0.1, 2]"));
        }
        if !(self.svg_fps.is_finite() && (1.0..=240.0).contains(&self.svg_fps)) {
            return Err(bad("svg_fps", self.svg_fps, "[1, 240]"));
        }
        if !(self.hold.is_finite() && (0.0..=60.0).contains(&self.hold)) {
            return Err(bad("hold", self.hold, "[0, 60]"));
        }
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if !(100..=10_000).contains(&v) {
                return Err(bad(field, f64::from(v), "[100, 10000]"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_name_the_bad_field() {
        let o = RenderOptions {
            speed: 3.0,
            ..RenderOptions::default()
        };
        let e = o.validate().unwrap_err().to_string();
        assert!(e.contains("speed") && e.contains('3'), "{e}");
        assert!(RenderOptions::default().validate().is_ok());
    }
}
