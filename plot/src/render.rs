//! Drawing a [`Figure`](super::Figure) as an SVG 1.1 document, from its
//! [`Layout`].

use std::fmt::Write as _;

use super::layout::{
    LABEL_PX, LEGEND_KEY_PX, LEGEND_PX, LEGEND_ROW_PX, Layout, PAD_PX, TICK_LEN_PX, TICK_PX, TITLE_PX, layout,
};
use super::svg::{escape, num, text_width};
use super::{Figure, Item, LegendKey, Point, axis_label};

/// Font family of all text.
const FONT: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";

/// The SVG document of `fig`.
pub(super) fn render(fig: &Figure) -> String {
    let layout = layout(fig);
    let (w, h) = (f64::from(fig.width_px), f64::from(fig.height_px));
    let area = layout.area();
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8" standalone="no"?>"#);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="{FONT}">"#,
        w = num(w),
        h = num(h)
    );
    let _ = writeln!(s, "<title>{}</title>", escape(&fig.title));
    let _ = writeln!(s, r##"<rect x="0" y="0" width="{}" height="{}" fill="#ffffff"/>"##, num(w), num(h));
    let frame = format!(
        r#"x="{}" y="{}" width="{}" height="{}""#,
        num(area.x0),
        num(area.y0),
        num(area.x1 - area.x0),
        num(area.y1 - area.y0)
    );
    let _ = writeln!(s, r#"<defs><clipPath id="plot-area"><rect {frame}/></clipPath></defs>"#);
    grid(&mut s, &layout);
    let _ = writeln!(s, r#"<g clip-path="url(#plot-area)">"#);
    for item in &fig.items {
        draw_item(&mut s, &layout, item);
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(s, r##"<rect {frame} fill="none" stroke="#444444" stroke-width="1"/>"##);
    axes(&mut s, fig, &layout, w);
    legend(&mut s, fig, &layout);
    s.push_str("</svg>\n");
    s
}

/// Light grid lines at the ticks, a darker one at zero.
fn grid(s: &mut String, l: &Layout) {
    let a = l.area();
    let _ = writeln!(s, r##"<g stroke="#e4e4e4" stroke-width="1" shape-rendering="crispEdges">"##);
    let mut zero = Vec::new();
    for &v in &l.x_ticks {
        let x = l.x.to_px(v);
        if x > a.x0 + 0.5 && x < a.x1 - 0.5 {
            let line = format!(r#"x1="{0}" y1="{1}" x2="{0}" y2="{2}""#, num(x), num(a.y0), num(a.y1));
            if v == 0.0 {
                zero.push(line)
            } else {
                let _ = writeln!(s, "<line {line}/>");
            }
        }
    }
    for &v in &l.y_ticks {
        let y = l.y.to_px(v);
        if y > a.y0 + 0.5 && y < a.y1 - 0.5 {
            let line = format!(r#"x1="{1}" y1="{0}" x2="{2}" y2="{0}""#, num(y), num(a.x0), num(a.x1));
            if v == 0.0 {
                zero.push(line)
            } else {
                let _ = writeln!(s, "<line {line}/>");
            }
        }
    }
    for line in zero {
        let _ = writeln!(s, r##"<line {line} stroke="#b4b4b4"/>"##);
    }
    let _ = writeln!(s, "</g>");
}

fn points_attr(l: &Layout, points: &[Point]) -> String {
    let mut out = String::with_capacity(points.len() * 14);
    for (i, &p) in points.iter().enumerate() {
        let (x, y) = l.px(p);
        let _ = write!(out, "{}{},{}", if i == 0 { "" } else { " " }, num(x), num(y));
    }
    out
}

fn stroke_attrs(style: &super::LineStyle) -> String {
    let width = if style.width_px.is_finite() { style.width_px.clamp(0.1, 20.0) } else { 1.5 };
    let mut a = format!(
        r#"fill="none" stroke="{}" stroke-width="{}" stroke-linejoin="round""#,
        escape(&style.color),
        num(width)
    );
    if style.dashed {
        let d = 3.0 + 2.0 * width;
        let _ = write!(a, r#" stroke-dasharray="{},{}""#, num(d), num(0.7 * d));
    } else {
        a.push_str(r#" stroke-linecap="round""#);
    }
    a
}

fn draw_item(s: &mut String, l: &Layout, item: &Item) {
    match item {
        Item::Cells(rects) => {
            let _ = writeln!(s, r#"<g shape-rendering="crispEdges">"#);
            for (r, fill) in rects {
                let (p, q) = (l.px((r.x0, r.y1)), l.px((r.x1, r.y0)));
                let _ = writeln!(
                    s,
                    r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{}"/>"#,
                    num(p.0),
                    num(p.1),
                    num(q.0 - p.0),
                    num(q.1 - p.1),
                    escape(fill)
                );
            }
            let _ = writeln!(s, "</g>");
        }
        Item::Polygon { points, fill, opacity } if points.len() >= 3 => {
            let _ = writeln!(
                s,
                r#"<polygon points="{}" fill="{}" fill-opacity="{}"/>"#,
                points_attr(l, points),
                escape(fill),
                num(*opacity)
            );
        }
        Item::Polygon { .. } => {}
        Item::Line { runs, style } => {
            for run in runs {
                let _ = writeln!(s, r#"<polyline points="{}" {}/>"#, points_attr(l, run), stroke_attrs(style));
            }
        }
        Item::Markers { points, color, radius_px } => {
            let _ = writeln!(s, r##"<g fill="{}" stroke="#ffffff" stroke-width="0.8">"##, escape(color));
            for &p in points {
                let (x, y) = l.px(p);
                let _ = writeln!(s, r#"<circle cx="{}" cy="{}" r="{}"/>"#, num(x), num(y), num(*radius_px));
            }
            let _ = writeln!(s, "</g>");
        }
        Item::Text { at, text, size_px, color } => {
            let (x, y) = l.px(*at);
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" dy="0.35em" font-size="{}" fill="{}" text-anchor="middle">{}</text>"#,
                num(x),
                num(y),
                num(*size_px),
                escape(color),
                escape(text)
            );
        }
    }
}

/// Tick marks, tick labels, axis labels and the title.
fn axes(s: &mut String, fig: &Figure, l: &Layout, w: f64) {
    let a = l.area();
    let _ = writeln!(s, r##"<g stroke="#444444" stroke-width="1" shape-rendering="crispEdges">"##);
    for &v in &l.x_ticks {
        let x = num(l.x.to_px(v));
        let _ = writeln!(s, r#"<line x1="{x}" y1="{}" x2="{x}" y2="{}"/>"#, num(a.y1), num(a.y1 + TICK_LEN_PX));
    }
    for &v in &l.y_ticks {
        let y = num(l.y.to_px(v));
        let _ = writeln!(s, r#"<line x1="{}" y1="{y}" x2="{}" y2="{y}"/>"#, num(a.x0 - TICK_LEN_PX), num(a.x0));
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(s, r##"<g font-size="{}" fill="#222222">"##, num(TICK_PX));
    let x_label_y = a.y1 + TICK_LEN_PX + 3.0 + 0.8 * TICK_PX;
    for &v in &l.x_ticks {
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            num(l.x.to_px(v)),
            num(x_label_y),
            escape(&typeset_minus(&axis_label(l.kinds.0, v, l.x_step)))
        );
    }
    for &v in &l.y_ticks {
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" dy="0.35em" text-anchor="end">{}</text>"#,
            num(a.x0 - TICK_LEN_PX - 4.0),
            num(l.y.to_px(v)),
            escape(&typeset_minus(&axis_label(l.kinds.1, v, l.y_step)))
        );
    }
    let _ = writeln!(s, "</g>");
    let mid_x = 0.5 * (a.x0 + a.x1);
    if !fig.x_label.is_empty() {
        let room = 2.0 * (mid_x - PAD_PX).min(w - PAD_PX - mid_x);
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{}" font-size="{}" fill="#111111" text-anchor="middle">{}</text>"##,
            num(mid_x),
            num(a.y1 + TICK_LEN_PX + 6.0 + TICK_PX + 6.0 + 0.8 * LABEL_PX),
            num(fit(&fig.x_label, LABEL_PX, room)),
            escape(&fig.x_label)
        );
    }
    if !fig.y_label.is_empty() {
        let _ = writeln!(
            s,
            r##"<text transform="translate({},{}) rotate(-90)" font-size="{}" fill="#111111" text-anchor="middle">{}</text>"##,
            num(PAD_PX + 0.8 * LABEL_PX),
            num(0.5 * (a.y0 + a.y1)),
            num(fit(&fig.y_label, LABEL_PX, a.y1 - a.y0 + 20.0)),
            escape(&fig.y_label)
        );
    }
    if !fig.title.is_empty() {
        // Centred over the plot area unless it would run off the figure;
        // smaller if it would not fit at all (bold runs ~10 % wider).
        let size = fit(&fig.title, TITLE_PX, (w - 2.0 * PAD_PX) / 1.1);
        let half = 0.55 * text_width(&fig.title, size);
        let x = if mid_x - half < PAD_PX || mid_x + half > w - PAD_PX { 0.5 * w } else { mid_x };
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{}" font-size="{}" font-weight="bold" fill="#111111" text-anchor="middle">{}</text>"##,
            num(x),
            num(PAD_PX + 0.8 * TITLE_PX),
            num(size),
            escape(&fig.title)
        );
    }
}

/// The font size, at most `size_px` and at least 8 px, at which `text`
/// fits in `room_px`.
fn fit(text: &str, size_px: f64, room_px: f64) -> f64 {
    let at_one_px = text_width(text, 1.0);
    if at_one_px <= 0.0 { size_px } else { size_px.min(room_px / at_one_px).max(8.0) }
}

/// A tick label with the typographic minus sign (U+2212) for `-`.
fn typeset_minus(label: &str) -> String {
    label.replace('-', "\u{2212}")
}

fn legend(s: &mut String, fig: &Figure, l: &Layout) {
    let Some((x, y)) = l.legend_at else { return };
    let (lw, lh) = l.legend_size;
    let _ = writeln!(s, r#"<g font-size="{}">"#, num(LEGEND_PX));
    let _ = writeln!(
        s,
        r##"<rect x="{}" y="{}" width="{}" height="{}" rx="3" fill="#ffffff" fill-opacity="0.92" stroke="#999999" stroke-width="1"/>"##,
        num(x),
        num(y),
        num(lw),
        num(lh)
    );
    for (i, entry) in fig.legend.iter().enumerate() {
        let (row, col) = (i / l.legend_cols, i % l.legend_cols);
        let cy = y + 4.0 + (row as f64 + 0.5) * LEGEND_ROW_PX;
        let k0 = x + 10.0 + col as f64 * l.entry_w;
        let k1 = k0 + LEGEND_KEY_PX;
        match &entry.key {
            LegendKey::Line(style) => {
                let _ = writeln!(
                    s,
                    r#"<line x1="{}" y1="{y}" x2="{}" y2="{y}" {}/>"#,
                    num(k0),
                    num(k1),
                    stroke_attrs(style),
                    y = num(cy)
                );
            }
            LegendKey::Marker { color, radius_px } => {
                let _ = writeln!(
                    s,
                    r##"<circle cx="{}" cy="{}" r="{}" fill="{}" stroke="#ffffff" stroke-width="0.8"/>"##,
                    num(0.5 * (k0 + k1)),
                    num(cy),
                    num(radius_px.min(0.45 * LEGEND_ROW_PX)),
                    escape(color)
                );
            }
            LegendKey::Swatch { fill, opacity } => {
                let _ = writeln!(
                    s,
                    r##"<rect x="{}" y="{}" width="{}" height="13" fill="{}" fill-opacity="{}" stroke="#777777" stroke-width="0.5"/>"##,
                    num(k0 + 4.0),
                    num(cy - 6.5),
                    num(LEGEND_KEY_PX - 8.0),
                    escape(fill),
                    num(*opacity)
                );
            }
        }
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{}" dy="0.35em" fill="#222222">{}</text>"##,
            num(k1 + 8.0),
            num(cy),
            escape(&entry.label)
        );
    }
    let _ = writeln!(s, "</g>");
}
