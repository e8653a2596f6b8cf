//! [`StickDiagram`]: a planar walker drawn frame after frame, as in the paper's Figs. 6 and 10.

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::xy::Chart;
use super::{
    Area, DEFAULT_SIZE, DESC_PT, FONT, LEGEND_PT, MARGIN, PlotError, Rgb, TICK_PT, X_LABEL_AREA,
    Y_LABEL_AREA, palette, render_svg, tick_formatter, titled,
};

/// One instant of the walker in **slope coordinates** (x along the slope, downhill positive;
/// y normal to it, up positive; metres).
///
/// `segments` are polylines, e.g. stance leg `[H, K, A]` and swing leg `[H, K, A]`, or a
/// foot's sole as [`arc_points`]; `circles` are full circles `(centre, radius)`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StickFrame {
    /// Polylines, each a list of points `[x, y]`.
    pub segments: Vec<Vec<[f64; 2]>>,
    /// Circles as `(centre [x, y], radius)`.
    pub circles: Vec<([f64; 2], f64)>,
}

/// `n` points (at least 2) on the circular arc of `radius` around `centre` from angle
/// `start` to `end` (radians, counter-clockwise from +x), e.g. the sole of a round foot:
/// centre C, from the shank direction −π/2 ± half the sole's opening angle.
pub fn arc_points(centre: [f64; 2], radius: f64, start: f64, end: f64, n: usize) -> Vec<[f64; 2]> {
    let n = n.max(2);
    (0..n)
        .map(|k| {
            let a = start + (end - start) * k as f64 / (n - 1) as f64;
            [centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]
        })
        .collect()
}

/// How the segments of successive frames are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StickColoring {
    /// Segment `i` (and circle `i`) of every frame in `palette(i)`: e.g. stance leg blue,
    /// swing leg orange (the default).
    #[default]
    BySegment,
    /// Every frame in one grey shade, from light (first frame) to black (last), so the
    /// direction of time is visible.
    ByTime,
    /// Everything in one colour, like the paper's figures.
    Mono(Rgb),
}

/// A stick diagram of a walker: every [`StickFrame`] drawn in place, so frames sampled
/// every 50 ms spread along x as the walker advances, with the ground line y = 0.
///
/// The drawing has an **equal aspect ratio** (1 m in x is as long on screen as 1 m in y):
/// the view range is widened along one axis to match the plotting area. With
/// [`StickDiagram::inclined`] the slope-coordinate drawing is rotated by the slope angle ε,
/// so the ground descends to the right as in the paper:
/// X = x·cos ε + y·sin ε, Y = −x·sin ε + y·cos ε.
///
/// ```
/// # use qpdw_plot::{StickDiagram, StickFrame};
/// let frames: Vec<StickFrame> = (0..10)
///     .map(|k| {
///         let x = 0.03 * k as f64;
///         StickFrame {
///             segments: vec![vec![[x, 0.8], [x + 0.05, 0.4], [x + 0.02, 0.0]]],
///             circles: vec![([x + 0.02, 0.13], 0.13)],
///         }
///     })
///     .collect();
/// let svg = StickDiagram::new("Passive walker, every 50 ms")
///     .frames(frames)
///     .inclined(0.03)
///     .segment_names(["stance leg"])
///     .to_svg()
///     .unwrap();
/// assert!(svg.contains("stance leg"));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct StickDiagram {
    title: String,
    x_label: Option<String>,
    y_label: Option<String>,
    frames: Vec<StickFrame>,
    incline: Option<f64>,
    ground: bool,
    frame_offset: f64,
    coloring: StickColoring,
    segment_names: Vec<String>,
    line_width: u32,
    size: (u32, u32),
    fit_height: Option<(u32, u32)>,
}

impl StickDiagram {
    /// An empty diagram with a title.
    pub fn new(title: impl Into<String>) -> Self {
        StickDiagram {
            title: title.into(),
            x_label: None,
            y_label: None,
            frames: Vec::new(),
            incline: None,
            ground: true,
            frame_offset: 0.0,
            coloring: StickColoring::default(),
            segment_names: Vec::new(),
            line_width: 1,
            size: DEFAULT_SIZE,
            fit_height: None,
        }
    }

    /// Appends frames (in time order).
    pub fn frames(mut self, frames: impl IntoIterator<Item = StickFrame>) -> Self {
        self.frames.extend(frames);
        self
    }

    /// Appends one frame.
    pub fn frame(mut self, frame: StickFrame) -> Self {
        self.frames.push(frame);
        self
    }

    /// Rotates the drawing by the slope angle `slope` (rad), so the ground appears inclined
    /// (descending to the right for `slope > 0`).
    pub fn inclined(mut self, slope: f64) -> Self {
        self.incline = slope.is_finite().then_some(slope);
        self
    }

