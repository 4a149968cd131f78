//! The flags of `noise-study`, checked into a [`Study`].

use std::path::PathBuf;

use bench::study::Study;
use clap::{Args, Parser, Subcommand, ValueEnum};
use wire::cli::Failure;

/// The noise-robustness study of PDP against LQR (paper Fig. 8) through the
/// process stack: plan its runs, or report on them.
#[derive(Debug, Parser)]
#[command(name = "noise-study", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write DIR/study.json and print the runs, one tab-separated line each:
    /// id, controller file, velocity, position power, velocity power, seed, summary file.
    Plan(PlanArgs),
    /// Write the report (report.md, results.json, results.csv, figures) from DIR's runs.
    Report {
        /// The study's directory.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Mode {
    /// On the wall clock (realistic timing).
    Wall,
    /// Deterministic lockstep.
    Lockstep,
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Plant file.
    #[arg(long, default_value = "plants/dip-cart.toml")]
    pub plant: PathBuf,
    /// Where the plant's controller files are (<plant>-pdp-paper.toml, -pdp-optimized, -lqr).
    #[arg(long, default_value = "controllers")]
    pub controllers: PathBuf,
    #[arg(long, value_enum, default_value_t = Mode::Wall)]
    pub mode: Mode,
    /// Tick rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Length of each run, s.
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Start of the steady-state window, s (default: a fifth of the run, 1 to 5 s).
    #[arg(long)]
    pub window_start: Option<f64>,
    /// Position noise powers, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1e-12,1e-11,1e-10,1e-9,1e-8,1e-7,1e-6,1e-5")]
    pub levels: Vec<f64>,
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
    /// Velocity noise power as a multiple of the position noise power.
    #[arg(long, default_value_t = 1.0)]
    pub velocity_power_ratio: f64,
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
        if !(self.velocity_power_ratio.is_finite() && self.velocity_power_ratio >= 0.0) {
            return Err(Failure::input(format!("--velocity-power-ratio {}: must be >= 0", self.velocity_power_ratio)));
        }
        if self.seeds == 0 {
            return Err(Failure::input("--seeds 0: needs at least one seed"));
        }
        let window = self.window_start.unwrap_or((self.duration / 5.0).clamp(1.0, 5.0).min(self.duration / 2.0));
        if !(window >= 0.0 && window < self.duration) {
            return Err(Failure::input(format!("--window-start {window}: must be in [0, {}) s", self.duration)));
        }
        let file = wire::PlantFile::load(&self.plant)?;
        let dof = models::Plant::try_from_file(&file)
            .map_err(|e| Failure::input(format!("{}: {e}", self.plant.display())))?
            .dof();
        let contenders = Study::default_contenders(&self.plant, &self.controllers).map_err(Failure::input)?;
        let mut levels = self.levels.clone();
        levels.sort_by(f64::total_cmp);
        levels.dedup();
        Ok(Study {
            plant: self.plant.clone(),
            mode: match self.mode {
                Mode::Wall => "wall".into(),
                Mode::Lockstep => "lockstep".into(),
            },
            rate_hz: self.rate,
            duration_s: self.duration,
            window_start_s: window,
            initial: vec![0.0; dof],
            velocity_power_ratio: self.velocity_power_ratio,
            levels,
            seeds: (1..=self.seeds).collect(),
            contenders,
        })
    }
}
