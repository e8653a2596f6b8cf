//! Researcher-quality SVG figures for the experiments (plotters' SVG backend).
//!
//! Five figure types, each a small builder that renders to an SVG string
//! ([`LinePlot::to_svg`] etc.; every type is a [`Figure`]). The crate draws and never
//! writes a file or runs an experiment: the experiments crate saves the SVG text
//! (atomically, through its `io` module).
//!
//! - [`LinePlot`]: named [`Series`] with optional shaded bands (mean ± spread, several per
//!   series allowed, e.g. min–max under the 25th–75th percentile band), markers, dashed
//!   lines, and labelled reference lines such as "paper: 0.60".
//! - [`ScatterPlot`]: point series with distinct [`Marker`] shapes and the identity line
//!   y = x, for return maps θ_n → θ_{n+1}.
//! - [`Heatmap`]: a value on a 2-D grid, with a continuous viridis-like colour map and a
//!   colour bar, or categorical values (walking / fell / …) with a legend.
//! - [`StickDiagram`]: a planar walker drawn frame after frame along the slope, with equal
//!   aspect ratio, optionally rotated so that the ground appears inclined.
//! - [`Panels`]: 2–3 line plots stacked vertically in one SVG (the paper's Figs. 8, 9, 11).
//!
//! **Robust to bad data.** Non-finite points are skipped (a line is broken at a NaN, a band
//! is split), an empty series draws nothing but keeps its legend entry, and a figure without
//! any data still renders its axes (on the range \[0, 1\] unless one is set). Only
//! structurally inconsistent input (an x vector longer than its y vector, a grid whose size
//! does not match its values) is an error, [`PlotError::InvalidData`].
//!
//! **Look.** ~800×500 px per panel ([`DEFAULT_SIZE`]), sans-serif text (SVG `<text>`, no
//! font files needed), title 22 px, axis labels 18 px, tick labels 14.5 px; colours from the
//! fixed, colour-blind-aware [`PALETTE`] (matplotlib's "tab10") in series order unless a
//! series sets its own. Axis labels should carry units, e.g. `"θ_n [rad]"`.
//!
//! ```
//! # use qpdw_plot::{LinePlot, Series};
//! let episodes: Vec<f64> = (0..100).map(f64::from).collect();
//! let mean: Vec<f64> = episodes.iter().map(|e| 20.0 * (1.0 - (-e / 30.0).exp())).collect();
//! let lo: Vec<f64> = mean.iter().map(|m| m - 2.0).collect();
//! let hi: Vec<f64> = mean.iter().map(|m| m + 2.0).collect();
//! let svg = LinePlot::new("Steps per episode")
//!     .x_label("episode")
//!     .y_label("steps")
//!     .series(Series::new("mean of 16 seeds", episodes, mean).band(lo, hi))
//!     .hline(20.0, "paper: 20 steps")
//!     .to_svg()
//!     .unwrap();
//! assert!(svg.contains("mean of 16 seeds"));
//! ```

use plotters::coord::Shift;
use plotters::prelude::*;

mod heatmap;
mod stick;
mod xy;

pub use heatmap::Heatmap;
pub use stick::{StickColoring, StickDiagram, StickFrame, arc_points};
pub use xy::{LegendPosition, LinePlot, Panels, RefLine, ScatterPlot, Series};

/// Default figure (or per-panel) size in pixels: width × height.
pub const DEFAULT_SIZE: (u32, u32) = (800, 500);

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Black.
    pub const BLACK: Rgb = Rgb(0, 0, 0);
    /// White.
    pub const WHITE: Rgb = Rgb(255, 255, 255);
    /// The mid grey used for reference lines.
    pub const GREY: Rgb = Rgb(90, 90, 90);

    fn rgb(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }

    /// Linear interpolation between two colours, `t` ∈ \[0, 1\] (clamped).
    pub fn lerp(self, other: Rgb, t: f64) -> Rgb {
        let t = if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
        Rgb(
            mix(self.0, other.0),
            mix(self.1, other.1),
            mix(self.2, other.2),
        )
    }
}

/// The fixed series palette (matplotlib "tab10"); series `i` gets `PALETTE[i % 10]`.
pub const PALETTE: [Rgb; 10] = [
    Rgb(0x1f, 0x77, 0xb4), // blue
    Rgb(0xff, 0x7f, 0x0e), // orange
    Rgb(0x2c, 0xa0, 0x2c), // green
    Rgb(0xd6, 0x27, 0x28), // red
    Rgb(0x94, 0x67, 0xbd), // purple
    Rgb(0x8c, 0x56, 0x4b), // brown
    Rgb(0xe3, 0x77, 0xc2), // pink
    Rgb(0x7f, 0x7f, 0x7f), // grey
    Rgb(0xbc, 0xbd, 0x22), // olive
    Rgb(0x17, 0xbe, 0xcf), // cyan
];

