//! [`Inlet`]: sleeps on a topic's notification, then drains its board or
//! its stream.

use std::cell::{Cell, RefCell};
use std::time::Duration;

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::Service;

use super::{ReceivingPorts, Topic};
use crate::board::Read;
use crate::futex_event::FutexService;
use crate::lane::Slept;
use crate::message::{Header, Message};
use crate::wake::WakePath;
use crate::{BusError, os};

/// How long an inlet sleeps on its lane before it looks at its listener.
pub const LANE_SLICE: Duration = Duration::from_millis(20);

/// Receives a topic; blocks on its notifications.
pub struct Inlet<H: Header> {
    /// Before `ends`, so it is dropped first: an outlet sends its stream
    /// only while it has more subscribers than board readers
    /// ([`super::Outlet::follow`]), and an inlet that went with its
    /// subscriber first would, for a moment, hide a recorder's.
    pub(super) board: RefCell<Board<H>>,
    pub(super) ends: InletEnds<H>,
    pub(super) topic: Topic<H>,
    pub(super) wake: WakePath,
    /// The last wait consumed the notification already.
    pub(super) consumed: Cell<bool>,
    /// A notification came since the last drain.
    pub(super) woken: Cell<bool>,
    /// The lane read may be the wrong one (its writer ended, or a new
    /// writer notified the listener): the drain looks for the live one.
    pub(super) rewire: Cell<bool>,
}

pub(super) enum InletEnds<H: Header> {
    Socket(ReceivingPorts<ipc::Service, H>),
    Futex(ReceivingPorts<FutexService, H>),
}

/// Finds the board of a topic's live publisher unless it is the one the
/// given node writes; its flag: `seen` of `crate::board::reader` and `crate::lane::reader`.
pub(super) type FindBoard<H> = Box<dyn Fn(Option<UniqueNodeId>, bool) -> Option<Box<dyn Read<H>>>>;

/// Where an inlet reads.
pub(super) enum Board<H: Header> {
    /// The stream ([`super::Bus::inlet`], or a control topic whose outlet keeps
    /// no board).
    Stream,
    /// A control topic's board (none yet: not made when the inlet was, or
    /// its outlet keeps none), and how to find the live publisher's.
    Latest { read: Option<Box<dyn Read<H>>>, find: FindBoard<H> },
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
        let timeout = match self.wait_on_lane(timeout)? {
            Ok(woken) => return Ok(woken),
            Err(left) => left,
        };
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
        let woken = match woken {
            Ok(woken) => woken,
            Err(ListenerWaitError::InterruptSignal) => false,
            Err(e) => return Err(BusError::new(self.topic.name, e)),
        };
        self.woken.set(self.woken.get() | woken);
        Ok(woken)
    }

    /// [`Self::wait`] on the lane the inlet reads, in slices of
    /// [`LANE_SLICE`]: after each silent one, the listener is looked at (a
    /// new writer notifies it until its readers are on its lane). `Err`
    /// with the time left: there is no lane to sleep on (none found yet,
    /// or its writer ended), the listener is slept on instead.
    fn wait_on_lane(&self, timeout: Duration) -> Result<Result<bool, Duration>, BusError> {
        let board = self.board.borrow();
        let Board::Latest { read: Some(read), .. } = &*board else { return Ok(Err(timeout)) };
        let InletEnds::Futex((_, listener)) = &self.ends else { return Ok(Err(timeout)) };
        let mut left = timeout;
        loop {
            let slice = left.min(LANE_SLICE);
            match read.sleep(slice) {
                None => return Ok(Err(left)),
                Some(Slept::News) => {
                    self.woken.set(true);
                    self.consumed.set(true);
                    return Ok(Ok(true));
                }
                Some(Slept::Ended) => {
                    self.rewire.set(true);
                    return Ok(Err(left));
                }
                Some(Slept::Quiet) => {}
            }
            if listener.try_wait(|_| {}).map_err(|e| BusError::new(self.topic.name, e))? > 0 {
                self.rewire.set(true);
                self.woken.set(true);
                self.consumed.set(true);
                return Ok(Ok(true));
            }
            left = left.saturating_sub(slice);
            if left.is_zero() || os::termination_requested() {
                return Ok(Ok(false));
            }
        }
    }

    /// Consumes pending notifications (unless the wait just did) and calls
    /// `f` on every waiting sample, oldest first (of a board, on the newest
    /// message if it is new); returns how many there were.
    pub fn drain(&self, mut f: impl FnMut(&Message<'_, H>)) -> Result<usize, BusError> {
        // The loop's hop: the wait woke on the board's lane with news, the
        // lane is the live one; all the drain does is read it. The rest
        // (pending notifications, a new writer, the stream) stays out of
        // line, so the code a tick runs, cold, is short.
        if self.consumed.get() && !self.rewire.get() {
            let board = self.board.borrow();
            if let Board::Latest { read: Some(read), .. } = &*board
                && read.has_news()
            {
                self.consumed.set(false);
                self.woken.set(false);
                return Ok(usize::from(read.read_new(&mut f)));
            }
        }
        self.drain_any(f)
    }

    /// [`Self::drain`] on every other path.
    #[cold]
    #[inline(never)]
    fn drain_any(&self, mut f: impl FnMut(&Message<'_, H>)) -> Result<usize, BusError> {
        let consume = !self.consumed.replace(false);
        let name = self.topic.name;
        let notified = match &self.ends {
            InletEnds::Socket((_, listener)) if consume => listener.try_wait(|_| {}),
            InletEnds::Futex((_, listener)) if consume => listener.try_wait(|_| {}),
            _ => Ok(0),
        }
        .map_err(|e| BusError::new(name, e))?;
        let woken = self.woken.replace(false) || notified > 0;
        let mut board = self.board.borrow_mut();
        if let Board::Latest { read, find } = &mut *board {
            // No board yet, or woken without news on a board whose writer
            // is gone: a new publisher (a restarted process) made its own.
            let current = read.as_ref().map(|r| r.writer());
            let rewire = self.rewire.replace(false);
            if (current.is_none() || rewire || woken && read.as_ref().is_some_and(|r| !r.has_news() && r.orphaned()))
                && let Some(found) = find(current, false)
            {
                *read = Some(found);
            }
            if let Some(read) = read {
                return Ok(usize::from(read.read_new(&mut f)));
            }
        }
        let got = match &self.ends {
            InletEnds::Socket((subscriber, _)) => receive_all(subscriber, f),
            InletEnds::Futex((subscriber, _)) => receive_all(subscriber, f),
        }
        .map_err(|e| BusError::message(name, e))?;
        // A sample came and its outlet has no board: it never will (an
        // outlet makes its board before it sends).
        if got > 0 {
            *board = Board::Stream;
        }
        Ok(got)
    }
}
