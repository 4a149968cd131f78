//! The figures: RMS against noise power (log-log) per coordinate and input,
//! measured (mean and 95% interval) over the linearized prediction
//! (dashed), and the loop latency of every run.

use designer::plot::{AxisKind, Figure, LegendPosition, LineStyle, series_color};

use super::{Inputs, coordinate_names};
use crate::analysis::Cell;
use crate::stats::Estimate;

/// The figure files, in the order the report shows them.
pub(super) fn names(inputs: &Inputs) -> Vec<String> {
    all(inputs).into_iter().map(|(n, _)| n).collect()
}

/// Every figure as `(file name, SVG)`.
pub(super) fn all(inputs: &Inputs) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let names = coordinate_names(inputs.results);
    for (i, name) in names.iter().enumerate() {
        let pick = move |c: &Cell| (c.position_rms.get(i).copied(), c.predicted_position_rms.get(i).copied());
        out.push((format!("rms-{name}.svg"), rms_figure(inputs, name, "rad", &pick)));
    }
    let inputs_n = inputs.results.first().map_or(0, |r| r.summary.outcome.input_rms.len());
    for j in 0..inputs_n {
        let pick = move |c: &Cell| (c.input_rms.get(j).copied(), c.predicted_input_rms.get(j).copied());
        out.push((format!("rms-u{j}.svg"), rms_figure(inputs, &format!("input u{j}"), "plant units", &pick)));
    }
    if !inputs.results.is_empty() {
        out.push(("latency.svg".into(), latency_figure(inputs)));
    }
    out
}

type Pick<'a> = dyn Fn(&Cell) -> (Option<Estimate>, Option<f64>) + 'a;

fn rms_figure(inputs: &Inputs, quantity: &str, unit: &str, pick: &Pick) -> String {
    let cells = &inputs.analysis.cells;
    let log = |v: f64| if v > 0.0 { v.log10() } else { f64::NAN };
    let xs: Vec<f64> = inputs.study.levels.iter().map(|&l| log(l)).collect();
    let ys: Vec<f64> = cells
        .iter()
        .flat_map(|c| {
            let (m, p) = pick(c);
            [m.map(|e| e.interval().0), m.map(|e| e.interval().1), p].into_iter().flatten()
        })
        .map(log)
        .filter(|v| v.is_finite())
        .collect();
    let range = |v: &[f64]| {
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        (lo.floor() - 0.25, hi.ceil() + 0.25)
    };
    let title = format!("RMS of {quantity} against sensor noise power (mean, 95% CI; dashed: linear prediction)");
    let mut fig =
        Figure::new(&title, "noise power P, rad² s", &format!("RMS of {quantity}, {unit}"), range(&xs), range(&ys))
            .axes(AxisKind::Decades, AxisKind::Decades)
            .size(900, 620)
            .legend(LegendPosition::TopLeft);
    let n = inputs.study.contenders.len();
    for (k, contender) in inputs.study.contenders.iter().enumerate() {
        let color = series_color(k);
        // Contenders side by side within a level, a twentieth of a decade apart.
        let shift = (k as f64 - (n as f64 - 1.0) / 2.0) * 0.05;
        let mine: Vec<&Cell> = cells.iter().filter(|c| c.contender == k).collect();
        let predicted: Vec<(f64, f64)> =
            mine.iter().filter_map(|c| pick(c).1.map(|p| (log(c.level), log(p)))).collect();
        fig.line(&predicted, &LineStyle::dashed(&color, 1.2), None);
        let mut means = Vec::new();
        for c in &mine {
            if let Some(e) = pick(c).0 {
                let x = log(c.level) + shift;
                let (lo, hi) = e.interval();
                if e.half_width.is_finite() {
                    fig.line(&[(x, log(lo.max(e.mean * 1e-3))), (x, log(hi))], &LineStyle::solid(&color, 1.5), None);
                }
                means.push((x, log(e.mean)));
            }
        }
        fig.markers(&means, &color, 4.0, Some(&contender.label));
        // Where every run was lost there is no RMS to plot: say so, in its colour.
        let top = fig.bounds().y1 - 0.15 - 0.12 * k as f64;
        for c in mine.iter().filter(|c| c.runs > 0 && c.lost == c.runs) {
            fig.text(log(c.level) + shift, top, "lost", 12.0, &color);
        }
    }
    fig.to_svg()
}

fn latency_figure(inputs: &Inputs) -> String {
    let log = |v: f64| v.max(1.0).log10();
    let ys: Vec<f64> = inputs
        .results
        .iter()
        .flat_map(|r| [r.summary.timing.loop_latency.p50_us, r.summary.timing.loop_latency.p99_us])
        .map(log)
        .collect();
    let (lo, hi) = ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| (a.min(y), b.max(y)));
    let title = format!("Loop latency of every run ({} mode): p99 (large), p50 (small)", inputs.study.mode);
    let runs = inputs.results.len() as f64;
    let mut fig =
        Figure::new(&title, "run (in the order run)", "latency, µs", (0.0, runs + 1.0), (lo.floor(), hi.ceil()))
            .axes(AxisKind::Linear, AxisKind::Decades)
            .size(900, 500)
            .legend(LegendPosition::Outside);
    for (k, contender) in inputs.study.contenders.iter().enumerate() {
        let color = series_color(k);
        let points = |f: &dyn Fn(&plant_proc::stats::Percentiles) -> f64| -> Vec<(f64, f64)> {
            inputs
                .results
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