    /// Whether to draw the ground line (default true).
    pub fn ground(mut self, ground: bool) -> Self {
        self.ground = ground;
        self
    }

    /// Shifts frame `k` by `k · dx` metres along the slope, to pull apart frames of a walker
    /// that barely advances (default 0: frames drawn where they are).
    pub fn frame_offset(mut self, dx: f64) -> Self {
        self.frame_offset = if dx.is_finite() { dx } else { 0.0 };
        self
    }

    /// Sets the colouring (default [`StickColoring::BySegment`]).
    pub fn coloring(mut self, coloring: StickColoring) -> Self {
        self.coloring = coloring;
        self
    }

    /// Legend names of segments 0, 1, … (shown with [`StickColoring::BySegment`] only).
    pub fn segment_names<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> Self {
        self.segment_names = names.into_iter().map(Into::into).collect();
        self
    }

    /// Line width in pixels (default 1).
    pub fn line_width(mut self, px: u32) -> Self {
        self.line_width = px.max(1);
        self
    }

    /// Sets the x-axis label (default depends on [`StickDiagram::inclined`]).
    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x_label = Some(label.into());
        self
    }

    /// Sets the y-axis label.
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y_label = Some(label.into());
        self
    }

    /// Fixed figure size in pixels (default 800×500); the view is padded to keep the aspect.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self.fit_height = None;
        self
    }

    /// Figure `height` pixels high and as wide as the walk needs at equal aspect, but at
    /// most `max_width` (and at least 320) pixels: useful for long walks.
    pub fn fit_height(mut self, height: u32, max_width: u32) -> Self {
        self.fit_height = Some((height, max_width));
        self
    }

    fn transform(&self, [x, y]: [f64; 2]) -> (f64, f64) {
        match self.incline {
            Some(e) => {
                let (s, c) = e.sin_cos();
                (x * c + y * s, -x * s + y * c)
            }
            None => (x, y),
        }
    }

    /// Frames shifted by their offset, still in slope coordinates.
    fn shifted(&self) -> Vec<StickFrame> {
        self.frames
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let dx = self.frame_offset * k as f64;
                StickFrame {
                    segments: f
                        .segments
                        .iter()
                        .map(|s| s.iter().map(|&[x, y]| [x + dx, y]).collect())
                        .collect(),
                    circles: f
                        .circles
                        .iter()
                        .map(|&([x, y], r)| ([x + dx, y], r))
                        .collect(),
                }
            })
            .collect()
    }

    /// Ground line endpoints in slope coordinates, a little beyond the walker.
    fn ground_ends(frames: &[StickFrame]) -> ([f64; 2], [f64; 2]) {
        let xs = frames.iter().flat_map(|f| {
            f.segments
                .iter()
                .flatten()
                .map(|p| p[0])
                .chain(f.circles.iter().flat_map(|&(c, r)| [c[0] - r, c[0] + r]))
        });
        let (lo, hi) = super::finite_extent(xs).unwrap_or((0.0, 1.0));
        let pad = 0.05 * (hi - lo) + 0.05;
        ([lo - pad, 0.0], [hi + pad, 0.0])
    }

    /// Bounding box (x0, x1, y0, y1) of everything drawn, in drawing coordinates.
    fn bbox(&self, frames: &[StickFrame]) -> (f64, f64, f64, f64) {
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for f in frames {
            for s in &f.segments {
                pts.extend(s.iter().map(|&p| self.transform(p)));
            }
            for &(c, r) in &f.circles {
                let (cx, cy) = self.transform(c);
                if r.is_finite() {
                    pts.push((cx - r, cy - r));
                    pts.push((cx + r, cy + r));
                }
            }
        }
        if self.ground || pts.is_empty() {
            let (a, b) = Self::ground_ends(frames);
            pts.push(self.transform(a));
            pts.push(self.transform(b));
        }
        let (x0, x1) = super::finite_extent(pts.iter().map(|p| p.0)).unwrap_or((0.0, 1.0));
        let (y0, y1) = super::finite_extent(pts.iter().map(|p| p.1)).unwrap_or((0.0, 1.0));
        let pad = 0.04 * (x1 - x0).max(y1 - y0) + 0.02;
        (x0 - pad, x1 + pad, y0 - pad, y1 + pad)
    }

    /// Pixel size of the plotting area that a chart on `area` would get.
    fn plot_pixels(area: &Area<'_>) -> Result<(u32, u32), PlotError> {
        let chart = Self::builder(area).build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
        Ok(chart.plotting_area().dim_in_pixel())
    }

    fn builder<'a, 'b>(area: &'a Area<'b>) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
        let mut b = ChartBuilder::on(area);
        b.margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA);
        b
    }

    fn figure_size(&self, frames: &[StickFrame]) -> Result<(u32, u32), PlotError> {
        let Some((height, max_width)) = self.fit_height else {
            return Ok(self.size);
        };
        const PROBE_W: u32 = 1000;
        let mut scratch = String::new();
        let (pw, ph) = {
            let root = SVGBackend::with_string(&mut scratch, (PROBE_W, height.max(16)))
                .into_drawing_area();
            let area = titled(&root, &self.title)?;
            Self::plot_pixels(&area)?
        };
        let (x0, x1, y0, y1) = self.bbox(frames);
        let want = f64::from(ph) * (x1 - x0) / (y1 - y0);
        let width = f64::from(PROBE_W - pw) + want;
        let width = width.clamp(320.0, f64::from(max_width.max(320))).round() as u32;
        Ok((width, height))
    }

    /// Renders the diagram to an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let frames = self.shifted();
        let size = self.figure_size(&frames)?;
        render_svg(size, |root| self.draw(root, &frames))
    }

    fn draw(&self, root: &Area<'_>, frames: &[StickFrame]) -> Result<(), PlotError> {
        let area = titled(root, &self.title)?;
        let (pw, ph) = Self::plot_pixels(&area)?;
        let ((x0, x1), (y0, y1)) = equal_aspect_view(self.bbox(frames), (pw, ph));
        let mut chart = Self::builder(&area).build_cartesian_2d(x0..x1, y0..y1)?;
        let (xl, yl) = match self.incline {
            Some(_) => ("horizontal position [m]", "vertical position [m]"),
            None => ("x along the slope [m]", "y normal to the slope [m]"),
        };
        let (fx, fy) = (tick_formatter(x1 - x0), tick_formatter(y1 - y0));
        chart
            .configure_mesh()
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc(self.x_label.as_deref().unwrap_or(xl))
            .y_desc(self.y_label.as_deref().unwrap_or(yl))
            .axis_desc_style((FONT, DESC_PT))
            .label_style((FONT, TICK_PT))
            .bold_line_style(RGBColor(235, 235, 235))
            .light_line_style(TRANSPARENT)
            .draw()?;

        if self.ground {
            let (a, b) = Self::ground_ends(frames);
            chart.draw_series(LineSeries::new(
                vec![self.transform(a), self.transform(b)],
                RGBColor(80, 80, 80).stroke_width(3),
            ))?;
        }

        let n = frames.len();
        for (k, f) in frames.iter().enumerate() {
            self.draw_frame(&mut chart, f, k, n)?;
        }
        if self.coloring == StickColoring::BySegment && !self.segment_names.is_empty() {
            self.draw_segment_legend(&mut chart)?;
        }
        Ok(())
    }

    /// Frame `k` of `n`: its segments (broken where a point is not finite) and circles,
    /// coloured by segment, by time or in one colour.
    fn draw_frame(
        &self,
        chart: &mut Chart<'_, '_>,
        f: &StickFrame,
        k: usize,
        n: usize,
    ) -> Result<(), PlotError> {
        let color_of = |i: usize| -> RGBColor {
            match self.coloring {
                StickColoring::BySegment => palette(i).rgb(),
                StickColoring::ByTime => {
                    let t = if n > 1 {
                        k as f64 / (n - 1) as f64
                    } else {
                        1.0
                    };
                    Rgb(190, 190, 190).lerp(Rgb::BLACK, t).rgb()
                }
                StickColoring::Mono(c) => c.rgb(),
            }
        };
        for (i, s) in f.segments.iter().enumerate() {
            let style = color_of(i).stroke_width(self.line_width);
            let pts: Vec<(f64, f64)> = s.iter().map(|&p| self.transform(p)).collect();
            for r in super::finite_runs(pts.len(), |j| pts[j].0.is_finite() && pts[j].1.is_finite())
            {
                chart.draw_series(LineSeries::new(pts[r].to_vec(), style))?;
            }
        }
        for (i, &(c, r)) in f.circles.iter().enumerate() {
            if !(r.is_finite() && r > 0.0 && c[0].is_finite() && c[1].is_finite()) {
                continue;
            }
            let style = color_of(i).stroke_width(self.line_width);
            let pts: Vec<(f64, f64)> = arc_points(c, r, 0.0, std::f64::consts::TAU, 49)
                .into_iter()
                .map(|p| self.transform(p))
                .collect();
            chart.draw_series(LineSeries::new(pts, style))?;
        }
        Ok(())
    }

    /// One legend entry per named segment (segment colouring only).
    fn draw_segment_legend<'a, 'b: 'a>(&self, chart: &mut Chart<'a, 'b>) -> Result<(), PlotError> {
        for (i, name) in self.segment_names.iter().enumerate() {
            let style = palette(i).rgb().stroke_width(2);
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .margin(10)
            .legend_area_size(28)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(170, 170, 170))
            .label_font((FONT, LEGEND_PT))
            .draw()?;
        Ok(())
    }
}

