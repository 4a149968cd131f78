//! Topics, and the two ends of one: an [`Outlet`] publishes then notifies; an
//! [`Inlet`] blocks on the notification, then drains its subscriber
//! ("publish, then notify"; nobody busy-polls). The event concept under
//! them, and how the inlet sleeps, is the domain's [`WakePath`]: each end
//! holds the iceoryx2 ports of that concept's service type.
//!
//! Every topic carries a [`Header`] and a slice of `f64` values (iceoryx2's
//! slice payloads with a user header): an outlet is created for a length
//! (the plant's 2n, the controller's m; noise-proc's from the plant's
//! outlet, [`super::handshake::await_length`]), so the samples are sized by
//! the plant and the loop does not allocate. The segments are static:
//! every subscriber maps them when it connects, so it can still read what
//! a publisher sent just before it ended (a growing segment would be mapped
//! at the first read, and lost if its publisher had gone by then: the
//! recorder lost the plant's end-of-run event that way).

use std::cell::{Cell, RefCell};
use std::fmt::Debug;
use std::marker::PhantomData;
use std::mem::MaybeUninit;
use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample_mut_uninit::SampleMutUninit;
use iceoryx2::service::Service;
use iceoryx2::service::attribute::AttributeVerifier;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use super::futex_event::FutexService;
use super::message::{CommandHeader, Header, Message, PlantEvent, StateHeader};
use super::wake::WakePath;
use super::{BusError, Domain, nodes, os};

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
pub const MEASUREMENT: Topic<StateHeader> = topic("pdp/plant/measurement");
/// The sensor sample (measurement plus noise).
pub const SENSOR: Topic<StateHeader> = topic("pdp/noise/sensor");
/// The controller's command.
pub const COMMAND: Topic<CommandHeader> = topic("pdp/controller/command");
/// Plant events (deadline misses, end of run).
pub const EVENTS: Topic<PlantEvent> = topic("pdp/plant/events");

/// The largest subscriber buffer any port may ask for (the recorder's).
pub const MAX_BUFFER: usize = 1024;
/// Subscribers of a topic, at most (noise or controller, the recorder, observers).
const MAX_SUBSCRIBERS: usize = 4;
/// Samples a subscriber may hold while it reads them.
const MAX_BORROWED: usize = 2;
/// Samples a publisher may hold while it writes them.
const MAX_LOANED: usize = 2;

/// The shared memory one outlet of messages of `values` values reserves
/// (iceoryx2 preallocates a sample for every place one can be: each
/// subscriber's buffer and borrowed samples, and the publisher's loans), in
/// bytes.
pub fn outlet_bytes<H: Header>(values: usize) -> usize {
    let samples = MAX_SUBSCRIBERS * (MAX_BUFFER + MAX_BORROWED) + MAX_LOANED;
    samples * (size_of::<H>() + values.max(1) * size_of::<f64>())
}

/// A topic's data service and its event service.
type Services<S, H> = (publish_subscribe::PortFactory<S, [f64], H>, event::PortFactory<S>);
/// The ports of an outlet, and of an inlet, of service type `S`.
type SendingPorts<S, H> = (Publisher<S, [f64], H>, Notifier<S>);
type ReceivingPorts<S, H> = (Subscriber<S, [f64], H>, Listener<S>);
/// A sample loaned ahead of its message ([`Outlet::ready`]).
type Spare<S, H> = RefCell<Option<SampleMutUninit<S, [MaybeUninit<f64>], H>>>;

/// One process's attachment to a domain: an iceoryx2 node of the service
/// type of the domain's wake path.
pub struct Bus {
    node: AnyNode,
    domain: Domain,
}

