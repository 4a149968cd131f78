//! `report.md`: the verdict per timing and noise level first, then the
//! crossover in the miss probability, the timing scale, the attribution of
//! the wall clock's excess, the figures behind them, and how to reproduce
//! any run.

use std::fmt::Write;

use super::{Inputs, coordinate_names, sci};
use crate::analysis::{Cell, best_estimator, paired_log_ratio, ranking_changes};
use crate::crossover::{Crossing, crossings};
use crate::stats::Estimate;
use crate::study::Timing;

pub(super) fn report(inputs: &Inputs) -> String {
    let s = inputs.study;
    let mut md = String::new();
    let _ =
        writeln!(md, "# Sensor-noise robustness: PDP against LQR and estimators (Liu & Hu 2008, Fig. 8), measured\n");
    let _ = writeln!(
        md,
        "Plant `{}` at {} Hz, {} s per run from rest at q = {:?}; RMS over the steady-state window {} s to {} s. \
         Runs done: {} of {}.\n",
        s.plant.display(),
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
         per sample. A velocity sensor gets its contender's multiple of P. Each seed gives one noise sequence, which \
         every controller of that seed sees, and one synthesized timing trace: the comparison is paired.\n",
        1.0 / s.rate_hz
    );
    let _ = writeln!(
        md,
        "**Timing.** *ideal*: lockstep, every command at the start of its tick. *wall clock*: real pacing, each \
         command from its arrival (zero-order hold), misses, stalls, the watchdog; every wall run records its timing \
         trace. *wall replayed*: lockstep applying a wall run's own trace. *k× this machine*: lockstep replaying a \
         trace drawn from the timing model fitted to the wall traces ({}), latencies, misses and stall rate times k. \
         *misses p*: every command at its tick's start, each missing it with probability p.\n",
        inputs.model_note
    );
    verdict(&mut md, inputs);
    crossover(&mut md, inputs);
    attribution(&mut md, inputs);
    cells_table(&mut md, inputs);
    timing_table(&mut md, inputs);
    let _ = writeln!(md, "## Figures\n");
    for name in super::figures::names(inputs) {
        let _ = writeln!(md, "![{name}]({name})\n");
    }
    if !inputs.recordings.is_empty() {
        let _ = writeln!(md, "## Recordings for Rerun\n");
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

/// A paired factor `exp(log ratio)` with its interval.
fn factor(e: &Estimate) -> String {
    let (lo, hi) = e.interval();
    if e.half_width.is_finite() {
        format!("×{:.2} ({:.2} to {:.2})", e.mean.exp(), lo.exp(), hi.exp())
    } else {
        format!("×{:.2} (one seed)", e.mean.exp())
    }
}

/// The θ1 (first coordinate) cell text.
fn theta(c: &Cell) -> String {
    if c.runs == 0 {
        return "—".into();
    }
    let lost = if c.lost > 0 { format!(" (lost {} of {})", c.lost, c.runs) } else { String::new() };
    format!("{}{lost}", estimate(c.position_rms.first()))
}

fn verdict(md: &mut String, inputs: &Inputs) {
    let s = inputs.study;
    let a = inputs.analysis;
    let label = |i: usize| s.contenders[i].label.as_str();
    let names = coordinate_names(inputs.results);
    let first = names.first().map_or("q1", String::as_str);
    let _ = writeln!(md, "## Verdict per timing and noise level\n");
    let _ = writeln!(
        md,
        "The ranking's measure is the RMS of the angle vector, sqrt(Σ rms(θ_i)²), mean over the seeds; a controller \
         that lost a run (an angle passed {} rad, or the run did not complete) ranks below every one that held. The \
         last column sets the paper's PDP against the best controller that sees positions only (a differenced, \
         filtered or Kalman-filtered LQR): its factor, paired seed by seed with the 95% interval; below 1, PDP \
         holds the angles closer.\n",
        crate::analysis::FALLEN_RAD
    );
    let mut header = vec!["timing".to_string(), "P".into()];
    header.extend(s.contenders.iter().map(|c| format!("{} {first} rms", c.label)));
    header.extend(["leader".to_string(), "PDP (paper) over the best estimator".into()]);
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
    let pdp = s.contenders.iter().position(|c| c.id == "pdp-paper");
    for r in &a.rankings {
        let e = &s.experiments[r.experiment];
        let cells: Vec<&Cell> = (0..s.contenders.len()).filter_map(|k| a.cell(r.experiment, r.level, k)).collect();
        if cells.iter().all(|c| c.runs == 0) {
            continue;
        }
        let mut row = vec![e.timing.label(), format!("{:e}", r.level)];
        row.extend(cells.iter().map(|c| theta(c)));
        let leader = if r.tied_with_best.is_empty() {
            format!("**{}**", label(r.order[0]))
        } else {
            let ties: Vec<&str> = r.tied_with_best.iter().map(|&i| label(i)).collect();
            format!("**{}** (not separable from {})", label(r.order[0]), ties.join(", "))
        };
        row.push(leader);
        let runs = inputs.runs_of(r.experiment, r.level);
        let versus = match (pdp, best_estimator(&s.contenders, &cells)) {
            (Some(p), Some(b)) => {
                paired_log_ratio(&runs, p, b).map_or("—".into(), |e| format!("{} vs {}", factor(&e), label(b)))
            }
            _ => "—".into(),
        };
        row.push(versus);
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
    let _ = writeln!(md);
    for (experiment, level, before, after) in ranking_changes(&a.rankings) {
        let _ = writeln!(
            md,
            "{}: from P = {level:e} on, {} overtakes {}.\n",
            s.experiments[experiment].timing.label(),
            label(after),
            label(before)
        );
    }
    claim(md, inputs);
}

/// The paper's claim in a sentence per timing: where PDP beats the best
/// position-only estimator.
fn claim(md: &mut String, inputs: &Inputs) {
    let s = inputs.study;
    let a = inputs.analysis;
    let Some(pdp) = s.contenders.iter().position(|c| c.id == "pdp-paper") else { return };
    let mut lines = Vec::new();
    for (i, e) in s.experiments.iter().enumerate() {
        let (mut wins, mut loses) = (Vec::new(), Vec::new());
        for &level in &e.levels {
            let cells: Vec<&Cell> = (0..s.contenders.len()).filter_map(|k| a.cell(i, level, k)).collect();
            let Some(best) = best_estimator(&s.contenders, &cells) else { continue };
            let Some(ratio) = paired_log_ratio(&inputs.runs_of(i, level), pdp, best) else { continue };
            let (lo, hi) = ratio.interval();
            let what = format!("P = {level:e} ({} {})", s.contenders[best].label, factor(&ratio));
            if hi < 0.0 {
                wins.push(what);
            } else if lo > 0.0 {
                loses.push(what);
            }
        }
        if wins.is_empty() && loses.is_empty() {
            continue;
        }
        let mut line = format!("- **{}**: ", e.timing.label());
        if !wins.is_empty() {
            line += &format!("PDP holds the angles closer than the best estimator at {}", wins.join(", "));
        }
        if !loses.is_empty() {
            line += &format!(
                "{}the best estimator beats PDP at {}",
                if wins.is_empty() { "" } else { "; " },
                loses.join(", ")
            );
        }
        lines.push(line + ".");
    }
    if !lines.is_empty() {
        let _ = writeln!(
            md,
            "**The paper's claim** (PDP rides out sensor noise better than a controller that must estimate the velocities), where the paired interval excludes a tie:\n"
        );
        for l in lines {
            let _ = writeln!(md, "{l}");
        }
        let _ = writeln!(md);
    }
}

fn crossover(md: &mut String, inputs: &Inputs) {
    let s = inputs.study;
    let misses: Vec<(usize, f64)> = s
        .experiments
        .iter()
        .enumerate()
        .filter_map(|(i, e)| match e.timing {
            Timing::Misses { probability } => Some((i, probability)),
            _ => None,
        })
        .collect();
    if misses.is_empty() {
        return;
    }
    let level = s.experiments[misses[0].0].levels[0];
    let _ = writeln!(md, "## Crossover: random misses (P = {level:e})\n");
    let _ = writeln!(
        md,
        "Lockstep, every command at the start of its tick but each missing it (the plant holds its input) with \
         probability p, independently. Measured θ1 RMS (mean ± 95%) over the jump-linear prediction (`pdp-design \
         noise --miss-probability p`).\n"
    );
    let mut header = vec!["p".to_string()];
    header.extend(s.contenders.iter().map(|c| c.label.clone()));
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
    for &(i, p) in &misses {
        let mut row = vec![format!("{p:e}")];
        for k in 0..s.contenders.len() {
            row.push(inputs.analysis.cell(i, level, k).map_or("—".into(), |c| {
                let predicted = c.predicted.as_ref().and_then(|p| p.0.first().copied());
                format!("{} / {}", theta(c), predicted.map_or("unstable".into(), sci))
            }));
        }
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
    let _ = writeln!(md);
    for Crossing { pdp, rival, predicted, measured, tied } in crossings(inputs) {
        let show = |p: Option<f64>, how: &str| {
            p.map_or(format!("not within the probabilities {how}"), |p| format!("at p = {p:.2e} {how}"))
        };
        let tie = if tied { " (where their θ1 intervals still overlap: the runs do not separate them)" } else { "" };
        let _ = writeln!(
            md,
            "- {} overtakes {} {}, and {}{tie}.",
            s.contenders[pdp].label,
            s.contenders[rival].label,
            show(predicted, "by the prediction"),
            show(measured, "in the runs")
        );
    }
    let _ = writeln!(md);
}

fn attribution(md: &mut String, inputs: &Inputs) {
    let s = inputs.study;
    let a = inputs.analysis;
    let rows: Vec<usize> = s
        .experiments
        .iter()
        .enumerate()
        .filter(|(_, e)| matches!(e.timing, Timing::Wall | Timing::Replay | Timing::Model { .. }))
        .map(|(i, _)| i)
        .collect();
    let levels: Vec<f64> = rows
        .iter()
        .flat_map(|&i| s.experiments[i].levels.iter().copied())
        .filter(|l| rows.iter().filter(|&&i| s.experiments[i].levels.contains(l)).count() > 1)
        .collect();
    let Some(&level) = levels.first() else { return };
    let _ = writeln!(md, "## Which part of the timing does it (P = {level:e})\n");
    let _ = writeln!(
        md,
        "θ1 RMS under each timing as a multiple of the ideal prediction (the exact sampled loop, every command at its \
         tick's start). *wall replayed* applies the wall run's own trace in lockstep; *1× this machine* a trace drawn \
         from the model fitted to the wall traces; *no X* leaves one ingredient out. In brackets, where the \
         prediction takes the timing (jitter and misses, as a jump-linear system), its multiple.\n"
    );
    let mut header = vec!["timing".to_string()];
    header.extend(s.contenders.iter().map(|c| c.label.clone()));
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
    for &i in rows.iter().filter(|&&i| s.experiments[i].levels.contains(&level)) {
        let mut row = vec![s.experiments[i].timing.label()];
        for k in 0..s.contenders.len() {
            row.push(a.cell(i, level, k).map_or("—".into(), |c| {
                let ideal = c.ideal.0.first().copied().unwrap_or(f64::NAN);
                let measured = c.position_rms.first().map_or("lost".into(), |e| format!("{:.2}", e.mean / ideal));
                let predicted = c
                    .predicted
                    .as_ref()
                    .and_then(|p| p.0.first())
                    .map_or(String::new(), |p| format!(" [{:.2}]", p / ideal));
                if c.runs == 0 { "—".into() } else { format!("{measured}{predicted}") }
            }));
        }
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
    let _ = writeln!(md);
}

fn cells_table(md: &mut String, inputs: &Inputs) {
    let names = coordinate_names(inputs.results);
    let _ = writeln!(md, "## Measured RMS beside the prediction\n");
    let _ = writeln!(
        md,
        "Prediction: the steady-state covariance of the exact sampled loop (`pdp-design noise`: zero-order hold, the \
         law at the tick rate, one noise sample per tick), for this timing where it takes it (jitter and misses), \
         else for ideal timing. Ratio = measured mean / prediction.\n"
    );
    let mut header = vec!["timing".to_string(), "P".into(), "controller".into()];
    for n in names.iter().map(String::as_str).chain(["u"]) {
        header.extend([format!("{n} rms"), "predicted".into(), "ratio".into()]);
    }
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
    for c in inputs.analysis.cells.iter().filter(|c| c.runs > 0) {
        let mut row = vec![
            inputs.study.experiments[c.experiment].timing.label(),
            format!("{:e}", c.level),
            inputs.study.contenders[c.contender].label.clone(),
        ];
        let (pq, pu) = c.predicted.clone().unwrap_or_else(|| c.ideal.clone());
        if c.position_rms.is_empty() {
            row.push(format!("lost {} of {}", c.lost, c.runs));
            row.extend(std::iter::repeat_n(String::new(), header.len() - 4));
        } else {
            let measured = c.position_rms.iter().chain(c.input_rms.iter().take(1));
            for (m, p) in measured.zip(pq.iter().chain(pu.iter().take(1))) {
                row.extend([estimate(Some(m)), sci(*p), format!("{:.3}", m.mean / p)]);
            }
        }
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
    let _ = writeln!(md);
}

fn timing_table(md: &mut String, inputs: &Inputs) {
    let _ = writeln!(md, "## Timing per run set (medians over runs; every run is in results.csv)\n");
    let _ = writeln!(
        md,
        "| timing | P | controller | runs | loop latency p50, µs | p99, µs | deadline misses (median, total) | watchdog trips | samples lost |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for c in inputs.analysis.cells.iter().filter(|c| c.runs > 0) {
        let _ = writeln!(
            md,
            "| {} | {:e} | {} | {} | {:.1} | {:.1} | {}, {} | {} | {} |",
            inputs.study.experiments[c.experiment].timing.label(),
            c.level,
            inputs.study.contenders[c.contender].label,
            c.runs,
            c.latency_p50_us,
            c.latency_p99_us,
            c.misses_median,
            c.misses_total,
            c.watchdog_trips,
            c.sequence_gaps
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
        "Seeds: {}. Every run's command line is in `runs/ID.log`; a lockstep run (controller C, level P, seed N):\n",
        seeds.join(", ")
    );
    let initial: Vec<String> = s.initial.iter().map(|v| v.to_string()).collect();
    let _ = writeln!(
        md,
        "```sh\npdp-stack run stacks/noise-point.toml --set plant.file={} --set controller.file=C \\\n    \
         --set controller.velocity=sensor|difference --set run.rate_hz={} --set run.duration_s={} \\\n    \
         --set output.window_start_s={} --set plant.initial=[{}] --set noise.position_power=P \\\n    \
         --set noise.velocity_power=RP --set noise.seed=N --summary run.json\n```\n",
        s.plant.display(),
        s.rate_hz,
        s.duration_s,
        s.window_start_s,
        initial.join(",")
    );
    let _ = writeln!(md, "and a replay adds `--set run.mode=replay --set run.replay=traces/T.timing`.\n");
    let _ = writeln!(md, "| controller | C | velocity | R (velocity noise / P) |\n|---|---|---|---|");
    for c in &s.contenders {
        let _ = writeln!(
            md,
            "| {} | `{}` | {} | {} |",
            c.label,
            c.file.display(),
            c.velocity.name(),
            c.velocity_power_ratio
        );
    }
}
