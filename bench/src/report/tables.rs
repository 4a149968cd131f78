//! `results.json` (everything, nested) and `results.csv` (one row per run).

use serde::Serialize;

use super::{Inputs, coordinate_names};
use crate::analysis::{Cell, Ranking, ranking_changes};
use crate::study::Study;
use plant_proc::stats::Percentiles;

#[derive(Serialize)]
struct Json<'a> {
    study: &'a Study,
    runs_planned: usize,
    runs_done: usize,
    coordinates: Vec<String>,
    timing_model: &'a str,
    cells: &'a [Cell],
    rankings: &'a [Ranking],
    ranking_changes: Vec<Change>,
    runs: Vec<Run<'a>>,
}

#[derive(Serialize)]
struct Change {
    timing: String,
    level: f64,
    leader_below: String,
    leader_from_here: String,
}

#[derive(Serialize)]
struct Run<'a> {
    id: &'a str,
    timing: String,
    contender: &'a str,
    level: f64,
    seed: u64,
    completed: bool,
    held: bool,
    position_rms: Vec<f64>,
    input_rms: &'a [f64],
    deadline_misses: u64,
    late_commands: u64,
    sequence_gaps: u64,
    loop_latency: &'a Percentiles,
    wake_lateness: &'a Percentiles,
    wall_s: f64,
}

pub(super) fn json(inputs: &Inputs) -> Result<String, String> {
    let ids = |i: usize| inputs.study.contenders[i].id.clone();
    let doc = Json {
        study: inputs.study,
        runs_planned: inputs.planned,
        runs_done: inputs.results.len(),
        coordinates: coordinate_names(inputs.results),
        timing_model: &inputs.model_note,
        cells: &inputs.analysis.cells,
        rankings: &inputs.analysis.rankings,
        ranking_changes: ranking_changes(&inputs.analysis.rankings)
            .into_iter()
            .map(|(e, level, a, b)| Change {
                timing: inputs.study.experiments[e].timing.id(),
                level,
                leader_below: ids(a),
                leader_from_here: ids(b),
            })
            .collect(),
        runs: inputs
            .results
            .iter()
            .map(|r| {
                let (o, t) = (&r.summary.outcome, &r.summary.timing);
                Run {
                    id: &r.planned.id,
                    timing: inputs.study.experiments[r.planned.experiment].timing.id(),
                    contender: &inputs.study.contenders[r.planned.contender].id,
                    level: r.planned.level,
                    seed: r.planned.seed,
                    completed: r.summary.completed,
                    held: r.held(),
                    position_rms: o.coordinates.iter().map(|c| c.rms).collect(),
                    input_rms: &o.input_rms,
                    deadline_misses: o.deadline_misses,
                    late_commands: o.late_commands,
                    sequence_gaps: o.sequence_gaps,
                    loop_latency: &t.loop_latency,
                    wake_lateness: &t.wake_lateness,
                    wall_s: t.wall_s,
                }
            })
            .collect(),
    };
    serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())
}

pub(super) fn csv(inputs: &Inputs) -> String {
    let names = coordinate_names(inputs.results);
    let inputs_n = inputs.results.first().map_or(0, |r| r.summary.outcome.input_rms.len());
    let mut header: Vec<String> =
        ["run", "timing", "controller", "velocity", "position_noise_power", "velocity_noise_power", "seed"]
            .map(String::from)
            .to_vec();
    header.extend(["completed", "held"].map(String::from));
    header.extend(names.iter().map(|n| format!("{n}_rms")));
    header.extend((0..inputs_n).map(|j| format!("u{j}_rms")));
    header.extend(names.iter().map(|n| format!("{n}_rms_predicted")));
    header.extend((0..inputs_n).map(|j| format!("u{j}_rms_predicted")));
    header.extend(
        ["deadline_misses", "late_commands", "sequence_gaps", "watchdog_trips", "latency_p50_us", "latency_p99_us"]
            .map(String::from),
    );
    header.extend(["latency_p999_us", "latency_max_us", "wake_p50_us", "wake_p99_us", "wall_s"].map(String::from));
    let mut out = header.join(",") + "\n";
    for r in inputs.results {
        let c = &inputs.study.contenders[r.planned.contender];
        let (o, t) = (&r.summary.outcome, &r.summary.timing);
        let cell = inputs.analysis.cell(r.planned.experiment, r.planned.level, r.planned.contender);
        let (pq, pu) = cell.map_or_else(
            || (vec![f64::NAN; names.len()], vec![f64::NAN; inputs_n]),
            |c| c.predicted.clone().unwrap_or_else(|| c.ideal.clone()),
        );
        let mut row = vec![
            r.planned.id.clone(),
            inputs.study.experiments[r.planned.experiment].timing.id(),
            c.id.clone(),
            c.velocity.name().into(),
            format!("{:e}", r.planned.level),
            format!("{:e}", r.planned.level * c.velocity_power_ratio),
            r.planned.seed.to_string(),
            r.summary.completed.to_string(),
            r.held().to_string(),
        ];
        row.extend(o.coordinates.iter().map(|c| format!("{:e}", c.rms)));
        row.extend(o.input_rms.iter().map(|v| format!("{v:e}")));
        row.extend(pq.iter().chain(&pu).map(|v| format!("{v:e}")));
        row.extend([o.deadline_misses, o.late_commands, o.sequence_gaps, o.watchdog_trips].map(|v| v.to_string()));
        let (l, w) = (&t.loop_latency, &t.wake_lateness);
        row.extend([l.p50_us, l.p99_us, l.p999_us, l.max_us, w.p50_us, w.p99_us, t.wall_s].map(|v| v.to_string()));
        out += &(row.join(",") + "\n");
    }
    out
}