enum AnyNode {
    Socket(Node<ipc::Service>),
    Futex(Node<FutexService>),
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
        let builder = NodeBuilder::new()
            .name(&node_name)
            .config(&domain.config())
            .signal_handling_mode(SignalHandlingMode::Disabled);
        let created = |e| BusError::new("create node", e);
        let node = match domain.wake_path() {
            WakePath::Futex => AnyNode::Futex(builder.create::<FutexService>().map_err(created)?),
            WakePath::FdPoll | WakePath::TimedWait => {
                AnyNode::Socket(builder.create::<ipc::Service>().map_err(created)?)
            }
        };
        if !dead.is_empty() {
            match &node {
                AnyNode::Socket(node) => node.try_cleanup_dead_nodes(),
                AnyNode::Futex(node) => node.try_cleanup_dead_nodes(),
            };
            let left = nodes::members(domain)?;
            for member in &dead {
                let verb = if left.contains(member) { "could not remove" } else { "removed" };
                wire::say!("{name}: {verb} what {member} left in domain {:?}", domain.name());
            }
        }
        Ok(Self { node, domain: domain.clone() })
    }

    /// The domain.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The publishing end of `topic`, for messages of up to `values` values
    /// (a longer one is refused).
    pub fn outlet<H: Header>(&self, topic: Topic<H>, values: usize) -> Result<Outlet<H>, BusError> {
        let ends = match &self.node {
            AnyNode::Socket(node) => OutletEnds::Socket(outlet_ends(&self.domain, node, topic, values)?, None.into()),
            AnyNode::Futex(node) => OutletEnds::Futex(outlet_ends(&self.domain, node, topic, values)?, None.into()),
        };
        Ok(Outlet { ends, topic, values })
    }

    /// The receiving end of `topic`, keeping up to `buffer` unread samples
    /// (the oldest is overwritten when full; [`MAX_BUFFER`] at most).
    pub fn inlet<H: Header>(&self, topic: Topic<H>, buffer: usize) -> Result<Inlet<H>, BusError> {
        let buffer = buffer.clamp(1, MAX_BUFFER);
        let ends = match &self.node {
            AnyNode::Socket(node) => InletEnds::Socket(inlet_ends(&self.domain, node, topic, buffer)?),
            AnyNode::Futex(node) => InletEnds::Futex(inlet_ends(&self.domain, node, topic, buffer)?),
        };
        Ok(Inlet { ends, topic, wake: self.domain.wake_path(), consumed: Cell::new(false) })
    }

    /// The slice length each publisher of `topic` of a live process was
    /// created for (iceoryx2 keeps the creation length even after the
    /// publisher's segment grew), in no particular order. A dead process's
    /// publisher, not yet cleaned up, is left out.
    pub fn publisher_lengths<H: Header>(&self, topic: Topic<H>) -> Result<Vec<usize>, BusError> {
        fn list<S: Service, H: Header>(
            domain: &Domain,
            node: &Node<S>,
            topic: Topic<H>,
        ) -> Result<Vec<usize>, BusError> {
            let (data, _) = services(domain, node, topic)?;
            let alive = nodes::alive_ids(domain)?;
            let mut lengths = Vec::new();
            data.dynamic_config().list_publishers(|p| {
                if alive.contains(&p.node_id) {
                    lengths.push(p.max_slice_len);
                }
                iceoryx2::prelude::CallbackProgression::Continue
            });
            Ok(lengths)
        }
        match &self.node {
            AnyNode::Socket(node) => list(&self.domain, node, topic),
            AnyNode::Futex(node) => list(&self.domain, node, topic),
        }
    }

    /// How many publishers and subscribers `topic` has right now.
    pub fn peers<H: Header>(&self, topic: Topic<H>) -> Result<(usize, usize), BusError> {
        fn count<S: Service, H: Header>(
            domain: &Domain,
            node: &Node<S>,
            topic: Topic<H>,
        ) -> Result<(usize, usize), BusError> {
            let (data, _) = services(domain, node, topic)?;
            let dynamic = data.dynamic_config();
            Ok((dynamic.number_of_publishers(), dynamic.number_of_subscribers()))
        }
        match &self.node {
            AnyNode::Socket(node) => count(&self.domain, node, topic),
            AnyNode::Futex(node) => count(&self.domain, node, topic),
        }
    }
}

