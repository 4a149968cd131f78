//! The raw chain's clock and stopwatch.

use std::path::PathBuf;
use std::time::Duration;

use bus::handshake::{Expected, await_stack};
use bus::message::{Command, CommandHeader, FLAG_END_OF_RUN, StateHeader};
use bus::port::{COMMAND, MEASUREMENT};
use bus::{Bus, Domain, Inlet, Outlet, os};
use clap::Args;
use plant_proc::stats::{RunStats, Timing};
use serde::Serialize;
use wire::cli::Failure;

use crate::Pace;
use crate::phases::Phases;

#[derive(Debug, Args)]
pub struct SourceArgs {
    /// Ticks per second.
    #[arg(long, default_value_t = 1000)]
    pub rate: u32,
    /// Seconds to run.
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    #[arg(long, value_enum, default_value_t = Pace::Wall)]
    pub pace: Pace,
    /// SCHED_FIFO and mlockall, where permitted.
    #[arg(long)]
    pub rt: bool,
    /// Summary file (JSON).
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Time the phases of each publish and print them at the end
    /// (`crate::phases`).
    #[arg(long)]
    pub phases: bool,
    /// `floor` only: the CPUs of its forked relays (`--cpu` places the
    /// source; the iceoryx2 relays take their own `--cpu`).
    #[arg(long, value_name = "LIST")]
    pub relay_cpu: Option<String>,
    /// `floor` only: the time slices of its forked relays, forward then
    /// answer, in µs (`300,100`), as `--slice-us` asks for the iceoryx2
    /// relays'; default: the kernel's.
    #[arg(long, value_name = "US,US")]
    pub relay_slice_us: Option<String>,
}

/// What `--summary` holds: plant-proc's timing block and miss counts.
#[derive(Serialize)]
struct Summary {
    mode: &'static str,
    rate_hz: u32,
    ticks: u64,
    deadline_misses: u64,
    late_commands: u64,
    timing: Timing,
}

struct Ends {
    samples: Outlet<StateHeader>,
    commands: Inlet<CommandHeader>,
    phases: Option<Phases>,
}

/// The run's tick count, after checking the flags.
pub fn ticks(args: &SourceArgs) -> Result<u64, Failure> {
    if args.rate == 0 || !(args.duration.is_finite() && args.duration > 0.0) {
        return Err(Failure::input(format!(
            "--rate {} --duration {}: both must be positive",
            args.rate, args.duration
        )));
    }
    Ok((args.duration * f64::from(args.rate)).round() as u64)
}

/// Timer slack, and `--rt` where asked.
pub fn prepare(args: &SourceArgs) {
    os::minimize_timer_slack();
    if args.rt {
        let r = os::try_realtime(80);
        wire::say!("raw-chain: --rt: SCHED_FIFO {:?}, mlockall {:?}", r.fifo, r.locked);
    }
}

pub fn run(args: &SourceArgs, domain: &Domain, startup: Duration) -> Result<(), Failure> {
    let ticks = ticks(args)?;
    let bus = Bus::join(domain, super::SOURCE).map_err(Failure::failed)?;
    let mut ends = Ends {
        // As plant-proc: every command, from the stream.
        commands: bus.inlet(COMMAND, 64).map_err(Failure::failed)?,
        samples: bus.outlet(MEASUREMENT, 2 * super::DOF).map_err(Failure::failed)?,
        phases: args.phases.then(Phases::default),
    };
    await_stack(&bus, Expected { extra_measurement_subscribers: 0, inputs: 1 }, startup).map_err(Failure::failed)?;
    prepare(args);
    let mut stats = RunStats::new(2, 1, 0);
    let started = os::monotonic_ns();
    let (misses, late) = match args.pace {
        Pace::Wall => wall(&mut ends, &mut stats, args.rate, ticks)?,
        Pace::Lockstep => lockstep(&mut ends, &mut stats, ticks, startup)?,
    };
    if let Some(phases) = ends.phases.take() {
        wire::say!("{}", phases.line("raw-source"));
    }
    let end = StateHeader { flags: FLAG_END_OF_RUN, ..StateHeader::new(ticks, 0, super::DOF) };
    ends.samples.publish(&end, &[&ZEROS]).map_err(Failure::failed)?;
    let mode = match args.pace {
        Pace::Wall => "raw-wall",
        Pace::Lockstep => "raw-lockstep",
    };
    report(args, mode, ticks, (misses, late), &stats, started)
}

