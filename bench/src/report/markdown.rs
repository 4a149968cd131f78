//! `report.md`: the verdict per noise level first, then the figures behind
//! it, and how to reproduce any run.

use std::fmt::Write;

use super::{Inputs, coordinate_names, sci};
use crate::analysis::{Cell, ranking_changes};
use crate::stats::Estimate;

pub(super) fn report(inputs: &Inputs) -> String {
    let s = inputs.study;
    let mut md = String::new();
    let _ = writeln!(md, "# Sensor-noise robustness: PDP against LQR (Liu & Hu 2008, Fig. 8), measured\n");
    let _ = writeln!(
        md,
        "Plant `{}`, {} mode at {} Hz, {} s per run from rest at q = {:?}; RMS over the steady-state window {} s to {} s. \
         Runs done: {} of {}.\n",
        s.plant.display(),
        s.mode,
        s.rate_hz,
        s.duration_s,
        s.initial,
        s.window_start_s,
        s.duration_s,
        inputs.results.len(),
        inputs.planned
    );
    let _ = writeln!(
        md,
        "**Noise.** Band-limited white noise on every measured angle, of power P (the height of its spectral density, \
         rad² s): independent Gaussian samples of variance P / Ts held for Ts = one tick ({} s), so σ = sqrt(P / Ts) \
         per sample. Velocity sensors get power {} × P. Each seed gives one noise sequence, which every controller of \
         that seed sees, so the comparison is paired.\n",
        1.0 / s.rate_hz,
        s.velocity_power_ratio
    );
    verdict(&mut md, inputs);
    cells_table(&mut md, inputs);
    timing_table(&mut md, inputs);
    let _ = writeln!(md, "## Figures\n");
    for name in super::figures::names(inputs) {
        let _ = writeln!(md, "![{name}]({name})\n");
    }
    if !inputs.recordings.is_empty() {
        let _ = writeln!(md, "## Recordings for Rerun (Fig. 7-8 style)\n");
        for (what, path) in inputs.recordings {
            let _ = writeln!(md, "- {what}: `rerun {}`", path.display());
        }
        let _ = writeln!(md);
    }
    reproduce(&mut md, inputs);
    md
}

fn estimate(e: Option<&Estimate>) -> String {
    match e {
        Some(e) if e.half_width.is_finite() => format!("{} ± {}", sci(e.mean), sci(e.half_width)),
        Some(e) => format!("{} (one run)", sci(e.mean)),
        None => "—".into(),
    }
}

fn verdict(md: &mut String, inputs: &Inputs) {
    let s = inputs.study;
    let label = |i: usize| s.contenders[i].label.as_str();
    let _ = writeln!(md, "## Verdict: which controller holds the angles closest, per noise level\n");
    let _ = writeln!(
        md,
        "The measure is the RMS of the angle vector, sqrt(Σ rms(θ_i)²), mean ± 95% confidence half-width over the \
         seeds (Student t). Each controller after the leader carries its factor over the leader, paired seed by seed \
         (both saw the same noise): the geometric mean of the per-seed ratios and its 95% interval. \"Not separable\" \
         means that interval includes 1. A controller that lost a run (the pendulum passed {} rad, or the run did \
         not complete) ranks below every one that held.\n",
        crate::analysis::FALLEN_RAD
    );
    let _ = writeln!(md, "| noise power P | ranking, most robust first (combined angle RMS, rad) | verdict |");
    let _ = writeln!(md, "|---|---|---|");
    for r in &inputs.analysis.rankings {
        let cell = |i: usize| find(inputs, r.level, i);
        let order: Vec<String> = r
            .order
            .iter()
            .zip(&r.log_ratio_to_leader)
            .map(|(&i, ratio)| {
                let c = cell(i);
                let lost = if c.lost > 0 { format!(", lost {} of {}", c.lost, c.runs) } else { String::new() };
                let factor = ratio.map_or(String::new(), |e| {
                    let (lo, hi) = e.interval();
                    format!(" (×{:.2}, {:.2} to {:.2})", e.mean.exp(), lo.exp(), hi.exp())
                });
                format!("{}: {}{factor}{lost}", label(i), estimate(c.combined_rms.as_ref()))
            })
            .collect();
        let best = r.order[0];
        let verdict = if cell(best).runs == 0 {
            "no runs yet".to_string()
        } else if r.tied_with_best.is_empty() {
            format!("**{}** is the most robust", label(best))
        } else {
            let ties: Vec<&str> = r.tied_with_best.iter().map(|&i| label(i)).collect();
            format!("**{}** leads; not separable from {}", label(best), ties.join(", "))
        };
        let _ = writeln!(md, "| {:e} | {} | {verdict} |", r.level, order.join("; "));
    }
    let changes = ranking_changes(&inputs.analysis.rankings);
    let _ = writeln!(md);
    if changes.is_empty() {
        let lead = inputs.analysis.rankings.first().map_or("—", |r| label(r.order[0]));
        let _ = writeln!(md, "The leader is the same at every level: {lead}.\n");
    } else {
        for (level, a, b) in changes {
            let _ = writeln!(
                md,
                "**The ranking changes at P = {level:e}**: the leader was {} below, {} from here.\n",
                label(a),
                label(b)
            );
        }
    }
    for w in inputs.analysis.rankings.windows(2).filter(|w| w[0].order != w[1].order) {
        let names = |order: &[usize]| order.iter().map(|&i| label(i)).collect::<Vec<_>>().join(" > ");
        let _ = writeln!(
            md,
            "The order changes at P = {:e}: {} below, {} from here (a swap inside overlapping intervals is not a finding).\n",
            w[1].level,
            names(&w[0].order),
            names(&w[1].order)
        );
    }
}

