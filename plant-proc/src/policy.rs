//! The plant's tick policy (DESIGN.md, Timing): one state machine that
//! every loop feeds with the commands it received and the instants they
//! arrived, and that decides what the plant applies over each tick. The
//! wall loop feeds it from the clock, lockstep from the handshake, replay
//! from a timing trace, the in-process reference loop from a schedule; the
//! dynamics differ only by that data.
//!
//! Per command ([`TickPolicy::admit`]), arriving `at` ns after the start of
//! tick 0 and taken in during tick k:
//! - validation ([`crate::validate`]): rejected (wrong size, non-finite) or
//!   clamped to the input limit, each counted and announced;
//! - late if it arrived after its own tick ended (`at ≥ (seq + 1) T`);
//! - on time for tick k if it answers tick k and arrived before the tick
//!   ended;
//! - queued: it acts from its arrival instant on (zero-order hold), in
//!   the tick it arrived in or, if it arrived after that tick's end, from
//!   the start of the next.
//!
//! Per tick ([`TickPolicy::close`]): a tick without an on-time command is
//! a deadline miss (the plant holds what it had); after `W` consecutive
//! misses the watchdog puts the plant in its safe state ([`crate::watchdog`])
//! until on-time commands return. Everything is recorded in the timing
//! trace when one is kept ([`crate::timing`]).

use std::collections::VecDeque;

use bus::message::Command;

use crate::sim::Switches;
use crate::stats::RunStats;
use crate::timing::{Arrival, TickState, TimingTrace};
use crate::validate::{Verdict, validate};
use crate::watchdog::{AfterTrip, SafeState, Transition, Watchdog};

/// How the policy treats commands and misses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicyConfig {
    /// One tick, ns.
    pub period_ns: u64,
    /// The plant's inputs m.
    pub inputs: usize,
    /// Trips after this many consecutive misses (0: never).
    pub watchdog: u64,
    /// What the safe state applies.
    pub safe: SafeState,
    /// After a trip.
    pub after_trip: AfterTrip,
    /// Commands beyond it are clamped.
    pub input_limit: Option<f64>,
}

/// Something the loop announces (a plant event, a line on stderr).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Notice {
    /// No on-time command for this tick.
    Missed(u64),
    /// The watchdog's safe state from this tick on.
    Tripped(u64),
    /// Commands apply again from this tick.
    Resumed(u64),
    /// The command for tick `seq` was refused; the first of the run says why.
    Rejected {
        /// Its tick.
        seq: u64,
        /// How many so far.
        count: u64,
        /// The inputs its header claims (the plant's, unless that is what
        /// was wrong).
        inputs: u32,
        /// Whether it held that many values (a foreign publisher's command
        /// may not; lockstep keeps no values of such a command).
        whole: bool,
    },
    /// The command for tick `seq` starts a run of clamped ticks.
    Clamped {
        /// Its tick.
        seq: u64,
        /// How many clamped so far.
        count: u64,
    },
}

/// Commands waiting for their tick, and the room for one tick's switches:
/// preallocated, so the loops do not allocate.
const QUEUE: usize = 256;

/// The inputs of admitted commands, each with its arrival instant, in the
/// order they came: m values each, in buffers allocated once.
#[derive(Debug, Clone)]
struct Pending {
    at_ns: VecDeque<u64>,
    inputs: VecDeque<f64>,
}

impl Pending {
    fn new(m: usize) -> Self {
        Self { at_ns: VecDeque::with_capacity(QUEUE), inputs: VecDeque::with_capacity(QUEUE * m) }
    }

    /// Queues `u` from `at_ns`, each value clamped to `limit` if given
    /// (dropped when the queue is full).
    fn push(&mut self, at_ns: u64, u: &[f64], limit: Option<f64>) {
        if self.at_ns.len() < QUEUE {
            self.at_ns.push_back(at_ns);
            self.inputs.extend(u.iter().map(|v| limit.map_or(*v, |l| v.clamp(-l, l))));
        }
    }
}

