//! Who is in a domain: the iceoryx2 node of each process that joined it.
//! A process killed with SIGKILL leaves its node behind, reported dead
//! (iceoryx2 holds a file lock per node, and the kernel releases it with the
//! process), until a process of the domain removes its resources.

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

use super::{BusError, Domain};

/// One process of a domain.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Member {
    /// The node's name: the program's (`plant-proc`, `controller-proc`, ...).
    pub name: String,
    /// The process id.
    pub pid: i32,
    /// Whether the process is alive.
    pub alive: bool,
}

impl std::fmt::Display for Member {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} (pid {}, {})", self.name, self.pid, if self.alive { "alive" } else { "dead" })
    }
}

/// The processes of `domain`, alive and dead (nodes whose state cannot be
/// read, another user's, are left out).
pub fn members(domain: &Domain) -> Result<Vec<Member>, BusError> {
    let mut found = Vec::new();
    Node::<ipc::Service>::list(&domain.config(), |state| {
        let (view, alive): (&dyn NodeView, bool) = match &state {
            NodeState::Alive(view) => (view, true),
            NodeState::Dead(view) => (view, false),
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => return CallbackProgression::Continue,
        };
        if let Some(details) = view.details() {
            found.push(Member { name: details.name().as_str().to_owned(), pid: details.process_id().value(), alive });
        }
        CallbackProgression::Continue
    })
    .map_err(|e| BusError::new("list nodes", e))?;
    Ok(found)
}

/// The node ids of the live processes of `domain` (of the dead ones, if
/// not `alive`).
pub fn ids(domain: &Domain, alive: bool) -> Result<Vec<iceoryx2::identifiers::UniqueNodeId>, BusError> {
    let mut found = Vec::new();
    Node::<ipc::Service>::list(&domain.config(), |state| {
        match &state {
            NodeState::Alive(view) if alive => found.push(*view.id()),
            NodeState::Dead(view) if !alive => found.push(*view.id()),
            _ => {}
        }
        CallbackProgression::Continue
    })
    .map_err(|e| BusError::new("list nodes", e))?;
    Ok(found)
}

/// Whether a live process of `domain` joined it as `name`.
pub fn is_alive(domain: &Domain, name: &str) -> Result<bool, BusError> {
    Ok(members(domain)?.iter().any(|m| m.alive && m.name == name))
}

/// The node name of plant-proc, the clock master: the others watch it.
pub const PLANT: &str = "plant-proc";
/// The node name of noise-proc.
pub const NOISE: &str = "noise-proc";
/// The node name of controller-proc.
pub const CONTROLLER: &str = "controller-proc";
/// The node name of the recorder.
pub const RECORDER: &str = "recorder";
/// The node name of a bridge to another host (on the controller's host,
/// the clock master's stand-in).
pub const BRIDGE: &str = "pdp-bridge";
