//! From run summaries to the study's findings: per timing, noise level and
//! controller the mean RMS with its 95% interval beside the exact sampled
//! prediction (for that timing where the prediction takes it: latency
//! jitter and misses as a jump-linear system; stalls and lost samples it
//! does not), and per timing and level the ranking of the controllers.

use designer::noise::SensorNoise;
use designer::sampled::{DigitalController, LoopTiming, SampledLoop, VelocitySource};
use models::LinearPlant;
use wire::ControllerFile;
use wire::timing_model::TimingModel;

use crate::stats::Estimate;
use crate::study::{Contender, PlannedRun, Study, Timing, Velocity};
use crate::summary::RunSummary;

/// A pendulum whose angle passes this (rad) in the window has fallen: the
/// run is lost, and left out of the RMS estimates.
pub const FALLEN_RAD: f64 = 1.0;

/// Equally likely latencies a timing model's distribution becomes in a prediction.
const LATENCY_POINTS: usize = 8;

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

/// Steady-state RMS at position noise power 1 (it scales as `sqrt(P)`).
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

/// The loops the predictions are made on: the linearized plant and each
/// contender's law at the study's rate.
pub struct Predictor {
    plant: LinearPlant,
    rate_hz: f64,
    controllers: Vec<(DigitalController, f64)>,
}

impl Predictor {
    /// The study's loops.
    pub fn new(study: &Study) -> Result<Self, String> {
        let file = wire::PlantFile::load(&study.plant).map_err(|e| e.to_string())?;
        let plant =
            models::Plant::try_from_file(&file).map_err(|e| format!("{}: {e}", study.plant.display()))?.linearize();
        let controllers = study
            .contenders
            .iter()
            .map(|c| {
                let file = ControllerFile::load(&c.file).map_err(|e| e.to_string())?;
                let source = if c.velocity == Velocity::Difference {
                    VelocitySource::Difference
                } else {
                    VelocitySource::Sensor
                };
                let d = DigitalController::of_file(&file, study.rate_hz, source)
                    .map_err(|e| format!("{}: {e}", c.file.display()))?;
                Ok((d, c.velocity_power_ratio))
            })
            .collect::<Result<_, String>>()?;
        Ok(Self { plant, rate_hz: study.rate_hz, controllers })
    }

    /// Contender `k`'s prediction under `timing` (`None`: no steady state).
    pub fn predict(&self, k: usize, timing: &LoopTiming) -> Option<UnitPrediction> {
        let (controller, ratio) = &self.controllers[k];
        let noise = SensorNoise { position_power: 1.0, velocity_power: *ratio, sample_time_s: 1.0 / self.rate_hz };
        let c =
            SampledLoop::with_timing(&self.plant, controller, self.rate_hz, timing).ok()?.covariance(&noise).ok()?;
        Some(UnitPrediction { position_rms: c.position_rms(), input_rms: c.input_rms() })
    }

    /// What the prediction takes of `timing` with `model` (the study's
    /// timing model, if it has one): `None` where it cannot.
    pub fn loop_timing(&self, timing: &Timing, model: Option<&TimingModel>) -> Option<LoopTiming> {
        let tick = 1.0 / self.rate_hz;
        match timing {
            Timing::Ideal => Some(LoopTiming::constant(0.0)),
            Timing::Misses { probability } => Some(LoopTiming::with_misses(0.0, *probability)),
            Timing::Wall | Timing::Replay => model.map(|m| LoopTiming::of_model(m, 1.0, tick, LATENCY_POINTS)),
            Timing::Model { scale, without } => {
                let mut m = model?.clone();
                if without.iter().any(|w| w == "jitter") {
                    m.latency_us = wire::timing_model::Distribution::constant(m.latency_us.median());
                }
                if without.iter().any(|w| w == "misses") {
                    m.misses = None;
                }
                Some(LoopTiming::of_model(&m, *scale, tick, LATENCY_POINTS))
            }
        }
    }
}

/// One controller under one timing at one noise level, across seeds.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Cell {
    /// Index into the study's experiments.
    pub experiment: usize,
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
    /// The prediction for ideal timing, per coordinate and input.
    pub ideal: (Vec<f64>, Vec<f64>),
    /// The prediction for this timing, where it takes it.
    pub predicted: Option<(Vec<f64>, Vec<f64>)>,
    /// Median over runs of the deadline misses.
    pub misses_median: f64,
    /// Sum of deadline misses over the runs.
    pub misses_total: u64,
    /// Watchdog trips over the runs (the plant's safe state).
    pub watchdog_trips: u64,
    /// Sequence gaps (samples lost) over the runs.
    pub sequence_gaps: u64,
    /// Median over runs of the loop latency p50 and p99, µs.
    pub latency_p50_us: f64,
    /// See `latency_p50_us`.
    pub latency_p99_us: f64,
}

