//! What a domain leaves on disk, and removing it once every process of the
//! domain has ended.
#![allow(unsafe_code)]

use std::path::{Path, PathBuf};

use iceoryx2::node::NodeCleanupFailure;
use iceoryx2::prelude::*;

use super::{BusError, Domain};

/// The directories iceoryx2 0.10 writes to on Linux.
const ROOTS: [&str; 2] = ["/dev/shm", "/tmp/iceoryx2"];

/// Every file of `domain` (its prefix) under `/dev/shm` and `/tmp/iceoryx2`.
pub fn files_of(domain: &Domain) -> Vec<PathBuf> {
    let prefix = domain.prefix();
    let mut found = Vec::new();
    for root in ROOTS {
        collect(Path::new(root), &prefix, &mut found);
    }
    found.sort();
    found
}

fn collect(dir: &Path, prefix: &str, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            collect(&path, prefix, found);
        } else if entry.file_name().to_string_lossy().starts_with(prefix) {
            found.push(path);
        }
    }
}

/// Whether every one of `files` has been left untouched for a second: with
/// no live process in the domain, they are what a dead run left; younger
/// ones may belong to a process joining right now.
pub fn settled(files: &[PathBuf]) -> bool {
    let age = |f: &PathBuf| std::fs::metadata(f).and_then(|m| m.modified()).ok()?.elapsed().ok();
    files.iter().all(|f| age(f).is_some_and(|a| a >= std::time::Duration::from_secs(1)))
}

/// Removes what dead processes of `domain` left behind and then the domain's
/// management segment (which iceoryx2 keeps by design), then any file of the
/// domain still there. Refuses while a process of the domain is alive. Returns the files that remain (none on
/// success).
pub fn remove_leftovers(domain: &Domain) -> Result<Vec<PathBuf>, BusError> {
    let config = domain.config();
    let mut alive = 0;
    let mut dead = Vec::new();
    Node::<ipc::Service>::list(&config, |state| {
        match state {
            NodeState::Alive(_) => alive += 1,
            NodeState::Dead(view) => dead.push(view),
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    })
    .map_err(|e| BusError::new("list nodes", e))?;
    if alive > 0 {
        return Err(BusError::message(
            "cleanup",
            format!("{alive} process(es) of domain {:?} are still running", domain.name()),
        ));
    }
    for view in dead {
        // Another process of the domain (a peer that saw the death) may
        // have removed them meanwhile.
        match view.try_remove_stale_resources() {
            Ok(()) | Err(NodeCleanupFailure::ResourcesAlreadyCleanedUp) => {}
            Err(e) => return Err(BusError::new("remove stale resources", e)),
        }
    }
    // SAFETY: no process of this domain is alive (checked above), which is
    // the condition iceoryx2 states for removing the management segment.
    unsafe { iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(&config) }
        .map_err(|e| BusError::new("remove management segment", e))?;
    // iceoryx2 removes a dead node's event connections as its own service
    // type names them; a node of the other wake path's type leaves its
    // connections behind. No process of the domain is alive: they go too.
    for file in files_of(domain) {
        let _ = std::fs::remove_file(file);
    }
    Ok(files_of(domain))
}
