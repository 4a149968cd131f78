//! Drawing of a [`StabilityChart`] as the paper's Fig. 1: zones filled by
//! their number of unstable roots, each labelled with it, and the crossing
//! lines of Eq. (10).

use crate::chart::StabilityChart;
use plot::{Figure, LineStyle, count_color, count_text_color};

/// The chart as SVG; `mark` is an optional `(kp, kdp)` to show (a design).
pub fn chart_svg(chart: &StabilityChart, mark: Option<(f64, f64)>) -> String {
    let edges = |v: &[f64]| -> Vec<f64> {
        let h = if v.len() > 1 { v[1] - v[0] } else { 1.0 };
        let mut e: Vec<f64> = v.iter().map(|x| x - h / 2.0).collect();
        e.push(v[v.len() - 1] + h / 2.0);
        e
    };
    let (xe, ye) = (edges(&chart.kp), edges(&chart.kdp));
    let title = format!(
        "Stability chart of m s² + c s + (k − kp) − kdp e^(−sτ) (m = {}, c = {}, k = {}, τ = {} s)",
        chart.mass, chart.damping, chart.stiffness, chart.tau
    );
    let mut fig = Figure::new(&title, "kp", "kdp", (xe[0], xe[xe.len() - 1]), (ye[0], ye[ye.len() - 1])).size(900, 700);
    fig.cells(&xe, &ye, |i, j| Some(count_color(chart.counts[i][j])));
    for line in &chart.lines {
        fig.line(&line.points, &LineStyle::solid("#222222", 1.2), None);
    }
    for zone in zones(&chart.counts) {
        if zone.cells * 400 >= chart.kp.len() * chart.kdp.len() {
            let (i, j) = zone.label_cell;
            let n = zone.count;
            fig.text(chart.kp[i], chart.kdp[j], &n.to_string(), 16.0, &count_text_color(n));
        }
    }
    for n in 0..=3 {
        let label =
            if n == 0 { "0 roots with Re ≥ 0 (stable)".to_owned() } else { format!("{n} roots with Re ≥ 0") };
        fig.legend_swatch(&count_color(n), &label);
    }
    fig.legend_swatch(&count_color(4), "4 or more");
    if let Some(p) = mark {
        fig.markers(&[p], "#D55E00", 5.0, Some(&format!("design (kp, kdp) = ({:.4}, {:.4})", p.0, p.1)));
    }
    fig.to_svg()
}

/// A connected zone of equal root count on the grid.
pub(crate) struct Zone {
    pub count: usize,
    pub cells: usize,
    pub label_cell: (usize, usize),
}

/// Connected zones of equal count (4-neighbour flood fill), each with the
/// cell of the zone nearest its centroid.
pub(crate) fn zones(counts: &[Vec<usize>]) -> Vec<Zone> {
    let (nx, ny) = (counts.len(), counts.first().map_or(0, Vec::len));
    let mut seen = vec![vec![false; ny]; nx];
    let mut out = Vec::new();
    for i0 in 0..nx {
        for j0 in 0..ny {
            if seen[i0][j0] {
                continue;
            }
            let count = counts[i0][j0];
            let (mut stack, mut cells) = (vec![(i0, j0)], Vec::new());
            seen[i0][j0] = true;
            while let Some((i, j)) = stack.pop() {
                cells.push((i, j));
                let mut visit = |a: usize, b: usize| {
                    if !seen[a][b] && counts[a][b] == count {
                        seen[a][b] = true;
                        stack.push((a, b));
                    }
                };
                if i > 0 {
                    visit(i - 1, j)
                }
                if i + 1 < nx {
                    visit(i + 1, j)
                }
                if j > 0 {
                    visit(i, j - 1)
                }
                if j + 1 < ny {
                    visit(i, j + 1)
                }
            }
            let n = cells.len() as f64;
            let ci = cells.iter().map(|c| c.0 as f64).sum::<f64>() / n;
            let cj = cells.iter().map(|c| c.1 as f64).sum::<f64>() / n;
            let dist = |c: &&(usize, usize)| (c.0 as f64 - ci).powi(2) + (c.1 as f64 - cj).powi(2);
            let label_cell = *cells.iter().min_by(|a, b| dist(a).total_cmp(&dist(b))).unwrap_or(&(i0, j0));
            out.push(Zone { count, cells: cells.len(), label_cell });
        }
    }
    out
}
