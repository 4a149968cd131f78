//! The study's plan: which controllers, noise levels and seeds, and one
//! stack run (with its summary file) for each combination.
//!
//! Runs are ordered level by level, seed by seed, with every controller's
//! run of one (level, seed) next to each other: they share the noise
//! sequence (noise-proc's samples depend only on the seed), so the
//! comparison is paired, and on the wall clock they share the machine's
//! conditions of that moment.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Where a controller's velocities come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Velocity {
    /// It reads none (PDP).
    None,
    /// A noisy velocity sensor.
    Sensor,
    /// Backward differences of the noisy positions over one tick.
    Difference,
}

impl Velocity {
    /// Its name in study.json and results.csv.
    pub fn name(self) -> &'static str {
        match self {
            Velocity::None => "none",
            Velocity::Sensor => "sensor",
            Velocity::Difference => "difference",
        }
    }

    /// controller-proc's `--velocity` value (PDP ignores it).
    pub fn flag(self) -> &'static str {
        match self {
            Velocity::None | Velocity::Sensor => "sensor",
            Velocity::Difference => "difference",
        }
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
}

/// The whole study, as `study.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// The plant file.
    pub plant: PathBuf,
    /// `wall` or `lockstep`.
    pub mode: String,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Length of each run, s.
    pub duration_s: f64,
    /// Start of the steady-state window, s.
    pub window_start_s: f64,
    /// Initial positions (at rest).
    pub initial: Vec<f64>,
    /// Velocity noise power as a multiple of the position noise power.
    pub velocity_power_ratio: f64,
    /// Position noise powers, rad² s.
    pub levels: Vec<f64>,
    /// Seeds of noise-proc.
    pub seeds: Vec<u64>,
    /// The controllers.
    pub contenders: Vec<Contender>,
}

/// One planned stack run.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRun {
    /// `pdp-paper_1e-9_s3`.
    pub id: String,
    /// Index into [`Study::contenders`].
    pub contender: usize,
    /// Position noise power.
    pub level: f64,
    /// noise-proc's seed.
    pub seed: u64,
    /// Where its summary goes.
    pub summary: PathBuf,
}

impl Study {
    /// The contenders for a plant by the repository's naming: in
    /// `controllers`, `<plant>-pdp-paper.toml`, `<plant>-pdp-optimized.toml`
    /// (the designer's optimized design) and `<plant>-lqr.toml`, the last
    /// once with a velocity sensor and once with differenced positions.
    /// Files that do not exist are left out; there must be a PDP and an LQR.
    pub fn default_contenders(plant: &Path, controllers: &Path) -> Result<Vec<Contender>, String> {
        let stem =
            plant.file_stem().and_then(|s| s.to_str()).ok_or_else(|| format!("{}: no file name", plant.display()))?;
        let file = |suffix: &str| controllers.join(format!("{stem}-{suffix}.toml"));
        let candidates = [
            ("pdp-paper", "PDP (paper's design)", "pdp-paper", Velocity::None),
            ("pdp-optimized", "PDP (optimized design)", "pdp-optimized", Velocity::None),
            ("lqr-sensor", "LQR, velocity sensor", "lqr", Velocity::Sensor),
            ("lqr-difference", "LQR, differenced positions", "lqr", Velocity::Difference),
        ];
        let contenders: Vec<Contender> = candidates
            .iter()
            .filter(|c| file(c.2).is_file())
            .map(|&(id, label, suffix, velocity)| Contender {
                id: id.into(),
                label: label.into(),
                file: file(suffix),
                velocity,
            })
            .collect();
        let has = |pdp: bool| contenders.iter().any(|c| (c.velocity == Velocity::None) == pdp);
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

    /// Every run of the study, in the order they are run; summaries under `dir/runs`.
    pub fn runs(&self, dir: &Path) -> Vec<PlannedRun> {
        let mut runs = Vec::new();
        for &level in &self.levels {
            for &seed in &self.seeds {
                for (contender, c) in self.contenders.iter().enumerate() {
                    let id = format!("{}_{level:e}_s{seed}", c.id);
                    let summary = dir.join("runs").join(format!("{id}.json"));
                    runs.push(PlannedRun { id, contender, level, seed, summary });
                }
            }
        }
        runs
    }

    /// Reads `study.json`.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: not a study plan: {e}", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study() -> Study {
        let c = |id: &str, velocity| Contender { id: id.into(), label: id.into(), file: "x.toml".into(), velocity };
        Study {
            plant: "plants/dip-cart.toml".into(),
            mode: "lockstep".into(),
            rate_hz: 1000.0,
            duration_s: 10.0,
            window_start_s: 2.0,
            initial: vec![0.0, 0.0],
            velocity_power_ratio: 1.0,
            levels: vec![1e-10, 1e-9],
            seeds: vec![1, 2, 3],
            contenders: vec![c("pdp", Velocity::None), c("lqr", Velocity::Sensor)],
        }
    }

    #[test]
    fn runs_pair_the_controllers_on_each_noise_sequence() {
        let runs = study().runs(Path::new("out/x"));
        assert_eq!(runs.len(), 12);
        assert_eq!((runs[0].id.as_str(), runs[1].id.as_str()), ("pdp_1e-10_s1", "lqr_1e-10_s1"));
        assert_eq!(runs[11].summary, Path::new("out/x/runs/lqr_1e-9_s3.json"));
        let ids: std::collections::HashSet<_> = runs.iter().map(|r| &r.id).collect();
        assert_eq!(ids.len(), runs.len(), "ids are unique");
    }

    #[test]
    fn the_repository_has_the_pendulum_contenders() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let c = Study::default_contenders(&root.join("plants/dip-cart.toml"), &root.join("controllers")).unwrap();
        let ids: Vec<&str> = c.iter().map(|c| c.id.as_str()).collect();
        assert_eq!(ids, ["pdp-paper", "pdp-optimized", "lqr-sensor", "lqr-difference"]);
        let missing = Study::default_contenders(&root.join("plants/nowhere.toml"), &root.join("controllers"));
        assert!(missing.unwrap_err().contains("nowhere-pdp-paper.toml"));
    }
}