/// The ranking under one timing at one level: by mean combined RMS, lost
/// runs last.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Ranking {
    /// Index into the study's experiments.
    pub experiment: usize,
    /// The noise power.
    pub level: f64,
    /// Contender indices, most robust first.
    pub order: Vec<usize>,
    /// Per entry of `order`: the natural log of its combined RMS over the
    /// leader's, paired seed by seed (both saw the same noise and timing),
    /// as mean and 95% interval; `None` for the leader and where no seed
    /// pairs up.
    pub log_ratio_to_leader: Vec<Option<Estimate>>,
    /// Contenders not separable from the leader: lost as many runs, and the
    /// interval of their paired log ratio includes 0.
    pub tied_with_best: Vec<usize>,
}

/// Everything the report shows.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Per (experiment, level, contender).
    pub cells: Vec<Cell>,
    /// Per (experiment, level).
    pub rankings: Vec<Ranking>,
}

impl Analysis {
    /// The cell of `(experiment, level, contender)`.
    pub fn cell(&self, experiment: usize, level: f64, contender: usize) -> Option<&Cell> {
        self.cells.iter().find(|c| c.experiment == experiment && c.level == level && c.contender == contender)
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

/// Per (experiment, contender): the ideal and this timing's predictions.
pub type Predictions = Vec<Vec<(Option<UnitPrediction>, Option<UnitPrediction>)>>;

/// The predictions of every (experiment, contender), with the study's
/// timing model if it has one; a timing shared by experiments is computed once.
pub fn predictions(study: &Study, predictor: &Predictor, model: Option<&TimingModel>) -> Predictions {
    let ideal: Vec<Option<UnitPrediction>> =
        (0..study.contenders.len()).map(|k| predictor.predict(k, &LoopTiming::constant(0.0))).collect();
    let mut done: Vec<(LoopTiming, Vec<Option<UnitPrediction>>)> = Vec::new();
    study
        .experiments
        .iter()
        .map(|e| {
            let timed: Vec<Option<UnitPrediction>> = match predictor.loop_timing(&e.timing, model) {
                None => vec![None; study.contenders.len()],
                Some(t) => match done.iter().find(|(d, _)| *d == t) {
                    Some((_, p)) => p.clone(),
                    None => {
                        let p: Vec<_> = (0..study.contenders.len()).map(|k| predictor.predict(k, &t)).collect();
                        done.push((t, p.clone()));
                        p
                    }
                },
            };
            ideal.iter().cloned().zip(timed).collect()
        })
        .collect()
}

/// Cells and rankings from the runs that have summaries.
pub fn analyse(study: &Study, results: &[RunResult], predictions: &Predictions) -> Analysis {
    let mut cells = Vec::new();
    let mut rankings = Vec::new();
    for (experiment, e) in study.experiments.iter().enumerate() {
        for &level in &e.levels {
            let first = cells.len();
            for contender in 0..study.contenders.len() {
                let runs: Vec<&RunResult> = results
                    .iter()
                    .filter(|r| {
                        r.planned.experiment == experiment
                            && r.planned.contender == contender
                            && r.planned.level == level
                    })
                    .collect();
                cells.push(cell(experiment, contender, level, &runs, &predictions[experiment][contender]));
            }
            let here: Vec<&RunResult> =
                results.iter().filter(|r| r.planned.experiment == experiment && r.planned.level == level).collect();
            rankings.push(rank(experiment, level, &cells[first..], &here));
        }
    }
    Analysis { cells, rankings }
}

fn cell(
    experiment: usize,
    contender: usize,
    level: f64,
    runs: &[&RunResult],
    prediction: &(Option<UnitPrediction>, Option<UnitPrediction>),
) -> Cell {
    let held: Vec<&&RunResult> = runs.iter().filter(|r| r.held()).collect();
    let per = |pick: &dyn Fn(&RunResult) -> f64| Estimate::of(&held.iter().map(|r| pick(r)).collect::<Vec<_>>());
    let dof = held.first().map_or(0, |r| r.summary.outcome.coordinates.len());
    let inputs = held.first().map_or(0, |r| r.summary.outcome.input_rms.len());
    let timing = |pick: &dyn Fn(&RunResult) -> f64| median(runs.iter().map(|r| pick(r)).collect());
    let outcome =
        |pick: &dyn Fn(&plant_proc::stats::Outcome) -> u64| runs.iter().map(|r| pick(&r.summary.outcome)).sum();
    Cell {
        experiment,
        contender,
        level,
        runs: runs.len(),
        lost: runs.len() - held.len(),
        position_rms: (0..dof).filter_map(|i| per(&|r| r.summary.outcome.coordinates[i].rms)).collect(),
        input_rms: (0..inputs).filter_map(|i| per(&|r| r.summary.outcome.input_rms[i])).collect(),
        combined_rms: per(&RunResult::combined_rms),
        ideal: prediction.0.as_ref().map_or_else(|| (vec![], vec![]), |p| p.at(level)),
        predicted: prediction.1.as_ref().map(|p| p.at(level)),
        misses_median: timing(&|r| r.summary.outcome.deadline_misses as f64),
        misses_total: outcome(&|o| o.deadline_misses),
        watchdog_trips: outcome(&|o| o.watchdog_trips),
        sequence_gaps: outcome(&|o| o.sequence_gaps),
        latency_p50_us: timing(&|r| r.summary.timing.loop_latency.p50_us),
        latency_p99_us: timing(&|r| r.summary.timing.loop_latency.p99_us),
    }
}

/// The paired log ratio of `a`'s combined RMS over `b`'s across the seeds
/// both held, among `runs` (one timing and level).
pub fn paired_log_ratio(runs: &[&RunResult], a: usize, b: usize) -> Option<Estimate> {
    let combined = |contender: usize, seed: u64| {
        runs.iter()
            .find(|r| r.planned.contender == contender && r.planned.seed == seed && r.held())
            .map(|r| r.combined_rms())
    };
    let pairs: Vec<f64> = runs
        .iter()
        .filter(|r| r.planned.contender == b)
        .filter_map(|r| Some((combined(a, r.planned.seed)? / combined(b, r.planned.seed)?).ln()))
        .collect();
    Estimate::of(&pairs)
}

/// Contenders with no lost run come first, by mean combined RMS; then the
/// others by how many runs they lost.
fn rank(experiment: usize, level: f64, cells: &[Cell], runs: &[&RunResult]) -> Ranking {
    let key =
        |c: &Cell| (c.lost > 0 || c.combined_rms.is_none(), c.lost, c.combined_rms.map_or(f64::INFINITY, |e| e.mean));
    let mut order: Vec<usize> = (0..cells.len()).collect();
    order.sort_by(|&a, &b| {
        let (ka, kb) = (key(&cells[a]), key(&cells[b]));
        (ka.0, ka.1).cmp(&(kb.0, kb.1)).then(ka.2.total_cmp(&kb.2))
    });
    let order: Vec<usize> = order.iter().map(|&i| cells[i].contender).collect();
    let leader = order[0];
    let log_ratio_to_leader: Vec<Option<Estimate>> =
        order.iter().map(|&i| if i == leader { None } else { paired_log_ratio(runs, i, leader) }).collect();
    let lost = |contender: usize| cells.iter().find(|c| c.contender == contender).map_or(0, |c| c.lost);
    let tied_with_best = order
        .iter()
        .zip(&log_ratio_to_leader)
        .skip(1)
        .filter(|(i, r)| lost(**i) == lost(leader) && r.is_some_and(|r| r.interval().0 <= 0.0))
        .map(|(i, _)| *i)
        .collect();
    Ranking { experiment, level, order, log_ratio_to_leader, tied_with_best }
}

/// Within one experiment, the levels at which the leader changes from the
/// level below: `(level, leader below, leader from here)`.
pub fn ranking_changes(rankings: &[Ranking]) -> Vec<(usize, f64, usize, usize)> {
    rankings
        .windows(2)
        .filter(|w| w[0].experiment == w[1].experiment && w[0].order[0] != w[1].order[0])
        .map(|w| (w[1].experiment, w[1].level, w[0].order[0], w[1].order[0]))
        .collect()
}

/// The best of `contenders` that see positions only and are not PDP, by
/// mean combined RMS in `cells` of one timing and level.
pub fn best_estimator(contenders: &[Contender], cells: &[&Cell]) -> Option<usize> {
    cells
        .iter()
        .filter(|c| {
            let k = &contenders[c.contender];
            k.velocity.position_only() && !k.is_pdp() && c.lost == 0
        })
        .filter_map(|c| c.combined_rms.map(|e| (c.contender, e.mean)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}
