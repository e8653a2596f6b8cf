//! x–y charts: [`LinePlot`], [`ScatterPlot`] and vertically stacked [`Panels`].

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    Area, DEFAULT_SIZE, DESC_PT, FONT, LEGEND_PT, MARGIN, Marker, PlotError, Rgb, TICK_PT,
    X_LABEL_AREA, Y_LABEL_AREA, finite_extent, finite_runs, padded_range, palette, render_svg,
    sane_range, tick_formatter, titled, union_extent,
};

/// Where the legend box goes (inside the plotting area).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// Top left corner.
    UpperLeft,
    /// Top right corner (the default).
    #[default]
    UpperRight,
    /// Bottom left corner.
    LowerLeft,
    /// Bottom right corner.
    LowerRight,
    /// No legend.
    Hidden,
}

impl LegendPosition {
    pub(super) fn to_plotters(self) -> Option<SeriesLabelPosition> {
        match self {
            LegendPosition::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
            LegendPosition::UpperRight => Some(SeriesLabelPosition::UpperRight),
            LegendPosition::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
            LegendPosition::LowerRight => Some(SeriesLabelPosition::LowerRight),
            LegendPosition::Hidden => None,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Band {
    lower: Vec<f64>,
    upper: Vec<f64>,
    opacity: f64,
}

/// One named data series: points (x\[i\], y\[i\]) drawn as a line and/or markers, with
/// optional shaded bands.
///
/// `x` and `y` must have equal lengths (checked when the figure is rendered); non-finite
/// points are skipped and break the line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    name: String,
    x: Vec<f64>,
    y: Vec<f64>,
    bands: Vec<Band>,
    line: bool,
    dashed: bool,
    width: u32,
    marker: Option<Marker>,
    marker_size: u32,
    color: Option<Rgb>,
}

impl Series {
    /// A line series named `name` (the legend text; an empty name gives no legend entry).
    pub fn new(name: impl Into<String>, x: impl Into<Vec<f64>>, y: impl Into<Vec<f64>>) -> Self {
        Series {
            name: name.into(),
            x: x.into(),
            y: y.into(),
            bands: Vec::new(),
            line: true,
            dashed: false,
            width: 2,
            marker: None,
            marker_size: 4,
            color: None,
        }
    }

    /// A line series against the index: x = 0, 1, 2, … (e.g. episode or step number).
    pub fn from_y(name: impl Into<String>, y: impl Into<Vec<f64>>) -> Self {
        let y = y.into();
        let x: Vec<f64> = (0..y.len()).map(|i| i as f64).collect();
        Series::new(name, x, y)
    }

    /// Adds a shaded band between `lower[i]` and `upper[i]` at `x[i]` (opacity 0.2). Call
    /// it twice for nested bands (e.g. min–max and 25th–75th percentile): overlapping
    /// shading darkens the inner band.
    pub fn band(self, lower: impl Into<Vec<f64>>, upper: impl Into<Vec<f64>>) -> Self {
        self.band_with_opacity(lower, upper, 0.2)
    }

    /// Adds a shaded band with the given fill opacity in \[0, 1\].
    pub fn band_with_opacity(
        mut self,
        lower: impl Into<Vec<f64>>,
        upper: impl Into<Vec<f64>>,
        opacity: f64,
    ) -> Self {
        let opacity = if opacity.is_finite() {
            opacity.clamp(0.0, 1.0)
        } else {
            0.2
        };
        self.bands.push(Band {
            lower: lower.into(),
            upper: upper.into(),
            opacity,
        });
        self
    }

    /// Draws a marker at every point, in addition to the line.
    pub fn markers(mut self, marker: Marker) -> Self {
        self.marker = Some(marker);
        self
    }

    /// Draws markers only, no line.
    pub fn points_only(mut self, marker: Marker) -> Self {
        self.marker = Some(marker);
        self.line = false;
        self
    }

    /// Marker radius in pixels (default 4).
    pub fn marker_size(mut self, px: u32) -> Self {
        self.marker_size = px.max(1);
        self
    }

    /// Sets the colour (default: the palette colour of the series' position).
    pub fn color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }

    /// Draws the line dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// Line width in pixels (default 2).
    pub fn line_width(mut self, px: u32) -> Self {
        self.width = px.max(1);
        self
    }

    /// The legend name.
    pub fn name(&self) -> &str {
        &self.name
    }

    pub(super) fn color_is_set(&self) -> bool {
        self.color.is_some()
    }

    /// The explicit colour, or the palette colour of position `k`.
    fn resolved_color(&self, k: usize) -> RGBColor {
        self.color.unwrap_or_else(|| palette(k)).rgb()
    }

    /// Draws bands, line, markers and the legend entry with the series' own colour (or
    /// `palette(0)`); returns whether a legend entry was added.
    pub(super) fn draw_on<'a, 'b: 'a>(&self, chart: &mut Chart<'a, 'b>) -> Result<bool, PlotError> {
        let c = self.resolved_color(0);
        self.draw_bands(chart, c)?;
        self.draw_body(chart, c)
    }

