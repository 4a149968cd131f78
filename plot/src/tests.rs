//! Whole-figure tests: the SVG is well-formed XML (checked with a small tag
//! stack), carries its text escaped, and lays out the paper's kinds of chart.
//! Set `DESIGNER_PLOT_SAMPLES=<dir>` to write the sample figures there.

use super::*;

/// Checks that `svg` is well-formed enough for an XML parser: one root
/// element, balanced and properly nested tags, quoted attributes, no raw
/// `<` or stray `&` in text. Returns the element names in document order.
fn check_xml(svg: &str) -> Result<Vec<String>, String> {
    let mut stack: Vec<String> = Vec::new();
    let mut names = Vec::new();
    let mut roots = 0;
    let mut rest = svg;
    while let Some(open) = rest.find('<') {
        check_text(&rest[..open])?;
        let after = &rest[open + 1..];
        let close = tag_end(after).ok_or_else(|| format!("unterminated tag at {:?}", &after[..after.len().min(40)]))?;
        let tag = &after[..close];
        rest = &after[close + 1..];
        if let Some(decl) = tag.strip_prefix('?') {
            if !decl.ends_with('?') || !names.is_empty() {
                return Err(format!("bad declaration <{tag}>"));
            }
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let top = stack.pop().ok_or_else(|| format!("</{name}> with nothing open"))?;
            if top != name.trim() {
                return Err(format!("</{name}> closes <{top}>"));
            }
            continue;
        }
        let self_closing = tag.ends_with('/');
        let body = tag.trim_end_matches('/');
        let name: String = body.chars().take_while(|c| !c.is_whitespace()).collect();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == ':') {
            return Err(format!("bad element name in <{tag}>"));
        }
        check_attributes(&body[name.len()..])?;
        if stack.is_empty() {
            roots += 1;
        }
        names.push(name.clone());
        if !self_closing {
            stack.push(name);
        }
    }
    check_text(rest)?;
    match (stack.last(), roots) {
        (Some(open), _) => Err(format!("<{open}> never closed")),
        (None, 1) => Ok(names),
        (None, n) => Err(format!("{n} root elements")),
    }
}

/// Index of the `>` ending a tag, skipping quoted attribute values.
fn tag_end(s: &str) -> Option<usize> {
    let mut quote = None;
    for (i, c) in s.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '>') => return Some(i),
            (None, '<') => return None,
            _ => {}
        }
    }
    None
}

/// `name="value"` pairs, each value without `<` and with valid entities.
fn check_attributes(s: &str) -> Result<(), String> {
    let mut rest = s.trim_start();
    while !rest.is_empty() {
        let eq = rest.find('=').ok_or_else(|| format!("attribute without value: {rest:?}"))?;
        let name = &rest[..eq];
        if name.is_empty() || name.contains(char::is_whitespace) {
            return Err(format!("bad attribute name {name:?}"));
        }
        let value = &rest[eq + 1..];
        let q = value.chars().next().filter(|c| *c == '"' || *c == '\'').ok_or("unquoted attribute")?;
        let end = value[1..].find(q).ok_or("unterminated attribute")?;
        check_text(&value[1..=end])?;
        rest = value[end + 2..].trim_start();
    }
    Ok(())
}

fn check_text(s: &str) -> Result<(), String> {
    if s.contains('<') {
        return Err(format!("raw < in {s:?}"));
    }
    for (i, _) in s.match_indices('&') {
        let entity = &s[i..s[i..].find(';').map_or(s.len(), |e| i + e + 1)];
        if !["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"].contains(&entity) {
            return Err(format!("bad entity {entity:?}"));
        }
    }
    Ok(())
}

#[test]
fn plot_xml_checker_catches_mistakes() {
    assert!(check_xml("<a><b/></a>").is_ok());
    assert!(check_xml("<a><b></a></b>").is_err());
    assert!(check_xml("<a>x < y</a>").is_err());
    assert!(check_xml("<a t=\"1 & 2\"/>").is_err());
    assert!(check_xml("<a/><b/>").is_err());
    assert!(check_xml("<a>").is_err());
}