/// The palette colour for series number `i` (wrapping around).
pub fn palette(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// Viridis anchors (matplotlib), evenly spaced on \[0, 1\].
const VIRIDIS: [Rgb; 9] = [
    Rgb(0x44, 0x01, 0x54),
    Rgb(0x47, 0x2d, 0x7b),
    Rgb(0x3b, 0x52, 0x8b),
    Rgb(0x2c, 0x72, 0x8e),
    Rgb(0x21, 0x91, 0x8c),
    Rgb(0x28, 0xae, 0x80),
    Rgb(0x5e, 0xc9, 0x62),
    Rgb(0xad, 0xdc, 0x30),
    Rgb(0xfd, 0xe7, 0x25),
];

/// A viridis-like colour for `t` ∈ \[0, 1\] (clamped; NaN maps to 0): dark purple at 0,
/// teal at 0.5, yellow at 1. Piecewise linear through nine of matplotlib's viridis colours,
/// perceptually ordered and readable in greyscale.
pub fn viridis(t: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    VIRIDIS[i].lerp(VIRIDIS[i + 1], s - i as f64)
}

/// Marker shapes for point series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Marker {
    /// Filled circle.
    Circle,
    /// Filled square.
    Square,
    /// Filled upward triangle.
    Triangle,
    /// Filled diamond.
    Diamond,
    /// Diagonal cross (stroked).
    Cross,
}

impl Marker {
    /// All shapes, in the order scatter plots assign them to successive series.
    pub const ALL: [Marker; 5] = [
        Marker::Circle,
        Marker::Triangle,
        Marker::Square,
        Marker::Diamond,
        Marker::Cross,
    ];

    /// The shape for series number `i` (wrapping around).
    pub fn nth(i: usize) -> Marker {
        Marker::ALL[i % Marker::ALL.len()]
    }
}

/// A figure: anything that renders to one SVG document.
pub trait Figure {
    /// Renders the figure to an SVG document.
    fn to_svg(&self) -> Result<String, PlotError>;
}

macro_rules! figure {
    ($($t:ty),*) => {
        $(impl Figure for $t {
            fn to_svg(&self) -> Result<String, PlotError> {
                <$t>::to_svg(self)
            }
        })*
    };
}

figure!(LinePlot, ScatterPlot, Heatmap, StickDiagram, Panels);

/// Errors of figure rendering.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The data is structurally inconsistent (mismatched lengths, bad grid).
    #[error("invalid plot data: {0}")]
    InvalidData(String),
    /// plotters failed while drawing.
    #[error("drawing failed: {0}")]
    Draw(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Draw(e.to_string())
    }
}

/// The drawing area every figure renders into.
type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

const FONT: &str = "sans-serif";
// plotters' SVG backend writes font-size = size / 1.24, so these give 22.6, 17.7, 14.5 px.
const TITLE_PT: u32 = 28;
const DESC_PT: u32 = 22;
const TICK_PT: u32 = 18;
const LEGEND_PT: u32 = 18;
const MARGIN: u32 = 14;
const X_LABEL_AREA: u32 = 56;
const Y_LABEL_AREA: u32 = 78;

/// Renders a figure of `size` pixels into an SVG string with `draw`.
fn render_svg<F>(size: (u32, u32), draw: F) -> Result<String, PlotError>
where
    F: FnOnce(&Area<'_>) -> Result<(), PlotError>,
{
    let size = (size.0.max(16), size.1.max(16));
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(buf)
}

/// Splits off a title line from `area` (no-op for an empty title).
fn titled<'a>(area: &Area<'a>, title: &str) -> Result<Area<'a>, PlotError> {
    if title.is_empty() {
        Ok(area.clone())
    } else {
        Ok(area.titled(title, (FONT, TITLE_PT).into_font())?)
    }
}

/// Finite (min, max) of an iterator of values, if any value is finite.
fn finite_extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Merges two optional extents.
fn union_extent(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some((a0, a1)), Some((b0, b1))) => Some((a0.min(b0), a1.max(b1))),
        (x, None) | (None, x) => x,
    }
}