    fn draw_bands(&self, chart: &mut Chart<'_, '_>, c: RGBColor) -> Result<(), PlotError> {
        for b in &self.bands {
            let ok = |i: usize| {
                self.x[i].is_finite() && b.lower[i].is_finite() && b.upper[i].is_finite()
            };
            let polys: Vec<Vec<(f64, f64)>> = finite_runs(self.x.len(), ok)
                .into_iter()
                .map(|r| {
                    let upper = r.clone().map(|i| (self.x[i], b.upper[i]));
                    let lower = r.rev().map(|i| (self.x[i], b.lower[i]));
                    upper.chain(lower).collect()
                })
                .collect();
            chart.draw_series(
                polys
                    .into_iter()
                    .map(|p| Polygon::new(p, c.mix(b.opacity).filled())),
            )?;
        }
        Ok(())
    }

    /// Line, markers and legend entry; returns whether a legend entry was added.
    fn draw_body<'a, 'b: 'a>(
        &self,
        chart: &mut Chart<'a, 'b>,
        c: RGBColor,
    ) -> Result<bool, PlotError> {
        let line_style = c.stroke_width(self.width);
        if self.line {
            let ok = |i: usize| self.x[i].is_finite() && self.y[i].is_finite();
            for r in finite_runs(self.x.len(), ok) {
                let pts: Vec<(f64, f64)> = r.map(|i| (self.x[i], self.y[i])).collect();
                if self.dashed {
                    chart.draw_series(DashedLineSeries::new(pts, 10, 6, line_style))?;
                } else {
                    chart.draw_series(LineSeries::new(pts, line_style))?;
                }
            }
        }
        if let Some(m) = self.marker {
            let pts: Vec<(f64, f64)> = self
                .x
                .iter()
                .zip(&self.y)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(&x, &y)| (x, y))
                .collect();
            draw_markers(chart, &pts, m, c, self.marker_size as i32)?;
        }
        if self.name.is_empty() {
            return Ok(false);
        }
        let line = self.line.then_some(line_style);
        let band = self.bands.first().map(|b| c.mix(b.opacity.max(0.25)));
        let marker = self.marker.map(|m| (m, c, self.marker_size as i32));
        let anno = chart.draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?;
        anno.label(self.name.as_str());
        // The legend symbol: band swatch, line and/or marker. (Each marker shape is its own
        // closure: plotters' `DynElement` would force a `'static` backend.)
        let base = move |(x, y): (i32, i32)| {
            EmptyElement::at((x, y))
                + Rectangle::new([(0, -6), (20, 6)], band.unwrap_or(TRANSPARENT).filled())
                + PathElement::new(
                    vec![(0, 0), (20, 0)],
                    line.unwrap_or_else(|| TRANSPARENT.stroke_width(1)),
                )
        };
        match marker {
            None => {
                anno.legend(base);
            }
            Some((Marker::Circle, c, s)) => {
                anno.legend(move |p| base(p) + Circle::new((10, 0), s, c.filled()));
            }
            Some((Marker::Square, c, s)) => {
                anno.legend(move |p| {
                    base(p) + Rectangle::new([(10 - s, -s), (10 + s, s)], c.filled())
                });
            }
            Some((Marker::Triangle, c, s)) => {
                anno.legend(move |p| base(p) + TriangleMarker::new((10, 0), s + 1, c.filled()));
            }
            Some((Marker::Diamond, c, s)) => {
                let d = s + 1;
                anno.legend(move |p| {
                    base(p)
                        + Polygon::new(
                            vec![(10, -d), (10 + d, 0), (10, d), (10 - d, 0)],
                            c.filled(),
                        )
                });
            }
            Some((Marker::Cross, c, s)) => {
                anno.legend(move |p| base(p) + Cross::new((10, 0), s, c.stroke_width(2)));
            }
        }
        Ok(true)
    }

    pub(super) fn validate(&self) -> Result<(), PlotError> {
        if self.x.len() != self.y.len() {
            return Err(PlotError::InvalidData(format!(
                "series \"{}\": {} x values but {} y values",
                self.name,
                self.x.len(),
                self.y.len()
            )));
        }
        for b in &self.bands {
            if b.lower.len() != self.x.len() || b.upper.len() != self.x.len() {
                return Err(PlotError::InvalidData(format!(
                    "series \"{}\": band has {}/{} lower/upper values for {} points",
                    self.name,
                    b.lower.len(),
                    b.upper.len(),
                    self.x.len()
                )));
            }
        }
        Ok(())
    }

    fn x_extent(&self) -> Option<(f64, f64)> {
        finite_extent(self.x.iter().copied())
    }

    fn y_extent(&self) -> Option<(f64, f64)> {
        let mut e = finite_extent(
            self.x
                .iter()
                .zip(&self.y)
                .filter(|(x, _)| x.is_finite())
                .map(|(_, &y)| y),
        );
        for b in &self.bands {
            let vals = self
                .x
                .iter()
                .enumerate()
                .filter(|(_, x)| x.is_finite())
                .flat_map(|(i, _)| [b.lower[i], b.upper[i]]);
            e = union_extent(e, finite_extent(vals));
        }
        e
    }
}

