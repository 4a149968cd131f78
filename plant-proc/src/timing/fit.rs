//! A timing model fitted from a wall run's trace, the inverse of
//! [`super::synthesize`]:
//!
//! - **stalls**: a wake-up ten or more ticks late starts one; it lasts as
//!   long as that lateness, and the catch-up runs while the plant is still
//!   a tick or more late, and one tick more. The samples published then
//!   (those of the ticks after each closed in the catch-up) are the
//!   stall's burst. Their rate, their lengths' quantiles, and the relay
//!   depth (the median of the burst's size less its lost samples, over the
//!   stalls that lost any; 16 when none did);
//! - outside bursts, for each tick's command: its latency from the tick's
//!   start if it arrived in its tick (the latency quantiles), else a miss
//!   (the miss probability, and the quantiles of how late it came). A
//!   miss that the previous command's lateness forces (that one came only
//!   after this tick had ended) is not a draw of its own: the synthesis
//!   makes it again from the in-order arrivals, so the fit leaves it out.

use wire::timing_model::{Distribution, Misses, Stalls, TimingModel};

use super::TimingTrace;

/// A wake-up this many ticks late is a stall.
const STALL_TICKS: u64 = 10;

/// The quantile probabilities of a fitted distribution: dense in the tail,
/// where the misses are decided.
const PROBABILITIES: [f64; 27] = [
    0.0, 0.001, 0.01, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.97, 0.98, 0.99, 0.995, 0.997, 0.998,
    0.999, 0.9995, 0.9998, 0.9999, 0.99995, 0.99999, 1.0,
];

/// The empirical distribution of `samples` (in the model's unit).
fn empirical(mut samples: Vec<f64>) -> Distribution {
    samples.sort_by(f64::total_cmp);
    match samples.len() {
        0 => Distribution::constant(0.0),
        1 => Distribution::constant(samples[0]),
        n => {
            let at = |p: f64| {
                let x = p * (n - 1) as f64;
                let (i, t) = (x.floor() as usize, x.fract());
                samples[i] + t * (samples[(i + 1).min(n - 1)] - samples[i])
            };
            Distribution::quantiles(PROBABILITIES.to_vec(), PROBABILITIES.iter().map(|p| at(*p)).collect())
        }
    }
}

/// What one trace contributes to a fit.
#[derive(Debug, Default)]
struct Samples {
    latencies_us: Vec<f64>,
    late_by_us: Vec<f64>,
    considered: u64,
    stall_lengths_ms: Vec<f64>,
    depths: Vec<u64>,
    span_s: f64,
}

impl Samples {
    fn add(&mut self, trace: &TimingTrace) {
        let (period, ticks) = (trace.period_ns(), trace.ticks());
        // Stall episodes: the ticks [first, k) closed a tick or more late,
        // and tick k, closed in the same catch-up; the burst is the samples
        // published after them, first + 1 ..= k + 1.
        let mut in_burst = vec![false; ticks as usize];
        let mut bursts: Vec<(u64, u64)> = Vec::new();
        let mut k = 0;
        while k < ticks {
            if trace.late_ns(k) < STALL_TICKS * period {
                k += 1;
                continue;
            }
            let first = k;
            while k < ticks && (k == first || trace.late_ns(k) >= period) {
                k += 1;
            }
            let end = (k + 2).min(ticks);
            for j in first + 1..end {
                in_burst[j as usize] = true;
            }
            bursts.push((first + 1, end));
            self.stall_lengths_ms.push(trace.late_ns(first) as f64 / 1e6);
            k = end;
        }
        let mut arrival = vec![None; ticks as usize];
        for a in trace.arrivals() {
            if let Some(slot) = arrival.get_mut(a.seq as usize).filter(|s| s.is_none()) {
                *slot = Some(a.at_ns);
            }
        }
        for j in 0..ticks {
            if in_burst[j as usize] {
                continue;
            }
            // Commands arrive in order: when command j - 1 came only after
            // tick j had ended, command j could not have been on time. Its
            // miss follows from that one's, as the synthesis makes it follow
            // (an arrival is never before the previous one); counting it
            // here too would count the burst twice.
            let previous = j.checked_sub(1).and_then(|i| arrival[i as usize]);
            if previous.is_some_and(|at| at >= (j + 1) * period) {
                continue;
            }
            self.considered += 1;
            match arrival[j as usize] {
                Some(at) if at < (j + 1) * period => self.latencies_us.push((at - j * period) as f64 / 1e3),
                Some(at) => self.late_by_us.push((at - (j + 1) * period) as f64 / 1e3),
                None => {}
            }
        }
        for &(from, end) in &bursts {
            let lost = (from..end).filter(|j| arrival[*j as usize].is_none()).count() as u64;
            if lost > 0 {
                self.depths.push(end - from - lost);
            }
        }
        self.span_s += (ticks * period) as f64 / 1e9;
    }
}

/// The model of the pooled timing of `traces`; `note` says where it came from.
pub fn fit(traces: &[&TimingTrace], note: String) -> TimingModel {
    let mut s = Samples::default();
    for t in traces {
        s.add(t);
    }
    let misses = (!s.late_by_us.is_empty()).then(|| Misses {
        probability: s.late_by_us.len() as f64 / s.considered.max(1) as f64,
        late_by_us: empirical(std::mem::take(&mut s.late_by_us)),
    });
    s.depths.sort_unstable();
    let stalls = (!s.stall_lengths_ms.is_empty()).then(|| Stalls {
        per_second: s.stall_lengths_ms.len() as f64 / s.span_s,
        length_ms: empirical(std::mem::take(&mut s.stall_lengths_ms)),
        relay_depth: s.depths.get(s.depths.len() / 2).map_or(16, |d| *d as u32),
    });
    TimingModel { note, latency_us: empirical(s.latencies_us), misses, stalls }
}
