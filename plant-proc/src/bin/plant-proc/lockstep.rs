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

use bus::message::Command;
use bus::os;
use plant_proc::run::Run;
use plant_proc::timing::Schedule;
use wire::cli::Failure;

use crate::ports::{Announcer, Ports};

/// Commands received before their tick, by `seq % INBOX`: the schedule
/// may take a command in up to this many ticks after its own.
const INBOX: usize = 4096;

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
    let mut inbox: Vec<Option<(Command, u64)>> = vec![None; INBOX];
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
            let slot = &mut inbox[a.seq as usize % INBOX];
            let (command, received) = slot.take().filter(|(c, _)| c.seq == a.seq).ok_or_else(|| {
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
fn await_command(
    ports: &Ports,
    run: &Run,
    inbox: &mut [Option<(Command, u64)>],
    k: u64,
    silence: Duration,
) -> Result<(), Failure> {
    let since = Instant::now();
    loop {
        let now = os::monotonic_ns();
        ports
            .commands
            .drain(|c: &Command| {
                let slot = &mut inbox[c.seq as usize % INBOX];
                if slot.is_none_or(|(held, _)| held.seq != c.seq) {
                    *slot = Some((*c, now)); // the first answer for a tick counts
                }
            })
            .map_err(Failure::failed)?;
        if inbox[k as usize % INBOX].is_some_and(|(c, _)| c.seq == k) {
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
