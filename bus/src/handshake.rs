//! Start-up: the plant (the clock master) publishes tick 0 only when the
//! whole set is connected. Each consumer creates its inlet before its outlet,
//! so a publisher on a process's output topic means that process is
//! listening on its input. A recorder makes its inlets once every topic has
//! its publisher, the measurement's last, and an inlet's stream listener
//! comes after its subscriber connected. In a stack the recorder's is the
//! only stream inlet on the measurement, so a stream listener there means
//! the recorder keeps all that is sent from then on, even if it drains only
//! after the run has ended (another stream inlet, a test's, would count as
//! well). The schema (the header types, `f64` values) is iceoryx2's check
//! when a port opens; the size is checked here: the controller's command
//! outlet is made for its law's m inputs, which must be the plant's.

use std::time::{Duration, Instant};

use super::message::Header;
use super::port::{COMMAND, MEASUREMENT, SENSOR, Topic};
use super::{Bus, BusError, os};

/// Who must be connected before the first tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Expected {
    /// Subscribers of the measurement besides noise-proc (a recorder),
    /// each with its stream listener.
    pub extra_measurement_subscribers: usize,
    /// The plant's inputs m: the length of every command.
    pub inputs: usize,
}

/// Fails, naming both sizes, if a command publisher was made for another
/// number of inputs than the plant's.
fn check_command_length(bus: &Bus, inputs: usize) -> Result<(), BusError> {
    match bus.publisher_lengths(COMMAND)?.into_iter().find(|&len| len != inputs.max(1)) {
        Some(len) => Err(BusError::message(
            "start-up",
            format!(
                "controller-proc publishes commands of {len} inputs, but this plant has {inputs}: start every process with the same plant file"
            ),
        )),
        None => Ok(()),
    }
}

/// Waits (polling every 2 ms: start-up only, never in the loop) until
/// noise-proc and controller-proc are connected, and the extra subscribers
/// too. Fails after `timeout` or on SIGINT/SIGTERM, naming who is missing.
pub fn await_stack(bus: &Bus, expected: Expected, timeout: Duration) -> Result<(), BusError> {
    let start = Instant::now();
    loop {
        let (noise, _) = bus.peers(SENSOR)?;
        let (controller, _) = bus.peers(COMMAND)?;
        let (_, subscribers) = bus.peers(MEASUREMENT)?;
        let want = 1 + expected.extra_measurement_subscribers;
        let connected = bus.stream_listeners(MEASUREMENT)? >= expected.extra_measurement_subscribers;
        let mut missing = Vec::new();
        if noise == 0 {
            missing.push("noise-proc".to_owned());
        }
        if controller == 0 {
            missing.push("controller-proc".to_owned());
        }
        if subscribers < want || !connected {
            missing.push(if expected.extra_measurement_subscribers > 0 && noise > 0 {
                "the recorder".to_owned()
            } else {
                format!("{} of {want} measurement subscribers", want.saturating_sub(subscribers).max(1))
            });
        }
        if missing.is_empty() {
            return check_command_length(bus, expected.inputs);
        }
        if os::termination_requested() {
            return Err(BusError::message("start-up", "interrupted while waiting for the other processes"));
        }
        if start.elapsed() >= timeout {
            return Err(BusError::message(
                "start-up",
                format!(
                    "after {:.1} s still waiting for {} in domain {:?}",
                    timeout.as_secs_f64(),
                    missing.join(", "),
                    bus.domain().name()
                ),
            ));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Waits (polling every 2 ms: start-up only) until a live process publishes
/// on `topic` (`who`, named if none comes), and returns the message length
/// it was made for: how noise-proc, which reads no plant file, sizes its
/// sensor outlet from the plant's measurement. Fails after `timeout` or on
/// SIGINT/SIGTERM.
pub fn await_length<H: Header>(bus: &Bus, topic: Topic<H>, who: &str, timeout: Duration) -> Result<usize, BusError> {
    let start = Instant::now();
    loop {
        if let Some(len) = bus.publisher_lengths(topic)?.into_iter().max() {
            return Ok(len);
        }
        if os::termination_requested() {
            return Err(BusError::message("start-up", format!("interrupted while waiting for {who}")));
        }
        if start.elapsed() >= timeout {
            return Err(BusError::message(
                topic.name,
                format!(
                    "no publisher after {:.1} s (is {who} running in domain {:?}?)",
                    timeout.as_secs_f64(),
                    bus.domain().name()
                ),
            ));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}