/// The attribute of each event service that names its concept.
const CONCEPT: &str = "pdp-wake-concept";

fn services<S: Service, H: Header>(
    domain: &Domain,
    node: &Node<S>,
    topic: Topic<H>,
) -> Result<Services<S, H>, BusError> {
    let name = ServiceName::new(topic.name).map_err(|e| BusError::new(topic.name, e))?;
    let data = node
        .service_builder(&name)
        .publish_subscribe::<[f64]>()
        .user_header::<H>()
        .enable_safe_overflow(true)
        .history_size(0)
        .subscriber_max_buffer_size(MAX_BUFFER)
        .subscriber_max_borrowed_samples(MAX_BORROWED)
        .max_publishers(2)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_nodes(8)
        .open_or_create()
        .map_err(|e| BusError::new(topic.name, e))?;
    let concept = domain.wake_path().concept();
    let key = CONCEPT.try_into().map_err(|e| BusError::new(topic.name, e))?;
    let value = concept.try_into().map_err(|e| BusError::new(topic.name, e))?;
    let required = AttributeVerifier::new().require(&key, &value).map_err(|e| BusError::new(topic.name, e))?;
    let events = node
        .service_builder(&name)
        .event()
        // One event id (0, every notifier's default): a wait drains one
        // counter, not 256.
        .event_id_max_value(0)
        .max_notifiers(2)
        .max_listeners(4)
        .max_nodes(8)
        .open_or_create_with_attributes(&required)
        .map_err(|e| match e {
            iceoryx2::service::builder::event::EventOpenOrCreateError::EventOpenError(
                iceoryx2::service::builder::event::EventOpenError::IncompatibleAttributes,
            ) => BusError::message(
                topic.name,
                format!(
                    "domain {:?} runs another wake-up than {concept} (--wake-path {}): start every process with the same --wake-path",
                    domain.name(),
                    domain.wake_path().name()
                ),
            ),
            e => BusError::new(topic.name, e),
        })?;
    Ok((data, events))
}

fn outlet_ends<S: Service, H: Header>(
    domain: &Domain,
    node: &Node<S>,
    topic: Topic<H>,
    values: usize,
) -> Result<SendingPorts<S, H>, BusError> {
    let (data, events) = services(domain, node, topic)?;
    let publisher = data
        .publisher_builder()
        .max_loaned_samples(MAX_LOANED)
        .initial_max_slice_len(values.max(1))
        .create()
        .map_err(|e| BusError::new(topic.name, e))?;
    let notifier = events.notifier_builder().create().map_err(|e| BusError::new(topic.name, e))?;
    Ok((publisher, notifier))
}

fn inlet_ends<S: Service, H: Header>(
    domain: &Domain,
    node: &Node<S>,
    topic: Topic<H>,
    buffer: usize,
) -> Result<ReceivingPorts<S, H>, BusError> {
    let (data, events) = services(domain, node, topic)?;
    let subscriber =
        data.subscriber_builder().buffer_size(buffer).create().map_err(|e| BusError::new(topic.name, e))?;
    let listener = events.listener_builder().create().map_err(|e| BusError::new(topic.name, e))?;
    Ok((subscriber, listener))
}

/// Publishes on a topic, then notifies its listeners.
///
/// Between messages an outlet holds the next one's sample, loaned from
/// shared memory as soon as the last was announced ([`Self::ready`]): the
/// loan (reclaiming what subscribers returned, taking a chunk from the
/// pool) then happens while the next process runs, not between a
/// message's stamp and its send.
pub struct Outlet<H: Header> {
    ends: OutletEnds<H>,
    topic: Topic<H>,
    /// The length of the messages the outlet was created for.
    values: usize,
}

