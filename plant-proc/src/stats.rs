//! The run summary: what the plant saw over the run and its steady-state
//! window, and how the loop kept time.
//!
//! Two parts. [`Outcome`] is a function of the dynamics only and so is
//! identical between lockstep runs; [`Timing`] (latencies, lateness, CPU)
//! is measured on the machine and differs from run to run.

use bus::os::Usage;
use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// Accumulates per-tick figures; allocates only in [`RunStats::new`].
#[derive(Debug, Clone)]
pub struct RunStats {
    window_start_ns: u64,
    window_ticks: u64,
    sum_sq_q: Vec<f64>,
    peak_q: Vec<f64>,
    sum_sq_u: Vec<f64>,
    ticks: u64,
    deadline_misses: u64,
    late_commands: u64,
    sequence_gaps: u64,
    rejected_commands: u64,
    clamped_commands: u64,
    last_clamped: Option<u64>,
    watchdog_trips: u64,
    safe_ticks: u64,
    first_trip_tick: Option<u64>,
    last_seq: Option<u64>,
    latency: Histogram<u64>,
    lateness: Histogram<u64>,
}

/// Percentiles of a latency, us (from a histogram with 3 significant digits).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Percentiles {
    /// How many values.
    pub count: u64,
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// Largest.
    pub max_us: f64,
}

/// One coordinate over the steady-state window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoordinateFigures {
    /// Its name in the plant file.
    pub name: String,
    /// Root mean square of q.
    pub rms: f64,
    /// Largest |q|.
    pub peak: f64,
    /// q at the end of the run.
    pub last: f64,
}

/// The deterministic part of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Ticks integrated.
    pub ticks: u64,
    /// The steady-state window, s of simulated time.
    pub window_s: [f64; 2],
    /// Ticks in the window.
    pub window_ticks: u64,
    /// Each coordinate over the window.
    pub coordinates: Vec<CoordinateFigures>,
    /// RMS of each input over the window.
    pub input_rms: Vec<f64>,
    /// `max_i |q_i|` at the end.
    pub final_max_abs_q: f64,
    /// Ticks whose command had not arrived by the next tick.
    pub deadline_misses: u64,
    /// Commands that arrived after their deadline (applied from arrival).
    pub late_commands: u64,
    /// Jumps in the command sequence (commands that never arrived).
    pub sequence_gaps: u64,
    /// Commands refused (wrong size, not finite): faults.
    pub rejected_commands: u64,
    /// Commands clamped to the plant's input limit (`--input-limit`).
    #[serde(default)]
    pub clamped_commands: u64,
    /// Times the watchdog put the plant in its safe state.
    #[serde(default)]
    pub watchdog_trips: u64,
    /// Ticks run in the safe state.
    #[serde(default)]
    pub safe_ticks: u64,
    /// The tick of the first trip, if any.
    #[serde(default)]
    pub first_trip_tick: Option<u64>,
}

/// The measured part of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Loop closure: measurement publish to command arrival.
    pub loop_latency: Percentiles,
    /// How late the plant woke for its ticks (wall mode).
    pub wake_lateness: Percentiles,
    /// The plant process's resource usage.
    pub usage: Usage,
    /// Wall-clock duration of the run, s.
    pub wall_s: f64,
}

impl RunStats {
    /// For a plant of `dof` coordinates and `inputs` inputs, with the window
    /// starting at `window_start_ns` of simulated time.
    pub fn new(dof: usize, inputs: usize, window_start_ns: u64) -> Self {
        // 1 ns .. 100 s: values beyond saturate, so recording never allocates.
        let histogram = || Histogram::new_with_bounds(1, 100_000_000_000, 3).unwrap_or_else(|_| unreachable!());
        Self {
            window_start_ns,
            window_ticks: 0,
            sum_sq_q: vec![0.0; dof],
            peak_q: vec![0.0; dof],
            sum_sq_u: vec![0.0; inputs],
            ticks: 0,
            deadline_misses: 0,
            late_commands: 0,
            sequence_gaps: 0,
            rejected_commands: 0,
            clamped_commands: 0,
            last_clamped: None,
            watchdog_trips: 0,
            safe_ticks: 0,
            first_trip_tick: None,
            last_seq: None,
            latency: histogram(),
            lateness: histogram(),
        }
    }

    /// Tick k integrated: the state `q` at `t_k` and the input held over it.
    pub fn tick(&mut self, sim_time_ns: u64, q: &[f64], u: &[f64]) {
        self.ticks += 1;
        if sim_time_ns >= self.window_start_ns {
            self.window_ticks += 1;
            for (i, v) in q.iter().enumerate() {
                self.sum_sq_q[i] += v * v;
                self.peak_q[i] = self.peak_q[i].max(v.abs());
            }
            for (i, v) in u.iter().enumerate() {
                self.sum_sq_u[i] += v * v;
            }
        }
    }

    /// A command for tick `seq` arrived `latency_ns` after its measurement
    /// was published; `late` if after its deadline.
    pub fn command(&mut self, seq: u64, latency_ns: u64, late: bool) {
        if let Some(last) = self.last_seq
            && seq > last + 1
        {
            self.sequence_gaps += 1;
        }
        self.last_seq = Some(self.last_seq.map_or(seq, |l| l.max(seq)));
        self.latency.saturating_record(latency_ns.max(1));
        self.late_commands += u64::from(late);
    }