/// Prints the run's line and writes `--summary`.
pub fn report(
    args: &SourceArgs,
    mode: &'static str,
    ticks: u64,
    (misses, late): (u64, u64),
    stats: &RunStats,
    started: u64,
) -> Result<(), Failure> {
    let wall_s = (os::monotonic_ns() - started) as f64 * 1e-9;
    let summary = Summary {
        mode,
        rate_hz: args.rate,
        ticks,
        deadline_misses: misses,
        late_commands: late,
        timing: stats.timing(os::usage(), wall_s),
    };
    wire::say!(
        "raw-chain: {mode}: {ticks} ticks in {wall_s:.2} s ({:.0} ticks/s); latency p50 {:.1} us, p99 {:.1} us; {misses} misses",
        ticks as f64 / wall_s,
        summary.timing.loop_latency.p50_us,
        summary.timing.loop_latency.p99_us
    );
    if let Some(path) = &args.summary {
        let text = serde_json::to_string_pretty(&summary).map_err(Failure::failed)?;
        std::fs::write(path, text).map_err(|e| Failure::input(format!("--summary {}: {e}", path.display())))?;
    }
    Ok(())
}

/// The state the source publishes every tick (the cart at rest).
const ZEROS: [f64; 2 * super::DOF] = [0.0; 2 * super::DOF];

/// A sample of tick `k`, stamped as it is published.
fn publish(ends: &mut Ends, k: u64) -> Result<(), Failure> {
    let mut s = StateHeader::new(k, k, super::DOF);
    let sending = os::monotonic_ns();
    s.stamps.plant_publish_ns = sending;
    ends.samples.send(&s, &[&ZEROS]).map_err(Failure::failed)?;
    let sent = os::monotonic_ns();
    ends.samples.notify().map_err(Failure::failed)?;
    if let Some(phases) = &mut ends.phases {
        phases.output(sending, sent, os::monotonic_ns());
    }
    ends.samples.follow(&s, &[&ZEROS]).map_err(Failure::failed)
}

/// Tick k+1 is due at `T0 + (k+1) / rate`; its command must be back by then.
fn wall(ends: &mut Ends, stats: &mut RunStats, rate: u32, ticks: u64) -> Result<(u64, u64), Failure> {
    let period = 1_000_000_000 / u64::from(rate);
    let t0 = os::first_deadline_ns(os::monotonic_ns(), period);
    let (mut misses, mut late) = (0, 0);
    sleep_until(t0)?;
    publish(ends, 0)?;
    for k in 0..ticks {
        let deadline = t0 + (k + 1) * period;
        sleep_until(deadline)?;
        let woke = os::monotonic_ns();
        stats.woke(woke.saturating_sub(deadline));
        let mut on_time = false;
        ends.commands
            .drain(|c: &Command<'_>| {
                let arrival = c.stamps.command_publish_ns.min(woke);
                let is_late = arrival >= t0 + (c.seq + 1) * period;
                late += u64::from(is_late);
                stats.command(c.seq, arrival.saturating_sub(c.stamps.plant_publish_ns), is_late);
                on_time |= c.seq == k && !is_late;
            })
            .map_err(Failure::failed)?;
        misses += u64::from(!on_time);
        if k + 1 < ticks {
            publish(ends, k + 1)?;
        }
    }
    Ok((misses, late))
}

/// The next sample as soon as the command of this one is back.
fn lockstep(ends: &mut Ends, stats: &mut RunStats, ticks: u64, silence: Duration) -> Result<(u64, u64), Failure> {
    for k in 0..ticks {
        publish(ends, k)?;
        let mut back = false;
        while !back {
            if os::termination_requested() {
                return Err(Failure::failed("terminated by a signal"));
            }
            if !ends.commands.wait(silence).map_err(Failure::failed)? {
                return Err(Failure::failed(format!("no command for tick {k} within {:.1} s", silence.as_secs_f64())));
            }
            ends.commands
                .drain(|c: &Command<'_>| {
                    if c.seq == k {
                        back = true;
                        stats.command(k, c.stamps.command_publish_ns.saturating_sub(c.stamps.plant_publish_ns), false);
                    }
                })
                .map_err(Failure::failed)?;
        }
    }
    Ok((0, 0))
}

/// Sleeps to an absolute deadline (a signal ends the run).
pub fn sleep_until(deadline_ns: u64) -> Result<(), Failure> {
    os::pace_until_ns(deadline_ns).then_some(()).ok_or_else(|| Failure::failed("terminated by a signal"))
}