/// A stability chart in the manner of Fig. 1: the (k_p, k_dp) plane of
/// Eq. (6) with m = 1, k = 0, tau = 1, cells numbered by a stand-in count
/// (the number of the lines of Eq. (10) below the cell, capped; the real
/// counts come from the chart module), the lines themselves, the 0s marked.
fn sample_chart() -> Figure {
    let (kp, kdp) = ((-160.0, 20.0), (-60.0, 60.0));
    let mut fig = Figure::new("Stability chart of Eq. (6), τ = 1 s", "k_p", "k_dp", kp, kdp);
    let n = 120;
    let xs: Vec<f64> = (0..=n).map(|i| kp.0 + (kp.1 - kp.0) * i as f64 / n as f64).collect();
    let ys: Vec<f64> = (0..=n).map(|j| kdp.0 + (kdp.1 - kdp.0) * j as f64 / n as f64).collect();
    // Line j of Eq. (10): (-1)^j k_dp = -k_p - j² π².
    let line_j =
        |j: i32, x: f64| (-x - f64::from(j * j) * std::f64::consts::PI.powi(2)) * f64::from((-1i32).pow(j as u32));
    let count = |x: f64, y: f64| -> usize {
        let above: usize =
            (0..5).map(|j| usize::from(if j % 2 == 0 { y > line_j(j, x) } else { y < line_j(j, x) })).sum();
        match above {
            0 => 2,
            a if a % 2 == 1 && y > 0.0 && a < 5 => 0,
            a => a,
        }
    };
    fig.cells(&xs, &ys, |i, j| Some(count_color(count(0.5 * (xs[i] + xs[i + 1]), 0.5 * (ys[j] + ys[j + 1])))));
    for j in 0..5 {
        let pts: Vec<Point> = [kp.0, kp.1].iter().map(|&x| (x, line_j(j, x))).collect();
        fig.line(&pts, &LineStyle::solid("#333333", 1.2), None);
    }
    for (x, y) in [(-15.0, 5.0), (-60.0, 20.0), (-120.0, 30.0), (-100.0, -40.0), (0.0, 30.0)] {
        let c = count(x, y);
        fig.text(x, y, &c.to_string(), 16.0, &count_text_color(c));
    }
    fig.legend_swatch(&count_color(0), "0 unstable roots");
    fig.legend_swatch(&count_color(1), "1");
    fig.legend_swatch(&count_color(2), "2");
    fig.legend_swatch(&count_color(4), "4");
    fig
}

/// Fig. 5: the inequalities (64) and the paper's choice of K_dp.
fn sample_region() -> Figure {
    let mut fig =
        Figure::new("Stability region of Eq. (64)", "k_dp1", "k_dp2", (-40.0, 40.0), (-40.0, 40.0)).size(640, 560);
    let eq64 = [HalfPlane::new(0.0, 5.26, 1.29), HalfPlane::new(0.0, -1.42, -1.34)];
    fig.half_plane(&eq64[0], "#56B4E9", 0.25, Some("5.26 k_dp1 + 1.29 k_dp2 > 0"));
    fig.half_plane(&eq64[1], "#E69F00", 0.25, Some("−1.42 k_dp1 − 1.34 k_dp2 > 0"));
    fig.region(&eq64, "#009E73", 0.45, Some("both: stable"));
    for h in &eq64 {
        fig.boundary(h, &LineStyle::solid("#333333", 1.5), None);
    }
    fig.markers(&[(13.4, -22.5)], "#D55E00", 5.0, Some("K_dp = [13.4, −22.5]"));
    fig
}

