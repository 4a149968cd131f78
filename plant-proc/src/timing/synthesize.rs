//! Synthetic timing: a timing trace drawn from a model
//! ([`wire::timing_model::TimingModel`]) at a scale, for lockstep to replay.
//!
//! For each tick j, from a seeded generator:
//! - its sample is published at the start of the tick, or at the end of a
//!   stall that covers that instant (the plant then closes the stalled
//!   ticks late, back to back, and publishes their samples in a burst, of
//!   which a relay keeps the newest `relay_depth`: the older ones are lost);
//! - its command arrives a latency after that, drawn from `latency_us`;
//!   or, with probability `misses.probability`, it misses: it arrives
//!   `late_by_us` after the tick's end;
//! - commands arrive in order (the controller answers one sample after the
//!   other); one that would arrive after the run's last tick is not taken in.
//!
//! The scale multiplies every latency and lateness, the miss probability
//! (at most 1) and the stall rate; stall lengths stay as they are. Scale 0
//! is the ideal schedule. Each ingredient can be left out: jitter (every
//! latency is then the median), misses, stalls, lost samples.
//!
//! The state column of a synthesized trace is what its arrivals imply
//! (on time or missed), before any watchdog.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use wire::timing_model::{Distribution, TimingModel};

use super::{Arrival, TickState, TimingTrace, TraceHeader};

/// Which of the model's ingredients a synthesis keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ingredients {
    /// Latencies drawn from the distribution (else always its median).
    pub jitter: bool,
    /// Commands that miss their tick.
    pub misses: bool,
    /// Stalls of the plant.
    pub stalls: bool,
    /// Samples lost in a stall's burst.
    pub lost: bool,
}

impl Ingredients {
    /// Every ingredient.
    pub const ALL: Self = Self { jitter: true, misses: true, stalls: true, lost: true };
}

/// A uniform draw in `[0, 1)`.
fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// `ticks` ticks at `rate_hz` of `model` at `scale`, with `ingredients`,
/// drawn from `seed`.
pub fn synthesize(
    model: &TimingModel,
    scale: f64,
    ingredients: Ingredients,
    rate_hz: u32,
    ticks: u64,
    seed: u64,
) -> TimingTrace {
    let period = 1_000_000_000 / u64::from(rate_hz);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let draw = |d: &Distribution, rng: &mut ChaCha8Rng, unit_ns: f64| -> u64 {
        let u = uniform(rng);
        let v = if ingredients.jitter { d.quantile(u) } else { d.median() };
        (v * unit_ns * scale).round() as u64
    };
    let stalls = if ingredients.stalls { stall_windows(model, scale, ticks * period, &mut rng) } else { Vec::new() };
    let depth = model.stalls.as_ref().map_or(0, |s| u64::from(s.relay_depth));
    let miss_probability =
        model.misses.as_ref().filter(|_| ingredients.misses).map_or(0.0, |m| (m.probability * scale).min(1.0));
    let (mut arrivals, mut late) = (Vec::with_capacity(ticks as usize), vec![0u64; ticks as usize]);
    let mut last_at = 0;
    let mut window = 0;
    for j in 0..ticks {
        let start = j * period;
        while stalls.get(window).is_some_and(|&(_, end)| end < start) {
            window += 1;
        }
        let mut published = start;
        if let Some(&(from, to)) = stalls.get(window).filter(|&&(from, _)| from <= start) {
            // The plant slept through the deadline of tick j - 1 (the start
            // of tick j) and woke at `to`: it closes the ticks due in the
            // stall back to back, each as late as its deadline is early.
            published = to;
            if j > 0 {
                late[j as usize - 1] = to - start;
            }
            let first = from.div_ceil(period);
            let burst = to / period - first + 1;
            if ingredients.lost && depth > 0 && j - first + depth < burst {
                continue; // overwritten in a relay's input before it was read
            }
        }
        let latency = draw(&model.latency_us, &mut rng, 1e3);
        let missed = uniform(&mut rng) < miss_probability;
        let mut at = published + latency;
        if missed && let Some(m) = &model.misses {
            at = at.max(start + period + draw(&m.late_by_us, &mut rng, 1e3));
        }
        at = at.max(last_at);
        last_at = at;
        let tick = at / period;
        if tick < ticks {
            arrivals.push(Arrival { tick, seq: j, at_ns: at });
        }
    }
    arrivals.sort_by_key(|a| (a.tick, a.at_ns));
    let header = TraceHeader { rate_hz, mode: "synthetic".into() };
    let mut trace = TimingTrace::with_capacity(header, ticks as usize);
    let mut next = 0;
    for k in 0..ticks {
        let mut on_time = false;
        while let Some(a) = arrivals.get(next).filter(|a| a.tick == k) {
            on_time |= a.seq == k;
            trace.arrived(*a);
            next += 1;
        }
        trace.closed(late[k as usize], if on_time { TickState::OnTime } else { TickState::Missed });
    }
    trace
}

/// The stalls of a run of `span_ns`: `(start, end)` ns, in order, not
/// overlapping.
fn stall_windows(model: &TimingModel, scale: f64, span_ns: u64, rng: &mut ChaCha8Rng) -> Vec<(u64, u64)> {
    let Some(s) = &model.stalls else { return Vec::new() };
    let rate = s.per_second * scale;
    let mut windows = Vec::new();
    if rate <= 0.0 {
        return windows;
    }
    let mut t = 0.0;
    loop {
        t += -(1.0 - uniform(rng)).ln() / rate * 1e9;
        let length = s.length_ms.quantile(uniform(rng)) * 1e6;
        if t >= span_ns as f64 {
            return windows;
        }
        let from = (t as u64).max(windows.last().map_or(0, |w: &(u64, u64)| w.1 + 1));
        windows.push((from, from + length as u64));
        t = (from + length as u64) as f64;
    }
}
