//! Lockstep: publish tick k, sleep until command k arrives, integrate with
//! it held over the tick. No clock: deterministic, and equal to the
//! in-process loop, even across a restart of noise-proc.

use std::time::{Duration, Instant};

use plant_proc::run::Run;
use plant_proc::sim::Switch;
use wire::bus::message::{Command, MAX_INPUTS};
use wire::bus::os;
use wire::cli::Failure;

use crate::ports::Ports;

/// Runs `ticks` ticks; `silence` is how long a command may take; commands
/// beyond `input_limit` are clamped.
pub fn run(
    ports: &Ports,
    run: &mut Run,
    ticks: u64,
    silence: Duration,
    input_limit: Option<f64>,
) -> Result<(), Failure> {
    let m = run.sim().plant().inputs();
    for k in 0..ticks {
        if os::termination_requested() {
            return Err(Failure::failed(format!("terminated by a signal at tick {k}")));
        }
        let published = ports.publish_measurement(run).map_err(Failure::failed)?;
        let u = await_command(ports, run, k, silence, input_limit)?;
        let arrival = os::monotonic_ns();
        run.stats_mut().command(k, arrival.saturating_sub(published), false);
        run.close_tick(&[Switch::new(0, &u[..m])]);
    }
    Ok(())
}

/// Sleeps on the command topic until the command for tick `k` arrives.
fn await_command(
    ports: &Ports,
    run: &mut Run,
    k: u64,
    silence: Duration,
    input_limit: Option<f64>,
) -> Result<[f64; MAX_INPUTS], Failure> {
    let since = Instant::now();
    let mut found = None;
    loop {
        ports
            .commands
            .drain(|c: &Command| {
                if c.seq != k {
                    return; // a stale command of an earlier tick
                }
                found = Some(ports.admit(run, c, input_limit));
            })
            .map_err(Failure::failed)?;
        if let Some(Some(c)) = found.take().transpose().map_err(Failure::failed)? {
            return Ok(c.u);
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
        // offer it again after each silent wait. Every consumer drops a tick
        // it has seen, and the noise is a function of the tick, so a
        // restarted noise-proc sends the same sample again.
        if !ports.commands.wait(Duration::from_millis(100)).map_err(Failure::failed)? {
            ports.publish_measurement(run).map_err(Failure::failed)?;
        }
    }
}
