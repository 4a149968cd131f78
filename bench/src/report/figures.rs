//! The figures: per timing with several noise levels, RMS against noise
//! power (log-log) per coordinate and input, measured (mean and 95%
//! interval) over the prediction (dashed); θ1 against the miss probability
//! (the crossover) and against the timing scale; the loop latency of every
//! run.

use plot::{AxisKind, Figure, LegendPosition, LineStyle, series_color};

use super::{Inputs, coordinate_names};
use crate::analysis::Cell;
use crate::stats::Estimate;
use crate::study::Timing;

/// The figure files, in the order the report shows them.
pub(super) fn names(inputs: &Inputs) -> Vec<String> {
    all(inputs).into_iter().map(|(n, _)| n).collect()
}

/// A series' points: `(x, measured, predicted)`, x already on the axis.
type Points = Vec<(f64, Option<Estimate>, Option<f64>)>;

/// Every figure as `(file name, SVG)`.
pub(super) fn all(inputs: &Inputs) -> Vec<(String, String)> {
    let s = inputs.study;
    let mut out = Vec::new();
    let names = coordinate_names(inputs.results);
    let log = |v: f64| if v > 0.0 { v.log10() } else { f64::NAN };
    for (i, e) in s.experiments.iter().enumerate().filter(|(_, e)| e.levels.len() > 1) {
        for (j, name) in names.iter().enumerate() {
            let series = |k: usize| -> Points {
                e.levels
                    .iter()
                    .filter_map(|&l| inputs.analysis.cell(i, l, k))
                    .map(|c| (log(c.level), c.position_rms.get(j).copied(), prediction(c).0.get(j).copied()))
                    .collect()
            };
            let title = format!(
                "RMS of {name} against sensor noise power, {} (mean, 95% CI; dashed: prediction)",
                e.timing.label()
            );
            out.push((
                format!("rms-{name}-{}.svg", e.timing.id()),
                figure(
                    inputs,
                    &title,
                    "noise power P, rad² s",
                    &format!("RMS of {name}, rad"),
                    AxisKind::Decades,
                    &series,
                ),
            ));
        }
    }
    let misses: Vec<(usize, f64)> = s
        .experiments
        .iter()
        .enumerate()
        .filter_map(|(i, e)| if let Timing::Misses { probability } = e.timing { Some((i, probability)) } else { None })
        .filter(|(_, p)| *p > 0.0)
        .collect();
    if misses.len() > 1 {
        let series = |k: usize| -> Points {
            misses
                .iter()
                .filter_map(|&(i, p)| {
                    inputs.analysis.cells.iter().find(|c| c.experiment == i && c.contender == k).map(|c| {
                        (
                            log(p),
                            c.position_rms.first().copied(),
                            c.predicted.as_ref().and_then(|p| p.0.first().copied()),
                        )
                    })
                })
                .collect()
        };
        let name = names.first().map_or("q1", String::as_str);
        let title = format!(
            "RMS of {name} against the probability of a missed command (lockstep; dashed: jump-linear prediction)"
        );
        out.push((
            "crossover.svg".into(),
            figure(inputs, &title, "miss probability p", &format!("RMS of {name}, rad"), AxisKind::Decades, &series),
        ));
    }
    let scales: Vec<(usize, f64)> = s
        .experiments
        .iter()
        .enumerate()
        .filter_map(|(i, e)| match &e.timing {
            Timing::Model { scale, without } if without.is_empty() => Some((i, *scale)),
            Timing::Ideal => Some((i, 0.0)),
            _ => None,
        })
        .collect();
    if scales.len() > 2 {
        let level = s.experiments[scales.iter().find(|(_, x)| *x > 0.0).map_or(scales[0].0, |v| v.0)].levels[0];
        let series = |k: usize| -> Points {
            scales
                .iter()
                .filter_map(|&(i, x)| {
                    inputs
                        .analysis
                        .cell(i, level, k)
                        .map(|c| (x, c.position_rms.first().copied(), prediction(c).0.first().copied()))
                })
                .collect()
        };
        let name = names.first().map_or("q1", String::as_str);
        let title = format!(
            "RMS of {name} against the timing scale (× this machine's timing, P = {level:e}; dashed: prediction)"
        );
        out.push((
            "timing-scale.svg".into(),
            figure(inputs, &title, "timing scale", &format!("RMS of {name}, rad"), AxisKind::Linear, &series),
        ));
    }
    if !inputs.results.is_empty() {
        out.push(("latency.svg".into(), latency_figure(inputs)));
    }
    out
}

