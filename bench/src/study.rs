//! The study's plan: which controllers, under which timings and noise
//! levels, with which seeds; one stack run (with its summary file) for each
//! combination.
//!
//! Timings (DESIGN.md, Timing): the wall clock (realistic; each run records
//! its timing trace), ideal lockstep, the replay of a wall run's own trace,
//! a trace drawn from the study's timing model at a scale (with or without
//! each of its ingredients), and i.i.d. misses alone. Runs are ordered
//! wall first (the replays and the model need their traces), then level by
//! level and seed by seed, with every controller's run of one (timing,
//! level, seed) next to each other: they share the noise sequence (a
//! function of the seed) and the timing trace, so the comparison is paired.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Where a controller's state comes from besides the positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Velocity {
    /// It reads none (PDP).
    None,
    /// A noisy velocity sensor.
    Sensor,
    /// Backward differences of the noisy positions over one tick.
    Difference,
    /// The file's filtered derivative of the positions.
    Filtered,
    /// The file's Kalman filter of the positions.
    Kalman,
}

impl Velocity {
    /// Its name in study.json and results.csv.
    pub fn name(self) -> &'static str {
        match self {
            Velocity::None => "none",
            Velocity::Sensor => "sensor",
            Velocity::Difference => "difference",
            Velocity::Filtered => "filtered",
            Velocity::Kalman => "kalman",
        }
    }

    /// controller-proc's `--velocity` value (a file with an estimator, or
    /// PDP, ignores it).
    pub fn flag(self) -> &'static str {
        match self {
            Velocity::Difference => "difference",
            _ => "sensor",
        }
    }

    /// Whether the controller sees positions only (PDP or an estimator).
    pub fn position_only(self) -> bool {
        self != Velocity::Sensor
    }
}

/// One controller of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contender {
    /// Short name, used in file names (`pdp-paper`).
    pub id: String,
    /// For people (`PDP (paper, Eq. 64)`).
    pub label: String,
    /// Its controller file.
    pub file: PathBuf,
    /// Its velocity source.
    pub velocity: Velocity,
    /// Its velocity sensor's noise power as a multiple of the position noise power.
    pub velocity_power_ratio: f64,
}

impl Contender {
    /// Whether it is PDP.
    pub fn is_pdp(&self) -> bool {
        self.velocity == Velocity::None
    }
}

/// When the commands of a run arrive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Timing {
    /// The wall clock: real timing, its trace recorded.
    Wall,
    /// Lockstep: every command at the start of its tick.
    Ideal,
    /// Lockstep replaying the wall run of the same controller, level and seed.
    Replay,
    /// Lockstep replaying a trace drawn from the study's timing model.
    Model {
        /// Latencies, miss probability and stall rate times this.
        scale: f64,
        /// Ingredients left out: jitter, misses, stalls, lost.
        without: Vec<String>,
    },
    /// Lockstep, each command missing its tick with this probability.
    Misses {
        /// The probability.
        probability: f64,
    },
}

/// The ingredients of a timing model that a run may leave out.
pub const INGREDIENTS: [&str; 4] = ["jitter", "misses", "stalls", "lost"];

