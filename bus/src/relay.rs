//! The loop of a process between two topics (noise-proc, controller-proc):
//! sleep until the input is notified, turn each waiting sample into an
//! output, publish it; stop after the end-of-run sample, on SIGINT/SIGTERM,
//! when the clock master (plant-proc) is gone, or when the input falls
//! silent.
//!
//! Dead peers: once samples flow, a silence of [`PEER_CHECK`] makes the
//! relay look for the clock master's process in the domain
//! ([`super::nodes`]); if it is gone (killed, say), the relay stops with an
//! error naming it, within about two [`PEER_CHECK`]s. A silent but live
//! clock (the upstream relay died and may be restarted, or the machine
//! stalled) is waited for up to [`Silence::running`].

use std::time::{Duration, Instant};

use super::message::{Header, Owned, StateHeader, StateSample};
use super::{Bus, BusError, Domain, Inlet, Outlet, nodes, os};

/// How long the input may be silent before the relay checks that the clock
/// master is still alive (also its wait slice while running).
pub const PEER_CHECK: Duration = Duration::from_millis(20);

/// How long the input may stay silent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Silence {
    /// Before the first sample (the plant may start later).
    pub startup: Duration,
    /// Between samples, once running.
    pub running: Duration,
}

/// Why the relay stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The end-of-run sample came through.
    EndOfRun,
    /// SIGINT or SIGTERM.
    Terminated,
}

/// What the relay did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Relayed {
    /// Why it stopped.
    pub stop: Stop,
    /// Samples received.
    pub received: u64,
    /// Outputs published.
    pub published: u64,
}

/// What a relay does with its samples: a closure `(sample, output) ->
/// publish?` is one.
pub trait Hop<H: Header> {
    /// Writes the output of `sample` into `out` (stamping its own hop time)
    /// and says whether to publish it.
    fn step(&mut self, sample: &StateSample<'_>, out: &mut Owned<H>) -> bool;

    /// Work for the next sample, done once an output is out and the next
    /// process runs (it is woken with a shorter time slice, so it preempts
    /// this one: `placement.slices`); nothing by default.
    fn ahead(&mut self) {}
}

impl<H: Header, F: FnMut(&StateSample<'_>, &mut Owned<H>) -> bool> Hop<H> for F {
    fn step(&mut self, sample: &StateSample<'_>, out: &mut Owned<H>) -> bool {
        self(sample, out)
    }
}

/// Runs `hop` on every sample of `input`: it writes its output into the
/// relay's buffer (kept from tick to tick: it allocates only while it grows
/// to its size, on the first sample), which goes out on `output` if it
/// says so; after each wake-up that brought samples, [`Hop::ahead`].
/// `clock` is the node name of the clock master on `bus`.
pub fn relay<H: Header>(
    (bus, clock): (&Bus, &str),
    input: &Inlet<StateHeader>,
    output: &Outlet<H>,
    silence: Silence,
    mut hop: impl Hop<H>,
) -> Result<Relayed, BusError> {
    let mut out = Owned::<H>::default();
    let mut done = Relayed { stop: Stop::Terminated, received: 0, published: 0 };
    let mut last = Instant::now();
    let mut last_seq = 0;
    loop {
        if os::termination_requested() {
            return Ok(done);
        }
        // A bounded wait, so a signal that lands just before the wait is seen.
        input.wait(if done.received == 0 { Duration::from_millis(100) } else { PEER_CHECK })?;
        let mut failure = None;
        let mut end = false;
        let got = input.drain(|sample| {
            done.received += 1;
            last_seq = sample.seq;
            end |= sample.is_end_of_run();
            if hop.step(sample, &mut out) {
                match output.publish_owned(&out) {
                    Ok(_) => done.published += 1,
                    Err(e) => failure = Some(e),
                }
            }
        })?;
        if let Some(e) = failure {
            return Err(e);
        }
        if end {
            done.stop = Stop::EndOfRun;
            return Ok(done);
        }
        if got > 0 {
            hop.ahead();
            last = Instant::now();
        } else {
            if done.received > 0 && clock_gone(bus.domain(), clock, last.elapsed()) {
                return Err(BusError::message(
                    clock,
                    format!(
                        "gone without announcing the end of the run (last sample: tick {last_seq}; no live {clock} in domain {:?})",
                        bus.domain().name()
                    ),
                ));
            }
            let limit = if done.received == 0 { silence.startup } else { silence.running };
            if last.elapsed() > limit {
                return Err(BusError::message(
                    "input",
                    format!("no sample for {:.1} s (is plant-proc running in this domain?)", limit.as_secs_f64()),
                ));
            }
        }
    }
}

/// Whether the clock master `clock` of `domain` is gone, once the input
/// has been silent for `silent` (looked up only from [`PEER_CHECK`] on). A
/// node list that cannot be read, say while a restarted peer cleans up,
/// counts as alive: the silence limit still applies.
pub fn clock_gone(domain: &Domain, clock: &str, silent: Duration) -> bool {
    silent >= PEER_CHECK && !nodes::is_alive(domain, clock).unwrap_or(true)
}

/// The closing line of a process: what it did and the CPU it used.
pub fn closing_line(program: &str, relayed: &Relayed, wall: Duration) -> String {
    let usage = os::usage();
    let wall_s = wall.as_secs_f64();
    let stop = match relayed.stop {
        Stop::EndOfRun => "end of run",
        Stop::Terminated => "terminated",
    };
    format!(
        "{program}: {stop}: {} samples in, {} out; cpu {:.3} s over {wall_s:.2} s ({:.1}% of one core); {} voluntary, {} involuntary context switches",
        relayed.received,
        relayed.published,
        usage.cpu_s,
        100.0 * usage.cpu_s / wall_s.max(1e-9),
        usage.voluntary_switches,
        usage.involuntary_switches
    )
}