/// A labelled horizontal (y = value) or vertical (x = value) reference line, drawn dashed,
/// e.g. the paper's number beside the measured curve.
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    horizontal: bool,
    value: f64,
    label: String,
    color: Rgb,
}

impl RefLine {
    /// The line y = `value`, labelled at its right end.
    pub fn horizontal(value: f64, label: impl Into<String>) -> Self {
        RefLine {
            horizontal: true,
            value,
            label: label.into(),
            color: Rgb::GREY,
        }
    }

    /// The line x = `value`, labelled at its top.
    pub fn vertical(value: f64, label: impl Into<String>) -> Self {
        RefLine {
            horizontal: false,
            value,
            label: label.into(),
            color: Rgb::GREY,
        }
    }

    /// Sets the colour (default grey).
    pub fn color(mut self, color: Rgb) -> Self {
        self.color = color;
        self
    }
}

/// What [`LinePlot`] and [`ScatterPlot`] share.
#[derive(Debug, Clone, PartialEq)]
struct XyCore {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    refs: Vec<RefLine>,
    x_range: Option<(f64, f64)>,
    y_range: Option<(f64, f64)>,
    legend: LegendPosition,
    size: (u32, u32),
    identity: Option<String>,
    equal_ranges: bool,
}

impl XyCore {
    fn new(title: String) -> Self {
        XyCore {
            title,
            x_label: String::new(),
            y_label: String::new(),
            series: Vec::new(),
            refs: Vec::new(),
            x_range: None,
            y_range: None,
            legend: LegendPosition::default(),
            size: DEFAULT_SIZE,
            identity: None,
            equal_ranges: false,
        }
    }

