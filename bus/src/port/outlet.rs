//! [`Outlet`]: writes where the next process reads, wakes it, then the
//! stream.

use std::mem::MaybeUninit;

use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::*;
use iceoryx2::sample_mut_uninit::SampleMutUninit;
use iceoryx2::service::Service;

use super::{SendingPorts, Spare, Topic};
use crate::board::Write;
use crate::futex_event::FutexService;
use crate::message::Header;
use crate::{BusError, lane};

/// Publishes on a topic, then notifies its listeners: of a control topic,
/// the board first and the loop's inlets, then the stream and its
/// listeners.
///
/// Between messages an outlet holds the next one's sample, loaned from
/// shared memory as soon as the last was announced ([`Self::follow`]): the
/// loan (reclaiming what subscribers returned, taking a chunk from the
/// pool) then happens while the next process runs, not between a
/// message's stamp and its send.
pub struct Outlet<H: Header> {
    pub(super) ends: OutletEnds<H>,
    /// Where a control topic keeps its newest message.
    pub(super) newest: Newest<H>,
    pub(super) topic: Topic<H>,
    /// The length of the messages the outlet was created for.
    pub(super) values: usize,
}

/// Where an outlet keeps the newest message for the loop's inlets.
pub(super) enum Newest<H: Header> {
    /// Nowhere: every message goes by the stream (a topic off the loop, or
    /// a message longer than every board's slot).
    Stream,
    /// A board ([`crate::board`]); its readers sleep on the topic's
    /// listeners.
    Board(Box<dyn Write<H>>),
    /// A lane ([`crate::lane`]); its readers sleep on it.
    Lane(lane::Writer<H>),
}

pub(super) enum OutletEnds<H: Header> {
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
    /// where the next process reads them, wakes it, then sends the stream's
    /// sample if the board took the message, wakes the stream's listeners
    /// and loans the next message's sample ([`Self::follow`]).
    pub fn publish(&self, header: &H, parts: &[&[f64]]) -> Result<(), BusError> {
        self.send(header, parts)?;
        self.notify()?;
        self.follow(header, parts)
    }

    /// [`Self::publish`] of a message of a buffer of its own.
    pub fn publish_owned(&self, message: &crate::message::Owned<H>) -> Result<(), BusError> {
        self.publish(&message.header, &[&message.values])
    }

    /// The first step of [`Self::publish`]: the message on the board, or,
    /// if the outlet keeps none, in a sample sent on the stream (nobody is
    /// woken yet).
    pub fn send(&self, header: &H, parts: &[&[f64]]) -> Result<(), BusError> {
        match &self.newest {
            Newest::Lane(lane) => lane.write(header, parts),
            Newest::Board(board) => board.write(header, parts),
            Newest::Stream => return self.send_stream(header, parts),
        }
        Ok(())
    }

    fn send_stream(&self, header: &H, parts: &[&[f64]]) -> Result<(), BusError> {
        match &self.ends {
            OutletEnds::Socket((publisher, ..), spare) => send_on((publisher, spare), header, parts),
            OutletEnds::Futex((publisher, ..), spare) => send_on((publisher, spare), header, parts),
        }
        .map(|_| ())
        .map_err(|e| BusError::message(self.topic.name, e))
    }

    /// The second step of [`Self::publish`]: wakes the loop's inlets
    /// ([`super::Bus::latest`]).
    pub fn notify(&self) -> Result<(), BusError> {
        match &self.newest {
            Newest::Lane(lane) => {
                lane.wake();
                Ok(())
            }
            _ => self.notify_listeners(),
        }
    }

    /// Notifies the listeners of the control path (the loop's inlets not
    /// on a lane).
    pub(super) fn notify_listeners(&self) -> Result<(), BusError> {
        match &self.ends {
            OutletEnds::Socket((_, control, ..), _) => control.notify().map(|_| ()),
            OutletEnds::Futex((_, control, ..), _) => control.notify().map(|_| ()),
        }
        .map_err(|e| BusError::new(self.topic.name, e))
    }

    /// The last step of [`Self::publish`], after the next process was
    /// woken: the stream's sample sent (if the board took the message),
    /// the stream's listeners woken, the next message's sample loaned. The
    /// loan ahead is a head start only: if it fails, the next send loans
    /// for itself and reports what it meets.
    ///
    /// A stream that only the loop's inlets subscribe to (as many
    /// subscribers as the board has readers: no recorder, no bridge) gets
    /// nothing: they read the board.
    ///
    /// A lane's readers are the control path's listeners (each loop inlet
    /// keeps one); while there are more of them than readers on the lane,
    /// some sleep on their listener (one made before this outlet, or the
    /// reader of a writer this one replaced), and are notified there.
    ///
    /// Out of line: it runs once the next process is woken, and its code
    /// kept apart leaves the hop's own short.
    #[inline(never)]
    pub fn follow(&self, header: &H, parts: &[&[f64]]) -> Result<(), BusError> {
        let readers = match &self.newest {
            Newest::Stream => None,
            Newest::Board(board) => Some(board.readers()),
            Newest::Lane(lane) => {
                let listeners = match &self.ends {
                    OutletEnds::Socket((.., events), _) => events.dynamic_config().number_of_listeners(),
                    OutletEnds::Futex((.., events), _) => events.dynamic_config().number_of_listeners(),
                };
                let attached = lane.attached();
                if listeners > attached {
                    self.notify_listeners()?;
                }
                // An inlet leaves its lane before its subscriber and its
                // listener; a killed one never leaves it.
                Some(listeners.min(attached))
            }
        };
        if let Some(readers) = readers {
            let subscribers = match &self.ends {
                OutletEnds::Socket((.., data, _), _) => data.dynamic_config().number_of_subscribers(),
                OutletEnds::Futex((.., data, _), _) => data.dynamic_config().number_of_subscribers(),
            };
            if subscribers <= readers {
                return Ok(());
            }
            self.send_stream(header, parts)?;
        }
        match &self.ends {
            OutletEnds::Socket((_, _, stream, ..), _) => stream.notify().map(|_| ()),
            OutletEnds::Futex((_, _, stream, ..), _) => stream.notify().map(|_| ()),
        }
        .map_err(|e| BusError::new(self.topic.name, e))?;
        let _ = self.ready();
        Ok(())
    }

    /// Loans the sample of the next message (of the outlet's length), unless
    /// one is held already. An outlet of messages without values (plant
    /// events) holds none.
    fn ready(&self) -> Result<(), BusError> {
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
            OutletEnds::Socket((publisher, ..), spare) => fill(publisher, spare, len),
            OutletEnds::Futex((publisher, ..), spare) => fill(publisher, spare, len),
        }
        .map_err(|e| BusError::message(self.topic.name, e))
    }
}