/// The cell's prediction for its timing, or for ideal timing.
fn prediction(c: &Cell) -> (Vec<f64>, Vec<f64>) {
    c.predicted.clone().unwrap_or_else(|| c.ideal.clone())
}

fn figure(
    inputs: &Inputs,
    title: &str,
    x_label: &str,
    y_label: &str,
    x_axis: AxisKind,
    series: &dyn Fn(usize) -> Points,
) -> String {
    let log = |v: f64| if v > 0.0 { v.log10() } else { f64::NAN };
    let all: Vec<Points> = (0..inputs.study.contenders.len()).map(series).collect();
    let xs: Vec<f64> = all.iter().flatten().map(|p| p.0).filter(|v| v.is_finite()).collect();
    let ys: Vec<f64> = all
        .iter()
        .flatten()
        .flat_map(|(_, m, p)| [m.map(|e| e.interval().0), m.map(|e| e.interval().1), *p].into_iter().flatten())
        .map(log)
        .filter(|v| v.is_finite())
        .collect();
    let range = |v: &[f64], pad: f64| {
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        if lo.is_finite() { (lo - pad, hi + pad) } else { (0.0, 1.0) }
    };
    let (mut y0, mut y1) = range(&ys, 0.25);
    (y0, y1) = (y0.floor(), y1.ceil());
    let mut fig = Figure::new(title, x_label, y_label, range(&xs, 0.25), (y0, y1))
        .axes(x_axis, AxisKind::Decades)
        .size(960, 640)
        .legend(LegendPosition::TopLeft);
    let n = all.len();
    for (k, points) in all.iter().enumerate() {
        let color = series_color(k);
        let shift = (k as f64 - (n as f64 - 1.0) / 2.0) * 0.03;
        let predicted: Vec<(f64, f64)> = points.iter().filter_map(|(x, _, p)| p.map(|p| (*x, log(p)))).collect();
        fig.line(&predicted, &LineStyle::dashed(&color, 1.2), None);
        let mut means = Vec::new();
        for (x, m, _) in points {
            if let Some(e) = m {
                let (lo, hi) = e.interval();
                if e.half_width.is_finite() {
                    fig.line(
                        &[(x + shift, log(lo.max(e.mean * 1e-3))), (x + shift, log(hi))],
                        &LineStyle::solid(&color, 1.5),
                        None,
                    );
                }
                means.push((x + shift, log(e.mean)));
            }
        }
        fig.markers(&means, &color, 4.0, Some(&inputs.study.contenders[k].label));
    }
    fig.to_svg()
}

fn latency_figure(inputs: &Inputs) -> String {
    let log = |v: f64| v.max(1.0).log10();
    let walls: Vec<&crate::analysis::RunResult> = inputs
        .results
        .iter()
        .filter(|r| inputs.study.experiments[r.planned.experiment].timing == Timing::Wall)
        .collect();
    let ys: Vec<f64> = walls
        .iter()
        .flat_map(|r| [r.summary.timing.loop_latency.p50_us, r.summary.timing.loop_latency.p99_us])
        .map(log)
        .collect();
    let (lo, hi) = ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| (a.min(y), b.max(y)));
    let (lo, hi) = if lo.is_finite() { (lo.floor(), hi.ceil()) } else { (0.0, 3.0) };
    let runs = walls.len() as f64;
    let mut fig = Figure::new(
        "Loop latency of every wall-clock run: p99 (large), p50 (small)",
        "run (in the order run)",
        "latency, µs",
        (0.0, runs + 1.0),
        (lo, hi),
    )
    .axes(AxisKind::Linear, AxisKind::Decades)
    .size(900, 500)
    .legend(LegendPosition::Outside);
    for (k, contender) in inputs.study.contenders.iter().enumerate() {
        let color = series_color(k);
        let points = |f: &dyn Fn(&plant_proc::stats::Percentiles) -> f64| -> Vec<(f64, f64)> {
            walls
                .iter()
                .enumerate()
                .filter(|(_, r)| r.planned.contender == k)
                .map(|(i, r)| ((i + 1) as f64, log(f(&r.summary.timing.loop_latency))))
                .collect()
        };
        fig.markers(&points(&|p| p.p99_us), &color, 3.5, Some(&contender.label));
        fig.markers(&points(&|p| p.p50_us), &color, 1.8, None);
    }
    fig.to_svg()
}
