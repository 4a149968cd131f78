//! Reading the files a command is given.

use std::path::Path;

use models::{LinearPlant, Plant};
use wire::PlantFile;

use crate::error::CliError;

/// A plant file with its model and linearization.
pub struct LoadedPlant {
    pub file: PlantFile,
    pub plant: Plant,
    pub linear: LinearPlant,
}

/// Loads and validates a plant file, and linearizes it.
pub fn load_plant(path: &Path) -> Result<LoadedPlant, CliError> {
    let file = PlantFile::load(path)?;
    let plant = Plant::try_from_file(&file).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    let linear = plant.linearize();
    Ok(LoadedPlant { file, plant, linear })
}

/// Writes `text` to `path`, naming the file on failure.
pub fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|e| CliError::input(format!("{}: cannot write: {e}", path.display())))
}
