//! The two bridges of a stack across hosts, and their start-up.
//!
//! - The **plant's host** (plant-proc, noise-proc, the recorder) sends the
//!   sensor stream and receives the commands: its bridge, to the plant,
//!   *is* the controller (a command publisher of m inputs, created only once
//!   the controller's host is ready, so the plant's start-up handshake,
//!   `bus::handshake`, still means what it says).
//! - The **controller's host** (controller-proc) receives the sensor stream
//!   and sends the commands: its bridge, to the controller, is the clock
//!   (controller-proc runs with `--clock pdp-bridge`), and it ends when the
//!   plant's host is lost without the end of the run.
//!
//! Only these two streams cross; the measurement and the plant's events
//! stay on the plant's host, where the recorder reads them. Every wait is
//! bounded: the start-up by `--startup-timeout`, the loop by
//! [`bus::relay::PEER_CHECK`].

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use bus::handshake::await_length;
use bus::port::{COMMAND, SENSOR};
use bus::relay::clock_gone;
use bus::{Bus, Domain, nodes, os};
use wire::cli::Failure;
use zenoh::Wait;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::Subscriber;
use zenoh::sample::{Sample, SampleKind};

use crate::link::{Carried, RING, inbound, open_session, outbound, publisher, subscriber};
use crate::ready::{Ready, Side, command_key, fingerprint, sensor_key, tokens_of};

/// What a bridge is to do.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Its side.
    pub side: Side,
    /// This host's `ADDRESS:PORT`.
    pub listen: String,
    /// The plant's host's `ADDRESS:PORT` (the controller's side).
    pub connect: Option<String>,
    /// The plant file (both hosts must run the same).
    pub plant: PathBuf,
    /// The domain.
    pub domain: Domain,
    /// The start-up bound.
    pub startup: Duration,
    /// Hold each arriving message this long (a slower network, for tests
    /// and the benchmark).
    pub delay: Duration,
}

/// What a bridge carried, both ways.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Report {
    /// To the other host.
    pub out: Carried,
    /// From the other host.
    pub into: Carried,
}

type Tokens = Subscriber<FifoChannelHandler<Sample>>;

/// Runs the bridge of `plan` until the run ends on its side.
pub fn run(plan: &Plan) -> Result<Report, Failure> {
    let plant = wire::PlantFile::load(&plan.plant)?;
    let ours = fingerprint(&plant);
    let session = open_session(&plan.listen, plan.connect.as_deref())?;
    let name = plan.domain.name().to_owned();
    let tokens = session
        .liveliness()
        .declare_subscriber(tokens_of(&name, plan.side.other()))
        .history(true)
        .wait()
        .map_err(|e| Failure::failed(format!("zenoh liveliness: {e}")))?;
    // Present at once, ready later: the other side refuses another plant
    // file from the first token on, ready or not.
    let present = Ready { side: plan.side, values: 0, fingerprint: ours }.key(&name);
    let _present = declare(&session, present)?;
    let report = match plan.side {
        Side::Plant => plant_side(plan, &session, &tokens, ours)?,
        Side::Controller => controller_side(plan, &session, &tokens, ours, 2 * plant.dof())?,
    };
    let _ = session.close().wait();
    Ok(report)
}

fn joined(domain: &Domain) -> Result<Bus, Failure> {
    Bus::join(domain, nodes::BRIDGE).map_err(Failure::failed)
}

fn plant_side(plan: &Plan, session: &zenoh::Session, tokens: &Tokens, ours: u64) -> Result<Report, Failure> {
    let name = plan.domain.name().to_owned();
    let commands = subscriber(session, command_key(&name))?;
    let sensor = publisher(session, sensor_key(&name))?;
    let bus = joined(&plan.domain)?;
    // The sensor stream's inlet first, so the plant's first tick has a way out.
    let (ready, inlet_made) = mpsc::channel();
    let domain = plan.domain.clone();
    let out = std::thread::spawn(move || {
        let bus = joined(&domain)?;
        let inlet = bus.inlet(SENSOR, RING).map_err(Failure::failed)?;
        let _ = ready.send(());
        outbound(&inlet, &sensor, |m| m.is_end_of_run(), &mut |silent| {
            if clock_gone(&domain, nodes::PLANT, silent) {
                return Err(Failure::failed("plant-proc is gone without the end of the run"));
            }
            Ok(false)
        })
    });
    if inlet_made.recv_timeout(plan.startup).is_err() {
        return Err(finish(out).err().unwrap_or_else(|| Failure::failed("the sensor inlet did not open")));
    }
    let values = await_length(&bus, SENSOR, nodes::NOISE, plan.startup).map_err(Failure::failed)?;
    let token = Ready { side: Side::Plant, values, fingerprint: ours }.key(&name);
    let _token = declare(session, token)?;
    let controller = await_ready(plan, tokens, ours)?;
    let outlet = bus.outlet(COMMAND, controller.values).map_err(Failure::failed)?;
    let mut told = false;
    let into = inbound(&commands, &outlet, plan.delay, |_| false, &mut |_| {
        if !told && lost(tokens) {
            told = true;
            wire::say!("pdp-bridge: the controller's host has left: the plant's watchdog holds it safe");
        }
        Ok(out.is_finished())
    })?;
    let out = finish(out)?;
    // The end of the run reaches the controller's host before this session
    // closes: its bridge leaves once it has passed it on (bounded).
    let since = Instant::now();
    while !told && !lost(tokens) && since.elapsed() < Duration::from_secs(2) {
        std::thread::sleep(Duration::from_millis(10));
    }
    Ok(Report { out, into })
}