enum OutletEnds<H: Header> {
    Socket(SendingPorts<ipc::Service, H>, Spare<ipc::Service, H>),
    Futex(SendingPorts<FutexService, H>, Spare<FutexService, H>),
}

fn loan<S: Service, H: Header>(
    publisher: &Publisher<S, [f64], H>,
    len: usize,
) -> Result<SampleMutUninit<S, [MaybeUninit<f64>], H>, String> {
    publisher.loan_slice_uninit(len).map_err(|e| format!("{e:?}"))
}

/// Takes the spare sample if it has the parts' total length (else loans
/// one of that length), writes the header and the parts one after the
/// other, and sends it.
fn send_on<S: Service, H: Header>(
    (publisher, spare): (&Publisher<S, [f64], H>, &Spare<S, H>),
    header: &H,
    parts: &[&[f64]],
) -> Result<usize, String> {
    let len = parts.iter().map(|p| p.len()).sum();
    let mut sample = match spare.borrow_mut().take() {
        Some(sample) if sample.payload().len() == len => sample,
        _ => loan(publisher, len)?,
    };
    *sample.user_header_mut() = *header;
    // Value i in order: the part it falls in, then its place there.
    let (mut part, mut base) = (0, 0);
    let sample = sample.write_from_fn(|i| {
        while i - base >= parts[part].len() {
            base += parts[part].len();
            part += 1;
        }
        parts[part][i - base]
    });
    sample.send().map_err(|e| format!("{e:?}"))
}

impl<H: Header> Outlet<H> {
    /// Writes `header` and the values (the `parts` one after the other)
    /// into shared memory, sends them and wakes the listeners, then loans
    /// the next message's sample ([`Self::ready`]); returns how many
    /// subscribers received it. The loan ahead is a head start only: if it
    /// fails, the next send loans for itself and reports what it meets.
    pub fn publish(&self, header: &H, parts: &[&[f64]]) -> Result<usize, BusError> {
        let delivered = self.send(header, parts)?;
        self.notify()?;
        let _ = self.ready();
        Ok(delivered)
    }

    /// [`Self::publish`] of a message of a buffer of its own.
    pub fn publish_owned(&self, message: &super::message::Owned<H>) -> Result<usize, BusError> {
        self.publish(&message.header, &[&message.values])
    }

    /// The first half of [`Self::publish`]: loans a sample in shared memory,
    /// writes the message and sends it (nobody is woken yet).
    pub fn send(&self, header: &H, parts: &[&[f64]]) -> Result<usize, BusError> {
        match &self.ends {
            OutletEnds::Socket((publisher, _), spare) => send_on((publisher, spare), header, parts),
            OutletEnds::Futex((publisher, _), spare) => send_on((publisher, spare), header, parts),
        }
        .map_err(|e| BusError::message(self.topic.name, e))
    }

    /// The second half of [`Self::publish`]: wakes the listeners.
    pub fn notify(&self) -> Result<(), BusError> {
        match &self.ends {
            OutletEnds::Socket((_, notifier), _) => notifier.notify().map(|_| ()),
            OutletEnds::Futex((_, notifier), _) => notifier.notify().map(|_| ()),
        }
        .map_err(|e| BusError::new(self.topic.name, e))
    }

    /// Loans the sample of the next message (of the outlet's length), unless
    /// one is held already; [`Self::publish`] does so after it notified. An
    /// outlet of messages without values (plant events) holds none.
    pub fn ready(&self) -> Result<(), BusError> {
        fn fill<S: Service, H: Header>(
            publisher: &Publisher<S, [f64], H>,
            spare: &Spare<S, H>,
            len: usize,
        ) -> Result<(), String> {
            let mut spare = spare.borrow_mut();
            if spare.is_none() {
                *spare = Some(loan(publisher, len)?);
            }
            Ok(())
        }
        let len = self.values;
        if len == 0 {
            return Ok(());
        }
        match &self.ends {
            OutletEnds::Socket((publisher, _), spare) => fill(publisher, spare, len),
            OutletEnds::Futex((publisher, _), spare) => fill(publisher, spare, len),
        }
        .map_err(|e| BusError::message(self.topic.name, e))
    }
}

