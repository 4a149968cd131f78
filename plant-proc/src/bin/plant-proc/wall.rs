//! Wall-clock mode: tick k+1 is due at `T0 + (k+1) / rate` (absolute
//! deadlines, timer slack 1 ns; T0 half a period off the kernel's tick,
//! `bus::os::first_deadline_ns`). Waking at that deadline, the plant takes
//! in the commands that arrived since, each at the instant it was
//! published (the sample is in the plant's shared memory from then on),
//! closes tick k by the tick policy, then publishes the measurement of
//! tick k+1.

use bus::message::Command;
use bus::os;
use plant_proc::run::Run;
use wire::cli::Failure;

use crate::ports::{Announcer, Ports};

/// A wake-up this many ticks late is reported (a stall of the machine: the
/// plant then runs the missed ticks back to back, faster than a relay's
/// input of 16 samples may be read).
const STALL_TICKS: u64 = 10;

/// Sets the timer slack and, with `rt`, tries SCHED_FIFO and mlockall.
pub fn prepare(rt: bool) {
    if !os::minimize_timer_slack() {
        wire::say!("plant-proc: could not set the timer slack to 1 ns; wake-ups will be ~50 us late");
    }
    if rt {
        let report = os::try_realtime(80);
        match (&report.fifo, &report.locked) {
            (Ok(p), Ok(())) => wire::say!("plant-proc: --rt: SCHED_FIFO priority {p}, memory locked"),
            _ => wire::say!(
                "plant-proc: --rt: SCHED_FIFO {:?}, mlockall {:?} (refused parts run without)",
                report.fifo,
                report.locked
            ),
        }
    }
}

/// Runs `ticks` ticks on the wall clock.
pub fn run(ports: &Ports, run: &mut Run, ticks: u64, announcer: &mut Announcer) -> Result<(), Failure> {
    let period = run.sim().period_ns();
    let mut reported_until = 0; // the last stall's catch-up, reported once
    let t0 = os::first_deadline_ns(os::monotonic_ns(), period);
    sleep_until(t0)?;
    ports.publish_measurement(run).map_err(Failure::failed)?;
    for k in 0..ticks {
        let deadline = t0 + (k + 1) * period;
        sleep_until(deadline)?;
        let woke = os::monotonic_ns();
        let late = woke.saturating_sub(deadline);
        run.stats_mut().woke(late);
        if late >= STALL_TICKS * period && k >= reported_until {
            let behind = late / period;
            wire::say!(
                "plant-proc: woke {:.1} ms late for tick {k}: {behind} ticks to catch up in a burst (their commands are late)",
                late as f64 / 1e6
            );
            reported_until = k + behind + 1;
        }
        ports
            .commands
            .drain(|c: &Command<'_>| {
                let arrival = c.stamps.command_publish_ns.min(woke);
                let latency = arrival.saturating_sub(c.stamps.plant_publish_ns);
                run.admit(c, arrival.saturating_sub(t0), latency, &mut |n| announcer.notice(n));
            })
            .map_err(Failure::failed)?;
        run.close(late, &mut |n| announcer.notice(n));
        announcer.result().map_err(Failure::failed)?;
        if k + 1 < ticks {
            ports.publish_measurement(run).map_err(Failure::failed)?;
        }
    }
    Ok(())
}

/// Sleeps until `deadline_ns`; SIGINT/SIGTERM (during the sleep or the
/// tick before it) ends the run.
fn sleep_until(deadline_ns: u64) -> Result<(), Failure> {
    os::pace_until_ns(deadline_ns).then_some(()).ok_or_else(|| Failure::failed("terminated by a signal"))
}
