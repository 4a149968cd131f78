//! `raw-chain floor`: what the operating system needs to wake three
//! processes in turn, with no iceoryx2. The source and two forked children
//! pass a message of the stack's sizes (a state sample on the first two
//! hops, a command on the way back) through futex words in shared memory
//! (`bus::futex`), each blocking until its word changes; the source
//! paces and times the chain exactly as `raw-chain source` does.

use std::time::Duration;

use bus::args::{apply_slice, cpu_list, slice_in_range};
use bus::futex::PAYLOAD_WORDS;
use bus::futex::{SharedHops, fork, wait_child};
use bus::message::{command_bytes, state_bytes};
use bus::os;
use plant_proc::stats::RunStats;
use wire::cli::Failure;

use crate::Pace;
use crate::phases::{Moments, Phases};
use crate::source::{SourceArgs, prepare, report, sleep_until, ticks};

/// The message that ends the chain (each child passes it on, then exits).
const STOP: u32 = u32::MAX;

/// How long a child waits for its next message before it gives up.
const SILENCE: Duration = Duration::from_secs(5);

/// Words of a state sample and of a command of the raw chain (the cart's
/// sizes), as the stack's hops carry them.
fn words(bytes: usize) -> usize {
    bytes.div_ceil(8)
}

/// A child: copies each message of hop `from` onto hop `to` until STOP (0),
/// or until `from` is silent for [`SILENCE`] (1); with `phases`, prints the
/// phases of its hops at the end. Kept out of line, so that
/// `scripts/hop-footprint.sh --instructions` can count its instructions.
#[inline(never)]
fn relay(hops: &SharedHops, (from, to): (usize, usize), words: usize, phases: Option<&str>) -> i32 {
    let mut buffer = [0u64; PAYLOAD_WORDS];
    let mut seen = 0;
    let mut timed = Phases::default();
    loop {
        let next = hops.hop(from).wait_past(seen, SILENCE);
        let (woke, upstream) = (os::monotonic_ns(), hops.hop(from).latest().1);
        if next == seen {
            return 1;
        }
        seen = next;
        hops.hop(from).read(&mut buffer[..words]);
        let got = os::monotonic_ns();
        let sent = hops.hop(to).store(next, &buffer[..words]);
        hops.hop(to).wake();
        let notified = os::monotonic_ns();
        if next == STOP {
            if let Some(who) = phases {
                wire::say!("{}", timed.line(who));
            }
            return 0;
        }
        if phases.is_some() {
            timed.hop(Moments { upstream, woke, got, sending: got, sent, notified });
        }
    }
}

/// Runs the floor; `relay_cpus` places its forked relays (checked before
/// `--cpu` pinned this process: [`relay_cpus`]).
pub fn run(args: &SourceArgs, relay_cpus: Option<Vec<usize>>) -> Result<(), Failure> {
    let ticks = ticks(args)?;
    let slices = relay_slices(args)?;
    if ticks >= u64::from(STOP) {
        return Err(Failure::input(format!("--duration {}: too many ticks for the floor's counters", args.duration)));
    }
    let hops = SharedHops::new(3).map_err(Failure::failed)?;
    let child = |(from, to), words, name, slice: Option<u64>| {
        if let Some(cpus) = &relay_cpus
            && let Err(e) = os::pin_to_cpus(cpus)
        {
            wire::say!("{name}: --relay-cpu: {e}");
            return 1;
        }
        if let Some(us) = slice {
            let _ = apply_slice("--relay-slice-us", us); // in range: checked before the fork
        }
        relay(&hops, (from, to), words, args.phases.then_some(name))
    };
    let children = [
        fork(|| child((0, 1), words(state_bytes(crate::DOF)), "floor-forward", slices[0])).map_err(Failure::failed)?,
        fork(|| child((1, 2), words(command_bytes(1)), "floor-answer", slices[1])).map_err(Failure::failed)?,
    ];
    prepare(args);
    let mut stats = RunStats::new(2, 1, 0);
    let started = os::monotonic_ns();
    let counts = match args.pace {
        Pace::Wall => wall(&hops, &mut stats, args.rate, ticks),
        Pace::Lockstep => lockstep(&hops, &mut stats, ticks),
    };
    hops.hop(0).put(STOP, &[]);
    let statuses = children.map(wait_child);
    let counts = counts?;
    if statuses.iter().any(|s| *s != Some(0)) {
        return Err(Failure::failed(format!("a relay of the floor did not end cleanly: {statuses:?}")));
    }
    let mode = match args.pace {
        Pace::Wall => "floor-wall",
        Pace::Lockstep => "floor-lockstep",
    };
    report(args, mode, ticks, counts, &stats, started)
}

