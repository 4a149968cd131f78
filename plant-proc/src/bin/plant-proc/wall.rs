//! Wall-clock mode: tick k+1 is due at `T0 + (k+1) / rate` (absolute
//! deadlines, timer slack 1 ns). Waking at that deadline, the plant takes
//! the commands that arrived since, integrates tick k applying each from the
//! instant it was published (zero-order hold from arrival: the sample is in
//! the plant's shared memory from then on), then publishes the measurement
//! of tick k+1. A command not there by its deadline is a deadline miss.

use std::collections::VecDeque;

use plant_proc::run::Run;
use plant_proc::sim::Switch;
use plant_proc::watchdog::{AfterTrip, SafeState, Transition, Watchdog};
use wire::bus::message::{Command, EventKind};
use wire::bus::os;
use wire::cli::Failure;

use crate::args::{After, Args, Safe};
use crate::ports::Ports;

/// What the wall loop does besides keeping time.
pub struct Options {
    /// Try SCHED_FIFO and mlockall.
    pub rt: bool,
    /// Trips after this many consecutive misses (0: never).
    pub watchdog: u64,
    /// Applied while safe.
    pub safe: SafeState,
    /// After a trip.
    pub after: AfterTrip,
    /// Commands beyond it are clamped.
    pub input_limit: Option<f64>,
}

impl Options {
    pub fn of(args: &Args) -> Self {
        Self {
            rt: args.rt,
            watchdog: args.watchdog,
            safe: match args.safe_state {
                Safe::Zero => SafeState::Zero,
                Safe::Hold => SafeState::Hold,
            },
            after: match args.after_trip {
                After::Resume => AfterTrip::Resume,
                After::Stay => AfterTrip::Stay,
            },
            input_limit: args.input_limit,
        }
    }
}

/// A wake-up this many ticks late is reported (a stall of the machine: the
/// plant then runs the missed ticks back to back, faster than a relay's
/// input of 16 samples may be read).
const STALL_TICKS: u64 = 10;

/// Runs `ticks` ticks on the wall clock.
pub fn run(ports: &Ports, run: &mut Run, ticks: u64, options: &Options) -> Result<(), Failure> {
    let rt = options.rt;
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
    let m = run.sim().plant().inputs();
    let period = run.sim().period_ns();
    // Commands drained but due in a later tick (the plant woke late), and
    // this tick's switches: preallocated, so the loop does not allocate.
    let mut pending: VecDeque<(u64, Command)> = VecDeque::with_capacity(256);
    let mut switches: Vec<Switch> = Vec::with_capacity(256);
    let mut watchdog = Watchdog::new(options.watchdog, options.after);
    let mut reported_until = 0; // the last stall's catch-up, reported once
    let zero = [0.0; wire::bus::message::MAX_INPUTS];
    let t0 = os::monotonic_ns() + period;
    sleep_until(t0)?;
    ports.publish_measurement(run).map_err(Failure::failed)?;
    for k in 0..ticks {
        let start = t0 + k * period;
        let deadline = start + period;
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
        let mut on_time = false;
        let mut failure = None;
        ports
            .commands
            .drain(|c: &Command| {
                let c = match ports.admit(run, c, options.input_limit) {
                    Ok(Some(c)) => c,
                    Ok(None) => return,
                    Err(e) => {
                        failure.get_or_insert(e);
                        return;
                    }
                };
                let arrival = c.stamps.command_publish_ns.min(woke);
                let due = t0 + (c.seq + 1) * period;
                run.stats_mut().command(c.seq, arrival.saturating_sub(c.stamps.plant_publish_ns), arrival >= due);
                on_time |= c.seq == k && arrival < deadline;
                if pending.len() < pending.capacity() {
                    pending.push_back((arrival, c));
                }
            })
            .map_err(Failure::failed)?;
        if let Some(e) = failure {
            return Err(Failure::failed(e));
        }
        switches.clear();
        while let Some(&(arrival, c)) = pending.front() {
            if arrival >= deadline {
                break;
            }
            pending.pop_front();
            switches.push(Switch::new(arrival.saturating_sub(start), c.input()));
        }
        if !on_time {
            run.stats_mut().missed();
            ports.event(run, EventKind::DeadlineMiss, k).map_err(Failure::failed)?;
        }
        match watchdog.observe(on_time) {
            Transition::Tripped => {
                run.stats_mut().tripped(k);
                ports.event(run, EventKind::WatchdogTrip, k).map_err(Failure::failed)?;
                wire::say!(
                    "plant-proc: watchdog: no on-time command for {} ticks: safe state ({}) from tick {k}{}",
                    options.watchdog,
                    options.safe.describe(),
                    ports.missing_peers()
                );
            }
            Transition::Resumed => {
                ports.event(run, EventKind::WatchdogResume, k).map_err(Failure::failed)?;
                wire::say!("plant-proc: watchdog: on-time commands again: resuming at tick {k}");
            }
            Transition::Steady => {}
        }
        if watchdog.is_safe() {
            run.stats_mut().safe_tick();
            switches.clear();
            if options.safe == SafeState::Zero {
                switches.push(Switch::new(0, &zero[..m]));
            }
        }
        run.close_tick(&switches);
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
