//! What a lockstep run applies tick by tick: which samples reach the
//! controller, and which commands the plant takes in while closing each
//! tick, arriving when. Plain lockstep is the ideal schedule (each command
//! at the start of its own tick, nothing lost); a replay follows a timing
//! trace, recorded on the wall clock or synthesized.

use super::{Arrival, TimingTrace};

/// The schedule of a lockstep run.
#[derive(Debug, Clone)]
pub enum Schedule {
    /// Command k at the start of tick k; every sample delivered.
    Ideal {
        /// One tick, ns.
        period_ns: u64,
    },
    /// As a trace says.
    Recorded(Box<Recorded>),
}

/// A trace indexed for replay.
#[derive(Debug, Clone)]
pub struct Recorded {
    trace: TimingTrace,
    /// `arrivals[first[k]..first[k + 1]]` are tick k's.
    first: Vec<usize>,
    delivered: Vec<bool>,
}

impl Schedule {
    /// Replays `trace` (which must be complete).
    pub fn recorded(trace: TimingTrace) -> Self {
        let ticks = trace.ticks() as usize;
        let (mut first, mut delivered) = (Vec::with_capacity(ticks + 1), vec![false; ticks]);
        let mut i = 0;
        for k in 0..ticks as u64 {
            first.push(i);
            while trace.arrivals().get(i).is_some_and(|a| a.tick == k) {
                delivered[trace.arrivals()[i].seq as usize] = true;
                i += 1;
            }
        }
        first.push(i);
        Self::Recorded(Box::new(Recorded { trace, first, delivered }))
    }

    /// Whether the sample of tick `seq` reaches the controller.
    pub fn delivered(&self, seq: u64) -> bool {
        match self {
            Self::Ideal { .. } => true,
            Self::Recorded(r) => r.delivered.get(seq as usize).copied().unwrap_or(false),
        }
    }

    /// The commands taken in while closing tick `k`, in order.
    pub fn arrivals(&self, k: u64) -> Arrivals<'_> {
        match self {
            Self::Ideal { period_ns } => Arrivals::One(Some(Arrival { tick: k, seq: k, at_ns: k * period_ns })),
            Self::Recorded(r) => {
                let range = r.first.get(k as usize..k as usize + 2).map_or(0..0, |w| w[0]..w[1]);
                Arrivals::Slice(r.trace.arrivals()[range].iter())
            }
        }
    }

    /// How late the plant woke for tick `k` (0 in the ideal schedule).
    pub fn late_ns(&self, k: u64) -> u64 {
        match self {
            Self::Ideal { .. } => 0,
            Self::Recorded(r) => r.trace.late_ns(k),
        }
    }

    /// The trace replayed, if any.
    pub fn trace(&self) -> Option<&TimingTrace> {
        match self {
            Self::Ideal { .. } => None,
            Self::Recorded(r) => Some(&r.trace),
        }
    }

    /// Why the trace cannot drive a run of `ticks` ticks at `rate_hz`, if it
    /// cannot (another rate, too few ticks, records lost when it was made).
    pub fn mismatch(&self, rate_hz: u32, ticks: u64) -> Option<String> {
        let trace = self.trace()?;
        if trace.header.rate_hz != rate_hz {
            return Some(format!("recorded at {} Hz, but this run is at {rate_hz} Hz", trace.header.rate_hz));
        }
        if trace.ticks() < ticks {
            return Some(format!("holds {} ticks, but this run has {ticks}", trace.ticks()));
        }
        if !trace.is_complete() {
            return Some("incomplete: records were lost when it was made".into());
        }
        None
    }
}

/// The arrivals of one tick.
#[derive(Debug, Clone)]
pub enum Arrivals<'a> {
    /// The ideal schedule's one command.
    One(Option<Arrival>),
    /// A trace's.
    Slice(std::slice::Iter<'a, Arrival>),
}

impl Iterator for Arrivals<'_> {
    type Item = Arrival;

    fn next(&mut self) -> Option<Arrival> {
        match self {
            Self::One(a) => a.take(),
            Self::Slice(s) => s.next().copied(),
        }
    }
}