/// Fig. 6-like loci: lines with a NaN gap, a dashed one, values off scale.
fn sample_loci() -> Figure {
    let mut fig = Figure::new(
        "Locus of the dominant root's real part <Re s>",
        "τ (s)",
        "max Re s (1/s)",
        (0.0, 0.2),
        (-3.0, 1.0),
    );
    let taus: Vec<f64> = (0..=200).map(|i| 0.2 * f64::from(i) / 200.0).collect();
    for (i, gain) in [0.5, 1.0, 2.0].iter().enumerate() {
        let pts: Vec<Point> = taus
            .iter()
            .map(|&t| {
                (
                    t,
                    if (0.09..0.1).contains(&t) && i == 0 {
                        f64::NAN
                    } else {
                        -gain * 25.0 * t + 40.0 * gain * t * t + 0.2 * f64::from(i as u32) - 0.5
                    },
                )
            })
            .collect();
        let style = LineStyle { color: series_color(i), width_px: 2.0, dashed: i == 2 };
        fig.line(&pts, &style, Some(&format!("K_dp × {gain} & friends")));
    }
    fig
}

fn check_sample(name: &str, fig: &Figure) -> String {
    let svg = fig.to_svg();
    let names = match check_xml(&svg) {
        Ok(names) => names,
        Err(e) => panic!("{name}: {e}"),
    };
    assert_eq!(names.first().map(String::as_str), Some("svg"), "{name}");
    assert!(svg.contains(r#"xmlns="http://www.w3.org/2000/svg""#) && svg.contains(r#"version="1.1""#));
    assert!(svg.contains(r#"<clipPath id="plot-area">"#) && svg.contains(r#"clip-path="url(#plot-area)""#));
    if let Some(dir) = std::env::var_os("DESIGNER_PLOT_SAMPLES") {
        let path = std::path::Path::new(&dir).join(format!("{name}.svg"));
        if let Err(e) = std::fs::write(&path, &svg) {
            panic!("writing {}: {e}", path.display());
        }
    }
    svg
}

#[test]
fn plot_sample_figures_are_well_formed() {
    let chart = check_sample("chart", &sample_chart());
    assert!(chart.contains(&count_color(0)) && chart.contains("τ = 1 s"));
    let region = check_sample("region", &sample_region());
    assert!(region.contains("<polygon") && region.contains("−1.42"));
    let loci = check_sample("loci", &sample_loci());
    // Text is escaped: the title's <Re s> and the labels' &.
    assert!(loci.contains("&lt;Re s&gt;") && loci.contains("&amp; friends"));
    // The NaN gap splits the first curve: four polylines for three curves.
    assert_eq!(loci.matches("<polyline").count(), 4);
    assert!(loci.contains("stroke-dasharray"));
    let small = check_sample("loci-small", &sample_loci().size(360, 260));
    assert!(small.contains(r#"width="360""#));
    let empty = check_sample("empty", &Figure::new("", "", "", (0.0, 0.0), (f64::NAN, 1.0)));
    assert!(!empty.contains("<polyline"));
}

#[test]
fn plot_legend_avoids_data() {
    // A curve through the top right: the legend goes to another corner.
    let mut fig = Figure::new("t", "x", "y", (0.0, 1.0), (0.0, 1.0));
    fig.line(&[(0.5, 0.5), (1.0, 1.0)], &LineStyle::solid("black", 1.0), Some("diagonal"));
    let svg = fig.to_svg();
    let legend_x = legend_box_x(&svg);
    let frame_mid = 0.5 * (Scale::new((0.0, 1.0), (0.0, 800.0)).to_px(1.0));
    assert!(legend_x < frame_mid, "legend at x = {legend_x}, over the curve");
    // Data in every corner: the legend moves outside, right of the frame.
    let mut full = Figure::new("t", "x", "y", (0.0, 1.0), (0.0, 1.0));
    full.polygon(&Bounds::new((0.0, 1.0), (0.0, 1.0)).corners(), "#cccccc", 1.0, Some("all"));
    let svg = full.to_svg();
    let frame_right = frame_right_edge(&svg);
    assert!(legend_box_x(&svg) > frame_right, "legend inside a full plot");
}

/// x of the legend's box (the rounded rectangle).
fn legend_box_x(svg: &str) -> f64 {
    attr_after(svg, r#"rx="3""#, "x=\"")
}

/// Right edge of the plot frame (the unfilled rectangle).
fn frame_right_edge(svg: &str) -> f64 {
    let x = attr_after(svg, "<defs><clipPath", "x=\"");
    let w = attr_after(svg, "<defs><clipPath", "width=\"");
    x + w
}

/// The number after `key` in the tag containing (or following) `marker`.
fn attr_after(svg: &str, marker: &str, key: &str) -> f64 {
    let at = svg.find(marker).map_or(0, |i| svg[..=i].rfind('<').unwrap_or(i));
    let tail = &svg[at..];
    let start = tail.find(key).map_or(0, |i| i + key.len());
    tail[start..].split('"').next().and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
}

/// The module's doc example (doctests are run separately).
#[test]
fn plot_doc_example() {
    let mut fig = Figure::new("Fig. 5", "k_dp1", "k_dp2", (-30.0, 30.0), (-30.0, 30.0));
    let eq64 = [HalfPlane::new(0.0, 5.26, 1.29), HalfPlane::new(0.0, -1.42, -1.34)];
    fig.region(&eq64, "#9fd89f", 1.0, Some("stable"));
    for h in &eq64 {
        fig.boundary(h, &LineStyle::solid("#333333", 1.5), None);
    }
    fig.markers(&[(13.4, -22.5)], "#D55E00", 4.0, Some("K_dp = [13.4, -22.5]"));
    let svg = fig.to_svg();
    assert!(svg.starts_with("<?xml") && svg.contains("stable"));
    assert!(check_xml(&svg).is_ok());
}

#[test]
fn plot_cells_skip_none_and_clip_to_the_axes() {
    let mut fig = Figure::new("", "", "", (0.0, 1.0), (0.0, 1.0));
    // 4 x 2 cells: the third column half outside the axes, the fourth
    // wholly; (1, 0) unfilled.
    let xs = [0.0, 0.5, 0.75, 1.5, 2.0];
    fig.cells(&xs, &[0.0, 0.5, 1.0], |i, j| (i != 1 || j != 0).then(|| count_color(i + j)));
    let svg = fig.to_svg();
    let group = svg.split(r#"<g shape-rendering="crispEdges">"#).nth(1).unwrap_or("");
    let rects: Vec<&str> = group.split("</g>").next().unwrap_or("").split("<rect").skip(1).collect();
    assert_eq!(rects.len(), 5);
    // The half-outside column ends at the frame's right edge.
    let right = rects.iter().map(|r| attr_after(r, "", "x=\"") + attr_after(r, "", "width=\"")).fold(0.0, f64::max);
    assert!((right - frame_right_edge(&svg)).abs() < 0.02, "{right}");
}

/// A log-log figure: decade ticks labelled with the quantity, thinned to
/// fit, and the data placed by its logarithm.
#[test]
fn decade_axes_label_whole_decades() {
    assert_eq!(
        axis_ticks(AxisKind::Decades, -12.3, -5.0, 11),
        (vec![-12.0, -11.0, -10.0, -9.0, -8.0, -7.0, -6.0, -5.0], 1.0)
    );
    assert_eq!(axis_ticks(AxisKind::Decades, -12.0, 0.0, 5).0, vec![-12.0, -9.0, -6.0, -3.0, 0.0]);
    assert_eq!(axis_label(AxisKind::Decades, -9.0, 1.0), "1e-9");
    assert_eq!(axis_label(AxisKind::Decades, 2.0, 1.0), "100");
    let mut fig = Figure::new("rms", "noise power", "rms", (-12.0, -6.0), (-5.0, -1.0))
        .axes(AxisKind::Decades, AxisKind::Decades);
    fig.line(&[(-12.0, -4.5), (-6.0, -1.5)], &LineStyle::solid("#000000", 1.0), Some("sqrt(P)"));
    let svg = fig.to_svg();
    check_xml(&svg).unwrap();
    assert!(svg.contains(">1e\u{2212}12<") && svg.contains(">1e\u{2212}1<"), "decade labels missing");
}
