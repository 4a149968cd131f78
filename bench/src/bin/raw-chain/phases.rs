//! `--phases`: one hop taken apart. A relay run with it stamps the moments
//! of each hop it serves and prints, when it ends, the median and 99th
//! percentile of each phase, µs:
//!
//! - `awake`: from the upstream's publish stamp (taken before its send) to
//!   this relay's wait returning: the upstream's send and notify, and the
//!   kernel waking this process;
//! - `receive`: from the wait's return to the sample in hand (iceoryx2: the
//!   board's entry copied out; floor: the payload read);
//! - `send`: the output written where the next process reads it
//!   (iceoryx2: the board's entry; floor: the payload and the word
//!   stored);
//! - `notify`: the next process told (iceoryx2: the notifier; floor:
//!   `FUTEX_WAKE`).
//!
//! The source prints its own `send` and `notify` (the first hop's).
//! `scripts/hop-phases.sh` runs the floor and the iceoryx2 chain with it
//! and prints the table.

use std::time::Duration;

use bus::message::{Header, Owned, StateHeader, StateSample};
use bus::{BusError, Inlet, Outlet, os};

/// The phases of the hops one process served, ns, one entry per hop.
#[derive(Debug, Default)]
pub struct Phases {
    awake: Vec<u64>,
    receive: Vec<u64>,
    send: Vec<u64>,
    notify: Vec<u64>,
}

/// The moments of one hop through a relay (monotonic ns).
#[derive(Debug, Clone, Copy)]
pub struct Moments {
    /// The upstream's publish stamp.
    pub upstream: u64,
    /// The wait returned.
    pub woke: u64,
    /// The sample was in hand.
    pub got: u64,
    /// The output's send began.
    pub sending: u64,
    /// The output was sent.
    pub sent: u64,
    /// The next process was notified.
    pub notified: u64,
}

impl Phases {
    /// Records a hop through a relay.
    pub fn hop(&mut self, m: Moments) {
        self.awake.push(m.woke.saturating_sub(m.upstream));
        self.receive.push(m.got.saturating_sub(m.woke));
        self.output(m.sending, m.sent, m.notified);
    }

    /// Records a publish only (the source's).
    pub fn output(&mut self, sending: u64, sent: u64, notified: u64) {
        self.send.push(sent.saturating_sub(sending));
        self.notify.push(notified.saturating_sub(sent));
    }

    /// `who: phases (median / p99 us): awake A / B; ...`, the phases
    /// recorded.
    pub fn line(mut self, who: &str) -> String {
        let mut parts = Vec::new();
        for (name, values) in [
            ("awake", &mut self.awake),
            ("receive", &mut self.receive),
            ("send", &mut self.send),
            ("notify", &mut self.notify),
        ] {
            if values.is_empty() {
                continue;
            }
            values.sort_unstable();
            let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize] as f64 * 1e-3;
            parts.push(format!("{name} {:.2} / {:.2}", at(0.5), at(0.99)));
        }
        format!("{who}: phases (median / p99 us, {} hops): {}", self.send.len(), parts.join("; "))
    }
}

/// The raw chain's relay with `--phases`: the loop of `bus::relay`
/// without its peer checks (the run is a benchmark's), stamping each hop;
/// `upstream` reads the upstream's publish stamp off a sample. Stops after
/// the end-of-run sample, on SIGINT/SIGTERM, or after `silence` without a
/// sample.
pub fn relay<H: Header>(
    input: &Inlet<StateHeader>,
    output: &Outlet<H>,
    silence: Duration,
    upstream: fn(&StateSample<'_>) -> u64,
    mut step: impl FnMut(&StateSample<'_>, &mut Owned<H>),
) -> Result<Phases, BusError> {
    let mut phases = Phases::default();
    let mut out = Owned::<H>::default();
    let mut last = os::monotonic_ns();
    while !os::termination_requested() {
        input.wait(Duration::from_millis(20))?;
        let woke = os::monotonic_ns();
        let (mut end, mut first, mut failure) = (false, true, None);
        input.drain(|sample| {
            let got = os::monotonic_ns();
            end |= sample.is_end_of_run();
            step(sample, &mut out);
            let sending = os::monotonic_ns();
            let sent = output.send(&out.header, &[&out.values]).map(|_| os::monotonic_ns());
            let notified = output.notify().map(|()| os::monotonic_ns());
            let notified = notified.and_then(|at| output.follow(&out.header, &[&out.values]).map(|()| at));
            match (sent, notified) {
                (Ok(sent), Ok(notified)) if first => {
                    phases.hop(Moments { upstream: upstream(sample), woke, got, sending, sent, notified })
                }
                (Ok(_), Ok(_)) => {}
                (Err(e), _) | (_, Err(e)) => failure = Some(e),
            }
            first = false;
        })?;
        if let Some(e) = failure {
            return Err(e);
        }
        if end {
            break;
        }
        if !first {
            last = woke;
        } else if woke - last > silence.as_nanos() as u64 {
            return Err(BusError { what: "input".into(), message: "silent for too long".into() });
        }
    }
    Ok(phases)
}
