//! Topics, and the two ends of one: an [`Outlet`] publishes then notifies; an
//! [`Inlet`] blocks on the notification, then drains its subscriber
//! ("publish, then notify"; nobody busy-polls). A control topic (the loop's
//! measurement and sensor sample) also keeps its newest message on a
//! [`super::lane`] (the default wake path) or a [`super::board`], which the
//! loop's own inlets ([`Bus::latest`]) read: its outlet writes it and wakes
//! them first, then sends the stream's sample and wakes the stream's
//! listeners. A lane's readers sleep on the lane itself; a board's, and
//! a lane's reader that has not found its lane yet, on the topic's control
//! event service.
//! The event concept under them, and how the inlet sleeps, is the domain's
//! [`WakePath`]: each end holds the iceoryx2 ports of that concept's
//! service type.
//!
//! Every topic carries a [`Header`] and a slice of `f64` values (iceoryx2's
//! slice payloads with a user header): an outlet is created for a length
//! (the plant's 2n, the controller's m; noise-proc's from the plant's
//! outlet, [`super::handshake::await_length`]), so the samples are sized by
//! the plant and the loop does not allocate. The segments are static:
//! every subscriber maps them when it connects, so it can still read what
//! a publisher sent just before it ended (a growing segment would be mapped
//! at the first read, and lost if its publisher had gone by then: the
//! recorder lost the plant's end-of-run event that way). A subscriber
//! connects when it is made and at each receive: one made before a
//! publisher, and first drained after that publisher ended, gets nothing
//! of it. So an inlet connects before its listener exists, and a process
//! that must have everything (the recorder) makes its inlets once every
//! publisher is there; the plant waits for its stream listener
//! ([`super::handshake::await_stack`]).

use std::cell::{Cell, RefCell};
use std::fmt::Debug;
use std::marker::PhantomData;
use std::mem::MaybeUninit;
use std::rc::Rc;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::sample_mut_uninit::SampleMutUninit;
use iceoryx2::service::Service;
use iceoryx2::service::attribute::AttributeVerifier;
use iceoryx2::service::dynamic_config::publish_subscribe::PublisherDetails;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use super::board;
use super::futex_event::FutexService;
use super::message::{CommandHeader, Header, PlantEvent, StateHeader};
use super::wake::WakePath;
use super::{BusError, Domain, lane, nodes};

/// A stream: a publish-subscribe service and its event service of the same
/// name.
#[derive(Debug)]
pub struct Topic<T> {
    /// The service name.
    pub name: &'static str,
    /// Whether its outlets keep the newest message on a board.
    board: bool,
    payload: PhantomData<T>,
}

impl<T> Clone for Topic<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Topic<T> {}

const fn topic<T>(name: &'static str, board: bool) -> Topic<T> {
    Topic { name, board, payload: PhantomData }
}

/// The plant's true state, every tick.
pub const MEASUREMENT: Topic<StateHeader> = topic("pdp/plant/measurement", true);
/// The sensor sample (measurement plus noise).
pub const SENSOR: Topic<StateHeader> = topic("pdp/noise/sensor", true);
/// The controller's command. No board: the plant takes in every command
/// from the stream (a late one and its successor can land in one tick, and
/// the tick policy and a replay must see both), at its next deadline, off
/// the loop's path.
pub const COMMAND: Topic<CommandHeader> = topic("pdp/controller/command", false);
/// Plant events (deadline misses, end of run).
pub const EVENTS: Topic<PlantEvent> = topic("pdp/plant/events", false);

/// The event service of a topic's stream listeners, beside the one of its
/// control path (named as the topic).
const STREAM: &str = "/stream";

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
/// The ports of an outlet (the publisher, the control path's notifier, the
/// stream's, the data service, which counts the stream's subscribers, and
/// the control path's event service, which counts its listeners),
/// and of an inlet, of service type `S`.
type SendingPorts<S, H> = (
    Publisher<S, [f64], H>,
    Notifier<S>,
    Notifier<S>,
    publish_subscribe::PortFactory<S, [f64], H>,
    event::PortFactory<S>,
);
/// An outlet's ports and where it keeps the newest message.
type OutletParts<S, H> = (SendingPorts<S, H>, Newest<H>);
type ReceivingPorts<S, H> = (Subscriber<S, [f64], H>, Listener<S>);
/// A sample loaned ahead of its message ([`Outlet::follow`]).
type Spare<S, H> = RefCell<Option<SampleMutUninit<S, [MaybeUninit<f64>], H>>>;

/// One process's attachment to a domain: an iceoryx2 node of the service
/// type of the domain's wake path.
pub struct Bus {
    node: AnyNode,
    domain: Domain,
}

/// A node is shared with the inlets that open their board later.
enum AnyNode {
    Socket(Rc<Node<ipc::Service>>),
    Futex(Rc<Node<FutexService>>),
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
            WakePath::Lane | WakePath::Futex => {
                AnyNode::Futex(Rc::new(builder.create::<FutexService>().map_err(created)?))
            }
            WakePath::FdPoll | WakePath::TimedWait => {
                AnyNode::Socket(Rc::new(builder.create::<ipc::Service>().map_err(created)?))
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
        // A killed writer's lanes are the project's, not iceoryx2's.
        lane::remove_orphans(domain);
        Ok(Self { node, domain: domain.clone() })
    }