    fn data_x_extent(&self) -> Option<(f64, f64)> {
        let mut e = None;
        for s in &self.series {
            e = union_extent(e, s.x_extent());
        }
        let refs = self.refs.iter().filter(|r| !r.horizontal).map(|r| r.value);
        union_extent(e, finite_extent(refs))
    }

    fn data_y_extent(&self) -> Option<(f64, f64)> {
        let mut e = None;
        for s in &self.series {
            e = union_extent(e, s.y_extent());
        }
        let refs = self.refs.iter().filter(|r| r.horizontal).map(|r| r.value);
        union_extent(e, finite_extent(refs))
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let (xe, ye) = if self.equal_ranges {
            let e = union_extent(self.data_x_extent(), self.data_y_extent());
            (e, e)
        } else {
            (self.data_x_extent(), self.data_y_extent())
        };
        let x = self.x_range.map_or_else(|| padded_range(xe), sane_range);
        let y = self.y_range.map_or_else(|| padded_range(ye), sane_range);
        (x, y)
    }

    fn validate(&self) -> Result<(), PlotError> {
        self.series.iter().try_for_each(Series::validate)
    }

    fn to_svg(&self) -> Result<String, PlotError> {
        self.validate()?;
        render_svg(self.size, |root| self.draw(root))
    }

    fn draw(&self, area: &Area<'_>) -> Result<(), PlotError> {
        self.validate()?;
        let area = titled(area, &self.title)?;
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(&area)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let (fx, fy) = (tick_formatter(x1 - x0), tick_formatter(y1 - y0));
        chart
            .configure_mesh()
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .axis_desc_style((FONT, DESC_PT))
            .label_style((FONT, TICK_PT))
            .bold_line_style(RGBColor(225, 225, 225))
            .light_line_style(TRANSPARENT)
            .x_labels(8)
            .y_labels(7)
            .draw()?;

        let mut labelled = self.draw_identity(&mut chart, ((x0, x1), (y0, y1)))?;

        // Bands first, so lines and markers stay on top of every band.
        for (k, s) in self.series.iter().enumerate() {
            s.draw_bands(&mut chart, s.resolved_color(k))?;
        }

        for r in &self.refs {
            draw_ref_line(&mut chart, r, ((x0, x1), (y0, y1)))?;
        }

        for (k, s) in self.series.iter().enumerate() {
            labelled |= s.draw_body(&mut chart, s.resolved_color(k))?;
        }

        if let (true, Some(pos)) = (labelled, self.legend.to_plotters()) {
            chart
                .configure_series_labels()
                .position(pos)
                .margin(10)
                .legend_area_size(28)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(170, 170, 170))
                .label_font((FONT, LEGEND_PT))
                .draw()?;
        }
        Ok(())
    }

    /// The dashed identity line y = x over the part of the plot where both ranges
    /// overlap; returns whether it added a legend entry.
    fn draw_identity<'a, 'b: 'a>(
        &self,
        chart: &mut Chart<'a, 'b>,
        ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    ) -> Result<bool, PlotError> {
        let Some(label) = &self.identity else {
            return Ok(false);
        };
        let lo = x0.max(y0);
        let hi = x1.min(y1);
        if hi <= lo {
            return Ok(false);
        }
        let style = RGBColor(60, 60, 60).stroke_width(1);
        let anno =
            chart.draw_series(DashedLineSeries::new(vec![(lo, lo), (hi, hi)], 8, 5, style))?;
        if label.is_empty() {
            return Ok(false);
        }
        anno.label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        Ok(true)
    }
}