    /// A command that had to be refused; returns how many so far.
    pub fn rejected(&mut self) -> u64 {
        self.rejected_commands += 1;
        self.rejected_commands
    }

    /// The command for tick `seq` was clamped to the input limit; returns
    /// how many so far, and whether it starts a run of clamped ticks (the
    /// previous tick's was not).
    pub fn clamped(&mut self, seq: u64) -> (u64, bool) {
        self.clamped_commands += 1;
        let starts = self.last_clamped.is_none_or(|last| seq > last + 1);
        self.last_clamped = Some(seq);
        (self.clamped_commands, starts)
    }

    /// The watchdog tripped at tick `tick`.
    pub fn tripped(&mut self, tick: u64) {
        self.watchdog_trips += 1;
        self.first_trip_tick.get_or_insert(tick);
    }

    /// A tick ran in the safe state.
    pub fn safe_tick(&mut self) {
        self.safe_ticks += 1;
    }

    /// The command for a tick had not arrived by its deadline.
    pub fn missed(&mut self) {
        self.deadline_misses += 1;
    }

    /// The plant woke `lateness_ns` after a tick's deadline.
    pub fn woke(&mut self, lateness_ns: u64) {
        self.lateness.saturating_record(lateness_ns.max(1));
    }

    /// The deterministic figures, with the final positions `q_end`.
    pub fn outcome(&self, names: &[String], q_end: &[f64], window_s: [f64; 2]) -> Outcome {
        let per = |sum: f64| if self.window_ticks == 0 { f64::NAN } else { (sum / self.window_ticks as f64).sqrt() };
        Outcome {
            ticks: self.ticks,
            window_s,
            window_ticks: self.window_ticks,
            coordinates: names
                .iter()
                .enumerate()
                .map(|(i, name)| CoordinateFigures {
                    name: name.clone(),
                    rms: per(self.sum_sq_q[i]),
                    peak: self.peak_q[i],
                    last: q_end[i],
                })
                .collect(),
            input_rms: self.sum_sq_u.iter().map(|s| per(*s)).collect(),
            final_max_abs_q: q_end.iter().fold(0.0, |a, v| a.max(v.abs())),
            deadline_misses: self.deadline_misses,
            late_commands: self.late_commands,
            sequence_gaps: self.sequence_gaps,
            rejected_commands: self.rejected_commands,
            clamped_commands: self.clamped_commands,
            watchdog_trips: self.watchdog_trips,
            safe_ticks: self.safe_ticks,
            first_trip_tick: self.first_trip_tick,
        }
    }

    /// The measured figures.
    pub fn timing(&self, usage: Usage, wall_s: f64) -> Timing {
        Timing { loop_latency: percentiles(&self.latency), wake_lateness: percentiles(&self.lateness), usage, wall_s }
    }
}

fn percentiles(h: &Histogram<u64>) -> Percentiles {
    let us = |ns: u64| if h.is_empty() { 0.0 } else { ns as f64 / 1000.0 };
    Percentiles {
        count: h.len(),
        p50_us: us(h.value_at_quantile(0.5)),
        p99_us: us(h.value_at_quantile(0.99)),
        p999_us: us(h.value_at_quantile(0.999)),
        max_us: us(h.max()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_rms_and_peak_against_hand_values() {
        let mut s = RunStats::new(1, 1, 2_000);
        for (k, q) in [5.0, 3.0, -4.0, 0.0].into_iter().enumerate() {
            s.tick(k as u64 * 1_000, &[q], &[2.0 * q]);
        }
        let o = s.outcome(&["x".into()], &[0.0], [0.002, 0.004]);
        // Window: ticks at 2 and 3 us: q = -4, 0.
        assert_eq!(o.window_ticks, 2);
        assert!((o.coordinates[0].rms - 8f64.sqrt()).abs() < 1e-15);
        assert_eq!(o.coordinates[0].peak, 4.0);
        assert!((o.input_rms[0] - 32f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn gaps_latencies_and_misses_are_counted() {
        let mut s = RunStats::new(1, 1, 0);
        for (seq, lat) in [(0, 10_000), (1, 20_000), (4, 30_000), (5, 40_000)] {
            s.command(seq, lat, seq == 5);
        }
        s.missed();
        let o = s.outcome(&["x".into()], &[0.0], [0.0, 1.0]);
        assert_eq!((o.sequence_gaps, o.late_commands, o.deadline_misses), (1, 1, 1));
        let t = s.timing(Usage::default(), 1.0);
        assert_eq!(t.loop_latency.count, 4);
        // 3 significant digits: within 0.1%.
        assert!((t.loop_latency.max_us - 40.0).abs() < 0.05, "{:?}", t.loop_latency);
        assert!((t.loop_latency.p50_us - 20.0).abs() < 0.05, "{:?}", t.loop_latency);
    }

    /// Clamps are all counted; only the first of consecutive clamped ticks
    /// starts a run (and so an event).
    #[test]
    fn clamped_ticks_count_and_runs_start_after_a_break() {
        let mut s = RunStats::new(1, 1, 0);
        let starts: Vec<bool> = [3, 4, 5, 9, 10, 12].into_iter().map(|k| s.clamped(k).1).collect();
        assert_eq!(starts, [true, false, false, true, false, true]);
        assert_eq!(s.outcome(&["x".into()], &[0.0], [0.0, 1.0]).clamped_commands, 6);
    }
}
