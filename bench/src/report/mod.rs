//! The study's report in its directory: `report.md` for people,
//! `results.json` and `results.csv` for machines, and SVG figures.

mod figures;
mod markdown;
mod tables;

use std::path::{Path, PathBuf};

use crate::analysis::{Analysis, RunResult};
use crate::study::Study;

/// What the report is made from.
pub struct Inputs<'a> {
    /// The plan.
    pub study: &'a Study,
    /// Every planned run that has a summary.
    pub results: &'a [RunResult],
    /// Runs planned in all.
    pub planned: usize,
    /// Cells (with their predictions) and rankings.
    pub analysis: &'a Analysis,
    /// Where the timing model came from.
    pub model_note: String,
    /// Recordings for Rerun, by what they show (paths relative to the report).
    pub recordings: &'a [(String, PathBuf)],
}

impl Inputs<'_> {
    /// The runs of one experiment at one level.
    pub fn runs_of(&self, experiment: usize, level: f64) -> Vec<&RunResult> {
        self.results.iter().filter(|r| r.planned.experiment == experiment && r.planned.level == level).collect()
    }
}

/// Writes every file of the report into `dir`; returns their paths.
pub fn write(dir: &Path, inputs: &Inputs) -> Result<Vec<PathBuf>, String> {
    let mut files = vec![
        ("report.md".to_string(), markdown::report(inputs)),
        ("results.json".to_string(), tables::json(inputs)?),
        ("results.csv".to_string(), tables::csv(inputs)),
    ];
    files.extend(figures::all(inputs));
    files
        .into_iter()
        .map(|(name, text)| {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
            Ok(path)
        })
        .collect()
}

/// A number for tables: 3 significant digits in exponent form.
fn sci(v: f64) -> String {
    if v.is_finite() { format!("{v:.2e}") } else { "—".into() }
}

/// The name of coordinate `i` (from the first run that has one).
fn coordinate_names(results: &[RunResult]) -> Vec<String> {
    results.first().map_or_else(Vec::new, |r| r.summary.outcome.coordinates.iter().map(|c| c.name.clone()).collect())
}