/// A dashed reference line across the plot, with its label (skipped if not finite).
fn draw_ref_line(
    chart: &mut Chart<'_, '_>,
    r: &RefLine,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
) -> Result<(), PlotError> {
    if !r.value.is_finite() {
        return Ok(());
    }
    let c = r.color.rgb();
    let style = c.stroke_width(2);
    // A horizontal line is labelled above its right end; a vertical one along its
    // top, reading upwards on its left, so the two kinds never collide at a corner.
    let (pts, anchor, offset, at, rotate) = if r.horizontal {
        (
            vec![(x0, r.value), (x1, r.value)],
            Pos::new(HPos::Right, VPos::Bottom),
            (-6, -4),
            (x1, r.value),
            FontTransform::None,
        )
    } else {
        (
            vec![(r.value, y0), (r.value, y1)],
            Pos::new(HPos::Right, VPos::Bottom),
            (-4, 6),
            (r.value, y1),
            FontTransform::Rotate270,
        )
    };
    chart.draw_series(DashedLineSeries::new(pts, 10, 6, style))?;
    if !r.label.is_empty() {
        let font = (FONT, LEGEND_PT)
            .into_font()
            .transform(rotate)
            .color(&c)
            .pos(anchor);
        chart.draw_series(std::iter::once(
            EmptyElement::at(at) + Text::new(r.label.clone(), offset, font),
        ))?;
    }
    Ok(())
}

pub(super) type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Draws `marker` at every point of `pts` (data coordinates).
fn draw_markers(
    chart: &mut Chart<'_, '_>,
    pts: &[(f64, f64)],
    marker: Marker,
    c: RGBColor,
    s: i32,
) -> Result<(), PlotError> {
    let fill = c.filled();
    let stroke = c.stroke_width(2);
    let p = pts.iter().copied();
    match marker {
        Marker::Circle => {
            chart.draw_series(p.map(|p| EmptyElement::at(p) + Circle::new((0, 0), s, fill)))?;
        }
        Marker::Square => {
            chart.draw_series(
                p.map(|p| EmptyElement::at(p) + Rectangle::new([(-s, -s), (s, s)], fill)),
            )?;
        }
        Marker::Triangle => {
            chart.draw_series(
                p.map(|p| EmptyElement::at(p) + TriangleMarker::new((0, 0), s + 1, fill)),
            )?;
        }
        Marker::Diamond => {
            let d = s + 1;
            chart.draw_series(p.map(|p| {
                EmptyElement::at(p) + Polygon::new(vec![(0, -d), (d, 0), (0, d), (-d, 0)], fill)
            }))?;
        }
        Marker::Cross => {
            chart.draw_series(p.map(|p| EmptyElement::at(p) + Cross::new((0, 0), s, stroke)))?;
        }
    }
    Ok(())
}

macro_rules! common_builder_methods {
    () => {
        /// Sets the x-axis label (include units, e.g. `"time [s]"`).
        pub fn x_label(mut self, label: impl Into<String>) -> Self {
            self.core.x_label = label.into();
            self
        }

        /// Sets the y-axis label (include units).
        pub fn y_label(mut self, label: impl Into<String>) -> Self {
            self.core.y_label = label.into();
            self
        }

        /// Fixes the x range instead of fitting the data (reversed input is swapped).
        pub fn x_range(mut self, min: f64, max: f64) -> Self {
            self.core.x_range = Some((min, max));
            self
        }

        /// Fixes the y range instead of fitting the data (reversed input is swapped).
        pub fn y_range(mut self, min: f64, max: f64) -> Self {
            self.core.y_range = Some((min, max));
            self
        }

        /// Adds a dashed horizontal reference line y = `value` with a label such as
        /// `"paper: 0.60"`.
        pub fn hline(self, value: f64, label: impl Into<String>) -> Self {
            self.reference(RefLine::horizontal(value, label))
        }

        /// Adds a dashed vertical reference line x = `value` with a label.
        pub fn vline(self, value: f64, label: impl Into<String>) -> Self {
            self.reference(RefLine::vertical(value, label))
        }

        /// Adds a reference line (see [`RefLine`] for colour control).
        pub fn reference(mut self, line: RefLine) -> Self {
            self.core.refs.push(line);
            self
        }

        /// Places (or hides) the legend.
        pub fn legend(mut self, position: LegendPosition) -> Self {
            self.core.legend = position;
            self
        }

        /// Sets the figure size in pixels (default [`DEFAULT_SIZE`], 800×500).
        pub fn size(mut self, width: u32, height: u32) -> Self {
            self.core.size = (width, height);
            self
        }

        /// Renders the figure to an SVG document.
        pub fn to_svg(&self) -> Result<String, PlotError> {
            self.core.to_svg()
        }
    };
}

