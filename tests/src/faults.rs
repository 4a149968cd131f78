//! Fault injection for the stack tests: SIGKILL a process of a domain by
//! PID, and watch the plant's events to time what follows.
#![allow(unsafe_code)]

use std::time::{Duration, Instant};

use bus::message::{EventKind, PlantEvent};
use bus::port::{EVENTS, MEASUREMENT};
use bus::{Bus, Domain, Inlet, os};

use crate::stack::stack_processes;

/// The PID of the live process of `program` (a binary name) in `domain`.
pub fn pid_of(program: &str, domain: &str) -> Option<i32> {
    stack_processes(domain)
        .into_iter()
        .find(|(_, cmdline)| cmdline.split('\0').next().is_some_and(|exe| exe.ends_with(&format!("/{program}"))))
        .map(|(pid, _)| pid)
}

/// Sends SIGKILL to `pid`; returns `CLOCK_MONOTONIC` just after, ns (the
/// process runs no further user code after the call returns).
pub fn sigkill(pid: i32) -> u64 {
    // SAFETY: kill(2) with a PID and a valid signal number has no memory effects.
    let done = unsafe { libc::kill(pid, libc::SIGKILL) };
    assert_eq!(done, 0, "kill -9 {pid}");
    os::monotonic_ns()
}

/// Waits until the plant of `domain` has published a measurement (joining
/// the domain for as long as that takes); panics after `timeout`.
pub fn first_measurement(domain: &str, timeout: Duration) {
    let domain = Domain::new(domain).expect("test domain");
    let bus = Bus::join(&domain, "test-first-measurement").expect("join the domain");
    let inlet = bus.inlet(MEASUREMENT, 1).expect("measurement inlet");
    let start = Instant::now();
    while inlet.drain(|_| {}).expect("drain") == 0 {
        assert!(start.elapsed() < timeout, "no measurement in {timeout:?}");
        inlet.wait(Duration::from_millis(20)).expect("wait");
    }
}

/// A subscriber to a domain's plant events (it joins the domain as a
/// process of its own: drop it before the launcher cleans the domain).
pub struct EventWatch {
    inlet: Inlet<PlantEvent>,
    _bus: Bus,
    /// Every event seen so far, in order.
    pub seen: Vec<PlantEvent>,
}

impl EventWatch {
    /// Subscribes to `domain`'s events.
    pub fn join(domain: &str) -> Self {
        let domain = Domain::new(domain).expect("test domain");
        let bus = Bus::join(&domain, "test-event-watch").expect("join the domain");
        let inlet = bus.inlet(EVENTS, bus::port::MAX_BUFFER).expect("events inlet");
        Self { inlet, _bus: bus, seen: Vec::new() }
    }

    /// Collects events until one of `kind` for which `wanted` holds comes
    /// (returned), or `timeout` passes (`None`).
    pub fn until(
        &mut self,
        kind: EventKind,
        wanted: impl Fn(&PlantEvent) -> bool,
        timeout: Duration,
    ) -> Option<PlantEvent> {
        let start = Instant::now();
        while start.elapsed() < timeout {
            self.inlet.wait(Duration::from_millis(20)).expect("wait for events");
            self.inlet.drain(|e| self.seen.push(e.header)).expect("drain events");
            if let Some(e) = self.seen.iter().find(|e| e.kind() == Some(kind) && wanted(e)) {
                return Some(*e);
            }
        }
        None
    }

    /// The plant's tick clock: `CLOCK_MONOTONIC` of its tick 0, ns, bounded
    /// from above by the events seen (an event of tick k is published after
    /// k's deadline, `t0 + (k + 1) period`; the earliest is nearly on time).
    pub fn clock_origin_ns(&self, period_ns: u64) -> u64 {
        self.seen.iter().map(|e| e.at_ns.saturating_sub((e.seq + 1) * period_ns)).min().expect("some events")
    }
}
