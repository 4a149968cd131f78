//! Figures as plain SVG 1.1 text, for the paper's charts: the stability
//! chart of Fig. 1 (regions filled by their number of unstable roots, see
//! [`Figure::cells`] and [`count_color`]), the stability region of Fig. 5
//! (half-planes, [`Figure::region`]) and the loci of Fig. 6
//! ([`Figure::line`]).
//!
//! A [`Figure`] keeps everything in data coordinates and lays it out when
//! [`Figure::to_svg`] is called: axes with 1-2-5 ticks and a light grid,
//! axis labels, a title, and a legend for labelled items, placed in a
//! corner of the plot area that holds no data or, if every corner does,
//! beside or below it. Data is clipped to the plot area. No I/O: write the string
//! where you like.
//!
//! ```
//! use plot::{Figure, HalfPlane, LineStyle};
//!
//! // The paper's inequalities (64) on the (k_dp1, k_dp2) plane.
//! let mut fig = Figure::new("Fig. 5", "k_dp1", "k_dp2", (-30.0, 30.0), (-30.0, 30.0));
//! let eq64 = [HalfPlane::new(0.0, 5.26, 1.29), HalfPlane::new(0.0, -1.42, -1.34)];
//! fig.region(&eq64, "#9fd89f", 1.0, Some("stable"));
//! for h in &eq64 {
//!     fig.boundary(h, &LineStyle::solid("#333333", 1.5), None);
//! }
//! fig.markers(&[(13.4, -22.5)], "#D55E00", 4.0, Some("K_dp = [13.4, -22.5]"));
//! let svg = fig.to_svg();
//! assert!(svg.starts_with("<?xml") && svg.contains("stable"));
//! ```

mod axis;
mod color;
mod geometry;
mod layout;
mod render;
mod svg;
#[cfg(test)]
mod tests;

pub use axis::{AxisKind, Scale, axis_label, axis_ticks, nice_ticks, sanitize_range, tick_label, tick_step};
pub use color::{SERIES, count_color, count_text_color, series_color};
pub use geometry::{Bounds, HalfPlane, Point, clip_polygon, clip_segment, polyline_runs, region_polygon};
pub use svg::escape;

/// How a curve is stroked.
#[derive(Debug, Clone, PartialEq)]
pub struct LineStyle {
    /// Any SVG colour (`#0072B2`, `black`).
    pub color: String,
    /// Stroke width, px.
    pub width_px: f64,
    /// Dashed (dash length scaled with the width) instead of solid.
    pub dashed: bool,
}

impl LineStyle {
    /// A solid line.
    pub fn solid(color: &str, width_px: f64) -> Self {
        Self { color: color.into(), width_px, dashed: false }
    }

    /// A dashed line.
    pub fn dashed(color: &str, width_px: f64) -> Self {
        Self { color: color.into(), width_px, dashed: true }
    }
}

/// Where [`Figure::to_svg`] puts the legend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// The first of the inner corners (top right, top left, bottom right,
    /// bottom left) the legend would not cover data in; else
    /// [`Outside`](Self::Outside) if the legend is narrow (at most 30 % of
    /// the figure's width), else whichever of `Outside` and
    /// [`Below`](Self::Below) takes the smaller share of the figure.
    #[default]
    Auto,
    /// Inside the plot area, top right.
    TopRight,
    /// Inside the plot area, top left.
    TopLeft,
    /// Inside the plot area, bottom right.
    BottomRight,
    /// Inside the plot area, bottom left.
    BottomLeft,
    /// Right of the plot area (which narrows to make room).
    Outside,
    /// Under the x axis label, in as many columns as fit (the plot area
    /// gets shorter).
    Below,
    /// No legend.
    Hidden,
}

/// A figure under construction: axes fixed at creation, items drawn in the
/// order they are added (so add fills before curves).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    title: String,
    x_label: String,
    y_label: String,
    bounds: Bounds,
    width_px: u32,
    height_px: u32,
    items: Vec<Item>,
    legend: Vec<LegendEntry>,
    legend_position: LegendPosition,
    axes: (AxisKind, AxisKind),
}