impl Timing {
    /// `wall`, `ideal`, `replay`, `model:S[:no-X...]`, `misses:P`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let mut parts = s.split(':');
        let kind = parts.next().unwrap_or_default();
        let number = |v: Option<&str>, what: &str| {
            v.and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| format!("{s}: {kind} needs {what} (a number >= 0)"))
        };
        let timing = match kind {
            "wall" => Timing::Wall,
            "ideal" => Timing::Ideal,
            "replay" => Timing::Replay,
            "model" => {
                let scale = number(parts.next(), "a scale")?;
                let mut without = Vec::new();
                for w in parts.by_ref() {
                    let name = w.strip_prefix("no-").filter(|n| INGREDIENTS.contains(n));
                    without.push(
                        name.ok_or_else(|| format!("{s}: {w}: use no-jitter, no-misses, no-stalls or no-lost"))?
                            .to_owned(),
                    );
                }
                Timing::Model { scale, without }
            }
            "misses" => {
                let p = number(parts.next(), "a probability")?;
                if p > 1.0 {
                    return Err(format!("{s}: a probability above 1"));
                }
                Timing::Misses { probability: p }
            }
            _ => return Err(format!("{s}: use wall, ideal, replay, model:SCALE[:no-INGREDIENT...] or misses:P")),
        };
        if parts.next().is_some() {
            return Err(format!("{s}: too many fields"));
        }
        Ok(timing)
    }

    /// Its name in file names and tables.
    pub fn id(&self) -> String {
        match self {
            Timing::Wall => "wall".into(),
            Timing::Ideal => "ideal".into(),
            Timing::Replay => "replay".into(),
            Timing::Model { scale, without } => {
                let mut id = format!("model-x{scale}");
                for w in without {
                    id += &format!("-no-{w}");
                }
                id
            }
            Timing::Misses { probability } => format!("misses-{probability:e}"),
        }
    }

    /// For people.
    pub fn label(&self) -> String {
        match self {
            Timing::Wall => "wall clock".into(),
            Timing::Ideal => "ideal (lockstep)".into(),
            Timing::Replay => "wall replayed".into(),
            Timing::Model { scale, without } if without.is_empty() => format!("{scale}× this machine"),
            Timing::Model { scale, without } => format!("{scale}× this machine, no {}", without.join(", no ")),
            Timing::Misses { probability } => format!("misses {probability:e}"),
        }
    }

    /// plant-proc's `--mode`.
    pub fn mode(&self) -> &'static str {
        match self {
            Timing::Wall => "wall",
            Timing::Ideal => "lockstep",
            _ => "replay",
        }
    }
}

/// A timing and the noise levels it is run at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Experiment {
    /// The timing.
    pub timing: Timing,
    /// Position noise powers, rad² s, ascending.
    pub levels: Vec<f64>,
}

/// The whole study, as `study.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// The plant file.
    pub plant: PathBuf,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Length of each run, s.
    pub duration_s: f64,
    /// Start of the steady-state window, s.
    pub window_start_s: f64,
    /// Initial positions (at rest).
    pub initial: Vec<f64>,
    /// Seeds of noise-proc (and of the synthesized timing).
    pub seeds: Vec<u64>,
    /// The controllers.
    pub contenders: Vec<Contender>,
    /// The timings, each with its levels.
    pub experiments: Vec<Experiment>,
    /// The timing model of the `model` timings; `None`: fitted from the
    /// study's own wall runs (`DIR/timing-model.toml`).
    pub timing_model: Option<PathBuf>,
}

/// One planned stack run.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRun {
    /// `wall_pdp-paper_1e-9_s3`.
    pub id: String,
    /// Index into [`Study::experiments`].
    pub experiment: usize,
    /// Index into [`Study::contenders`].
    pub contender: usize,
    /// Position noise power.
    pub level: f64,
    /// noise-proc's seed.
    pub seed: u64,
    /// Where its summary goes.
    pub summary: PathBuf,
    /// The timing trace it records (wall runs).
    pub timing_out: Option<PathBuf>,
    /// The timing trace it replays.
    pub replay: Option<PathBuf>,
}

/// One candidate contender: id, label, file suffixes (the first that
/// exists), velocity source, velocity power ratio.
type Candidate = (&'static str, &'static str, &'static [&'static str], Velocity, f64);

/// The contenders a plant's controller files make, by the repository's naming.
const CANDIDATES: [Candidate; 8] = [
    ("pdp-paper", "PDP (paper)", &["pdp-paper", "paper"], Velocity::None, 1.0),
    ("pdp-optimized", "PDP (fastest decay)", &["pdp-optimized", "fastest"], Velocity::None, 1.0),
    ("pdp-noise", "PDP (noise-optimal)", &["pdp-noise"], Velocity::None, 1.0),
    ("lqr-sensor", "LQR, velocity sensor", &["lqr"], Velocity::Sensor, 1.0),
    ("lqr-sensor-100", "LQR, velocity sensor 100× noisier", &["lqr"], Velocity::Sensor, 100.0),
    ("lqr-difference", "LQR, differenced positions", &["lqr"], Velocity::Difference, 1.0),
    ("lqr-filtered", "LQR, filtered derivative", &["lqr-filtered"], Velocity::Filtered, 1.0),
    ("lqg", "LQG (Kalman filter)", &["lqg"], Velocity::Kalman, 1.0),
];

