//! The plant's ends of the bus.

use std::time::{Duration, Instant};

use bus::message::{CommandHeader, EventKind, FLAG_END_OF_RUN, PlantEvent, StateHeader};
use bus::port::{COMMAND, EVENTS, MEASUREMENT, SENSOR};
use bus::{Bus, BusError, Domain, Inlet, Outlet, nodes, os};
use plant_proc::policy::{Notice, PolicyConfig};
use plant_proc::run::Run;

/// The commands the plant's inlet keeps between two of its drains.
const COMMANDS_KEPT: usize = 64;

pub struct Ports {
    pub bus: Bus,
    pub commands: Inlet<CommandHeader>,
    measurement: Outlet<StateHeader>,
    events: Outlet<PlantEvent>,
}

impl Ports {
    /// The ends of a plant of `dof` coordinates: its samples are sized for it.
    pub fn open(domain: &Domain, dof: usize) -> Result<Self, BusError> {
        let bus = Bus::join(domain, nodes::PLANT)?;
        Ok(Self {
            // Every command, not the newest (a board's): a late one and its
            // successor can land in one tick, and the tick policy, the
            // timing trace and a replay of it must see both.
            commands: bus.inlet(COMMAND, COMMANDS_KEPT)?,
            measurement: bus.outlet(MEASUREMENT, 2 * dof)?,
            events: bus.outlet(EVENTS, 0)?,
            bus,
        })
    }

    /// Publishes the current tick's measurement, stamped now; returns the stamp.
    pub fn publish_measurement(&self, run: &Run) -> Result<u64, BusError> {
        let (mut header, parts) = run.measurement();
        header.stamps.plant_publish_ns = os::monotonic_ns();
        self.measurement.publish(&header, &parts)?;
        Ok(header.stamps.plant_publish_ns)
    }

    /// Publishes a plant event about tick `seq` (of `period_ns`).
    pub fn event(&self, kind: EventKind, seq: u64, period_ns: u64) -> Result<(), BusError> {
        self.events.publish(&PlantEvent::new(kind, seq, seq * period_ns, os::monotonic_ns()), &[]).map(|_| ())
    }

    /// The last measurement, flagged as the end of the run, and the
    /// end-of-run event.
    pub fn announce_end(&self, run: &Run) -> Result<(), BusError> {
        let (mut header, parts) = run.measurement();
        header.flags = FLAG_END_OF_RUN;
        header.stamps.plant_publish_ns = os::monotonic_ns();
        self.measurement.publish(&header, &parts)?;
        self.event(EventKind::EndOfRun, run.sim().tick(), run.sim().period_ns())
    }

    /// The announcer of a run's notices under `policy`.
    pub fn announcer<'a>(&'a self, policy: &PolicyConfig) -> Announcer<'a> {
        Announcer { ports: self, policy: *policy, failure: None }
    }

    /// Which of noise-proc and controller-proc have no live process in the
    /// domain, as a clause for the watchdog's message ("" when both run).
    pub fn missing_peers(&self) -> String {
        let Ok(members) = nodes::members(self.bus.domain()) else { return String::new() };
        let mut clause = String::new();
        let bridge = members.iter().find(|m| m.alive && m.name == nodes::BRIDGE);
        for name in [nodes::NOISE, nodes::CONTROLLER] {
            if let Some(bridge) = bridge.filter(|_| name == nodes::CONTROLLER) {
                // A stack across hosts: the controller is the other host's.
                clause += &format!(
                    "; {name} runs on the controller's host, behind {} (pid {}, alive): the link or that host is silent",
                    bridge.name, bridge.pid
                );
            } else if !members.iter().any(|m| m.alive && m.name == name) {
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

/// Announces the tick policy's notices: a plant event each, and a line on
/// stderr for a trip, a resume and the first rejection or clamp.
pub struct Announcer<'a> {
    ports: &'a Ports,
    policy: PolicyConfig,
    failure: Option<BusError>,
}

impl Announcer<'_> {
    /// One notice.
    pub fn notice(&mut self, notice: Notice) {
        let (kind, seq) = match notice {
            Notice::Missed(k) => (EventKind::DeadlineMiss, k),
            Notice::Tripped(k) => {
                wire::say!(
                    "plant-proc: watchdog: no on-time command for {} ticks: safe state ({}) from tick {k}{}",
                    self.policy.watchdog,
                    self.policy.safe.describe(),
                    self.ports.missing_peers()
                );
                (EventKind::WatchdogTrip, k)
            }
            Notice::Resumed(k) => {
                wire::say!("plant-proc: watchdog: on-time commands again: resuming at tick {k}");
                (EventKind::WatchdogResume, k)
            }
            Notice::Rejected { seq, count, inputs, whole } => {
                if count == 1 {
                    let m = self.policy.inputs;
                    let why = if inputs as usize != m {
                        format!("{inputs} inputs for a plant of {m}")
                    } else if !whole {
                        format!("its values are not the {m} its header claims")
                    } else {
                        "a value is not finite".to_owned()
                    };
                    wire::say!(
                        "plant-proc: rejected the command for tick {seq}: {why} (further rejections are counted, not printed)"
                    );
                }
                (EventKind::CommandRejected, seq)
            }
            Notice::Clamped { seq, count } => {
                if count == 1 {
                    wire::say!(
                        "plant-proc: clamped the command for tick {seq} to the input limit (further clamps are counted, and announced once per run of ticks)"
                    );
                }
                (EventKind::CommandClamped, seq)
            }
        };
        if let Err(e) = self.ports.event(kind, seq, self.policy.period_ns)
            && self.failure.is_none()
        {
            self.failure = Some(e);
        }
    }

    /// The first failure to publish an event, if any.
    pub fn result(&mut self) -> Result<(), BusError> {
        self.failure.take().map_or(Ok(()), Err)
    }
}
