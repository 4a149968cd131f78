//! The plant's ends of the bus.

use std::time::{Duration, Instant};

use plant_proc::run::Run;
use plant_proc::validate::{Verdict, validate};
use wire::bus::message::{Command, EventKind, FLAG_END_OF_RUN, PlantEvent};
use wire::bus::port::{COMMAND, EVENTS, MEASUREMENT, SENSOR};
use wire::bus::{Bus, BusError, Domain, Inlet, Outlet, nodes, os};

pub struct Ports {
    pub bus: Bus,
    pub commands: Inlet<Command>,
    measurement: Outlet<wire::bus::message::StateSample>,
    events: Outlet<PlantEvent>,
}

impl Ports {
    pub fn open(domain: &Domain) -> Result<Self, BusError> {
        let bus = Bus::join(domain, nodes::PLANT)?;
        Ok(Self {
            commands: bus.inlet(COMMAND, 64)?,
            measurement: bus.outlet(MEASUREMENT)?,
            events: bus.outlet(EVENTS)?,
            bus,
        })
    }

    /// Publishes the current tick's measurement, stamped now; returns the stamp.
    pub fn publish_measurement(&self, run: &Run) -> Result<u64, BusError> {
        let mut m = run.measurement();
        m.stamps.plant_publish_ns = os::monotonic_ns();
        self.measurement.publish(m)?;
        Ok(m.stamps.plant_publish_ns)
    }

    /// Publishes a plant event about tick `seq`.
    pub fn event(&self, run: &Run, kind: EventKind, seq: u64) -> Result<(), BusError> {
        let t = run.sim().sim_time_ns(seq);
        self.events.publish(PlantEvent::new(kind, seq, t, os::monotonic_ns())).map(|_| ())
    }

    /// Validates `command` ([`validate`]) with the input limit `limit`;
    /// counts and announces a rejection (an event each) or a clamp (an event
    /// at the first of consecutive clamped ticks), with a line on stderr for
    /// the first of each. Returns the command to apply, if any.
    pub fn admit(&self, run: &mut Run, command: &Command, limit: Option<f64>) -> Result<Option<Command>, BusError> {
        let m = run.sim().plant().inputs();
        match validate(command, m, limit) {
            Verdict::Apply(c) => Ok(Some(c)),
            Verdict::Clamped(c) => {
                let (count, starts_run) = run.stats_mut().clamped(c.seq);
                if starts_run {
                    if count == 1 {
                        wire::say!(
                            "plant-proc: clamped the command for tick {} to the input limit (further clamps are counted, and announced once per run of ticks)",
                            c.seq
                        );
                    }
                    self.event(run, EventKind::CommandClamped, c.seq)?;
                }
                Ok(Some(c))
            }
            Verdict::Reject => {
                if run.stats_mut().rejected() == 1 {
                    let why = if command.inputs as usize == m {
                        "a value is not finite".to_owned()
                    } else {
                        format!("{} inputs for a plant of {m}", command.inputs)
                    };
                    wire::say!(
                        "plant-proc: rejected the command for tick {}: {why} (further rejections are counted, not printed)",
                        command.seq
                    );
                }
                self.event(run, EventKind::CommandRejected, command.seq)?;
                Ok(None)
            }
        }
    }

    /// The last measurement, flagged as the end of the run, and the
    /// end-of-run event.
    pub fn announce_end(&self, run: &Run) -> Result<(), BusError> {
        let mut m = run.measurement();
        m.flags = FLAG_END_OF_RUN;
        m.stamps.plant_publish_ns = os::monotonic_ns();
        self.measurement.publish(m)?;
        self.event(run, EventKind::EndOfRun, run.sim().tick())
    }

    /// Which of noise-proc and controller-proc have no live process in the
    /// domain, as a clause for the watchdog's message ("" when both run).
    pub fn missing_peers(&self) -> String {
        let Ok(members) = nodes::members(self.bus.domain()) else { return String::new() };
        let mut clause = String::new();
        for name in [nodes::NOISE, nodes::CONTROLLER] {
            if !members.iter().any(|m| m.alive && m.name == name) {
                let dead: Vec<String> =
                    members.iter().filter(|m| m.name == name).map(|m| format!("pid {}", m.pid)).collect();
                let what =
                    if dead.is_empty() { "not running".to_owned() } else { format!("dead ({})", dead.join(", ")) };
                clause += &format!("; {name} is {what}");
            }
        }
        clause
    }

    /// Waits (briefly polling: shutdown only) until noise-proc and
    /// controller-proc have closed their ports, so none of them reads from a
    /// plant that is gone; gives up after `limit`.
    pub fn await_peers_gone(&self, limit: Duration) {
        let start = Instant::now();
        while start.elapsed() < limit {
            let sensors = self.bus.peers(SENSOR).map_or(0, |p| p.0);
            let commands = self.bus.peers(COMMAND).map_or(0, |p| p.0);
            if sensors == 0 && commands == 0 {
                return;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}