/// Widens the bounding box `(x0, x1, y0, y1)` along one axis, about its centre, so that one
/// data unit spans the same number of pixels in x and y on a `(pw, ph)` plotting area.
fn equal_aspect_view(
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    (pw, ph): (u32, u32),
) -> ((f64, f64), (f64, f64)) {
    let (pw, ph) = (f64::from(pw.max(1)), f64::from(ph.max(1)));
    let dx = (x1 - x0).max(1e-9);
    let dy = (y1 - y0).max(1e-9);
    // Pixels per metre: the tighter of the two axes.
    let s = (pw / dx).min(ph / dy);
    let (hx, hy) = (0.5 * pw / s, 0.5 * ph / s);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    ((cx - hx, cx + hx), (cy - hy, cy + hy))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walker(k: usize) -> StickFrame {
        let x = 0.04 * k as f64;
        StickFrame {
            segments: vec![
                vec![[x, 0.8], [x + 0.05, 0.4], [x, 0.0]],
                vec![[x, 0.8], [x - 0.1, 0.4], [x - 0.2, 0.05]],
            ],
            circles: vec![([x, 0.13], 0.13)],
        }
    }

    #[test]
    fn equal_aspect_widens_the_short_side() {
        let ((x0, x1), (y0, y1)) = equal_aspect_view((0.0, 2.0, 0.0, 1.0), (600, 600));
        // Metres per pixel equal on both axes.
        assert!(((x1 - x0) / 600.0 - (y1 - y0) / 600.0).abs() < 1e-12);
        assert!((x1 - x0 - 2.0).abs() < 1e-12 && (y0 + 0.5).abs() < 1e-12);
        let ((x0, x1), (y0, y1)) = equal_aspect_view((0.0, 1.0, 0.0, 1.0), (800, 400));
        assert!(((x1 - x0) / 800.0 - (y1 - y0) / 400.0).abs() < 1e-12);
    }

    #[test]
    fn incline_rotates_downhill() {
        let d = StickDiagram::new("").inclined(0.1);
        let (x, y) = d.transform([1.0, 0.0]);
        assert!(x > 0.0 && y < 0.0 && (y + 0.1f64.sin()).abs() < 1e-15);
        let (x, y) = StickDiagram::new("").transform([1.0, 2.0]);
        assert_eq!((x, y), (1.0, 2.0));
    }

    #[test]
    fn stick_diagram_renders_with_labels() {
        let svg = StickDiagram::new("Stick diagram test")
            .frames((0..12).map(walker))
            .inclined(0.03)
            .segment_names(["stance leg", "swing leg"])
            .to_svg()
            .unwrap();
        for t in [
            "Stick diagram test",
            "stance leg",
            "swing leg",
            "horizontal position [m]",
        ] {
            assert!(svg.contains(t), "missing {t}");
        }
        assert!(svg.matches("<polyline").count() >= 12 * 3);
    }

    #[test]
    fn stick_variants_and_empty() {
        let svg = StickDiagram::new("empty walker").to_svg().unwrap();
        assert!(svg.contains("empty walker") && svg.contains("x along the slope [m]"));
        let svg = StickDiagram::new("fit")
            .frames((0..40).map(walker))
            .frame_offset(0.05)
            .coloring(StickColoring::ByTime)
            .fit_height(300, 2000)
            .to_svg()
            .unwrap();
        assert!(svg.contains("height=\"300\""));
        let w: u32 = svg
            .split("width=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .and_then(|s| s.parse().ok())
            .unwrap();
        assert!(w > 800 && w <= 2000, "width {w}");
        let mut f = walker(0);
        f.segments
            .push(vec![[f64::NAN, 0.0], [0.1, 0.1], [0.2, 0.2]]);
        f.circles.push(([0.0, 0.0], f64::NAN));
        let svg = StickDiagram::new("nan")
            .frame(f)
            .coloring(StickColoring::Mono(Rgb::BLACK))
            .to_svg();
        assert!(svg.is_ok());
        let arc = arc_points([0.0, 0.0], 1.0, 0.0, std::f64::consts::FRAC_PI_2, 3);
        assert!((arc[2][0]).abs() < 1e-15 && (arc[2][1] - 1.0).abs() < 1e-15);
    }
}