/// Something drawn in the plot area, in data coordinates.
#[derive(Debug, Clone, PartialEq)]
enum Item {
    /// Filled rectangles (already clipped to the axes' ranges).
    Cells(Vec<(Bounds, String)>),
    /// A filled polygon.
    Polygon { points: Vec<Point>, fill: String, opacity: f64 },
    /// A polyline's visible runs.
    Line { runs: Vec<Vec<Point>>, style: LineStyle },
    /// Circles of a fixed pixel radius.
    Markers { points: Vec<Point>, color: String, radius_px: f64 },
    /// Text centred at a point.
    Text { at: Point, text: String, size_px: f64, color: String },
}

/// A legend row: its key and its label.
#[derive(Debug, Clone, PartialEq)]
struct LegendEntry {
    key: LegendKey,
    label: String,
}

/// What a legend row shows beside its label.
#[derive(Debug, Clone, PartialEq)]
enum LegendKey {
    Line(LineStyle),
    Marker { color: String, radius_px: f64 },
    Swatch { fill: String, opacity: f64 },
}

impl Figure {
    /// An empty 800 x 600 px figure with fixed axis ranges (made usable by
    /// [`sanitize_range`]: swapped if reversed, widened if a single point).
    pub fn new(title: &str, x_label: &str, y_label: &str, x_range: (f64, f64), y_range: (f64, f64)) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            bounds: Bounds::new(sanitize_range(x_range), sanitize_range(y_range)),
            width_px: 800,
            height_px: 600,
            items: Vec::new(),
            legend: Vec::new(),
            legend_position: LegendPosition::Auto,
            axes: (AxisKind::Linear, AxisKind::Linear),
        }
    }

    /// The same figure with these axis kinds (x, y). For a log-log plot give
    /// [`AxisKind::Decades`] to both and pass every coordinate as its `log10`.
    pub fn axes(mut self, x: AxisKind, y: AxisKind) -> Self {
        self.axes = (x, y);
        self
    }

    /// The same figure at another size (at least 240 x 180 px).
    pub fn size(mut self, width_px: u32, height_px: u32) -> Self {
        self.width_px = width_px.max(240);
        self.height_px = height_px.max(180);
        self
    }

    /// The same figure with the legend placed as given.
    pub fn legend(mut self, position: LegendPosition) -> Self {
        self.legend_position = position;
        self
    }

    /// The axes' ranges as a rectangle in data coordinates.
    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    /// Filled rectangles of a grid (a heat map, or a region chart like
    /// Fig. 1): cell `(i, j)` spans `x_edges[i]..x_edges[i + 1]` ×
    /// `y_edges[j]..y_edges[j + 1]` and is filled with `fill(i, j)`, or not
    /// at all for `None`. Cells with non-finite edges are skipped.
    pub fn cells(&mut self, x_edges: &[f64], y_edges: &[f64], fill: impl Fn(usize, usize) -> Option<String>) {
        let mut rects = Vec::new();
        for (i, xs) in x_edges.windows(2).enumerate() {
            for (j, ys) in y_edges.windows(2).enumerate() {
                if !xs.iter().chain(ys).all(|v| v.is_finite()) {
                    continue;
                }
                let cell = Bounds::new((xs[0], xs[1]), (ys[0], ys[1]));
                let Some(visible) = intersect(&cell, &self.bounds) else { continue };
                if let Some(color) = fill(i, j) {
                    rects.push((visible, color));
                }
            }
        }
        self.items.push(Item::Cells(rects));
    }

    /// A polyline through `points` in data coordinates, clipped to the plot
    /// area; points with a NaN (or infinite) coordinate break the line.
    pub fn line(&mut self, points: &[Point], style: &LineStyle, label: Option<&str>) {
        let runs = polyline_runs(points, &self.bounds);
        self.items.push(Item::Line { runs, style: style.clone() });
        self.add_legend(label, LegendKey::Line(style.clone()));
    }

    /// Filled circles of `radius_px` at `points` (non-finite points and
    /// points outside the axes' ranges are skipped).
    pub fn markers(&mut self, points: &[Point], color: &str, radius_px: f64, label: Option<&str>) {
        let points = points.iter().copied().filter(|&p| self.bounds.contains(p)).collect();
        let radius_px = if radius_px.is_finite() { radius_px.clamp(0.5, 50.0) } else { 3.0 };
        self.items.push(Item::Markers { points, color: color.into(), radius_px });
        self.add_legend(label, LegendKey::Marker { color: color.into(), radius_px });
    }

    /// `text` centred at the data point `(x, y)` (skipped if the point is
    /// outside the axes' ranges).
    pub fn text(&mut self, x: f64, y: f64, text: &str, size_px: f64, color: &str) {
        if self.bounds.contains((x, y)) {
            let size_px = if size_px.is_finite() { size_px.clamp(4.0, 200.0) } else { 12.0 };
            self.items.push(Item::Text { at: (x, y), text: text.into(), size_px, color: color.into() });
        }
    }

    /// A filled polygon with vertices `points` (data coordinates), at
    /// `opacity` (0 transparent .. 1 opaque), clipped to the plot area.
    pub fn polygon(&mut self, points: &[Point], fill: &str, opacity: f64, label: Option<&str>) {
        let points: Vec<Point> = points.iter().copied().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
        let opacity = if opacity.is_finite() { opacity.clamp(0.0, 1.0) } else { 1.0 };
        self.items.push(Item::Polygon { points, fill: fill.into(), opacity });
        self.add_legend(label, LegendKey::Swatch { fill: fill.into(), opacity });
    }

    /// Shades the half-plane `h` (`c0 + a x + b y > 0`) within the axes'
    /// ranges, e.g. one of the paper's inequalities (64) for Fig. 5.
    pub fn half_plane(&mut self, h: &HalfPlane, fill: &str, opacity: f64, label: Option<&str>) {
        self.region(std::slice::from_ref(h), fill, opacity, label);
    }

    /// Shades the intersection of half-planes within the axes' ranges (the
    /// stability region of Fig. 5 is that of the two inequalities (64)).
    pub fn region(&mut self, half_planes: &[HalfPlane], fill: &str, opacity: f64, label: Option<&str>) {
        let polygon = region_polygon(half_planes, &self.bounds);
        self.polygon(&polygon, fill, opacity, label);
    }

    /// Draws the boundary line `c0 + a x + b y = 0` of `h` across the plot.
    pub fn boundary(&mut self, h: &HalfPlane, style: &LineStyle, label: Option<&str>) {
        let points = h.boundary(&self.bounds).map_or_else(Vec::new, |(p, q)| vec![p, q]);
        self.line(&points, style, label);
    }

    /// Adds a legend row with a filled square, for fills drawn without a
    /// label (such as the [`count_color`] cells of a stability chart).
    pub fn legend_swatch(&mut self, fill: &str, label: &str) {
        self.add_legend(Some(label), LegendKey::Swatch { fill: fill.into(), opacity: 1.0 });
    }

    /// The figure as a standalone SVG 1.1 document.
    pub fn to_svg(&self) -> String {
        render::render(self)
    }

    fn add_legend(&mut self, label: Option<&str>, key: LegendKey) {
        if let Some(label) = label.filter(|l| !l.is_empty()) {
            self.legend.push(LegendEntry { key, label: label.into() });
        }
    }
}

/// The overlap of two rectangles, if it has an area.
fn intersect(a: &Bounds, b: &Bounds) -> Option<Bounds> {
    let r = Bounds { x0: a.x0.max(b.x0), x1: a.x1.min(b.x1), y0: a.y0.max(b.y0), y1: a.y1.min(b.y1) };
    (r.x0 < r.x1 && r.y0 < r.y1).then_some(r)
}
