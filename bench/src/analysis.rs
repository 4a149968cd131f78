//! From run summaries to the study's findings: per controller and noise
//! level the mean RMS with its 95% interval beside the linearized
//! prediction, and per level the ranking of the controllers.

use designer::noise::{Feedback, SensorNoise, covariance};
use wire::{ControllerFile, PlantFile};

use crate::stats::Estimate;
use crate::study::{PlannedRun, Study, Velocity};
use crate::summary::RunSummary;

/// A pendulum whose angle passes this (rad) in the window has fallen: the
/// run is lost, and left out of the RMS estimates.
pub const FALLEN_RAD: f64 = 1.0;

/// One run and what it measured.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The plan's entry.
    pub planned: PlannedRun,
    /// Its summary.
    pub summary: RunSummary,
}

impl RunResult {
    /// Whether the controller kept the plant up for the whole run.
    pub fn held(&self) -> bool {
        self.summary.completed && self.summary.outcome.coordinates.iter().all(|c| c.peak < FALLEN_RAD)
    }

    /// The RMS of the angle vector, `sqrt(Σ rms_i²)`: the ranking's measure.
    pub fn combined_rms(&self) -> f64 {
        self.summary.outcome.coordinates.iter().map(|c| c.rms * c.rms).sum::<f64>().sqrt()
    }
}

/// Linearized steady-state RMS at position noise power 1 (it scales as
/// `sqrt(P)`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct UnitPrediction {
    /// Per coordinate.
    pub position_rms: Vec<f64>,
    /// Per input.
    pub input_rms: Vec<f64>,
}

impl UnitPrediction {
    /// The prediction at power `level`: `(position, input)` RMS.
    pub fn at(&self, level: f64) -> (Vec<f64>, Vec<f64>) {
        let scale = |v: &Vec<f64>| v.iter().map(|x| x * level.sqrt()).collect();
        (scale(&self.position_rms), scale(&self.input_rms))
    }
}

/// The prediction for each contender, from the frequency integral on the
/// linearized plant, with the stack's tick and noise sample time (1/rate).
pub fn predictions(study: &Study) -> Result<Vec<UnitPrediction>, String> {
    let plant_path = &study.plant;
    let file = PlantFile::load(plant_path).map_err(|e| e.to_string())?;
    let plant = models::Plant::try_from_file(&file).map_err(|e| format!("{}: {e}", plant_path.display()))?.linearize();
    let tick = 1.0 / study.rate_hz;
    let noise = SensorNoise { position_power: 1.0, velocity_power: study.velocity_power_ratio, sample_time_s: tick };
    study
        .contenders
        .iter()
        .map(|c| {
            let path = &c.file;
            let controller = ControllerFile::load(path).map_err(|e| e.to_string())?;
            let differenced = (c.velocity == Velocity::Difference).then_some(tick);
            let feedback =
                Feedback::of_controller(&controller, differenced).map_err(|e| format!("{}: {e}", path.display()))?;
            let cov = covariance(&plant, &feedback, &noise, tick).map_err(|e| format!("{}: {e}", path.display()))?;
            Ok(UnitPrediction { position_rms: cov.position_rms(), input_rms: cov.input_rms() })
        })
        .collect()
}

/// One controller at one noise level, across seeds.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Cell {
    /// Index into the study's contenders.
    pub contender: usize,
    /// Position noise power.
    pub level: f64,
    /// Runs that finished (of the planned seeds).
    pub runs: usize,
    /// Runs in which the plant fell or the run did not complete.
    pub lost: usize,
    /// Mean RMS per coordinate over the held runs.
    pub position_rms: Vec<Estimate>,
    /// Mean RMS per input over the held runs.
    pub input_rms: Vec<Estimate>,
    /// Mean of `sqrt(Σ rms_i²)`.
    pub combined_rms: Option<Estimate>,
    /// The linearized prediction per coordinate.
    pub predicted_position_rms: Vec<f64>,
    /// The linearized prediction per input.
    pub predicted_input_rms: Vec<f64>,
    /// Median over runs of the deadline misses, and their total.
    pub misses_median: f64,
    /// Sum of deadline misses over the runs.
    pub misses_total: u64,
    /// Watchdog trips over the runs (the plant's safe state).
    pub watchdog_trips: u64,
    /// Median over runs of the loop latency p50 and p99, µs.
    pub latency_p50_us: f64,
    /// See `latency_p50_us`.
    pub latency_p99_us: f64,
}

/// The ranking at one level: by mean combined RMS, lost runs last.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Ranking {
    /// The noise power.
    pub level: f64,
    /// Contender indices, most robust first.
    pub order: Vec<usize>,
    /// Per entry of `order`: the natural log of its combined RMS over the
    /// leader's, paired seed by seed (both saw the same noise), as mean and
    /// 95% interval; `None` for the leader and where no seed pairs up.
    pub log_ratio_to_leader: Vec<Option<Estimate>>,
    /// Contenders not separable from the leader: lost as many runs, and the
    /// interval of their paired log ratio includes 0.
    pub tied_with_best: Vec<usize>,
}

