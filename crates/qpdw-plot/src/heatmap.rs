//! [`Heatmap`]: a scalar or categorical value on a rectilinear 2-D grid.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::xy::{Chart, LegendPosition, Series};
use super::{
    Area, DEFAULT_SIZE, DESC_PT, FONT, LEGEND_PT, MARGIN, PlotError, Rgb, TICK_PT, X_LABEL_AREA,
    Y_LABEL_AREA, finite_extent, palette, render_svg, sane_range, tick_formatter, titled, viridis,
};

/// How values map to colours.
#[derive(Debug, Clone, PartialEq)]
enum Scale {
    /// Viridis over `range` (fitted to the finite values unless set).
    Continuous { range: Option<(f64, f64)> },
    /// Value `k` (an index) is category `labels[k]`, drawn in `colors[k]`.
    Categorical {
        labels: Vec<String>,
        colors: Vec<Rgb>,
    },
}

/// A heat map of values on a grid, with a colour bar (continuous) or a legend (categorical).
///
/// The grid has coordinates `x` (columns) and `y` (rows), each strictly increasing, and
/// values stored **row-major**: `values[j * x.len() + i]` is the value at `(x[i], y[j])`.
/// Each value fills the cell around its coordinate, whose edges lie halfway to the
/// neighbouring coordinates (half a spacing beyond the first and last). Non-finite values
/// (and, for categorical maps, indices without a label) leave their cell blank (white).
///
/// Continuous maps use [`viridis`](super::viridis) quantised to 256 levels; neighbouring
/// cells of equal colour are merged into one rectangle to keep the SVG small.
///
/// ```
/// # use qpdw_plot::Heatmap;
/// let x = vec![0.0, 1.0, 2.0];
/// let y = vec![0.0, 1.0];
/// let svg = Heatmap::categorical(x, y, vec![0, 1, 1, 0, 0, 2], ["walks", "falls", "stumbles"])
///     .title("Basin of attraction")
///     .x_label("θ [rad]")
///     .y_label("ω [rad/s]")
///     .to_svg()
///     .unwrap();
/// assert!(svg.contains("stumbles"));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    title: String,
    x_label: String,
    y_label: String,
    value_label: String,
    x: Vec<f64>,
    y: Vec<f64>,
    values: Vec<f64>,
    scale: Scale,
    overlays: Vec<Series>,
    legend: LegendPosition,
    size: (u32, u32),
}

/// Overlay colours that read on viridis and on a light legend box: black, red, white, orange.
const OVERLAY_COLORS: [Rgb; 4] = [
    Rgb::BLACK,
    Rgb(0xd6, 0x27, 0x28),
    Rgb::WHITE,
    Rgb(0xff, 0x7f, 0x0e),
];

impl Heatmap {
    /// A continuous heat map (viridis) of `values` on the grid `x` × `y` (row-major, see the
    /// type docs).
    pub fn new(
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        values: impl Into<Vec<f64>>,
    ) -> Self {
        Heatmap {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            value_label: String::new(),
            x: x.into(),
            y: y.into(),
            values: values.into(),
            scale: Scale::Continuous { range: None },
            overlays: Vec::new(),
            legend: LegendPosition::UpperLeft,
            size: DEFAULT_SIZE,
        }
    }

    /// A categorical map: `categories[j * x.len() + i]` is an index into `labels` (e.g.
    /// 0 = "walks 20 steps", 1 = "falls", 2 = "stumbles"); colours come from the palette
    /// unless set with [`Heatmap::category_colors`]. Indices without a label are blank.
    pub fn categorical<L: Into<String>>(
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        categories: impl Into<Vec<usize>>,
        labels: impl IntoIterator<Item = L>,
    ) -> Self {
        let labels: Vec<String> = labels.into_iter().map(Into::into).collect();
        let colors = (0..labels.len()).map(palette).collect();
        let values = categories
            .into()
            .into_iter()
            .map(|c| c as f64)
            .collect::<Vec<_>>();
        let mut h = Heatmap::new(x, y, values);
        h.scale = Scale::Categorical { labels, colors };
        h
    }

