//! The control path's newest message: an iceoryx2 blackboard beside each
//! control topic's stream, on the `futex` and socket wake paths (the
//! default, `lane`, keeps it in a [`super::lane`] instead).
//!
//! One hop of the loop (plant to noise-proc to controller-proc and back)
//! needs only the newest message of its topic, and iceoryx2's
//! publish-subscribe port pays for a stream on every send and receive:
//! connections updated, returned chunks reclaimed, the chunk pushed into
//! each subscriber's queue and popped from it (docs/latency.md, "One hop":
//! about 1.5 to 2 µs a send and 0.8 a receive against the floor's 0.1, on
//! caches gone cold in a millisecond). A blackboard entry is one value in
//! shared memory that its single writer updates and any reader copies out,
//! each under one generation counter (iceoryx2's `UnrestrictedAtomic`).
//! So an [`super::Outlet`] of a control topic writes its message here,
//! wakes the control path, and only then sends the stream's sample (for
//! the recorder and the bridge) and wakes the stream's listeners; the
//! inlet of [`super::Bus::latest`] reads the entry.
//!
//! An entry has a fixed type, so a message sits in the smallest of a few
//! sizes of slot ([`CLASSES`], values); an outlet of a longer message
//! keeps no board, and its inlets read the stream.
//!
//! Each writer makes a board of its own, named by its node: iceoryx2 0.10
//! does not give a dead writer's entry back (its producer flag stays
//! taken), so a restarted process could not write its predecessor's. A
//! reader finds the board of the topic's live publisher, and looks again
//! when it is woken without news and its board has no writer left (a new
//! writer woke it; a wake-up without news alone is no sign: the event
//! protocol may wake twice for one notification).

use std::cell::RefCell;
use std::time::Duration;

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::port::reader::{BlackboardValue, EntryHandle, Reader};
use iceoryx2::port::writer::{EntryHandleMut, Writer};
use iceoryx2::prelude::*;
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::blackboard::PortFactory;

use super::BusError;
use super::lane::Slept;
use super::message::{Header, Message};

/// The slot sizes, values: a message of `n` values takes the first that
/// holds it, so a read copies at most four times the values it needs (or
/// four values). The smallest holds the cart's state sample (4 values) and
/// command (1): a write and a read then move 96 bytes, where the next size
/// up moves 192 (at 1 kHz, lines gone cold: `raw-chain --phases`, 5 runs of
/// each in turn, read in 0.28 and 0.34 µs against 0.37 and 0.38).
pub const CLASSES: [usize; 5] = [4, 16, 64, 256, 1024];

/// The writer and the reader of each slot size of [`CLASSES`], in its order.
fn slots<S: Service + 'static, H: Header>() -> [(WriterOf<S, H>, ReaderOf<S, H>); CLASSES.len()] {
    [
        (open_writer::<S, H, 4>, entry_of::<S, H, 4>),
        (open_writer::<S, H, 16>, entry_of::<S, H, 16>),
        (open_writer::<S, H, 64>, entry_of::<S, H, 64>),
        (open_writer::<S, H, 256>, entry_of::<S, H, 256>),
        (open_writer::<S, H, 1024>, entry_of::<S, H, 1024>),
    ]
}
type WriterOf<S, H> = fn(&Node<S>, &str) -> Result<Box<dyn Write<H>>, BusError>;
type ReaderOf<S, H> = fn(ReaderEnds<S>, bool) -> Result<Box<dyn Read<H>>, ReaderEnds<S>>;

/// The one key of a topic's board.
const KEY: u64 = 0;

/// Readers of one board, at most (as the stream's subscribers).
const MAX_READERS: usize = 4;

/// A message in a slot of `N` values: the header, the writes so far, the
/// length, the values (iceoryx2 names the type by its Rust path, which
/// holds H and N).
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
pub struct Slot<H: Header, const N: usize> {
    header: H,
    /// 1 for the first message written, 0 before it. A reader that copied
    /// while a newer one was written sees a stale generation counter, and
    /// this tells it the message is the one it has.
    count: u64,
    len: u64,
    values: [f64; N],
}

impl<H: Header, const N: usize> Slot<H, N> {
    fn unwritten() -> Self {
        Self { header: H::default(), count: 0, len: 0, values: [0.0; N] }
    }
}

/// The name of the board of `topic` that node `writer` writes.
fn board_name(topic: &str, writer: &UniqueNodeId) -> Result<ServiceName, BusError> {
    ServiceName::new(&format!("{topic}/latest/{writer}")).map_err(|e| BusError::new(topic, e))
}

/// Writes a topic's newest message.
pub(crate) trait Write<H: Header> {
    /// Writes `header` and the parts' values, one after the other.
    fn write(&self, header: &H, parts: &[&[f64]]);
    /// How many readers the board has now.
    fn readers(&self) -> usize;
}

