//! Timing as data: what the plant saw of the loop's timing, tick by tick
//! ([`TimingTrace`], written by `plant-proc --timing-trace`), the schedule
//! a lockstep run replays from it ([`Schedule`]), and the synthetic timing
//! fitted from a trace or given by a model file ([`fit`], [`synthesize`]).
//!
//! # The trace file
//!
//! Text, one line per tick, so a person can read it and a diff shows where
//! two runs' timing parted:
//!
//! ```text
//! # pdp-timing-trace 1
//! # rate_hz 1000
//! # ticks 3
//! # mode wall
//! tick,late_ns,state,arrivals
//! 0,48211,on-time,0@70412
//! 1,51002,missed,
//! 2,60113,on-time,1@18870;2@73220
//! ```
//!
//! - `late_ns`: how late the plant woke for the tick's end (wall mode; a
//!   stall is a wake-up ten or more ticks late);
//! - `state`: `on-time` (the tick's own command arrived before its end),
//!   `missed` (it did not: the plant held its input), `safe` (the
//!   watchdog's safe state);
//! - `arrivals`: every command the plant took in while closing the tick,
//!   in order, as `seq@offset_ns`, the offset from the start of the tick
//!   (here command 1 came 18.9 µs into tick 2: a miss of tick 1). A tick
//!   whose command appears in no row never reached the plant: its sample
//!   was lost on the way (a relay reads the newest sample of its input,
//!   so of a burst after a stall only the last gets through).
//!
//! Recording keeps two preallocated vectors and costs a few stores per
//! tick; the file is written at the end of the run.

mod fit;
mod schedule;
mod synthesize;
mod text;

pub use fit::fit;
pub use schedule::Schedule;
pub use synthesize::{Ingredients, synthesize};

/// What the policy made of a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TickState {
    /// Its command arrived before the tick ended.
    OnTime,
    /// It did not: the plant held its input.
    Missed,
    /// The watchdog's safe state.
    Safe,
}

impl TickState {
    /// Its name in the file.
    pub fn name(self) -> &'static str {
        match self {
            Self::OnTime => "on-time",
            Self::Missed => "missed",
            Self::Safe => "safe",
        }
    }
}

/// A command taken in while the plant closed tick `tick`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arrival {
    /// The tick being closed.
    pub tick: u64,
    /// The tick it answers.
    pub seq: u64,
    /// When it arrived, ns after the start of tick 0.
    pub at_ns: u64,
}

/// Where the trace came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TraceHeader {
    /// Ticks per second.
    pub rate_hz: u32,
    /// `wall`, `lockstep`, `replay` or `synthetic`.
    pub mode: String,
}

/// The timing of a run, tick by tick.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingTrace {
    /// Rate and mode.
    pub header: TraceHeader,
    late_ns: Vec<u64>,
    states: Vec<TickState>,
    arrivals: Vec<Arrival>,
    /// Records that did not fit in the preallocated room.
    overflow: u64,
}

impl TimingTrace {
    /// Room for `ticks` ticks (and as many arrivals, plus a margin), so that
    /// recording never allocates.
    pub fn with_capacity(header: TraceHeader, ticks: usize) -> Self {
        Self {
            header,
            late_ns: Vec::with_capacity(ticks),
            states: Vec::with_capacity(ticks),
            arrivals: Vec::with_capacity(ticks + 1024),
            overflow: 0,
        }
    }

    /// A command taken in.
    pub fn arrived(&mut self, a: Arrival) {
        if self.arrivals.len() < self.arrivals.capacity() {
            self.arrivals.push(a);
        } else {
            self.overflow += 1;
        }
    }

    /// The current tick closed: the plant woke `late_ns` late, in `state`.
    pub fn closed(&mut self, late_ns: u64, state: TickState) {
        if self.late_ns.len() < self.late_ns.capacity() {
            self.late_ns.push(late_ns);
            self.states.push(state);
        } else {
            self.overflow += 1;
        }
    }

    /// Ticks recorded.
    pub fn ticks(&self) -> u64 {
        self.late_ns.len() as u64
    }

    /// One tick, ns.
    pub fn period_ns(&self) -> u64 {
        1_000_000_000 / u64::from(self.header.rate_hz.max(1))
    }

    /// How late the plant woke for tick `k`.
    pub fn late_ns(&self, k: u64) -> u64 {
        self.late_ns[k as usize]
    }

    /// The state of tick `k`.
    pub fn state(&self, k: u64) -> TickState {
        self.states[k as usize]
    }

    /// Every arrival, in order.
    pub fn arrivals(&self) -> &[Arrival] {
        &self.arrivals
    }

    /// Whether every record fitted (a trace that overflowed cannot be replayed).
    pub fn is_complete(&self) -> bool {
        self.overflow == 0
    }

    /// Counts of the ticks by state: on time, missed, safe.
    pub fn state_counts(&self) -> [u64; 3] {
        let count = |s| self.states.iter().filter(|t| **t == s).count() as u64;
        [count(TickState::OnTime), count(TickState::Missed), count(TickState::Safe)]
    }
}

#[cfg(test)]
mod tests;