impl Study {
    /// The contenders for a plant by the repository's naming, in
    /// `controllers`: `<plant>-pdp-paper.toml` (or `-paper`),
    /// `-pdp-optimized` (or `-fastest`), `-pdp-noise`, `-lqr` (once with a
    /// velocity sensor as noisy as the angles, once 100 times noisier, once
    /// differenced), `-lqr-filtered`, `-lqg`. Files that do not exist are
    /// left out; there must be a PDP and an LQR.
    pub fn default_contenders(plant: &Path, controllers: &Path) -> Result<Vec<Contender>, String> {
        let stem =
            plant.file_stem().and_then(|s| s.to_str()).ok_or_else(|| format!("{}: no file name", plant.display()))?;
        let file = |suffix: &str| controllers.join(format!("{stem}-{suffix}.toml"));
        let contenders: Vec<Contender> = CANDIDATES
            .iter()
            .filter_map(|&(id, label, suffixes, velocity, ratio)| {
                let path = suffixes.iter().map(|s| file(s)).find(|p| p.is_file())?;
                Some(Contender {
                    id: id.into(),
                    label: label.into(),
                    file: path,
                    velocity,
                    velocity_power_ratio: ratio,
                })
            })
            .collect();
        let has = |pdp: bool| contenders.iter().any(|c| c.is_pdp() == pdp);
        if !has(true) || !has(false) {
            return Err(format!(
                "{}: needs {} and {} (run scripts/demo.sh to design them)",
                controllers.display(),
                file("pdp-paper").display(),
                file("lqr").display()
            ));
        }
        Ok(contenders)
    }

    /// Every run of the study, in the order they are run; summaries under
    /// `dir/runs`, timing traces under `dir/traces`.
    pub fn runs(&self, dir: &Path) -> Vec<PlannedRun> {
        let mut runs = Vec::new();
        let wall_first = |e: &&Experiment| e.timing != Timing::Wall;
        let mut order: Vec<(usize, &Experiment)> = self.experiments.iter().enumerate().collect();
        order.sort_by_key(|(_, e)| wall_first(e));
        for (experiment, e) in order {
            for &level in &e.levels {
                for &seed in &self.seeds {
                    for (contender, c) in self.contenders.iter().enumerate() {
                        let run_id = |timing: &str| format!("{timing}_{}_{level:e}_s{seed}", c.id);
                        let id = run_id(&e.timing.id());
                        let trace = |name: String| Some(dir.join("traces").join(format!("{name}.timing")));
                        let (timing_out, replay) = match &e.timing {
                            Timing::Wall => (trace(id.clone()), None),
                            Timing::Ideal => (None, None),
                            Timing::Replay => (None, trace(run_id("wall"))),
                            t => (None, trace(format!("{}_s{seed}", t.id()))),
                        };
                        let summary = dir.join("runs").join(format!("{id}.json"));
                        runs.push(PlannedRun { id, experiment, contender, level, seed, summary, timing_out, replay });
                    }
                }
            }
        }
        runs
    }

    /// The traces the synthesized timings replay: `(timing, seed, path)`.
    pub fn synthesized(&self, dir: &Path) -> Vec<(Timing, u64, PathBuf)> {
        let mut out: Vec<(Timing, u64, PathBuf)> = Vec::new();
        for run in self.runs(dir) {
            let timing = &self.experiments[run.experiment].timing;
            if matches!(timing, Timing::Model { .. } | Timing::Misses { .. })
                && let Some(path) = run.replay
                && !out.iter().any(|(_, _, p)| *p == path)
            {
                out.push((timing.clone(), run.seed, path));
            }
        }
        out
    }

    /// Why the plan cannot run, if it cannot: a replay without the wall run
    /// it replays.
    pub fn check(&self) -> Result<(), String> {
        let walls: Vec<&Experiment> = self.experiments.iter().filter(|e| e.timing == Timing::Wall).collect();
        for e in self.experiments.iter().filter(|e| e.timing == Timing::Replay) {
            if let Some(l) = e.levels.iter().find(|l| !walls.iter().any(|w| w.levels.contains(l))) {
                return Err(format!(
                    "--timings replay at P = {l:e}: needs the wall runs at that level (add it to --levels)"
                ));
            }
        }
        let model = self.experiments.iter().any(|e| matches!(e.timing, Timing::Model { .. }));
        if model && self.timing_model.is_none() && walls.is_empty() {
            return Err("--timings model:...: needs wall runs to fit the timing model, or --timing-model FILE".into());
        }
        Ok(())
    }

    /// Reads `study.json`.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: not a study plan: {e}", path.display()))
    }
}

#[cfg(test)]
mod tests;
