//! plant-proc's run summary (its `--summary` JSON), read back.

use std::path::Path;

pub use plant_proc::run::Summary as RunSummary;

/// Reads a summary file; `None` if it is absent, and an error naming the
/// file if it cannot be read or parsed.
pub fn load(path: &Path) -> Result<Option<RunSummary>, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    serde_json::from_str(&text).map(Some).map_err(|e| format!("{}: not a run summary: {e}", path.display()))
}