/// The policy's state.
#[derive(Debug, Clone)]
pub struct TickPolicy {
    config: PolicyConfig,
    watchdog: Watchdog,
    pending: Pending,
    switches: Switches,
    zeros: Vec<f64>,
    on_time: bool,
    trace: Option<TimingTrace>,
}

impl TickPolicy {
    /// A policy of `config`; keeps a timing trace of `trace` ticks if given.
    pub fn new(config: PolicyConfig, trace: Option<TimingTrace>) -> Self {
        Self {
            watchdog: Watchdog::new(config.watchdog, config.after_trip),
            pending: Pending::new(config.inputs),
            switches: Switches::with_capacity(config.inputs, QUEUE),
            zeros: vec![0.0; config.inputs],
            config,
            on_time: false,
            trace,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &PolicyConfig {
        &self.config
    }

    /// The timing trace, if kept.
    pub fn trace(&self) -> Option<&TimingTrace> {
        self.trace.as_ref()
    }

    /// Takes in `command`, received during tick `k`, which arrived `at_ns`
    /// after the start of tick 0 and `latency_ns` after its measurement was
    /// published (for the statistics).
    pub fn admit(
        &mut self,
        stats: &mut RunStats,
        k: u64,
        command: &Command<'_>,
        at_ns: u64,
        latency_ns: u64,
        notify: &mut dyn FnMut(Notice),
    ) {
        if let Some(trace) = &mut self.trace {
            trace.arrived(Arrival { tick: k, seq: command.seq, at_ns });
        }
        let c = command;
        let limit = match validate(command, self.config.inputs, self.config.input_limit) {
            Verdict::Apply => None,
            Verdict::Clamped => {
                let (count, starts_run) = stats.clamped(c.seq);
                if starts_run {
                    notify(Notice::Clamped { seq: c.seq, count });
                }
                self.config.input_limit
            }
            Verdict::Reject => {
                let count = stats.rejected();
                let whole = command.values.len() == command.inputs as usize;
                notify(Notice::Rejected { seq: command.seq, count, inputs: command.inputs, whole });
                return;
            }
        };
        let period = self.config.period_ns;
        stats.command(c.seq, latency_ns, at_ns >= (c.seq + 1) * period);
        self.on_time |= c.seq == k && at_ns < (k + 1) * period;
        self.pending.push(at_ns, c.input(), limit);
    }

    /// Closes tick k (the plant woke `late_ns` after its end): the switches
    /// the plant applies over it, each from its arrival, or the safe state.
    pub fn close(&mut self, stats: &mut RunStats, k: u64, late_ns: u64, notify: &mut dyn FnMut(Notice)) -> &Switches {
        let period = self.config.period_ns;
        let (start, end) = (k * period, (k + 1) * period);
        let m = self.config.inputs;
        self.switches.clear();
        while let Some(&at) = self.pending.at_ns.front() {
            if at >= end {
                break;
            }
            self.pending.at_ns.pop_front();
            // Contiguous in place (a rotation when the ring wraps; no allocation).
            self.switches.push(at.saturating_sub(start), &self.pending.inputs.make_contiguous()[..m]);
            self.pending.inputs.drain(..m);
        }
        let on_time = std::mem::take(&mut self.on_time);
        if !on_time {
            stats.missed();
            notify(Notice::Missed(k));
        }
        match self.watchdog.observe(on_time) {
            Transition::Tripped => {
                stats.tripped(k);
                notify(Notice::Tripped(k));
            }
            Transition::Resumed => notify(Notice::Resumed(k)),
            Transition::Steady => {}
        }
        let state = if self.watchdog.is_safe() {
            stats.safe_tick();
            self.switches.clear();
            if self.config.safe == SafeState::Zero {
                self.switches.push(0, &self.zeros);
            }
            TickState::Safe
        } else if on_time {
            TickState::OnTime
        } else {
            TickState::Missed
        };
        if let Some(trace) = &mut self.trace {
            trace.closed(late_ns, state);
        }
        &self.switches
    }
}

#[cfg(test)]
mod tests;
