//! The messages on the bus: a plain `#[repr(C)]` header (each with an
//! explicit iceoryx2 type name, so two binaries agree on it) followed by a
//! slice of `f64` values as long as the plant needs: 2n for a state, m for
//! a command, none for an event. The plant sizes its samples at start
//! (iceoryx2's slice payloads; see [`crate::port`]), so the bus carries a
//! structure of any size, still zero-copy. Every message carries its tick,
//! the simulated time and a monotonic timestamp of each hop, so latency and
//! staleness are measured, not guessed.
//!
//! A received [`Message`] borrows its values from shared memory; an
//! [`Owned`] one holds them in a buffer of its own, allocated once and
//! reused tick after tick.

use std::ops::{Deref, DerefMut};

use iceoryx2::prelude::ZeroCopySend;

/// The fixed part of a message, in shared memory before its values.
pub trait Header: std::fmt::Debug + Copy + Default + ZeroCopySend + 'static {}

/// `StateHeader::flags`: the last sample of the run; no command is expected
/// for it, and consumers exit after it.
pub const FLAG_END_OF_RUN: u32 = 1;

/// `CLOCK_MONOTONIC` timestamps, ns, of each hop of one tick (0: not yet).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("pdp::HopStamps")]
pub struct HopStamps {
    /// The plant published the measurement.
    pub plant_publish_ns: u64,
    /// The noise injector published the sensor sample.
    pub noise_publish_ns: u64,
    /// The controller published the command.
    pub command_publish_ns: u64,
}

/// The header of a state `(q, q')` at tick `seq`: the plant's measurement
/// (true state) or the sensor sample (with noise). Its values are q, then q'.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pdp::StateHeader")]
pub struct StateHeader {
    /// Tick number k.
    pub seq: u64,
    /// Simulated time `k / rate`, ns.
    pub sim_time_ns: u64,
    /// Coordinates n (the sample has 2n values).
    pub dof: u32,
    /// [`FLAG_END_OF_RUN`] or 0.
    pub flags: u32,
    /// Hop timestamps.
    pub stamps: HopStamps,
}
impl Header for StateHeader {}

/// The header of the command `u_k` for tick `seq`; its values are u.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pdp::CommandHeader")]
pub struct CommandHeader {
    /// The tick of the sample it answers.
    pub seq: u64,
    /// That sample's simulated time, ns.
    pub sim_time_ns: u64,
    /// Inputs m (the command has m values).
    pub inputs: u32,
    /// Reserved (0).
    pub reserved: u32,
    /// Hop timestamps, copied from the sample and completed.
    pub stamps: HopStamps,
}
impl Header for CommandHeader {}

/// A message as received: its header and its values (in shared memory).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Message<'a, H> {
    /// The header.
    pub header: H,
    /// The values.
    pub values: &'a [f64],
}

/// A message whose values live in a buffer of its own (built by a
/// process, or kept): allocated once, reused tick after tick.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Owned<H> {
    /// The header.
    pub header: H,
    /// The values.
    pub values: Vec<f64>,
}

impl<H: Copy> Owned<H> {
    /// The message, borrowing the values.
    pub fn view(&self) -> Message<'_, H> {
        Message { header: self.header, values: &self.values }
    }

    /// Becomes a copy of `message`, reusing the buffer (allocates only
    /// when the message is longer than any before).
    pub fn copy_from(&mut self, message: &Message<'_, H>) {
        self.header = message.header;
        self.values.clear();
        self.values.extend_from_slice(message.values);
    }
}

