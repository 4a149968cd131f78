//! One run of the plant: the simulated plant with its tick policy,
//! statistics and traces, advanced tick by tick. Every loop of `plant-proc`
//! and the in-process reference loop drive it the same way: publish
//! [`Run::measurement`], [`Run::admit`] the commands that arrive, and
//! [`Run::close`] the tick.

use bus::message::{Command, OwnedState, StateHeader};
use serde::{Deserialize, Serialize};

use crate::policy::{Notice, PolicyConfig, TickPolicy};
use crate::sim::PlantSim;
use crate::stats::{Outcome, RunStats, Timing};
use crate::timing::{TimingTrace, TraceHeader};
use crate::trace::Trace;

/// A run in progress.
#[derive(Debug)]
pub struct Run {
    sim: PlantSim,
    policy: TickPolicy,
    stats: RunStats,
    trace: Option<Trace>,
    names: Vec<String>,
    window_s: [f64; 2],
    /// The state at the start of the tick being closed (reused).
    start: OwnedState,
}

/// What a run keeps besides its summary.
#[derive(Debug, Clone, Default)]
pub struct Keep {
    /// Every tick's state and input, for this many ticks.
    pub trace_ticks: Option<usize>,
    /// The timing trace, for this many ticks, with this header.
    pub timing: Option<(TraceHeader, usize)>,
}

/// The summary file (`--summary`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `--label`, if given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// The plant file.
    pub plant: String,
    /// `wall` or `lockstep`.
    pub mode: String,
    /// Ticks per second.
    pub rate_hz: u32,
    /// Ticks asked for.
    pub ticks_planned: u64,
    /// Initial positions.
    pub initial: Vec<f64>,
    /// Whether every planned tick ran.
    pub completed: bool,
    /// Why not, if not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The deterministic figures.
    pub outcome: Outcome,
    /// The measured figures (differ between runs).
    pub timing: Timing,
}

impl Run {
    /// A run of `sim` under the tick policy `policy` whose steady-state
    /// window is `window_s` (simulated seconds), keeping what `keep` says.
    pub fn new(sim: PlantSim, names: Vec<String>, window_s: [f64; 2], policy: PolicyConfig, keep: Keep) -> Self {
        let (n, m) = (sim.plant().dof(), sim.plant().inputs());
        Self {
            stats: RunStats::new(n, m, (window_s[0] * 1e9).round() as u64),
            trace: keep.trace_ticks.map(|t| Trace::with_capacity(n, m, t)),
            policy: TickPolicy::new(policy, keep.timing.map(|(h, t)| TimingTrace::with_capacity(h, t))),
            start: OwnedState { header: sim.header(), values: vec![0.0; 2 * n] },
            sim,
            names,
            window_s,
        }
    }

    /// The simulated plant.
    pub fn sim(&self) -> &PlantSim {
        &self.sim
    }

    /// The statistics, for the commands' and the clock's figures.
    pub fn stats_mut(&mut self) -> &mut RunStats {
        &mut self.stats
    }

    /// The measurement of the current tick: its header and its two parts
    /// (positions, velocities), as the plant publishes them.
    pub fn measurement(&self) -> (StateHeader, [&[f64]; 2]) {
        (self.sim.header(), [self.sim.q(), self.sim.qd()])
    }

    /// The measurement of the current tick into `out` (reusing its buffer).
    pub fn measure(&self, out: &mut OwnedState) {
        out.header = self.sim.header();
        out.values.clear();
        out.values.extend_from_slice(self.sim.q());
        out.values.extend_from_slice(self.sim.qd());
    }

    /// Takes in `command`, arrived `at_ns` after the start of tick 0 and
    /// `latency_ns` after its measurement was published, while the current
    /// tick is being closed ([`TickPolicy::admit`]).
    pub fn admit(&mut self, command: &Command<'_>, at_ns: u64, latency_ns: u64, notify: &mut dyn FnMut(Notice)) {
        let k = self.sim.tick();
        self.policy.admit(&mut self.stats, k, command, at_ns, latency_ns, notify);
    }

    /// Closes the current tick (the plant woke `late_ns` after its end):
    /// integrates it under what the policy applies and records it (the state
    /// at its start, the input held at its end).
    pub fn close(&mut self, late_ns: u64, notify: &mut dyn FnMut(Notice)) {
        let mut start = std::mem::take(&mut self.start);
        self.measure(&mut start);
        let (k, t) = (self.sim.tick(), self.sim.sim_time_ns(self.sim.tick()));
        let switches = self.policy.close(&mut self.stats, k, late_ns, notify);
        self.sim.advance(switches);
        let view = start.view();
        self.stats.tick(t, view.positions(), self.sim.input());
        if let Some(trace) = &mut self.trace {
            trace.push(k, view.positions(), view.velocities(), self.sim.input());
        }
        self.start = start;
    }

    /// The deterministic figures so far.
    pub fn outcome(&self) -> Outcome {
        self.stats.outcome(&self.names, self.sim.q(), self.window_s)
    }

    /// The measured figures so far.
    pub fn timing(&self, usage: bus::os::Usage, wall_s: f64) -> Timing {
        self.stats.timing(usage, wall_s)
    }

    /// The timing trace, if kept.
    pub fn timing_trace(&self) -> Option<&TimingTrace> {
        self.policy.trace()
    }

    /// The trace as CSV, if kept.
    pub fn trace_csv(&self) -> Option<String> {
        self.trace.as_ref().map(|t| t.to_csv(&self.names))
    }
}
