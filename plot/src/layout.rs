//! Layout of a [`Figure`](super::Figure) in pixels: margins sized from the
//! labels, ticks that do not collide, the legend placed where it covers no
//! data.

use super::geometry::polygon_contains;
use super::svg::text_width;
use super::{AxisKind, Bounds, Figure, Item, LegendPosition, Point, Scale, axis_label, axis_ticks, clip_segment};

/// Font size of the title, px.
pub(super) const TITLE_PX: f64 = 18.0;
/// Font size of the axis labels, px.
pub(super) const LABEL_PX: f64 = 15.0;
/// Font size of the tick labels, px.
pub(super) const TICK_PX: f64 = 13.0;
/// Font size of the legend, px.
pub(super) const LEGEND_PX: f64 = 13.0;
/// Length of the tick marks, px.
pub(super) const TICK_LEN_PX: f64 = 5.0;
/// Margin round the figure, px.
pub(super) const PAD_PX: f64 = 12.0;
/// Height of a legend row, px.
pub(super) const LEGEND_ROW_PX: f64 = 21.0;
/// Width of a legend key (line sample), px.
pub(super) const LEGEND_KEY_PX: f64 = 30.0;
/// Gap between the plot area's frame and an inner legend.
const LEGEND_INSET_PX: f64 = 10.0;

/// Where everything goes, in pixels.
pub(super) struct Layout {
    /// Data x to pixels.
    pub(super) x: Scale,
    /// Data y to pixels (downwards).
    pub(super) y: Scale,
    /// Tick values on the x axis, and their step.
    pub(super) x_ticks: Vec<f64>,
    pub(super) x_step: f64,
    /// Tick values on the y axis, and their step.
    pub(super) y_ticks: Vec<f64>,
    pub(super) y_step: f64,
    /// How each axis reads its data (x, y).
    pub(super) kinds: (AxisKind, AxisKind),
    /// Top-left corner of the legend box, if drawn.
    pub(super) legend_at: Option<(f64, f64)>,
    /// Width and height of the legend box, px.
    pub(super) legend_size: (f64, f64),
    /// Columns of legend entries (more than one only below the plot).
    pub(super) legend_cols: usize,
    /// Width of one legend entry, px.
    pub(super) entry_w: f64,
}

impl Layout {
    /// Pixel position of a data point.
    pub(super) fn px(&self, p: Point) -> Point {
        (self.x.to_px(p.0), self.y.to_px(p.1))
    }

    /// The plot area in pixels (y grows downwards, so y0 is the top).
    pub(super) fn area(&self) -> Bounds {
        Bounds::new((self.x.px_lo, self.x.px_hi), (self.y.px_hi, self.y.px_lo))
    }
}

/// The layout of `fig`, the legend where [`Figure::legend`] asked.
pub(super) fn layout(fig: &Figure) -> Layout {
    let wanted = if fig.legend.is_empty() { LegendPosition::Hidden } else { fig.legend_position };
    let corners =
        [LegendPosition::TopRight, LegendPosition::TopLeft, LegendPosition::BottomRight, LegendPosition::BottomLeft];
    match wanted {
        LegendPosition::Auto => {
            let mut inner = layout_for(fig, Placement::Inner);
            let free = corners.iter().map(|&c| corner(&inner, c)).find(|&at| !covers_data(fig, &inner, at));
            match free {
                Some(at) => {
                    inner.legend_at = Some(at);
                    inner
                }
                // Beside the plot if that leaves it most of the width, else
                // wherever it takes the smaller share of the figure.
                None => {
                    let outside = layout_for(fig, Placement::Outside);
                    let width_share = outside.legend_size.0 / f64::from(fig.width_px);
                    if width_share <= 0.3 {
                        return outside;
                    }
                    let below = layout_for(fig, Placement::Below);
                    let height_share = below.legend_size.1 / f64::from(fig.height_px);
                    if height_share < width_share { below } else { outside }
                }
            }
        }
        LegendPosition::Outside => layout_for(fig, Placement::Outside),
        LegendPosition::Below => layout_for(fig, Placement::Below),
        LegendPosition::Hidden => layout_for(fig, Placement::Inner),
        position => {
            let mut inner = layout_for(fig, Placement::Inner);
            inner.legend_at = Some(corner(&inner, position));
            inner
        }
    }
}

/// Where the legend goes relative to the plot area.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Placement {
    /// Inside (or not at all): the plot area takes all the room;
    /// `legend_at` is left for the caller to set.
    Inner,
    /// A column right of the plot area.
    Outside,
    /// Rows of columns under the x axis label.
    Below,
}