    /// Sets the title.
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = title.into();
        self
    }

    /// Sets the x-axis label (with units).
    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x_label = label.into();
        self
    }

    /// Sets the y-axis label (with units).
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y_label = label.into();
        self
    }

    /// Labels the colour bar (continuous maps), e.g. `"reward r_n"`.
    pub fn value_label(mut self, label: impl Into<String>) -> Self {
        self.value_label = label.into();
        self
    }

    /// Fixes the colour range of a continuous map (values outside are clamped to the end
    /// colours); ignored for categorical maps.
    pub fn value_range(mut self, min: f64, max: f64) -> Self {
        if let Scale::Continuous { range } = &mut self.scale {
            *range = Some(sane_range((min, max)));
        }
        self
    }

    /// Overrides category colours (missing entries keep the palette colour); ignored for
    /// continuous maps.
    pub fn category_colors(mut self, colors: impl IntoIterator<Item = Rgb>) -> Self {
        if let Scale::Categorical {
            colors: current, ..
        } = &mut self.scale
        {
            for (slot, c) in current.iter_mut().zip(colors) {
                *slot = c;
            }
        }
        self
    }

    /// Draws a series on top of the map (e.g. the line θ_{n+1} = θ_n, or a fixed point as
    /// [`Series::points_only`]). Overlay `k` defaults to black, red, white, orange, … so it
    /// stays visible on viridis. Named overlays appear in a legend.
    pub fn overlay(mut self, series: Series) -> Self {
        self.overlays.push(series);
        self
    }

    /// Places (or hides) the overlay legend (default upper left).
    pub fn legend(mut self, position: LegendPosition) -> Self {
        self.legend = position;
        self
    }

    /// Sets the figure size in pixels (default 800×500, colour bar or legend included).
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    fn validate(&self) -> Result<(), PlotError> {
        let (nx, ny) = (self.x.len(), self.y.len());
        if nx * ny != self.values.len() {
            return Err(PlotError::InvalidData(format!(
                "heatmap grid is {nx}×{ny} = {} cells but has {} values",
                nx * ny,
                self.values.len()
            )));
        }
        for (name, c) in [("x", &self.x), ("y", &self.y)] {
            if c.iter().any(|v| !v.is_finite()) || c.windows(2).any(|w| w[1] <= w[0]) {
                return Err(PlotError::InvalidData(format!(
                    "heatmap {name} coordinates must be finite and strictly increasing"
                )));
            }
        }
        Ok(())
    }

    fn color_of(&self, v: f64, range: (f64, f64)) -> Option<Rgb> {
        if !v.is_finite() {
            return None;
        }
        match &self.scale {
            Scale::Continuous { .. } => {
                let t = (v - range.0) / (range.1 - range.0);
                let level = (t.clamp(0.0, 1.0) * 255.0).round() / 255.0;
                Some(viridis(level))
            }
            Scale::Categorical { colors, .. } => {
                if v < 0.0 || v.fract() != 0.0 {
                    return None;
                }
                colors.get(v as usize).copied()
            }
        }
    }

    fn color_range(&self) -> (f64, f64) {
        match &self.scale {
            Scale::Continuous { range: Some(r) } => *r,
            _ => sane_range(finite_extent(self.values.iter().copied()).unwrap_or((0.0, 1.0))),
        }
    }

    /// Renders the heat map to an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        self.validate()?;
        self.overlays.iter().try_for_each(Series::validate)?;
        render_svg(self.size, |root| self.draw(root))
    }

    fn draw(&self, root: &Area<'_>) -> Result<(), PlotError> {
        let area = titled(root, &self.title)?;
        let (w, _) = area.dim_in_pixel();
        let (main, side) = area.split_horizontally(w.saturating_sub(self.side_width()).max(1));

        let xe = edges(&self.x);
        let ye = edges(&self.y);
        let (x0, x1) = sane_range((xe[0], xe[xe.len() - 1]));
        let (y0, y1) = sane_range((ye[0], ye[ye.len() - 1]));
        let mut chart = ChartBuilder::on(&main)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x0..x1, y0..y1)?;

        let range = self.color_range();
        chart.draw_series(self.cells(&xe, &ye, range))?;
        let (fx, fy) = (tick_formatter(x1 - x0), tick_formatter(y1 - y0));
        chart
            .configure_mesh()
            .disable_mesh()
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .axis_desc_style((FONT, DESC_PT))
            .label_style((FONT, TICK_PT))
            .x_labels(8)
            .y_labels(7)
            .draw()?;
        self.draw_overlays(&mut chart)?;

        match &self.scale {
            Scale::Continuous { .. } => self.draw_colorbar(&side, range),
            Scale::Categorical { labels, colors } => draw_category_legend(&side, labels, colors),
        }
    }

    /// Width of the side strip: the colour bar, or the category legend sized to its
    /// longest label \[px\].
    fn side_width(&self) -> u32 {
        match &self.scale {
            Scale::Continuous { .. } => 130,
            Scale::Categorical { labels, .. } => {
                let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as u32;
                (48 + 9 * longest).clamp(120, 320)
            }
        }
    }

    /// The cells as rectangles between the cell edges `xe`, `ye`; a run of neighbouring
    /// cells of one colour in a row is one rectangle (smaller SVG), missing values none.
    fn cells(&self, xe: &[f64], ye: &[f64], range: (f64, f64)) -> Vec<Rectangle<(f64, f64)>> {
        let nx = self.x.len();
        let mut cells = Vec::new();
        for j in 0..self.y.len() {
            let row = &self.values[j * nx..(j + 1) * nx];
            let mut i = 0;
            while i < nx {
                let c = self.color_of(row[i], range);
                let mut k = i + 1;
                while k < nx && self.color_of(row[k], range) == c {
                    k += 1;
                }
                if let Some(c) = c {
                    cells.push(Rectangle::new(
                        [(xe[i], ye[j]), (xe[k], ye[j + 1])],
                        c.rgb().filled(),
                    ));
                }
                i = k;
            }
        }
        cells
    }

    /// The overlaid series (default colours in turn) and their legend.
    fn draw_overlays<'a, 'b: 'a>(&self, chart: &mut Chart<'a, 'b>) -> Result<(), PlotError> {
        let mut labelled = false;
        for (k, s) in self.overlays.iter().enumerate() {
            let s = if s.color_is_set() {
                s.clone()
            } else {
                s.clone().color(OVERLAY_COLORS[k % OVERLAY_COLORS.len()])
            };
            labelled |= s.draw_on(chart)?;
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

    fn draw_colorbar(&self, side: &Area<'_>, (v0, v1): (f64, f64)) -> Result<(), PlotError> {
        let mut bar = ChartBuilder::on(side)
            .margin(MARGIN)
            .margin_left(6)
            .x_label_area_size(X_LABEL_AREA)
            .right_y_label_area_size(72)
            .build_cartesian_2d(0.0..1.0, v0..v1)?;
        const STRIPS: usize = 128;
        let h = (v1 - v0) / STRIPS as f64;
        bar.draw_series((0..STRIPS).map(|k| {
            let lo = v0 + h * k as f64;
            let c = viridis((k as f64 + 0.5) / STRIPS as f64).rgb();
            Rectangle::new([(0.0, lo), (1.0, lo + h)], c.filled())
        }))?;
        let fv = tick_formatter(v1 - v0);
        bar.configure_mesh()
            .disable_mesh()
            .y_label_formatter(&fv)
            .disable_x_axis()
            .y_desc(self.value_label.as_str())
            .axis_desc_style((FONT, DESC_PT))
            .label_style((FONT, TICK_PT))
            .y_labels(7)
            .draw()?;
        bar.draw_series(std::iter::once(Rectangle::new(
            [(0.0, v0), (1.0, v1)],
            BLACK.stroke_width(1),
        )))?;
        Ok(())
    }
}