    /// The domain.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The publishing end of `topic`, for messages of up to `values` values
    /// (a longer one is refused); of a control topic, with its board.
    pub fn outlet<H: Header>(&self, topic: Topic<H>, values: usize) -> Result<Outlet<H>, BusError> {
        fn ends<S: Service + 'static, H: Header>(
            domain: &Domain,
            node: &Node<S>,
            topic: Topic<H>,
            values: usize,
        ) -> Result<OutletParts<S, H>, BusError> {
            let ports = outlet_ends(domain, node, topic, values)?;
            let newest = match (topic.board, domain.wake_path()) {
                (false, _) => Newest::Stream,
                (true, WakePath::Lane) => Newest::Lane(lane::writer(domain, topic.name, node.id(), values)?),
                (true, _) => board::writer(node, topic.name, values)?.map_or(Newest::Stream, Newest::Board),
            };
            Ok((ports, newest))
        }
        let (ends, newest) = match &self.node {
            AnyNode::Socket(node) => {
                let (ports, newest) = ends(&self.domain, node, topic, values)?;
                (OutletEnds::Socket(ports, None.into()), newest)
            }
            AnyNode::Futex(node) => {
                let (ports, newest) = ends(&self.domain, node, topic, values)?;
                (OutletEnds::Futex(ports, None.into()), newest)
            }
        };
        let outlet = Outlet { ends, newest, topic, values };
        if let Newest::Lane(_) = outlet.newest {
            // The loop's inlets already asleep on their listeners come over
            // to the new lane now, not on the first message's hop.
            outlet.notify_listeners()?;
        }
        Ok(outlet)
    }

    /// The receiving end of `topic`'s stream: every sample, keeping up to
    /// `buffer` unread ones (the oldest is overwritten when full;
    /// [`MAX_BUFFER`] at most). It wakes when a sample was sent.
    pub fn inlet<H: Header>(&self, topic: Topic<H>, buffer: usize) -> Result<Inlet<H>, BusError> {
        self.inlet_of(topic, buffer, false)
    }

    /// The loop's receiving end of a control topic: it wakes when the
    /// newest message is on the topic's lane or board (of the domain's
    /// wake path; a lane's reader sleeps on the lane) and drains that one only
    /// (a process a tick behind skips to the newest); it drains the stream
    /// instead if the outlet keeps no board (a message longer than any
    /// slot, [`board::CLASSES`]), keeping the newest sample there too. Its
    /// subscriber stays, so the handshake counts it.
    pub fn latest<H: Header>(&self, topic: Topic<H>) -> Result<Inlet<H>, BusError> {
        self.inlet_of(topic, 1, topic.board)
    }

    fn inlet_of<H: Header>(&self, topic: Topic<H>, buffer: usize, latest: bool) -> Result<Inlet<H>, BusError> {
        let buffer = buffer.clamp(1, MAX_BUFFER);
        /// The board of the live publisher: opened now if there is one,
        /// and a way to find it again.
        fn board_of<S: Service + 'static, H: Header>(domain: &Domain, node: &Rc<Node<S>>, topic: Topic<H>) -> Board<H> {
            let (domain, node) = (domain.clone(), Rc::clone(node));
            let find = move |current, seen| {
                let writers = live_publishers(&domain, &node, topic, |p| p.node_id).ok()?;
                writers.into_iter().filter(|&writer| current != Some(writer)).find_map(|writer| {
                    match domain.wake_path() {
                        WakePath::Lane => lane::reader(&domain, topic.name, writer, seen),
                        _ => board::reader(&node, topic.name, writer, seen),
                    }
                })
            };
            Board::Latest { read: find(None, true), find: Box::new(find) }
        }
        let (ends, board) = match &self.node {
            AnyNode::Socket(node) => (
                InletEnds::Socket(inlet_ends(&self.domain, node, topic, buffer, latest)?),
                if latest { board_of(&self.domain, node, topic) } else { Board::Stream },
            ),
            AnyNode::Futex(node) => (
                InletEnds::Futex(inlet_ends(&self.domain, node, topic, buffer, latest)?),
                if latest { board_of(&self.domain, node, topic) } else { Board::Stream },
            ),
        };
        let wake = self.domain.wake_path();
        Ok(Inlet {
            ends,
            board: RefCell::new(board),
            topic,
            wake,
            consumed: Cell::new(false),
            woken: Cell::new(false),
            rewire: Cell::new(false),
        })
    }

    /// The slice length each publisher of `topic` of a live process was
    /// created for (iceoryx2 keeps the creation length even after the
    /// publisher's segment grew), in no particular order. A dead process's
    /// publisher, not yet cleaned up, is left out.
    pub fn publisher_lengths<H: Header>(&self, topic: Topic<H>) -> Result<Vec<usize>, BusError> {
        match &self.node {
            AnyNode::Socket(node) => live_publishers(&self.domain, node, topic, |p| p.max_slice_len),
            AnyNode::Futex(node) => live_publishers(&self.domain, node, topic, |p| p.max_slice_len),
        }
    }

    /// How many stream listeners (inlets of [`Self::inlet`], each connected
    /// to the publishers there were when it was made) `topic` has right now.
    pub fn stream_listeners<H: Header>(&self, topic: Topic<H>) -> Result<usize, BusError> {
        Ok(match &self.node {
            AnyNode::Socket(node) => stream_events(&self.domain, node, topic)?.dynamic_config().number_of_listeners(),
            AnyNode::Futex(node) => stream_events(&self.domain, node, topic)?.dynamic_config().number_of_listeners(),
        })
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

impl Drop for Bus {
    /// Removes what killed writers left of the project's own (their lanes:
    /// iceoryx2 removes its part when a process notices the death).
    fn drop(&mut self) {
        lane::remove_orphans(&self.domain);
    }
}

/// `what` of each publisher of `topic` in a live process.
fn live_publishers<S: Service, H: Header, T>(
    domain: &Domain,
    node: &Node<S>,
    topic: Topic<H>,
    what: impl Fn(&PublisherDetails) -> T,
) -> Result<Vec<T>, BusError> {
    let name = ServiceName::new(topic.name).map_err(|e| BusError::new(topic.name, e))?;
    let data = data_service(node, topic, &name)?;
    let alive = nodes::ids(domain, true)?;
    let mut found = Vec::new();
    data.dynamic_config().list_publishers(|p| {
        if alive.contains(&p.node_id) {
            found.push(what(p));
        }
        iceoryx2::prelude::CallbackProgression::Continue
    });
    Ok(found)
}

/// The attribute of each event service that names its concept.
const CONCEPT: &str = "pdp-wake-concept";

fn services<S: Service, H: Header>(
    domain: &Domain,
    node: &Node<S>,
    topic: Topic<H>,
) -> Result<Services<S, H>, BusError> {
    let name = ServiceName::new(topic.name).map_err(|e| BusError::new(topic.name, e))?;
    Ok((data_service(node, topic, &name)?, event_service(domain, node, topic, &name)?))
}

/// The event service of the topic's stream listeners.
fn stream_events<S: Service, H: Header>(
    domain: &Domain,
    node: &Node<S>,
    topic: Topic<H>,
) -> Result<event::PortFactory<S>, BusError> {
    let name = ServiceName::new(&format!("{}{STREAM}", topic.name)).map_err(|e| BusError::new(topic.name, e))?;
    event_service(domain, node, topic, &name)
}

fn data_service<S: Service, H: Header>(
    node: &Node<S>,
    topic: Topic<H>,
    name: &ServiceName,
) -> Result<publish_subscribe::PortFactory<S, [f64], H>, BusError> {
    node.service_builder(name)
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
        .map_err(|e| BusError::new(topic.name, e))
}

/// An event service of `topic`, of the domain's wake-up concept.
fn event_service<S: Service, H: Header>(
    domain: &Domain,
    node: &Node<S>,
    topic: Topic<H>,
    name: &ServiceName,
) -> Result<event::PortFactory<S>, BusError> {
    let concept = domain.wake_path().concept();
    let key = CONCEPT.try_into().map_err(|e| BusError::new(topic.name, e))?;
    let value = concept.try_into().map_err(|e| BusError::new(topic.name, e))?;
    let required = AttributeVerifier::new().require(&key, &value).map_err(|e| BusError::new(topic.name, e))?;
    node.service_builder(name)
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
        })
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
    let notifier =
        |events: &event::PortFactory<S>| events.notifier_builder().create().map_err(|e| BusError::new(topic.name, e));
    let (control, stream) = (notifier(&events)?, notifier(&stream_events(domain, node, topic)?)?);
    Ok((publisher, control, stream, data, events))
}

fn inlet_ends<S: Service, H: Header>(
    domain: &Domain,
    node: &Node<S>,
    topic: Topic<H>,
    buffer: usize,
    latest: bool,
) -> Result<ReceivingPorts<S, H>, BusError> {
    let (data, control) = services(domain, node, topic)?;
    let events = if latest { control } else { stream_events(domain, node, topic)? };
    let subscriber =
        data.subscriber_builder().buffer_size(buffer).create().map_err(|e| BusError::new(topic.name, e))?;
    // Before the listener: iceoryx2 connects a new subscriber to the
    // publishers it finds, and this catches one that came meanwhile, so a
    // listener means its subscriber was connected to every publisher there
    // was (a connection that fails is iceoryx2's warning, not an error).
    subscriber.update_connections().map_err(|e| BusError::new(topic.name, e))?;
    let listener = events.listener_builder().create().map_err(|e| BusError::new(topic.name, e))?;
    Ok((subscriber, listener))
}

mod inlet;
mod outlet;

pub use inlet::Inlet;
use inlet::{Board, InletEnds};
pub use outlet::Outlet;
use outlet::{Newest, OutletEnds};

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
