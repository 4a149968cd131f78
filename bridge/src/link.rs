//! The two directions of a bridge, each a loop with bounded waits: the
//! outbound one sleeps on a local inlet and puts every message on the
//! network; the inbound one waits on the network and re-publishes every
//! fresh message on a local outlet ("publish, then notify" on the receiving
//! host, so a sample always precedes its wake-up there). Neither ever
//! blocks the loop's processes: the network side drops rather than waits
//! (zenoh's `CongestionControl::Drop`, a ring of [`RING`] messages).

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use bus::message::{Message, Owned};
use bus::relay::PEER_CHECK;
use bus::{Inlet, Outlet, os};
use wire::cli::Failure;
use zenoh::Wait;
use zenoh::handlers::RingChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::Sample;

use crate::frame::{Framed, decode, encode, is_fresh};

/// Messages the network side keeps unread: after a stall the oldest go.
pub const RING: usize = 16;

/// How long a host waits without hearing from the other side before it
/// counts it lost (zenoh's lease; a second's cut of the link does not
/// reach it, the plant's watchdog acts long before).
pub const LEASE_MS: u64 = 3000;

/// A zenoh session of a bridge: peer mode, no multicast scouting (only the
/// endpoints given: nothing leaves for networks nobody named), listening on
/// `listen` and, on the controller's host, connecting to the plant's.
pub fn open_session(listen: &str, connect: Option<&str>) -> Result<zenoh::Session, Failure> {
    let mut config = zenoh::Config::default();
    let mut set = |key: &str, value: String| {
        config.insert_json5(key, &value).map_err(|e| Failure::failed(format!("zenoh config {key}: {e}")))
    };
    set("mode", r#""peer""#.into())?;
    set("scouting/multicast/enabled", "false".into())?;
    set("listen/endpoints", format!(r#"["tcp/{listen}"]"#))?;
    set("transport/link/tx/lease", LEASE_MS.to_string())?;
    if let Some(peer) = connect {
        set("connect/endpoints", format!(r#"["tcp/{peer}"]"#))?;
    }
    zenoh::open(config).wait().map_err(|e| Failure::failed(format!("cannot listen on tcp/{listen}: {e}")))
}

/// A publisher for one stream: express (never batched), dropped rather
/// than blocked under congestion, at zenoh's real-time priority.
pub fn publisher(session: &zenoh::Session, key: String) -> Result<Publisher<'static>, Failure> {
    session
        .declare_publisher(key.clone())
        .congestion_control(CongestionControl::Drop)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(|e| Failure::failed(format!("zenoh publisher {key}: {e}")))
}

/// A subscriber for one stream, keeping the newest [`RING`] messages.
pub fn subscriber(session: &zenoh::Session, key: String) -> Result<Subscriber<RingChannelHandler<Sample>>, Failure> {
    session
        .declare_subscriber(key.clone())
        .with(zenoh::handlers::RingChannel::new(RING))
        .wait()
        .map_err(|e| Failure::failed(format!("zenoh subscriber {key}: {e}")))
}

/// What one direction carried.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Carried {
    /// Messages passed on.
    pub messages: u64,
    /// Messages not passed on: a duplicate or older tick.
    pub stale: u64,
    /// Frames refused (foreign, of another kind or length).
    pub refused: u64,
}

/// What a direction asks its watcher during a silence of `silent`:
/// go on (`Ok(false)`), stop (`Ok(true)`), or fail.
pub type Watch<'a> = &'a mut dyn FnMut(Duration) -> Result<bool, Failure>;

/// Puts every message of `inlet` on `publisher` until a message `is_last`
/// has gone, SIGINT/SIGTERM, or `watch` says so.
pub fn outbound<H: Framed>(
    inlet: &Inlet<H>,
    publisher: &Publisher<'_>,
    is_last: fn(&Message<'_, H>) -> bool,
    watch: Watch<'_>,
) -> Result<Carried, Failure> {
    let mut carried = Carried::default();
    let mut frame = Vec::new();
    let mut last = Instant::now();
    while !os::termination_requested() {
        inlet.wait(PEER_CHECK).map_err(Failure::failed)?;
        let (mut end, mut failure) = (false, None);
        let got = inlet
            .drain(|message| {
                encode(message, &mut frame);
                match publisher.put(frame.as_slice()).wait() {
                    Ok(()) => carried.messages += 1,
                    Err(e) => failure = Some(Failure::failed(format!("{}: {e}", publisher.key_expr()))),
                }
                end |= is_last(message);
            })
            .map_err(Failure::failed)?;
        if let Some(e) = failure {
            return Err(e);
        }
        if end {
            break;
        }
        if got > 0 {
            last = Instant::now();
        } else if watch(last.elapsed())? {
            break;
        }
    }
    Ok(carried)
}

/// Re-publishes every fresh message of `subscriber` on `outlet`, each
/// `delay` after it arrived (0: at once; a test knob standing in for a
/// slower network, since this kernel has no netem), until a message
/// `is_last` has gone, SIGINT/SIGTERM, or `watch` says so.
pub fn inbound<H: Framed>(
    subscriber: &Subscriber<RingChannelHandler<Sample>>,
    outlet: &Outlet<H>,
    delay: Duration,
    is_last: fn(&Message<'_, H>) -> bool,
    watch: Watch<'_>,
) -> Result<Carried, Failure> {
    let mut carried = Carried::default();
    let mut seen = None;
    let mut held: VecDeque<(Instant, Owned<H>)> = VecDeque::new();
    let mut spare = Owned::<H>::default();
    let mut last = Instant::now();
    while !os::termination_requested() {
        let now = Instant::now();
        while held.front().is_some_and(|(due, _)| *due <= now) {
            let (_, message) = held.pop_front().expect("a due message");
            outlet.publish_owned(&message).map_err(Failure::failed)?;
            carried.messages += 1;
            if is_last(&message.view()) {
                return Ok(carried);
            }
            spare = message;
        }
        let wait = held.front().map_or(PEER_CHECK, |(due, _)| due.saturating_duration_since(now).min(PEER_CHECK));
        let sample = subscriber.recv_timeout(wait).map_err(|e| Failure::failed(format!("network: {e}")))?;
        let Some(sample) = sample else {
            if held.is_empty() && watch(last.elapsed())? {
                break;
            }
            continue;
        };
        last = Instant::now();
        let mut message = std::mem::take(&mut spare);
        if decode(&sample.payload().to_bytes(), &mut message).is_err() {
            carried.refused += 1;
            continue;
        }
        if !is_fresh(seen, message.header.seq()) {
            carried.stale += 1;
            continue;
        }
        seen = Some(message.header.seq());
        held.push_back((last + delay, message));
    }
    Ok(carried)
}
