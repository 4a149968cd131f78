//! The plant's ends of the bus.

use std::time::{Duration, Instant};

use plant_proc::run::Run;
use wire::bus::message::{Command, EventKind, FLAG_END_OF_RUN, PlantEvent};
use wire::bus::port::{COMMAND, EVENTS, MEASUREMENT, SENSOR};
use wire::bus::{Bus, BusError, Domain, Inlet, Outlet, os};

pub struct Ports {
    pub bus: Bus,
    pub commands: Inlet<Command>,
    measurement: Outlet<wire::bus::message::StateSample>,
    events: Outlet<PlantEvent>,
}

impl Ports {
    pub fn open(domain: &Domain) -> Result<Self, BusError> {
        let bus = Bus::join(domain, "plant")?;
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

    /// The last measurement, flagged as the end of the run, and the
    /// end-of-run event.
    pub fn announce_end(&self, run: &Run) -> Result<(), BusError> {
        let mut m = run.measurement();
        m.flags = FLAG_END_OF_RUN;
        m.stamps.plant_publish_ns = os::monotonic_ns();
        self.measurement.publish(m)?;
        self.event(run, EventKind::EndOfRun, run.sim().tick())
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