fn controller_side(
    plan: &Plan,
    session: &zenoh::Session,
    tokens: &Tokens,
    ours: u64,
    state_values: usize,
) -> Result<Report, Failure> {
    let name = plan.domain.name().to_owned();
    let sensor = subscriber(session, sensor_key(&name))?;
    let commands = publisher(session, command_key(&name))?;
    let bus = joined(&plan.domain)?;
    let plant = await_ready(plan, tokens, ours)?;
    if plant.values != state_values {
        return Err(Failure::input(format!(
            "the plant's host sends samples of {} values, {} has {state_values}: start both hosts with the same plant file",
            plant.values,
            plan.plant.display()
        )));
    }
    let outlet = bus.outlet(SENSOR, plant.values).map_err(Failure::failed)?;
    let done = Arc::new(AtomicBool::new(false));
    let (ready, length) = mpsc::channel();
    let (domain, stop, startup) = (plan.domain.clone(), done.clone(), plan.startup);
    let out = std::thread::spawn(move || {
        let bus = joined(&domain)?;
        // controller-proc publishes commands once it listens to the sensor.
        let inputs = await_length(&bus, COMMAND, nodes::CONTROLLER, startup).map_err(Failure::failed)?;
        let inlet = bus.inlet(COMMAND, RING).map_err(Failure::failed)?;
        let _ = ready.send(inputs);
        outbound(&inlet, &commands, |_| false, &mut |_| Ok(stop.load(Ordering::Relaxed)))
    });
    let Ok(inputs) = length.recv_timeout(startup + Duration::from_secs(1)) else {
        return Err(finish(out).err().unwrap_or_else(|| Failure::failed("the command inlet did not open")));
    };
    let _token = declare(session, Ready { side: Side::Controller, values: inputs, fingerprint: ours }.key(&name))?;
    let mut gone = false;
    let into = inbound(&sensor, &outlet, plan.delay, |m| m.is_end_of_run(), &mut |_| {
        gone |= lost(tokens);
        if gone {
            return Err(Failure::failed(
                "the plant's host is lost without the end of the run (its bridge left the network)",
            ));
        }
        Ok(false)
    });
    done.store(true, Ordering::Relaxed);
    let out = finish(out);
    Ok(Report { into: into?, out: out? })
}

/// What the outbound thread carried, or why it stopped.
fn finish(out: std::thread::JoinHandle<Result<Carried, Failure>>) -> Result<Carried, Failure> {
    out.join().unwrap_or_else(|_| Err(Failure::failed("the outbound thread panicked")))
}

fn declare(session: &zenoh::Session, key: String) -> Result<zenoh::liveliness::LivelinessToken, Failure> {
    session
        .liveliness()
        .declare_token(key.clone())
        .wait()
        .map_err(|e| Failure::failed(format!("zenoh token {key}: {e}")))
}

/// Whether the other side's token was withdrawn (read without waiting).
fn lost(tokens: &Tokens) -> bool {
    let mut gone = false;
    while let Ok(Some(sample)) = tokens.try_recv() {
        gone |= sample.kind() == SampleKind::Delete;
    }
    gone
}

/// Waits (bounded) for the other side's token, and refuses one of another
/// plant file.
fn await_ready(plan: &Plan, tokens: &Tokens, ours: u64) -> Result<Ready, Failure> {
    let (name, other) = (plan.domain.name(), plan.side.other());
    let start = Instant::now();
    loop {
        if os::termination_requested() {
            return Err(Failure::failed(format!("interrupted while waiting for the {}'s host", other.name())));
        }
        if start.elapsed() >= plan.startup {
            let whom = plan.connect.as_deref().map_or_else(
                || format!("is its pdp-bridge connecting to {}?", plan.listen),
                |peer| format!("is {peer} reachable, and its pdp-bridge running?"),
            );
            return Err(Failure::failed(format!(
                "after {:.1} s the {}'s host has not joined domain {name:?} ({whom})",
                plan.startup.as_secs_f64(),
                other.name()
            )));
        }
        let sample =
            tokens.recv_timeout(Duration::from_millis(100)).map_err(|e| Failure::failed(format!("network: {e}")))?;
        let Some(ready) = sample
            .filter(|s| s.kind() == SampleKind::Put)
            .and_then(|s| Ready::parse(name, s.key_expr().as_str()))
            .filter(|r| r.side == other)
        else {
            continue;
        };
        if ready.fingerprint != ours {
            return Err(Failure::input(format!(
                "the {}'s host runs another plant than {}: start both hosts with the same plant file",
                other.name(),
                plan.plant.display()
            )));
        }
        if ready.values > 0 {
            return Ok(ready);
        }
    }
}