fn find<'a>(inputs: &'a Inputs, level: f64, contender: usize) -> &'a Cell {
    inputs
        .analysis
        .cells
        .iter()
        .find(|c| c.level == level && c.contender == contender)
        .expect("a cell per level and contender")
}

fn cells_table(md: &mut String, inputs: &Inputs) {
    let names = coordinate_names(inputs.results);
    let _ = writeln!(md, "## Measured RMS beside the linearized prediction\n");
    let _ = writeln!(
        md,
        "Prediction: the steady-state covariance of the linearized sampled loop from the frequency integral \
         (1/2π)∫ H S Hᴴ dω (`pdp-design noise`; exact to about 1e-4 against the discrete-time model). Ratio = \
         measured mean / prediction; at low noise it should be 1 within the interval (nonlinearity and timing \
         move it at high noise and on the wall clock).\n"
    );
    let mut header = vec!["P".to_string(), "controller".into()];
    for n in names.iter().map(String::as_str).chain(["u"]) {
        header.extend([format!("{n} rms"), "predicted".into(), "ratio".into()]);
    }
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
    for c in &inputs.analysis.cells {
        let mut row = vec![format!("{:e}", c.level), inputs.study.contenders[c.contender].label.clone()];
        let measured = c.position_rms.iter().chain(c.input_rms.iter().take(1));
        let predicted = c.predicted_position_rms.iter().chain(c.predicted_input_rms.iter().take(1));
        if c.position_rms.is_empty() {
            row.push(if c.lost > 0 { format!("lost {} of {}", c.lost, c.runs) } else { "no runs yet".into() });
        }
        for (m, p) in measured.zip(predicted) {
            row.extend([estimate(Some(m)), sci(*p), format!("{:.3}", m.mean / p)]);
        }
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
    let _ = writeln!(md);
}

fn timing_table(md: &mut String, inputs: &Inputs) {
    let _ = writeln!(md, "## Timing per controller and level (medians over runs; every run is in results.csv)\n");
    let _ =
        writeln!(md, "| P | controller | runs | loop latency p50, µs | p99, µs | deadline misses (median, total) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for c in &inputs.analysis.cells {
        let _ = writeln!(
            md,
            "| {:e} | {} | {} | {:.1} | {:.1} | {}, {} | {} |",
            c.level,
            inputs.study.contenders[c.contender].label,
            c.runs,
            c.latency_p50_us,
            c.latency_p99_us,
            c.misses_median,
            c.misses_total,
            c.watchdog_trips
        );
    }
    let _ = writeln!(md);
}

fn reproduce(md: &mut String, inputs: &Inputs) {
    let s = inputs.study;
    let seeds: Vec<String> = s.seeds.iter().map(u64::to_string).collect();
    let _ = writeln!(md, "## Reproducing a run\n");
    let _ = writeln!(
        md,
        "Seeds: {}. Noise levels: {}.",
        seeds.join(", "),
        s.levels.iter().map(|l| format!("{l:e}")).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(md, "Any run, deterministically (lockstep), for controller C, level P and seed N:\n");
    let initial: Vec<String> = s.initial.iter().map(|v| v.to_string()).collect();
    let _ = writeln!(
        md,
        "```sh\nscripts/run-stack.sh --mode lockstep --plant {} --controller C --velocity sensor|difference \\\n    \
         --rate {} --duration {} --window-start {} --initial {} \\\n    \
         --noise-power P --velocity-noise-power {}P --seed N --summary run.json\n```\n",
        s.plant.display(),
        s.rate_hz,
        s.duration_s,
        s.window_start_s,
        initial.join(","),
        if s.velocity_power_ratio == 1.0 { String::new() } else { format!("{} × ", s.velocity_power_ratio) }
    );
    let _ = writeln!(md, "| controller | C | velocity |\n|---|---|---|");
    for c in &s.contenders {
        let _ = writeln!(md, "| {} | `{}` | {} |", c.label, c.file.display(), c.velocity.flag());
    }
}
