//! The flags of `noise-study`, checked into a [`Study`].

use std::path::PathBuf;

use bench::study::{Experiment, Study, Timing};
use clap::{Args, Parser, Subcommand};
use wire::cli::Failure;

/// The noise-robustness study of PDP against LQR and position-only
/// estimators (paper Fig. 8) through the process stack, under timings from
/// ideal to this machine's wall clock: plan its runs, make its timing
/// traces, or report on them.
#[derive(Debug, Parser)]
#[command(name = "noise-study", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write DIR/study.json and print the runs, one tab-separated line each:
    /// id, controller file, velocity, position power, velocity power, seed,
    /// summary file, mode, timing trace to record (or -), trace to replay (or -).
    Plan(PlanArgs),
    /// After the wall runs: fit the timing model to their traces (unless the
    /// study names one) and synthesize the traces the other runs replay.
    Timing {
        /// The study's directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write the report (report.md, results.json, results.csv, figures) from DIR's runs.
    Report {
        /// The study's directory.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Plant file.
    #[arg(long, default_value = "plants/dip-cart.toml")]
    pub plant: PathBuf,
    /// Where the plant's controller files are (see `bench::study::Study::default_contenders`).
    #[arg(long, default_value = "controllers")]
    pub controllers: PathBuf,
    /// Only these contenders (ids, comma-separated; default: every one found).
    #[arg(long, value_delimiter = ',')]
    pub contenders: Vec<String>,
    /// Tick rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Length of each run, s.
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Start of the steady-state window, s (default: a fifth of the run, 1 to 5 s).
    #[arg(long)]
    pub window_start: Option<f64>,
    /// Position noise powers of the wall and ideal runs, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1e-12,1e-11,1e-10,1e-9,1e-8,1e-7,1e-6,1e-5")]
    pub levels: Vec<f64>,
    /// The timings: wall, ideal, replay, model:SCALE[:no-jitter|:no-misses|:no-stalls|:no-lost], misses:P;
    /// each optionally @LEVEL (wall and ideal default to --levels, the others to --timing-level).
    #[arg(long, value_delimiter = ',', default_value = "wall,ideal")]
    pub timings: Vec<String>,
    /// The noise power of the timings other than wall and ideal (default: the middle of --levels).
    #[arg(long)]
    pub timing_level: Option<f64>,
    /// The timing model of the model timings (default: fitted to this study's wall traces).
    #[arg(long)]
    pub timing_model: Option<PathBuf>,
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
    /// The study's directory.
    #[arg(long)]
    pub out: PathBuf,
}

impl PlanArgs {
    /// The study these flags describe, or the first flag that is wrong.
    pub fn study(&self) -> Result<Study, Failure> {
        let positive = |flag: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(Failure::input(format!("{flag} {v}: must be a positive number")))
            }
        };
        positive("--rate", self.rate)?;
        positive("--duration", self.duration)?;
        if let Some(l) = self.levels.iter().find(|l| !(l.is_finite() && **l > 0.0)) {
            return Err(Failure::input(format!("--levels {l:e}: every noise power must be a positive number")));
        }
        if self.seeds == 0 {
            return Err(Failure::input("--seeds 0: needs at least one seed"));
        }
        let window = self.window_start.unwrap_or((self.duration / 5.0).clamp(1.0, 5.0).min(self.duration / 2.0));
        if !(window >= 0.0 && window < self.duration) {
            return Err(Failure::input(format!("--window-start {window}: must be in [0, {}) s", self.duration)));
        }
        if let Some(m) = &self.timing_model {
            wire::timing_model::TimingModel::load(m)?;
        }
        let file = wire::PlantFile::load(&self.plant)?;
        let dof = models::Plant::try_from_file(&file)
            .map_err(|e| Failure::input(format!("{}: {e}", self.plant.display())))?
            .dof();
        let mut contenders = Study::default_contenders(&self.plant, &self.controllers).map_err(Failure::input)?;
        if !self.contenders.is_empty() {
            if let Some(unknown) = self.contenders.iter().find(|id| !contenders.iter().any(|c| &c.id == *id)) {
                let known: Vec<&str> = contenders.iter().map(|c| c.id.as_str()).collect();
                return Err(Failure::input(format!("--contenders {unknown}: not among {}", known.join(", "))));
            }
            contenders.retain(|c| self.contenders.contains(&c.id));
        }
        let mut levels = self.levels.clone();
        levels.sort_by(f64::total_cmp);
        levels.dedup();
        let timing_level = match self.timing_level {
            Some(l) => positive("--timing-level", l)?,
            None => levels[levels.len() / 2],
        };
        let mut experiments: Vec<Experiment> = Vec::new();
        for spec in &self.timings {
            let (timing, at) = match spec.split_once('@') {
                Some((t, l)) => {
                    let l: f64 = l
                        .parse()
                        .ok()
                        .filter(|l: &f64| l.is_finite() && *l > 0.0)
                        .ok_or_else(|| Failure::input(format!("--timings {spec}: @{l} is not a noise power")))?;
                    (t, Some(l))
                }
                None => (spec.as_str(), None),
            };
            let timing = Timing::parse(timing).map_err(|e| Failure::input(format!("--timings {e}")))?;
            let levels = match (at, &timing) {
                (Some(l), _) => vec![l],
                (None, Timing::Wall | Timing::Ideal) => levels.clone(),
                (None, _) => vec![timing_level],
            };
            match experiments.iter_mut().find(|e| e.timing == timing) {
                Some(e) => {
                    e.levels.extend(levels);
                    e.levels.sort_by(f64::total_cmp);
                    e.levels.dedup();
                }
                None => experiments.push(Experiment { timing, levels }),
            }
        }
        let study = Study {
            plant: self.plant.clone(),
            rate_hz: self.rate,
            duration_s: self.duration,
            window_start_s: window,
            initial: vec![0.0; dof],
            seeds: (1..=self.seeds).collect(),
            contenders,
            experiments,
            timing_model: self.timing_model.clone(),
        };
        study.check().map_err(Failure::input)?;
        Ok(study)
    }
}
