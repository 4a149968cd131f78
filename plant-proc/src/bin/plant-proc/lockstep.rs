//! Lockstep: publish tick k, sleep until command k arrives, integrate with
//! it held over the tick. No clock: deterministic, and equal to the
//! in-process loop, even across a restart of noise-proc.

use std::time::{Duration, Instant};

use plant_proc::run::Run;
use plant_proc::sim::Switch;
use plant_proc::watchdog::SafeState;
use wire::bus::message::{Command, MAX_INPUTS};
use wire::bus::os;
use wire::cli::Failure;

use crate::ports::Ports;

/// Runs `ticks` ticks; `silence` is how long a command may take; commands
/// beyond `input_limit` are clamped; a tick whose command is rejected runs
/// in the safe state `safe` (and counts as missed).
pub fn run(
    ports: &Ports,
    run: &mut Run,
    ticks: u64,
    silence: Duration,
    input_limit: Option<f64>,
    safe: SafeState,
) -> Result<(), Failure> {
    let m = run.sim().plant().inputs();
    let mut last = [0.0; MAX_INPUTS];
    for k in 0..ticks {
        if os::termination_requested() {
            return Err(Failure::failed(format!("terminated by a signal at tick {k}")));
        }
        let published = ports.publish_measurement(run).map_err(Failure::failed)?;
        let command = await_command(ports, run, k, silence, input_limit)?;
        let arrival = os::monotonic_ns();
        run.stats_mut().command(k, arrival.saturating_sub(published), false);
        match command {
            Some(u) => last = u,
            None => {
                run.stats_mut().missed();
                if safe == SafeState::Zero {
                    last = [0.0; MAX_INPUTS];
                }
            }
        }
        run.close_tick(&[Switch::new(0, &last[..m])]);
    }
    Ok(())
}

/// Sleeps on the command topic until the command for tick `k` arrives;
/// `None` if it was rejected.
fn await_command(
    ports: &Ports,
    run: &mut Run,
    k: u64,
    silence: Duration,
    input_limit: Option<f64>,
) -> Result<Option<[f64; MAX_INPUTS]>, Failure> {
    let since = Instant::now();
    let mut found = None;
    loop {
        ports
            .commands
            .drain(|c: &Command| {
                if c.seq != k || found.is_some() {
                    return; // a stale command of an earlier tick, or a second answer
                }
                found = Some(ports.admit(run, c, input_limit));
            })
            .map_err(Failure::failed)?;
        if let Some(verdict) = found {
            return Ok(verdict.map_err(Failure::failed)?.map(|c| c.u));
        }
        if os::termination_requested() {
            return Err(Failure::failed(format!("terminated by a signal at tick {k}")));
        }
        if since.elapsed() > silence {
            return Err(Failure::failed(format!(
                "no valid command for tick {k} within {:.1} s (is controller-proc running?)",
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
