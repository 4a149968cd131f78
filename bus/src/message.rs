//! The messages on the bus: plain `#[repr(C)]` structs, fixed capacity, no
//! pointers, each with an explicit iceoryx2 type name (so two binaries agree
//! on it; iceoryx2 also compares the size, so binaries built with another
//! capacity refuse each other's services). Every sample carries its tick, the simulated time and a monotonic
//! timestamp of each hop, so latency and staleness are measured, not guessed.

use iceoryx2::prelude::ZeroCopySend;

/// The most coordinates a message can carry: the 50-DOF chain and the
/// 20-storey building of `plants/` fit (a sample is then 1 KiB; the hops
/// copy it in and out of shared memory once each).
pub const MAX_COORDINATES: usize = 64;
/// The most inputs a message can carry.
pub const MAX_INPUTS: usize = 64;

/// Checks that a plant of `dof` coordinates and `inputs` inputs (from the
/// file `path`) fits in the messages; the reason in one line when not. The
/// designer takes larger plants; the stack's processes refuse them at start.
pub fn check_capacity(path: &std::path::Path, dof: usize, inputs: usize) -> Result<(), String> {
    if dof > MAX_COORDINATES || inputs > MAX_INPUTS {
        return Err(format!(
            "{}: {dof} coordinates and {inputs} inputs: the bus carries at most {MAX_COORDINATES} coordinates and {MAX_INPUTS} inputs",
            path.display()
        ));
    }
    Ok(())
}

/// `StateSample::flags`: the last sample of the run; no command is expected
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

/// A state `(q, q')` at tick `seq`: the plant's measurement (true state) or
/// the sensor sample (with noise).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pdp::StateSample")]
pub struct StateSample {
    /// Tick number k.
    pub seq: u64,
    /// Simulated time `k / rate`, ns.
    pub sim_time_ns: u64,
    /// Coordinates n in use.
    pub dof: u32,
    /// [`FLAG_END_OF_RUN`] or 0.
    pub flags: u32,
    /// Positions q (the first `dof`).
    pub q: [f64; MAX_COORDINATES],
    /// Velocities q' (the first `dof`).
    pub qd: [f64; MAX_COORDINATES],
    /// Hop timestamps.
    pub stamps: HopStamps,
}

impl StateSample {
    /// Tick `seq` at `sim_time_ns` with state `(q, qd)` (n = `q.len()` <=
    /// [`MAX_COORDINATES`]).
    pub fn new(seq: u64, sim_time_ns: u64, q: &[f64], qd: &[f64]) -> Self {
        let mut s = Self {
            seq,
            sim_time_ns,
            dof: q.len() as u32,
            flags: 0,
            q: [0.0; MAX_COORDINATES],
            qd: [0.0; MAX_COORDINATES],
            stamps: HopStamps::default(),
        };
        s.q[..q.len()].copy_from_slice(q);
        s.qd[..qd.len()].copy_from_slice(qd);
        s
    }

    /// The positions in use (a `dof` beyond the capacity, from a foreign
    /// publisher, is clamped rather than trusted).
    pub fn positions(&self) -> &[f64] {
        &self.q[..self.dof.min(MAX_COORDINATES as u32) as usize]
    }

    /// The velocities in use.
    pub fn velocities(&self) -> &[f64] {
        &self.qd[..self.dof.min(MAX_COORDINATES as u32) as usize]
    }

    /// Whether this is the last sample of the run.
    pub fn is_end_of_run(&self) -> bool {
        self.flags & FLAG_END_OF_RUN != 0
    }
}

/// The command `u_k` for tick `seq`.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pdp::Command")]
pub struct Command {
    /// The tick of the sample it answers.
    pub seq: u64,
    /// That sample's simulated time, ns.
    pub sim_time_ns: u64,
    /// Inputs m in use.
    pub inputs: u32,
    /// Reserved (0).
    pub reserved: u32,
    /// u (the first `inputs`).
    pub u: [f64; MAX_INPUTS],
    /// Hop timestamps, copied from the sample and completed.
    pub stamps: HopStamps,
}

impl Command {
    /// The command `u` answering `sample`.
    pub fn answering(sample: &StateSample, u: &[f64]) -> Self {
        let mut c = Self {
            seq: sample.seq,
            sim_time_ns: sample.sim_time_ns,
            inputs: u.len() as u32,
            reserved: 0,
            u: [0.0; MAX_INPUTS],
            stamps: sample.stamps,
        };
        c.u[..u.len()].copy_from_slice(u);
        c
    }

    /// The inputs in use.
    pub fn input(&self) -> &[f64] {
        &self.u[..self.inputs.min(MAX_INPUTS as u32) as usize]
    }

    /// Whether the plant may apply it: `inputs` values, all finite.
    pub fn fits(&self, inputs: usize) -> bool {
        inputs <= MAX_INPUTS && self.inputs as usize == inputs && self.input().iter().all(|v| v.is_finite())
    }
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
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
    /// the fields: no padding in the `#[repr(C)]` layouts.
    #[test]
    fn a_sample_is_1072_bytes_and_a_command_560() {
        let stamps = 3 * 8;
        assert_eq!(size_of::<StateSample>(), 8 + 8 + 4 + 4 + 2 * MAX_COORDINATES * 8 + stamps);
        assert_eq!(size_of::<StateSample>(), 1072);
        assert_eq!(size_of::<Command>(), 8 + 8 + 4 + 4 + MAX_INPUTS * 8 + stamps);
        assert_eq!(size_of::<Command>(), 560);
    }

    #[test]
    fn a_command_fits_only_with_the_right_size_and_finite_values() {
        let sample = StateSample::new(3, 3_000_000, &[0.1, 0.2], &[0.0, 0.0]);
        let good = Command::answering(&sample, &[1.0]);
        assert!(good.fits(1) && !good.fits(2));
        let mut nan = good;
        nan.u[0] = f64::NAN;
        assert!(!nan.fits(1));
        let mut oversized = good;
        oversized.inputs = 99; // a foreign publisher's lie: clamped, refused, no panic
        assert_eq!(oversized.input().len(), MAX_INPUTS);
        assert!(!oversized.fits(99));
        let mut lying = sample;
        lying.dof = 1000;
        assert_eq!(lying.positions().len(), MAX_COORDINATES);
    }
}