/// Everything the report shows.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Per (level, contender), levels ascending.
    pub cells: Vec<Cell>,
    /// Per level.
    pub rankings: Vec<Ranking>,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

/// Cells and rankings from the runs that have summaries.
pub fn analyse(study: &Study, results: &[RunResult], predictions: &[UnitPrediction]) -> Analysis {
    let mut cells = Vec::new();
    let mut rankings = Vec::new();
    for &level in &study.levels {
        let first = cells.len();
        for (contender, prediction) in predictions.iter().enumerate() {
            let runs: Vec<&RunResult> =
                results.iter().filter(|r| r.planned.contender == contender && r.planned.level == level).collect();
            cells.push(cell(contender, level, &runs, prediction));
        }
        let at_level: Vec<&RunResult> = results.iter().filter(|r| r.planned.level == level).collect();
        rankings.push(rank(level, &cells[first..], &at_level));
    }
    Analysis { cells, rankings }
}

fn cell(contender: usize, level: f64, runs: &[&RunResult], prediction: &UnitPrediction) -> Cell {
    let held: Vec<&&RunResult> = runs.iter().filter(|r| r.held()).collect();
    let per = |pick: &dyn Fn(&RunResult) -> f64| Estimate::of(&held.iter().map(|r| pick(r)).collect::<Vec<_>>());
    let dof = held.first().map_or(0, |r| r.summary.outcome.coordinates.len());
    let inputs = held.first().map_or(0, |r| r.summary.outcome.input_rms.len());
    let (predicted_position_rms, predicted_input_rms) = prediction.at(level);
    let timing = |pick: &dyn Fn(&RunResult) -> f64| median(runs.iter().map(|r| pick(r)).collect());
    Cell {
        contender,
        level,
        runs: runs.len(),
        lost: runs.len() - held.len(),
        position_rms: (0..dof).filter_map(|i| per(&|r| r.summary.outcome.coordinates[i].rms)).collect(),
        input_rms: (0..inputs).filter_map(|i| per(&|r| r.summary.outcome.input_rms[i])).collect(),
        combined_rms: per(&RunResult::combined_rms),
        predicted_position_rms,
        predicted_input_rms,
        misses_median: timing(&|r| r.summary.outcome.deadline_misses as f64),
        misses_total: runs.iter().map(|r| r.summary.outcome.deadline_misses).sum(),
        watchdog_trips: runs.iter().map(|r| r.summary.outcome.watchdog_trips).sum(),
        latency_p50_us: timing(&|r| r.summary.timing.loop_latency.p50_us),
        latency_p99_us: timing(&|r| r.summary.timing.loop_latency.p99_us),
    }
}

/// Contenders with no lost run come first, by mean combined RMS; then the
/// others by how many runs they lost.
fn rank(level: f64, cells: &[Cell], runs: &[&RunResult]) -> Ranking {
    let key =
        |c: &Cell| (c.lost > 0 || c.combined_rms.is_none(), c.lost, c.combined_rms.map_or(f64::INFINITY, |e| e.mean));
    let mut order: Vec<usize> = (0..cells.len()).collect();
    order.sort_by(|&a, &b| {
        let (ka, kb) = (key(&cells[a]), key(&cells[b]));
        (ka.0, ka.1).cmp(&(kb.0, kb.1)).then(ka.2.total_cmp(&kb.2))
    });
    let order: Vec<usize> = order.iter().map(|&i| cells[i].contender).collect();
    let leader = order[0];
    let combined = |contender: usize, seed: u64| {
        runs.iter()
            .find(|r| r.planned.contender == contender && r.planned.seed == seed && r.held())
            .map(|r| r.combined_rms())
    };
    let log_ratio = |contender: usize| {
        let pairs: Vec<f64> = runs
            .iter()
            .filter(|r| r.planned.contender == leader)
            .filter_map(|r| Some((combined(contender, r.planned.seed)? / combined(leader, r.planned.seed)?).ln()))
            .collect();
        Estimate::of(&pairs)
    };
    let log_ratio_to_leader: Vec<Option<Estimate>> =
        order.iter().map(|&i| if i == leader { None } else { log_ratio(i) }).collect();
    let lost = |contender: usize| cells.iter().find(|c| c.contender == contender).map_or(0, |c| c.lost);
    let tied_with_best = order
        .iter()
        .zip(&log_ratio_to_leader)
        .skip(1)
        .filter(|(i, r)| lost(**i) == lost(leader) && r.is_some_and(|r| r.interval().0 <= 0.0))
        .map(|(i, _)| *i)
        .collect();
    Ranking { level, order, log_ratio_to_leader, tied_with_best }
}

/// The levels at which the leader changes from the level below, with the
/// leaders before and after.
pub fn ranking_changes(rankings: &[Ranking]) -> Vec<(f64, usize, usize)> {
    rankings
        .windows(2)
        .filter(|w| w[0].order[0] != w[1].order[0])
        .map(|w| (w[1].level, w[0].order[0], w[1].order[0]))
        .collect()
}