/// Receives a topic; blocks on its notifications.
pub struct Inlet<H: Header> {
    ends: InletEnds<H>,
    topic: Topic<H>,
    wake: WakePath,
    /// The last wait consumed the notification already.
    consumed: Cell<bool>,
}

enum InletEnds<H: Header> {
    Socket(ReceivingPorts<ipc::Service, H>),
    Futex(ReceivingPorts<FutexService, H>),
}

fn receive_all<S: Service, H: Header>(
    subscriber: &Subscriber<S, [f64], H>,
    mut f: impl FnMut(&Message<'_, H>),
) -> Result<usize, String> {
    let mut count = 0;
    while let Some(sample) = subscriber.receive().map_err(|e| format!("{e:?}"))? {
        f(&Message { header: *sample.user_header(), values: sample.payload() });
        count += 1;
    }
    Ok(count)
}

impl<H: Header> Inlet<H> {
    /// Sleeps until a notification arrives or `timeout` passes (a signal
    /// also ends the wait); returns whether one arrived. Does not receive.
    pub fn wait(&self, timeout: Duration) -> Result<bool, BusError> {
        use iceoryx2::port::listener::ListenerWaitError;
        let woken = match (&self.ends, self.wake) {
            // The futex concept's timed wait is one FUTEX_WAIT, and it
            // consumes the wake-up (the drain need not).
            (InletEnds::Futex((_, listener)), _) => {
                let woken = listener.timed_wait(|_| {}, timeout);
                self.consumed.set(woken.is_ok());
                woken.map(|count| count > 0)
            }
            (InletEnds::Socket((_, listener)), WakePath::FdPoll) => {
                // Sound as iceoryx2's own wait: the poll stands in for its
                // blocking receive; try_wait then runs the same protocol
                // (notified state, the datagram, the event counter).
                if !os::wait_readable(listener, timeout) {
                    return Ok(false);
                }
                self.consumed.set(true);
                listener.try_wait(|_| {}).map(|_| true)
            }
            (InletEnds::Socket((_, listener)), _) => listener.timed_wait(|_| {}, timeout).map(|count| count > 0),
        };
        match woken {
            Ok(woken) => Ok(woken),
            Err(ListenerWaitError::InterruptSignal) => Ok(false),
            Err(e) => Err(BusError::new(self.topic.name, e)),
        }
    }

    /// Consumes pending notifications (unless the wait just did) and calls
    /// `f` on every waiting sample, oldest first; returns how many there
    /// were.
    pub fn drain(&self, f: impl FnMut(&Message<'_, H>)) -> Result<usize, BusError> {
        let consume = !self.consumed.replace(false);
        let name = self.topic.name;
        match &self.ends {
            InletEnds::Socket((subscriber, listener)) => {
                if consume {
                    listener.try_wait(|_| {}).map_err(|e| BusError::new(name, e))?;
                }
                receive_all(subscriber, f)
            }
            InletEnds::Futex((subscriber, listener)) => {
                if consume {
                    listener.try_wait(|_| {}).map_err(|e| BusError::new(name, e))?;
                }
                receive_all(subscriber, f)
            }
        }
        .map_err(|e| BusError::message(name, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/stack.md's 4106 samples per outlet; the 100-DOF chain's
    /// measurement outlet is then 6.77 MB (its segment file measured 6.98 MB:
    /// iceoryx2's own chunk headers on top).
    #[test]
    fn an_outlet_reserves_4106_samples() {
        assert_eq!(outlet_bytes::<StateHeader>(200), 4106 * 1648);
        assert_eq!(outlet_bytes::<PlantEvent>(0), outlet_bytes::<PlantEvent>(1), "at least one value's room");
    }
}