/// A line chart of named series with optional bands, markers and reference lines.
///
/// ```
/// # use qpdw_plot::{LinePlot, Series, Marker};
/// let n: Vec<f64> = (0..50).map(f64::from).collect();
/// let theta: Vec<f64> = n.iter().map(|i| 0.6 + 0.05 * (-i / 5.0).exp()).collect();
/// let svg = LinePlot::new("Learned gait")
///     .x_label("step n")
///     .y_label("θ_n [rad]")
///     .series(Series::new("θ_n", n, theta).markers(Marker::Circle))
///     .hline(0.60, "paper: 0.60")
///     .to_svg()
///     .unwrap();
/// assert!(svg.contains("paper: 0.60"));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    core: XyCore,
}

impl LinePlot {
    /// An empty plot with a title (an empty title leaves no title line).
    pub fn new(title: impl Into<String>) -> Self {
        LinePlot {
            core: XyCore::new(title.into()),
        }
    }

    /// Adds a series; its default colour is `palette(position)`.
    pub fn series(mut self, series: Series) -> Self {
        self.core.series.push(series);
        self
    }

    /// Shorthand for `.series(Series::new(name, x, y))`.
    pub fn line(
        self,
        name: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
    ) -> Self {
        self.series(Series::new(name, x, y))
    }

    /// The current x range (fixed or fitted to the data with 5 % padding).
    pub fn current_x_range(&self) -> (f64, f64) {
        self.core.ranges().0
    }

    common_builder_methods!();
}

/// A scatter chart for return maps θ_n → θ_{n+1}: point series with distinct marker shapes
/// and colours, plus the dashed identity line y = x (on by default, labelled "y = x").
///
/// By default both axes share one range, so the identity line is the diagonal of the data
/// window (turn off with [`ScatterPlot::equal_ranges`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterPlot {
    core: XyCore,
}

impl ScatterPlot {
    /// An empty scatter plot with a title.
    pub fn new(title: impl Into<String>) -> Self {
        let mut core = XyCore::new(title.into());
        core.identity = Some("y = x".to_string());
        core.equal_ranges = true;
        core.legend = LegendPosition::UpperLeft;
        ScatterPlot { core }
    }

    /// Adds a point series; series number `k` gets [`Marker::nth`]`(k)` and `palette(k)`.
    pub fn points(
        mut self,
        name: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
    ) -> Self {
        let k = self.core.series.len();
        self.core
            .series
            .push(Series::new(name, x, y).points_only(Marker::nth(k)));
        self
    }

    /// Adds a fully specified series, drawn as given (use [`Series::points_only`] for
    /// points; a series with a line is drawn as a line).
    pub fn series(mut self, series: Series) -> Self {
        self.core.series.push(series);
        self
    }

    /// Sets the identity line's legend label (e.g. `"θ_{n+1} = θ_n"`); empty for no legend
    /// entry.
    pub fn identity(mut self, label: impl Into<String>) -> Self {
        self.core.identity = Some(label.into());
        self
    }

    /// Removes the identity line.
    pub fn no_identity(mut self) -> Self {
        self.core.identity = None;
        self
    }

    /// Whether x and y share one fitted range (default true).
    pub fn equal_ranges(mut self, equal: bool) -> Self {
        self.core.equal_ranges = equal;
        self
    }

    common_builder_methods!();
}

