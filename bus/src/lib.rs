//! The bus between the stack's processes: iceoryx2 0.10
//! publish-subscribe, one service per stream, each paired with an event
//! service of the same name ("publish, then notify").
//!
//! - [`message`]: the message types: `#[repr(C)]` headers and values sized by the plant.
//! - [`port`]: the topics and their two ends, [`Outlet`] and [`Inlet`].
//! - [`board`]: the newest message of a control topic, for the loop's hops.
//! - [`lane`]: the same on a futex word and a slot of the writer's own,
//!   the hop at the operating system's floor.
//! - [`wake`]: how the processes wake each other ([`WakePath`]), and
//!   [`futex_event`], the futex wake-up as an iceoryx2 event concept.
//! - [`Domain`]: `--domain NAME`, the iceoryx2 prefix that keeps stacks apart.
//! - [`os`]: the clock (absolute-deadline sleeping, timer slack), `--rt`,
//!   termination signals, resource usage.
//! - [`handshake`]: the plant's start-up wait for the whole set.
//! - [`cleanup`]: a domain's files, and removing them after a run.
//! - [`nodes`]: the processes of a domain, alive or dead.
//! - [`relay`]: the loop of a process between two topics.

pub mod args;
pub mod board;
pub mod cleanup;
mod domain;
pub mod futex;
pub mod futex_event;
pub mod handshake;
pub mod lane;
pub mod message;
pub mod nodes;
pub mod os;
pub mod port;
pub mod relay;
pub mod wake;

use std::fmt;

pub use domain::{DEFAULT_DOMAIN, Domain};
pub use iceoryx2::prelude::ZeroCopySend;
pub use port::{Bus, Inlet, Outlet, Topic};
pub use wake::WakePath;

/// A bus operation failed: which one (a topic name or a step), and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what}: {message}")]
pub struct BusError {
    /// The topic or step.
    pub what: String,
    /// What went wrong.
    pub message: String,
}

impl BusError {
    fn new(what: &str, err: impl fmt::Debug) -> Self {
        Self { what: what.to_owned(), message: format!("{err:?}") }
    }

    fn message(what: &str, message: impl Into<String>) -> Self {
        Self { what: what.to_owned(), message: message.into() }
    }
}