/// A drawable axis range from a data extent: 5 % padding each side, a unit-ish window
/// around a single value, and \[0, 1\] when there is no data.
fn padded_range(extent: Option<(f64, f64)>) -> (f64, f64) {
    match extent {
        None => (0.0, 1.0),
        Some((lo, hi)) if hi > lo => {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
        Some((v, _)) => {
            let half = if v == 0.0 { 0.5 } else { 0.1 * v.abs() };
            (v - half, v + half)
        }
    }
}

/// A user-given range, repaired if it is reversed, empty or non-finite.
fn sane_range((lo, hi): (f64, f64)) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi > lo {
        (lo, hi)
    } else if lo > hi {
        (hi, lo)
    } else {
        padded_range(Some((lo, lo)))
    }
}

/// Tick-label formatter for an axis spanning `span`: enough decimals for the tick spacing
/// plotters picks on ~8 ticks, trailing zeros trimmed ("200", "0.25", "-0.5", never "-0").
fn tick_formatter(span: f64) -> impl Fn(&f64) -> String {
    let decimals = if span.is_finite() && span > 0.0 {
        (3.0 - span.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    };
    move |v: &f64| {
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" { "0".to_string() } else { s }
    }
}

/// Splits `0..n` into maximal runs of consecutive indices where `ok(i)` holds.
fn finite_runs(n: usize, ok: impl Fn(usize) -> bool) -> Vec<std::ops::Range<usize>> {
    let mut runs = Vec::new();
    let mut start = None;
    for i in 0..n {
        match (ok(i), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                runs.push(s..i);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        runs.push(s..n);
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_figure_type_renders_a_nonempty_svg_with_its_labels() {
        let x = vec![0.0, 1.0, 2.0];
        let y = vec![0.5, 0.6, 0.55];
        let frame = StickFrame {
            segments: vec![vec![[0.0, 0.8], [0.05, 0.4], [0.0, 0.0]]],
            circles: vec![([0.0, 0.13], 0.13)],
        };
        let line = LinePlot::new("").line("line label", x.clone(), y.clone());
        let figures: Vec<(&str, Box<dyn Figure>)> = vec![
            ("line label", Box::new(line.clone())),
            (
                "scatter label",
                Box::new(ScatterPlot::new("").points("scatter label", x.clone(), y.clone())),
            ),
            (
                "heat label",
                Box::new(Heatmap::new(x.clone(), vec![0.0], y.clone()).value_label("heat label")),
            ),
            (
                "stick label",
                Box::new(
                    StickDiagram::new("")
                        .frame(frame)
                        .segment_names(["stick label"]),
                ),
            ),
            (
                "panel label",
                Box::new(Panels::new("").push(line).push(LinePlot::new("").line(
                    "panel label",
                    x.clone(),
                    y.clone(),
                ))),
            ),
        ];
        for (label, figure) in figures {
            let svg = figure.to_svg().unwrap();
            assert!(
                svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
                "{label}"
            );
            assert!(svg.contains(label), "the figure lacks {label}");
        }
    }

    #[test]
    fn helpers() {
        assert_eq!(padded_range(None), (0.0, 1.0));
        assert_eq!(padded_range(Some((0.0, 0.0))), (-0.5, 0.5));
        let (lo, hi) = padded_range(Some((0.0, 10.0)));
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
        assert_eq!(sane_range((2.0, 1.0)), (1.0, 2.0));
        assert_eq!(sane_range((f64::NAN, 1.0)), (0.0, 1.0));
        assert_eq!(
            finite_extent([f64::NAN, 3.0, -1.0, f64::INFINITY]),
            Some((-1.0, 3.0))
        );
        assert_eq!(finite_extent([f64::NAN]), None);
        let v = [1.0, f64::NAN, 2.0, 3.0, f64::NAN];
        assert_eq!(finite_runs(v.len(), |i| v[i].is_finite()), vec![0..1, 2..4]);
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[8]);
        assert_eq!(viridis(f64::NAN), VIRIDIS[0]);
        assert_eq!(Rgb::BLACK.lerp(Rgb::WHITE, 0.5), Rgb(128, 128, 128));
        assert_eq!(Marker::nth(5), Marker::Circle);
        assert_eq!(palette(10), PALETTE[0]);
        let f = tick_formatter(1000.0);
        assert_eq!(
            (f(&200.0), f(&-0.0), f(&1e-17)),
            ("200".into(), "0".into(), "0".into())
        );
        let f = tick_formatter(1.7);
        assert_eq!(
            (f(&-0.6), f(&0.25), f(&(0.1 + 0.2))),
            ("-0.6".into(), "0.25".into(), "0.3".into())
        );
        assert_eq!(tick_formatter(2e-6)(&1.5e-6), "0.0000015");
    }
}