fn layout_for(fig: &Figure, placement: Placement) -> Layout {
    let (w, h) = (f64::from(fig.width_px), f64::from(fig.height_px));
    let b = &fig.bounds;
    let entry_w = 10.0
        + LEGEND_KEY_PX
        + 8.0
        + fig.legend.iter().map(|e| text_width(&e.label, LEGEND_PX)).fold(0.0, f64::max)
        + 2.0;
    let entries = fig.legend.len().max(1);
    let legend_size = |cols: usize| {
        let rows = entries.div_ceil(cols) as f64;
        (cols as f64 * entry_w + 10.0, 8.0 + rows * LEGEND_ROW_PX)
    };

    let top = PAD_PX + if fig.title.is_empty() { 4.0 } else { TITLE_PX + 12.0 };
    let x_label_band = if fig.x_label.is_empty() { 0.0 } else { LABEL_PX + 10.0 };
    let mut bottom = TICK_LEN_PX + 6.0 + TICK_PX + x_label_band + PAD_PX;
    // Widths first: they fix the columns of a legend below, hence its height.
    let mut right = PAD_PX + 14.0;
    if placement == Placement::Outside {
        right += legend_size(1).0 + 4.0;
    }
    // The y labels' width depends on the y ticks, which depend on the plot
    // height; estimate that without the legend, then refine once.
    let y_axis = |plot_h: f64| {
        let max_ticks = ((plot_h / 45.0) as usize).clamp(3, 11);
        let (ticks, step) = axis_ticks(fig.axes.1, b.y0, b.y1, max_ticks);
        let label_w = ticks.iter().map(|&v| text_width(&axis_label(fig.axes.1, v, step), TICK_PX)).fold(0.0, f64::max);
        (ticks, step, label_w)
    };
    let y_label_band = if fig.y_label.is_empty() { 0.0 } else { LABEL_PX + 10.0 };
    let left_for = |label_w: f64| PAD_PX + y_label_band + label_w + 6.0 + TICK_LEN_PX;
    let (_, _, first_w) = y_axis((h - top - bottom).max(40.0));
    let plot_w = (w - left_for(first_w) - right).max(40.0);
    let cols = if placement == Placement::Below { (((plot_w - 10.0) / entry_w) as usize).clamp(1, entries) } else { 1 };
    let size = legend_size(cols);
    if placement == Placement::Below {
        bottom += size.1 + 10.0;
    }
    let plot_h = (h - top - bottom).max(40.0);
    let (y_ticks, y_step, label_w) = y_axis(plot_h);
    let left = left_for(label_w);
    let plot_w = (w - left - right).max(40.0);
    let (x_ticks, x_step) = x_ticks(fig.axes.0, b, plot_w);
    let legend_at = match placement {
        Placement::Inner => None,
        Placement::Outside => Some((left + plot_w + 16.0, top)),
        Placement::Below => Some((left + 0.5 * (plot_w - size.0), h - PAD_PX - size.1)),
    };
    Layout {
        x: Scale::new((b.x0, b.x1), (left, left + plot_w)),
        y: Scale::new((b.y0, b.y1), (top + plot_h, top)),
        x_ticks,
        x_step,
        y_ticks,
        y_step,
        kinds: fig.axes,
        legend_at,
        legend_size: size,
        legend_cols: cols,
        entry_w,
    }
}

/// Ticks for the x axis of a plot `plot_w` px wide: as many as fit with
/// their labels apart (at most one per 70 px).
fn x_ticks(kind: AxisKind, b: &Bounds, plot_w: f64) -> (Vec<f64>, f64) {
    let mut max_ticks = ((plot_w / 70.0) as usize).clamp(2, 11);
    loop {
        let (ticks, step) = axis_ticks(kind, b.x0, b.x1, max_ticks);
        let widest = ticks.iter().map(|&v| text_width(&axis_label(kind, v, step), TICK_PX)).fold(0.0, f64::max);
        if max_ticks <= 2 || ticks.len() as f64 * (widest + 18.0) <= plot_w {
            return (ticks, step);
        }
        max_ticks -= 1;
    }
}

/// Top-left corner of a legend box in one of the inner corners.
fn corner(l: &Layout, position: LegendPosition) -> (f64, f64) {
    let a = l.area();
    let (lw, lh) = l.legend_size;
    let left = a.x0 + LEGEND_INSET_PX;
    let right = a.x1 - LEGEND_INSET_PX - lw;
    let top = a.y0 + LEGEND_INSET_PX;
    let bottom = a.y1 - LEGEND_INSET_PX - lh;
    match position {
        LegendPosition::TopLeft => (left, top),
        LegendPosition::BottomRight => (right, bottom),
        LegendPosition::BottomLeft => (left, bottom),
        _ => (right, top),
    }
}

/// Whether a legend box at `at` would hide anything drawn (with a few
/// pixels to spare).
fn covers_data(fig: &Figure, l: &Layout, at: (f64, f64)) -> bool {
    let m = 4.0;
    let boxed = Bounds::new((at.0 - m, at.0 + l.legend_size.0 + m), (at.1 - m, at.1 + l.legend_size.1 + m));
    fig.items.iter().any(|item| match item {
        Item::Cells(rects) => rects.iter().any(|(r, _)| {
            let (p, q) = (l.px((r.x0, r.y1)), l.px((r.x1, r.y0)));
            p.0 < boxed.x1 && q.0 > boxed.x0 && p.1 < boxed.y1 && q.1 > boxed.y0
        }),
        Item::Polygon { points, .. } => {
            let px: Vec<Point> = points.iter().map(|&p| l.px(p)).collect();
            px.len() >= 3
                && (px.iter().any(|&p| boxed.contains(p))
                    || boxed.corners().iter().any(|&c| polygon_contains(&px, c))
                    || (0..px.len()).any(|i| clip_segment(px[i], px[(i + 1) % px.len()], &boxed).is_some()))
        }
        Item::Line { runs, .. } => {
            runs.iter().any(|run| run.windows(2).any(|w| clip_segment(l.px(w[0]), l.px(w[1]), &boxed).is_some()))
        }
        Item::Markers { points, radius_px, .. } => points.iter().any(|&p| {
            let (x, y) = l.px(p);
            x + radius_px > boxed.x0 && x - radius_px < boxed.x1 && y + radius_px > boxed.y0 && y - radius_px < boxed.y1
        }),
        Item::Text { at, text, size_px, .. } => {
            let (x, y) = l.px(*at);
            let half = 0.5 * text_width(text, *size_px);
            x + half > boxed.x0 && x - half < boxed.x1 && y + size_px > boxed.y0 && y - size_px < boxed.y1
        }
    })
}