/// 2–3 (or more) [`LinePlot`]s stacked vertically in one SVG, like the paper's Fig. 8
/// (steps / return / distance against episode) and Figs. 9 and 11 (θ_n and ω_n).
///
/// Each panel keeps its own title, labels and legend and gets `panel_size` pixels
/// (default 800×500). With [`Panels::share_x`] (on by default) panels without a fixed x
/// range all get the union of their fitted x ranges, so the stacked axes line up.
#[derive(Debug, Clone, PartialEq)]
pub struct Panels {
    title: String,
    plots: Vec<LinePlot>,
    panel_size: (u32, u32),
    share_x: bool,
}

impl Panels {
    /// An empty stack with an overall title (empty for none).
    pub fn new(title: impl Into<String>) -> Self {
        Panels {
            title: title.into(),
            plots: Vec::new(),
            panel_size: DEFAULT_SIZE,
            share_x: true,
        }
    }

    /// Appends a panel at the bottom. Its own `size` is ignored in favour of
    /// [`Panels::panel_size`].
    pub fn push(mut self, plot: LinePlot) -> Self {
        self.plots.push(plot);
        self
    }

    /// Size of each panel in pixels (default 800×500).
    pub fn panel_size(mut self, width: u32, height: u32) -> Self {
        self.panel_size = (width, height);
        self
    }

    /// Whether panels without a fixed x range share one x range (default true).
    pub fn share_x(mut self, share: bool) -> Self {
        self.share_x = share;
        self
    }