/// Publishes sample `k` (message k + 1); returns its stamp.
fn publish(hops: &SharedHops, k: u64) -> u64 {
    hops.hop(0).put(k as u32 + 1, &[k; PAYLOAD_WORDS][..words(state_bytes(crate::DOF))])
}

/// Tick k+1 is due at `T0 + (k+1) / rate`; its command must be back by then.
fn wall(hops: &SharedHops, stats: &mut RunStats, rate: u32, ticks: u64) -> Result<(u64, u64), Failure> {
    let period = 1_000_000_000 / u64::from(rate);
    let t0 = os::first_deadline_ns(os::monotonic_ns(), period);
    let mut published = vec![0u64; ticks as usize];
    let (mut misses, mut late, mut answered) = (0, 0, 0u32);
    sleep_until(t0)?;
    published[0] = publish(hops, 0);
    for k in 0..ticks {
        let deadline = t0 + (k + 1) * period;
        sleep_until(deadline)?;
        let woke = os::monotonic_ns();
        stats.woke(woke.saturating_sub(deadline));
        let (sequence, arrival) = hops.hop(2).latest();
        let mut on_time = false;
        if sequence != answered {
            answered = sequence;
            let seq = u64::from(sequence) - 1;
            let is_late = arrival >= t0 + (seq + 1) * period;
            late += u64::from(is_late);
            stats.command(seq, arrival.saturating_sub(published[seq as usize]), is_late);
            on_time = seq == k && !is_late;
        }
        misses += u64::from(!on_time);
        if k + 1 < ticks {
            published[k as usize + 1] = publish(hops, k + 1);
        }
    }
    Ok((misses, late))
}

/// The next sample as soon as the command of this one is back.
fn lockstep(hops: &SharedHops, stats: &mut RunStats, ticks: u64) -> Result<(u64, u64), Failure> {
    for k in 0..ticks {
        if os::termination_requested() {
            return Err(Failure::failed("terminated by a signal"));
        }
        let sent = publish(hops, k);
        let want = k as u32 + 1;
        let back = hops.hop(2);
        if back.wait_past(want - 1, SILENCE) != want {
            return Err(Failure::failed(format!("no command for tick {k} within {:.1} s", SILENCE.as_secs_f64())));
        }
        stats.command(k, back.latest().1.saturating_sub(sent), false);
    }
    Ok((0, 0))
}

/// The slices of `--relay-slice-us FORWARD,ANSWER` in µs, each checked.
fn relay_slices(args: &SourceArgs) -> Result<[Option<u64>; 2], Failure> {
    const FLAG: &str = "--relay-slice-us";
    let Some(list) = &args.relay_slice_us else { return Ok([None, None]) };
    let bad = || Failure::input(format!("{FLAG} {list}: give two slices in us, forward then answer (300,100)"));
    let (forward, answer) = list.split_once(',').ok_or_else(bad)?;
    let us = |s: &str| s.trim().parse::<u64>().map_err(|_| bad()).and_then(|us| slice_in_range(FLAG, us));
    Ok([Some(us(forward)?), Some(us(answer)?)])
}

/// The CPUs of `--relay-cpu`, checked against the CPUs this process may use
/// before `--cpu` narrows them.
pub fn relay_cpus(args: &SourceArgs) -> Result<Option<Vec<usize>>, Failure> {
    let Some(list) = &args.relay_cpu else { return Ok(None) };
    let cpus =
        cpu_list(list, &os::allowed_cpus()).map_err(|e| Failure::input(e.replacen("--cpu", "--relay-cpu", 1)))?;
    Ok(Some(cpus))
}