/// Category swatches and labels, top-aligned in the side strip.
fn draw_category_legend(
    side: &Area<'_>,
    labels: &[String],
    colors: &[Rgb],
) -> Result<(), PlotError> {
    let font = (FONT, LEGEND_PT)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (k, (label, c)) in labels.iter().zip(colors).enumerate() {
        let y = MARGIN as i32 + 12 + 28 * k as i32;
        side.draw(&Rectangle::new(
            [(10, y - 9), (28, y + 9)],
            c.rgb().filled(),
        ))?;
        side.draw(&Rectangle::new(
            [(10, y - 9), (28, y + 9)],
            BLACK.stroke_width(1),
        ))?;
        side.draw(&Text::new(label.clone(), (36, y), font.clone()))?;
    }
    Ok(())
}

/// Cell edges around strictly increasing coordinates: midpoints inside, half a spacing
/// beyond the ends; a single coordinate gets a unit cell; none gives \[0, 1\].
fn edges(c: &[f64]) -> Vec<f64> {
    match c.len() {
        0 => vec![0.0, 1.0],
        1 => vec![c[0] - 0.5, c[0] + 0.5],
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(c[0] - 0.5 * (c[1] - c[0]));
            for w in c.windows(2) {
                e.push(0.5 * (w[0] + w[1]));
            }
            e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
            e
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Marker;

    #[test]
    fn cell_edges() {
        assert_eq!(edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(edges(&[2.0]), vec![1.5, 2.5]);
        assert_eq!(edges(&[]), vec![0.0, 1.0]);
    }

    #[test]
    fn continuous_map_with_colorbar_and_overlay() {
        let x: Vec<f64> = (0..20).map(|i| f64::from(i) * 0.1).collect();
        let y = x.clone();
        let mut v = Vec::new();
        for yj in &y {
            for xi in &x {
                v.push(xi * yj);
            }
        }
        v[5] = f64::NAN;
        let svg = Heatmap::new(x.clone(), y, v)
            .title("Product map")
            .x_label("a [1]")
            .y_label("b [1]")
            .value_label("a·b")
            .overlay(Series::new("diagonal", x.clone(), x.clone()))
            .overlay(Series::new("a point", vec![1.0], vec![1.0]).points_only(Marker::Cross))
            .to_svg()
            .unwrap();
        for t in [
            "Product map",
            "a [1]",
            "b [1]",
            "a·b",
            "diagonal",
            "a point",
        ] {
            assert!(svg.contains(t), "missing {t}");
        }
        // Darkest and brightest viridis colours both appear.
        assert!(svg.contains("#440154"), "low end missing");
        assert!(svg.contains("#FDE725") || svg.contains("#fde725"));
    }

    #[test]
    fn categorical_map_and_bad_grids() {
        let svg = Heatmap::categorical(
            vec![0.0, 1.0],
            vec![0.0, 1.0],
            vec![0, 1, 7, 1],
            ["walking", "fell"],
        )
        .category_colors([Rgb(10, 200, 10)])
        .to_svg()
        .unwrap();
        assert!(svg.contains("walking") && svg.contains("fell"));
        assert!(svg.contains("#0AC80A") || svg.contains("#0ac80a"));

        let err = Heatmap::new(vec![0.0, 1.0], vec![0.0], vec![1.0])
            .to_svg()
            .unwrap_err();
        assert!(matches!(err, PlotError::InvalidData(_)));
        let err = Heatmap::new(vec![1.0, 0.0], vec![0.0], vec![1.0, 2.0])
            .to_svg()
            .unwrap_err();
        assert!(matches!(err, PlotError::InvalidData(_)));
        // Empty and all-NaN grids render axes without panicking.
        assert!(
            Heatmap::new(Vec::<f64>::new(), Vec::<f64>::new(), Vec::<f64>::new())
                .to_svg()
                .is_ok()
        );
        assert!(
            Heatmap::new(vec![0.0], vec![0.0], vec![f64::NAN])
                .title("nan")
                .to_svg()
                .unwrap()
                .contains("nan")
        );
    }
}