macro_rules! deref_to_header {
    ($($t:ty),*) => {$(
        impl<H> Deref for $t {
            type Target = H;
            fn deref(&self) -> &H {
                &self.header
            }
        }
        impl<H> DerefMut for $t {
            fn deref_mut(&mut self) -> &mut H {
                &mut self.header
            }
        }
    )*};
}
deref_to_header!(Message<'_, H>, Owned<H>);

/// A state sample as received.
pub type StateSample<'a> = Message<'a, StateHeader>;
/// A command as received.
pub type Command<'a> = Message<'a, CommandHeader>;
/// A state sample in a buffer of its own.
pub type OwnedState = Owned<StateHeader>;
/// A command in a buffer of its own.
pub type OwnedCommand = Owned<CommandHeader>;

impl StateSample<'_> {
    /// The coordinates in use: the header's `dof`, clamped to what the
    /// values hold (a foreign publisher's claim is not trusted).
    fn n(&self) -> usize {
        (self.dof as usize).min(self.values.len() / 2)
    }

    /// The positions q.
    pub fn positions(&self) -> &[f64] {
        &self.values[..self.n()]
    }

    /// The velocities q'.
    pub fn velocities(&self) -> &[f64] {
        &self.values[self.n()..2 * self.n()]
    }

    /// Whether this is the last sample of the run.
    pub fn is_end_of_run(&self) -> bool {
        self.flags & FLAG_END_OF_RUN != 0
    }

    /// Whether it is a whole sample of a plant of `dof` coordinates.
    pub fn is_of(&self, dof: usize) -> bool {
        self.dof as usize == dof && self.values.len() == 2 * dof
    }
}

impl StateHeader {
    /// Tick `seq` at `sim_time_ns` of a plant of `dof` coordinates, not yet
    /// stamped.
    pub fn new(seq: u64, sim_time_ns: u64, dof: usize) -> Self {
        Self { seq, sim_time_ns, dof: dof as u32, flags: 0, stamps: HopStamps::default() }
    }
}

impl OwnedState {
    /// Tick `seq` at `sim_time_ns` with state `(q, qd)`.
    pub fn new(seq: u64, sim_time_ns: u64, q: &[f64], qd: &[f64]) -> Self {
        Self { header: StateHeader::new(seq, sim_time_ns, q.len()), values: [q, qd].concat() }
    }
}

impl Command<'_> {
    /// The inputs (the header's count, clamped to what the values hold).
    pub fn input(&self) -> &[f64] {
        &self.values[..(self.inputs as usize).min(self.values.len())]
    }

    /// Whether the plant may apply it: `inputs` values, all finite.
    pub fn fits(&self, inputs: usize) -> bool {
        self.inputs as usize == inputs && self.values.len() == inputs && self.values.iter().all(|v| v.is_finite())
    }
}

impl CommandHeader {
    /// The header of a command of `inputs` inputs answering `sample`.
    pub fn answering(sample: &StateHeader, inputs: usize) -> Self {
        Self {
            seq: sample.seq,
            sim_time_ns: sample.sim_time_ns,
            inputs: inputs as u32,
            reserved: 0,
            stamps: sample.stamps,
        }
    }
}

impl OwnedCommand {
    /// A command of `inputs` zeros (a buffer for [`Self::answer`]).
    pub fn zeros(inputs: usize) -> Self {
        Self { header: CommandHeader { inputs: inputs as u32, ..CommandHeader::default() }, values: vec![0.0; inputs] }
    }

    /// The command `u` answering `sample`.
    pub fn answering(sample: &StateSample<'_>, u: &[f64]) -> Self {
        Self { header: CommandHeader::answering(&sample.header, u.len()), values: u.to_vec() }
    }

    /// Answers `sample` with the values `u` writes (into the buffer, whose
    /// length is the command's inputs): allocates nothing.
    pub fn answer(&mut self, sample: &StateSample<'_>, u: impl FnOnce(&mut [f64])) {
        self.header = CommandHeader::answering(&sample.header, self.values.len());
        u(&mut self.values);
    }
}

/// The bytes a state sample of `dof` coordinates takes in shared memory
/// (header and values).
pub const fn state_bytes(dof: usize) -> usize {
    size_of::<StateHeader>() + 2 * dof * size_of::<f64>()
}

/// The bytes a command of `inputs` inputs takes.
pub const fn command_bytes(inputs: usize) -> usize {
    size_of::<CommandHeader>() + inputs * size_of::<f64>()
}