/// Reads a topic's newest message.
pub(crate) trait Read<H: Header> {
    /// Calls `f` on the newest message if it was written since the last
    /// call (or since the board was opened); returns whether it was.
    fn read_new(&self, f: &mut dyn FnMut(&Message<'_, H>)) -> bool;
    /// Whether something was written since the last read (a cheap look).
    fn has_news(&self) -> bool;
    /// Whether the board's writer is gone (ended, or cleaned up after it
    /// died): a cheap look at the board's writer count.
    fn orphaned(&self) -> bool;
    /// The node that writes the board.
    fn writer(&self) -> UniqueNodeId;
    /// Sleeps on the board itself until it has news, its writer ends or
    /// `timeout` passes; `None` if its readers sleep on the topic's
    /// listener instead (a blackboard's do; a [`super::lane`]'s do not).
    fn sleep(&self, _timeout: Duration) -> Option<Slept> {
        None
    }
}

struct BoardWriter<S: Service, H: Header, const N: usize> {
    entry: EntryHandleMut<S, u64, Slot<H, N>>,
    /// The message being written, before the one copy into the board.
    slot: RefCell<Slot<H, N>>,
    _writer: Writer<S, u64>,
    board: PortFactory<S, u64>,
}

impl<S: Service, H: Header, const N: usize> Write<H> for BoardWriter<S, H, N> {
    fn write(&self, header: &H, parts: &[&[f64]]) {
        let mut slot = self.slot.borrow_mut();
        slot.header = *header;
        let mut at = 0;
        for part in parts {
            slot.values[at..at + part.len()].copy_from_slice(part);
            at += part.len();
        }
        slot.len = at as u64;
        slot.count += 1;
        self.entry.update_with_copy(*slot);
    }

    fn readers(&self) -> usize {
        self.board.dynamic_config().number_of_readers()
    }
}

struct BoardReader<S: Service, H: Header, const N: usize> {
    entry: EntryHandle<S, u64, Slot<H, N>>,
    writer: UniqueNodeId,
    /// The value read last (its generation counter tells a newer one);
    /// none: anything written is new.
    last: RefCell<Option<BlackboardValue<Slot<H, N>>>>,
    _reader: Reader<S, u64>,
    board: PortFactory<S, u64>,
}

impl<S: Service, H: Header, const N: usize> Read<H> for BoardReader<S, H, N> {
    fn read_new(&self, f: &mut dyn FnMut(&Message<'_, H>)) -> bool {
        if !self.has_news() {
            return false;
        }
        let mut last = self.last.borrow_mut();
        let had = last.as_ref().map_or(0, |last| last.count);
        let last = last.insert(self.entry.get());
        if last.count == had {
            return false;
        }
        let len = (last.len as usize).min(N);
        f(&Message { header: last.header, values: &last.values[..len] });
        true
    }

    fn has_news(&self) -> bool {
        self.last.borrow().as_ref().is_none_or(|last| !self.entry.is_up_to_date(last))
    }

    fn orphaned(&self) -> bool {
        self.board.dynamic_config().number_of_writers() == 0
    }

    fn writer(&self) -> UniqueNodeId {
        self.writer
    }
}

/// The writing end of the board of `topic` that `node` writes, for
/// messages of `values` values, or `None` if no slot holds them.
pub(crate) fn writer<S: Service + 'static, H: Header>(
    node: &Node<S>,
    topic: &str,
    values: usize,
) -> Result<Option<Box<dyn Write<H>>>, BusError> {
    match CLASSES.iter().position(|&n| values <= n) {
        Some(class) => Ok(Some(slots::<S, H>()[class].0(node, topic)?)),
        None => Ok(None),
    }
}

fn open_writer<S: Service + 'static, H: Header, const N: usize>(
    node: &Node<S>,
    topic: &str,
) -> Result<Box<dyn Write<H>>, BusError> {
    let board = node
        .service_builder(&board_name(topic, node.id())?)
        .blackboard_creator::<u64>()
        .max_readers(MAX_READERS)
        .max_nodes(8)
        .add::<Slot<H, N>>(KEY, Slot::unwritten())
        .create()
        .map_err(|e| BusError::new(topic, e))?;
    let writer = board.writer_builder().create().map_err(|e| BusError::new(topic, e))?;
    let entry = writer.entry::<Slot<H, N>>(&KEY).map_err(|e| BusError::new(topic, e))?;
    Ok(Box::new(BoardWriter { entry, slot: RefCell::new(Slot::unwritten()), _writer: writer, board }))
}

/// The reading end of the board that node `writer` writes, if it made
/// one. What it holds when opened counts as read if `seen` (an inlet made
/// after the board: it reads what is written from now on), as new if not
/// (the board came after the inlet, so all of it did).
pub(crate) fn reader<S: Service + 'static, H: Header>(
    node: &Node<S>,
    topic: &str,
    writer: UniqueNodeId,
    seen: bool,
) -> Option<Box<dyn Read<H>>> {
    let board = node.service_builder(&board_name(topic, &writer).ok()?).blackboard_opener::<u64>().open().ok()?;
    open_reader(board, writer, seen)
}

fn open_reader<S: Service + 'static, H: Header>(
    board: PortFactory<S, u64>,
    writer: UniqueNodeId,
    seen: bool,
) -> Option<Box<dyn Read<H>>> {
    let reader = board.reader_builder().create().ok()?;
    // The entry's type says its slot: try each.
    let mut ends = (reader, board, writer);
    for (_, entry_of) in slots::<S, H>() {
        match entry_of(ends, seen) {
            Ok(read) => return Some(read),
            Err(back) => ends = back,
        }
    }
    None
}

type ReaderEnds<S> = (Reader<S, u64>, PortFactory<S, u64>, UniqueNodeId);

fn entry_of<S: Service + 'static, H: Header, const N: usize>(
    (reader, board, writer): ReaderEnds<S>,
    seen: bool,
) -> Result<Box<dyn Read<H>>, ReaderEnds<S>> {
    match reader.entry::<Slot<H, N>>(&KEY) {
        Ok(entry) => {
            let last = RefCell::new(seen.then(|| entry.get()));
            Ok(Box::new(BoardReader { entry, writer, last, _reader: reader, board }))
        }
        Err(_) => Err((reader, board, writer)),
    }
}
