//! Lockstep and replay: no clock. For each tick k the plant publishes the
//! measurement (unless the schedule says the sample was lost) and sleeps
//! until its command is back (so at most one sample is ever in flight, and
//! no relay input overflows however the schedule bunches the ticks); then
//! it admits the commands the schedule takes in at tick k, each at its
//! scheduled instant, and closes the tick by the tick policy. Plain
//! lockstep follows the ideal schedule (command k at the start of tick k);
//! replay a timing trace. Deterministic, and equal to the in-process loop,
//! even across a restart of noise-proc.

use std::time::{Duration, Instant};

use bus::message::{Command, CommandHeader};
use bus::os;
use plant_proc::run::Run;
use plant_proc::timing::Schedule;
use wire::cli::Failure;

use crate::ports::{Announcer, Ports};

/// Commands received before their tick, by `seq % INBOX`: the schedule
/// may take a command in up to this many ticks after its own.
const INBOX: usize = 4096;

/// The commands received and not yet taken in, each with the instant it
/// was received: a slot per `seq % INBOX`, m values each, in one buffer
/// allocated at start.
struct Inbox {
    m: usize,
    /// The header, the instant, and whether the values are the plant's size.
    slots: Vec<Option<(CommandHeader, u64, bool)>>,
    values: Vec<f64>,
}

impl Inbox {
    fn new(m: usize) -> Self {
        Self { m, slots: vec![None; INBOX], values: vec![0.0; INBOX * m] }
    }

    fn slot(seq: u64) -> usize {
        seq as usize % INBOX
    }

    fn holds(&self, seq: u64) -> bool {
        self.slots[Self::slot(seq)].is_some_and(|(h, _, _)| h.seq == seq)
    }

    /// Keeps `c`, received at `now`, unless its tick is in already (the
    /// first answer for a tick counts). A command of another size than the
    /// plant's is kept without its values: the policy rejects it.
    fn keep(&mut self, c: &Command<'_>, now: u64) {
        if self.holds(c.seq) {
            return;
        }
        let i = Self::slot(c.seq);
        let whole = c.values.len() == self.m;
        if whole {
            self.values[i * self.m..(i + 1) * self.m].copy_from_slice(c.values);
        }
        self.slots[i] = Some((c.header, now, whole));
    }

    /// The command of tick `seq`, taken out, with the instant it came.
    fn take(&mut self, seq: u64) -> Option<(Command<'_>, u64)> {
        let i = Self::slot(seq);
        let (header, received, whole) = self.slots[i].take().filter(|(h, _, _)| h.seq == seq)?;
        let values = if whole { &self.values[i * self.m..(i + 1) * self.m] } else { &[][..] };
        Some((Command { header, values }, received))
    }
}

/// Runs `ticks` ticks of `schedule`; `silence` is how long a command may
/// take. With `scheduled_latency` the summary's loop latency is the
/// schedule's (a replay), else the bus's (lockstep).
pub fn run(
    ports: &Ports,
    run: &mut Run,
    ticks: u64,
    silence: Duration,
    schedule: &Schedule,
    scheduled_latency: bool,
    announcer: &mut Announcer,
) -> Result<(), Failure> {
    let period = run.sim().period_ns();
    let mut inbox = Inbox::new(run.sim().plant().inputs());
    let mut published = 0;
    for k in 0..ticks {
        if os::termination_requested() {
            return Err(Failure::failed(format!("terminated by a signal at tick {k}")));
        }
        if schedule.delivered(k) {
            published = ports.publish_measurement(run).map_err(Failure::failed)?;
            await_command(ports, run, &mut inbox, k, silence)?;
        }
        for a in schedule.arrivals(k) {
            let (command, received) = inbox.take(a.seq).ok_or_else(|| {
                Failure::failed(format!(
                    "tick {k}: the command for tick {} is not in (the schedule is not causal)",
                    a.seq
                ))
            })?;
            let latency = if scheduled_latency {
                a.at_ns.saturating_sub(a.seq * period)
            } else {
                received.saturating_sub(published)
            };
            run.admit(&command, a.at_ns, latency, &mut |n| announcer.notice(n));
        }
        run.close(schedule.late_ns(k), &mut |n| announcer.notice(n));
        announcer.result().map_err(Failure::failed)?;
    }
    Ok(())
}

/// Sleeps on the command topic until the command for tick `k`, just
/// published, is in the inbox.
fn await_command(ports: &Ports, run: &Run, inbox: &mut Inbox, k: u64, silence: Duration) -> Result<(), Failure> {
    let since = Instant::now();
    loop {
        let now = os::monotonic_ns();
        ports.commands.drain(|c: &Command<'_>| inbox.keep(c, now)).map_err(Failure::failed)?;
        if inbox.holds(k) {
            return Ok(());
        }
        if os::termination_requested() {
            return Err(Failure::failed(format!("terminated by a signal at tick {k}")));
        }
        if since.elapsed() > silence {
            return Err(Failure::failed(format!(
                "no command for tick {k} within {:.1} s (is controller-proc running?)",
                silence.as_secs_f64()
            )));
        }
        // A consumer restarted after the measurement went out never saw it:
        // offer it again after each silent wait. noise-proc forwards it (the
        // same sample again: the noise is a function of the tick), and the
        // controller and the recorder drop a tick they have seen.
        if !ports.commands.wait(Duration::from_millis(100)).map_err(Failure::failed)? {
            ports.publish_measurement(run).map_err(Failure::failed)?;
        }
    }
}