/// What happened at the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum EventKind {
    /// The command for tick `seq` had not arrived by the next tick.
    DeadlineMiss = 1,
    /// The run ended after tick `seq`.
    EndOfRun = 2,
    /// The watchdog put the plant in its safe state at tick `seq`.
    WatchdogTrip = 3,
    /// Commands apply again from tick `seq` after a trip.
    WatchdogResume = 4,
    /// A command for tick `seq` was rejected (wrong size, non-finite value).
    CommandRejected = 5,
    /// A command for tick `seq` was clamped to the plant's input limit.
    CommandClamped = 6,
}

/// A plant event.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("pdp::PlantEvent")]
pub struct PlantEvent {
    /// The tick it concerns.
    pub seq: u64,
    /// That tick's simulated time, ns.
    pub sim_time_ns: u64,
    /// An [`EventKind`] as `u32`.
    pub kind: u32,
    /// Reserved (0).
    pub reserved: u32,
    /// `CLOCK_MONOTONIC` time of the event, ns.
    pub at_ns: u64,
}

impl Header for PlantEvent {}

impl PlantEvent {
    /// Event `kind` at tick `seq`.
    pub fn new(kind: EventKind, seq: u64, sim_time_ns: u64, at_ns: u64) -> Self {
        Self { seq, sim_time_ns, kind: kind as u32, reserved: 0, at_ns }
    }

    /// The kind, if known.
    pub fn kind(&self) -> Option<EventKind> {
        match self.kind {
            1 => Some(EventKind::DeadlineMiss),
            2 => Some(EventKind::EndOfRun),
            3 => Some(EventKind::WatchdogTrip),
            4 => Some(EventKind::WatchdogResume),
            5 => Some(EventKind::CommandRejected),
            6 => Some(EventKind::CommandClamped),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sizes the docs quote (docs/latency.md, `pdp-stack graph`), from
    /// the fields: no padding in the `#[repr(C)]` headers.
    #[test]
    fn a_header_is_48_bytes_and_the_cart_s_sample_80() {
        let stamps = 3 * 8;
        assert_eq!(size_of::<StateHeader>(), 8 + 8 + 4 + 4 + stamps);
        assert_eq!(size_of::<CommandHeader>(), 48);
        assert_eq!((state_bytes(2), command_bytes(1)), (80, 56));
        assert_eq!((state_bytes(50), state_bytes(200)), (848, 3248));
    }

    #[test]
    fn a_command_fits_only_with_the_right_size_and_finite_values() {
        let sample = OwnedState::new(3, 3_000_000, &[0.1, 0.2], &[0.0, 0.0]);
        let good = OwnedCommand::answering(&sample.view(), &[1.0]);
        assert!(good.view().fits(1) && !good.view().fits(2));
        let mut nan = good.clone();
        nan.values[0] = f64::NAN;
        assert!(!nan.view().fits(1));
        let mut lying = good.clone();
        lying.inputs = 99; // a foreign publisher's lie: clamped, refused, no panic
        assert_eq!(lying.view().input().len(), 1);
        assert!(!lying.view().fits(99) && !lying.view().fits(1));
        let mut short = sample.clone();
        short.dof = 1000;
        assert_eq!(short.view().positions().len(), 2);
        assert!(!short.view().is_of(1000) && sample.view().is_of(2));
    }

    #[test]
    fn a_state_splits_into_positions_and_velocities_and_a_buffer_is_reused() {
        let sample = OwnedState::new(1, 1, &[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]);
        let view = sample.view();
        assert_eq!((view.positions(), view.velocities()), (&[1.0, 2.0, 3.0][..], &[4.0, 5.0, 6.0][..]));
        let mut copy = OwnedState::default();
        copy.copy_from(&view);
        assert_eq!(copy, sample);
        let mut command = OwnedCommand::zeros(2);
        command.answer(&view, |u| u.copy_from_slice(&[7.0, 8.0]));
        assert_eq!((command.seq, command.view().input()), (1, &[7.0, 8.0][..]));
    }
}
