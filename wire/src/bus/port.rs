//! Topics, and the two ends of one: an [`Outlet`] publishes then notifies; an
//! [`Inlet`] blocks on the notification, then drains its subscriber
//! ("publish, then notify"; nobody busy-polls).

use std::fmt::Debug;
use std::marker::PhantomData;
use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use super::message::{Command, PlantEvent, StateSample};
use super::{BusError, Domain, nodes};

/// A stream: a publish-subscribe service and its event service of the same
/// name.
#[derive(Debug)]
pub struct Topic<T> {
    /// The service name.
    pub name: &'static str,
    payload: PhantomData<T>,
}

impl<T> Clone for Topic<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Topic<T> {}

const fn topic<T>(name: &'static str) -> Topic<T> {
    Topic { name, payload: PhantomData }
}

/// The plant's true state, every tick.
pub const MEASUREMENT: Topic<StateSample> = topic("pdp/plant/measurement");
/// The sensor sample (measurement plus noise).
pub const SENSOR: Topic<StateSample> = topic("pdp/noise/sensor");
/// The controller's command.
pub const COMMAND: Topic<Command> = topic("pdp/controller/command");
/// Plant events (deadline misses, end of run).
pub const EVENTS: Topic<PlantEvent> = topic("pdp/plant/events");

/// The largest subscriber buffer any port may ask for (the recorder's).
pub const MAX_BUFFER: usize = 1024;

/// A topic's data service and its event service.
type Services<T> = (publish_subscribe::PortFactory<ipc::Service, T, ()>, event::PortFactory<ipc::Service>);

/// One process's attachment to a domain: an iceoryx2 node.
pub struct Bus {
    node: Node<ipc::Service>,
    domain: Domain,
}

impl Bus {
    /// Joins `domain` as the node `name` (the program's name, which the
    /// other processes look for in [`super::nodes`]). Signals are left to
    /// the program ([`super::os`]).
    ///
    /// What dead processes of the domain left behind (a predecessor killed
    /// with SIGKILL, say) is removed first, by iceoryx2's
    /// `cleanup-dead-nodes-on-creation` and a second pass for anything that
    /// was being cleaned at that moment; each one is named on stderr, so a
    /// restart's clean-up shows.
    pub fn join(domain: &Domain, name: &str) -> Result<Self, BusError> {
        let node_name = NodeName::new(name).map_err(|e| BusError::new("node name", e))?;
        let dead: Vec<_> = nodes::members(domain)?.into_iter().filter(|m| !m.alive).collect();
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&domain.config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| BusError::new("create node", e))?;
        if !dead.is_empty() {
            node.try_cleanup_dead_nodes();
            let left = nodes::members(domain)?;
            for member in &dead {
                let verb = if left.contains(member) { "could not remove" } else { "removed" };
                crate::say!("{name}: {verb} what {member} left in domain {:?}", domain.name());
            }
        }
        Ok(Self { node, domain: domain.clone() })
    }

    /// The domain.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    fn services<T: Debug + ZeroCopySend>(&self, topic: Topic<T>) -> Result<Services<T>, BusError> {
        let name = ServiceName::new(topic.name).map_err(|e| BusError::new(topic.name, e))?;
        let data = self
            .node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .enable_safe_overflow(true)
            .history_size(0)
            .subscriber_max_buffer_size(MAX_BUFFER)
            .subscriber_max_borrowed_samples(2)
            .max_publishers(2)
            .max_subscribers(4)
            .max_nodes(8)
            .open_or_create()
            .map_err(|e| BusError::new(topic.name, e))?;
        let events = self
            .node
            .service_builder(&name)
            .event()
            .max_notifiers(2)
            .max_listeners(4)
            .max_nodes(8)
            .open_or_create()
            .map_err(|e| BusError::new(topic.name, e))?;
        Ok((data, events))
    }

    /// The publishing end of `topic`.
    pub fn outlet<T: Debug + ZeroCopySend>(&self, topic: Topic<T>) -> Result<Outlet<T>, BusError> {
        let (data, events) = self.services(topic)?;
        let publisher =
            data.publisher_builder().max_loaned_samples(2).create().map_err(|e| BusError::new(topic.name, e))?;
        let notifier = events.notifier_builder().create().map_err(|e| BusError::new(topic.name, e))?;
        Ok(Outlet { publisher, notifier, topic })
    }

    /// The receiving end of `topic`, keeping up to `buffer` unread samples
    /// (the oldest is overwritten when full; [`MAX_BUFFER`] at most).
    pub fn inlet<T: Debug + ZeroCopySend>(&self, topic: Topic<T>, buffer: usize) -> Result<Inlet<T>, BusError> {
        let (data, events) = self.services(topic)?;
        let subscriber = data
            .subscriber_builder()
            .buffer_size(buffer.clamp(1, MAX_BUFFER))
            .create()
            .map_err(|e| BusError::new(topic.name, e))?;
        let listener = events.listener_builder().create().map_err(|e| BusError::new(topic.name, e))?;
        Ok(Inlet { subscriber, listener, topic })
    }

    /// How many publishers and subscribers `topic` has right now.
    pub fn peers<T: Debug + ZeroCopySend>(&self, topic: Topic<T>) -> Result<(usize, usize), BusError> {
        let (data, _) = self.services(topic)?;
        let dynamic = data.dynamic_config();
        Ok((dynamic.number_of_publishers(), dynamic.number_of_subscribers()))
    }
}

/// Publishes on a topic, then notifies its listeners.
pub struct Outlet<T: Debug + ZeroCopySend + 'static> {
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    topic: Topic<T>,
}

impl<T: Debug + ZeroCopySend + 'static> Outlet<T> {
    /// Writes `value` into shared memory, sends it and wakes the listeners;
    /// returns how many subscribers received it.
    pub fn publish(&self, value: T) -> Result<usize, BusError> {
        let sample = self.publisher.loan_uninit().map_err(|e| BusError::new(self.topic.name, e))?;
        let delivered = sample.write_payload(value).send().map_err(|e| BusError::new(self.topic.name, e))?;
        self.notifier.notify().map_err(|e| BusError::new(self.topic.name, e))?;
        Ok(delivered)
    }
}

/// Receives a topic; blocks on its notifications.
pub struct Inlet<T: Debug + ZeroCopySend + 'static> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
    topic: Topic<T>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Inlet<T> {
    /// Sleeps until a notification arrives or `timeout` passes (a signal
    /// also ends the wait); returns whether one arrived. Does not receive.
    pub fn wait(&self, timeout: Duration) -> Result<bool, BusError> {
        use iceoryx2::port::listener::ListenerWaitError;
        match self.listener.timed_wait(|_| {}, timeout) {
            Ok(count) => Ok(count > 0),
            Err(ListenerWaitError::InterruptSignal) => Ok(false),
            Err(e) => Err(BusError::new(self.topic.name, e)),
        }
    }

    /// Consumes pending notifications and calls `f` on every waiting sample,
    /// oldest first; returns how many there were.
    pub fn drain(&self, mut f: impl FnMut(&T)) -> Result<usize, BusError> {
        self.listener.try_wait(|_| {}).map_err(|e| BusError::new(self.topic.name, e))?;
        let mut count = 0;
        while let Some(sample) = self.subscriber.receive().map_err(|e| BusError::new(self.topic.name, e))? {
            f(&sample);
            count += 1;
        }
        Ok(count)
    }
}