    /// Renders the stack to an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        for p in &self.plots {
            p.core.validate()?;
        }
        let mut cores: Vec<XyCore> = self.plots.iter().map(|p| p.core.clone()).collect();
        if self.share_x {
            let shared = cores
                .iter()
                .filter(|c| c.x_range.is_none())
                .fold(None, |e, c| union_extent(e, c.data_x_extent()));
            let range = padded_range(shared);
            for c in cores.iter_mut().filter(|c| c.x_range.is_none()) {
                c.x_range = Some(range);
            }
        }
        let title_h = if self.title.is_empty() { 0 } else { 44 };
        let n = cores.len().max(1) as u32;
        let size = (self.panel_size.0, self.panel_size.1 * n + title_h);
        render_svg(size, |root| {
            let area = titled(root, &self.title)?;
            if cores.is_empty() {
                return Ok(());
            }
            for (core, sub) in cores.iter().zip(area.split_evenly((cores.len(), 1))) {
                core.draw(&sub)?;
            }
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(hay: &str, needle: &str) -> usize {
        hay.matches(needle).count()
    }

    #[test]
    fn line_plot_contains_labels_bands_and_references() {
        let x: Vec<f64> = (0..30).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| v.sin()).collect();
        let lo: Vec<f64> = y.iter().map(|v| v - 0.2).collect();
        let hi: Vec<f64> = y.iter().map(|v| v + 0.2).collect();
        let svg = LinePlot::new("Sine test")
            .x_label("time [s]")
            .y_label("angle [rad]")
            .series(Series::new("sine mean", x.clone(), y.clone()).band(lo, hi))
            .series(
                Series::new(
                    "cosine",
                    x.clone(),
                    x.iter().map(|v| v.cos()).collect::<Vec<_>>(),
                )
                .markers(Marker::Square)
                .dashed(),
            )
            .hline(0.60, "paper: 0.60")
            .vline(10.0, "episode 10")
            .to_svg()
            .unwrap();
        for text in [
            "Sine test",
            "time [s]",
            "angle [rad]",
            "sine mean",
            "cosine",
            "paper: 0.60",
            "episode 10",
        ] {
            assert!(svg.contains(text), "missing {text}");
        }
        assert!(svg.contains("<polygon"), "band not drawn");
        assert!(svg.contains("#1F77B4") || svg.contains("#1f77b4"));
    }

    #[test]
    fn non_finite_points_break_lines_without_panicking() {
        let x = vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = vec![1.0, f64::NAN, 2.0, 3.0, f64::INFINITY, 4.0];
        let svg = LinePlot::new("")
            .series(
                Series::new("gappy", x.clone(), y)
                    .band(vec![0.0, 0.0, f64::NAN, 1.0, 1.0, 1.0], vec![2.0; 6]),
            )
            .to_svg()
            .unwrap();
        assert!(svg.contains("gappy"));
        // Runs [0], [2,3], [5]: three polylines from this series.
        assert_eq!(count(&svg, "stroke=\"#1F77B4\""), 3 + /* legend line */ 1);
    }

    #[test]
    fn empty_plots_still_render_axes() {
        let svg = LinePlot::new("Nothing here")
            .x_label("episode")
            .y_label("steps")
            .series(Series::new("empty", Vec::<f64>::new(), Vec::<f64>::new()))
            .series(Series::new("all nan", vec![f64::NAN], vec![f64::NAN]))
            .to_svg()
            .unwrap();
        assert!(svg.contains("episode") && svg.contains("empty") && svg.contains("all nan"));
        let svg = LinePlot::new("").to_svg().unwrap();
        assert!(svg.starts_with("<svg"));
        let svg = ScatterPlot::new("empty map").to_svg().unwrap();
        assert!(svg.contains("empty map"));
        let svg = Panels::new("").to_svg().unwrap();
        assert!(svg.starts_with("<svg"));
    }

    #[test]
    fn mismatched_lengths_are_an_error() {
        let err = LinePlot::new("bad")
            .line("short", vec![1.0, 2.0], vec![1.0])
            .to_svg()
            .unwrap_err();
        assert!(matches!(err, PlotError::InvalidData(ref m) if m.contains("short")));
        let err = LinePlot::new("bad")
            .series(Series::from_y("b", vec![1.0, 2.0]).band(vec![0.0], vec![1.0, 2.0]))
            .to_svg()
            .unwrap_err();
        assert!(matches!(err, PlotError::InvalidData(_)));
    }

    #[test]
    fn scatter_return_map() {
        let a: Vec<f64> = (0..20).map(|i| 0.5 + 0.01 * f64::from(i)).collect();
        let b: Vec<f64> = a.iter().map(|t| 0.6 + 0.5 * (t - 0.6)).collect();
        let svg = ScatterPlot::new("Return map")
            .x_label("θ_n [rad]")
            .y_label("θ_{n+1} [rad]")
            .points("steady state", a.clone(), b.clone())
            .points("after push", b.clone(), a.clone())
            .points("third", a.clone(), a.clone())
            .identity("θ_{n+1} = θ_n")
            .to_svg()
            .unwrap();
        for t in ["Return map", "steady state", "after push", "θ_{n+1} = θ_n"] {
            assert!(svg.contains(t), "missing {t}");
        }
        assert!(svg.contains("<circle"));
        assert!(svg.contains("<polygon")); // triangles
        assert!(svg.contains("<rect"));
    }

    #[test]
    fn panels_stack_and_share_x() {
        let p1 = LinePlot::new("steps").line("steps", vec![0.0, 100.0], vec![1.0, 20.0]);
        let p2 = LinePlot::new("return").line("return", vec![0.0, 50.0], vec![0.0, 5.0]);
        let p3 = LinePlot::new("distance").line("distance [m]", vec![0.0, 10.0], vec![0.0, 3.0]);
        let panels = Panels::new("Fig. 8").push(p1).push(p2).push(p3);
        let svg = panels.to_svg().unwrap();
        for t in ["Fig. 8", "steps", "return", "distance [m]"] {
            assert!(svg.contains(t), "missing {t}");
        }
        assert!(svg.contains("height=\"1544\""), "3 × 500 + 44 title");
        // The x tick "100" appears in every panel because the x range is shared.
        assert!(count(&svg, ">\n100\n<") >= 3, "x range not shared");
    }

    #[test]
    fn fixed_ranges_are_respected() {
        let p = LinePlot::new("")
            .line("a", vec![0.0, 1.0], vec![0.0, 1.0])
            .x_range(5.0, -5.0);
        assert_eq!(p.current_x_range(), (-5.0, 5.0));
        assert!(p.to_svg().is_ok());
    }
}
